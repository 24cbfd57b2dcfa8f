"""Prediction on a sphere (and a plane) for point and soft fingers (issue 10 item 2): ``pg.slide_on_surface``,
checked against ``pg.slide`` on a plane, against an independent implicit (return-mapping) stepper on a sphere,
and against the plan of Ex. 5.5 (``pg.plan_sphere_slide``) replayed as a prediction."""

from __future__ import annotations

import numpy as np
import pytest

import pingrasp as pg

PLANE = pg.sliding.Plane([0, 0, 0], [0, 0, 1])        # the object above z = 0: frames at z > 0 press it


def test_point_finger_on_a_plane_is_slide():
    """Ex. 5.3 with a decoupled normal spring (k_n): the same events and path as pg.slide (its closed forms)."""
    k, kn = 85.0, 500.0
    V = np.array([[0, 0.040], [0, 0], [0.05, 0]])
    tr = pg.slide_on_surface(np.diag([k, k, kn]), np.c_[V, np.full(3, 2.5 / kn)], PLANE, 0.45, mu_k=0.367)
    ref = pg.slide(k * np.eye(2), V, 2.5, 0.45, mu_k=0.367)
    assert [(e.index, e.kind) for e in tr.events] == [(e.index, e.kind) for e in ref.events]
    assert np.allclose(tr.event_tau, ref.event_tau, atol=1e-12)
    assert np.abs(tr.r[:, :2] - ref.r).max() < 1e-10 and np.allclose(tr.f_n, 2.5)
    assert np.allclose(tr.event_load[2][:2], [0.651, -0.9175], atol=5e-5)


@pytest.mark.parametrize("model", ["ellipse", "exact"])
def test_soft_finger_on_a_plane_is_slide(model):
    """A coupled 3×3 (x, y, φ) stiffness, a pause and a reversal: pg.slide's integrated soft finger."""
    K3 = np.array([[100.0, 20, 0.3], [20, 60, -0.2], [0.3, -0.2, 0.05]])
    V = np.array([[0, 0, 0], [0.02, 0.005, 0.3], [0.03, -0.01, -0.2], [0.03, -0.01, -0.2], [0.0, 0.0, 0.5]])
    K4 = np.zeros((4, 4))
    K4[np.ix_([0, 1, 3], [0, 1, 3])] = K3
    K4[2, 2] = 400.0
    ref = np.c_[V[:, :2], np.full(len(V), 1.0 / 400.0), V[:, 2]]
    tr = pg.slide_on_surface(K4, ref, PLANE, 0.5, mu_k=0.4, m_max=0.005, model=model)
    s = pg.slide(K3, V, 1.0, 0.5, mu_k=0.4, m_max=0.005, model=model)
    assert [(e.index, e.kind) for e in tr.events] == [(e.index, e.kind) for e in s.events]
    assert np.allclose(tr.event_tau, s.event_tau, atol=1e-7)
    assert np.abs(tr.r[:, [0, 1, 3]] - s.r).max() < 1e-8 and np.abs(tr.load[:, [0, 1, 3]] - s.load).max() < 1e-7
    assert tr.sliding.tolist() == s.sliding.tolist() and tr.lam == pytest.approx(s.lam)


def _return_mapping(tr, K, ref, R, mu, nsub, lam=None):
    """Backward Euler with return mapping (first order): per substep the trial load sticks; outside the surface the
    contact moves on the sphere so that the load is on it with the step along its normal (normality), a square
    system in the step's tangent components (and torsion) solved by MINPACK."""
    from scipy.optimize import root
    soft = lam is not None

    def parts(x, phi, re, Ki):
        w = Ki @ (np.r_[re[:3] - x, re[3] - phi] if soft else re - x)
        n = -x / R
        fn = w[:3] @ n
        ft = w[:3] - fn * n
        g = np.hypot(np.linalg.norm(ft), w[3] / lam) if soft else np.linalg.norm(ft)
        return w, n, fn, ft, g

    x, phi = tr.r[0, :3].copy(), (tr.r[0, 3] if soft else 0.0)
    out = [tr.r[0].copy()]
    for i in range(len(ref) - 1):
        for j in range(1, nsub + 1):
            u = j / nsub
            re, Ki = ref[i] + u * (ref[i + 1] - ref[i]), K[i] + u * (K[i + 1] - K[i])
            w, n, fn, ft, g = parts(x, phi, re, Ki)
            if g <= mu * fn:
                continue
            t1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
            t1 /= np.linalg.norm(t1)
            t2 = np.cross(n, t1)

            def moved(z):
                v = x + z[0] * t1 + z[1] * t2
                return R * v / np.linalg.norm(v)

            def res(z):
                xp = moved(z)
                wp, npp, fnp, ftp, gp = parts(xp, phi + (z[2] if soft else 0.0), re, Ki)
                d = xp - x
                # the step's tangent part along the load's tangent part (and, soft, with the torsion: normality)
                a = np.array([d @ t1, d @ t2] + ([z[2]] if soft else []))
                nu = np.array([ftp @ t1, ftp @ t2] + ([wp[3] / lam ** 2] if soft else []))    # ∝ ∇ of the ellipse
                if not soft:
                    return np.r_[gp - mu * fnp, a[0] * nu[1] - a[1] * nu[0]]
                # a ∥ ν: the two components of a × ν other than the one along ν's largest entry
                big = int(np.argmax(np.abs(nu)))
                return np.r_[gp - mu * fnp, np.delete(np.cross(a, nu), big)]

            z = root(res, np.zeros(3 if soft else 2), method="hybr", options={"xtol": 1e-14}).x
            x = moved(z)
            phi += z[2] if soft else 0.0
        out.append(np.r_[x, phi] if soft else x.copy())
    return np.array(out)


