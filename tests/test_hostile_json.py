"""Strict JSON (issue 13, class 8): every ``--json`` output parses with a reader that refuses NaN and Infinity
(Python's json writes them by default; they are not JSON); non-finite numbers come out as null."""

from __future__ import annotations

import numpy as np
import pytest

from pingrasp.cli import main
from pingrasp.cli.format import print_json
from test_hostile_support import ROOT, strict_json

FIVE = (ROOT / "examples" / "five_bar.yaml").read_text()


def _json_of(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, strict_json(out), err


def test_the_json_writer_turns_non_finite_numbers_into_null(capsys):
    print_json({"a": float("nan"), "b": np.array([np.inf, 1.0, -np.inf]), "c": [np.float32("nan")],
                "d": {"e": np.int64(3)}})
    assert strict_json(capsys.readouterr().out) == {"a": None, "b": [None, 1.0, None], "c": [None], "d": {"e": 3}}


@pytest.mark.parametrize("target", ["{K_e: {diag: [-1, -1, -1]}}", "{K_e: {diag: [0, 0, 0]}}"])
def test_synthesize_json_on_an_unreachable_target_is_strict(tmp_path, capsys, target):
    """The issue's case: ``pingrasp synthesize --json`` on an infeasible grasp printed NaN/Infinity tokens."""
    f = tmp_path / "g.yaml"
    f.write_text(FIVE + f"target: {target}\n")
    code, d, _ = _json_of(capsys, "synthesize", f, "--json")
    assert code == 0 and d["status"] in ("closest", "exact") and isinstance(d["K_theta"], list)


def test_slip_json_with_an_unlimited_load_is_strict(tmp_path, capsys):
    """A load that nothing limits has max_load magnitude inf: null in JSON."""
    code, d, _ = _json_of(capsys, "slip", ROOT / "examples" / "five_bar.yaml", "--load", "0", "0", "0", "--json")
    assert code == 0 and d["max_load"] is None
    code, d, _ = _json_of(capsys, "slip", ROOT / "examples" / "five_bar.yaml", "--load", "0", "-0.1", "0", "--json")
    assert code == 0 and "alpha" in d


def test_every_json_command_is_strict(tmp_path, capsys):
    slide = tmp_path / "s.yaml"
    slide.write_text("stiffness: 85\nreference: [[0, 0.04], [0, 0], [0.05, 0]]\nf_n: 2.5\nmu: 0.45\n")
    for argv in (["stiffness", ROOT / "examples" / "jpl_rivet.yaml", "--json"], ["hands", "--json"],
                 ["map", "--grid", "4", "--png", tmp_path / "m.png", "--kind", "complete", "--json"],
                 ["slide", slide, "--json"]):
        code, d, _ = _json_of(capsys, *argv)
        assert code in (0, 1) and isinstance(d, dict), argv
