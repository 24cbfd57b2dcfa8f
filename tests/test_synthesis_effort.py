"""Least-effort tie-break of :func:`pingrasp.synthesize` against an independent reference (SPEC §3).

For an achievable target the regularisation ρ‖K_θ‖² is only a tie-break, so the result must be (to a relative
1e-5) the least-effort exact fit

    min ‖K_θ‖_F²  s.t.  S (K_e(K_θ) − K_d) Sᵀ = 0 (on what the joints control),  λ_min(K_θ) ≥ ε,
                        K_θ in the coupling pattern,  the grasp well posed (a stable minimum),

with S = scaling_matrix(r_c, d) and ε the default pd_margin, 1e-3 · mean(diag(grasp.joint_stiffness)).
The reference below solves this problem with scipy's SLSQP; it uses only the public forward model
(:func:`pingrasp.stiffness_terms`, :func:`pingrasp.grasp_stiffness`), never pingrasp.synthesis internals
(from there only the public :func:`~pingrasp.synthesis.coupling_mask`, for the pattern).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.optimize

import pingrasp as pg
from grasps import five_bar_grasp, jpl_rivet_grasp
from pingrasp.analysis import scaling_matrix
from pingrasp.synthesis import coupling_mask, synthesize

warnings.filterwarnings("ignore", category=pg.GraspWarning)

PLANAR_ROWS = np.array([0, 1, 5])     # planar twist rows of the joint motion Y (vx, vy, ωz)
EFFORT_RTOL = 1e-5                    # pingrasp may exceed the least effort by at most this (relative)
REF_FIT_TOL = 1e-7                    # the reference must reproduce the target to this (relative, scaled)
EXACT_TOL = 1e-6                      # SPEC: status "exact" means a relative residual ≤ 1e-6


def _effort(K):
    return float(np.sum(np.asarray(K) ** 2))


def _rel_fit(grasp, K_theta, K_d, r_c):
    """‖S (K_e − K_d) Sᵀ‖_F / ‖S K_d Sᵀ‖_F by the public forward procedure, and its well_posed flag."""
    gs = pg.grasp_stiffness(grasp, joint_stiffness=K_theta)
    S = scaling_matrix(r_c, K_d.shape[0])
    return float(np.linalg.norm(S @ (gs.K_e - K_d) @ S.T) / np.linalg.norm(S @ K_d @ S.T)), bool(gs.well_posed)


def _achievable_target(grasp, seed, mask):
    """(K_gen, K_d): a random PD K_θ in the coupling pattern and its forward K_e (as benchmarks/bench_synthesis.py
    ``_target``, masked so that the target is exactly achievable with that coupling)."""
    rng = np.random.default_rng(seed)
    m = grasp.n_joints
    A = rng.normal(size=(m, m)) * 0.3
    K = (A @ A.T + np.diag(rng.uniform(0.5, 2.0, m))) * float(np.mean(np.diag(grasp.joint_stiffness)))
    K = np.where(mask, K, 0.0)       # principal blocks of a PD matrix: still PD
    return K, pg.grasp_stiffness(grasp, joint_stiffness=K).K_e


# --------------------------------------------------------------------------------------------------------
# the independent reference
# --------------------------------------------------------------------------------------------------------

def least_effort_reference(grasp, K_d, mask, eps, r_c, K_gen, K_start, maxiter=500):
    """Least-effort exact fit by SLSQP over the free entries of K_θ (upper triangle of ``mask``).

    * objective ‖K_θ‖_F²;
    * equalities Qᵀ r(K_θ) = 0, r = vech(S (K_e − K_d) Sᵀ) (√2 off the diagonal, so ‖r‖ = ‖·‖_F) over
      ‖S K_d Sᵀ‖_F, Q an orthonormal basis of the range of ∂r/∂K_θ at K_gen (the generating K_θ, an exact
      fit). The Jacobian of r is rank deficient (entries the joints cannot set); only its rank-many range
      components are constrained (all of r would make SLSQP's subproblem singular). The full residual is
      checked afterwards;
    * inequalities λ_i(K_θ) ≥ ε for every eigenvalue (gradient v_i v_iᵀ), and a stability guard: the m-th
      largest eigenvalue of the KKT matrix 𝒦 (``terms.kkt_matrix``) stays ≥ 1e-6 × its value at K_gen. 𝒦 has
      the inertia (m, n, 0) of a stable grasp exactly while that eigenvalue is positive, so this keeps SLSQP
      from stepping across 𝒦 singular into algebraic "fits" at which the grasp is a saddle (seen on
      the Allegro grasp without it); it is inactive at the solutions here (checked by the caller via
      ``well_posed`` and the returned margin).

    dK_e = Yᵀ ΔK_θ Y (Y = ``terms.K_e(K)[1]``, planar rows [0, 1, 5]) gives the Jacobian analytically.
    The eigenvalue constraints rather than K_θ = L Lᵀ + ε I: on a PD face the Cholesky factor is rank
    deficient and SLSQP then creeps (thousands of iterations, 10-25 s per instance); with a single eigenvalue
    at ε, as in all cases here, λ_min is smooth there. Returns (K_θ, scipy result, info dict)."""
    terms = pg.stiffness_terms(grasp)
    d = K_d.shape[0]
    cols = PLANAR_ROWS if d == 3 else np.arange(6)
    S = scaling_matrix(r_c, d)
    Kd_s = S @ K_d @ S.T
    nd = float(np.linalg.norm(Kd_s))
    pa, pb = np.triu_indices(d)
    wv = np.where(pa == pb, 1.0, np.sqrt(2.0))
    m = mask.shape[0]
    I, J = np.nonzero(np.triu(mask))
    fro = np.where(I == J, 1.0, 2.0)             # ‖K‖_F² = Σ fro_k x_k²
    half = np.where(I == J, 0.5, 1.0)
    kap = float(np.mean(np.diag(K_gen)))           # variables x = K_θ entries / kap

    def unvech(x):
        K = np.zeros((m, m))
        K[I, J] = x
        K[J, I] = x
        return K * kap

    last = {}

    def residual(x):
        """(r, ∂r/∂x); a singular stiffness problem (a trial point of the line search) gets a large r."""
        try:
            K_e, Y, _ = terms.K_e(unvech(x))
        except pg.SingularConfigurationError:
            return np.full(pa.size, 1e3), last["A"]
        Ys = Y[:, cols] @ S.T
        r = (S @ K_e @ S.T - Kd_s)[pa, pb] * wv / nd
        Yi, Yj = Ys[I], Ys[J]
        A = (Yi[:, pa] * Yj[:, pb] + Yj[:, pa] * Yi[:, pb]).T * (wv / nd)[:, None] * (half * kap)[None, :]
        last["A"] = A
        return r, A

    def stability(x):
        w, U = np.linalg.eigh(terms.kkt_matrix(unvech(x)))
        k = w.size - m                              # ascending order: the m-th largest eigenvalue
        return float(w[k]), U[:m, k]

    x_gen = K_gen[I, J] / kap
    U, sv, _ = np.linalg.svd(residual(x_gen)[1], full_matrices=False)
    rank = int(np.sum(sv > 1e-9 * sv[0]))
    Q = U[:, :rank]
    stab0 = stability(x_gen)[0]
    assert stab0 > 0, "the generating K_theta must give a stable grasp"
    delta = 1e-6 * stab0

    def c_ineq(x):
        return np.r_[(np.linalg.eigvalsh(unvech(x)) - eps) / kap, (stability(x)[0] - delta) / stab0]

    def c_ineq_jac(x):
        _, V = np.linalg.eigh(unvech(x))
        _, u = stability(x)
        return np.vstack([(V[I] * V[J] * fro[:, None]).T, (u[I] * u[J] * fro * kap / stab0)[None]])

    def f(x):
        return float(np.sum(fro * x * x)) / m, 2.0 * fro * x / m

    res = scipy.optimize.minimize(
        f, K_start[I, J] / kap, jac=True, method="SLSQP",
        constraints=[dict(type="eq", fun=lambda x: Q.T @ residual(x)[0], jac=lambda x: Q.T @ residual(x)[1]),
                     dict(type="ineq", fun=c_ineq, jac=c_ineq_jac)],
        options=dict(maxiter=maxiter, ftol=1e-14))
    K = unvech(res.x)
    info = dict(rank=rank, n_free=int(I.size), stability=stability(res.x)[0], stability_guard=delta)
    return 0.5 * (K + K.T), res, info


# --------------------------------------------------------------------------------------------------------
# the comparison
# --------------------------------------------------------------------------------------------------------

CASES = [
    # id, grasp builder, coupling, r_c, target seed
    ("jpl_soft-full-s11", lambda: jpl_rivet_grasp("soft", preload=1.0), "full", 0.05, 11),
    ("jpl_soft-full-s12", lambda: jpl_rivet_grasp("soft", preload=1.0), "full", 0.05, 12),
    ("jpl_soft-intra-s11", lambda: jpl_rivet_grasp("soft", preload=1.0), "intra", 0.05, 11),
    ("jpl_soft-intra-s12", lambda: jpl_rivet_grasp("soft", preload=1.0), "intra", 0.05, 12),
    ("five_bar-full-s11", lambda: five_bar_grasp(seed=1), "full", 0.03, 11),
    ("five_bar-full-s12", lambda: five_bar_grasp(seed=1), "full", 0.03, 12),
    ("five_bar-intra-s11", lambda: five_bar_grasp(seed=1), "intra", 0.03, 11),
]


def _check_reference(grasp, K_ref, res, info, K_d, mask, eps, r_c, label):
    """The reference solution is an admissible exact fit (else the comparison would prove nothing)."""
    assert res.success, f"reference ({label}) did not converge: {res.message}"
    fit, well_posed = _rel_fit(grasp, K_ref, K_d, r_c)
    assert fit <= REF_FIT_TOL, f"reference ({label}) misses the target: relative fit {fit:.3g}"
    assert well_posed and info["stability"] > 10 * info["stability_guard"], \
        f"reference ({label}) at the stability guard: {info}"
    lam = np.linalg.eigvalsh(K_ref)
    assert lam[0] >= eps * (1 - 1e-7), f"reference ({label}) violates the PD margin: {lam[0]:.6g} < {eps:.6g}"
    # eigenvalue constraints are smooth only with a single eigenvalue on the face
    assert lam[1] > 2 * eps, f"reference ({label}) has several eigenvalues at the PD face: {lam[:3] / eps}"
    assert np.all(K_ref[~mask] == 0.0)
    return fit


@pytest.mark.parametrize("name,build,coupling,r_c,seed", CASES, ids=[c[0] for c in CASES])
def test_exact_target_gives_least_effort_fit(name, build, coupling, r_c, seed):
    """An achievable target: pingrasp's K_θ is admissible, reproduces the target and its effort ‖K_θ‖_F² is
    within 1e-5 (relative) of the least-effort exact fit found by the independent SLSQP reference, started from
    the generating K_θ and from pingrasp's result made stiffer (the smaller of the two is the reference).

    Also checks that the reference is an admissible exact fit (fit ≤ 1e-7, PD margin, stable, pattern) and that
    it is not trivial: the generating K_θ, an exact fit too, needs more effort than the tolerance allows (by
    7.7e-5 relative on the five-bar 'intra' case, where only one direction of K_θ is free, by 0.8-47 % on the
    others), so returning it instead of the least-effort fit fails here; so does pingrasp without its tie-break
    (``effort_rounds=0`` or ``regularization=0``: 0.1-5 % more effort on 6 of the 7 cases)."""
    g = build()
    mask = coupling_mask(g, coupling)
    m = g.n_joints
    eps = 1e-3 * float(np.mean(np.diag(g.joint_stiffness)))     # the default pd_margin
    K_gen, K_d = _achievable_target(g, seed, mask)

    r = synthesize(g, K_d, coupling=coupling, r_c=r_c)
    assert r.status == "exact", r.message
    assert np.array_equal(r.coupling_mask, mask)
    assert np.array_equal(r.K_theta, r.K_theta.T)
    assert np.all(r.K_theta[~mask] == 0.0)
    assert np.linalg.eigvalsh(r.K_theta)[0] >= eps * (1 - 1e-9)
    fit_pg, well_posed = _rel_fit(g, r.K_theta, K_d, r_c)       # independent forward of the returned K_θ
    assert fit_pg <= EXACT_TOL and well_posed
    K_e = pg.grasp_stiffness(g, joint_stiffness=r.K_theta).K_e
    assert np.allclose(r.K_e, K_e, rtol=1e-9, atol=1e-9 * np.abs(K_e).max())
    assert r.relative_residual <= EXACT_TOL
    E_pg = _effort(r.K_theta)

    # references: from the generating K_θ, and from pingrasp's K_θ plus a PSD pattern perturbation (1 % of the
    # mean servo stiffness), so that it has to come back down and does not just stop at pingrasp's point
    rng = np.random.default_rng(1000 + seed)
    B = rng.normal(size=(m, m))
    K_pert = r.K_theta + 0.01 * float(np.mean(np.diag(K_gen))) * np.where(mask, B @ B.T / m, 0.0)
    refs = {}
    for label, K_start in (("from K_gen", K_gen), ("from pingrasp + perturbation", K_pert)):
        K_ref, res, info = least_effort_reference(g, K_d, mask, eps, r_c, K_gen, K_start)
        fit_ref = _check_reference(g, K_ref, res, info, K_d, mask, eps, r_c, label)
        refs[label] = (_effort(K_ref), fit_ref)
    E_ref = min(E for E, _ in refs.values())
    summary = (f"{name}: pingrasp effort {E_pg:.12g} (fit {fit_pg:.2g}), reference "
               + ", ".join(f"{k}: {E:.12g} (fit {f:.2g})" for k, (E, f) in refs.items())
               + f"; gap (E_pg - E_ref)/E_ref = {(E_pg - E_ref) / E_ref:.3g}")

    assert _effort(K_gen) > E_ref * (1 + 2 * EFFORT_RTOL), "reference did not improve on the generating fit: " + summary
    assert E_pg <= E_ref * (1 + EFFORT_RTOL), "pingrasp needs more effort than the least-effort fit: " + summary
