"""The command line (pingrasp.cli, SPEC §5): output, --json keys, exit codes and one-line errors."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest
import yaml

import pingrasp as pg
from pingrasp import cli
from pingrasp.io import load_grasp

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
JPL = str(EXAMPLES / "jpl_rivet.yaml")
FIVE_BAR = str(EXAMPLES / "five_bar.yaml")

STIFFNESS_KEYS = {"K_p", "K_b", "K_J", "K_e", "joint_motion", "well_posed", "analysis", "joint_names", "planar"}
ANALYSIS_KEYS = {"eigenvalues", "eigenvectors", "is_stable", "force_closure", "singular_directions",
                 "center_of_compliance", "coupling_residual", "rank"}


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _one_error_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("pingrasp: error: ")
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def fake_synthesize(monkeypatch):
    """A stand-in for pg.synthesize (SPEC §4 signature): returns the grasp's own K_θ and records the call."""
    calls = []

    def synthesize(grasp, K_desired, coupling="full", r_c=None, **kw):
        calls.append(dict(K_desired=np.array(K_desired), coupling=coupling, r_c=r_c))
        K_e = pg.grasp_stiffness(grasp).K_e
        r = types.SimpleNamespace(K_theta=np.array(grasp.joint_stiffness), K_e=K_e, K_desired=np.array(K_desired),
                                  status="closest", residual=K_e - K_desired, relative_residual=0.5,
                                  min_eigenvalue=1.0, iterations=3, message="fake: could not meet [y,y]",
                                  uncontrollable_directions=np.zeros((1, 6, 6)), uncontrollable_fraction=0.1,
                                  fixed_motions=np.eye(6)[:, :1])
        r.as_dict = lambda: {k: v for k, v in vars(r).items() if k != "as_dict"}   # as a Result has
        return r

    monkeypatch.setattr(pg, "synthesize", synthesize, raising=False)
    return calls


# ----------------------------------------------------------------------------------------- commands

def test_stiffness_text(capsys):
    code, out, err = run(capsys, "stiffness", JPL)
    assert code == 0, err
    for word in ("K_b", "K_J", "K_e", "eigenvalues", "stiffest", "softest", "stable: yes", "force closure: yes",
                 "center of compliance", "scaled by r_c = 0.1", "θx"):
        assert word in out
    assert err == ""


def test_stiffness_planar_labels(capsys):
    code, out, _ = run(capsys, "stiffness", FIVE_BAR)
    assert code == 0 and "θz" in out and "θx" not in out


