"""stiffness_map against per-configuration public-API values; unassembled points; PNG/NPZ/CSV; `pingrasp map`."""

from __future__ import annotations

import argparse
import csv

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.cli.map import run_map, setup_map
from pingrasp.maps import stiffness_map, write_map

import grasps

L0, L1, L2, L3, L4 = 0.1194, 0.0953, 0.0635, 0.080, 0.1333
_PLANAR_H = {"frictionless": [1], "point": [0, 1], "soft": [0, 1, 2], "complete": [0, 1, 2]}


def api_map(hand, finger, thetas, K, kind, Cs=None):
    """Reference: one public-API call per configuration, K_p by eq. 3.21 written out here."""
    names = hand.joint_names(finger)
    d = 3 if hand.planar else 6
    H = np.eye(3)[_PLANAR_H[kind]] if hand.planar else pg.selection_matrix(kind)
    Cs = np.zeros((d, d)) if Cs is None else Cs
    out, ok = [], []
    for th in thetas:
        try:
            J = hand.fingertip_jacobian(dict(zip(names, th)), finger)
        except pg.SingularConfigurationError:
            out.append(np.full((d, d), np.nan))
            ok.append(False)
            continue
        Kc = np.linalg.inv(H @ (J @ np.linalg.solve(K, J.T) + Cs) @ H.T)
        out.append(H.T @ Kc @ H)
        ok.append(True)
    return np.array(out), np.array(ok)


def five_bar_closable(t1, t2):
    """Appendix A.8: the loop closes iff |L3 − L4| ≤ |z| ≤ L3 + L4 (z of eqs. A.16–A.17)."""
    z = np.hypot(L1 * np.cos(t1) - L2 * np.cos(t2) - L0, L1 * np.sin(t1) - L2 * np.sin(t2))
    return (z < L3 + L4) & (z > abs(L3 - L4))


def test_table_3_4_value():
    h = grasps.hand("five_bar")
    m = stiffness_map(h, "left", np.radians([[57.0, 0.0]]), [1.43, 1.51])
    assert np.allclose(m.K_p[0, :2, :2], [[241.7, -50.5], [-50.5, 143.9]], atol=0.06)
    assert m.assembled.all() and m.condition[0] == pytest.approx(m.eigenvalues[0, -1] / m.eigenvalues[0, 0])


@pytest.mark.parametrize("finger", ["left", "right"])
def test_five_bar_map_equals_api_and_flags_unassembled(finger):
    h = grasps.hand("five_bar")
    a = np.radians(np.linspace(35, 125, 9))
    b = np.radians(np.linspace(-20, 125, 9))
    th = np.stack(np.meshgrid(a, b, indexing="ij"), axis=-1)
    K = np.array([[1.43, 0.2], [0.2, 1.51]])
    m = stiffness_map(h, finger, th, K)
    assert m.grid_shape == (9, 9) and m.K_p.shape == (81, 3, 3)
    ref, ok = api_map(h, finger, th.reshape(-1, 2), K, "point")
    assert np.array_equal(m.assembled, ok)
    assert (~ok).sum() > 5 and ok.sum() > 40              # the grid crosses the workspace boundary
    assert np.allclose(m.K_p[ok], ref[ok], rtol=1e-9, atol=1e-9 * np.abs(ref[ok]).max())
    assert np.all(np.isnan(m.K_p[~ok])) and np.all(np.isnan(m.condition[~ok]))
    # the assembled set is the analytic one of A.16–A.17 (on the elbow-out branch here)
    tt = th.reshape(-1, 2)
    closable = five_bar_closable(tt[:, 0], tt[:, 1])
    assert np.all(closable[m.assembled])
    assert np.all(~m.assembled[~closable])


def test_five_bar_fast_path_equals_pinocchio_backend_on_a_fine_grid():
    h = grasps.hand("five_bar")
    rng = np.random.default_rng(0)
    th = np.column_stack([rng.uniform(0.6, 2.2, 120), rng.uniform(-0.4, 2.2, 120)])
    fast = stiffness_map(h, "left", th, [1.0, 2.0], kind="soft", structural_compliance=[1e-3, 2e-3, 0.1])
    slow = stiffness_map(h, "left", th, [1.0, 2.0], kind="soft", structural_compliance=[1e-3, 2e-3, 0.1],
                         backend="pinocchio")
    assert np.array_equal(fast.assembled, slow.assembled)
    ok = fast.assembled
    assert np.allclose(fast.K_p[ok], slow.K_p[ok], rtol=1e-9, atol=1e-9 * np.abs(slow.K_p[ok]).max())
    assert np.allclose(fast.position[ok], slow.position[ok], atol=1e-12)


