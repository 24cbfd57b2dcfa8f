"""The effect of the BLAS threads (issue 11, item 4): pingrasp's calls with the default multithreaded BLAS, before
and after pingrasp limits the threads itself (pingrasp.threads).

Deliberately *not* pinned to one BLAS thread (unlike the other benchmarks): this is what a user who has not read
the benchmark notes gets. For each call, three runs in one process:

* ``default``: every BLAS at its default thread count and pingrasp's own limit switched off (what main did);
* ``pingrasp``: the library's behaviour (``PINGRASP_BLAS_THREADS``, default 1, around its expensive entry points);
* ``one thread``: the whole call under ``pg.blas_threads(1)`` (what ``OPENBLAS_NUM_THREADS=1`` gives).

``synthesize`` is not wrapped by this module's engineer (another engineer owns it): its ``pingrasp`` row is the same
call through ``pg.single_threaded_blas``, i.e. what the one-line decorator on ``pingrasp.synthesis.synthesize`` gives.
Times: wall median (min) over the repeats, and ``time.thread_time`` of the calling thread.

    python benchmarks/bench_threads.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import scipy.linalg

assert scipy.linalg   # both BLAS libraries loaded with their default threads, before bench_speed pins them

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
sys.path.insert(0, str(HERE))

import pingrasp as pg  # noqa: E402
from pingrasp import threads  # noqa: E402
from bench_speed import batch_data  # noqa: E402
from grasps import allegro_grasp  # noqa: E402

warnings.simplefilter("ignore")


def timed(fn, repeat: int):
    fn()
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.thread_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    return statistics.median(wall), min(wall), statistics.median(cpu)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    counts = threads.blas_thread_counts()
    if not threads.available():
        print("threadpoolctl is not installed: pingrasp cannot limit the BLAS threads (nothing to compare)")
        return 0
    g = allegro_grasp(0, kinds=("soft",) * 4, preload=1.0)
    contacts, q, X, K = [s.contact for s in g.contacts], g.joint_values, g.object_pose, g.joint_stiffness
    hand, bc, Q, BX, normals, F, BK = batch_data(1000)
    gr = allegro_grasp(0, kinds=("soft",) * 4, preload=1.0, compliance="none")
    rng = np.random.default_rng(11)
    A = rng.normal(size=(16, 16)) * 0.3
    w, V = np.linalg.eigh(pg.grasp_stiffness(gr, joint_stiffness=(A @ A.T + np.eye(16))).K_e)
    w[0] = -0.5 * abs(w[1])
    K_d = V @ np.diag(w) @ V.T
    calls = {
        "Grasp + grasp_stiffness (x200)": (lambda: [pg.grasp_stiffness(pg.Grasp(g.hand, q, X, contacts, K))
                                                   for _ in range(200)], None),
        "batch_stiffness, 1000 grasps": (lambda: pg.batch_stiffness(hand, Q, bc, BK, BX, normals=normals, forces=F), None),
        "synthesize, Allegro rigid PD-active": (lambda: pg.synthesize(gr, K_d, coupling="full", r_c=0.05),
                                                pg.single_threaded_blas(lambda: pg.synthesize(gr, K_d, coupling="full",
                                                                                              r_c=0.05))),
    }
    load0 = os.getloadavg()
    print(f"BLAS thread counts at start: {counts} on {os.cpu_count()} cores; load average {load0[0]:.2f}")
    print(f"{'call':38s} {'default: wall ms (min) cpu':>30s} {'pingrasp: wall ms (min) cpu':>30s} "
          f"{'one thread: wall ms (min) cpu':>31s}")
    for name, (fn, wrapped) in calls.items():
        saved = threads._LIMIT
        threads._LIMIT = None                                  # "before": no limit in the library
        before = timed(fn, args.repeat)
        threads._LIMIT = saved                                 # "after": the library's limit
        after = timed(wrapped or fn, args.repeat)
        with pg.blas_threads(1):
            one = timed(fn, args.repeat)
        cells = [f"{1e3 * t[0]:10.1f} ({1e3 * t[1]:8.1f}) {1e3 * t[2]:8.1f}" for t in (before, after, one)]
        print(f"{name:38s} {cells[0]:>30s} {cells[1]:>30s} {cells[2]:>31s}")
    print(f"load average at the end {os.getloadavg()[0]:.2f}; thread counts after: {threads.blas_thread_counts()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
