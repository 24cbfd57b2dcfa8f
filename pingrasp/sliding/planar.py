"""Quasistatic sliding of several contacts on one planar object (thesis ch. 6, SPEC §7).

A planar object (a card on a frictionless support) is touched by n fingers at points p_i. Each finger moves
with a prescribed twist u_i = (v_x, v_y, ω_z): the velocity of the fingertip at its contact point and its
rotation rate. No other force acts on the object, so its twist follows from the equilibrium of the friction
loads (eq. 6.3 with no external force): a sliding contact's load lies on its limit surface along its slip
twist (maximum dissipation, eqs. 5.8–5.14), a sticking contact's load anywhere inside its surface. Those are
the optimality conditions of **least dissipation**: the object twist minimises the power dissipated by all
contacts, Σ_i max_{ℓ ∈ L_i} ℓ·ξ_i (eq. 6.1: the total force is the gradient of the power), a convex problem
solved by :mod:`pingrasp.sliding.multi_solver`.

Conventions (SPEC §7): world (x, y, ω_z) coordinates throughout; a twist's velocity at a point q is
v + ω_z ẑ × q; the object twist is given at (0, 0); the slip twist of contact i is the finger's twist
relative to the object at p_i, ξ_i = u_i − (v + ω ẑ × p_i, ω); loads (f_x, f_y, m_z) are applied by the
finger on the object, about the contact point, in world axes. Each limit surface (``pg.limit_surface``) is
applied to those world components: its ``load(ξ)`` is the load that slides with slip ξ, its ``gauge(ℓ)`` is 1
on the surface and < 1 inside. A surface that resists no moment (the point-finger "cone") sticks when its
linear slip vanishes whatever the relative rotation.

:func:`planar_applied_load` is the thesis's other problem (§6.4.2, Ex. 6.2): fixed fingers and an external
wrench of given direction; it returns the magnitude at which the object starts to slide and how it moves.
"""

from __future__ import annotations

import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import GraspWarning, InvalidGraspError
from ..results import Result
from ..io.arguments import check_bounded_array
from . import multi_solver as _ms

__all__ = ["PlanarSlidingResult", "PlanarLoadResult", "planar_sliding", "planar_applied_load"]

_TOL_OK = 1e-8   # relative equilibrium residual, gauge excess and dissipation gap accepted as optimal


@dataclass(frozen=True, eq=False)
class PlanarSlidingResult(Result):
    """Motion of a planar object driven by sliding and sticking contacts (:func:`planar_sliding`).

    Attributes
    ----------
    twist : (3,) object twist (v_x, v_y, ω_z) of the point (0, 0), world axes.
    loads : (n, 3) loads (f_x, f_y, m_z) by each finger on the object about its contact point, world axes.
    sliding : (n,) bool, the contact slips (for a point finger: its linear slip is non-zero).
    slip : (n, 3) slip twists ξ_i, finger relative to object at p_i.
    dissipation : total dissipated power Σ_i ℓ_i·ξ_i (W), the minimum of the least-dissipation problem.
    gauges : (n,) gauge of each load under its surface (1 for a sliding contact, ≤ 1 for a sticking one).
    equilibrium_residual : |Σ_i wrench_i| relative to the largest surface's μ f_n (moments divided by the
        length scale L of the grasp).
    dissipation_gap : Σ_i (max_{ℓ∈L_i} ℓ·ξ_i − ℓ_i·ξ_i) relative to F·V (F the load scale, V the twist scale);
        0 when each load dissipates the most it can, i.e. sliding loads follow normality.
    unique : the least-dissipation twist is unique; if not, the one with the least slip Σ|ξ_i|² (angular
        parts times L) is returned.
    length_scale : L (m), the contacts' spread or the largest surface λ, whichever is larger.
    status : "optimal" or "inaccurate"; message : a readable account; method : the solver path taken.
    """

    twist: np.ndarray
    loads: np.ndarray
    sliding: np.ndarray
    slip: np.ndarray
    dissipation: float
    gauges: np.ndarray
    equilibrium_residual: float
    dissipation_gap: float
    unique: bool
    length_scale: float
    status: str
    message: str
    method: str


