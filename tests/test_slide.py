"""pg.slide for point fingers (thesis §5.2.6, Exs. 5.2 and 5.3; SPEC §7) and the contract of its result."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.sliding import closed_form as cf
from test_slide_oracle import circle_grad, circle_gauge, ode_slide

# Ex. 5.3: f_n = 2.5 N, k = 85 N/m, μ_s = 0.45, μ_k = 0.367
K53, FN53, MUS53, MUK53 = 85.0 * np.eye(2), 2.5, 0.45, 0.367
PATH53 = np.array([[0.0, 0.040], [0.0, 0.0], [0.05, 0.0]])


def dense_l(n_per_leg=1000, x_leg=0.05):
    a = np.linspace(0.04, 0.0, n_per_leg + 1)
    b = np.linspace(0.0, x_leg, n_per_leg + 1)[1:]
    return np.concatenate([np.stack([0 * a, a], 1), np.stack([b, 0 * b], 1)])


# --------------------------------------------------------------------------------------------
# Ex. 5.3 (thesis-notes' recomputed values; the thesis prints 26.8, 10.8, 7.6 mm, f = [0.646, −0.918] N and
# direction [0.575, −0.818], which round differently: thesis-notes gives [0.651, −0.9175] and [0.5787, −0.8156])
# --------------------------------------------------------------------------------------------

def test_ex53_vertices_only():
    tr = pg.slide(K53, PATH53, FN53, MUS53, mu_k=MUK53)
    zs, zk = MUS53 * FN53 / 85.0, MUK53 * FN53 / 85.0
    assert [(e.index, e.kind) for e in tr.events] == [(0, "slip"), (1, "stick"), (1, "slip")]
    slip1, stick, slip2 = tr.events
    # slip at r_e,y = 40 − μ_s f_n / k = 26.765 mm (thesis-notes 26.764), located inside segment 0
    assert slip1.r_e[1] == pytest.approx(0.040 - zs, abs=1e-15) and 1e3 * slip1.r_e[1] == pytest.approx(26.764, abs=1e-3)
    assert np.allclose(slip1.r, [0, 0.04]) and 0 < tr.event_tau[0] < 1
    # stops at r_y = μ_k f_n / k = 10.794 mm when the frame reaches the corner
    assert tr.r[1] == pytest.approx([0.0, zk], abs=1e-15) and 1e3 * zk == pytest.approx(10.794, abs=1e-3)
    assert np.allclose(stick.r_e, [0, 0]) and tr.event_tau[1] == 1.0
    # re-slides at r_e,x = √((μ_s f_n/k)² − (μ_k f_n/k)²) = 7.659 mm
    assert slip2.r_e[0] == pytest.approx(np.sqrt(zs ** 2 - zk ** 2), rel=1e-13)
    assert 1e3 * slip2.r_e[0] == pytest.approx(7.659, abs=1e-3)
    f = tr.event_load[2]
    assert f == pytest.approx([0.651, -0.9175], abs=5e-4)
    assert f / np.linalg.norm(f) == pytest.approx([0.5787, -0.8156], abs=5e-5)
    assert np.linalg.norm(f) == pytest.approx(MUS53 * FN53, rel=1e-13)
    assert tr.sliding.tolist() == [False, True, True] and tr.status == "ok"


def test_ex53_without_the_kinetic_drop_stops_at_13235():
    """With μ_k = μ_s the disk would stop at r_y = μ_s f_n / k = 13.235 mm (thesis-notes); at the right-angle
    corner it stops, and then re-slides at once (the frame pushes the load out to second order)."""
    tr = pg.slide(K53, PATH53, FN53, MUS53)
    assert 1e3 * tr.r[1, 1] == pytest.approx(13.235, abs=1e-3)
    assert [e.kind for e in tr.events] == ["slip", "stick", "slip"]
    assert tr.event_tau[1] == tr.event_tau[2] == pytest.approx(1.0, abs=1e-8)


def test_ex53_dense_sampling_gives_the_same_motion():
    """A straight run is one closed form however it is sampled: 2001 samples reproduce the 3-vertex result
    at the shared samples and the same events."""
    coarse = pg.slide(K53, PATH53, FN53, MUS53, mu_k=MUK53)
    ref = dense_l(1000)
    dense = pg.slide(K53, ref, FN53, MUS53, mu_k=MUK53)
    assert np.abs(dense.r[[0, 1000, 2000]] - coarse.r).max() < 1e-14
    assert [e.kind for e in dense.events] == [e.kind for e in coarse.events]
    for a, b in zip(dense.events, coarse.events):
        assert np.abs(a.r_e - b.r_e).max() < 1e-14 and np.abs(a.r - b.r).max() < 1e-14


def test_ex53_against_the_independent_integrator():
    ref = dense_l(20)
    tr = pg.slide(K53, ref, FN53, MUS53, mu_k=MUK53)
    r, ev = ode_slide(K53, ref, FN53, MUS53, MUK53, circle_gauge, circle_grad)
    assert np.abs(tr.r - r).max() < 1e-11
    assert [k for _, k in ev] == [e.kind for e in tr.events]
    assert np.allclose([t for t, _ in ev], tr.event_tau, atol=1e-9)


# --------------------------------------------------------------------------------------------
# Ex. 5.2: the frame on a circle of radius R (μ f_n = 0.5 N, k = 100 N/m, R = 0.01 m)
# --------------------------------------------------------------------------------------------

def circle_run(n_per_rev=2000, revs=3, R=0.01):
    th = np.linspace(0, 2 * np.pi * revs, n_per_rev * revs + 1)
    return th, R * np.stack([np.cos(th), np.sin(th)], axis=1)


def test_ex52_start_steady_radius_lag_and_xi():
    R, k, mufn = 0.01, 100.0, 0.5
    zeta = mufn / k
    th, ref = circle_run(4000)
    tr = pg.slide(k * np.eye(2), ref, 1.0, mufn)
    # slides when |r_e − r| = ζ: 2R sin(τ/2) = ζ, τ = 28.955° (thesis-notes)
    ev = tr.events[0]
    assert ev.kind == "slip" and len(tr.events) == 1
    assert np.degrees(np.arctan2(ev.r_e[1], ev.r_e[0])) == pytest.approx(28.955, abs=1e-3)
    assert np.degrees(2 * np.arcsin(zeta / (2 * R))) == pytest.approx(28.955, abs=1e-3)
    # steady state: the disk runs on a circle of radius √(R² − ζ²), lagging the frame by asin(ζ/R) = 30°
    last = slice(-4000, None)
    rad = np.linalg.norm(tr.r[last], axis=1)
    assert rad == pytest.approx(np.sqrt(R ** 2 - zeta ** 2), rel=1e-6)      # chords of the sampled circle: O(h²)
    lag = np.degrees(np.arctan2(ref[last, 1], ref[last, 0]) - np.arctan2(tr.r[last, 1], tr.r[last, 0]))
    assert np.remainder(lag, 360) == pytest.approx(30.0, abs=1e-4)
    # ξ = k ds/dτ / (μ f_n) with τ the frame angle: √3; the thesis's amplitude R ξ²/(1 + ξ²) = 0.0075
    ds_dtheta = np.linalg.norm(np.diff(tr.r[last], axis=0), axis=1).mean() / (th[1] - th[0])
    xi = k * ds_dtheta / mufn
    assert xi == pytest.approx(np.sqrt(3.0), rel=1e-6)
    assert R * xi ** 2 / (1 + xi ** 2) == pytest.approx(0.0075, rel=1e-6)


def test_ex52_printed_approximation_is_eq_5_26_with_the_start_at_29deg():
    """The thesis's closed form for Ex. 5.2 is eq. 5.26 with ξ = √3 held constant, started where the thesis
    rounds the onset, τ₁ = 29° (28.955° exactly), with r(τ₁) = (R, 0): its transient constants come out as the
    printed (0.0107, −0.00397)."""
    R, xi = 0.01, np.sqrt(3.0)
    t1 = np.radians(29.0)
    e = np.exp(-xi * t1)
    rp = 0.0075 * np.array([np.cos(t1) + np.sin(t1) / xi - e, np.sin(t1) - np.cos(t1) / xi + e / xi])
    c = (np.array([R, 0.0]) - rp) / e
    assert c[0] == pytest.approx(0.0107, abs=5e-5) and c[1] == pytest.approx(-0.00397, abs=5e-6)   # as printed
    tau = np.linspace(t1, t1 + 2 * np.pi, 4001)
    r = cf.lti_solution(xi, [R, 0.0], tau, R * np.stack([np.cos(tau), np.sin(tau)], 1))
    printed = c[:, None] * np.exp(-xi * tau) + 0.0075 * np.array(
        [np.cos(tau) + np.sin(tau) / xi - np.exp(-xi * tau), np.sin(tau) - np.cos(tau) / xi + np.exp(-xi * tau) / xi])
    assert np.abs(r - printed.T).max() < 1e-8          # piecewise-linear input: O(h²)


def test_ex52_against_the_independent_integrator():
    th, ref = circle_run(40, revs=2)
    for K in (100.0 * np.eye(2), np.array([[120.0, 35.0], [35.0, 60.0]])):
        tr = pg.slide(K, ref, 1.0, 0.5, mu_k=0.4)
        r, ev = ode_slide(K, ref, 1.0, 0.5, 0.4, circle_gauge, circle_grad)
        assert np.abs(tr.r - r).max() < 1e-11
        assert [k for _, k in ev] == [e.kind for e in tr.events]


# --------------------------------------------------------------------------------------------
# the model's invariants on every sample
# --------------------------------------------------------------------------------------------

def zigzag(n=60, seed=3):
    rng = np.random.default_rng(seed)
    steps = rng.normal(size=(n, 2)) * 0.004
    steps[10:14] = 0.0                                    # a pause
    return np.concatenate([[[0.0, 0.0]], np.cumsum(steps, axis=0)])


@pytest.mark.parametrize("K", [85.0 * np.eye(2), np.array([[300.0, -120.0], [-120.0, 90.0]])])
def test_sliding_samples_are_on_the_kinetic_circle_and_move_along_the_normal(K):
    ref = zigzag()
    tr = pg.slide(K, ref, 2.5, 0.45, mu_k=0.367)
    s = tr.sliding
    assert s.sum() > 10 and (~s).sum() > 5
    assert np.linalg.norm(tr.load[s], axis=1) == pytest.approx(0.367 * 2.5, rel=1e-12)
    assert tr.alpha[s] == pytest.approx(0.367 / 0.45, rel=1e-12)
    assert (tr.alpha[~s] <= 1 + 1e-12).all()
    n = tr.load[s] / np.linalg.norm(tr.load[s], axis=1, keepdims=True)
    tw = tr.twist[s]
    assert (np.einsum("ij,ij->i", tw, n) > 0).all()
    assert np.abs(tw[:, 0] * n[:, 1] - tw[:, 1] * n[:, 0]).max() < 1e-12 * np.abs(tw).max()
    assert (tr.twist[~s] == 0).all()
    # the load is the spring's pull everywhere
    assert np.abs(tr.load - (ref - tr.r) @ K.T).max() < 1e-12
    # a sticking contact does not move
    moved = np.linalg.norm(np.diff(tr.r, axis=0), axis=1)
    assert moved[~s[1:]].max() == 0.0 or set(np.flatnonzero(moved[~s[1:]] > 0)) <= {
        int(np.floor(t)) for t in tr.event_tau}


def test_pause_sticks_a_sliding_contact():
    ref = np.array([[0.0, 0.0], [0.03, 0.0], [0.03, 0.0], [0.06, 0.0]])
    tr = pg.slide(85.0 * np.eye(2), ref, 2.5, 0.45, mu_k=0.367)
    assert [(e.index, e.kind) for e in tr.events] == [(0, "slip"), (1, "stick"), (2, "slip")]
    assert tr.sliding.tolist() == [False, True, False, True]
    assert np.allclose(tr.r[2], tr.r[1])
    # it slips again only once the load regains μ_s f_n: 13.235 − 10.794 mm further on
    zs, zk = 0.45 * 2.5 / 85, 0.367 * 2.5 / 85
    assert tr.events[2].r_e[0] - 0.03 == pytest.approx(zs - zk, rel=1e-12)


def test_normal_force_samples_against_the_independent_integrator():
    """f_n taken linear between samples: rising steeply it stops a sliding contact (at a sample: inside a
    straight segment the sliding region is forward invariant, see ``integrate.py``), falling it lets it go;
    against the direct integration."""
    s = np.linspace(0.0, 0.08, 17)
    ref = np.stack([s, 0.01 * np.sin(60 * s)], axis=1)
    fn = np.interp(s, [0, 0.02, 0.025, 0.08], [1.0, 1.0, 6.0, 1.5])
    K = np.array([[120.0, 35.0], [35.0, 60.0]])
    tr = pg.slide(K, ref, fn, 0.45, mu_k=0.367)
    r, ev = ode_slide(K, ref, fn, 0.45, 0.367, circle_gauge, circle_grad)
    kinds = [k for _, k in ev]
    assert kinds == [e.kind for e in tr.events] == ["slip", "stick", "slip"]
    assert np.allclose([t for t, _ in ev], tr.event_tau, atol=1e-9)
    assert np.abs(tr.r - r).max() < 1e-10
    assert (~tr.analytic).any() and tr.error[~tr.analytic].max() < 1e-9
    s_ = tr.sliding
    assert np.linalg.norm(tr.load[s_], axis=1) == pytest.approx(0.367 * tr.f_n[s_], rel=1e-9)


def test_pause_with_falling_normal_force_slides():
    ref = np.array([[0.0, 0.0], [0.02, 0.0], [0.02, 0.0]])
    tr = pg.slide(85.0 * np.eye(2), ref, [2.5, 2.5, 1.5], 0.45, mu_k=0.367)
    assert tr.sliding[2] and np.linalg.norm(tr.load[2]) == pytest.approx(0.367 * 1.5, rel=1e-12)


def test_start_outside_the_static_surface_warns_and_slips():
    with pytest.warns(pg.GraspWarning, match="outside the static friction surface"):
        tr = pg.slide(85.0 * np.eye(2), [[0.0, 0.0], [0.0, 0.0]], 2.5, 0.45, mu_k=0.367, start=[0.05, 0.0])
    assert tr.events[0].kind == "slip" and tr.event_tau[0] == 0.0
    assert np.allclose(tr.r[0], [0.05, 0.0])
    assert np.linalg.norm(tr.load[1]) == pytest.approx(0.367 * 2.5, rel=1e-12)


@pytest.mark.parametrize("seed", range(12))
def test_random_references_keep_the_invariants(seed):
    """Random stiffnesses, references (with pauses and straight runs), normal forces and coefficients, point
    and soft fingers: the result is finite, sliding samples are on the kinetic surface, sticking ones inside
    the static one, and the load is the spring's pull."""
    rng = np.random.default_rng(seed)
    k = 2 if seed % 3 else 3
    A = rng.normal(size=(k, k))
    S = np.diag([1.0, 1.0, 0.03][:k])
    K = S @ (A @ A.T + 0.2 * np.eye(k)) @ S * 1000.0
    N = int(rng.integers(2, 30))
    steps = rng.normal(size=(N - 1, k)) * [0.005, 0.005, 0.1][:k]
    if rng.random() < 0.4:
        steps[rng.integers(0, N - 1)] = 0.0
    if rng.random() < 0.4:
        steps[: N // 2] = steps[0]
    ref = np.concatenate([np.zeros((1, k)), np.cumsum(steps, axis=0)])
    fn = 2.0 if rng.random() < 0.5 else rng.uniform(0.5, 4.0, N)
    mus = rng.uniform(0.2, 1.0)
    muk = mus * rng.uniform(0.6, 1.0)
    kw = dict(m_max=7e-3, model=("ellipse", "linearized")[seed % 2]) if k == 3 else {}
    tr = pg.slide(K, ref, fn, mus, mu_k=muk, **kw)
    assert tr.status == "ok" and np.isfinite(tr.r).all()
    s = tr.sliding
    assert tr.alpha[s] == pytest.approx(muk / mus, rel=1e-7)
    assert (tr.alpha[~s] <= 1 + 1e-9).all()
    assert np.abs(tr.load - (ref - tr.r) @ K.T).max() < 1e-9 * max(1.0, np.abs(tr.load).max())
    assert np.all(np.diff(tr.event_tau) >= 0)


# --------------------------------------------------------------------------------------------
# result contract and bad input
# --------------------------------------------------------------------------------------------

def test_result_is_read_only_and_serialises():
    tr = pg.slide(K53, PATH53, FN53, MUS53, mu_k=MUK53)
    assert not tr.r.flags.writeable and not tr.events[0].r.flags.writeable
    d = pg.results.to_json_safe(tr.as_dict())
    json.dumps(d)
    assert d["events"][0][1] == "slip" and d["status"] == "ok" and d["model"] == "circle"
    assert tr == pg.slide(K53, PATH53, FN53, MUS53, mu_k=MUK53)
    assert "3 events" in tr.message


@pytest.mark.parametrize("kwargs, match", [
    (dict(stiffness=[[1.0, 2.0], [2.0, 1.0]]), "stiffness must be positive definite"),
    (dict(stiffness=[[1.0, 0.5], [0.0, 1.0]]), "stiffness must be symmetric"),
    (dict(stiffness=np.eye(4)), "stiffness must be 2x2"),
    (dict(reference=[[0.0, 0.0], [np.nan, 1.0]]), "reference contains NaN"),
    (dict(reference=[[0.0, 0.0, 0.0]]), "reference has 3 columns"),
    (dict(reference=[0.0, 1.0]), "reference must be an"),
    (dict(mu_k=0.5), "mu_k .* must not exceed mu"),
    (dict(f_n=0.0), "f_n must be a positive"),
    (dict(f_n=[2.5, -1.0, 2.5]), r"f_n must be positive .* f_n\[1\]"),
    (dict(f_n=[2.5, 2.5]), "f_n must have shape"),
    (dict(mu=-1.0), "mu must be a positive"),
    (dict(mu="a"), "mu must be a positive number"),
    (dict(start=[0.0, 0.0, 0.0]), "start must be a vector of length 2"),
    (dict(tol=0.0), "tol must be a positive"),
])
def test_bad_input_is_refused_with_a_clear_error(kwargs, match):
    args = dict(stiffness=K53, reference=PATH53, f_n=FN53, mu=MUS53, mu_k=MUK53)
    args.update(kwargs)
    with pytest.raises(pg.InvalidGraspError, match=match):
        pg.slide(**args)


def test_soft_finger_needs_m_max_and_a_known_model():
    K3 = np.diag([1000.0, 1000.0, 0.9])
    ref = np.zeros((2, 3))
    with pytest.raises(pg.InvalidGraspError, match="m_max is required"):
        pg.slide(K3, ref, 2.0, 1.0)
    with pytest.raises(pg.InvalidGraspError, match="model must be one of"):
        pg.slide(K3, ref, 2.0, 1.0, m_max=7e-3, model="elipse")
    with pytest.raises(pg.InvalidGraspError, match="not both"):
        pg.slide(K3, ref, 2.0, 1.0, m_max=7e-3, model=pg.limit_surface("ellipse", 1.0, 2.0, m_max=7e-3))
    with pytest.raises(pg.InvalidGraspError, match="not supported"):
        pg.slide(K3, ref, 2.0, 1.0, model=pg.limit_surface("decoupled", 1.0, 2.0, m_max=7e-3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(pg.GraspWarning, match="m_max is ignored"):
            pg.slide(K53, PATH53, FN53, MUS53, m_max=1e-3)


def test_docstring_examples_run():
    import doctest
    import importlib
    for name in ("single", "closed_form", "surfaces", "integrate", "linearized", "inputs"):
        mod = importlib.import_module(f"pingrasp.sliding.{name}")
        failed, _ = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert failed == 0, f"doctest failures in pingrasp.sliding.{name}"
