"""``pingrasp slip``: output, strict JSON, the polar plot and bad input (exit 2, one line on stderr)."""

import json
from pathlib import Path

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.cli import main

FIVE_BAR = """\
hand: five_bar
q: {left_theta1: 1.5707963267948966, left_theta2: 0.7853981633974483,
    right_theta1: 1.5707963267948966, right_theta2: 0.7853981633974483}
object: {position: [0.2319, 0.1316], rpy: [0, 0, 0]}
contacts:
  - {finger: left,  kind: point, normal: [1, 0],  force: [0, 1.0], mu: 0.5,
     structural_compliance: {diag: [2.0e-4, 1.0e-4, 1.0e-2]}}
  - {finger: right, kind: point, normal: [-1, 0], force: [0, 1.0]MU,
     structural_compliance: {diag: [2.0e-4, 1.0e-4, 1.0e-2]}}
joint_stiffness: {diag: [1.43, 1.51, 1.43, 1.51]}
"""

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture
def five_bar(tmp_path):
    p = tmp_path / "five_bar_slip.yaml"
    p.write_text(FIVE_BAR.replace("MU", ", mu: 0.5"))
    return p


def strict_json(text):
    def refuse(token):
        raise ValueError(f"non-strict JSON token {token}")
    return json.loads(text, parse_constant=refuse)


def test_text_report(five_bar, capsys):
    assert main(["slip", str(five_bar), "--load", "0.1", "0.2", "0"]) == 0
    out = capsys.readouterr().out
    g = pg.load_grasp(five_bar)
    s = pg.slip_analysis(g, [0.1, 0.2, 0], model="linearized")
    lim = pg.max_load(g, [0.1, 0.2, 0])
    assert f"{s.alpha[0]:.4g}" in out and f"{s.delta_V[1]:.4g}" in out
    who = g.contacts[lim.contact].contact.label
    assert f"{who} slips at {lim.magnitude:.4g} x the load" in out
    assert "(worst)" in out


def test_json_is_strict_and_matches_the_api(five_bar, capsys):
    assert main(["slip", str(five_bar), "--load", "0.1", "0.2", "0", "--json", "--model", "ellipse"]) == 0
    data = strict_json(capsys.readouterr().out)
    g = pg.load_grasp(five_bar)
    s = pg.slip_analysis(g, [0.1, 0.2, 0], model="ellipse")
    np.testing.assert_allclose(data["alpha"], s.alpha, rtol=1e-12)
    np.testing.assert_allclose(data["delta_V"], s.delta_V, rtol=1e-12)
    assert data["worst_contact"] == s.worst_contact and data["model"] == "ellipse"
    lim = pg.max_load(g, [0.1, 0.2, 0], model="ellipse")
    assert data["max_load"]["mode"] == "slip" and data["max_load"]["contact"] == lim.contact
    assert data["max_load"]["magnitude"] == pytest.approx(lim.magnitude, rel=1e-12)
    # a load no contact limits: magnitude inf -> null
    assert main(["slip", str(five_bar), "--load", "0", "0", "0.0", "--json"]) == 0
    data = strict_json(capsys.readouterr().out)
    assert data["max_load"] is None


def test_polar_plot(five_bar, tmp_path, capsys):
    png = tmp_path / "safe.png"
    assert main(["slip", str(five_bar), "--load", "0.1", "0.2", "0", "--polar", str(png), "--json"]) == 0
    data = strict_json(capsys.readouterr().out)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10000
    np.testing.assert_allclose(sorted(data["polar"]["critical_angles_deg"]), [90.0, 270.0], atol=1e-6)
    png2 = tmp_path / "jpl.png"
    assert main(["slip", str(EXAMPLES / "jpl_rivet.yaml"), "--load", "0", "0.1", "0.2", "0", "0", "0.001",
                 "--m-max", "0.01", "--polar", str(png2), "--plane", "fy", "mz"]) == 0
    assert png2.exists() and "critical angles" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--load", "0.1", "0.2"], "--load needs 3 numbers"),
    (["--load", "0.1", "nan", "0"], "NaN"),
    (["--load", "0.1", "0.2", "0", "--model", "exact"], "invalid choice"),
    (["--load", "0.1", "0.2", "0", "--mu", "-1"], "--mu must be a positive"),
    (["--load", "0.1", "0.2", "0", "--polar", "x.png", "--plane", "fx", "fz"], "not one of fx, fy, mz"),
    ([], "required: --load"),
])
def test_bad_input_exits_2_with_one_line(five_bar, capsys, argv, message):
    assert main(["slip", str(five_bar)] + argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


def test_missing_mu_names_the_contact(tmp_path, capsys):
    p = tmp_path / "no_mu.yaml"
    p.write_text(FIVE_BAR.replace("MU", ""))
    assert main(["slip", str(p), "--load", "0.1", "0.2", "0"]) == 2
    err = capsys.readouterr().err
    assert "contact finger 'right' (point) has no friction coefficient" in err and err.count("\n") == 1
    # --mu supplies it
    assert main(["slip", str(p), "--load", "0.1", "0.2", "0", "--mu", "0.5"]) == 0


def test_soft_contact_without_m_max(capsys, tmp_path):
    text = (EXAMPLES / "jpl_rivet.yaml").read_text()
    path = tmp_path / "rivet_without_m_max.yaml"
    path.write_text("\n".join(ln for ln in text.splitlines() if "m_max:" not in ln))
    assert main(["slip", str(path), "--load", "0", "0.1", "0.2", "0", "0", "0"]) == 2
    err = capsys.readouterr().err
    assert "m_max" in err and "finger 'f1'" in err
    assert main(["slip", str(path), "--load", "0", "0.1", "0.2", "0", "0", "0", "--model", "cone"]) == 0