@dataclass(frozen=True, eq=False)
class PlanarLoadResult(Result):
    """Onset of sliding of a planar object held by fixed fingers under an external wrench of given direction
    (:func:`planar_applied_load`).

    Attributes
    ----------
    scale : the magnitude s ≥ 0 at which the external wrench s·``wrench`` starts to slide the object.
    twist : (3,) the object's twist at (0, 0) at onset, normalised so that wrench·twist = 1.
    loads : (n, 3) the contact loads balancing s·wrench; sliding, slip, gauges, residuals, unique, status,
        message, method as in :class:`PlanarSlidingResult`.
    """

    scale: float
    twist: np.ndarray
    loads: np.ndarray
    sliding: np.ndarray
    slip: np.ndarray
    gauges: np.ndarray
    equilibrium_residual: float
    dissipation_gap: float
    unique: bool
    length_scale: float
    status: str
    message: str
    method: str


# ------------------------------------------------------------------------------------------------ input
def _check_surfaces(limit_surfaces, n: int) -> list:
    if isinstance(limit_surfaces, (str, bytes)) or not hasattr(limit_surfaces, "__len__") or np.ndim(limit_surfaces) == 0 \
            and isinstance(limit_surfaces, np.ndarray):
        raise InvalidGraspError(f"limit_surfaces must be a sequence of n = {n} objects from pg.limit_surface, "
                                f"got {type(limit_surfaces).__name__}")
    surfaces = list(limit_surfaces)
    if len(surfaces) != n:
        raise InvalidGraspError(f"limit_surfaces must have one surface per contact point: got {len(surfaces)} "
                                f"surfaces for {n} points")
    for i, ls in enumerate(surfaces):
        if not (callable(getattr(ls, "load", None)) and callable(getattr(ls, "gauge", None))):
            raise InvalidGraspError(f"limit_surfaces[{i}] must be a limit surface from pg.limit_surface (with "
                                    f".load and .gauge), got {type(ls).__name__}")
    return surfaces


def _call(ls, method: str, x: np.ndarray, i: int) -> np.ndarray:
    try:
        out = np.asarray(getattr(ls, method)(x), dtype=float)
    except Exception as exc:  # noqa: BLE001 - a foreign object's failure becomes a clear error
        raise InvalidGraspError(f"limit_surfaces[{i}].{method} failed on a (..., 3) array: {exc}") from None
    want = x.shape if method == "load" else x.shape[:-1]
    if out.shape != want:
        raise InvalidGraspError(f"limit_surfaces[{i}].{method} must return shape {want} for input of shape "
                                f"{x.shape}, got shape {out.shape}")
    if not np.all(np.isfinite(out)):
        bad = x[~np.all(np.isfinite(out.reshape(len(x), -1)), axis=-1)][0] if x.ndim == 2 else x
        raise InvalidGraspError(f"limit_surfaces[{i}].{method} returned NaN or infinite values (e.g. for "
                                f"{np.array2string(np.asarray(bad), precision=4)})")
    return out


def _resists_moment(ls, i: int) -> bool:
    m_max = getattr(ls, "m_max", None)
    if isinstance(m_max, numbers.Real):
        return bool(m_max > 0)
    return bool(_call(ls, "load", np.array([[0.0, 0.0, 1.0]]), i)[0, 2] > 0)


def _points(points) -> np.ndarray:
    p = check_bounded_array(points, "points", (None, 2))
    if len(p) == 0:
        raise InvalidGraspError("points must hold at least one contact point, got shape 0x2")
    return p


@dataclass
class _Scaled:
    """The physical problem, its scales and the scaled engine problem."""

    p: np.ndarray
    surfaces: list
    full: np.ndarray
    centre: np.ndarray
    L: float
    F: float
    V: float
    prob: _ms.Problem | None = None

    def twist_out(self, t: np.ndarray) -> np.ndarray:
        """Scaled twist about the centroid -> physical twist at (0, 0)."""
        v, w = t[:2] * self.V, t[2] * self.V / self.L
        return np.array([v[0] + w * self.centre[1], v[1] - w * self.centre[0], w])

    def loads_out(self, loads: np.ndarray) -> np.ndarray:
        return loads * np.array([self.F, self.F, self.F * self.L])


