"""Closed-form second-order chain kinematics (docs/performance.md §2) against Pinocchio's kinematic Hessians
(pingrasp.pinocchio_compat.kinematic_hessian) and finite differences, on revolute and prismatic chains; and the
batched contact-frame derivatives against a grasp's (open chains, mimic joints, closed loops)."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from fixtures.mimic_hand import mimic_hand_urdf
from grasps import allegro_grasp, five_bar_grasp
from pingrasp.batch_kinematics import GraspBatchKinematics
from pingrasp.hand.chain_kinematics import ChainKinematics
from pingrasp.hand_tables import hand_tables
from pingrasp.pinocchio_compat import frame_jacobian, kinematic_hessian


def _random_chain(seed=0, n=6):
    """A branching chain of revolute and prismatic joints with unaligned axes and random placements."""
    rng = np.random.default_rng(seed)
    model = pin.Model()
    parent = 0
    for k in range(n):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        joint = pin.JointModelPrismaticUnaligned(axis) if k % 3 == 1 else pin.JointModelRevoluteUnaligned(axis)
        R = pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3))
        parent = model.addJoint(parent if k != 4 else 2, joint, pin.SE3(R, rng.normal(scale=0.1, size=3)), f"j{k}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    return model


def _frames(model, seed=1):
    rng = np.random.default_rng(seed)
    return [(j, pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-1, 1, 3)), rng.normal(scale=0.05, size=3)))
            for j in range(1, model.njoints)]


@pytest.mark.parametrize("seed", [0, 1])
def test_closed_forms_match_pinocchio_hessians(seed):
    model = _random_chain(seed)
    data = model.createData()
    ck = ChainKinematics(model, range(1, model.njoints))
    rng = np.random.default_rng(seed + 10)
    V = rng.uniform(-1, 1, (3, model.nv))
    st = ck.stacked(ck.forward(V[:, ck.v_index]))
    for j, X in _frames(model, seed):
        cols, mask = ck.support_columns(j)
        tv = ck.v_index[cols]
        oR, op = st[0][:, ck.column[j]], st[1][:, ck.column[j]]
        p = op + (oR @ X.translation)
        Jw = ck.point_jacobians(st, p[:, None], cols[None], mask[None])[:, 0]
        for k in range(3):
            pin.computeJointJacobians(model, data, V[k])
            pin.computeJointKinematicHessians(model, data)
            JL_pin = frame_jacobian(model, data, j, X, pin.LOCAL)[:, tv]
            R_F = oR[k] @ X.rotation
            JL = np.vstack([R_F.T @ Jw[k, :3], R_F.T @ Jw[k, 3:]])
            assert np.allclose(JL, JL_pin, atol=1e-12)
            prec = ck.precedes[np.ix_(cols, cols)]
            T_pin = kinematic_hessian(model, data, j, X, pin.LOCAL)[:, tv][:, :, tv]
            assert np.allclose(ck.local_hessians(JL, prec), T_pin, atol=1e-12)
            H_pin = kinematic_hessian(model, data, j, pin.SE3(np.eye(3), X.translation), pin.LOCAL_WORLD_ALIGNED)
            assert np.allclose(ck.point_hessians(Jw[k], prec), H_pin[:3][:, tv][:, :, tv], atol=1e-12)
            w = rng.normal(size=6)
            assert np.allclose(ck.contracted_local_hessians(JL, w, prec), np.einsum("a,ajk->jk", w, T_pin), atol=1e-12)


def test_local_hessians_match_finite_differences():
    model = _random_chain(2)
    data = model.createData()
    j, X = _frames(model, 2)[-1]
    rng = np.random.default_rng(3)
    q = rng.uniform(-1, 1, model.nv)
    ck = ChainKinematics(model, [j])
    cols, _ = ck.support_columns(j)
    tv = ck.v_index[cols]
    pin.computeJointJacobians(model, data, q)
    JL = frame_jacobian(model, data, j, X, pin.LOCAL)[:, tv]
    T = ck.local_hessians(JL, ck.precedes[np.ix_(cols, cols)])
    h = 1e-6
    for b, v in enumerate(tv):
        e = np.zeros(model.nv)
        e[v] = h
        pin.computeJointJacobians(model, data, q + e)
        Jp = frame_jacobian(model, data, j, X, pin.LOCAL)[:, tv]
        pin.computeJointJacobians(model, data, q - e)
        Jm = frame_jacobian(model, data, j, X, pin.LOCAL)[:, tv]
        assert np.allclose(T[:, :, b], (Jp - Jm) / (2 * h), atol=1e-8)


def _batch_derivatives(g):
    h = g.hand
    lay = hand_tables(h).contact_layout([s.contact for s in g.contacts], h.planar)
    bk = GraspBatchKinematics(h, lay)
    values = h.values_from_configuration(g.q)[None]
    _, st, _ = bk.forward(values)
    P = np.array([[s.frames[0, :3, 3] for s in g.contacts]])
    R = np.array([[s.frames[0, :3, :3] for s in g.contacts]])
    J, _ = bk.jacobians(st, P, R)
    dJ = bk.derivatives(st, P, R)
    # scatter each contact's chain columns onto the grasp's joints
    Jm = np.einsum("iak,ikm->iam", J[0], bk.one_hot)
    dJm = np.einsum("iajk,ijm,ikn->iamn", dJ[0], bk.one_hot, bk.one_hot)
    return Jm, dJm


@pytest.mark.parametrize("make", [lambda: allegro_grasp(0, kinds=("soft",) * 4), lambda: five_bar_grasp("point", seed=1),
                                  lambda: five_bar_grasp("soft", seed=4)])
def test_batched_contact_derivatives_match_the_grasp(make):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        g = make()
    J, dJ = _batch_derivatives(g)
    assert np.allclose(J, g.contact_jacobians, atol=1e-12)
    assert np.allclose(dJ, g.contact_jacobian_derivatives, atol=1e-10)


def test_batched_contact_derivatives_through_mimic_joints(tmp_path):
    mh = pg.Hand.from_urdf(mimic_hand_urdf(tmp_path), fingertips={"a": "tip_a", "b": "tip_b"})
    contacts = [pg.Contact(finger="a", kind="point", normal=[1, 0, 0]), pg.Contact(finger="b", kind="point", normal=[0, 1, 0])]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        g = pg.Grasp(mh, {"a1": 0.3, "a2": -0.4, "b1": 0.2, "b3": 0.5}, None, contacts, np.eye(4))
    J, dJ = _batch_derivatives(g)
    assert np.allclose(J, g.contact_jacobians, atol=1e-12)
    assert np.allclose(dJ, g.contact_jacobian_derivatives, atol=1e-10)
