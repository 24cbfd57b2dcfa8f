"""Bad input gets a clear pingrasp error naming what to fix — never a traceback from deep inside or a NaN."""

import math
import warnings

import numpy as np
import pytest

import pingrasp as pg
from grasps import allegro_grasp, five_bar_grasp, hand, jpl_rivet_grasp, locked_allegro_grasp

_LINK = '<link name="{0}"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'


def _urdf(tmp_path, body, name="bad"):
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<?xml version="1.0"?>\n<robot name="{name}">{body}</robot>')
    return path


def _revolute(name, parent, child, extra='<limit lower="-1" upper="1" effort="1" velocity="1"/>'):
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<axis xyz="0 0 1"/>{extra}</joint>')


GOOD = _LINK.format("palm") + _LINK.format("tip") + _revolute("j", "palm", "tip")


@pytest.mark.parametrize("body, reason", [
    (GOOD.replace("</joint>", ""), "XML"),                                    # syntax error
    (_LINK.format("palm") + _revolute("j", "palm", "nope"), "nope"),         # child link missing
    (_LINK.format("palm") + _LINK.format("tip") + _revolute("j", "palm", "tip", extra=""), "limit"),
    (_LINK.format("palm") + _LINK.format("tip") + _revolute("j", "palm", "tip").replace('type="revolute"', 'type="hinge"'),
     "hinge"),
    (GOOD + _LINK.format("tip"), "not unique"),                              # duplicate link
    (_LINK.format("a") + _LINK.format("b") + GOOD, "root"),                  # several roots
    (GOOD.replace('<origin', '<origin').replace("<axis", '<origin xyz="abc 0 0"/><axis'), "abc"),
])
def test_malformed_urdf_reports_urdfdom_reason(tmp_path, body, reason):
    with pytest.raises(pg.URDFError, match="(?i)" + reason):
        pg.Hand.from_urdf(_urdf(tmp_path, body), fingertips={"f": "tip"})


def test_missing_urdf_file(tmp_path):
    with pytest.raises(pg.URDFError, match="not found"):
        pg.Hand.from_urdf(tmp_path / "none.urdf")


def test_mimic_joints_load_as_followers(tmp_path):
    """Mimic joints were rejected before issue 12; now the follower moves with its leader and is not actuated."""
    body = (_LINK.format("palm") + _LINK.format("a") + _LINK.format("b") + _revolute("j1", "palm", "a")
            + _revolute("j2", "a", "b", extra='<limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="j1"/>'))
    h = pg.Hand.from_urdf(_urdf(tmp_path, body), fingertips={"f": "b"})
    assert h.actuated_joint_names == ("j1",) and h.follower_joint_names == ("j2",)
    with pytest.raises(pg.InvalidGraspError, match="follows 'j1'"):
        h.configuration({"j2": 0.1})


def test_floating_joint_rejected(tmp_path):
    body = _LINK.format("palm") + _LINK.format("tip") + '<joint name="j" type="floating"><parent link="palm"/><child link="tip"/></joint>'
    with pytest.raises(pg.URDFError, match="degrees of freedom"):
        pg.Hand.from_urdf(_urdf(tmp_path, body), fingertips={"f": "tip"})


def test_unknown_fingertip_frame(tmp_path):
    with pytest.raises(pg.InvalidGraspError, match="unknown frame 'tipp'.*did you mean tip"):
        pg.Hand.from_urdf(_urdf(tmp_path, GOOD), fingertips={"f": "tipp"})


def test_unknown_hand_name():
    with pytest.raises(pg.URDFError, match="unknown hand 'five-bar'.*five_bar"):
        pg.Hand.load("five-bar")


def test_fingertips_detected_when_not_given(tmp_path):
    h = pg.Hand.from_urdf(_urdf(tmp_path, GOOD))
    assert h.fingers == {"tip": "tip"}


def test_unknown_finger_frame_and_joint():
    h = hand("jpl")
    with pytest.raises(pg.InvalidGraspError, match="unknown finger 'f9'.*f1, f2, thumb"):
        h.fingertip_jacobian(None, "f9")
    with pytest.raises(pg.InvalidGraspError, match="unknown joint 'f1_j9'"):
        h.configuration({"f1_j9": 0.1})
    with pytest.raises(pg.InvalidGraspError, match="unknown frame"):
        pg.Grasp(h, None, None, [pg.Contact(frame="no_link")], np.eye(3))
    with pytest.raises(pg.InvalidGraspError, match="frame must be"):
        h.fingertip_jacobian(None, "f1", frame="body")


def _jpl_contacts(**kw):
    base = dict(finger="f1", kind="point", point=[0, -0.015, 0.1], normal=[0, 1, 0], force=[0, 0, 1.0])
    base.update(kw)
    return [pg.Contact(**base)]


