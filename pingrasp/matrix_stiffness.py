"""K_b of a grasp given by matrices (:meth:`pingrasp.Grasp.from_matrices`) in one pass: the quick path of its
construction and of :func:`pingrasp.grasp_stiffness` on it (thesis eqs. 3.18–3.22).

A matrix grasp of a few contacts is a handful of dense matrices of size ≲ 20: every numpy or LAPACK call costs about
a microsecond of overhead and its arithmetic almost nothing, so the cost is the number of calls. Hence:

* **Validation in bulk** (:func:`quick_matrix_terms`). The inputs are copied side by side into one array X (one
  ``concatenate``, which also checks that their rows agree); one Frobenius product tests finiteness and the
  ±MAX_MAGNITUDE bound of all of them (Σ x² below 0.99 MAX_MAGNITUDE² bounds every |x|; NaN and inf fail the
  comparison); shapes are compared on Python tuples; exact symmetry is a byte comparison of a matrix and its
  transpose; K_θ is positive definite when its Cholesky factor proves it
  (:func:`~pingrasp.validation.certified_cholesky`, the bound the general validation uses); a structural compliance
  is positive semi-definite when its Cholesky factor exists (singular ones: by the general eigenvalue test). Whatever
  these quick tests cannot vouch for (other types, near-symmetric or ill-conditioned matrices, any error) gives None:
  the caller then runs the general validators, which accept, symmetrise or word the error exactly as before. The
  quick path never accepts what they reject.
* **One pass for K_b** (:func:`matrix_stiffness_parts`). With B = H J_θ, D = H ^P_BJ and C̃ = H C_s Hᵀ in the
  inputs' own contact coordinates (planar: [l, n, ω] and [x, y, θ]; the planar H has no signs there), both gathered
  from X by one ``take`` (:meth:`MatrixLayout.gather`, built once per kinds and finger sizes):

      Z = K_θ⁻¹ Bᵀ,  S = B Z + C̃ = H C_f Hᵀ = L_s L_sᵀ   (eqs. 3.18, 3.20)
      K_c = S⁻¹,  K_p = Hᵀ K_c H                         (eq. 3.21)
      K_b = Dᵀ K_c D (symmetrised),  ∂θ/∂x_b = Z K_c D    (eq. 3.22; the joint deflection)

  with K_θ's factor from the validation and one Cholesky factorisation of S: the LAPACK and BLAS calls of
  :meth:`pingrasp.stiffness.StiffnessTerms.solve` in its order, so the numbers are the general route's to the last
  bit (ties in later comparisons break the same way). S not positive definite to that method's tolerance
  (kinematic locking) gives None, and the general route raises its error.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .contacts import CONTACT_KINDS, transmitted_rows
from .io.arguments import MAX_MAGNITUDE
from .kernel import kernel_certified, kernel_first_order
from .results import ReadOnlyState, freeze, read_only_eye
from .spatial import PLANAR_TWIST_ROWS
from .validation import certified_cholesky

__all__ = ["MatrixLayout", "MatrixTerms", "matrix_layout", "quick_matrix_terms", "matrix_terms_of",
           "quick_positive_definite", "matrix_stiffness_parts"]

_F64 = np.dtype(np.float64)
#: Σ x² of an array below this bounds every |x| below MAX_MAGNITUDE (with room for the rounding of the sum)
_BOUND2 = 0.99 * MAX_MAGNITUDE ** 2
_potrf, _potrs = scipy.linalg.lapack.dpotrf, scipy.linalg.lapack.dpotrs
_dot, _vdot, _add, _concatenate = np.dot, np.vdot, np.add, np.concatenate


#: one zero column per coordinate count, appended to X: the gather of B reads its zeros there
_ZERO_COLUMN = {3: freeze(np.zeros((3, 1))), 6: freeze(np.zeros((6, 1)))}


class MatrixLayout(ReadOnlyState):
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
    local : tuple of tuples of int
        Each contact's transmitted rows among its d coordinates (eq. 3.6).
    bounds : tuple of int
        Contact i owns the transmitted rows ``bounds[i]:bounds[i + 1]``.
    rows : (n,) int array
        The transmitted rows of the stacked (d n_c) contact vector.
    scatter : (n²,) int array
        ``K_p.flat[scatter] = K_c.flat`` embeds K_c (n × n) in the (d n_c)² contact space (Hᵀ K_c H, eq. 3.21).
    c_source, c_target : int arrays
        ``C̃.flat[c_target] = C_s.flat[c_source]`` gathers blkdiag(H_i C_s,i H_iᵀ) (n × n) from stacked C_s,i
        (n_c, d, d).
    """

    __slots__ = ("kinds", "planar", "d", "n", "local", "bounds", "rows", "scatter", "c_source", "c_target",
                 "_gathers")

    def __init__(self, kinds: tuple, planar: bool):
        d = 3 if planar else 6
        local = tuple(tuple(transmitted_rows(k, planar)) for k in kinds)
        bounds = [0]
        for rows_i in local:
            bounds.append(bounds[-1] + len(rows_i))
        n, nc = bounds[-1], len(kinds)
        rows = np.array([d * i + r for i, rows_i in enumerate(local) for r in rows_i], dtype=int)
        src = [d * d * i + d * a + b for i, rows_i in enumerate(local) for a in rows_i for b in rows_i]
        dst = [(bounds[i] + a) * n + bounds[i] + b for i, rows_i in enumerate(local)
               for a in range(len(rows_i)) for b in range(len(rows_i))]
        self.kinds, self.planar, self.d, self.n, self.local, self.bounds = kinds, planar, d, n, local, tuple(bounds)
        self.rows = freeze(rows)
        self.scatter = freeze((rows[:, None] * (d * nc) + rows[None, :]).ravel())
        self.c_source, self.c_target = freeze(np.array(src, dtype=int)), freeze(np.array(dst, dtype=int))
        self._gathers: dict = {}

    def gather(self, sizes: tuple) -> np.ndarray:
        """Flat indices into X = [J_θ,1 … J_θ,nc ^P_BJ_1 … ^P_BJ_nc 0] (d × (m + n_c d + 1)) of fingers with
        ``sizes`` joints such that ``X.flat[gather]`` is B = H J_θ (n × m, row by row; its off-finger entries read
        the zero column) followed by D = H ^P_BJ (n × 6, spatial object coordinates: a planar D has its [x, y, θz]
        in columns 0, 1, 5 and zeros elsewhere, as the general route's). Kept per sizes.

        Examples
        --------
        >>> matrix_layout(["frictionless"], False).gather((2,)).tolist()   # row 2 of [J (6×2) | A (6×6) | 0]
        [18, 19, 20, 21, 22, 23, 24, 25]
        >>> matrix_layout(["frictionless"], True).gather((1,)).tolist()    # row 1 of [J (3×1) | A (3×3) | 0]
        [5, 6, 7, 9, 9, 9, 8]
        """
        out = self._gathers.get(sizes)
        if out is None:
            d, nc, m = self.d, len(self.kinds), sum(sizes)
            width, offsets = m + nc * d + 1, np.cumsum((0,) + tuple(sizes)).tolist()
            b_idx, d_idx = [], []
            for i, rows_i in enumerate(self.local):
                for r in rows_i:
                    zero = r * width + width - 1
                    b_idx += [r * width + c if offsets[i] <= c < offsets[i + 1] else zero for c in range(m)]
                    first = r * width + m + d * i
                    d_idx += [first, first + 1, zero, zero, zero, first + 2] if self.planar else \
                        range(first, first + d)
            out = freeze(np.array(b_idx + d_idx, dtype=int))
            if len(self._gathers) > 64:
                self._gathers.clear()
            self._gathers[sizes] = out
        return out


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


