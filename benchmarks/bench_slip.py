"""Benchmark of the slip measures and load limits (issue 9 goals), ratios measured side by side in one run.

1. ``slip_analysis`` over 2,000 loads against the same arithmetic written directly in vectorised numpy
   (δx = K_e⁻¹ f, δf = −K_p ^P_BJ δx, the friction loads, α, δV and δV_lin; the grasp's matrices precomputed
   once, as slip_analysis caches them per grasp). Goal: within 3x.
2. ``safe_region`` over 3,600 directions against a Python loop of ``max_load`` over the same directions.
   Goal: at least 20x faster.

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_slip.py [--repeat 30]

Times are the best of ``--repeat`` runs (this shared VM's speed drifts; medians are printed too).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import pingrasp as pg  # noqa: E402
from grasps import allegro_grasp  # noqa: E402


def best_and_median(fn, repeat):
    fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), statistics.median(ts)


def numpy_reference(K_inv, T, rows, f0, mu, a, u, F):
    """The arithmetic of slip_analysis (linearized model, soft/point contacts, f₀ off the kinks) in plain vectorised
    numpy, with the grasp's maps precomputed once (K_e⁻¹, T = −K_p ^P_BJ K_e⁻¹ and u, as slip_analysis caches them):
    the same outputs — δx_b, δf and f per contact, f_n′, α, δV, δV_lin, dV, worst contact, separating."""
    n_c = f0.shape[0]
    dx = F @ K_inv.T                                                       # δx_b = K_e⁻¹ f_b
    df = (F @ T.T).reshape(F.shape[0], n_c, 6)                             # eq. 4.5
    f = f0 + df
    delta_f = [df[:, i, r] for i, r in enumerate(rows)]
    forces = [f[:, i, r] for i, r in enumerate(rows)]
    ft = np.hypot(f[..., 0], f[..., 1])
    nu = ft + a * np.abs(f[..., 5])                                        # eq. 4.4
    fn = f[..., 2]
    alpha = np.where(fn > 0, nu / (mu * np.where(fn > 0, fn, 1.0)), np.inf)   # eq. 4.12
    nu0 = np.hypot(f0[:, 0], f0[:, 1]) + a * np.abs(f0[:, 5])
    dV = (nu - mu * fn) - (nu0 - mu * f0[:, 2])                            # eq. 4.22
    ft0 = np.hypot(f0[:, 0], f0[:, 1])
    dV_lin = ((f0[:, 0] * df[..., 0] + f0[:, 1] * df[..., 1]) / ft0 + a * np.sign(f0[:, 5]) * df[..., 5]
              - mu * df[..., 2])                                            # eq. 4.23 (first order)
    dVq = dx @ u.T                                                          # eq. 4.17
    return dx, delta_f, forces, fn, alpha, dV, dV_lin, dVq, np.argmax(alpha, axis=1), fn <= 0


def numpy_minimal(K_inv, T4, f4, mu, a, F):
    """Only α, δV and δV_lin, from the friction rows of T in component-major blocks (the least numpy can do)."""
    n_c = f4.shape[1]
    d4 = (F @ T4.T).reshape(F.shape[0], 4, n_c)
    f = d4 + f4
    nu = np.hypot(f[:, 0], f[:, 1]) + a * np.abs(f[:, 2])
    fn = f[:, 3]
    alpha = np.where(fn > 0, nu / (mu * np.where(fn > 0, fn, 1.0)), np.inf)
    nu0 = np.hypot(f4[0], f4[1]) + a * np.abs(f4[2])
    ft0 = np.hypot(f4[0], f4[1])
    dV_lin = (f4[0] * d4[:, 0] + f4[1] * d4[:, 1]) / ft0 + a * np.sign(f4[2]) * d4[:, 2] - mu * d4[:, 3]
    return alpha, (nu - mu * fn) - (nu0 - mu * f4[3]), dV_lin


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--loads", type=int, default=2000)
    ap.add_argument("--directions", type=int, default=3600)
    args = ap.parse_args(argv)

    g = allegro_grasp(3, kinds=("soft", "point", "point", "soft"), preload=1.0)
    m_max = [2.5 * (abs(c.wrench[5]) + 0.01 * c.wrench[2]) if c.kind == "soft" else None for c in g.contacts]
    kw = dict(mu=0.8, m_max=m_max)
    rng = np.random.default_rng(0)
    F = rng.normal(size=(args.loads, 6)) * np.r_[[0.3] * 3, [0.01] * 3]

    # --- 1. slip_analysis vs numpy -----------------------------------------------------------------
    st = pg.grasp_stiffness(g)
    J = pg.friction.contact_maps(g)
    K_inv = np.linalg.inv(st.K_e)
    T = -st.K_p @ J.reshape(-1, 6) @ K_inv
    f0 = np.array([c.wrench for c in g.contacts])
    mu = np.full(4, 0.8)
    a = np.array([0.8 * c.wrench[2] / mm if mm else 0.0 for c, mm in zip(g.contacts, m_max)])
    rows = [np.nonzero(c.H.any(axis=0))[0] for c in g.contacts]
    s = pg.slip_analysis(g, F, **kw)
    u = s.u
    ref = numpy_reference(K_inv, T, rows, f0, mu, a, u, F)
    assert np.allclose(s.alpha, ref[4], rtol=1e-10) and np.allclose(s.delta_V, ref[5], rtol=1e-9, atol=1e-12)
    assert np.allclose(s.delta_V_linear, ref[6], rtol=1e-9, atol=1e-12) and np.allclose(s.dV, ref[7], atol=1e-12)
    assert all(np.allclose(x, y, atol=1e-12) for x, y in zip(s.forces, ref[2]))
    t_api = best_and_median(lambda: pg.slip_analysis(g, F, **kw), args.repeat)
    t_np = best_and_median(lambda: numpy_reference(K_inv, T, rows, f0, mu, a, u, F), args.repeat)
    T4 = np.stack([T.reshape(-1, 6, 6)[:, k] for k in (0, 1, 5, 2)])
    f4 = np.stack([f0[:, k] for k in (0, 1, 5, 2)])
    mini = numpy_minimal(K_inv, T4.reshape(-1, 6), f4, mu, a, F)
    assert np.allclose(mini[0], s.alpha, rtol=1e-10) and np.allclose(mini[1], s.delta_V, rtol=1e-9, atol=1e-12)
    t_min = best_and_median(lambda: numpy_minimal(K_inv, T4.reshape(-1, 6), f4, mu, a, F), args.repeat)
    r1 = t_api[0] / t_np[0]
    print(f"slip_analysis, Allegro (2 soft + 2 point), {args.loads} loads:")
    print(f"  pingrasp {1e3 * t_api[0]:.3f} ms (median {1e3 * t_api[1]:.3f}), numpy reference {1e3 * t_np[0]:.3f} ms "
          f"(median {1e3 * t_np[1]:.3f}): ratio {r1:.2f}x (goal <= 3x) {'MET' if r1 <= 3 else 'NOT MET'}")
    print(f"  against numpy computing only alpha, deltaV, deltaV_lin ({1e3 * t_min[0]:.3f} ms): "
          f"{t_api[0] / t_min[0]:.2f}x")

    # --- 2. safe_region vs a loop of max_load ---------------------------------------------------------
    th = np.linspace(0, 2 * np.pi, args.directions, endpoint=False)
    D = np.zeros((args.directions, 6))
    D[:, 0], D[:, 1] = np.cos(th), np.sin(th)
    t_region = best_and_median(lambda: pg.safe_region(g, D, **kw), args.repeat)
    r = pg.safe_region(g, D, **kw)

    def loop():
        return [pg.max_load(g, d, **kw).magnitude for d in D]
    t0 = time.perf_counter()
    mags = loop()
    t_loop = time.perf_counter() - t0
    assert np.allclose(mags, r.magnitude, rtol=1e-12)
    r2 = t_loop / t_region[0]
    print(f"safe_region, {args.directions} directions: {1e3 * t_region[0]:.2f} ms (median {1e3 * t_region[1]:.2f}); "
          f"loop of max_load {1e3 * t_loop:.0f} ms: {r2:.0f}x faster (goal >= 20x) {'MET' if r2 >= 20 else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
