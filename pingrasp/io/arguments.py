"""Checks of the scalar, flag, choice, name and path arguments of the public functions: a clear
:class:`~pingrasp.errors.InvalidGraspError` naming the argument, never a ``TypeError`` from deep inside.

:mod:`pingrasp.validation` checks arrays and matrices; these checks cover what it does not: numbers given as
strings, None, bools or complex values, integers too large for a float, counts that are not integers (or
would allocate gigabytes), flags that are not booleans (``"no"`` is true in Python), names that are not
strings, and output paths. Numbers are limited in magnitude to :data:`MAX_MAGNITUDE` and positive quantities
to at least :data:`MIN_POSITIVE` (their reciprocals must stay finite), the bounds grasp files use too.

Examples
--------
>>> check_number(0.5, "mu", positive=True)
0.5
>>> check_number("abc", "mu")
Traceback (most recent call last):
...
pingrasp.errors.InvalidGraspError: mu must be a real number, got 'abc'
>>> check_count(8.0, "facets")
Traceback (most recent call last):
...
pingrasp.errors.InvalidGraspError: facets must be an integer, got 8.0
"""

from __future__ import annotations

import numbers
import os
from pathlib import Path

import numpy as np

from ..errors import InvalidGraspError
from ..validation import check_array, check_positive_definite

__all__ = ["MAX_MAGNITUDE", "MIN_POSITIVE", "check_number", "check_optional_number", "check_count", "check_flag",
           "check_choice", "check_names", "check_output_path", "check_bounded_array", "is_bounded",
           "check_joint_stiffness", "check_type"]

#: Largest magnitude of any number pingrasp accepts (SI units: beyond it, the products a stiffness is made of
#: overflow to inf and come back as NaN).
MAX_MAGNITUDE = 1e100
#: Smallest value of a quantity that must be positive (1/x and 1/x² must stay finite).
MIN_POSITIVE = 1e-100


def check_number(value, name: str, *, positive: bool = False, nonnegative: bool = False, allow_inf: bool = False,
                 maximum: float | None = None, minimum: float | None = None) -> float:
    """A real number (not a string, bool, None, complex or array of more than one entry) as a float.

    ``positive``: > 0 (and at least :data:`MIN_POSITIVE`); ``nonnegative``: ≥ 0; ``allow_inf``: +inf passes
    (a "no limit" value); ``maximum``/``minimum``: inclusive bounds. NaN is always refused, and so is a
    magnitude above :data:`MAX_MAGNITUDE` (unless infinite and allowed).

    Examples
    --------
    >>> check_number(np.float32(2.5), "grip")
    2.5
    >>> check_number(10 ** 400, "grip")
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: grip must be a finite number, got an integer of 401 digits
    """
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "biuf":
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InvalidGraspError(f"{name} must be a real number, got {value!r:.80}")
    try:
        x = float(value)
    except OverflowError:
        raise InvalidGraspError(f"{name} must be a finite number, got an integer of {len(str(value))} digits") \
            from None
    if np.isnan(x) or (np.isinf(x) and not (allow_inf and x > 0)):
        raise InvalidGraspError(f"{name} must be a finite number, got {x!r}")
    if np.isfinite(x) and abs(x) > MAX_MAGNITUDE:
        raise InvalidGraspError(f"{name} = {x:g} is too large: numbers are limited to ±{MAX_MAGNITUDE:g} (SI units)")
    if positive and not (x > 0):
        raise InvalidGraspError(f"{name} must be a positive number, got {x:g}")
    if positive and x < MIN_POSITIVE:
        raise InvalidGraspError(f"{name} = {x:g} is too small: a positive quantity must be at least {MIN_POSITIVE:g}")
    if nonnegative and not (x >= 0):
        raise InvalidGraspError(f"{name} must be a non-negative number, got {x:g}")
    if maximum is not None and x > maximum:
        raise InvalidGraspError(f"{name} must be at most {maximum:g}, got {x:g}")
    if minimum is not None and x < minimum:
        raise InvalidGraspError(f"{name} must be at least {minimum:g}, got {x:g}")
    return x


def check_optional_number(value, name: str, **kwargs) -> float | None:
    """None (the default meaning of the argument) or :func:`check_number`."""
    return None if value is None else check_number(value, name, **kwargs)


