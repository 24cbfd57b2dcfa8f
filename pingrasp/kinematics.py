"""Kinematics of a hand at one configuration: the only path from a configuration to J, ∂J/∂θ and placements.

:class:`Kinematics` runs Pinocchio's ``computeJointJacobians`` (and ``computeJointKinematicHessians`` when
second-order terms are needed) once, on a ``pin.Data`` of its own, and maps joint-space quantities to the
actuated joints through the loop closures: ``S = ∂q/∂θ`` (nv × n_a) and ``∂S/∂θ`` (docs/exact-stiffness.md
eqs. 9.1–9.2). Every quantity of a frame rigidly attached to a joint (fingertips, contact frames F_i, loop
frames) comes from here; :meth:`Kinematics.contact_jacobians` stacks them for a set of contacts (eq. 3.2).

A ``Kinematics`` object is not changed after construction (its arrays are read-only), so it can be shared.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin

from .kernel import kernel_joint_jacobians
from .pinocchio_compat import frame_jacobian, hessian_is_column_major, kinematic_hessian
from .validation import finite_vector

__all__ = ["Kinematics", "JointHessians"]


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class Kinematics:
    """First- and second-order kinematics of a hand at one assembled configuration ``q`` (nq).

    Parameters
    ----------
    hand : Hand
    q : (nq,) array
        An assembled configuration (``hand.configuration(...)``).
    second_order : bool
        Also compute Pinocchio's kinematic Hessians (needed for ∂J/∂θ and K_J). Loops always need them.
    data : pin.Data, optional
        Scratch data to compute into (e.g. from ``hand.scratch_data()``); the object is then valid only while
        the caller holds that data. Default: a Data of its own.

    Attributes
    ----------
    q : (nq,) array
    S : (nv, n_a) array
        ∂q/∂θ: tangent velocities per actuated joint velocity (identity rows for actuated joints, the multiplier
        for mimic followers, the loop closure for passive joints).
    dS : (nv, n_a, n_a) array or None
        ∂S/∂θ (loops only; None without loops, where S is constant).

    Examples
    --------
    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> kin = Kinematics(hand, hand.configuration({"left_theta1": np.pi / 2, "left_theta2": np.pi / 4}))
    >>> f = hand.model.frames[hand.finger_frame_id("left")]
    >>> kin.placement(f.parentJoint, f.placement).translation[:2].round(4).tolist()    # thesis A.8
    [0.2119, 0.1316]
    """

    def __init__(self, hand, q: np.ndarray, second_order: bool = True, data=None):
        self.hand = hand
        self.second_order = bool(second_order or hand.loops)
        q = finite_vector(q, "q (a configuration of the hand's nq entries)", hand.model.nq, copy=False)
        self.q = q if not q.flags.writeable else _readonly(q.copy())   # a read-only q is shared, not copied
        model = hand.model
        self.data = data = model.createData() if data is None else data
        pin.computeJointJacobians(model, data, self.q)
        pin.updateFramePlacements(model, data)
        if self.second_order:
            pin.computeJointKinematicHessians(model, data)
        # open chains without mimic joints: S is a column selection, kept implicit (the fast path)
        self.selection = not hand.loops and not hand.mimic
        self.dS = None
        if hand.loops:
            S, self.dS = self._loop_maps(np.array(hand.actuation_matrix))
            self.S = _readonly(S)
        else:
            self.S = hand.actuation_matrix    # read-only, shared: without loops S does not depend on q

    def _loop_maps(self, S: np.ndarray):
        """S and ∂S/∂θ through the loops: ψ̇ = −R_ψ⁻¹ R_θ θ̇ and ∂²ψ/∂θ_j∂θ_k = −R_ψ⁻¹ S_jᵀ ∇²r S_k (eq. 9.1)."""
        hand, model, data = self.hand, self.hand.model, self.data
        R, hess = [], []
        for lp in hand.loops:
            fa, fb = model.frames[lp.frame_a], model.frames[lp.frame_b]
            Ja = frame_jacobian(model, data, fa.parentJoint, fa.placement, pin.LOCAL_WORLD_ALIGNED)
            Jb = frame_jacobian(model, data, fb.parentJoint, fb.placement, pin.LOCAL_WORLD_ALIGNED)
            Ta = kinematic_hessian(model, data, fa.parentJoint, fa.placement, pin.LOCAL_WORLD_ALIGNED)
            Tb = kinematic_hessian(model, data, fb.parentJoint, fb.placement, pin.LOCAL_WORLD_ALIGNED)
            R.append(lp.projection @ (Ja - Jb)[:3])
            hess.append(np.einsum("ca,ajk->cjk", lp.projection, (Ta - Tb)[:3]))
        R = np.vstack(R)
        constraint_hessian = np.concatenate(hess)  # ∇²r, (n_c, nv, nv), symmetric in (j, k)
        Rp_inv = np.linalg.inv(R[:, hand.passive_v])
        S[hand.passive_v] = -Rp_inv @ (R @ S)     # S's passive rows are still zero here
        dS = np.zeros((model.nv,) + (S.shape[1],) * 2)
        dS[hand.passive_v] = -np.einsum("pc,cab,aj,bk->pjk", Rp_inv, constraint_hessian, S, S)
        return S, _readonly(dS)

    # ---- one frame -----------------------------------------------------------------------

    def placement(self, joint_id: int, placement: pin.SE3) -> pin.SE3:
        """World pose of a frame rigidly attached to a joint."""
        return self.data.oMi[joint_id] * placement

    def frame_placement(self, frame_id: int) -> pin.SE3:
        """World pose of a Pinocchio frame (a copy)."""
        return pin.SE3(self.data.oMf[frame_id])

    def frame_jacobian_q(self, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
        """6 × nv Jacobian over all joints (no loop closure)."""
        return frame_jacobian(self.hand.model, self.data, joint_id, placement, rf)

    def frame_hessian_q(self, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
        """(6, nv, nv) kinematic Hessian over all joints, ``T[:, j, k] = ∂J[:, j]/∂q_k``."""
        if not self.second_order:
            raise RuntimeError("this Kinematics was built with second_order=False")
        return kinematic_hessian(self.hand.model, self.data, joint_id, placement, rf)

    def frame_jacobian(self, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
        """6 × n_a Jacobian over the actuated joints, through the loop closures (J_q S; eq. 3.2)."""
        J = self.frame_jacobian_q(joint_id, placement, rf)
        return J[:, self.hand.actuated_v] if self.selection else J @ self.S

    def frame_jacobian_derivative(self, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
        """(6, n_a, n_a): ∂(J_q S)[:, j]/∂θ_k = Σ_b T[:, :, b] S_bk S + J_q ∂S/∂θ_k (eq. 9.2)."""
        T = self.frame_hessian_q(joint_id, placement, rf)
        if self.selection:
            a = self.hand.actuated_v
            return T[:, a][:, :, a]
        S = self.S
        dJ = np.einsum("acb,cj,bk->ajk", T, S, S, optimize=True)
        if self.dS is not None:
            dJ += np.einsum("ac,cjk->ajk", self.frame_jacobian_q(joint_id, placement, rf), self.dS)
        return dJ

    # ---- several frames ------------------------------------------------------------------

    def contact_jacobians(self, frames: Sequence[tuple[int, pin.SE3]], columns: np.ndarray,
                          second_order: bool = True, rf=pin.LOCAL):
        """Stacked Jacobians of frames rigidly attached to joints (eq. 3.2), over some actuated joints.

        Parameters
        ----------
        frames : sequence of (joint_id, placement)
            e.g. the contact frames F_i of a grasp.
        columns : (m,) int array
            Indices into ``hand.actuated_joint_names`` of the joints to keep (a grasp's joints).
        second_order : bool
            Also return the total derivatives ∂J/∂θ (through the loops).
        rf : Pinocchio reference frame (default LOCAL: the frames' own axes)

        Returns
        -------
        J : (n, 6, m) array
        dJ : (n, 6, m, m) array or None
            ``dJ[i, :, j, k] = ∂J_i[:, j]/∂θ_k``.
        """
        columns = np.asarray(columns, dtype=int)
        n, m = len(frames), columns.size
        J = np.empty((n, 6, m))
        dJ = np.empty((n, 6, m, m)) if second_order else None
        if not self.selection:
            S = self.S[:, columns]
            for i, (jid, placement) in enumerate(frames):
                J[i] = self.frame_jacobian_q(jid, placement, rf) @ S
                if second_order:
                    dJ[i] = self.frame_jacobian_derivative(jid, placement, rf)[:, columns][:, :, columns]
            return J, dJ
        tv = self.hand.actuated_v[columns]   # S is a column selection
        for i, (jid, placement) in enumerate(frames):
            J[i] = self.frame_jacobian_q(jid, placement, rf)[:, tv]
            if second_order:
                dJ[i] = self.frame_hessian_q(jid, placement, rf)[:, tv][:, :, tv]
        return J, dJ

    def local_jacobians(self, joint_ids: Sequence[int], adjoints: np.ndarray, columns: np.ndarray,
                        second_order: bool = True):
        """:meth:`contact_jacobians` in ``LOCAL`` axes for frames given by their joints and the adjoints
        Ad(X_jF⁻¹) (n, 6, 6) of their placements: J_F = Ad J_j and ∂J_F/∂q = Ad ∂J_j/∂q (F rides its joint), so
        one Pinocchio call per joint and per order, then a few stacked products for all frames.

        Returns ``(J (n, 6, m), dJ (n, 6, m, m) or None)`` over ``columns`` (indices into
        ``hand.actuated_joint_names``), through the loop closures and mimic couplings (eq. 9.2)."""
        J, T, dJ = self.local_jacobians_factored(joint_ids, adjoints, columns, second_order)
        if T is not None:
            dJ = T.derivatives(adjoints)
        return J, dJ

    def local_jacobians_factored(self, joint_ids: Sequence[int], adjoints: np.ndarray, columns: np.ndarray,
                                 second_order: bool = True):
        """:meth:`local_jacobians` with the derivatives left factored where that is cheaper: returns
        ``(J, T, dJ)`` with either ``T`` a :class:`JointHessians`, the joints' own LOCAL Hessians as Pinocchio gives
        them, so that dJ = Ad T over the columns (open chains without mimic joints: contractions
        ⟨w, dJ⟩ = ⟨Adᵀw, T⟩ need neither the product nor the gather of T's columns), or ``dJ`` itself (loops,
        mimic joints); both None without ``second_order``."""
        model, data = self.hand.model, self.data
        n, nv, local = len(joint_ids), model.nv, pin.LOCAL
        jacobians = [pin.getJointJacobian(model, data, j, local) for j in joint_ids]
        hessians = None
        if second_order:
            if not self.second_order:
                raise RuntimeError("this Kinematics was built with second_order=False")
            hessians = [pin.getJointKinematicHessian(model, data, j, local) for j in joint_ids]
        columns = np.asarray(columns, dtype=int)
        m = columns.size
        if self.selection:   # open chains, no mimic: S selects the columns
            tv = self.hand.actuated_v[columns]
            done = kernel_joint_jacobians(jacobians, hessians, adjoints, tv, hessian_is_column_major()) if n else None
            if done is not None:   # the same products, compiled (None: off, or sizes and layouts it does not take)
                J, raw = done
                return J, (None if raw is None else JointHessians.from_raw(raw, nv, tv)), None
            J = adjoints @ np.array(jacobians).reshape(n, 6, nv).take(tv, axis=2)
            if hessians is None:
                return J, None, None
            return J, JointHessians(hessians, nv, tv), None
        S = self.S[:, columns]
        Jq = adjoints @ np.array(jacobians).reshape(n, 6, nv)
        J = Jq @ S
        if hessians is None:
            return J, None, None
        T = _hessian_layout(np.array(hessians), n, nv)                 # (n, 6, nv, nv), T[.., c, b] = ∂J_c/∂q_b
        T = (adjoints @ T.reshape(n, 6, nv * nv)).reshape(n, 6, nv, nv)
        dJ = S.T @ (T @ S)                                             # Σ_cb T[:, :, c, b] S_cj S_bk
        if self.dS is not None:
            dS = self.dS[:, columns][:, :, columns]
            dJ += (Jq @ dS.reshape(nv, m * m)).reshape(n, 6, m, m)
        return J, None, dJ


class JointHessians:
    """The LOCAL kinematic Hessians of some joints with the tangent indices ``tv`` (m,) of a grasp's joints:
    T_i = the Hessian of joint i over those columns, ``T[i, a, j, k] = ∂J_i[a, tv_j]/∂q_tv_k``.

    They are stored as one (nv², n, 6) buffer ``raw`` (read-only), row p = (c, b) in the binding's order
    (:func:`pingrasp.pinocchio_compat.hessian_is_column_major`), so that :meth:`contract`, Σ_i ⟨v_i, T_i⟩ (m × m),
    is one matrix-vector product and a gather of m² entries; :meth:`gathered` gives the (n, 6, m, m) stack itself,
    made on first use."""

    def __init__(self, hessians, nv: int, tv: np.ndarray):
        n = len(hessians)
        raw = np.empty((nv * nv, n, 6))
        column_major = hessian_is_column_major()
        for i, H in enumerate(hessians):   # each (6, nv, nv) as the binding returns it
            raw[:, i, :] = H.reshape(nv * nv, 6) if column_major else H.reshape(6, nv * nv).T
        raw.setflags(write=False)
        self.raw, self.nv, self.tv = raw, nv, tv
        self._gathered = None

    @classmethod
    def from_raw(cls, raw: np.ndarray, nv: int, tv: np.ndarray) -> "JointHessians":
        """From the (nv², n, 6) buffer itself (made read-only; :func:`pingrasp.kernel.kernel_joint_jacobians`)."""
        self = cls.__new__(cls)
        raw.setflags(write=False)
        self.raw, self.nv, self.tv, self._gathered = raw, nv, tv, None
        return self

    @property
    def shape(self) -> tuple:
        m = self.tv.size
        return (self.raw.shape[1], 6, m, m)

    def gathered(self) -> np.ndarray:
        """T (n, 6, m, m), read-only."""
        if self._gathered is None:
            n, nv, tv = self.raw.shape[1], self.nv, self.tv
            p = _contraction_gather(nv, tv)                          # (m, m): the row of (tv_j, tv_k)
            idx = p[None, None] * (6 * n) + (np.arange(n)[:, None, None, None] * 6 + np.arange(6)[:, None, None])
            T = self.raw.reshape(-1).take(idx)
            T.setflags(write=False)
            self._gathered = T
        return self._gathered

    @property
    def contraction_indices(self) -> np.ndarray:
        """(m, m) int array: the row of ``raw`` (as an (nv², 6n) matrix) that holds T[:, :, j, k] (read-only)."""
        return _contraction_gather(self.nv, self.tv)

    def contract(self, v: np.ndarray) -> np.ndarray:
        """Σ_i Σ_a v[i, a] T[i, a] (m × m) for v (n, 6)."""
        n = self.raw.shape[1]
        return np.dot(self.raw.reshape(-1, 6 * n), v.reshape(6 * n)).take(self.contraction_indices)

    def derivatives(self, adjoints: np.ndarray) -> np.ndarray:
        """dJ = Ad T (n, 6, m, m) for the frames' adjoints Ad(X_jF⁻¹) (n, 6, 6)."""
        T = self.gathered()
        n, m = T.shape[0], T.shape[2]
        return (adjoints @ T.reshape(n, 6, m * m)).reshape(n, 6, m, m)


def _hessian_layout(raw: np.ndarray, n: int, nv: int) -> np.ndarray:
    """Stacked raw kinematic Hessians (as the binding returns them) in the layout T[i, a, c, b] = ∂J_i[a, c]/∂q_b
    (see :func:`pingrasp.pinocchio_compat.kinematic_hessian`)."""
    if hessian_is_column_major():
        return raw.reshape(n, nv, nv, 6).transpose(0, 3, 2, 1)
    return raw.reshape(n, 6, nv, nv)


_CONTRACTION: dict = {}


def _contraction_gather(nv: int, tv: np.ndarray) -> np.ndarray:
    """Flat indices (m, m) into a contracted Hessian buffer (nv², :meth:`JointHessians.contract`) that read
    [j, k] = Σ_a v_a T[a, tv_j, tv_k] (cached per column set)."""
    key = (nv, tv.tobytes())
    idx = _CONTRACTION.get(key)
    if idx is None:
        c, b = tv[:, None], tv[None, :]
        idx = b * nv + c if hessian_is_column_major() else c * nv + b
        idx.flags.writeable = False
        if len(_CONTRACTION) > 256:
            _CONTRACTION.clear()
        _CONTRACTION[key] = idx
    return idx
