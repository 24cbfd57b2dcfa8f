"""Benchmark of the forward grasp stiffness (issue: core).

Prints, for the JPL rivet grasp and a 4-finger Allegro grasp: the median single-call time of
``grasp_stiffness`` with K_J (kinematic Hessians) and without (K_b only), the cost of building the
grasp, a batch throughput over many joint stiffnesses, and the numerical energy-Hessian oracle of
the tests on the same grasp in the same run (speed ratio and agreement).

    python benchmarks/bench_stiffness.py [--repeat 2000]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import pingrasp as pg  # noqa: E402
from grasps import allegro_grasp, jpl_rivet_grasp  # noqa: E402
from oracle import oracle_stiffness  # noqa: E402


def median_us(fn, repeat: int, inner: int = 20) -> float:
    fn()
    samples = []
    for _ in range(max(repeat // inner, 5)):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        samples.append((time.perf_counter() - t0) / inner)
    return 1e6 * statistics.median(samples)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2000, help="calls per timing (default 2000)")
    ap.add_argument("--batch", type=int, default=2000, help="joint stiffnesses in the batch (default 2000)")
    args = ap.parse_args(argv)

    cases = {
        "JPL rivet (2 very-soft, 6 joints)": jpl_rivet_grasp(kind="complete", preload=1.0),
        "Allegro (4 soft, 16 joints)": allegro_grasp(0, kinds=("soft",) * 4, preload=1.0),
    }
    rows = []
    for name, g in cases.items():
        t_e = median_us(lambda: pg.grasp_stiffness(g), args.repeat)
        t_b = median_us(lambda: pg.grasp_stiffness(g, geometric=False), args.repeat)
        contacts = [s.contact for s in g.contacts]
        q, X, K = g.joint_values, g.object_pose, g.joint_stiffness
        t_build = median_us(lambda: pg.Grasp(g.hand, q, X, contacts, K), max(args.repeat // 10, 50), inner=5)
        rng = np.random.default_rng(0)
        m = g.n_joints
        A = rng.normal(size=(args.batch, m, m)) * 0.2
        Ks = A @ A.transpose(0, 2, 1) + np.eye(m)
        t0 = time.perf_counter()
        pg.batch_grasp_stiffness(g, Ks)
        t_batch = 1e6 * (time.perf_counter() - t0) / args.batch
        t0 = time.perf_counter()
        Ko = oracle_stiffness(g)
        t_oracle = 1e6 * (time.perf_counter() - t0)
        Ke = pg.grasp_stiffness(g).K_e
        err = np.abs(pg.scaled(Ke - Ko, 0.05)).max() / np.abs(pg.scaled(Ko, 0.05)).max()
        rows.append((name, t_e, t_b, t_build, t_batch, t_oracle / t_e, err))

    head = ("grasp", "K_e µs", "K_b µs", "Grasp() µs", "batch µs/K", "oracle/K_e", "rel. err vs oracle")
    print(f"{head[0]:36s} {head[1]:>9s} {head[2]:>9s} {head[3]:>11s} {head[4]:>11s} {head[5]:>11s} {head[6]:>19s}")
    for r in rows:
        print(f"{r[0]:36s} {r[1]:9.1f} {r[2]:9.1f} {r[3]:11.1f} {r[4]:11.2f} {r[5]:10.0f}x {r[6]:19.1e}")
    print("goals (issue 2): Allegro K_e <= 150 µs, K_b <= 50 µs; oracle agreement <= 1e-5. "
          "K_e/K_b include the kinematics (FK, Jacobians, Hessians) at every call.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
