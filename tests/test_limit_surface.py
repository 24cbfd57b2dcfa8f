"""Analytic friction limit surfaces (thesis eqs. 4.1–4.4, 5.8–5.14; SPEC §6).

The references here are written independently of pingrasp.friction: each model's constraint exactly as the
thesis prints it (in raw units), a dense parametrisation of its meridian curve for maximum dissipation, and
finite differences of the gauge for normality.
"""

import importlib
import doctest

import numpy as np
import pytest

import pingrasp as pg

MU, FN, MMAX = 0.6, 3.0, 0.012          # λ = 0.012/1.8 = 6.67 mm
SOFT = ("decoupled", "ellipse", "linearized")


def thesis_constraint(model, load, mu=MU, f_n=FN, m_max=MMAX):
    """The left-hand side of eqs. 4.1–4.4 divided by their right-hand sides: ≤ 1 inside, = 1 on the surface."""
    f_t = np.hypot(load[..., 0], load[..., 1])
    m = np.abs(load[..., 2])
    if model == "cone":                                   # eq. 4.1: f_t ≤ μ f_n
        return f_t / (mu * f_n)
    if model == "decoupled":                              # eq. 4.2 with eq. 4.1: m_n ≤ m_max
        return np.maximum(f_t / (mu * f_n), m / m_max)
    if model == "ellipse":                                # eq. 4.3
        return np.sqrt(f_t ** 2 / (mu * f_n) ** 2 + m ** 2 / m_max ** 2)
    if model == "linearized":                             # eq. 4.4: f_t + A|m_n| ≤ μ f_n, A = μ f_n/m_max
        A = mu * f_n / m_max
        return (f_t + A * m) / (mu * f_n)
    raise AssertionError(model)


def meridian_curve(model, n=100001):
    """Dense points (f_t, m_n ≥ 0) of the model's section in the (f_t, m_n) quarter plane."""
    th = np.linspace(0, np.pi / 2, n)
    d = np.stack([np.cos(th) * MU * FN, np.sin(th) * MMAX], axis=-1)
    load = np.stack([d[:, 0], np.zeros(n), d[:, 1]], axis=-1)
    g = thesis_constraint(model, load)
    pts = d / g[:, None]
    if model in ("decoupled", "linearized"):             # make sure the corners are in the sample
        corners = {"decoupled": [[MU * FN, MMAX]], "linearized": [[MU * FN, 0], [0, MMAX]]}[model]
        pts = np.vstack([pts, corners])
    return pts


def max_dissipation(model, twist):
    """max over the surface of ℓ·ξ by brute force over the meridian curve (axisymmetric surfaces: the
    best tangential force is along v)."""
    pts = meridian_curve(model)
    v = np.hypot(twist[..., 0], twist[..., 1])
    w = np.abs(twist[..., 2])
    return np.max(np.outer(v, pts[:, 0]) + np.outer(w, pts[:, 1]), axis=1)


def random_twists(rng, n, lam):
    """Twists whose normalised angle atan2(λω, |v|) covers [−90°, 90°] evenly."""
    psi = rng.uniform(-np.pi / 2, np.pi / 2, n)
    az = rng.uniform(0, 2 * np.pi, n)
    scale = rng.uniform(0.1, 10, n)
    return scale[:, None] * np.stack([np.cos(psi) * np.cos(az), np.cos(psi) * np.sin(az), np.sin(psi) / lam], -1)


def surface(model):
    if model == "cone":
        return pg.limit_surface("cone", MU, FN)
    return pg.limit_surface(model, MU, FN, m_max=MMAX)


def fd_gradient(f, x, h):
    g = np.zeros_like(x)
    for k in range(3):
        e = np.zeros(3)
        e[k] = h[k]
        g[..., k] = (f(x + e) - f(x - e)) / (2 * h[k])
    return g


# --------------------------------------------------------------------------- anchors


def test_spec_check_anchor():
    ls = pg.limit_surface("ellipse", mu=0.5, f_n=2.0, m_max=0.01)
    load = ls.load([1, 0, 100])
    np.testing.assert_allclose(load, np.array([1, 0, 1]) / np.sqrt(2) * [1, 1, 0.01], rtol=1e-14, atol=1e-16)
    assert ls.gauge(load) == pytest.approx(1.0, abs=1e-14)
    assert ls.lam == pytest.approx(0.01)


