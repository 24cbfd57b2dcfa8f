"""Plots of a sliding URDF finger and the App. C.2 comparison of joint-space and Cartesian stiffness control.

:func:`c2_comparison` runs the thesis's Ex. 5.5 setting on a real finger: the JPL-like hand's first finger
(``jpl.urdf``, the Stanford/JPL geometry of App. A.4.1, its diagonal servo stiffness K_θ = diag(10, 5.65, 3.66)
N·m/rad) pressing with 2 N on a sphere of radius 7 cm with μ = 1, its references planned along a great-circle
arc of the sphere with no tangential lead (at each sample θ_r = θ + C_θ Jᵀ n f_n: the static references of a
frictionless 2 N push at the arc's point). The same references drive the finger under joint-space stiffness
control (K_p = (J C_θ Jᵀ)⁻¹ of the actual configuration) and under Cartesian control with the constant K_c that
equals the joint-space K_p at the middle reference (App. C.2's choice). :func:`figure_c2` draws the two.

Every function builds a ``matplotlib.figure.Figure`` without pyplot and writes it to ``path`` when given.

Examples
--------
>>> import numpy as np, pingrasp as pg
>>> hand = pg.Hand.load("jpl")
>>> refs = np.array([0.0, 0.2, 0.9]) + np.outer(np.linspace(0, 1, 4), [0.1, 0.0, 0.0])
>>> tr = pg.slide_finger(hand, "f1", refs, pg.sliding.Plane([0, 0, 0.115], [0, 0, -1]), 0.5,
...                      joint_stiffness=[10, 5.65, 3.66], preload=1.0)
>>> len(plot_finger_slide(tr).axes)
2
"""

from __future__ import annotations

import numpy as np

from ..hand import Hand
from .plots import new_figure, save_figure
from .finger import FingerKinematics, FingerSlide, finger_inverse_kinematics, slide_finger

__all__ = ["c2_comparison", "figure_c2", "plot_finger_slide", "tangent_axes", "arc_axes"]


def tangent_axes(result: FingerSlide) -> np.ndarray:
    """Two orthonormal axes (2, 3) for drawing a fingertip path: the principal directions of the contact path
    (the plane's own axes for a plane)."""
    X = result.x[np.isfinite(result.x).all(axis=1)]
    if result.surface == "plane":
        n = result.normal[0]
        a = np.eye(3)[int(np.argmin(np.abs(n)))]
        a = a - (a @ n) * n
        a /= np.linalg.norm(a)
        return np.stack([a, np.cross(n, a)])
    _, _, Vt = np.linalg.svd(X - X.mean(axis=0))
    return Vt[:2]


def plot_finger_slide(result: FingerSlide, path=None, title: str | None = None):
    """The contact path and the frame (undeflected fingertip) in two tangent axes (mm), and f_n, |f_t| over τ,
    with the events marked."""
    fig = new_figure((9.0, 4.0))
    ax1, ax2 = fig.subplots(1, 2)
    A = tangent_axes(result)
    o = result.x[0]
    for pts, style, label in ((result.frame, "--", "frame"), (result.x, "-", "contact")):
        P = 1e3 * (pts - o) @ A.T
        ax1.plot(P[:, 0], P[:, 1], style, label=label)
    for e in result.events:
        P = 1e3 * (np.asarray(e.r) - o) @ A.T
        ax1.plot(P[0], P[1], "o" if e.kind == "slip" else "s", ms=5, label=None)
    ax1.set_xlabel("tangent axis 1 (mm)")
    ax1.set_ylabel("tangent axis 2 (mm)")
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.legend(fontsize=8)
    tau = np.arange(result.x.shape[0])
    ax2.plot(tau, result.f_n, label="f_n")
    ax2.plot(tau, result.friction, label="|f_t|")
    ax2.plot(tau, result.mu_k * result.f_n, ":", label="mu_k f_n")
    for t in result.event_tau:
        ax2.axvline(t, color="0.8", lw=0.8)
    ax2.set_xlabel("tau (reference samples)")
    ax2.set_ylabel("N")
    ax2.legend(fontsize=8)
    fig.suptitle(title or f"{result.control} stiffness control on a {result.surface}")
    return save_figure(fig, path)


