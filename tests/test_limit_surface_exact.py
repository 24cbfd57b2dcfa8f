"""The exact limit surface of Coulomb friction over a contact patch (SPEC §6, thesis §4.2.2).

References written here, independent of pingrasp.friction's elliptic-integral and Newton code:

* ``centre_polar_load``: Coulomb sums in polar coordinates about the instantaneous centre of rotation, where
  the slip direction is the polar angle (smooth), Gauss–Legendre in r and trapezoid/Gauss in the angle;
  converged to ~1e-14 (checked below by refinement);
* ``disk_polar_grid_load``: the obvious brute force, a polar grid about the disk centre;
* ``coulomb_sum``: Σ μ f_i û_i over sampled points, and the gauge by polar duality on a dense set of twists;
* finite differences of the gauge for normality.
"""

import numpy as np
import pytest
from limit_surface_oracle import centre_polar_load

import pingrasp as pg

PRESSURES = {            # normalised to ∫p dA = 1 on the unit disk; first polar moments ∫p ρ dA
    "uniform": (lambda r: (r <= 1) / np.pi, 2 / 3),
    "hertz": (lambda r: 1.5 / np.pi * np.sqrt(np.clip(1 - r * r, 0, None)), 3 * np.pi / 16),
    "parabolic": (lambda r: 2 / np.pi * np.clip(1 - r * r, 0, None), 8 / 15),
}
A = 0.012        # disk radius (m)
MU, FN = 0.8, 2.5


def disk_polar_grid_load(p, a, twists, nr=200, nphi=400):
    """Brute-force Coulomb sums on a polar grid about the disk centre (Gauss–Legendre ρ × uniform φ)."""
    x, w = np.polynomial.legendre.leggauss(nr)
    rho, wr = (x + 1) / 2 * a, w / 2 * a
    phi = (np.arange(nphi) + 0.5) * 2 * np.pi / nphi
    R, PH = np.meshgrid(rho, phi, indexing="ij")
    X, Y = (R * np.cos(PH)).ravel(), (R * np.sin(PH)).ravel()
    W = (p(R / a) / a ** 2 * R * wr[:, None] * (2 * np.pi / nphi)).ravel()
    return coulomb_sum(np.stack([X, Y], -1), W, twists)


