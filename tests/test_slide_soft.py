"""pg.slide for soft fingers (x, y, φ): elliptical and linearized limit surfaces (eqs. 4.3, 4.4, 5.8–5.14)."""

from __future__ import annotations

import numpy as np
import pytest

import pingrasp as pg
from test_slide_oracle import catching_up, ode_slide, project_bicone

LAM, FN, MU, MUK = 3.5e-3, 2.0, 1.0, 0.8            # Ex. 5.5's contact: λ = m_max/(μ f_n) = 3.5 mm
MMAX = LAM * MU * FN
K_JPL = np.array([[1650.0, 440.0, 14.0], [440.0, 1580.0, 14.0], [14.0, 14.0, 0.9]])   # (l, m, θ_n) of eq. C.1
K_ISO = np.diag([1000.0, 1000.0, 1000.0 * LAM ** 2])  # K ∝ diag(1, 1, λ²): the closed form applies
D_ELL = np.array([1.0, 1.0, 1.0 / LAM ** 2])


def ell_gauge(l):
    return float(np.sqrt(l @ (D_ELL * l)))


def ell_grad(l):
    return D_ELL * l / ell_gauge(l)


def loop(n=25, turns=1.0, spin=0.3):
    th = np.linspace(0, 2 * np.pi * turns, n)
    return np.stack([0.01 * np.cos(th), 0.01 * np.sin(th), spin * np.sin(2 * th)], axis=1)


@pytest.mark.parametrize("K", [K_ISO, K_JPL], ids=["closed-form", "integrated"])
def test_ellipse_against_the_independent_integrator(K):
    ref = loop()
    tr = pg.slide(K, ref, FN, MU, MUK, m_max=MMAX)
    r, ev = ode_slide(K, ref, FN, MU, MUK, ell_gauge, ell_grad)
    assert [k for _, k in ev] == [e.kind for e in tr.events]
    assert np.allclose([t for t, _ in ev], tr.event_tau, atol=1e-9)
    assert np.abs(tr.r[:, :2] - r[:, :2]).max() < 1e-11
    assert np.abs(tr.r[:, 2] - r[:, 2]).max() < 1e-9
    assert tr.analytic.all() == (K is K_ISO)
    if K is K_JPL:
        assert 0 < tr.error[~tr.analytic].max() < 1e-8 and "integrated" in tr.message


def test_ellipse_samples_on_the_kinetic_surface_with_normal_twists():
    ref = loop(41, turns=1.5)
    tr = pg.slide(K_JPL, ref, FN, MU, MUK, m_max=MMAX)
    ls = pg.limit_surface("ellipse", MUK, FN, m_max=LAM * MUK * FN)     # kinetic: μ_k at the same λ
    s = tr.sliding
    assert s.sum() > 20
    assert ls.gauge(tr.load[s]) == pytest.approx(1.0, abs=1e-12)
    unit = tr.twist[s] / np.linalg.norm(tr.twist[s], axis=1, keepdims=True)
    assert np.abs(unit - ls.twist(tr.load[s])).max() < 1e-9
    # load angle = twist angle in normalised coordinates (SPEC §6)
    f, m = np.linalg.norm(tr.load[s, :2], axis=1) / (MUK * FN), tr.load[s, 2] / (LAM * MUK * FN)
    v, w = np.linalg.norm(tr.twist[s, :2], axis=1), LAM * tr.twist[s, 2]
    assert np.abs(np.arctan2(m, f) - np.arctan2(w, v)).max() < 1e-9


def test_ellipse_accepts_a_limit_surface_object():
    ref = loop()
    a = pg.slide(K_JPL, ref, FN, MU, MUK, m_max=MMAX)
    b = pg.slide(K_JPL, ref, FN, MU, MUK, model=pg.limit_surface("ellipse", MU, FN, m_max=MMAX))
    assert np.abs(a.r - b.r).max() == 0.0 and b.lam == pytest.approx(LAM)


# --------------------------------------------------------------------------------------------
# linearized surface: faces, rim, apexes
# --------------------------------------------------------------------------------------------

