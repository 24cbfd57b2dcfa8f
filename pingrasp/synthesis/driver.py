"""The reverse stiffness synthesis (thesis §3.5, SPEC §3): :func:`synthesize` and the run that carries it out.

A run has these phases (``docs/synthesis.md``):

1. **fit**: the fit alone, by trust-region (Gauss–)Newton with PD cuts from the start point; an achievable target
   ends here exact, and the **tie-break** (:class:`~pingrasp.synthesis.least_effort.LeastEffort`) then moves along
   the exact fits to the least effort ‖K_θ‖_F²;
2. **closest** (only if the fit did not reach the target): the full objective fit + ρ‖K_θ‖², by the Newton face
   refinement (:class:`~pingrasp.synthesis.face_refinement.FaceRefinement`) for coupled block patterns, else by
   the trust-region iteration; then a **polish** of the fit alone, kept only if it makes the target exact;
3. the best exact point seen is kept if the closest phase did not end exact, and a closest result whose fit phase
   came within 1e-4 of the target gets the fit once more from the start with Newton's model (**rescue**).

For rigid square grasps (K_e affine in K_θ) with a tie-break, :func:`synthesize` solves the problem as an SDP
instead (:class:`~pingrasp.synthesis.sdp.AffineSynthesis`), and runs the phases above only if that fails.

Examples
--------
>>> import pingrasp as pg
>>> from pingrasp.synthesis import generic_grasp
>>> g = generic_grasp("soft", 2, compliance=0.01)
>>> K = np.diag([2.0, 1.0, 1.5, 1.0, 1.0, 3.0, 1.0, 2.0])
>>> r = synthesize(g, pg.grasp_stiffness(g, joint_stiffness=K).K_e, coupling="none")
>>> r.status, bool(np.allclose(r.K_theta, K, rtol=1e-5))
('exact', True)
"""

from __future__ import annotations

import time

import numpy as np

from ..errors import SingularConfigurationError
from .subproblem import CutQP
from .face_refinement import FaceRefinement
from .gauss_newton import TrustRegionFit
from .least_effort import LeastEffort
from .objective import Evaluation
from .problem import SynthesisProblem, check_iteration_limits, check_synthesis_arguments, start_point
from .result import SolveCounts, SynthesisResult, build_synthesis_result
from .sdp import AffineSynthesis
from .tolerances import TOLERANCES
from ..threads import single_threaded_blas

__all__ = ["SynthesisRun", "synthesize"]


