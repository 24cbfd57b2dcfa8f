"""Regressions from an independent review of the hostile-input contract (issue 13): each case returned NaN, inf,
a wrong number with a success status, or a plain Python error before it was fixed."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from grasps import hand, jpl_rivet_grasp

import pingrasp as pg

ROOT = Path(__file__).resolve().parents[1]
L_PATH = [[0, 0.040], [0, 0], [0.02, 0]]          # Ex. 5.3's frame path (m)


def _quiet(fn):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        return fn()


def test_slide_refuses_a_stiffness_whose_deflection_is_below_rounding():
    """K = 1e18 N/m: the deflection μ f_n / k = 1e-18 m is lost in r_e − r (0.04 m); the run returned r = NaN with
    status 'ok'. Below 1e-10 of the path's size it is an error naming the largest usable stiffness."""
    with pytest.raises(pg.InvalidGraspError, match="stiffness too high.*below 2.81e\\+11"):
        pg.slide(1e18 * np.eye(2), L_PATH, 2.5, 0.45)
    tr = pg.slide(1e11 * np.eye(2), L_PATH, 2.5, 0.45)                # stiff but resolvable: finite, follows r_e
    assert np.isfinite(tr.r).all() and np.abs(tr.r[-1] - L_PATH[-1]).max() < 1e-9


@pytest.mark.parametrize("scale", [1.0, 1e-50, 1e-99, 1e50])
def test_max_load_does_not_depend_on_the_scale_of_the_direction(scale):
    """t·|d| is the limit load whatever |d| (1e-200 gave a limit 24 % off, 5e-324 'no limit')."""
    g = _quiet(lambda: pg.load_grasp(ROOT / "examples" / "jpl_rivet.yaml"))
    ref = _quiet(lambda: pg.max_load(g, [1.0, 0.3, 0, 0, 0, 0], model="ellipse"))
    r = _quiet(lambda: pg.max_load(g, [scale, 0.3 * scale, 0, 0, 0, 0], model="ellipse"))
    assert r.magnitude * scale == pytest.approx(ref.magnitude, rel=1e-12) and r.contact == ref.contact
    D = np.array([[scale, 0.3 * scale, 0, 0, 0, 0], [1.0, 0.3, 0, 0, 0, 0]])
    s = _quiet(lambda: pg.safe_region(g, D, model="ellipse"))
    assert s.magnitude[0] * scale == pytest.approx(s.magnitude[1], rel=1e-12)


@pytest.mark.parametrize("d", [[1e-200, 0, 0, 0, 0, 0], [5e-324, 0, 0, 0, 0, 0]])
def test_max_load_refuses_directions_below_the_smallest_positive_number(d):
    g = _quiet(lambda: pg.load_grasp(ROOT / "examples" / "jpl_rivet.yaml"))
    with pytest.raises(pg.InvalidGraspError, match="sensible scale"):
        _quiet(lambda: pg.max_load(g, d))


def test_synthesize_refuses_all_zero_weights():
    """All-zero weights made every K_θ an 'exact' fit (status exact, K_e 1.8e5 away from the target)."""
    g = jpl_rivet_grasp()
    K_d = 3 * _quiet(lambda: pg.grasp_stiffness(g)).K_e
    with pytest.raises(pg.InvalidGraspError, match="weights are all zero"):
        pg.synthesize(g, K_d, weights=np.zeros((6, 6)))


def test_a_synthesis_cut_short_by_its_time_limit_says_so():
    g = jpl_rivet_grasp()
    K_d = 3 * _quiet(lambda: pg.grasp_stiffness(g)).K_e
    r = _quiet(lambda: pg.synthesize(g, K_d, time_limit=1e-9))
    assert r.status == "closest" and r.message.startswith("stopped by time_limit")
    full = _quiet(lambda: pg.synthesize(g, K_d))
    assert "time_limit" not in full.message


