"""Mimic joints (issue 12, docs/conventions.md): followers move with their leaders through J_θ, ∂J_θ/∂θ, K_e
(against the independent oracle), maps and variation; tags on fixed joints are ignored, dangling tags warn."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from fixtures.mimic_hand import mimic_hand_urdf
from oracle import oracle_stiffness


@pytest.fixture(scope="module")
def mhand(tmp_path_factory):
    return pg.Hand.from_urdf(mimic_hand_urdf(tmp_path_factory.mktemp("mimic")),
                             fingertips={"a": "tip_a", "b": "tip_b"})


Q = {"a1": 0.3, "a2": -0.4, "b1": 0.2, "b3": 0.5}


def test_followers_are_not_actuated_and_follow_composed_relations(mhand):
    assert mhand.actuated_joint_names == ("a1", "a2", "b1", "b3")
    assert mhand.follower_joint_names == ("a3", "a4", "b2")
    v = mhand.joint_values(Q)
    assert v["a3"] == pytest.approx(0.7 * -0.4 + 0.1, abs=1e-15)
    assert v["a4"] == pytest.approx(1.5 * (0.7 * -0.4 + 0.1) - 0.05, abs=1e-15)   # composed: a2 × 1.05 + 0.1
    assert v["b2"] == pytest.approx(0.02 * 0.2, abs=1e-15)
    assert mhand.joint_names("a") == ["a1", "a2"] and mhand.joint_names("b") == ["b1", "b3"]
    with pytest.raises(pg.InvalidGraspError, match="'a4' follows 'a2'"):
        mhand.configuration({"a4": 0.1})


def _tip_pose(hand, finger, q):
    kin = hand.kinematics(q, second_order=False)
    f = hand.model.frames[hand.finger_frame_id(finger)]
    return kin.placement(f.parentJoint, f.placement)


@pytest.mark.parametrize("finger", ["a", "b"])
def test_jacobian_and_derivative_against_finite_differences(mhand, finger):
    names = mhand.joint_names(finger)
    J = mhand.fingertip_jacobian(Q, finger)
    dJ = mhand.fingertip_jacobian_derivative(Q, finger)
    h = 1e-6
    for k, n in enumerate(names):
        qp, qm = dict(Q), dict(Q)
        qp[n] += h
        qm[n] -= h
        Xp, Xm = _tip_pose(mhand, finger, qp), _tip_pose(mhand, finger, qm)
        lin = (Xp.translation - Xm.translation) / (2 * h)
        ang = pin.log3(Xp.rotation @ Xm.rotation.T) / (2 * h)
        assert np.allclose(J[:, k], np.concatenate([lin, ang]), atol=1e-8), n
        fd = (mhand.fingertip_jacobian(qp, finger) - mhand.fingertip_jacobian(qm, finger)) / (2 * h)
        assert np.allclose(dJ[:, :, k], fd, atol=1e-7), n


def _grasp(mhand, kind, compliance, preload, seed):
    rng = np.random.default_rng(seed)
    kin = mhand.kinematics(Q, second_order=False)
    pa = _tip_pose(mhand, "a", Q).translation
    pb = _tip_pose(mhand, "b", Q).translation
    n = (pb - pa) / np.linalg.norm(pb - pa)
    X = np.eye(4)
    X[:3, 3] = 0.5 * (pa + pb)
    k = {"point": 3, "soft": 4, "complete": 6}[kind]
    contacts = []
    for f, p, sgn in (("a", pa, 1.0), ("b", pb, -1.0)):
        force = np.zeros(k)
        force[2] = preload
        Cs = np.diag(rng.uniform(1e-4, 1e-3, 6)) if compliance else None
        contacts.append(pg.Contact(finger=f, kind=kind, point=p, normal=sgn * n, force=force, mu=1.0, m_max=0.01,
                                   structural_compliance=Cs))
    A = rng.normal(size=(4, 4)) * 0.3
    K = A @ A.T + np.diag(rng.uniform(0.5, 2.0, 4))
    del kin
    return pg.Grasp(mhand, Q, X, contacts, K)


@pytest.mark.parametrize("kind, compliance, preload", [("point", True, 0.0), ("point", True, 2.0),
                                                        ("soft", True, 1.5), ("complete", True, 1.0)])
def test_exact_stiffness_matches_the_oracle(mhand, kind, compliance, preload):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        g = _grasp(mhand, kind, compliance, preload, seed=len(kind))
        K_e = pg.grasp_stiffness(g).K_e
        K_o = oracle_stiffness(g)
    S = pg.analysis.scaling_matrix(0.05)
    err = np.abs(S @ (K_e - K_o) @ S).max() / np.abs(S @ K_o @ S).max()
    assert err < 1e-6, err


def test_ignoring_the_mimic_coupling_changes_the_stiffness(mhand, tmp_path):
    """Treating the followers as independent (sprung) joints is a different hand: the coupling matters."""
    g = _grasp(mhand, "point", True, 1.0, seed=1)
    plain = tmp_path / "plain.urdf"
    plain.write_text(mhand.urdf_path.read_text().replace("<mimic", "<!--").replace('"/></joint>', '"/></joint>')
                     .replace('offset="0.1"/>', 'offset="0.1"-->').replace('offset="-0.05"/>', 'offset="-0.05"-->')
                     .replace('multiplier="0.02"/>', 'multiplier="0.02"-->').replace('joint="a1"/>', 'joint="a1"-->'))
    h2 = pg.Hand.from_urdf(plain, fingertips={"a": "tip_a", "b": "tip_b"})
    assert len(h2.actuated_joint_names) == 7
    q2 = mhand.joint_values(Q)
    K2 = np.eye(7) * 5.0
    g2 = pg.Grasp(h2, q2, g.object_pose, [s.contact for s in g.contacts], K2)
    assert not np.allclose(pg.grasp_stiffness(g2).K_e, pg.grasp_stiffness(g).K_e, rtol=0.1)


def test_map_and_variation_through_mimic(mhand):
    rng = np.random.default_rng(3)
    th = rng.uniform(-0.5, 0.5, (20, 2))
    fast = pg.stiffness_map(mhand, "a", th, [2.0, 3.0])
    slow = pg.stiffness_map(mhand, "a", th, [2.0, 3.0], backend="pinocchio")
    assert np.allclose(fast.jacobian, slow.jacobian, atol=1e-12)
    g = _grasp(mhand, "point", True, 1.0, seed=2)
    v = pg.stiffness_variation(g, {"a2": 1e-3})
    h = 1e-5
    e = np.array([0.0, 1.0, 0.0, 0.0])   # a2 (F_i riding their links, as stiffness_variation defines)
    Jp, _ = g.contact_jacobians_at(g.configuration_at(h * e), second_order=False)
    Jm, _ = g.contact_jacobians_at(g.configuration_at(-h * e), second_order=False)
    assert np.allclose(v.dJ_theta, (Jp - Jm) / (2 * h) * 1e-3, atol=1e-10)


def test_dangling_mimic_warns_and_the_joint_stays_actuated(tmp_path):
    with pytest.warns(pg.errors.URDFWarning, match="mimics 'nope'"):
        h = pg.Hand.from_urdf(mimic_hand_urdf(tmp_path, leader_missing=True), fingertips={"b": "tip_b"})
    assert "b2" in h.actuated_joint_names


def test_mimic_cycle_is_an_error(tmp_path):
    text = mimic_hand_urdf(tmp_path).read_text().replace('<mimic joint="b1" multiplier="0.02"/>', "")
    text = text.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/><mimic joint="b3"/>', 1)
    text = text.replace('<origin xyz="0.03 0 0" rpy="0.1 -0.2 0.3"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" '
                        'effort="1" velocity="1"/></joint><joint name="b_tip"',
                        '<origin xyz="0.03 0 0" rpy="0.1 -0.2 0.3"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" '
                        'effort="1" velocity="1"/><mimic joint="b1"/></joint><joint name="b_tip"')
    p = tmp_path / "cycle.urdf"
    p.write_text(text)
    with pytest.raises(pg.URDFError, match="cycle"):
        pg.Hand.from_urdf(p, fingertips={"b": "tip_b"})