def _scale(p: np.ndarray, surfaces: list, u: np.ndarray | None) -> _Scaled:
    full = np.array([_resists_moment(ls, i) for i, ls in enumerate(surfaces)])
    ex, ez = np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 0.0, 1.0]])
    force = np.array([_call(ls, "load", ex, i)[0, 0] for i, ls in enumerate(surfaces)])
    moment = np.array([_call(ls, "load", ez, i)[0, 2] if full[i] else 0.0 for i, ls in enumerate(surfaces)])
    F = float(max(force.max(), 0.0))
    if not F > 0:
        raise InvalidGraspError("limit_surfaces carry no friction force (load((1, 0, 0)) is zero for all of them)")
    centre = p.mean(axis=0)
    lam = np.where(force > 0, moment / np.where(force > 0, force, 1.0), 0.0)
    L = float(max(np.linalg.norm(p - centre, axis=1).max(), lam.max(), 0.0))
    if not L > 0:
        L = 1.0
    V = 1.0 if u is None else float(np.linalg.norm(np.column_stack([u[:, :2], L * u[:, 2]]), axis=1).max())
    return _Scaled(p=p, surfaces=surfaces, full=full, centre=centre, L=L, F=F, V=V if V > 0 else 1.0)


def _engine(sc: _Scaled, u: np.ndarray, w: np.ndarray | None) -> _ms.Problem:
    L, F = sc.L, sc.F
    to_twist = np.array([1.0, 1.0, 1.0 / L])
    to_load = np.array([1.0 / F, 1.0 / F, 1.0 / (F * L)])
    loads, gauges = [], []
    for i, ls in enumerate(sc.surfaces):
        loads.append(lambda x, ls=ls, i=i: _call(ls, "load", x * to_twist, i) * to_load)
        gauges.append(lambda x, ls=ls, i=i: _call(ls, "gauge", x / to_load, i))
    us = np.column_stack([u[:, :2] / sc.V, u[:, 2] * L / sc.V])
    return _ms.Problem(p=(sc.p - sc.centre) / L, u=us, loads=loads, full=sc.full, gauges=gauges, w=w)


def _report(sc: _Scaled, u: np.ndarray, twist: np.ndarray, loads: np.ndarray, external: np.ndarray | None):
    """Residuals recomputed from the physical answer: slips, gauges, equilibrium, dissipation gap."""
    p = sc.p
    obj = np.column_stack([twist[:2] + twist[2] * np.column_stack([-p[:, 1], p[:, 0]]), np.full(len(p), twist[2])])
    slip = u - obj
    lin = np.linalg.norm(slip[:, :2], axis=1)
    mag = np.where(sc.full, np.linalg.norm(slip * np.array([1, 1, sc.L]), axis=1), lin)
    sliding = mag > 1e-10 * sc.V
    gauges = np.array([_call(ls, "gauge", loads[i][None], i)[0] for i, ls in enumerate(sc.surfaces)])
    best = np.zeros(len(p))
    for i in np.flatnonzero(sliding):
        best[i] = slip[i] @ _call(sc.surfaces[i], "load", slip[i][None], i)[0]
    diss = np.einsum("ij,ij->i", slip, loads)
    gap = float(np.sum(best - diss)) / (sc.F * sc.V)
    force = loads[:, :2].sum(axis=0)
    moment = np.sum(loads[:, 2] + p[:, 0] * loads[:, 1] - p[:, 1] * loads[:, 0])
    res = np.array([force[0], force[1], moment / sc.L])
    if external is not None:
        res += external * np.array([1.0, 1.0, 1.0 / sc.L])
    eq = float(np.linalg.norm(res)) / sc.F
    return slip, sliding, gauges, float(diss.sum()), eq, abs(gap)


