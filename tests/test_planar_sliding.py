"""pg.planar_sliding and pg.planar_applied_load (thesis ch. 6, SPEC §7): the thesis's examples with their
printed numbers, the optimality conditions of every solution, least dissipation against an independent
brute-force minimisation, frame invariance and bad input."""

from __future__ import annotations

import doctest
import importlib
import math
import warnings

import numpy as np
import pytest

import pingrasp as pg
from test_planar_sliding_surfaces import Ellipse, Patch, oracle_dissipation, oracle_minimum, random_surface


def ellipse(mu_fn: float, lam: float):
    return pg.limit_surface("ellipse", mu=1.0, f_n=mu_fn, m_max=lam * mu_fn)


def real(standin):
    """The pg.limit_surface twin of a stand-in (same μ f_n and m_max)."""
    model = type(standin).__name__.lower()
    return pg.limit_surface(model, mu=1.0, f_n=standin.a, m_max=None if model == "cone" else standin.b)


def assert_optimal(res, points, twists, surfaces, tol=1e-8):
    """The optimality conditions, recomputed here from the answer: equilibrium of the loads, each sliding
    load on its surface along its slip (the surface's own load of that slip), each sticking load inside."""
    assert res.status == "optimal", res.message
    p, u = np.asarray(points, float), np.asarray(twists, float)
    t = res.twist
    vel = t[:2] + t[2] * np.column_stack([-p[:, 1], p[:, 0]])
    slip = u - np.column_stack([vel, np.full(len(p), t[2])])
    np.testing.assert_allclose(res.slip, slip, atol=1e-15 * (1 + np.abs(u).max()))
    f, m = res.loads[:, :2], res.loads[:, 2]
    scale = max(s.f_max for s in surfaces)
    L = res.length_scale
    assert np.linalg.norm(f.sum(axis=0)) <= tol * scale
    assert abs(np.sum(m + p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0])) <= tol * scale * L
    for i, s in enumerate(surfaces):
        g = float(s.gauge(res.loads[i]))
        if res.sliding[i]:
            # on the surface and dissipating the most it can for this slip (ℓ ∈ ∂h(ξ): at a smooth point
            # that is the surface's own load(ξ), at a kink any load of the normal cone's face)
            assert g == pytest.approx(1.0, abs=tol)
            h = slip[i] @ s.load(slip[i])
            assert res.loads[i] @ slip[i] == pytest.approx(h, rel=tol, abs=1e-15)
            if s.model in ("ellipse", "cone", "exact"):
                # the cutting-plane path (a linearized contact sliding on an edge) has loads inside the
                # convex hull of surface samples: exact equilibrium, normality to ~1e-5 only
                ntol = 1e-4 if res.method == "cutting-plane" else tol
                np.testing.assert_allclose((res.loads[i] - s.load(slip[i])) / [1, 1, L], 0, atol=ntol * scale)
        else:
            assert g <= 1 + tol
            assert np.linalg.norm(slip[i, :2] if s.m_max == 0 else slip[i] * [1, 1, L]) <= 1e-9 * np.abs(u).max()


# ------------------------------------------------------------------------------------------------ Ex. 6.3
@pytest.mark.parametrize("r, lam", [(0.0145, 0.01345), (0.05, 0.01), (0.002, 0.02)])
def test_business_card_symmetric_eq_6_32(r, lam):
    """Ex. 6.3: ω = −v/(r + λ cot ψ) (6.32); by equilibrium m = r f (the load line of slope r), so with the
    ellipse tan ψ = r/λ and λ cot ψ = λ²/r."""
    v = 4.7e-3
    pts, tw = [[0, r], [0, -r]], [[v, 0, 0], [-v, 0, 0]]
    ls = [ellipse(1.2, lam), ellipse(1.2, lam)]
    res = pg.planar_sliding(pts, tw, ls)
    assert_optimal(res, pts, tw, ls)
    assert res.sliding.all()
    f, m = abs(res.loads[0, 0]), res.loads[0, 2]
    assert m == pytest.approx(r * f, rel=1e-10)                           # m1 = m2 = r f
    assert res.loads[0, 1] == pytest.approx(0, abs=1e-12)
    psi = math.atan2(m / ls[0].m_max, f / ls[0].f_max)
    k = lam / math.tan(psi)
    assert k == pytest.approx(lam * lam / r, rel=1e-10)
    np.testing.assert_allclose(res.twist, [0, 0, -v / (r + k)], atol=1e-12)


