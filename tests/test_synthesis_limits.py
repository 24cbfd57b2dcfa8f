"""Limits and hostile input of :func:`pingrasp.synthesize` and :func:`pingrasp.identify_joint_stiffness`
(issue 13, items 5 and 6).

* Item 5: ``time_limit`` overran up to 6x (a single proxsuite solve of 2-10 s once cuts piled up: proxsuite 0.8 has
  no time limit of its own). Now a solve near the deadline runs in chunks of outer iterations with the clock
  checked between them (:class:`~pingrasp.synthesis.cut_qp.IterationBudget`), and the cut pool has a hard cap.
* Item 6: scalar arguments given as None, strings or NaN, bounds of the wrong length and complex input raised
  plain Python errors (or were cast to real with only numpy's ComplexWarning); now
  :class:`~pingrasp.errors.InvalidGraspError` naming the argument.
"""

from __future__ import annotations

import dataclasses
import time
import warnings

import numpy as np
import pytest

import pingrasp as pg
from grasps import allegro_grasp, five_bar_grasp
from pingrasp.synthesis.cut_qp import CutPool, QPProblem, QPSettings, solve_qp
from pingrasp.synthesis.subproblem import CutQP, IterationBudget
from pingrasp.synthesis.pattern import FreeEntries
from pingrasp.synthesis.tolerances import TOLERANCES

warnings.filterwarnings("ignore", category=pg.GraspWarning)


