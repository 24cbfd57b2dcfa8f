"""Newton refinement of a closest solution in the parametrisation K_θ = L Lᵀ + ε′I (block patterns).

Eigenvector cuts approximate a curved PD face (several eigenvalues of K_θ at ε) by facets, and the cut-QP steps
crawl along the flat valleys of unreachable targets (the fit saturating as K_θ grows, only ρ bounding it). With
K_θ = L Lᵀ + ε′I, L block-lower-triangular in the pattern's blocks and ε′ slightly above ε, every K_θ is
positive definite with margin ε′ by construction and stays in the pattern, and the objective is smooth in the
entries of L: saddle-free Newton steps (|Hessian| plus a Levenberg–Marquardt damping, with a ratio test) follow
both the face and the valleys. At the face L is singular and the tail converges linearly: the iteration stops at
a predicted decrease of 1e-9 of F (``docs/synthesis.md``).

With x = vech(K_θ(v)) quadratic in v = the entries of L, ∇_v F = Dᵀ g and ∇²_v F = Dᵀ H D + 2 (Ĝ ⊗ 1)[same
column of L], where D = ∂x/∂v, g and H the gradient and exact Hessian of F in x
(:meth:`~pingrasp.synthesis.objective.Objective.second_order`) and Ĝ the symmetric matrix of g.

Examples
--------
>>> import pingrasp as pg
>>> from pingrasp.synthesis import generic_grasp
>>> from pingrasp.synthesis.objective import Objective
>>> from pingrasp.synthesis.pattern import FreeEntries, coupling_mask, mask_blocks
>>> g = generic_grasp("soft", 2, compliance=0.01)
>>> mask = coupling_mask(g, "intra")
>>> ob = Objective(g, 0.5 * pg.grasp_stiffness(g).K_e)
>>> fr = FaceRefinement(ob, FreeEntries(mask), mask_blocks(mask), eps=1e-3, rho=0.0, scale=ob.target_norm2)
>>> K = fr.run(np.asarray(g.joint_stiffness), deadline=float("inf"), lo=np.zeros(8), hi=np.full(8, np.inf))
>>> bool(np.linalg.eigvalsh(K)[0] >= 1e-3), bool(np.all(K[~mask] == 0))
(True, True)
>>> bool(ob.evaluate(K).fit < ob.evaluate(np.asarray(g.joint_stiffness)).fit)
True
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np

from .objective import Evaluation, Objective
from .pattern import FreeEntries
from .tolerances import TOLERANCES, FaceRefinementTolerances

__all__ = ["FaceState", "FaceRefinement"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class FaceState:
    """One iterate: L, K_θ = L Lᵀ + ε′I, x = vech(K_θ), its evaluation and F / scale."""

    L: np.ndarray
    K: np.ndarray
    x: np.ndarray
    ev: Evaluation
    F: float


class FaceRefinement:
    """Saddle-free Newton on F = fit + ρ‖K_θ‖² over the entries of L (see the module docstring).

    Parameters
    ----------
    objective : Objective
    p : FreeEntries
        The pattern's free entries (a block-diagonal pattern).
    blocks : list of ndarray
        Its diagonal blocks (:func:`~pingrasp.synthesis.pattern.mask_blocks`).
    eps : float
        PD margin; the iterates keep ε′ = ε (1 + 1e-9).
    rho : float
        Regularisation weight.
    scale : float
        Divides F (F_s of the synthesis): keeps the Hessian ~1 whatever the units.
    tol : FaceRefinementTolerances
    """

    def __init__(self, objective: Objective, p: FreeEntries, blocks, eps: float, rho: float, scale: float,
                 tol: FaceRefinementTolerances = TOLERANCES.face):
        self.ob, self.p, self.rho, self.scale, self.tol = objective, p, rho, scale, tol
        self.eps = eps
        self.eps1 = eps * (1.0 + tol.margin_lift)
        idx = [(b[i], b[j]) for b in blocks for i in range(len(b)) for j in range(i + 1)]
        self.ra = np.array([a for a, _ in idx])          # L[ra, cb] are the variables
        self.cb = np.array([c for _, c in idx])
        I, J, ra = p.I, p.J, self.ra
        self.eqIa, self.eqJa = (I[:, None] == ra[None, :]), (J[:, None] == ra[None, :])
        self.same_col = self.cb[:, None] == self.cb[None, :]
        self.cfac = np.where(p.diag, 1.0, 2.0)

    def state(self, v: np.ndarray) -> FaceState | None:
        """The iterate of the entries v of L, or None if the forward problem is singular or ill-posed there."""
        m = self.p.m
        L = np.zeros((m, m))
        L[self.ra, self.cb] = v
        Kv = L @ L.T + self.eps1 * np.eye(m)
        ev = self.ob.evaluate(Kv)
        if ev is None or not ev.well_posed:
            return None
        x = self.p.vech(Kv)
        return FaceState(L, Kv, x, ev, (ev.fit + self.rho * self.p.effort(x)) / self.scale)

    def derivatives(self, st: FaceState) -> tuple[np.ndarray, np.ndarray]:
        """(∇_v F, ∇²_v F) / scale at an iterate."""
        p, rho, ra, cb = self.p, self.rho, self.ra, self.cb
        I, J, m = p.I, p.J, p.m
        A = self.ob.jacobian(st.ev.joint_motion, p)
        g = (2.0 * A.T @ st.ev.residual + 2.0 * rho * p.fro * st.x) / self.scale
        H = (2.0 * (A.T @ A + self.ob.second_order(st.K, st.ev, p)) + np.diag(2.0 * rho * p.fro)) / self.scale
        D = self.eqIa * st.L[J][:, cb] + st.L[I][:, cb] * self.eqJa
        G = np.zeros((m, m))
        G[I, J] = g / self.cfac
        G[J, I] = g / self.cfac
        Hv = D.T @ H @ D + 2.0 * G[np.ix_(ra, ra)] * self.same_col
        return D.T @ g, 0.5 * (Hv + Hv.T)

    def _start(self, K: np.ndarray) -> FaceState | None:
        """The iterate at K (raised to the margin ε′ if it sits between ε and ε′)."""
        m = self.p.m
        lift = max(self.eps1 - float(np.linalg.eigvalsh(K)[0]), 0.0) + self.tol.start_lift * np.abs(K).max()
        try:
            L0 = np.linalg.cholesky(K + (lift - self.eps1) * np.eye(m))
        except np.linalg.LinAlgError:
            return None
        return self.state(L0[self.ra, self.cb])

    def run(self, K: np.ndarray, deadline: float, lo: np.ndarray, hi: np.ndarray) -> np.ndarray | None:
        """The refined K_θ from K, or None (no admissible start, or the result leaves the margin or the bounds)."""
        tol = self.tol
        if time.perf_counter() > deadline:
            return None
        st = self._start(K)
        if st is None:
            return None
        v = st.L[self.ra, self.cb]
        mu = tol.mu0
        grad, Hv = self.derivatives(st)
        for _ in range(tol.max_iter):
            if time.perf_counter() > deadline:
                break
            if not (np.isfinite(Hv).all() and np.isfinite(grad).all()):
                break
            dscale = max(float(np.mean(np.abs(np.diag(Hv)))), 1e-300)
            # saddle-free Newton: |Hv| (eigenvalues by absolute value) plus the damping μ, so that the negative
            # curvature of the factorisation's saddles near the face is followed downhill instead of damping
            # every direction
            w, Q = np.linalg.eigh(Hv)
            step = -Q @ ((Q.T @ grad) / (np.abs(w) + mu * dscale))
            pred = -float(grad @ step + 0.5 * step @ Hv @ step)
            if pred <= tol.predicted * st.F:        # the tail converges only linearly (L is singular at the face)
                break
            new = self.state(v + step)
            ratio = (st.F - new.F) / pred if new is not None else -1.0
            if ratio < tol.ratio_accept:
                mu = max(tol.reject_factor * mu, tol.mu0)
                if mu > tol.mu_max:
                    break
                continue
            v, st = v + step, new
            if logger.isEnabledFor(logging.DEBUG):
                logger.debug("face newton F=%.12e pred=%.3g ratio=%.3f mu=%.2g lam/eps=%s", st.F, pred, ratio, mu,
                             np.linalg.eigvalsh(st.K)[:3] / self.eps)
            mu = mu / tol.mu_down if ratio > tol.ratio_good else (mu * tol.mu_up if ratio < tol.ratio_poor else mu)
            grad, Hv = self.derivatives(st)
        return self._admissible(st.K, lo, hi)

    def _admissible(self, K: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray | None:
        """K symmetrised and shifted back to ε′ if L Lᵀ rounded below it; None if it leaves ε or the bounds."""
        m = self.p.m
        K1 = 0.5 * (K + K.T)
        l1 = float(np.linalg.eigvalsh(K1)[0])          # L Lᵀ rounds at ~u‖K‖, which can exceed ε' − ε
        if l1 < self.eps1:
            K1 = K1 + (self.eps1 - l1 + self.tol.rounding_ulps * np.finfo(float).eps * np.abs(K1).max()) * np.eye(m)
            if np.linalg.eigvalsh(K1)[0] < self.eps:
                return None
        if (K1.diagonal() < lo).any() or (K1.diagonal() > hi).any():
            return None
        return K1
