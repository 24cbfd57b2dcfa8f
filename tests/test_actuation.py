"""Actuation coupling (pingrasp/actuation.py, docs/actuation.md): the soft-synergy equivalence
C_θ = S C_z Sᵀ + C_0 verified by minimising the actuation potential numerically, K_e of synergy grasps against
the oracle, rigid couplings (transmissions, C_0 = 0) against the oracle with the coupling as linear constraints,
URDF transmissions (TIAGo's Hey5, ROS differential and four-bar maps against ROS's inverse maps), the unused-
transmission warnings, synthesis over the actuators."""

import types
import warnings

import numpy as np
import pytest
from scipy.optimize import minimize

import pingrasp as pg
from oracle import oracle_stiffness
from pingrasp.actuation import ActuatedGrasp, Actuation, synthesize_actuators
from pingrasp.hand.registry import erd_share
from pingrasp.hand.transmissions import Transmission

S_RC = pg.analysis.scaling_matrix(0.05)


def _rel(K, K_ref):
    return np.abs(S_RC @ (K - K_ref) @ S_RC).max() / np.abs(S_RC @ K_ref @ S_RC).max()


def _spd(rng, n, scale=1.0):
    A = rng.normal(size=(n, n))
    return scale * (A @ A.T / n + 0.5 * np.eye(n))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_series_spring_identity_by_numerical_minimisation(seed):
    """min_z ½(z−z_r)ᵀK_z(z−z_r) + ½(θ−θ₀−S(z−z₀))ᵀK_0(θ−θ₀−S(z−z₀)) = ½ eᵀ(S C_z Sᵀ + C_0)⁻¹e, e = θ − θ_r,
    θ_r = θ₀ + S(z_r − z₀) (docs/actuation.md eq. 2.3), by a general-purpose minimiser (no linear algebra of the
    formula)."""
    rng = np.random.default_rng(seed)
    n, nz = 6, 2
    S = rng.normal(size=(n, nz))
    K_z, K_0 = _spd(rng, nz, 3.0), _spd(rng, n, 5.0)
    z_r, z0, th0 = rng.normal(size=nz), rng.normal(size=nz), rng.normal(size=n)
    act = Actuation(tuple(f"j{k}" for k in range(n)), ("a", "b"), S, K_z, np.linalg.inv(K_0))
    K_eq = act.joint_stiffness(act.joint_names)
    for _ in range(3):
        th = rng.normal(size=n)

        def U(z):
            e0, e1 = z - z_r, th - th0 - S @ (z - z0)
            return 0.5 * e0 @ K_z @ e0 + 0.5 * e1 @ K_0 @ e1

        best = minimize(U, np.zeros(nz), method="BFGS", options={"gtol": 1e-12}).fun
        e = th - th0 - S @ (z_r - z0)
        assert best == pytest.approx(0.5 * e @ K_eq @ e, rel=1e-9)


def test_compliance_of_a_subset_is_the_block():
    """Joints off the contacts' chains are free: the grasp sees the block of C_θ (min over the free joints of
    ½ θᵀ C_θ⁻¹ θ is the Schur complement = the inverse of the compliance block)."""
    rng = np.random.default_rng(7)
    n = 5
    act = Actuation(tuple("abcde"), ("s1", "s2"), rng.normal(size=(n, 2)), _spd(rng, 2), _spd(rng, n, 0.1))
    K_full = act.joint_stiffness(act.joint_names)
    keep, free = [0, 2, 3], [1, 4]
    schur = K_full[np.ix_(keep, keep)] - K_full[np.ix_(keep, free)] @ np.linalg.solve(
        K_full[np.ix_(free, free)], K_full[np.ix_(free, keep)])
    assert np.allclose(act.joint_stiffness(("a", "c", "d")), schur, rtol=1e-10)


@pytest.fixture(scope="module")
def jpl_grasp():
    hand = pg.Hand.load("jpl")
    q = {n: 0.4 * (k % 3 != 0) + 0.05 * k for k, n in enumerate(hand.actuated_joint_names)}
    return pg.fingertip_grasp(hand, q, kind="point", mu=0.7, grip=3.0, structural_compliance=np.full(6, 2e-4))


