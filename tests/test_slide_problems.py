"""The planning and applied-force problems (§5.2.5; Exs. 5.1, 5.4, App. C.1) and a soft finger on a sphere
(Ex. 5.5, eqs. 5.31–5.33, App. C.2)."""

from __future__ import annotations

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.sliding import rotate_about_normal


# --------------------------------------------------------------------------------------------
# planning
# --------------------------------------------------------------------------------------------

def test_ex51_frame_circle_radius_and_lead_angle():
    R, k, mufn = 0.01, 100.0, 0.5
    zeta = mufn / k
    tau = np.linspace(0, 2 * np.pi, 73)
    p = pg.plan_slide(k * np.eye(2), R * np.stack([np.cos(tau), np.sin(tau)], 1), 1.0, mufn,
                      twist=np.stack([-np.sin(tau), np.cos(tau)], 1))
    # r_e = (R cos τ − ζ sin τ, R sin τ + ζ cos τ): a circle of radius √(R² + ζ²) leading by acos(R/√(R²+ζ²))
    exact = np.stack([R * np.cos(tau) - zeta * np.sin(tau), R * np.sin(tau) + zeta * np.cos(tau)], 1)
    assert np.abs(p.reference - exact).max() < 1e-17
    lead = np.arctan2(p.reference[:, 1], p.reference[:, 0]) - tau
    assert np.remainder(lead, 2 * np.pi) == pytest.approx(np.arccos(R / np.hypot(R, zeta)), abs=1e-12)
    assert np.linalg.norm(p.load, axis=1) == pytest.approx(mufn, rel=1e-14)


@pytest.mark.parametrize("k, model", [(2, None), (3, "ellipse"), (3, "linearized")])
def test_plan_then_predict_reproduces_the_path(k, model):
    """Polyline paths: the planned frame path slid by pg.slide (μ_k = μ) puts the contact back on the path."""
    rng = np.random.default_rng(7)
    path = np.cumsum(rng.normal(size=(10, k)) * ([0.01, 0.01, 0.2][:k]), axis=0)
    path[4] = path[3]                                     # a pause in the path
    K = np.array([[300.0, -120.0], [-120.0, 90.0]]) if k == 2 else np.array(
        [[1650.0, 440.0, 14.0], [440.0, 1580.0, 14.0], [14.0, 14.0, 0.9]])
    kw = {} if k == 2 else dict(m_max=7e-3, model=model)
    fn = np.linspace(2.0, 3.0, 10)
    p = pg.plan_slide(K, path, fn, 0.8, **kw)
    assert len(p.reference) == 2 * 8 and set(p.index) == set(range(10))   # segment 3-4 is skipped
    tr = pg.slide(K, p.reference, p.f_n, 0.8, start=p.r[0], **kw)
    assert np.abs(tr.r - p.r).max() < 1e-12
    assert np.abs(tr.load - p.load).max() < 1e-9 * np.abs(p.load).max()


def test_plan_bad_input():
    with pytest.raises(pg.InvalidGraspError, match="path does not move"):
        pg.plan_slide(np.eye(2), np.zeros((3, 2)), 1.0, 0.5)
    with pytest.raises(pg.InvalidGraspError, match=r"twist\[1\] is zero"):
        pg.plan_slide(np.eye(2), [[0, 0], [1, 0]], 1.0, 0.5, twist=[[1, 0], [0, 0]])
    with pytest.raises(pg.InvalidGraspError, match="path has 3 columns"):
        pg.plan_slide(np.eye(2), np.zeros((3, 3)), 1.0, 0.5)
    with pytest.raises(pg.InvalidGraspError, match="m_max is required"):
        pg.plan_slide(np.eye(3), np.eye(3), 1.0, 0.5)


# --------------------------------------------------------------------------------------------
# applied force: Ex. 5.4 / App. C.1 (c1 = c2 = 1, ζ = 0.5)
# --------------------------------------------------------------------------------------------

def c1_profile(phase3, n=400):
    """The four phases of Ex. 5.4 (μ f_n = 0.5, k = 1: ζ = 0.5), sampled phase by phase."""
    mf = 0.5
    q = np.pi / 4
    t1 = np.linspace(0, q, n)
    t2 = np.linspace(q, 2 * q, n)
    t3 = np.linspace(2 * q, 3 * q, n)
    t4 = np.linspace(3 * q, np.pi, n)
    f1 = np.stack([2 * np.sqrt(2) / np.pi * mf * t1] * 2, 1)
    f2 = mf * np.stack([np.cos(t2), np.sin(t2)], 1)
    f3 = phase3(t3, mf)
    f4 = mf * np.stack([np.cos(t4), np.sin(t4)], 1)
    return np.concatenate([t1, t2, t3, t4]), np.concatenate([f1, f2, f3, f4])


