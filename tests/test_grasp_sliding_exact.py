"""``pg.grasp_sliding(..., stiffness="exact")`` (G and the W terms of ``pg.stiffness_terms``) against an independent
implicit return mapping (tests/grasp_sliding_exact_oracle.py: the full stationarity system of the Lagrangian solved
as written, backward-Euler steps of the normality rule; no code of ``pingrasp.sliding``).

How the tolerances are set. The reference is first-order in its step h: the test asserts that halving h halves
its distance to ``grasp_sliding`` (ratio 0.4–0.6, so it converges *to the library's answer*), then compares the
library with the Richardson extrapolation 2·ref(h/2) − ref(h), whose remainder is O(h²). Each tolerance is about
three times the remainder measured at (h, h/2) (it shrinks 3–6× more at (h/2, h/4): the extrapolation is
asymptotic) and at most 1/5 of the raw error of ref(h/2): a model difference of a fifth of the
discretisation error fails. Dropping G (or G and the W terms) from the reference fails by 10³–10⁵ times the
tolerance (``test_the_comparison_can_fail``: 4 % and 11 % of the motion on the matrix grasp, 15 % on the Allegro)."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from grasp_sliding_exact_oracle import ExactOracle, richardson
from grasps import allegro_grasp, ex32_grasp
from test_grasp_sliding import _card

import pingrasp as pg


def _quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        return fn(*a, **k)


def _ex32_matrix(forces, kinds=("soft", "soft")):
    """Example 3.2's two three-joint fingers squeezing a block (r = 0.5), as matrices: J_θ, ^P_BJ and ∂J_θ/∂θ of
    the URDF grasp (tests/fixtures/ex32), stiffer joints (10 × (3, 2, 1)), compliant soft tips and the given
    preloads, so that G ≠ 0 and the W terms ≠ 0 (K_J = diag(0, −2, 0, 0, −1, −1.5) f_n on the URDF grasp)."""
    u = _quiet(ex32_grasp, kind="point", f_n=1.0)
    J, dJ, A = u.contact_jacobians, u.contact_jacobian_derivatives, u.contact_matrices.A
    Cs = [np.diag([2e-3, 2e-3, 2e-3, 2e-2, 2e-2, 2e-2])] * 2
    return pg.Grasp.from_matrices([J[0][:, :3], J[1][:, 3:]], list(A), list(kinds), 10 * np.diag([3, 2, 1, 3, 2, 1.]),
                                  structural_compliance=Cs, forces=forces,
                                  jacobian_derivatives=[dJ[0][:, :3, :3], dJ[1][:, 3:, 3:]])


def _compare(r, coarse, fine, *, x_tol, f_tol, s_tol, tau_tol):
    """The convergence and agreement checks of the module docstring; returns the measured numbers."""
    sx, sf, ss = np.abs(r.dx_b).max(), np.abs(r.forces).max(), np.abs(r.slip).max()
    e1, e2 = np.abs(coarse.dx_b - r.dx_b).max() / sx, np.abs(fine.dx_b - r.dx_b).max() / sx
    assert 0.4 < e2 / e1 < 0.6, (e1, e2)                        # first order, converging to grasp_sliding
    assert x_tol < 0.2 * e2                                    # the refinement matters at this tolerance
    rx = np.abs(richardson(coarse.dx_b, fine.dx_b) - r.dx_b).max() / sx
    rf = np.abs(richardson(coarse.forces, fine.forces) - r.forces).max() / sf
    rs = np.abs(richardson(coarse.slip, fine.slip) - r.slip).max() / ss
    rl = np.abs(richardson(coarse.load, fine.load) - r.load).max() / max(np.abs(r.load).max(), sf)
    assert rx < x_tol and rf < f_tol and rs < s_tol and rl < f_tol, (rx, rf, rs, rl)
    lib = [(e.kind, e.contact) for e in r.events]
    assert [(k, c) for _, k, c in fine.events] == lib == [(k, c) for _, k, c in coarse.events]
    taus = np.array([e.tau for e in r.events])
    rt = np.abs(richardson([t for t, _, _ in coarse.events], [t for t, _, _ in fine.events]) - taus)
    assert (rt < tau_tol).all(), rt
    # the first onset, before any slip, is a root of a sticking stretch: exact in both (no step error)
    assert abs(fine.events[0][0] - r.events[0].tau) < 1e-9
    print(f"e(h) {e1:.3g} e(h/2) {e2:.3g} ratio {e2 / e1:.3f} | Richardson: x {rx:.3g} F {rf:.3g} slip {rs:.3g} "
          f"load {rl:.3g} tau {rt.max():.3g}")
    return e1, e2, rx, rf, rs, rt


def _random_matrix_case(seed):
    """The Ex. 3.2 matrix grasp with seeded preload tangential parts, μ and load direction, and max_load's limit."""
    rng = np.random.default_rng(seed)
    ft = rng.uniform(-0.03, 0.03, 2)
    tz = rng.uniform(-0.003, 0.003)
    g = _ex32_matrix([[ft[0], ft[1], 0.25, tz], [-ft[0], -ft[1], 0.25, -tz]])
    mu = rng.uniform(0.6, 1.0)
    d = rng.normal(size=6)
    return g, mu, d, pg.max_load(g, d, mu=mu, m_max=0.02).magnitude


