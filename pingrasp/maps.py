"""Stiffness maps of a finger's workspace: K_p and its eigenvalues over many joint configurations at once.

The thesis motivates the joint-space servo design with the stiffness map of the work space (§2.1) and
computes the five-bar's Jacobian over θ1 ∈ [35°, 125°], θ2 ∈ [−20°, 125°] (Appendix A.8).
:func:`stiffness_map` evaluates, for every row of an (N, m) array of the finger's actuated joints,

    J = fingertip_jacobian(θ, finger)  (world-aligned axes at the fingertip, loops closed)
    K_p = Hᵀ (H (J C_θ Jᵀ + C_s) Hᵀ)⁻¹ H          (eq. 3.21, general form)

with the contact axes of ``kind`` taken along the world axes: (l, m, n) = (x, y, z) in space, and
(l, n) = (x, y) for planar hands (SPEC's planar coordinates [l, n, ω] = [x, y, θz]). ``structural_compliance``
is given in the same world-aligned fingertip axes and is constant over the map.

**Implementation.** Pinocchio has no batch API, so the default ``backend="numpy"`` is a vectorised
forward kinematics of the Pinocchio model's 1-DoF revolute and prismatic joints (every pingrasp hand):
joint placements, axes and types are read from the model once and checked against Pinocchio at the
default configuration; loop closures are solved by one damped Newton iteration over all N
configurations at once (batched residuals and k×k solves), with the hand's branch rule (sign of
det ∂r/∂ψ as at the reference), then, for the points that fail, rounds of Newton seeded from the nearest
assembled configuration (a continuation across the array; a continuation from the reference, as
:meth:`Hand.configuration` does, when no point closes directly). Points that still
cannot be assembled on the branch are flagged ``assembled = False`` and carry NaN. ``backend="pinocchio"``
is the general per-point path through the public API (:meth:`Hand.fingertip_jacobian`), which the tests
compare with the fast path.
"""

from __future__ import annotations

import argparse
import csv
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pinocchio as pin

from .contacts import selection_matrix
from .errors import InvalidGraspError, PingraspError, SingularConfigurationError
from .hand import Hand
from .spatial import PLANAR_TWIST_ROWS as _PLANAR_ROWS, skew as _skew
from .validation import check_array, check_positive_definite, check_positive_semidefinite

__all__ = ["StiffnessMap", "stiffness_map", "write_map", "add_map_parser", "map_arguments", "map_command",
           "MAP_MEASURES"]

MAP_MEASURES = ("condition", "log_condition", "min_eigenvalue", "max_eigenvalue", "trace")


@dataclass(frozen=True)
class StiffnessMap:
    """Result of :func:`stiffness_map`. Arrays are over the N configurations (rows of ``thetas``).

    Attributes
    ----------
    thetas : (N, m) array, columns ``joint_names``
    joint_names : tuple of str
    K_p : (N, k, k) array
        Fingertip stiffness in world-aligned axes (k = 6; planar hands 3 on [x, y, θz]); zero rows and
        columns for non-transmitted components; NaN where not assembled or singular.
    eigenvalues : (N, n) array
        Eigenvalues of the transmitted block (ascending).
    condition : (N,) array
        Largest / smallest eigenvalue of the transmitted block (inf where singular, NaN where unassembled).
    assembled : (N,) bool array
        The loop closures could be assembled on their reference branch (always True for open chains).
    singular : (N,) bool array
        Assembled, but H C_f Hᵀ is singular (a singular finger configuration without structural compliance).
    position : (N, 3) array
        Fingertip position (world), NaN where not assembled.
    jacobian : (N, k, m) array
        World-aligned fingertip Jacobian (planar: rows [x, y, θz]).
    kind : str
    grid_shape : tuple
        Leading shape of ``thetas`` as given (results reshape to ``grid_shape``).
    """

    thetas: np.ndarray
    joint_names: tuple
    K_p: np.ndarray
    eigenvalues: np.ndarray
    condition: np.ndarray
    assembled: np.ndarray
    singular: np.ndarray
    position: np.ndarray
    jacobian: np.ndarray
    kind: str
    grid_shape: tuple

    def measure(self, name: str) -> np.ndarray:
        """One scalar per configuration: ``"condition"``, ``"log_condition"`` (log10), ``"min_eigenvalue"``,
        ``"max_eigenvalue"``, ``"trace"`` (of the transmitted block)."""
        ev = self.eigenvalues
        if name == "condition":
            return self.condition
        if name == "log_condition":
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.log10(self.condition)
        if name == "min_eigenvalue":
            return ev[:, 0]
        if name == "max_eigenvalue":
            return ev[:, -1]
        if name == "trace":
            return ev.sum(axis=1)
        raise InvalidGraspError(f"measure must be one of {', '.join(MAP_MEASURES)}; got {name!r}")


