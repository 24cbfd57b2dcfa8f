"""Closed loops under attack (issue 13, classes 2 and 3): the five-bar's branch check sees each loop on its own, a
seed on the other branch leaves no trace, and hands and grasps give the serial results from four threads."""

from __future__ import annotations

import threading
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

import pingrasp as pg
from grasps import five_bar_grasp, hand
from test_hostile_support import ROOT

Q0 = {"left_theta1": np.pi / 2, "left_theta2": np.pi / 4, "right_theta1": np.pi / 2, "right_theta2": np.pi / 4}
FIVE_BAR_KE_DIAG = [447.0, 244.0, 0.059]     # examples/five_bar.yaml, 3 significant digits


@lru_cache(maxsize=None)
def _flipped_passive_values(h: pg.Hand) -> dict:
    """Passive values that close both loops of the five-bar at Q0 on the *other* assembly branch (found by
    Newton from seeded guesses, independently of the hand's branch logic)."""
    ls = h.loop_solver
    base = h.values_from_configuration(h.configuration(Q0))[None][:, ls.kin.v_index]
    rng = np.random.default_rng(3)
    V = np.repeat(base, 200, axis=0)                      # 200 random guesses, one batched Newton
    V[:, ls.passive_cols] = rng.uniform(-np.pi, np.pi, (200, len(ls.passive_cols)))
    V, _ = ls.newton(V, iters=100)
    r, Rp = ls.residual(V)
    for i in np.flatnonzero(np.abs(r).max(axis=1) < 1e-10):
        signs = [np.sign(np.linalg.det(Rp[i][k:k + 2, k:k + 2])) for k in (0, 2)]
        if signs == [-s for s in ls.branch_signs]:
            names = [n for lp in h.loops for n in lp.passive]
            return dict(zip(names, V[i, ls.passive_cols]))
    raise AssertionError("no doubly flipped assembly found")


def test_two_flipped_loops_are_rejected_one_by_one():
    """The old check compared the sign of the product of both loops' determinants: two flips cancel."""
    h = hand("five_bar")
    flipped = _flipped_passive_values(h)
    ls = h.loop_solver
    values = h.values_from_configuration(h.configuration(Q0))
    for name, v in flipped.items():
        values[h.idx_v(name)] = v
    V = values[None][:, ls.kin.v_index]
    r, Rp = ls.residual(V)
    assert np.abs(r).max() < 1e-10                                        # a genuine assembly ...
    dets = [np.linalg.det(Rp[0][k:k + 2, k:k + 2]) for k in (0, 2)]
    assert np.sign(np.prod(dets)) == np.prod(ls.branch_signs)             # ... that the product test accepts
    assert not ls.on_branch(Rp)[0] and not ls.assembled(V)[0]             # ... and the per-loop test refuses


def test_a_seed_on_the_other_branch_comes_back_on_the_reference_branch():
    h = hand("five_bar")
    flipped = _flipped_passive_values(h)
    reference = h.configuration(Q0)
    seeded = h.configuration({**Q0, **flipped})                           # passive values seed the solver
    assert np.allclose(seeded, reference, atol=1e-9)
    assert np.array_equal(h.configuration(Q0), reference)                 # and leave no trace


def test_loading_one_grasp_file_does_not_change_another(tmp_path):
    """The wrong branch used to stick to the shared hand: five_bar.yaml's K_e diag [447, 244, 0.059] became
    [6769, 303, 235] after a file seeded on the flipped branch was loaded."""
    example = ROOT / "examples" / "five_bar.yaml"
    before = np.diag(pg.grasp_stiffness(pg.load_grasp(example)).K_e)
    assert np.allclose(before, FIVE_BAR_KE_DIAG, rtol=5e-3)
    flipped = _flipped_passive_values(hand("five_bar"))
    text = example.read_text().replace(
        "q: {", "q: {" + ", ".join(f"{k}: {float(v)!r}" for k, v in flipped.items()) + ", ")
    other = tmp_path / "flipped.yaml"
    other.write_text(text)
    K_other = pg.grasp_stiffness(pg.load_grasp(other)).K_e
    after = np.diag(pg.grasp_stiffness(pg.load_grasp(example)).K_e)
    assert np.array_equal(after, before)
    assert np.allclose(np.diag(K_other), before, rtol=1e-9)               # the seed was rejected


# --------------------------------------------------------------------------------------------
# class 3: four threads on one hand / one grasp
# --------------------------------------------------------------------------------------------

def _from_threads(fn, items, n_threads: int = 4):
    """Results of fn over items from n_threads threads (each in its own order), and any exception raised."""
    out = [[None] * len(items) for _ in range(n_threads)]
    errors = []

    def work(k):
        try:
            for i in np.random.default_rng(k).permutation(len(items)):
                out[k][i] = fn(items[i])
        except Exception as exc:  # noqa: BLE001 - reported by the test
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(n_threads)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not any(t.is_alive() for t in threads), "a thread hangs"
    assert not errors, errors
    return out


def _mimic_hand():
    import tempfile
    from fixtures.mimic_hand import mimic_hand_urdf
    return pg.Hand.from_urdf(mimic_hand_urdf(Path(tempfile.mkdtemp(prefix="pingrasp-mimic-"))))


@pytest.mark.parametrize("name", ["five_bar", "allegro_right_hand", "mimic"])
def test_one_hand_from_four_threads(name):
    h = _mimic_hand() if name == "mimic" else hand(name)
    rng = np.random.default_rng(11)
    if name == "five_bar":
        th = np.radians(np.column_stack([rng.uniform(65, 90, 10), rng.uniform(0, 110, 10)]))
        items = [{"left_theta1": a, "left_theta2": b, "right_theta1": b + 0.7, "right_theta2": a - 0.9}
                 for a, b in th]
        finger = "right"
    else:
        items = [rng.uniform(0.1, 0.6, len(h.actuated_joint_names)) for _ in range(25)]
        finger = h.finger_names[0]

    def fn(q):
        try:
            return h.fingertip_jacobian_derivative(q, finger), h.configuration(q)
        except pg.SingularConfigurationError:
            return "singular"

    serial = [fn(q) for q in items]
    for results in _from_threads(fn, items):
        for a, b in zip(serial, results):
            if isinstance(a, str):
                assert b == a
            else:
                assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert all(np.array_equal(a[0], fn(q)[0]) for a, q in zip(serial[:3], items[:3]) if not isinstance(a, str))


def test_one_grasp_from_four_threads():
    g = five_bar_grasp()
    work = [("K", s) for s in (0.5, 1.0, 2.0)] + [("var", s) for s in (1e-3, -2e-3)] + [("slip", s) for s in (0.1, 0.3)]

    def fn(item):
        kind, s = item
        if kind == "K":
            return pg.grasp_stiffness(g, joint_stiffness=s * np.asarray(g.joint_stiffness)).K_e
        if kind == "var":
            return pg.stiffness_variation(g, [s, 0.0, -s, 0.0]).dK_e
        return pg.slip_analysis(g, [0.0, s, 0.0], mu=0.8).alpha

    serial = [fn(w) for w in work]
    for results in _from_threads(fn, work):
        assert all(np.array_equal(a, b) for a, b in zip(serial, results))