def coulomb_sum(points, forces, twists):
    """Σ f_i û_i and Σ f_i (x_i × û_i)·ẑ with û_i the unit slip velocity v + ω ẑ × x_i (0 where it is 0)."""
    twists = np.asarray(twists, float).reshape(-1, 3)
    out = np.empty_like(twists)
    step = max(1, 2 ** 20 // len(points))
    for i in range(0, len(twists), step):
        vx, vy, om = (twists[i:i + step, k:k + 1] for k in range(3))
        ux, uy = vx - om * points[:, 1], vy + om * points[:, 0]
        n = np.hypot(ux, uy)
        k = np.where(n > 0, forces / np.where(n > 0, n, 1), 0.0)
        out[i:i + step] = np.stack([(ux * k).sum(1), (uy * k).sum(1),
                                    ((points[:, 0] * uy - points[:, 1] * ux) * k).sum(1)], -1)
    return out


def random_twists(rng, n, lam):
    z = rng.normal(size=(n, 3))
    return z * [1, 1, 1 / lam] * rng.uniform(0.2, 5, (n, 1))


def disk_samples(nr, nphi, a=A, pressure="uniform"):
    p = PRESSURES[pressure][0]
    x, w = np.polynomial.legendre.leggauss(nr)
    rho, wr = (x + 1) / 2 * a, w / 2 * a
    phi = (np.arange(nphi) + 0.5) * 2 * np.pi / nphi
    R, PH = np.meshgrid(rho, phi, indexing="ij")
    pts = np.stack([(R * np.cos(PH)).ravel(), (R * np.sin(PH)).ravel()], -1)
    return pts, (p(R / a) * R * wr[:, None]).ravel()


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def angle(a, b):
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


# --------------------------------------------------------------------------- the disk


def test_reference_is_converged():
    p = PRESSURES["hertz"][0]
    tw = np.array([[1, 0, 1.2 / A], [0.3, 0.4, -2 / A], [0.5, 0, 0.5 / (0.99 * A)], [0.5, 0, 0.5 / (1.01 * A)]])
    np.testing.assert_allclose(centre_polar_load(p, A, tw), centre_polar_load(p, A, tw, 128, 1024), atol=1e-13)


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")     # roundoff at 1e-15
def test_ring_integrals_against_adaptive_quadrature():
    """The closed-form angular integrals of one ring against scipy's adaptive quadrature of the integrands
    (d − ρ cos φ)/r and (ρ² − dρ cos φ)/r, r = |x − c|, near and far from the rotation centre."""
    from scipy import integrate

    from pingrasp.friction.exact_disk import ring_integrals

    for rho, d in [(0.3, 1.0), (1.0, 0.3), (0.5, 0.5 + 1e-7), (0.5, 0.5 - 1e-9), (1e-6, 1.0), (1.0, 1e-6),
                   (0.9, 0.91), (2.0, 50.0)]:
        r = lambda ph: np.sqrt((rho - d) ** 2 + 4 * rho * d * np.sin(ph / 2) ** 2)
        pts = [10.0 ** -k for k in range(1, 10)]
        kw = dict(points=pts, limit=400, epsabs=1e-15, epsrel=1e-14)
        a_f = 2 * integrate.quad(lambda ph: (d - rho * np.cos(ph)) / r(ph), 0, np.pi, **kw)[0]
        a_m = 2 * integrate.quad(lambda ph: (rho ** 2 - d * rho * np.cos(ph)) / r(ph), 0, np.pi, **kw)[0]
        got_f, got_m = ring_integrals(np.array([rho]), np.array([1.0]), np.array([d]))
        assert got_f[0] == pytest.approx(a_f, abs=1e-13), (rho, d)
        assert rho * got_m[0] == pytest.approx(a_m, abs=1e-13), (rho, d)


@pytest.mark.parametrize("pressure", list(PRESSURES))
def test_disk_m_max(pressure):
    ls = pg.limit_surface("exact", MU, FN, radius=A, pressure=pressure)
    want = PRESSURES[pressure][1]
    assert ls.m_max / (MU * FN * A) == pytest.approx(want, rel=1e-14)
    assert ls.lam == pytest.approx(want * A, rel=1e-14)
    # a callable p(ρ) of the same shape (any scale) gives the same numbers
    p = PRESSURES[pressure][0]
    lc = pg.limit_surface("exact", MU, FN, radius=A, pressure=lambda rho: 7.0 * p(rho / A))
    assert lc.m_max / (MU * FN * A) == pytest.approx(want, rel=1e-9 if pressure == "uniform" else 1e-7)
    # the soft analytic models take m_max from the same pressure
    ell = pg.limit_surface("ellipse", MU, FN, radius=A, pressure=pressure)
    assert ell.m_max == pytest.approx(ls.m_max, rel=1e-15) and ell.pressure == pressure
    # the surface meets the axes at (μ f_n, 0) and (0, m_max)
    np.testing.assert_allclose(ls.load([[2.0, 0, 0], [0, 0, -3.0]]), [[MU * FN, 0, 0], [0, 0, -ls.m_max]],
                               atol=1e-15)


@pytest.mark.parametrize("pressure", list(PRESSURES))
def test_disk_load_against_centre_polar_reference(pressure):
    rng = np.random.default_rng(10)
    ls = pg.limit_surface("exact", MU, FN, radius=A, pressure=pressure)
    tw = random_twists(rng, 12, ls.lam)
    d = np.array([0.05, 0.5, 0.97, 0.999, 1.001, 1.03, 3.0]) * A      # rotation centres across the rim
    tw = np.vstack([tw, np.stack([d, np.zeros_like(d), np.ones_like(d)], -1), [[0, 0, 1.0], [1.0, 0, 0]]])
    ref = centre_polar_load(PRESSURES[pressure][0], A, tw)
    got = ls.load(tw) / [ls.f_max, ls.f_max, ls.f_max]
    np.testing.assert_allclose(got, ref, atol=5e-11)


@pytest.mark.parametrize("pressure", list(PRESSURES))
def test_disk_load_against_brute_force_grid(pressure):
    """Random twists against the obvious polar-grid sum (300 × 600); the grid itself is accurate to only
    ~1e-5 (its error near the rotation centre, which falls anywhere between grid points), the reference
    above to 1e-14."""
    rng = np.random.default_rng(11)
    ls = pg.limit_surface("exact", MU, FN, radius=A, pressure=pressure)
    tw = random_twists(rng, 60, ls.lam)
    ref = disk_polar_grid_load(PRESSURES[pressure][0], A, tw, 300, 600)
    got = ls.load(tw) / [ls.f_max, ls.f_max, ls.f_max]
    np.testing.assert_allclose(got, ref, atol=3e-5)


@pytest.mark.parametrize("pressure", list(PRESSURES))
def test_disk_round_trips_and_normality(pressure):
    rng = np.random.default_rng(12)
    ls = pg.limit_surface("exact", MU, FN, radius=A, pressure=pressure)
    xi = random_twists(rng, 200, ls.lam)
    load = ls.load(xi)
    np.testing.assert_allclose(ls.gauge(load), 1.0, atol=1e-13)
    assert np.max(angle(ls.twist(load), unit(xi))) < 1e-12
    inside = load * rng.uniform(0.1, 3, (200, 1))
    np.testing.assert_allclose(ls.gauge(inside), np.linalg.norm(inside, axis=1) / np.linalg.norm(load, axis=1),
                               rtol=1e-13)
    np.testing.assert_allclose(ls.load(ls.twist(inside)), load, atol=1e-13 * ls.f_max)
    # normality: twist(ℓ) along the finite-difference gradient of the gauge (eqs. 5.8-5.14)
    h = np.array([ls.f_max, ls.f_max, ls.m_max]) * 1e-6
    for l in load[:20]:
        g = np.array([(ls.gauge(l + e) - ls.gauge(l - e)) / (2 * e[k]) for k, e in enumerate(np.diag(h))])
        np.testing.assert_allclose(ls.normal(l), g, rtol=1e-6, atol=1e-7 * np.abs(g).max())
        assert angle(ls.twist(l), unit(g)) < 1e-6
    np.testing.assert_allclose(np.sum(ls.normal(load) * load, axis=1), 1.0, rtol=1e-12)   # Euler


def test_disk_lies_between_the_linearized_model_and_the_ellipse():
    """The thesis's ellipse (eq. 4.3) through (μ f_n, 0), (0, m_max) contains the exact surface; the
    linearized bicone (eq. 4.4, the convex hull of those points) lies inside it (convexity)."""
    rng = np.random.default_rng(13)
    for pressure in PRESSURES:
        ls = pg.limit_surface("exact", MU, FN, radius=A, pressure=pressure)
        load = ls.load(random_twists(rng, 2000, ls.lam))
        ell = pg.limit_surface("ellipse", MU, FN, m_max=ls.m_max)
        lin = pg.limit_surface("linearized", MU, FN, m_max=ls.m_max)
        assert np.all(ell.gauge(load) <= 1 + 1e-12), pressure
        assert np.all(lin.gauge(load) >= 1 - 1e-12), pressure


def test_scaling_of_the_exact_surface():
    ls = pg.limit_surface("exact", MU, FN, radius=A, pressure="hertz")
    xi = random_twists(np.random.default_rng(14), 20, ls.lam)
    heavy, kinetic = ls.with_normal_force(2 * FN), ls.with_mu(0.5 * MU)
    assert heavy.lam == ls.lam == kinetic.lam and heavy.radius == A
    np.testing.assert_allclose(heavy.load(xi), 2 * ls.load(xi), rtol=1e-14)
    np.testing.assert_allclose(kinetic.load(xi), 0.5 * ls.load(xi), rtol=1e-14)
    np.testing.assert_allclose(ls.gauge(ls.load(xi), f_n=2 * FN), 0.5, rtol=1e-13)
    assert heavy == ls.with_normal_force(2 * FN)
    assert ls != pg.limit_surface("exact", MU, FN, radius=A, pressure="uniform")
    p = PRESSURES["parabolic"][0]
    c1 = pg.limit_surface("exact", MU, FN, radius=A, pressure=p)
    assert c1 == pg.limit_surface("exact", MU, FN, radius=A, pressure=p) and c1.pressure == "callable"
    assert c1 != pg.limit_surface("exact", MU, FN, radius=A, pressure=lambda r: p(r))
    import json
    assert json.loads(json.dumps(c1.as_dict()))["m_max"] == pytest.approx(c1.m_max)


# --------------------------------------------------------------------------- sampled pressures


def test_sampled_load_is_the_coulomb_sum():
    rng = np.random.default_rng(20)
    pts = rng.normal(size=(50, 2)) * 0.01
    f = rng.uniform(0, 1, 50)
    ls = pg.limit_surface("exact", MU, FN, pressure=(pts, f))
    assert ls.m_max == pytest.approx(MU * FN * np.sum(f * np.hypot(*pts.T)) / f.sum(), rel=1e-14)
    xi = random_twists(rng, 100, ls.lam)
    xi[0] = [pts[3, 1] * 2.0, -pts[3, 0] * 2.0, 2.0]            # rotation about sample 3: u_3 = 0
    np.testing.assert_allclose(ls.load(xi), MU * FN / f.sum() * coulomb_sum(pts, f, xi), rtol=1e-12,
                               atol=1e-14)


def _dense_sphere(n):
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    t = np.pi * (1 + 5 ** 0.5) * i
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(t), r * np.sin(t), z], -1)


