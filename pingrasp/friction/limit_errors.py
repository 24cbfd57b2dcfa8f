"""How far the thesis's approximate limit surfaces are from the exact one (thesis §4.2.2, Fig. 4.3).

The thesis approximates the section of an axisymmetric contact's limit surface by the ellipse through the
points of maximum force (μ f_n, 0) and maximum moment (0, m_max) (eq. 4.3), or conservatively by the straight
line between them (eq. 4.4), and quotes ~5 % (up to 15 %) against experiments. :func:`model_error` measures
the same against the exact Coulomb surface of a pressure distribution:

* **radial error** along each load ray: ``r_approx/r_exact − 1 = gauge_exact/gauge_approx − 1`` (positive
  where the approximation lies outside the exact surface: it over-estimates what the contact can hold);
* **normal error**: the angle between the exact outward normal (the slip twist, eqs. 5.8–5.14) and the
  nearest normal of the approximation at the same ray (its normal cone at kinks), measured in the
  normalised twist coordinates η = (v_l, v_m, λ ω_n), where the thesis's ellipse is a sphere.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..io.arguments import check_count
from ..errors import InvalidGraspError
from ..results import Result
from .limit_surface import LimitSurface, limit_surface

__all__ = ["ModelError", "model_error", "fitted_ellipse"]


@dataclasses.dataclass(frozen=True, eq=False)
class ModelError(Result):
    """Radial and normal-direction errors of an approximate limit surface against a reference one.

    Attributes
    ----------
    model, reference : the two models' names (the reference's pressure in brackets).
    directions : (n, 3) unit load directions in normalised coordinates (f′, m′) of the reference.
    angle : (n,) their load angles atan2(m′, |f′|) (radians).
    radial_error : (n,) r_approx/r_exact − 1 along each direction.
    normal_error : (n,) radians between the reference's normal and the approximation's nearest normal.
    max_outside, max_inside : the largest radial error outward (≥ 0) and inward (≤ 0);
    angle_outside, angle_inside : the load angles where they occur.
    max_normal_error, angle_normal : the largest normal error (radians) and where.
    """

    model: str
    reference: str
    directions: np.ndarray
    angle: np.ndarray
    radial_error: np.ndarray
    normal_error: np.ndarray
    max_outside: float
    angle_outside: float
    max_inside: float
    angle_inside: float
    max_normal_error: float
    angle_normal: float


def fitted_ellipse(surface: LimitSurface) -> LimitSurface:
    """The thesis's ellipse (eq. 4.3) through ``surface``'s points (μ f_n, 0) and (0, m_max).

    Examples
    --------
    >>> import pingrasp as pg
    >>> ex = pg.limit_surface("exact", mu=0.5, f_n=2.0, radius=0.01, pressure="uniform")
    >>> ell = fitted_ellipse(ex)
    >>> ell.model, round(ell.m_max / (0.5 * 2.0 * 0.01), 12)
    ('ellipse', 0.666666666667)
    """
    _check_soft(surface, "surface")
    return limit_surface("ellipse", surface.mu, surface.f_n, m_max=surface.m_max)


def _check_soft(surface, name):
    if not isinstance(surface, LimitSurface):
        raise InvalidGraspError(f"{name} must be a LimitSurface from pg.limit_surface, got {type(surface).__name__}")
    if surface.model == "cone":
        raise InvalidGraspError(f"{name} is a point-contact 'cone' (no torsion limit): compare soft models")


def _directions(reference: LimitSurface, n: int) -> np.ndarray:
    if reference.pressure != "samples":           # axisymmetric: one meridian, m′ ≥ 0 (the rest by symmetry)
        th = np.linspace(0.0, 0.5 * np.pi, n)
        return np.stack([np.cos(th), np.zeros(n), np.sin(th)], axis=-1)
    i = np.arange(n) + 0.5                         # sampled: a Fibonacci sphere of directions
    z = 1.0 - 2.0 * i / n
    t = np.pi * (1.0 + 5.0 ** 0.5) * i
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(t), r * np.sin(t), z], axis=-1)


def model_error(approx: LimitSurface, reference: LimitSurface, n: int = 181) -> ModelError:
    """Radial and normal errors of ``approx`` against ``reference`` (usually an "exact" surface) over ``n``
    load directions: the reference's meridian quarter plane (axisymmetric references) or a sphere of
    directions (sampled pressures). Both surfaces should share μ f_n and m_max (e.g. ``fitted_ellipse`` or
    ``pg.limit_surface("linearized", ref.mu, ref.f_n, m_max=ref.m_max)``); the comparison is in the
    reference's normalised coordinates.

    Examples
    --------
    >>> import pingrasp as pg
    >>> ex = pg.limit_surface("exact", mu=0.5, f_n=2.0, radius=0.01, pressure="uniform")
    >>> err = model_error(fitted_ellipse(ex), ex, n=91)
    >>> round(err.max_outside, 4), round(err.max_inside, 4)
    (0.0704, 0.0)
    """
    _check_soft(approx, "approx")
    _check_soft(reference, "reference")
    n = check_count(n, "n", minimum=2, maximum=100_000)   # the number of load directions
    x = _directions(reference, n)
    scale = np.array([reference.f_max, reference.f_max, reference.m_max])
    load = x * scale
    g_ref, g_app = reference.gauge(load), approx.gauge(load)
    radial = g_ref / g_app - 1.0
    # normals in the reference's normalised twist coordinates
    to_eta = np.array([1.0, 1.0, reference.lam])
    xi = reference.twist(load)
    eta_ref = xi * to_eta
    eta_app = approx.project_twist(load, xi) * to_eta
    cross = np.linalg.norm(np.cross(eta_ref, eta_app), axis=-1)
    dot = np.sum(eta_ref * eta_app, axis=-1)
    normal = np.where(np.any(eta_app != 0, axis=-1), np.arctan2(cross, dot), 0.5 * np.pi)
    angle = np.arctan2(x[:, 2], np.hypot(x[:, 0], x[:, 1]))
    i_out, i_in, i_n = int(np.argmax(radial)), int(np.argmin(radial)), int(np.argmax(normal))
    ref_name = reference.model + (f" ({reference.pressure})" if reference.pressure else "")
    return ModelError(approx.model, ref_name, x, angle, radial, normal,
                      max(float(radial[i_out]), 0.0), float(angle[i_out]),
                      min(float(radial[i_in]), 0.0), float(angle[i_in]),
                      float(normal[i_n]), float(angle[i_n]))