def test_stiffness_json_keys_and_values(capsys):
    code, out, err = run(capsys, "stiffness", JPL, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert STIFFNESS_KEYS <= set(d)
    assert ANALYSIS_KEYS <= set(d["analysis"])
    s = pg.grasp_stiffness(load_grasp(JPL))
    np.testing.assert_allclose(d["K_e"], s.K_e, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(d["K_p"], s.K_p, rtol=1e-12, atol=1e-9)
    assert d["analysis"]["is_stable"] is True and d["analysis"]["rank"] == 6
    assert d["joint_names"] == ["f1_j1", "f1_j2", "f1_j3", "thumb_j1", "thumb_j2", "thumb_j3"]
    assert d["planar"] is False


def test_stiffness_no_geometric(capsys):
    code, out, _ = run(capsys, "stiffness", JPL, "--json", "--no-geometric")
    d = json.loads(out)
    assert code == 0 and np.abs(d["K_J"]).max() == 0
    np.testing.assert_allclose(d["K_e"], d["K_b"])


def test_hands(capsys):
    code, out, _ = run(capsys, "hands")
    assert code == 0
    assert "jpl" in out and "five_bar" in out and "f1 (3)" in out
    code, out, _ = run(capsys, "hands", "--json")
    names = {h["name"] for h in json.loads(out)["hands"]}
    assert {"jpl", "five_bar"} <= names


def test_demo_runs_end_to_end(capsys):
    code, out, err = run(capsys, "demo")
    assert code == 0, err
    assert "rivet" in out and "K_e" in out and "center of compliance" in out and "stable: yes" in out
    assert "status exact" in out
    assert len(out.splitlines()) <= 75
    code, out, err = run(capsys, "demo", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["synthesis"]["status"] == "exact" and len(d["stiffness"]["K_e"]) == 6


def test_demo_with_synthesis(capsys, fake_synthesize):
    code, out, err = run(capsys, "demo")
    assert code == 0, err
    assert "status closest" in out and "K_θ" in out and "achieved K_e | desired K_e" in out and "not met" in out
    call = fake_synthesize[0]
    assert call["coupling"] == "full" and call["r_c"] == 0.1
    assert pg.scaled(call["K_desired"], 0.1)[1, 1] == pytest.approx(104367.65507551518)
    assert len(out.splitlines()) <= 75


def test_synthesize_uses_file_target_and_options(capsys, fake_synthesize, tmp_path):
    code, out, err = run(capsys, "synthesize", JPL, "--coupling", "intra")
    assert code == 0, err
    assert fake_synthesize[-1]["coupling"] == "intra"
    t = tmp_path / "t.yaml"
    t.write_text(yaml.safe_dump({"target": {"K_e": {"diag": [1, 2, 3, 4, 5, 6]}, "coupling": "none"}}))
    code, out, err = run(capsys, "synthesize", JPL, "--target", str(t), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert {"K_theta", "K_e", "status", "residual", "min_eigenvalue", "iterations"} <= set(d)
    assert fake_synthesize[-1]["coupling"] == "none"
    np.testing.assert_allclose(fake_synthesize[-1]["K_desired"], np.diag([1, 2, 3, 4, 5, 6.0]))


@pytest.mark.skipif(not hasattr(pg, "synthesize"), reason="pingrasp.synthesize not available")
def test_synthesize_real_five_bar(capsys, tmp_path):
    t = tmp_path / "t.yaml"
    t.write_text("target: {K_e: {diag: [300, 200, 100]}, scaled: true}\n")
    code, out, err = run(capsys, "synthesize", FIVE_BAR, "--target", str(t), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["status"] in ("exact", "closest", "infeasible")
    assert np.array(d["K_theta"]).shape == (4, 4)


# ----------------------------------------------------------------------------------------- errors

def test_synthesize_without_target(capsys, fake_synthesize):
    code, _, err = run(capsys, "synthesize", FIVE_BAR)
    assert code == 2 and "no target" in _one_error_line(err)


def test_missing_file(capsys):
    code, _, err = run(capsys, "stiffness", "no/such/grasp.yaml")
    assert code == 2 and "not found" in _one_error_line(err)


def test_bad_field_one_line(capsys, tmp_path):
    d = yaml.safe_load(Path(JPL).read_text())
    d["contacts"][0]["normals"] = d["contacts"][0].pop("normal")
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(d))
    code, _, err = run(capsys, "stiffness", str(p))
    line = _one_error_line(err)
    assert code == 2 and "bad.yaml" in line and "contacts[0].normals" in line and "did you mean 'normal'" in line


def test_malformed_yaml(capsys, tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("hand: jpl\ncontacts: [\n")
    code, _, err = run(capsys, "stiffness", str(p))
    assert code == 2 and "line" in _one_error_line(err)


def test_usage_errors(capsys):
    for argv in (["bogus"], ["stiffness"], ["synthesize", JPL, "--coupling", "sometimes"], ["stiffness", JPL, "--nope"]):
        code, _, err = run(capsys, *argv)
        assert code == 2, argv
        _one_error_line(err)
    code, _, err = run(capsys)   # no command: one line naming the commands (not the whole help on stderr)
    assert code == 2 and "stiffness" in _one_error_line(err)


def test_help_and_version(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "stiffness" in out
    code, out, _ = run(capsys, "--version")
    assert code == 0 and pg.__version__ in out


def test_debug_shows_traceback(capsys):
    code, _, err = run(capsys, "--debug", "stiffness", "no/such/grasp.yaml")
    assert code == 2 and "Traceback" in err and err.strip().splitlines()[-1].startswith("pingrasp: error:")


def test_unexpected_exception(capsys, monkeypatch):
    def boom(args):
        raise RuntimeError("kaboom")
    monkeypatch.setitem(cli.COMMANDS, "boom", cli.Command("explode", lambda p: None, boom))
    code, _, err = run(capsys, "boom")
    line = _one_error_line(err)
    assert code == 1 and "kaboom" in line and "--debug" in line
    code, _, err = run(capsys, "boom", "--debug")
    assert code == 1 and "Traceback" in err


def test_add_command(capsys, monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", dict(cli.COMMANDS))
    cli.add_command("hello", "say hello", lambda p: p.add_argument("--who", default="world"),
                    lambda a: print(f"hello {a.who}") or 0)
    code, out, _ = run(capsys, "hello", "--who", "grasp")
    assert code == 0 and out.strip() == "hello grasp"


def test_warnings_are_one_line(capsys, tmp_path):
    d = yaml.safe_load(Path(JPL).read_text())
    d["contacts"][0]["kind"] = "point"
    d["contacts"][0]["force"] = [5.0, 0, 1.0]              # outside the friction cone (mu 0.7)
    d["contacts"][1]["kind"] = "point"
    d["contacts"][1]["force"] = [0, 0, 1.0]
    p = tmp_path / "w.yaml"
    p.write_text(yaml.safe_dump(d))
    code, out, err = run(capsys, "stiffness", str(p))
    lines = err.strip().splitlines()
    assert code == 0 and lines and all(s.startswith("pingrasp: warning: ") for s in lines)
    assert "friction cone" in err and "w.yaml" in err


def test_console_script():
    exe = shutil.which("pingrasp")
    sibling = Path(sys.executable).with_name("pingrasp")
    if exe is None and sibling.is_file():
        exe = str(sibling)
    if exe is None:
        pytest.skip("the pingrasp console script is not installed")
    p = subprocess.run([exe, "stiffness", FIVE_BAR, "--json"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert STIFFNESS_KEYS <= set(json.loads(p.stdout))
    p = subprocess.run([exe, "stiffness", "no/such/file.yaml"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and p.stderr.startswith("pingrasp: error:")


def test_real_demo_synthesis_reaches_the_example_target(capsys):
    # the bundled target is exactly achievable with inter-finger coupling (Example 3.4 style)
    code, out, err = run(capsys, "demo")
    assert code == 0, err
    assert "synthesis (coupling full): status exact" in out


@pytest.mark.parametrize("args", [["--range", "0:90:-5", "--range", "0:90"], ["--grid", "5", "--png", "m.txt"],
                                  ["--grid", "5", "--npz", "x.json"], ["--hand", "nope"]])
def test_map_bad_input_exits_2(capsys, tmp_path, args):
    code, out, err = run(capsys, "map", *args)
    assert code == 2 and len(err.strip().splitlines()) == 1 and err.startswith("pingrasp: error:")
