"""Which contacts of a grasp slide and how the object moves (issue 10 item 5): ``pg.grasp_sliding``.

Checked against ``pg.max_load`` at the onset (first contact and load), the equilibrium at every sample,
``pg.planar_sliding`` (least dissipation) at every sliding sample of a card dragged by two JPL fingers on a
frictionless support, and an independent small-step return-mapping simulation (tests/grasp_sliding_oracle.py)
written from the grasp's public matrices (B, D, C̃, C_θ, H), under moving references and under a load path."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from grasp_sliding_oracle import return_mapping
from grasps import allegro_grasp, five_bar_grasp

import pingrasp as pg
from pingrasp.friction.examples import example_4_1, example_4_3
from pingrasp.sliding.finger import FingerKinematics, finger_inverse_kinematics


def _quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        return fn(*a, **k)


def test_example_4_1_onset_and_collapse():
    """Ex. 4.1: finger 1 slips at df = 1.5 (max_load, the slip criterion below eq. 4.10); the ball then rotates
    freely about the line through fingers 2 and 3 (point contacts): the grasp collapses at once."""
    g = example_4_1()
    d = np.array([-1.0, -1, 0, 0, 0, 0])
    r = pg.grasp_sliding(g, np.outer([0, 3.0], d), mu=1.0)
    assert [(e.kind, e.contact) for e in r.events] == [("slip", 0), ("collapse", None)]
    assert r.onset_load == pytest.approx(1.5 * d, abs=1e-12) and r.status == "collapsed"
    A = pg.friction.slip.contact_maps(g)
    v = np.einsum("iab,b->ia", A, r.collapse_twist)
    assert np.abs(v[1:, :3]).max() < 1e-12 and np.linalg.norm(v[0, :3]) > 0.1      # contacts 2, 3 do not move


@pytest.mark.parametrize("angle", [0, 45, 90, 135, 200, 300])
def test_onset_is_max_load_when_K_J_vanishes(angle):
    """Ex. 4.3 (soft contacts, matrix grasp: K_J = 0): the three stiffness models coincide and the first slip is
    max_load's limit (contact and magnitude), for the ellipse and the linearized surface."""
    g = example_4_3()
    a = np.radians(angle)
    d = np.array([np.cos(a), np.sin(a), 0.3, 0, 0, 0.02])
    for model in ("ellipse", "linearized"):
        ml = pg.max_load(g, d, model=model, mu=0.7, m_max=1.4 / 3)
        for stiffness in ("exact", "first_order", "eq4.5"):
            r = pg.grasp_sliding(g, np.outer([0, 2 * ml.magnitude], d), model=model, mu=0.7, m_max=1.4 / 3,
                                 stiffness=stiffness)
            assert r.onset_contact == ml.contact
            assert r.onset_load == pytest.approx(ml.magnitude * d, rel=1e-10, abs=1e-12)
            assert r.onset_tau == pytest.approx(0.5, abs=1e-10)
            # two soft fingers: once one slides, the object turns with it about the other (which soft contacts
            # do not resist) and the slip changes no contact force: the grasp collapses at the onset
            assert r.status == "collapsed" and [e.kind for e in r.events] == ["slip", "collapse"]
            assert r.events[1].tau == r.onset_tau and np.isnan(r.dx_b[-1]).all()
            D = g.contact_matrices.D.reshape(2, 4, 6)          # transmitted rows of each contact
            other = 1 - ml.contact
            assert np.abs(D[other] @ r.collapse_twist).max() < 1e-9 < np.abs(D[ml.contact] @ r.collapse_twist).max()