@pytest.mark.filterwarnings("error::pingrasp.errors.GraspWarning")
@pytest.mark.parametrize("case", ["random", "three points", "collinear", "two points"])
def test_sampled_gauge_is_the_polar_maximum(case):
    """G(ℓ) = max over twists of ℓ·ξ/h(ξ) (h = the Coulomb-sum dissipation): our gauge is attained at our
    twist, and no twist of a dense set (with the rotations about each sample, where h has kinks) does
    better."""
    rng = np.random.default_rng(21)
    pts = {"random": rng.normal(size=(40, 2)) * 0.01,
           "three points": np.array([[0.01, 0], [-0.005, 0.008], [-0.004, -0.009]]),
           "collinear": np.array([[-0.01, 0.0], [0.002, 0.0], [0.008, 0.0]]),
           "two points": np.array([[0.01, 0.002], [-0.006, -0.001]])}[case]
    f = rng.uniform(0.2, 1, len(pts))
    ls = pg.limit_surface("exact", MU, FN, pressure=(pts, f))
    dirs = _dense_sphere(40000) * [1, 1, 1 / ls.lam]
    spins = np.stack([pts[:, 1], -pts[:, 0], np.ones(len(pts))], -1)     # rotations about each sample
    dirs = np.vstack([dirs, spins, -spins])
    h = MU * FN / f.sum() * np.sum(coulomb_sum(pts, f, dirs) * dirs, axis=1)
    loads = np.vstack([rng.normal(size=(30, 3)) * [ls.f_max, ls.f_max, ls.m_max],
                       ls.load(random_twists(rng, 10, ls.lam)) * rng.uniform(0.5, 2, (10, 1))])
    g = ls.gauge(loads)
    xi = ls.twist(loads)
    h_at = MU * FN / f.sum() * np.sum(coulomb_sum(pts, f, xi) * xi, axis=1)
    np.testing.assert_allclose(np.sum(loads * xi, axis=1) / h_at, g, rtol=1e-12)    # attained
    best = np.max((loads @ dirs.T) / h, axis=1)
    assert np.all(best <= g * (1 + 1e-12))                                         # not beaten
    assert np.all(best >= g * (1 - 2e-3))                                          # the set is dense


