"""Benchmark of pingrasp.synthesize against an independent reference solve of the same problem.

Reference: scipy L-BFGS-B on a Cholesky parametrisation K_θ = L Lᵀ + ε I (analytic gradient, the same forward
K_e), from tests/test_synthesis.py. Both solve min ‖S (K_e(K_θ) − K_d) Sᵀ‖² + ρ ‖K_θ‖² with the same ρ and ε.
The objective gap is reported relative to ‖S K_d Sᵀ‖² (the fit scale), so that it is meaningful when the target
is reached (objective ≈ 0).

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_synthesis.py [--repeat N]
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
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--ref-repeat", type=int, default=3)
    args = ap.parse_args()
    r_c = 0.05
    rows = []
    for name, build, coupling, kind, reg in PROBLEMS:
        g = build()
        K_d = _target(g, 11, kind)
        ts = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            r = synthesize(g, K_d, coupling=coupling, r_c=r_c, regularization=reg)
            ts.append(time.perf_counter() - t0)
        eps = 1e-3 * float(np.mean(np.diag(g.joint_stiffness)))
        tr = []
        for _ in range(args.ref_repeat):
            t0 = time.perf_counter()
            K_ref, F_ref, _ = reference_synthesis(g, K_d, r.coupling_mask, r.rho, eps, r_c=r_c)
            tr.append(time.perf_counter() - t0)
        S = pg.analysis.scaling_matrix(r_c, K_d.shape[0])
        scale = float(np.sum((S @ K_d @ S.T) ** 2))
        gap = (r.objective - F_ref) / scale
        fit_ref = max(F_ref - r.rho * float(np.sum(K_ref * K_ref)), 0.0)
        effort = float(np.sum(r.K_theta ** 2)) / float(np.sum(K_ref ** 2))
        rows.append((name, r.status, np.median(ts) * 1e3, np.min(ts) * 1e3, np.median(tr) * 1e3, gap,
                     r.relative_residual, np.sqrt(fit_ref / scale), effort, r.iterations, r.cuts))
    # obj gap: (F_ours - F_ref) / |S K_d S|^2 with F = fit + rho |K|^2 (the reference minimises F itself).
    # rel fit: |S (K_e - K_d) S| / |S K_d S|. effort: |K_ours|^2 / |K_ref|^2. For a reachable target ours is the
    # least-effort EXACT fit (the SPEC's tie-break), the reference trades a little fit for effort, so its effort
    # can be lower at a larger fit.
    # ours ms: median (min) over --repeat runs; ref ms: median over --ref-repeat runs; ratio of the medians
    print(f"{'problem':60s} {'status':8s} {'ours ms':>8s} {'(min)':>7s} {'ref ms':>8s} {'ratio':>7s} {'obj gap':>9s} "
          f"{'rel fit':>8s} {'ref fit':>8s} {'effort':>7s} {'GN it':>6s} {'cuts':>5s}")
    for name, st, t1, t1m, t2, gap, fo, fr, eff, it, cuts in rows:
        print(f"{name:60s} {st:8s} {t1:8.2f} {t1m:7.2f} {t2:8.2f} {t2 / t1:7.2f} {gap:9.1e} {fo:8.1e} {fr:8.1e} "
              f"{eff:7.4f} {it:6d} {cuts:5d}")


if __name__ == "__main__":
    main()
