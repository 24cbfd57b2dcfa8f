"""The SDP case of :func:`pingrasp.synthesize` (rigid contacts, square B: K_e affine in K_θ) and its interior-point
method, against independent references:

* cvxpy + Clarabel (optional, ``pytest.importorskip``) on the same problem, written here from SPEC §3 with only the
  public forward model (:func:`pingrasp.stiffness_terms`): one SDP when K_e is affine in K_θ, a sequential SDP
  (Levenberg–Marquardt on dK_e = Yᵀ ΔK_θ Y, each step an SDP) otherwise — :func:`sdp_reference`, also used by
  ``benchmarks/bench_synthesis.py``;
* scipy L-BFGS-B on K_θ = L Lᵀ + ε I (``reference_synthesis`` of tests/test_synthesis.py) for closest results;
* scipy SLSQP least effort (``least_effort_reference`` of tests/test_synthesis_effort.py) for exact results;
* brute-force traces for the Newton matrix of the interior-point method.

(The interior-point module is imported inside the tests that use it, so that the benchmark can import
:func:`sdp_reference` when it measures an older pingrasp.)
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest

import pingrasp as pg
from grasps import allegro_grasp, five_bar_grasp, jpl_rivet_grasp
from pingrasp.analysis import scaling_matrix
from pingrasp.synthesis import coupling_mask, synthesize
from pingrasp.synthesis.pattern import FreeEntries
from test_synthesis import reference_synthesis
from test_synthesis_edge import _forward, _random_pd, check_invariants
from test_synthesis_effort import least_effort_reference

warnings.filterwarnings("ignore", category=pg.GraspWarning)

PLANAR_ROWS = np.array([0, 1, 5])


# --------------------------------------------------------------------------------------------------------
# the cvxpy reference (SPEC §3 from the public forward model)
# --------------------------------------------------------------------------------------------------------

def affine_grasp(grasp) -> bool:
    """Rigid contacts and a square, non-singular B: Y = B⁻¹D does not depend on K_θ, K_e is affine in K_θ."""
    t = pg.stiffness_terms(grasp)
    return bool(not np.any(t.C) and t.B.shape[0] == t.B.shape[1] and np.linalg.matrix_rank(t.B) == t.B.shape[0])


def sdp_reference(grasp, K_d, mask, rho, eps, r_c=None, bounds=None, exact=False, max_outer=200, tol=1e-10,
                  solver_opts=None):
    """min ‖S (K_e(K) − K_d) Sᵀ‖_F² + ρ ‖K‖_F² over symmetric K in ``mask``, K ⪰ ε I, lo ≤ diag K ≤ hi, by cvxpy +
    Clarabel (``exact``: min ‖K‖_F² s.t. S K_e Sᵀ = S K_d Sᵀ instead, affine grasps only).

    K_e(K) = K_e(K_k) + Y_kᵀ (K − K_k) Y_k to first order (Y the joint motion of the forward solve); for an affine
    grasp this is exact and one SDP solves the problem, otherwise a Levenberg–Marquardt sequence of SDPs
    (damping λ ‖K − K_k‖², λ ×1/3 on a decrease of F, ×10 otherwise) until F decreases by less than ``tol``
    relative. Variables in units of κ = mean diag of the grasp's K_θ, objective over ‖S K_d Sᵀ‖². The problem is
    built once with cvxpy parameters (DPP) and re-solved.

    Clarabel meets K ⪰ εI only to its tolerance: the returned K has λ_min lifted to ε (K + (ε − λ_min)⁺ I, in
    the pattern), so that F is the objective of an admissible K.

    Returns (K, F, info): F the objective by the forward procedure, info = dict(outer=SDPs solved,
    solve=Clarabel's solve seconds in all, iterations=Clarabel iterations in all, wall=seconds in all,
    trace=[(seconds so far, F)] per accepted step).
    """
    import cvxpy as cp
    t_start = time.perf_counter()
    terms = pg.stiffness_terms(grasp)
    d = K_d.shape[0]
    cols = PLANAR_ROWS if d == 3 else np.arange(6)
    S = np.eye(d) if r_c is None else scaling_matrix(r_c, d)
    m = mask.shape[0]
    pa, pb = np.triu_indices(d)
    wv = np.where(pa == pb, 1.0, np.sqrt(2.0))
    Kd_s = S @ K_d @ S.T
    F_s = float(np.sum(Kd_s ** 2))
    K0 = np.where(mask, np.asarray(grasp.joint_stiffness, float), 0.0)
    kap = float(np.mean(np.diag(K0)))

    def forward(K):
        K_e, Y, _ = terms.K_e(K)
        Ys = Y[:, cols] @ S.T
        r = (S @ K_e @ S.T - Kd_s)[pa, pb] * wv
        # ∂r/∂vec(X) (X = K / κ, vec column-major): entry (p, q) of Ysᵀ X Ys = Σ_ij Ys[i, p] X_ij Ys[j, q]
        A = np.einsum("ip,jq->pqji", Ys, Ys)[pa, pb].reshape(pa.size, m * m) * (wv * kap)[:, None]
        return r, A

    X = cp.Variable((m, m), symmetric=True)
    xv = cp.vec(X, order="F")
    cons = [X - (eps / kap) * np.eye(m) >> 0]
    zi, zj = np.nonzero(np.triu(~mask))
    if zi.size:
        cons.append(xv[zi + zj * m] == 0)
    if bounds is not None:
        lo, hi = (np.broadcast_to(np.asarray(-np.inf if b is None else b, float), (m,)) for b in bounds)
        ok = np.isfinite(lo)
        if ok.any():
            cons.append(cp.diag(X)[np.nonzero(ok)[0]] >= lo[ok] / kap)
        ok = np.isfinite(hi)
        if ok.any():
            cons.append(cp.diag(X)[np.nonzero(ok)[0]] <= hi[ok] / kap)
    A_p = cp.Parameter((pa.size, m * m))
    c_p = cp.Parameter(pa.size)
    # damping λ‖X − X_k‖² as ‖√λ X − √λ X_k‖² with both √λ and √λ X_k parameters (DPP)
    sq_lam = cp.Parameter(nonneg=True)
    sq_lam_Xk = cp.Parameter((m, m), symmetric=True)
    rho_z = rho * kap ** 2 / F_s
    if exact:
        prob = cp.Problem(cp.Minimize(cp.sum_squares(X)), cons + [A_p @ xv + c_p == 0])
    else:
        prob = cp.Problem(cp.Minimize(cp.sum_squares(A_p @ xv + c_p) / F_s + rho_z * cp.sum_squares(X)
                                      + cp.sum_squares(sq_lam * X - sq_lam_Xk)), cons)
    opts = dict(solver_opts or {})
    affine = affine_grasp(grasp)
    if exact and not affine:
        raise ValueError("exact=True needs an affine grasp")

    def objective(K):
        r, _ = forward(K)
        return float(r @ r + rho * np.sum(K * K))

    def admissible(K):
        lam_min = float(np.linalg.eigvalsh(K)[0])
        return K + max(eps - lam_min, 0.0) * np.eye(m)

    K, F = K0, objective(K0)
    info = dict(outer=0, solve=0.0, iterations=0, trace=[])
    lam_v = 0.0 if affine else 1e-4
    for _ in range(max_outer):
        r, A = forward(K)
        A_p.value, c_p.value = A, r - A @ (K.ravel(order="F") / kap)
        sq_lam.value = np.sqrt(lam_v)
        sq_lam_Xk.value = np.sqrt(lam_v) * K / kap
        prob.solve(solver="CLARABEL", **opts)
        info["outer"] += 1
        info["solve"] += prob.solver_stats.solve_time
        info["iterations"] += prob.solver_stats.num_iters
        if X.value is None:
            break
        K_new = admissible(np.where(mask, kap * 0.5 * (X.value + X.value.T), 0.0))
        if affine:
            K, F = K_new, objective(K_new)
            info["trace"].append((time.perf_counter() - t_start, F))
            break
        F_new = objective(K_new)
        if F_new < F:
            converged = F - F_new <= tol * F
            K, F = K_new, F_new
            info["trace"].append((time.perf_counter() - t_start, F))
            lam_v /= 3.0
            if converged:
                break
        else:
            lam_v *= 10.0
            if lam_v > 1e8:
                break
    info["wall"] = time.perf_counter() - t_start
    return K, F, info


def _indefinite(K_e):
    w, V = np.linalg.eigh(K_e)
    w[0] = -0.5 * abs(w[1])
    return V @ np.diag(w) @ V.T


def _eps(grasp):
    return 1e-3 * float(np.mean(np.diag(grasp.joint_stiffness)))


def _objective(grasp, K, K_d, r_c, rho):
    """F = ‖S (K_e − K_d) Sᵀ‖² + ρ‖K‖², recomputed by the public forward procedure."""
    S = scaling_matrix(r_c, K_d.shape[0])
    E = S @ (_forward(grasp, K) - K_d) @ S.T
    return float(np.sum(E * E) + rho * np.sum(K * K))


def _rel_fit(grasp, K, K_d, r_c):
    """‖S (K_e − K_d) Sᵀ‖ / ‖S K_d Sᵀ‖ by the public forward procedure, and its well_posed flag."""
    gs = pg.grasp_stiffness(grasp, joint_stiffness=K)
    S = scaling_matrix(r_c, K_d.shape[0])
    return float(np.linalg.norm(S @ (gs.K_e - K_d) @ S.T) / np.linalg.norm(S @ K_d @ S.T)), bool(gs.well_posed)


def _allegro_rigid(seed=0):
    """Four soft fingertip contacts, rigid (16 constraint rows for 16 joints): the SDP case of issue 11."""
    return allegro_grasp(seed=seed, kinds=("soft",) * 4, compliance="none")


def _five_rigid(seed=3):
    return five_bar_grasp(compliance=False, seed=seed)


def _jpl_point_rigid():
    return jpl_rivet_grasp("point", compliance=False)


@pytest.fixture(params=["cuts", "interior_point"])
def least_effort_path(request, monkeypatch):
    """Reachable targets: the least-effort SDP by PD cuts (the first try), or by the interior-point method (the
    cuts switched off, as when they do not end inside the cone)."""
    if request.param == "interior_point":
        import dataclasses

        from pingrasp.synthesis import driver
        tol = driver.TOLERANCES
        monkeypatch.setattr(driver, "TOLERANCES", dataclasses.replace(tol, sdp=dataclasses.replace(tol.sdp, cut_rounds=0)))
    return request.param


@pytest.fixture
def sdp_calls(monkeypatch):
    """Counts the runs of the SDP path (so that a test knows which path produced its result)."""
    from pingrasp.synthesis import sdp
    calls = []
    real = sdp.AffineSynthesis.run

    def run(self):
        out = real(self)
        calls.append(out)
        return out

    monkeypatch.setattr(sdp.AffineSynthesis, "run", run)
    return calls


# --------------------------------------------------------------------------------------------------------
# the interior-point method itself
# --------------------------------------------------------------------------------------------------------

def _masks(m):
    full = np.ones((m, m), bool)
    blocks = np.zeros((m, m), bool)
    blocks[:3, :3] = blocks[3:5, 3:5] = blocks[5:, 5:] = True          # 3 + 2 + 1: two LMI blocks and a bound
    i = np.arange(m)
    tri = np.abs(i[:, None] - i[None, :]) <= 1                          # not block-diagonal: one LMI
    return {"full": full, "blocks": blocks, "tridiagonal": tri, "diagonal": np.eye(m, dtype=bool)}


@pytest.mark.parametrize("pattern", ["full", "blocks", "tridiagonal", "diagonal"])
def test_newton_matrix_is_the_trace_form(pattern):
    """M_kl = tr(E_k G E_l Z), the HKM Newton term, against a loop over the basis matrices."""
    from pingrasp.synthesis.interior_point import lmi_newton_matrix
    p = FreeEntries(_masks(5)[pattern])
    rng = np.random.default_rng(1)
    G, Z = (_random_pd(rng, 5, 1.0) for _ in range(2))
    basis = [p.unvech(np.eye(p.n)[k]) for k in range(p.n)]
    M_ref = np.array([[np.trace(a @ G @ b @ Z) for b in basis] for a in basis])
    assert np.allclose(lmi_newton_matrix(p, G, Z), M_ref, rtol=1e-12, atol=1e-12 * np.abs(M_ref).max())


def _cvxpy_lmi_qp(prob, p, mask):
    cp = pytest.importorskip("cvxpy")
    z = cp.Variable(p.n)
    basis = [p.unvech(np.eye(p.n)[k]) for k in range(p.n)]
    X = sum(z[k] * basis[k] for k in range(p.n))
    cons = [X - prob.margin * np.eye(p.m) >> 0]
    for lim, sign in ((prob.lb, 1.0), (prob.ub, -1.0)):
        if lim is not None:
            ok = np.isfinite(lim)
            cons.append(sign * z[prob.box[ok]] >= sign * lim[ok])
    if prob.E is not None:
        cons.append(prob.E @ z == prob.e)
    pr = cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(prob.H)) + prob.g @ z), cons)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pr.solve(solver="CLARABEL", tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)
    return pr.value


@pytest.mark.parametrize("pattern", ["full", "blocks", "tridiagonal", "diagonal"])
@pytest.mark.parametrize("equalities", [False, True])
def test_interior_point_matches_cvxpy(pattern, equalities):
    """Random convex QPs over the PD cone of a pattern, with bounds on the diagonal (one lower bound above the
    margin, one below it, upper bounds) and optionally 3 equalities: the same optimum as Clarabel to 1e-8, and
    every iterate strictly inside the cone."""
    from pingrasp.synthesis.interior_point import LMIProblem, solve_lmi_qp
    m = 6
    mask = _masks(m)[pattern]
    p = FreeEntries(mask)
    rng = np.random.default_rng(7)
    A = rng.normal(size=(8, p.n))
    E = e = None
    if equalities:
        E = np.linalg.qr(rng.normal(size=(p.n, 3)))[0].T
        e = E @ p.vech(np.diag(rng.uniform(1.0, 2.0, m)))
    lb = np.full(m, 0.5)
    lb[0] = -np.inf
    lb[1] = 0.05                                   # below the margin: implied by the cone
    prob = LMIProblem(H=2 * (A.T @ A + 1e-4 * np.diag(p.fro)), g=5 * rng.normal(size=p.n), margin=0.1, E=E, e=e,
                      box=p.dpos, lb=lb, ub=np.full(m, 3.0))
    sol = solve_lmi_qp(prob, p, p.vech(1.5 * np.eye(m)))
    assert sol.status == "solved", sol.message
    f_ref = _cvxpy_lmi_qp(prob, p, mask)
    f = prob.objective(sol.z)
    assert f == pytest.approx(f_ref, rel=1e-8, abs=1e-8)
    K = p.unvech(sol.z)
    assert np.linalg.eigvalsh(K)[0] > 0.1
    assert np.all(K.diagonal()[2:] > 0.5) and np.all(K.diagonal() < 3.0)
    if equalities:
        assert np.abs(E @ sol.z - e).max() <= 1e-9
    # the face point (purification; not for the tridiagonal pattern, where it would leave the pattern): no worse,
    # and on the margin where the cone is active
    lam = np.linalg.eigvalsh(K)[0]
    if sol.z_face is not None and not equalities:
        assert prob.objective(sol.z_face) <= f + 1e-9 * abs(f)
        if lam - 0.1 < 1e-4 and pattern != "tridiagonal":
            assert abs(np.linalg.eigvalsh(p.unvech(sol.z_face))[0] - 0.1) <= 1e-12


def test_interior_point_reports_infeasible_equalities():
    """E z = e with no PD solution (the trace fixed below m·margin): no 'solved', the iterate stays in the cone."""
    from pingrasp.synthesis.interior_point import LMIProblem, solve_lmi_qp
    p = FreeEntries(np.ones((3, 3), bool))
    E = np.zeros((1, p.n))
    E[0, p.dpos] = 1.0 / np.sqrt(3.0)                       # trace / √3
    prob = LMIProblem(H=np.diag(2.0 * p.fro), g=np.zeros(p.n), margin=1.0, E=E, e=np.array([2.0 / np.sqrt(3.0)]))
    sol = solve_lmi_qp(prob, p, p.vech(2.0 * np.eye(3)))
    assert sol.status in ("stalled", "max_iter")
    assert np.linalg.eigvalsh(p.unvech(sol.z))[0] > 1.0


def test_interior_point_refuses_a_start_outside_the_cone():
    from pingrasp.synthesis.interior_point import LMIProblem, solve_lmi_qp
    p = FreeEntries(np.ones((2, 2), bool))
    sol = solve_lmi_qp(LMIProblem(H=np.eye(3), g=np.zeros(3), margin=1.0), p, np.array([0.5, 0.0, 2.0]))
    assert sol.status == "stalled" and "start" in sol.message


# --------------------------------------------------------------------------------------------------------
# synthesize on affine grasps: the SDP path against the references
# --------------------------------------------------------------------------------------------------------

def test_the_test_grasps_are_affine():
    """The grasps of this file are the SDP case (and the compliant ones are not)."""
    assert all(affine_grasp(b()) for b in (_allegro_rigid, _five_rigid, _jpl_point_rigid))
    assert not affine_grasp(allegro_grasp(seed=0)) and not affine_grasp(jpl_rivet_grasp(preload=1.0))


CLOSEST = [
    # id, grasp, coupling, target: "indef" (a negative eigenvalue: PD face active), "full" (PD, made by a fully
    # coupled K_θ, out of reach of a block pattern)
    ("five-none-indef", _five_rigid, "none", "indef"),
    ("five-intra-indef", _five_rigid, "intra", "indef"),
    ("five-full-indef", _five_rigid, "full", "indef"),
    ("five-intra-full-target", _five_rigid, "intra", "full"),
    ("jpl-point-full-indef", _jpl_point_rigid, "full", "indef"),
    ("jpl-point-none-full-target", _jpl_point_rigid, "none", "full"),
]


def _closest_target(g, kind, seed=3):
    K_e = _forward(g, _random_pd(np.random.default_rng(seed), g.n_joints, float(np.mean(np.diag(g.joint_stiffness)))))
    return _indefinite(K_e) if kind == "indef" else K_e


@pytest.mark.parametrize("name,build,coupling,kind", CLOSEST, ids=[c[0] for c in CLOSEST])
def test_sdp_closest_matches_the_cholesky_reference(name, build, coupling, kind, sdp_calls):
    """Unreachable targets: the interior-point result has the objective of the independent L-BFGS-B reference
    (to 1e-6 relative, never worse), PD margin, pattern and status as every synthesis result."""
    g = build()
    K_d = _closest_target(g, kind)
    r = synthesize(g, K_d, coupling=coupling, r_c=0.05)
    assert sdp_calls and sdp_calls[-1] is not None           # the SDP path produced the result
    check_invariants(g, r, r_c=0.05)
    assert r.status == "closest" and r.cuts == 0
    F_ours = _objective(g, r.K_theta, K_d, 0.05, r.rho)
    assert F_ours == pytest.approx(r.objective, rel=1e-9)
    _, F_ref, _ = reference_synthesis(g, K_d, r.coupling_mask, r.rho, _eps(g), r_c=0.05)
    assert (F_ours - F_ref) / F_ref <= 1e-6
    if kind == "indef":
        assert r.pd_active


@pytest.mark.parametrize("coupling", ["full", "intra"])
def test_sdp_allegro_indefinite_target_matches_cvxpy(coupling, sdp_calls):
    """The case of issue 11: Allegro, 4 rigid soft contacts (16 × 16 K_θ, 136 free entries with full coupling),
    a target with a negative eigenvalue. Never worse than cvxpy + Clarabel's optimum (to 1e-6); the PD margin
    active."""
    pytest.importorskip("cvxpy")
    g = _allegro_rigid()
    K_d = _closest_target(g, "indef", seed=11)
    r = synthesize(g, K_d, coupling=coupling, r_c=0.05)
    assert sdp_calls and sdp_calls[-1] is not None
    check_invariants(g, r, r_c=0.05)
    assert r.status == "closest" and r.pd_active and "indefinite" in r.message
    K_ref, F_ref, _ = sdp_reference(g, K_d, r.coupling_mask, r.rho, _eps(g), r_c=0.05)
    F_ours = _objective(g, r.K_theta, K_d, 0.05, r.rho)
    assert (F_ours - F_ref) / F_ref <= 1e-6, (F_ours, F_ref)


def test_sdp_with_active_bounds_matches_cvxpy(sdp_calls):
    """Bounds on diag K_θ (an upper bound active, a lower bound above the margin) are part of the SDP."""
    pytest.importorskip("cvxpy")
    g = _five_rigid()
    K_d = 50 * _forward(g, g.joint_stiffness)
    bounds = ([0.5, 0.0, 0.5, 0.5], 2.0)
    r = synthesize(g, K_d, coupling="full", r_c=0.03, bounds=bounds)
    assert sdp_calls and sdp_calls[-1] is not None
    check_invariants(g, r, bounds=bounds, r_c=0.03)
    assert r.status == "closest" and r.bounds_active and "bound" in r.message
    _, F_ref, _ = sdp_reference(g, K_d, r.coupling_mask, r.rho, _eps(g), r_c=0.03,
                                bounds=bounds)
    assert (_objective(g, r.K_theta, K_d, 0.03, r.rho) - F_ref) / F_ref <= 1e-6


EXACT = [
    ("five-full", _five_rigid, "full", 0.03, 11),
    ("five-full-s12", _five_rigid, "full", 0.03, 12),
    ("jpl-point-full", _jpl_point_rigid, "full", 0.05, 11),
    ("jpl-point-intra", _jpl_point_rigid, "intra", 0.05, 12),
]


@pytest.mark.parametrize("name,build,coupling,r_c,seed", EXACT, ids=[c[0] for c in EXACT])
def test_sdp_exact_target_gives_the_least_effort_fit(name, build, coupling, r_c, seed, sdp_calls, least_effort_path):
    """Reachable targets: exact, and the effort ‖K_θ‖_F² within 1e-5 of the SLSQP least-effort reference of
    tests/test_synthesis_effort.py (which only sees the public forward model). SLSQP stops at its iteration limit
    on some of these (its step test, not its value: the efforts agree to 1e-10), so the reference is checked to be
    an admissible exact fit instead of trusting its flag."""
    g = build()
    mask = coupling_mask(g, coupling)
    rng = np.random.default_rng(seed)
    K_gen = np.where(mask, _random_pd(rng, g.n_joints, float(np.mean(np.diag(g.joint_stiffness)))), 0.0)
    K_d = _forward(g, K_gen)
    r = synthesize(g, K_d, coupling=coupling, r_c=r_c)
    assert sdp_calls and sdp_calls[-1] is not None
    check_invariants(g, r, r_c=r_c)
    assert r.status == "exact" and r.relative_residual <= 1e-7
    if least_effort_path == "interior_point":
        assert r.cuts == 0 and r.qp_iterations > 2 * r.qp_solves          # no QP: interior-point iterations
    K_ref, _, _ = least_effort_reference(g, K_d, mask, _eps(g), r_c, K_gen, K_gen)
    fit_ref, well_posed = _rel_fit(g, K_ref, K_d, r_c)
    assert fit_ref <= 1e-7 and well_posed and np.linalg.eigvalsh(K_ref)[0] >= _eps(g) * (1 - 1e-7)
    assert np.sum(K_gen ** 2) > np.sum(K_ref ** 2) * (1 + 1e-4)          # the tie-break matters here
    assert np.sum(r.K_theta ** 2) <= np.sum(K_ref ** 2) * (1 + 1e-5)


def test_sdp_allegro_reachable_target_is_the_least_effort_fit(sdp_calls, least_effort_path):
    """Allegro (136 free entries) round trip: exact, and the effort of cvxpy's least-effort exact fit (to 1e-6);
    the PD margin is active at the least-effort fit here."""
    pytest.importorskip("cvxpy")
    g = _allegro_rigid()
    K_gen = _random_pd(np.random.default_rng(5), 16, float(np.mean(np.diag(g.joint_stiffness))))
    K_d = _forward(g, K_gen)
    r = synthesize(g, K_d, coupling="full", r_c=0.05)
    assert sdp_calls and sdp_calls[-1] is not None
    check_invariants(g, r, r_c=0.05)
    assert r.status == "exact" and r.pd_active
    K_ref, _, _ = sdp_reference(g, K_d, r.coupling_mask, r.rho, _eps(g), r_c=0.05, exact=True)
    assert np.sum(r.K_theta ** 2) <= np.sum(K_ref ** 2) * (1 + 1e-6)
    assert np.sum(r.K_theta ** 2) < np.sum(K_gen ** 2)


def test_sdp_keeps_the_time_limit_and_the_margin():
    """A time limit shorter than the solve: an admissible K_θ (inside the cone: every iterate is), in time."""
    g = _allegro_rigid()
    K_d = _closest_target(g, "indef", seed=11)
    t0 = time.perf_counter()
    r = synthesize(g, K_d, coupling="full", r_c=0.05, time_limit=2e-3)
    assert time.perf_counter() - t0 < 0.5
    check_invariants(g, r, r_c=0.05)


def test_without_tie_break_the_iterative_run_is_used(sdp_calls):
    """regularization=0 or effort_rounds=0 ask for the first exact fit found: the iterative run, as before."""
    g = _five_rigid()
    K_d = _forward(g, 2.0 * np.asarray(g.joint_stiffness))
    for kw in (dict(regularization=0.0), dict(effort_rounds=0)):
        r = synthesize(g, K_d, coupling="full", r_c=0.03, **kw)
        assert r.status == "exact"
    assert not sdp_calls


EDGE = [
    # id, target, kwargs: the invariants of every synthesis result hold on the SDP path too
    ("zero-target", "zero", {}),
    ("weights-row-zero", "indef", dict(weights="row0")),
    ("r_c-none", "indef", dict(r_c=None)),
    ("large-margin", "indef", dict(pd_margin="2diag")),
    ("upper-bound-just-above-margin", "indef", dict(bounds="tight")),
    ("lower-bounds-active", "reach", dict(bounds="lower")),
    ("stiff-target", "stiff", {}),
]


@pytest.mark.parametrize("name,kind,kw", EDGE, ids=[c[0] for c in EDGE])
def test_sdp_edge_cases_keep_the_invariants(name, kind, kw, sdp_calls):
    """Hostile or degenerate input on an affine grasp: the invariants hold; a servo whose bounds leave no interior
    above the margin (upper bound within 1e-6 of it) has no interior-point start, and the iterative run answers."""
    g = _five_rigid()
    K_gen = _random_pd(np.random.default_rng(2), 4, float(np.mean(np.diag(g.joint_stiffness))))
    K_d = {"zero": np.zeros((3, 3)), "indef": _indefinite(_forward(g, K_gen)), "reach": _forward(g, K_gen),
           "stiff": 1e3 * _forward(g, K_gen)}[kind]
    kw = dict(kw)
    r_c = kw.pop("r_c", 0.03)
    eps = None
    if kw.get("pd_margin") == "2diag":
        eps = kw["pd_margin"] = 2.0 * float(np.min(np.diag(g.joint_stiffness)))
    weights = None
    if kw.pop("weights", None) == "row0":
        weights = np.ones((3, 3))
        weights[0, :] = weights[:, 0] = 0.0
    bounds = {"tight": (None, [1.0, 1.0, 1.0, 1.0000001 * _eps(g)]),
              "lower": (np.diag(K_gen) * [1.2, 0.0, 1.2, 0.0], None)}.get(kw.pop("bounds", None))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        r = synthesize(g, K_d, coupling="full", r_c=r_c, weights=weights, bounds=bounds, **kw)
    check_invariants(g, r, eps=eps, bounds=bounds, r_c=r_c, weights=weights)
    assert len(sdp_calls) == 1 and (sdp_calls[0] is None) == (name == "upper-bound-just-above-margin")
    if kind == "reach":
        assert r.status == "exact" and r.bounds_active