def _synergy(hand, seed, n_syn=3, c0=0.2):
    rng = np.random.default_rng(seed)
    S = rng.normal(size=(len(hand.actuated_joint_names), n_syn))
    return Actuation.synergies(hand, S, _spd(rng, n_syn, 4.0), joint_compliance=c0 * rng.uniform(0.5, 1.5, 9))


@pytest.mark.parametrize("seed", [11, 12])
def test_soft_synergy_stiffness_matches_the_oracle(jpl_grasp, seed):
    act = _synergy(jpl_grasp.hand, seed)
    ag = ActuatedGrasp(jpl_grasp, act)
    K_e = pg.grasp_stiffness(ag).K_e
    eq = jpl_grasp.with_joint_stiffness(act.joint_stiffness(jpl_grasp.joint_names))
    assert _rel(K_e, pg.grasp_stiffness(eq).K_e) < 1e-10        # two code paths: (z, y) coordinates and K_θ
    assert _rel(K_e, oracle_stiffness(eq)) < 1e-6               # the potential minimised over the joints
    assert np.allclose(ag.equivalent_joint_compliance(), act.compliance(jpl_grasp.joint_names), rtol=1e-12)
    assert np.abs(pg.grasp_stiffness(ag).K_J).max() > 0


def test_rigid_synergies_are_the_limit_of_soft_ones(jpl_grasp):
    """C_0 → 0: K_e(C_0 = εI) → K_e(C_0 = 0), the error shrinking like ε (3 synergies for 9 joints: C_θ singular)."""
    rng = np.random.default_rng(5)
    S, K_z = rng.normal(size=(9, 3)), _spd(rng, 3, 4.0)
    rigid = ActuatedGrasp(jpl_grasp, Actuation.synergies(jpl_grasp.hand, S, K_z))
    assert len(rigid.joint_names) == 3
    with pytest.raises(pg.InvalidGraspError, match="rigidly"):
        rigid.actuation.joint_stiffness(jpl_grasp.joint_names)
    K0 = pg.grasp_stiffness(rigid).K_e
    errs = []
    for eps in (1e-4, 1e-5):
        soft = Actuation.synergies(jpl_grasp.hand, S, K_z, joint_compliance=eps)
        errs.append(_rel(pg.grasp_stiffness(jpl_grasp.with_joint_stiffness(
            soft.joint_stiffness(jpl_grasp.joint_names))).K_e, K0))
    assert errs[1] < 1e-3 and 5 < errs[0] / errs[1] < 20


ERD = erd_share()
needs_erd = pytest.mark.skipif(ERD is None, reason="example-robot-data is not installed")


@pytest.fixture(scope="module")
def hey5():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.URDFWarning)
        return pg.Hand.load("tiago_hand")


@needs_erd
def test_hey5_transmissions(hey5):
    act = Actuation.from_transmissions(hey5, {"hand_thumb_motor": 1.0, "hand_index_motor": 2.0,
                                              "hand_mrl_motor": 3.0})
    assert act.actuator_names == ("hand_thumb_motor", "hand_index_motor", "hand_mrl_motor")
    assert act.source == "transmissions" and act.S.shape == (36, 3)
    row = dict(zip(act.joint_names, act.S))
    # tiago.urdf: SimpleTransmission (q = z / 1) for the motor joints, Hey5Reducer (q = n z) for the fingers
    assert np.allclose(row["hand_thumb_joint"], [1, 0, 0])
    assert np.allclose(row["hand_thumb_abd_joint"], [0.654498469498, 0, 0])
    assert np.allclose(row["hand_index_flex_1_joint"], [0, 0.102888610798, 0])
    assert np.allclose(row["hand_middle_flex_1_joint"], [0, 0, 0.0679245283019])
    assert np.all((act.S != 0).sum(axis=1) == 1)                   # every joint has one motor


