"""The thesis's other two single-contact problems (§5.2.5) and sliding on a sphere (Ex. 5.5).

* **planning** (:func:`plan_slide`, Ex. 5.1): given the desired contact path r(τ), the frame path r_e(τ) and the
  loads. A sliding contact's load is the kinetic-surface load of its slip twist (maximum dissipation; for the
  point finger ℓ = μ f_n ṙ/|ṙ|), and the frame leads the contact by the spring's deflection,
  r_e = r + K⁻¹ℓ (eqs. 5.19, 5.27). For the circle of Ex. 5.1 this gives a circle of radius √(R² + ζ²) with the
  lead angle atan(ζ/R), ζ = μ f_n / k (Fig. 5.6).
* **applied force** (:func:`slide_under_force`, Ex. 5.4 / App. C.1): given the load ℓ(τ), the contact sticks
  while ℓ is inside the surface and r_e = r + K⁻¹ℓ (eq. 5.30); while ℓ is on the surface it slides along the
  surface normal at ℓ. The load fixes only the direction of the slip; its speed |dr/dτ| (the thesis's c₁, c₂,
  set by dτ/ds) is an input, ``rate``. (The thesis's printed phase-3 force of Ex. 5.4 contradicts C.1; the
  corrected one, f = μ f_n [−(2√2/π)(τ − π/2), 1/√2], reproduces C.1: see docs/sliding.md.)
* **a soft finger on a sphere** (:func:`plan_sphere_slide`, Ex. 5.5, eqs. 5.31–5.33): a contact path on a
  sphere of radius R with a prescribed spin about the normal; in the moving contact frame (l along the motion,
  n into the object, m = n × l) the load (f_l, 0, f_n, m_n) is on the kinetic surface with the twist
  (1, 0, ω_n) and the frame command is r_e = r + [l m n] δ with δ = (H K_p Hᵀ)⁻¹ (f_l, f_m, f_n, m_n) over
  (l, m, n, θ_n) (eq. 5.31 with the normal force carried by the spring as well): r_e lies inside the sphere.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import GraspWarning, InvalidGraspError
from ..io.arguments import check_bounded_array, check_number
from ..results import Result
from ..validation import check_positive_definite
from .inputs import check_model, positive, soft_surface
from .surfaces import Circle, UnitSurface

__all__ = ["plan_slide", "SlidePlan", "slide_under_force", "ForceSlide", "plan_sphere_slide", "SpherePlan",
           "rotate_about_normal"]


@dataclass(frozen=True, eq=False)
class SlidePlan(Result):
    """Frame path that makes a sliding contact follow a given path (:func:`plan_slide`).

    ``reference`` (M, k) the frame samples r_e, ``r`` (M, k) the contact at those samples (the path, its
    vertices repeated where the frame turns a corner with the contact held), ``load`` (M, k) ℓ = K (r_e − r),
    ``twist`` (M, k) the unit slip direction, ``index`` (M,) the path sample of each row, ``f_n`` (M,),
    ``status``, ``message``. Feeding ``reference`` to :func:`pingrasp.slide` with ``start=r[0]`` (and
    ``mu_k = mu``) reproduces ``r``.
    """

    reference: np.ndarray
    r: np.ndarray
    load: np.ndarray
    twist: np.ndarray
    index: np.ndarray
    f_n: np.ndarray
    status: str
    message: str


@dataclass(frozen=True, eq=False)
class ForceSlide(Result):
    """Motion under a prescribed load (:func:`slide_under_force`): ``r`` (N, k) contact, ``reference``
    (N, k) the frame r_e = r + K⁻¹ℓ, ``load`` (N, k), ``sliding`` (N,) bool (ℓ on the surface), ``twist``
    (N, k) dr/dτ, ``tau`` (N,), ``status``, ``message``."""

    r: np.ndarray
    reference: np.ndarray
    load: np.ndarray
    sliding: np.ndarray
    twist: np.ndarray
    tau: np.ndarray
    status: str
    message: str


@dataclass(frozen=True, eq=False)
class SpherePlan(Result):
    """Commands for a soft finger tracing a path on a sphere (:func:`plan_sphere_slide`): ``r`` (N, 3) the
    contact points (world), ``reference`` (N, 3) the commanded frame positions r_e (world), ``rotation`` (N,)
    the commanded rotation offset about the normal δθ_n (rad), ``load`` (N, 4) (f_l, f_m, f_n, m_n) in the
    contact frame, ``deflection`` (N, 4) δ = r_e − r in (l, m, n, θ_n), ``friction_deflection`` (N, 4) its part
    due to the friction load alone, (H K_p Hᵀ)⁻¹ (f_l, f_m, 0, m_n) (eq. 5.31 with δf_n = 0: the quantity whose
    case-1/case-2 difference the thesis puts at "about 14 %"), ``frames`` (N, 3, 3) the contact axes (columns
    l, m, n; n into the sphere), ``lam``, ``status``, ``message``."""

    r: np.ndarray
    reference: np.ndarray
    rotation: np.ndarray
    load: np.ndarray
    deflection: np.ndarray
    friction_deflection: np.ndarray
    frames: np.ndarray
    lam: float
    status: str
    message: str


def _stiffness_and_surface(stiffness, f_n, mu, m_max, model, N, name="path"):
    K = check_positive_definite(stiffness, "stiffness")
    k = K.shape[0]
    if k not in (2, 3):
        raise InvalidGraspError(f"stiffness must be 2x2 (point finger) or 3x3 (soft finger), got {k}x{k}")
    if np.ndim(f_n) == 0:
        fn = np.full(N, positive(f_n, "f_n"))
    else:
        fn = check_bounded_array(f_n, "f_n", (N,))
        if (fn <= 0).any():
            raise InvalidGraspError(f"f_n must be positive at every sample; f_n[{int(np.argmax(fn <= 0))}] <= 0")
    mu = positive(mu, "mu")
    check_model(model)
    if k == 2:
        if m_max is not None:
            warnings.warn("m_max is ignored for a point finger (k = 2: Coulomb circle)", GraspWarning, stacklevel=3)
        return K, fn, mu, Circle()
    if m_max is None:
        raise InvalidGraspError("m_max is required for a soft finger (k = 3)")
    return K, fn, mu, soft_surface(model, positive(m_max, "m_max") / (mu * fn[0]), mu, fn[0])


def plan_slide(stiffness, path, f_n, mu, m_max=None, model="ellipse", twist=None) -> SlidePlan:
    """Planning problem (§5.2.5, Ex. 5.1): the frame path that makes a sliding contact follow ``path``.

    Parameters
    ----------
    stiffness : (k, k) symmetric PD K; path : (N, k) desired contact samples (N ≥ 2); f_n : number or (N,);
    mu : the kinetic coefficient (the contact is taken as sliding; a start from rest with μ_s > μ_k needs the
    static limit first); m_max, model : as in :func:`pingrasp.slide` (soft finger).
    twist : optional (N, k) slip directions at the samples (the exact tangent of a smooth path, as in
        Ex. 5.1). Without it the path is taken as straight segments, each slid with its own direction: at an
        interior vertex the frame turns the corner while the contact is held (two frame samples, the load
        moving along a chord inside the surface), and a repeated sample is skipped.

    Examples
    --------
    Ex. 5.1: the frame leads a disk on a circle of radius R by the angle atan(ζ/R), ζ = μ f_n / k:

    >>> tau = np.linspace(0, np.pi, 5)
    >>> R = 0.01
    >>> p = plan_slide(100.0 * np.eye(2), R * np.stack([np.cos(tau), np.sin(tau)], 1), 1.0, 0.5,
    ...                twist=np.stack([-np.sin(tau), np.cos(tau)], 1))
    >>> np.round(np.linalg.norm(p.reference, axis=1) * 1e3, 4), round(float(np.degrees(np.arctan(0.5))), 3)
    (array([11.1803, 11.1803, 11.1803, 11.1803, 11.1803]), 26.565)
    """
    P = check_bounded_array(path, "path")
    if P.ndim != 2 or P.shape[0] < 2:
        raise InvalidGraspError(f"path must be an (N, k) array with N >= 2 samples, got shape {P.shape}")
    K, fn, mu, surf = _stiffness_and_surface(stiffness, f_n, mu, m_max, model, P.shape[0])
    if P.shape[1] != K.shape[0]:
        raise InvalidGraspError(f"path has {P.shape[1]} columns but stiffness is {K.shape[0]}x{K.shape[0]}")
    Kinv = np.linalg.inv(K)
    if twist is not None:
        T = check_bounded_array(twist, "twist", P.shape)
        norm = np.linalg.norm(T, axis=1)
        if (norm == 0).any():
            raise InvalidGraspError(f"twist[{int(np.argmax(norm == 0))}] is zero: a sliding contact needs a slip "
                                    f"direction (use a repeated frame sample for a pause)")
        rows, twists, fns = np.arange(P.shape[0]), T / norm[:, None], fn
    else:
        d = np.diff(P, axis=0)
        L = np.linalg.norm(d, axis=1)
        seg = np.flatnonzero(L > 1e-13 * max(float(np.abs(P).max()), 1e-300))
        if seg.size == 0:
            raise InvalidGraspError("path does not move: every sample is the same")
        rows = np.stack([seg, seg + 1], axis=1).ravel()
        twists = np.repeat(d[seg] / L[seg, None], 2, axis=0)
        fns = fn[rows]
    load = surf.load(twists) * (mu * fns)[:, None]
    r = P[rows]
    ref = r + load @ Kinv.T
    unit = twists / np.linalg.norm(twists, axis=1, keepdims=True)
    return SlidePlan(reference=ref, r=r, load=load, twist=unit, index=rows, f_n=fns, status="ok",
                     message=f"{len(rows)} frame samples for {P.shape[0]} path samples")


def slide_under_force(stiffness, load, f_n, mu, m_max=None, model="ellipse", rate=1.0, tau=None,
                      start=None) -> ForceSlide:
    """Applied-force problem (§5.2.5, Ex. 5.4): the contact and frame motion under a given load ℓ(τ).

    Parameters
    ----------
    stiffness : (k, k) K; load : (N, k) samples of ℓ (inside or on the limit surface: a load outside it is
        refused, static equilibrium being impossible); f_n, mu, m_max, model : as in :func:`pingrasp.slide`.
    rate : slip speed |dr/dτ| while sliding (a number or (N,)): the load fixes the slip direction only; the
        thesis's c₁, c₂ of App. C.1. tau : (N,) increasing parameter (default 0, 1, …); start : r at τ₀.

    Samples with the load on the surface (gauge ≥ 1 − 1e-9) slide along its normal (Euclidean unit twist
    times ``rate``); r is integrated by the trapezoidal rule over intervals whose two ends slide (second
    order; a change of state is located at a sample).
    """
    Lo = check_bounded_array(load, "load")
    if Lo.ndim != 2 or Lo.shape[0] < 1:
        raise InvalidGraspError(f"load must be an (N, k) array of samples, got shape {Lo.shape}")
    N = Lo.shape[0]
    K, fn, mu, surf = _stiffness_and_surface(stiffness, f_n, mu, m_max, model, N, "load")
    k = K.shape[0]
    if Lo.shape[1] != k:
        raise InvalidGraspError(f"load has {Lo.shape[1]} columns but stiffness is {k}x{k}")
    T = np.arange(N, dtype=float) if tau is None else check_bounded_array(tau, "tau", (N,))
    if (np.diff(T) < 0).any():
        raise InvalidGraspError("tau must be non-decreasing")
    sp = np.full(N, positive(rate, "rate")) if np.ndim(rate) == 0 else check_bounded_array(rate, "rate", (N,))
    if (sp < 0).any():
        raise InvalidGraspError("rate must be >= 0 (a slip speed)")
    g = surf.gauge(Lo / (mu * fn)[:, None])
    if (g > 1 + 1e-9).any():
        i = int(np.argmax(g > 1 + 1e-9))
        raise InvalidGraspError(f"load[{i}] is outside the friction limit surface (gauge {g[i]:.6g} > 1): no "
                                f"static equilibrium; a sliding contact's load stays on the surface")
    sliding = g >= 1 - 1e-9
    unit = np.zeros_like(Lo)
    if sliding.any():
        n = surf.normal(Lo[sliding] / (mu * fn[sliding])[:, None])
        unit[sliding] = n / np.linalg.norm(n, axis=1, keepdims=True)
    twist = unit * sp[:, None]
    both = sliding[1:] & sliding[:-1]
    steps = 0.5 * (twist[1:] + twist[:-1]) * (np.diff(T) * both)[:, None]
    r0 = np.zeros(k) if start is None else check_bounded_array(start, "start", (k,))
    r = r0 + np.concatenate([np.zeros((1, k)), np.cumsum(steps, axis=0)])
    ref = r + Lo @ np.linalg.inv(K).T
    return ForceSlide(r=r, reference=ref, load=Lo, sliding=sliding, twist=twist, tau=T, status="ok",
                      message=f"{N} samples, {int(sliding.sum())} on the limit surface")


def rotate_about_normal(K4, angle) -> np.ndarray:
    """A stiffness over (l, m, n, θ_n) seen in contact axes turned by ``angle`` about n: R K Rᵀ with R the
    rotation of the (l, m) block (vectorised over ``angle``). App. C.2's matrices of Ex. 5.5's world-fixed
    stiffness at φ = 0° and 90° are eq. C.1 turned by +45° and −45°, i.e. K(φ) = rotate_about_normal(C.1,
    π/4 − φ) reproduces them to their printed digits."""
    K4 = np.asarray(K4, dtype=float)
    a = np.asarray(angle, dtype=float)
    R = np.zeros(a.shape + (4, 4))
    R[..., 0, 0] = R[..., 1, 1] = np.cos(a)
    R[..., 0, 1], R[..., 1, 0] = -np.sin(a), np.sin(a)
    R[..., 2, 2] = R[..., 3, 3] = 1.0
    return R @ K4 @ np.swapaxes(R, -1, -2)


def plan_sphere_slide(points, stiffness, f_n, mu, m_max, spin=0.0, model="ellipse", center=(0.0, 0.0, 0.0),
                      directions=None) -> SpherePlan:
    """A soft finger tracing a path on a sphere (Ex. 5.5, eqs. 5.31–5.33): frame commands and loads.

    Parameters
    ----------
    points : (N, 3) contact points on the sphere (world), ``center`` its centre.
    stiffness : (4, 4) H K_p Hᵀ over (l, m, n, θ_n) in the moving contact frame, constant (case 1 of Ex. 5.5),
        or (N, 4, 4) per sample (e.g. a world-fixed Cartesian stiffness, case 2; see :func:`rotate_about_normal`).
    f_n, mu, m_max : normal force (N), kinetic coefficient, torsion limit (λ = m_max/(μ f_n)).
    spin : ω_n per unit path length (rad/m), a number or (N,): Ex. 5.5's finger turns as dr_l = R dθ_n, i.e.
        spin = 1/R.
    directions : optional (N, 3) directions of motion (default: the path's central differences, projected onto
        the tangent plane).

    Examples
    --------
    Ex. 5.5's loads (eq. 5.33): μ = 1, f_n = 2 N, m_max = 7e-3 N·m, R = 7 cm, spin 1/R:

    >>> R, phi = 0.07, np.radians(np.linspace(0, 90, 7))
    >>> pts = R * np.stack([np.sin(np.pi / 4) * np.cos(phi), np.sin(np.pi / 4) * np.sin(phi),
    ...                     np.full(7, np.cos(np.pi / 4))], 1)
    >>> K = np.array([[1650, 440, 310, 14], [440, 1580, 190, 14], [310, 190, 1060, 0.9], [14, 14, 0.9, 0.9]])
    >>> p = plan_sphere_slide(pts, K, 2.0, 1.0, 7e-3, spin=1 / R)
    >>> round(p.lam, 6), round(float(p.load[0, 0]), 4), float(p.load[0, 3].round(7))
    (0.0035, 1.9975, 0.0003496)
    """
    P = check_bounded_array(points, "points")
    if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 2:
        raise InvalidGraspError(f"points must be an (N, 3) array with N >= 2, got shape {P.shape}")
    N = P.shape[0]
    c = check_bounded_array(center, "center", (3,))
    rel = P - c
    radius = np.linalg.norm(rel, axis=1)
    if (radius <= 0).any() or np.ptp(radius) > 1e-6 * radius.max():
        raise InvalidGraspError("points must lie on one sphere about center (their distances differ by more "
                                f"than 1e-6 relative: {radius.min():.6g} to {radius.max():.6g})")
    fn = positive(f_n, "f_n")
    mu = positive(mu, "mu")
    lam = positive(m_max, "m_max") / (mu * fn)
    K4 = check_bounded_array(stiffness, "stiffness")
    if K4.shape == (4, 4):
        K4 = np.broadcast_to(check_positive_definite(K4, "stiffness"), (N, 4, 4))
    elif K4.shape == (N, 4, 4):
        K4 = np.stack([check_positive_definite(Ki, f"stiffness[{i}]") for i, Ki in enumerate(K4)])
    else:
        raise InvalidGraspError(f"stiffness must be (4, 4) or ({N}, 4, 4) over (l, m, n, theta_n), got {K4.shape}")
    w = np.full(N, check_number(spin, "spin")) if np.ndim(spin) == 0 else check_bounded_array(spin, "spin", (N,))
    n = -rel / radius[:, None]                                          # into the object
    if directions is None:
        dirs = np.gradient(P, axis=0)
    else:
        dirs = check_bounded_array(directions, "directions", (N, 3))
    dirs = dirs - np.sum(dirs * n, axis=1, keepdims=True) * n
    dn = np.linalg.norm(dirs, axis=1)
    if (dn <= 1e-12 * radius.max()).any():
        raise InvalidGraspError("the path's direction of motion is undefined (repeated points or a direction "
                                "along the normal)")
    l_ax = dirs / dn[:, None]
    m_ax = np.cross(n, l_ax)
    frames = np.stack([l_ax, m_ax, n], axis=2)
    surf: UnitSurface = soft_surface(model, lam, mu, fn)
    tw = np.stack([np.ones(N), np.zeros(N), w], axis=1)                 # (v_l, v_m, ω_n) per unit length
    lt = surf.load(tw) * (mu * fn)                                       # eq. 5.33 for the ellipse
    load = np.stack([lt[:, 0], lt[:, 1], np.full(N, fn), lt[:, 2]], axis=1)
    defl = np.linalg.solve(K4, load[..., None])[..., 0]                  # (H K_p Hᵀ) δ = f  (eq. 5.31)
    fric = load.copy()
    fric[:, 2] = 0.0
    defl_f = np.linalg.solve(K4, fric[..., None])[..., 0]
    ref = P + np.einsum("nij,nj->ni", frames, defl[:, :3])
    return SpherePlan(r=P, reference=ref, rotation=defl[:, 3], load=load, deflection=defl,
                      friction_deflection=defl_f, frames=frames, lam=lam, status="ok",
                      message=f"{N} samples on a sphere of radius {radius.mean():.6g} m")
