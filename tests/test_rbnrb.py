"""RB/NRB decomposition and the minimisation of g (thesis §6.3, Appendix D.1–D.2): Ex. 6.4's eqs. 6.40–6.42
and D.4 in closed form, Theorem 6.2, eq. 6.28, and agreement with the least-dissipation solver."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import pingrasp as pg


def ex64(rng):
    """Random Ex. 6.4 data: contacts at (0, l1) and (0, −l2) from the COR, finger speeds, c_i, ψ_i, λ_i."""
    l1, l2 = rng.uniform(0.01, 0.08, 2)
    v1, v2 = rng.uniform(1e-3, 5e-3, 2)
    c1, c2 = rng.uniform(-0.3, 0.3, 2)
    s1, s2 = rng.uniform(0.2, 1.4, 2)
    L1, L2 = rng.uniform(0.005, 0.03, 2)
    return l1, l2, v1, v2, c1, c2, s1, s2, L1, L2


def thesis_slip(c1, c2, s1, s2, L1, L2):
    """The thesis's V_slip (object relative to finger) of eqs. 6.34–6.35; pingrasp's slip is its negative."""
    return np.array([[c1 * L1 * math.cos(s1), 0, c1 * math.sin(s1)],
                     [-c2 * L2 * math.cos(s2), 0, c2 * math.sin(s2)]])


@pytest.mark.parametrize("seed", range(5))
def test_eq_6_40_and_D4_with_D2_weights(seed):
    """v'_b of eq. 6.24 with W_i = diag(I, −R_i²) (D.2) is eq. 6.40 and D.4's expression; v_h is eq. 6.42."""
    l1, l2, v1, v2, c1, c2, s1, s2, L1, L2 = ex64(np.random.default_rng(seed))
    pts = [[0, l1], [0, -l2]]
    V = [[v1, 0, 0], [-v2, 0, 0]]
    m = pg.minimize_g(pts, V, -thesis_slip(c1, c2, s1, s2, L1, L2))
    D = 3 * l1 ** 2 + 2 * l1 * l2 + 3 * l2 ** 2
    S = c1 * l1 ** 2 * math.sin(s1) + c2 * l2 ** 2 * math.sin(s2)
    x640 = ((l1 - l2) * S + c1 * (l1 ** 2 + l1 * l2 + 2 * l2 ** 2) * L1 * math.cos(s1)
            - c2 * (2 * l1 ** 2 + l1 * l2 + l2 ** 2) * L2 * math.cos(s2)) / D
    w640 = (2 * S - (l1 + l2) * (c1 * L1 * math.cos(s1) + c2 * L2 * math.cos(s2))) / D
    np.testing.assert_allclose(m.v_b_prime, [x640, 0, w640], rtol=1e-12, atol=1e-15)
    x_d4 = sum((-1) ** i * c * (-l ** 3 * math.sin(s) + l1 * l2 * l * math.sin(s)
                                - (2 * l1 ** 2 + l1 * l2 + 2 * l2 ** 2 - l ** 2) * L * math.cos(s))
               for i, c, l, s, L in ((1, c1, l1, s1, L1), (2, c2, l2, s2, L2))) / D
    w_d4 = sum(2 * c * (l ** 2 * math.sin(s) - (l1 + l2) / 2 * L * math.cos(s))
               for c, l, s, L in ((c1, l1, s1, L1), (c2, l2, s2, L2))) / D
    np.testing.assert_allclose(m.v_b_prime, [x_d4, 0, w_d4], rtol=1e-12, atol=1e-15)
    x642 = ((l1 ** 2 + l1 * l2 + 2 * l2 ** 2) * v1 - (2 * l1 ** 2 + l1 * l2 + l2 ** 2) * v2) / D
    np.testing.assert_allclose(m.v_h, [x642, 0, -(l1 + l2) * (v1 + v2) / D], rtol=1e-12, atol=1e-15)


def test_D3_weights_do_not_reproduce_eq_6_40():
    """thesis-notes: only the D.2 weights give 6.40–6.42; with W_i = diag(1, 1, r_c²) (D.3) v'_b differs."""
    l1, l2, v1, v2, c1, c2, s1, s2, L1, L2 = ex64(np.random.default_rng(9))
    pts, V = [[0, l1], [0, -l2]], [[v1, 0, 0], [-v2, 0, 0]]
    xi = -thesis_slip(c1, c2, s1, s2, L1, L2)
    a = pg.minimize_g(pts, V, xi).v_b_prime
    b = pg.minimize_g(pts, V, xi, r_c=0.5 * (l1 + l2)).v_b_prime
    assert np.abs(a - b).max() > 1e-3 * np.abs(a).max()