class MatrixTerms(ReadOnlyState):
    """What K_b of a matrix grasp needs, validated (:func:`quick_matrix_terms`). Treat as read-only (``B`` is the
    grasp's ``transmitted_jacobian`` and ``K`` its ``joint_stiffness``: those are read-only arrays).

    Attributes
    ----------
    layout : MatrixLayout
    sizes : tuple of int or None
        Joints per contact m_i (m = Σ m_i).
    X : (d, m + n_c d + 1) array or None
        The inputs side by side, [J_θ,1 … J_θ,nc ^P_BJ_1 … ^P_BJ_nc 0] (input coordinates).
    compliances : (n_c, d, d) array or None
        C_s,i (zero for the rigid contacts), None when none was given.
    B, D : (n, m), (n, 6) arrays
        H J_θ and H ^P_BJ (eqs. 3.16–3.17, 3.12); D in spatial object coordinates (planar: [x, y, θz] in columns
        0, 1, 5, zeros elsewhere).
    C : (n, n) array or None
        C̃ = H C_s Hᵀ (eq. 3.20); None when every contact is rigid.
    K, L : (m, m) arrays or None
        The validated K_θ and its lower Cholesky factor, if known.
    """

    __slots__ = ("layout", "sizes", "X", "compliances", "B", "D", "C", "K", "L")

    def __init__(self, layout, sizes, X, compliances, B, D, C, K, L):
        self.layout, self.sizes, self.X, self.compliances = layout, sizes, X, compliances
        self.B, self.D, self.C, self.K, self.L = B, D, C, K, L

    @property
    def J(self) -> np.ndarray:
        """The contact Jacobians J_θ,i in their columns (n_c, d, m) (eqs. 3.15–3.16), a new read-only array."""
        d, nc, m = self.layout.d, len(self.layout.kinds), self.B.shape[1]
        J = np.zeros((nc, d, m))
        c = 0
        for i, m_i in enumerate(self.sizes):
            J[i, :, c:c + m_i] = self.X[:, c:c + m_i]
            c += m_i
        return freeze(J)

    @property
    def A(self) -> np.ndarray:
        """^P_BJ_i (n_c, d, d) (eq. 1.4), a new read-only array."""
        d, nc, m = self.layout.d, len(self.layout.kinds), self.B.shape[1]
        return freeze(self.X[:, m:m + nc * d].reshape(d, nc, d).transpose(1, 0, 2).copy())


