"""Placing contacts (pingrasp/placement.py): fingertip poses, balanced internal forces (checked against an
independent second-order-cone program and direct force sums), and fingertip grasps of points, spheres and boxes."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.contacts import contact_axes, selection_matrix
from pingrasp.placement import (Box, Sphere, balanced_forces, fingertip_grasp, fingertip_pose, fingertip_poses,
                                grasp_joint_names, mid_configuration)


def _frames_around(rng, n, radius=0.05, spread=1.0):
    """Contact frames P_i in B on a sphere around the origin, normals into the object (towards the centre): the
    vertices of a randomly turned regular tetrahedron (n ≤ 4), perturbed, so that they enclose the centre."""
    tetra = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) / np.sqrt(3)
    R = pin.exp3(rng.normal(size=3))
    frames = []
    for k in range(n):
        d = R @ tetra[k] + 0.1 * rng.normal(size=3)
        d[2] *= spread
        d /= np.linalg.norm(d)
        frames.append(pin.SE3(contact_axes(-d), radius * d))
    return frames


def _resultant(frames, kinds, forces):
    return sum(np.asarray(X.inverse().action).T @ selection_matrix(k).T @ f for X, k, f in zip(frames, kinds, forces))


def test_fingertip_pose_is_the_tip_frame():
    hand = pg.Hand.load("jpl")
    q = {n: 0.1 * k for k, n in enumerate(hand.actuated_joint_names)}
    kin = hand.kinematics(q, second_order=False)
    for f in hand.finger_names:
        X = fingertip_pose(hand, q, f)
        assert np.allclose(X.homogeneous, kin.frame_placement(hand.finger_frame_id(f)).homogeneous, atol=1e-14)
    assert set(fingertip_poses(hand, q)) == set(hand.finger_names)
    with pytest.raises(pg.InvalidGraspError, match="unknown finger"):
        fingertip_pose(hand, q, "f9")


def test_two_opposite_contacts():
    P1 = pin.SE3(contact_axes(np.array([1.0, 0, 0])), np.array([-0.05, 0, 0]))
    P2 = pin.SE3(contact_axes(np.array([-1.0, 0, 0])), np.array([0.05, 0, 0]))
    r = balanced_forces([P1, P2], ["point", "point"], mu=0.4, grip=3.0)
    assert r.status == "balanced"
    assert np.allclose([f[2] for f in r.forces], [1.5, 1.5]) and np.allclose([f[:2] for f in r.forces], 0, atol=1e-9)
    assert r.margin == pytest.approx(0.4 * np.cos(np.pi / 16) * 1.5, rel=1e-9)
    fl = balanced_forces([P1, P2], ["frictionless"] * 2, grip=3.0)
    assert fl.margin == pytest.approx(1.5) and np.allclose(fl.resultant, 0, atol=1e-12)


@pytest.mark.parametrize("kind", ["point", "soft", "frictionless"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_forces_are_internal_and_inside_the_cones(kind, seed):
    rng = np.random.default_rng(seed)
    frames = _frames_around(rng, 4)
    mu = 0.3
    r = balanced_forces(frames, [kind] * 4, mu=mu, grip=2.0, m_max=0.002)
    assert r.status == "balanced"
    assert np.abs(_resultant(frames, [kind] * 4, r.forces)).max() < 1e-9    # an independent force sum
    assert sum(f[{"frictionless": 0}.get(kind, 2)] for f in r.forces) == pytest.approx(2.0)
    for f in r.forces:
        if kind == "frictionless":
            assert f[0] >= r.margin - 1e-12
            continue
        assert np.hypot(f[0], f[1]) <= mu * f[2] - r.margin + 1e-9       # strictly inside the true cone
        if kind == "soft":
            assert abs(f[3]) <= 0.002 + 1e-12


@pytest.mark.parametrize("seed", [4, 5, 6])
def test_margin_against_a_second_order_cone_program(seed):
    """Independent check with the exact (circular) cones: SOCP(μ cos(π/N)) ≤ LP ≤ cos(π/N) SOCP(μ)."""
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(seed)
    frames = _frames_around(rng, 3, spread=0.3)
    mu, grip, N = 0.5, 1.0, 16
    G = np.hstack([np.asarray(X.inverse().action).T[:, :3] for X in frames])

    def socp(mu_):
        f, t = cp.Variable(9), cp.Variable()
        cons = [G @ f == 0, sum(f[3 * i + 2] for i in range(3)) == grip]
        cons += [cp.norm(f[3 * i:3 * i + 2]) <= mu_ * f[3 * i + 2] - t for i in range(3)]
        cp.Problem(cp.Maximize(t), cons).solve(solver="CLARABEL")
        return float(t.value)

    lp = balanced_forces(frames, ["point"] * 3, mu=mu, grip=grip).margin
    assert socp(mu * np.cos(np.pi / N)) - 1e-7 <= lp <= np.cos(np.pi / N) * socp(mu) + 1e-7


def test_no_internal_force_when_the_object_is_not_enclosed():
    side = [pin.SE3(contact_axes(np.array([1.0, 0, 0])), np.array([-0.05, y, 0])) for y in (-0.02, 0.02)]
    r = balanced_forces(side, ["frictionless"] * 2)
    assert r.status == "infeasible" and "enclosed" in r.message
    weak = [pin.SE3(contact_axes(np.array(n) / np.linalg.norm(n)), np.array(p)) for n, p in
            (([1.0, 0.0, 0], [-0.05, 0, 0]), ([-1.0, 1.5, 0], [0.05, 0, 0]))]
    r2 = balanced_forces(weak, ["point"] * 2, mu=0.2)       # 56° apart: outside cones of 11°
    assert r2.status == "infeasible" and r2.margin < 0


def test_bad_arguments():
    P = [pin.SE3.Identity()]
    for kw, msg in (({"mu": -1}, "mu"), ({"grip": 0.0}, "grip")):
        with pytest.raises(pg.InvalidGraspError, match=msg):
            balanced_forces(P, ["point"], **kw)
    with pytest.raises(pg.InvalidGraspError, match="one contact frame per kind"):
        balanced_forces(P, ["point", "point"])
    with pytest.raises(pg.InvalidGraspError, match="radius"):
        Sphere([0, 0, 0], -1.0)
    with pytest.raises(pg.InvalidGraspError, match="half_extents"):
        Box([0, 0, 0], [0.1, 0, 0.1])


@pytest.fixture(scope="module")
def jpl():
    return pg.Hand.load("jpl")


def test_point_object_grasp(jpl):
    q = mid_configuration(jpl)
    g = fingertip_grasp(jpl, q, kind="soft", mu=0.7, grip=3.0, m_max=0.01)
    tips = np.array([X.translation for X in fingertip_poses(jpl, q).values()])
    assert np.allclose(g.object_pose.translation, tips.mean(axis=0))
    assert np.abs(g.resultant).max() < 1e-9
    for st, p in zip(g.contacts, tips):
        assert np.allclose(st.X_OP.translation, p)
        n = st.X_OP.rotation[:, 2]
        assert np.allclose(n, (tips.mean(axis=0) - p) / np.linalg.norm(tips.mean(axis=0) - p))
    assert g.joint_names == grasp_joint_names(jpl, jpl.finger_names)
    assert np.allclose(g.joint_stiffness, np.eye(9))


def test_sphere_and_box_objects(jpl):
    q = mid_configuration(jpl)
    tips = np.array([X.translation for X in fingertip_poses(jpl, q).values()])
    c = tips.mean(axis=0)
    sphere = Sphere(c, 0.5 * np.linalg.norm(tips[0] - c))
    g = fingertip_grasp(jpl, q, obj=sphere, grip=2.0, mu=0.6)
    for st in g.contacts:
        p = st.X_OP.translation
        assert np.linalg.norm(p - c) == pytest.approx(sphere.radius)
        assert np.allclose(st.X_OP.rotation[:, 2], (c - p) / sphere.radius)
    R = pin.rpy.rpyToMatrix(0.1, 0.2, 0.3)
    box = Box(c, [0.01, 0.012, 0.014], R)
    gb = fingertip_grasp(jpl, q, obj=box, grip=2.0, mu=1.0)
    assert np.allclose(gb.object_pose.rotation, R)
    for st in gb.contacts:
        local = R.T @ (st.X_OP.translation - c)
        assert np.all(np.abs(local) <= np.array(box.half_extents) + 1e-12)
        on_face = np.isclose(np.abs(local), box.half_extents)
        assert on_face.any()
        if on_face.sum() == 1:          # a face's inward normal
            k = int(np.argmax(on_face))
            assert np.allclose(st.X_OP.rotation[:, 2], -np.sign(local[k]) * R[:, k])
    assert np.abs(gb.resultant).max() < 1e-9


def test_unbalanceable_grasp_warns(jpl):
    q = mid_configuration(jpl)
    with pytest.warns(pg.GraspWarning, match="friction cone|enclosed"):
        fingertip_grasp(jpl, q, fingers=["f1", "f2"], mu=0.0, obj=fingertip_pose(jpl, q, "thumb").translation)


def test_joint_stiffness_arguments_and_errors(jpl):
    q = mid_configuration(jpl)
    K = np.diag(np.arange(1.0, 10.0))
    assert np.allclose(fingertip_grasp(jpl, q, joint_stiffness=K).joint_stiffness, K)
    assert np.allclose(fingertip_grasp(jpl, q, joint_stiffness=2.5).joint_stiffness, 2.5 * np.eye(9))
    with pytest.raises(pg.InvalidGraspError, match="joint_stiffness"):
        fingertip_grasp(jpl, q, joint_stiffness=-1.0)
    with pytest.raises(pg.InvalidGraspError, match="joint_stiffness"):
        fingertip_grasp(jpl, q, joint_stiffness=np.eye(3))
    with pytest.raises(pg.InvalidGraspError, match="distinct"):
        fingertip_grasp(jpl, q, fingers=["f1", "f1"])
    with pytest.raises(pg.InvalidGraspError, match="normal is undefined"):
        fingertip_grasp(jpl, q, fingers=["f1"])           # the object point is the only fingertip
    with pytest.raises(pg.InvalidGraspError, match="hand"):
        fingertip_grasp("jpl", q)


def test_planar_hand(jpl):
    hand = pg.Hand.load("five_bar")
    q = {"left_theta1": np.pi / 2, "left_theta2": np.pi / 4, "right_theta1": np.pi / 2, "right_theta2": np.pi / 4}
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.GraspWarning)
        g = fingertip_grasp(hand, q, kind="point", mu=0.5, grip=1.0)
    assert g.planar and np.abs(g.resultant).max() < 1e-9
    assert all(st.force[1] > 0 for st in g.contacts)
    K = pg.grasp_stiffness(g).K_e
    assert K.shape == (3, 3) and np.all(np.isfinite(K))