@pytest.mark.parametrize("hand_name,finger,kind", [("jpl", "f1", "point"), ("jpl", "thumb", "complete"),
                                                   ("allegro_right_hand", "index", "soft"),
                                                   ("allegro_right_hand", "thumb", "frictionless")])
def test_open_chain_maps_equal_api(hand_name, finger, kind):
    h = grasps.hand(hand_name)
    m_ = len(h.joint_names(finger))
    rng = np.random.default_rng(1)
    th = rng.uniform(0.1, 0.9, size=(25, m_))
    A = rng.normal(size=(m_, m_))
    K = A @ A.T + np.eye(m_)
    Cs = np.diag(np.r_[np.full(3, 1e-4), np.full(3, 1e-2)]) if kind == "complete" else None
    m = stiffness_map(h, finger, th, K, kind=kind, structural_compliance=Cs)
    ref, ok = api_map(h, finger, th, K, kind, Cs)
    assert ok.all() and m.assembled.all()
    assert np.allclose(m.K_p, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    n = {"frictionless": 1, "point": 3, "soft": 4, "complete": 6}[kind]
    assert m.eigenvalues.shape == (25, n)


def test_singular_configuration_is_flagged():
    h = grasps.hand("jpl")
    # joint 3 straight and joint 1 at 0: the f1 finger's point-contact Jacobian is still regular;
    # a frictionless contact cannot be singular, but a "complete" rigid contact (6 rows, 3 joints) always is
    m = stiffness_map(h, "f1", np.array([[0.0, 0.5, 0.3]]), np.eye(3), kind="complete")
    assert m.singular[0] and m.assembled[0] and np.isinf(m.condition[0])


def test_errors():
    h = grasps.hand("five_bar")
    with pytest.raises(pg.InvalidGraspError, match="shape"):
        stiffness_map(h, "left", np.zeros((3, 3)), [1.0, 1.0])
    with pytest.raises(pg.InvalidGraspError, match="joint_stiffness"):
        stiffness_map(h, "left", np.zeros((3, 2)), [1.0, 1.0, 1.0])
    with pytest.raises(pg.InvalidGraspError, match="unknown finger"):
        stiffness_map(h, "middle", np.zeros((3, 2)), [1.0, 1.0])
    with pytest.raises(pg.InvalidGraspError, match="measure"):
        stiffness_map(h, "left", np.radians([[90.0, 45.0]]), [1.0, 1.0]).measure("volume")


def test_write_map_and_command(tmp_path):
    h = grasps.hand("five_bar")
    a = np.radians(np.linspace(35, 125, 12))
    b = np.radians(np.linspace(-20, 125, 10))
    th = np.stack(np.meshgrid(a, b, indexing="ij"), axis=-1)
    m = stiffness_map(h, "left", th, [1.43, 1.51])
    write_map(m, tmp_path / "m.png", tmp_path / "m.npz", "min_eigenvalue")
    write_map(m, None, tmp_path / "m.csv", "condition")
    assert (tmp_path / "m.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    z = np.load(tmp_path / "m.npz")
    assert np.array_equal(z["assembled"], m.assembled) and np.allclose(z["K_p"], m.K_p, equal_nan=True)
    rows = list(csv.reader(open(tmp_path / "m.csv")))
    assert len(rows) == 121 and rows[0][:3] == ["left_theta1", "left_theta2", "assembled"]
    parser = argparse.ArgumentParser(prog="pingrasp map")
    setup_map(parser)
    args = parser.parse_args(["--grid", "15", "--stiffness", "1.43,1.51", "--png", str(tmp_path / "c.png"),
                              "--measure", "condition"])
    assert run_map(args) == 0
    assert (tmp_path / "c.png").is_file() and (tmp_path / "c.npz").is_file()
    bad = parser.parse_args(["--range", "0:10", "--png", str(tmp_path / "d.png")])
    with pytest.raises(pg.PingraspError, match="--range once per joint"):
        run_map(bad)
