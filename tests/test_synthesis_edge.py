"""Edge cases of :func:`pingrasp.synthesize` after the least-effort tie-break / Newton face-refinement changes.

Two groups:

* passing invariant tests for edge cases that work (tiny time limits, ``regularization=0``, ``effort_rounds=0``,
  targets equal to the start point's K_e, zero weights, ``r_c=None``, a large ``pd_margin``, non-block coupling
  masks, rigid (affine) grasps, bounds active during the tie-break), and checks of the second-order terms the new
  code relies on (``Objective.second_order``, ``CutPool.curvature``, proxsuite's dual sign convention);
* regression tests for defects found in review (each comment says what went wrong).

Every result is checked for: symmetric K_θ, zero outside the pattern, λ_min ≥ pd_margin, diag within the bounds,
status consistent with relative_residual, finite K_e equal to the forward procedure's, relative_residual equal
to an independent recomputation.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest
import scipy.linalg

import pingrasp as pg
from grasps import allegro_grasp, five_bar_grasp, jpl_rivet_grasp
from pingrasp.analysis import scaling_matrix
from pingrasp.synthesis import coupling_mask, synthesize
from pingrasp.synthesis.cut_qp import CutPool
from pingrasp.synthesis.objective import Objective
from pingrasp.synthesis.pattern import FreeEntries

warnings.filterwarnings("ignore", category=pg.GraspWarning)

EXACT_TOL = 1e-6


def _random_pd(rng, m, scale):
    A = rng.normal(size=(m, m)) * 0.3
    return (A @ A.T + np.diag(rng.uniform(0.5, 2.0, m))) * scale


def _forward(grasp, K):
    return pg.grasp_stiffness(grasp, joint_stiffness=K).K_e


def _default_eps(grasp):
    return 1e-3 * float(np.mean(np.diag(grasp.joint_stiffness)))


def _effort(K):
    return float(np.sum(np.asarray(K) ** 2))


def _indefinite(K_e):
    w, V = np.linalg.eigh(K_e)
    w[0] = -0.5 * abs(w[1])
    return V @ np.diag(w) @ V.T


def _tridiagonal(m):
    i = np.arange(m)
    return np.abs(i[:, None] - i[None, :]) <= 1


def check_invariants(grasp, r, eps=None, bounds=None, r_c=None, weights=None):
    """The result invariants of SPEC §3/§4 for any synthesize() result."""
    eps = _default_eps(grasp) if eps is None else eps
    K = r.K_theta
    assert np.all(np.isfinite(K))
    assert np.array_equal(K, K.T), "K_theta not symmetric"
    assert np.all(K[~r.coupling_mask] == 0.0), "coupling pattern violated"
    lam = np.linalg.eigvalsh(K)[0]
    assert lam >= eps * (1 - 1e-9), f"lambda_min(K_theta) = {lam:.9g} < pd_margin {eps:.9g}"
    assert r.min_eigenvalue == pytest.approx(lam, rel=1e-9, abs=1e-15)
    if bounds is not None:
        lo, hi = bounds
        d = np.diag(K)
        if lo is not None:
            lo = np.broadcast_to(np.asarray(lo, float), d.shape)
            assert np.all(d >= lo - 1e-9 * np.maximum(1.0, np.abs(lo))), f"lower bound violated: {d} < {lo}"
        if hi is not None:
            hi = np.broadcast_to(np.asarray(hi, float), d.shape)
            assert np.all(d <= hi + 1e-9 * np.maximum(1.0, np.abs(hi))), f"upper bound violated: {d} > {hi}"
    assert r.status in ("exact", "closest")
    assert (r.status == "exact") == (r.relative_residual <= EXACT_TOL), (r.status, r.relative_residual)
    gs = pg.grasp_stiffness(grasp, joint_stiffness=K)
    assert gs.well_posed
    assert np.all(np.isfinite(r.K_e))
    assert np.allclose(r.K_e, gs.K_e, rtol=1e-9, atol=1e-9 * np.abs(gs.K_e).max())
    d = gs.K_e.shape[0]
    S = np.eye(d) if r_c is None else scaling_matrix(r_c, d)
    W = np.ones((d, d)) if weights is None else np.sqrt(0.5 * (np.asarray(weights) ** 2 + np.asarray(weights).T ** 2))
    den = np.linalg.norm(W * (S @ r.K_desired @ S.T))
    if den > 0:
        rel = np.linalg.norm(W * (S @ (gs.K_e - r.K_desired) @ S.T)) / den
        assert r.relative_residual == pytest.approx(rel, rel=1e-6, abs=1e-13)


# --------------------------------------------------------------------------------------------------------
# passing edge cases
# --------------------------------------------------------------------------------------------------------

def _jpl_soft():
    return jpl_rivet_grasp("soft", preload=1.0)


def _five():
    return five_bar_grasp(seed=1)


def _five_rigid():
    return five_bar_grasp(compliance=False, seed=2)


def _target(grasp, kind, coupling, seed=3):
    kap = float(np.mean(np.diag(grasp.joint_stiffness)))
    m = grasp.n_joints
    rng = np.random.default_rng(seed)
    mask = coupling_mask(grasp, coupling)
    K_true = np.where(mask, _random_pd(rng, m, kap), 0.0)
    lam = np.linalg.eigvalsh(K_true)[0]
    if lam < 0.01 * kap:                      # non-block masks: principal parts need not stay PD
        K_true += (0.01 * kap - lam) * np.eye(m)
    K_e = _forward(grasp, K_true)
    if kind == "reach":
        return K_e
    if kind == "indef":
        return _indefinite(K_e)
    if kind == "self":
        return _forward(grasp, grasp.joint_stiffness)
    if kind == "diag":
        return _forward(grasp, np.diag(rng.uniform(0.5, 2.0, m) * kap))
    raise ValueError(kind)


EDGE = [
    # id, builder, target kind, coupling, kwargs, expected status (None: either)
    ("tiny-time-limit-full", _jpl_soft, "reach", "full", dict(time_limit=1e-3), None),
    ("tiny-time-limit-indef-intra", _jpl_soft, "indef", "intra", dict(time_limit=1e-3), None),
    ("zero-time-limit-five", _five, "indef", "full", dict(time_limit=1e-6), None),
    ("reg0-reach-full", _jpl_soft, "reach", "full", dict(regularization=0.0), "exact"),
    ("reg0-indef-five-intra", _five, "indef", "intra", dict(regularization=0.0), "closest"),
    ("effort0-reach-five-full", _five, "reach", "full", dict(effort_rounds=0), "exact"),
    ("self-target-full", _jpl_soft, "self", "full", {}, "exact"),
    ("self-target-full-rc-none", _five, "self", "full", dict(r_c=None), "exact"),
    ("self-target-reg0", _jpl_soft, "self", "full", dict(regularization=0.0), "exact"),
    ("none-on-diagonal-target", _jpl_soft, "diag", "none", {}, "exact"),
    ("none-on-diagonal-target-five", _five, "diag", "none", {}, "exact"),
    ("tendon-mask-reach-five", _five, "reach", "tridiag", {}, "exact"),
    ("tendon-mask-indef-five", _five, "indef", "tridiag", dict(time_limit=1.0), "closest"),
    ("tendon-mask-reach-jpl", lambda: jpl_rivet_grasp(), "reach", "tridiag", {}, "exact"),
    ("affine-five-rigid-full", _five_rigid, "reach", "full", {}, "exact"),
    ("affine-five-rigid-indef-intra", _five_rigid, "indef", "intra", {}, "closest"),
    ("rigid-point-jpl", lambda: jpl_rivet_grasp("point", compliance=False), "reach", "full", {}, "exact"),
    ("pd-margin-near-start-lambda-min", _five, "reach", "full", dict(pd_margin="lam0"), "exact"),
    ("pd-margin-twice-min-diag", _jpl_soft, "reach", "full", dict(pd_margin="2diag"), "exact"),
    ("weights-row-zero", _jpl_soft, "reach", "full", dict(weights="row0"), "exact"),
    ("weights-asymmetric-zero", _five, "reach", "full", dict(weights="asym"), "exact"),
]


@pytest.mark.parametrize("name,build,kind,coupling,kw,expected", EDGE, ids=[e[0] for e in EDGE])
def test_edge_case_invariants(name, build, kind, coupling, kw, expected):
    g = build()
    if coupling == "tridiag":
        coupling = _tridiagonal(g.n_joints)
    K_d = _target(g, kind, coupling if not isinstance(coupling, str) else coupling)
    kw = dict(kw)
    r_c = kw.pop("r_c", 0.05)
    eps = None
    if kw.get("pd_margin") == "lam0":
        eps = kw["pd_margin"] = 0.99 * float(np.linalg.eigvalsh(g.joint_stiffness)[0])
    elif kw.get("pd_margin") == "2diag":
        eps = kw["pd_margin"] = 2.0 * float(np.min(np.diag(g.joint_stiffness)))
    weights = None
    d = K_d.shape[0]
    if kw.get("weights") == "row0":
        weights = np.ones((d, d))
        weights[0, :] = weights[:, 0] = 0.0
    elif kw.get("weights") == "asym":
        weights = np.ones((d, d))
        weights[0, 1] = 0.0
    kw.pop("weights", None)
    t0 = time.perf_counter()
    r = synthesize(g, K_d, coupling=coupling, r_c=r_c, weights=weights, **kw)
    wall = time.perf_counter() - t0
    check_invariants(g, r, eps=eps, r_c=r_c, weights=weights)
    if expected is not None:
        assert r.status == expected, r.message
    if "time_limit" in kw:
        assert wall <= kw["time_limit"] + 0.5
    if kind == "self" and kw.get("regularization") == 0.0:
        assert np.allclose(r.K_theta, g.joint_stiffness)      # the first exact fit is the start itself


def test_tie_break_with_bounds_between_least_effort_and_generator():
    """Bounds that exclude the unbounded least-effort fit but keep the generating K_θ: exact, inside the bounds,
    with an effort between the two."""
    g = _jpl_soft()
    kap = float(np.mean(np.diag(g.joint_stiffness)))
    K_gen = _random_pd(np.random.default_rng(11), g.n_joints, kap)
    K_d = _forward(g, K_gen)
    r0 = synthesize(g, K_d, coupling="full", r_c=0.05)
    assert r0.status == "exact"
    d0, dg = np.diag(r0.K_theta), np.diag(K_gen)
    lo = np.where(dg > d0, 0.5 * (d0 + dg), 0.0)
    hi = np.where(dg < d0, 0.5 * (d0 + dg), np.inf)
    for bounds in ((lo, None), (None, hi), (lo, hi)):
        r = synthesize(g, K_d, coupling="full", r_c=0.05, bounds=bounds)
        check_invariants(g, r, bounds=bounds, r_c=0.05)
        assert r.status == "exact" and r.bounds_active
        assert _effort(r0.K_theta) * (1 - 1e-9) <= _effort(r.K_theta) <= _effort(K_gen) * (1 + 1e-9)


def test_rigid_locked_contacts_do_not_return_an_indefinite_or_nan_k_theta():
    """Rigid 'complete' contacts lock the fingers: whatever synthesize reports, K_θ is PD and finite."""
    g = jpl_rivet_grasp("complete", compliance=False)
    with pytest.raises(pg.SingularConfigurationError):
        pg.grasp_stiffness(g)
    try:
        r = synthesize(g, np.eye(6))
    except pg.SingularConfigurationError:
        return
    assert np.all(np.isfinite(r.K_theta)) and np.linalg.eigvalsh(r.K_theta)[0] > 0


# --------------------------------------------------------------------------------------------------------
# the second-order terms used by the tie-break, the Newton refinement and the cut QP
# --------------------------------------------------------------------------------------------------------

def test_proxsuite_dual_is_negative_on_an_active_lower_bound():
    """CutPool.curvature takes μ = −z·hs: proxsuite's z is ≤ 0 on an active lower inequality bound."""
    import proxsuite
    qp = proxsuite.proxqp.dense.QP(3, 0, 1, False)
    qp.init(np.eye(3), -np.array([1.0, -2.0, 0.5]), None, None, np.array([[0.0, 1.0, 0.0]]), np.zeros(1),
            np.array([np.inf]))
    qp.solve()
    assert qp.results.z[0] == pytest.approx(-2.0, rel=1e-4)