def c1_closed_form(tau, c1=1.0, c2=1.0, zeta=0.5, n=400):
    """App. C.1's r(τ) and r_e(τ), phase by phase as :func:`c1_profile` samples them."""
    s2 = np.sqrt(2)
    r = np.zeros((tau.size, 2))
    re = np.zeros((tau.size, 2))
    for i, t in enumerate(tau):
        phase = i // n
        if phase == 0:
            r[i] = 0
            re[i] = zeta * 2 * s2 / np.pi * t
        elif phase == 1:
            r[i] = c1 * np.array([np.sin(t) - 1 / s2, -np.cos(t) + 1 / s2])
            re[i] = r[i] + zeta * np.array([np.cos(t), np.sin(t)])
        elif phase == 2:
            r[i] = c1 * np.array([(s2 - 1) / s2, 1 / s2])
            re[i] = [(s2 - 1) / s2 * c1 - 4 * zeta / (s2 * np.pi) * (t - np.pi / 2), c1 / s2 + zeta / s2]
        else:
            r[i] = [c2 * np.sin(t) + ((s2 - 1) * c1 - c2) / s2, -c2 * np.cos(t) + (c1 - c2) / s2]
            re[i] = r[i] + zeta * np.array([np.cos(t), np.sin(t)])
    return r, re


def corrected_phase3(t, mf):
    """thesis-notes: C.1's r_e implies f = μ f_n [−(2√2/π)(τ − π/2), 1/√2] in phase 3."""
    return mf * np.stack([-(2 * np.sqrt(2) / np.pi) * (t - np.pi / 2), np.full_like(t, 1 / np.sqrt(2))], 1)


def printed_phase3(t, mf):
    """As printed in Ex. 5.4: [−(μ f_n/√2) tan τ, μ f_n/√2] (infinite at τ = π/2)."""
    with np.errstate(divide="ignore"):
        return mf / np.sqrt(2) * np.stack([-np.tan(t), np.ones_like(t)], 1)


def test_c1_with_the_corrected_phase3_force():
    tau, f = c1_profile(corrected_phase3)
    res = pg.slide_under_force(np.eye(2), f, 1.0, 0.5, rate=1.0, tau=tau)
    r, re = c1_closed_form(tau)
    assert np.abs(res.r - r).max() < 2e-6                 # trapezoidal rule on 400 samples per phase
    assert np.abs(res.reference - re).max() < 2e-6
    q = np.pi / 4
    assert res.sliding[(tau > q) & (tau < 2 * q)].all() and res.sliding[(tau > 3 * q)].all()
    assert not res.sliding[(tau < q - 1e-9) | ((tau > 2 * q) & (tau < 3 * q - 1e-9))].any()


def test_c1_printed_phase3_force_is_outside_the_friction_circle():
    tau, f = c1_profile(printed_phase3)
    f[~np.isfinite(f)] = 1e6
    with pytest.raises(pg.InvalidGraspError, match="outside the friction limit surface"):
        pg.slide_under_force(np.eye(2), f, 1.0, 0.5, tau=tau)


def test_applied_force_soft_finger_slides_along_the_normal():
    ls = pg.limit_surface("ellipse", 1.0, 2.0, m_max=7e-3)
    psi = np.linspace(0, 1.2, 50)
    load = ls.load(np.stack([np.cos(psi), np.sin(psi), 30 * np.sin(psi)], 1))
    res = pg.slide_under_force(np.diag([1000.0, 1000.0, 0.9]), load, 2.0, 1.0, m_max=7e-3, rate=0.01)
    assert res.sliding.all()
    assert np.abs(res.twist / 0.01 - ls.twist(load)).max() < 1e-12
    assert np.abs(res.load - (res.reference - res.r) @ np.diag([1000.0, 1000.0, 0.9])).max() < 1e-12


# --------------------------------------------------------------------------------------------
# Ex. 5.5: a soft finger along a latitude of a sphere (R = 7 cm, θ = 45°, 0 ≤ φ ≤ 90°)
# --------------------------------------------------------------------------------------------

