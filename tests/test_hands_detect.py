"""Finding hands and fingers in URDF trees (pingrasp/hand/detect.py, docs/hands.md): synthetic trees for each rule,
and every example-robot-data robot against the registry (the table `pingrasp hands` lists)."""

import warnings

import pytest

import pingrasp as pg
from pingrasp.hand.detect import MAX_REACH, detect_fingers, find_fingers, find_hands, finger_names, name_tokens
from pingrasp.hand.registry import ERD_HANDS, erd_share
from pingrasp.hand.urdf import build_model, read_urdf

_LINK = '<link name="{0}"/>'


def tree_urdf(tmp_path, joints, name="robot"):
    """A URDF from (joint, type, parent, child, xyz) tuples (revolute axes along z)."""
    links = list(dict.fromkeys([ln for j in joints for ln in (j[2], j[3])]))
    body = "".join(_LINK.format(n) for n in links)
    for jn, kind, parent, child, xyz in joints:
        extra = '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>' if kind != "fixed" else ""
        body += (f'<joint name="{jn}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                 f'<origin xyz="{xyz}"/>{extra}</joint>')
    path = tmp_path / f"{name}.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="{name}">{body}</robot>')
    return path


def _finger(prefix, parent, n_joints, step="0.03 0 0", tip=True):
    out, link = [], parent
    for k in range(n_joints):
        child = f"{prefix}_link{k + 1}"
        out.append((f"{prefix}_joint{k + 1}", "revolute", link, child, step))
        link = child
    if tip:
        out.append((f"{prefix}_tip_joint", "fixed", link, f"{prefix}_tip", "0.02 0 0"))
    return out


def _hands(path):
    d = read_urdf(path)
    return find_hands(d, build_model(path))


def test_three_finger_hand_on_an_arm(tmp_path):
    arm = [("shoulder", "revolute", "base", "upper_arm", "0 0 0.3"),
           ("elbow", "revolute", "upper_arm", "forearm", "0.4 0 0"),
           ("wrist", "revolute", "forearm", "wrist_link", "0.3 0 0"),
           ("mount", "fixed", "wrist_link", "palm", "0.05 0 0")]
    joints = arm + _finger("thumb", "palm", 3) + _finger("index", "palm", 3) + _finger("middle", "palm", 3)
    path = tree_urdf(tmp_path, joints)
    (h,) = _hands(path)
    assert h.palm == "palm" and h.root == "palm" and h.kind == "hand"
    assert h.fingers == {"thumb": "thumb_tip", "index": "index_tip", "middle": "middle_tip"}   # fixed tips followed
    assert h.joints == tuple(j[0] for j in joints if j[1] == "revolute" and j[2] != "base" and "_" in j[0])
    hand = pg.Hand.from_urdf(path, root="palm")
    assert hand.fingers == h.fingers and len(hand.actuated_joint_names) == 9
    whole = pg.Hand.from_urdf(path)              # no root: the same fingers, the arm's joints too
    assert dict(whole.fingers) == h.fingers and whole.joint_names("index")[:3] == ["shoulder", "elbow", "wrist"]


def test_linkage_stubs_are_not_fingers(tmp_path):
    """One-joint leaves beside two-joint fingers (the loose links of four-bar grippers) are dropped, unless they
    reach as far as the fingers."""
    joints = _finger("left", "gripper_base", 2) + _finger("right", "gripper_base", 2)
    joints += [("left_knuckle", "revolute", "gripper_base", "left_knuckle_link", "0.01 0.01 0"),
               ("right_knuckle", "revolute", "gripper_base", "right_knuckle_link", "0.01 -0.01 0")]
    (h,) = _hands(tree_urdf(tmp_path, joints))
    assert list(h.fingers) == ["left", "right"] and h.kind == "gripper"
    long_stub = joints + [("third", "revolute", "gripper_base", "third_link", "0.09 0 0")]
    (h2,) = _hands(tree_urdf(tmp_path, long_stub, "long"))
    assert "third" in h2.fingers.values() or "third_link" in h2.fingers.values()


def test_parallel_gripper_needs_its_name_and_a_single_jaw_is_found(tmp_path):
    plain = [("j1", "prismatic", "base", "a", "0 0.02 0"), ("j2", "prismatic", "base", "b", "0 -0.02 0")]
    assert _hands(tree_urdf(tmp_path, plain, "plain")) == []        # two one-joint leaves with no gripper word
    named = [("finger_joint1", "prismatic", "hand", "left_finger", "0 0.02 0"),
             ("finger_joint2", "prismatic", "hand", "right_finger", "0 -0.02 0")]
    (h,) = _hands(tree_urdf(tmp_path, named, "named"))
    assert h.fingers == {"left": "left_finger", "right": "right_finger"}
    jaw = [("j1", "revolute", "base", "l1", "0 0 0.2"), ("j2", "revolute", "l1", "gripper", "0.2 0 0"),
           ("jaw_joint", "revolute", "gripper", "moving_jaw", "0.05 0 0")]
    (h3,) = _hands(tree_urdf(tmp_path, jaw, "jaw"))
    assert h3.kind == "single_jaw_gripper" and h3.root is None
    assert h3.fingers == {"jaw": "moving_jaw", "fixed_jaw": "gripper"}


def test_legs_arms_heads_and_rotors_are_not_hands(tmp_path):
    legs = [j for k in range(4) for j in _finger(f"leg{k}", "trunk", 3, step="0 0 -0.2", tip=False)]
    assert _hands(tree_urdf(tmp_path, legs, "quadruped")) == []      # leg words, and longer than MAX_REACH
    small = [j for k in range(4) for j in _finger(f"f{k}", "trunk", 3, step="0 0 -0.02", tip=False)]
    assert [h.palm for h in _hands(tree_urdf(tmp_path, small, "small"))] == ["trunk"]  # 3+ multi-joint: a hand
    eyes = [("eye_tilt", "revolute", "head", "eyes", "0.05 0 0"),
            ("left_eye_pan", "revolute", "eyes", "left_eye", "0 0.03 0"),
            ("right_eye_pan", "revolute", "eyes", "right_eye", "0 -0.03 0")]
    assert _hands(tree_urdf(tmp_path, eyes, "eyes")) == []
    rotors = [(f"rotor_{k}_joint", "continuous", "frame", f"rotor_{k}", f"0.1 {k * 0.01} 0") for k in range(4)]
    assert _hands(tree_urdf(tmp_path, rotors, "drone")) == []
    far = [j for k in range(3) for j in _finger(f"finger{k}", "hand", 2, step=f"{MAX_REACH:.2f} 0 0")]
    assert _hands(tree_urdf(tmp_path, far, "far")) == []


def test_two_hands_on_one_rigid_base_are_two_hands(tmp_path):
    joints = [("mount_l", "fixed", "rig", "left_palm", "0 0.1 0"), ("mount_r", "fixed", "rig", "right_palm", "0 -0.1 0")]
    for side in ("left", "right"):
        for f in ("thumb", "index", "middle"):
            joints += _finger(f"{side}_{f}", f"{side}_palm", 2)
    hands = _hands(tree_urdf(tmp_path, joints, "rig"))
    assert [(h.palm, h.side, list(h.fingers)) for h in hands] == [
        ("left_palm", "left", ["thumb", "index", "middle"]), ("right_palm", "right", ["thumb", "index", "middle"])]
    both = pg.Hand.from_urdf(tmp_path / "rig.urdf")
    assert both.finger_names[:2] == ["left_thumb", "left_index"] and len(both.fingers) == 6


def test_finger_names():
    assert name_tokens("gripperMover") == ["gripper", "mover"]
    assert finger_names(["link_3.0_tip", "link_11.0_tip"]) == ["finger3", "finger11"]
    assert finger_names(["f10", "f11"]) == ["f10", "f11"]                # not cut through a number
    assert finger_names(["LeftSakeFingerTip1", "LeftSakeFingerTip2"]) == ["finger1", "finger2"]
    assert finger_names(["gripper_left_fingertip_left_link", "gripper_left_fingertip_right_link"]) == ["left", "right"]
    assert finger_names(["hand_thumb_tip", "hand_index_tip"], [["thumb_j"], ["index_j"]]) == ["thumb", "index"]
    # a word on two chains names neither; names stay unique
    assert finger_names(["a_x", "a_y"], [["index_1"], ["index_2"]]) == ["x", "y"]
    assert finger_names(["Tip", "tip"]) == ["Tip", "tip"]


def test_detection_is_deterministic(tmp_path):
    joints = _finger("b", "palm", 2) + _finger("a", "palm", 2) + _finger("c", "palm", 3)
    path = tree_urdf(tmp_path, joints)
    d, m = read_urdf(path), build_model(path)
    first = detect_fingers(d, m, "palm")
    assert list(first) == ["b", "a", "c"]            # URDF order of the fingers' last joints
    for _ in range(3):
        assert detect_fingers(read_urdf(path), build_model(path), "palm") == first
    assert [f.joints for f in find_fingers(d, m, "palm")][2] == ("c_joint1", "c_joint2", "c_joint3")


# ---- example-robot-data -------------------------------------------------------------------------

ERD = erd_share()
pytestmark_erd = pytest.mark.skipif(ERD is None, reason="example-robot-data is not installed")


def _erd(sub):
    return ERD / "example-robot-data/robots" / sub


@pytestmark_erd
def test_every_registered_hand_is_found_where_the_registry_says():
    """find_hands on each registered URDF finds the registry's hand: same palm (root), same fingers."""
    by_file = {}
    for name, entry in ERD_HANDS.items():
        by_file.setdefault(entry.urdf, []).append((name, entry))
    for sub, entries in by_file.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pg.errors.URDFWarning)
            found = find_hands(_erd(sub))
        for name, entry in entries:
            if name == "finger_edu":
                assert found == []        # a single finger is not a hand; it is registered with its tip
                continue
            match = [h for h in found if h.root == entry.root and (entry.root is not None or h.kind ==
                                                                   "single_jaw_gripper")]
            assert len(match) == 1, (name, [(h.palm, h.root) for h in found])
            if entry.fingertips is not None:
                assert sorted(match[0].fingers.values()) == sorted(entry.fingertips.values()), name