@pytest.mark.parametrize("coupling", ["full", "intra"])
def test_second_order_term_matches_finite_differences(coupling):
    """Σ r_k ∇²r_k (Objective.second_order, weights and r_c included) = FD of Aᵀr minus AᵀA."""
    g = _jpl_soft()
    rng = np.random.default_rng(0)
    kap = float(np.mean(np.diag(g.joint_stiffness)))
    K_d = 1.3 * _forward(g, _random_pd(rng, 6, kap))
    mask = coupling_mask(g, coupling)
    p = FreeEntries(mask)
    ob = Objective(g, K_d, 0.05, rng.uniform(0.0, 2.0, (6, 6)))
    K = np.where(mask, _random_pd(rng, 6, kap), 0.0)
    x = p.vech(K)

    def grad(xx):
        ev = ob.evaluate(p.unvech(xx))
        A = ob.jacobian(ev.joint_motion, p)
        return A.T @ ev.residual, A

    _, A0 = grad(x)
    H = np.zeros((p.n, p.n))
    for k in range(p.n):
        dx = np.zeros(p.n)
        dx[k] = 1e-6 * max(1.0, abs(x[k]))
        H[:, k] = (grad(x + dx)[0] - grad(x - dx)[0]) / (2 * dx[k])
    H_fd = 0.5 * (H + H.T) - A0.T @ A0
    H_an = ob.second_order(K, ob.evaluate(K), p)
    assert np.abs(H_an).max() > 0.1 * np.abs(A0.T @ A0).max()        # not a trivially small term here
    assert np.abs(H_fd - H_an).max() <= 1e-6 * np.abs(H_an).max()


