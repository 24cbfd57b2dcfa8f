"""stiffness_variation (thesis §3.6, A.7) against finite differences of re-built grasps, and Example 3.5.

Oracle: the grasp is re-built through the public API at θ₀ ± h·dθ with the SPEC definition (contact
frames F_i stay on their links, P_i re-placed on them, object pose and forces in the turning axes held
fixed) and grasp_stiffness is differenced (Richardson). The analytic path shares none of this code.
"""

from __future__ import annotations

import math
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from pingrasp.contacts import PLANAR_CONTACT_ROWS
from pingrasp.variation import (corrected_delta_K_p, jacobian_change, jacobian_derivative_cartesian,
                                stiffness_variation)

import grasps

_E = np.eye(6)[:, [0, 1, 5]]


# --------------------------------------------------------------------------------------------- oracle
def joint_dict(hand, q):
    """Joint values by name of a full Pinocchio configuration (tangent coordinates)."""
    v = pin.difference(hand.model, pin.neutral(hand.model), q)
    return {n: float(v[hand.model.joints[hand.model.getJointId(n)].idx_v]) for n in list(hand.model.names)[1:]}


def moved_grasp(grasp: pg.Grasp, dth: np.ndarray, t: float) -> pg.Grasp:
    hand = grasp.hand
    q = joint_dict(hand, grasp.q)                       # all joints by name (passive ones seed the loops)
    for name, d in zip(grasp.joint_names, dth):
        q[name] += t * d
    qfull = hand.configuration(q)
    data = hand.model.createData()
    pin.forwardKinematics(hand.model, data, qfull)
    contacts = []
    for s in grasp.contacts:
        X = data.oMi[s.joint_id] * s.placement          # F_i at the new configuration
        c = s.contact
        if grasp.planar:
            geo = dict(point=X.translation[:2], normal=X.rotation[:2, 2])
        else:
            geo = dict(point=X.translation, normal=X.rotation[:, 2], tangent=X.rotation[:, 0])
        contacts.append(pg.Contact(finger=c.finger, frame=c.frame, kind=c.kind, force=np.array(s.force),
                                   structural_compliance=np.array(s.structural_compliance), **geo))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pg.Grasp(hand, q, grasp.object_pose.homogeneous, contacts, grasp.joint_stiffness)


def fixed_A(grasp):
    rows = []
    for s in grasp.contacts:
        A = s.X_BP.inverse().action
        rows.append(PLANAR_CONTACT_ROWS @ A @ _E if grasp.planar else A)
    return np.vstack(rows)


def quantities(grasp):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        st = pg.grasp_stiffness(grasp)
    return st.K_p, st.K_b, st.K_e


def fd_derivatives(grasp, dth, h=1e-4):
    A0 = fixed_A(grasp)

    def central(step):
        p, m = quantities(moved_grasp(grasp, dth, step)), quantities(moved_grasp(grasp, dth, -step))
        Kbf = [A0.T @ p[0] @ A0, A0.T @ m[0] @ A0]
        return [(a - b) / (2 * step) for a, b in zip(list(p) + [Kbf[0]], list(m) + [Kbf[1]])]

    d1, d2 = central(h), central(h / 2)
    out = [(4 * b - a) / 3 for a, b in zip(d1, d2)]
    grasp.hand.configuration(joint_dict(grasp.hand, grasp.q))   # reset the loop seed
    return dict(dK_p=out[0], dK_b_moving=out[1], dK_e=out[2], dK_b=out[3])


