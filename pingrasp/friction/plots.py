"""Polar plot of the safe region in a load plane, like the thesis's Fig. 4.9 (matplotlib, headless Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_safe_region"]


def plot_safe_region(crit, path, load=None, title: str | None = None, axis_names=("e1", "e2")) -> Path:
    """Write a PNG of a :class:`~pingrasp.friction.limits.CriticalConfigurations` result: the largest load
    magnitude before the first slip or separation (radius) against the load angle in the plane, coloured by
    the contact that limits it, with the critical angles (eq. 4.26) marked. ``load``: a load (d,) to mark
    (its projection on the plane). No pyplot: the figure is drawn on an Agg canvas (no display needed).

    Examples
    --------
    >>> import tempfile, pathlib, pingrasp as pg
    >>> from pingrasp.friction.examples import example_4_1
    >>> c = pg.critical_configurations(example_4_1(), ("fx", "fy"), model="cone", mu=0.5, samples=90)
    >>> out = plot_safe_region(c, pathlib.Path(tempfile.mkdtemp()) / "safe.png")
    >>> out.read_bytes()[1:4]
    b'PNG'
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    th = np.asarray(crit.grid_angles)
    r = np.asarray(crit.grid_magnitudes, dtype=float)
    who = np.asarray(crit.grid_contact)
    finite = np.isfinite(r)
    rmax = float(r[finite].max()) if finite.any() else 1.0
    fig = Figure(figsize=(6.4, 5.6))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="polar")
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:gray"]
    for c in sorted(set(who.tolist())):
        mask = who == c
        # break the line where the limiting contact changes (and where nothing limits the load)
        rr = np.where(mask & finite, r, np.nan)
        tt = np.r_[th, th[:1] + 2 * np.pi]
        rr = np.r_[rr, rr[:1]]
        label = "no limit" if c < 0 else f"{crit.contacts_labels[c]} first"
        if c < 0:
            ax.plot(th[mask], np.full(mask.sum(), rmax * 1.05), ".", color="0.6", ms=2, label=label)
            continue
        ax.plot(tt, rr, "-", color=colors[c % len(colors)], lw=2, label=label)
    ax.fill(th[finite], r[finite], color="0.85", alpha=0.6, zorder=0)
    for ang, mag, grp in zip(crit.angles, crit.magnitudes, crit.contacts):
        ax.plot([ang, ang], [0, mag], "k--", lw=0.8)
        ax.annotate(f"{np.degrees(ang):.1f}°", (ang, mag), textcoords="offset points", xytext=(4, 4), fontsize=8)
    if load is not None:
        f = np.asarray(load, dtype=float)
        x, y = f @ crit.plane[0], f @ crit.plane[1]
        ax.plot([np.arctan2(y, x)], [np.hypot(x, y)], "k*", ms=10, label="given load")
    ax.set_rlim(0, rmax * 1.1 if np.isfinite(rmax) and rmax > 0 else 1.0)
    ax.set_title(title or f"safe region ({crit.model}): |load| before the first slip; θ from {axis_names[0]} "
                 f"towards {axis_names[1]}", fontsize=9)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.15), fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    return path
