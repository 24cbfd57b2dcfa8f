"""Plots of single-contact sliding and the thesis's Figs. 5.6, 5.7 and 5.10 (matplotlib, headless).

Every function builds a ``matplotlib.figure.Figure`` without pyplot (no display needed), returns it, and
writes it to ``path`` (PNG, or any format matplotlib knows by the suffix) when one is given. The figures are
recomputed from the examples' data with this package: Fig. 5.6 by :func:`plan_slide`, Figs. 5.7 and 5.10 by
:func:`slide` (the exact motion for the sampled frame path), each next to the thesis's own approximation
(eq. 5.26 with a constant Ξ, :func:`closed_form.lti_solution`).

Examples
--------
>>> fig = figure_5_6()
>>> len(fig.axes) >= 1
True
"""

from __future__ import annotations

import numpy as np

from ..errors import PingraspError
from .closed_form import lti_solution
from .problems import plan_slide
from .single import SlideResult, slide

__all__ = ["plot_slide", "figure_5_6", "figure_5_7", "figure_5_10", "new_figure", "save_figure"]


def new_figure(size):
    """A matplotlib Figure (no pyplot: headless, thread-safe) with constrained layout."""
    try:
        from matplotlib.figure import Figure
    except ImportError:                                   # pragma: no cover - matplotlib is a dependency
        raise PingraspError("plotting needs matplotlib (pip install matplotlib)") from None
    return Figure(figsize=size, constrained_layout=True)


def save_figure(fig, path):
    """Write ``fig`` to ``path`` (format from the suffix) when a path is given; return it."""
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def _events(ax, tr: SlideResult, scale):
    for e in tr.events:
        mk, col = ("o", "tab:red") if e.kind == "slip" else ("s", "tab:green")
        ax.plot(scale * e.r_e[0], scale * e.r_e[1], mk, color=col, mfc="none", ms=7)
        ax.plot(scale * e.r[0], scale * e.r[1], mk, color=col, ms=5)


def plot_slide(result: SlideResult, path=None, title: str | None = None, unit: str = "mm"):
    """The frame path, the contact path and the events of a :func:`slide` result; a second panel shows the
    friction load against the sample parameter with the static and kinetic limits (and, for a soft finger,
    a third the rotation φ)."""
    scale = {"mm": 1e3, "m": 1.0}[unit]
    k = result.r.shape[1]
    fig = new_figure((11, 4.5) if k == 2 else (15, 4.5))
    axes = fig.subplots(1, 2 if k == 2 else 3)
    ax = axes[0]
    ax.plot(scale * result.reference[:, 0], scale * result.reference[:, 1], "--", color="0.5", label="frame $r_e$")
    ax.plot(scale * result.r[:, 0], scale * result.r[:, 1], "-", color="tab:blue", label="contact $r$")
    _events(ax, result, scale)
    ax.plot([], [], "o", color="tab:red", mfc="none", label="slip (open: frame)")
    ax.plot([], [], "s", color="tab:green", mfc="none", label="stick")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")
    ax.legend(fontsize=8)
    ax.set_title(title or "contact and frame paths")
    tau = np.arange(result.r.shape[0])
    ft = np.linalg.norm(result.load[:, :2], axis=1)
    ax = axes[1]
    ax.plot(tau, ft, color="tab:blue", label="$|f_t|$")
    ax.plot(tau, result.mu * result.f_n, ":", color="tab:red", label=r"$\mu_s f_n$")
    ax.plot(tau, result.mu_k * result.f_n, ":", color="tab:orange", label=r"$\mu_k f_n$")
    ax.set_xlabel("sample")
    ax.set_ylabel("tangential force (N)")
    ax.legend(fontsize=8)
    if k == 3:
        ax = axes[2]
        ax.plot(tau, result.reference[:, 2], "--", color="0.5", label=r"$\phi_e$")
        ax.plot(tau, result.r[:, 2], color="tab:blue", label=r"$\phi$")
        ax.set_xlabel("sample")
        ax.set_ylabel("rotation (rad)")
        ax.legend(fontsize=8)
    return save_figure(fig, path)


