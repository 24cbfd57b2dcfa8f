"""Doubtful physics warns (issue 13, class 10), through grasp files and the command line: near-singular fingers,
joint values outside the URDF limits, contacts metres from their link. One ``pingrasp: warning:`` line each,
naming the file; the bundled examples stay silent."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.cli import main
from test_hostile_support import ROOT, chain, joint, link, urdf

JPL = (ROOT / "examples" / "jpl_rivet.yaml").read_text()


def _stiffness(capsys, path):
    code = main(["stiffness", str(path)])
    out, err = capsys.readouterr()
    return code, [ln for ln in err.splitlines() if ln.strip()]


def test_q_outside_the_urdf_limits_warns(tmp_path, capsys):
    f = tmp_path / "lim.yaml"
    f.write_text(JPL.replace("f1_j3: 0,", "f1_j3: 2.2,"))     # limits [-2.094, 2.094]
    code, lines = _stiffness(capsys, f)
    assert code == 0 and any(ln.startswith("pingrasp: warning: lim.yaml: joint 'f1_j3' = 2.2 is outside its "
                                           "URDF limits") for ln in lines), lines


def test_a_contact_metres_from_its_link_warns(tmp_path, capsys):
    f = tmp_path / "far.yaml"
    f.write_text(JPL.replace("point: [0, -0.015, 0.1]", "point: [0, -0.015, 2.1]", 1))
    code, lines = _stiffness(capsys, f)
    assert code == 0 and any("far.yaml: contact finger 'f1': the contact point is" in ln and "from its frame's origin"
                             in ln for ln in lines), lines


def test_a_near_singular_rigid_finger_warns_with_its_condition_number(tmp_path):
    """K_e reached 9.6e8 at cond(B) = 2e4 without a word."""
    body = (chain(2) + link("tip") + joint("tipj", "l1", "tip", kind="fixed", axis=None)
            + '<pingrasp:finger name="f" tip="tip"/>').replace('<origin xyz="0 0 0.1"/>', '<origin xyz="0.1 0 0"/>')
    path = urdf(tmp_path, body, "arm2")           # a planar two-link arm, links 0.1 m
    h = pg.Hand.from_urdf(path, planar=True)
    with pytest.warns(pg.GraspWarning, match=r"near a singular configuration \(cond\(B\) = [0-9.e+]+"):
        g = pg.Grasp(h, {"lj0": 0.3, "lj1": 1e-5}, None, [pg.Contact(finger="f", kind="point", normal=[1, 0])],
                     np.diag([1.0, 2.0]))
    with warnings.catch_warnings():   # a bent finger: no warning
        warnings.simplefilter("error")
        pg.Grasp(h, {"lj0": 0.3, "lj1": 0.9}, None, [pg.Contact(finger="f", kind="point", normal=[1, 0])],
                 np.diag([1.0, 2.0]))
    assert g.n_joints == 2


@pytest.mark.parametrize("name", ["five_bar.yaml", "jpl_rivet.yaml", "allegro_four_finger.yaml"])
def test_the_examples_raise_no_warning(capsys, name):
    code, lines = _stiffness(capsys, ROOT / "examples" / name)
    assert code == 0 and not [ln for ln in lines if ln.startswith("pingrasp: warning:")], lines