# --------------------------------------------------------------------------------------------
# vectorised kinematics of a Pinocchio model's 1-DoF joints
# --------------------------------------------------------------------------------------------



# Batched LAPACK calls cost ~1 µs per tiny matrix; closed forms for the 1×1 and 2×2 loop systems.
def _det(A: np.ndarray) -> np.ndarray:
    k = A.shape[-1]
    if k == 1:
        return A[:, 0, 0].copy()
    if k == 2:
        return A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    return np.linalg.det(A)


def _solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve A x = b for stacks (N, k, k), b (N, k) or (N, k, c); A must be non-singular."""
    k = A.shape[-1]
    vec = b.ndim == 2
    bb = b[..., None] if vec else b
    if k == 1:
        x = bb / A[:, :1, :1]
    elif k == 2:
        d = _det(A)[:, None]
        x = np.stack([A[:, 1, 1, None] * bb[:, 0] - A[:, 0, 1, None] * bb[:, 1],
                      A[:, 0, 0, None] * bb[:, 1] - A[:, 1, 0, None] * bb[:, 0]], axis=1) / d[:, None]
    else:
        x = np.linalg.solve(A, bb)
    return x[..., 0] if vec else x


def _sv_ratio(A: np.ndarray) -> np.ndarray:
    """σ_min/σ_max of each matrix of a stack (closed form for 1×1 and 2×2)."""
    k = A.shape[-1]
    if k == 1:
        return np.ones(A.shape[0])
    if k == 2:
        f2 = (A ** 2).sum(axis=(1, 2))
        d = np.abs(_det(A))
        disc = np.sqrt(np.maximum(f2 ** 2 - 4 * d ** 2, 0.0))
        smax2 = 0.5 * (f2 + disc)
        return np.sqrt(np.where(smax2 > 0, d ** 2 / np.maximum(smax2, 1e-300) ** 2, 0.0))
    s = np.linalg.svd(A, compute_uv=False)
    return s[:, -1] / np.maximum(s[:, 0], 1e-300)


def _nearest(points: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Index of the nearest row of ``points`` for each row of ``queries`` (k-d tree; scipy.spatial is
    imported on first use, ~0.2 s once per process)."""
    from scipy.spatial import cKDTree

    return cKDTree(points).query(queries)[1]