@pytest.mark.parametrize("k_face", [1, 2])
def test_cut_curvature_is_the_sdp_second_order_term(k_face):
    """CutPool.curvature = Hessian in z of −Σ μ_j λ_j: the SDP term 2 Σ_l (Δv_l)ᵀ M (Δv_l)/(λ_l − ε), M = Σ μ_j u_j u_jᵀ
    /(κ‖c_j‖), in the QP's z units; for a single face eigenvalue it equals the FD Hessian of −μ λ_min/(κ‖c‖)."""
    rng = np.random.default_rng(k_face)
    m, kappa, eps = 5, 3.0, 0.01
    p = FreeEntries(np.ones((m, m), bool))
    qp = CutPool(p, kappa, eps)
    Q, _ = np.linalg.qr(rng.normal(size=(m, m)))
    lam = np.r_[[eps] * k_face, rng.uniform(1.0, 3.0, m - k_face)]
    K = (Q * lam) @ Q.T
    qp.add(K, 2 * eps)
    nc = qp.vectors.shape[0]
    assert nc == (1 if k_face == 1 else 4)                  # two eigenvector cuts + two pair cuts
    mu = rng.uniform(0.5, 2.0, nc)
    qp.scale = 7.0
    qp.duals = -mu / qp.scale
    H = qp.curvature(K)
    M = sum(mu[j] * np.outer(qp.vectors[j], qp.vectors[j]) / (kappa * qp.norms[j]) for j in range(nc))
    lk, V = np.linalg.eigh(K)
    P = sum(np.outer(V[:, l], V[:, l]) / (lk[l] - eps) for l in range(k_face, m))

    def sigma(dz):
        D = p.unvech(dz * kappa)
        return 2.0 * np.trace(M @ D @ P @ D)

    E = np.eye(p.n)
    H_ref = np.array([[0.25 * (sigma(E[i] + E[j]) - sigma(E[i] - E[j])) for j in range(p.n)] for i in range(p.n)])
    assert np.abs(H - H_ref).max() <= 1e-12 * np.abs(H_ref).max()
    if k_face == 1:
        z0 = p.vech(K) / kappa

        def f(z):
            return -mu[0] / (kappa * qp.norms[0]) * np.linalg.eigvalsh(p.unvech(z * kappa))[0]
        h = 1e-4
        H_fd = np.array([[(f(z0 + h * E[i] + h * E[j]) - f(z0 + h * E[i] - h * E[j]) - f(z0 - h * E[i] + h * E[j])
                           + f(z0 - h * E[i] - h * E[j])) / (4 * h * h) for j in range(p.n)] for i in range(p.n)])
        assert np.abs(H - H_fd).max() <= 1e-6 * np.abs(H_fd).max()


