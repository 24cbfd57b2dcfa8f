"""The least-effort tie-break: among the exact fits of an achievable target, the K_θ of least ‖K_θ‖_F² (SPEC §4).

The regularisation ρ‖K_θ‖² of the synthesis objective is a tie-break: it must not stop an achievable target
from being reproduced, so instead of minimising fit + ρ‖K_θ‖² (whose optimum misses the target by O(ρ)),
an exact fit is moved along the manifold of exact fits to the least effort,

    min ‖K_θ‖_F²  s.t.  r(K_θ) = 0 (on what the joints control),  λ_min(K_θ) ≥ ε,  bounds,  pattern,

by a sequential QP (``docs/synthesis.md``).

Examples
--------
>>> A = np.array([[1.0, 1.0]])
>>> min_norm_step(A, np.array([2.0]))                     # the minimum-norm solution of δ₀ + δ₁ = 2
array([1., 1.])
"""

from __future__ import annotations

import logging
import time

import numpy as np
import scipy.linalg

from .subproblem import CutQP
from .objective import Evaluation
from .problem import SynthesisProblem
from .tolerances import TOLERANCES, LeastEffortTolerances

__all__ = ["min_norm_step", "LeastEffort"]

logger = logging.getLogger(__name__)

_dposv = scipy.linalg.lapack.dposv       # Cholesky solve without scipy's wrapper checks (small systems)


def min_norm_step(A: np.ndarray, r: np.ndarray, tol: LeastEffortTolerances = TOLERANCES.least_effort) -> np.ndarray:
    """δ ≈ A⁺ r, the minimum-norm Gauss–Newton step, as Aᵀ (A Aᵀ + τ I)⁻¹ r (a small Cholesky solve instead of an
    SVD; τ = 1e-12 of the mean diagonal only regularises the rank-deficient cases, where r lies in the range)."""
    G = A @ A.T
    G[np.diag_indices_from(G)] += tol.min_norm_damping * max(float(np.trace(G)) / G.shape[0], 1e-300)
    _, y, info = _dposv(G, r)
    if info != 0:
        return np.linalg.lstsq(A, r, rcond=tol.min_norm_rcond)[0]
    return A.T @ y


