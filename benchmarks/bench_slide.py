"""Benchmark (issue 10): ``pg.slide`` on Ex. 5.3 sampled at 10⁵ frame positions against a per-sample Python
pursuit loop on the same samples, in the same run.

    python benchmarks/bench_slide.py [--samples 100000] [--repeat 5] [--x-leg 0.05]

Ex. 5.3: a point finger (k = 85 N/m isotropic, f_n = 2.5 N, μ_s = 0.45, μ_k = 0.367) whose frame moves
from (0, 40) mm to the origin and then along +x (``--x-leg``, default 50 mm), the whole L sampled at
``--samples`` evenly spaced positions (the corner is a sample).

The reference loop is the obvious per-sample algorithm in plain Python floats (no numpy per sample): at each
new frame position, the trial load k (r_e − r); a stuck contact slips when it exceeds μ_s f_n, and a sliding
one is pulled back radially onto the μ_k circle (the catching-up step of the pursuit curve) while the frame
keeps pushing the load outward (previous load · frame step > 0), else it sticks. Its error is first order in
the sample spacing (about 1 µm here), so the two paths are compared to 1e-3 mm, the goal's tolerance.

Prints both times (best of --repeat, warm), their ratio and the largest path difference; the goal is a
ratio ≥ 10 with the paths within 1e-3 mm.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import pingrasp as pg  # noqa: E402

K_SPRING, F_N, MU_S, MU_K = 85.0, 2.5, 0.45, 0.367


def ex53_reference(n: int, x_leg: float) -> np.ndarray:
    """n evenly spaced frame positions along (0, 0.04) -> (0, 0) -> (x_leg, 0), the corner included."""
    total = 0.04 + x_leg
    s = np.linspace(0.0, total, n)
    s[np.argmin(np.abs(s - 0.04))] = 0.04
    return np.where((s <= 0.04)[:, None], np.stack([0 * s, 0.04 - s], 1), np.stack([s - 0.04, 0 * s], 1))


def pursuit_loop(ref: np.ndarray, k: float, f_n: float, mu_s: float, mu_k: float) -> np.ndarray:
    """Per-sample stick/slip with a radial return onto the kinetic circle (plain Python floats)."""
    rho_s, d_k = mu_s * f_n, mu_k * f_n / k
    pts = ref.tolist()
    rx, ry = pts[0]
    px, py = rx, ry
    lx = ly = 0.0
    sliding = False
    out = [(rx, ry)]
    for ex, ey in pts[1:]:
        tx, ty = k * (ex - rx), k * (ey - ry)               # trial load with the contact held
        if sliding and lx * (ex - px) + ly * (ey - py) <= 1e-12 * math.hypot(lx, ly) * math.hypot(ex - px, ey - py):
            sliding = False                                   # the frame no longer pushes outward: stick
        if sliding or math.hypot(tx, ty) > rho_s:
            sliding = True
            n = math.hypot(tx, ty)
            rx, ry = ex - d_k * tx / n, ey - d_k * ty / n     # back onto the μ_k circle, along the load
            lx, ly = k * (ex - rx), k * (ey - ry)
        else:
            lx, ly = tx, ty
        px, py = ex, ey
        out.append((rx, ry))
    return np.array(out)


def best_time(fn, repeat):
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--x-leg", type=float, default=0.05, help="length of the +x leg (m)")
    args = ap.parse_args(argv)
    ref = ex53_reference(args.samples, args.x_leg)
    K = K_SPRING * np.eye(2)

    t_first = time.perf_counter()
    tr = pg.slide(K, ref, F_N, MU_S, mu_k=MU_K)
    t_first = time.perf_counter() - t_first
    t_fast, tr = best_time(lambda: pg.slide(K, ref, F_N, MU_S, mu_k=MU_K), args.repeat)
    t_loop, r_loop = best_time(lambda: pursuit_loop(ref, K_SPRING, F_N, MU_S, MU_K), args.repeat)
    diff = float(np.abs(tr.r - r_loop).max())
    ratio = t_loop / t_fast
    print(f"Ex. 5.3, {args.samples} frame positions ({tr.message})")
    print("  events: " + ", ".join(f"{e.kind} at r_e = ({1e3 * e.r_e[0]:.3f}, {1e3 * e.r_e[1]:.3f}) mm"
                                    for e in tr.events))
    print(f"  pg.slide          {1e3 * t_fast:9.2f} ms  (first call {1e3 * t_first:.2f} ms)")
    print(f"  per-sample loop   {1e3 * t_loop:9.2f} ms")
    print(f"  ratio             {ratio:9.1f}x   (goal >= 10)")
    print(f"  max |r - r_loop|  {1e3 * diff:9.2e} mm (goal <= 1e-3 mm)")
    ok = ratio >= 10 and diff <= 1e-6
    print("  goal met" if ok else "  GOAL NOT MET")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