# --------------------------------------------------------------------------------------------------------
# defects found in review (regression tests)
# --------------------------------------------------------------------------------------------------------

# Regression (review, fixed): D1 (00d6b9e): block patterns get a 6-iteration fit phase; a reachable target far
# from the start (100x stiffer) is treated as unreachable, phase 2 minimises fit + rho|K|^2 (rho from the start
# point's curvature dominates there) and the final polish is skipped above rel 1e-3, so an exactly reachable
# target is reported 'closest' (rel 4e-3..1e-2)
@pytest.mark.parametrize("build,coupling,r_c", [(_jpl_soft, "full", 0.05), (_five, "intra", 0.03)],
                         ids=["jpl_soft-full", "five-intra"])
def test_far_reachable_target_with_block_pattern_is_exact(build, coupling, r_c):
    g = build()
    kap = float(np.mean(np.diag(g.joint_stiffness)))
    mask = coupling_mask(g, coupling)
    K_gen = np.where(mask, _random_pd(np.random.default_rng(0), g.n_joints, 100 * kap), 0.0)
    r = synthesize(g, _forward(g, K_gen), coupling=coupling, r_c=r_c)
    check_invariants(g, r, r_c=r_c)
    assert r.status == "exact", r.message


# Regression (review, fixed): D3 (00d6b9e): an exact fit reached in phase 2 (fit + rho, then the rho-free polish)
# never goes through the least-effort tie-break; here the result needs 4.9x the effort of the exact fit that the
# tie-break finds when restarted from it
def test_exact_fit_found_in_phase_two_still_gets_the_tie_break():
    g = five_bar_grasp("frictionless", seed=0)
    eps = _default_eps(g)
    mask = coupling_mask(g, "full")
    K_gen = np.where(mask, _random_pd(np.random.default_rng(1), 4, float(np.mean(np.diag(g.joint_stiffness)))), 0.0)
    K_d = _indefinite(_forward(g, K_gen))         # reachable: the preload's K_J makes K_e indefinite
    r = synthesize(g, K_d, coupling="full", r_c=0.03)
    check_invariants(g, r, r_c=0.03)
    assert r.status == "exact"
    r2 = synthesize(g.with_joint_stiffness(r.K_theta), K_d, coupling="full", r_c=0.03, pd_margin=eps)
    check_invariants(g, r2, eps=eps, r_c=0.03)
    assert r2.status == "exact"
    assert _effort(r.K_theta) <= _effort(r2.K_theta) * (1 + 1e-3), (_effort(r.K_theta), _effort(r2.K_theta))


