"""Numerics of ``pg.grasp_sliding`` (issue 10 item 5): the states are formed from well-conditioned maps, so the
sliding right-hand side stays smooth however far the contacts slide (docs/grasp-sliding.md, "Numerics").

A load path on the Allegro grasp along which the thumb, sliding, spins the object with it: before the fix the
contact forces were the difference of terms 10⁵ times larger, their rounding (up to 1e-6 N) made the right-hand
side rough, LSODA's steps per segment grew about 5× per segment and the run spent its budget of 10⁵ evaluations
short of the path's end."""

from __future__ import annotations

import warnings
from decimal import Decimal, localcontext

import numpy as np
from grasps import allegro_grasp

import pingrasp as pg
from pingrasp.friction.examples import example_4_3

MU, M_MAX = 1.5, 0.2


def _quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        return fn(*a, **k)


def _spinning_thumb_path(fraction: float, n: int):
    """The reviewer's path (41 samples to 4× max_load's limit; the thumb slides from τ = 20.23 on), cut at
    ``fraction`` of its length and sampled at ``n`` points (the same straight load path)."""
    g = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    d = np.random.default_rng(1).normal(size=6) * [1, 1, 1, 0.02, 0.02, 0.02]
    limit = pg.max_load(g, d, model="ellipse", mu=MU, m_max=M_MAX).magnitude
    return g, np.outer(np.linspace(0, 4 * limit * fraction, n), d), 40 * fraction / (n - 1)


def test_a_spinning_thumb_stays_cheap_and_converged():
    """To τ = 24 of the 41-sample path (the thumb has slid 0.21 rad, the object turned with it): within 4000
    evaluations (it takes 468; before: the 10⁵ budget ran out at τ ≈ 24), the same as tol=1e-12 to 1e-8
    relative (measured 7e-10), the events at the same τ (5e-10) and the applied load carried exactly."""
    g, path, per_sample = _spinning_thumb_path(24 / 40, 5)
    r = _quiet(pg.grasp_sliding, g, path, mu=MU, m_max=M_MAX, max_evaluations=4000)
    ref = _quiet(pg.grasp_sliding, g, path, mu=MU, m_max=M_MAX, tol=1e-12, max_evaluations=20_000)
    assert r.status == ref.status == "ok", r.message
    assert [(e.kind, e.contact) for e in r.events] == [("slip", 2), ("slip", 1), ("slip", 3)]
    taus = np.array([e.tau for e in r.events]) * per_sample           # in samples of the 41-sample path
    assert np.allclose(taus, [9.901016, 12.886211, 20.232584], atol=1e-6)
    assert np.abs(taus - np.array([e.tau for e in ref.events]) * per_sample).max() < 1e-8
    assert np.abs(r.slip[-1, 3, 5]) > 0.2                              # the thumb's torsion slip (rad)
    assert np.abs(r.dx_b - ref.dx_b).max() < 1e-8 * np.abs(ref.dx_b).max()
    assert np.abs(r.slip - ref.slip).max() < 1e-8 * np.abs(ref.slip).max()
    assert np.abs(r.forces - ref.forces).max() < 1e-8 * np.abs(ref.forces).max()
    assert r.equilibrium.max() < 1e-13 and np.array_equal(r.load, path)


def test_the_state_is_smooth_in_the_slips():
    """The model is affine in the slips: at τ = 22 of that path (the thumb slid 0.05 rad), a slip change of
    1e-14 changes the contact forces by S·δσ to rounding of the forces themselves (1e-14 N), not of the terms
    that cancel in them (the old evaluation: 1.4e-7 N)."""
    from pingrasp.sliding.grasp_sliding import Model

    g, path, _ = _spinning_thumb_path(22 / 40, 5)
    r = _quiet(pg.grasp_sliding, g, path, mu=MU, m_max=M_MAX)
    assert r.status == "ok" and np.abs(r.slip[-1, 3, 5]) > 0.05
    model = Model(g, "exact", np.zeros(6, dtype=bool), path, np.zeros_like(path), np.zeros((5, g.n_joints)))
    E = g.contact_matrices.H.T.reshape(len(g.contacts), 6, -1)          # contact coordinates per transmitted row
    sigma = np.linalg.lstsq(E.reshape(-1, E.shape[-1]), r.slip[-1].ravel(), rcond=None)[0]
    lam, S = model.state(sigma, 3, 1.0)[3], model.rates(3)[2]
    assert np.abs(np.einsum("idn,n->id", E, lam) + np.array([c.wrench for c in g.contacts]) - r.forces[-1]).max() < 1e-9
    rng = np.random.default_rng(7)
    for _ in range(10):
        step = 1e-14 * rng.normal(size=sigma.size)
        change = model.state(sigma + step, 3, 1.0)[3] - lam - S @ step
        assert np.abs(change).max() < 1e-13 * max(np.abs(lam).max(), 1.0)


def _solve_decimal(A, B):
    """A⁻¹B by Gauss–Jordan elimination with partial pivoting, in the current decimal context (lists of rows)."""
    n = len(A)
    M = [list(a) + list(b) for a, b in zip(A, B)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(M[r][c]))
        M[c], M[p] = M[p], M[c]
        for r in range(n):
            if r != c and M[r][c] != 0:
                f = M[r][c] / M[c][c]
                M[r] = [a - f * b for a, b in zip(M[r], M[c])]
    return [[v / M[i][i] for v in M[i][n:]] for i in range(n)]