@pytest.mark.parametrize("seed", [0, 3, 4, 5, 8])
def test_matrix_grasp_against_the_oracle(seed):
    """Ex. 3.2 as matrices with preloads and Jacobian derivatives (exact ≠ first order by 3–11 % of the motion),
    a seeded random load direction, preload tangential parts and μ, the load to twice max_load's limit: one
    contact slides. Measured over the seeds: e(h/2)/e(h) = 0.50, Richardson remainder ≤ 3.9e-7 of the motion
    against a raw error of 1.0e-5–1.2e-4, ≤ 1.9e-5 of the slip against 1.2e-4–5e-4. The other seeds below 9 are
    tested below: 1 (both contacts slide), 2 and 6 (collapse at the second onset), 7 (collapse after it)."""
    g, mu, d, t = _random_matrix_case(seed)
    path = np.outer([0, t, 2 * t], d)
    r = pg.grasp_sliding(g, path, mu=mu, m_max=0.02)
    assert r.status == "ok" and [e.kind for e in r.events] == ["slip"]
    first = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, stiffness="first_order")
    assert np.abs(first.dx_b - r.dx_b).max() > 0.01 * np.abs(r.dx_b).max()       # G and W matter here
    o = ExactOracle(g, mu, 0.02)
    coarse, fine = o.run(20, load=path), o.run(40, load=path)
    _compare(r, coarse, fine, x_tol=1e-6, f_tol=1e-6, s_tol=5e-5, tau_tol=1e-7)


def test_matrix_grasp_with_two_sliding_contacts_against_the_oracle():
    """Seed 1 of the matrix case: contact 1 slides, then contact 0 (τ = 1.7637), to twice max_load's limit; the
    two spin the block about the normal in opposite senses (torsion slips ±3.0 rad at the end: far past the
    small-motion range of the model, but a sound test of the equations). Measured: e = 3.1e-2 → 1.5e-2 of the
    motion at h = 1/20, 1/40; Richardson remainder 4.0e-4 of the motion and of the slip (5.5e-5 at
    (1/40, 1/80)), the second onset to 2e-10 (the library at tol 1e-11; 1e-9 at its default tol)."""
    g, mu, d, t = _random_matrix_case(1)
    path = np.outer([0, t, 2 * t], d)
    r = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, tol=1e-11)
    assert r.status == "ok" and [(e.kind, e.contact) for e in r.events] == [("slip", 1), ("slip", 0)]
    assert np.abs(r.slip[-1, :, 5]).min() > 2.9
    o = ExactOracle(g, mu, 0.02)
    _compare(r, o.run(20, load=path), o.run(40, load=path), x_tol=1.2e-3, f_tol=1e-3, s_tol=1.2e-3, tau_tol=1e-9)


