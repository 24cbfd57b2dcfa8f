"""One finger's kinematics over many configurations at once: the fast path of :func:`pingrasp.stiffness_map`.

The finger's chain and the loops it belongs to are evaluated by :class:`pingrasp.hand.chain_kinematics.ChainKinematics`
and closed by the hand's batched :class:`pingrasp.hand.loops.LoopSolver` (restricted to those loops); the
fingertip Jacobian through the loops is J_θ = J_q S with ψ̇ = −R_ψ⁻¹ R_θ θ̇ (docs/exact-stiffness.md eq. 9.1).
``fingertip_jacobians_per_point`` is the general path through the public API, one configuration at a time,
which the tests compare with the fast path.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import SingularConfigurationError
from ..hand.chain_kinematics import ChainKinematics
from ..hand.loops import LoopSolver, small_det, small_solve

__all__ = ["FingerBatchKinematics", "fingertip_jacobians_per_point"]


class FingerBatchKinematics:
    """Batched fingertip position and world-aligned Jacobian J_θ (N, 6, m) of one finger of a hand.

    Examples
    --------
    >>> import pingrasp as pg
    >>> fk = FingerBatchKinematics(pg.Hand.load("five_bar"), "left")
    >>> values, ok = fk.solve(np.radians([[90.0, 45.0]]))
    >>> p, J = fk.jacobian(values)
    >>> J[0, :2, :].round(4).tolist()    # thesis A.8
    [[-0.0843, -0.0167], [-0.0644, 0.0976]]
    """

    def __init__(self, hand, finger: str):
        model = hand.model
        self.hand = hand
        frame = model.frames[hand.finger_frame_id(finger)]
        self.tip_joint, self.tip_offset = frame.parentJoint, frame.placement.translation.copy()
        self.finger_joints = hand.joint_names(finger)
        self.finger_v = np.array([hand.idx_v(n) for n in self.finger_joints], dtype=int)
        involved = {model.names[j] for j in model.supports[self.tip_joint] if j > 0} | set(self.finger_joints)
        self.loops = tuple(lp for lp in hand.loops if (set(lp.actuated) | set(lp.passive)) & involved)
        ids = [self.tip_joint]
        for lp in self.loops:
            ids += [model.frames[lp.frame_a].parentJoint, model.frames[lp.frame_b].parentJoint]
        self.kin = ChainKinematics(model, ids)
        col = {v: c for c, v in enumerate(self.kin.v_index)}
        # ∂(chain values)/∂θ over the finger's joints: 1 for actuated joints, the multiplier for mimic followers
        act = [hand.actuated_joint_names.index(n) for n in self.finger_joints]
        self.S0 = np.array(hand.actuation_matrix)[self.kin.v_index][:, act]
        self.solver = LoopSolver(model, self.loops, hand.reference_values) if self.loops else None
        if self.solver is not None:
            self.pas_cols = np.array([col[v] for v in self.solver.passive_v], dtype=int)
            self._loop_frames = [(model.frames[lp.frame_a].parentJoint, model.frames[lp.frame_a].placement.translation,
                                  model.frames[lp.frame_b].parentJoint, model.frames[lp.frame_b].placement.translation,
                                  lp.projection) for lp in self.loops]
        self.default = hand.values_from_configuration(hand.configuration(None))

    def solve(self, theta: np.ndarray):
        """Tangent values (N, nv) with the finger's joints at ``theta`` (N, m) and the loops closed (other joints
        at their defaults), and the mask of configurations assembled on the reference branch."""
        values = np.tile(self.default, (theta.shape[0], 1))
        values[:, self.finger_v] = theta
        self.hand.mimic.apply(values)
        if self.solver is None:
            return values, np.ones(theta.shape[0], dtype=bool)
        return self.solver.close(values, seeded=False)

    def jacobian(self, values: np.ndarray):
        """Fingertip position (N, 3) and J_θ (N, 6, m), world-aligned axes, through the loop closures."""
        V = values[:, self.kin.v_index]
        fk = self.kin.forward(V)
        p, Jq = self.kin.point(fk, self.tip_joint, self.tip_offset)
        J = Jq @ self.S0
        if self.solver is not None:
            R = []
            for ja, oa, jb, ob, P in self._loop_frames:
                Ja = self.kin.point(fk, ja, oa)[1]
                Jb = self.kin.point(fk, jb, ob)[1]
                R.append(P @ (Ja - Jb)[:, :3])
            R = np.concatenate(R, axis=1)
            Rp, Ra = R[:, :, self.pas_cols], R @ self.S0          # S0's passive rows are zero
            Rp = np.where((np.abs(small_det(Rp)) > 1e-300)[:, None, None], Rp, np.eye(Rp.shape[1]))
            J = J + Jq[:, :, self.pas_cols] @ (-small_solve(Rp, Ra))
        return p, J


def fingertip_jacobians_per_point(hand, finger: str, theta: np.ndarray):
    """The general path: fingertip position and world-aligned J_θ by the public API, one configuration at a time
    (NaN and ``ok = False`` where the loops cannot be assembled)."""
    names = hand.joint_names(finger)
    frame = hand.model.frames[hand.finger_frame_id(finger)]
    cols = [hand.actuated_joint_names.index(n) for n in names]
    N, m = theta.shape
    J = np.full((N, 6, m), np.nan)
    p = np.full((N, 3), np.nan)
    ok = np.zeros(N, dtype=bool)
    for i in range(N):
        try:
            kin = hand.kinematics(dict(zip(names, theta[i])), second_order=False)
        except SingularConfigurationError:
            continue
        J[i] = kin.frame_jacobian(frame.parentJoint, frame.placement, pin.LOCAL_WORLD_ALIGNED)[:, cols]
        p[i] = kin.placement(frame.parentJoint, frame.placement).translation
        ok[i] = True
    return p, J, ok
