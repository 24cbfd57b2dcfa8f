"""Vectorised forward kinematics of a Pinocchio model's 1-DoF joints, for many configurations at once.

Pinocchio evaluates one configuration per call; the loop-closure solver and the workspace maps need the same
kinematics for thousands of configurations. :class:`ChainKinematics` reads the placements, axes and types of a
set of joints (and their ancestors) from the model once, and evaluates world rotations, origins, points and
their LOCAL_WORLD_ALIGNED Jacobians for an (N, n) array of joint values in a few numpy operations per joint.
It checks itself against Pinocchio at construction.

Second order (docs/performance.md §2). With J_c = [v_c; ω_c] the columns of a point's LOCAL_WORLD_ALIGNED
Jacobian (ω_c = 0 for a prismatic joint) and "c ≺ d" for "joint c lies before joint d on the point's path",

    ∂J_c/∂q_d = [ω_d × v_c; ω_d × ω_c]   (d ⪯ c),        ∂J_c/∂q_d = [ω_c × v_d; 0]   (c ≺ d),

and in the axes of a frame F riding the last link (Pinocchio LOCAL, J^F = R_Fᵀ J) the rotation of F cancels the
first case: ∂J^F_c/∂q_d = [J^F_c, J^F_d] = [ω_c × v_d − ω_d × v_c; ω_c × ω_d] for c ≺ d and 0 otherwise
(:meth:`ChainKinematics.local_hessians`). The linear rows are the symmetric point Hessian ∂²p/∂q_c∂q_d =
ω_e × v_l (e the earlier, l the later of c, d; :meth:`ChainKinematics.point_hessians`).
"""

from __future__ import annotations

from typing import Iterable

import numpy as np
import pinocchio as pin

from ..errors import URDFError
from ..spatial import skew

__all__ = ["ChainKinematics", "skew_stack"]

# skew(u) as a linear map of u: (u @ _SKEW).reshape(..., 3, 3) == skew(u) for a whole stack in one product
_SKEW = np.zeros((3, 9))
for _a, _b, _c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
    _SKEW[_c, 3 * _a + _b], _SKEW[_c, 3 * _b + _a] = -1.0, 1.0
_SKEW.flags.writeable = False