def c2_comparison(samples: int = 41, half_arc: float = 0.35, radius: float = 0.07, f_n: float = 2.0,
                  mu: float = 1.0, stiffness=(10.0, 5.65, 3.66)):
    """Joint-space vs Cartesian stiffness control of the JPL finger on a sphere (module docstring).

    Returns ``(joint, cartesian, arc)``: the two :class:`FingerSlide` results and the planned arc (samples, 3).
    """
    import pingrasp as pg
    hand = Hand.load("jpl")
    kin = FingerKinematics(hand, "f1")
    th0 = np.array([0.0, 0.2, 0.9])
    top = kin(th0)[0]
    center = top - np.array([0.0, 0.0, radius])
    a = np.linspace(-half_arc, half_arc, samples)
    arc = center + radius * np.stack([np.sin(a), np.zeros_like(a), np.cos(a)], axis=1)
    K = np.diag(stiffness)
    refs, th = [], th0
    for p in arc:
        th = finger_inverse_kinematics(kin, p, th)
        J = kin(th)[1]
        refs.append(th + np.linalg.solve(K, J.T @ (f_n * (center - p) / radius)))
    refs = np.array(refs)
    sphere = pg.Sphere(center, radius)
    joint = slide_finger(hand, "f1", refs, sphere, mu, joint_stiffness=K, control="joint")
    cart = slide_finger(hand, "f1", refs, sphere, mu, joint_stiffness=K, control="cartesian")
    return joint, cart, arc


def arc_axes(arc: np.ndarray) -> np.ndarray:
    """(along, sag, sideways) unit axes of a planned arc (its principal directions)."""
    _, _, Vt = np.linalg.svd(arc - arc.mean(axis=0))
    return Vt


def figure_c2(path=None, results=None):
    """App. C.2 on the JPL finger: contact paths, stiffness along the arc, forces, deflections."""
    joint, cart, arc = results if results is not None else c2_comparison()
    fig = new_figure((10.0, 7.0))
    (a1, a2), (a3, a4) = fig.subplots(2, 2)
    A = arc_axes(arc)
    o = arc[len(arc) // 2]
    tau = np.arange(joint.x.shape[0])
    t = np.gradient(arc, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    a1.plot(1e3 * (arc - o) @ A[0], 1e3 * (arc - o) @ A[2], "k:", label="planned arc")
    for tr, style in ((joint, "-"), (cart, "--")):
        a1.plot(1e3 * (tr.x - o) @ A[0], 1e3 * (tr.x - o) @ A[2], style, label=f"contact, {tr.control}")
        a2.plot(tau, np.einsum("ni,nij,nj->n", t, tr.K_p, t), style, label=f"{tr.control}")
        a3.plot(tau, tr.f_n, style, label=f"f_n, {tr.control}")
        a3.plot(tau, tr.friction, style, label=f"|f_t|, {tr.control}")
        a4.plot(tau, 1e3 * np.linalg.norm(tr.frame - tr.x, axis=1), style, label=f"{tr.control}")
    a1.set_xlabel("along the arc (mm)")
    a1.set_ylabel("sideways off the arc (mm)")
    a2.set_ylabel("stiffness along the arc, t K_p t (N/m)")
    a3.set_ylabel("force (N)")
    a4.set_ylabel("deflection |frame - contact| (mm)")
    for ax in (a2, a3, a4):
        ax.set_xlabel("tau (reference samples)")
    for ax in (a1, a2, a3, a4):
        ax.legend(fontsize=8)
    fig.suptitle("App. C.2 on the JPL finger: joint-space vs Cartesian stiffness control (sphere R = 7 cm, mu = 1)")
    return save_figure(fig, path)
