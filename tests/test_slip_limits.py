"""Load limits along directions (max_load, safe_region) and critical configurations (eq. 4.26), against a
bisection of the slip measures (the reference: only slip_analysis, no shared limit code)."""

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.friction.examples import example_4_1, example_4_3
from grasps import allegro_grasp, five_bar_grasp


def admissible(grasp, load, model, kw):
    s = pg.slip_analysis(grasp, load, model=model, **kw)
    return bool(np.all(s.alpha <= 1.0) and not np.any(s.separating))


def bisection_limit(grasp, direction, model, kw, hi=1.0, cap=1e7, iters=80):
    """Largest t with every contact inside its surface and pressing under t·direction, by bisection."""
    direction = np.asarray(direction, float)
    if not admissible(grasp, 0.0 * direction, model, kw):
        return 0.0
    while admissible(grasp, hi * direction, model, kw):
        hi *= 2
        if hi > cap:
            return np.inf
    lo = 0.0
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if admissible(grasp, mid * direction, model, kw):
            lo = mid
        else:
            hi = mid
    return lo


def torsion_limits(g, factor=2.5):
    """m_max of each soft/complete contact: its nominal torsion well inside (the helper's random torsions are
    ~0.1 N·m), None elsewhere."""
    return [factor * (abs(c.wrench[5]) + 0.01 * c.wrench[2]) if c.kind in ("soft", "complete") else None
            for c in g.contacts]


def allegro(seed=3, kinds=("soft", "point", "frictionless", "soft"), mu=0.8):
    g = allegro_grasp(seed=seed, kinds=kinds, preload=1.0)
    return g, dict(mu=mu, m_max=torsion_limits(g))


CASES = {
    "allegro": allegro,
    "allegro_complete": lambda: allegro(seed=1, kinds=("complete", "soft", "point", "point"), mu=0.6),
    "five_bar": lambda: (five_bar_grasp(kind="point"), dict(mu=0.6)),
    "ex43": lambda: (example_4_3(), dict(mu=0.7, m_max=1.4 / 3)),
    "ex41": lambda: (example_4_1((1.0, 2.0, 3.0)), dict(mu=0.5)),
}


def directions(grasp, n, seed):
    rng = np.random.default_rng(seed)
    d = 3 if grasp.planar else 6
    D = rng.normal(size=(n, d))
    return D / np.linalg.norm(D, axis=1, keepdims=True)


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("model", ["linearized", "ellipse", "decoupled", "cone"])
def test_max_load_matches_bisection(name, model):
    g, kw = CASES[name]()
    D = directions(g, 6, seed=17)
    for d in D:
        r = pg.max_load(g, d, model=model, **kw)
        ref = bisection_limit(g, d, model, kw)
        if np.isinf(ref):
            assert r.magnitude == np.inf and r.mode == "none" and r.contact is None
            continue
        assert r.magnitude == pytest.approx(ref, rel=1e-9, abs=1e-12)
        # the limiting contact is at its limit there: α = 1 (slip) or f_n = 0 (separation)
        s = pg.slip_analysis(g, r.magnitude * d, model=model, **kw)
        i = r.contact
        if r.mode == "slip":
            assert s.alpha[i] == pytest.approx(1.0, rel=1e-7)
        else:
            assert r.mode == "separation"
            assert abs(s.normal_force[i]) <= 1e-7 * np.abs(s.normal_force).max()
        assert np.all(s.alpha <= 1 + 1e-7)


@pytest.mark.parametrize("name", sorted(CASES))
def test_safe_region_equals_max_load(name):
    g, kw = CASES[name]()
    D = directions(g, 40, seed=5) * np.random.default_rng(1).uniform(0.1, 10, (40, 1))
    for model in ("linearized", "ellipse"):
        r = pg.safe_region(g, D, model=model, **kw)
        for k, d in enumerate(D):
            m = pg.max_load(g, d, model=model, **kw)
            assert r.magnitude[k] == m.magnitude or r.magnitude[k] == pytest.approx(m.magnitude, rel=1e-12)
            assert r.mode[k] == m.mode
            assert r.contact[k] == (-1 if m.contact is None else m.contact)
            np.testing.assert_allclose(r.contact_magnitudes[k], m.contact_magnitudes, rtol=1e-12)
    lim = r.limit_load
    assert lim.shape == D.shape


