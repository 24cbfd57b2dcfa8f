"""Analysis of stiffness matrices and the structural-compliance component model."""

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from grasps import allegro_grasp, jpl_rivet_grasp


def _skew(u):
    return np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])


def _moved(K, c):
    """K of a body whose compliance is decoupled at point c, expressed at the origin."""
    T = np.eye(6)
    T[:3, 3:] = _skew(c)  # twist at the origin from the twist at c: v_0 = v_c + ĉ ω ... (inverse map)
    C = np.linalg.inv(K)
    return np.linalg.inv(T @ C @ T.T)


@pytest.mark.parametrize("c", [(0.1, 0, 0), (0.02, -0.05, 0.3), (0, 0, 0)])
def test_center_of_compliance_recovers_a_known_point(c):
    rng = np.random.default_rng(0)
    K0 = np.diag(rng.uniform(1, 10, 6))
    a = pg.analyze(_moved(K0, c))
    assert a.center_of_compliance == pytest.approx(np.array(c), abs=1e-10)
    assert a.coupling_residual < 1e-10


def test_center_of_compliance_residual_when_no_exact_center():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(6, 6))
    K = A @ A.T + np.eye(6)
    a = pg.analyze(K)
    # the least-squares point really minimises the coupling: no nearby point does better
    C = np.linalg.inv(K)

    def coupling(c):
        return np.linalg.norm(C[:3, 3:] - _skew(c) @ C[3:, 3:])

    best = coupling(a.center_of_compliance)
    for _ in range(20):
        assert coupling(a.center_of_compliance + 1e-3 * rng.normal(size=3)) >= best - 1e-12
    assert 0 < a.coupling_residual < 1


def test_rivet_grasp_center_on_the_rivet_axis():
    # the grasp is symmetric about the rivet axis z (Example 3.1 discussion): decoupled in z
    a = pg.analyze(pg.grasp_stiffness(jpl_rivet_grasp(kind="complete", preload=0.0)).K_e)
    assert abs(a.center_of_compliance[0]) < 1e-9 and abs(a.center_of_compliance[1]) < 1e-9
    assert a.is_stable and a.force_closure


def test_point_contact_rivet_grasp_is_not_force_closure():
    # Example 3.1 discussion: with point contacts the grasp cannot resist moments about one axis
    s = pg.grasp_stiffness(jpl_rivet_grasp(kind="point", preload=0.0, compliance=False))
    a = pg.analyze(s.K_b)
    assert not a.force_closure and a.rank == 5
    d = a.singular_directions[0] * np.sign(a.singular_directions[0][4])
    # the free motion is the rotation about the line through the two contacts (world y, 3 cm above B):
    # ω = e_y, v = p × ω with p = (0, 0, 0.03) (the thesis's d = [0 0 0 0 1 0] has B on that line)
    ref = np.array([-0.03, 0, 0, 0, 1, 0])
    assert d == pytest.approx(ref / np.linalg.norm(ref), abs=1e-8)


def test_planar_center_of_compliance():
    K0 = np.diag([3.0, 2.0, 0.5])
    T = np.array([[1, 0, -0.2], [0, 1, 0.1], [0, 0, 1.0]])  # v_c = v + ω ẑ × c with c = (0.1, 0.2)
    C = T @ np.linalg.inv(K0) @ T.T
    c, res = pg.center_of_compliance(np.linalg.inv(np.linalg.inv(T) @ np.linalg.inv(K0) @ np.linalg.inv(T).T))
    assert c == pytest.approx([0.1, 0.2]) and res == 0.0
    assert C.shape == (3, 3)


def test_unstable_detected():
    K = np.diag([1, 2, 3, 4, 5, -1e-3])
    a = pg.analyze(K)
    assert not a.is_stable and a.force_closure


def test_analysis_of_allegro_grasp():
    a = pg.analyze(pg.grasp_stiffness(allegro_grasp(0)).K_e)
    assert a.eigenvalues.shape == (6,) and np.all(np.diff(a.eigenvalues) >= 0)
    V = a.eigenvectors
    assert V.T @ V == pytest.approx(np.eye(6), abs=1e-12)


# --------------------------------------------------------------------------------------------
# Structural compliance (eq. 3.19, A.1–A.3)
# --------------------------------------------------------------------------------------------


