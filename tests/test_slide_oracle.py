"""Independent references for the sliding tests (no code shared with ``pingrasp.sliding``), and their self-checks.

* :func:`ode_slide` — the stick/slip model of SPEC §7 integrated directly in r with scipy's explicit DOP853 and
  event functions, segment by segment: sticking until ``gauge(ℓ) = μ_s f_n`` (event), the μ_s → μ_k drop as
  dr/ds = ∇g/|∇g| at a fixed frame until ``gauge(ℓ) = μ_k f_n`` (event), sliding with dr/du = λ̇ ∇g and λ̇ from
  d/du [g(ℓ) − μ_k f_n] = 0, sticking again when λ̇ falls to zero (event) or at a vertex whose new direction
  does not push (λ̇ ≤ 0). Only needs the physical gauge g(ℓ) and its gradient.
* :func:`catching_up` — Moreau's catching-up scheme (implicit Euler of the sweeping process) with many small
  frame steps: ℓ ← Π(ℓ + K Δr_e), Π the projection onto the surface in the K⁻¹ metric, here computed by a
  conic solver (clarabel) for the linearized bicone. First order in the step; μ_s = μ_k only.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pingrasp as pg


def ode_slide(K, ref, fn, mu_s, mu_k, gauge, grad, start=None, rtol=1e-11):
    """r at the samples and the events [(τ, kind)] of the stick/slip model (see the module docstring)."""
    K = np.asarray(K, float)
    ref = np.asarray(ref, float)
    N, k = ref.shape
    fn = np.broadcast_to(np.asarray(fn, float), (N,)).copy()
    r = ref[0].copy() if start is None else np.asarray(start, float).copy()
    out, events, sliding = [r.copy()], [], False
    scale = float(np.abs(ref).max())
    for i in range(N - 1):
        a, d = ref[i], ref[i + 1] - ref[i]
        f0, df = fn[i], fn[i + 1] - fn[i]
        u = 0.0
        while u < 1.0:
            if not sliding:
                def onset(x, r):
                    return gauge(K @ (a + x * d - r)) - mu_s * (f0 + x * df)
                onset.terminal, onset.direction = True, 1
                sol = solve_ivp(lambda x, r: np.zeros(k), (u, 1.0), r, events=onset, rtol=rtol, atol=1e-15)
                if not (sol.t_events[0].size and sol.t_events[0][0] < 1.0 - 1e-14):
                    break
                u = float(sol.t_events[0][0])
                events.append((i + u, "slip"))
                sliding = True
                if mu_k < mu_s:
                    re, c = a + u * d, mu_k * (f0 + u * df)

                    def back(s, r):
                        return gauge(K @ (re - r)) - c
                    back.terminal = True
                    sd = solve_ivp(lambda s, r: grad(K @ (re - r)) / np.linalg.norm(grad(K @ (re - r))),
                                   (0, 10 * scale), r, events=back, rtol=rtol, atol=1e-15, method="DOP853")
                    r = sd.y_events[0][0]
                continue

            def rate(x, r):
                n = grad(K @ (a + x * d - r))
                return (n @ (K @ d) - mu_k * df) / (n @ K @ n), n

            lam0, n0 = rate(u, r)
            if events[-1][0] != i + u and lam0 <= 1e-9 * np.linalg.norm(K @ d) / np.linalg.norm(n0) + 0.0:
                sliding = False
                events.append((i + u, "stick"))
                continue

            def stop(x, r):
                return rate(x, r)[0]
            stop.terminal, stop.direction = True, -1
            sol = solve_ivp(lambda x, r: max(rate(x, r)[0], 0.0) * rate(x, r)[1], (u, 1.0), r, events=stop,
                            rtol=rtol, atol=1e-15, method="DOP853")
            r = sol.y[:, -1]
            if sol.t_events[0].size:
                u = float(sol.t_events[0][0])
                sliding = False
                events.append((i + u, "stick"))
            else:
                u = 1.0
        out.append(r.copy())
    return np.array(out), events


def project_bicone(p, W, lam):
    """argmin ½(x − p)ᵀW(x − p) over |x_f| + |x_3|/λ ≤ 1 (clarabel SOCP)."""
    clarabel = pytest.importorskip("clarabel")
    import scipy.sparse as sp
    P = sp.csc_matrix(np.block([[W, np.zeros((3, 1))], [np.zeros((1, 4))]]))
    q = np.concatenate([-W @ p, [0.0]])
    A = sp.csc_matrix(np.array([[0, 0, 1 / lam, 1], [0, 0, -1 / lam, 1], [0, 0, 0, -1], [-1, 0, 0, 0],
                                [0, -1, 0, 0]], float))
    b = np.array([1.0, 1.0, 0.0, 0.0, 0.0])
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-12
    sol = clarabel.DefaultSolver(P, q, A, b, [clarabel.NonnegativeConeT(2), clarabel.SecondOrderConeT(3)],
                                 st).solve()
    return np.array(sol.x[:3])


def catching_up(K, ref, fn, mu, project, sub=100):
    """r at the samples by the catching-up scheme with ``sub`` frame steps per segment (μ_s = μ_k)."""
    K = np.asarray(K, float)
    Kinv = np.linalg.inv(K)
    r = np.array(ref[0], float)
    out = [r.copy()]
    c = mu * fn
    for i in range(len(ref) - 1):
        for j in range(1, sub + 1):
            re = ref[i] + j / sub * (ref[i + 1] - ref[i])
            l = c * project(K @ (re - r) / c, Kinv)
            r = re - Kinv @ l
        out.append(r.copy())
    return np.array(out)


def circle_gauge(l):
    return float(np.linalg.norm(l))


def circle_grad(l):
    return l / np.linalg.norm(l)


# --------------------------------------------------------------------------------------------
# self-checks of the references
# --------------------------------------------------------------------------------------------

def tractrix(s, d):
    """The classical tractrix: a point dragged at distance d by a puller moving along x from (0, 0), the point
    starting at (0, d): x = s − d tanh(s/d), y = d sech(s/d)."""
    return np.stack([s - d * np.tanh(s / d), d / np.cosh(s / d)], axis=1)


def test_ode_oracle_reproduces_the_tractrix():
    k, fn, mu = 100.0, 1.0, 0.5
    d = mu * fn / k
    s = np.linspace(0.0, 0.03, 31)
    ref = np.stack([s, 0 * s], axis=1)
    r, ev = ode_slide(k * np.eye(2), ref, fn, mu, mu, circle_gauge, circle_grad, start=[0.0, d])
    assert ev == [(0.0, "slip")] or ev[0][0] < 1e-9
    assert np.abs(r - tractrix(s, d)).max() < 1e-11


def test_slide_reproduces_the_tractrix():
    """The pursuit curve in closed form against the textbook tractrix (the disk starts stretched sideways on
    the friction circle, so it slips at once)."""
    k, fn, mu = 100.0, 1.0, 0.5
    d = mu * fn / k
    s = np.linspace(0.0, 0.03, 31)
    ref = np.stack([s, 0 * s], axis=1)
    tr = pg.slide(k * np.eye(2), ref, fn, mu, start=[0.0, d])
    assert np.abs(tr.r - tractrix(s, d)).max() < 1e-14
    dense = pg.slide(k * np.eye(2), np.stack([np.linspace(0, 0.03, 3001), np.zeros(3001)], 1), fn, mu,
                     start=[0.0, d])
    assert np.abs(dense.r[::100] - tractrix(s, d)).max() < 1e-14


def test_catching_up_converges_to_the_tractrix():
    """First-order convergence of the catching-up reference (here with the Euclidean disk projection)."""
    k, fn, mu = 100.0, 1.0, 0.5
    d = mu * fn / k
    s = np.linspace(0.0, 0.02, 5)
    ref = np.stack([s, 0 * s], axis=1)

    def disk(p, W):
        n = np.linalg.norm(p)
        return p / max(n, 1.0)

    def run(sub):
        K = k * np.eye(2)
        Kinv = np.linalg.inv(K)
        r = np.array([0.0, d])
        out = [r.copy()]
        for i in range(len(ref) - 1):
            for j in range(1, sub + 1):
                re = ref[i] + j / sub * (ref[i + 1] - ref[i])
                l = mu * fn * disk(K @ (re - r) / (mu * fn), Kinv)
                r = re - Kinv @ l
            out.append(r.copy())
        return np.array(out)
    e1 = np.abs(run(100) - tractrix(s, d)).max()
    e2 = np.abs(run(200) - tractrix(s, d)).max()
    assert e2 < 0.6 * e1 and e2 < 1e-5
