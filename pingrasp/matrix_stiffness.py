"""K_b of a grasp given by matrices (:meth:`pingrasp.Grasp.from_matrices`) in one pass: the fast path of its
construction and of :func:`pingrasp.grasp_stiffness` on it (thesis eqs. 3.18–3.22).

A matrix grasp of a few contacts is a handful of dense matrices of size ≲ 20: every numpy or LAPACK call costs about
a microsecond of overhead and its arithmetic almost nothing, so the cost is the number of calls. Hence:

* **Validation in bulk** (:func:`quick_matrix_terms`). Shapes are compared on Python tuples; one Frobenius product per
  stacked array tests finiteness and the ±MAX_MAGNITUDE bound (Σ x² below 0.99 MAX_MAGNITUDE² bounds every |x|, and
  NaN or inf fail the comparison); exact symmetry is a byte comparison of the matrix and its transpose; K_θ is
  positive definite when its Cholesky factor L exists and ‖K_θ‖_F ‖K_θ⁻¹‖_F < 1e11 (so its smallest eigenvalue
  exceeds 1e-11 of its largest, the test of :func:`~pingrasp.validation.check_positive_definite` with a margin);
  a structural compliance is positive semi-definite when its Cholesky factor exists (singular ones: by the
  general eigenvalue test). Whatever these quick tests cannot vouch for (other types, near-symmetric or ill-conditioned
  matrices, errors) returns None: the caller then runs the general validators, which accept, symmetrise or word the
  error exactly as before. The quick path never accepts what they reject.
* **One pass for K_b** (:func:`matrix_stiffness_parts`). With B = H J_θ, D = H ^P_BJ and C̃ = H C_s Hᵀ in the
  inputs' own contact coordinates (planar: [l, n, ω] and [x, y, θ]; the planar H has no signs there):

      Z = K_θ⁻¹ Bᵀ,  S = B Z + C̃ = H C_f Hᵀ   (eqs. 3.18, 3.20)
      K_c = S⁻¹,  K_p = Hᵀ K_c H              (eq. 3.21)
      K_b = Dᵀ K_c D,  ∂θ/∂x_b = Z K_c D       (eq. 3.22)

  with the factor of K_θ from the validation and one Cholesky factorisation of S, the same LAPACK calls in the same
  order as :meth:`pingrasp.stiffness.StiffnessTerms.solve` (the same numbers), without building its terms.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .contacts import CONTACT_KINDS, transmitted_rows
from .io.arguments import MAX_MAGNITUDE
from .spatial import PLANAR_TWIST_ROWS

__all__ = ["MatrixLayout", "MatrixTerms", "matrix_layout", "quick_matrix_terms", "matrix_terms_of", "positive_definite_factor",
           "matrix_stiffness_parts"]

_F64 = np.dtype(np.float64)
#: Σ x² of an array below this bounds every |x| below MAX_MAGNITUDE (with room for the rounding of the sum)
_BOUND2 = 0.99 * MAX_MAGNITUDE ** 2
#: ‖K‖_F² ‖K⁻¹‖_F² below this: cond₂(K) < 1e11, well inside check_positive_definite's 1e12
_COND2 = 1e22
_potrf, _potrs, _potri = scipy.linalg.lapack.dpotrf, scipy.linalg.lapack.dpotrs, scipy.linalg.lapack.dpotri
_vdot = np.vdot
_dot = np.dot


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class MatrixLayout:
    """Index tables of a matrix grasp's contact kinds in the inputs' coordinates (d = 6, planar d = 3), computed
    once per (kinds, planar) by :func:`matrix_layout`.

    Attributes
    ----------
    kinds : tuple of str
    planar : bool
    d : int
        Coordinates per contact (6, planar 3).
    n : int
        Transmitted components in all.
    bounds : tuple of int
        Contact i owns the transmitted rows ``bounds[i]:bounds[i + 1]``.
    rows : (n,) int array
        The transmitted rows of the stacked (d n_c) contact vector (eq. 3.6).
    scatter : (n²,) int array
        ``K_p.flat[scatter] = K_c.flat`` embeds K_c (n × n) in the (d n_c)² contact space (Hᵀ K_c H, eq. 3.21).
    c_source, c_target : int arrays
        ``C̃.flat[c_target] = C_s.flat[c_source]`` gathers blkdiag(H_i C_s,i H_iᵀ) (n × n) from stacked C_s,i
        (n_c, d, d).
    """

    __slots__ = ("kinds", "planar", "d", "n", "bounds", "rows", "scatter", "c_source", "c_target")

    def __init__(self, kinds: tuple, planar: bool):
        d = 3 if planar else 6
        local = [transmitted_rows(k, planar) for k in kinds]
        bounds = [0]
        for rows_i in local:
            bounds.append(bounds[-1] + len(rows_i))
        n, nc = bounds[-1], len(kinds)
        rows = np.array([d * i + r for i, rows_i in enumerate(local) for r in rows_i], dtype=int)
        src = [d * d * i + d * a + b for i, rows_i in enumerate(local) for a in rows_i for b in rows_i]
        dst = [(bounds[i] + a) * n + bounds[i] + b for i, rows_i in enumerate(local)
               for a in range(len(rows_i)) for b in range(len(rows_i))]
        self.kinds, self.planar, self.d, self.n, self.bounds = kinds, planar, d, n, tuple(bounds)
        self.rows = _readonly(rows)
        self.scatter = _readonly((rows[:, None] * (d * nc) + rows[None, :]).ravel())
        self.c_source, self.c_target = _readonly(np.array(src, dtype=int)), _readonly(np.array(dst, dtype=int))


_LAYOUTS: dict = {}


def matrix_layout(kinds, planar: bool) -> MatrixLayout | None:
    """The :class:`MatrixLayout` of a sequence of contact kinds (kept per tuple), or None if one is not a contact
    kind (the general validators word that error).

    Examples
    --------
    >>> lay = matrix_layout(["soft", "point"], planar=False)
    >>> lay.rows.tolist(), lay.bounds, matrix_layout(["sticky"], False)
    ([0, 1, 2, 5, 6, 7, 8], (0, 4, 7), None)
    """
    try:
        key = (tuple(kinds), planar)
        lay = _LAYOUTS.get(key)
    except TypeError:   # an unhashable kind
        return None
    if lay is None:
        if not all(type(k) is str and k in CONTACT_KINDS for k in key[0]):
            return None
        lay = MatrixLayout(*key)
        if len(_LAYOUTS) > 4096:
            _LAYOUTS.clear()
        _LAYOUTS[key] = lay
    return lay


class MatrixTerms:
    """What K_b of a matrix grasp needs, validated and read-only (:func:`quick_matrix_terms`).

    Attributes
    ----------
    layout : MatrixLayout
    sizes : tuple of int
        Joints per contact m_i (m = Σ m_i).
    J : (n_c, d, m) array
        The contact Jacobians J_θ,i in their columns (eqs. 3.15–3.16), input coordinates.
    A : (n_c, d, d) array
        ^P_BJ_i (eq. 1.4), input coordinates.
    compliances : (n_c, d, d) array or None
        C_s,i (zero for the rigid contacts), None when none was given.
    B, D : (n, m), (n, d) arrays
        H J_θ and H ^P_BJ (eqs. 3.16–3.17, 3.12).
    C : (n, n) array or None
        C̃ = H C_s Hᵀ (eq. 3.20); None when every contact is rigid.
    K, L : (m, m) arrays or None
        The validated K_θ (the grasp's, a copy) and its lower Cholesky factor, if known.
    """

    __slots__ = ("layout", "sizes", "J", "A", "compliances", "B", "D", "C", "K", "L")

    def __init__(self, layout, sizes, J, A, compliances, B, D, C, K, L):
        self.layout, self.sizes, self.J, self.A, self.compliances = layout, sizes, J, A, compliances
        self.B, self.D, self.C, self.K, self.L = B, D, C, K, L


def _plain(x) -> bool:
    return type(x) is np.ndarray and x.dtype is _F64


def _symmetric(x: np.ndarray) -> bool:
    """Exactly symmetric (byte-wise: a −0.0 against a 0.0 counts as asymmetric and goes the general way)."""
    return x.tobytes() == x.T.tobytes()


def positive_definite_factor(K, m: int):
    """(a copy of K, its lower Cholesky factor) when K is a plain float (m × m) matrix, exactly symmetric, finite and
    positive definite with cond₂ < 1e11 (module docstring); None when the quick test cannot tell (then
    :func:`~pingrasp.validation.check_positive_definite` decides).

    Examples
    --------
    >>> K, L = positive_definite_factor(np.diag([4.0, 1.0]), 2)
    >>> L.diagonal().tolist(), positive_definite_factor(np.diag([1.0, 1e-13]), 2)
    ([2.0, 1.0], None)
    """
    if not (_plain(K) and K.shape == (m, m) and _symmetric(K)):
        return None
    kk = _vdot(K, K)
    if not 0.0 < kk < 1e300:   # NaN, inf, overflow or zero: the general test
        return None
    L, info = _potrf(K, lower=1, clean=1)
    if info:
        return None
    inv_lower, info = _potri(L, lower=1)   # the lower triangle of K⁻¹: ‖K⁻¹‖_F² ≤ 2 Σ (its entries)²
    if info or not 2.0 * kk * _vdot(inv_lower, inv_lower) < _COND2:
        return None
    return _readonly(K.copy()), _readonly(L)


def _psd(C: np.ndarray) -> bool:
    """Positive semi-definite: a Cholesky factor exists, else the eigenvalue test of
    :func:`~pingrasp.validation.check_positive_semidefinite` (singular compliances: rigid directions)."""
    if not _potrf(C, lower=1)[1]:
        return True
    ev = np.linalg.eigvalsh(C)
    return not ev[0] < -1e-10 * max(abs(ev[-1]), abs(ev[0]), 1e-300)


def _compliances(given, nc: int, d: int, lay: MatrixLayout):
    """(stacked C_s,i, C̃) of the given structural compliances (a list with one entry or None per contact), or None
    (→ the general validators)."""
    if type(given) not in (list, tuple) or len(given) != nc:
        return None
    Cs = np.zeros((nc, d, d))
    rigid = True
    for i, Ci in enumerate(given):
        if Ci is None:
            continue
        if not (_plain(Ci) and Ci.shape == (d, d) and _symmetric(Ci)):
            return None
        Cs[i] = Ci
        rigid = False
    if rigid:
        return Cs, None
    if not _vdot(Cs, Cs) <= _BOUND2 or not all(_psd(Ci) for Ci in Cs if Ci.any()):
        return None
    C = np.zeros((lay.n, lay.n))
    C.put(lay.c_target, Cs.take(lay.c_source))
    return Cs, _readonly(C)


def quick_matrix_terms(J_theta, J_B, kinds, joint_stiffness, structural_compliance=None) -> MatrixTerms | None:
    """The :class:`MatrixTerms` of :meth:`~pingrasp.Grasp.from_matrices`'s arguments when the quick tests of the
    module docstring pass (lists or tuples of plain float arrays of the right shapes, finite and bounded, exactly
    symmetric K_θ and C_s,i, K_θ well inside positive definite); None otherwise: the general construction then
    validates, symmetrises or words the error.

    Examples
    --------
    >>> t = quick_matrix_terms([np.eye(6)[:, :3]], [np.eye(6)], ["point"], np.eye(3))
    >>> t.B.tolist(), quick_matrix_terms([np.eye(6)[:, :3]], [np.eye(6)], ["point"], -np.eye(3))
    ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], None)
    """
    if not (type(J_theta) in (list, tuple) and type(J_B) in (list, tuple) and type(kinds) in (list, tuple)):
        return None
    nc = len(kinds)
    if nc == 0 or len(J_theta) != nc or len(J_B) != nc or not _plain(J_theta[0]) or J_theta[0].ndim != 2:
        return None
    d = J_theta[0].shape[0]
    lay = matrix_layout(kinds, d == 3) if d in (3, 6) else None
    if lay is None:
        return None
    sizes = []
    for Ji in J_theta:
        if not (_plain(Ji) and Ji.ndim == 2 and Ji.shape[0] == d and Ji.shape[1]):
            return None
        sizes.append(Ji.shape[1])
    shape = (d, d)
    for Ai in J_B:
        if not (_plain(Ai) and Ai.shape == shape):
            return None
    m = sum(sizes)
    J = np.zeros((nc, d, m))
    c = 0
    for i, Ji in enumerate(J_theta):
        J[i, :, c:c + sizes[i]] = Ji
        c += sizes[i]
    A = np.concatenate(J_B)
    if not (_vdot(J, J) <= _BOUND2 and _vdot(A, A) <= _BOUND2):
        return None
    Cs = C = None
    if structural_compliance is not None:
        out = _compliances(structural_compliance, nc, d, lay)
        if out is None:
            return None
        Cs, C = out
        Cs = _readonly(Cs)
    factor = positive_definite_factor(joint_stiffness, m)
    if factor is None:
        return None
    B = _readonly(J.reshape(nc * d, m).take(lay.rows, axis=0))
    D = _readonly(A.take(lay.rows, axis=0))
    return MatrixTerms(lay, tuple(sizes), _readonly(J), _readonly(A.reshape(nc, d, d)), Cs, B, D, C, *factor)


def matrix_terms_of(layout: MatrixLayout, B: np.ndarray, D6: np.ndarray, C: np.ndarray) -> MatrixTerms:
    """:class:`MatrixTerms` for :func:`matrix_stiffness_parts` from a grasp's general terms: B = H J_θ, D = H ^P_BJ in
    spatial object coordinates (n × 6) and C̃ (grasps whose inputs went the general way)."""
    D = D6[:, PLANAR_TWIST_ROWS] if layout.planar else D6
    return MatrixTerms(layout, None, None, None, None, B, _readonly(np.ascontiguousarray(D)), C if C.any() else None,
                       None, None)


def matrix_stiffness_parts(terms: MatrixTerms, K_theta: np.ndarray, joint_stiffness=None):
    """(K_p, K_b, K_J, K_e, ∂θ/∂x_b, True) of a matrix grasp with the validated joint stiffness ``K_theta``
    (eqs. 3.18–3.22, module docstring), in the grasp's output coordinates (planar: [x, y, θ] and [l, n, ω] per contact);
    K_J = 0 (no Jacobian derivatives) and K_e = K_b. ``joint_stiffness``: another K_θ, used if the quick test of
    :func:`positive_definite_factor` vouches for it. None when the general route must decide (another K_θ that the
    quick test cannot vouch for; S = H C_f Hᵀ not positive definite: kinematic locking, whose error message that
    route words).

    Examples
    --------
    >>> t = quick_matrix_terms([np.eye(6)[:, :3]], [np.eye(6)], ["point"], 2 * np.eye(3))
    >>> matrix_stiffness_parts(t, t.K)[1].diagonal().round(12).tolist()
    [2.0, 2.0, 2.0, 0.0, 0.0, 0.0]
    """
    B, D, lay = terms.B, terms.D, terms.layout
    if joint_stiffness is not None:
        factor = positive_definite_factor(joint_stiffness, B.shape[1])
        if factor is None:
            return None
        L = factor[1]
    elif terms.K is K_theta:
        L = terms.L
    else:   # a grasp from with_joint_stiffness, or built the general way
        L, info = _potrf(K_theta, lower=1, clean=1)
        if info:
            return None
    Z = _potrs(L, B.T, lower=1)[0]                  # K_θ⁻¹ Bᵀ
    S = _dot(B, Z)                                  # B C_θ Bᵀ (+ C̃): H C_f Hᵀ, eqs. 3.18, 3.20
    if terms.C is not None:
        S += terms.C
    Ls, info = _potrf(S, lower=1, clean=1)
    if info or not min(Ls.diagonal().tolist()) ** 2 > 1e-11 * max(S.diagonal().tolist()):
        return None
    n = lay.n
    Kc = _potrs(Ls, _eye(n), lower=1)[0]            # (H C_f Hᵀ)⁻¹
    y = _dot(Kc, D)
    motion = _dot(Z, y)
    K = _dot(D.T, y)                                # eq. 3.22
    K += K.T
    K *= 0.5
    nd = lay.d * len(lay.kinds)
    Kp = np.zeros((nd, nd))                         # eq. 3.21
    Kp.put(lay.scatter, Kc)
    return Kp, K, np.zeros(K.shape), K, motion, True


_EYES: dict = {}


def _eye(n: int) -> np.ndarray:
    """A read-only identity of size n (shared: potrs copies its right-hand side)."""
    I = _EYES.get(n)
    if I is None:
        I = _EYES[n] = _readonly(np.eye(n))
    return I