def _failure_tau(o, path):
    """Where the oracle's return mapping finds no consistent sliding set (in steps down to 1/4096 of a segment)."""
    with pytest.raises(AssertionError, match="no consistent active set") as info:
        o.run(20, load=path)
    return float(re.search(r"tau = (\S+)", str(info.value)).group(1))


@pytest.mark.parametrize("seed, order", [(2, (1, 0)), (6, (1, 0))])
def test_collapse_at_the_second_onset_against_the_oracle(seed, order):
    """Seeds 2 and 6 of the matrix case: one contact slides, and when the other reaches its surface no set of
    sliding contacts is consistent (the surfaces scale with f_n: the complementarity problem of the two has no
    solution), so grasp_sliding ends there, "collapsed", the second onset and the collapse at the same τ. The
    oracle agrees up to 0.99 of the way from max_load's limit to that τ (one contact sliding; Richardson
    remainder ≤ 1e-7 of the motion), and past it finds no consistent set in any step down to 1/4096 of a
    segment, within 1e-5 of the collapse."""
    g, mu, d, t = _random_matrix_case(seed)
    r = pg.grasp_sliding(g, np.outer([0, t, 2 * t], d), mu=mu, m_max=0.02)
    assert r.status == "collapsed" and [(e.kind, e.contact) for e in r.events] == [
        ("slip", order[0]), ("slip", order[1]), ("collapse", None)]
    tc = r.events[-1].tau
    assert r.events[1].tau == tc
    o = ExactOracle(g, mu, 0.02)
    path = np.outer([0, t, (1 + 0.99 * (tc - 1)) * t], d)
    before = pg.grasp_sliding(g, path, mu=mu, m_max=0.02)
    assert before.status == "ok" and [e.kind for e in before.events] == ["slip"]
    _compare(before, o.run(20, load=path), o.run(40, load=path), x_tol=3e-7, f_tol=1e-6, s_tol=5e-5, tau_tol=1e-7)
    end = 1 + 1.01 * (tc - 1)
    assert abs(1 + (_failure_tau(o, np.outer([0, t, end * t], d)) - 1) * (end - 1) - tc) < 1e-5


def _failure_load(o, loads, d, t, n):
    """The load (max_load's units) where the oracle at n steps per segment finds no consistent sliding set."""
    with pytest.raises(AssertionError, match="no consistent active set") as info:
        o.run(n, load=np.outer(loads, d) * t)
    tau = float(re.search(r"tau = (\S+)", str(info.value)).group(1))
    k = int(np.floor(tau))
    return loads[k] + (tau - k) * (loads[k + 1] - loads[k])


