"""Checks of :func:`pingrasp.synthesize`'s complex and bound arguments: a clear error naming the argument.

The matrix arguments (target, weights) go through :mod:`pingrasp.validation` and the scalar ones through
:mod:`pingrasp.io.arguments`; these checks add what neither covers: complex input (numpy would silently drop the
imaginary part) and per-joint bounds of the wrong length.

Examples
--------
>>> check_bounds((0.0, [1.0, 2.0]), 2, 1e-3, ("a", "b"))
(array([0., 0.]), array([1., 2.]))
"""

from __future__ import annotations

import numpy as np

from ..errors import InfeasibleError, InvalidGraspError

__all__ = ["check_real", "check_bounds"]


def check_real(value, name: str):
    """``value`` itself if it holds no complex numbers, else :class:`InvalidGraspError` naming ``name``.

    Examples
    --------
    >>> check_real([[1.0, 2j]], "K_desired")
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: K_desired must be real-valued, got complex entries
    """
    try:
        complex_input = np.iscomplexobj(value)
    except (TypeError, ValueError):          # ragged or foreign input: the array check that follows says what
        return value
    if complex_input:
        raise InvalidGraspError(f"{name} must be real-valued, got complex entries")
    return value


def _bound(value, m: int, default: float, which: str, names) -> np.ndarray:
    value = default if value is None else check_real(value, "bounds")
    if isinstance(value, (str, bytes)):
        raise InvalidGraspError(f"bounds: the {which} bound must be a number or one number per joint, got {value!r}")
    try:
        arr = np.asarray(value, float)
    except (TypeError, ValueError):
        raise InvalidGraspError(f"bounds: the {which} bound must be a number or one number per joint, "
                                f"got {value!r:.80}") from None
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size != m):
        raise InvalidGraspError(f"bounds: the {which} bound must be a number or a vector of length {m} (one per "
                                f"joint of grasp.joint_names {list(names)}), got shape {arr.shape}")
    return np.broadcast_to(arr, (m,)).copy()


def check_bounds(bounds, m: int, eps: float, names) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) per joint from ``bounds`` = None or a (lo, hi) pair of numbers, per-joint vectors or None.

    Raises
    ------
    InvalidGraspError
        Not a pair, non-numeric, NaN, wrong length, or lo > hi.
    InfeasibleError
        An upper bound below the PD margin (λ_min(K_θ) ≤ min diag K_θ).
    """
    lo = np.zeros(m)
    hi = np.full(m, np.inf)
    if bounds is not None:
        if isinstance(bounds, (str, bytes)):
            raise InvalidGraspError("bounds must be a (lo, hi) pair of numbers or of per-joint arrays")
        try:
            b_lo, b_hi = bounds
        except (TypeError, ValueError):
            raise InvalidGraspError("bounds must be a (lo, hi) pair of numbers or of per-joint arrays") from None
        lo = _bound(b_lo, m, -np.inf, "lower", names)
        hi = _bound(b_hi, m, np.inf, "upper", names)
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
            raise InvalidGraspError("bounds contain NaN")
        bad = np.nonzero(lo > hi)[0]
        if bad.size:
            k = bad[0]
            raise InvalidGraspError(f"bounds: lower bound {lo[k]:.6g} exceeds upper bound {hi[k]:.6g} for joint "
                                    f"{names[k]!r}")
    bad = np.nonzero(hi < eps)[0]
    if bad.size:
        k = bad[0]
        raise InfeasibleError(f"the upper bound {hi[k]:.6g} on the servo stiffness of joint {names[k]!r} is below the "
                              f"positive-definiteness margin {eps:.6g} (λ_min(K_θ) ≤ min diag K_θ); raise the bound "
                              "or lower pd_margin")
    return lo, hi
