"""Trust-region (Gauss–)Newton on the synthesis objective, each step a QP with PD cuts (thesis §3.5, SPEC §3).

At a fixed configuration the exact K_e satisfies dK_e = Yᵀ ΔK_θ Y, so r(x + δ) ≈ r(x) + A δ with A the Jacobian
of :class:`~pingrasp.synthesis.objective.Objective`. Each iteration minimises the model
½‖A δ + r‖² + ½ρ‖x + δ − center‖² (plus the exact second-order term Σ r_k ∇²r_k when that keeps the model
convex, plus the curvature of the active PD face) over the box, a trust region and the PD cuts
(:class:`~pingrasp.synthesis.cut_qp.CutQP`), with a Levenberg–Marquardt damping and a ratio test. For rigid
square grasps K_e is affine in K_θ and one QP is exact.

Examples
--------
>>> import pingrasp as pg
>>> from pingrasp.synthesis import generic_grasp
>>> from pingrasp.synthesis.subproblem import CutQP
>>> from pingrasp.synthesis.problem import SynthesisProblem, check_synthesis_arguments, start_point
>>> g = generic_grasp("soft", 2, compliance=0.01)
>>> K_d = pg.grasp_stiffness(g, joint_stiffness=2.0 * np.asarray(g.joint_stiffness)).K_e
>>> spec = check_synthesis_arguments(g, K_d, "full", None, None, 0.0, None, None, 10.0)
>>> K0, ev0 = start_point(g, spec)
>>> pb = SynthesisProblem.create(spec, ev0, 0.0, float("inf"))
>>> qp = CutQP(pb.entries, pb.kappa, pb.eps)
>>> x, ev, iterations = TrustRegionFit(pb, qp).run(pb.entries.vech(K0), ev0, 0.0, True, 30, 30, mu0=1e-6)
>>> bool(pb.relative(ev) < 1e-8)                          # 2 K_θ reproduces its K_e
True
"""

from __future__ import annotations

import logging
import time

import numpy as np

from .cut_qp import largest_pd_step
from .subproblem import CutQP
from .objective import Evaluation
from .problem import SynthesisProblem

__all__ = ["TrustRegionFit"]

logger = logging.getLogger(__name__)