def test_example_4_3_has_no_equilibrium_past_the_onset():
    """The collapse of Ex. 4.3 checked independently: the return mapping (no code of grasp_sliding) holds the load
    up to 0.99 of max_load and finds no consistent state past it, even in steps of 1/1024 of a segment."""
    g = example_4_3()
    d = np.array([1.0, 0, 0.3, 0, 0, 0.02])
    t = pg.max_load(g, d, model="ellipse", mu=0.7, m_max=1.4 / 3).magnitude
    lam = (1.4 / 3) / (0.7 * np.array([c.wrench[2] for c in g.contacts]))
    x, _ = return_mapping(g, np.ones(6, dtype=bool), [0.7, 0.7], lam, 4, loads=np.outer([0, 0.99 * t], d))
    r = pg.grasp_sliding(g, np.outer([0, 0.99 * t], d), mu=0.7, m_max=1.4 / 3, stiffness="first_order")
    assert r.status == "ok" and not r.events and np.abs(x - r.dx_b).max() < 1e-12 * np.abs(x).max()
    with pytest.raises(AssertionError, match="no consistent active set"):
        return_mapping(g, np.ones(6, dtype=bool), [0.7, 0.7], lam, 4, loads=np.outer([0, 1.2 * t], d))


@pytest.mark.parametrize("seed", [0, 2])
def test_onset_on_a_urdf_grasp(seed):
    """Allegro (soft, point, soft, soft; preloaded, K_J ≠ 0): with the eq. 4.5 forces the onset is max_load's; the
    exact multipliers move it by about 1 % (the load carried by the change of geometry, docs/slip.md)."""
    g = _quiet(allegro_grasp, seed=seed, kinds=("soft", "point", "soft", "soft"))
    d = np.random.default_rng(3).normal(size=6)
    ml = pg.max_load(g, d, model="ellipse", mu=1.5, m_max=0.2)
    path = np.outer([0, 3 * ml.magnitude], d)
    r45 = _quiet(pg.grasp_sliding, g, path, mu=1.5, m_max=0.2, stiffness="eq4.5")
    assert r45.onset_contact == ml.contact
    assert r45.onset_load == pytest.approx(ml.magnitude * d, rel=1e-9)
    ex = _quiet(pg.grasp_sliding, g, path, mu=1.5, m_max=0.2)
    t_exact = float(ex.onset_load @ d / (d @ d))
    assert ex.onset_contact == ml.contact and 0.001 < abs(t_exact / ml.magnitude - 1) < 0.03
    for r in (ex, r45):                                  # every sample before the onset: slip_analysis's forces
        i = int(np.floor(r.onset_tau * (len(path) - 1)))
        assert np.isfinite(r.equilibrium[:i + 1]).all()
    sa = pg.slip_analysis(g, 0.5 * ml.magnitude * d, model="ellipse", mu=1.5, m_max=0.2)
    mid = _quiet(pg.grasp_sliding, g, np.outer([0, 0.5 * ml.magnitude], d), mu=1.5, m_max=0.2, stiffness="eq4.5")
    assert np.allclose(mid.dx_b[-1], sa.dx_b, rtol=1e-9, atol=1e-15)
    assert np.allclose(np.concatenate([f[[0, 1, 2, 5]] if k == "soft" else f[:3] for f, k in
                                       zip(mid.forces[-1], ("soft", "point", "soft", "soft"))]),
                       np.concatenate(sa.forces), atol=1e-12)


def test_equilibrium_at_every_sample():
    """The exact and first-order models balance the load at every sample (rounding); eq. 4.5 misses K_J x."""
    g = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    d = np.random.default_rng(3).normal(size=6)
    path = np.outer(np.linspace(0, 0.6, 7), d)
    for stiffness in ("exact", "first_order"):
        r = _quiet(pg.grasp_sliding, g, path, mu=1.5, m_max=0.2, stiffness=stiffness)
        assert r.status == "ok" and len([e for e in r.events if e.kind == "slip"]) == 3
        assert np.nanmax(r.equilibrium) < 1e-9     # rounding (KKT condition 2e8, slips up to 0.2 rad); eq4.5: 4e-2
        assert np.allclose(r.load, path, atol=1e-12)
    r = _quiet(pg.grasp_sliding, g, path, mu=1.5, m_max=0.2, stiffness="eq4.5")
    K_J = pg.grasp_stiffness(g).K_J
    ok = np.isfinite(r.equilibrium)
    f_n = np.array([c.wrench[2] for c in g.contacts])
    scale = np.linalg.norm(r.load, axis=1) + np.abs(r.forces - r.forces[0]).sum(axis=(1, 2)) + 1.5 * f_n.max()
    assert np.allclose(r.equilibrium[ok], np.linalg.norm(r.dx_b[ok] @ K_J.T, axis=1) / scale[ok], rtol=1e-6, atol=1e-13)


