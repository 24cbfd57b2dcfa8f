"""Input validators that raise :class:`~pingrasp.errors.InvalidGraspError` with precise messages.

Modelled on pytransform3d's ``check_*`` functions: each returns a clean float array
or raises naming the argument and what is wrong with it.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .errors import InvalidGraspError

__all__ = [
    "certified_cholesky",
    "check_array",
    "check_vector",
    "finite_vector",
    "check_symmetric",
    "check_positive_definite",
    "check_positive_semidefinite",
    "symmetric_eigenvalues",
    "positive_definite_factor",
]


def check_array(value, name: str, shape: tuple | None = None) -> np.ndarray:
    """Return ``value`` as a finite float array (a copy), checking its shape (``None`` entries match any size).

    Examples
    --------
    >>> check_array([[1, 2]], "J", (None, 2)).shape
    (1, 2)
    >>> check_array([1, float("nan")], "force")
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: force contains NaN or infinite entries
    >>> check_array(np.array([1 + 2j]), "force")
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: force must be real, got a complex array
    """
    if type(value) is np.ndarray and value.dtype == np.float64:   # the common case: one copy, one sum
        arr = value.copy()
    else:
        if value is None or isinstance(value, (str, bytes)):
            raise InvalidGraspError(f"{name} must be numeric, got {value!r:.80}")
        if isinstance(value, np.ndarray) and value.dtype.kind not in "biuf":
            kind = "complex" if value.dtype.kind == "c" else f"{value.dtype}"
            raise InvalidGraspError(f"{name} must be real, got a {kind} array")
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError, OverflowError) as exc:
            raise InvalidGraspError(f"{name} must be numeric, got {value!r:.80} ({exc})") from None
    if shape is not None:
        if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
            want = "x".join("n" if s is None else str(s) for s in shape)
            raise InvalidGraspError(f"{name} must have shape {want}, got shape {'x'.join(map(str, arr.shape)) or 'scalar'}")
    if _count_nonzero(np.isfinite(arr)) != arr.size:
        raise InvalidGraspError(f"{name} contains NaN or infinite entries")
    return arr


def check_vector(value, name: str, size: int | tuple[int, ...]) -> np.ndarray:
    """Return ``value`` as a finite 1-D float array of one of the allowed sizes."""
    sizes = (size,) if isinstance(size, int) else tuple(size)
    arr = check_array(value, name)
    if arr.ndim != 1 or arr.size not in sizes:
        raise InvalidGraspError(
            f"{name} must be a vector of length {' or '.join(map(str, sizes))}, got shape {arr.shape}")
    return arr


def finite_vector(value, name: str, size: int, copy: bool = True) -> np.ndarray:
    """A finite float vector of length ``size``: the fast path (a float64 array of that shape) costs one isfinite
    check; ``copy=False`` returns such an array itself (callers that keep read-only inputs).

    Examples
    --------
    >>> finite_vector([0, 1.5], "q", 2).tolist()
    [0.0, 1.5]
    """
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (size,):
        if _count_nonzero(np.isfinite(value)) != size:
            raise InvalidGraspError(f"{name} contains NaN or infinite entries")
        return value.copy() if copy else value
    return check_array(value, name, (size,))


def check_symmetric(value, name: str, size: int | None = None, rtol: float = 1e-8) -> np.ndarray:
    """Return a square finite matrix, symmetrised, after checking it is symmetric to ``rtol``."""
    return _symmetrised(check_array(value, name, (size, size)), name, rtol)


def _symmetrised(arr: np.ndarray, name: str, rtol: float = 1e-8) -> np.ndarray:
    """:func:`check_symmetric` of a finite float 2-D array (check_array's output)."""
    if arr.shape[0] != arr.shape[1]:
        raise InvalidGraspError(f"{name} must be square, got shape {arr.shape}")
    if not _count_nonzero(arr != arr.T):   # the usual case, in two numpy calls (each costs microseconds here)
        return arr
    asym = np.abs(arr - arr.T)
    if asym.max() > rtol * max(np.abs(arr).max(), 1e-300):
        i, j = np.unravel_index(np.argmax(asym), arr.shape)
        raise InvalidGraspError(
            f"{name} must be symmetric: entry [{i}][{j}] = {arr[i, j]:.6g} but [{j}][{i}] = {arr[j, i]:.6g}")
    return 0.5 * (arr + arr.T)


def symmetric_eigenvalues(a: np.ndarray) -> np.ndarray:
    """Ascending eigenvalues of a symmetric float matrix from its lower triangle (``np.linalg.eigvalsh``, by
    LAPACK's dsyevd directly: the numpy wrapper costs more than the decomposition of a small matrix).

    Examples
    --------
    >>> symmetric_eigenvalues(np.diag([2.0, 1.0])).tolist()
    [1.0, 2.0]
    """
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        return np.linalg.eigvalsh(a)
    w, _, info = _dsyevd(a, compute_v=0, lower=1)
    return w if info == 0 else np.linalg.eigvalsh(a)


_dsyevd = scipy.linalg.lapack.dsyevd
_potrf, _trtri = scipy.linalg.lapack.dpotrf, scipy.linalg.lapack.dtrtri
_nrm2 = scipy.linalg.blas.dnrm2      # scaled: no overflow for entries near the float range's ends
_dot, _count_nonzero = np.dot, np.count_nonzero


def check_positive_definite(value, name: str, size: int | None = None) -> np.ndarray:
    """Symmetric and positive definite (smallest eigenvalue > 1e-12 of the largest).

    Examples
    --------
    >>> check_positive_definite(np.diag([1.0, 2.0]), "K").tolist()
    [[1.0, 0.0], [0.0, 2.0]]
    >>> check_positive_definite(np.diag([1.0, -2.0]), "K")
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: K must be positive definite; its smallest eigenvalue is -2 (largest 1)
    """
    arr = check_symmetric(value, name, size)
    ev = symmetric_eigenvalues(arr)
    if ev.size and ev[0] <= 1e-12 * max(abs(ev[-1]), 1e-300):
        raise InvalidGraspError(
            f"{name} must be positive definite; its smallest eigenvalue is {ev[0]:.6g} "
            f"(largest {ev[-1]:.6g})")
    return arr


def positive_definite_factor(value, name: str, size: int | None = None, validated: bool = False) -> tuple:
    """:func:`check_positive_definite` and the lower Cholesky factor of the matrix (LAPACK potrf, None when it fails).

    The factor usually decides the test without an eigenvalue decomposition (:func:`certified_cholesky`);
    otherwise (an ill-conditioned or indefinite matrix) the eigenvalues decide, as in
    :func:`check_positive_definite`, with its message.

    ``validated``: ``value`` is already :func:`check_array`'s output (a finite float square array of the right
    size, owned by the caller), not converted again.

    Examples
    --------
    >>> K, L = positive_definite_factor(np.diag([4.0, 1.0]), "K")
    >>> L.tolist()
    [[2.0, 0.0], [0.0, 1.0]]
    """
    arr = _symmetrised(value, name) if validated else check_symmetric(value, name, size)
    if not arr.size:
        return check_positive_definite(arr, name), None
    L, certified = certified_cholesky(arr)
    return (arr if certified else check_positive_definite(arr, name)), L


def certified_cholesky(K: np.ndarray) -> tuple:
    """(L, certified): the lower Cholesky factor of a finite symmetric float array K (LAPACK potrf; None when it
    fails) and whether it proves the positive-definiteness test of :func:`check_positive_definite`:
    λ_min ≥ 1/tr(K⁻¹) = 1/‖L⁻¹‖_F² and λ_max ≤ tr(K) = ‖L‖_F², so ‖L‖_F ‖L⁻¹‖_F < √(0.5e12) proves
    λ_min > 2e-12 λ_max (the test's 1e-12, with a factor 2 for round-off). The norms are BLAS's scaled ones, so
    entries near the ends of the float range neither overflow nor warn.

    >>> L, ok = certified_cholesky(np.diag([4.0, 1.0]))
    >>> L.diagonal().tolist(), ok, certified_cholesky(np.diag([1.0, 1e-13]))[1]
    ([2.0, 1.0], True, False)
    """
    L, info = _potrf(K, lower=1, clean=1)
    if info != 0:
        return None, False
    Li, info = _trtri(L, lower=1)
    # potrf and trtri return Fortran-ordered triangles: ravel in memory order; Python floats overflow to inf quietly
    certified = info == 0 and float(_nrm2(L.ravel(order="K"))) * float(_nrm2(Li.ravel(order="K"))) < 707106.78
    return L, certified


def check_positive_semidefinite(value, name: str, size: int | None = None) -> np.ndarray:
    """Symmetric and positive semi-definite (eigenvalues >= -1e-10 of the largest)."""
    arr = check_symmetric(value, name, size)
    if not arr.size:
        return arr
    ev = np.linalg.eigvalsh(arr)
    if ev[-1] == 0.0 and ev[0] == 0.0:
        return arr
    if ev[0] < -1e-10 * max(abs(ev[-1]), abs(ev[0]), 1e-300):
        raise InvalidGraspError(f"{name} must be positive semi-definite; its smallest eigenvalue is {ev[0]:.6g}")
    return arr
