"""Largest loads along directions before the first slip or separation, and critical configurations (§4.4, §4.6).

Under the load t·d the contact forces are f₀ + t δf(d) (eq. 4.5 is linear in the load) and each limit
surface scales with its normal force at fixed μ and λ, so a contact stays inside its surface while

    ν(ℓ₀ + t ℓ₁) ≤ μ (f_n + t δf_n),      ℓ₁, δf_n: the friction load and normal force change per unit t,

a one-dimensional convex condition with a closed-form limit per model (:func:`pingrasp.friction.norms.ray_limit`:
the root of a quadratic for the cone and the ellipse, two of them for the linearized model, a quadratic and
two linear conditions for the decoupled one). The grasp's limit along d is the smallest over its contacts;
:func:`safe_region` evaluates it for many directions in one vectorised pass (the data of the thesis's
Fig. 4.9), and :func:`critical_configurations` finds the directions of a load plane where two or more contacts
reach their limits together (eq. 4.26: α_i = α_j = 1).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..io.arguments import MIN_POSITIVE, check_count, check_number
from ..errors import InvalidGraspError
from ..results import Result
from ..validation import check_array
from .norms import ray_limit
from .slip import check_loads, friction_parameters, grasp_setup

__all__ = ["LoadLimit", "max_load", "safe_region", "CriticalConfigurations", "critical_configurations",
           "contact_limits", "load_plane", "limits_along", "check_nonzero", "MAX_SAMPLES"]

#: Most sample angles of :func:`critical_configurations` (each is a full limit evaluation of every contact).
MAX_SAMPLES = 1_000_000


def contact_limits(grasp, directions, model: str = "linearized", *, mu=None, m_max=None):
    """Per-contact limits along each direction: ``(t, separation)``, both (N, n_c), for an (N, d) array.

    ``t[k, i]`` is the largest load factor along ``directions[k]`` at which contact i is still inside its
    surface and pressing (inf: never limited), ``separation[k, i]`` whether that limit is f_n → 0.
    """
    setup = grasp_setup(grasp)
    D, _ = check_loads(setup, directions, "directions")
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    return limits_along(setup, fr, D)


def limits_along(setup, fr, D):
    """Per-contact ray limits (t, separation), (N, n_c), for a grasp setup, friction data and (N, d) directions."""
    n_c = len(setup.kinds)
    scale = np.abs(D).max(axis=1, keepdims=True)               # rows of order 1: tiny rows lost digits (1e-200)
    scale[scale == 0] = 1.0
    d4 = ((D / scale) @ setup.T4.T).reshape(D.shape[0], 4, n_c)   # f_l, f_m, m_n, f_n per unit load
    load1 = np.stack([d4[:, 0], d4[:, 1], d4[:, 2]], -1)
    t, sep = ray_limit(fr.model, setup.f4[:3].T, load1, setup.f4[3], d4[:, 3], fr.mu, fr.a)
    return t / scale, sep


@dataclasses.dataclass(frozen=True, eq=False)
class LoadLimit(Result):
    """Result of :func:`max_load` (scalars) and :func:`safe_region` (arrays over the N directions).

    Attributes
    ----------
    model : str
    contacts : tuple of str
        Contact labels, in grasp order.
    direction : ndarray (d,) or (N, d)
        The directions as given (not normalised).
    magnitude : float or ndarray (N,)
        Largest t ≥ 0 with every contact inside its surface and pressing under t·direction (inf: none limits it;
        0: a contact is already outside its surface or not pressing).
    contact : int or None, or ndarray (N,) of int
        The contact that limits it (first to slip or separate); None (arrays: −1) when mode is "none".
    mode : str or ndarray (N,) of str
        "slip", "separation" or "none".
    contact_magnitudes : ndarray (n_c,) or (N, n_c)
        Each contact's own limit along the direction.
    """

    model: str
    contacts: tuple
    direction: np.ndarray
    magnitude: object
    contact: object
    mode: object
    contact_magnitudes: np.ndarray

    @property
    def limit_load(self) -> np.ndarray:
        """magnitude × direction (inf entries where nothing limits the load)."""
        m = np.asarray(self.magnitude, dtype=float)
        with np.errstate(invalid="ignore"):
            return np.where(np.isfinite(m)[..., None], m[..., None] * self.direction, np.inf)


def _summarise(t, sep):
    mag = t.min(axis=1)
    contact = np.argmin(t, axis=1)
    limited = np.isfinite(mag)
    is_sep = sep[np.arange(t.shape[0]), contact]
    mode = np.where(~limited, "none", np.where(is_sep, "separation", "slip"))
    return mag, np.where(limited, contact, -1), mode


def safe_region(grasp, directions, model: str = "linearized", *, mu=None, m_max=None) -> LoadLimit:
    """:func:`max_load` over an (N, d) array of directions in one vectorised evaluation (Fig. 4.9's data).

    Examples
    --------
    Example 4.3 under forces in the x–y plane of the block:

    >>> import numpy as np, pingrasp as pg
    >>> from pingrasp.friction.examples import example_4_3
    >>> th = np.radians([0, 90, 180, 270])
    >>> D = np.zeros((4, 6)); D[:, 0], D[:, 1] = np.cos(th), np.sin(th)
    >>> r = pg.safe_region(example_4_3(), D, mu=0.7, m_max=1.4 / 3)
    >>> r.magnitude.round(4).tolist(), r.contact.tolist(), r.mode.tolist()
    ([1.1429, 2.8235, 1.1429, 2.6667], [0, 0, 1, 1], ['slip', 'slip', 'slip', 'slip'])
    """
    setup = grasp_setup(grasp)
    D, single = check_loads(setup, directions, "directions")
    if D.ndim != 2 or single:
        raise InvalidGraspError(f"directions must be an (N, {setup.d}) array; use max_load for one direction")
    check_nonzero(D, "directions")
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    t, sep = limits_along(setup, fr, D)
    mag, contact, mode = _summarise(t, sep)
    return LoadLimit(model, setup.labels, D, mag, contact, mode, t)


def max_load(grasp, direction, model: str = "linearized", *, mu=None, m_max=None) -> LoadLimit:
    """The largest load t·direction before the first contact slips or separates (SPEC §6).

    Parameters
    ----------
    grasp : Grasp
    direction : (d,) array_like
        Load direction on the object (B coordinates, about B's origin); t is in its units (not normalised).
    model, mu, m_max
        As for :func:`~pingrasp.slip_analysis`.

    Examples
    --------
    Example 4.1 (three point fingers on a ball, μ = 1, K_p = diag(1, 1, 1), f = 1): finger 1 slips at
    df = 3f(k22 + k33)/(k22 + 3k33) = 1.5 (the slip criterion below eq. 4.10).

    >>> import pingrasp as pg
    >>> from pingrasp.friction.examples import example_4_1
    >>> r = pg.max_load(example_4_1(), [-1, -1, 0, 0, 0, 0], mu=1.0)
    >>> round(float(r.magnitude), 12), r.contact, r.mode
    (1.5, 0, 'slip')
    """
    setup = grasp_setup(grasp)
    D, single = check_loads(setup, direction, "direction")
    if not single:
        raise InvalidGraspError(f"direction must be one wrench of {setup.d} components; use safe_region for many")
    check_nonzero(D, "direction")
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    t, sep = limits_along(setup, fr, D)
    mag, contact, mode = _summarise(t, sep)
    c = int(contact[0])
    return LoadLimit(model, setup.labels, D[0].copy(), float(mag[0]), None if c < 0 else c, str(mode[0]), t[0])


def check_nonzero(D, name):
    """Refuse zero rows of a direction array (a load direction must be non-zero)."""
    zero = np.nonzero(~np.any(D != 0, axis=1))[0]
    if zero.size:
        where = name if D.shape[0] == 1 else f"{name}[{int(zero[0])}]"
        raise InvalidGraspError(f"{where} is the zero wrench; a load direction must be non-zero")
    tiny = np.nonzero(np.abs(D).max(axis=1) < MIN_POSITIVE)[0]
    if tiny.size:   # the limit t along it would be above 1e100 (t is in the direction's units)
        where = name if D.shape[0] == 1 else f"{name}[{int(tiny[0])}]"
        raise InvalidGraspError(f"{where} has no entry above {MIN_POSITIVE:g} in magnitude; give a direction of a "
                                "sensible scale (it is not normalised: the limit t is in its units)")


# ---------------------------------------------------------------------------------------------
# critical configurations (eq. 4.26)
# ---------------------------------------------------------------------------------------------

_AXIS_NAMES = {6: ("fx", "fy", "fz", "mx", "my", "mz"), 3: ("fx", "fy", "mz")}


def load_plane(plane, d: int) -> np.ndarray:
    """An orthonormal (2, d) basis of a load plane from two vectors or two axis names ("fx", …, "mz")."""
    names = _AXIS_NAMES[d]
    if isinstance(plane, str):
        plane = plane.replace(",", " ").split()
    rows = []
    try:
        items = list(plane)
    except TypeError:
        raise InvalidGraspError(f"plane must be two load axes ({', '.join(names)}) or two {d}-vectors, got {plane!r}") from None
    if len(items) != 2:
        raise InvalidGraspError(f"plane must be two load axes ({', '.join(names)}) or two {d}-vectors, got {plane!r}")
    for k, item in enumerate(items):
        if isinstance(item, str):
            if item not in names:
                raise InvalidGraspError(f"plane axis {item!r} is not one of {', '.join(names)}")
            rows.append(np.eye(d)[names.index(item)])
        else:
            rows.append(check_array(item, f"plane[{k}]", (d,)))
    E = np.array(rows)
    e1 = E[0] / max(np.linalg.norm(E[0]), 1e-300)
    e2 = E[1] - (E[1] @ e1) * e1
    if np.linalg.norm(E[0]) == 0 or np.linalg.norm(e2) <= 1e-12 * max(np.linalg.norm(E[1]), 1e-300):
        raise InvalidGraspError("the two plane vectors must be non-zero and not parallel")
    return np.array([e1, e2 / np.linalg.norm(e2)])


@dataclasses.dataclass(frozen=True, eq=False)
class CriticalConfigurations(Result):
    """Result of :func:`critical_configurations`.

    Attributes
    ----------
    plane : ndarray (2, d)
        Orthonormal basis (e₁, e₂) of the load plane; the direction at angle θ is cos θ e₁ + sin θ e₂.
    angles : ndarray (k,)
        Angles (rad, in [0, 2π)) where the first contact to reach its limit changes: two or more contacts reach
        their limits together (eq. 4.26), the thesis's critical angles.
    directions : ndarray (k, d)
    magnitudes : ndarray (k,)
        The load magnitude at which they do.
    contacts : tuple of tuple of int
        The contacts at their limits together at each angle.
    ties : tuple of (float, float, tuple of int)
        Angle intervals (start, end) over which two or more contacts share the limit throughout (symmetry).
    grid_angles, grid_magnitudes, grid_contact : ndarray (n,)
        The sampled safe region in the plane (polar plot data): limit magnitude and limiting contact (−1: none).
    """

    model: str
    contacts_labels: tuple
    plane: np.ndarray
    angles: np.ndarray
    directions: np.ndarray
    magnitudes: np.ndarray
    contacts: tuple
    ties: tuple
    grid_angles: np.ndarray
    grid_magnitudes: np.ndarray
    grid_contact: np.ndarray


def critical_configurations(grasp, plane=("fx", "fy"), model: str = "linearized", *, samples: int = 720,
                            rtol: float = 1e-6, mu=None, m_max=None) -> CriticalConfigurations:
    """Load directions in a plane where two or more contacts reach their limits together (thesis eq. 4.26).

    The per-contact limits are sampled at ``samples`` angles; wherever the limiting contact changes between two
    samples the crossing t_a(θ) = t_b(θ) is refined by bisection (to ~1e-12 rad). ``rtol``: contacts whose
    limits are within this relative distance of the smallest count as reaching it together.

    Examples
    --------
    Example 4.1 in the x–y plane: finger 1 slips first under forces with a −x component, fingers 2 and 3
    (together, by symmetry) under forces with a +x component; at ±y all three reach their limits together (§4.6):

    >>> import numpy as np, pingrasp as pg
    >>> from pingrasp.friction.examples import example_4_1
    >>> c = pg.critical_configurations(example_4_1(), ("fx", "fy"), model="cone", mu=1.0)
    >>> np.degrees(c.angles).round(6).tolist(), [list(s) for s in c.contacts]
    ([90.0, 270.0], [[0, 1, 2], [0, 1, 2]])
    """
    setup = grasp_setup(grasp)
    E = load_plane(plane, setup.d)
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    samples = check_count(samples, "samples", minimum=8, maximum=MAX_SAMPLES)
    rtol = check_number(rtol, "rtol", nonnegative=True, maximum=1.0)
    th = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)

    def limits(angles):
        D = np.cos(angles)[:, None] * E[0] + np.sin(angles)[:, None] * E[1]
        check_loads(setup, D, "plane directions")
        return limits_along(setup, fr, D)[0]

    t = limits(th)
    env = t.min(axis=1)
    first = np.where(np.isfinite(env), np.argmin(t, axis=1), -1)
    tied = np.isfinite(env)[:, None] & (t <= env[:, None] * (1 + rtol))
    # crossings: the limiting contact changes between sample k and k+1 (cyclically)
    nxt = np.roll(np.arange(samples), -1)
    # (a pair tied at both samples shares the limit there: a persistent tie, not a crossing)
    change = (first >= 0) & (first[nxt] >= 0) & (first != first[nxt]) \
        & ~(tied[np.arange(samples), first[nxt]] & tied[nxt, np.maximum(first, 0)])
    k = np.nonzero(change)[0]
    a_idx, b_idx = first[k], first[nxt[k]]
    lo, hi = th[k], np.where(nxt[k] == 0, 2 * np.pi, th[nxt[k]])
    for _ in range(60):     # bisection on t_a − t_b (negative at lo, positive at hi), all crossings at once
        mid = 0.5 * (lo + hi)
        tm = limits(mid) if mid.size else np.zeros((0, len(setup.kinds)))
        g = tm[np.arange(mid.size), a_idx] - tm[np.arange(mid.size), b_idx]
        left = ~(g > 0)
        lo, hi = np.where(left, mid, lo), np.where(left, hi, mid)
    ang = np.mod(0.5 * (lo + hi), 2 * np.pi)
    if ang.size:    # a crossing exactly at a sample can be bracketed from both sides
        ang = np.sort(ang)
        keep = np.r_[True, np.diff(ang) > 1e-9] & ~((ang > 2 * np.pi - 1e-9) & (ang[0] < 1e-9) & (ang.size > 1))
        ang = ang[keep]
    tc = limits(ang) if ang.size else np.zeros((0, len(setup.kinds)))
    mags = tc.min(axis=1) if ang.size else np.zeros(0)
    groups = tuple(tuple(int(i) for i in np.nonzero(row <= m * (1 + 1e-6 + rtol))[0]) for row, m in zip(tc, mags))
    order = np.argsort(ang)
    ties = _tie_intervals(th, tied)
    return CriticalConfigurations(model, setup.labels, E, ang[order],
                                  np.cos(ang[order])[:, None] * E[0] + np.sin(ang[order])[:, None] * E[1],
                                  mags[order], tuple(groups[i] for i in order), ties, th, env, first)


def _tie_intervals(th, tied) -> tuple:
    """Maximal runs of samples with the same set of two or more contacts sharing the limit."""
    out = []
    n = len(th)
    keys = [tuple(np.nonzero(row)[0]) for row in tied]
    k = 0
    while k < n:
        key = keys[k]
        j = k
        while j + 1 < n and keys[j + 1] == key:
            j += 1
        if len(key) >= 2 and j > k:
            out.append((float(th[k]), float(th[j]), tuple(int(i) for i in key)))
        k = j + 1
    if len(out) >= 2 and out[0][0] == th[0] and out[-1][1] == th[-1] and out[0][2] == out[-1][2]:
        out[0] = (out[-1][0], out[0][1] + 2 * np.pi, out[0][2])      # a run through θ = 0
        out.pop()
    return tuple(out)