def _card():
    """Two JPL fingers pressing a card on a frictionless support (compliant soft fingertips, unequal preloads)."""
    hand = pg.Hand.load("jpl")
    k1, k2 = FingerKinematics(hand, "f1"), FingerKinematics(hand, "f2")
    t1 = np.array([0.0, 0.2, 0.9])
    p1 = k1(t1)[0]
    t2 = finger_inverse_kinematics(k2, [0.045, p1[1] - 0.015, p1[2]], t1)
    p2 = k2(t2)[0]
    q = {**{f"f1_j{k + 1}": v for k, v in enumerate(t1)}, **{f"f2_j{k + 1}": v for k, v in enumerate(t2)}}
    Cs = np.diag([1e-4, 1e-4, 1e-4, 2e-2, 2e-2, 2e-2])
    contacts = [pg.Contact(finger=f, kind="soft", point=p, normal=[0, 0, -1], tangent=[1, 0, 0], force=[0, 0, fn, 0],
                           mu=0.6, m_max=0.6 * fn * 0.004, structural_compliance=Cs)
                for f, p, fn in (("f1", p1, 1.5), ("f2", p2, 1.0))]
    X = np.eye(4)
    X[:3, 3] = 0.5 * (p1 + p2)
    g = _quiet(pg.Grasp, hand, q, X, contacts, np.diag([10, 5.65, 3.66] * 2))    # the support balances the push
    refs = np.zeros((5, 6))
    refs[:, 0], refs[:, 3] = np.linspace(0, 0.1, 5), np.linspace(0, -0.1, 5)    # the fingers drag opposite ways
    return g, refs, np.array([p1[:2], p2[:2]]) - X[:2, 3]


@pytest.mark.parametrize("stiffness", ["exact", "first_order"])
def test_card_on_a_support_is_least_dissipation(stiffness):
    """Ch. 6's setting on a URDF hand: the card's height and tilt held by the support (held = z, rx, ry), the
    fingers' references twirling it. At every sliding sample the contacts' loads, the fingertip twists and the
    card's twist satisfy least dissipation: pg.planar_sliding, given the fingertip twists and the contacts'
    surfaces at their current normal forces, returns the same card twist, loads and sliding flags (1e-13)."""
    g, refs, pts = _card()
    r = pg.grasp_sliding(g, joint_references=refs, held=("z", "rx", "ry"), stiffness=stiffness)
    assert r.status == "ok" and r.sliding[1:].all() and [e.kind for e in r.events] == ["slip", "slip"]
    assert np.abs(r.dx_b[:, [2, 3, 4]]).max() == 0.0
    for i in range(1, 5):
        v = r.object_rate[i]
        twists, surfaces, loads = [], [], []
        for c, contact in enumerate(g.contacts):
            sl = r.slip_rate[i, c]                       # P axes: l = x, m = −y, n = −z
            body = np.array([v[0] - v[5] * pts[c, 1], v[1] + v[5] * pts[c, 0], v[5]])
            twists.append(body + [sl[0], -sl[1], -sl[5]])
            fn, lam = r.normal_force[i, c], contact.contact.m_max / (0.6 * contact.force[2])
            surfaces.append(pg.limit_surface("ellipse", 0.6, fn, m_max=lam * 0.6 * fn))
            F = r.forces[i, c]
            loads.append([F[0], -F[1], -F[5]])
        w = pg.planar_sliding(pts, np.array(twists), surfaces)
        assert w.status == "optimal" and w.sliding.tolist() == r.sliding[i].tolist()
        assert np.abs(w.twist - v[[0, 1, 5]]).max() < 1e-12 and np.abs(w.loads - np.array(loads)).max() < 1e-12


