"""``pg.grasp_sliding(..., model="linearized")`` while sliding, against an independent implicit return mapping
(tests/grasp_sliding_linearized_oracle.py: the two nappes ‖f_t‖ ± a m_n ≤ μ f_n of each soft contact as separate
faces, the slip in the active faces' normal cone, complementarity face by face; no code of ``pingrasp.sliding``).

The tolerances follow tests/test_grasp_sliding_exact.py (``_compare``): halving the oracle's step h halves its
distance to ``grasp_sliding`` (ratio 0.4–0.6), and the library agrees with the Richardson extrapolation
2·ref(h/2) − ref(h) to about three times the remainder measured at (h, h/2), each tolerance at most 1/5 of the raw
error of ref(h/2). The onsets before any slip are exact in both; later onsets are compared after extrapolation."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_sliding_exact_oracle import richardson
from grasp_sliding_linearized_oracle import LinearizedOracle
from grasps import allegro_grasp
from test_grasp_sliding_exact import _compare, _quiet, _random_matrix_case

import pingrasp as pg


def _linearized_case(seed):
    """The Ex. 3.2 matrix case of ``seed`` with max_load's limit on the linearized surface."""
    g, mu, d, _ = _random_matrix_case(seed)
    return g, mu, d, pg.max_load(g, d, mu=mu, m_max=0.02, model="linearized").magnitude


# seed: (x_tol, f_tol, s_tol) at 3× the measured Richardson remainders (below)
_MATRIX = {0: (9e-5, 3e-5, 1e-4), 3: (2e-7, 1e-8, 4e-6), 4: (8e-6, 3e-8, 1.2e-5), 8: (4e-6, 4e-8, 2.1e-5),
           9: (3e-7, 4e-9, 2.3e-6)}


@pytest.mark.parametrize("seed", sorted(_MATRIX))
def test_linearized_matrix_grasp_against_the_oracle(seed):
    """Ex. 3.2 as matrices (G ≠ 0), seeded preloads, μ and load direction, the load to twice max_load's linearized
    limit: one contact slides on one nappe (seed 0: contact 0, then contact 1 at τ = 1.71227). Measured at
    h = 1/20, 1/40: e(h/2)/e(h) = 0.497–0.505; raw error e(h/2) 3.9e-6–6.1e-4 of the motion; Richardson remainder
    of the motion 3.0e-5 (seed 0), 5.2e-8, 2.6e-6, 1.3e-6, 7.9e-8 (seeds 3, 4, 8, 9); of the slip 3.0e-5,
    1.2e-6, 3.9e-6, 6.9e-6, 7.6e-7; seed 0's second onset 8e-9. (Seed 5's second onset lies 3e-3 before the
    path's end, where the remainder, 1.8e-5 against e(h/2) = 9.3e-5, is no longer below a fifth of the raw error.)"""
    g, mu, d, t = _linearized_case(seed)
    path = np.outer([0, t, 2 * t], d)
    r = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, model="linearized", tol=1e-11)
    assert r.status == "ok" and r.events[0].kind == "slip"
    assert abs(r.events[0].tau - 1) < 0.05                       # eq. 4.5 ≈ exact here (no K_J: matrix grasp)
    o = LinearizedOracle(g, mu, 0.02)
    coarse, fine = o.run(20, load=path), o.run(40, load=path)
    x_tol, f_tol, s_tol = _MATRIX[seed]
    _compare(r, coarse, fine, x_tol=x_tol, f_tol=f_tol, s_tol=s_tol, tau_tol=3e-8)
    # one nappe per sliding contact: the other inside, no edge
    assert all(k == "on" for _, k, _ in fine.face_events) and len(fine.face_events) == len(r.events)


def _edge_path():
    """Seed 3 loaded to 1.1× its limit (contact 1 slides on its − nappe, m_n < 0), then a growing force along y:
    contact 1's m_n relaxes to 0 while it slides, and its load reaches the rim (both nappes active)."""
    g, mu, d, t = _linearized_case(3)
    e = np.zeros(6)
    e[1] = np.abs(t * d).max()
    return g, mu, np.vstack([0 * d, 1.1 * t * d, 1.1 * t * d + 2.5 * e, 1.1 * t * d + 3.3 * e])