def test_collapse_against_the_oracle():
    """Seed 7 of the matrix case: contact 0 slides, then contact 1 (τ = 1.5691), then the grasp collapses at a fold
    (τ = 1.94145: the slip rates grow like 1/√(τ* − τ), 6.9 rad of torsion slip at 0.984 of the way). The oracle
    agrees on the whole path to 0.984 of the way from max_load's limit to the collapse, sampled at 0, 1/2, 3/4,
    7/8, ... of the way (each segment half the last: the steps shrink as the rates grow): e = 1.8e-2 → 9.0e-3
    of the motion at h = 1/20, 1/40 per segment, Richardson remainder 4.9e-4 of the motion and slip (1.2e-4 at
    (1/40, 1/80)), 1.2e-4 of the force scale, the second onset to 1.3e-10.

    Where the quasistatic path ends: past the collapse the oracle finds no consistent sliding set in any step down
    to 1/4096 of a segment, at loads 1.93896, 1.94012, 1.94074 at h = 1/20, 1/40, 1/80 (Richardson 1.94129,
    1.94135), and grasp_sliding's own slip rates, 1/|σ̇|² linear in the load near a fold, extrapolate to 4e-5 of
    its τ. (Before the collapse threshold was taken relative to the set's det(−M) when it started sliding, 1e-4
    here, grasp_sliding stopped at τ = 1.93836, 3e-3 short of the fold. And before the oracle's onset estimate
    was fixed, its second onset fell on the start of the step containing it:
    ``test_the_oracle_onset_is_not_the_start_of_its_step``.)"""
    g, mu, d, t = _random_matrix_case(7)
    r = pg.grasp_sliding(g, np.outer([0, t, 2 * t], d), mu=mu, m_max=0.02)
    assert r.status == "collapsed" and [(e.kind, e.contact) for e in r.events] == [
        ("slip", 0), ("slip", 1), ("collapse", None)]
    tc = r.events[-1].tau
    o = ExactOracle(g, mu, 0.02)
    loads = np.array([0] + [1 + f * (tc - 1) for f in (0, 0.5, 0.75, 0.875, 0.9375, 0.96875, 0.984375, 1.01)])
    path = np.outer(loads[:-1], d) * t
    r = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, tol=1e-11)
    assert r.status == "ok" and [(e.kind, e.contact) for e in r.events] == [("slip", 0), ("slip", 1)]
    assert np.abs(r.slip).max() > 6
    _compare(r, o.run(20, load=path), o.run(40, load=path), x_tol=1.5e-3, f_tol=4e-4, s_tol=1.5e-3, tau_tol=1e-9)
    ends = [_failure_load(o, loads, d, t, n) for n in (20, 40)]
    assert ends[0] < ends[1] < tc and abs(richardson(*ends) - tc) < 5e-4             # measured 1.65e-4
    near = tc - np.array([0.004, 0.002])
    q = [(l - 1) ** 2 / np.abs(pg.grasp_sliding(g, np.outer([0, t, l * t], d), mu=mu, m_max=0.02).slip_rate[-1]).max()
         ** 2 for l in near]                                                         # 1/|dσ/d load|²
    assert abs(near[1] + q[1] * (near[1] - near[0]) / (q[0] - q[1]) - tc) < 1e-4


def test_the_oracle_onset_is_not_the_start_of_its_step():
    """The oracle's first onset estimate (``frozen_onsets=True``: Φ_i along the step with the step's own increment
    of the other slips, σ_i frozen) put seed 7's second onset at the start of the step containing it, τ = 1.8000
    at h = 1/20, 1/40, 1/80 (1.80625 at 1/160), on the issue's path (to 3/4 of the way to the collapse as
    grasp_sliding then placed it, 1.93836), where grasp_sliding has 1.80859. Contact 1 is inside its surface
    there in both codes (Φ_1 = √(f_l² + f_m² + (a m_n)²) − μ f_n = −1.36e-3 N at τ = 1.8, evaluated here from
    their forces): once contact 1 slides, contact 0 slides with it
    4000 times further per step (0.30 against 7.4e-5 at h = 1/20), so Φ_1 with that increment crosses 0 right
    after the step's start. The fixed estimate (Φ_1 at the end of the step with the previous sliding set) is
    first order to grasp_sliding's 1.8085876 (1.2e-8 at h = 1/20)."""
    g, mu, d, t = _random_matrix_case(7)
    end = 1 + 0.75 * (1.938361788550265 - 1)        # the path: 3/4 of the way to the then collapse
    path = np.outer([0, t, end * t], d)
    r = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, tol=1e-11)
    assert abs(r.events[1].tau - 1.8085876) < 1e-7
    old, new = ExactOracle(g, mu, 0.02, frozen_onsets=True), ExactOracle(g, mu, 0.02)
    for n in (20, 40, 80):
        assert abs(old.run(n, load=path).events[1][0] - 1.8) < 1e-5
    e = [new.run(n, load=path).events[1][0] - r.events[1].tau for n in (20, 40)]
    assert 0 < e[0] < 2e-8 and 0.4 < e[1] / e[0] < 0.6

    f0, a = np.array([c.wrench for c in g.contacts]), mu * 0.25 / 0.02

    def phi_1(F):
        return np.hypot(np.hypot(F[1, 0], F[1, 1]), a * F[1, 5]) - mu * F[1, 2]
    at = np.outer([0, t, (1 + 0.8 * (end - 1)) * t], d)            # τ = 1.8 of the path above
    lib = pg.grasp_sliding(g, at, mu=mu, m_max=0.02).forces[-1]
    orc = new.run(40, load=at).forces[-1]
    assert abs(f0[1, 2] - 0.25) < 1e-15 and -1.4e-3 < phi_1(lib) < -1.3e-3 and abs(phi_1(orc) - phi_1(lib)) < 1e-6