def test_card_against_a_small_step_simulation():
    """The twirled card (first-order model, moving references) against backward Euler with 40/80 steps per
    sample: first-order convergence to the rate model, and Richardson-extrapolated agreement to 1e-5 of the
    motion (the card turns 0.11 rad; the loads sit on their surfaces, 1e-8 N)."""
    g, refs, _ = _card()
    r = pg.grasp_sliding(g, joint_references=refs, held=("z", "rx", "ry"), stiffness="first_order")
    free = np.array([1, 1, 0, 0, 0, 1], dtype=bool)
    lam = [c.contact.m_max / (0.6 * c.force[2]) for c in g.contacts]
    (x1, F1), (x2, F2) = (return_mapping(g, free, [0.6, 0.6], lam, n, refs=refs) for n in (40, 80))
    e1, e2 = np.abs(x1 - r.dx_b).max(), np.abs(x2 - r.dx_b).max()
    assert 0.4 < e2 / e1 < 0.6 and e1 > 1e-7                       # converging, and to r (not to itself)
    assert np.abs(2 * x2 - x1 - r.dx_b).max() < 1e-5 * np.abs(r.dx_b).max()
    assert np.abs(2 * F2 - F1 - r.forces).max() < 1e-8


def test_load_path_against_a_small_step_simulation():
    """The Allegro grasp under a growing load (first-order model; contacts 3, 0 and 2 slide in turn) against
    backward Euler with 20/40 steps per sample: first-order convergence, Richardson agreement to 2e-5 of the
    motion and 2e-4 N of the contact forces (the onsets fall inside steps: the extrapolation is not exact)."""
    g = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    d = np.random.default_rng(3).normal(size=6)
    path = np.outer(np.linspace(0, 0.6, 7), d)
    r = _quiet(pg.grasp_sliding, g, path, mu=1.5, m_max=0.2, stiffness="first_order")
    assert r.status == "ok" and [(e.kind, e.contact) for e in r.events] == [("slip", 3), ("slip", 0), ("slip", 2)]
    f_n = np.array([c.wrench[2] for c in g.contacts])
    (x1, F1), (x2, F2) = (return_mapping(g, np.ones(6, dtype=bool), [1.5] * 4, 0.2 / (1.5 * f_n), n, loads=path)
                          for n in (20, 40))
    e1, e2 = np.abs(x1 - r.dx_b).max(), np.abs(x2 - r.dx_b).max()
    assert 0.4 < e2 / e1 < 0.6 and e1 > 1e-5
    assert np.abs(2 * x2 - x1 - r.dx_b).max() < 2e-5 * np.abs(r.dx_b).max()
    assert np.abs(2 * F2 - F1 - r.forces).max() < 2e-4 * np.abs(r.forces).max()
    assert np.abs(x2[:3] - r.dx_b[:3]).max() < 1e-11 * np.abs(r.dx_b).max()    # before any slip: one linear map


def test_prescribed_object_motion():
    """The object pushed along x by the environment, the fingers fixed: the reaction load is K_e x while all stick,
    the contacts slide in turn and the load saturates at the friction the sliding contacts carry."""
    g = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    motion = np.outer(np.linspace(0, 1, 6), [0.004, 0, 0, 0, 0, 0])
    r = _quiet(pg.grasp_sliding, g, object_motion=motion, mu=1.5, m_max=0.2)
    assert r.status == "ok" and r.held == ("x", "y", "z", "rx", "ry", "rz")
    assert np.allclose(r.dx_b, motion)
    first = int(np.floor(r.onset_tau))
    K_e = pg.grasp_stiffness(g).K_e
    assert np.allclose(r.load[:first + 1], motion[:first + 1] @ K_e.T, atol=1e-12)
    assert r.sliding[-1].all() and np.allclose(r.alpha[-1], 1.0, atol=1e-9)
    assert np.nanmax(r.equilibrium) < 1e-10