def rel_err(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


CASES = {
    "jpl_complete_compliant": lambda: grasps.jpl_rivet_grasp(kind="complete", preload=2.0),
    "jpl_point_rigid": lambda: grasps.jpl_rivet_grasp(kind="point", preload=1.0, compliance=False),
    "allegro_mixed": lambda: grasps.allegro_grasp(seed=1),
    "allegro_point_rigid": lambda: grasps.allegro_grasp(seed=2, kinds=("point", "point"), compliance="none",
                                                        fingers=("index", "thumb")),
    "five_bar_point": lambda: grasps.five_bar_grasp(kind="point", preload=1.0),
    "five_bar_rigid": lambda: grasps.five_bar_grasp(kind="point", preload=0.5, compliance=False, seed=3),
    "five_bar_soft": lambda: grasps.five_bar_grasp(kind="soft", preload=1.0, seed=4),
}


@pytest.mark.parametrize("case", list(CASES))
def test_variation_matches_finite_differences(case):
    g = CASES[case]()
    rng = np.random.default_rng(list(CASES).index(case))
    dth = rng.normal(size=g.n_joints)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        v = stiffness_variation(g, dth)
    ref = fd_derivatives(g, dth)
    for key in ("dK_p", "dK_b", "dK_b_moving", "dK_e"):
        got = getattr(v, key)
        assert rel_err(got, ref[key]) < 1e-7, (case, key, rel_err(got, ref[key]))
        assert np.allclose(got, got.T, atol=1e-12 * max(np.abs(got).max(), 1e-300))
    # the geometric part alone (it is 1e-3..1e-1 of dK_e here), so that an error in it cannot hide
    assert rel_err(v.dK_J, ref["dK_e"] - ref["dK_b_moving"]) < 1e-5
    # linear in dθ
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        v2 = stiffness_variation(g, -2.0 * dth)
    assert rel_err(v2.dK_e, -2.0 * v.dK_e) < 1e-6
    assert rel_err(v2.dK_p, -2.0 * v.dK_p) < 1e-12


def test_dK_e_differs_from_dK_b_under_load():
    """The geometric part matters: with preload, dK_e ≠ dK_b_moving; without it (f = 0) dK_e = dK_b_moving."""
    g = grasps.five_bar_grasp(kind="point", preload=5.0, seed=5)
    dth = np.array([0.3, -0.2, 0.1, 0.4])
    v = stiffness_variation(g, dth)
    assert np.abs(v.dK_J).max() > 1e-3 * np.abs(v.dK_e).max()
    g0 = grasps.five_bar_grasp(kind="point", preload=0.0, seed=5)
    v0 = stiffness_variation(g0, dth)
    assert rel_err(v0.dK_e, v0.dK_b_moving) < 1e-9


def test_dtheta_by_name_and_errors():
    g = grasps.five_bar_grasp()
    v = stiffness_variation(g, {"left_theta2": 0.01})
    dth = np.zeros(4)
    dth[g.joint_names.index("left_theta2")] = 0.01
    assert np.allclose(v.dK_p, stiffness_variation(g, dth).dK_p)
    with pytest.raises(pg.InvalidGraspError, match="not one of the grasp's joints"):
        stiffness_variation(g, {"nope": 1.0})
    with pytest.raises(pg.InvalidGraspError, match="shape"):
        stiffness_variation(g, [1.0, 2.0])


def test_corrected_eq_361_is_the_general_form():
    rng = np.random.default_rng(0)
    # square, C_s = 0: the corrected eq. 3.61 (docs/thesis-errata.md E8) −(B⁻ᵀ ΔBᵀ K_p + K_p ΔB B⁻¹)
    B, dB = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    Kt = np.diag([2.0, 3.0, 1.5])
    Kp = np.linalg.inv(B).T @ Kt @ np.linalg.inv(B)
    thesis = -(np.linalg.inv(B).T @ dB.T @ Kp + Kp @ dB @ np.linalg.inv(B))
    assert np.allclose(corrected_delta_K_p(B, dB, Kt), thesis, rtol=1e-10, atol=1e-10)
    # general: redundant B (2×4) with structural compliance, against finite differences of the inverse
    B, dB = rng.normal(size=(2, 4)), rng.normal(size=(2, 4))
    A = rng.normal(size=(4, 4))
    Kt = A @ A.T + np.eye(4)
    Ct = np.diag([0.1, 0.2])
    f = lambda t: np.linalg.inv((B + t * dB) @ np.linalg.solve(Kt, (B + t * dB).T) + Ct)  # noqa: E731
    fd = (f(1e-6) - f(-1e-6)) / 2e-6
    assert rel_err(corrected_delta_K_p(B, dB, Kt, Ct), fd) < 1e-7


def test_singular_configuration_warns():
    h = ex35_hand(0.3, 0.2)
    g = pg.Grasp(h, {"j1": 0.4, "j2": 1e-6}, None, [pg.Contact(finger="f", kind="point", normal=[1, 0])],
                 np.diag([1.0, 2.0]))
    with pytest.warns(pg.GraspWarning, match="singular"):
        stiffness_variation(g, [1.0, 0.0])


# --------------------------------------------------------------------------------------------- Example 3.5
_EX35 = """<robot name="ex35">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="{l1} 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tipj" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="{l2} 0 0"/></joint>
</robot>"""


def ex35_hand(l1, l2):
    path = Path(tempfile.mkdtemp(prefix="pingrasp-ex35-")) / "ex35.urdf"
    path.write_text(_EX35.format(l1=l1, l2=l2))
    return pg.Hand.from_urdf(path, fingertips={"f": "tip"}, planar=True)   # a planar 2-link finger


@pytest.mark.parametrize("l1,l2,t1,t2", [(0.3, 0.2, 0.4, 0.9), (1.0, 0.7, -0.8, 2.1), (0.0953, 0.215, 1.2, -0.6)])
def test_example_3_5_closed_forms(l1, l2, t1, t2):
    h = ex35_hand(l1, l2)
    q = {"j1": t1, "j2": t2}
    s1, c1, s12, c12, s2 = math.sin(t1), math.cos(t1), math.sin(t1 + t2), math.cos(t1 + t2), math.sin(t2)
    J = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
    dJ1 = np.array([[-l1 * c1 - l2 * c12, -l2 * c12], [-l1 * s1 - l2 * s12, -l2 * s12]])
    dJ2 = np.array([[-l2 * c12, -l2 * c12], [-l2 * s12, -l2 * s12]])
    Jinv = np.array([[l2 * c12, l2 * s12], [-l1 * c1 - l2 * c12, -l1 * s1 - l2 * s12]]) / (l1 * l2 * s2)
    Jh = h.fingertip_jacobian(q, "f")[:2]
    dJh = h.fingertip_jacobian_derivative(q, "f")[:2]
    assert np.allclose(Jh, J, atol=1e-12)
    assert np.allclose(dJh[:, :, 0], dJ1, atol=1e-12) and np.allclose(dJh[:, :, 1], dJ2, atol=1e-12)
    # eq. 3.60: ∂J/∂x = ∂J/∂θ · J⁻¹, slices [:, :, k] = ∂J/∂x_k
    dJdx = jacobian_derivative_cartesian(dJh, Jh)
    closed = np.stack([dJ1, dJ2], axis=2)
    assert np.allclose(dJdx, np.einsum("ajl,lk->ajk", closed, Jinv), atol=1e-10)
    # eq. 3.59 round trip, and eq. 3.57 against a finite difference of J along dθ
    assert np.allclose(np.einsum("ajk,kl->ajl", dJdx, Jh), dJh, atol=1e-12)
    dth = np.array([0.3, -0.7])
    Jp = h.fingertip_jacobian({"j1": t1 + 1e-6 * dth[0], "j2": t2 + 1e-6 * dth[1]}, "f")[:2]
    Jm = h.fingertip_jacobian({"j1": t1 - 1e-6 * dth[0], "j2": t2 - 1e-6 * dth[1]}, "f")[:2]
    assert np.allclose(jacobian_change(dJh, dth), (Jp - Jm) / 2e-6, atol=1e-8)
    # ΔK_p of K_p = J⁻ᵀ K_θ J⁻¹ (eq. A.10) in world axes: corrected eq. 3.61 vs the closed form
    Kt = np.diag([1.43, 1.51])
    dK = corrected_delta_K_p(J, jacobian_change(closed, dth), Kt)
    f = lambda e: np.linalg.inv(J + e * jacobian_change(closed, dth)).T @ Kt @ np.linalg.inv(J + e * jacobian_change(closed, dth))  # noqa: E501,E731
    assert rel_err(dK, (f(1e-7) - f(-1e-7)) / 2e-7) < 1e-6


def test_eq_360_overconstrained_and_redundant():
    rng = np.random.default_rng(3)
    J = rng.normal(size=(3, 2))                          # 3 constrained rows, 2 joints
    dJ = rng.normal(size=(3, 2, 2))
    with pytest.raises(pg.SingularConfigurationError, match="over-constrained"):
        jacobian_derivative_cartesian(dJ, J)
    est = jacobian_derivative_cartesian(dJ, J, overconstrained="least_norm")
    assert est.shape == (3, 2, 3)
    J = rng.normal(size=(2, 4))                          # redundant: exact (3.59) holds with the right inverse
    dJ = rng.normal(size=(2, 4, 4))
    dJdx = jacobian_derivative_cartesian(dJ, J)
    # the right inverse reproduces ∂J/∂θ on the row space of J
    P = np.linalg.pinv(J) @ J
    assert np.allclose(np.einsum("ajk,kl->ajl", dJdx, J), np.einsum("ajl,lk->ajk", dJ, P), atol=1e-12)


def test_grasp_level_dJ_dx_on_the_five_bar():
    g = grasps.five_bar_grasp(kind="point", compliance=False)
    v = stiffness_variation(g, np.ones(4))
    d = v.dJ_dx(0)
    assert d.shape == (2, 2, 2)
    # contact 0 uses the left finger's 2 joints only, as eq. 3.60 per finger: columns of its own joints
    assert v.B_blocks[0].shape == (2, 2)
