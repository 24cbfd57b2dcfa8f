"""Analysis of a grasp stiffness matrix (thesis §3.4.5 discussions, §3.9) and the r_c scaling (eqs. 3.36–3.37).

Eigenvalues give the stiffest and softest directions; the grasp is stable when K is positive
definite on its range; it is a force-closure grasp in the thesis's sense when K has full rank;
its singular directions are the null space (K d = 0, §3.9); the center of compliance is the
point of B at which the translation–rotation coupling of the compliance matrix is smallest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .results import Result
from .errors import InvalidGraspError
from .spatial import skew as _skew
from .io.arguments import check_bounded_array, check_number
from .validation import check_symmetric

__all__ = ["StiffnessAnalysis", "analyze", "scaled", "unscaled", "scaling_matrix", "center_of_compliance"]


def scaling_matrix(r_c: float, size: int = 6) -> np.ndarray:
    """S of eq. 3.36: diag(1, 1, 1, 1/r_c, 1/r_c, 1/r_c) (planar, size 3: diag(1, 1, 1/r_c))."""
    r_c = check_number(r_c, "characteristic length r_c", positive=True)
    if size not in (3, 6):
        raise InvalidGraspError(f"stiffness matrices are 6x6 (spatial) or 3x3 (planar), got size {size}")
    lin = 3 if size == 6 else 2
    return np.diag([1.0] * lin + [1.0 / r_c] * (size - lin))


def _square(K, name="stiffness matrix") -> np.ndarray:
    """A finite real 6x6 or 3x3 matrix, entries within ±1e100 (validation.check_array: NaN, complex and strings
    are errors, not NaN results)."""
    K = check_bounded_array(K, name)
    if K.shape not in ((6, 6), (3, 3)):
        raise InvalidGraspError(f"{name} must be 6x6 or 3x3, got shape {K.shape}")
    return K


def scaled(K, r_c: float) -> np.ndarray:
    """K† = S K Sᵀ (docs/conventions.md; eq. 3.37 is printed the other way round, the A.4.1/A.4.4 numbers follow this).

    Rotational entries are divided by r_c², couplings by r_c, so all entries are in N/m.

    Examples
    --------
    >>> scaled(np.diag([1.0, 1, 1, 2, 2, 2]), 0.1).diagonal().round(9).tolist()
    [1.0, 1.0, 1.0, 200.0, 200.0, 200.0]
    """
    K = _square(K)
    S = scaling_matrix(r_c, K.shape[0])
    return S @ K @ S.T


def unscaled(K_dagger, r_c: float) -> np.ndarray:
    """Inverse of :func:`scaled`: K = S⁻¹ K† S⁻ᵀ."""
    K = _square(K_dagger)
    Si = np.linalg.inv(scaling_matrix(r_c, K.shape[0]))
    return Si @ K @ Si.T


def center_of_compliance(K) -> tuple[np.ndarray, float]:
    """Point c (B coordinates) minimising the translation–rotation coupling of the compliance at c.

    With C = K⁻¹ (pseudo-inverse on the range of a singular K) in blocks [[C₁₁, C₁₂], [C₂₁, C₂₂]]
    (translation/rotation per force/moment), the compliance expressed at c has the coupling block
    C₁₂ − ĉ C₂₂; c minimises its Frobenius norm (a linear least-squares problem). Returns
    ``(c, residual)`` with the residual relative to ‖C₁₂‖ at c = 0 (0: a true center of
    compliance, as in Example 3.3). Planar 3×3 matrices give a 2-vector c.

    Examples
    --------
    >>> K = np.diag([1.0, 2, 3, 4, 5, 6]); T = np.eye(6); T[:3, 3:] = _skew([0.1, 0, 0])
    >>> c, res = center_of_compliance(np.linalg.inv(T @ np.linalg.inv(K) @ T.T))   # moved to (0.1, 0, 0)
    >>> (c.round(9) + 0.0).tolist(), res < 1e-12
    ([0.1, 0.0, 0.0], True)
    """
    K = check_symmetric(_square(K), "stiffness matrix")
    C = np.linalg.pinv(K, hermitian=True)
    if K.shape == (3, 3):  # planar: v_c = v + ω ẑ × c
        C12, C22 = C[:2, 2], C[2, 2]
        if abs(C22) < 1e-300:
            return np.zeros(2), 1.0 if np.any(C12) else 0.0
        c = np.array([-C12[1] / C22, C12[0] / C22])  # coupling C12 − (c_y, −c_x) C22 = 0
        return c, 0.0
    C12, C22 = C[:3, 3:], C[3:, 3:]
    # column k of the coupling at c: C12[:, k] − c × C22[:, k] = C12[:, k] + skew(C22[:, k]) c
    A = np.vstack([_skew(C22[:, k]) for k in range(3)])
    b = -np.concatenate([C12[:, k] for k in range(3)])
    c, *_ = np.linalg.lstsq(A, b, rcond=None)
    base = np.linalg.norm(C12)
    res = np.linalg.norm(A @ c - b)
    return c, float(res / base) if base > 0 else 0.0


@dataclass(frozen=True, eq=False)
class StiffnessAnalysis(Result):
    """Result of :func:`analyze`.

    Attributes
    ----------
    eigenvalues : ndarray
        Ascending; the first is the softest direction, the last the stiffest.
    eigenvectors : ndarray
        Columns matching ``eigenvalues``.
    is_stable : bool
        K is positive definite on its range (no eigenvalue below −tol·max|λ|).
    force_closure : bool
        K has full rank (thesis sense: resists forces and moments from every direction).
    singular_directions : ndarray (k, d)
        Rows spanning the null space (K d = 0).
    center_of_compliance : ndarray
        Point of B minimising the compliance coupling (see :func:`center_of_compliance`).
    coupling_residual : float
        Remaining coupling there, relative to that at the origin of B (0: exact center).
    rank : int
    """

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    is_stable: bool
    force_closure: bool
    singular_directions: np.ndarray
    center_of_compliance: np.ndarray
    coupling_residual: float
    rank: int


def analyze(K, rtol: float = 1e-9) -> StiffnessAnalysis:
    """Eigenstructure, stability, force closure, singular directions and center of compliance of K.

    Parameters
    ----------
    K : (6, 6) or (3, 3) array_like
        A symmetric stiffness matrix (e.g. ``grasp_stiffness(g).K_e``).
    rtol : float
        Eigenvalues with |λ| ≤ rtol·max|λ| count as zero.

    Examples
    --------
    Example 3.2's K_b (eq. 3.39) is singular about x:

    >>> K = 2 * np.array([[3., 0, 0, 0, 0, -.5], [0, 1, 0, 0, 0, 0], [0, 0, 3, 0, 0, 0], [0, 0, 0, 0, 0, 0],
    ...                   [0, 0, 0, 0, .75, 0], [-.5, 0, 0, 0, 0, .25]])
    >>> a = analyze(K)
    >>> a.is_stable, a.force_closure, np.abs(a.singular_directions).round(6).tolist()
    (True, False, [[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
    """
    K = check_symmetric(_square(K), "stiffness matrix")
    rtol = check_number(rtol, "rtol", nonnegative=True, maximum=1.0)
    ev, V = np.linalg.eigh(K)
    tol = rtol * max(np.abs(ev).max(), 1e-300)
    zero = np.abs(ev) <= tol
    rank = int((~zero).sum())
    c, res = center_of_compliance(K)
    return StiffnessAnalysis(eigenvalues=ev, eigenvectors=V, is_stable=bool(np.all(ev > -tol)),
                             force_closure=rank == K.shape[0], singular_directions=V[:, zero].T.copy(),
                             center_of_compliance=c, coupling_residual=res, rank=rank)
