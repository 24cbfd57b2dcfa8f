"""Dense linear algebra on stacks of small matrices (N, n, n), for the batched stiffness.

numpy's batched ``solve`` goes through LU per matrix; for the symmetric positive definite systems of the stiffness
(n ≈ 16, many right-hand sides) a batched Cholesky factorisation (numpy, fast) followed by triangular substitutions
vectorised over the stack (one small matrix product per row) costs less, and the factor also answers the
positive-definiteness questions (:func:`cholesky`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["cholesky", "solve_lower", "solve_upper", "cho_solve"]


def cholesky(M: np.ndarray, rtol: float | None = None):
    """Lower Cholesky factors L (N, n, n) of a stack and which matrices are positive definite ``ok`` (N,): Cholesky
    succeeds and, with ``rtol``, the smallest squared pivot exceeds ``rtol`` × the largest diagonal entry (the
    single-grasp test of :mod:`pingrasp.stiffness`). Factors of the failing matrices are those of the identity.

    Examples
    --------
    >>> L, ok = cholesky(np.stack([4 * np.eye(2), -np.eye(2)]))
    >>> L[0].tolist(), ok.tolist()
    ([[2.0, 0.0], [0.0, 2.0]], [True, False])
    """
    try:
        L = np.linalg.cholesky(M)
        ok = np.ones(M.shape[0], dtype=bool)
    except np.linalg.LinAlgError:   # find the ones that fail, one by one (rare)
        ok = np.zeros(M.shape[0], dtype=bool)
        L = np.broadcast_to(np.eye(M.shape[-1]), M.shape).copy()
        for i in range(M.shape[0]):
            try:
                L[i] = np.linalg.cholesky(M[i])
                ok[i] = True
            except np.linalg.LinAlgError:
                pass
    if rtol is not None:
        d = np.diagonal(L, axis1=1, axis2=2)
        ok &= d.min(axis=1) ** 2 > rtol * np.diagonal(M, axis1=1, axis2=2).max(axis=1)
    return L, ok


def solve_lower(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """X with L X = B for lower-triangular L (N, n, n) and B (N, n, r): forward substitution, row by row."""
    X = np.empty(np.broadcast_shapes(L.shape[:-1], B.shape[:-1]) + B.shape[-1:])
    d = np.diagonal(L, axis1=-2, axis2=-1)[..., None]
    X[..., 0, :] = B[..., 0, :] / d[..., 0, :]
    for i in range(1, L.shape[-1]):
        X[..., i, :] = (B[..., i, :] - (L[..., i:i + 1, :i] @ X[..., :i, :])[..., 0, :]) / d[..., i, :]
    return X


def solve_upper(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """X with Lᵀ X = B for lower-triangular L (N, n, n): back substitution."""
    n = L.shape[-1]
    X = np.empty(np.broadcast_shapes(L.shape[:-1], B.shape[:-1]) + B.shape[-1:])
    d = np.diagonal(L, axis1=-2, axis2=-1)[..., None]
    X[..., n - 1, :] = B[..., n - 1, :] / d[..., n - 1, :]
    for i in range(n - 2, -1, -1):
        X[..., i, :] = (B[..., i, :] - (L[..., i + 1:, i:i + 1].swapaxes(-1, -2) @ X[..., i + 1:, :])[..., 0, :]) \
            / d[..., i, :]
    return X


def cho_solve(L: np.ndarray, B: np.ndarray) -> np.ndarray:
    """X with (L Lᵀ) X = B.

    Examples
    --------
    >>> M = np.array([[[4.0, 2.0], [2.0, 3.0]]])
    >>> L, _ = cholesky(M)
    >>> bool(np.allclose(M @ cho_solve(L, np.ones((1, 2, 1))), 1.0))
    True
    """
    return solve_upper(L, solve_lower(L, B))
