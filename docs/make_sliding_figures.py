"""Regenerate the sliding figures of docs/sliding.md (thesis Figs. 5.6, 5.7, 5.10, two pg.slide plots and App. C.2 on the JPL finger).

    python docs/make_sliding_figures.py [OUTDIR]      (default: the docs/ directory of this script)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import pingrasp as pg
from pingrasp.sliding import finger_plots, plots


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else Path(__file__).resolve().parent
    out.mkdir(parents=True, exist_ok=True)
    plots.figure_5_6(out / "sliding_fig5_6.png")
    plots.figure_5_7(out / "sliding_fig5_7.png")
    plots.figure_5_10(out / "sliding_fig5_10.png")
    # a soft finger (eq. C.1's stiffness in (l, m, θ_n)) dragged around a loop while the frame turns
    th = np.linspace(0, 2 * np.pi, 241)
    ref = np.stack([0.01 * np.cos(th), 0.01 * np.sin(th), 0.3 * np.sin(2 * th)], 1)
    K = np.array([[1650.0, 440.0, 14.0], [440.0, 1580.0, 14.0], [14.0, 14.0, 0.9]])
    for model in ("ellipse", "linearized"):
        tr = pg.slide(K, ref, 2.0, 1.0, mu_k=0.8, m_max=7e-3, model=model)
        plots.plot_slide(tr, out / f"sliding_soft_{model}.png", title=f"soft finger, {model} surface")
    finger_plots.figure_c2(out / "sliding_c2_finger.png")      # App. C.2 on the JPL finger (about 10 s)
    for name in ("sliding_fig5_6", "sliding_fig5_7", "sliding_fig5_10", "sliding_soft_ellipse",
                 "sliding_soft_linearized", "sliding_c2_finger"):
        print(out / f"{name}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
