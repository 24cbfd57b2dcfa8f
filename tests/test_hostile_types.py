"""Wrong exception types (issue 13, class 6): every misuse of a public function is a PingraspError naming the
argument, never a RecursionError, OverflowError, ZeroDivisionError, TypeError or a numpy/Pinocchio error."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import pingrasp as pg
from grasps import five_bar_grasp, hand, jpl_rivet_grasp
from test_hostile_support import ROOT, outcome

FIVE = (ROOT / "examples" / "five_bar.yaml").read_text()
BIG = 10 ** 400


def _file(tmp_path, text, name="g.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


# --------------------------------------------------------------------------------------------
# the three file cases
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("depth, match", [(60, "refused: it nests deeper than 50 levels"),
                                          (100_000, "nesting depth")])
def test_deeply_nested_yaml(tmp_path, depth, match):
    """RecursionError before."""
    p = _file(tmp_path, "hand: " + "[" * depth + "]" * depth + "\n")
    with pytest.raises(pg.GraspFileError, match=match):
        pg.load_grasp(p)


def test_a_400_digit_integer_is_named_at_its_field(tmp_path):
    """OverflowError before."""
    p = _file(tmp_path, FIVE.replace("diag: [1.43, 1.51, 1.43, 1.51]", f"diag: [{'9' * 400}, 1.51, 1.43, 1.51]"))
    with pytest.raises(pg.GraspFileError, match=r"joint_stiffness.diag\[0\]: must be a finite number, got an integer "
                                                r"of 400 digits"):
        pg.load_grasp(p)


def test_a_beam_with_poisson_minus_one(tmp_path):
    """ZeroDivisionError before (G = E / (2 (1 + ν)))."""
    p = _file(tmp_path, """hand: jpl
contacts:
  - finger: f1
    kind: point
    normal: [0, 1, 0]
    structural_compliance:
      links: [{frame: f1_link2, beam: {length: 0.05, E: 7.0e+10, area: 2.0e-5, I: 3.0e-11, poisson: -1}}]