@pytest.mark.parametrize("soft", [False, True])
def test_sphere_against_return_mapping(soft):
    """A per-sample (turning) anisotropic stiffness on a sphere of 5 cm, a soft finger with torsion coupling: the
    prediction agrees with the Richardson extrapolation of a first-order implicit stepper written here (curvature
    and normality only): 1e-8 m and 1.3e-7 rad with 50/100 substeps per segment (shrinking 4x per halving)."""
    R, mu, N = 0.05, 0.5, 3
    a = np.radians(np.linspace(0, 20, N))
    ref = (R - 0.002) * np.stack([np.sin(a), 0.3 * np.sin(2 * a), np.cos(a)], 1)
    K3 = np.array([[200.0, 30, 10], [30, 150, -20], [10, -20, 300]])
    turn = np.array([[[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]] for t in np.linspace(0, 0.6, N)])
    K = turn @ K3 @ np.swapaxes(turn, 1, 2)
    if soft:
        K4 = np.zeros((N, 4, 4))
        K4[:, :3, :3], K4[:, 3, 3], K4[:, :3, 3], K4[:, 3, :3] = K, 0.02, [0.3, -0.2, 0.0], [0.3, -0.2, 0.0]
        K, ref = K4, np.c_[ref, np.linspace(0, 0.4, N)]
    tr = pg.slide_on_surface(K, ref, pg.Sphere([0, 0, 0], R), mu, m_max=2e-3 if soft else None)
    assert tr.status == "ok" and tr.sliding.tolist() == [False, True, True]
    o1, o2 = (_return_mapping(tr, K, ref, R, mu, n, tr.lam) for n in (50, 100))
    d1, d2 = np.abs(o1 - tr.r).max(axis=0), np.abs(o2 - tr.r).max(axis=0)
    assert np.all((d2 > 0.45 * d1) & (d2 < 0.55 * d1))                          # first order, towards tr
    rich = np.abs(2 * o2 - o1 - tr.r).max(axis=0)
    assert rich[:3].max() < 2e-8 and (not soft or rich[3] < 3e-7)
    assert np.allclose(np.linalg.norm(tr.r[:, :3], axis=1), R, atol=1e-13)
    assert np.allclose(tr.alpha[1:], 1.0, atol=1e-8)


def _example_5_5(N, case):
    R = 0.07
    phi = np.radians(np.linspace(0, 90, N))
    pts = R * np.stack([np.sin(np.pi / 4) * np.cos(phi), np.sin(np.pi / 4) * np.sin(phi), np.full(N, np.cos(np.pi / 4))], 1)
    C1 = np.array([[1650, 440, 310, 14], [440, 1580, 190, 14], [310, 190, 1060, 0.9], [14, 14, 0.9, 0.9]])
    K4 = np.broadcast_to(C1, (N, 4, 4)) if case == 1 else pg.sliding.rotate_about_normal(C1, np.pi / 4 - phi)
    plan = pg.plan_sphere_slide(pts, K4, 2.0, 1.0, 7e-3, spin=1 / R)
    Rm = np.zeros((N, 4, 4))
    Rm[:, :3, :3], Rm[:, 3, 3] = plan.frames, 1.0
    K_world = Rm @ K4 @ np.swapaxes(Rm, 1, 2)                       # the contact-frame stiffness in world axes
    s = R * np.sin(np.pi / 4) * phi                                 # arc length; the finger spins 1/R per metre
    ref = np.c_[plan.reference, s / R + plan.rotation]
    tr = pg.slide_on_surface(K_world, ref, pg.Sphere([0, 0, 0], R), 1.0, m_max=7e-3, start=np.r_[pts[0], 0.0])
    return tr, pts, plan


