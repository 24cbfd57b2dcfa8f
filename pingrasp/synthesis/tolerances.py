"""Every numerical threshold of the reverse synthesis, in one documented, read-only record.

The synthesis (``docs/synthesis.md``) is an iterative method built from a trust-region (Gauss–)Newton fit,
a cutting-plane QP for the positive-definiteness margin, a least-effort tie-break and a Newton refinement on the
PD face. Each of these stops, accepts or rejects by comparing a number against a threshold; all of them are
here, grouped by phase, each with the reason for its value. :data:`TOLERANCES` is the instance the synthesis
uses. Relative thresholds are relative to the scale named in the comment: F_s (the squared norm of the
scaled, weighted target), κ (the mean servo stiffness of the grasp, the unit of the QP variables z = x / κ),
ε (the PD margin) or E₀ (the effort ‖K_θ‖_F² at the start of the tie-break).

Examples
--------
>>> TOLERANCES.exact
1e-06
>>> TOLERANCES.qp.max_iter, TOLERANCES.trust_region.ratio_accept
(400, 0.0001)
>>> import dataclasses
>>> dataclasses.replace(TOLERANCES, exact=1e-8).exact      # a variant for experiments; the record is frozen
1e-08
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["EXACT_TOL", "CutQPTolerances", "TrustRegionTolerances", "LeastEffortTolerances",
           "FaceRefinementTolerances", "InteriorPointTolerances", "ReportTolerances", "SynthesisTolerances",
           "TOLERANCES"]

#: SPEC §4: status ``"exact"`` means a relative residual ≤ 1e-6.
EXACT_TOL = 1e-6


@dataclass(frozen=True)
class CutQPTolerances:
    """The QP subproblem with PD cutting planes (``cut_qp.py``)."""

    #: cuts are placed at ε_c = ε + max(overshoot_scale·κ, overshoot_margin·ε), slightly beyond ε, so that
    #: λ_min ≥ ε is reached after finitely many rounds (cuts exactly at ε are only met in the limit)
    overshoot_scale: float = 1e-7
    overshoot_margin: float = 1e-6
    #: rounds of "solve, add cuts on the violated eigenvectors" per QP: 30 is far more than a smooth PD face
    #: needs (pair cuts make the face exact in a round or two), and bounds a degenerate face
    max_rounds: int = 30
    #: in the fit phase of a block pattern the Newton face refinement takes over on a curved PD face, where the
    #: cut rounds crawl; a few rounds suffice to see whether the face is active
    block_fit_rounds: int = 6
    #: in the least-effort SQP the projection restores λ_min ≥ ε itself; more rounds only crawl along the face
    effort_rounds: int = 2
    #: warm-start cuts on the eigenvectors of the current (feasible) K_θ with eigenvalue < 4 ε_c: near an
    #: active face they hold its tangent, so few rounds follow
    warm_level: float = 4.0
    #: pair cuts (v_a ± v_b)/√2 for clusters of 2..6 low eigenvalues: they make the polyhedral approximation exact
    #: on a face of that dimension in one round; beyond 6 the C(k, 2) pairs cost more than further rounds
    max_pair_cluster: int = 6
    #: a cut whose unit row has cosine > 1 − 1e-9 with a pool row is a duplicate (it would make the QP degenerate)
    duplicate_cosine: float = 1e-9
    #: the pool is pruned only beyond 2 m cuts (m joints): a few inactive cuts cost nothing and often come back
    prune_per_joint: int = 2
    #: a cut is inactive when its dual is below 1e-12 (proxsuite's duals are ~1 in the normalised QP) and its
    #: slack above 1e-9 of the largest cut level (the QP meets its constraints to eps_abs)
    prune_dual: float = 1e-12
    prune_slack: float = 1e-9
    #: hard cap on the pool: max(rows_per_variable · n_free, min_rows) rows. Far above the pools of ordinary runs
    #: (at most ~11 n_free on 4-joint hands, ~0.3 n_free on a 16-joint hand); it bounds the QP size when cuts pile
    #: up on a degenerate face (the oldest inactive cuts go first, then the oldest)
    max_rows_per_variable: int = 4
    min_max_rows: int = 128
    #: proxsuite's absolute tolerance in the normalised QP (objective and step ~1): 1e-10 is well below the
    #: accuracy any outer test needs (1e-8 relative fit) and above its round-off
    eps_abs: float = 1e-10
    #: proxsuite's outer (ALM) and inner (Newton) iteration limits per solve: solved QPs here take 3–40 outer
    #: iterations; the limit only bounds degenerate or nearly infeasible QPs, which proxsuite reports by running
    #: to it. The number of outer iterations is further cut near the deadline (see ``time_fraction``)
    max_iter: int = 400
    max_iter_in: int = 100
    #: proxsuite's primal proximal weight: the fit Hessians are rank-deficient plus a tiny ρ (condition 1e7–1e10);
    #: the default 1e-6 needs ~200 iterations there, 1e-9 two to four, for the same objective
    proximal: float = 1e-9
    #: KKT acceptance of a solved QP (proxsuite 0.8 sometimes stops early after a warm start): stationarity
    #: ≤ 1e-6 of max(1, |g|), complementarity ≤ 1e-8, both in the normalised units
    kkt_stationarity: float = 1e-6
    kkt_complementarity: float = 1e-8
    #: the PD face curvature uses cuts with multiplier μ > 1e-12 (in the QP's objective units) and eigenvectors
    #: whose gap λ − ε exceeds 1e-3 of the largest gap (smaller gaps are on the face: 1/(λ − ε) would explode)
    curvature_dual: float = 1e-12
    curvature_gap: float = 1e-3
    #: bisection steps for the largest PD step toward a trial point: 2⁻⁴⁰ ~ 1e-12 of the step
    pd_bisection_steps: int = 40
    #: proxsuite has no time limit: a solve whose worst case (max_iter outer iterations of max_iter_in inner ones,
    #: at the measured costs, see ``IterationBudget``) exceeds half the time left runs in chunks whose worst case is
    #: 1/10 of the time left, with the clock checked between them, so that the estimate may be off by 5-10x (a
    #: loaded machine) before the deadline is overrun by more than a chunk
    time_fraction: float = 0.5
    chunk_fraction: float = 0.1
    #: prior cost of one proxsuite outer iteration before any has been measured: a + b·d³ seconds, d = variables
    #: + constraints (measured on an idle 2-core x86-64: 10–30 µs at d ≈ 20–30, 0.5–1.5 ms at d ≈ 150–200), and of
    #: an inner iteration relative to it before a degenerate solve has measured one (0.04–0.06 measured; 0.1 to
    #: be safe)
    outer_cost_base: float = 2e-5
    outer_cost_cube: float = 2e-10
    inner_cost_ratio: float = 0.1


@dataclass(frozen=True)
class TrustRegionTolerances:
    """The trust-region (Gauss–)Newton fit (``gauss_newton.py``)."""

    #: initial Levenberg–Marquardt damping μ (relative to the fit's mean curvature): 1e-3 for the full objective
    #: from a far start; the fit phases start at 1e-6 (Gauss–Newton almost undamped)
    mu0: float = 1e-3
    mu0_fit: float = 1e-6
    #: the non-Gauss–Newton term Σ r_k ∇²r_k is proportional to the residual: skipped near an exact fit
    #: (fit ≤ 1e-6 F_s) and while Gauss–Newton contracts the fit fast (last ratio F_new/F_old ≤ 0.25)
    second_order_fit: float = 1e-6
    second_order_shrink: float = 0.25
    #: a failed QP (iteration limit) quarters the trust region; below 1e-10 (z units) nothing is left to try
    qp_failure_shrink: float = 0.25
    min_radius_qp: float = 1e-10
    #: a predicted decrease below 1e-15 F_s + 1e-11 F (or a step below 1e-13) is round-off: converged at this
    #: damping, confirmed once with μ = 1e-12 (the damping has then no effect); done when μ ≤ 1e-10
    negligible_scale: float = 1e-15
    negligible_merit: float = 1e-11
    negligible_step: float = 1e-13
    mu_confirm: float = 1e-12
    mu_converged: float = 1e-10
    #: a rejected step (ratio < 1e-4, or an ill-posed trial point) shrinks the trust region to 1/4 of the step
    #: and raises μ tenfold, to at least 1e-6; below a radius of 1e-13 the fit stops
    ratio_accept: float = 1e-4
    reject_shrink: float = 0.25
    reject_mu_factor: float = 10.0
    reject_mu_floor: float = 1e-6
    min_radius_step: float = 1e-13
    #: classical ratio-test updates: ratio > 0.5 divides μ by 10 (floor 1e-12), ratio < 0.25 multiplies it by 4;
    #: ratio > 0.75 with a step at ≥ 1/2 of the radius triples the radius
    ratio_good: float = 0.5
    ratio_poor: float = 0.25
    ratio_expand: float = 0.75
    mu_down: float = 10.0
    mu_up: float = 4.0
    mu_floor: float = 1e-12
    expand_step_share: float = 0.5
    expand_factor: float = 3.0
    #: a stalling fit (two accepted steps in a row with F_new/F_old > 0.5) still 1 % away (fit > 1e-4 F_s) is
    #: treated as unreachable: block patterns hand over to the face refinement
    stall_shrink: float = 0.5
    stall_fit: float = 1e-4


@dataclass(frozen=True)
class LeastEffortTolerances:
    """The least-effort tie-break on the exact-fit manifold (``least_effort.py``)."""

    #: numerical rank of the fit's Jacobian: singular values above 1e-9 of the largest (the Jacobian is exact;
    #: its smallest true singular values are ~1e-6 of the largest on the hands here)
    rank: float = 1e-9
    #: minimum-norm Gauss–Newton step: Aᵀ(AAᵀ + τI)⁻¹r with τ = 1e-12 of the mean diagonal (regularises only the
    #: rank-deficient case); lstsq fallback with rcond 1e-10
    min_norm_damping: float = 1e-12
    min_norm_rcond: float = 1e-10
    #: converged when the model promises less than 1e-7 of the start effort E₀
    predicted: float = 1e-7
    #: backtracking halvings of a manifold step, and Gauss–Newton restoration steps per projection
    backtracks: int = 6
    projection_steps: int = 8
    #: the QP meets the box to proxsuite's tolerance (1e-10 in z): the projection clips to the box and tests it
    #: to 1e-12 κ; a diagonal entry within 1e-9 κ of a bound stays on it in the restoration step
    bound_slack: float = 1e-12
    at_bound: float = 1e-9
    #: stop when the effort decrease is below 1e-8 E₀, or in the Newton regime (decrease ≤ 1e-4 E₀ predicted to
    #: 10 %: the next one is of the order of this one squared), or when a decrease ≤ 1e-4 E₀ is less than half the
    #: predicted one (backtracked steps on a curved face: each further iteration buys < 1e-4 of the effort)
    converged: float = 1e-8
    newton_decrease: float = 1e-4
    newton_prediction: float = 0.1
    slow_share: float = 0.5


@dataclass(frozen=True)
class FaceRefinementTolerances:
    """Newton in K_θ = L Lᵀ + ε′I on a curved PD face (``face_refinement.py``)."""

    #: ε′ = ε (1 + 1e-9): strictly inside the margin, so that the rounding of L Lᵀ can be absorbed
    margin_lift: float = 1e-9
    #: the start K is raised by 1e-12 of its largest entry before the Cholesky factorisation (a K on the face has
    #: L singular)
    start_lift: float = 1e-12
    #: Levenberg–Marquardt damping of the saddle-free Newton steps: start 1e-8 (relative to the mean |diagonal|),
    #: ×10 on rejection up to 1e8 (then no step helps), /10 on a good ratio (> 0.75), ×4 on a poor one (< 0.25)
    mu0: float = 1e-8
    mu_max: float = 1e8
    reject_factor: float = 10.0
    ratio_accept: float = 1e-4
    ratio_good: float = 0.75
    ratio_poor: float = 0.25
    mu_down: float = 10.0
    mu_up: float = 4.0
    #: the tail converges only linearly (L is singular at the face): stop at a predicted decrease of 1e-9 F
    predicted: float = 1e-9
    max_iter: int = 200
    #: L Lᵀ rounds at ~u‖K‖: the result is shifted back to ε′ plus 4 u ‖K‖
    rounding_ulps: float = 4.0


@dataclass(frozen=True)
class InteriorPointTolerances:
    """The primal–dual interior-point method of the SDP case (``interior_point.py``, ``sdp.py``)."""

    #: converged when ⟨S, Z⟩ + sᵀw and the stationarity residual (times 1 + max |z|: its share in the objective
    #: error) are ≤ 1e-8 of the objective f, and the equalities hold to 1e-10 (relative to 1 + max |e|): f is
    #: then optimal to ~1e-8 relative, far inside the 0.1 % the synthesis is compared at (the face point, see
    #: ``interior_point.face_point``, then puts an active margin exactly on ε), and the equalities of the
    #: least-effort problem hold to the 1e-7 fit it keeps. Objectives below 1e-12 count as 1e-12. (On a degenerate
    #: face the tail converges linearly, μ ÷ 7 per iteration: 1e-9 costs one or two more iterations.)
    gap: float = 1e-8
    dual: float = 1e-8
    primal: float = 1e-10
    gap_floor: float = 1e-12
    #: when round-off stops the iteration (the Newton matrix singular to working precision as μ → 0 on a
    #: degenerate face), the best iterate is accepted within 1000 times these tolerances (gap ~1e-7: still
    #: 1e4 times inside the 0.1 % at which the synthesis is compared)
    acceptable: float = 1e3
    #: the least-effort SDP is first tried by PD cutting planes, at most 3 rounds (solve, add cuts): with one or
    #: two eigenvalues on the face the pair cuts make the outer approximation exact there in one or two rounds;
    #: more would crawl on a curved face, where the interior-point method is cheaper
    cut_rounds: int = 3
    #: iterations: Mehrotra's method needs 6–25 here; the limit bounds stalled solves
    max_iter: int = 80
    #: fraction of the step to the boundary of the cone (the iterates stay strictly inside)
    step_fraction: float = 0.98
    #: a step below 1e-10 makes no progress: stalled (an empty feasible set of the equalities, or round-off)
    min_step: float = 1e-10
    #: smallest μ of the start (a start that is already stationary)
    min_start_mu: float = 1e-8


@dataclass(frozen=True)
class ReportTolerances:
    """What the result reports (``result.py``)."""

    #: rank of the linearised map ΔK_θ ↦ S Yᵀ ΔK_θ Y Sᵀ and of Bᵀ D: singular values above 1e-9 of the largest
    controllable_rank: float = 1e-9
    fixed_motion_rank: float = 1e-9
    #: a bound is active within 1e-7 (relative) + 1e-12 (absolute) of its value
    bound_active_rel: float = 1e-7
    bound_active_abs: float = 1e-12
    #: the PD margin is active when λ_min ≤ ε (1 + 1e-4) + 1e-9 of the largest diagonal entry
    pd_active_rel: float = 1e-4
    pd_active_abs: float = 1e-9
    #: the message names the uncontrollable directions when they hold more than 1e-6 of the target
    uncontrollable_share: float = 1e-6
    #: the target is indefinite when its smallest eigenvalue is below −1e-12 of the largest
    indefinite: float = 1e-12


@dataclass(frozen=True)
class SynthesisTolerances:
    """All thresholds of :func:`pingrasp.synthesize`, by phase (see the module docstring)."""

    #: status "exact": relative residual ≤ 1e-6 (SPEC §4)
    exact: float = EXACT_TOL
    #: the fit phases without a tie-break stop at 1e-8 relative, well inside "exact", so that the status does not
    #: depend on the last rounding
    fit_stop: float = 0.01 * EXACT_TOL
    #: with a tie-break the fit stops at 1e-4: the least-effort SQP, whose equality constraints are the
    #: linearised fit, finishes it
    handover: float = 1e-4
    #: the least-effort SQP keeps only points that fit to 1e-7 (10x inside "exact"); a fit at or below 1e-7 also
    #: skips the closest phase
    effort_fit: float = 0.1 * EXACT_TOL
    #: the fit phase of a block pattern is short (6 iterations, then the face refinement); it continues, up to 30
    #: iterations in all, while each round still contracts the fit 100x (a reachable target far from the start)
    fit_iterations: int = 30
    block_fit_iterations: int = 6
    block_continue_contraction: float = 0.01
    #: a polish (fit alone, 10 iterations) after the closest phase is tried within 3 % of the target; its
    #: least-effort SQP is tried at ≤ 1e-4, or at ≤ 3e-3 when the polish at least halved the residual (an
    #: unreachable target's residual stalls)
    polish_within: float = 3e-2
    polish_iterations: int = 10
    polish_effort_within: float = 3e-3
    polish_effort_contraction: float = 0.5
    #: default PD margin ε = 1e-3 κ (a soft servo of 1/1000 of the grasp's own); margins below 1e-9 κ make K_θ
    #: numerically singular for the forward procedure and are refused
    default_margin: float = 1e-3
    min_margin: float = 1e-9
    #: start points: the grasp's K_θ in the pattern, else its diagonal at least 1.01 ε, then stiffer by these
    #: factors (a preload can make soft servos buckle)
    start_margin: float = 1.01
    start_stiffening: tuple = (10.0, 100.0, 1e3, 1e4)
    #: floor for divisions by a scale that may be zero (never a threshold on data)
    tiny: float = 1e-300
    qp: CutQPTolerances = field(default_factory=CutQPTolerances)
    trust_region: TrustRegionTolerances = field(default_factory=TrustRegionTolerances)
    least_effort: LeastEffortTolerances = field(default_factory=LeastEffortTolerances)
    face: FaceRefinementTolerances = field(default_factory=FaceRefinementTolerances)
    sdp: InteriorPointTolerances = field(default_factory=InteriorPointTolerances)
    report: ReportTolerances = field(default_factory=ReportTolerances)


#: The tolerances :func:`pingrasp.synthesize` uses.
TOLERANCES = SynthesisTolerances()