@pytest.mark.parametrize("kw, match", [
    (dict(kind="sticky"), "contact kind must be one of"),
    (dict(force=[0, 1.0]), r"force of contact finger 'f1' \(point\) must have the 3 components"),
    (dict(normal=[0, 0, 0]), "normal must be a non-zero"),
    (dict(normal=[0, np.nan, 1]), "NaN"),
    (dict(point=[0, 1]), "point of contact .* length 3"),
    (dict(tangent=[0, 2, 0]), "parallel to the normal"),
    (dict(structural_compliance=np.ones((5, 5))), "shape 6x6"),
    (dict(structural_compliance=-np.eye(6)), "positive semi-definite"),
    (dict(mu=-1), "non-negative"),
])
def test_bad_contact_inputs(kw, match):
    with pytest.raises(pg.InvalidGraspError, match=match):
        pg.Grasp(hand("jpl"), None, None, _jpl_contacts(**kw), np.eye(3))


def test_contact_needs_finger_or_frame():
    with pytest.raises(pg.InvalidGraspError, match="exactly one of"):
        pg.Contact(kind="point")


@pytest.mark.parametrize("K, match", [
    (np.eye(4), r"3x3 over grasp.joint_names \['f1_j1', 'f1_j2', 'f1_j3'\]"),
    (np.array([[1, 0.5, 0], [0, 1, 0], [0, 0, 1.0]]), "must be symmetric"),
    (np.diag([1, -1, 1.0]), "positive definite"),
    (np.diag([1, np.nan, 1.0]), "NaN"),
    ("stiff", "numeric"),
])
def test_bad_joint_stiffness(K, match):
    with pytest.raises(pg.InvalidGraspError, match=match):
        pg.Grasp(hand("jpl"), None, None, _jpl_contacts(), K)


def test_bad_object_pose_and_q():
    h = hand("jpl")
    with pytest.raises(pg.InvalidGraspError, match="homogeneous transform"):
        pg.Grasp(h, None, np.ones((4, 4)), _jpl_contacts(), np.eye(3))
    with pytest.raises(pg.InvalidGraspError, match="array of the 9 actuated joints"):
        pg.Grasp(h, [0.1, 0.2], None, _jpl_contacts(), np.eye(3))
    with pytest.raises(pg.InvalidGraspError, match="f1_j1"):
        h.configuration({"f1_j1": float("nan")})