class LeastEffort:
    """Sequential QP on the exact-fit manifold, from an exact fit.

    Each step solves min Σ fro z² + ½ δzᵀ H_λ δz  s.t.  V_rᵀ δz = V_rᵀ δz_GN (the fit's linearisation on the range
    of A, rows orthonormal), the PD cuts and the bounds, where H_λ = Σ λ_k ∇²r_k is the curvature of the fit
    manifold weighted by the least-squares multipliers λ of the current point (exact Newton–Lagrange steps,
    quadratic convergence; dropped where it makes the reduced Hessian indefinite). The step is then pulled back
    onto the manifold by minimum-norm Gauss–Newton steps (:meth:`project`) and kept only if the fit stays within
    ``fit_tol``, K_θ admissible and the effort lower. Affine maps (rigid square grasps) need one QP.

    Parameters
    ----------
    problem : SynthesisProblem
    qp : CutQP
    fit_tol : float
        Relative fit the points must keep (``tol.effort_fit``, 1e-7).
    """

    def __init__(self, problem: SynthesisProblem, qp: CutQP, fit_tol: float):
        self.pb = problem
        self.qp = qp
        self.tol = problem.tol.least_effort
        self.fit_tol = fit_tol
        ob = problem.objective
        self.F_s = ob.target_norm2 if ob.target_norm2 > 0 else 1.0
        p = problem.entries
        self.lo_d = problem.lb[p.dpos] * problem.kappa      # bounds on diag(K_θ), K_θ units
        self.hi_d = problem.ub[p.dpos] * problem.kappa

    def fit_ok(self, ev: Evaluation) -> bool:
        return ev.fit <= self.fit_tol ** 2 * self.F_s

    def project(self, x1: np.ndarray) -> tuple[np.ndarray, Evaluation] | tuple[None, None]:
        """Back onto the admissible exact fits: the PD margin by eigenvalue clipping restricted to the pattern
        (plus a diagonal shift for what the restriction lost; second order in the step on a curved face), the
        fit by minimum-norm Gauss–Newton; (None, None) if it fails."""
        pb, p, qp, tol, kappa = self.pb, self.pb.entries, self.qp, self.tol, self.pb.kappa
        eye = np.where(p.diag, 1.0, 0.0)
        # the QP meets the box only to proxsuite's tolerance (1e-10 in z), beyond the 1e-12 test below
        x1 = x1.copy()
        x1[p.dpos] = np.clip(x1[p.dpos], self.lo_d, self.hi_d)
        for _ in range(tol.projection_steps):
            lam, V = np.linalg.eigh(p.unvech(x1))
            if lam[0] < qp.eps:
                # the nearest K_θ ⪰ ε I (eigenvalue clipping), restricted to the pattern, then a diagonal shift
                # for what the restriction lost (none for full coupling)
                x1 = x1 + p.vech((V * np.maximum(qp.eps_c - lam, 0.0)) @ V.T)
                l2 = np.linalg.eigvalsh(p.unvech(x1))[0]
                if l2 < qp.eps_c:
                    x1 = x1 + (qp.eps_c - l2) * eye
            if ((x1[p.dpos] < self.lo_d - tol.bound_slack * kappa).any()
                    or (x1[p.dpos] > self.hi_d + tol.bound_slack * kappa).any()):
                return None, None
            ev1 = pb.objective.evaluate(p.unvech(x1))
            if ev1 is None or not ev1.well_posed:
                return None, None
            if self.fit_ok(ev1):                 # (λ_min ≥ ε holds here, clipped if needed)
                return x1, ev1
            # diagonal entries that sit on a bound stay there in the restoration step
            Ar = pb.objective.jacobian(ev1.joint_motion, p)
            at_b = np.zeros(p.n, bool)
            dd = x1[p.dpos]
            at_b[p.dpos] = (dd <= self.lo_d + tol.at_bound * kappa) | (dd >= self.hi_d - tol.at_bound * kappa)
            Ar[:, at_b] = 0.0
            x1 = x1 - min_norm_step(Ar, ev1.residual, tol)
        return None, None

    def _step(self, x: np.ndarray, ev: Evaluation):
        """The SQP subproblem at x: (z, z0, Hq, feasible), or None when the fit fixes K_θ or the QP fails."""
        pb, p, kappa, tol = self.pb, self.pb.entries, self.pb.kappa, self.tol
        z0 = x / kappa
        Az = pb.objective.jacobian(ev.joint_motion, p) * kappa
        U, sv, Vt = np.linalg.svd(Az, full_matrices=False)
        rank = int(np.sum(sv > tol.rank * sv[0])) if sv.size and sv[0] > 0 else 0
        if rank == p.n:
            return None                                 # the fit fixes K_θ: nothing to trade
        Hq = np.diag(2.0 * p.fro)
        if not pb.linear_map:
            lam = -(U[:, :rank] @ ((Vt[:rank] @ (2.0 * p.fro * z0)) / sv[:rank]))   # Aᵀλ = −∇E (least squares)
            H2 = pb.objective.second_order(p.unvech(x), ev, p, weights=lam) * kappa ** 2
            N = Vt[rank:].T
            try:
                np.linalg.cholesky(N.T @ (Hq + H2) @ N)
                Hq = Hq + H2
            except np.linalg.LinAlgError:
                pass
        Hpd = self.qp.pool.curvature(p.unvech(x))
        if Hpd is not None:
            Hq = Hq + Hpd
        gq = -(Hq - np.diag(2.0 * p.fro)) @ z0
        E = Vt[:rank]
        e = E @ z0 - (U[:, :rank].T @ ev.residual) / sv[:rank]
        z, feasible = self.qp.solve(Hq, gq, pb.lb, pb.ub, z0, E, e, max_rounds=pb.tol.qp.effort_rounds)
        if z is None:
            return None
        return z, z0, Hq, feasible

    def run(self, x: np.ndarray, ev: Evaluation, max_iter: int):
        """Iterate from the exact fit (x, ev); returns (x, ev, iterations)."""
        pb, p, kappa, tol = self.pb, self.pb.entries, self.pb.kappa, self.tol
        n_it = 0
        E0 = p.effort(x)
        for _ in range(max_iter):
            if time.perf_counter() > self.qp.deadline:
                break
            n_it += 1
            step = self._step(x, ev)
            if step is None:
                break
            z, z0, Hq, feasible = step
            dz = z - z0
            pred = -(2.0 * float((p.fro * z0 * dz).sum()) + 0.5 * float(dz @ Hq @ dz)) * kappa ** 2
            if pred <= tol.predicted * E0 and self.fit_ok(ev):
                break                                   # converged: the model promises no useful decrease
            x1, ev1 = self._backtrack(x, ev, z, z0)
            if logger.isEnabledFor(logging.DEBUG):
                logger.debug("effort it: accepted=%s E=%s feas=%s cuts=%d pred=%.3g", ev1 is not None,
                             p.effort(x1) if ev1 is not None else None, feasible, len(self.qp.pool), pred)
            if ev1 is None:
                break
            E_old = p.effort(x)
            x, ev = x1, ev1
            actual = E_old - p.effort(x)
            # stop when converged, or in the Newton regime (the model predicted the decrease to 10 %: the next
            # decrease would be of the order of this one squared)
            if (pb.linear_map or actual <= tol.converged * E0
                    or (actual <= tol.newton_decrease * E0 and abs(actual / pred - 1.0) < tol.newton_prediction)):
                break
            # or when the decrease is small and the model no longer predicts it (backtracked steps on a curved face
            # of a large pattern: each further iteration buys < 1e-4 of the effort at the price of the first ones)
            if actual <= tol.newton_decrease * E0 and actual < tol.slow_share * pred:
                break
        return x, ev, n_it

    def _backtrack(self, x, ev, z, z0):
        """Halve the step toward z0 until its projection lowers the effort (or restores a lost fit)."""
        p, kappa = self.pb.entries, self.pb.kappa
        for k in range(self.tol.backtracks):
            if k and time.perf_counter() > self.qp.deadline:
                break
            x1, ev1 = self.project(z * kappa)
            if ev1 is not None and (p.effort(x1) < p.effort(x) or not self.fit_ok(ev)):
                return x1, ev1
            z = 0.5 * (z + z0)
        return None, None