joint_stiffness: {diag: [10, 5.65, 3.66]}
""")
    with pytest.raises(pg.GraspFileError, match=r"contacts\[0\].structural_compliance.links\[0\].beam: beam poisson "
                                                r"ratio must lie in \(-1, 0.5\], got -1"):
        pg.load_grasp(p)
    with pytest.raises(pg.InvalidGraspError, match="poisson"):
        pg.beam_compliance(0.05, 7e10, 2e-5, 3e-11, poisson=-1)


def test_complex_input_is_refused_not_cast():
    """numpy casts complex to real with only a ComplexWarning."""
    for fn in (lambda: pg.analyze(np.eye(6) * (1 + 1j)), lambda: pg.scaled(np.eye(3) + 0j, 0.1),
               lambda: pg.stiffness_variation(five_bar_grasp(), np.zeros(4) + 1e-3j),
               lambda: pg.limit_surface("ellipse", 0.5, 1.0, m_max=0.01).gauge(np.array([0.1, 0, 0]) + 0j),
               lambda: hand("jpl").configuration(np.zeros(9) + 1j)):
        with pytest.raises(pg.InvalidGraspError, match="complex|real"):
            fn()


# --------------------------------------------------------------------------------------------
# API misuse, function by function (each raised a plain Python, numpy or Pinocchio error before)
# --------------------------------------------------------------------------------------------

def _ex43():
    from pingrasp.friction.examples import example_4_3
    return example_4_3()


def _ls():
    return pg.limit_surface("ellipse", mu=0.5, f_n=2.0, m_max=0.01)


MISUSES = {
    "center_of_compliance(None)": lambda: pg.center_of_compliance(None),
    "center_of_compliance(5x5)": lambda: pg.center_of_compliance(np.eye(5)),
    "scaled(NaN K)": lambda: pg.scaled(np.full((6, 6), np.nan), 0.1),
    "scaled(r_c=1e-320)": lambda: pg.scaled(np.eye(6), 1e-320),
    "unscaled(r_c=10**400)": lambda: pg.unscaled(np.eye(6), BIG),
    "analyze(rtol='x')": lambda: pg.analyze(np.eye(6), rtol="x"),
    "beam_compliance(E=1e-320)": lambda: pg.beam_compliance(0.05, 1e-320, 1e-5, 1e-10),
    "beam_compliance(length=10**400)": lambda: pg.beam_compliance(BIG, 7e10, 1e-5, 1e-10),
    "transform_compliance(C, 'X')": lambda: pg.transform_compliance(np.eye(6), "X"),
    "transform_compliance(None, X)": lambda: pg.transform_compliance(None, pin.SE3.Identity()),
    "StructuralCompliance(links=3)": lambda: pg.StructuralCompliance(links=3),
    "StructuralCompliance(tip=-1 vector)": lambda: pg.StructuralCompliance(tip=-np.ones(6)),
    "nominal_configuration(steps='x')": lambda: pg.nominal_configuration(five_bar_grasp(), steps="x"),
    "nominal_configuration(bias 2.0)": lambda: pg.nominal_configuration(five_bar_grasp(), 2.0),
    "nominal_configuration(compare='no')": lambda: pg.nominal_configuration(five_bar_grasp(), compare="no"),
    "stiffness_variation(cond_warn=None)": lambda: pg.stiffness_variation(five_bar_grasp(), [1e-3] * 4, cond_warn=None),
    "stiffness_variation(third_order_step=0)": lambda: pg.stiffness_variation(five_bar_grasp(), [1e-3] * 4,
                                                                              third_order_step=0),
    "limit_surface(mu=10**400)": lambda: pg.limit_surface("ellipse", BIG, 1.0, m_max=0.01),
    "limit_surface(f_n=1e-320)": lambda: pg.limit_surface("ellipse", 0.5, 1e-320, m_max=0.01),
    "LimitSurface.gauge(1e300)": lambda: _ls().gauge([1e300, 0, 0]),
    "model_error(n=10**400)": lambda: pg.model_error(_ls(), _ls(), n=BIG),
    "slip_analysis(mu=10**400)": lambda: pg.slip_analysis(_ex43(), [0.5, 0.5, 0, 0.2, 0, 0], mu=BIG, m_max=0.5),
    "slip_analysis(f_b 1e300)": lambda: pg.slip_analysis(_ex43(), [1e300, 0, 0, 0, 0, 0], mu=0.7, m_max=0.5),
    "critical_configurations(samples=None)": lambda: pg.critical_configurations(_ex43(), samples=None, mu=0.7,
                                                                                m_max=0.5),
    "critical_configurations(rtol='x')": lambda: pg.critical_configurations(_ex43(), rtol="x", mu=0.7, m_max=0.5),
    "optimize_internal_forces(facets=nan)": lambda: pg.optimize_internal_forces(_ex43(), np.eye(6)[:2],
                                                                                facets=float("nan"), mu=0.7,
                                                                                m_max=0.5),
    "optimize_internal_forces(budget=10**400)": lambda: pg.optimize_internal_forces(_ex43(), np.eye(6)[:2],
                                                                                    budget=BIG, mu=0.7, m_max=0.5),
    "grasp_quality(facets=8.0)": lambda: pg.grasp_quality(_ex43(), model="cone", facets=8.0, mu=0.7),
    "grasp_quality(torque_scale=1e-320)": lambda: pg.grasp_quality(_ex43(), model="cone", torque_scale=1e-320, mu=0.7),
    "Hand.configuration(seed='abc')": lambda: hand("five_bar").configuration(None, seed="abc"),
    "Hand.configuration(10**400)": lambda: hand("jpl").configuration(BIG),
    "Hand.chain_joints(None)": lambda: hand("jpl").chain_joints(None),
    "Hand.frame_placement(-1)": lambda: hand("jpl").frame_placement(-1),
    "Hand.configuration_from_values(NaN)": lambda: hand("jpl").configuration_from_values(np.full(9, np.nan)),
    "Hand.values_from_configuration(None)": lambda: hand("five_bar").values_from_configuration(None),
    "find_hands(None)": lambda: pg.find_hands(None),
    "find_hands(model='x')": lambda: pg.find_hands(ROOT / "urdf" / "jpl.urdf", model="x"),
    "identify_joint_stiffness(pd_margin=1e300)": lambda: pg.identify_joint_stiffness(np.eye(2) * 2, np.eye(2),
                                                                                     pd_margin=1e300),
    "identify_joint_stiffness(pd_margin=10**400)": lambda: pg.identify_joint_stiffness(np.eye(2) * 2, np.eye(2),
                                                                                       pd_margin=BIG),
    "write_map(result='x')": lambda: pg.write_map("x", None, None),
    "Sphere(radius=None)": lambda: pg.Sphere([0, 0, 0.1], None),
    "balanced_forces(frames=None)": lambda: pg.balanced_forces(None, ["point"]),
    "balanced_forces(kinds=3)": lambda: pg.balanced_forces([pin.SE3.Identity()], 3),
    "balanced_forces(grip='x')": lambda: pg.balanced_forces([pin.SE3.Identity()], ["point"], grip="x"),
    "fingertip_grasp(fingers=3)": lambda: pg.fingertip_grasp(hand("jpl"), None, fingers=3),
    "fingertip_grasp(mu='abc')": lambda: pg.fingertip_grasp(hand("jpl"), None, mu="abc"),
    "fingertip_poses(fingers=np.array('f1'))": lambda: pg.fingertip_poses(hand("jpl"), None, np.array("f1")),
    "mid_configuration(grasp)": lambda: pg.mid_configuration(jpl_rivet_grasp()),
    "slide(f_n=10**400)": lambda: pg.slide(85.0 * np.eye(2), [[0, 0.04], [0, 0]], BIG, 0.45),
    "slide(tol=1e3)": lambda: pg.slide(85.0 * np.eye(2), [[0, 0.04], [0, 0]], 2.5, 0.45, tol=1e3),
    "plan_sphere_slide(spin=None)": lambda: pg.plan_sphere_slide([[0, 0, 0.07]], np.eye(4), 2.0, 1.0, 7e-3, spin=None),
    "plan_sphere_slide(m_max=1e-320)": lambda: pg.plan_sphere_slide([[0, 0, 0.07]], np.eye(4), 2.0, 1.0, 1e-320),
    "rbnrb_decomposition(kinds=3.0)": lambda: pg.rbnrb_decomposition([[-1.0, 0], [1.0, 0]], [[-1.0, 0, 0], [1, 0, 0]],
                                                                     kinds=3.0),
    "rbnrb_decomposition(r_c=[1, 2])": lambda: pg.rbnrb_decomposition([[-1.0, 0], [1.0, 0]], [[-1.0, 0, 0], [1, 0, 0]],
                                                                      r_c=[1, 2]),
    "minimize_g(r_c='x')": lambda: pg.minimize_g([[0, 1.0], [0, -1.0]], [[1.0, 0, 0], [-1, 0, 0]], np.zeros((2, 3)),
                                                 r_c="x"),
    "planar_sliding(surfaces=np.array(1))": lambda: pg.planar_sliding([[0, 1]], [[1.0, 0, 0]], np.array(1)),
    "Actuation(joint_names=None)": lambda: pg.Actuation(None, ("s",), np.ones((1, 1)), np.eye(1), np.eye(1)),
    "Actuation.synergies(S=1e300)": lambda: pg.Actuation.synergies(hand("jpl"), np.full((9, 1), 1e300), [1.0]),
    "render_hand(png=3)": lambda: pg.viz.render_hand(hand("five_bar"), png=3),
    "render_grasp(stiffness='x')": lambda: pg.viz.render_grasp(five_bar_grasp(), png="/tmp/x.png", stiffness="x"),
    "stiffness_map(thetas 1e300)": lambda: pg.stiffness_map(hand("five_bar"), "left", [[1e300, 0.0]], [1.0, 1.0]),
    "stiffness_map(backend=['numpy'])": lambda: pg.stiffness_map(hand("five_bar"), "left", [[1.0, 0.0]], [1.0, 1.0],
                                                                 backend=["numpy"]),
}


@pytest.mark.parametrize("name", sorted(MISUSES))
def test_api_misuse_is_a_pingrasp_error(name):
    kind, exc = outcome(MISUSES[name])
    assert kind == "error", f"{name} was accepted: {exc!r:.200}"
    assert isinstance(exc, pg.InvalidGraspError) or isinstance(exc, pg.PingraspError)
    assert len(str(exc)) < 600


# --------------------------------------------------------------------------------------------
# the core objects (contacts, kinematics, grasps, synthesis, stiffness) under the same misuse
# --------------------------------------------------------------------------------------------


def test_contact_mu_too_large_for_a_float():
    with pytest.raises(pg.InvalidGraspError):
        pg.Contact(finger="f1", mu=BIG)


def test_contact_name_must_be_a_string():
    with pytest.raises(pg.InvalidGraspError):
        pg.Grasp(hand("jpl"), None, None, [pg.Contact(finger="f1", name=["a"], normal=[0, 1, 0])], np.eye(3))


@pytest.mark.parametrize("q", [None, "abc", np.zeros(3), np.full(9, np.nan)])
def test_kinematics_checks_its_configuration(q):
    with pytest.raises(pg.InvalidGraspError):
        pg.Kinematics(hand("jpl"), q).frame_jacobian(3, pin.SE3.Identity(), pin.LOCAL)


def test_grasp_with_an_object_pose_that_overflows():
    X = np.eye(4)
    X[0, 3] = 1e308
    kind, result = outcome(lambda: pg.grasp_stiffness(
        pg.Grasp(hand("jpl"), None, X, [pg.Contact(finger="f1", kind="soft", normal=[0, 1, 0], force=[0, 0, 1, 0],
                                                   structural_compliance=np.eye(6) * 1e-3)], np.eye(3))).K_e)
    assert kind == "error"


def test_matrix_grasp_with_overflowing_entries():
    kind, _ = outcome(lambda: pg.grasp_stiffness(pg.Grasp.from_matrices(
        [np.eye(3)], [np.full((3, 3), 1e300)], ["point"], np.eye(3), forces=[[0, 1.0]])).K_e)
    assert kind == "error"


@pytest.mark.parametrize("kw", [dict(time_limit=BIG), dict(regularization=BIG), dict(pd_margin=BIG),
                                dict(pd_margin=1e300)])
def test_synthesize_scalar_arguments(kw):
    with pytest.raises(pg.InvalidGraspError):
        pg.synthesize(five_bar_grasp(), np.diag([400.0, 200.0, 0.05]), **kw)


def test_controllable_dimension_rtol():
    with pytest.raises(pg.InvalidGraspError):
        pg.controllable_dimension(five_bar_grasp(), rtol="abc")


def test_an_empty_batch_of_joint_stiffnesses():
    kind, result = outcome(lambda: pg.batch_grasp_stiffness(jpl_rivet_grasp(), np.zeros((0, 6, 6))))
    assert kind == "error" or np.shape(result)[0] == 0


@pytest.mark.parametrize("call", [lambda: pg.grasp_stiffness(jpl_rivet_grasp(), geometric="no"),
                                  lambda: pg.grasp_stiffness(jpl_rivet_grasp(), geometric=None),
                                  lambda: pg.stiffness_terms(jpl_rivet_grasp(), second_order="no"),
                                  lambda: pg.selection_matrix("soft", planar="no")])
def test_flags_must_be_booleans(call):
    with pytest.raises(pg.InvalidGraspError):
        call()


def test_integers_too_large_for_a_float_everywhere_else():
    for fn in (lambda: pg.beam_compliance(0.05, 7e10, 1e-5, 1e-10, G=BIG), lambda: pg.scaled(np.eye(3), BIG),
               lambda: pg.max_load(_ex43(), [1, 0, 0, 0, 0, 0], mu=BIG),
               lambda: hand("five_bar").configuration({"left_theta1": BIG})):
        with pytest.raises(pg.InvalidGraspError, match="digits|too large|finite"):
            fn()
    assert math.isfinite(float(pg.beam_compliance(0.05, 7e10, 1e-5, 1e-10, G=2.6e10)[3, 3]))