def check_count(value, name: str, *, minimum: int = 0, maximum: int | None = None) -> int:
    """An integer (``int`` or a numpy integer, not a float or bool) within ``[minimum, maximum]``.

    ``maximum`` bounds what the count allocates (samples, facets, grid points): a count of 1e9 would otherwise
    ask for gigabytes before anything fails.

    Examples
    --------
    >>> check_count(np.int64(3), "steps", minimum=1)
    3
    >>> check_count(10 ** 9, "samples", maximum=100_000)
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: samples must be at most 100000, got 1000000000
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise InvalidGraspError(f"{name} must be an integer, got {value!r:.80}")
    n = int(value)
    if n < minimum:
        raise InvalidGraspError(f"{name} must be at least {minimum}, got {n}")
    if maximum is not None and n > maximum:
        raise InvalidGraspError(f"{name} must be at most {maximum}, got {str(n)[:40]}")
    return n


def check_flag(value, name: str) -> bool:
    """True or False (a Python or numpy bool): ``bool("no")`` is true, so strings and numbers are refused.

    Examples
    --------
    >>> check_flag("no", "geometric")
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: geometric must be True or False, got 'no'
    """
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidGraspError(f"{name} must be True or False, got {value!r:.80}")
    return bool(value)


def check_choice(value, name: str, choices) -> str:
    """One of ``choices`` (strings), with the list in the message."""
    if not isinstance(value, str) or value not in choices:
        raise InvalidGraspError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r:.80}")
    return value


def check_names(value, name: str, *, allow_empty: bool = False) -> tuple:
    """A sequence of strings (a single string is refused: it would be read one character at a time)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)) or np.ndim(value) != 1 \
            and not (isinstance(value, (list, tuple)) and not value):
        raise InvalidGraspError(f"{name} must be a list of names (strings), got {value!r:.80}")
    names = tuple(value)
    for item in names:
        if not isinstance(item, str):
            raise InvalidGraspError(f"{name} must be a list of names (strings), got the entry {item!r:.80}")
    if not names and not allow_empty:
        raise InvalidGraspError(f"{name} must name at least one entry")
    return names


def check_output_path(value, name: str) -> Path:
    """An output path (str or path-like) whose folder exists and is writable; checked before any computation,
    so that a bad path fails at once and not after the work."""
    if isinstance(value, bytes):
        value = os.fsdecode(value)
    if not isinstance(value, (str, os.PathLike)) or not os.fspath(value) or "\0" in os.fspath(value):
        raise InvalidGraspError(f"{name} must be a file path (str or path-like), got {value!r:.80}")
    path = Path(value)
    try:
        if path.is_dir():
            raise InvalidGraspError(f"{name}: {path} is a folder; give a file name")
        parent = path.resolve().parent
        exists = parent.is_dir()
        writable = exists and os.access(parent, os.W_OK)
    except (OSError, RuntimeError) as exc:
        raise InvalidGraspError(f"{name}: cannot write {str(path)[:200]} ({exc.__class__.__name__})") from None
    if not exists:
        raise InvalidGraspError(f"{name}: cannot write {path}: its folder does not exist")
    if not writable:
        raise InvalidGraspError(f"{name}: cannot write {path}: its folder {parent} is not writable")
    return path


def check_bounded_array(value, name: str, shape: tuple | None = None) -> np.ndarray:
    """:func:`pingrasp.validation.check_array` (finite, real, shaped) plus the magnitude bound
    :data:`MAX_MAGNITUDE`."""
    arr = check_array(value, name, shape)
    if arr.size and np.abs(arr).max() > MAX_MAGNITUDE:
        raise InvalidGraspError(f"{name} has entries up to {np.abs(arr).max():.3g}; numbers are limited to "
                                f"±{MAX_MAGNITUDE:g} (SI units)")
    return arr


def is_bounded(arr: np.ndarray) -> bool:
    """Every entry finite and within ±MAX_MAGNITUDE, in one pass (NaN compares false): the bulk test of the fast
    paths, which word their errors through :func:`check_bounded_array` when it fails."""
    return bool((np.abs(arr) <= MAX_MAGNITUDE).all())


def check_joint_stiffness(value, names) -> np.ndarray:
    """A symmetric positive definite K_θ over the joints ``names``, given as an m×m matrix or its m diagonal
    entries (a bounded copy).

    Examples
    --------
    >>> check_joint_stiffness([10, 5.65], ("j1", "j2")).tolist()
    [[10.0, 0.0], [0.0, 5.65]]
    """
    m = len(names)
    K = check_bounded_array(value, "joint_stiffness")
    if K.shape == (m,):
        K = np.diag(K)
    if K.shape != (m, m):
        raise InvalidGraspError(f"joint_stiffness must be {m}x{m} (or its {m} diagonal entries) over {list(names)}, "
                                f"got shape {K.shape}")
    return check_positive_definite(K, "joint_stiffness")


def check_type(value, name: str, cls, what: str):
    """``value`` if it is an instance of ``cls``, else an error saying ``what`` is expected."""
    if not isinstance(value, cls):
        raise InvalidGraspError(f"{name} must be {what}, got {type(value).__name__}")
    return value