@pytest.mark.parametrize("seed", range(3))
def test_eq_6_41_from_the_physical_slips(seed):
    """With c_i = −(v1+v2)/((l1+l2+λ1cotψ1+λ2cotψ2) sin ψ_i) and the COR distances l_i of D.4, the body
    twist v_b = v_h + v'_b at the COR is (0, 0, ω) of eq. 6.41, and the slips are compatible (eq. 6.5)."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.01, 0.07)
    v1, v2 = rng.uniform(1e-3, 5e-3, 2)
    s1, s2 = rng.uniform(0.2, 1.4, 2)
    L1, L2 = rng.uniform(0.005, 0.03, 2)
    k1, k2 = L1 / math.tan(s1), L2 / math.tan(s2)
    om = -(v1 + v2) / (2 * r + k1 + k2)
    l1 = (v1 * (2 * r + k2) - v2 * k1) / (v1 + v2)
    l2 = (v2 * (2 * r + k1) - v1 * k2) / (v1 + v2)
    assert l1 + l2 == pytest.approx(2 * r, rel=1e-12)
    c1, c2 = om / math.sin(s1), om / math.sin(s2)
    m = pg.minimize_g([[0, l1], [0, -l2]], [[v1, 0, 0], [-v2, 0, 0]], -thesis_slip(c1, c2, s1, s2, L1, L2))
    np.testing.assert_allclose(m.v_b, [0, 0, om], atol=1e-14)
    assert m.compatibility < 1e-15
    np.testing.assert_allclose(m.nrb_v + m.nrb_slip, 0, atol=1e-15)                        # eq. 6.15


@pytest.mark.parametrize("seed", range(4))
def test_theorem_6_2_and_eq_6_28(seed):
    rng = np.random.default_rng(20 + seed)
    n = int(rng.integers(2, 5))
    p = rng.uniform(-0.05, 0.05, (n, 2))
    kinds = list(rng.choice(["soft", "point"], n))
    kinds[0] = "soft"
    X = rng.normal(size=(n, 3))
    d = pg.rbnrb_decomposition(p, X, kinds)
    W = d.W
    sel = [j for i, k in enumerate(kinds) for j in ((3 * i, 3 * i + 1, 3 * i + 2) if k == "soft" else (3 * i, 3 * i + 1))]
    rb, nrb = d.rb.reshape(-1)[sel], d.nrb.reshape(-1)[sel]
    assert abs(d.orthogonality) < 1e-12 * (1 + np.abs(X).max() ** 2)
    np.testing.assert_allclose(rb + nrb, X.reshape(-1)[sel], atol=1e-14)
    np.testing.assert_allclose(d.pinv @ nrb, 0, atol=1e-12)                # NRB ∈ N(J_c*)
    np.testing.assert_allclose(d.J @ d.twist, rb, atol=1e-14)             # RB is a rigid motion
    x = X.reshape(-1)[sel]
    assert 0.5 * x @ W @ x == pytest.approx(0.5 * rb @ W @ rb + 0.5 * nrb @ W @ nrb, rel=1e-12)   # eq. 6.28
    # the pseudo-inverse gives the minimum W-norm fit (D.2)
    t = d.twist
    for _ in range(5):
        e = t + 1e-3 * rng.normal(size=3)
        r0, r1 = x - d.J @ t, x - d.J @ e
        assert r0 @ W @ r0 <= r1 @ W @ r1


@pytest.mark.parametrize("seed", range(3))
def test_minimize_g_recovers_the_solver_twist(seed):
    """For the least-dissipation solution the slips are those of a rigid object, so v_b of the g
    minimisation is the solver's twist, whatever the weights."""
    rng = np.random.default_rng(40 + seed)
    p = rng.uniform(-0.05, 0.05, (3, 2))
    u = rng.normal(size=(3, 3)) * np.array([1e-3, 1e-3, 0.05])
    ls = [pg.limit_surface("ellipse", 1.0, 1.0 + i, m_max=0.01 * (1 + i)) for i in range(3)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        w = pg.planar_sliding(p, u, ls)
    for r_c in (None, 0.03):
        m = pg.minimize_g(p, u, w.slip, r_c=r_c)
        np.testing.assert_allclose(m.v_b, w.twist, atol=1e-14)
        assert m.compatibility < 1e-15
        assert m.E == pytest.approx(0.5 * np.sum(m.rb_v.reshape(-1) @ pg.sliding.weighting_matrix(p, r_c=r_c)
                                                  @ m.rb_v.reshape(-1)) + m.g, rel=1e-12)


def test_rbnrb_bad_input():
    with pytest.raises(pg.InvalidGraspError, match="kinds must be"):
        pg.rbnrb_decomposition([[0, 1]], [[0, 0, 0]], kinds="complete")
    with pytest.raises(pg.InvalidGraspError, match="r_c must be a positive"):
        pg.sliding.weighting_matrix([[0, 1]], r_c=-1.0)
    with pytest.raises(pg.InvalidGraspError, match="singular"):
        pg.rbnrb_decomposition([[0, 0]], [[1, 0, 0]])           # D.2 weight |r|² = 0 at the origin
    with pytest.raises(pg.InvalidGraspError, match="singular"):
        pg.rbnrb_decomposition([[0, 1]], [[1, 0, 0]], kinds="point")
    with pytest.raises(pg.InvalidGraspError, match="twists must have shape 2x3"):
        pg.rbnrb_decomposition([[0, 1], [1, 0]], [[1, 0, 0]])
    with pytest.raises(pg.InvalidGraspError, match="slip contains NaN"):
        pg.minimize_g([[0, 1], [1, 0]], np.zeros((2, 3)), [[np.nan, 0, 0], [0, 0, 0]])