def test_separation_mode_and_none():
    # a frictionless contact pulled away separates; a pure squeeze along the normals never slips
    J = [np.eye(6)[:, [2]], np.eye(6)[:, [2]]]
    JB = [np.diag([1.0, 1, 1, 1, 1, 1]), np.diag([-1.0, 1, -1, -1, 1, -1])]   # normals +z and −z of B
    g = pg.Grasp.from_matrices(J_theta=J, J_B=JB, kinds=["frictionless"] * 2, joint_stiffness=np.eye(2) * 100,
                               forces=[[1.0], [1.0]])
    # its K_e only resists z: load along z
    r = pg.max_load(g, [0, 0, 1.0, 0, 0, 0])
    # +z on the object presses contact 2 (normal −z) and unloads contact 1 (normal +z) by half each
    assert r.mode == "separation" and r.contact == 0 and r.magnitude == pytest.approx(2.0)
    g2 = example_4_1((1.0, 1.0, 1.0))
    # a moment about y (l of every finger) is carried by tangential forces: slip; the zero load is refused
    r = pg.max_load(g2, [0, 0, 0, 0, 1.0, 0], model="cone", mu=0.5)
    assert r.mode == "slip"
    with pytest.raises(pg.InvalidGraspError, match="zero wrench"):
        pg.max_load(g2, np.zeros(6), mu=0.5)
    with pytest.raises(pg.InvalidGraspError, match=r"directions\[1\] is the zero wrench"):
        pg.safe_region(g2, [[1.0, 0, 0, 0, 0, 0], [0] * 6], mu=0.5)


def test_contact_already_outside_gives_zero():
    g = example_4_3()
    # μ = 0.4: |f_t| = 1 > μ f_n = 0.8 at f₀ (the cone at the nominal forces)
    r = pg.max_load(g, [1.0, 0, 0, 0, 0, 0], model="cone", mu=0.4)
    assert r.magnitude == 0.0 and r.mode == "slip"


def test_bad_directions():
    g, kw = allegro()
    with pytest.raises(pg.InvalidGraspError, match="one wrench"):
        pg.max_load(g, np.ones((2, 6)), **kw)
    with pytest.raises(pg.InvalidGraspError, match=r"\(N, 6\) array"):
        pg.safe_region(g, np.ones(6), **kw)
    with pytest.raises(pg.InvalidGraspError, match="NaN"):
        pg.safe_region(g, [[np.nan, 0, 0, 0, 0, 0]], **kw)


# ---------------------------------------------------------------------------------------------
# critical configurations (eq. 4.26)
# ---------------------------------------------------------------------------------------------

def test_critical_configurations_example_4_1():
    # §4.6: along ±y all three fingers slip together; along +x fingers 2 and 3 together (a tie by symmetry)
    c = pg.critical_configurations(example_4_1((1.0, 2.0, 3.0)), ("fx", "fy"), model="cone", mu=0.5)
    np.testing.assert_allclose(np.degrees(c.angles), [90.0, 270.0], atol=1e-9)
    assert c.contacts == ((0, 1, 2), (0, 1, 2))
    s = pg.slip_analysis(example_4_1((1.0, 2.0, 3.0)), c.magnitudes[:, None] * c.directions, model="cone", mu=0.5)
    np.testing.assert_allclose(s.alpha, 1.0, rtol=1e-9)
    # fingers 2 and 3 share the limit over the whole half plane with a +x component (through θ = 0)
    sp = [t for t in c.ties if t[2] == (1, 2)]
    assert len(sp) == 1 and np.radians(170) < sp[0][1] - sp[0][0] <= np.pi
    assert sp[0][0] > np.pi and sp[0][1] > 2 * np.pi


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_critical_configurations_against_grid(seed):
    g, kw = allegro(seed=seed, kinds=("soft", "point", "point", "soft"), mu=0.7)
    c = pg.critical_configurations(g, ("fx", "mz"), model="ellipse", samples=360, **kw)
    # every sign change of the limiting contact on a fine independent grid has a critical angle nearby
    th = np.linspace(0, 2 * np.pi, 3000, endpoint=False)
    D = np.cos(th)[:, None] * c.plane[0] + np.sin(th)[:, None] * c.plane[1]
    r = pg.safe_region(g, D, model="ellipse", **kw)
    changes = th[np.nonzero(r.contact != np.roll(r.contact, -1))[0]]
    for a in changes:
        assert np.min(np.abs(np.angle(np.exp(1j * (c.angles - a))))) < 2 * np.pi / 360 + 1e-9
    # at each critical angle two or more contacts are at their limits together (α = 1 or f_n = 0)
    for ang, t, grp in zip(c.angles, c.magnitudes, c.contacts):
        assert len(grp) >= 2
        d = np.cos(ang) * c.plane[0] + np.sin(ang) * c.plane[1]
        m = pg.max_load(g, d, model="ellipse", **kw)
        np.testing.assert_allclose(m.contact_magnitudes[list(grp)], t, rtol=1e-7)


def test_load_plane_checks():
    g = example_4_3()
    with pytest.raises(pg.InvalidGraspError, match="not one of"):
        pg.critical_configurations(g, ("fx", "tz"), mu=0.7, m_max=0.5)
    with pytest.raises(pg.InvalidGraspError, match="parallel"):
        pg.critical_configurations(g, ([1, 0, 0, 0, 0, 0], [2, 0, 0, 0, 0, 0]), mu=0.7, m_max=0.5)
    with pytest.raises(pg.InvalidGraspError, match="samples"):
        pg.critical_configurations(g, ("fx", "fy"), samples=3, mu=0.7, m_max=0.5)
