"""Regenerate docs/grasp-sliding.png: an Allegro grasp under a growing load until three of its four fingers slide.

    python docs/make_grasp_sliding_figure.py [OUT.png]      (default: docs/grasp-sliding.png; needs tests/ on the path)

The grasp is the test suite's ``allegro_grasp(seed=1, kinds=("soft", "point", "soft", "soft"))`` (four preloaded
fingertips, two with structural compliance, a coupled K_θ); the load grows along one fixed random wrench direction
to three times ``pg.max_load``'s limit (ellipse, μ = 1.5, m_max = 0.2 N·m).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

import pingrasp as pg

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
from grasps import allegro_grasp  # noqa: E402


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else HERE / "grasp-sliding.png"
    from matplotlib.figure import Figure
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        g = allegro_grasp(seed=1, kinds=("soft", "point", "soft", "soft"))
        d = np.random.default_rng(3).normal(size=6)
        ml = pg.max_load(g, d, model="ellipse", mu=1.5, m_max=0.2)
        t = np.linspace(0, 3 * ml.magnitude, 121)
        r = pg.grasp_sliding(g, np.outer(t, d), mu=1.5, m_max=0.2)
    scale = t / ml.magnitude                           # the load in units of max_load's limit
    fig = Figure(figsize=(10, 7), layout="constrained")
    (a1, a2), (a3, a4) = fig.subplots(2, 2)
    for i, name in enumerate(r.contacts):
        a1.plot(scale, r.alpha[:, i], label=name)
        a2.plot(scale, 1e3 * np.linalg.norm(r.slip[:, i, :3], axis=1), label=name)
        a3.plot(scale, r.normal_force[:, i], label=name)
    for e in r.events:
        x = np.interp(e.tau, np.arange(len(t)), scale)
        for ax in (a1, a2, a3, a4):
            ax.axvline(x, color="0.7", lw=0.8, ls=":")
        a1.annotate(f"{e.kind} {e.contact}", (x, 1.02), fontsize=7, rotation=90, va="bottom")
    a4.plot(scale, 1e3 * np.linalg.norm(r.dx_b[:, :3], axis=1), label="translation (mm)")
    a4.plot(scale, np.degrees(np.linalg.norm(r.dx_b[:, 3:], axis=1)), label="rotation (deg)")
    a1.axvline(1.0, color="k", lw=0.8, ls="--", label="max_load (eq. 4.5)")
    a1.set_ylabel("friction-load gauge alpha (1 = on the surface)")
    a2.set_ylabel("accumulated slip |sigma_t| (mm)")
    a3.set_ylabel("normal force (N)")
    a4.set_ylabel("object displacement")
    for ax in (a1, a2, a3, a4):
        ax.set_xlabel("load / max_load limit")
        ax.legend(fontsize=7)
    fig.suptitle("pg.grasp_sliding: Allegro grasp under a growing load (exact stiffness, ellipse surfaces)")
    fig.savefig(out, dpi=100)
    print(out, [(e.kind, e.contact, round(float(np.interp(e.tau, np.arange(len(t)), scale)), 3)) for e in r.events])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