def test_card_on_a_support_against_the_oracle():
    """Two JPL fingers twirling a card on a frictionless support (held z, rx, ry; the references move; both
    contacts start sliding): the first quarter of test_grasp_sliding's path, where the second onset lies, in four
    segments. Measured: e = 2.5e-5 → 1.3e-5 of the motion, Richardson remainder 9.4e-7 (5.4e-7 at h/4: the second
    contact's onset transient is short); the supports' reactions (``load`` in z, rx, ry) likewise."""
    g, refs, _ = _card()
    refs = np.linspace(0, 1, 5)[:, None] * refs[1]
    r = _quiet(pg.grasp_sliding, g, joint_references=refs, held=("z", "rx", "ry"))
    assert r.status == "ok" and [e.kind for e in r.events] == ["slip", "slip"]
    assert np.abs(pg.stiffness_terms(g).G).max() > 0.1
    o = ExactOracle(g, 0.6, [c.contact.m_max for c in g.contacts], held=[0, 0, 1, 1, 1, 0])
    coarse, fine = o.run(20, refs=refs), o.run(40, refs=refs)
    _compare(r, coarse, fine, x_tol=2e-6, f_tol=1e-6, s_tol=5e-6, tau_tol=1e-4)


def test_allegro_load_path_against_the_oracle():
    """The Allegro grasp of test_grasp_sliding (soft, point, soft, soft; preloaded, μ = 1.5, m_max = 0.2) under a
    growing load, exact model: contacts 3, 2 and 0 slide in turn (the first-order model has another order).
    Measured at h = 1/20, 1/40 per sample: e = 3.9e-3 → 1.9e-3 of the motion; Richardson remainder 8.8e-6 of the
    motion (2.9e-6, 4.6e-7 at the next two halvings), 7.5e-5 N of the forces, 6e-5 of the onset τ (1.8e-5, 5e-6)."""
    g = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    d = np.random.default_rng(3).normal(size=6)
    path = np.outer(np.linspace(0, 0.6, 7), d)
    r = _quiet(pg.grasp_sliding, g, path, mu=1.5, m_max=0.2)
    assert r.status == "ok" and [(e.kind, e.contact) for e in r.events] == [("slip", 3), ("slip", 2), ("slip", 0)]
    o = ExactOracle(g, 1.5, 0.2)
    coarse, fine = o.run(20, load=path), o.run(40, load=path)
    _compare(r, coarse, fine, x_tol=3e-5, f_tol=1e-4, s_tol=3e-5, tau_tol=2e-4)


def test_the_comparison_can_fail():
    """The same comparison with a wrong reference fails by orders of magnitude: the oracle without G (W terms
    kept), or without G and the W terms (the first-order model), against grasp_sliding's exact model; and
    grasp_sliding's first-order model against the exact oracle."""
    g, mu, d, t = _random_matrix_case(0)
    path = np.outer([0, t, 2 * t], d)
    r = pg.grasp_sliding(g, path, mu=mu, m_max=0.02)
    sx = np.abs(r.dx_b).max()
    for kw in (dict(drop_G=True), dict(second_order=False)):
        o = ExactOracle(g, mu, 0.02, **kw)
        wrong = richardson(o.run(20, load=path).dx_b, o.run(40, load=path).dx_b)
        assert np.abs(wrong - r.dx_b).max() > 1e3 * 1e-6 * sx                 # the tolerance of the test above
    o = ExactOracle(g, mu, 0.02)
    right = richardson(o.run(20, load=path).dx_b, o.run(40, load=path).dx_b)
    first = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, stiffness="first_order")
    assert np.abs(right - first.dx_b).max() > 1e3 * 1e-6 * sx
    assert np.abs(right - r.dx_b).max() < 1e-6 * sx

    ga = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    pa = np.outer(np.linspace(0, 0.6, 7), np.random.default_rng(3).normal(size=6))
    ra = _quiet(pg.grasp_sliding, ga, pa, mu=1.5, m_max=0.2)
    o = ExactOracle(ga, 1.5, 0.2, drop_G=True)
    wrong = richardson(o.run(20, load=pa).dx_b, o.run(40, load=pa).dx_b)
    assert np.abs(wrong - ra.dx_b).max() > 30 * 3e-5 * np.abs(ra.dx_b).max()