def quick_positive_definite(K, m: int):
    """(a locked read-only copy of K, its lower Cholesky factor) when K is a float64 (m × m) array, exactly
    symmetric, finite and certified positive definite by its factor
    (:func:`~pingrasp.validation.certified_cholesky`; the factor is None when the compiled kernel made the test,
    :func:`pingrasp.kernel.kernel_certified`: its solves factor K_θ themselves); None when the quick test cannot
    tell (then :func:`~pingrasp.validation.check_positive_definite` decides).

    Examples
    --------
    >>> K, L = quick_positive_definite(np.diag([4.0, 1.0]), 2)    # L: None when the compiled kernel certified K
    >>> K.flags.writeable, quick_positive_definite(np.diag([1.0, 1e-13]), 2)
    (False, None)
    """
    if not (type(K) is np.ndarray and K.dtype is _F64 and K.shape == (m, m)):
        return None
    data = K.tobytes()
    if data != K.T.tobytes():   # byte-wise symmetry: a −0.0 against a 0.0 also goes the general way
        return None
    locked = np.frombuffer(data).reshape(m, m)   # results.locked_copy of K, reusing the bytes read above
    if kernel_certified(locked):   # the same tests in one compiled call; the kernel's solves factor K_θ themselves
        return locked, None
    kk = _vdot(K, K)   # vdot: no floating-point warning on overflow (inf fails the test below)
    if not 0.0 < kk < 1e300:   # NaN, inf, overflow or zero: the general test
        return None
    L, certified = certified_cholesky(K)
    if not certified:
        return None
    return locked, L