# Regression (review, fixed): D2: with a diagonal bound active in the tie-break, _minimum_effort.project rejects
# every step: the QP meets the box only to proxsuite's tolerance (~1e-10 in z) but project tests the bounds to
# 1e-12*kappa (and its Gauss-Newton restoration ignores them); the tie-break gives up and returns 7 % more effort
# than the generating K_theta, a feasible exact fit
def test_tie_break_with_active_lower_bounds_beats_a_known_feasible_fit():
    g = _jpl_soft()
    kap = float(np.mean(np.diag(g.joint_stiffness)))
    K_gen = _random_pd(np.random.default_rng(12), g.n_joints, kap)
    K_d = _forward(g, K_gen)
    r0 = synthesize(g, K_d, coupling="full", r_c=0.05)
    lo = np.where(np.diag(K_gen) > np.diag(r0.K_theta), np.diag(K_gen), 0.0)   # K_gen feasible, r0 not
    r = synthesize(g, K_d, coupling="full", r_c=0.05, bounds=(lo, None))
    check_invariants(g, r, bounds=(lo, None), r_c=0.05)
    assert r.status == "exact"
    assert _effort(r.K_theta) <= _effort(K_gen) * (1 + 1e-9), (_effort(r.K_theta), _effort(K_gen))


# Regression (review, fixed): D4: _face_refinement returns L L^T + eps' I with eps' = eps(1 + 1e-9), but the
# rounding of L L^T is ~u*|K|; when eps/|K| < ~1e-7 (small pd_margin, or regularization=0 driving K to 1e9)
# lambda_min(K_theta) < pd_margin and synthesize accepts it unchecked
def test_face_refinement_keeps_the_pd_margin():
    g = jpl_rivet_grasp(kind="complete", preload=1.0)
    K_e = _forward(g, g.joint_stiffness)
    ratios = []
    r = synthesize(g, np.diag(np.diag(K_e)), coupling="full", r_c=0.1, pd_margin=1e-8)
    ratios.append(r.min_eigenvalue / 1e-8)
    g2 = jpl_rivet_grasp()
    kap = float(np.mean(np.diag(g2.joint_stiffness)))
    rng = np.random.default_rng(5)
    rng.uniform(0.5, 2, 6)
    K_d = _forward(g2, _random_pd(rng, 6, kap))
    r = synthesize(g2, 5 * K_d, coupling="full", r_c=0.05, regularization=0.0)
    ratios.append(r.min_eigenvalue / (1e-3 * kap))
    assert min(ratios) >= 1 - 1e-9, ratios


