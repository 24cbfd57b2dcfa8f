"""A URDF finger sliding on a plane or a sphere under joint-space or Cartesian stiffness control (issue 10 item 3,
App. C.2): ``pg.slide_finger``, checked against the independent integrators of ``finger_oracle.py`` (forward
kinematics only, finite-difference consistency), against ``pg.slide`` where the models coincide (Ex. 5.3 on the
TriFinger), against ``pg.stiffness_map`` for the fingertip stiffness along the path; and the C.2 comparison."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from finger_oracle import OracleFinger, OracleRedundant

import pingrasp as pg
from pingrasp.sliding.finger import FingerKinematics, finger_inverse_kinematics

JPL_K = np.array([[10, 0.5, 0], [0.5, 5.65, -0.4], [0, -0.4, 3.66]])
TH0 = np.array([0.0, 0.2, 0.9])
# an L in joint space: drag by the first joint, then move the other two, then come back along the first
JPL_REFS = TH0 + np.array([[0, 0, 0], [0.12, 0, 0], [0.12, 0.1, -0.1], [0.0, 0.1, 0.0]])
PLANE = (pg.sliding.Plane([0, 0, 0.115], [0, 0, -1]), ("plane", None, [0, 0, -1]))
SPHERE = (pg.Sphere([0.0, -0.02, 0.015], 0.1), ("sphere", np.array([0.0, -0.02, 0.015]), None))


@pytest.fixture(scope="module")
def jpl():
    return pg.Hand.load("jpl")


@pytest.mark.parametrize("control,surface,preload", [("joint", PLANE, 1.0), ("cartesian", PLANE, 1.0),
                                                     ("joint", SPHERE, 3.0), ("cartesian", SPHERE, 3.0)])
def test_against_the_independent_integrator(jpl, control, surface, preload):
    """Three segments with stick and slip at the corners, μ_k < μ_s (the drop), coupled K_θ: the contact path
    and the events agree with the FK-only oracle to its accuracy (a few nm on a 15 mm path)."""
    surf, spec = surface
    tr = pg.slide_finger(jpl, "f1", JPL_REFS, surf, 0.5, mu_k=0.4, joint_stiffness=JPL_K, preload=preload,
                         control=control)
    assert tr.status == "ok" and tr.joint_names == ("f1_j1", "f1_j2", "f1_j3")
    assert [e.kind for e in tr.events] == ["slip", "stick", "slip", "stick", "slip"]
    if control == "joint":
        o = OracleFinger(jpl, "f1_tip", tr.joint_names, K_theta=JPL_K, refs=tr.joint_references, surface=spec,
                         mus=0.5, muk=0.4)
    else:
        o = OracleFinger(jpl, "f1_tip", tr.joint_names, K_c=tr.K_p[0], frames=tr.frame, refs=tr.joint_references,
                         surface=spec, mus=0.5, muk=0.4)
    th_o, ev_o = o.run(tr.theta[0])
    x_o = np.array([o.fk(t) for t in th_o])
    assert np.abs(x_o - tr.x).max() < 1e-8
    assert [k for _, k in ev_o] == [e.kind for e in tr.events]
    assert np.allclose([t for t, _ in ev_o], tr.event_tau, atol=1e-6)
    # the contact stays on the surface, each sliding sample on the kinetic cone
    geo = pg.sliding.surface_flow.Geometry(surf)
    assert max(abs(geo.gap(x)) for x in tr.x) < 1e-12
    assert np.allclose(tr.alpha[tr.sliding], 0.4 / 0.5, rtol=1e-8)
    assert (tr.alpha[~tr.sliding] <= 1 + 1e-9).all()


def test_redundant_finger_moves_while_sticking():
    """Allegro index (4 joints on a point contact): the finger's self-motion under the changing references is part
    of the state; it agrees with an oracle that solves the equilibrium from scratch for each contact point."""
    hand = pg.Hand.load("allegro_right_hand")
    th0 = np.array([0.0, 0.6, 0.6, 0.6])
    refs = th0 + np.array([[0, 0, 0, 0], [0, 0, 0.1, -0.1], [0.15, 0, 0.1, -0.1], [0.15, 0.05, 0.0, 0.0]])
    K = np.array([[2.0, 0.2, 0, 0], [0.2, 2.0, 0.1, 0], [0, 0.1, 1.5, 0.1], [0, 0, 0.1, 1.0]])
    tr = pg.slide_finger(hand, "index", refs, pg.sliding.Plane([0.09, 0, 0], [1, 0, 0]), 0.4, joint_stiffness=K,
                         preload=1.0)
    assert tr.status == "ok" and len(tr.joint_names) == 4
    assert [(e.index, e.kind) for e in tr.events] == [(0, "slip"), (2, "stick")]
    assert np.abs(tr.x[3] - tr.x[2]).max() < 1e-12 and np.abs(tr.theta[3] - tr.theta[2]).max() > 1e-2
    o = OracleRedundant(hand, hand.fingers["index"], tr.joint_names, K_theta=K, refs=tr.joint_references,
                        surface=("plane", None, [1, 0, 0]), mus=0.4, muk=0.4)
    th_o, ev_o = o.run_p(tr.theta[0], tr.force[0])
    assert np.abs(np.array([o.fk(t) for t in th_o]) - tr.x).max() < 1e-8
    assert np.allclose([t for t, _ in ev_o], tr.event_tau, atol=1e-7)
    for i in range(4):                                   # the finger's equilibrium J^T f = K (θ_r − θ)
        J = FingerKinematics(hand, "index")(tr.theta[i])[1]
        assert np.abs(J.T @ tr.force[i] - tr.torque[i]).max() < 1e-8


def _example_5_3_on_the_trifinger(V):
    """Ex. 5.3's frame path V (mm-scale (N, 2) offsets) on the TriFinger finger under Cartesian control
    K_c = diag(85, 85, k_n), joint references by inverse kinematics of every point: (run, frame origin o, k, f_n)."""
    hand = pg.Hand.load("finger_edu")
    kin = FingerKinematics(hand, "finger")
    th = np.array([0.0, 0.6, -1.2])
    x0 = kin(th)[0]
    k, kn, fn = 85.0, 1000.0, 2.5
    o = np.array([x0[0] - 0.025, x0[1] - 0.02, x0[2] - fn / kn])
    refs = []
    for v in V:
        th = finger_inverse_kinematics(kin, o + [v[0], v[1], 0], th)
        refs.append(th)
    tr = pg.slide_finger(hand, "finger", np.array(refs), pg.sliding.Plane([0, 0, x0[2]], [0, 0, -1]), 0.45,
                         mu_k=0.367, joint_stiffness=[1, 1, 1], control="cartesian",
                         cartesian_stiffness=np.diag([k, k, kn]))
    return tr, o, k, fn


def test_example_5_3_on_a_urdf_finger():
    """Cartesian control with K_c = diag(85, 85, k_n) on a plane is pg.slide's model: Ex. 5.3 (vertices only) on
    the TriFinger finger gives the thesis-notes numbers (26.764, 10.794, 7.659 mm, [0.651, −0.9175] N)."""
    V = np.array([[0, 0.040], [0, 0], [0.05, 0]])
    tr, o, k, fn = _example_5_3_on_the_trifinger(V)
    assert [(e.index, e.kind) for e in tr.events] == [(0, "slip"), (1, "stick"), (1, "slip")]
    assert round(1e3 * (tr.events[0].r_e[1] - o[1]), 3) == 26.765      # 40 − μ_s f_n / k
    assert round(1e3 * (tr.x[1, 1] - o[1]), 3) == 10.794                # μ_k f_n / k
    assert round(1e3 * (tr.events[2].r_e[0] - o[0]), 3) == 7.659
    assert np.allclose(tr.event_force[2][:2], [0.651, -0.9175], atol=5e-5)
    ref = pg.slide(k * np.eye(2), V, fn, 0.45, mu_k=0.367)
    assert np.abs(tr.x[:, :2] - o[:2] - ref.r).max() < 1e-9
    assert np.allclose(tr.event_tau, ref.event_tau, atol=1e-9) and np.allclose(tr.f_n, fn)


def test_stiffness_follows_the_configuration(jpl):
    """Under joint control K_p along the path is (J C_θ Jᵀ)⁻¹ of the actual configuration (pg.stiffness_map of the
    joint path) and changes; under Cartesian control it is the constant K_c, by default the joint-space K_p at the
    middle reference (App. C.2)."""
    surf = PLANE[0]
    j = pg.slide_finger(jpl, "f1", JPL_REFS, surf, 0.5, joint_stiffness=JPL_K, preload=1.0)
    m = pg.stiffness_map(jpl, "f1", j.theta, JPL_K)
    assert np.allclose(j.K_p, m.K_p[:, :3, :3], rtol=1e-9)
    assert np.ptp(np.linalg.eigvalsh(j.K_p)[:, -1]) > 0.05 * np.linalg.eigvalsh(j.K_p)[0, -1]
    c = pg.slide_finger(jpl, "f1", JPL_REFS, surf, 0.5, joint_stiffness=JPL_K, preload=1.0, control="cartesian")
    mid = pg.stiffness_map(jpl, "f1", JPL_REFS[1:2], JPL_K).K_p[0, :3, :3]      # (N − 1)//2 = 1
    assert np.allclose(c.K_p, mid, rtol=1e-9)
    assert np.allclose(c.frame[1:] - c.frame[1], np.array([FingerKinematics(jpl, "f1")(t)[0] for t in JPL_REFS])[1:]
                       - FingerKinematics(jpl, "f1")(JPL_REFS[1])[0], atol=1e-12)   # frames: FK of the references


def test_appendix_c2_comparison(tmp_path):
    """App. C.2 on the JPL finger (Ex. 5.5's sphere and friction): the two controllers given the same references.

    Measured: along the planned arc the joint-space stiffness t K_p t varies from 545 to 1380 N/m (a factor 2.5),
    the Cartesian one from 550 to 620 N/m (K_c fixed, the arc turning); the two match mid-way. The contacts
    part by up to 0.7 mm (sideways), the deflections |frame − contact| differ by 13.5 % at the end of the arc
    (the thesis: "about 14 %" for its C.2 case). The deflection follows the first-order relation
    δ ≈ K_p(θ)⁻¹ f of each controller to 2.5 % (the rest is the load-dependent term of a preloaded finger)."""
    from pingrasp.sliding.finger_plots import c2_comparison, figure_c2
    joint, cart, arc = c2_comparison()
    figure_c2(tmp_path / "c2.png", (joint, cart, arc))                  # docs/sliding.md's figure
    assert (tmp_path / "c2.png").stat().st_size > 10_000
    assert joint.status == cart.status == "ok"
    t = np.gradient(arc, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    kj = np.einsum("ni,nij,nj->n", t, joint.K_p, t)
    kc = np.einsum("ni,nij,nj->n", t, cart.K_p, t)
    assert 2.3 < kj.max() / kj.min() < 2.7 and kc.max() / kc.min() < 1.2
    assert abs(kj[20] / kc[20] - 1) < 0.02
    dj, dc = joint.frame - joint.x, cart.frame - cart.x
    rel = np.linalg.norm(dj - dc, axis=1) / np.linalg.norm(dc, axis=1)
    assert 0.12 < rel[-1] < 0.15 and 0.5e-3 < np.linalg.norm(joint.x - cart.x, axis=1).max() < 0.9e-3
    for tr in (joint, cart):
        first = np.linalg.solve(tr.K_p, tr.force[..., None])[..., 0]
        assert (np.linalg.norm(first - (tr.frame - tr.x), axis=1) / np.linalg.norm(first, axis=1)).max() < 0.03
        assert tr.sliding[3:].all()


def test_plots(tmp_path, jpl):
    from pingrasp.sliding.finger_plots import plot_finger_slide
    tr = pg.slide_finger(jpl, "f1", JPL_REFS, PLANE[0], 0.5, joint_stiffness=JPL_K, preload=1.0)
    plot_finger_slide(tr, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 1000


def test_pause_separation_and_start(jpl):
    refs = np.vstack([JPL_REFS[:2], JPL_REFS[1:2], JPL_REFS[1:2]])         # a pause after the drag
    tr = pg.slide_finger(jpl, "f1", refs, PLANE[0], 0.5, joint_stiffness=JPL_K, preload=1.0)
    assert tr.sliding.tolist() == [False, True, False, False] and tr.events[-1].kind == "stick"
    up = TH0 + np.outer([0, 1], [0, -0.2, 0])                           # lifting the finger off the plane
    with pytest.warns(pg.GraspWarning, match="separates"):
        sep = pg.slide_finger(jpl, "f1", up, PLANE[0], 0.5, joint_stiffness=JPL_K, preload=1.0)
    assert sep.status == "separated" and np.isnan(sep.x[-1]).all() and sep.events[-1].kind == "separate"
    start = pg.slide_finger(jpl, "f1", tr.joint_references[:2], PLANE[0], 0.5, joint_stiffness=JPL_K,
                            start=tr.theta[0])                      # the settled start, given explicitly
    assert np.allclose(start.theta, tr.theta[:2], atol=1e-9) and np.allclose(start.f_n, tr.f_n[:2])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pg.slide_finger(jpl, "f1", JPL_REFS[:2], PLANE[0], 0.5, joint_stiffness=JPL_K, preload=1.0)


@pytest.mark.parametrize("kwargs,match", [
    (dict(joint_stiffness=-np.eye(3)), "positive definite"),
    (dict(joint_stiffness=np.eye(2)), "joint_stiffness must be 3x3"),
    (dict(mu_k=0.9), "mu_k"),
    (dict(preload=0.0), "preload"),
    (dict(preload=np.nan), "preload"),
    (dict(control="hybrid"), "control"),
    (dict(cartesian_stiffness=np.ones((3, 3)), control="cartesian"), "positive definite"),
    (dict(joint_references=np.full((3, 3), np.nan)), "joint_references"),
    (dict(joint_references=np.zeros((3, 2))), r"joint_references must be an \(N, 3\)"),
    (dict(surface="table"), "surface"),
    (dict(finger="f9"), "unknown finger"),
    (dict(preload=None), "do not press"),
])
def test_bad_input(jpl, kwargs, match):
    args = dict(hand=jpl, finger="f1", joint_references=JPL_REFS, surface=PLANE[0], mu=0.5, joint_stiffness=JPL_K,
                preload=1.0)
    args.update(kwargs)
    with pytest.raises(pg.PingraspError, match=match):
        pg.slide_finger(**args)


def test_planar_hand_is_refused():
    with pytest.raises(pg.InvalidGraspError, match="planar"):
        pg.slide_finger(pg.Hand.load("five_bar"), "left", np.zeros((2, 2)), PLANE[0], 0.5, joint_stiffness=[1, 1])


def _dense(vertices, per):
    """The path through ``vertices`` with each segment cut into ``per`` equal steps (the vertices are samples)."""
    t = np.linspace(0.0, 1.0, per + 1)[1:]
    return np.vstack([vertices[:1]] + [a + np.outer(t, b - a) for a, b in zip(vertices[:-1], vertices[1:])])


@pytest.mark.parametrize("surface,preload", [(PLANE, 1.0), (SPHERE, 3.0)])
def test_dense_path_matches_the_per_sample_path(jpl, monkeypatch, surface, preload):
    """JPL_REFS cut into 3 × 30 samples: merged into its 3 straight segments (finger_paths) it gives the
    per-sample simulation's states, loads, twists and events (every sample a segment, MERGE_STRAIGHT_RUNS off):
    contact points to 5e-9 m, joints to 5e-8 rad, f_n to 1e-6 N, twists to 1e-4 of their largest, event τ to 1e-5
    samples (the two integrations' tolerance: on 3 × 300 samples they differ by 1.8e-9 m, 2.3e-8 rad, 3.5e-7 N,
    3e-6 samples); the interpolated sliding samples are on the surface (1e-12 m) and on the kinetic cone (1e-8)."""
    from pingrasp.sliding import finger
    surf = surface[0]
    refs = _dense(JPL_REFS, 30)
    args = dict(mu_k=0.4, joint_stiffness=JPL_K, preload=preload)
    fast = pg.slide_finger(jpl, "f1", refs, surf, 0.5, **args)
    monkeypatch.setattr(finger, "MERGE_STRAIGHT_RUNS", False)
    slow = pg.slide_finger(jpl, "f1", refs, surf, 0.5, **args)
    assert fast.status == slow.status == "ok"
    assert "over 3 segments" in fast.message and "over 90 segments" in slow.message
    assert [(e.index, e.kind) for e in fast.events] == [(e.index, e.kind) for e in slow.events]
    assert np.allclose(fast.event_tau, slow.event_tau, atol=1e-5)
    assert np.array_equal(fast.sliding, slow.sliding)
    assert np.abs(fast.x - slow.x).max() < 5e-9 and np.abs(fast.theta - slow.theta).max() < 5e-8
    assert np.abs(fast.f_n - slow.f_n).max() < 1e-6
    assert np.abs(fast.twist - slow.twist).max() < 1e-4 * np.abs(slow.twist).max()
    geo = pg.sliding.surface_flow.Geometry(surf)
    assert max(abs(geo.gap(x)) for x in fast.x) < 1e-12
    assert np.allclose(fast.alpha[fast.sliding], 0.4 / 0.5, rtol=1e-8)


def test_long_dense_path_within_the_default_budget(jpl):
    """JPL_REFS cut into 3 × 10⁴ samples ends "ok" within the default budget (it spent it after ~1000 samples
    before the straight runs were merged) with the coarse path's events and states at the vertices: event τ / 10⁴
    to 1e-9, contact points to 1e-10 m, and every sample on the surface and inside the friction cone."""
    per = 10_000
    coarse = pg.slide_finger(jpl, "f1", JPL_REFS, PLANE[0], 0.5, mu_k=0.4, joint_stiffness=JPL_K, preload=1.0)
    dense = pg.slide_finger(jpl, "f1", _dense(JPL_REFS, per), PLANE[0], 0.5, mu_k=0.4, joint_stiffness=JPL_K,
                            preload=1.0)
    assert dense.status == "ok" and dense.x.shape == (3 * per + 1, 3)
    used = int(dense.message.split(" evaluations")[0].rsplit(" ", 1)[1])
    assert used < pg.sliding.finger.FINGER_EVALUATIONS / 10
    assert [e.kind for e in dense.events] == [e.kind for e in coarse.events]
    assert np.allclose(dense.event_tau / per, coarse.event_tau, atol=1e-9)
    assert np.abs(dense.x[::per] - coarse.x).max() < 1e-10
    assert np.allclose(np.array([e.r for e in dense.events]), np.array([e.r for e in coarse.events]), atol=1e-10)
    assert np.abs(dense.x[:, 2] - 0.115).max() < 1e-12 and (dense.alpha <= 1 + 1e-9).all()
    assert np.allclose(dense.alpha[dense.sliding], 0.8, rtol=1e-8)
    assert np.isfinite(dense.K_p).all() and np.isfinite(dense.twist).all()


def test_merged_vertices():
    from pingrasp.sliding.finger_paths import merged_vertices, sample_position
    rng = np.random.default_rng(7)
    line = np.outer(np.sort(rng.uniform(0, 1, 50)), [1.0, 2.0, -1.0])          # uneven steps along one line
    P = np.vstack([line, line[-1:], line[-1] + np.outer(np.linspace(0.01, 1, 20), [0, 1.0, 0])])
    keep, u = merged_vertices(P)
    assert keep.tolist() == [0, 49, 50, 70]
    assert np.allclose(P[1:49], P[0] + u[1:49, None] * (P[49] - P[0]), atol=1e-14)
    assert sample_position(keep, u, 0, u[10] + 0.25 * (u[11] - u[10])) == (10, pytest.approx(0.25))
    arc = np.stack([np.cos(np.linspace(0, 1e-3, 200)), np.sin(np.linspace(0, 1e-3, 200)), np.zeros(200)], 1)
    keep, _ = merged_vertices(arc)                  # a slow turn (5e-6 rad per step) is not a straight run
    off = [np.abs(np.cross(arc[b] - arc[a], arc[a:b] - arc[a])).max() / np.linalg.norm(arc[b] - arc[a]) ** 2
           for a, b in zip(keep[:-1], keep[1:])]
    assert max(off) <= 1e-10 and len(keep) > 2
    back = np.array([[0.0], [1.0], [0.5], [2.0]])                                  # reversal: a turn
    assert merged_vertices(back)[0].tolist() == [0, 1, 2, 3]
    # a straight line cut into 1e5 steps of 1.2e-8 rad: the rounding of the samples (~1e-16 |θ| / step ≈ 1e-8
    # in the step directions) is no turn (found in review: 91,725 of 1e5 samples were kept before)
    fine = np.linspace([0.1, 0.6, -1.2], [0.1012, 0.6012, -1.2012], 100000)
    assert merged_vertices(fine)[0].tolist() == [0, 99999]


def test_example_5_3_densely_sampled_under_cartesian_control():
    """Ex. 5.3 on the TriFinger (test_example_5_3_on_a_urdf_finger) with the frame's two legs cut into 200 steps
    each (joint references by inverse kinematics of every point): the Cartesian frames are merged back into the
    two legs and the run gives pg.slide's path at every sample (1e-9 m) and the thesis-notes event positions."""
    V = _dense(np.array([[0, 0.040], [0, 0], [0.05, 0]]), 200)
    tr, o, k, fn = _example_5_3_on_the_trifinger(V)
    assert tr.status == "ok" and "over 2 segments" in tr.message
    assert [e.kind for e in tr.events] == ["slip", "stick", "slip"]
    assert round(1e3 * (tr.events[0].r_e[1] - o[1]), 3) == 26.765
    assert round(1e3 * (tr.events[2].r_e[0] - o[0]), 3) == 7.659
    ref = pg.slide(k * np.eye(2), V, fn, 0.45, mu_k=0.367)
    assert np.abs(tr.x[:, :2] - o[:2] - ref.r).max() < 1e-9
    assert np.allclose(tr.event_tau, ref.event_tau, atol=1e-7) and np.array_equal(tr.sliding, ref.sliding)


def test_finger_batch_against_pinocchio(jpl):
    """FingerBatch (vectorised chain kinematics and point Hessians) against FingerKinematics (Pinocchio) at random
    configurations, and its loop fallback."""
    from pingrasp.sliding.finger_paths import FingerBatch
    kin = FingerKinematics(jpl, "f2")
    th = np.random.default_rng(11).uniform(-0.5, 1.2, (6, 3))
    fb = FingerBatch(kin)
    assert fb.vectorised
    x, J, dJ = fb(th, second_order=True)
    for i, t in enumerate(th):
        xr, Jr, dJr = kin(t, second_order=True)
        assert np.abs(x[i] - xr).max() < 1e-14 and np.abs(J[i] - Jr).max() < 1e-13 and np.abs(dJ[i] - dJr).max() < 1e-12
    fb.ck = None                                                   # the per-configuration loop
    assert np.allclose(fb(th, second_order=True)[2], dJ, atol=1e-12, rtol=0)