@pytest.mark.parametrize("stiffness", ["exact", "first_order"])
def test_unloading_after_a_slip_sticks(stiffness):
    """The Ex. 3.2 matrix grasp loaded to 2× max_load (contact 0 slides), then back to 1.5×. Unloading is
    elastic: the slip stays where it was, the contact sticks at the turn (τ = 2) and its friction load moves
    inside the surface. Before the run re-solved the sliding set at every sample, grasp_sliding retraced the slip
    (it shrank by ~half, against normality) with alpha = 1 and no event, in both models."""
    g, mu, d, t = _random_matrix_case(0)
    path = np.outer([0, t, 2 * t, 1.5 * t], d)
    r = pg.grasp_sliding(g, path, mu=mu, m_max=0.02, stiffness=stiffness)
    assert r.status == "ok"
    assert [(e.kind, e.contact) for e in r.events] == [("slip", 0), ("stick", 0)] and r.events[1].tau == 2.0
    assert np.abs(r.slip[3] - r.slip[2]).max() < 1e-9 * np.abs(r.slip).max()
    assert r.alpha[3, 0] < 1 - 1e-3 and not r.sliding[3].any()
    if stiffness == "exact":                            # the whole path against the oracle, the turn included
        o = ExactOracle(g, mu, 0.02)
        coarse, fine = o.run(20, load=path), o.run(40, load=path)
        assert [(k, c) for _, k, c in fine.events] == [("slip", 0), ("stick", 0)] and fine.events[1][0] == 2.0
        assert np.abs(fine.slip[3] - fine.slip[2]).max() == 0.0
        sx = np.abs(r.dx_b).max()
        assert np.abs(richardson(coarse.dx_b, fine.dx_b) - r.dx_b).max() < 1e-6 * sx


def test_allegro_unloading_keeps_its_slips():
    """The Allegro load path loaded to 0.5 (contacts 3 and 2 slide) and back to 0.3: every slip keeps its value
    from the turn on and the object moves back elastically, as the oracle says (before the fix the slips retraced
    to their values at load 0.3 and the motion was 75 % off the oracle)."""
    g = _quiet(allegro_grasp, seed=1, kinds=("soft", "point", "soft", "soft"))
    d = np.random.default_rng(3).normal(size=6)
    path = np.outer([0, 0.25, 0.5, 0.3], d)
    r = _quiet(pg.grasp_sliding, g, path, mu=1.5, m_max=0.2)
    assert r.status == "ok" and {e.kind for e in r.events} == {"slip", "stick"}
    assert np.abs(r.slip[3] - r.slip[2]).max() < 1e-9 * np.abs(r.slip).max() and not r.sliding[3].any()
    o = ExactOracle(g, 1.5, 0.2)
    coarse, fine = o.run(40, load=path), o.run(80, load=path)
    assert [k for _, k, _ in fine.events] == [e.kind for e in r.events]
    # measured: raw error 7.1e-3 → 3.6e-3 of the motion at h = 1/40, 1/80 per sample; Richardson remainder 5.8e-5
    # at (1/20, 1/40) and 1.6e-5 at (1/40, 1/80) (second order): the tolerance is 3× the latter
    sx = np.abs(r.dx_b).max()
    assert np.abs(richardson(coarse.dx_b, fine.dx_b) - r.dx_b).max() < 5e-5 * sx
