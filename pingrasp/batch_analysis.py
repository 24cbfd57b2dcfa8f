"""The analysis of :func:`pingrasp.analyze` for a stack of stiffness matrices at once (thesis §3.4.5, §3.9).

For each K (symmetric, 6×6 or planar 3×3): eigenvalues and eigenvectors (one batched ``eigh``), stability (no
eigenvalue below −tol), force closure (full rank), rank, the null-space directions (as a mask over the
eigenvectors), and the center of compliance: with C = K⁺ (the pseudo-inverse on the range, from the same
eigendecomposition) and its blocks C₁₂, C₂₂, the point c of B minimising ‖C₁₂ − ĉ C₂₂‖_F (a 9×3 least-squares
problem per matrix, solved through a batched pseudo-inverse). Rows that are not finite (a batch's singular
grasps) get NaN eigenvalues and False flags.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InvalidGraspError
from .hand.chain_kinematics import skew_stack
from .results import Result
from .threads import single_threaded_blas

__all__ = ["BatchAnalysis", "batch_analyze"]


@dataclass(frozen=True, eq=False)
class BatchAnalysis(Result):
    """Result of :func:`batch_analyze`: the fields of :class:`~pingrasp.StiffnessAnalysis`, stacked over the batch.

    Attributes
    ----------
    eigenvalues : ndarray (N, d)
        Ascending per matrix.
    eigenvectors : ndarray (N, d, d)
        Columns matching ``eigenvalues``.
    is_stable, force_closure : ndarray (N,) of bool
    rank : ndarray (N,) of int
    null_space : ndarray (N, d) of bool
        Which eigenvectors span the null space (|λ| ≤ rtol·max|λ|): the singular directions of grasp k are
        ``eigenvectors[k][:, null_space[k]].T``.
    center_of_compliance : ndarray (N, 3) (planar: (N, 2))
    coupling_residual : ndarray (N,)
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    is_stable: np.ndarray
    force_closure: np.ndarray
    rank: np.ndarray
    null_space: np.ndarray
    center_of_compliance: np.ndarray
    coupling_residual: np.ndarray


@single_threaded_blas
def batch_analyze(K, rtol: float = 1e-9) -> BatchAnalysis:
    """:func:`pingrasp.analyze` of every matrix of a stack K (N, 6, 6) or (N, 3, 3), vectorised.

    Examples
    --------
    >>> K = np.stack([np.diag([1.0, 2, 3, 4, 5, 6]), np.diag([1.0, 2, 3, 0, 5, 6])])
    >>> a = batch_analyze(K)
    >>> a.force_closure.tolist(), a.rank.tolist(), a.null_space[1].tolist()
    ([True, False], [6, 5], [True, False, False, False, False, False])
    """
    try:
        K = np.array(K, dtype=float)
    except (TypeError, ValueError):
        raise InvalidGraspError(f"stiffness matrices must be a numeric (N, 6, 6) or (N, 3, 3) array, got {K!r:.80}") from None
    if K.ndim != 3 or K.shape[1:] not in ((6, 6), (3, 3)):
        raise InvalidGraspError(f"stiffness matrices must have shape (N, 6, 6) or (N, 3, 3), got {K.shape}")
    N, d = K.shape[0], K.shape[1]
    finite = np.isfinite(K).all(axis=(1, 2))
    asym = np.abs(K - K.swapaxes(1, 2)).max(axis=(1, 2), initial=0.0)
    bad = np.flatnonzero(finite & (asym > 1e-8 * np.maximum(np.abs(K).max(axis=(1, 2), initial=0.0), 1e-300)))
    if bad.size:
        raise InvalidGraspError(f"stiffness matrix {bad[0]} of the stack must be symmetric")
    ev = np.full((N, d), np.nan)
    V = np.full((N, d, d), np.nan)
    if finite.any():
        ev[finite], V[finite] = np.linalg.eigh(0.5 * (K[finite] + K[finite].swapaxes(1, 2)))
    scale = np.abs(ev).max(axis=1, initial=0.0)
    tol = rtol * np.maximum(scale, 1e-300)
    zero = np.abs(ev) <= tol[:, None]
    rank = (~zero).sum(axis=1)
    c, res = _centers(ev, V, finite)
    return BatchAnalysis(eigenvalues=ev, eigenvectors=V, is_stable=finite & np.all(ev > -tol[:, None], axis=1),
                         force_closure=finite & (rank == d), rank=np.where(finite, rank, 0), null_space=zero & finite[:, None],
                         center_of_compliance=c, coupling_residual=res)


