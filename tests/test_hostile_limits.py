"""Resource limits (issue 13, class 4): hostile inputs are refused by the limit they hit, in bounded time and
memory, instead of running for minutes or exhausting memory."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.io.yaml_lines import MAX_BYTES, MAX_NODES
from test_hostile_support import ROOT, chain, urdf

FIVE = (ROOT / "examples" / "five_bar.yaml").read_text()


def within(seconds: float, fn):
    """fn() in a thread that must finish within ``seconds`` (a hang detector, not a speed test); its result or
    exception is returned / raised here."""
    box = {}

    def run():
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - re-raised below
            box["error"] = exc

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), f"still running after {seconds} s"
    if "error" in box:
        raise box["error"]
    return box.get("value")


def _alias_pyramid(levels: int = 9) -> str:
    """A flow list whose anchors are defined inside it: the last item stands for 9**levels strings (~400 bytes)."""
    text, prev = "[&x0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]", "x0"
    for i in range(1, levels):
        text += f", &x{i} [" + ", ".join([f"*{prev}"] * 9) + "]"
        prev = f"x{i}"
    return text + "]"


def test_a_3kb_alias_pyramid_as_the_name_is_refused(tmp_path):
    """9 levels of aliases in ``name:`` (9⁹ = 387 million strings, stringified: 351 MB at 8 levels) never
    finished; PyYAML shares aliased subtrees, so the loader bounds their expanded size."""
    text = FIVE.replace("name: five_bar", "name: " + _alias_pyramid(9))
    assert len(text) < 3000
    (tmp_path / "p.yaml").write_text(text)
    with pytest.raises(pg.GraspFileError, match=f"p.yaml: refused: it expands to more than {MAX_NODES:,} values"):
        within(20, lambda: pg.load_grasp(tmp_path / "p.yaml"))


def test_name_must_be_a_string(tmp_path):
    (tmp_path / "n.yaml").write_text(FIVE.replace("name: five_bar", "name: [a, b]"))
    with pytest.raises(pg.GraspFileError, match="name: must be a non-empty string"):
        pg.load_grasp(tmp_path / "n.yaml")


def test_a_large_file_is_refused_before_it_is_read(tmp_path):
    """A 100 MB grasp file was still parsing after 15 minutes at 8.5 GB (a sparse file here: no disk used)."""
    big = tmp_path / "big.yaml"
    with open(big, "wb") as fh:
        fh.truncate(100_000_000)
    with pytest.raises(pg.GraspFileError, match=f"big.yaml is 100.0 MB; a grasp file may be at most {MAX_BYTES / 1e6:g} MB"):
        within(5, lambda: pg.read_grasp_file(big))


def test_many_values_are_refused_while_composing(tmp_path):
    """Under 5 MB but 400,000 list items: PyYAML resolves each node in Python (~20 µs): bounded by MAX_NODES."""
    (tmp_path / "q.yaml").write_text("hand: five_bar\nq: [" + ",".join(["0"] * 400_000) + "]\n")
    with pytest.raises(pg.GraspFileError, match="more than 100,000 values"):
        within(30, lambda: pg.load_grasp(tmp_path / "q.yaml"))


@pytest.mark.parametrize("path", ["/dev/zero", "/dev/urandom"])
def test_devices_that_never_end_are_refused(path):
    """/dev/zero reports size 0 and read until MemoryError."""
    with pytest.raises(pg.GraspFileError, match="not a regular file"):
        within(5, lambda: pg.load_grasp(path))


def test_a_fifo_does_not_hang(tmp_path):
    fifo = tmp_path / "g.yaml"
    os.mkfifo(fifo)
    with pytest.raises(pg.GraspFileError, match="not a regular file \\(a FIFO\\)"):
        within(5, lambda: pg.load_grasp(fifo))


def test_the_default_map_on_allegro_fails_at_once(tmp_path, capsys):
    """``pingrasp map --hand allegro_right_hand`` with default arguments built 1e8 points and died of MemoryError."""
    from pingrasp.cli import main
    code = within(60, lambda: main(["map", "--hand", "allegro_right_hand", "--png", str(tmp_path / "m.png")]))
    err = capsys.readouterr().err
    assert code == 2 and "100,000,000 configurations" in err and "the limit is 2,000,000" in err, err
    assert not (tmp_path / "m.png").exists()


_BIG_URDF = r"""
import json, resource, sys, time
import pingrasp as pg
t0, r0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
try:
    pg.Hand.from_urdf(sys.argv[1])
    msg = "loaded"