def test_linearized_rim_is_a_point_finger_with_the_schur_stiffness():
    """On the rim (m = 0) the rotation slips freely, so the tangential motion is a point finger's with the
    Schur complement K_ff − K_fφ K_φφ⁻¹ K_φf (the frame translating only, a weak coupling keeps the load on
    the rim). Both start pre-loaded beyond the static limit with m_n = 0, so that they slip at once onto the
    rim (while sticking, the coupling would build a moment the point finger does not have)."""
    K = np.array([[1000.0, 0.0, 2.0], [0.0, 1200.0, -1.5], [2.0, -1.5, 0.9]])
    th = np.linspace(0, np.pi, 13)
    ref = np.column_stack([0.02 * np.cos(th), 0.02 * np.sin(th), np.full(13, 0.1)])
    Ks = K[:2, :2] - np.outer(K[:2, 2], K[2, :2]) / K[2, 2]
    l0 = np.array([0.0, 1.2 * MU * FN, 0.0])
    with pytest.warns(pg.GraspWarning, match="outside the static"):
        tr = pg.slide(K, ref, FN, MU, MUK, m_max=MMAX, model="linearized", start=ref[0] - np.linalg.solve(K, l0))
    with pytest.warns(pg.GraspWarning, match="outside the static"):
        pt = pg.slide(Ks, ref[:, :2], FN, MU, MUK, start=ref[0, :2] - np.linalg.solve(Ks, l0[:2]))
    assert np.abs(tr.load[tr.sliding, 2]).max() < 1e-12
    assert np.abs(tr.r[:, :2] - pt.r).max() < 1e-12
    # the rotation follows from m_n = 0: φ_e − φ = −K_φφ⁻¹ K_φf (r_e − r)_f
    dphi = -(K[2, :2] @ (ref[:, :2] - tr.r[:, :2]).T) / K[2, 2]
    assert np.abs((ref[:, 2] - tr.r[:, 2]) - dphi).max() < 1e-12


def test_linearized_apex_holds_while_the_frame_spins():
    K = np.diag([1000.0, 1200.0, 0.9])
    ref = np.column_stack([np.zeros(5), np.zeros(5), np.linspace(0, 0.5, 5)])
    tr = pg.slide(K, ref, FN, MU, MUK, m_max=MMAX, model="linearized")
    assert [e.kind for e in tr.events] == ["slip"]
    s = tr.sliding
    assert np.allclose(tr.load[s], [0.0, 0.0, LAM * MUK * FN], atol=1e-15)
    assert np.allclose(tr.twist[s], [0.0, 0.0, 0.125], atol=1e-14)     # r follows the frame: ṙ = ṙ_e
    ls = pg.limit_surface("linearized", MUK, FN, m_max=LAM * MUK * FN)
    assert ls.normal_cone(tr.load[s]).apex.all()


@pytest.mark.parametrize("K", [K_JPL, np.diag([1000.0, 1000.0, 0.02])], ids=["jpl", "diagonal"])
def test_linearized_against_catching_up(K):
    """The normal-cone integration against Moreau's catching-up scheme with a conic-solver projection
    (first order: Richardson extrapolation of 60 and 120 steps per segment)."""
    ref = loop(9)
    tr = pg.slide(K, ref, FN, MU, m_max=MMAX, model="linearized")
    c = MU * FN

    def proj(p, W):
        return project_bicone(p, W, LAM)
    r1 = catching_up(K, ref, FN, MU, proj, sub=60)
    r2 = catching_up(K, ref, FN, MU, proj, sub=120)
    rich = 2 * r2 - r1
    scale = np.array([c / K[0, 0], c / K[0, 0], c * LAM / K[2, 2]])
    assert (np.abs(tr.r - rich) / scale).max() < 2e-3
    assert (np.abs(tr.r - r2) / scale).max() < (np.abs(tr.r - r1) / scale).max()    # converging onto it
    ls = pg.limit_surface("linearized", MU, FN, m_max=MMAX)
    s = tr.sliding
    assert ls.gauge(tr.load[s]) == pytest.approx(1.0, abs=1e-9)
    assert np.isfinite(ls.normal_cone(tr.load[s]).psi_min).all()
    assert s.sum() >= 6


def test_linearized_twists_are_in_the_normal_cone():
    ref = loop(33, turns=1.0, spin=0.6)
    for K in (K_JPL, np.diag([1000.0, 1000.0, 0.02])):
        tr = pg.slide(K, ref, FN, MU, MUK, m_max=MMAX, model="linearized")
        ls = pg.limit_surface("linearized", MUK, FN, m_max=LAM * MUK * FN)
        s = tr.sliding
        assert s.sum() > 10
        assert ls.gauge(tr.load[s]) == pytest.approx(1.0, abs=1e-9)
        tw = tr.twist[s]
        proj = ls.project_twist(tr.load[s], tw)
        assert np.abs(proj - tw).max() <= 1e-7 * np.abs(tw).max()


def test_linearized_visits_faces_rim_and_apex():
    """A reference that translates, then spins, then translates with a spin: the load crosses the faces, runs
    along the rim and sits on an apex; every stretch is consistent with normality (twist in the cone)."""
    ref = np.array([[0, 0, 0], [0.01, 0, 0], [0.01, 0, 1.5], [0.02, 0.01, 1.7], [0.03, 0.0, 1.7]], float)
    n = 20
    dense = np.concatenate([ref[i] + np.linspace(0, 1, n, endpoint=False)[:, None] * (ref[i + 1] - ref[i])
                            for i in range(len(ref) - 1)] + [ref[-1:]])
    K = np.diag([1000.0, 1000.0, 0.05])
    tr = pg.slide(K, dense, FN, MU, m_max=MMAX, model="linearized")
    ls = pg.limit_surface("linearized", MU, FN, m_max=MMAX)
    s = tr.sliding
    cone = ls.normal_cone(tr.load[s])
    rim = np.abs(tr.load[s, 2]) < 1e-12
    assert cone.apex.any() and rim.any() and (~cone.apex & ~rim).any()
    tw = tr.twist[s]
    assert np.abs(ls.project_twist(tr.load[s], tw) - tw).max() <= 1e-7 * np.abs(tw).max()