# Regression (review, fixed): D5: a target whose weighted norm is zero (K_desired = 0) makes _face_refinement
# divide by scale = max(target_norm2, 1e-300): the gradient and Hessian overflow to inf/NaN (RuntimeWarning);
# synthesize's own F_s handles this case
def test_zero_target_does_not_overflow_in_the_face_refinement():
    g = _jpl_soft()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        r = synthesize(g, np.zeros((6, 6)), coupling="full", r_c=0.05, time_limit=2.0)
    check_invariants(g, r, r_c=0.05)


# Regression (review, fixed): D5b: the damping loop of _face_refinement ('while True: cho_factor ... except
# LinAlgError: mu *= 10') has no bound and no deadline check: with a LAPACK whose potrf reports NaN pivots
# (reference LAPACK; emulated here) the NaN Hessian of the zero target loops forever
def test_face_refinement_damping_loop_is_bounded(monkeypatch):
    real = scipy.linalg.cho_factor
    calls = [0]

    def strict_cho_factor(a, *args, **kwargs):
        if not np.all(np.isfinite(a)):
            calls[0] += 1
            if calls[0] > 20000:
                raise RuntimeError("unbounded damping loop in _face_refinement (20000 failed factorizations)")
            raise np.linalg.LinAlgError("non-finite matrix")
        return real(a, *args, **kwargs)

    monkeypatch.setattr(scipy.linalg, "cho_factor", strict_cho_factor)
    g = _jpl_soft()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = synthesize(g, np.zeros((6, 6)), coupling="full", r_c=0.05, time_limit=1.0)
    assert r.time <= 1.5


# Regression (review, fixed): D6 (pre-existing, every version since the fit-phase/phase-2 split): a start point
# that already fits to rel 6.4e-7 (<= 1e-6, 'exact') but not to the 1e-7 the phases aim at goes to phase 2, whose
# rho-weighted optimum misses by 2.4e-2, and 'closest' is returned
def test_an_exact_start_is_not_reported_closest():
    g = five_bar_grasp("frictionless", seed=1)
    eps = _default_eps(g)
    mask = coupling_mask(g, "intra")
    K_gen = np.where(mask, _random_pd(np.random.default_rng(0), 4, float(np.mean(np.diag(g.joint_stiffness)))), 0.0)
    K_d = _indefinite(_forward(g, K_gen))
    r = synthesize(g, K_d, coupling="intra", r_c=0.03)
    assert r.status == "exact"
    r2 = synthesize(g.with_joint_stiffness(r.K_theta), K_d, coupling="intra", r_c=0.03, pd_margin=eps)
    check_invariants(g, r2, eps=eps, r_c=0.03)
    assert r2.status == "exact", r2.message