def _status(eq: float, gauges: np.ndarray, gap: float, unique: bool, method: str, what: str) -> tuple[str, str]:
    excess = float(gauges.max() - 1.0)
    ok = eq <= _TOL_OK and excess <= _TOL_OK and gap <= _TOL_OK
    msg = (f"{what} ({method}): equilibrium residual {eq:.2e}, largest gauge {gauges.max():.9f}, "
           f"dissipation gap {gap:.2e}")
    if not ok:
        warnings.warn(f"planar sliding solution is inaccurate: {msg}", GraspWarning, stacklevel=3)
        return "inaccurate", "inaccurate " + msg
    if not unique:
        msg += "; the least-dissipation twist is not unique, the one with the least slip is returned"
        warnings.warn("the least-dissipation twist is not unique (friction alone does not fix the motion); "
                      "the one with the least slip is returned", GraspWarning, stacklevel=3)
    return "optimal", msg


# ------------------------------------------------------------------------------------------------ API
def planar_sliding(points, finger_twists, limit_surfaces) -> PlanarSlidingResult:
    """Quasistatic motion of a planar object driven by n fingers with prescribed twists (thesis ch. 6).

    Parameters
    ----------
    points : (n, 2) contact points in the object plane, world coordinates (m).
    finger_twists : (n, 3) each finger's (v_x, v_y, ω_z): the fingertip's velocity at its contact point and
        its rotation rate (m/s, rad/s).
    limit_surfaces : n objects from ``pg.limit_surface`` (anything with vectorised ``load(twist)`` and
        ``gauge(load)`` on (…, 3) arrays), applied to world (f_x, f_y, m_z) and slip (v_x, v_y, ω_z).

    Returns
    -------
    PlanarSlidingResult
        ``.twist`` of the object at (0, 0), ``.loads`` (n, 3), ``.sliding`` (n,), the residuals of the
        optimality conditions (equilibrium, gauges, dissipation gap), ``.status`` and ``.message``.

    Notes
    -----
    The object twist minimises Σ_i h_i(ξ_i), h_i(ξ) = max_{ℓ∈L_i} ℓ·ξ (least dissipation; eq. 6.1 with
    the compatibility of eqs. 6.4–6.5, slip ξ_i = −v_slip,i in the thesis's sign); its optimality conditions
    are the equilibrium Σ_i (f_i, m_i + p_i × f_i) = 0 of eq. 6.3 without external force, with sliding loads
    on their surfaces along their slip and sticking loads inside. With several sticking contacts the split of
    their loads is statically indeterminate (the thesis resolves it with stiffness, §6.2); the split with the
    least Σ gauge² is returned.

    Examples
    --------
    Two point fingers at (0, ±1), Coulomb disks |f| ≤ μ f_n of 1 N (upper) and 2 N (lower); the upper finger
    moves diagonally, the lower one is still: the lower contact sticks and the object pivots about it, turning
    until the upper finger's slip is along the line of the contacts (its load then has no moment about the
    pivot):

    >>> import numpy as np, pingrasp as pg
    >>> Disk = lambda radius: pg.limit_surface("cone", 1.0, radius)   # Coulomb disk |f| ≤ μ f_n, μ = 1
    >>> s = np.sqrt(0.5)
    >>> w = planar_sliding([[0, 1], [0, -1]], [[s, s, 0], [0, 0, 0]], [Disk(1.0), Disk(2.0)])
    >>> w.sliding.tolist(), np.round(w.twist, 6).tolist(), np.round(w.loads[:, :2], 6).tolist(), w.status
    ([True, False], [0.353553, 0.0, -0.353553], [[0.0, 1.0], [0.0, -1.0]], 'optimal')
    """
    p = _points(points)
    n = len(p)
    u = check_bounded_array(finger_twists, "finger_twists", (None, 3))
    if len(u) != n:
        raise InvalidGraspError(f"finger_twists must have one row per contact point: got {len(u)} rows for "
                                f"{n} points")
    sc = _scale(p, _check_surfaces(limit_surfaces, n), u)
    if not np.any(u):
        twist, loads, unique, method = np.zeros(3), np.zeros((n, 3)), True, "at rest"
    else:
        sol = _ms.solve(_engine(sc, u, None))
        twist, loads, unique, method = sc.twist_out(sol.t), sc.loads_out(sol.loads), sol.unique, sol.method
    slip, sliding, gauges, diss, eq, gap = _report(sc, u, twist, loads, None)
    status, message = _status(eq, gauges, gap, unique, method, "least-dissipation twist")
    return PlanarSlidingResult(twist=twist, loads=loads, sliding=sliding, slip=slip, dissipation=diss,
                               gauges=gauges, equilibrium_residual=eq, dissipation_gap=gap, unique=unique,
                               length_scale=sc.L, status=status, message=message, method=method)