def _torsion_ratio(r, g, mu, contact):
    a = mu * g.contacts[contact].wrench[2] / 0.02
    return a * r.friction_load[:, contact, 2] / (mu * r.normal_force[:, contact])


def test_linearized_edge_while_sliding_against_the_oracle():
    """The load of a sliding contact reaches the edge of the linearized surface (the rim m_n = 0, ‖f_t‖ = μ f_n,
    where both nappes are active and the slip is any non-negative combination of their normals) and slides on
    it: in the oracle the + nappe joins at τ = 2.2695520 (h = 1/20), 2.2695519 (1/40), 2.2695519 (1/80):
    Richardson 2.26955188 (remainder 2e-9 at the next halving); grasp_sliding reports no event there (face changes
    of a sliding contact are none) and its m_n is 0 from that τ on (to 1e-6 in τ, on the path cut just before and
    just after it). Measured: e = 3.1e-4 → 1.6e-4 of the motion, Richardson remainder 4.0e-6 of the motion,
    4.6e-7 of the force scale, 4.7e-6 of the slip (4.7e-7, 5.5e-8, 5.6e-7 at (1/40, 1/80))."""
    g, mu, path = _edge_path()
    r = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, model="linearized", tol=1e-11)
    assert r.status == "ok" and [(e.kind, e.contact) for e in r.events] == [("slip", 1)]
    o = LinearizedOracle(g, mu, 0.02)
    coarse, fine = o.run(20, load=path), o.run(40, load=path)
    _compare(r, coarse, fine, x_tol=1.2e-5, f_tol=1.5e-6, s_tol=1.5e-5, tau_tol=1e-8)
    for run in (coarse, fine):
        assert [(k, c) for _, k, c in run.face_events] == [("on", (1, -1)), ("on", (1, 1))]
    tau = float(richardson(coarse.face_events[1][0], fine.face_events[1][0]))
    assert abs(tau - 2.26955188) < 1e-7
    ratio = _torsion_ratio(r, g, mu, 1)
    assert ratio[2] < -0.05 and abs(ratio[3]) < 1e-12 and r.sliding[3, 1]             # on the rim at the end
    F = r.forces[3, 1]
    assert abs(np.hypot(F[0], F[1]) - mu * F[2]) < 1e-12 * mu * F[2]

    def cut(u):                                         # the path to τ = 2 + u
        return np.vstack([path[:3], path[2] + u * (path[3] - path[2])])
    before, after = (pg.grasp_sliding(g, cut(tau - 2 + s), mu=mu, m_max=0.02, model="linearized") for s in
                     (-1e-6, 1e-6))
    assert _torsion_ratio(before, g, mu, 1)[-1] < -1e-8 and abs(_torsion_ratio(after, g, mu, 1)[-1]) < 1e-12


def _allegro():
    g = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    return g, np.random.default_rng(3).normal(size=6)


def test_linearized_allegro_load_path_against_the_oracle():
    """The Allegro grasp (soft, point, soft, soft; μ = 1.5, m_max = 0.2) under a growing load to 0.4 (3.6×
    max_load's linearized limit): contacts 3, 2 and 0 slide in turn, each on its − nappe. Measured at h = 1/20,
    1/40 per sample: e = 3.6e-3 → 1.8e-3 of the motion (ratio 0.499); Richardson remainder 3.8e-5 of the motion,
    2.6e-4 of the force scale, 1.7e-4 of the slip (3.4e-6, 1.3e-5, 3.8e-6 at (1/40, 1/80)), the later onsets to
    3.6e-5 in τ."""
    g, d = _allegro()
    path = np.outer(np.linspace(0, 0.4, 5), d)
    r = _quiet(pg.grasp_sliding, g, path, mu=1.5, m_max=0.2, model="linearized", tol=1e-11)
    assert r.status == "ok" and [(e.kind, e.contact) for e in r.events] == [("slip", 3), ("slip", 2), ("slip", 0)]
    o = LinearizedOracle(g, 1.5, 0.2)
    coarse, fine = o.run(20, load=path), o.run(40, load=path)
    _compare(r, coarse, fine, x_tol=1.2e-4, f_tol=8e-4, s_tol=5e-4, tau_tol=1.2e-4)
    assert [c for _, _, c in fine.face_events] == [(3, -1), (2, -1), (0, -1)]