def test_planar_hand_needs_planar_inputs():
    h = hand("five_bar")
    with pytest.raises(pg.InvalidGraspError, match="needs the contact normal"):
        pg.Grasp(h, None, None, [pg.Contact(finger="left")], np.eye(2))
    with pytest.raises(pg.InvalidGraspError, match="xy plane"):
        pg.Grasp(h, None, None, [pg.Contact(finger="left", normal=[0, 1, 1])], np.eye(2))
    X = np.eye(4)
    X[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    with pytest.raises(pg.InvalidGraspError, match="rotation about z"):
        pg.Grasp(h, None, X, [pg.Contact(finger="left", normal=[0, 1])], np.eye(2))


def test_unassemblable_five_bar_configuration():
    with pytest.raises(pg.SingularConfigurationError, match="cannot be assembled"):
        hand("five_bar").configuration({"left_theta1": math.radians(40), "left_theta2": math.radians(100)})


def test_rigid_contacts_that_lock_the_fingers():
    # a rigid complete contact on a 4-joint finger: 6 rigid rows, 4 joints (docs/exact-stiffness.md §11)
    g = locked_allegro_grasp()
    with pytest.raises(pg.SingularConfigurationError, match="lock the fingers.*finger 'index'"):
        pg.grasp_stiffness(g)
    # a rigid soft contact on a 2-joint planar five-bar finger (3 rows, 2 joints)
    rigid = pg.Contact(finger="left", kind="soft", normal=[1, 0])
    with pytest.raises(pg.SingularConfigurationError, match="lock the fingers.*finger 'left'"):
        pg.grasp_stiffness(pg.Grasp(hand("five_bar"), None, None, [rigid], np.eye(2)))


def test_friction_cone_and_pulling_warnings():
    with pytest.warns(pg.GraspWarning, match="outside the friction cone"):
        pg.Grasp(hand("jpl"), None, None, _jpl_contacts(force=[1.0, 0, 1.0], mu=0.5), np.eye(3))
    with pytest.warns(pg.GraspWarning, match="pulls on the object"):
        pg.Grasp(hand("jpl"), None, None, _jpl_contacts(force=[0, 0, -1.0]), np.eye(3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pg.Grasp(hand("jpl"), None, None, _jpl_contacts(force=[0.1, 0, 1.0], mu=0.5), np.eye(3))


def test_buckling_is_flagged():
    # a soft hand under a large preload: the stationary point of the potential is a saddle (docs/exact-stiffness.md §11)
    g = allegro_grasp(1, kinds=("point", "point", "point", "point"), compliance="none", preload=60.0, coupling="none")
    with pytest.warns(pg.GraspWarning, match="buckling"):
        s = pg.grasp_stiffness(g.with_joint_stiffness(0.3 * np.eye(16)))
    assert not s.well_posed and np.all(np.isfinite(s.K_e))


def test_analyze_and_scaling_inputs():
    with pytest.raises(pg.InvalidGraspError, match="6x6 or 3x3"):
        pg.analyze(np.eye(4))
    with pytest.raises(pg.InvalidGraspError, match="symmetric"):
        pg.analyze(np.triu(np.ones((6, 6))))
    with pytest.raises(pg.InvalidGraspError, match="positive"):
        pg.scaled(np.eye(6), 0.0)


def test_from_matrices_shape_errors():
    J = np.zeros((6, 3))
    with pytest.raises(pg.InvalidGraspError, match="one entry per contact"):
        pg.Grasp.from_matrices([J, J], [np.eye(6)], ["point"], np.eye(6))
    with pytest.raises(pg.InvalidGraspError, match="J_B\\[0\\] must have shape 6x6"):
        pg.Grasp.from_matrices([J], [np.eye(5)], ["point"], np.eye(3))
    with pytest.raises(pg.InvalidGraspError, match="shape 3x3"):
        pg.Grasp.from_matrices([J], [np.eye(6)], ["point"], np.eye(4))


def test_no_nan_from_a_valid_grasp():
    s = pg.grasp_stiffness(jpl_rivet_grasp())
    for K in (s.K_p, s.K_b, s.K_J, s.K_e):
        assert np.all(np.isfinite(K))


# --------------------------------------------------------------------------------------------
# regressions from the independent review
# --------------------------------------------------------------------------------------------


def test_se3_object_pose_is_validated():
    import pinocchio as pin
    h = hand("jpl")
    with pytest.raises(pg.InvalidGraspError, match="NaN"):
        pg.Grasp(h, None, pin.SE3(np.eye(3), np.array([np.nan, 0, 0])), _jpl_contacts(), np.eye(3))
    with pytest.raises(pg.InvalidGraspError, match="rotation"):
        pg.Grasp(h, None, pin.SE3(2 * np.eye(3), np.zeros(3)), _jpl_contacts(), np.eye(3))


def test_pulling_complete_contact_warns():
    with pytest.warns(pg.GraspWarning, match="pulls on the object"):
        pg.Grasp(hand("jpl"), None, None, _jpl_contacts(kind="complete", force=[0, 0, -1.0, 0, 0, 0],
                                                        structural_compliance=np.eye(6) * 1e-3), np.eye(3))


@pytest.mark.parametrize("build", [
    lambda h: pg.Grasp(h, {3: 0.1}, None, _jpl_contacts(), np.eye(3)),
    lambda h: pg.Grasp(h, "abc", None, _jpl_contacts(), np.eye(3)),
    lambda h: pg.Grasp(h, None, None, None, np.eye(3)),
    lambda h: pg.Grasp(h, None, None, _jpl_contacts(), None),
    lambda h: pg.Contact(finger="f1", mu="abc"),
    lambda h: pg.Contact(finger=["f1"]),
    lambda h: pg.grasp_stiffness("grasp"),
    lambda h: pg.scaled("K", 0.1),
    lambda h: h.fingertip_jacobian(None, "f1", frame="world"),
])
def test_wrong_types_give_pingrasp_errors(build):
    with pytest.raises(pg.InvalidGraspError):
        build(hand("jpl"))


def test_pinocchio_configuration_passed_as_q_gets_a_hint():
    g = five_bar_grasp()
    with pytest.raises(pg.InvalidGraspError, match="grasp.joint_values"):
        g.hand.fingertip_jacobian(g.q, "left")
    assert g.hand.fingertip_jacobian(g.joint_values, "left").shape == (3, 2)


def test_duplicate_contacts_rejected():
    with pytest.raises(pg.InvalidGraspError, match="same contact"):
        pg.Grasp(hand("jpl"), None, None, _jpl_contacts() * 2, np.eye(3))


def test_from_matrices_per_contact_lists_must_match():
    J = np.zeros((6, 3))
    for kw in (dict(structural_compliance=[np.eye(6)]), dict(forces=[[0, 0, 1]]), dict(forces={"a": 1})):
        with pytest.raises(pg.InvalidGraspError, match="one entry per contact"):
            pg.Grasp.from_matrices([J, J], [np.eye(6)] * 2, ["point"] * 2, np.eye(6), **kw)


def test_batch_checks_joint_stiffnesses():
    g = jpl_rivet_grasp()
    with pytest.raises(pg.InvalidGraspError, match="not positive definite"):
        pg.batch_grasp_stiffness(g, -np.eye(6)[None])
    with pytest.raises(pg.InvalidGraspError, match="symmetric"):
        pg.batch_grasp_stiffness(g, np.triu(np.ones((6, 6)))[None] + np.eye(6))


def test_huge_synthesis_target_is_rejected():
    g = jpl_rivet_grasp()
    with pytest.raises(pg.InvalidGraspError, match="too large"):
        pg.synthesize(g, np.eye(6) * 1e300)