def _centers(ev: np.ndarray, V: np.ndarray, finite: np.ndarray):
    """Centers of compliance and residuals (see :func:`pingrasp.center_of_compliance`) from eigendecompositions."""
    N, d = ev.shape
    big = np.abs(ev) > 1e-15 * np.abs(np.nan_to_num(ev)).max(axis=1, keepdims=True)   # numpy pinv's cut-off
    inv = np.where(big & finite[:, None], 1.0 / np.where(big, ev, 1.0), 0.0)
    C = (np.nan_to_num(V) * inv[:, None, :]) @ np.nan_to_num(V).swapaxes(1, 2)     # K⁺ = V diag(1/λ) Vᵀ
    if d == 3:   # planar: v_c = v + ω ẑ × c; the coupling C12 − (c_y, −c_x) C22 vanishes
        C12, C22 = C[:, :2, 2], C[:, 2, 2]
        ok = np.abs(C22) >= 1e-300
        c = np.where(ok[:, None], np.stack([-C12[:, 1], C12[:, 0]], axis=1) / np.where(ok, C22, 1.0)[:, None], 0.0)
        res = np.where(ok, 0.0, np.where(np.any(C12 != 0, axis=1), 1.0, 0.0))
    else:        # column k of the coupling at c: C12[:, k] + skew(C22[:, k]) c
        C12, C22 = C[:, :3, 3:], C[:, 3:, 3:]
        c, res = _least_squares_centers(C12, C22)
    nanrow = np.where(finite, 1.0, np.nan)
    return c * nanrow[:, None], res * nanrow


def _least_squares_centers(C12: np.ndarray, C22: np.ndarray):
    """argmin_c Σ_k |C12[:, k] + C22[:, k] × c|² and its residual relative to ‖C12‖, per matrix.

    The normal equations are 3×3: AᵀA = tr(C22 C22ᵀ) I − C22 C22ᵀ, Aᵀb = Σ_k C22[:, k] × C12[:, k], solved by the
    adjugate where AᵀA is well conditioned; elsewhere (C22 of rank ≤ 1, or close) by the minimum-norm
    least-squares solution of the 9×3 system, as :func:`numpy.linalg.lstsq` (the path of
    :func:`pingrasp.center_of_compliance`)."""
    N = C12.shape[0]
    M = C22 @ C22.swapaxes(1, 2)
    AtA = np.trace(M, axis1=1, axis2=2)[:, None, None] * np.eye(3) - M
    Atb = np.cross(C22.swapaxes(1, 2), C12.swapaxes(1, 2)).sum(axis=1)
    adj = np.cross(AtA[:, [1, 2, 0]], AtA[:, [2, 0, 1]])                 # rows: the adjugate's columns (AtA symmetric)
    det = np.einsum("nj,nj->n", AtA[:, 0], adj[:, 0])
    scale = np.abs(AtA).max(axis=(1, 2))
    good = np.isfinite(det) & (det > 1e-6 * np.maximum(scale, 1e-300) ** 3)
    c = np.zeros((N, 3))
    c[good] = (adj[good] @ Atb[good][..., None])[..., 0] / det[good, None]
    bad = np.flatnonzero(~good)
    if bad.size:
        A = skew_stack(C22[bad].swapaxes(1, 2)).reshape(bad.size, 9, 3)     # rows: skew(C22[:, k]), k = 0..2
        b = -C12[bad].swapaxes(1, 2).reshape(bad.size, 9)
        U, sv, Vt = np.linalg.svd(np.nan_to_num(A), full_matrices=False)
        keep = sv > np.finfo(float).eps * 9 * sv[:, :1]                       # lstsq's default cut-off
        coef = np.where(keep, (U.swapaxes(1, 2) @ b[..., None])[..., 0] / np.where(keep, sv, 1.0), 0.0)
        c[bad] = (Vt.swapaxes(1, 2) @ coef[..., None])[..., 0]
    r = C12 + np.cross(C22.swapaxes(1, 2), c[:, None, :]).swapaxes(1, 2)     # the coupling at c
    base = np.sqrt((C12 ** 2).sum(axis=(1, 2)))
    res = np.sqrt((r ** 2).sum(axis=(1, 2)))
    return c, np.where(base > 0, res / np.where(base > 0, base, 1.0), 0.0)
