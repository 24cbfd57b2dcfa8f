"""Hostile URDFs (issue 13, classes 1 and 7): malformed trees never reach Pinocchio, nonsense is refused by name,
odd files (directories, FIFOs, devices) and odd arguments give a URDFError."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import warnings

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.hand.urdf import read_urdf
from test_hostile_support import CYCLE, LIMIT, ROOT, chain, joint, link, urdf

P, A, B = link("palm"), link("a"), link("b")


# --------------------------------------------------------------------------------------------
# class 1: a kinematic cycle crashed the interpreter (SIGSEGV in urdfdom)
# --------------------------------------------------------------------------------------------

_CYCLE_SCRIPT = r"""
import json, sys, pathlib
import pingrasp as pg
from pingrasp.cli import main
urdf, yaml = sys.argv[1], sys.argv[2]
out = {}
for label, fn in (("from_urdf", lambda: pg.Hand.from_urdf(urdf)), ("grasp_file", lambda: pg.load_grasp(yaml))):
    try:
        fn()
        out[label] = "no error"
    except pg.PingraspError as exc:
        out[label] = type(exc).__name__ + ": " + str(exc)
out["map_exit"] = main(["map", "--hand", urdf, "--png", str(pathlib.Path(urdf).with_suffix(".png"))])
print(json.dumps(out))
"""


def test_a_kinematic_cycle_is_refused_everywhere_without_a_crash(tmp_path):
    """Hand.from_urdf, a grasp file and ``pingrasp map --hand FILE.urdf``, in a subprocess (a SIGSEGV would
    kill it: exit -11)."""
    path = urdf(tmp_path, CYCLE, "cycle")
    gf = tmp_path / "cycle.yaml"
    gf.write_text(f"hand: {{urdf: {path.name}}}\ncontacts: [{{finger: a}}]\njoint_stiffness: {{diag: [1, 1]}}\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", _CYCLE_SCRIPT, str(path), str(gf)], capture_output=True, text=True,
                       env=env, timeout=120)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["from_urdf"].startswith("URDFError") and "kinematic cycle" in out["from_urdf"]
    assert out["grasp_file"].startswith("GraspFileError") and "cycle.yaml" in out["grasp_file"]
    assert out["map_exit"] == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("pingrasp:")]
    assert len(lines) == 1 and "kinematic cycle" in lines[0], r.stderr


@pytest.mark.parametrize("body, match", [
    (CYCLE, "kinematic cycle through link"),
    (P + A + B + joint("j1", "palm", "a") + joint("j2", "a", "b") + joint("j3", "b", "a"), "two parent joints"),
    (P + A + B + joint("j1", "palm", "a") + joint("j2", "palm", "b") + joint("j3", "a", "b"), "two parent joints"),
    (P + A + joint("j1", "palm", "a") + joint("j2", "a", "a"), "same parent and child link 'a'"),   # vanished
    (P + joint("j1", "palm", "nope"), "child link 'nope' of joint 'j1' is not defined"),
    (P + A + '<joint name="j" type="revolute"><child link="a"/>' + LIMIT + "</joint>", "needs <parent"),
])
def test_malformed_trees_are_refused_by_the_xml_check(tmp_path, body, match):
    """read_urdf checks the tree with lxml only: these never reach urdfdom (some crashed it)."""
    with pytest.raises(pg.URDFError, match=match):
        read_urdf(urdf(tmp_path, body))


# --------------------------------------------------------------------------------------------
# class 7: silent nonsense in URDFs
# --------------------------------------------------------------------------------------------

G2 = chain(2)
LOOP = (P + link("a1") + link("a2") + link("b1") + link("tipA") + link("tipB")
        + joint("t1", "palm", "a1", origin='<origin xyz="0 0 0"/>')
        + joint("p1", "a1", "a2", origin='<origin xyz="0.1 0 0"/>')
        + joint("t2", "palm", "b1", origin='<origin xyz="0.05 0 0"/>')
        + joint("fa", "a2", "tipA", kind="fixed", axis=None, origin='<origin xyz="0.1 0 0"/>')
        + joint("p2", "b1", "tipB", origin='<origin xyz="0.1 0 0"/>') + '<pingrasp:finger name="f" tip="tipA"/>')


@pytest.mark.parametrize("body, match", [
    (G2 + '<pingrasp:default joint="lj0" value="nan"/>', "must be finite, got 'nan'"),       # all-NaN Jacobian
    (P + A + joint("j1", "palm", "a", axis="0 0 0"), "must be a non-zero 3-vector"),           # reported planar
    (P + A + joint("j1", "palm", "a", axis="1e300 1e300 0"), "too long to normalise"),       # zero column
    (LOOP + '<pingrasp:loop_closure name="L" frame_a="tipA" frame_b="tipB" actuated="t1 t2" passive="p1 p2" '
            'reference="nan nan"/>', "2 finite reference values"),                        # LinAlgError
    (G2 + '<pingrasp:finger tip="l1"/>', "needs both name= and tip="),                       # a finger None
    (G2 + '<pingrasp:finger name="f" tip="l1"/><pingrasp:finger name="f" tip="l0"/>', "declared twice"),
    (G2 + '<pingrasp:default joint="lj0" value="1"/><pingrasp:default joint="lj0" value="2"/>', "given twice"),
    (P + A + B + joint("j1", "palm", "a") + joint("j2", "a", "b", extra='<mimic joint="j1"/>')
     + '<pingrasp:default joint="j2" value="0.3"/>', "follows 'j1' .*give the default of the leader"),
    (P + A + B + joint("j1", "palm", "a") + joint("j2", "a", "b", kind="fixed", axis=None)
     + '<pingrasp:default joint="j2" value="0.3"/>', "for a fixed joint, 'j2'"),
    (LOOP + '<pingrasp:loop_closure name="L" frame_a="tipA" frame_b="tipB" actuated="t1 t2" passive="t1"/>',
     "joint 't1' is both actuated and passive"),
    (chain(201), "201 of them movable"),
])
def test_nonsense_is_refused_with_its_reason(tmp_path, body, match):
    with pytest.raises(pg.URDFError, match=match):
        pg.Hand.from_urdf(urdf(tmp_path, body))


def test_reversed_joint_limits_warn_that_they_are_ignored(tmp_path):
    body = P + A + joint("j1", "palm", "a", limit='<limit lower="1" upper="-1" effort="1" velocity="1"/>')
    with pytest.warns(pg.URDFWarning, match="lower limit 1 above its upper limit -1"):
        h = pg.Hand.from_urdf(urdf(tmp_path, body))
    lo, hi = h.joint_limits
    assert np.isinf(lo).all() and np.isinf(hi).all()


def test_an_overflowing_axis_was_a_zero_jacobian_column(tmp_path):
    """What the axis check prevents: Pinocchio normalises with a squared norm, inf above ~1e154, so an axis of
    norm 1e300 becomes a zero column; up to the limit (1e100) an axis is normalised correctly."""
    import pinocchio as pin
    bad = urdf(tmp_path, P + A + joint("j1", "palm", "a", axis="1e300 0 0"), "bad")
    model = pin.buildModelFromUrdf(str(bad))
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    assert not np.any(pin.getJointJacobian(model, data, 1, pin.LOCAL))          # the silent zero column
    J = pg.Hand.from_urdf(urdf(tmp_path, P + A + joint("j1", "palm", "a", axis="1e99 0 0"))).fingertip_jacobian(
        None, "a", frame="local")
    assert np.allclose(J[:, 0], [0, 0, 0, 1, 0, 0])


# --------------------------------------------------------------------------------------------
# paths and files that are not URDFs
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("path, match", [
    (None, "must be a path"), (3, "must be a path"), (["a.urdf"], "must be a path"), ("", "path is empty"),
    ("a\0b.urdf", "NUL"), ("/dev/zero", "not a regular file \\(a character device\\)"),
    ("/dev/null", "not a regular file"), ("a" * 5000 + ".urdf", "too long|not found"),
])
def test_path_arguments(path, match):
    with pytest.raises(pg.URDFError, match=match):
        pg.Hand.from_urdf(path)


def test_bytes_paths_work(tmp_path):
    p = urdf(tmp_path, G2 + '<pingrasp:finger name="f" tip="l1"/>')
    assert pg.Hand.from_urdf(os.fsencode(p)).finger_names == ["f"]


def test_directories_symlink_loops_and_fifos(tmp_path):
    with pytest.raises(pg.URDFError, match="is a directory"):
        pg.Hand.from_urdf(tmp_path)
    (tmp_path / "l1.urdf").symlink_to(tmp_path / "l2.urdf")
    (tmp_path / "l2.urdf").symlink_to(tmp_path / "l1.urdf")
    with pytest.raises(pg.URDFError, match="symbolic links"):
        pg.Hand.from_urdf(tmp_path / "l1.urdf")
    fifo = tmp_path / "fifo.urdf"
    os.mkfifo(fifo)
    result = {}

    def load():   # opening a FIFO blocks until a writer comes: it used to hang forever
        try:
            pg.Hand.from_urdf(fifo)
        except pg.URDFError as exc:
            result["error"] = str(exc)

    t = threading.Thread(target=load, daemon=True)
    t.start()
    t.join(10)
    assert not t.is_alive(), "reading a FIFO hangs"
    assert "not a regular file (a FIFO)" in result["error"]


@pytest.mark.parametrize("raw", [b"", b"\x00\x01\xfe", "<robot name='caf\xe9'/>".encode("latin-1"),
                                 b'<?xml version="1.0"?><sdf/>', b"<robot>" * 300])
def test_files_that_are_not_urdf_text(tmp_path, raw):
    p = tmp_path / "x.urdf"
    p.write_bytes(raw)
    with pytest.raises(pg.URDFError, match="x.urdf"):
        pg.Hand.from_urdf(p)


# --------------------------------------------------------------------------------------------
# arguments of Hand.from_urdf / Hand.load
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kw, match", [
    (dict(fingertips="l1"), "fingertips must be a mapping"), (dict(fingertips=["l1"]), "fingertips must be a mapping"),
    (dict(package_dirs=3), "package_dirs must be a list"), (dict(name=3), "name must be a non-empty string"),
    (dict(root=3), "root must be a non-empty string"), (dict(planar="no"), "planar must be True, False or None"),
])
def test_from_urdf_argument_types(tmp_path, kw, match):
    with pytest.raises(pg.URDFError, match=match):
        pg.Hand.from_urdf(urdf(tmp_path, G2), **kw)


def test_a_package_dir_given_as_a_string_is_one_folder(tmp_path):
    h = pg.Hand.from_urdf(urdf(tmp_path, G2), package_dirs=str(tmp_path))
    assert h.package_dirs == (str(tmp_path),)       # not ('/', 't', 'm', 'p', ...)


@pytest.mark.parametrize("name", ["x" * 10_000, "../urdf/jpl", "/etc/passwd", "jpl\0", "", 3, None])
def test_hand_names_never_reach_the_file_system(name):
    with pytest.raises(pg.URDFError, match="unknown hand|must be a string"):
        pg.Hand.load(name)


def test_a_unicode_named_hand_loads(tmp_path):
    body = P + link("glied\u00e9") + joint("gelenk\u263a", "palm", "glied\u00e9") + \
        '<pingrasp:finger name="Zeigefinger \u261d" tip="glied\u00e9"/>'
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        h = pg.Hand.from_urdf(urdf(tmp_path, body))
    assert h.actuated_joint_names == ("gelenk\u263a",)
    assert np.isfinite(h.fingertip_jacobian(None, "Zeigefinger \u261d")).all()