class SynthesisRun:
    """The state of one synthesis run: the problem, the QP solver with its cut pool, the iteration count.

    Parameters
    ----------
    problem : SynthesisProblem
    x0 : ndarray
        Free entries of the start K_θ; ``ev0`` its evaluation.
    max_iter : int
        Iterations of the closest phase's trust-region iteration (the fit phases use fewer).
    effort_rounds : int
        Iterations of the least-effort tie-break (0: none).
    """

    def __init__(self, problem: SynthesisProblem, x0: np.ndarray, ev0: Evaluation, max_iter: int, effort_rounds: int):
        self.pb = problem
        self.tol = problem.tol
        self.qp = CutQP(problem.entries, problem.kappa, problem.eps, problem.deadline, problem.tol.qp)
        self.fit = TrustRegionFit(problem, self.qp)
        self.effort = LeastEffort(problem, self.qp, problem.tol.effort_fit)
        self.start = (x0, ev0)
        self.max_iter = max_iter
        self.effort_rounds = effort_rounds
        self.iterations = 0
        self.tie_break = problem.rho > 0 and effort_rounds > 0
        # with a tie-break the fit stops at 1e-4: the least-effort SQP, whose equality constraints are the
        # linearised fit, finishes it (and the fit resumes if that does not end exact)
        self.fit_stop = self.tol.handover if self.tie_break else self.tol.fit_stop
        # on a PD face the cuts crawl: for block patterns the Newton refinement of the closest phase takes over,
        # so that the fit phase keeps its cut rounds short
        self.fit_rounds = self.tol.qp.block_fit_rounds if problem.face_refinable else self.tol.qp.max_rounds

    def rel(self, ev: Evaluation) -> float:
        return self.pb.relative(ev)

    def newton(self, x, ev, rho, proximal, max_iter, cut_rounds=None, **kw):
        """The trust-region iteration (counted); ``cut_rounds`` default: the full number."""
        rounds = self.tol.qp.max_rounds if cut_rounds is None else cut_rounds
        x, ev, k = self.fit.run(x, ev, rho, proximal, max_iter, rounds, **kw)
        self.iterations += k
        return x, ev

    def least_effort(self, x, ev):
        """The tie-break from an exact fit (counted)."""
        x, ev, k = self.effort.run(x, ev, self.effort_rounds)
        self.iterations += k
        return x, ev

    def fit_phase(self):
        """Phase 1: the fit alone (trust-region Newton damped toward the current K_θ), then the tie-break."""
        pb, tol = self.pb, self.tol
        x, ev = self.start
        face = pb.face_refinable
        n1 = min(self.max_iter, tol.block_fit_iterations if face else tol.fit_iterations)
        fit_kw = dict(mu0=tol.trust_region.mu0_fit, stop_rel=self.fit_stop)
        # (block patterns: the Newton refinement of phase 2 handles unreachable targets better than the cut-QP
        # steps, so the fit phase gives up as soon as it stalls)
        x, ev = self.newton(x, ev, 0.0, not pb.linear_map, n1, self.fit_rounds, stall=face, **fit_kw)
        # a block pattern's short fit phase continues while it still contracts the fit 100× per round (a reachable
        # target far from the start), so that ρ in phase 2 does not stop it short of exact
        f_prev = self.start[1].fit
        while (face and self.iterations < min(self.max_iter, tol.fit_iterations) and self.rel(ev) > self.fit_stop
               and ev.fit < tol.block_continue_contraction * f_prev):
            f_prev = ev.fit
            x, ev = self.newton(x, ev, 0.0, not pb.linear_map, tol.block_fit_iterations, self.fit_rounds, stall=True,
                                **fit_kw)
        if self.tie_break and self.rel(ev) <= tol.handover:
            x1, ev1 = self.least_effort(x, ev)
            if self.rel(ev1) <= tol.effort_fit:
                x, ev = x1, ev1
            else:
                x, ev = self.newton(x, ev, 0.0, True, n1, self.fit_rounds, mu0=tol.trust_region.mu0_fit)
                if self.rel(ev) <= tol.effort_fit:
                    x, ev = self.least_effort(x, ev)
        return x, ev

    def fit_polish(self, x, ev):
        """The fit alone from (x, ev), then (with a tie-break) the least-effort SQP, whose equality constraints
        finish the fit; (x, ev) if the result is exact, else (None, None)."""
        tol = self.tol
        x3, ev3 = self.newton(x, ev, 0.0, True, tol.polish_iterations, mu0=tol.trust_region.mu0_fit,
                              stop_rel=self.fit_stop)
        # the SQP's restoration (undamped minimum-norm Gauss–Newton) converges from farther than these
        # trust-region steps, which alternate on strongly curved fits; worth trying when the fit still
        # shrinks (an unreachable target's residual stalls)
        rel3 = self.rel(ev3)
        if self.tie_break and (rel3 <= tol.handover or (rel3 <= tol.polish_effort_within
                                                        and rel3 <= tol.polish_effort_contraction * self.rel(ev))):
            x4, ev4 = self.least_effort(x3, ev3)
            if self.rel(ev4) <= tol.effort_fit:
                x3, ev3 = x4, ev4
        return (x3, ev3) if self.rel(ev3) <= tol.exact else (None, None)

    def refine_on_face(self, x, ev):
        """Coupled block patterns: Newton in K_θ = L Lᵀ + ε′I (PD by construction, smooth on a curved PD face and
        along the flat valleys of unreachable targets, where the cut-QP steps crawl); the cut-QP iteration if
        the refinement fails (time limit, bounds) or does not improve."""
        pb, p = self.pb, self.pb.entries
        fr = FaceRefinement(pb.objective, p, pb.blocks, pb.eps, pb.rho, pb.fit_scale, self.tol.face)
        K_ref = fr.run(p.unvech(x), pb.deadline, pb.spec.lo, pb.spec.hi)
        if K_ref is not None:
            ev_ref = pb.objective.evaluate(K_ref)
            if (ev_ref is not None and ev_ref.well_posed
                    and pb.merit(p.vech(K_ref), ev_ref, pb.rho) < pb.merit(x, ev, pb.rho)):
                return p.vech(K_ref), ev_ref
        return self.newton(x, ev, pb.rho, False, self.max_iter)

    def closest_phase(self, x, ev, best_exact):
        """Phase 2 (not achievable): minimise the full objective fit + ρ‖K_θ‖² (bounded even when the fit's
        infimum needs an infinite servo stiffness), from the better start in that objective, then the polish."""
        pb, tol = self.pb, self.tol
        x_start, ev_start = self.start
        if not pb.merit(x, ev, pb.rho) <= pb.merit(x_start, ev_start, pb.rho):
            x, ev = x_start, ev_start
        if pb.face_refinable:
            x, ev = self.refine_on_face(x, ev)
        else:
            x, ev = self.newton(x, ev, pb.rho, False, self.max_iter)
        # near the target (or exact already): a fit polish without ρ, kept only if exact (ρ is only a tie-break;
        # an exact fit found here still gets the least-effort tie-break)
        if self.rel(ev) < tol.polish_within:
            x3, ev3 = self.fit_polish(x, ev)
            if x3 is not None:
                x, ev = x3, ev3
        if self.rel(ev) > tol.exact and best_exact is not None:
            x, ev = best_exact
            x3, ev3 = self.fit_polish(x, ev)
            if x3 is not None:
                x, ev = x3, ev3
        return x, ev

    def rescue(self):
        """For a closest result whose fit phase came within 1e-4 of the target: the fit alone again from the start,
        with Newton's model throughout; (x, ev) if that makes the target exact, else None.

        Where the fit's Jacobian is ill-conditioned and K_e(K_θ) curved along its weak directions (the Allegro
        hand with diagonal coupling: singular values down to 1e-6 of the largest), the Gauss–Newton model, which the
        fit uses near the target, crawls (3x in 30 iterations) or ends near a spurious stationary point of the fit
        (relative residual 3e-5, from which Newton makes no progress either), and the closest phase then lets ρ
        pull K_θ along the cheap directions: a reachable target came back 'closest' (issue 13 item 9). Newton's
        model from the start reaches it in ≤ 30 iterations there."""
        tol = self.tol
        x1, ev1 = self.newton(*self.start, 0.0, True, self.max_iter, mu0=tol.trust_region.mu0_fit, newton_always=True)
        if self.rel(ev1) > tol.exact:
            return None
        if self.tie_break:
            x2, ev2 = self.least_effort(x1, ev1)
            if self.rel(ev2) <= tol.effort_fit:
                return x2, ev2
        return x1, ev1

    def run(self):
        """(x, ev, status) of the run."""
        tol, p = self.tol, self.pb.entries
        x, ev = self.fit_phase()
        near_fit = self.rel(ev) <= tol.handover
        # an exact point so far: ρ in phase 2 must not turn it into a 'closest' result
        exact = [c for c in ((x, ev), self.start) if self.rel(c[1]) <= tol.exact]
        best_exact = min(exact, key=lambda c: p.effort(c[0]), default=None)
        if self.rel(ev) > tol.effort_fit:
            x, ev = self.closest_phase(x, ev, best_exact)
        if self.rel(ev) > tol.exact and near_fit:
            rescued = self.rescue()
            if rescued is not None:
                x, ev = rescued
        return x, ev, ("exact" if self.rel(ev) <= tol.exact else "closest")


