"""Doubtful physics at grasp construction gets a GraspWarning (issues 12 and 13): unbalanced forces, a contact
far from its frame, a near-singular finger, joint values outside the URDF limits; a sound grasp gets none."""

import warnings

import numpy as np
import pytest

import pingrasp as pg
from grasps import hand

X = np.eye(4)
X[:3, 3] = [0, 0, 0.07]
K6 = np.diag([10, 5.65, 3.66, 10, 5.65, 3.66])


def _pinch(normal_f1=(0, 1, 0), normal_thumb=(0, -1, 0), point_f1=(0, -0.015, 0.1), force=(0, 0, 1.0), q=None):
    return pg.Grasp(hand("jpl"), q, X,
                    [pg.Contact(finger="f1", kind="point", point=point_f1, normal=normal_f1, force=force, mu=0.7),
                     pg.Contact(finger="thumb", kind="point", point=[0, 0.015, 0.1], normal=normal_thumb, force=force,
                                mu=0.7)], K6)


def test_a_balanced_pinch_raises_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _pinch()


def test_unbalanced_contact_forces_warn():
    with pytest.warns(pg.GraspWarning, match="do not balance"):
        _pinch(normal_thumb=(0, -1, 0.5))          # the thumb's normal tilted by 27°: a net vertical force
    with pytest.warns(pg.GraspWarning, match="do not balance"):
        _pinch(normal_thumb=(0, 1, 0))             # both push towards +y


def test_a_contact_far_from_its_frame_warns():
    with pytest.warns(pg.GraspWarning, match="from its frame's origin"):
        _pinch(point_f1=(0, -0.015, 1.1), force=(0, 0, 0))   # 1 m off


def test_a_near_singular_finger_warns_with_its_condition_number():
    # Example 3.5's planar 2-link finger stretched out (θ2 ≈ 0): B loses rank
    from test_variation import ex35_hand
    h = ex35_hand(0.3, 0.2)
    with pytest.warns(pg.GraspWarning, match=r"near a singular configuration \(cond\(B\) = "):
        pg.Grasp(h, {"j1": 0.4, "j2": 1e-6}, None, [pg.Contact(finger="f", kind="point", normal=[1, 0])],
                 np.diag([1.0, 2.0]))


def test_joint_values_outside_the_urdf_limits_warn():
    h = hand("jpl")
    name = h.actuated_joint_names[1]
    lo, hi = h.joint_limits
    with pytest.warns(pg.GraspWarning, match=f"joint '{name}' .* outside its URDF limits"):
        _pinch(q={name: hi[h.idx_v(name)] + 0.5}, force=(0, 0, 0))
