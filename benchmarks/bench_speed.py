"""Speed where users feel it (issue 11): the issue's table, ours beside the references, in one run.

Rows (4-finger Allegro grasp with preload, ``tests/grasps.py: allegro_grasp(0, kinds=("soft",)*4, preload=1.0)``):

* ``Grasp(...)`` + first ``grasp_stiffness``, against SynGrasp's full rebuild + ``SGgraspStiffness`` (no geometric
  term): 5.6 ms, measured in Octave on this machine class (quoted, not run here); goal 1/20 of it, 280 µs; on the
  issue's grasp (whose construction words four GraspWarnings), on a balanced grasp inside the joint limits
  (``tests/grasps.py: balanced_allegro_grasp(0)``, no warning), and on the issue's grasp with the compiled kernel
  off (``pingrasp.kernel``: the numpy path, the same-run reference of the kernel's gain);
* the first ``grasp_stiffness`` on a new grasp object (goal 150 µs), and the cached call on the same object;
* a matrix grasp's K_b (``Grasp.from_matrices`` + ``grasp_stiffness(geometric=False)``, Example 3.2: 2 point contacts
  × 3 joints), against ``SGgraspStiffness`` alone: 33 µs (quoted); goal 35 µs; and the floor measured in the same
  run: the formula alone in bare numpy (no validation, no K_p, no joint motion, no result object);
* ``batch_stiffness`` on 1000 Allegro grasps (K_b, K_e, analysis) against a loop over the public API
  (``Grasp`` + ``grasp_stiffness`` + ``analyze`` per grasp), per grasp, and their ratio from pairs measured back to
  back (robust to the VM's phase changes); goal ≥ 10×;
* ``synthesize`` on the Allegro hand, 16×16 full coupling, rigid contacts (K_e affine in K_θ: an SDP), a target with
  a negative eigenvalue (the positive-definiteness constraint active), against cvxpy + Clarabel on the same SDP when
  both are installed (optional ``bench`` extra), with the objective gap. Only measured here.

Times are per call, in µs (synthesis: ms): ``wall`` is ``time.perf_counter``, ``cpu`` is ``time.thread_time`` (the CPU
time of this thread, much less affected by other processes on a loaded machine); each is given as the median and
the minimum over repeated timing loops. One BLAS thread (set below, before numpy is imported; see
``bench_threads.py`` for the default threads).

    python benchmarks/bench_speed.py [--baseline /path/to/another/checkout] [--quick]

``--baseline`` runs the single-grasp rows again with another checkout's pingrasp (e.g. main) in a subprocess and
prints its column beside ours.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

import pingrasp as pg  # noqa: E402
from bench_speed_inputs import example_32  # noqa: E402
from grasps import allegro_grasp, balanced_allegro_grasp, grasp_inputs  # noqa: E402
from pingrasp.kernel import kernel_available, set_kernel_enabled  # noqa: E402

#: SynGrasp (Octave), measured on this machine class: full rebuild + SGgraspStiffness, and SGgraspStiffness alone.
SYNGRASP_REBUILD_US = 5600.0
SYNGRASP_KB_US = 33.0

warnings.simplefilter("ignore")


def measure(fn, inner: int, repeats: int) -> dict:
    """Per-call times (µs) of ``fn`` over ``repeats`` loops of ``inner`` calls: median and minimum, wall and CPU."""
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.thread_time()
        for _ in range(inner):
            fn()
        wall.append((time.perf_counter() - t0) / inner * 1e6)
        cpu.append((time.thread_time() - c0) / inner * 1e6)
    return {"wall": statistics.median(wall), "wall_min": min(wall), "cpu": statistics.median(cpu), "cpu_min": min(cpu)}


def bare_numpy_kb(Js, As, Km, rows=np.array([0, 1, 2, 6, 7, 8])):
    """K_b of Example 3.2 in bare numpy, no validation, no K_p, no joint motion, no result object (the floor of the
    matrix row): B = H J_θ, D = H ^P_BJ, K_b = Dᵀ (B K_θ⁻¹ Bᵀ)⁻¹ D (eqs. 3.18–3.22, rigid point contacts)."""
    J = np.zeros((12, 6))
    J[:6, :3], J[6:, 3:] = Js
    B, D = J[rows], np.concatenate(As)[rows]
    return D.T @ np.linalg.solve(B @ np.linalg.solve(Km, B.T), D)


def _grasp_rows(g, quick: bool, rep: int) -> dict:
    """The four single-grasp rows of one grasp: construct + first call, first call on a new object, cached call,
    construct only (a pool of prebuilt grasps for the first calls)."""
    args = grasp_inputs(g)                                   # q: an array over hand.actuated_joint_names
    build = lambda: pg.Grasp(*args)   # noqa: E731
    pool = [build() for _ in range(400 if quick else 1500)]
    it = iter(pool)
    g0 = build()
    return {"construct + first call": measure(lambda: pg.grasp_stiffness(build()), 10, rep),
            "first call (new grasp)": measure(lambda: pg.grasp_stiffness(next(it)), 10, min(rep, len(pool) // 10 - 2)),
            "cached call": measure(lambda: pg.grasp_stiffness(g0), 20, rep),
            "construct only": measure(build, 10, rep)}


def single_rows(quick: bool) -> dict:
    """The issue's grasp (4 GraspWarnings per construction: three abductions beyond their limits, forces that do
    not balance), a balanced grasp inside the limits (no warning: the common case of a planner's candidates), the
    issue's grasp on the numpy path (the compiled kernel off: the same-run reference of pingrasp.kernel), and the
    matrix rows."""
    rep = 8 if quick else 30
    rows = _grasp_rows(allegro_grasp(0, kinds=("soft",) * 4, preload=1.0), quick, rep)
    rows.update({f"{k}, balanced": v for k, v in _grasp_rows(balanced_allegro_grasp(0), quick, rep).items()})
    if kernel_available():
        previous = set_kernel_enabled(False)
        try:
            numpy_rows = _grasp_rows(allegro_grasp(0, kinds=("soft",) * 4, preload=1.0), quick, rep)
        finally:
            set_kernel_enabled(previous)
        rows.update({f"{k}, numpy path": numpy_rows[k] for k in ("construct + first call", "first call (new grasp)")})
    Js, As, kinds, Km = example_32()
    rows["matrix K_b (Ex. 3.2)"] = measure(lambda: pg.grasp_stiffness(pg.Grasp.from_matrices(Js, As, kinds, Km),
                                                                      geometric=False), 50, rep)
    rows["matrix K_b, bare numpy"] = measure(lambda: bare_numpy_kb(Js, As, Km), 50, rep)
    return rows


def batch_data(N: int, seed: int = 0):
    """N grasps of the Allegro hand: random configurations, the four fingertips (soft contacts, two compliant)
    pressing towards their centroid with random preloads, one fully coupled K_θ."""
    rng = np.random.default_rng(seed)
    hand = pg.Hand.load("allegro_right_hand")
    fingers = ("index", "middle", "ring", "thumb")
    Cs = [np.diag(np.r_[rng.uniform(1e-4, 1e-3, 3), rng.uniform(1e-2, 1e-1, 3)]) if i % 2 == 0 else None for i in range(4)]
    contacts = [pg.Contact(finger=f, kind="soft", mu=0.8, structural_compliance=C) for f, C in zip(fingers, Cs)]
    Q = rng.uniform(0.25, 0.9, (N, len(hand.actuated_joint_names)))
    Q[:, hand.actuated_joint_names.index("joint_12.0")] = rng.uniform(1.0, 1.3, N)
    tips = np.array([[hand.kinematics(Q[k], second_order=False).data.oMf[hand.finger_frame_id(f)].translation
                      for f in fingers] for k in range(N)])
    center = tips.mean(axis=1)
    X = np.tile(np.eye(4), (N, 1, 1))
    X[:, :3, 3] = center + rng.normal(scale=0.005, size=(N, 3))
    normals = center[:, None] - tips + rng.normal(scale=0.01, size=(N, 4, 3))
    F = rng.normal(scale=0.1, size=(N, 4, 4))
    F[:, :, 2] = rng.uniform(0.5, 1.5, (N, 4))
    A = rng.normal(size=(16, 16)) * 0.3
    K = A @ A.T + np.diag(rng.uniform(0.5, 2, 16))
    return hand, contacts, Q, X, normals, F.reshape(N, 16), K


def batch_rows(quick: bool) -> dict:
    N = 1000
    hand, contacts, Q, X, normals, F, K = batch_data(N)
    batch = measure(lambda: pg.batch_stiffness(hand, Q, contacts, K, X, normals=normals, forces=F), 1, 2 if quick else 5)
    n_loop = 100 if quick else 300

    def loop():
        for k in range(n_loop):
            cts = [pg.Contact(finger=c.finger, kind=c.kind, mu=c.mu, structural_compliance=c.structural_compliance,
                              normal=normals[k, i], force=F[k, 4 * i:4 * i + 4]) for i, c in enumerate(contacts)]
            pg.analyze(pg.grasp_stiffness(pg.Grasp(hand, Q[k], X[k], cts, K)).K_e)

    looped = measure(loop, 1, 2 if quick else 3)
    per = lambda d, n: {k: v / n for k, v in d.items()}   # noqa: E731
    ratios = []   # batch and loop back to back, pair by pair: a VM phase change between the rows above skews theirs
    for _ in range(2 if quick else 5):
        c0 = time.thread_time()
        pg.batch_stiffness(hand, Q, contacts, K, X, normals=normals, forces=F)
        c1 = time.thread_time()
        loop()
        ratios.append(((time.thread_time() - c1) / n_loop) / ((c1 - c0) / N))
    return {"batch, per grasp": per(batch, N), "loop over public API, per grasp": per(looped, n_loop),
            "interleaved ratios": sorted(ratios)}


def synthesis_row(quick: bool) -> dict:
    g = allegro_grasp(0, kinds=("soft",) * 4, preload=1.0, compliance="none")
    rng = np.random.default_rng(11)
    m = g.n_joints
    A = rng.normal(size=(m, m)) * 0.3
    Kt = (A @ A.T + np.diag(rng.uniform(0.5, 2.0, m))) * float(np.mean(np.diag(g.joint_stiffness)))
    w, V = np.linalg.eigh(pg.grasp_stiffness(g, joint_stiffness=Kt).K_e)
    w[0] = -0.5 * abs(w[1])                                # a negative eigenvalue: the PD constraint is active
    K_d = V @ np.diag(w) @ V.T
    reps = 1 if quick else 3
    times, r = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        r = pg.synthesize(g, K_d, coupling="full", r_c=0.05)
        times.append(time.perf_counter() - t0)
    out = {"ours_ms": 1e3 * statistics.median(times), "ours_min_ms": 1e3 * min(times), "status": r.status,
           "objective": r.objective, "sdp_ms": None, "gap": None}
    try:
        import cvxpy as cp
    except ImportError:
        return out
    if importlib.util.find_spec("clarabel") is None:
        return out
    t = pg.stiffness_terms(g)                              # rigid, B square: K_e(K_θ) = A₀ + Mᵀ K_θ M (affine)
    M = np.linalg.solve(t.B, t.D)
    A0 = t.W_xx + t.W_tx.T @ M + M.T @ t.W_tx + M.T @ t.G @ M
    S = pg.analysis.scaling_matrix(0.05)
    eps = 1e-3 * float(np.mean(np.diag(g.joint_stiffness)))
    ts = []
    for _ in range(reps):
        X = cp.Variable((m, m), symmetric=True)
        prob = cp.Problem(cp.Minimize(cp.sum_squares(S @ (A0 + M.T @ X @ M - K_d) @ S.T) + r.rho * cp.sum_squares(X)),
                          [X - eps * np.eye(m) >> 0])
        t0 = time.perf_counter()
        prob.solve(solver=cp.CLARABEL)
        ts.append(time.perf_counter() - t0)
    out.update(sdp_ms=1e3 * statistics.median(ts), sdp_solver_ms=1e3 * prob.solver_stats.solve_time,
               gap=(r.objective - prob.value) / abs(prob.value))
    return out


def _fmt(d) -> str:
    if d is None:
        return f"{'–':>31s}"
    return f"{d['wall']:8.1f} ({d['wall_min']:6.1f}) {d['cpu']:7.1f} ({d['cpu_min']:6.1f})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="another checkout whose pingrasp runs the single-grasp rows (a subprocess)")
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)   # the baseline subprocess' output
    args = ap.parse_args(argv)
    if args.json:
        print(json.dumps(single_rows(args.quick)))
        return 0
    load0 = os.getloadavg()
    base = None
    if args.baseline:
        env = dict(os.environ, PYTHONPATH=str(Path(args.baseline).resolve()))
        out = subprocess.run([sys.executable, __file__, "--json"] + (["--quick"] if args.quick else []), env=env,
                             capture_output=True, text=True, check=True)
        base = json.loads(out.stdout.strip().splitlines()[-1])
    ours = single_rows(args.quick)
    batch = batch_rows(args.quick)
    synth = synthesis_row(args.quick)
    load1 = os.getloadavg()
    print(f"pingrasp {pg.__file__}; load average {load0[0]:.2f} -> {load1[0]:.2f} on {os.cpu_count()} cores; "
          "µs per call: wall median (min), cpu = thread_time median (min)")
    head = f"{'':34s} {'ours: wall (min)   cpu (min)':>31s}"
    if base is not None:
        head += f"   {'baseline: wall (min)   cpu (min)':>31s}"
    print(head + "   reference / goal")
    refs = {"construct + first call": f"SynGrasp rebuild {SYNGRASP_REBUILD_US:.0f} µs (quoted); goal ≤ 280 µs",
            "first call (new grasp)": "goal ≤ 150 µs", "cached call": "", "construct only": "",
            "construct + first call, balanced": "goal ≤ 280 µs (no GraspWarning to word)",
            "first call (new grasp), balanced": "goal ≤ 150 µs", "cached call, balanced": "",
            "construct only, balanced": "",
            "construct + first call, numpy path": "the issue's grasp, compiled kernel off (pingrasp.kernel)",
            "first call (new grasp), numpy path": "",
            "matrix K_b (Ex. 3.2)": f"SynGrasp SGgraspStiffness {SYNGRASP_KB_US:.0f} µs (quoted); goal ≤ 35 µs",
            "matrix K_b, bare numpy": "the formula alone, no checks (the floor)"}
    for name, d in ours.items():
        line = f"{name:34s} {_fmt(d)}"
        if base is not None:
            line += f"   {_fmt(base.get(name))}"
        print(line + f"   {refs[name]}")
    b, lp = batch["batch, per grasp"], batch["loop over public API, per grasp"]
    print(f"{'batch_stiffness, 1000 Allegro':34s} {_fmt(b)}   per grasp; loop over the public API: {_fmt(lp)}")
    print(f"{'':34s} speed-up: wall {lp['wall'] / b['wall']:.1f}x (min {lp['wall_min'] / b['wall_min']:.1f}x), "
          f"cpu {lp['cpu'] / b['cpu']:.1f}x (min {lp['cpu_min'] / b['cpu_min']:.1f}x); goal ≥ 10x")
    r = batch["interleaved ratios"]
    print(f"{'':34s} interleaved pairs (cpu): median {statistics.median(r):.1f}x, range {r[0]:.1f}–{r[-1]:.1f}x")
    print(f"{'synthesize, Allegro rigid, PD-active':34s} ours {synth['ours_ms']:.0f} ms (min {synth['ours_min_ms']:.0f}), "
          f"status {synth['status']}; " + ("cvxpy + Clarabel not installed" if synth["sdp_ms"] is None else
                                            f"cvxpy + Clarabel {synth['sdp_ms']:.0f} ms (solver {synth['sdp_solver_ms']:.0f} "
                                            f"ms), objective gap {synth['gap']:+.1e} (goal: as fast, gap ≤ 1e-3)"))
    if "construct + first call, numpy path" in ours:
        for name in ("construct + first call", "first call (new grasp)"):
            a, b = ours[f"{name}, numpy path"], ours[name]
            print(f"  {name}: numpy path / kernel = {a['wall'] / b['wall']:.2f} (wall), "
                  f"{a['cpu_min'] / b['cpu_min']:.2f} (best cpu)")
    for name in ("construct + first call", "construct + first call, balanced", "matrix K_b (Ex. 3.2)"):
        ref = SYNGRASP_REBUILD_US if name.startswith("construct") else SYNGRASP_KB_US
        print(f"  {name}: SynGrasp / ours = {ref / ours[name]['wall']:.2f} (wall), {ref / ours[name]['cpu_min']:.2f} "
              "(best cpu)")
    m, floor = ours["matrix K_b (Ex. 3.2)"], ours["matrix K_b, bare numpy"]
    line = (f"  matrix K_b (Ex. 3.2): ours / bare numpy = {m['wall'] / floor['wall']:.2f} (wall), "
            f"{m['cpu_min'] / floor['cpu_min']:.2f} (best cpu)")
    if base is not None and "matrix K_b (Ex. 3.2)" in base:
        b = base["matrix K_b (Ex. 3.2)"]
        line += f"; baseline / ours = {b['wall'] / m['wall']:.2f} (wall), {b['cpu_min'] / m['cpu_min']:.2f} (best cpu)"
    print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