def _psd(C: np.ndarray) -> bool:
    """Positive semi-definite: a Cholesky factor exists, else the eigenvalue test of
    :func:`~pingrasp.validation.check_positive_semidefinite` (singular compliances: rigid directions)."""
    if not _potrf(C, 1)[1]:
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
        if not (type(Ci) is np.ndarray and Ci.dtype is _F64 and Ci.shape == (d, d) and Ci.tobytes() == Ci.T.tobytes()):
            return None
        Cs[i] = Ci
        rigid = False
    Cs.flags.writeable = False
    if rigid:
        return Cs, None
    if not _vdot(Cs, Cs) <= _BOUND2 or not all(_psd(Ci) for Ci in Cs if Ci.any()):
        return None
    C = np.zeros((lay.n, lay.n))
    C.put(lay.c_target, Cs.take(lay.c_source))
    return Cs, freeze(C)


def quick_matrix_terms(J_theta, J_B, kinds, joint_stiffness, structural_compliance=None) -> MatrixTerms | None:
    """The :class:`MatrixTerms` of :meth:`~pingrasp.Grasp.from_matrices`'s arguments when the quick tests of the
    module docstring pass (lists or tuples of real arrays of the right shapes, finite and bounded, an exactly
    symmetric float64 K_θ well inside positive definite, exactly symmetric float64 C_s,i); None otherwise: the
    general construction then validates, symmetrises or words the error.

    Examples
    --------
    >>> t = quick_matrix_terms([np.eye(6)[:, :3]], [np.eye(6)], ["point"], np.eye(3))
    >>> t.B.tolist(), quick_matrix_terms([np.eye(6)[:, :3]], [np.eye(6)], ["point"], -np.eye(3))
    ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], None)
    """
    if not (type(J_theta) in (list, tuple) and type(J_B) in (list, tuple) and type(kinds) in (list, tuple)):
        return None
    nc = len(kinds)
    try:
        sizes = tuple([Ji.shape[1] for Ji in J_theta])
        shapes = [Ai.shape for Ai in J_B]
        d = shapes[0][0]
        X = _concatenate((*J_theta, *J_B, _ZERO_COLUMN[d]), axis=1)   # also: all have d rows
    except (AttributeError, IndexError, KeyError, TypeError, ValueError):
        return None
    if type(X) is not np.ndarray or X.dtype is not _F64 or len(sizes) != nc or shapes != [(d, d)] * nc \
            or 0 in sizes or X.ndim != 2:   # float64 after the copy: integer or boolean inputs are fine
        return None
    lay = matrix_layout(kinds, d == 3)
    if lay is None or not _vdot(X, X) <= _BOUND2:
        return None
    Cs = C = None
    if structural_compliance is not None:
        out = _compliances(structural_compliance, nc, d, lay)
        if out is None:
            return None
        Cs, C = out
    m = sum(sizes)
    factor = quick_positive_definite(joint_stiffness, m)
    if factor is None:
        return None
    X.setflags(write=False)
    BD = X.take(lay.gather(sizes))                 # H J_θ and H ^P_BJ (eqs. 3.16, 3.12), one buffer
    BD.setflags(write=False)                       # before the views: they inherit it
    nm = lay.n * m
    return MatrixTerms(lay, sizes, X, Cs, BD[:nm].reshape(lay.n, m), BD[nm:].reshape(lay.n, 6), C, *factor)


def matrix_terms_of(layout: MatrixLayout, B: np.ndarray, D6: np.ndarray, C: np.ndarray) -> MatrixTerms:
    """:class:`MatrixTerms` for :func:`matrix_stiffness_parts` from a grasp's general terms: B = H J_θ, D = H ^P_BJ in
    spatial object coordinates (n × 6) and C̃ (grasps whose inputs went the general way)."""
    return MatrixTerms(layout, None, None, None, B, D6, C if C.any() else None, None, None)