class _BatchKinematics:
    """Batched FK, point Jacobians (LOCAL_WORLD_ALIGNED) and loop closure for one finger of a hand."""

    def __init__(self, hand: Hand, finger: str):
        model = hand.model
        self.hand = hand
        fid = hand._finger_tip(finger)
        self.tip_joint = model.frames[fid].parentJoint
        self.tip_offset = model.frames[fid].placement.translation.copy()
        self.finger_joints = hand.joint_names(finger)
        support = {model.names[j] for j in model.supports[self.tip_joint] if j > 0}
        involved = support | set(self.finger_joints)
        self.loops = [lp for lp in hand.loops if (set(lp.actuated) | set(lp.passive)) & involved]
        joints = set(j for j in model.supports[self.tip_joint] if j > 0)
        for lp in self.loops:
            for f in (lp.frame_a, lp.frame_b):
                joints |= {j for j in model.supports[model.frames[f].parentJoint] if j > 0}
        self.joints = sorted(joints)                         # Pinocchio ids are topologically ordered
        self.col = {j: c for c, j in enumerate(self.joints)}  # local column of each needed joint
        self.v_of = np.array([model.joints[j].idx_v for j in self.joints])
        self.supports = {j: [self.col[k] for k in model.supports[j] if k > 0] for j in range(model.njoints)
                         if all(k in self.col for k in model.supports[j] if k > 0)}
        data = model.createData()
        pin.computeJointJacobians(model, data, pin.neutral(model))
        self.kind, self.axis, self.K, self.K2 = {}, {}, {}, {}
        for j in self.joints:
            Jl = pin.getJointJacobian(model, data, j, pin.LOCAL)[:, model.joints[j].idx_v]
            v, w = Jl[:3], Jl[3:]
            if np.linalg.norm(v) < 1e-12 and abs(np.linalg.norm(w) - 1) < 1e-12:
                self.kind[j], self.axis[j] = "R", w / np.linalg.norm(w)
            elif np.linalg.norm(w) < 1e-12 and abs(np.linalg.norm(v) - 1) < 1e-12:
                self.kind[j], self.axis[j] = "P", v / np.linalg.norm(v)
            else:
                raise NotImplementedError(f"joint {model.names[j]} is neither revolute nor prismatic")
            self.K[j] = _skew(self.axis[j])
            self.K2[j] = self.K[j] @ self.K[j]
        # R0 · Rot(a, x) = R0 + sin x · R0 â + (1 − cos x) · R0 â²  (no matrix product per point)
        self.RK = {j: model.jointPlacements[j].rotation @ self.K[j] for j in self.joints}
        self.RK2 = {j: model.jointPlacements[j].rotation @ self.K2[j] for j in self.joints}
        self.parent = {j: model.parents[j] for j in self.joints}
        self.place = {j: (model.jointPlacements[j].rotation.copy(), model.jointPlacements[j].translation.copy())
                      for j in self.joints}
        self.revolute_cols = np.array([self.kind[j] == "R" for j in self.joints])
        names = [model.names[j] for j in self.joints]
        self.act_cols = np.array([names.index(n) for n in self.finger_joints])
        self.pas_cols = np.array([names.index(n) for lp in self.loops for n in lp.passive], dtype=int)
        self.loop_frames = [(model.frames[lp.frame_a].parentJoint, model.frames[lp.frame_a].placement.translation.copy(),
                             model.frames[lp.frame_b].parentJoint, model.frames[lp.frame_b].placement.translation.copy(),
                             lp.projection) for lp in self.loops]
        # defaults (assembled) and the reference branch, from the hand itself
        vals = hand._values_from_q(hand.configuration(None))
        self.default = vals[self.v_of].copy()
        self.reference = hand._reference_values[self.v_of].copy() if hand.loops else self.default.copy()
        self.self_check(hand.configuration(None))
        if self.loops:
            _, Rp = self._loop_residual(self.reference[None])
            self.branch_sign = float(np.sign(np.linalg.det(Rp[0])))

    def fk(self, V: np.ndarray):
        """World rotations and origins of the needed joints for local values V (N, n_joints)."""
        oR, op = {}, {}
        for c, j in enumerate(self.joints):
            R0, t0 = self.place[j]
            p = self.parent[j]
            x = V[:, c]
            if self.kind[j] == "R":
                Rj = R0 + np.sin(x)[:, None, None] * self.RK[j] + (1.0 - np.cos(x))[:, None, None] * self.RK2[j]
                tj = None
            else:
                Rj = np.broadcast_to(R0, (V.shape[0], 3, 3))
                tj = t0 + x[:, None] * (R0 @ self.axis[j])
            if p == 0:
                oR[j] = np.array(Rj)
                op[j] = np.broadcast_to(t0, (V.shape[0], 3)).copy() if tj is None else tj
            else:
                oR[j] = oR[p] @ Rj
                op[j] = op[p] + (oR[p] @ t0 if tj is None else (oR[p] @ tj[..., None])[..., 0])
        return oR, op

    def point(self, fk, joint: int, offset: np.ndarray):
        """World position (N, 3) and LOCAL_WORLD_ALIGNED Jacobian (N, 6, n_joints) of a point on a joint."""
        oR, op = fk
        p = op[joint] + oR[joint] @ offset
        N = p.shape[0]
        J = np.zeros((N, 6, len(self.joints)))
        for c in self.supports[joint]:
            k = self.joints[c]
            a = oR[k] @ self.axis[k]
            if self.kind[k] == "R":
                d = p - op[k]
                J[:, 0, c] = a[:, 1] * d[:, 2] - a[:, 2] * d[:, 1]
                J[:, 1, c] = a[:, 2] * d[:, 0] - a[:, 0] * d[:, 2]
                J[:, 2, c] = a[:, 0] * d[:, 1] - a[:, 1] * d[:, 0]
                J[:, 3:, c] = a
            else:
                J[:, :3, c] = a
        return p, J

    def _loop_residual(self, V: np.ndarray):
        """Loop residual r (N, k) and R_ψ = ∂r/∂ψ (N, k, k): positions and passive linear columns only."""
        fk = self.fk(V)
        oR, op = fk
        N = V.shape[0]
        r, R = [], []
        pas = list(self.pas_cols)
        for ja, oa, jb, ob, P in self.loop_frames:
            pa = op[ja] + oR[ja] @ oa
            pb = op[jb] + oR[jb] @ ob
            Jl = np.zeros((N, 3, len(pas)))
            for sgn, jt, pt in ((1.0, ja, pa), (-1.0, jb, pb)):
                for c in self.supports[jt]:
                    if c not in pas:
                        continue
                    k = self.joints[c]
                    a = oR[k] @ self.axis[k]
                    col = pas.index(c)
                    if self.kind[k] == "R":
                        d = pt - op[k]
                        Jl[:, 0, col] += sgn * (a[:, 1] * d[:, 2] - a[:, 2] * d[:, 1])
                        Jl[:, 1, col] += sgn * (a[:, 2] * d[:, 0] - a[:, 0] * d[:, 2])
                        Jl[:, 2, col] += sgn * (a[:, 0] * d[:, 1] - a[:, 1] * d[:, 0])
                    else:
                        Jl[:, :, col] += sgn * a
            r.append((pa - pb) @ P.T)
            R.append(P @ Jl)
        return np.concatenate(r, axis=1), np.concatenate(R, axis=1)

    def loop_terms(self, fk, V):
        r, R = [], []
        for ja, oa, jb, ob, P in self.loop_frames:
            pa, Ja = self.point(fk, ja, oa)
            pb, Jb = self.point(fk, jb, ob)
            r.append((pa - pb) @ P.T)
            R.append(P @ (Ja - Jb)[:, :3])
        r, R = np.concatenate(r, axis=1), np.concatenate(R, axis=1)
        return r, R, R[:, :, self.pas_cols], R[:, :, self.act_cols]

    def self_check(self, q):
        model = self.hand.model
        data = model.createData()
        pin.forwardKinematics(model, data, q)
        oR, op = self.fk(self.default[None])
        for j in self.joints:
            if (np.abs(oR[j][0] - data.oMi[j].rotation).max() > 1e-9
                    or np.abs(op[j][0] - data.oMi[j].translation).max() > 1e-9):
                raise NotImplementedError(f"vectorised kinematics disagree with Pinocchio at joint {model.names[j]}")

    def newton(self, V: np.ndarray, iters: int = 50, patience: tuple[int, int] = (12, 6)):
        """Close the loops for each row of V (passive columns updated in place). Returns (V, ok).

        Damped Newton as :meth:`Hand.configuration` (steps capped at 0.5 rad, 1e-13 residual); a point
        whose residual stops decreasing (not halved over ``patience[1]`` iterations after iteration
        ``patience[0]``) is given up early: such points are outside the loop's workspace."""
        N = V.shape[0]
        active = np.ones(N, dtype=bool)
        pc = self.pas_cols
        wrap = self.revolute_cols[pc]
        hist = np.full((iters + 1, N), np.inf)
        for it in range(iters):
            idx = np.flatnonzero(active)
            if idx.size == 0:
                break
            r, Rp = self._loop_residual(V[idx])
            res = np.abs(r).max(axis=1)
            hist[it, idx] = res
            done = res < 1e-13
            if it >= patience[0]:
                done |= res > 0.5 * hist[it - patience[1], idx]
            active[idx[done]] = False
            keep = ~done
            if not keep.any():
                break
            idx, r, Rp = idx[keep], r[keep], Rp[keep]
            det = _det(Rp)
            bad = ~np.isfinite(det) | (np.abs(det) < 1e-300)
            Rp[bad] = np.eye(len(pc))
            step = -_solve(Rp, r)
            nrm = np.linalg.norm(step, axis=1)
            big = nrm > 0.5
            step[big] *= (0.5 / nrm[big])[:, None]
            newp = V[idx][:, pc] + step
            newp[:, wrap] = (newp[:, wrap] + np.pi) % (2 * np.pi) - np.pi
            V[np.ix_(idx, pc)] = newp
        r, Rp = self._loop_residual(V)
        ok = np.abs(r).max(axis=1) < 1e-10
        ok &= (np.sign(_det(Rp)) == self.branch_sign) & (_sv_ratio(Rp) >= 1e-8)
        return V, ok

    def _from_reference(self, theta: np.ndarray):
        """Close the loops starting from the reference: Newton, then a continuation from the reference
        (as :meth:`Hand.configuration`) for the points where Newton fails."""
        N = theta.shape[0]
        V = np.broadcast_to(self.reference, (N, len(self.joints))).copy()
        V[:, self.act_cols] = theta
        V, ok = self.newton(V, patience=(6, 3))
        fail = np.flatnonzero(~ok)
        if fail.size:
            W = np.broadcast_to(self.reference, (fail.size, len(self.joints))).copy()
            alive = np.ones(fail.size, dtype=bool)
            for t in np.linspace(0.0, 1.0, 21)[1:]:
                sub = np.flatnonzero(alive)
                if sub.size == 0:
                    break
                W[np.ix_(sub, self.act_cols)] = (self.reference[self.act_cols]
                                                 + t * (theta[fail[sub]] - self.reference[self.act_cols]))
                Ws, oks = self.newton(W[sub], patience=(4, 2))
                W[sub] = Ws
                alive[sub[~oks]] = False
            V[fail[alive]] = W[alive]
            ok[fail[alive]] = True
        return V, ok

    def solve(self, theta: np.ndarray, n_seeds: int = 200):
        """Local values (N, n_joints) with the finger's joints set and the loops closed; and the assembled mask.

        1. up to ``n_seeds`` evenly spaced rows are closed from the reference (Newton, then continuation);
        2. every row is seeded from its nearest closed seed and Newton-refined;
        3. rounds of re-seeding the failures from their nearest assembled row (continuation across the array)."""
        N = theta.shape[0]
        if not self.loops:
            V = np.broadcast_to(self.default, (N, len(self.joints))).copy()
            V[:, self.act_cols] = theta
            return V, np.ones(N, dtype=bool)
        if N <= n_seeds:
            V, ok = self._from_reference(theta)
        else:
            pick = np.unique(np.linspace(0, N - 1, n_seeds).round().astype(int))
            Vs, oks = self._from_reference(theta[pick])
            V = np.broadcast_to(self.reference, (N, len(self.joints))).copy()
            V[:, self.act_cols] = theta
            if oks.any():
                good = pick[oks]
                nn = _nearest(theta[good], theta)
                V[:, self.pas_cols] = Vs[oks][nn][:, self.pas_cols]
                V, ok = self.newton(V, patience=(5, 2))
            else:
                V, ok = self._from_reference(theta)
        for _ in range(8):
            # continuation across the array: seed each failure from its nearest assembled configuration
            fail, good = np.flatnonzero(~ok), np.flatnonzero(ok)
            if fail.size == 0 or good.size == 0:
                break
            nn = _nearest(theta[good], theta[fail])
            W = V[fail].copy()
            W[:, self.pas_cols] = V[good[nn]][:, self.pas_cols]
            W, ok2 = self.newton(W, patience=(4, 2))
            if not ok2.any():
                break
            V[fail[ok2]] = W[ok2]
            ok[fail[ok2]] = True
        return V, ok

    def jacobian(self, V: np.ndarray):
        """Fingertip position (N, 3) and J_θ (N, 6, m) through the loop closures (J_q S, eq. 9.1 of the notes)."""
        fk = self.fk(V)
        p, Jq = self.point(fk, self.tip_joint, self.tip_offset)
        J = Jq[:, :, self.act_cols]
        if self.loops:
            _, _, Rp, Ra = self.loop_terms(fk, V)
            det = np.abs(_det(Rp))
            Rp = np.where((det > 1e-300)[:, None, None], Rp, np.eye(Rp.shape[1]))
            dpsi = -_solve(Rp, Ra)
            J = J + Jq[:, :, self.pas_cols] @ dpsi
        return p, J