# ------------------------------------------------------------------------------------------------ Ex. 6.4
def card(v1, v2, r, lam1, lam2, a1=1.0, a2=1.0):
    pts, tw = [[0, r], [0, -r]], [[v1, 0, 0], [-v2, 0, 0]]
    ls = [ellipse(a1, lam1), ellipse(a2, lam2)]
    return pts, tw, ls, pg.planar_sliding(pts, tw, ls)


def lam_cot_psi(res, ls, i):
    f, m = np.linalg.norm(res.loads[i, :2]), abs(res.loads[i, 2])
    return ls[i].lam * (f / ls[i].f_max) / (m / ls[i].m_max)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_business_card_unsymmetric_eqs_6_36_to_6_39(seed):
    """Ex. 6.4 (no symmetry): v_y = 0 and f_y = 0 (D.3); ω of 6.36; the COR distances l_i of D.4 and of
    6.37 with the misprint corrected (c_i λ_i cos ψ_i = ω λ_i cot ψ_i, not cot); h of 6.38; the midpoint's
    v_x of D.4, which is 6.39 with λ_1, λ_2 un-swapped. The printed 6.37 and 6.39 are shown to be wrong."""
    rng = np.random.default_rng(seed)
    v1, v2 = rng.uniform(1e-3, 5e-3, 2)
    r = rng.uniform(0.01, 0.07)
    lam1, lam2 = rng.uniform(0.005, 0.03, 2)
    pts, tw, ls, res = card(v1, v2, r, lam1, lam2, *rng.uniform(0.5, 2.0, 2))
    assert_optimal(res, pts, tw, ls)
    vx, vy, om = res.twist
    assert vy == pytest.approx(0, abs=1e-12) and np.abs(res.loads[:, 1]).max() < 1e-10
    k1, k2 = lam_cot_psi(res, ls, 0), lam_cot_psi(res, ls, 1)
    assert om == pytest.approx(-(v1 + v2) / (2 * r + k1 + k2), rel=1e-9)                        # 6.36
    y_cor = vx / om                                      # the COR: the object velocity (vx − ω y, vy) = 0
    l1, l2 = r - y_cor, r + y_cor
    assert l1 == pytest.approx((v1 * (2 * r + k2) - v2 * k1) / (v1 + v2), rel=1e-8)              # D.4
    assert l2 == pytest.approx((v2 * (2 * r + k1) - v1 * k2) / (v1 + v2), rel=1e-8)
    c1l1cos, c2l2cos = om * k1, om * k2                 # c_i λ_i cos ψ_i with c_i = ω / sin ψ_i
    assert l1 == pytest.approx(2 * r * (v1 + c1l1cos) / (v1 + v2 + c1l1cos + c2l2cos), rel=1e-8)  # 6.37 fixed
    h = l1 - r
    assert h == pytest.approx(r * (v1 - v2 + om * k1 - om * k2) / (v1 + v2 + om * k1 + om * k2), rel=1e-7)  # 6.38
    assert vx == pytest.approx(-om * h, rel=1e-9)
    assert vx == pytest.approx((r * v1 - r * v2 + v1 * k2 - v2 * k1) / (2 * r + k1 + k2), rel=1e-8)  # D.4 / 6.39
    printed_639 = (r * v1 - r * v2 + v1 * k1 - v2 * k2) / (2 * r + k1 + k2)
    assert abs(printed_639 - vx) > 1e-3 * abs(vx)        # 6.39 as printed swaps λ1 and λ2
    tan1, tan2 = lam1 / k1, lam2 / k2                    # tan ψ_i
    c1, c2 = om * math.sqrt(1 + tan1 ** 2) / tan1, om * math.sqrt(1 + tan2 ** 2) / tan2
    printed_637 = 2 * r * (v1 + c1 * lam1 / tan1) / (v1 + v2 + c1 * k1 + c2 * k2)   # cot in the denominator
    assert abs(printed_637 - l1) > 1e-3 * abs(l1)
    d4_h = 2 * ((r + k2) * v1 - (r + k1) * v2) / (v1 + v2)                         # D.4's "h" is l1 − l2 = 2h
    assert d4_h == pytest.approx(l1 - l2, rel=1e-8) and d4_h == pytest.approx(2 * h, rel=1e-8)