def test_slip_map_against_extended_precision():
    """S (the contact force change per unit slip, the object re-balanced) against the Schur form of the module
    docstring, S = L_s − L_x K_e⁻¹ F_s with the object held first, evaluated in 50-digit arithmetic from the same
    float matrices: 1e-13 relative (measured 2.5e-15). The Schur form in floats is 3e-8 relative off."""
    from pingrasp.sliding.grasp_sliding import Model
    from pingrasp.stiffness import stiffness_terms

    g, path, _ = _spinning_thumb_path(1 / 40, 2)
    terms = stiffness_terms(g, second_order=True)
    m, kkt = terms.m, terms.kkt_matrix(np.asarray(g.joint_stiffness))
    n = kkt.shape[0] - m
    with localcontext() as ctx:
        ctx.prec = 50

        def dec(A):
            return [[Decimal(float(v)) for v in row] for row in np.atleast_2d(A)]

        def mul(A, B):
            return [[sum((a * b for a, b in zip(row, col)), Decimal(0)) for col in zip(*B)] for row in A]

        N = dec(terms.N)
        ZN = _solve_decimal(dec(kkt), N)                                         # 𝒦⁻¹N
        Zs = _solve_decimal(dec(kkt), dec(np.eye(m + n)[:, m:]))                 # 𝒦⁻¹[0; I]
        K_e = [[w - v for w, v in zip(rw, rv)] for rw, rv in zip(dec(terms.W_xx), mul(list(zip(*N)), ZN))]
        F_s = mul(list(zip(*N)), Zs)
        KF = _solve_decimal(K_e, F_s)
        S_ref = np.array([[float(a + b) for a, b in zip(ra, rb)] for ra, rb in zip(Zs[m:], mul(ZN[m:], KF))])
    model = Model(g, "exact", np.zeros(6, dtype=bool), path, np.zeros_like(path), np.zeros((2, g.n_joints)))
    assert np.abs(model.rates(0)[2] - S_ref).max() < 1e-13 * np.abs(S_ref).max()


def test_an_absorbed_slip_is_absorbed_exactly():
    """Ex. 4.3 (two soft fingers, one sliding: the object turns with it): the slips' map S gives S b = 0 exactly,
    so even the collapse test of before the absorbed-slip check (Hadamard's ratio alone) finds the collapse at
    the onset. With S from the Schur form, a S b was rounding noise (4e-15) and that run integrated its inverse
    until the budget ran out."""
    from pingrasp.sliding.grasp_run import GraspRun

    def hadamard_only(self, a, b, A, S):
        M = a[A] @ S @ b[A].T
        return float(np.linalg.det(-M) / max(np.prod(np.linalg.norm(M, axis=1)), 1e-300))

    d = np.array([1.0, 0, 0.3, 0, 0, 0.02])
    ml = pg.max_load(example_4_3(), d, model="ellipse", mu=0.7, m_max=1.4 / 3)
    original = GraspRun.conditioning
    GraspRun.conditioning = hadamard_only
    try:
        r = _quiet(pg.grasp_sliding, example_4_3(), np.outer([0, 1.06], d), mu=0.7, m_max=1.4 / 3,
                   max_evaluations=3000)
    finally:
        GraspRun.conditioning = original
    assert r.status == "collapsed" and [e.kind for e in r.events] == ["slip", "collapse"]
    assert abs(r.onset_load @ d / (d @ d) - ml.magnitude) < 1e-9 * ml.magnitude


def test_a_pause_while_sliding_is_a_stick_and_changes_nothing():
    """A repeated load sample (a pause) while a contact slides: the contact sticks for the pause and slips again
    when the load resumes, and every sample after it equals the same path without the pause. Before, the sliding
    contact sat on its surface with zero rate through the pause, the sticking search nudged by 1e-9 per step and
    the run spent its 10⁵ evaluations (status "failed", NaN after the pause)."""
    from test_grasp_sliding_exact import _random_matrix_case
    g, mu, d, t = _random_matrix_case(0)
    for stiffness in ("exact", "first_order"):
        plain = pg.grasp_sliding(g, np.outer([0, t, 1.5 * t, 2 * t], d), mu=mu, m_max=0.02, stiffness=stiffness)
        paused = pg.grasp_sliding(g, np.outer([0, t, 1.5 * t, 1.5 * t, 2 * t], d), mu=mu, m_max=0.02,
                                  stiffness=stiffness)
        assert paused.status == plain.status == "ok"
        assert [(e.kind, e.contact, e.tau) for e in paused.events] == [("slip", 0, plain.events[0].tau),
                                                                       ("stick", 0, 2.0), ("slip", 0, 3.0)]
        keep = [0, 1, 2, 4]
        for name in ("dx_b", "forces", "slip"):
            a, b = getattr(paused, name)[keep], getattr(plain, name)
            assert np.abs(a - b).max() <= 1e-9 * np.abs(b).max(), name
        assert not paused.sliding[3].any() and paused.sliding[4, 0]