# --------------------------------------------------------------------------------------------
# the map
# --------------------------------------------------------------------------------------------

def _pinocchio_jacobians(hand: Hand, finger: str, theta: np.ndarray):
    """The general path: one public-API evaluation per configuration."""
    names = hand.joint_names(finger)
    fid = hand._finger_tip(finger)
    frame = hand.model.frames[fid]
    cols = [hand.actuated_joint_names.index(n) for n in names]
    N, m = theta.shape
    J = np.full((N, 6, m), np.nan)
    p = np.full((N, 3), np.nan)
    ok = np.zeros(N, dtype=bool)
    for i in range(N):
        try:
            kin = hand.kinematics(dict(zip(names, theta[i])))
        except SingularConfigurationError:
            continue
        J[i] = kin.frame_jacobian(frame.parentJoint, frame.placement, pin.LOCAL_WORLD_ALIGNED)[:, cols]
        p[i] = kin.placement(frame.parentJoint, frame.placement).translation
        ok[i] = True
    return p, J, ok


def stiffness_map(hand: Hand, finger: str, thetas, joint_stiffness, kind: str = "point",
                  structural_compliance=None, *, backend: str = "auto") -> StiffnessMap:
    """K_p, its eigenvalues and condition number over an array of joint configurations (SPEC §4).

    Parameters
    ----------
    hand : Hand
    finger : str
    thetas : (..., m) array_like
        Values of ``hand.joint_names(finger)`` (rad / m); other joints take the hand's default. Any
        leading shape (e.g. a meshgrid); results are flattened to N rows and ``grid_shape`` remembers it.
    joint_stiffness : (m, m) or (m,) array_like
        K_θ of the finger (diagonal if a vector), symmetric positive definite.
    kind : {"frictionless", "point", "soft", "complete"}
        Transmitted components, on world-aligned contact axes (module docstring).
    structural_compliance : (6, 6) / (3, 3) planar / diagonal vector, optional
        C_s at the fingertip, world-aligned axes, constant over the map.
    backend : {"auto", "numpy", "pinocchio"}
        ``"numpy"``: vectorised kinematics (fast path); ``"pinocchio"``: per-point public API;
        ``"auto"``: numpy when the model's joints allow it.

    Returns
    -------
    StiffnessMap

    Examples
    --------
    >>> import numpy as np, pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> m = stiffness_map(hand, "left", np.radians([[57.0, 0.0]]), [1.43, 1.51])
    >>> m.K_p[0, :2, :2].round(1).tolist()          # §3.8 / Table 3.4
    [[241.7, -50.5], [-50.5, 143.9]]
    """
    if not isinstance(hand, Hand):
        raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
    names = tuple(hand.joint_names(finger))
    m = len(names)
    th = check_array(thetas, f"thetas (..., {m}) over {list(names)}")
    if th.ndim == 1 and m > 1 or th.shape[-1:] != (m,):
        raise InvalidGraspError(f"thetas must have shape (..., {m}) over the joints {list(names)} of finger "
                                f"{finger!r}, got {th.shape}")
    grid_shape = th.shape[:-1]
    th = th.reshape(-1, m)
    K = check_array(joint_stiffness, "joint_stiffness")
    if K.shape == (m,):
        K = np.diag(K)
    if K.shape != (m, m):
        raise InvalidGraspError(f"joint_stiffness must be {m}x{m} (or a vector of {m}) over {list(names)}, "
                                f"got shape {K.shape}")
    K = check_positive_definite(K, "joint_stiffness")
    planar = hand.planar
    d = 3 if planar else 6
    H6 = selection_matrix(kind, False)
    if planar:
        # planar contact axes (l, n) = (x, y): rows of [x, y, θz]
        H = np.eye(3)[{"frictionless": [1], "point": [0, 1], "soft": [0, 1, 2], "complete": [0, 1, 2]}[kind]]
    else:
        H = H6
    Cs = np.zeros((d, d))
    if structural_compliance is not None:
        C = check_array(structural_compliance, "structural_compliance")
        if C.ndim == 1:
            C = np.diag(C)
        if planar and C.shape == (6, 6):
            C = C[np.ix_(_PLANAR_ROWS, _PLANAR_ROWS)]
        Cs = check_positive_semidefinite(C, "structural_compliance (world-aligned fingertip axes)", d)

    if backend not in ("auto", "numpy", "pinocchio"):
        raise InvalidGraspError(f"backend must be 'auto', 'numpy' or 'pinocchio', got {backend!r}")
    bk = None
    if backend in ("auto", "numpy"):
        try:
            bk = _BatchKinematics(hand, finger)
        except NotImplementedError as exc:
            if backend == "numpy":
                raise InvalidGraspError(f"backend='numpy' cannot model hand {hand.name!r}: {exc}") from None
    if bk is not None:
        V, ok = bk.solve(th)
        p, J = bk.jacobian(V)
        p[~ok] = np.nan
        J[~ok] = np.nan
    else:
        p, J, ok = _pinocchio_jacobians(hand, finger, th)
    if planar:
        J = J[:, _PLANAR_ROWS]
    n = H.shape[0]
    B = np.einsum("ra,nam->nrm", H, J)
    M = B @ np.linalg.solve(K, np.swapaxes(B, 1, 2)) + H @ Cs @ H.T
    M = 0.5 * (M + np.swapaxes(M, 1, 2))
    Mf = np.where(ok[:, None, None], M, np.eye(n))
    w, U = np.linalg.eigh(Mf)
    singular = ok & (w[:, 0] <= 1e-12 * np.abs(w[:, -1]))
    good = ok & ~singular
    inv_w = np.where(good[:, None], 1.0 / np.where(good[:, None], w, 1.0), np.nan)
    Kc = np.einsum("nij,nj,nkj->nik", U, inv_w, U)
    K_p = np.einsum("ri,nrs,sj->nij", H, Kc, H)
    ev = inv_w[:, ::-1]
    cond = np.where(good, ev[:, -1] / ev[:, 0], np.nan)
    cond[singular] = np.inf
    ev = np.where(singular[:, None], np.inf, ev)
    K_p[singular] = np.nan
    return StiffnessMap(thetas=th, joint_names=names, K_p=K_p, eigenvalues=ev, condition=cond, assembled=ok,
                        singular=singular, position=p, jacobian=J, kind=kind, grid_shape=tuple(grid_shape))


