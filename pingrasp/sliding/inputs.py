"""Input checking of the sliding functions (clear ``InvalidGraspError`` messages naming the argument).

Examples
--------
>>> positive(2, "f_n")
2.0
>>> positive(-1.0, "f_n")
Traceback (most recent call last):
...
pingrasp.errors.InvalidGraspError: f_n must be a positive number, got -1
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np

from ..errors import GraspWarning, InvalidGraspError
from ..io.arguments import check_bounded_array, check_number
from ..validation import check_positive_definite, check_vector
from .surfaces import Circle, Ellipse, Linearized, UnitSurface, wrap_limit_surface

__all__ = ["check_slide_inputs", "check_model", "positive", "soft_surface"]


# --------------------------------------------------------------------------------------------

def positive(value, name: str) -> float:
    """A positive finite number: a number, a 0-d array, or a string that reads as one (YAML 1.1 reads ``7e-3``
    as a string); bools, None and arrays are refused."""
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise InvalidGraspError(f"{name} must be a positive number, got {value!r:.60}") from None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)) or np.ndim(value):
        raise InvalidGraspError(f"{name} must be a positive number, got {value!r:.60}")
    return check_number(value, name, positive=True)


def check_slide_inputs(stiffness, reference, f_n, mu, mu_k, m_max, model, start):
    K = check_positive_definite(stiffness, "stiffness")
    k = K.shape[0]
    if k not in (2, 3):
        raise InvalidGraspError(f"stiffness must be 2x2 (point finger: x, y) or 3x3 (soft finger: x, y, phi), "
                                f"got {k}x{k}")
    ref = check_bounded_array(reference, "reference")
    if ref.ndim != 2 or ref.shape[0] < 1:
        raise InvalidGraspError(f"reference must be an (N, {k}) array of samples of r_e, got shape {ref.shape}")
    if ref.shape[1] != k:
        raise InvalidGraspError(f"reference has {ref.shape[1]} columns but stiffness is {k}x{k}: both must be "
                                f"2 (point finger) or 3 (soft finger)")
    N = ref.shape[0]
    if np.ndim(f_n) == 0:
        fn = np.full(N, positive(f_n, "f_n"))
    else:
        fn = check_bounded_array(f_n, "f_n", (N,))
        if (fn <= 0).any():
            i = int(np.argmax(fn <= 0))
            raise InvalidGraspError(f"f_n must be positive (pressing) at every sample; f_n[{i}] = {fn[i]:.6g}")
    mus = positive(mu, "mu")
    muk = mus if mu_k is None else positive(mu_k, "mu_k")
    if muk > mus * (1 + 1e-12):
        raise InvalidGraspError(f"mu_k (kinetic, {muk:g}) must not exceed mu (static, {mus:g})")
    muk = min(muk, mus)
    _check_resolution(K, ref, muk * float(fn.min()))
    r0 = ref[0].copy() if start is None else check_vector(start, "start", k)
    check_model(model)
    if k == 2:
        if m_max is not None:
            warnings.warn("m_max is ignored for a point finger (k = 2: Coulomb circle)", GraspWarning,
                          stacklevel=3)
        return K, ref, fn, mus, muk, None, Circle(), r0
    from ..friction import LimitSurface
    if isinstance(model, LimitSurface):
        if m_max is not None:
            raise InvalidGraspError("give either m_max or a limit-surface object as model, not both (the object "
                                    "carries its own lambda = m_max/(mu f_n))")
        return K, ref, fn, mus, muk, float(model.lam), _surface_of(model), r0
    if m_max is None:
        raise InvalidGraspError("m_max is required for a soft finger (k = 3: x, y, phi); it sets the torsion "
                                "limit lambda = m_max/(mu f_n) of the limit surface")
    lam = positive(m_max, "m_max") / (mus * fn[0])
    return K, ref, fn, mus, muk, lam, soft_surface(model, lam, mus, fn[0]), r0


def _check_resolution(K: np.ndarray, ref: np.ndarray, kinetic_load: float) -> None:
    """The spring's deflection at the kinetic limit, μ_k f_n / λ_max(K), must be resolvable against the size of
    the path: the contact's position is r = r_e − K⁻¹ l (eq. 5.21), and a deflection below about 1e-10 of |r_e|
    is lost to rounding (K = 1e18 N/m on a 40 mm path gave l = 0 and then 0/0 = NaN)."""
    size = float(np.abs(ref[:, :2]).max())
    deflection = kinetic_load / float(np.linalg.eigvalsh(K)[-1])
    if size > 0 and deflection < 1e-10 * size:
        raise InvalidGraspError(
            f"stiffness too high for this path: the spring deflects only {deflection:.3g} m at the kinetic friction "
            f"limit, below 1e-10 of the path's size ({size:.3g} m), so the contact force cannot be resolved from "
            f"r_e - r; the finger is rigid here (the contact follows r_e): use a stiffness below "
            f"{kinetic_load / (1e-10 * size):.3g}")


_MODELS = ("ellipse", "linearized", "exact")


def check_model(model) -> None:
    """A soft-finger model name or a limit-surface object (checked for point fingers too, which ignore it: a
    misspelt model should not pass unnoticed)."""
    from ..friction import LimitSurface
    if isinstance(model, LimitSurface) or (isinstance(model, str) and model in _MODELS):
        return
    raise InvalidGraspError(f"model must be one of {', '.join(map(repr, _MODELS))} or a pg.limit_surface object, "
                            f"got {model!r:.60}")


def soft_surface(model, lam: float, mu: float, fn0: float) -> UnitSurface:
    if model == "ellipse":
        return Ellipse(lam)
    if model == "linearized":
        return Linearized(lam)
    if model == "exact":        # uniform pressure on the disk whose first polar moment is m_max: a = 3λ/2
        from ..friction import limit_surface
        return _surface_of(limit_surface("exact", mu, fn0, radius=1.5 * lam, pressure="uniform"))
    raise InvalidGraspError(f"model must be one of {', '.join(map(repr, _MODELS))} or a pg.limit_surface "
                            f"object for a soft finger, got {model!r}")


def _surface_of(ls) -> UnitSurface:
    if ls.model == "ellipse":
        return Ellipse(ls.lam)
    if ls.model == "linearized":
        return Linearized(ls.lam)
    if ls.model == "exact":
        if getattr(ls, "points", None) is None:              # axisymmetric pressure: tabulate its meridian
            from .surfaces import Meridian
            return Meridian(ls)
        return wrap_limit_surface(ls, ls.mu, ls.f_n)
    raise InvalidGraspError(f"a soft finger slides on an 'ellipse', 'linearized' or 'exact' limit surface; "
                            f"model {ls.model!r} is not supported by slide")