def planar_applied_load(points, limit_surfaces, wrench) -> PlanarLoadResult:
    """Onset of sliding under an external wrench of fixed direction, fingers fixed (thesis §6.4.2, Ex. 6.2).

    Parameters
    ----------
    points : (n, 2) contact points (world, m); limit_surfaces : n objects from ``pg.limit_surface``.
    wrench : (3,) direction (f_x, f_y, m_z) of the external load on the object, about (0, 0), world axes.
        A force f applied at a point q has m_z = q × f.

    Returns
    -------
    PlanarLoadResult
        ``.scale`` s: the object starts to slide when the external wrench reaches s·wrench (the contacts hold
        any smaller multiple); ``.twist`` its motion then, normalised to wrench·twist = 1; ``.loads`` the
        contact loads that balance s·wrench.

    Notes
    -----
    s = min D(t) over twists with wrench·t = 1 (D the least-dissipation objective with fixed fingers): the
    external power balances the dissipation at onset, and the minimiser is the motion that needs the least
    load. It is the support function of the contacts' composite limit surface in the wrench's direction.

    Examples
    --------
    A force along −x at the second of two point fingers (its moment about (0, 0) is (0, 1) × (−1, 0) = 1)
    slides that finger's contact and pivots the object about the first (Ex. 6.2 at β = 0):

    >>> import numpy as np, pingrasp as pg
    >>> Disk = lambda radius: pg.limit_surface("cone", 1.0, radius)   # Coulomb disk |f| ≤ μ f_n, μ = 1
    >>> r = planar_applied_load([[0, 0], [0, 1]], [Disk(1.0), Disk(1.0)], [-1, 0, 1])
    >>> round(r.scale, 9), r.sliding.tolist()                                      # pivots about (0, 0)
    (1.0, [False, True])
    """
    p = _points(points)
    n = len(p)
    w = check_bounded_array(wrench, "wrench", (3,))
    if not np.any(w):
        raise InvalidGraspError("wrench must be a non-zero direction (f_x, f_y, m_z), got all zeros")
    sc = _scale(p, _check_surfaces(limit_surfaces, n), None)
    # the direction about the centroid, angular part divided by L; V makes the scaled row a unit vector
    mc = w[2] - (sc.centre[0] * w[1] - sc.centre[1] * w[0])
    ws = np.array([w[0], w[1], mc / sc.L])
    sc.V = 1.0 / float(np.linalg.norm(ws))
    sol = _ms.solve(_engine(sc, np.zeros((n, 3)), ws * sc.V))
    twist, loads = sc.twist_out(sol.t), sc.loads_out(sol.loads)
    scale = sol.force * sc.F * sc.V
    slip, sliding, gauges, diss, eq, gap = _report(sc, np.zeros((n, 3)), twist, loads, scale * w)
    status, message = _status(eq, gauges, gap, sol.unique, sol.method, "least load that slides the object")
    return PlanarLoadResult(scale=float(scale), twist=twist, loads=loads, sliding=sliding, slip=slip,
                            gauges=gauges, equilibrium_residual=eq, dissipation_gap=gap, unique=sol.unique,
                            length_scale=sc.L, status=status, message=message, method=sol.method)