@pytest.mark.filterwarnings("error::pingrasp.errors.GraspWarning")
def test_sampled_round_trips_and_faces():
    rng = np.random.default_rng(22)
    pts, f = disk_samples(6, 12)
    ls = pg.limit_surface("exact", MU, FN, pressure=(pts, f))
    xi = random_twists(rng, 200, ls.lam)
    k = rng.integers(0, len(pts), 20)                          # rotations about sample points: faces
    xi[:20] = np.stack([pts[k, 1], -pts[k, 0], np.ones(20)], -1) * rng.uniform(-3, 3, (20, 1))
    load = ls.load(xi)
    np.testing.assert_allclose(ls.gauge(load), 1.0, atol=1e-12)
    assert np.max(angle(ls.twist(load), unit(xi))) < 1e-9
    # normality by finite differences at smooth points
    h = np.array([ls.f_max, ls.f_max, ls.m_max]) * 1e-6
    for l in load[20:30]:
        g = np.array([(ls.gauge(l + e) - ls.gauge(l - e)) / (2 * e[j]) for j, e in enumerate(np.diag(h))])
        assert angle(ls.twist(l), unit(g)) < 1e-5


@pytest.mark.filterwarnings("error::pingrasp.errors.GraspWarning")
def test_samples_of_a_disk_converge_to_the_disk():
    rng = np.random.default_rng(23)
    for pressure in ("uniform", "hertz"):
        ex = pg.limit_surface("exact", MU, FN, radius=A, pressure=pressure)
        xi = random_twists(rng, 100, ex.lam)
        loads = rng.normal(size=(100, 3)) * [ex.f_max, ex.f_max, ex.m_max]
        errs = []
        for n in (4, 8, 16, 32):
            ls = pg.limit_surface("exact", MU, FN, pressure=disk_samples(n, 2 * n, pressure=pressure))
            err_load = np.max(np.abs(ls.load(xi) - ex.load(xi)) / [ex.f_max, ex.f_max, ex.m_max])
            err_gauge = np.max(np.abs(ls.gauge(loads) / ex.gauge(loads) - 1))
            errs.append((err_load, err_gauge, abs(ls.lam / ex.lam - 1)))
        errs = np.array(errs)
        assert np.all(np.diff(errs[:, :2], axis=0) < 0), (pressure, errs)     # refining always helps
        assert errs[-1, 0] < 3e-3 and errs[-1, 1] < 3e-4, (pressure, errs)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("kwargs, match", [
    (dict(radius=0.0), "radius"),
    (dict(radius=-1e-3, pressure="hertz"), "radius"),
    (dict(radius=0.01, pressure="hetz"), "did you mean 'hertz'"),
    (dict(radius=0.01, pressure="gaussian"), "pressure must be one of"),
    (dict(pressure="hertz"), "radius is required"),
    (dict(), "needs a pressure"),
    (dict(radius=0.01, m_max=0.01), "m_max is not an input"),
    (dict(radius=0.01, pressure=lambda r: 1 - 2 * r / 0.01), "non-negative"),
    (dict(radius=0.01, pressure=lambda r: 1.0), "vectorised"),
    (dict(radius=0.01, pressure=lambda r: r * np.nan), "NaN"),
    (dict(radius=0.01, pressure=lambda r: 0 * r), "zero"),
    (dict(pressure=(np.zeros((3, 2)) + [[0.01, 0]], [1.0, -0.5, 1.0])), r"forces\[1\] = -0.5"),
    (dict(pressure=(np.ones((3, 2)), [1.0, 1.0])), "pressure forces must have shape"),
    (dict(pressure=(np.ones((3, 3)), [1.0, 1.0, 1.0])), "pressure points must have shape"),
    (dict(pressure=([[np.nan, 0], [0.01, 0]], [1.0, 1.0])), "pressure points contains NaN"),
    (dict(pressure=([[0.01, 0], [0.0, 0.01]], [0.0, 0.0])), "sum to zero"),
    (dict(pressure=([[0.0, 0.0], [0.0, 0.0]], [1.0, 1.0])), "m_max = 0"),
    (dict(pressure=([[0.01, 0.0], [0.01, 0.0]], [1.0, 2.0])), "two distinct"),
    (dict(pressure=([[0.01, 0.0]], [1.0])), "two distinct"),
    (dict(pressure=(np.ones((3, 2)), np.ones(3)), radius=0.01), "radius is not used"),
    (dict(pressure=np.ones((3, 2))), "samples"),
])
def test_bad_pressures(kwargs, match):
    with pytest.raises(pg.InvalidGraspError, match=match):
        pg.limit_surface("exact", MU, FN, **kwargs)


