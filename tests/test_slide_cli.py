"""``pingrasp slide FILE`` and the sliding figures (headless)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import pingrasp as pg
from pingrasp import cli
from pingrasp.sliding import plots

EX53 = """# Ex. 5.3
stiffness: 85
reference:
  - [0, 0.040]
  - [0, 0]
  - [0.05, 0]
samples_per_segment: 50
f_n: 2.5
mu: 0.45
mu_k: 0.367
"""

SOFT = """stiffness: [[1650, 440, 14], [440, 1580, 14], [14, 14, 0.9]]
reference: [[0.01, 0, 0], [0, 0.01, 0.2], [-0.01, 0, 0], [0, -0.01, -0.2]]
f_n: [2.0, 2.0, 2.5, 2.5]
mu: 1.0
mu_k: 0.8
m_max: 7.0e-3
model: linearized
"""


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_slide_command_prints_the_events_and_writes_png_and_csv(tmp_path, capsys):
    f = write(tmp_path, EX53)
    code, out, err = run(capsys, "slide", f, "--png", tmp_path / "a.png", "--csv", tmp_path / "a.csv")
    assert code == 0 and err == ""
    assert "slip  at tau" in out and "r_e = (0, 0.0267647)" in out and "stick at tau = 50" in out
    assert (tmp_path / "a.png").stat().st_size > 10_000
    rows = list(csv.reader(open(tmp_path / "a.csv")))
    assert rows[0][:5] == ["tau", "r_e_x", "r_e_y", "r_x", "r_y"] and len(rows) == 1 + 101
    r_corner = [float(x) for x in rows[1 + 50][3:5]]
    assert r_corner == pytest.approx([0.0, 0.367 * 2.5 / 85], abs=1e-15)


def test_slide_command_json_matches_the_api(tmp_path, capsys):
    f = write(tmp_path, SOFT)
    code, out, err = run(capsys, "slide", f, "--json")
    assert code == 0
    d = json.loads(out)
    K = np.array([[1650, 440, 14], [440, 1580, 14], [14, 14, 0.9]], float)
    ref = np.array([[0.01, 0, 0], [0, 0.01, 0.2], [-0.01, 0, 0], [0, -0.01, -0.2]])
    tr = pg.slide(K, ref, [2.0, 2.0, 2.5, 2.5], 1.0, mu_k=0.8, m_max=7e-3, model="linearized")
    assert np.allclose(d["r"], tr.r, rtol=0, atol=0) and d["model"] == "linearized"
    assert [e[1] for e in d["events"]] == [e.kind for e in tr.events]


@pytest.mark.parametrize("text, match", [
    ("stiffness: 85\nreference: [[0, 0], [1, 0]]\nf_n: 2.5\n", "missing field 'mu'"),
    ("stiffness: 85\nreference: [[0, 0], [1, 0]]\nf_n: 2.5\nmu: 0.4\nmuk: 0.3\n", "unknown field"),
    ("stiffness: [1, 2, 3]\nreference: [[0, 0], [1, 0]]\nf_n: 2.5\nmu: 0.4\n", "stiffness: must be"),
    ("stiffness: 85\nreference: [[0, 0], [1, 0]]\nf_n: [1, 2, 3]\nmu: 0.4\n", "f_n: must be a number or one"),
    ("stiffness: 85\nreference: [[0, 0], [.nan, 0]]\nf_n: 2\nmu: 0.4\n", "reference contains NaN"),
    ("stiffness: 85\nreference: [[0, 0], [1, 0]]\nf_n: 2\nmu: 0.4\nmu_k: 0.5\n", "must not exceed mu"),
    ("stiffness: [[1, 2, 0], [2, 1, 0], [0, 0, 1]]\nreference: [[0, 0, 0]]\nf_n: 2\nmu: 0.4\nm_max: 1e-3\n",
     "positive definite"),
    ("stiffness: 85\nreference: [[0, 0, 0]]\nf_n: 2\nmu: 0.4\n", "m_max is required"),
    ("stiffness: 85\nreference: [[0, 0], [1, 0]\nf_n: 2\n", "YAML syntax error"),
    ("- 1\n- 2\n", "expected a mapping"),
    ("stiffness: 85\nreference: [[0, 0], [1, 0]]\nf_n: 2\nmu: 0.4\nsamples_per_segment: 0\n", "positive integer"),
])
def test_slide_command_bad_files_give_one_line(tmp_path, capsys, text, match):
    import re
    f = write(tmp_path, text)
    code, out, err = run(capsys, "slide", f)
    assert code == 2 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pingrasp: error: ") and re.search(match, lines[0]), err


def test_slide_command_bad_png_suffix(tmp_path, capsys):
    f = write(tmp_path, EX53)
    code, out, err = run(capsys, "slide", f, "--png", tmp_path / "a.nope")
    assert code == 2 and "--png must name an image file" in err


def test_figures_render_headless(tmp_path):
    fig = plots.figure_5_6(tmp_path / "f56.png")
    assert len(fig.axes) == 1 and (tmp_path / "f56.png").stat().st_size > 10_000
    fig = plots.figure_5_7(tmp_path / "f57.png", revolutions=1.0, samples_per_rev=180)
    assert (tmp_path / "f57.png").stat().st_size > 10_000
    fig = plots.figure_5_10(tmp_path / "f510.png", samples=401)
    assert len(fig.axes) == 2
    tr = pg.slide(np.diag([1000.0, 1000.0, 0.9]), [[0, 0, 0], [0.01, 0, 0.2]], 2.0, 1.0, m_max=7e-3)
    fig = plots.plot_slide(tr)
    assert len(fig.axes) == 3