def test_example_5_5_lambda_and_eq_5_33():
    """Ex. 5.5 (thesis-notes): μ = 1, f_n = 2 N, m_max = 7e-3 N·m -> λ = 3.5e-3 m; with dr_l/dθ_n = R = 7 cm,
    eq. 5.33 gives f_l = 1.9975 N, m_n = 3.496e-4 N·m."""
    ls = pg.limit_surface("ellipse", mu=1.0, f_n=2.0, m_max=7e-3)
    assert ls.lam == pytest.approx(3.5e-3, rel=1e-12)
    R = 0.07
    f_l, f_m, m_n = ls.load([R, 0.0, 1.0])               # slip twist with v_l/ω_n = R
    assert f_l == pytest.approx(1.9975, abs=5e-5)
    assert m_n == pytest.approx(3.496e-4, abs=5e-8)
    assert f_m == 0.0
    # eq. 5.33 in closed form, and eq. 5.32 (the load on the ellipse)
    lam, mfn = 3.5e-3, 2.0
    assert f_l == pytest.approx(R / lam * mfn / np.sqrt(R ** 2 / lam ** 2 + 1), rel=1e-13)
    assert m_n == pytest.approx(mfn * lam / np.sqrt(R ** 2 / lam ** 2 + 1), rel=1e-13)
    assert f_l ** 2 + m_n ** 2 / lam ** 2 == pytest.approx(mfn ** 2, rel=1e-13)
    # eq. 5.13 backwards: the twist of that load has v_l/ω_n = λ² f_l/m_n = R
    xi = ls.twist([f_l, f_m, m_n])
    assert xi[0] / xi[2] == pytest.approx(R, rel=1e-12)


# --------------------------------------------------------------------------- the surface