def test_bad_loads_on_the_exact_surface():
    ls = pg.limit_surface("exact", MU, FN, radius=A)
    with pytest.raises(pg.InvalidGraspError, match="load contains NaN"):
        ls.gauge([0.1, np.nan, 0])
    with pytest.raises(pg.InvalidGraspError, match="is zero"):
        ls.load([0.0, 0.0, 0.0])
    with pytest.raises(pg.InvalidGraspError, match="is zero"):
        ls.twist(np.zeros(3))
    assert ls.gauge(np.zeros(3)) == 0.0
    ss = pg.limit_surface("exact", MU, FN, pressure=disk_samples(3, 6))
    assert ss.gauge(np.zeros((2, 3))).tolist() == [0.0, 0.0]


# --------------------------------------------------------------------------- model errors


def _forward_sweep(ex, n=4001):
    """Exact surface points from the forward map (load of twists at angles ψ), independent of the gauge."""
    psi = np.linspace(0, np.pi / 2, n)
    xi = np.stack([np.cos(psi), np.zeros(n), np.sin(psi) / ex.lam], -1)
    return xi, ex.load(xi)


@pytest.mark.parametrize("pressure", list(PRESSURES))
def test_model_error_of_the_thesis_models(pressure):
    ex = pg.limit_surface("exact", MU, FN, radius=A, pressure=pressure)
    ell = pg.fitted_ellipse(ex)
    assert ell.model == "ellipse" and ell.m_max == ex.m_max and ell.mu == MU and ell.f_n == FN
    lin = pg.limit_surface("linearized", MU, FN, m_max=ex.m_max)
    e_ell, e_lin = pg.model_error(ell, ex, n=721), pg.model_error(lin, ex, n=721)
    # the ellipse is outside (never inside), the linearized model inside (never outside)
    assert e_ell.max_inside == 0.0 and np.all(e_ell.radial_error >= -1e-12)
    assert e_lin.max_outside == 0.0 and np.all(e_lin.radial_error <= 1e-12)
    # the same numbers from the forward map: a surface point p has radial error 1/gauge_approx(p) − 1 and
    # normal error the angle between its twist and the approximation's normal there
    xi, p = _forward_sweep(ex)
    np.testing.assert_allclose(e_ell.max_outside, np.max(1 / ell.gauge(p) - 1), rtol=1e-4)
    np.testing.assert_allclose(e_lin.max_inside, np.min(1 / lin.gauge(p) - 1), rtol=1e-4)
    to_eta = np.array([1, 1, ex.lam])
    normal_ell = np.max(angle(xi * to_eta, p / [ex.f_max, ex.f_max, ex.m_max]))   # ellipse normal ∥ x
    np.testing.assert_allclose(e_ell.max_normal_error, normal_ell, rtol=1e-3)
    # the bicone's normal is at ψ = ±45° off its rim and apexes
    assert e_lin.max_normal_error <= np.pi / 4 + 1e-9
    # the axes are exact for both (the models are fitted through them)
    assert abs(e_ell.radial_error[0]) < 1e-12 and abs(e_ell.radial_error[-1]) < 1e-12
    assert e_ell.normal_error[0] < 1e-9 and e_lin.normal_error[0] == 0.0 and e_lin.normal_error[-1] == 0.0
    # the errors quoted in docs/limit-surfaces.md
    quoted = {"uniform": (7.04, 8.74, -24.45), "hertz": (6.38, 8.14, -24.92), "parabolic": (5.97, 7.73, -25.21)}
    out, nrm, inside = quoted[pressure]
    assert round(100 * e_ell.max_outside, 2) == out and round(np.degrees(e_ell.max_normal_error), 2) == nrm
    assert round(100 * e_lin.max_inside, 2) == inside