def figure_5_6(path=None, R: float = 0.01, k: float = 100.0, mu_fn: float = 0.5):
    """Fig. 5.6 (Ex. 5.1): the frame circle that makes the disk follow a circle of radius R, radius
    √(R² + ζ²) and lead angle acos(R/√(R² + ζ²)), ζ = μ f_n/k, from :func:`plan_slide`."""
    tau = np.linspace(0, 2 * np.pi, 361)
    plan = plan_slide(k * np.eye(2), R * np.stack([np.cos(tau), np.sin(tau)], 1), 1.0, mu_fn,
                      twist=np.stack([-np.sin(tau), np.cos(tau)], 1))
    zeta = mu_fn / k
    fig = new_figure((6, 6))
    ax = fig.subplots()
    ax.plot(1e3 * plan.r[:, 0], 1e3 * plan.r[:, 1], color="tab:blue", label=f"disk $r(\\tau)$, R = {1e3 * R:g} mm")
    ax.plot(1e3 * plan.reference[:, 0], 1e3 * plan.reference[:, 1], "--", color="tab:red",
            label=f"frame $r_e(\\tau)$, radius {1e3 * np.hypot(R, zeta):.3f} mm")
    for i in range(0, 361, 30):
        ax.plot(1e3 * np.array([plan.r[i, 0], plan.reference[i, 0]]),
                1e3 * np.array([plan.r[i, 1], plan.reference[i, 1]]), color="0.4", lw=0.8)
    lead = np.degrees(np.arccos(R / np.hypot(R, zeta)))
    ax.set_title(f"Fig. 5.6: frame locus for a circular disk path\n(ζ = μf_n/k = {1e3 * zeta:g} mm, "
                 f"lead angle {lead:.2f}°)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(fontsize=8, loc="lower left")
    return save_figure(fig, path)


def figure_5_7(path=None, R: float = 0.01, k: float = 100.0, mu_fn: float = 0.5, revolutions: float = 2.0,
               samples_per_rev: int = 720):
    """Fig. 5.7 (Ex. 5.2): the disk's path when the frame runs on a circle of radius R: the exact motion
    (:func:`slide` on the sampled circle; the thesis's "numerical" curve) and the thesis's closed form
    (eq. 5.26 with ξ = √3 held constant from the onset at 29°)."""
    n = int(samples_per_rev * revolutions)
    th = np.linspace(0, 2 * np.pi * revolutions, n + 1)
    ref = R * np.stack([np.cos(th), np.sin(th)], 1)
    tr = slide(k * np.eye(2), ref, 1.0, mu_fn)
    zeta = mu_fn / k
    xi = k * np.sqrt(R * R - zeta * zeta) / mu_fn                     # √3 at steady state (dτ/ds = 1/|r|)
    t1 = np.radians(29.0)
    tt = th[th >= t1]
    approx = lti_solution(xi, [R, 0.0], tt, R * np.stack([np.cos(tt), np.sin(tt)], 1))
    fig = new_figure((6.5, 6))
    ax = fig.subplots()
    ax.plot(1e3 * ref[:, 0], 1e3 * ref[:, 1], "--", color="0.5", label="frame $r_e(\\tau)$")
    ax.plot(1e3 * tr.r[:, 0], 1e3 * tr.r[:, 1], color="tab:blue", label="disk $r(\\tau)$, exact (pg.slide)")
    ax.plot(1e3 * approx[:, 0], 1e3 * approx[:, 1], ":", color="tab:red", lw=2,
            label=f"eq. 5.26, constant ξ = {xi:.4f} (thesis)")
    _events(ax, tr, 1e3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    onset = np.degrees(np.arctan2(tr.events[0].r_e[1], tr.events[0].r_e[0]))
    ax.set_title(f"Fig. 5.7: frame on a circle (R = {1e3 * R:g} mm, ζ = {1e3 * zeta:g} mm)\nslides at "
                 f"{onset:.3f}°, steady radius {1e3 * np.sqrt(R * R - zeta * zeta):.3f} mm, lag 30°")
    ax.legend(fontsize=8, loc="lower left")
    return save_figure(fig, path)


def figure_5_10(path=None, x_leg: float = 0.06, samples: int = 2001, k: float = 85.0, f_n: float = 2.5,
                mu_s: float = 0.45, mu_k: float = 0.367):
    """Fig. 5.10 (Ex. 5.3; with Fig. 5.9b's force trace): the frame from (0, 40) mm to the origin and along
    +x, the disk's exact path (:func:`slide`), its stages and events, and the thesis's eq. 5.29 for the last
    stage (ξ = k/(μ_k f_n), dτ/ds = 1, from r = [0, 10.8] mm)."""
    s = np.linspace(0.0, 0.04 + x_leg, samples)
    s[np.argmin(np.abs(s - 0.04))] = 0.04
    ref = np.where((s <= 0.04)[:, None], np.stack([0 * s, 0.04 - s], 1), np.stack([s - 0.04, 0 * s], 1))
    tr = slide(k * np.eye(2), ref, f_n, mu_s, mu_k=mu_k)
    slip2 = tr.events[2]
    stage4 = s >= 0.04 + slip2.r_e[0]
    tt = s[stage4] - s[stage4][0]
    approx = lti_solution(k / (mu_k * f_n), slip2.r, tt, ref[stage4])
    fig = new_figure((12, 5))
    ax, bx = fig.subplots(1, 2)
    ax.plot(1e3 * ref[:, 0], 1e3 * ref[:, 1], "--", color="0.5", label="frame $r_e$")
    ax.plot(1e3 * tr.r[:, 0], 1e3 * tr.r[:, 1], color="tab:blue", label="disk $r$, exact (pg.slide)")
    ax.plot(1e3 * approx[:, 0], 1e3 * approx[:, 1], ":", color="tab:red", lw=2, label="eq. 5.29 (thesis)")
    _events(ax, tr, 1e3)
    for e, text, off in zip(tr.events, (r"$\tau_1$ slip", r"$\tau_2$ stop", r"$\tau_3$ slip"),
                            ((8, 4), (8, 22), (8, -24))):
        ax.annotate(f"{text}: $r_e$ = ({1e3 * e.r_e[0]:.3f}, {1e3 * e.r_e[1]:.3f}),\n$r$ = ({1e3 * e.r[0]:.3f}, "
                    f"{1e3 * e.r[1]:.3f}) mm", 1e3 * e.r_e, textcoords="offset points", xytext=off, fontsize=7)
    ax.set_aspect("equal")
    ax.set_ylim(-9.0, 42.0)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("Fig. 5.10: disk dragged along an L (Ex. 5.3)")
    ax.legend(fontsize=8, loc="upper right")
    bx.plot(1e3 * s, np.linalg.norm(tr.load, axis=1), color="tab:blue", label=r"$|f_t| = k|r_e - r|$")
    bx.axhline(mu_s * f_n, ls=":", color="tab:red", label=rf"$\mu_s f_n$ = {mu_s * f_n:.4g} N")
    bx.axhline(mu_k * f_n, ls=":", color="tab:orange", label=rf"$\mu_k f_n$ = {mu_k * f_n:.4g} N")
    bx.axvline(40.0, color="0.7", lw=0.8)
    bx.set_xlabel("frame travel (mm)")
    bx.set_ylabel("tangential force (N)")
    bx.set_title("tangential force (cf. Fig. 5.9b)")
    bx.legend(fontsize=8, loc="lower right")
    return save_figure(fig, path)