@pytestmark_erd
@pytest.mark.parametrize("sub", ["a1_description/urdf/a1.urdf", "solo_description/robots/solo12.urdf",
                                 "ur_description/urdf/ur5_gripper.urdf", "icub_description/robots/icub.urdf",
                                 "iris_description/robots/iris.urdf", "kinova_description/robots/kinova.urdf",
                                 "g1_description/urdf/g1_29dof_rev_1_0.urdf", "human_description/robots/human.urdf",
                                 "tiago_description/robots/tiago_no_hand.urdf", "xarm_description/urdf/xarm7.urdf"])
def test_robots_without_hands(sub):
    assert find_hands(_erd(sub)) == []


@pytestmark_erd
def test_fingers_of_some_erd_hands():
    """The count the issue reported as wrong (8 'fingers' on Z1, 43 on TIAGo Pro, 59 on TALOS) and the names."""
    expect = {"panda_hand": {"left": "panda_leftfinger", "right": "panda_rightfinger"},
              "talos_left_gripper": {f"finger{k}": f"gripper_left_fingertip_{k}_link" for k in (1, 2, 3)},
              "tiago_pro_right_gripper": {"left": "gripper_right_fingertip_left_link",
                                          "right": "gripper_right_fingertip_right_link"},
              "pr2_right_gripper": {"left": "r_gripper_l_finger_tip_link", "right": "r_gripper_r_finger_tip_link"},
              "g1_right_hand": {"thumb": "right_hand_thumb_2_link", "middle": "right_hand_middle_1_link",
                                "index": "right_hand_index_1_link"},
              "z1_gripper": {"jaw": "gripperMover", "fixed_jaw": "gripperStator"},
              "so100_gripper": {"jaw": "jaw", "fixed_jaw": "gripper"}}
    for name, fingers in expect.items():
        assert dict(pg.Hand.load(name).fingers) == fingers, name
    with pytest.warns(pg.errors.URDFWarning, match="transmissions couple"):   # the Hey5's motors (test_actuation)
        tiago = pg.Hand.load("tiago_hand")
    assert tiago.finger_names == ["thumb", "index", "middle", "ring", "little"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.URDFWarning)
        talos = pg.Hand.from_urdf(_erd("talos_data/robots/talos_full_v2.urdf"))   # no root: both grippers
    assert sorted(talos.fingers) == [f"{s}_finger{k}" for s in ("left", "right") for k in (1, 2, 3)]


@pytestmark_erd
def test_allegro_detected_fingers_follow_the_fixed_tips():
    p = _erd(ERD_HANDS["allegro_right_hand"].urdf)
    assert detect_fingers(read_urdf(p), build_model(p)) == {
        "finger3": "link_3.0_tip", "finger7": "link_7.0_tip", "finger11": "link_11.0_tip",
        "finger15": "link_15.0_tip"}


@pytestmark_erd
def test_every_registered_hand_loads_by_name():
    for name in ERD_HANDS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pg.errors.URDFWarning)   # alex_psyonic's mimic tags name missing joints
            h = pg.Hand.load(name)
        assert len(h.fingers) >= 1 and all(h.joint_names(f) for f in h.finger_names), name
    with pytest.raises(pg.URDFError, match="known hands: .*panda_hand"):
        pg.Hand.load("panda")
