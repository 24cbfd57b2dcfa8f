"""Command-line details (issue 13, class 11): one line for no sub-command, Ctrl-C (also during start-up), a closed
stdout, a broken pipe, and output paths that fail before the computation instead of after it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

import pingrasp.cli as cli
from pingrasp.cli import main
from test_hostile_support import ROOT, one_error_line

FIVE = ROOT / "examples" / "five_bar.yaml"
ENTRY = "import sys; from pingrasp.cli import main; sys.exit(main())"
ENV = dict(os.environ, PYTHONPATH=str(ROOT))


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_no_sub_command_is_one_line(capsys):
    """It printed the 16-line help to stderr."""
    code, out, err = _run(capsys)
    assert code == 2 and out == ""
    assert "no command given; commands: demo, stiffness" in one_error_line(err)


def test_ctrl_c_while_starting_up_is_one_line(capsys, monkeypatch):
    """The heavy imports happen inside main()'s error handling: an interrupt there is exit 130, one line."""
    def interrupted():
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "COMMANDS", {})
    monkeypatch.setattr(cli, "_register_commands", interrupted)
    code, out, err = _run(capsys, "hands")
    assert code == 130 and err.strip() == "pingrasp: error: interrupted"


def test_the_cli_module_imports_only_sys_at_start_up():
    """The only window main() cannot guard is the import of pingrasp.cli itself: it imports nothing heavy."""
    code = ("import sys; before = set(sys.modules); import pingrasp.cli; "
            "print(sorted(m for m in set(sys.modules) - before if not m.startswith('pingrasp')))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=60)
    new = eval(r.stdout)   # noqa: S307 - our own printout
    assert not {"argparse", "numpy", "pinocchio", "dataclasses", "traceback", "warnings"} & set(new), new


def test_ctrl_c_mid_run_exits_130_with_one_line(tmp_path):
    p = subprocess.Popen([sys.executable, "-c", ENTRY, "map", "--grid", "1400", "--png", str(tmp_path / "m.png")],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    time.sleep(3.0)               # past start-up, inside the computation of 1.96 million points
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, (p.returncode, err)
    assert err.strip().splitlines() == ["pingrasp: error: interrupted"]


def test_a_closed_stdout_is_an_error_not_silence(capsys, monkeypatch):
    """``pingrasp hands >&-`` lost its output without a word (Python sets sys.stdout to None)."""
    monkeypatch.setattr(sys, "stdout", None)
    code = main(["hands"])
    err = capsys.readouterr().err
    assert code == 2 and "the standard output is closed" in one_error_line(err)


def test_a_closed_stdout_file_descriptor(tmp_path):
    r = subprocess.run([sys.executable, "-c", ENTRY, "stiffness", str(FIVE)], stdout=None, stderr=subprocess.PIPE,
                       text=True, env=ENV, timeout=120, preexec_fn=lambda: os.close(1))
    assert r.returncode == 2 and "the standard output is closed" in one_error_line(r.stderr)


def test_a_broken_pipe_is_one_line_and_no_exception_at_exit():
    """``pingrasp hands --json | head -c 0``: the reader is gone before anything is written."""
    p = subprocess.Popen([sys.executable, "-c", ENTRY, "stiffness", str(FIVE)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, env=ENV)
    p.stdout.close()
    err = p.stderr.read().decode()
    p.wait(timeout=120)
    assert p.returncode == 1, err
    assert err.strip().splitlines() == ["pingrasp: error: the output was closed before everything was written"]


def _never(*args, **kwargs):
    raise AssertionError("the computation ran although the output path is bad")


@pytest.mark.parametrize("argv, match", [
    (["map", "--grid", "300", "--png", "{file}/x.png"], "is not a writable folder|does not exist"),
    (["map", "--grid", "300", "--png", "{tmp}/x.png", "--npz", "{file}/x.npz"], "is not a writable folder"),
    (["map", "--png", "{tmp}/x.txt"], "--png must name an image file"),
    (["slide", "{slide}", "--png", "{file}/x.png"], "--png: cannot write"),
    (["slide", "{slide}", "--csv", "{tmp}"], "--csv: .* is a folder"),
    (["slip", str(FIVE), "--load", "0", "0.1", "0", "--polar", "{file}/p.png"], "--polar: cannot write"),
    (["slip", str(FIVE), "--load", "0", "0.1", "0", "--polar", "{tmp}/p.txt"], "--polar must name an image"),
])
def test_bad_output_paths_fail_before_the_computation(tmp_path, capsys, monkeypatch, argv, match):
    """``map --png`` to an unwritable folder failed only after computing the whole map."""
    import pingrasp.cli.map as map_cli
    import pingrasp.friction.slip as slip
    import pingrasp.sliding.cli_slide as slide_cli
    monkeypatch.setattr(map_cli, "stiffness_map", _never)
    monkeypatch.setattr(slide_cli, "slide", _never)
    monkeypatch.setattr(slip, "slip_analysis", _never)
    afile = tmp_path / "a_file"
    afile.write_text("")
    slide = tmp_path / "s.yaml"
    slide.write_text("stiffness: 85\nreference: [[0, 0.04], [0, 0]]\nf_n: 2.5\nmu: 0.45\n")
    args = [a.format(file=afile, tmp=tmp_path, slide=slide) for a in argv]
    code, out, err = _run(capsys, *args)
    assert code == 2, err
    import re
    assert re.search(match, one_error_line(err)), err