C1 = np.array([[1650, 440, 310, 14], [440, 1580, 190, 14], [310, 190, 1060, 0.9], [14, 14, 0.9, 0.9]], float)
C2_0 = np.array([[1175, 35, 85, 0], [35, 2055, 350, 20], [85, 350, 1060, 0.9], [0, 20, 0.9, 0.9]], float)
C2_90 = np.array([[2055, -35, 350, 20], [-35, 1175, -85, 0], [350, -85, 1060, 0.9], [20, 0, 0.9, 0.9]], float)


def ex55_path(n=91, R=0.07):
    phi = np.radians(np.linspace(0, 90, n))
    s = np.sin(np.pi / 4)
    pts = R * np.stack([s * np.cos(phi), s * np.sin(phi), np.full(n, np.cos(np.pi / 4))], 1)
    return phi, pts, np.stack([-np.sin(phi), np.cos(phi), 0 * phi], 1)


def test_ex55_loads_lambda_and_commands():
    R = 0.07
    phi, pts, dirs = ex55_path()
    p = pg.plan_sphere_slide(pts, C1, 2.0, 1.0, 7e-3, spin=1 / R, directions=dirs)
    assert p.lam == pytest.approx(3.5e-3, rel=1e-15)
    # eq. 5.33: f_l = (R/λ) μ f_n / √(R²/λ² + 1), m_n = μ f_n λ / √(R²/λ² + 1)
    assert p.load[:, 0] == pytest.approx(1.9975, abs=5e-5)
    assert p.load[:, 3] == pytest.approx(3.496e-4, abs=5e-8)
    assert p.load[:, 1] == pytest.approx(0.0, abs=1e-15) and p.load[:, 2] == pytest.approx(2.0)
    q = R / p.lam
    assert p.load[0, 0] == pytest.approx(q * 2.0 / np.sqrt(q * q + 1), rel=1e-14)
    # the commanded path lies inside the sphere; with K_p constant in the contact frame it is level (a constant
    # height offset) and slightly below r (coupling in K_p)
    assert (np.linalg.norm(p.reference, axis=1) < R).all()
    dz = p.reference[:, 2] - pts[:, 2]
    assert np.ptp(dz) < 1e-15 and dz[0] < 0
    assert np.abs(p.deflection - p.deflection[0]).max() < 1e-15


def test_ex55_world_fixed_stiffness_and_the_14_percent():
    """App. C.2: K_p of the world-fixed stiffness is eq. C.1 turned about n by π/4 − φ (the printed end-point
    matrices to their digits); the friction deflection then differs from the constant-K_p case by up to 13.5 %
    of its own size (the thesis: "the maximum error in |δr| is about 14 %")."""
    R = 0.07
    phi, pts, dirs = ex55_path()
    Kv = rotate_about_normal(C1, np.pi / 4 - phi)
    assert np.abs(Kv[0] - C2_0).max() < 4 and np.abs(Kv[-1] - C2_90).max() < 4
    assert np.abs(Kv[0, :, 3] - C2_0[:, 3]).max() < 0.25
    a = pg.plan_sphere_slide(pts, C1, 2.0, 1.0, 7e-3, spin=1 / R, directions=dirs)
    b = pg.plan_sphere_slide(pts, Kv, 2.0, 1.0, 7e-3, spin=1 / R, directions=dirs)
    assert np.abs(b.deflection[45] - a.deflection[45]).max() < 1e-15        # mid-way both stiffnesses agree
    da = np.linalg.norm(a.friction_deflection[:, :3], axis=1)
    db = np.linalg.norm(b.friction_deflection[:, :3], axis=1)
    err = np.abs(da - db) / db
    assert err.max() == pytest.approx(0.135, abs=0.005)
    assert np.argmax(err) in (0, len(phi) - 1)                             # largest at the end points
    assert np.ptp(b.reference[:, 2] - pts[:, 2]) > 1e-5                     # varies in Z (Fig. 5.13)


def test_sphere_bad_input():
    phi, pts, dirs = ex55_path(5)
    with pytest.raises(pg.InvalidGraspError, match="one sphere"):
        pg.plan_sphere_slide(pts * [[1.0], [1.0], [1.1], [1.0], [1.0]], C1, 2.0, 1.0, 7e-3)
    with pytest.raises(pg.InvalidGraspError, match=r"stiffness must be \(4, 4\)"):
        pg.plan_sphere_slide(pts, np.eye(3), 2.0, 1.0, 7e-3)
    with pytest.raises(pg.InvalidGraspError, match="m_max must be a positive"):
        pg.plan_sphere_slide(pts, C1, 2.0, 1.0, 0.0)