# Regression (review, fixed): D7 (pre-existing; worsened by 00d6b9e from rel 2.7e-5 to 2.5e-4): a reachable target
# near the PD face (restarting from the result reaches it exactly) was reported 'closest'; the phase-2 polish now
# ends with the least-effort SQP, whose equality constraints finish the fit
def test_reachable_pd_face_target_is_exact():
    g = five_bar_grasp("frictionless", seed=1)
    mask = coupling_mask(g, "full")
    K_gen = np.where(mask, _random_pd(np.random.default_rng(1), 4, float(np.mean(np.diag(g.joint_stiffness)))), 0.0)
    r = synthesize(g, _indefinite(_forward(g, K_gen)), coupling="full", r_c=0.03)
    check_invariants(g, r, r_c=0.03)
    assert r.status == "exact", r.message


# Regression (review, fixed): D8 (pre-existing): rigid contacts that lock the fingers return status 'infeasible'
# with a NaN K_e and a message blaming the preload (there is none), instead of the SingularConfigurationError that
# synthesize's docstring promises and grasp_stiffness raises
def test_rigid_locked_contacts_raise_singular_configuration():
    g = jpl_rivet_grasp("complete", compliance=False)
    with pytest.raises(pg.SingularConfigurationError):
        synthesize(g, np.eye(6))


# Regression (review): Allegro with "none" coupling missed reachable diagonal targets (closest at rel 5e-5 / 1.3e-6):
# near convergence the fit gradient was ~1e-12 and proxsuite, whose tolerances are absolute, accepted the warm start
# after one iteration. The QPs are now posed in the normalised step from the warm start.
@pytest.mark.parametrize("seed", [0, 1])
def test_allegro_diagonal_coupling_reaches_a_reachable_target(seed):
    g = allegro_grasp(seed=seed)
    rng = np.random.default_rng(seed)
    K = np.diag(rng.uniform(0.5, 2.0, g.n_joints)) * float(np.mean(np.diag(g.joint_stiffness)))
    r = synthesize(g, _forward(g, K), coupling="none", r_c=0.05, regularization=0.0)
    check_invariants(g, r, r_c=0.05)
    assert r.status == "exact", r.message


def test_a_numerically_singular_pd_margin_is_refused():
    """A margin below 1e-9 of the joint-stiffness scale gives K_θ that the forward procedure rejects as singular
    (review finding): refused up front with a message saying what to use."""
    g = jpl_rivet_grasp(kind="complete", preload=1.0)
    with pytest.raises(pg.InvalidGraspError, match="pd_margin"):
        synthesize(g, _forward(g, g.joint_stiffness), pd_margin=1e-12)


# Regression (issue 13 item 9): achievable targets on the Allegro hand with diagonal coupling came back 'closest'
# (relative residual 6.8e-5 and 7.4e-5) with the message "the achievable set does not contain the target", one of
# them exact with regularization=0. The fit's Jacobian has singular values down to 1e-6 of the largest and
# K_e(K_theta) is curved along those directions: the Gauss-Newton fit crawls or stops near a spurious stationary
# point, and the closest phase lets rho pull K_theta along the cheap directions. A closest result whose fit phase
# came within 1e-4 now gets the fit once more from the start with Newton's model.
@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("regularization", [1e-6, 0.0])
def test_allegro_diagonal_coupling_reaches_a_random_achievable_target(seed, regularization):
    g = allegro_grasp(seed=0)
    m = g.n_joints
    mask = coupling_mask(g, "none")
    rng = np.random.default_rng(900 + seed)
    A = rng.normal(size=(m, m)) * 0.3
    K_gen = np.where(mask, A @ A.T + np.diag(rng.uniform(0.5, 2.0, m)), 0.0) * float(np.mean(np.diag(g.joint_stiffness)))
    r = synthesize(g, _forward(g, K_gen), coupling="none", r_c=0.05, regularization=regularization)
    check_invariants(g, r, r_c=0.05)
    assert r.status == "exact", r.message