def test_model_error_with_sampled_reference_and_bad_input():
    pts, f = disk_samples(6, 12)
    ss = pg.limit_surface("exact", MU, FN, pressure=(pts, f))
    e = pg.model_error(pg.fitted_ellipse(ss), ss, n=300)
    assert e.directions.shape == (300, 3) and e.radial_error.shape == (300,)
    assert 0.03 < e.max_outside < 0.1 and e.reference == "exact (samples)"
    assert set(e.as_dict()) >= {"radial_error", "normal_error", "max_outside", "angle_normal"}
    with pytest.raises(pg.InvalidGraspError, match="cone"):
        pg.model_error(pg.limit_surface("cone", MU, FN), ss)
    with pytest.raises(pg.InvalidGraspError, match="n must be"):
        pg.model_error(pg.fitted_ellipse(ss), ss, n=1)
    with pytest.raises(pg.InvalidGraspError, match="LimitSurface"):
        pg.fitted_ellipse("ellipse")


def test_docstring_examples_run():
    import doctest
    import importlib
    for name in ("exact_disk", "exact_samples", "limit_errors"):
        mod = importlib.import_module(f"pingrasp.friction.{name}")
        failed, _ = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert failed == 0, f"doctest failures in pingrasp.friction.{name}"


@pytest.mark.parametrize("pressure", ["uniform", "hertz", "parabolic"])
def test_rotation_centre_on_the_rim_is_finite(pressure):
    """Regression (found by the sliding work): a twist whose rotation centre lies on the patch's rim gave NaN
    for Hertz and parabolic pressures (a quadrature node on the centre's ring, K(1) = inf)."""
    import warnings
    ls = pg.limit_surface("exact", 1.0, 2.0, radius=5.25e-3, pressure=pressure)
    psi = np.arctan(ls.lam / 5.25e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loads = np.array([ls.load([np.cos(psi + d), 0.0, np.sin(psi + d) / ls.lam]) for d in (-1e-12, 0.0, 1e-12)])
    assert np.all(np.isfinite(loads)) and np.allclose(loads, loads[0], rtol=1e-9, atol=0)
    assert abs(float(ls.gauge(loads[1])) - 1.0) < 1e-9