@pytest.mark.parametrize("case", [1, 2])
def test_example_5_5_prediction(case):
    """The frame commands that plan_sphere_slide computes for Ex. 5.5 (μ = 1, f_n = 2 N, m_max = 7e-3 N·m,
    R = 7 cm, the latitude 45° from 0° to 90°), replayed through the prediction: the contact traces the latitude
    and carries eq. 5.33's loads. The frame is sampled (straight between samples), so the contact path converges
    at second order in the sample spacing (1.5e-6 m at 1°, 4.2e-7 m at 0.5°) and the steady loads at first order (a chord turns the
    slip direction at its ends: pg.slide shows the same on a plane); extrapolated they are eq. 5.33's
    f_l = 1.9975 N, m_n = 3.496e-4 N·m, with f_n = 2 N and λ = 3.5 mm."""
    (a, pa, _), (b, pb, plan) = _example_5_5(31, case), _example_5_5(61, case)
    assert a.lam == pytest.approx(3.5e-3, rel=1e-12) and a.status == b.status == "ok"
    ea, eb = np.abs(a.r[:, :3] - pa).max(), np.abs(b.r[:, :3] - pb).max()
    assert eb < ea / 2.8 and eb < 4e-6             # 9.3e-6 -> 3.1e-6 m here; 4.9e-6, 1.5e-6, 4.2e-7 at 46, 91, 181
    assert np.allclose(b.r[:, 2], 0.07 * np.cos(np.pi / 4), atol=5e-6) and b.sliding[1:].all()
    mid_a, mid_b = a.r.shape[0] // 2, b.r.shape[0] // 2
    for col, value in ((0, 1.9975), (2, 3.496e-4)):
        fa, fb = (a.friction_load[mid_a, col], b.friction_load[mid_b, col])
        assert abs(2 * fb - fa - value) < 2e-3 * value                    # first-order extrapolation
        assert abs(fb - value) < abs(fa - value)
    assert abs(2 * b.f_n[mid_b] - a.f_n[mid_a] - 2.0) < 1e-3
    assert plan.load[0, 0] == pytest.approx(1.9975, abs=5e-5) and plan.load[0, 3] == pytest.approx(3.496e-4, abs=5e-8)


def test_settled_start_and_curvature():
    """Without ``start`` the contact rests where a frictionless contact would (zero friction load); on a sphere a
    steady slide needs more normal force than the frame's radial deflection gives on a plane (the κ term)."""
    R = 0.05
    a = np.radians(np.linspace(0, 30, 7))
    ref = (R - 0.002) * np.stack([np.sin(a), np.zeros(7), np.cos(a)], 1)
    tr = pg.slide_on_surface(200.0 * np.eye(3), ref, pg.Sphere([0, 0, 0], R), 0.5)
    assert tr.alpha[0] == pytest.approx(0.0, abs=1e-12) and tr.f_n[0] == pytest.approx(0.4)
    assert tr.sliding[1:].all() and np.allclose(tr.f_n[2:], tr.f_n[-1]) and tr.f_n[-1] > 0.4
    assert np.allclose(np.linalg.norm(tr.r, axis=1), R, atol=1e-13)


@pytest.mark.parametrize("kwargs,match", [
    (dict(stiffness=-np.eye(3)), "positive definite"),
    (dict(stiffness=np.eye(2)), "stiffness must be"),
    (dict(reference=np.full((3, 3), np.nan)), "reference"),
    (dict(reference=np.zeros((3, 5))), "reference must be"),
    (dict(mu_k=0.9), "mu_k"),
    (dict(mu=0.0), "mu"),
    (dict(surface=(0, 0, 0)), "surface"),
    (dict(reference=np.array([[0, 0, -0.01], [0.01, 0, -0.01]])), "does not press"),
])
def test_bad_input(kwargs, match):
    args = dict(stiffness=200.0 * np.eye(3), reference=np.array([[0, 0, 0.002], [0.01, 0, 0.002]]), surface=PLANE,
                mu=0.5)
    args.update(kwargs)
    with pytest.raises(pg.InvalidGraspError, match=match):
        pg.slide_on_surface(**args)


def test_soft_finger_needs_m_max_and_a_smooth_surface():
    ref = np.array([[0, 0, 0.002, 0], [0.01, 0, 0.002, 0]])
    with pytest.raises(pg.InvalidGraspError, match="m_max is required"):
        pg.slide_on_surface(np.diag([200, 200, 200, 0.1]), ref, PLANE, 0.5)
    with pytest.raises(pg.InvalidGraspError, match="linearized"):
        pg.slide_on_surface(np.diag([200, 200, 200, 0.1]), ref, PLANE, 0.5, m_max=1e-3, model="linearized")