URDF = """<robot name="r"><link name="base"/><link name="tip"/>
<joint name="j1" type="revolute"><parent link="base"/><child link="tip"/><origin xyz="{xyz}" rpy="{rpy}"/>
<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


@pytest.mark.parametrize("xyz, rpy, match", [("0 0 1e300", "0 0 0", "limited to"), ("0 0 nan", "0 0 0", "finite"),
                                             ("0 0", "0 0 0", "three numbers"), ("0 0 1", "0 1e200 0", "limited")])
def test_urdf_joint_origins_are_bounded(tmp_path, xyz, rpy, match):
    """An origin 1e300 m away gave K_e entries of inf without an error."""
    path = tmp_path / "r.urdf"
    path.write_text(URDF.format(xyz=xyz, rpy=rpy))
    with pytest.raises(pg.URDFError, match=match):
        pg.Hand.from_urdf(path, fingertips={"f": "tip"})


def _jpl_contact(**kw):
    base = dict(finger="f1", kind="point", point=[0, -0.015, 0.1], normal=[0, 1, 0], force=[0, 0, 1],
                structural_compliance=1e-4 * np.eye(6))
    return pg.Contact(**{**base, **kw})


@pytest.mark.parametrize("field, value", [("normal", [0, 1e200, 0]), ("point", [0, 1e150, 0.1]),
                                          ("force", [0, 0, 1e200]), ("tangent", [1e200, 0, 0]),
                                          ("structural_compliance", 1e200 * np.eye(6))])
def test_contact_vectors_are_bounded_like_grasp_files(field, value):
    """A normal of 1e200 gave K_e[1, 1] = 0 (overflow in the normalisation) where [0, 1, 0] gives 5641."""
    with pytest.raises(pg.InvalidGraspError, match="limited to"):
        pg.Grasp(hand("jpl"), None, np.eye(4), [_jpl_contact(**{field: value})], joint_stiffness=np.eye(3))


@pytest.mark.parametrize("mu", ["0.7", True, [0.7], 1j])
def test_contact_friction_must_be_a_real_number(mu):
    """mu='0.7' was accepted by Contact and failed in Grasp with a TypeError; mu=True stayed True."""
    with pytest.raises(pg.InvalidGraspError, match="contact mu must be a real number"):
        _jpl_contact(mu=mu)
    assert type(_jpl_contact(mu=np.float32(0.5)).mu) is float


def test_exact_limit_surfaces_bound_the_number_of_loads():
    ls = pg.limit_surface("exact", 0.5, 1.0, radius=0.01)
    with pytest.raises(pg.InvalidGraspError, match="at most 1,000,000"):
        ls.gauge(np.ones((1_000_001, 3)))


def test_grasp_contacts_can_be_reused_to_build_grasps():
    g = jpl_rivet_grasp(kind="soft", preload=1.0)
    q = g.hand.values_from_configuration(g.q)[g.hand.actuated_v]
    g2 = _quiet(lambda: pg.Grasp(g.hand, q, g.object_pose, g.contacts, g.joint_stiffness))
    assert [s.contact for s in g2.contacts] == [s.contact for s in g.contacts]
    assert np.allclose(_quiet(lambda: pg.grasp_stiffness(g2)).K_e, _quiet(lambda: pg.grasp_stiffness(g)).K_e,
                       rtol=1e-12, atol=1e-9)


def test_the_shipped_slide_example_runs_without_warnings():
    code = ("import sys, warnings; from pingrasp.errors import GraspWarning; from pingrasp.cli import main; "
            "warnings.simplefilter('error', GraspWarning); sys.exit(main(sys.argv[1:]))")
    out = subprocess.run([sys.executable, "-c", code, "slide",
                          str(ROOT / "examples" / "slides" / "ex5_3.yaml"), "--json"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert '"slip"' in out.stdout and out.stderr == ""


# ---------------------------------------------------------------------------------------------
# the sliding APIs of issue 10 items 3 and 5 (a second review)
# ---------------------------------------------------------------------------------------------

def _jpl_finger_on_plane():
    h = pg.Hand.load("jpl")
    th0 = np.array([0.0, 0.2, 0.9])
    tip = pg.sliding.finger.FingerKinematics(h, "f1")(th0)[0]
    return h, th0, pg.sliding.Plane([0, 0, tip[2]], [0, 0, -1])


def test_slide_finger_ends_within_its_budget():
    """μ = 1e-12 ran for minutes: the run now stops at max_evaluations with status 'failed' and a warning."""
    h, th0, plane = _jpl_finger_on_plane()
    refs = th0 + np.outer(np.linspace(0, 1, 5), [0.12, 0, 0])
    with pytest.warns(pg.GraspWarning, match="budget"):
        r = pg.slide_finger(h, "f1", refs, plane, 1e-12, joint_stiffness=[10, 5.65, 3.66], preload=1.0,
                            max_evaluations=2000)
    assert r.status == "failed" and "stopped after 2000 evaluations" in r.message
    assert np.isnan(r.x[-1]).all() and np.isfinite(r.x[0]).all()
    with pytest.raises(pg.InvalidGraspError, match="tol"):
        pg.slide_finger(h, "f1", refs, plane, 0.5, joint_stiffness=[10, 5.65, 3.66], preload=1.0, tol=1e6)


def test_slide_on_surface_reports_loads_outside_the_friction_surface():
    """μ = 1e-12 on a sphere reported α up to 7e6 with status 'ok'."""
    R = 0.05
    a = np.radians(np.linspace(0, 30, 7))
    ref = (R - 0.002) * np.stack([np.sin(a), 0 * a, np.cos(a)], 1)
    with pytest.warns(pg.GraspWarning, match="outside the friction surface"):
        tr = pg.slide_on_surface(200 * np.eye(3), ref, pg.Sphere([0, 0, 0], R), 1e-12)
    assert tr.status == "failed"
    ok = pg.slide_on_surface(200 * np.eye(3), ref, pg.Sphere([0, 0, 0], R), 0.5)
    assert ok.status == "ok" and np.nanmax(ok.alpha) <= 1 + 1e-6
    with pytest.raises(pg.InvalidGraspError, match="tol"):
        pg.slide_on_surface(200 * np.eye(3), ref, pg.Sphere([0, 0, 0], R), 0.5, tol=1e6)


def test_grasp_sliding_long_paths_and_argument_types():
    """A path of more than 10⁴ samples that only sticks failed on a 10⁴-step cap; an empty path raised IndexError, held=3 a
    TypeError; a dict for held and a boolean load were taken silently."""
    from pingrasp.friction.examples import example_4_1
    g = example_4_1()
    r = pg.grasp_sliding(g, np.zeros((10_500, 6)), mu=1.0, model="cone")
    assert r.status == "ok" and np.isfinite(r.dx_b).all()
    path = np.outer([0, 3.0], [-1, -1, 0, 0, 0, 0])
    for kw, match in ((dict(load=np.zeros((0, 6))), "N ≥ 1"), (dict(load=path, held=3), "held must be a list"),
                      (dict(load=path, held={"x": 1}), "held must be a list"),
                      (dict(load=np.ones((2, 6), bool)), "boolean")):
        with pytest.raises(pg.InvalidGraspError, match=match):
            pg.grasp_sliding(g, mu=1.0, model="cone", **kw)