def _degenerate_qp(seed=0, n=40, nc=120):
    """A QP that proxsuite 0.8 cannot solve: 120 nearly parallel constraint rows in 5 groups (cosines 1 − 1e-14),
    almost no curvature. It runs to max_iter = 400 outer iterations (~33,000 inner ones)."""
    rng = np.random.default_rng(seed)
    V = rng.normal(size=(5, n))
    C = np.repeat(V, nc // 5, axis=0) + 1e-7 * rng.normal(size=(nc, n))
    C /= np.linalg.norm(C, axis=1)[:, None]
    M = rng.normal(size=(n, 3))
    H = M @ M.T + 1e-8 * np.eye(n)
    l = np.repeat(rng.normal(size=5), nc // 5) + 1e-7 * rng.normal(size=nc)
    return QPProblem(H=H, g=rng.normal(size=n), C=C, l=l)


def test_degenerate_qp_is_slow_without_a_schedule():
    """The reproducer: its outer iterations take ~30-60 inner ones each, and without a schedule it runs to
    proxsuite's iteration limit (400 outer iterations, ~30,000 inner ones: 2-6 s here; 30 of them in this test),
    which a time limit could not interrupt."""
    prob = _degenerate_qp()
    sol = solve_qp(prob, QPSettings(eps_abs=1e-10, max_iter=30, max_iter_in=100, warm_start=True, precondition=False),
                   np.zeros(prob.n))
    assert sol.status == "max_iter" and sol.outer_iterations == 30 and sol.iterations > 20 * 30


def test_solve_qp_schedule_stops_a_degenerate_solve_at_the_deadline():
    prob = _degenerate_qp()
    budget = IterationBudget(TOLERANCES.qp)
    settings = QPSettings(eps_abs=1e-10, max_iter=400, max_iter_in=100, warm_start=True, precondition=False)
    d = prob.n + prob.n_in
    for limit in (0.01, 0.03):
        t0 = time.perf_counter()
        deadline = t0 + limit
        sol = solve_qp(prob, settings, np.zeros(prob.n),
                       schedule=lambda: budget.chunk(d, deadline - time.perf_counter()))
        wall = time.perf_counter() - t0
        assert sol.status == "time_limit" and sol.outer_iterations < 400
        assert wall <= 1.5 * limit + 0.01, (limit, wall, sol.outer_iterations)


def test_schedule_in_one_chunk_is_the_plain_solve():
    """Far from a deadline the schedule returns the configured limits: the solve is the unscheduled one, bit for
    bit (so that runs without a tight time limit do not change)."""
    rng = np.random.default_rng(3)
    n, nc = 12, 20
    M = rng.normal(size=(n, n))
    prob = QPProblem(H=M @ M.T + np.eye(n), g=rng.normal(size=n), C=rng.normal(size=(nc, n)), l=rng.normal(size=nc) - 2)
    settings = QPSettings(eps_abs=1e-10, max_iter=400, max_iter_in=100)
    budget = IterationBudget(TOLERANCES.qp)
    a = solve_qp(prob, settings)
    b = solve_qp(prob, settings, schedule=lambda: budget.chunk(n + nc, 100.0))
    assert a.status == b.status == "solved" and a.iterations == b.iterations
    assert np.array_equal(a.x, b.x) and np.array_equal(a.z, b.z)


def test_cut_qp_step_keeps_its_deadline():
    """CutQP.solve_step on the degenerate QP (posed as a synthesis step): returns (a failed QP) at its deadline."""
    prob = _degenerate_qp(seed=0, n=21, nc=120)
    p = FreeEntries(np.ones((6, 6), bool))
    qp = CutQP(p, 1.0, 1e-3, deadline=time.perf_counter() + 0.03)
    qp.pool.rows, qp.pool.levels = prob.C, prob.l
    qp.pool.vectors, qp.pool.norms = np.ones((120, 6)), np.ones(120)
    qp.pool.duals = np.zeros(120)
    t0 = time.perf_counter()
    z = qp.solve_step(prob.H, prob.g, np.full(21, -np.inf), np.full(21, np.inf), np.zeros(21))
    assert z is None and qp.qp_solves >= 1          # no solution in the time: a failed QP, as the callers expect
    assert time.perf_counter() - t0 <= 0.06


@pytest.mark.parametrize("target", ["diag", "indefinite"])
def test_time_limit_holds_on_the_allegro_hand(target):
    """Allegro (16 joints, 136 free entries with full coupling), PD-active targets, time_limit = 0.2 s: the run
    ends within 10 % of the limit (the margin of 0.05 s covers a loaded test machine; before the fix, single
    runs took 0.25-0.31 s here, and up to 5x the limit at time_limit = 2)."""
    g = allegro_grasp(seed=1)
    K_e = pg.grasp_stiffness(g).K_e
    if target == "diag":
        K_d = np.diag(np.diag(K_e))
    else:
        w, V = np.linalg.eigh(K_e)
        w[0] = -0.5 * abs(w[1])
        K_d = V @ np.diag(w) @ V.T
    t0 = time.perf_counter()
    r = pg.synthesize(g, K_d, coupling="full", r_c=0.05, time_limit=0.2)
    wall = time.perf_counter() - t0
    assert r.status in ("exact", "closest")
    assert np.linalg.eigvalsh(r.K_theta)[0] >= 1e-3 * np.mean(np.diag(g.joint_stiffness)) * (1 - 1e-9)
    assert wall <= 1.1 * 0.2 + 0.05, wall


def test_cut_pool_has_a_hard_cap():
    """The pool never holds more than max_rows cuts; the newest cuts stay (they cut off the current iterate)."""
    tol = dataclasses.replace(TOLERANCES.qp, min_max_rows=5, max_rows_per_variable=1)
    p = FreeEntries(np.ones((3, 3), bool))
    pool = CutPool(p, 1.0, 0.1, tol)
    rng = np.random.default_rng(0)
    for _ in range(6):
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        K = Q @ np.diag([0.01, 0.02, 3.0]) @ Q.T
        added = pool.add(K, 0.5)
        assert len(pool) <= pool.max_rows == 6
        lam, V = np.linalg.eigh(K)
        # the newest cuts include those on the eigenvectors of K's two low eigenvalues
        for k in (0, 1):
            v = V[:, k]
            assert np.max(np.abs(pool.vectors[-added:] @ v)) > 1 - 1e-12
    assert pool.n_added > len(pool)
    assert pool.rows.shape == (len(pool), p.n) and pool.duals.shape == (len(pool),)


def test_default_max_rows_are_far_above_ordinary_pools():
    """Ordinary runs keep at most ~11 cuts per free entry on 4-joint hands (106 for 10 entries): the cap (128 there)
    does not bind; on a 16-joint hand (136 entries) it is 544."""
    assert CutPool(FreeEntries(np.ones((4, 4), bool)), 1.0, 0.1).max_rows == 128
    assert CutPool(FreeEntries(np.ones((16, 16), bool)), 1.0, 0.1).max_rows == 544


# --------------------------------------------------------------------------------------------------------
# item 6: bad arguments name themselves
# --------------------------------------------------------------------------------------------------------

def _five():
    g = five_bar_grasp(seed=0)
    return g, pg.grasp_stiffness(g).K_e


@pytest.mark.parametrize("kwargs,word", [
    (dict(time_limit=None), "time_limit"),
    (dict(time_limit="abc"), "time_limit"),
    (dict(time_limit=float("nan")), "time_limit"),
    (dict(time_limit=-1.0), "time_limit"),
    (dict(time_limit=0), "time_limit"),
    (dict(pd_margin="abc"), "pd_margin"),
    (dict(pd_margin=[0.1]), "pd_margin"),
    (dict(pd_margin=1j), "pd_margin"),
    (dict(regularization="abc"), "regularization"),
    (dict(regularization=None), "regularization"),
    (dict(regularization=-1.0), "regularization"),
    (dict(max_iter=-1), "max_iter"),
    (dict(max_iter=2.5), "max_iter"),
    (dict(effort_rounds="3"), "effort_rounds"),
    (dict(bounds=([1.0, 2.0], None)), "bounds"),
    (dict(bounds=(None, [1.0, 2.0, 3.0, 4.0, 5.0])), "bounds"),
    (dict(bounds=(None, np.ones((2, 2)))), "bounds"),
    (dict(bounds=("low", None)), "bounds"),
    (dict(bounds=0.5), "bounds"),
    (dict(bounds=(0.1 + 1j, None)), "bounds"),
    (dict(r_c=1j), "r_c"),
    (dict(r_c="abc"), "r_c"),
])
def test_bad_scalar_and_bound_arguments_raise_invalid_grasp_error(kwargs, word):
    g, K_d = _five()
    with pytest.raises(pg.InvalidGraspError, match=word):
        pg.synthesize(g, K_d, **kwargs)


def test_wrong_bound_length_says_how_many():
    g, K_d = _five()
    with pytest.raises(pg.InvalidGraspError, match="length 4"):
        pg.synthesize(g, K_d, bounds=([1.0, 2.0], None))


def test_complex_target_and_weights_are_refused_without_a_numpy_warning():
    g, K_d = _five()
    with warnings.catch_warnings():
        warnings.simplefilter("error")           # numpy's ComplexWarning would be an error here
        with pytest.raises(pg.InvalidGraspError, match="K_desired must be real"):
            pg.synthesize(g, K_d + 1e-3j)
        with pytest.raises(pg.InvalidGraspError, match="weights must be real"):
            pg.synthesize(g, K_d, weights=np.ones((3, 3)) * (1 + 1j))
        with pytest.raises(pg.InvalidGraspError, match="K_desired must be real"):
            pg.closed_form_synthesis(g, K_d.astype(complex))


def test_valid_numbers_in_other_types_are_accepted():
    """numpy scalars, ints and inf (no time limit) are fine."""
    g, K_d = _five()
    r = pg.synthesize(g, K_d, time_limit=np.float64(5.0), pd_margin=np.float32(0.01), regularization=0,
                      max_iter=np.int64(20), bounds=(np.zeros(4), 100))
    assert r.status == "exact"
    assert pg.synthesize(g, K_d, time_limit=float("inf")).status == "exact"


@pytest.mark.parametrize("kwargs,word", [
    (dict(pd_margin="abc"), "pd_margin"),
    (dict(pd_margin=-1.0), "pd_margin"),
    (dict(max_cuts=-1), "max_cuts"),
    (dict(max_cuts=None), "max_cuts"),
])
def test_identification_bad_arguments(kwargs, word):
    D = np.random.default_rng(0).normal(size=(6, 2))
    with pytest.raises(pg.InvalidGraspError, match=word):
        pg.identify_joint_stiffness(D @ np.diag([2.0, 1.0]), D, **kwargs)


def test_identification_refuses_complex_data():
    D = np.random.default_rng(0).normal(size=(6, 2))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(pg.InvalidGraspError, match="torques must be real"):
            pg.identify_joint_stiffness(D.astype(complex), D)
        with pytest.raises(pg.InvalidGraspError, match="reference must be real"):
            pg.identify_joint_stiffness(D, D, reference=np.eye(2) * 1j)