@pytest.mark.parametrize("model", ["cone", *SOFT])
def test_gauge_is_the_thesis_constraint(model):
    rng = np.random.default_rng(1)
    load = rng.normal(size=(500, 3)) * [MU * FN, MU * FN, MMAX] * rng.uniform(0, 2, (500, 1))
    ls = surface(model)
    np.testing.assert_allclose(ls.gauge(load), thesis_constraint(model, load), rtol=1e-13, atol=1e-15)
    # at another normal force with μ and λ fixed (SPEC §6: m_max' = λ μ f_n')
    fn2 = rng.uniform(0.5, 5, 500)
    want = thesis_constraint(model, load, f_n=fn2, m_max=ls.lam * MU * fn2)
    np.testing.assert_allclose(ls.gauge(load, f_n=fn2), want, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(ls.with_normal_force(2.5).gauge(load), ls.gauge(load, f_n=2.5), rtol=1e-14)


@pytest.mark.parametrize("model", ["cone", *SOFT])
def test_load_is_maximum_dissipation(model):
    rng = np.random.default_rng(2)
    ls = surface(model)
    xi = random_twists(rng, 300, ls.lam if ls.lam else 1.0)
    load = ls.load(xi)
    np.testing.assert_allclose(ls.gauge(load), 1.0, rtol=1e-13)
    np.testing.assert_allclose(thesis_constraint(model, load), 1.0, rtol=1e-13)
    power = np.sum(load * xi, axis=1)
    np.testing.assert_allclose(ls.dissipation(xi), power, rtol=1e-14)
    if model == "cone":          # a point contact dissipates μ f_n |v| and carries no moment
        np.testing.assert_allclose(power, MU * FN * np.hypot(xi[:, 0], xi[:, 1]), rtol=1e-13)
        assert np.all(load[:, 2] == 0)
        return
    np.testing.assert_allclose(power, max_dissipation(model, xi), rtol=1e-9)
    # no point of the surface dissipates more (random points on it, all azimuths)
    pts = rng.normal(size=(20000, 3)) * [MU * FN, MU * FN, MMAX]
    pts /= thesis_constraint(model, pts)[:, None]
    assert np.all(pts @ xi.T <= power + 1e-12 * np.abs(power))


@pytest.mark.parametrize("model", ["cone", *SOFT])
def test_normality_by_finite_differences(model):
    """twist(ℓ) and normal(ℓ) against the finite-difference gradient of the gauge, away from kinks."""
    rng = np.random.default_rng(3)
    ls = surface(model)
    th = rng.uniform(-1.4, 1.4, 200)
    th = th[np.abs(np.abs(th) - np.pi / 4) > 0.05]       # away from the decoupled rims (ψ_load = ±45°)
    az = rng.uniform(0, 2 * np.pi, th.size)
    load = np.stack([np.cos(th) * np.cos(az) * MU * FN, np.cos(th) * np.sin(az) * MU * FN,
                     np.sin(th) * MMAX], -1) * rng.uniform(0.3, 3, (th.size, 1))
    h = np.array([MU * FN, MU * FN, MMAX]) * 1e-7
    grad = np.array([fd_gradient(lambda x: thesis_constraint(model, x), l, h) for l in load])
    np.testing.assert_allclose(ls.normal(load), grad, rtol=1e-6, atol=1e-6 * np.abs(grad).max())
    unit = grad / np.linalg.norm(grad, axis=1, keepdims=True)
    np.testing.assert_allclose(ls.twist(load), unit, atol=1e-7)
    # Euler: normal(ℓ)·ℓ = gauge(ℓ)
    np.testing.assert_allclose(np.sum(ls.normal(load) * load, axis=1), ls.gauge(load), rtol=1e-12)


@pytest.mark.parametrize("model", SOFT)
def test_round_trips(model):
    rng = np.random.default_rng(4)
    ls = surface(model)
    xi = random_twists(rng, 400, ls.lam)
    load = ls.load(xi)
    # the twist that produced a load is in that load's normal cone
    np.testing.assert_allclose(ls.project_twist(load, xi), xi, rtol=1e-12, atol=1e-12 * np.abs(xi).max())
    # twist(load) dissipates the most at the same load: load(twist(ℓ)) and ℓ have the same power
    t = ls.twist(load)
    np.testing.assert_allclose(np.sum(ls.load(t) * t, axis=1), np.sum(load * t, axis=1), rtol=1e-12)
    if model == "ellipse":       # strictly convex and smooth: exact inverses of each other
        unit = xi / np.linalg.norm(xi, axis=1, keepdims=True)
        np.testing.assert_allclose(t, unit, atol=1e-14)
        inside = load * rng.uniform(0.1, 2, (400, 1))
        np.testing.assert_allclose(ls.load(ls.twist(inside)), inside / ls.gauge(inside)[:, None], rtol=1e-13)


def test_vectorised_shapes():
    ls = surface("ellipse")
    rng = np.random.default_rng(5)
    load = rng.normal(size=(4, 5, 3))
    assert ls.gauge(load).shape == (4, 5)
    assert ls.load(load).shape == ls.twist(load).shape == ls.normal(load).shape == (4, 5, 3)
    nc = ls.normal_cone(load)
    assert nc.psi_min.shape == (4, 5) and nc.generators.shape == (4, 5, 2, 3)
    np.testing.assert_allclose(ls.gauge(load)[2, 3], ls.gauge(load[2, 3]), rtol=1e-15)
    assert np.ndim(ls.gauge([1.0, 0, 0])) == 0


def test_scaling_keeps_lambda():
    ls = surface("linearized")
    fast = ls.with_mu(0.45)
    assert fast.lam == pytest.approx(ls.lam) and fast.m_max == pytest.approx(ls.lam * 0.45 * FN)
    heavy = ls.with_normal_force(6.0)
    assert heavy.lam == pytest.approx(ls.lam) and heavy.m_max == pytest.approx(2 * MMAX)
    xi = random_twists(np.random.default_rng(6), 50, ls.lam)
    np.testing.assert_allclose(heavy.load(xi), 2 * ls.load(xi), rtol=1e-14)
    np.testing.assert_allclose(ls.load(xi, f_n=6.0), heavy.load(xi), rtol=1e-14)
    np.testing.assert_allclose(heavy.normal(xi), ls.normal(xi, f_n=6.0), rtol=1e-14)
    assert heavy == ls.with_normal_force(6.0) and heavy != ls
    # normal forces broadcast both ways: one load at several f_n, or one f_n per load
    np.testing.assert_allclose(ls.gauge(xi[0], f_n=[3.0, 6.0]), [ls.gauge(xi[0]), heavy.gauge(xi[0])], rtol=1e-14)
    np.testing.assert_allclose(ls.load(xi[:2], f_n=[[3.0], [6.0]])[1], heavy.load(xi[:2]), rtol=1e-14)
    assert heavy.as_dict()["m_max"] == pytest.approx(2 * MMAX) and "_shape" not in heavy.as_dict()


# --------------------------------------------------------------------------- kinks and normal cones


def _cone_members(nc, k, n=501):
    """Brute-force elements of the normal cone k (as normalised twists), incl. the revolved apex cones."""
    psi = np.linspace(nc.psi_min[k], nc.psi_max[k], n)
    if nc.apex[k]:
        az = np.linspace(0, 2 * np.pi, 181)
        P, A = np.meshgrid(psi, az)
        return np.stack([np.cos(P) * np.cos(A), np.cos(P) * np.sin(A), np.sin(P)], -1).reshape(-1, 3)
    ax = nc.axis[k]
    return np.stack([np.cos(psi) * ax[0], np.cos(psi) * ax[1], np.sin(psi)], -1)


def test_linearized_normal_cones():
    ls = surface("linearized")
    lam = ls.lam
    rim = [MU * FN * 0.6, MU * FN * 0.8, 0.0]
    apex = [0.0, 0.0, MMAX]
    side = [0.5 * MU * FN, 0.0, -0.5 * MMAX]
    nc = ls.normal_cone([rim, apex, side])
    np.testing.assert_allclose(nc.psi_min, [-np.pi / 4, np.pi / 4, -np.pi / 4])
    np.testing.assert_allclose(nc.psi_max, [np.pi / 4, np.pi / 2, -np.pi / 4])
    assert nc.apex.tolist() == [False, True, False] and nc.smooth.tolist() == [False, False, True]
    np.testing.assert_allclose(nc.axis[0], [0.6, 0.8])
    g = nc.generators[0]            # rim: (ê, ±1) in normalised twists -> ω = ±1/λ per unit v
    np.testing.assert_allclose(g[:, 2] / np.hypot(g[:, 0], g[:, 1]), [-1 / lam, 1 / lam], rtol=1e-12)
    # twist resolves kinks by the bisector
    np.testing.assert_allclose(ls.twist(rim), [0.6, 0.8, 0.0], atol=1e-15)
    np.testing.assert_allclose(ls.twist(apex), [0.0, 0.0, 1.0], atol=1e-15)
    # loads from twists on either side of the rim / apex land on the kink
    np.testing.assert_allclose(ls.load([1.0, 0, 0.5 / lam]), [MU * FN, 0, 0], atol=1e-15)
    np.testing.assert_allclose(ls.load([0.3, 0.4, 0.9 / lam]), [0, 0, MMAX], atol=1e-15)
    # a 45° twist is a whole generatrix: its middle
    np.testing.assert_allclose(ls.load([1.0, 0, 1 / lam]), [MU * FN / 2, 0, MMAX / 2], rtol=1e-14)


def test_decoupled_normal_cones():
    ls = surface("decoupled")
    edge = [0.0, -MU * FN, MMAX]
    top = [0.2 * MU * FN, 0.0, -MMAX]
    nc = ls.normal_cone([edge, top])
    np.testing.assert_allclose(nc.psi_min, [0, -np.pi / 2])
    np.testing.assert_allclose(nc.psi_max, [np.pi / 2, -np.pi / 2])
    np.testing.assert_allclose(ls.twist(top), [0, 0, -1.0], atol=1e-15)
    bis = ls.twist(edge)               # bisector (0, −1, 1) in normalised twists
    np.testing.assert_allclose(bis / np.linalg.norm(bis), np.array([0, -1, 1 / ls.lam]) / np.hypot(1, 1 / ls.lam))
    # pure spin: the centre of the top face; pure translation: the middle of the side
    np.testing.assert_allclose(ls.load([0, 0, -2.0]), [0, 0, -MMAX])
    np.testing.assert_allclose(ls.load([0, 3.0, 0]), [0, MU * FN, 0])


@pytest.mark.parametrize("model", SOFT)
def test_project_twist_is_the_nearest_cone_element(model):
    """Projection onto a convex cone K is characterised by p ∈ K, (d − p)·p = 0 and (d − p)·c ≤ 0 for all
    c ∈ K; checked against brute-force members of K, at kinks and at smooth points."""
    rng = np.random.default_rng(7)
    ls = surface(model)
    lam = ls.lam
    loads = np.array([[MU * FN, 0, 0], [0, 0, MMAX], [0, 0, -MMAX], [0.6 * MU * FN, -0.8 * MU * FN, MMAX],
                      [0.3 * MU * FN, 0.4 * MU * FN, 0.2 * MMAX]])
    nc = ls.normal_cone(loads)
    for k in range(len(loads)):
        cand = _cone_members(nc, k)
        for _ in range(20):
            d = rng.normal(size=3)
            p = ls.project_twist(loads[k], d / [1, 1, lam]) * [1, 1, lam]      # back to normalised
            r = np.maximum(cand @ d, 0)[:, None] * cand                        # best point on each ray
            assert np.linalg.norm(p - d) <= np.min(np.linalg.norm(r - d, axis=1)) + 1e-9
            assert abs((d - p) @ p) <= 1e-12
            assert np.max(cand @ (d - p)) <= 1e-12
            if np.linalg.norm(p) > 0:          # p is in K: its meridian angle is inside the fan
                ax = p[:2] / np.linalg.norm(p[:2]) if nc.apex[k] and np.linalg.norm(p[:2]) > 0 else nc.axis[k]
                psi = np.arctan2(p[2], p[:2] @ ax)
                assert nc.psi_min[k] - 1e-12 <= psi <= nc.psi_max[k] + 1e-12
                np.testing.assert_allclose(p[:2], (p[:2] @ ax) * ax, atol=1e-12)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("kwargs, match", [
    (dict(model="ellipse", mu=0.0, f_n=1.0, m_max=0.01), "mu"),
    (dict(model="ellipse", mu=-1, f_n=1.0, m_max=0.01), "mu"),
    (dict(model="ellipse", mu=0.5, f_n=0.0, m_max=0.01), "f_n"),
    (dict(model="ellipse", mu=0.5, f_n=np.nan, m_max=0.01), "f_n"),
    (dict(model="linearized", mu=0.5, f_n=1.0, m_max=0.0), "m_max"),
    (dict(model="decoupled", mu=0.5, f_n=1.0, m_max=-1e-3), "m_max"),
    (dict(model="ellipse", mu=0.5, f_n=1.0), "m_max"),
    (dict(model="cone", mu=0.5, f_n=1.0, m_max=0.01), "m_max"),
    (dict(model="elipse", mu=0.5, f_n=1.0, m_max=0.01), "did you mean 'ellipse'"),
    (dict(model="Linearised", mu=0.5, f_n=1.0, m_max=0.01), "did you mean 'linearized'"),
    (dict(model=3, mu=0.5, f_n=1.0, m_max=0.01), "model"),
    (dict(model="ellipse", mu="a", f_n=1.0, m_max=0.01), "mu"),
])
def test_bad_construction(kwargs, match):
    with pytest.raises(pg.InvalidGraspError, match=match):
        pg.limit_surface(**kwargs)


def test_bad_loads_and_twists():
    ls = surface("ellipse")
    with pytest.raises(pg.InvalidGraspError, match="load contains NaN"):
        ls.gauge([[1.0, np.nan, 0]])
    with pytest.raises(pg.InvalidGraspError, match="twist contains NaN"):
        ls.load([np.inf, 0, 0])
    with pytest.raises(pg.InvalidGraspError, match=r"twist\[1\] is zero"):
        ls.load([[1.0, 0, 0], [0, 0, 0]])
    with pytest.raises(pg.InvalidGraspError, match=r"load\[0, 1\] is zero"):
        ls.twist([[[1.0, 0, 0], [0, 0, 0]]])
    with pytest.raises(pg.InvalidGraspError, match="shape"):
        ls.gauge([1.0, 2.0])
    with pytest.raises(pg.InvalidGraspError, match="f_n"):
        ls.gauge([1.0, 0, 0], f_n=-1.0)
    with pytest.raises(pg.InvalidGraspError, match="f_n"):
        ls.with_normal_force(0)
    with pytest.raises(pg.InvalidGraspError, match="mu"):
        ls.with_mu(-0.1)
    cone = surface("cone")
    with pytest.raises(pg.InvalidGraspError, match=r"twist has v_l = v_m = 0"):
        cone.load([0, 0, 1.0])
    with pytest.raises(pg.InvalidGraspError, match="tangential"):
        cone.twist([0, 0, 1.0])
    assert isinstance(pg.InvalidGraspError("x"), pg.PingraspError)


def test_docstring_examples_run():
    for name in ("limit_surface", "limit_models"):
        mod = importlib.import_module(f"pingrasp.friction.{name}")
        failed, _ = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert failed == 0, f"doctest failures in pingrasp.friction.{name}"
