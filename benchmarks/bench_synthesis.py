"""Benchmark of pingrasp.synthesize against independent reference solves of the same problem.

References, both from tests/ (independent of pingrasp.synthesis):

* scipy L-BFGS-B on a Cholesky parametrisation K_θ = L Lᵀ + ε I (analytic gradient, the same forward K_e),
  ``reference_synthesis`` of tests/test_synthesis.py;
* cvxpy + Clarabel, ``sdp_reference`` of tests/test_synthesis_sdp.py (optional: needs cvxpy and clarabel, the
  ``bench`` extra; the library never imports them). For rigid square grasps (K_e affine in K_θ) the problem is one
  SDP; otherwise a sequential SDP (Levenberg–Marquardt on dK_e = Yᵀ ΔK_θ Y, each step an SDP, built once with cvxpy
  parameters and re-solved) to a relative decrease of 1e-10.

All solve min ‖S (K_e(K_θ) − K_d) Sᵀ‖² + ρ ‖K_θ‖² over the coupling pattern with λ_min(K_θ) ≥ ε, the same ρ and ε.

Timing: the machine may be shared and loaded. Each repetition runs ours and the SDP reference back to back
(alternating), and both the wall time (time.perf_counter) and the thread CPU time (time.thread_time) are
reported, as medians (and the wall minimum) over the repetitions.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_synthesis.py [--repeat N] [--sdp-repeat N] [--ref-repeat N]
(set before numpy is imported: multi-threaded OpenBLAS on 16×16 / 136×136 matrices is much slower on a loaded
2-core machine; the script sets it itself when it is unset).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import pingrasp as pg  # noqa: E402
from grasps import allegro_grasp, five_bar_grasp, jpl_rivet_grasp  # noqa: E402
from pingrasp.synthesis import synthesize  # noqa: E402
from test_synthesis import reference_synthesis  # noqa: E402
from test_synthesis_sdp import affine_grasp, sdp_reference  # noqa: E402

try:
    import importlib.util  # noqa: E402
    HAVE_SDP = all(importlib.util.find_spec(m) is not None for m in ("cvxpy", "clarabel"))
except ImportError:
    HAVE_SDP = False

warnings.filterwarnings("ignore")


def _target(g, seed, kind):
    rng = np.random.default_rng(seed)
    m = g.n_joints
    A = rng.normal(size=(m, m)) * 0.3
    K = (A @ A.T + np.diag(rng.uniform(0.5, 2.0, m))) * float(np.mean(np.diag(g.joint_stiffness)))
    K_e = pg.grasp_stiffness(g, joint_stiffness=K).K_e
    if kind == "diag":  # center of compliance at B: not reachable, several eigenvalues of K_θ end at ε
        return np.diag(np.diag(pg.grasp_stiffness(g).K_e))
    if kind == "indefinite":
        w, V = np.linalg.eigh(K_e)
        w[0] = -0.5 * abs(w[1])
        K_e = V @ np.diag(w) @ V.T
    return K_e


def _allegro_rigid():
    """Four rigid soft fingertip contacts: B is 16 × 16, K_e affine in K_θ (the SDP case of issue 11)."""
    return allegro_grasp(seed=0, kinds=("soft",) * 4, compliance="none")


PROBLEMS = [
    # name, grasp builder, coupling, target kind, regularization
    ("2 soft fingers x 3 (JPL), full, round trip, rho=0", lambda: jpl_rivet_grasp("soft", preload=1.0), "full", "pd", 0.0),
    ("2 soft fingers x 3 (JPL), full, round trip, rho=1e-6", lambda: jpl_rivet_grasp("soft", preload=1.0), "full", "pd", 1e-6),
    ("Allegro 4 fingers (16x16), full, round trip, rho=0", lambda: allegro_grasp(seed=0), "full", "pd", 0.0),
    ("Allegro 4 fingers (16x16), full, round trip, rho=1e-6", lambda: allegro_grasp(seed=0), "full", "pd", 1e-6),
    ("2 soft fingers x 3 (JPL), intra, closest, rho=1e-6", lambda: jpl_rivet_grasp("soft", preload=1.0), "intra", "pd", 1e-6),
    ("2 soft fingers x 3 (JPL), none, closest, rho=1e-6", lambda: jpl_rivet_grasp("soft", preload=1.0), "none", "pd", 1e-6),
    ("five-bar rigid, none, indefinite target (PD active)", lambda: five_bar_grasp(compliance=False, seed=3), "none",
     "indefinite", 1e-6),
    ("JPL rivet (complete), full, diagonal target (PD face active)", lambda: jpl_rivet_grasp(preload=1.0), "full",
     "diag", 1e-6),
    ("Allegro rigid (16x16), full, indefinite target (PD active)", _allegro_rigid, "full", "indefinite", 1e-6),
    ("Allegro rigid (16x16), full, round trip", _allegro_rigid, "full", "pd", 1e-6),
]


def _timed(f):
    t0, c0 = time.perf_counter(), time.thread_time()
    out = f()
    return out, time.perf_counter() - t0, time.thread_time() - c0


def _time_to(trace, F_final, rel=1e-3):
    """Seconds until the sequential SDP first came within ``rel`` of its final objective."""
    return next((t for t, F in trace if F <= F_final * (1 + rel)), trace[-1][0] if trace else np.nan)


def run_problem(name, build, coupling, kind, reg, args, r_c=0.05):
    g = build()
    K_d = _target(g, 11, kind)
    eps = 1e-3 * float(np.mean(np.diag(g.joint_stiffness)))
    ours, sdp = [], []
    affine = affine_grasp(g)
    r = synthesize(g, K_d, coupling=coupling, r_c=r_c, regularization=reg)      # warm-up (imports, caches)
    # a reachable target on an affine grasp: the SDP of what synthesize returns, the least-effort exact fit
    exact = affine and r.status == "exact"
    n_sdp = (args.sdp_repeat if affine else args.seq_repeat) if HAVE_SDP else 0
    for k in range(max(args.repeat, n_sdp)):
        if k < args.repeat:
            r, t, c = _timed(lambda: synthesize(g, K_d, coupling=coupling, r_c=r_c, regularization=reg))
            ours.append((t, c))
        if k < n_sdp:
            (K_s, F_s, info), t, c = _timed(lambda: sdp_reference(g, K_d, r.coupling_mask, r.rho, eps, r_c=r_c,
                                                                  exact=exact, max_outer=args.max_outer))
            sdp.append((t, c, info["solve"], _time_to(info["trace"], F_s), info["outer"]))
    tr = []
    for _ in range(args.ref_repeat):
        (K_ref, F_ref, _), t, _ = _timed(lambda: reference_synthesis(g, K_d, r.coupling_mask, r.rho, eps, r_c=r_c))
        tr.append(t)
    S = pg.analysis.scaling_matrix(r_c, K_d.shape[0])
    scale = float(np.sum((S @ K_d @ S.T) ** 2))
    fit_ref = max(F_ref - r.rho * float(np.sum(K_ref * K_ref)), 0.0)
    row = dict(name=name, status=r.status, affine=affine, ours=np.array(ours), ref_ms=np.median(tr) * 1e3,
               gap=(r.objective - F_ref) / scale, fit=r.relative_residual, ref_fit=np.sqrt(fit_ref / scale),
               effort=float(np.sum(r.K_theta ** 2)) / float(np.sum(K_ref ** 2)), it=r.iterations, cuts=r.cuts,
               solves=r.qp_solves)
    if sdp:
        if exact:       # efforts ‖K_θ‖², both exact fits
            E_ours, E_sdp = float(np.sum(r.K_theta ** 2)), float(np.sum(K_s ** 2))
            row.update(sdp=np.array(sdp), sdp_gap=(E_ours - E_sdp) / E_sdp, kind="exact")
        else:
            row.update(sdp=np.array(sdp), sdp_gap=(r.objective - F_s) / F_s, kind="affine" if affine else "seq")
    return row


def print_reference_table(rows):
    # obj gap: (F_ours - F_ref) / |S K_d S|^2 with F = fit + rho |K|^2 (the reference minimises F itself).
    # rel fit: |S (K_e - K_d) S| / |S K_d S|. effort: |K_ours|^2 / |K_ref|^2. For a reachable target ours is the
    # least-effort EXACT fit (the SPEC's tie-break), the reference trades a little fit for effort, so its effort
    # can be lower at a larger fit.
    print("pingrasp.synthesize vs scipy L-BFGS-B (Cholesky parametrisation); ours ms: median (min) wall over "
          "--repeat runs; ref ms: median over --ref-repeat runs; ratio of the medians")
    print(f"{'problem':60s} {'status':8s} {'ours ms':>8s} {'(min)':>7s} {'ref ms':>8s} {'ratio':>7s} {'obj gap':>9s} "
          f"{'rel fit':>8s} {'ref fit':>8s} {'effort':>7s} {'iter':>6s} {'cuts':>5s}")
    for w in rows:
        t1, t1m = np.median(w["ours"][:, 0]) * 1e3, np.min(w["ours"][:, 0]) * 1e3
        print(f"{w['name']:60s} {w['status']:8s} {t1:8.2f} {t1m:7.2f} {w['ref_ms']:8.2f} {w['ref_ms'] / t1:7.2f} "
              f"{w['gap']:9.1e} {w['fit']:8.1e} {w['ref_fit']:8.1e} {w['effort']:7.4f} {w['it']:6d} {w['cuts']:5d}")


def print_sdp_table(rows):
    print()
    print("pingrasp.synthesize vs cvxpy + Clarabel: one SDP for rigid square grasps [affine] (for a reachable "
          "target [exact]: the least-effort SDP over the exact fits, which is what synthesize returns), else a "
          "sequential SDP [seq]. Wall and thread-CPU ms, medians over alternating repetitions (wall minimum in "
          "parentheses); Clarabel: its own solve time; to 0.1 %: the reference's time until within 1e-3 of its final "
          "objective; ratio: SDP wall / ours wall (medians); gap: (F_ours - F_SDP) / F_SDP, [exact]: of the efforts "
          "|K_theta|^2 (negative: ours lower)")
    print(f"{'problem':60s} {'kind':6s} {'status':8s} {'ours wall':>9s} {'(min)':>7s} {'cpu':>7s} {'SDP wall':>9s} "
          f"{'(min)':>7s} {'cpu':>7s} {'Clarabel':>8s} {'to 0.1%':>8s} {'ratio':>6s} {'gap':>9s} {'SDPs':>5s}")
    for w in rows:
        if "sdp" not in w:
            continue
        o, s = w["ours"], w["sdp"]
        to, so = np.median(o[:, 0]) * 1e3, np.median(s[:, 0]) * 1e3
        print(f"{w['name']:60s} {w['kind']:6s} {w['status']:8s} {to:9.2f} "
              f"{np.min(o[:, 0]) * 1e3:7.2f} {np.median(o[:, 1]) * 1e3:7.2f} {so:9.2f} {np.min(s[:, 0]) * 1e3:7.2f} "
              f"{np.median(s[:, 1]) * 1e3:7.2f} {np.median(s[:, 2]) * 1e3:8.2f} {np.median(s[:, 3]) * 1e3:8.2f} "
              f"{so / to:6.1f} {w['sdp_gap']:9.1e} {int(s[0, 4]):5d}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=15, help="runs of pingrasp.synthesize per problem")
    ap.add_argument("--sdp-repeat", type=int, default=9, help="runs of the cvxpy + Clarabel SDP per affine problem")
    ap.add_argument("--seq-repeat", type=int, default=1, help="runs of the sequential SDP per non-affine problem "
                    "(seconds each: timing noise does not matter)")
    ap.add_argument("--max-outer", type=int, default=100, help="SDPs at most in a sequential-SDP reference")
    ap.add_argument("--ref-repeat", type=int, default=1, help="runs of the L-BFGS-B reference per problem")
    ap.add_argument("--only", default="", help="run only the problems whose name contains this")
    args = ap.parse_args()
    rows = [run_problem(*p, args) for p in PROBLEMS if args.only in p[0]]
    print_reference_table(rows)
    if HAVE_SDP:
        print_sdp_table(rows)
    else:
        print("\n(cvxpy + clarabel not installed: no SDP reference; pip install pingrasp[bench])")


if __name__ == "__main__":
    main()