# ------------------------------------------------------------------------------------------------ §6.5
def test_experiment_case_I_section_6_5():
    """Case I: 2r = 29 mm, the fingers move 8 mm in 1.7 s, Δφ1 = 0.036 rad, the card turns 0.28 rad:
    v = 4.706e-3 m/s, λ cot ψ = v_slip/ω_slip = 0.01247 m, ω = −0.1744 rad/s by 6.43 (thesis: 4.71e-3,
    0.0125, −0.174; measured −0.165). The solver, with ellipses of λ = √(r λ cot ψ) (m = r f, Ex. 6.3),
    reproduces the same ω."""
    r, dt = 0.0145, 1.7
    v = 8.0e-3 / dt
    om_meas = -0.28 / dt
    v_slip = v + r * om_meas                        # v − r|ω|
    om_slip = -om_meas + 0.036 / dt                 # |ω| + Δφ1/Δt
    k = v_slip / om_slip
    om = -(2 * v) / (2 * r + 2 * k)                  # 6.43
    assert v == pytest.approx(4.706e-3, abs=5e-7)
    assert v_slip == pytest.approx(2.31e-3, abs=1e-5) and om_slip == pytest.approx(0.186, abs=5e-4)
    assert k == pytest.approx(0.01247, abs=5e-6)
    assert om == pytest.approx(-0.1744, abs=1e-4)    # −0.174495: the printing rounds to −0.174
    assert om == pytest.approx(-0.174, abs=5e-4)
    pts, tw, ls, res = card(v, v, r, math.sqrt(r * k), math.sqrt(r * k))
    assert_optimal(res, pts, tw, ls)
    assert res.twist[2] == pytest.approx(om, rel=1e-9)
    assert lam_cot_psi(res, ls, 0) == pytest.approx(k, rel=1e-9)


def test_experiment_case_II_section_6_5():
    """Case II: 2r = 143 mm, 8.2 mm in 2.6 s, Δφ1 = 0.037 rad, 0.105 rad measured. The printed
    λ cot ψ = 0.00535 m divides v by 2.6 twice; with v = 3.154e-3 m/s once it is 0.00488 m (thesis-notes).
    Eq. 6.43 then gives ω = −0.0413 rad/s; the thesis's −0.0409 follows from its 0.00535 (−0.04104; the
    printed value is truncated). So "−0.0410 either way" does not hold: the corrected ratio moves ω by 0.6 %."""
    r, dt = 0.0715, 2.6
    v = 8.2e-3 / dt
    om_meas = -0.105 / dt
    k = (v + r * om_meas) / (-om_meas + 0.037 / dt)
    assert v == pytest.approx(3.15e-3, abs=5e-6)
    assert k == pytest.approx(0.00488, abs=5e-6)
    k_printed = (3.15e-3 / 2.6 - 0.0403 * 71.5e-3) / (0.0403 + 0.037 / 2.6)
    assert k_printed < 0                                   # the printed expression is not even positive
    assert -v / (r + 0.00535) == pytest.approx(-0.0410, abs=5e-5)    # the thesis's own number
    om = -(2 * v) / (2 * r + 2 * k)
    assert om == pytest.approx(-0.04129, abs=5e-6)
    pts, tw, ls, res = card(v, v, r, math.sqrt(r * k), math.sqrt(r * k))
    assert_optimal(res, pts, tw, ls)
    assert res.twist[2] == pytest.approx(om, rel=1e-9)


