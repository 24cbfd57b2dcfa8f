"""Real hands as shipped (issue 12): every example-robot-data hand and gripper loads by name and gives a finite
K_e in a simple fingertip grasp (pingrasp.placement.fingertip_grasp at mid-range joints, balanced internal
forces), checked against the independent oracle (tests/oracle.py) to 1e-6: the mimic grippers (Franka, Romeo,
PR2, TIAGo Pro, TALOS, Baxter), the name clashes (SO-100, Z1: a link and a joint share a name) and hands on
humanoids loaded with root= (G1, TIAGo's Hey5, PSYONIC on Alex).

Rigid contacts where the joints can follow them (Allegro, Hey5), else soft fingertip
pads (structural compliance 1e-4 m/N): a one-motor gripper with rigid contacts is kinematically locked."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from oracle import oracle_stiffness
from pingrasp.hand.registry import ERD_HANDS, erd_share
from pingrasp.placement import fingertip_grasp, mid_configuration

pytestmark = pytest.mark.skipif(erd_share() is None, reason="example-robot-data is not installed")

PADS = np.full(6, 1e-4)
S = pg.analysis.scaling_matrix(0.05)


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.URDFWarning)   # alex_psyonic's mimic tags name missing joints
        return pg.Hand.load(name)


def _grasp(name, rigid=False, kind="point", fingers=None):
    hand = _load(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.GraspWarning)          # the forces must balance inside the cones
        return fingertip_grasp(hand, mid_configuration(hand), fingers, kind=kind, mu=0.5, grip=2.0,
                               joint_stiffness=2.0, structural_compliance=None if rigid else PADS)


def _relative_error(K, K_ref):
    return np.abs(S @ (K - K_ref) @ S).max() / np.abs(S @ K_ref @ S).max()


CASES = [("panda_hand", False), ("romeo_left_hand", False), ("pr2_right_gripper", False),
         ("tiago_pro_left_gripper", False), ("talos_left_gripper", False), ("talos_right_gripper", False),
         ("baxter_right_gripper", False), ("so100_gripper", False), ("z1_gripper", False),
         ("g1_right_hand", False), ("tiago_hand", True), ("alex_psyonic_left_hand", False),
         ("allegro_right_hand", True)]


@pytest.mark.parametrize("name, rigid", CASES)
def test_fingertip_grasp_stiffness_matches_the_oracle(name, rigid):
    g = _grasp(name, rigid)
    assert np.abs(g.resultant).max() < 1e-9 * 2.0
    s = pg.grasp_stiffness(g)
    assert np.all(np.isfinite(s.K_e)) and s.well_posed
    assert np.abs(s.K_J).max() > 0            # the preload's geometric term is there
    assert _relative_error(s.K_e, oracle_stiffness(g)) < 1e-6


def test_every_registered_hand_gives_a_finite_stiffness():
    for name in ERD_HANDS:
        if name == "finger_edu":
            continue
        g = _grasp(name)
        assert np.all(np.isfinite(pg.grasp_stiffness(g).K_e)), name
    finger = _load("finger_edu")
    q = mid_configuration(finger)
    tip = pg.placement.fingertip_pose(finger, q, "finger").translation
    with pytest.warns(pg.GraspWarning, match="cannot balance"):    # one finger alone holds nothing
        g = fingertip_grasp(finger, q, obj=tip + [0, 0, -0.02], grip=1.0, structural_compliance=PADS)
    assert np.all(np.isfinite(pg.grasp_stiffness(g).K_e))


def test_mimic_followers_carry_the_grippers():
    """One actuated joint moves every finger of the one-motor grippers (their followers are mimic joints)."""
    for name, n_follow in (("panda_hand", 1), ("pr2_right_gripper", 5), ("tiago_pro_left_gripper", 5),
                           ("talos_left_gripper", 6), ("romeo_left_hand", 11)):
        h = _load(name)
        assert len(h.actuated_joint_names) == 1 and len(h.follower_joint_names) == n_follow, name
        assert all(h.joint_names(f) == list(h.actuated_joint_names) for f in h.finger_names), name


def test_name_clashes_resolve_to_the_link():
    """SO-100's link and joint 'gripper', Z1's 'gripperStator': the fixed jaw is the link's (BODY) frame."""
    for name, clash in (("so100_gripper", "gripper"), ("z1_gripper", "gripperStator")):
        h = _load(name)
        f = h.model.frames[h.frame_id(clash)]
        assert f.type == pin.FrameType.BODY, name
        assert h.fingers["fixed_jaw"] == clash
        assert "jaw" in h.finger_names and h.joint_names("fixed_jaw") == h.joint_names("jaw")[:-1]


def test_g1_hand_with_and_without_its_root():
    """With root= the arm and waist are locked (7 hand joints); without, a pinch pulls in the whole arm."""
    hand = _load("g1_right_hand")
    assert len(hand.actuated_joint_names) == 7
    whole = pg.Hand.from_urdf(hand.urdf_path, fingertips=dict(hand.fingers))
    pinch = ["thumb", "index"]
    assert len(pg.placement.grasp_joint_names(whole, pinch)) > len(pg.placement.grasp_joint_names(hand, pinch)) + 5
    g = _grasp("g1_right_hand", fingers=pinch)
    assert g.n_joints == 5 and _relative_error(pg.grasp_stiffness(g).K_e, oracle_stiffness(g)) < 1e-6