def skew_stack(u: np.ndarray) -> np.ndarray:
    """Cross-product matrices (..., 3, 3) of a stack of 3-vectors (..., 3): ``skew_stack(u) @ v == u × v``.

    Examples
    --------
    >>> (skew_stack(np.array([[1.0, 2.0, 3.0]])) @ np.array([0.0, 0.0, 1.0])).tolist()
    [[2.0, -1.0, 0.0]]
    """
    return (u @ _SKEW).reshape(u.shape[:-1] + (3, 3))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b along axis −3 (components first: (..., 3, x, y)), broadcasting the other axes, elementwise."""
    a0, a1, a2 = a[..., 0, :, :], a[..., 1, :, :], a[..., 2, :, :]
    b0, b1, b2 = b[..., 0, :, :], b[..., 1, :, :], b[..., 2, :, :]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0, :, :])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1, :, :])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2, :, :])
    return out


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
        self.axes = np.array([self.axis[j] for j in self.joints]).reshape(-1, 3)   # (n, 3), in the joints' frames
        # precedes[c, d]: column c lies strictly before column d on d's path from the root
        self.precedes = np.zeros((len(self.joints),) * 2, dtype=bool)
        for c, j in enumerate(self.joints):
            self.precedes[self.supports[j][:-1], c] = True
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

    def stacked(self, fk):
        """World rotations (N, n, 3, 3), origins (N, n, 3) and axes (N, n, 3) of every column, from :meth:`forward`."""
        oR, op = fk
        R = np.stack([oR[j] for j in self.joints], axis=1)
        return R, np.stack([op[j] for j in self.joints], axis=1), (R @ self.axes[:, :, None])[..., 0]

    def support_columns(self, joint: int, pad: int | None = None):
        """The columns on the path of ``joint`` (root first) as an int array padded to ``pad`` entries with column
        0, and the matching 0/1 mask."""
        cols = list(self.supports[joint])
        pad = len(cols) if pad is None else pad
        return np.array(cols + [0] * (pad - len(cols)), dtype=int), np.array([1.0] * len(cols) + [0.0] * (pad - len(cols)))

    def point_jacobians(self, stacked, P: np.ndarray, columns: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """LOCAL_WORLD_ALIGNED Jacobians (N, k, 6, s) of k points P (N, k, 3), each over its own columns
        ``columns`` (k, s) (e.g. its path, :meth:`support_columns`), zero where ``mask`` (k, s) is 0: v_c = a_c ×
        (p − o_c), ω_c = a_c for a revolute column, v_c = a_c, ω_c = 0 for a prismatic one."""
        _, O, A = stacked
        Ak, Ok = A[:, columns], O[:, columns]                       # (N, k, s, 3)
        rev = self.revolute[columns][:, :, None]                    # (k, s, 1)
        v = np.where(rev, (skew_stack(Ak) @ (P[:, :, None, :] - Ok)[..., None])[..., 0], Ak)
        J = np.empty(Ak.shape[:3] + (6,))
        J[..., :3] = v * mask[:, :, None]
        J[..., 3:] = Ak * (rev * mask[:, :, None])
        return J.swapaxes(-1, -2)

    @staticmethod
    def local_hessians(J: np.ndarray, precedes: np.ndarray) -> np.ndarray:
        """T[..., :, c, d] = ∂J[..., :, c]/∂q_d (..., 6, s, s) of frame Jacobians J (..., 6, s) in the frames' own axes
        (Pinocchio LOCAL): the bracket [J_c, J_d] where ``precedes[..., c, d]`` (c before d on the path), else 0
        (module docstring). Cross products component by component on whole stacks (elementwise, no small matmuls)."""
        w = J[..., 3:, :, None]                                   # (..., 3, s, 1): column c
        vd, wd = J[..., :3, None, :], J[..., 3:, None, :]        # (..., 3, 1, s): column d
        X = _cross(w, vd)                                         # ω_c × v_d
        T = np.empty(J.shape[:-2] + (6,) + J.shape[-1:] * 2)
        np.subtract(X, X.swapaxes(-1, -2), out=T[..., :3, :, :])  # ω_c × v_d − ω_d × v_c
        T[..., 3:, :, :] = _cross(w, wd)                          # ω_c × ω_d
        T *= precedes[..., None, :, :]
        return T

    @staticmethod
    def contracted_local_hessians(J: np.ndarray, w: np.ndarray, precedes: np.ndarray) -> np.ndarray:
        """⟨w, T⟩ (..., s, s) for the Hessians T of :meth:`local_hessians` and wrenches w = [f; μ] (..., 6) in the
        frames' axes, without forming T: ⟨w, [J_c, J_d]⟩ = (f × ω_c)·v_d − (f × ω_d)·v_c + (μ × ω_c)·ω_d."""
        v, om = J[..., :3, :], J[..., 3:, :]                    # (..., 3, s)
        f, mu = w[..., :3, None, None], w[..., 3:, None, None]   # (..., 3, 1, 1)
        Fw = _cross(f, om[..., :, None, :])[..., 0, :]           # f × ω_c  (..., 3, s)
        Mw = _cross(mu, om[..., :, None, :])[..., 0, :]          # μ × ω_c
        X = Fw.swapaxes(-1, -2) @ v                              # (f × ω_c)·v_d
        out = X - X.swapaxes(-1, -2)
        out += Mw.swapaxes(-1, -2) @ om
        out *= precedes
        return out

    @staticmethod
    def point_hessians(J: np.ndarray, precedes: np.ndarray) -> np.ndarray:
        """∂²p/∂q_c∂q_d (..., 3, s, s) of points with LOCAL_WORLD_ALIGNED Jacobians J (..., 6, s): ω_e × v_l with e
        the earlier and l the later of c, d (``precedes[..., c, d]``: c before d; module docstring)."""
        v, w = J[..., :3, :], J[..., 3:, :]
        X = (skew_stack(w.swapaxes(-1, -2)) @ v[..., None, :, :]).swapaxes(-3, -2)   # X[.., :, c, d] = ω_c × v_d
        earlier = precedes | np.eye(precedes.shape[-1], dtype=bool)
        return np.where(earlier[..., None, :, :], X, X.swapaxes(-1, -2))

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