def _as_constraints(ag):
    """A duck-typed grasp for the oracle: each actuator's joints as mimic constraints on one leader joint (valid
    when every joint has one actuator), the leader sprung with K_z in leader units (θ_L = s_L z)."""
    base, act = ag.base, ag.actuation
    hand = base.hand
    S = act.S[act.rows(base.joint_names)]
    used = [a for a in range(S.shape[1]) if np.any(S[:, a])]
    leaders, extra = [], []
    for a in used:
        js = [k for k in range(len(base.joint_names)) if S[k, a] != 0]
        lead = js[0]
        leaders.append((a, lead))
        for k in js[1:]:
            extra.append((hand.idx_v(base.joint_names[k]), hand.idx_v(base.joint_names[lead]), S[k, a] / S[lead, a]))
    D = np.diag([1.0 / S[lead, a] for a, lead in leaders])
    # actuators that move no contact are free: the used ones see the inverse of their block of C_z = K_z⁻¹
    C_z = np.linalg.inv(act.actuator_stiffness)
    K_lead = D @ np.linalg.inv(C_z[np.ix_(used, used)]) @ D
    fake_hand = types.SimpleNamespace(model=hand.model, loops=(), mimic_couplings=hand.mimic_couplings + tuple(extra))
    return types.SimpleNamespace(hand=fake_hand, q=base.q, object_pose=base.object_pose, contacts=base.contacts,
                                 joint_stiffness=K_lead, planar=False,
                                 joint_indices_v=[hand.idx_v(base.joint_names[lead]) for _, lead in leaders])


@needs_erd
def test_rigid_transmission_stiffness_matches_the_oracle(hey5):
    """The Hey5 through its transmissions (3 motors for 33 finger joints, rigid), a thumb–index pinch on pads."""
    rng = np.random.default_rng(3)
    K_z = _spd(rng, 3, 0.5)
    act = Actuation.from_transmissions(hey5, K_z)
    q = pg.mid_configuration(hey5)
    g = pg.fingertip_grasp(hey5, q, ["thumb", "index"], kind="point", mu=0.5, grip=2.0,
                           structural_compliance=np.full(6, 1e-4))
    ag = ActuatedGrasp(g, act)
    assert ag.joint_names == act.actuator_names and len(g.joint_names) == 12
    assert ag.contacts[0].joint_names == ("hand_thumb_motor",)
    K_e = pg.grasp_stiffness(ag).K_e
    assert _rel(K_e, oracle_stiffness(_as_constraints(ag))) < 1e-6
    # the same hand with independent joint servos is another hand
    assert _rel(pg.grasp_stiffness(g).K_e, K_e) > 0.1


def test_differential_and_four_bar_invert_ros_joint_to_actuator_maps():
    """Our ∂q/∂z against ROS transmission_interface's jointToActuatorPosition maps (stated separately there)."""
    na, nj = (2.0, -3.0), (0.5, 4.0)
    diff = Transmission("d", "transmission_interface/DifferentialTransmission", ("j1", "j2"), nj, (0, 0),
                        ("a1", "a2"), na).ratios()
    four = Transmission("f", "transmission_interface/FourBarLinkageTransmission", ("j1", "j2"), nj, (0, 0),
                        ("a1", "a2"), na).ratios()
    to_matrix = lambda r: np.array([[r.get((j, a), 0.0) for a in ("a1", "a2")] for j in ("j1", "j2")])  # noqa: E731
    # x_a1 = n_a1 (n_j1 x_j1 + n_j2 x_j2), x_a2 = n_a2 (n_j1 x_j1 − n_j2 x_j2)
    A_diff = np.array([[na[0] * nj[0], na[0] * nj[1]], [na[1] * nj[0], -na[1] * nj[1]]])
    # x_a1 = n_j1 n_a1 x_j1, x_a2 = n_a2 (x_j1 + n_j2 x_j2)
    A_four = np.array([[nj[0] * na[0], 0.0], [na[1], na[1] * nj[1]]])
    assert np.allclose(A_diff @ to_matrix(diff), np.eye(2)) and np.allclose(A_four @ to_matrix(four), np.eye(2))
    simple = Transmission("s", "transmission_interface/SimpleTransmission", ("j",), (1.0,), (0.0,), ("m",), (50.0,))
    assert simple.ratios() == {("j", "m"): 0.02}
    assert Transmission("p", "PR2GripperTransmission", ("j",), (1.0,), (0.0,), ("m",), (1.0,)).ratios() is None


