"""Checks of :func:`pingrasp.synthesize`'s scalar and bound arguments: a clear error naming the argument.

The matrix arguments (target, weights) go through :mod:`pingrasp.validation`; these checks add what it does not
cover: complex input (numpy would silently drop the imaginary part), numbers given as strings or None, and
per-joint bounds of the wrong length.

Examples
--------
>>> check_number(0.5, "time_limit", positive=True)
0.5
>>> check_number("abc", "pd_margin")
Traceback (most recent call last):
...
pingrasp.errors.InvalidGraspError: pd_margin must be a real number, got 'abc'
>>> check_bounds((0.0, [1.0, 2.0]), 2, 1e-3, ("a", "b"))
(array([0., 0.]), array([1., 2.]))
"""

from __future__ import annotations

import numbers

import numpy as np

from ..errors import InfeasibleError, InvalidGraspError
from ..io.arguments import check_number as _check_number

__all__ = ["check_real", "check_number", "check_count", "check_bounds"]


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


def check_number(value, name: str, positive: bool = False, non_negative: bool = False,
                 allow_inf: bool = False) -> float:
    """A real number (not a string, bool, None or complex), optionally > 0 or ≥ 0; NaN always refused.

    The checks are :func:`pingrasp.io.arguments.check_number`'s (one home for the rules, including the magnitude
    bound ±1e100 and integers too large for a float); this keeps synthesis's keyword spelling.

    Examples
    --------
    >>> check_number(None, "time_limit")
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: time_limit must be a real number, got None
    >>> check_number(-1, "regularization", non_negative=True)
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: regularization must be a non-negative number, got -1
    >>> check_number(10 ** 400, "regularization")
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: regularization must be a finite number, got an integer of 401 digits
    """
    return _check_number(value, name, positive=positive, nonnegative=non_negative, allow_inf=allow_inf)


def check_count(value, name: str) -> int:
    """A non-negative integer (an iteration count).

    Examples
    --------
    >>> check_count(3, "max_iter"), check_count(np.int64(0), "effort_rounds")
    (3, 0)
    """
    if not isinstance(value, numbers.Integral) or isinstance(value, (bool, np.bool_)) or value < 0:
        raise InvalidGraspError(f"{name} must be a non-negative integer, got {value!r:.80}")
    return int(value)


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