def test_planar_grasp_onset():
    """The planar five-bar pinch (point contacts, |f_l| ≤ μ f_n): eq. 4.5 forces give max_load's onset; this test
    grasp is so soft in rotation (K_J ≈ −3/4 K_b) that the exact multipliers hold it well beyond."""
    g = _quiet(five_bar_grasp)
    d = np.array([0.3, -1.0, 0.05])
    ml = pg.max_load(g, d, mu=1.5)
    r = _quiet(pg.grasp_sliding, g, np.outer([0, 2 * ml.magnitude], d), mu=1.5, stiffness="eq4.5")
    assert r.onset_contact == ml.contact and r.onset_load == pytest.approx(ml.magnitude * d, rel=1e-9)


def test_a_run_is_bounded():
    """Whatever the input, a run ends: past its budget of state evaluations it stops with status "failed", a
    message and a GraspWarning, the samples not reached NaN (tests/test_grasp_sliding_numerics.py: a run that
    used to spend it)."""
    g = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    path = np.outer(np.linspace(0, 0.6, 7), np.random.default_rng(3).normal(size=6))
    with pytest.warns(pg.GraspWarning, match="budget"):
        r = pg.grasp_sliding(g, path, mu=1.5, m_max=0.2, max_evaluations=300)
    assert r.status == "failed" and "300 state evaluations" in r.message
    assert np.isfinite(r.dx_b[:3]).all() and np.isnan(r.dx_b[-1]).all()


@pytest.mark.parametrize("kwargs,match", [
    (dict(), "give a load path"),
    (dict(load=np.zeros((3, 5))), r"load must be an \(N, 6\)"),
    (dict(load=np.zeros((3, 6)), joint_references=np.zeros((2, 16))), "same number of samples"),
    (dict(load=np.zeros((3, 6)), joint_references=np.zeros((3, 9))), r"joint_references must be an \(N, 16\)"),
    (dict(load=np.zeros(6)), r"load must be an \(N, 6\)"),
    (dict(load=np.full((2, 6), np.nan)), "load contains NaN"),
    (dict(load=np.full((2, 6), np.inf)), "load contains NaN or infinite"),
    (dict(load=np.full((2, 6), 1e200)), "load has entries up to"),
    (dict(object_motion=[[0, 0, 0, 0, 0, 0], [0, 0, float("nan"), 0, 0, 0]]), "object_motion contains NaN"),
    (dict(load="abc"), "load must be numeric"),
    (dict(object_motion=np.zeros((2, 6)), held=("x", "w")), "held names"),
    (dict(object_motion=np.zeros((2, 6)), held=()), "no component is held"),
    (dict(load=np.zeros((2, 6)), stiffness="rigid"), "stiffness must be"),
    (dict(load=np.zeros((2, 6)), model="square"), "model must be"),
    (dict(load=np.zeros((2, 6)), mu=0.0), "mu .*must be a positive number"),
    (dict(load=np.zeros((2, 6)), mu=-1.0), "mu .*must be a positive number"),
    (dict(load=np.zeros((2, 6)), mu=float("nan")), "mu .*must be a finite number"),
    (dict(load=np.zeros((2, 6)), tol=0.0), "tol must be at least"),
    (dict(load=np.zeros((2, 6)), max_evaluations=2.5), "max_evaluations must be an integer"),
    (dict(load=np.zeros((2, 6)), max_evaluations=0), "max_evaluations must be at least 1"),
    (dict(load=np.outer([1, 2], [10.0, 0, 0, 0, 0, 0])), "already outside"),
])
def test_bad_input(kwargs, match):
    g = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    kwargs = {"mu": 1.5, **kwargs}
    with pytest.raises(pg.InvalidGraspError, match=match):
        pg.grasp_sliding(g, m_max=0.2, **kwargs)


def test_bad_grasp():
    with pytest.raises(pg.InvalidGraspError, match="grasp must be a pingrasp.Grasp"):
        pg.grasp_sliding("allegro", np.zeros((2, 6)), mu=1.0)