def test_linearized_allegro_rim_is_no_collapse():
    """The Allegro path of the test above continued to 0.45: in the oracle contact 0's + nappe joins at load
    ≈ 0.4007 (its load reaches the rim, m_n = 0, while contacts 2 and 3 slide on their − nappes) and the grasp
    slides on: the state at 0.45 converges (e = 6e-6 → 4e-6 of the motion between h = 1/20, 1/40, 1/80 per
    sample; the slips grow from 0.114 to 0.138, no fold). grasp_sliding used to stop there with status
    "collapsed": the four faces {(0, +), (0, −), (2, −), (3, −)} solve its complementarity problem with
    s = (1.5, 2.7, 2.5, 2.4)·1e-3 > 0 and no face left outside, but the set's det(−M), normalised by
    Hadamard's/Cauchy–Binet's bound, is 3.2e-6 (the two nappes of contact 0 have nearly parallel rows: a_± and
    b_± differ only in the torsion entry ±a), and a set that was not sliding before was refused under 1e-5.
    A new set is now refused only at rounding level (1e-9, grasp_run._ENTER) and collapses at 1e-5 of its
    starting det, like any other."""
    g, d = _allegro()
    path = np.outer([0, 0.1, 0.2, 0.3, 0.4, 0.45], d)
    r = _quiet(pg.grasp_sliding, g, path, mu=1.5, m_max=0.2, model="linearized", tol=1e-11)
    o = LinearizedOracle(g, 1.5, 0.2)
    coarse, fine = o.run(20, load=path), o.run(40, load=path)
    assert [c for _, k, c in fine.face_events] == [(3, -1), (2, -1), (0, -1), (0, 1)]
    assert r.status == "ok", r.message
    sx = np.abs(r.dx_b).max()
    assert np.abs(richardson(coarse.dx_b, fine.dx_b) - r.dx_b).max() < 1e-4 * sx


def test_the_linearized_comparison_can_fail():
    """Wrong references miss by far more than the tolerances above: grasp_sliding's ellipse model against the
    linearized oracle, and the oracle with a non-associative flow (the torsion entry of each nappe's normal k·a
    instead of a) against grasp_sliding's linearized model. Measured on seed 0: the ellipse 0.99 of the motion
    off (1.1e4× the tolerance), k = 1.5 0.57 (6e3×); on the edge path (the torsion slip only before the rim):
    the ellipse 2.4e-3 (200×), k = 0.5 1.0e-3 (85×; k = 1.5 3.4e-4, 28×)."""
    g, mu, d, t = _linearized_case(0)
    path = np.outer([0, t, 2 * t], d)
    lin = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, model="linearized", tol=1e-11)
    ell = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, model="ellipse", tol=1e-11)
    sx = np.abs(lin.dx_b).max()
    o = LinearizedOracle(g, mu, 0.02)
    right = richardson(o.run(20, load=path).dx_b, o.run(40, load=path).dx_b)
    assert np.abs(right - lin.dx_b).max() < _MATRIX[0][0] * sx
    assert np.abs(right - ell.dx_b).max() > 100 * _MATRIX[0][0] * sx
    w = LinearizedOracle(g, mu, 0.02, flow_torsion=1.5)
    wrong = richardson(w.run(20, load=path).dx_b, w.run(40, load=path).dx_b)
    assert np.abs(wrong - lin.dx_b).max() > 30 * _MATRIX[0][0] * sx

    g, mu, path = _edge_path()
    lin = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, model="linearized", tol=1e-11)
    sx = np.abs(lin.dx_b).max()
    for bad in (pg.grasp_sliding(g, path, mu=mu, m_max=0.02, model="ellipse", tol=1e-11).dx_b,
                richardson(*(LinearizedOracle(g, mu, 0.02, flow_torsion=0.5).run(n, load=path).dx_b
                             for n in (20, 40)))):
        assert np.abs(bad - lin.dx_b).max() > 50 * 1.2e-5 * sx