# ------------------------------------------------------------------------------------------------ Ex. 6.2
def paper(beta_deg: float, d: float = 0.1):
    """Two fixed point fingers at (0, 0) and (0, d), μ f_n = 1 N; a −x force held at the paper point that
    started under finger 2, after the paper turned by β about finger 1."""
    b = math.radians(beta_deg)
    q = d * np.array([math.sin(b), math.cos(b)])
    wrench = [-1.0, 0.0, q[0] * 0.0 - q[1] * (-1.0)]          # q × (−1, 0)
    ls = [pg.limit_surface("cone", mu=0.5, f_n=2.0)] * 2
    return [[0, 0], [0, d]], ls, wrench


@pytest.mark.parametrize("beta", [0.0, 20.0, 45.0, 59.0])
def test_paper_two_point_fingers_pivot_before_60_deg(beta):
    """Ex. 6.2: the paper pivots about finger 1 under f = μ f_n / cos β; finger 1 carries μf_n(1/cos β − 1)."""
    pts, ls, w = paper(beta)
    res = pg.planar_applied_load(pts, ls, w)
    assert res.status == "optimal", res.message
    c = math.cos(math.radians(beta))
    assert res.scale == pytest.approx(1.0 / c, rel=1e-9)
    assert res.sliding.tolist() == [False, True]
    np.testing.assert_allclose(res.twist[:2], 0, atol=1e-12)          # a rotation about finger 1
    np.testing.assert_allclose(res.loads[1], [1.0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(res.loads[0], [1 / c - 1, 0, 0], atol=1e-9)
    assert res.twist @ w == pytest.approx(1.0, rel=1e-12)


def test_paper_critical_configuration_at_60_deg():
    """At β = 60° both fingers reach their limit: f1 = f2 = [μ f_n, 0] and the external force is 2 μ f_n;
    pivoting and translating need the same force (a critical configuration, §4.6)."""
    pts, ls, w = paper(60.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)        # the tie makes the motion non-unique
        res = pg.planar_applied_load(pts, ls, w)
    assert res.status == "optimal", res.message
    assert res.scale == pytest.approx(2.0, rel=1e-9)
    np.testing.assert_allclose(res.loads, [[1.0, 0, 0], [1.0, 0, 0]], atol=1e-8)
    np.testing.assert_allclose(res.gauges, 1.0, atol=1e-8)


@pytest.mark.parametrize("beta", [61.0, 75.0])
def test_paper_turns_back_to_60_deg_beyond_it(beta):
    """Beyond 60° pivoting about finger 2 needs less force than translating: 1/(1 − cos β) < 2 μ f_n. That
    rotation has the opposite sense, turning the paper back: β = 60° is where the paper stays and, all
    three motions needing 2 μ f_n there, translates (the thesis's account of Fig. 6.4)."""
    pts, ls, w = paper(beta)
    res = pg.planar_applied_load(pts, ls, w)
    c = math.cos(math.radians(beta))
    assert res.scale == pytest.approx(1.0 / (1.0 - c), rel=1e-9) and res.scale < 2.0
    assert res.sliding.tolist() == [True, False]
    assert res.twist[2] < 0 < pg.planar_applied_load(*paper(45.0)).twist[2]
    d = pts[1][1]
    np.testing.assert_allclose(res.twist[:2] + res.twist[2] * np.array([-d, 0.0]), 0, atol=1e-12)   # about finger 2


# ------------------------------------------------------------------------------------------------ Ex. 6.1
def test_twirling_eq_6_31_is_the_sliding_finger_relation():
    """Ex. 6.1 (one sliding and one fixed finger, no multi-contact solve): eq. 6.31 is r_1 = r_e1 − μ f_n
    K⁻¹ r̂ with r_e1 = [0, d − f_1/k_y], i.e. the spring load K(r_e − r) = μ f_n r̂ on the cone's edge along
    the sliding direction; k_x → ∞ gives Fearing's straight line x = 0."""
    kx, ky, f1, d, mu = 300.0, 120.0, 2.0, 0.05, 0.4
    for psi, alpha2 in [(0.3, 0.1), (0.6, -0.2)]:
        fn = f1 * math.cos(psi + alpha2)
        rhat = np.array([math.cos(psi + alpha2), -math.sin(psi + alpha2)])
        re = np.array([0.0, -f1 / ky + d])
        r1 = re - mu * fn * np.linalg.solve(np.diag([kx, ky]), rhat)
        printed = [-mu * fn * math.cos(psi + alpha2) / kx, d - (f1 - mu * fn * math.sin(psi + alpha2)) / ky]
        np.testing.assert_allclose(r1, printed, rtol=1e-14)
        np.testing.assert_allclose(np.diag([kx, ky]) @ (re - r1), mu * fn * rhat, rtol=1e-14)
    assert abs(-mu * fn * math.cos(psi + alpha2) / 1e12) < 1e-12


# ------------------------------------------------------------------------------------------------ oracle
@pytest.mark.parametrize("seed", range(8))
def test_least_dissipation_against_brute_force(seed):
    """Random grasps (1-4 contacts, all four analytic models, some fingers still): the returned twist's
    dissipation equals the brute-force minimum (Nelder-Mead from many starts on the closed-form support
    functions), and the optimality conditions hold."""
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(1, 5))
    p = rng.uniform(-0.05, 0.05, (n, 2))
    u = rng.normal(size=(n, 3)) * np.array([1e-3, 1e-3, 0.05])
    if n > 1:
        u[rng.integers(n)] = 0.0
    standins = [random_surface(rng) for _ in range(n)]
    ls = [real(s) for s in standins]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        res = pg.planar_sliding(p, u, ls)
    assert_optimal(res, p, u, ls)
    best, _ = oracle_minimum(p, u, standins, starts=4, seed=seed)
    got = oracle_dissipation(res.twist, p, u, standins)
    assert got <= best * (1 + 1e-8) + 1e-15
    assert res.dissipation == pytest.approx(got, rel=1e-9, abs=1e-15)


def test_least_dissipation_exact_patch_against_brute_force():
    """Exact Coulomb patches (sampled pressure, a sum of norms): same check; the stand-in's gauge is itself
    a brute-force maximisation."""
    rng = np.random.default_rng(7)
    surf = [Patch(0.6, rng.uniform(-0.008, 0.008, (30, 2)), rng.uniform(0.5, 1.5, 30)) for _ in range(3)]
    p = np.array([[0.0, 0.03], [0.02, -0.02], [-0.025, -0.01]])
    u = np.array([[2e-3, 0, 0], [0, 1e-3, 0.02], [0, 0, 0]])
    res = pg.planar_sliding(p, u, surf)
    assert res.status == "optimal", res.message
    assert res.equilibrium_residual < 1e-8
    best, _ = oracle_minimum(p, u, surf, starts=4)
    assert oracle_dissipation(res.twist, p, u, surf) <= best * (1 + 1e-8)


class _Support:
    """The brute-force oracle's view of a pg surface: its own support function (max ℓ·ξ), nothing else."""

    def __init__(self, ls):
        self.ls = ls

    def support(self, xi):
        xi = np.asarray(xi, float)
        ok = np.linalg.norm(xi[..., :2], axis=-1) > 0 if self.ls.model == "cone" else np.any(xi != 0, axis=-1)
        out = np.zeros(xi.shape[:-1])
        if np.any(ok):
            out[ok] = self.ls.dissipation(xi[ok])
        return out


@pytest.mark.parametrize("seed", [0])
def test_exact_surfaces_against_brute_force(seed):
    """pg's exact surfaces (uniform, Hertz, parabolic disks): optimality conditions, and the dissipation
    against a Nelder-Mead minimisation of the surfaces' own support functions."""
    rng = np.random.default_rng(300 + seed)
    ls = [pg.limit_surface("exact", 0.6, rng.uniform(0.5, 2.0), radius=rng.uniform(0.005, 0.015), pressure=pr)
          for pr in ("uniform", "hertz", "parabolic")]
    p = rng.uniform(-0.04, 0.04, (3, 2))
    u = rng.normal(size=(3, 3)) * np.array([1e-3, 1e-3, 0.05])
    u[rng.integers(3)] = 0.0
    res = planar_sliding_quiet(p, u, ls)
    assert_optimal(res, p, u, ls)
    best, _ = oracle_minimum(p, u, [_Support(s) for s in ls], starts=1, seed=seed)
    assert oracle_dissipation(res.twist, p, u, [_Support(s) for s in ls]) <= best * (1 + 1e-8) + 1e-15


# ------------------------------------------------------------------------------------------------ sticking
def test_fingers_moving_rigidly_together_carry_the_object():
    rng = np.random.default_rng(3)
    p = rng.uniform(-0.05, 0.05, (4, 2))
    T = np.array([1e-3, -2e-3, 0.04])                       # a rigid twist at (0, 0)
    u = np.column_stack([T[:2] + T[2] * np.column_stack([-p[:, 1], p[:, 0]]), np.full(4, T[2])])
    ls = [ellipse(1.0, 0.01), pg.limit_surface("cone", 0.5, 1.0), ellipse(2.0, 0.02),
          pg.limit_surface("decoupled", 0.5, 2.0, m_max=0.01)]
    res = pg.planar_sliding(p, u, ls)
    assert_optimal(res, p, u, ls)
    np.testing.assert_allclose(res.twist, T, atol=1e-15)
    assert not res.sliding.any() and np.abs(res.loads).max() < 1e-12


def test_strong_finger_sticks_and_the_weak_ones_slide():
    """A finger with 10x the friction of the others drags the object along: it sticks, they slide."""
    p = np.array([[0.0, 0.0], [0.04, 0.0], [-0.03, 0.03]])
    u = np.array([[1e-3, 5e-4, 0.01], [0, 0, 0], [0, 0, 0]])
    ls = [ellipse(10.0, 0.01), ellipse(1.0, 0.01), pg.limit_surface("cone", 1.0, 1.0)]
    res = pg.planar_sliding(p, u, ls)
    assert_optimal(res, p, u, ls)
    assert res.sliding.tolist() == [False, True, True]
    np.testing.assert_allclose(res.twist, [1e-3, 5e-4, 0.01], atol=1e-15)   # moves with finger 0
    assert res.method == "sticking-candidate"


def test_point_finger_pivot_sticks_while_rotating():
    """A point finger does not resist rotation: it sticks (no linear slip) while the object turns about it."""
    p = np.array([[0.0, 0.0], [0.0, 0.05]])
    u = np.array([[0, 0, 0], [1e-3, 1e-3, 0]])
    ls = [pg.limit_surface("cone", 1.0, 3.0), pg.limit_surface("cone", 1.0, 1.0)]
    res = pg.planar_sliding(p, u, ls)
    assert_optimal(res, p, u, ls)
    # the object turns about finger 0 until finger 1's slip runs along the line of the contacts (its load
    # then has no moment about the pivot); finger 0 sticks with the opposite load, a third of its limit
    assert res.sliding.tolist() == [False, True]
    np.testing.assert_allclose(res.twist, [0, 0, -0.02], atol=1e-15)
    np.testing.assert_allclose(res.loads, [[0, -1, 0], [0, 1, 0]], atol=1e-12)
    np.testing.assert_allclose(res.slip[0], [0, 0, 0.02], atol=1e-15)      # it rotates under the object
    assert res.gauges[0] == pytest.approx(1 / 3, rel=1e-12)


def test_pulled_apart_point_fingers_are_not_unique():
    """Two equal point fingers pulled apart along their line: any object speed along the line between the
    fingers' balances the friction; the least-slip twist (zero, by symmetry) is returned with a warning."""
    p = [[-0.02, 0.0], [0.02, 0.0]]
    u = [[-1e-3, 0, 0], [1e-3, 0, 0]]
    ls = [pg.limit_surface("cone", 0.5, 2.0)] * 2
    with pytest.warns(pg.GraspWarning, match="not unique"):
        res = pg.planar_sliding(p, u, ls)
    assert not res.unique and res.status == "optimal"
    np.testing.assert_allclose(res.twist, 0, atol=1e-12)
    np.testing.assert_allclose(res.loads[:, 0], [-1.0, 1.0], atol=1e-9)


# ------------------------------------------------------------------------------------------------ frames
@pytest.mark.parametrize("seed", [0, 1])
def test_invariance_under_a_change_of_world_frame(seed):
    """Rotating by θ and translating by d: points, finger twists (at their points) and loads rotate; the
    object twist at the new origin is the old one carried over."""
    rng = np.random.default_rng(seed)
    n = 3
    p = rng.uniform(-0.05, 0.05, (n, 2))
    u = rng.normal(size=(n, 3)) * np.array([1e-3, 1e-3, 0.05])
    ls = [ellipse(1.0, 0.01), pg.limit_surface("cone", 0.8, 1.0), ellipse(0.6, 0.02)]
    a = planar_sliding_quiet(p, u, ls)
    th, d = rng.uniform(-3, 3), rng.uniform(-1, 1, 2)
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    p2 = p @ R.T + d
    u2 = np.column_stack([u[:, :2] @ R.T, u[:, 2]])
    b = planar_sliding_quiet(p2, u2, ls)
    v_old_origin_image = R @ a.twist[:2]                      # velocity of the point that was (0, 0), now d
    v_new = v_old_origin_image - a.twist[2] * np.array([-d[1], d[0]])
    np.testing.assert_allclose(b.twist, [*v_new, a.twist[2]], atol=1e-12)
    np.testing.assert_allclose(b.loads[:, :2], a.loads[:, :2] @ R.T, atol=1e-10)
    np.testing.assert_allclose(b.loads[:, 2], a.loads[:, 2], atol=1e-12)
    assert b.sliding.tolist() == a.sliding.tolist()


def planar_sliding_quiet(*args):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        return pg.planar_sliding(*args)


def test_fingers_at_rest_leave_the_object_at_rest():
    res = pg.planar_sliding([[0, 0], [1, 0]], np.zeros((2, 3)), [ellipse(1, 0.01)] * 2)
    assert res.status == "optimal" and not res.sliding.any() and not np.any(res.twist)


def test_result_is_a_frozen_record():
    res = pg.planar_sliding([[0, 0.01], [0, -0.01]], [[1e-3, 0, 0], [-1e-3, 0, 0]], [ellipse(1, 0.01)] * 2)
    assert isinstance(res, pg.PlanarSlidingResult) and not res.loads.flags.writeable
    d = res.as_dict()
    assert set(d) >= {"twist", "loads", "sliding", "status", "message", "equilibrium_residual"}
    assert res == pg.planar_sliding([[0, 0.01], [0, -0.01]], [[1e-3, 0, 0], [-1e-3, 0, 0]], [ellipse(1, 0.01)] * 2)


# ------------------------------------------------------------------------------------------------ bad input
LS2 = [pg.limit_surface("cone", 0.5, 1.0)] * 2


@pytest.mark.parametrize("points, twists, surfaces, match", [
    ([[0, 0, 0], [1, 0, 0]], np.zeros((2, 3)), LS2, "points must have shape nx2"),
    ([[0, 0], [1, np.nan]], np.zeros((2, 3)), LS2, "points contains NaN"),
    (np.zeros((0, 2)), np.zeros((0, 3)), [], "at least one contact"),
    ([[0, 0], [1, 0]], np.zeros((2, 2)), LS2, "finger_twists must have shape nx3"),
    ([[0, 0], [1, 0]], np.zeros((3, 3)), LS2, "finger_twists must have one row per contact"),
    ([[0, 0], [1, 0]], [[0, 0, np.inf], [0, 0, 0]], LS2, "finger_twists contains NaN"),
    ([[0, 0], [1, 0]], np.zeros((2, 3)), LS2[:1], r"limit_surfaces must have one surface per contact"),
    ([[0, 0], [1, 0]], np.zeros((2, 3)), [LS2[0], "cone"], r"limit_surfaces\[1\] must be a limit surface"),
    ([[0, 0], [1, 0]], np.zeros((2, 3)), LS2[0], "limit_surfaces must be a sequence"),
    ([[0, 0], [1, 0]], np.zeros((2, 3)), None, "limit_surfaces must be a sequence"),
    ("abc", np.zeros((2, 3)), LS2, "points must be numeric"),
])
def test_bad_input_is_a_clear_error(points, twists, surfaces, match):
    with pytest.raises(pg.InvalidGraspError, match=match):
        pg.planar_sliding(points, twists, surfaces)


def test_bad_surface_output_is_a_clear_error():
    class Broken(Ellipse):
        def load(self, xi):
            return np.full(np.shape(xi), np.nan)
    with pytest.raises(pg.InvalidGraspError, match=r"limit_surfaces\[0\].load returned NaN"):
        pg.planar_sliding([[0, 0], [1, 0]], [[1, 0, 0], [0, 0, 0]], [Broken(1.0, 0.01), LS2[0]])


def test_applied_load_bad_input():
    with pytest.raises(pg.InvalidGraspError, match="wrench must be a non-zero"):
        pg.planar_applied_load([[0, 0], [0, 1]], LS2, [0, 0, 0])
    with pytest.raises(pg.InvalidGraspError, match="wrench must have shape 3"):
        pg.planar_applied_load([[0, 0], [0, 1]], LS2, [1, 0])
    with pytest.raises(pg.InvalidGraspError, match="one surface per contact"):
        pg.planar_applied_load([[0, 0], [0, 1]], LS2[:1], [1, 0, 0])


@pytest.mark.parametrize("name", ["planar", "rbnrb", "multi_solver", "multi_plot"])
def test_docstring_examples_run(name):
    mod = importlib.import_module(f"pingrasp.sliding.{name}")
    failed, _ = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert failed == 0


# ------------------------------------------------------------------------------------------------ Fig. 6.7
def test_card_experiment_integrates_to_the_measured_turn():
    """§6.5 integrated over the whole motion (the contacts move apart on the card as the fingers slide):
    the card turns 0.282 rad in case I (measured 0.28 rad = 16°; eq. 6.43's instantaneous rate alone gives
    0.1745·1.7 = 0.297 rad) and 0.107 rad in case II (measured 0.105 rad = 6°)."""
    from pingrasp.sliding.multi_plot import card_experiment
    one = card_experiment("I", steps=20)
    assert one.omega[0] == pytest.approx(one.omega_6_43, rel=1e-9)
    assert -one.poses[-1, 2] == pytest.approx(0.28, rel=0.02)
    two = card_experiment("II", steps=10)
    assert -two.poses[-1, 2] == pytest.approx(0.105, rel=0.03)
    # with the fingertips' measured rotation the initial rate is the measured one (by construction of λcotψ)
    rot = card_experiment("I", steps=1, finger_rotation=True)
    assert rot.omega[0] == pytest.approx(-0.28 / 1.7, rel=1e-9)


def test_plot_fig_6_7_writes_a_png(tmp_path):
    from pingrasp.sliding.multi_plot import plot_fig_6_7
    out = tmp_path / "fig.png"
    plot_fig_6_7(out, steps=2)
    assert out.stat().st_size > 10_000
    with pytest.raises(pg.InvalidGraspError, match="case must be one of"):
        from pingrasp.sliding.multi_plot import card_experiment
        card_experiment("III")