# --------------------------------------------------------------------------------------------
# output: PNG and CSV / NPZ
# --------------------------------------------------------------------------------------------

def write_map(result: StiffnessMap, path_png=None, path_npz=None, measure: str = "log_condition") -> None:
    """Write a stiffness map: a PNG of the workspace coloured by ``measure`` (matplotlib, headless) and the
    values as NPZ (or CSV when the path ends with ``.csv``).

    The PNG has two panels: the joint space (first two joints; a pcolormesh when ``thetas`` was a grid)
    and the fingertip workspace (x, y of the assembled points). Unassembled points are grey crosses.
    """
    values = result.measure(measure)
    if path_png is not None:
        try:
            from matplotlib.figure import Figure
        except ImportError:
            raise PingraspError("writing a PNG needs matplotlib (pip install matplotlib)") from None
        fig = Figure(figsize=(11, 4.5), constrained_layout=True)
        ax1, ax2 = fig.subplots(1, 2)
        th = np.degrees(result.thetas) if result.thetas.shape[1] >= 2 else None
        ok = result.assembled & np.isfinite(values)
        vmin, vmax = (np.nanmin(values[ok]), np.nanmax(values[ok])) if ok.any() else (0.0, 1.0)
        if th is not None:
            if len(result.grid_shape) == 2 and result.thetas.shape[1] == 2:
                a = th[:, 0].reshape(result.grid_shape)
                b = th[:, 1].reshape(result.grid_shape)
                im = ax1.pcolormesh(a, b, np.where(ok, values, np.nan).reshape(result.grid_shape), shading="auto",
                                    vmin=vmin, vmax=vmax, cmap="viridis")
            else:
                im = ax1.scatter(th[ok, 0], th[ok, 1], c=values[ok], s=8, vmin=vmin, vmax=vmax, cmap="viridis")
            ax1.plot(th[~result.assembled, 0], th[~result.assembled, 1], "x", color="0.6", ms=3,
                     label="not assembled")
            ax1.set_xlabel(f"{result.joint_names[0]} (deg)")
            ax1.set_ylabel(f"{result.joint_names[1]} (deg)")
            ax1.set_title("joint space")
            fig.colorbar(im, ax=ax1, label=measure)
        sc = ax2.scatter(result.position[ok, 0], result.position[ok, 1], c=values[ok], s=8, vmin=vmin, vmax=vmax,
                         cmap="viridis")
        ax2.set_aspect("equal")
        ax2.set_xlabel("x (m)")
        ax2.set_ylabel("y (m)")
        ax2.set_title(f"fingertip workspace, K_p ({result.kind})")
        fig.colorbar(sc, ax=ax2, label=measure)
        fig.savefig(str(path_png), dpi=110)
    if path_npz is not None:
        path_npz = Path(path_npz)
        if path_npz.suffix.lower() == ".csv":
            n = result.eigenvalues.shape[1]
            with open(path_npz, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(list(result.joint_names) + ["assembled", "x", "y", "z"]
                           + [f"eig{k}" for k in range(n)] + ["condition", measure])
                for i in range(result.thetas.shape[0]):
                    w.writerow([*map(repr, result.thetas[i].tolist()), int(result.assembled[i]),
                                *map(repr, result.position[i].tolist()), *map(repr, result.eigenvalues[i].tolist()),
                                repr(float(result.condition[i])), repr(float(values[i]))])
        else:
            np.savez_compressed(path_npz, thetas=result.thetas, joint_names=np.array(result.joint_names),
                                K_p=result.K_p, eigenvalues=result.eigenvalues, condition=result.condition,
                                assembled=result.assembled, singular=result.singular, position=result.position,
                                grid_shape=np.array(result.grid_shape), kind=result.kind, measure=measure,
                                values=values)


# --------------------------------------------------------------------------------------------
# command line: `pingrasp map`
# --------------------------------------------------------------------------------------------

def _range(text: str) -> tuple[float, float, int]:
    try:
        parts = [float(x) for x in text.split(":")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START:STOP[:COUNT] in degrees, got {text!r}") from None
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f"expected START:STOP[:COUNT] in degrees, got {text!r}")
    if len(parts) == 3 and (parts[2] != int(parts[2]) or parts[2] < 2):
        raise argparse.ArgumentTypeError(f"the COUNT of --range {text!r} must be a whole number >= 2")
    return parts[0], parts[1], int(parts[2]) if len(parts) == 3 else 0


MAP_HELP = "stiffness map of a finger's workspace (PNG + NPZ/CSV)"


def map_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``pingrasp map`` to a parser; the handler is :func:`map_command`."""
    p.description = ("K_p over a grid of the finger's joints (default: the joint limits; the five-bar's are the "
                     "A.8 work space), coloured by a measure.")
    p.add_argument("--hand", default="five_bar", help="bundled / example-robot-data hand name or URDF path")
    p.add_argument("--finger", default=None, help="finger name (default: the hand's first finger)")
    p.add_argument("--range", dest="ranges", action="append", type=_range, default=None, metavar="START:STOP[:N]",
                   help="joint range in degrees, once per finger joint in order (default: the joint limits)")
    p.add_argument("--grid", type=int, default=100, help="points per joint (default 100)")
    p.add_argument("--stiffness", default=None,
                   help="comma-separated diagonal K_θ in N·m/rad (default: 1 per joint)")
    p.add_argument("--kind", default="point", choices=["frictionless", "point", "soft", "complete"])
    p.add_argument("--measure", default="log_condition", choices=list(MAP_MEASURES))
    p.add_argument("--png", default="stiffness_map.png", help="output PNG (default stiffness_map.png)")
    p.add_argument("--npz", default=None, help="output values, .npz or .csv (default: next to the PNG, .npz)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")


def add_map_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``pingrasp map`` on an argparse sub-parser collection; the handler is :func:`map_command`."""
    p = subparsers.add_parser("map", help=MAP_HELP)
    map_arguments(p)
    p.set_defaults(func=map_command)
    return p


def map_command(args) -> int:
    """Run ``pingrasp map``: compute the map, write the PNG and the values, print a summary. Returns 0.

    Raises PingraspError (one-line messages) on bad input; the CLI turns them into exit code 2."""
    import json

    name = args.hand
    hand = Hand.from_urdf(name) if str(name).endswith(".urdf") else Hand.load(name)
    finger = args.finger or hand.finger_names[0]
    joints = hand.joint_names(finger)
    m = len(joints)
    model = hand.model
    if args.ranges is not None and len(args.ranges) != m:
        raise InvalidGraspError(f"give --range once per joint of finger {finger!r} ({', '.join(joints)}); "
                                f"got {len(args.ranges)}")
    if args.grid < 2:
        raise InvalidGraspError(f"--grid must be at least 2, got {args.grid}")
    axes = []
    for k, j in enumerate(joints):
        if args.ranges is not None:
            a, b, cnt = args.ranges[k]
            axes.append(np.radians(np.linspace(a, b, cnt or args.grid)))
        else:
            iq = model.joints[model.getJointId(j)].idx_q
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            if not (np.isfinite(lo) and np.isfinite(hi)) or lo >= hi:
                raise InvalidGraspError(f"joint {j!r} has no finite limits; give --range for it")
            axes.append(np.linspace(lo, hi, args.grid))
    grids = np.meshgrid(*axes, indexing="ij")
    thetas = np.stack(grids, axis=-1)
    if args.stiffness is None:
        K = np.ones(m)
    else:
        try:
            K = np.array([float(x) for x in args.stiffness.split(",")])
        except ValueError:
            raise InvalidGraspError(f"--stiffness must be comma-separated numbers, got {args.stiffness!r}") from None
    npz = args.npz or str(Path(args.png).with_suffix(".npz"))
    if Path(npz).suffix.lower() not in (".npz", ".csv"):
        raise InvalidGraspError(f"--npz must name a .npz or .csv file, got {npz!r}")
    from matplotlib.figure import Figure
    formats = Figure().canvas.get_supported_filetypes()
    if Path(args.png).suffix.lower().lstrip(".") not in formats:
        raise InvalidGraspError(f"--png must name an image file ({', '.join(sorted(formats))}), got {args.png!r}")
    result = stiffness_map(hand, finger, thetas, K, kind=args.kind)
    write_map(result, args.png, npz, args.measure)
    vals = result.measure(args.measure)
    ok = result.assembled & np.isfinite(vals)
    summary = {"hand": hand.name, "finger": finger, "joint_names": list(joints), "points": int(vals.size),
               "assembled": int(result.assembled.sum()), "singular": int(result.singular.sum()),
               "measure": args.measure, "min": float(np.min(vals[ok])) if ok.any() else None,
               "max": float(np.max(vals[ok])) if ok.any() else None, "png": str(args.png), "values": npz}
    if getattr(args, "json", False):
        print(json.dumps(summary))
    else:
        print(f"{hand.name} finger {finger}: {summary['points']} configurations, {summary['assembled']} assembled, "
              f"{summary['singular']} singular; {args.measure} in [{summary['min']:.4g}, {summary['max']:.4g}]"
              if ok.any() else
              f"{hand.name} finger {finger}: {summary['points']} configurations, {summary['assembled']} assembled; "
              f"{args.measure} is not finite anywhere" + (
                  f" (a {args.kind} contact transmits more components than the finger's {m} joints can move)"
                  if result.assembled.any() else ""))
        print(f"wrote {args.png} and {npz}")
    return 0


def _main(argv: Sequence[str] | None = None) -> int:  # pragma: no cover - stand-alone use before CLI wiring
    parser = argparse.ArgumentParser(prog="pingrasp")
    sub = parser.add_subparsers(dest="command", required=True)
    add_map_parser(sub)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except PingraspError as exc:
        print(f"pingrasp: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main())