def matrix_stiffness_parts(terms: MatrixTerms, K_theta: np.ndarray, joint_stiffness=None):
    """(K_p, K_b, K_J, K_e, ∂θ/∂x_b, True) of a matrix grasp with the validated joint stiffness ``K_theta``
    (eqs. 3.18–3.22, module docstring): the fields of :class:`~pingrasp.stiffness.GraspStiffness`, in the grasp's
    output coordinates (planar: [x, y, θ] and [l, n, ω] per contact); K_J = 0 (no Jacobian derivatives) and
    K_e = K_b. ``joint_stiffness``: another K_θ, used if the quick test of :func:`quick_positive_definite` vouches
    for it. None when the general route must decide (another K_θ that the quick test cannot vouch for; S = H C_f Hᵀ
    not positive definite: kinematic locking, whose error that route words).

    Examples
    --------
    >>> t = quick_matrix_terms([np.eye(6)[:, :3]], [np.eye(6)], ["point"], 2 * np.eye(3))
    >>> matrix_stiffness_parts(t, t.K)[1].diagonal().round(12).tolist()
    [2.0, 2.0, 2.0, 0.0, 0.0, 0.0]
    """
    B, D, lay = terms.B, terms.D, terms.layout
    if joint_stiffness is not None:
        factor = quick_positive_definite(joint_stiffness, B.shape[1])
        if factor is None:
            return None
        K_theta, L = factor
    else:
        L = terms.L if terms.K is K_theta else None   # None: from with_joint_stiffness, or built the general way
    nd = lay.d * len(lay.kinds)
    done = kernel_first_order(B, D, terms.C, K_theta, lay.scatter, nd)   # the same, compiled (None: off)
    if done is not None:
        if done is False:   # K_θ or H C_f Hᵀ not positive definite: the general route decides
            return None
        Kp, K, motion = done
    else:
        parts = _first_order(B, D, terms.C, K_theta, L, lay, nd)
        if parts is None:
            return None
        Kp, K, motion = parts
    if lay.planar:                                  # the [x, y, θz] block
        K, motion = K[_PLANAR_BLOCK], motion[:, PLANAR_TWIST_ROWS]
    return Kp, K, _zeros(K.shape[0]), K, motion, True


def _first_order(B, D, C, K_theta, L, lay, nd: int):
    """(K_p, K_b, joint motion) in numpy, spatial coordinates (the reference of
    :func:`pingrasp.kernel.kernel_first_order`), or None if K_θ or S = H C_f Hᵀ is not positive definite."""
    if L is None:
        L, info = _potrf(K_theta, 1, 1)
        if info:
            return None
    Z = _potrs(L, B.T, 1)[0]                        # K_θ⁻¹ Bᵀ
    S = _dot(B, Z)                                  # B C_θ Bᵀ (+ C̃) = H C_f Hᵀ, eqs. 3.18, 3.20
    if C is not None:
        S += C
    Ls, info = _potrf(S, 1, 1)
    if info or not min(Ls.diagonal().tolist()) ** 2 > 1e-11 * max(S.diagonal().tolist()):
        return None                                 # StiffnessTerms.solve's tolerance: locking
    Kc = _potrs(Ls, read_only_eye(lay.n), 1)[0]              # (H C_f Hᵀ)⁻¹
    y = _dot(Kc, D)
    motion = _dot(Z, y)
    K = _dot(D.T, y)                                # Dᵀ K_c D (eq. 3.22)
    K = _add(K, K.T)                                # = K += K.T bit for bit, without the overlap's buffering
    K *= 0.5
    Kp = np.zeros((nd, nd))                         # Hᵀ K_c H (eq. 3.21)
    Kp.put(lay.scatter, Kc)
    return Kp, K, motion


_PLANAR_BLOCK = np.ix_(PLANAR_TWIST_ROWS, PLANAR_TWIST_ROWS)


_ZERO_BASES = {d: freeze(np.zeros((d, d))) for d in (3, 6)}
_ZEROS = {d: z[:] for d, z in _ZERO_BASES.items()}   # views of read-only bases: they cannot be made writeable


def _zeros(d: int) -> np.ndarray:
    """K_J = 0 (d × d), shared: a read-only view that no one can make writeable."""
    return _ZEROS[d]
