"""Benchmark (issue 10 item 3): ``pg.slide_finger`` on a densely sampled reference path, against another checkout
(the per-sample code path it replaces) measured in the same run.

    python benchmarks/bench_slide_finger.py [--samples 100000] [--baseline /work/main] [--baseline-samples 3001]

The path: the JPL hand's first finger pressed (1 N preload) on a plane, its joint references the L of
``tests/test_slide_finger.py`` (drag by the first joint, move the other two, come back along the first: three
straight segments in joint space, stick and slip at the corners, μ_s = 0.5, μ_k = 0.4, coupled K_θ), each segment
cut into equal steps to ``--samples`` samples in all (a servo trajectory recorded at 1 kHz over 100 s).

Rows (wall time of one call, best of ``--repeat``; the evaluations of the finger's kinematics the run spent):

* ours on ``--samples`` samples with the default budget (``FINGER_EVALUATIONS``), and for scale ``pg.slide`` on
  Ex. 5.3 at as many frame positions (``bench_slide.py``: a 2-D spring, no kinematics);
* with ``--baseline``: the other checkout's pingrasp in a subprocess on the same samples and the default budget
  (before the straight runs were merged it spends the budget and ends "failed"), and on ``--baseline-samples``
  samples with an unlimited budget, against ours on those samples: the time ratio on a path both finish, and the
  largest differences of the contact points (m), joints (rad) and event τ (samples).
One BLAS thread.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

JPL_K = np.array([[10, 0.5, 0], [0.5, 5.65, -0.4], [0, -0.4, 3.66]])
TH0 = np.array([0.0, 0.2, 0.9])
VERTICES = TH0 + np.array([[0, 0, 0], [0.12, 0, 0], [0.12, 0.1, -0.1], [0.0, 0.1, 0.0]])


def dense_references(samples: int) -> np.ndarray:
    """The L cut into equal steps, (samples − 1) // 3 per segment (the vertices are samples)."""
    per = max((samples - 1) // 3, 1)
    t = np.linspace(0.0, 1.0, per + 1)[1:]
    return np.vstack([VERTICES[:1]] + [a + np.outer(t, b - a) for a, b in zip(VERTICES[:-1], VERTICES[1:])])


def run_once(samples: int, budget: int | None, repeat: int) -> dict:
    """Time ``pg.slide_finger`` on the dense L with this pingrasp (best of ``repeat``)."""
    import pingrasp as pg
    hand = pg.Hand.load("jpl")
    refs = dense_references(samples)
    plane = pg.sliding.Plane([0, 0, 0.115], [0, 0, -1])
    kw = {} if budget is None else {"max_evaluations": budget}
    best, tr = math.inf, None
    for _ in range(repeat):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            tr = pg.slide_finger(hand, "f1", refs, plane, 0.5, mu_k=0.4, joint_stiffness=JPL_K, preload=1.0, **kw)
            best = min(best, time.perf_counter() - t0)
    reached = int(np.isfinite(tr.x).all(axis=1).sum())
    return {"seconds": best, "status": tr.status, "message": tr.message, "samples": len(refs), "reached": reached,
            "events": [[e.index, e.kind] for e in tr.events], "event_tau": tr.event_tau.tolist(),
            "x": tr.x.tolist(), "theta": tr.theta.tolist()}


def evaluations(message: str) -> str:
    """The evaluations a run spent, from its message (ours: "..., N evaluations"; the budget note otherwise)."""
    for key in (" evaluations (", "stopped after "):
        if key in message:
            if key.startswith(" "):
                return message.split(key)[0].rsplit(" ", 1)[1]
            return message.split(key)[1].split(" ")[0]
    return "?"


def in_subprocess(checkout: str, samples: int, budget: int | None, repeat: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.json"
        cmd = [sys.executable, __file__, "--worker", str(out), "--samples", str(samples), "--repeat", str(repeat)]
        if budget is not None:
            cmd += ["--budget", str(budget)]
        env = dict(os.environ, PYTHONPATH=str(Path(checkout).resolve()))
        subprocess.run(cmd, check=True, env=env)
        return json.loads(out.read_text())


def row(name: str, r: dict) -> str:
    return (f"  {name:<34} {r['seconds']:9.3f} s  {r['status']:<7} {r['reached']:>7}/{r['samples']} samples  "
            f"{evaluations(r['message']):>7} evaluations")


def compare(a: dict, b: dict) -> str:
    xa, xb = np.array(a["x"]), np.array(b["x"])
    ta, tb = np.array(a["theta"]), np.array(b["theta"])
    same = [k for _, k in a["events"]] == [k for _, k in b["events"]]
    dtau = float(np.abs(np.array(a["event_tau"]) - np.array(b["event_tau"])).max()) if same and a["events"] else 0.0
    return (f"  max |x - x_base| {np.nanmax(np.abs(xa - xb)):.2e} m, |theta - theta_base| "
            f"{np.nanmax(np.abs(ta - tb)):.2e} rad, events {'equal' if same else 'DIFFER'}, |tau - tau_base| "
            f"{dtau:.2e} samples")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--baseline", help="another checkout (e.g. /work/main), run in a subprocess")
    ap.add_argument("--baseline-samples", type=int, default=3001,
                    help="samples of the run both checkouts finish (unlimited budget)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--budget", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        Path(args.worker).write_text(json.dumps(run_once(args.samples, args.budget, args.repeat)))
        return 0
    import pingrasp as pg
    print(f"slide_finger, JPL finger on a plane, the L of test_slide_finger cut into {args.samples} samples")
    ours = run_once(args.samples, None, args.repeat)
    print(row("this checkout, default budget", ours))
    print(f"    {ours['message']}")
    ok = ours["status"] == "ok"
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_slide import F_N, K_SPRING, MU_K, MU_S, ex53_reference
    ref = ex53_reference(args.samples, 0.05)
    t_slide = math.inf
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        pg.slide(K_SPRING * np.eye(2), ref, F_N, MU_S, mu_k=MU_K)
        t_slide = min(t_slide, time.perf_counter() - t0)
    print(f"  pg.slide, Ex. 5.3 at {args.samples} positions {t_slide:9.3f} s  (slide_finger / slide: "
          f"{ours['seconds'] / t_slide:.0f}x)")
    if args.baseline:
        base = in_subprocess(args.baseline, args.samples, None, 1)
        print(row(f"{args.baseline}, default budget", base))
        per_sample = (base["seconds"] / max(base["reached"], 1)) / (ours["seconds"] / ours["samples"])
        print(f"  time per sample reached: ratio {per_sample:.0f}x")
        n = args.baseline_samples
        mine = run_once(n, None, args.repeat)
        base = in_subprocess(args.baseline, n, 10 ** 9, 1)
        print(row(f"this checkout, {n} samples", mine))
        print(row(f"{args.baseline}, {n} samples, no budget", base))
        print(f"  ratio {base['seconds'] / mine['seconds']:.1f}x on {n} samples")
        print(compare(mine, base))
    print(f"  (default budget {pg.sliding.finger.FINGER_EVALUATIONS} evaluations)")
    print("  goal met: the long path finishes within the default budget" if ok else "  GOAL NOT MET")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
