"""`pingrasp show` and pingrasp.viz: a self-contained HTML page (no network access), a PNG, the ellipsoid of the
translational block of K_e (against eigvalsh of that block), forces and frames, meshes and their fallback, and the
clear errors (no trimesh, nothing to write, bad output folder)."""

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.cli import main
from pingrasp.hand.registry import erd_share

trimesh = pytest.importorskip("trimesh")

DEMO = str(Path(pg.__file__).parent / "data" / "jpl_rivet.yaml")
ALLOWED_URLS = {"http://www.w3.org/1999/xhtml", "https://github.com/mrdoob/three.js/pull/23228"}


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_show_a_grasp_file_as_html_and_png(capsys, tmp_path):
    html, png = tmp_path / "g.html", tmp_path / "g.png"
    code, out, err = _run(capsys, "show", DEMO, "--html", str(html), "--png", str(png), "--json")
    assert code == 0, err
    summary = json.loads(out)
    page = html.read_text(encoding="utf-8")
    assert 'loader.load("data:text/plain;base64,' in page and len(page) > 700_000      # three.js and the scene inline
    assert set(re.findall(r"https?://[^\s\"'<>)]+", page)) <= ALLOWED_URLS             # nothing fetched
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page)
    assert "translational block K_e[:3, :3]" in page
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (1000, 800)
    K_e = pg.grasp_stiffness(pg.load_grasp(DEMO)).K_e
    assert np.allclose(summary["ellipsoid"]["eigenvalues"], np.linalg.eigvalsh(K_e[:3, :3]), rtol=1e-9)
    assert summary["contacts"] == 2 and summary["links"] > 10


def test_ellipsoid_and_arrows_have_the_stiffness_and_force_proportions():
    from pingrasp.viz import grasp_shapes

    g = pg.load_grasp(DEMO)
    K_e = pg.grasp_stiffness(g).K_e
    shapes, info = grasp_shapes(g, K_e, size=0.2)
    ell = [s for s in shapes if s.kind == "ellipsoid"][0]
    R = info["ellipsoid"]["axes_world"]
    local = (ell.vertices - g.object_pose.translation) @ R          # in the eigenvector axes
    lam = np.linalg.eigvalsh(K_e[:3, :3])
    semi = np.abs(local).max(axis=0)
    assert np.allclose(semi / semi[-1], np.maximum(lam / lam[-1], 0.01 / 0.25), rtol=1e-6)
    assert semi[-1] == pytest.approx(0.25 * 0.2)
    forces = [s for s in shapes if s.kind == "force"]
    assert len(forces) == 2 and len([s for s in shapes if s.kind == "frame"]) == 6
    for s, st in zip(forces, g.contacts):
        tip = s.vertices[np.argmax((s.vertices - st.X_OP.translation) @ st.X_OP.rotation[:, 2])]
        reach = np.linalg.norm(tip - st.X_OP.translation)
        assert reach == pytest.approx(info["force_scale"] * np.linalg.norm(st.wrench[:3]), rel=1e-6)


@pytest.mark.skipif(erd_share() is None, reason="example-robot-data is not installed")
def test_show_a_hand_with_and_without_meshes(capsys, tmp_path):
    code, out, err = _run(capsys, "show", "allegro_right_hand", "--html", str(tmp_path / "a.html"), "--json")
    assert code == 0, err
    s = json.loads(out)
    assert s["meshes_found"] == 21 and s["meshes_missing"] == 0 and s["ellipsoid"] is None
    code, out, err = _run(capsys, "show", "allegro_right_hand", "--png", str(tmp_path / "a.png"), "--no-meshes",
                          "--mid", "--json")
    assert code == 0, err and json.loads(out)["meshes_found"] == 0


def test_missing_meshes_fall_back_to_simple_shapes(tmp_path):
    from pingrasp.viz import hand_shapes

    from pingrasp.hand.registry import bundled_dir
    text = (bundled_dir() / "jpl.urdf").read_text()   # the bundled URDFs, installed or in a checkout
    text = re.sub(r"<geometry>.*?</geometry>", '<geometry><mesh filename="package://nowhere/x.stl"/></geometry>',
                  text, count=1, flags=re.S)
    p = tmp_path / "jpl_missing.urdf"
    p.write_text(text)
    shapes, stats = hand_shapes(pg.Hand.from_urdf(p))
    assert stats["meshes_missing"] == 1 and stats["meshes_found"] >= 10
    assert any(s.kind == "link" for s in shapes)


def test_clear_errors(capsys, tmp_path, monkeypatch):
    code, _, err = _run(capsys, "show", DEMO)
    assert code == 2 and "give --html OUT and/or --png OUT" in err
    code, _, err = _run(capsys, "show", DEMO, "--html", str(tmp_path / "no" / "x.html"))
    assert code == 2 and "folder does not exist" in err
    monkeypatch.setitem(sys.modules, "trimesh", None)              # as if it were not installed
    code, _, err = _run(capsys, "show", DEMO, "--html", str(tmp_path / "x.html"))
    assert code == 2 and 'pip install "pingrasp[view]"' in err and len(err.strip().splitlines()) == 1
