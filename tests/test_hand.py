"""Hands from URDF: names, joint order, fingertip Jacobians and their derivatives (checked by finite differences)."""

import math

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from grasps import hand


def _fd_jacobian_derivative(h, q, finger, frame, eps=1e-6):
    names = h.joint_names(finger)
    cols = []
    for n in names:
        qp, qm = dict(q), dict(q)
        qp[n] += eps
        qm[n] -= eps
        cols.append((h.fingertip_jacobian(qp, finger, frame) - h.fingertip_jacobian(qm, finger, frame)) / (2 * eps))
    return np.stack(cols, axis=-1)


def test_allegro_joint_order_is_by_name():
    h = hand("allegro_right_hand")
    assert h.actuated_joint_names == tuple(f"joint_{k}.0" for k in range(16))  # URDF order, not Pinocchio's
    assert h.joint_names("thumb") == [f"joint_{k}.0" for k in range(12, 16)]
    assert h.finger_names == ["index", "middle", "ring", "thumb"]
    assert not h.planar


def test_allegro_left_hand_loads():
    h = pg.Hand.load("allegro_left_hand")
    assert len(h.actuated_joint_names) == 16 and len(h.fingers) == 4


def test_fingertip_position_at_zero():
    h = hand("allegro_right_hand")
    kin = h.kinematics({n: 0.0 for n in h.actuated_joint_names})
    tip = kin.data.oMf[h.model.getFrameId("link_3.0_tip")].translation
    assert tip == pytest.approx([0, 0.0553, 0.1334], abs=1e-4)  # Allegro index tip at q = 0, measured with Pinocchio


@pytest.mark.parametrize("frame", ["world_aligned", "local"])
@pytest.mark.parametrize("finger", ["index", "thumb"])
def test_allegro_jacobian_derivative_fd(frame, finger):
    h = hand("allegro_right_hand")
    rng = np.random.default_rng(1)
    q = {n: rng.uniform(0.1, 0.9) for n in h.actuated_joint_names}
    dJ = h.fingertip_jacobian_derivative(q, finger, frame)
    assert dJ.shape == (6, 4, 4)
    assert dJ == pytest.approx(_fd_jacobian_derivative(h, q, finger, frame), abs=1e-8)


def test_world_aligned_linear_rows_are_dp_dq():
    h = hand("allegro_right_hand")
    q = {n: 0.3 for n in h.actuated_joint_names}
    J = h.fingertip_jacobian(q, "middle")
    fid = h.model.getFrameId("link_7.0_tip")
    eps = 1e-6
    for k, n in enumerate(h.joint_names("middle")):
        qp, qm = dict(q), dict(q)
        qp[n] += eps
        qm[n] -= eps
        dp = (h.kinematics(qp).data.oMf[fid].translation - h.kinematics(qm).data.oMf[fid].translation) / (2 * eps)
        assert J[:3, k] == pytest.approx(dp, abs=1e-9)


@pytest.mark.parametrize("frame", ["world_aligned", "local"])
@pytest.mark.parametrize("q", [(90, 45), (57, 0), (70, 80), (110, 60)])
def test_five_bar_jacobian_derivative_through_loop_fd(frame, q):
    h = hand("five_bar")
    qq = {"left_theta1": math.radians(q[0]), "left_theta2": math.radians(q[1])}
    dJ = h.fingertip_jacobian_derivative(qq, "left", frame)
    assert dJ.shape == (3, 2, 2)
    assert dJ == pytest.approx(_fd_jacobian_derivative(h, qq, "left", frame), abs=1e-7)


def test_five_bar_local_and_world_aligned_differ_by_the_tip_rotation():
    h = hand("five_bar")
    Jw = h.fingertip_jacobian(None, "left", "world_aligned")
    Jl = h.fingertip_jacobian(None, "left", "local")
    c, s = np.cos, np.sin
    phi = h.joint_values(None)["left_theta1"] + h.joint_values(None)["left_psi1"]
    R = np.array([[c(phi), -s(phi)], [s(phi), c(phi)]])  # link 4 orientation in the plane
    assert Jw[:2] == pytest.approx(R @ Jl[:2], abs=1e-12)
    assert Jw[2] == pytest.approx(Jl[2])


def test_five_bar_right_finger_mirrors_left():
    h = hand("five_bar")
    Jl = h.fingertip_jacobian(None, "left")
    Jr = h.fingertip_jacobian(None, "right")
    assert Jr[:2] == pytest.approx(np.diag([-1, 1]) @ Jl[:2], abs=1e-12)


def test_serial_chain_hessian_form():
    """LOCAL Hessian of a serial chain: T[:, a, d] = [J_a, J_d] for d after a, else 0 (docs/exact-stiffness.md §3.1)."""
    h = hand("allegro_right_hand")
    q = h.configuration({n: 0.4 for n in h.actuated_joint_names})
    kin = pg.Kinematics(h, q)
    fr = h.model.frames[h.model.getFrameId("link_3.0_tip")]
    J = kin.frame_jacobian_q(fr.parentJoint, fr.placement, pin.LOCAL)
    T = kin.frame_hessian_q(fr.parentJoint, fr.placement, pin.LOCAL)
    chain = [h.idx_v(n) for n in h.joint_names("index")]
    for ia, a in enumerate(chain):
        for d in chain:
            ref = pin.Motion(J[:, a]).cross(pin.Motion(J[:, d])).vector if d in chain[ia + 1:] else np.zeros(6)
            assert T[:, a, d] == pytest.approx(ref, abs=1e-12)


def test_configuration_by_array_and_dict_agree():
    h = hand("allegro_right_hand")
    arr = np.linspace(0.1, 0.8, 16)
    d = dict(zip(h.actuated_joint_names, arr))
    assert h.configuration(arr) == pytest.approx(h.configuration(d))


def test_bundled_and_erd_hands_listed():
    assert {"five_bar", "jpl"} <= set(pg.bundled_hands())
    assert "allegro_right_hand" in pg.example_robot_data_hands()


def test_contact_on_inner_link_shares_joints():
    h = hand("allegro_right_hand")
    q = {n: 0.5 for n in h.actuated_joint_names}
    kin = h.kinematics(q)
    mid = kin.data.oMf[h.model.getFrameId("link_2.0")].translation
    tip = kin.data.oMf[h.model.getFrameId("link_3.0_tip")].translation
    g = pg.Grasp(h, q, None, [pg.Contact(finger="index", kind="point", normal=[0, 0, -1], force=[0, 0, 1],
                                         structural_compliance=np.eye(6) * 1e-3),
                              pg.Contact(frame="link_2.0", kind="frictionless", normal=[1, 0, 0], force=[0.5])],
                 np.eye(4))
    assert g.joint_names == ("joint_0.0", "joint_1.0", "joint_2.0", "joint_3.0")
    assert g.contacts[1].joint_names == ("joint_0.0", "joint_1.0", "joint_2.0")
    assert np.allclose(g.contacts[1].X_OP.translation, mid) and not np.allclose(mid, tip)
    from oracle import oracle_stiffness

    s = pg.grasp_stiffness(g)
    Ko = oracle_stiffness(g)
    assert np.abs(pg.scaled(s.K_e - Ko, 0.05)).max() <= 1e-6 * np.abs(pg.scaled(Ko, 0.05)).max()