def test_beam_compliance_eq_a1_and_transport():
    L, E, A, I = 0.05, 7e10, 2e-5, 3e-11
    C = pg.beam_compliance(L, E, A, I)
    assert C[1, 1] == pytest.approx(L**3 / (3 * E * I)) and C[0, 0] == pytest.approx(L / (E * A))
    assert C[1, 5] == pytest.approx(L**2 / (2 * E * I)) and C[2, 4] == pytest.approx(-L**2 / (2 * E * I))
    # carried to a point d further along x (eq. 3.19): the cantilever formula of a beam with a rigid extension
    d = 0.02
    X_FI = pin.SE3(np.eye(3), np.array([-d, 0.0, 0.0]))  # I (beam end) seen from F (d beyond it)
    CF = pg.transform_compliance(C, X_FI)
    assert CF[1, 1] == pytest.approx((L**3 / 3 + d * L**2 + d**2 * L) / (E * I))


def test_cable_compliance_is_a_series_joint_compliance():
    """C_s from joint (cable) compliances c equals replacing C_θ by C_θ + diag(c) (eq. 3.18–3.20)."""
    g = jpl_rivet_grasp(kind="point", preload=0.0, compliance=False, coupled=False)
    c = {"f1_j1": 3.1e-2, "f1_j2": 2e-2, "f1_j3": 1e-2}
    contacts = [s.contact for s in g.contacts]
    contacts[0] = pg.Contact(finger="f1", kind="point", point=contacts[0].point, normal=contacts[0].normal,
                             tangent=contacts[0].tangent, structural_compliance=pg.StructuralCompliance(joints=c))
    contacts[1] = pg.Contact(finger="thumb", kind="point", point=contacts[1].point, normal=contacts[1].normal,
                             tangent=contacts[1].tangent, structural_compliance=np.eye(6) * 1e-9)
    Kb = pg.grasp_stiffness(pg.Grasp(g.hand, None, g.object_pose, contacts, g.joint_stiffness)).K_b
    C_theta = np.linalg.inv(g.joint_stiffness) + np.diag(list(c.values()) + [0, 0, 0])
    contacts[0] = pg.Contact(finger="f1", kind="point", point=contacts[0].point, normal=contacts[0].normal,
                             tangent=contacts[0].tangent)
    ref = pg.grasp_stiffness(pg.Grasp(g.hand, None, g.object_pose, contacts, np.linalg.inv(C_theta))).K_b
    assert Kb == pytest.approx(ref, rel=1e-7, abs=1e-9 * np.abs(ref).max())


def test_component_model_link_and_tip():
    h = pg.Hand.load("jpl")
    Cl = pg.beam_compliance(0.05, 7e10, 2e-5, 3e-11)
    sc = pg.StructuralCompliance(links=[("f1_link2", Cl)], tip=[1e-4] * 3 + [1e-2] * 3)
    g = pg.Grasp(h, None, None, [pg.Contact(finger="f1", kind="complete", point=[0, -0.015, 0.1], normal=[0, 1, 0],
                                            tangent=[0, 0, 1], structural_compliance=sc)], np.eye(3))
    Cs = g.contacts[0].structural_compliance
    X_FI = g.contacts[0].X_OP.inverse() * h.kinematics(None).data.oMf[h.model.getFrameId("f1_link2")]
    assert Cs == pytest.approx(pg.transform_compliance(Cl, X_FI) + np.diag([1e-4] * 3 + [1e-2] * 3))
    assert np.all(np.linalg.eigvalsh(Cs) > 0)
    with pytest.raises(pg.InvalidGraspError, match="does not move this contact"):
        pg.Grasp(h, None, None, [pg.Contact(finger="f1", kind="point", normal=[0, 1, 0],
                                            structural_compliance=pg.StructuralCompliance(joints={"thumb_j1": 1.0}))],
                 np.eye(3))


def test_jacobian_condition_grows_near_a_singular_finger():
    import math
    from grasps import hand
    h = hand("five_bar")
    conds = []
    for t2 in (70.0, 85.0, 95.0):  # toward the line of singular configurations of the A.8 work space (θ2 ≈ 95°)
        q = {"left_theta1": math.radians(100.0), "left_theta2": math.radians(t2)}
        g = pg.Grasp(h, q, None, [pg.Contact(finger="left", kind="point", normal=[0, 1])], np.eye(2))
        conds.append(g.jacobian_condition["finger 'left'"])
    assert all(np.isfinite(conds)) and conds[0] < conds[1] < conds[2]