@pytest.mark.parametrize("pressure", ["uniform", "hertz", "parabolic"])
def test_meridian_table_matches_the_exact_surface(pressure):
    """The sliding code tabulates an axisymmetric exact surface along its meridian (surfaces.Meridian): its
    gauge, normal and load against the exact model's own."""
    import warnings
    from pingrasp.sliding.surfaces import Meridian
    ls = pg.limit_surface("exact", MU, FN, radius=1.5 * LAM, pressure=pressure)
    M = Meridian(ls)
    assert M.max_error < 1e-8
    rng = np.random.default_rng(5)
    l = rng.normal(size=(40, 3)) * [1, 1, ls.lam]
    s0 = MU * FN
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        assert M.gauge(l) == pytest.approx(ls.gauge(l * s0), rel=1e-8)
        on = l / M.gauge(l)[:, None]
        n_exact = ls.normal(on * s0) * s0
        assert np.abs(M.normal(on) - n_exact).max() < 1e-7 * np.abs(n_exact).max()
        xi = rng.normal(size=(40, 3)) * [1, 1, 1 / ls.lam]
        assert np.abs(M.load(xi) - ls.load(xi) / s0).max() < 1e-9
        assert np.abs(np.array([M.normal(x) for x in on]) - M.normal(on)).max() < 1e-12


def test_exact_surface_against_the_independent_integrator():
    """model='exact' (uniform pressure on the disk whose first polar moment is m_max: a = 3λ/2) against the
    direct integration with the exact model's own gauge and normal."""
    import warnings
    ls = pg.limit_surface("exact", MU, FN, radius=1.5 * LAM, pressure="uniform")
    assert ls.m_max == pytest.approx(MMAX, rel=1e-9)
    ref = np.array([[0.0, 0.0, 0.0], [0.004, 0.0015, 0.04]])
    tr = pg.slide(K_JPL, ref, FN, MU, m_max=MMAX, model="exact")
    assert tr.model == "exact" and tr.status == "ok"
    same = pg.slide(K_JPL, ref, FN, MU, model=ls)
    assert np.abs(same.r - tr.r).max() < 1e-13
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r, ev = ode_slide(K_JPL, ref, FN, MU, MU, lambda l: float(ls.gauge(l)) * MU * FN,
                          lambda l: ls.normal(l), rtol=1e-8)
        assert [k for _, k in ev] == [e.kind for e in tr.events]
        assert np.abs(tr.r[:, :2] - r[:, :2]).max() < 1e-9 and np.abs(tr.r[:, 2] - r[:, 2]).max() < 1e-7
        kin = ls
        s = tr.sliding
        assert kin.gauge(tr.load[s]) == pytest.approx(1.0, abs=1e-8)
        tw = tr.twist[s] / np.linalg.norm(tr.twist[s], axis=1, keepdims=True)
        assert np.abs(tw - kin.twist(tr.load[s])).max() < 1e-6
        # with a kinetic drop, around a loop: loads on the μ_k surface, twists along its normal
        tk = pg.slide(K_JPL, loop(13), FN, MU, MUK, model=ls)
        s = tk.sliding
        kin = ls.with_mu(MUK)
        assert s.sum() > 6 and kin.gauge(tk.load[s]) == pytest.approx(1.0, abs=1e-8)
        tw = tk.twist[s] / np.linalg.norm(tk.twist[s], axis=1, keepdims=True)
        assert np.abs(tw - kin.twist(tk.load[s])).max() < 1e-6


@pytest.mark.parametrize("model", ["ellipse", "linearized"])
def test_unit_surfaces_agree_with_limit_surface(model):
    """The sliding code's private unit surfaces (scaled to μ f_n = 1) against pg.limit_surface."""
    from pingrasp.sliding.surfaces import Ellipse, Linearized, wrap_limit_surface
    ls = pg.limit_surface(model, 0.8, 2.0, m_max=5e-3)
    mine = (Ellipse if model == "ellipse" else Linearized)(ls.lam)
    wrapped = wrap_limit_surface(ls, 0.8, 2.0)
    rng = np.random.default_rng(11)
    l = rng.normal(size=(50, 3)) * [1, 1, ls.lam]
    assert mine.gauge(l) == pytest.approx(ls.gauge(l * 1.6), rel=1e-14)
    on = l / mine.gauge(l)[:, None]
    assert np.abs(mine.normal(on) - wrapped.normal(on)).max() < 1e-12 * np.abs(mine.normal(on)).max()
    xi = rng.normal(size=(50, 3))
    assert np.abs(mine.load(xi) - ls.load(xi) / 1.6).max() < 1e-14
