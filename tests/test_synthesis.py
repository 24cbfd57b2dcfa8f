"""Reverse stiffness synthesis (thesis §3.5, SPEC §3): round trips, invariants, an independent reference,
Example 3.4's coupling argument, Table 3.3 and the closed-form baseline."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import scipy.optimize

import pingrasp as pg
from grasps import allegro_grasp, five_bar_grasp, jpl_rivet_grasp
from pingrasp.analysis import scaling_matrix
from pingrasp.errors import InfeasibleError, InvalidGraspError
from pingrasp.synthesis import (TABLE_3_3, TABLE_3_3_MEASURED, closed_form_synthesis, controllable_dimension, coupling_mask,
                                minimum_fingers, synthesize)

warnings.filterwarnings("ignore", category=pg.GraspWarning)


def _random_pd(rng, m, scale):
    A = rng.normal(size=(m, m)) * 0.3
    return (A @ A.T + np.diag(rng.uniform(0.5, 2.0, m))) * scale


def _forward(grasp, K):
    return pg.grasp_stiffness(grasp, joint_stiffness=K).K_e


def _rel(K, K_ref, r_c=None):
    S = np.eye(K.shape[0]) if r_c is None else scaling_matrix(r_c, K.shape[0])
    return np.linalg.norm(S @ (K - K_ref) @ S.T) / np.linalg.norm(S @ K_ref @ S.T)


# --------------------------------------------------------------------------------------------------------
# an independent reference: Cholesky parametrisation K = L Lᵀ + ε I, L block-lower-triangular, L-BFGS-B
# --------------------------------------------------------------------------------------------------------

def reference_synthesis(grasp, K_desired, mask, rho, eps, r_c=None, maxiter=20000):
    """min ‖S (K_e(K) − K_d) Sᵀ‖_F² + rho ‖K‖_F² over K = L Lᵀ + eps I (block-diagonal masks only).

    Independent of pingrasp.synthesis: its own parametrisation, gradient (dF/dK = 2 Ys E Ysᵀ + 2ρK with
    Y the joint motion of the forward solve, chained through L) and optimiser. Returns (K, F, scipy result)."""
    terms = pg.stiffness_terms(grasp)
    d = K_desired.shape[0]
    S = np.eye(d) if r_c is None else scaling_matrix(r_c, d)
    cols = np.array([0, 1, 5]) if d == 3 else np.arange(6)
    m = mask.shape[0]
    seen, blocks = np.zeros(m, bool), []
    for i in range(m):
        if not seen[i]:
            b = np.nonzero(mask[i])[0]
            seen[b] = True
            blocks.append(b)
    idx = [(b[i], b[j]) for b in blocks for i in range(len(b)) for j in range(i + 1)]
    rows, cl = np.array([a for a, _ in idx]), np.array([c for _, c in idx])
    Kd_s = S @ K_desired @ S.T

    def unpack(v):
        L = np.zeros((m, m))
        L[rows, cl] = v
        return L, L @ L.T + eps * np.eye(m)

    def f(v):
        L, K = unpack(v)
        try:
            Ke, Y, _ = terms.K_e(K)
        except pg.SingularConfigurationError:
            return 1e300, np.zeros_like(v)
        Ys = Y[:, cols] @ S.T
        E = S @ Ke @ S.T - Kd_s
        G = 2 * Ys @ E @ Ys.T + 2 * rho * K
        return float(np.sum(E * E) + rho * np.sum(K * K)), (2 * G @ L)[rows, cl]

    K0 = np.where(mask, np.asarray(grasp.joint_stiffness), 0.0)
    v0 = np.linalg.cholesky(K0 - 0.999 * eps * np.eye(m))[rows, cl]
    res = scipy.optimize.minimize(f, v0, jac=True, method="L-BFGS-B",
                                  options=dict(maxiter=maxiter, maxfun=2 * maxiter, ftol=1e-16, gtol=1e-14, maxcor=30))
    return unpack(res.x)[1], float(res.fun), res


# --------------------------------------------------------------------------------------------------------
# round trips
# --------------------------------------------------------------------------------------------------------

ROUND_TRIP = [
    ("jpl", lambda: jpl_rivet_grasp(), 0.05),
    ("jpl_soft_preload", lambda: jpl_rivet_grasp("soft", preload=1.0), 0.05),
    ("five_bar", lambda: five_bar_grasp(seed=1), 0.03),
    ("five_bar_rigid", lambda: five_bar_grasp(compliance=False, seed=2), 0.03),
    ("allegro", lambda: allegro_grasp(seed=0), 0.05),
]


@pytest.mark.parametrize("name,build,r_c", ROUND_TRIP, ids=[r[0] for r in ROUND_TRIP])
@pytest.mark.parametrize("seed", [0, 1])
def test_round_trip_exact(name, build, r_c, seed):
    g = build()
    rng = np.random.default_rng(100 + seed)
    K_true = _random_pd(rng, g.n_joints, float(np.mean(np.diag(g.joint_stiffness))))
    K_d = _forward(g, K_true)
    r = synthesize(g, K_d, coupling="full", r_c=r_c)
    assert r.status == "exact", r.message
    assert r.relative_residual <= 1e-6
    # independent forward check of the returned K_θ (K_J included)
    K_e = _forward(g, r.K_theta)
    assert _rel(K_e, K_d, r_c) <= 1e-6
    assert np.allclose(K_e, r.K_e, rtol=1e-9, atol=1e-9 * np.abs(K_e).max())
    assert r.min_eigenvalue >= 1e-3 * np.mean(np.diag(g.joint_stiffness)) * (1 - 1e-9)
    assert np.allclose(r.K_theta, r.K_theta.T)
    assert r.uncontrollable_fraction < 1e-6


def test_round_trip_with_coupling_pattern():
    """A target made by an intra-finger K_θ is reproduced with coupling 'intra' (pattern holds exactly)."""
    g = jpl_rivet_grasp("soft", preload=0.5)
    mask = coupling_mask(g, "intra")
    rng = np.random.default_rng(7)
    K_true = np.where(mask, _random_pd(rng, 6, 5.0), 0.0) + np.diag(rng.uniform(1, 2, 6))
    r = synthesize(g, _forward(g, K_true), coupling="intra", r_c=0.05)
    assert r.status == "exact", r.message
    assert np.all(r.K_theta[~mask] == 0.0)


# --------------------------------------------------------------------------------------------------------
# invariants: PD, coupling pattern, bounds; unachievable targets
# --------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("coupling", ["none", "intra", "full", "mask"])
def test_pd_and_pattern_always_hold(coupling):
    g = five_bar_grasp(seed=3)
    m = g.n_joints
    if coupling == "mask":    # a coupled-tendon style pattern: θ1 of both fingers coupled
        coupling = np.eye(m, dtype=bool)
        coupling[0, 2] = coupling[2, 0] = True
    mask = coupling_mask(g, coupling)
    K_e = _forward(g, _random_pd(np.random.default_rng(4), m, 1.0))
    w, V = np.linalg.eigh(K_e)
    targets = [K_e, V @ np.diag([-abs(w[1]), w[1], w[2]]) @ V.T, -K_e, 10 * K_e]
    eps = 0.05
    for K_d in targets:
        r = synthesize(g, K_d, coupling=coupling, r_c=0.03, pd_margin=eps, bounds=(0.1, 8.0), time_limit=1.0)
        assert r.status in ("exact", "closest")
        assert np.all(r.K_theta[~mask] == 0.0)
        assert np.array_equal(r.K_theta, r.K_theta.T)
        assert np.linalg.eigvalsh(r.K_theta)[0] >= eps * (1 - 1e-12)
        assert np.all(np.diag(r.K_theta) >= 0.1 - 1e-9) and np.all(np.diag(r.K_theta) <= 8.0 + 1e-9)
        assert r.time < 3.0       # bounded: degenerate PD faces stop at time_limit with an admissible K_θ


def test_indefinite_target_gives_closest_pd_and_says_why():
    g = jpl_rivet_grasp("soft", preload=1.0)
    K_e = _forward(g, g.joint_stiffness)
    K_d = K_e.copy()
    K_d[2, 2] = -K_d[2, 2]
    r = synthesize(g, K_d, coupling="full", r_c=0.05)
    assert r.status == "closest"
    assert r.relative_residual > 1e-3
    assert r.min_eigenvalue > 0
    assert "indefinite" in r.message and "\n" not in r.message
    d = r.as_dict()
    json.dumps(d)
    assert d["status"] == "closest" and len(d["K_theta"]) == 6


def test_bounds_and_errors():
    g = five_bar_grasp(seed=0)
    K_d = _forward(g, g.joint_stiffness)
    with pytest.raises(InfeasibleError, match="pd_margin"):
        synthesize(g, K_d, bounds=(0.0, 1e-3), pd_margin=0.1)
    with pytest.raises(InvalidGraspError, match="lower bound"):
        synthesize(g, K_d, bounds=([1, 1, 1, 1], [2, 0.5, 2, 2]))
    with pytest.raises(InvalidGraspError, match="symmetric"):
        synthesize(g, K_d + np.triu(np.ones((3, 3)), 1))
    with pytest.raises(InvalidGraspError, match="shape"):
        synthesize(g, np.eye(6))
    with pytest.raises(InvalidGraspError, match="diagonal"):
        synthesize(g, K_d, coupling=np.zeros((4, 4), bool))
    with pytest.raises(InvalidGraspError, match="coupling"):
        synthesize(g, K_d, coupling="tendon")
    # an upper bound that is active: the stiff target cannot be reached and the message says so
    r = synthesize(g, 50 * K_d, coupling="full", bounds=(None, 2.0))
    assert r.status == "closest" and r.bounds_active and "bound" in r.message
    assert np.all(np.diag(r.K_theta) <= 2.0 + 1e-9)


# --------------------------------------------------------------------------------------------------------
# independent reference (same objective to 1e-6)
# --------------------------------------------------------------------------------------------------------

REF_CASES = [
    ("five_rigid", lambda: five_bar_grasp(compliance=False, seed=3), "none", False),
    ("five_rigid", lambda: five_bar_grasp(compliance=False, seed=3), "intra", False),
    ("five_rigid", lambda: five_bar_grasp(compliance=False, seed=3), "none", True),
    ("five", lambda: five_bar_grasp(seed=3), "intra", False),
    ("five", lambda: five_bar_grasp(seed=3), "none", True),
    ("jpl_soft", lambda: jpl_rivet_grasp("soft", preload=1.0), "none", False),
    ("jpl_soft", lambda: jpl_rivet_grasp("soft", preload=1.0), "intra", True),
]


@pytest.mark.parametrize("name,build,coupling,indefinite", REF_CASES,
                         ids=[f"{c[0]}-{c[2]}-{'indef' if c[3] else 'pd'}" for c in REF_CASES])
def test_against_cholesky_reference(name, build, coupling, indefinite):
    g = build()
    rng = np.random.default_rng(3)
    m = g.n_joints
    K_e = _forward(g, _random_pd(rng, m, float(np.mean(np.diag(g.joint_stiffness)))))
    if indefinite:     # PD constraint active
        w, V = np.linalg.eigh(K_e)
        w[0] = -0.5 * abs(w[1])
        K_e = V @ np.diag(w) @ V.T
    r_c = 0.05
    r = synthesize(g, K_e, coupling=coupling, r_c=r_c)
    assert r.status == "closest"
    eps = 1e-3 * np.mean(np.diag(g.joint_stiffness))
    K_ref, F_ref, _ = reference_synthesis(g, K_e, r.coupling_mask, r.rho, eps, r_c=r_c)
    # our objective, recomputed independently from the returned K_θ
    S = scaling_matrix(r_c, K_e.shape[0])
    E = S @ (_forward(g, r.K_theta) - K_e) @ S.T
    F_ours = float(np.sum(E * E) + r.rho * np.sum(r.K_theta ** 2))
    assert F_ours == pytest.approx(r.objective, rel=1e-9)
    assert (F_ours - F_ref) / F_ref <= 1e-6
    if indefinite and name.startswith("five"):
        assert r.pd_active      # the negative eigenvalue of the target pushes K_θ onto λ_min = ε


# --------------------------------------------------------------------------------------------------------
# Example 3.4 / Table 3.3: coupling
# --------------------------------------------------------------------------------------------------------

def test_example_3_4_inter_finger_coupling_needed():
    """Ex. 3.4 (two soft fingers, 3 joints each): a stiffness that inter-finger coupling reaches exactly is out
    of reach without it (§3.5.2 discussion); the unreachable part lies in the reported directions."""
    g = jpl_rivet_grasp("soft", preload=0.0)
    K_d = _forward(g, g.joint_stiffness)       # the JPL K_θ couples the fingers (−1, −1.5, −1.1)
    full = synthesize(g, K_d, coupling="full", r_c=0.05)
    none = synthesize(g, K_d, coupling="none", r_c=0.05)
    intra = synthesize(g, K_d, coupling="intra", r_c=0.05)
    assert full.status == "exact"
    assert none.status == "closest" and none.relative_residual > 1e-4
    assert intra.status == "closest" and intra.relative_residual > 1e-5
    assert none.uncontrollable_directions.shape[0] > full.uncontrollable_directions.shape[0]
    assert none.uncontrollable_fraction > 1e-5
    dims = [controllable_dimension(g, c) for c in ("none", "intra", "full")]
    assert dims[0] < dims[1] < dims[2]
    assert dims[0] <= 6 and dims[1] <= 12


def test_fixed_motions_are_the_null_space_of_omega():
    """eqs. 3.47–3.48 / A.9: object motions with D δx in the left null space of B; soft contacts give one."""
    g = jpl_rivet_grasp("soft", preload=0.0)
    r = synthesize(g, _forward(g, g.joint_stiffness), coupling="full")
    t = pg.stiffness_terms(g)
    assert r.fixed_motions.shape == (6, 1)
    assert np.abs(t.B.T @ t.D @ r.fixed_motions).max() < 1e-9 * np.abs(t.B).max() * np.abs(t.D).max()


@pytest.mark.parametrize("kind", ["frictionless", "point", "soft"])
@pytest.mark.parametrize("coupling", ["none", "intra", "full"])
def test_table_3_3(kind, coupling):
    """Minimum fingers to control K_b: generic fingers with as many joints as transmitted components (1, 3, 4),
    rigid contacts. Thesis entries that need 21 reproduce where 21 is reachable (soft row, inter-finger
    column); without inter-finger coupling, moment-free contacts cap at 20 (tr K_vω = 0), see TABLE_3_3 notes."""
    n_fingers, entries = TABLE_3_3_MEASURED[kind][coupling]
    assert minimum_fingers(kind, coupling, target=entries, max_fingers=25) == n_fingers
    if entries == 21:
        assert n_fingers == TABLE_3_3[kind][coupling]
    else:
        from pingrasp.synthesis import generic_grasp
        assert controllable_dimension(generic_grasp(kind, 25, seed=1), coupling) == 20


def test_table_3_3_footnote_two_point_fingers():
    """Two point contacts with full coupling control the 15 entries of the non-singular subset."""
    from pingrasp.synthesis import generic_grasp
    assert controllable_dimension(generic_grasp("point", 2), "full") == 15
    assert controllable_dimension(generic_grasp("point", 3), "full") == 21


def test_table_3_3_depends_on_joints_per_finger():
    """With 3 joints per soft finger (structural compliance needed) no coupling gives 3 entries per finger."""
    from pingrasp.synthesis import generic_grasp
    dims = [controllable_dimension(generic_grasp("soft", nf, 3, compliance=0.01), "none") for nf in (6, 7)]
    assert dims == [18, 21]


# --------------------------------------------------------------------------------------------------------
# closed form (eqs. 3.49, 3.53, 3.56, A.8)
# --------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("method", ["3.56", "A.8"])
def test_closed_form_inverts_the_forward_contact_stiffness(method):
    g = jpl_rivet_grasp("complete")
    t = pg.stiffness_terms(g)
    K_p = np.linalg.inv(t.contact_compliance(g.joint_stiffness))
    r = closed_form_synthesis(g, _forward(g, g.joint_stiffness), method=method, K_p=K_p)
    assert r.positive_definite
    assert np.abs(r.K_theta - g.joint_stiffness).max() < 1e-8 * np.abs(g.joint_stiffness).max()


def test_closed_form_minimum_norm_is_not_always_pd():
    """The minimum-norm K_p of eq. 3.53 reproduces K_b but its K_θ is indefinite here (the eq. 3.46 problem)."""
    g = jpl_rivet_grasp("complete")
    K_d = _forward(g, g.joint_stiffness)
    r = closed_form_synthesis(g, K_d)
    t = pg.stiffness_terms(g)
    assert np.allclose(t.D.T @ r.K_p @ t.D, r.K_b, atol=1e-8 * np.abs(r.K_b).max())
    assert r.positive_definite == bool(np.linalg.eigvalsh(r.K_theta)[0] > 0)
    assert not r.positive_definite and r.K_e is None
    assert synthesize(g, K_d).status == "exact"     # the QP route does reach it


@pytest.mark.parametrize("target", ["diag", "half"])
@pytest.mark.parametrize("coupling", ["full", "intra"])
def test_coupled_pd_active_closest_matches_reference(target, coupling):
    """Coupled patterns with the PD face active (several eigenvalues at ε) and a large residual: the cut-QP
    iterations alone crawl here; the face refinement must reach the reference optimum in a bounded effort."""
    g = jpl_rivet_grasp(kind="complete", preload=1.0)
    K_e = _forward(g, np.asarray(g.joint_stiffness))
    K_d = np.diag(np.diag(K_e)) if target == "diag" else 0.5 * K_e
    r = synthesize(g, K_d, coupling=coupling, r_c=0.1)
    assert r.status == "closest" and r.min_eigenvalue >= 1e-3 * np.mean(np.diag(g.joint_stiffness)) * (1 - 1e-12)
    assert r.qp_solves < 1000   # was 1800-2500 QP solves, stopping at the time limit
    eps = 1e-3 * np.mean(np.diag(g.joint_stiffness))
    _, F_ref, _ = reference_synthesis(g, K_d, r.coupling_mask, r.rho, eps, r_c=0.1)
    assert (r.objective - F_ref) / F_ref <= 1e-6