_TRANS = ('<transmission name="{name}"><type>{type}</type>{joints}{acts}</transmission>')


def _two_finger_urdf(tmp_path, transmissions):
    links = ["palm", "a1", "a2", "b1", "b2"]
    body = "".join(f'<link name="{n}"/>' for n in links)
    for j, p, c, xyz in (("a1", "palm", "a1", "0 0.03 0.05"), ("a2", "a1", "a2", "0.04 0 0"),
                         ("b1", "palm", "b1", "0 -0.03 0.05"), ("b2", "b1", "b2", "0.04 0 0")):
        body += (f'<joint name="{j}" type="revolute"><parent link="{p}"/><child link="{c}"/><origin xyz="{xyz}"/>'
                 '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
    path = tmp_path / "two.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="two">{body}{transmissions}</robot>')
    return path


def _tr(name, ttype, joints, actuators):
    js = "".join(f'<joint name="{j}"><role>joint{k + 1}</role><mechanicalReduction>{r}</mechanicalReduction></joint>'
                 for k, (j, r) in enumerate(joints))
    acs = "".join(f'<actuator name="{a}"><role>actuator{k + 1}</role><mechanicalReduction>{r}</mechanicalReduction>'
                  '</actuator>' for k, (a, r) in enumerate(actuators))
    return _TRANS.format(name=name, type=ttype, joints=js, acts=acs)


def test_unused_transmissions_warn(tmp_path):
    tips = {"a": "a2", "b": "b2"}
    simple = "".join(_tr(f"t{j}", "transmission_interface/SimpleTransmission", [(j, 1)], [(f"m{j}", 10)])
                     for j in ("a1", "a2", "b1", "b2"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.errors.URDFWarning)
        h = pg.Hand.from_urdf(_two_finger_urdf(tmp_path, simple), fingertips=tips)     # no coupling: no warning
    act = Actuation.from_transmissions(h, 1.0)
    assert np.allclose(act.S, 0.1 * np.eye(4))
    diff = _tr("d", "transmission_interface/DifferentialTransmission", [("a1", 1), ("a2", 1)], [("m1", 1), ("m2", 1)])
    with pytest.warns(pg.errors.URDFWarning, match="couple the joints to 2 actuators"):
        h2 = pg.Hand.from_urdf(_two_finger_urdf(tmp_path, diff), fingertips=tips)
    act2 = Actuation.from_transmissions(h2, 1.0)
    assert act2.actuator_names == ("m1", "m2", "b1", "b2")        # b1, b2 keep actuators of their own
    assert np.allclose(act2.S[:2, :2], [[0.5, 0.5], [0.5, -0.5]])
    odd = _tr("x", "acme/Tendon", [("a1", 1), ("a2", 1)], [("m", 1)])
    with pytest.warns(pg.errors.URDFWarning, match="couple"):
        h3 = pg.Hand.from_urdf(_two_finger_urdf(tmp_path, odd), fingertips=tips)
    with pytest.warns(pg.errors.URDFWarning, match="'acme/Tendon' is not used"):
        act3 = Actuation.from_transmissions(h3, 1.0)
    assert np.allclose(act3.S, np.eye(4))
    ghost = _tr("g", "transmission_interface/SimpleTransmission", [("nope", 1)], [("m", 1)])
    with pytest.warns(pg.errors.URDFWarning, match="does not have \\(nope\\)"):
        pg.Hand.from_urdf(_two_finger_urdf(tmp_path, ghost), fingertips=tips)
    bad = _tr("b", "transmission_interface/SimpleTransmission", [("a1", 1)], [("m", 0)])
    with pytest.raises(pg.URDFError, match="non-zero"):
        pg.Hand.from_urdf(_two_finger_urdf(tmp_path, bad), fingertips=tips)


@needs_erd
def test_pr2_gripper_transmission_is_covered_by_its_mimic_joints():
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.errors.URDFWarning)
        pg.Hand.load("pr2_right_gripper")


def test_synthesis_over_the_actuators(jpl_grasp):
    """A K_e made by some K_z* (rigid synergies: no joint-space K_θ exists) is reproduced by synthesising K_z."""
    rng = np.random.default_rng(9)
    S = rng.normal(size=(9, 4))
    ag = ActuatedGrasp(jpl_grasp, Actuation.synergies(jpl_grasp.hand, S, np.eye(4)))
    K_target = pg.grasp_stiffness(ag.with_actuator_stiffness(_spd(rng, 4, 3.0))).K_e
    r = synthesize_actuators(ag, K_target, coupling="full")
    assert r.status == "exact", r.message
    K_got = pg.grasp_stiffness(ag.with_joint_stiffness(r.K_theta)).K_e
    assert np.linalg.norm(K_got - K_target) < 1e-6 * np.linalg.norm(K_target)
    soft = ActuatedGrasp(jpl_grasp, Actuation.synergies(jpl_grasp.hand, S, np.eye(4), joint_compliance=0.05))
    K_t2 = pg.grasp_stiffness(soft.with_actuator_stiffness(np.diag([2.0, 3.0, 4.0, 5.0]))).K_e
    r2 = synthesize_actuators(soft, K_t2, coupling="none")
    assert np.allclose(np.diag(r2.K_theta)[4:], 20.0)            # the joint springs are held
    assert r2.status == "exact", r2.message


def test_variation_along_an_actuator_is_that_of_the_joints_it_moves(jpl_grasp):
    """stiffness_variation on an ActuatedGrasp (dz) equals it on the equivalent joint-space grasp (dθ = S dz)."""
    act = _synergy(jpl_grasp.hand, 8)
    ag = ActuatedGrasp(jpl_grasp, act)
    eq = jpl_grasp.with_joint_stiffness(act.joint_stiffness(jpl_grasp.joint_names))
    dz = np.zeros(len(ag.joint_names))
    dz[:3] = [1e-3, -2e-3, 0.5e-3]
    v_ag, v_eq = pg.stiffness_variation(ag, dz), pg.stiffness_variation(eq, ag.coordinate_map @ dz)
    for name in ("dK_b", "dK_e"):
        a, b = getattr(v_ag, name), getattr(v_eq, name)
        assert np.abs(a - b).max() < 1e-6 * np.abs(b).max(), name


def test_actuation_fingertip_grasp_and_errors(jpl_grasp):
    hand = jpl_grasp.hand
    act = _synergy(hand, 4)
    g = pg.fingertip_grasp(hand, jpl_grasp.joint_values, kind="point", grip=1.0, joint_stiffness=act)
    assert np.allclose(g.joint_stiffness, act.joint_stiffness(g.joint_names))
    with pytest.raises(pg.InvalidGraspError, match="S must be 9"):
        Actuation.synergies(hand, np.ones((3, 2)), 1.0)
    with pytest.raises(pg.InvalidGraspError, match="positive definite"):
        Actuation.synergies(hand, np.ones((9, 2)), [1.0, -1.0])
    with pytest.raises(pg.InvalidGraspError, match="actuated joints"):
        Actuation.synergies(hand, np.ones((1, 1)), 1.0, joints=["nope"])
    with pytest.raises(pg.InvalidGraspError, match="does not drive joints"):
        ActuatedGrasp(jpl_grasp, Actuation.synergies(hand, np.ones((3, 1)), 1.0, joints=hand.joint_names("f1")))
    ag = ActuatedGrasp(jpl_grasp, act)
    with pytest.raises(pg.InvalidGraspError, match="already an ActuatedGrasp"):
        ActuatedGrasp(ag, act)
    with pytest.raises(pg.InvalidGraspError, match="not joints"):
        pg.nominal_configuration(ag, [np.zeros(3)] * 3)
    with pytest.raises(pg.InvalidGraspError, match="one spring per joint"):
        synthesize_actuators(ActuatedGrasp(jpl_grasp, Actuation.synergies(
            hand, np.ones((9, 1)), 1.0, joint_compliance=0.1 * np.ones((9, 9)) + 0.1 * np.eye(9))), np.eye(6))
    assert "ActuatedGrasp" in repr(ag) and ag.actuation is act and ag.base is jpl_grasp