@single_threaded_blas
def synthesize(grasp, K_desired, coupling="full", r_c=None, weights=None, regularization: float = 1e-6,
               pd_margin: float | None = None, bounds=None, max_iter: int = 50, effort_rounds: int = 20,
               time_limit: float = 10.0) -> SynthesisResult:
    """Joint servo stiffness K_θ achieving a desired grasp stiffness as closely as possible (thesis §3.5, SPEC §3).

    Minimises ``‖W ⊙ (S (K_e(K_θ) − K_d) Sᵀ)‖_F² + ρ ‖K_θ‖_F²`` over symmetric K_θ in the coupling pattern,
    with bounds on diag(K_θ) and λ_min(K_θ) ≥ pd_margin, using the exact K_e (K_J included) of
    :func:`pingrasp.grasp_stiffness`, so that forward(synthesize(K)) reproduces an achievable K.

    Parameters
    ----------
    grasp : Grasp or MatrixGrasp
        The grasp (configuration, contacts, preload). Its ``joint_stiffness`` is the start point.
    K_desired : (6, 6) array_like (planar: (3, 3))
        Target K_e, unscaled, B coordinates, symmetric, real (it may be indefinite: the result is then the
        closest positive-definite-K_θ solution).
    coupling : {"none", "intra", "full"} or (m, m) bool array
        Pattern of the free entries of K_θ (diagonal; block-diagonal per finger chain; full; explicit mask,
        e.g. for coupled tendons).
    r_c : float, optional
        Characteristic length: the fit is measured on S K Sᵀ (eqs. 3.36–3.37, SPEC §1). Only scales the
        objective.
    weights : (d, d) array_like, optional
        Non-negative entry weights W (symmetrised as √((W_ij² + W_ji²)/2)).
    regularization : float
        Relative weight of the low-effort term: ρ = regularization × the mean curvature of the fit term
        (mean diagonal of AᵀA) at the start point. A tie-break: an achievable target is reproduced and,
        among the exact fits, the one of least ‖K_θ‖_F² returned (any regularization > 0 gives the same
        exact result); it only weighs in when the target is out of reach (``"closest"``). 0: the first
        exact fit found.
    pd_margin : float, optional
        ε in λ_min(K_θ) ≥ ε, absolute, joint-stiffness units. Default: 1e-3 × the mean diagonal of the grasp's
        joint stiffness; at least 1e-9 of it (smaller margins give numerically singular K_θ).
    bounds : (lo, hi), optional
        Bounds on the servo stiffnesses diag(K_θ): numbers or per-joint arrays of length m (None for no bound).
    max_iter : int
        Gauss–Newton iterations (the whole run is bounded: QPs have iteration limits, cut rounds are capped).
    effort_rounds : int
        Sequential-QP iterations of the least-effort tie-break after an exact fit (0: the first exact fit
        found).
    time_limit : float
        Wall-clock bound in seconds (> 0; ``inf`` for none): the iterations stop there and the best admissible
        K_θ so far is returned. Each proxsuite solve gets an iteration limit from the time left, so that the
        run ends within about 10 % of the limit on large problems.

    Returns
    -------
    SynthesisResult

    Raises
    ------
    InvalidGraspError
        Malformed target, weights, coupling, bounds, or a scalar argument that is not a number (the message
        names it).
    InfeasibleError
        The bounds contradict the positive-definiteness margin.
    SingularConfigurationError
        Rigid contacts lock the fingers (the stiffness is infinite for every K_θ).

    Notes
    -----
    Contact constraints and joint constraints (eqs. 3.47–3.48): directions of K_e outside the range of
    ΔK_θ ↦ Yᵀ ΔK_θ Y (within the pattern) cannot be set by the servos; they are reported in
    ``uncontrollable_directions``, and the object motions that the joints cannot follow (null space of Ω, the
    left null space of B) in ``fixed_motions``. A positive definite K_θ always gives a positive semidefinite
    K_b (Appendix A.5), so the PD constraint is the thesis's "safe approach" of §3.5.

    Algorithm (``docs/synthesis.md``): Levenberg–Marquardt/Gauss–Newton steps on the free entries, each a
    proxsuite dense QP with eigenvector cutting planes vᵀ K_θ v ≥ ε (outer approximation of the PD cone; pair
    cuts (v_a ± v_b)/√2 on small clusters of low eigenvalues; the face's curvature from the cut duals in the QP
    Hessian). An exact fit is followed by the tie-break: least ‖K_θ‖_F² on the exact-fit manifold, a
    sequential QP whose equality constraints are the linearised fit. For block patterns (``"intra"``,
    ``"full"``) an unreachable target is refined by Newton's method in the parametrisation K_θ = L Lᵀ + ε′ I
    (ε′ ≳ ε, L block-lower-triangular, PD by construction); the better admissible point is kept. For rigid
    square grasps (K_e affine in K_θ) with ρ > 0 and ``effort_rounds`` > 0 the problem is an SDP: the least-effort
    SDP over the exact fits (reachable targets; first by a few rounds of PD cuts, exact when they end inside the
    cone) or the closest SDP, solved by a primal–dual interior-point method (HKM direction, Mehrotra; Newton
    systems by Cholesky) whose iterates stay strictly inside the PD cone; ``iterations`` then counts its
    iterations and the cut QPs.

    Examples
    --------
    >>> import pingrasp as pg
    >>> from pingrasp.synthesis import generic_grasp
    >>> g = generic_grasp("soft", 2, compliance=0.01)
    >>> K_d = pg.grasp_stiffness(g).K_e.copy()
    >>> K_d[0, 0] *= -1                                       # indefinite: out of reach of a PD K_θ
    >>> r = synthesize(g, K_d, coupling="full")
    >>> r.status, "indefinite" in r.message, bool(r.min_eigenvalue > 0)
    ('closest', True, True)
    """
    t_start = time.perf_counter()
    spec = check_synthesis_arguments(grasp, K_desired, coupling, r_c, weights, regularization, pd_margin, bounds,
                                     time_limit, TOLERANCES)
    max_iter, effort_rounds = check_iteration_limits(max_iter, effort_rounds)
    K0, ev0 = start_point(grasp, spec)
    if K0 is None and spec.objective.terms.locked_components():
        raise SingularConfigurationError(spec.objective.terms.locking_message())
    if K0 is None:
        K = np.diag(np.clip(np.diag(np.asarray(grasp.joint_stiffness, float)), np.maximum(spec.lo, spec.eps), spec.hi))
        return build_synthesis_result(grasp, spec, K, None, "infeasible", 0, SolveCounts(), 0.0, t_start,
                                      "no admissible K_theta keeps this grasp stable (the hand buckles under the "
                                      "preload for every K_theta tried within the bounds): raise the upper bounds "
                                      "or reduce the contact forces")
    problem = SynthesisProblem.create(spec, ev0, float(regularization), t_start + float(time_limit))
    x0 = problem.entries.vech(K0)
    if problem.linear_map and problem.rho > 0 and effort_rounds > 0:
        # K_e affine in K_θ: the problem is an SDP (closest) or, for a reachable target, a least-effort SDP over
        # the exact fits; the interior-point method solves it (None: it failed, the iterative run follows)
        out = AffineSynthesis(problem, x0, ev0).run()
        if out is not None:
            return build_synthesis_result(grasp, spec, problem.entries.unvech(out.x), out.ev, out.status,
                                          out.iterations, out.counts, problem.rho, t_start, None,
                                          problem.deadline)
    run = SynthesisRun(problem, x0, ev0, max_iter, effort_rounds)
    x, ev, status = run.run()
    counts = SolveCounts(run.qp.qp_solves, run.qp.pool.n_added, run.qp.qp_iterations)
    return build_synthesis_result(grasp, spec, problem.entries.unvech(x), ev, status, run.iterations, counts,
                                  problem.rho, t_start, None, problem.deadline)
