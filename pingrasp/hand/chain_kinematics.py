"""Vectorised forward kinematics of a Pinocchio model's 1-DoF joints, for many configurations at once.

Pinocchio evaluates one configuration per call; the loop-closure solver and the workspace maps need the same
kinematics for thousands of configurations. :class:`ChainKinematics` reads the placements, axes and types of a
set of joints (and their ancestors) from the model once, and evaluates world rotations, origins, points and
their LOCAL_WORLD_ALIGNED Jacobians for an (N, n) array of joint values in a few numpy operations per joint.
It checks itself against Pinocchio at construction.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np
import pinocchio as pin

from ..errors import URDFError
from ..spatial import skew

__all__ = ["ChainKinematics"]


class ChainKinematics:
    """Batched kinematics of the joints ``joint_ids`` of ``model`` and all their ancestors.

    Parameters
    ----------
    model : pin.Model
        Every involved joint must be a 1-DoF revolute or prismatic joint (any axis).
    joint_ids : iterable of int
        Joints whose frames are needed; their supports are added.

    Attributes
    ----------
    joints : list of int
        Pinocchio joint ids of the columns, in topological order.
    v_index : (n,) int array
        Tangent index (``idx_v``) of each column.
    revolute : (n,) bool array

    Examples
    --------
    >>> from pingrasp.hand.registry import bundled_dir
    >>> model = pin.buildModelFromUrdf(str(bundled_dir() / "jpl.urdf"))
    >>> ck = ChainKinematics(model, [model.getJointId("f1_j3")])
    >>> V = np.zeros((4, len(ck.joints)))
    >>> fk = ck.forward(V)
    >>> p, J = ck.point(fk, model.getJointId("f1_j3"), np.zeros(3))
    >>> p.shape, J.shape
    ((4, 3), (4, 6, 3))
    """

    def __init__(self, model: pin.Model, joint_ids: Iterable[int]):
        needed: set[int] = set()
        for j in joint_ids:
            needed |= {k for k in model.supports[j] if k > 0}
        self.joints = sorted(needed)                        # Pinocchio ids are topologically ordered
        self.column = {j: c for c, j in enumerate(self.joints)}
        self.v_index = np.array([model.joints[j].idx_v for j in self.joints], dtype=int)
        self.supports = {j: [self.column[k] for k in model.supports[j] if k > 0] for j in self.joints}
        data = model.createData()
        pin.computeJointJacobians(model, data, pin.neutral(model))
        self.axis, kinds = {}, []
        for j in self.joints:
            if model.joints[j].nv != 1:
                raise URDFError(f"joint {model.names[j]!r} has {model.joints[j].nv} degrees of freedom; only "
                                "1-DoF joints are supported")
            Jl = np.asarray(pin.getJointJacobian(model, data, j, pin.LOCAL)).reshape(6, -1)[:, model.joints[j].idx_v]
            v, w = Jl[:3], Jl[3:]
            if np.linalg.norm(v) < 1e-12 and abs(np.linalg.norm(w) - 1) < 1e-9:
                kinds.append(True)
                self.axis[j] = w / np.linalg.norm(w)
            elif np.linalg.norm(w) < 1e-12 and abs(np.linalg.norm(v) - 1) < 1e-9:
                kinds.append(False)
                self.axis[j] = v / np.linalg.norm(v)
            else:
                raise URDFError(f"joint {model.names[j]!r} is neither revolute nor prismatic")
        self.revolute = np.array(kinds, dtype=bool)
        self.parent = {j: model.parents[j] for j in self.joints}
        self.place = {j: (model.jointPlacements[j].rotation.copy(), model.jointPlacements[j].translation.copy())
                      for j in self.joints}
        # R0 · Rot(a, x) = R0 + sin x · R0 â + (1 − cos x) · R0 â²: no matrix product per point
        self._RK = {j: self.place[j][0] @ skew(self.axis[j]) for j in self.joints}
        self._RK2 = {j: self.place[j][0] @ skew(self.axis[j]) @ skew(self.axis[j]) for j in self.joints}
        self._self_check(model)

    def forward(self, V: np.ndarray):
        """World rotations (N, 3, 3) and origins (N, 3) of every column joint for values V (N, n): dicts by id."""
        oR, op = {}, {}
        N = V.shape[0]
        for c, j in enumerate(self.joints):
            R0, t0 = self.place[j]
            p = self.parent[j]
            x = V[:, c]
            if self.revolute[c]:
                Rj = R0 + np.sin(x)[:, None, None] * self._RK[j] + (1.0 - np.cos(x))[:, None, None] * self._RK2[j]
                tj = None
            else:
                Rj = np.broadcast_to(R0, (N, 3, 3))
                tj = t0 + x[:, None] * (R0 @ self.axis[j])
            if p == 0:
                oR[j] = np.array(Rj)
                op[j] = np.broadcast_to(t0, (N, 3)).copy() if tj is None else tj
            else:
                oR[j] = oR[p] @ Rj
                op[j] = op[p] + (oR[p] @ t0 if tj is None else (oR[p] @ tj[..., None])[..., 0])
        return oR, op

    def point(self, fk, joint: int, offset: np.ndarray, columns=None):
        """World position (N, 3) and LOCAL_WORLD_ALIGNED Jacobian (N, 6, n) of a point on ``joint``.

        ``columns``: restrict the Jacobian to these column indices (N, 6, len(columns))."""
        oR, op = fk
        p = op[joint] + oR[joint] @ offset
        cols = range(len(self.joints)) if columns is None else columns
        out = np.zeros((p.shape[0], 6, len(cols)))
        support = set(self.supports[joint])
        for k, c in enumerate(cols):
            if c not in support:
                continue
            j = self.joints[c]
            a = oR[j] @ self.axis[j]
            if self.revolute[c]:
                d = p - op[j]   # a × d written out: np.cross costs tens of µs of axis handling per call
                out[:, 0, k] = a[:, 1] * d[:, 2] - a[:, 2] * d[:, 1]
                out[:, 1, k] = a[:, 2] * d[:, 0] - a[:, 0] * d[:, 2]
                out[:, 2, k] = a[:, 0] * d[:, 1] - a[:, 1] * d[:, 0]
                out[:, 3:, k] = a
            else:
                out[:, :3, k] = a
        return p, out

    def _self_check(self, model: pin.Model) -> None:
        data = model.createData()
        rng = np.random.default_rng(7)
        values = rng.uniform(-1.0, 1.0, model.nv)
        q = pin.integrate(model, pin.neutral(model), values)
        pin.forwardKinematics(model, data, q)
        oR, op = self.forward(values[self.v_index][None])
        for j in self.joints:
            if (np.abs(oR[j][0] - data.oMi[j].rotation).max() > 1e-9
                    or np.abs(op[j][0] - data.oMi[j].translation).max() > 1e-9):
                raise URDFError(f"vectorised kinematics disagree with Pinocchio at joint {model.names[j]!r}")
