"""Benchmark: a 100×100 five-bar stiffness map (loop closures included) against a per-configuration loop
over the public API, in the same run.

    .venv/bin/python benchmarks/bench_map.py [--grid 100] [--repeat 5] [--loop-sample N]

The vectorised call is timed warm (best of --repeat; the first call, which also imports scipy.spatial,
is reported separately). The loop calls ``Hand.fingertip_jacobian`` per configuration (Newton loop
closure from the previous solution, continuation from the reference when that fails, kinematics) and
computes K_p, its eigenvalues and condition number with numpy; a configuration that raises
SingularConfigurationError counts as unassembled. ``--loop-sample N`` times an evenly spaced subset
and extrapolates (reported as such). Both results are compared point by point.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import pingrasp as pg
from pingrasp.maps import stiffness_map


def api_loop(hand, finger, thetas, K):
    names = hand.joint_names(finger)
    H = np.eye(3)[[0, 1]]
    C = np.linalg.inv(K)
    Kp = np.full((len(thetas), 3, 3), np.nan)
    cond = np.full(len(thetas), np.nan)
    ok = np.zeros(len(thetas), dtype=bool)
    for i, th in enumerate(thetas):
        try:
            J = hand.fingertip_jacobian(dict(zip(names, th)), finger)
        except pg.SingularConfigurationError:
            continue
        B = H @ J
        Kc = np.linalg.inv(B @ C @ B.T)
        ev = np.linalg.eigvalsh(Kc)
        Kp[i] = H.T @ Kc @ H
        cond[i] = ev[-1] / ev[0]
        ok[i] = True
    return Kp, cond, ok


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--loop-sample", type=int, default=0, help="time the loop on N points only (0: all)")
    args = ap.parse_args(argv)
    hand = pg.Hand.load("five_bar")
    K = np.diag([1.43, 1.51])
    a = np.radians(np.linspace(35, 125, args.grid))
    b = np.radians(np.linspace(-20, 125, args.grid))
    th = np.stack(np.meshgrid(a, b, indexing="ij"), axis=-1).reshape(-1, 2)
    N = th.shape[0]

    t0 = time.perf_counter()
    m = stiffness_map(hand, "left", th, K)
    first = time.perf_counter() - t0
    times, cpu = [], []
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        m = stiffness_map(hand, "left", th, K)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    best, med = min(times), float(np.median(times))

    idx = np.arange(N) if not args.loop_sample else np.unique(np.linspace(0, N - 1, args.loop_sample).astype(int))
    t0, c0 = time.perf_counter(), time.process_time()
    Kp, cond, ok = api_loop(hand, "left", th[idx], K)
    loop = time.perf_counter() - t0
    loop_cpu = (time.process_time() - c0) * N / idx.size
    loop_full = loop * N / idx.size

    same_flags = bool(np.array_equal(ok, m.assembled[idx]))
    both = ok & m.assembled[idx]
    err = float(np.max(np.abs(Kp[both] - m.K_p[idx][both])) / np.max(np.abs(Kp[both])))
    print(f"five-bar map {args.grid}x{args.grid} = {N} configurations, {int(m.assembled.sum())} assembled")
    print("| path | wall time (s) | per point (µs) |")
    print("|---|---|---|")
    print(f"| stiffness_map, first call (imports scipy.spatial) | {first:.3f} | {first / N * 1e6:.1f} |")
    print(f"| stiffness_map, warm, best of {args.repeat} (median {med:.3f}) | {best:.3f} | {best / N * 1e6:.1f} |")
    tag = "" if idx.size == N else f" (timed on {idx.size} points, extrapolated)"
    print(f"| public-API loop{tag} | {loop_full:.3f} | {loop_full / N * 1e6:.1f} |")
    print(f"CPU time (process_time, insensitive to other load): map best {min(cpu):.3f} s, loop {loop_cpu:.3f} s")
    print(f"speed-up (loop / warm best): {loop_full / best:.1f}x; goal <= 0.5 s: {'met' if best <= 0.5 else 'NOT met'};"
          f" >= 10x: {'met' if loop_full / best >= 10 else 'NOT met'}")
    print(f"same assembled flags: {same_flags}; max |ΔK_p| / max|K_p| = {err:.2e}")


if __name__ == "__main__":
    main()