except pg.PingraspError as exc:
    msg = str(exc)
print(json.dumps({"message": msg, "seconds": time.perf_counter() - t0,
                  "extra_mb": (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - r0) / 1024}))
"""


def test_a_1000_joint_urdf_is_refused_cheaply(tmp_path):
    """1000 joints took 19.6 GB: Pinocchio's Data grows with the cube of the joint count. Measured in a fresh
    interpreter (resource.getrusage), the refusal costs well under a second and a few MB."""
    path = urdf(tmp_path, chain(1000), "chain1000")
    r = subprocess.run([sys.executable, "-c", _BIG_URDF, str(path)], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert "1000 of them movable" in out["message"] and "200 movable" in out["message"], out
    assert out["seconds"] < 10 and out["extra_mb"] < 300, out


def test_slide_file_resampling_is_bounded(tmp_path, capsys):
    from pingrasp.cli import main
    f = tmp_path / "s.yaml"
    f.write_text("stiffness: 85\nreference: [[0, 0.04], [0, 0], [0.05, 0]]\nsamples_per_segment: 100000000\n"
                 "f_n: 2.5\nmu: 0.45\n")
    code = within(20, lambda: main(["slide", str(f)]))
    assert code == 2 and "exceeds the limit of 1,000,000 samples" in capsys.readouterr().err


def test_slide_files_go_through_the_bounded_reader(tmp_path):
    from pingrasp.sliding.cli_slide import read_slide_file
    f = tmp_path / "s.yaml"
    f.write_text("stiffness: " + _alias_pyramid(9) + "\nreference: [[0, 0.04]]\nf_n: 2.5\nmu: 0.45\n")
    with pytest.raises(pg.GraspFileError, match="refused"):
        within(20, lambda: read_slide_file(f))
    for depth, match in ((60, "refused: it nests deeper than 50 levels"), (10_000, "nesting depth")):
        f.write_text("stiffness: " + "[" * depth + "]" * depth + "\n")
        with pytest.raises(pg.GraspFileError, match=match):
            read_slide_file(f)


@pytest.mark.parametrize("call, match", [
    (lambda g: pg.critical_configurations(g, samples=10 ** 9, mu=0.7, m_max=0.5), "samples must be at most"),
    (lambda g: pg.grasp_quality(g, model="cone", facets=10 ** 6, mu=0.7), "facets must be at most"),
    (lambda g: pg.optimize_internal_forces(g, np.eye(6)[:2], facets=10 ** 7, mu=0.7, m_max=0.5), "facets must be"),
    (lambda g: pg.model_error(pg.limit_surface("ellipse", 0.5, 1.0, m_max=0.01),
                              pg.limit_surface("exact", 0.5, 1.0, radius=0.01, pressure="uniform"), n=10 ** 9),
     "must be at most 100000"),
    (lambda g: pg.nominal_configuration(pg.Grasp(pg.Hand.load("five_bar"), None, None,
                                                 [pg.Contact(finger="left", normal=[0, 1])], np.eye(2)),
                                        method="integrate", steps=10 ** 9), "steps must be at most"),
])
def test_counts_that_would_allocate_gigabytes(call, match):
    from pingrasp.friction.examples import example_4_3
    with pytest.raises(pg.InvalidGraspError, match=match):
        within(20, lambda: call(example_4_3()))