class TrustRegionFit:
    """Trust-region (Gauss–)Newton on F = fit + ρ ‖K_θ − K_center‖² over the free entries of K_θ.

    Parameters
    ----------
    problem : SynthesisProblem
    qp : CutQP
        The run's QP subproblem solver (its cut pool persists across calls).
    """

    def __init__(self, problem: SynthesisProblem, qp: CutQP):
        self.pb = problem
        self.qp = qp
        self.tol = problem.tol.trust_region

    def _model(self, x, ev: Evaluation, A, rho, center, mu, shrink, newton_always=False):
        """The QP model at x in z = x/κ, normalised by F_s: (H of the model of F, H of the QP, gradient, g of the
        QP, z0, whether the model is Newton's). The QP adds the PD face's curvature (a Lagrangian term, not part
        of the model of F) and the LM damping μ·curv‖z − z0‖²."""
        pb, p, kappa, F_s = self.pb, self.pb.entries, self.pb.kappa, self.pb.fit_scale
        rho_n = rho * kappa ** 2 / F_s
        An = A * (kappa / np.sqrt(F_s))
        H_gn = An.T @ An
        H_gn[np.diag_indices(p.n)] += rho_n * p.fro
        Hq, newton = H_gn, False
        # the non-Gauss–Newton term is proportional to the residual: skip it near an exact fit and while
        # Gauss–Newton contracts the residual fast (a reachable target)
        if not pb.linear_map and (newton_always or (ev.fit > self.tol.second_order_fit * F_s
                                                    and shrink > self.tol.second_order_shrink)):
            Hn = H_gn + pb.objective.second_order(p.unvech(x), ev, p) * (kappa ** 2 / F_s)
            try:
                np.linalg.cholesky(Hn)
                Hq, newton = Hn, True
            except np.linalg.LinAlgError:
                pass
        z0 = x / kappa
        grad = An.T @ (ev.residual / np.sqrt(F_s)) + rho_n * p.fro * ((x - center) / kappa)
        Hd = Hq.copy()
        Hpd = self.qp.pool.curvature(p.unvech(x))
        if Hpd is not None:
            Hd += Hpd
        Hd[np.diag_indices(p.n)] += mu * pb.curvature * kappa ** 2 / F_s * p.fro
        return Hq, Hd, grad, grad - Hd @ z0, z0, newton

    def _trial(self, x, z, feasible):
        """The trial point for a QP solution z: z itself, or the largest PD step toward it."""
        x_new = z * self.pb.kappa
        if not feasible:
            p = self.pb.entries
            t = largest_pd_step(p.unvech(x), p.unvech(x_new), self.pb.eps, self.pb.tol.qp.pd_bisection_steps)
            x_new = x + t * (x_new - x)
        return x_new

    def run(self, x: np.ndarray, ev: Evaluation, rho: float, proximal: bool, max_iter: int, cut_rounds: int,
            delta0: float = np.inf, mu0: float | None = None, stop_rel: float | None = None, stall: bool = False,
            newton_always: bool = False):
        """Iterate from (x, ev); returns (x, ev, iterations).

        ``proximal``: the regularisation damps toward the current point (a polish) instead of toward 0.
        ``cut_rounds``: cut rounds per QP. ``stop_rel``: stop (ρ = 0 only) at this relative residual (default
        ``tol.fit_stop``). ``stall``: stop when two accepted steps in a row less than halve the fit while still
        1 % away (block patterns hand over to the face refinement). The model Hessian is the exact one,
        AᵀA + Σ r_k ∇²r_k + ρ, when it is positive definite, else the Gauss–Newton AᵀA + ρ; the exact one is skipped
        near an exact fit and while Gauss–Newton converges fast, unless ``newton_always``.
        """
        pb, tr, qp, p = self.pb, self.tol, self.qp, self.pb.entries
        F_s = pb.fit_scale
        stop_rel = pb.tol.fit_stop if stop_rel is None else stop_rel
        delta = delta0
        mu = tr.mu0 if mu0 is None else mu0    # LM damping μ·curv‖z − x‖², relative to the fit's mean curvature
        it = 0
        A = pb.objective.jacobian(ev.joint_motion, p)
        zero = np.zeros(p.n)
        shrink = 0.0        # last accepted fit ratio F_new / F_old: Gauss–Newton alone while it converges fast
        while it < max_iter and time.perf_counter() < qp.deadline:
            it += 1
            center = x if proximal else zero
            Hq, Hd, grad, gq, z0, newton = self._model(x, ev, A, rho, center, mu, shrink, newton_always)
            lb, ub = pb.lb.copy(), pb.ub.copy()
            if np.isfinite(delta):
                lb = np.maximum(lb, z0 - delta)
                ub = np.minimum(ub, z0 + delta)
            z, feasible = qp.solve(Hd, gq, lb, ub, z0, max_rounds=cut_rounds)
            if z is None:
                # proxsuite hit its iteration limit (a degenerate or nearly unbounded QP): a tighter trust region
                delta = tr.qp_failure_shrink * (delta if np.isfinite(delta) else 1.0)
                if delta <= tr.min_radius_qp:
                    break
                continue
            x_new = self._trial(x, z, feasible)
            dz = (x_new - x) / pb.kappa
            step = np.abs(dz).max()
            pred = -F_s * float(2.0 * grad @ dz + dz @ Hq @ dz)     # decrease of the model of F
            m_old = pb.merit(x, ev, rho, center)
            negligible = tr.negligible_scale * F_s + tr.negligible_merit * m_old
            if pred <= negligible or step <= tr.negligible_step:
                if mu <= tr.mu_converged:
                    break
                mu = tr.mu_confirm          # converged at this damping: confirm with (almost) none
                continue
            ev_new = pb.objective.evaluate(p.unvech(x_new))
            if ev_new is None or not ev_new.well_posed:
                delta = tr.reject_shrink * step
                mu = max(tr.reject_mu_factor * mu, tr.reject_mu_floor)
                continue
            actual = m_old - pb.merit(x_new, ev_new, rho, center)
            ratio = actual / pred
            if logger.isEnabledFor(logging.DEBUG):
                logger.debug("it %d F=%.10e pred=%.3e act=%.3e ratio=%.3f delta=%.3g newton=%s feas=%s cuts=%d "
                             "lam=%.4g step=%.3g", it, m_old / F_s, pred / F_s, actual / F_s, ratio, delta, newton,
                             feasible, len(qp.pool), np.linalg.eigvalsh(p.unvech(x_new))[0], step)
            if ratio < tr.ratio_accept:
                delta = tr.reject_shrink * step
                mu = max(tr.reject_mu_factor * mu, tr.reject_mu_floor)
                if delta <= tr.min_radius_step:
                    break
                continue
            if ratio > tr.ratio_good:
                mu = max(mu / tr.mu_down, tr.mu_floor)
            elif ratio < tr.ratio_poor:
                mu = tr.mu_up * mu
            A = pb.objective.jacobian(ev_new.joint_motion, p)
            slow = shrink > tr.stall_shrink
            shrink = ev_new.fit / max(ev.fit, 1e-300)
            x, ev = x_new, ev_new
            if stall and slow and shrink > tr.stall_shrink and ev.fit > tr.stall_fit * F_s:
                break            # two steps in a row less than halved the fit, still 1 % away: unreachable
            if ratio > tr.ratio_expand and np.isfinite(delta) and step >= tr.expand_step_share * delta:
                delta = tr.expand_factor * delta
            if pb.linear_map and not proximal and feasible and not np.isfinite(delta):
                break            # K_e affine in K_θ: the QP just solved is the exact problem
            if actual <= tr.negligible_scale * F_s + tr.negligible_merit * m_old and mu <= tr.mu_converged:
                break
            if rho == 0.0 and ev.fit <= stop_rel ** 2 * F_s:
                break            # the target is reproduced well inside the "exact" tolerance
        return x, ev, it
