"""The results of the synthesis: :class:`SynthesisResult` (and how it is assembled) and :class:`ClosedFormResult`.

Examples
--------
>>> import pingrasp as pg
>>> from pingrasp.synthesis import generic_grasp
>>> g = generic_grasp("soft", 2, compliance=0.01)
>>> r = pg.synthesize(g, pg.grasp_stiffness(g).K_e, coupling="intra")
>>> r.status, bool(r.relative_residual <= 1e-6), r.message.startswith("target reproduced")
('exact', True, True)
>>> r.K_theta.flags.writeable, r == r, sorted(r.as_dict())[:3]
(False, True, ['K_desired', 'K_e', 'K_theta'])
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..results import Result
from ..spatial import PLANAR_TWIST_ROWS
from .objective import Evaluation, Objective
from .tolerances import ReportTolerances

__all__ = ["SynthesisResult", "ClosedFormResult", "SolveCounts", "build_synthesis_result", "closest_message"]


@dataclass(frozen=True, eq=False)
class SynthesisResult(Result):
    """Result of :func:`pingrasp.synthesize` (SPEC §4).

    Attributes
    ----------
    K_theta : ndarray (m, m)
        Joint stiffness over ``joint_names``; symmetric, in the coupling pattern, λ_min ≥ pd_margin.
    K_e : ndarray (6, 6) (planar (3, 3))
        Achieved exact grasp stiffness (unscaled, B coordinates), K_J included.
    K_desired : ndarray
        The target (unscaled).
    status : str
        ``"exact"`` (relative residual ≤ 1e-6), ``"closest"`` (the best admissible K_θ; ``message`` says
        what could not be met) or ``"infeasible"`` (no admissible K_θ keeps the grasp stable).
    residual : ndarray
        K_e − K_desired per entry (unscaled).
    relative_residual : float
        ‖W ⊙ S (K_e − K_d) Sᵀ‖_F / ‖W ⊙ S K_d Sᵀ‖_F (the numerator alone when the weighted target is zero).
    min_eigenvalue : float
        λ_min(K_θ).
    iterations : int
        Gauss–Newton (outer) iterations, polish and tie-break included (rigid square grasps, solved as an SDP:
        interior-point iterations plus cut QPs).
    qp_solves, cuts, qp_iterations : int
        QPs solved, PD cutting planes added, proxsuite iterations in total (SDP case: interior-point solves and
        iterations included).
    objective : float
        F(K_θ) = fit + rho ‖K_θ‖_F² at the returned K_θ (scaled and weighted).
    fit : float
        ‖W ⊙ S (K_e − K_d) Sᵀ‖_F².
    rho : float
        The absolute regularisation weight used (``regularization`` × the mean curvature of the fit term
        at the start point).
    uncontrollable_directions : ndarray (k, d, d)
        Orthonormal (Frobenius) basis of the symmetric matrices, in the scaled coordinates S K Sᵀ, that no
        change of K_θ within the coupling pattern can produce at the solution (left null space of the
        linearised map ΔK_θ ↦ S Yᵀ ΔK_θ Y Sᵀ).
    uncontrollable_fraction : float
        Share of the scaled target's norm lying in those directions relative to the achieved K_e
        (‖P_null (S (K_d − K_e) Sᵀ)‖ / ‖S K_d Sᵀ‖).
    fixed_motions : ndarray (d, k)
        Object twists (B coordinates, columns orthonormal) that the joints cannot follow: D δx lies in the
        left null space of B = H J_θ, the null space of Ω (eqs. 3.47–3.48, A.9). Along them the stiffness is
        set by the contacts (zero if not transmitted) and the structural compliance alone.
    pd_active, bounds_active : bool
        Whether λ_min(K_θ) or a diagonal bound is at its limit.
    message : str
        One line: what was achieved and what could not be met.
    coupling_mask : ndarray (m, m) bool
    joint_names : tuple of str
    time : float
        Wall time in seconds.
    """

    K_theta: np.ndarray
    K_e: np.ndarray
    K_desired: np.ndarray
    status: str
    residual: np.ndarray
    relative_residual: float
    min_eigenvalue: float
    iterations: int
    qp_solves: int
    cuts: int
    qp_iterations: int
    objective: float
    fit: float
    rho: float
    uncontrollable_directions: np.ndarray
    uncontrollable_fraction: float
    fixed_motions: np.ndarray
    pd_active: bool
    bounds_active: bool
    message: str
    coupling_mask: np.ndarray
    joint_names: tuple
    time: float = 0.0


@dataclass(frozen=True, eq=False)
class ClosedFormResult(Result):
    """Result of :func:`~pingrasp.synthesis.closed_form_synthesis` (the thesis's route, eqs. 3.49/3.53/3.56/A.8).

    Attributes
    ----------
    K_p : ndarray (n, n)
        Minimum-norm transmitted contact stiffness (eq. 3.53 restricted to the transmitted rows, so that it
        satisfies the contact constraints of §3.5.1 by construction).
    K_b : ndarray
        The servo/structural target K_b = K_e^d − K_J (eq. 3.35 backwards), K_J taken at the grasp's K_θ.
    K_theta : ndarray (m, m)
        Symmetric joint stiffness from eq. 3.56 (or A.8); generally full (the closed form has no coupling
        pattern) and possibly indefinite.
    positive_definite : bool
        Whether K_theta is positive definite (if not, it is not a valid servo setting: eq. 3.46).
    K_e : ndarray or None
        Forward K_e of K_theta when it is positive definite and the grasp is well posed.
    relative_residual : float or None
    method : str
    status : str
        ``"exact"`` (positive definite, and its forward K_e reproduces the target to 1e-6), ``"inexact"``
        (positive definite, but the forward K_e misses the target: K_J depends on K_θ, or the target is not
        reachable), ``"indefinite"`` (not a valid servo setting, eq. 3.46) or ``"ill_posed"`` (positive
        definite, but the forward problem is singular or not a stable minimum there).
    message : str
    """

    K_p: np.ndarray
    K_b: np.ndarray
    K_theta: np.ndarray
    positive_definite: bool
    K_e: np.ndarray | None
    relative_residual: float | None
    method: str
    status: str
    message: str


@dataclass(frozen=True)
class SolveCounts:
    """The solver counters a :class:`SynthesisResult` reports: QPs (or interior-point solves) in all, PD cuts
    added, and the solvers' iterations in all."""

    qp_solves: int = 0
    cuts: int = 0
    qp_iterations: int = 0


def _uncontrollable(ob: Objective, A: np.ndarray, K_e: np.ndarray, have_ev: bool, tol: ReportTolerances):
    """(directions, fraction): the left null space of the unweighted linearised map, and the target's share in it."""
    d = ob.d
    off = ob.pa != ob.pb
    A_s = A / np.where(ob.w > 0, ob.w, 1.0)[:, None] * np.where(ob.pa == ob.pb, 1.0, np.sqrt(2.0))[:, None]
    U, sv, _ = np.linalg.svd(A_s, full_matrices=True)
    rank = int(np.sum(sv > tol.controllable_rank * max(sv.max() if sv.size else 0.0, 1e-300)))
    null = U[:, rank:]
    u = null.T.copy()
    u[:, off] /= np.sqrt(2.0)
    dirs = np.zeros((null.shape[1], d, d))
    dirs[:, ob.pa, ob.pb] = u
    dirs[:, ob.pb, ob.pa] = u
    tn = np.linalg.norm(ob.S @ ob.K_d @ ob.S.T)
    if not have_ev or tn <= 0:
        return dirs, 0.0
    dev = (ob.S @ (ob.K_d - K_e) @ ob.S.T)[ob.pa, ob.pb] * np.where(off, np.sqrt(2.0), 1.0)
    return dirs, float(np.linalg.norm(null.T @ dev) / tn)


def _fixed_motions(ob: Objective, tol: ReportTolerances) -> np.ndarray:
    """Null space of Bᵀ D (eqs. 3.47–3.48, A.9): object twists the joints cannot follow."""
    terms = ob.terms
    Dm = terms.D[:, PLANAR_TWIST_ROWS] if ob.planar else terms.D
    _, s2, Vt = np.linalg.svd(terms.B.T @ Dm)
    tol2 = tol.fixed_motion_rank * max(np.linalg.norm(terms.B) * np.linalg.norm(Dm), 1e-300)
    return Vt[int(np.sum(s2 > tol2)):].T


def build_synthesis_result(grasp, spec, K: np.ndarray, ev: Evaluation | None, status: str, iterations: int,
                           counts: SolveCounts, rho: float, t_start: float, message: str | None,
                           deadline: float | None = None) -> SynthesisResult:
    """Assemble the :class:`SynthesisResult` of K_θ = K (``spec``: the run's :class:`SynthesisSpec`; ``counts``:
    its solver counters; ``message`` None: written from the status and what is active; ``deadline``: the
    run's end by ``time_limit`` (perf_counter), to say when a result that is not exact was cut short)."""
    ob, p, lo, hi, eps, tol = spec.objective, spec.entries, spec.lo, spec.hi, spec.eps, spec.tol.report
    d = ob.d
    if ev is None:
        ev = ob.evaluate(K)
    if ev is not None:
        K_e, A, fit = ev.K_e, ob.jacobian(ev.joint_motion, p), ev.fit
    else:
        K_e, A, fit = np.full((d, d), np.nan), np.zeros((ob.target.size, p.n)), np.inf
    lam = float(np.linalg.eigvalsh(K)[0])
    dirs, frac = _uncontrollable(ob, A, K_e, ev is not None, tol)
    diagK = K.diagonal()
    at_lo = (np.isfinite(lo) & (lo > 0)
             & (diagK <= np.where(np.isfinite(lo), lo, 0.0) * (1 + tol.bound_active_rel) + tol.bound_active_abs))
    at_hi = (np.isfinite(hi)
             & (diagK >= np.where(np.isfinite(hi), hi, 0.0) * (1 - tol.bound_active_rel) - tol.bound_active_abs))
    bounds_active = bool(np.any(at_lo) or np.any(at_hi))
    pd_active = bool(lam <= eps * (1 + tol.pd_active_rel) + tol.pd_active_abs * max(np.abs(diagK).max(), 1e-300))
    rel = float(np.sqrt(fit / ob.target_norm2)) if ob.target_norm2 > 0 else float(np.sqrt(fit))
    if message is None:
        message = closest_message(status, rel, frac, pd_active, bounds_active, spec.mask, ob, K_e, eps, tol)
        if status != "exact" and deadline is not None and time.perf_counter() >= deadline:
            message = (f"stopped by time_limit after {int(iterations)} iterations: the best K_theta found so far, "
                       f"not necessarily the closest ({message})")
    return SynthesisResult(
        K_theta=K, K_e=K_e, K_desired=ob.K_d.copy(), status=status, residual=K_e - ob.K_d, relative_residual=rel,
        min_eigenvalue=lam, iterations=int(iterations), qp_solves=int(counts.qp_solves), cuts=int(counts.cuts),
        qp_iterations=int(counts.qp_iterations),
        objective=fit + rho * float(np.sum(K * K)), fit=fit, rho=float(rho), uncontrollable_directions=dirs,
        uncontrollable_fraction=frac, fixed_motions=_fixed_motions(ob, tol), pd_active=pd_active,
        bounds_active=bounds_active, message=message, coupling_mask=spec.mask.copy(),
        joint_names=tuple(grasp.joint_names), time=time.perf_counter() - t_start)


def closest_message(status: str, rel: float, frac: float, pd_active: bool, bounds_active: bool, mask: np.ndarray,
                    ob: Objective, K_e: np.ndarray, eps: float, tol: ReportTolerances) -> str:
    """One line: what was achieved and, for a closest result, what could not be met and why."""
    if status == "exact":
        return f"target reproduced (relative residual {rel:.2g})"
    reasons = []
    if frac > tol.uncontrollable_share:
        kind = "diagonal" if mask.sum() == mask.shape[0] else ("full" if mask.all() else "restricted")
        reasons.append(f"{100 * frac:.3g}% of the target lies in directions the joints cannot set with {kind} coupling "
                       "(contact/joint constraints, eqs. 3.47-3.48; see uncontrollable_directions)")
    Kd_ev = np.linalg.eigvalsh(ob.S @ ob.K_d @ ob.S.T)
    if Kd_ev[0] < -tol.indefinite * max(abs(Kd_ev[-1]), 1e-300):
        reasons.append("the target is indefinite, which a positive definite K_theta cannot give without geometric "
                       "softening (Appendix A.5)")
    if pd_active:
        reasons.append(f"positive definiteness is active (lambda_min(K_theta) = pd_margin {eps:.3g})")
    if bounds_active:
        reasons.append("a servo stiffness bound is active")
    if not reasons:
        reasons.append("the achievable set does not contain the target")
    S = ob.S
    dev = np.abs(S @ (K_e - ob.K_d) @ S.T)
    i, j = np.unravel_index(np.argmax(dev), dev.shape)
    return (f"closest admissible K_e: relative residual {rel:.3g}, largest miss at entry [{i},{j}]; "
            + "; ".join(reasons))
