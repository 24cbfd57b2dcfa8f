"""The K_θ-independent matrices of a grasp's contacts, built once per grasp (thesis §3.3–3.4, docs/exact-stiffness.md).

With n_c contacts, the stacked 6n_c contact vector (each contact's [v; ω] or [f; m] in its own P_i axes) and
the n transmitted rows selected by H = blkdiag(H_i) (eq. 3.6):

* ``D = H ^P_BJ`` (n × 6): object body twist → transmitted contact twists (eqs. 1.4, 3.12);
* ``C = H C_s Hᵀ`` (n × n): the transmitted structural compliance (eqs. 3.19–3.20);
* ``Γ(w_i)`` and ``W_xx = Σ ^P_BJ_iᵀ sym Γ(w_i) ^P_BJ_i``: the second-order terms of the contact error
  contracted with the preload wrenches (docs/exact-stiffness.md §0).

Planar grasps keep the spatial 6-vectors internally; a planar contact's transmitted rows are rows of
[v_l, v_n, −ω_m] (see :mod:`pingrasp.contacts`), hence the per-row ``signs``.
"""

from __future__ import annotations

import numpy as np

from .contacts import PLANAR_CONTACT_ROWS
from .results import ReadOnlyState
from .spatial import skew

__all__ = ["ContactMatrices", "contact_matrices", "stacked_contact_matrices", "geometric_wrench_matrix",
           "gamma_matrices", "block_diagonal", "cached_attribute"]


def geometric_wrench_matrix(w: np.ndarray) -> np.ndarray:
    """Γ(w) = [[0, f̂], [0, ½ m̂]] for a wrench w = [f; m] (docs/exact-stiffness.md §0).

    ``bᵀ Γ(w) a = f·(ω_a × v_b) + ½ m·(ω_a × ω_b)``: the second-order terms of the contact error in
    R³ × SO(3) coordinates contracted with the contact wrench.

    Examples
    --------
    >>> (geometric_wrench_matrix(np.array([0, 0, 1.0, 0, 0, 0]))[:3, 3:] + 0.0).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    """
    G = np.zeros((6, 6))
    G[:3, 3:] = skew(w[:3])
    G[3:, 3:] = 0.5 * skew(w[3:])
    return G


def block_diagonal(blocks) -> np.ndarray:
    """Block-diagonal matrix of a sequence of 2-D arrays (what ``scipy.linalg.block_diag`` does, without its
    per-call overhead, which dominated the construction of small grasps).

    Examples
    --------
    >>> block_diagonal([np.ones((1, 1)), 2 * np.eye(2)]).tolist()
    [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]
    """
    blocks = [np.atleast_2d(np.asarray(b, dtype=float)) for b in blocks]
    rows = sum(b.shape[0] for b in blocks)
    cols = sum(b.shape[1] for b in blocks)
    out = np.zeros((rows, cols))
    r = c = 0
    for b in blocks:
        out[r:r + b.shape[0], c:c + b.shape[1]] = b
        r += b.shape[0]
        c += b.shape[1]
    return out


# Γ(w) as a linear map of w = [f; m]: (w @ _GAMMA).reshape(6, 6) == geometric_wrench_matrix(w), and the same for
# sym Γ(w) — one matrix product for all contacts
_GAMMA = np.zeros((6, 36))
for _a, _b, _c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):   # skew(f) in the (v, ω) block, ½ skew(m) in the (ω, ω) block
    _GAMMA[_c, 6 * _a + 3 + _b], _GAMMA[_c, 6 * _b + 3 + _a] = -1.0, 1.0
    _GAMMA[3 + _c, 6 * (3 + _a) + 3 + _b], _GAMMA[3 + _c, 6 * (3 + _b) + 3 + _a] = -0.5, 0.5
_SYM_GAMMA = 0.5 * (_GAMMA + _GAMMA.reshape(6, 6, 6).transpose(0, 2, 1).reshape(6, 36))
_GAMMA.flags.writeable = _SYM_GAMMA.flags.writeable = False


def gamma_matrices(wrenches: np.ndarray) -> tuple:
    """Γ(w) and sym Γ(w) (..., 6, 6) of a stack of wrenches (..., 6) (:func:`geometric_wrench_matrix`), each in
    one product.

    Examples
    --------
    >>> G, S = gamma_matrices(np.array([0, 0, 1.0, 0, 0, 0]))
    >>> bool(np.array_equal(G, geometric_wrench_matrix(np.array([0, 0, 1.0, 0, 0, 0])))), bool(np.allclose(S, S.T))
    (True, True)
    """
    shape = wrenches.shape[:-1] + (6, 6)
    return (wrenches @ _GAMMA).reshape(shape), (wrenches @ _SYM_GAMMA).reshape(shape)


class cached_attribute:
    """A value computed on first access and stored in the instance's ``__dict__`` (then read from there): what
    ``functools.cached_property`` does, without its per-class lock (Python 3.11), which costs more than the small
    computations it guards. Two threads may both compute a value on first access; both results are equal and
    read-only, so the last one kept is as good as the first.

    Examples
    --------
    >>> class A:
    ...     @cached_attribute
    ...     def x(self):
    ...         return [1]
    >>> a = A(); a.x is a.x
    True
    """

    def __init__(self, func):
        self.func, self.name, self.__doc__ = func, func.__name__, func.__doc__

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, cls=None):
        if obj is None:
            return self
        value = obj.__dict__[self.name] = self.func(obj)
        return value


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


class ContactMatrices(ReadOnlyState):
    """K_θ- and configuration-independent data of a grasp's contacts (read-only arrays). The second-order terms
    (``Gam``, ``negGamA``, ``W_xx``) and the dense ``H`` and ``P`` are computed on first use: K_b needs none of them.

    Attributes
    ----------
    rows : (n,) int array
        Transmitted rows of the stacked 6n_c contact vector.
    signs : (n,) array
        ±1 per row (planar ω is −ω_m).
    H : (n, 6n_c) array
        Stacked selection (eq. 3.6).
    A : (n_c, 6, 6) array
        ^P_BJ_i (eq. 1.4).
    D : (n, 6) array
        H ^P_BJ.
    C : (n, n) array
        blkdiag(H_i C_s,i H_iᵀ).
    W : (6n_c,) array
        Stacked contact wrenches [f_i; m_i].
    Gam : (n_c, 6, 6) array
        Γ(w_i).
    negGamA : (6n_c, 6) array
        Stacked −Γ(w_i) ^P_BJ_i.
    W_xx : (6, 6) array
        Σ ^P_BJ_iᵀ sym Γ(w_i) ^P_BJ_i.
    positive : bool
        All ``signs`` are +1 (spatial contacts).
    P : (3n_c, 6n_c) array or None
        Planar grasps: spatial → [l, n, ω] per contact.
    sizes : (n_c,) int array
        Transmitted components per contact.
    """

    def __init__(self, rows, signs, bounds, wrenches, C, A, planar: bool, layout=None):
        self.rows, self.signs, self.C, self.A, self.planar = rows, signs, C, A, bool(planar)
        self.layout = layout   # the contacts' KindsLayout (pingrasp.hand_tables), when known
        self.wrenches = wrenches
        self.positive = not planar or bool((signs > 0).all())   # spatial H rows are rows of I₆; planar ω is −ω_m
        nc = A.shape[0]
        D = A.reshape(6 * nc, 6)[rows]
        self.D = _readonly(D if self.positive else signs[:, None] * D)
        self.W = wrenches.reshape(-1)
        self.bounds = bounds

    @cached_attribute
    def sizes(self) -> np.ndarray:
        return _readonly(np.diff(self.bounds))

    @cached_attribute
    def H(self) -> np.ndarray:
        n, nc = self.rows.size, self.A.shape[0]
        Hs = np.zeros((n, 6 * nc))
        Hs[np.arange(n), self.rows] = self.signs
        return _readonly(Hs)

    @cached_attribute
    def P(self) -> np.ndarray | None:
        return _readonly(block_diagonal([PLANAR_CONTACT_ROWS] * self.A.shape[0])) if self.planar else None

    @cached_attribute
    def Gam(self) -> np.ndarray:
        return _readonly((self.wrenches @ _GAMMA).reshape(-1, 6, 6))

    @cached_attribute
    def negGamA(self) -> np.ndarray:
        return _readonly(np.negative((self.Gam @ self.A).reshape(-1, 6)))

    @cached_attribute
    def W_xx(self) -> np.ndarray:
        symGA = (self.wrenches @ _SYM_GAMMA).reshape(-1, 6, 6) @ self.A
        return _readonly(self.A.reshape(-1, 6).T @ symGA.reshape(-1, 6))

    def geometric_stiffness(self, J: np.ndarray, dJ: np.ndarray) -> np.ndarray:
        """G = Σ_i ⟨w_i, ∂J_i/∂θ⟩ + J_iᵀ Γ(w_i) J_i (m × m) for contact Jacobians J (n_c, 6, m) and their
        derivatives dJ (n_c, 6, m, m) (docs/exact-stiffness.md §0; see :func:`pingrasp.stiffness.joint_geometric_stiffness`)."""
        nc, _, k = J.shape
        GJ = (self.Gam @ J).reshape(6 * nc, k)   # blkdiag Γ(w_i) J, without the zeros
        return self.contract(dJ) + J.reshape(6 * nc, k).T @ GJ

    def contract(self, dJ: np.ndarray) -> np.ndarray:
        """Σ_i ⟨w_i, dJ_i⟩ (m × m) for stacked derivatives dJ (n_c, 6, m, m)."""
        nc, _, m, _ = dJ.shape
        return (self.W @ dJ.reshape(6 * nc, m * m)).reshape(m, m)

    def geometric_terms(self, J: np.ndarray, B: np.ndarray, w_dJ: np.ndarray) -> tuple:
        """(G, W_θx = −Σ_i J_iᵀ Γ(w_i) A_i, [Bᵀ W_θx]) for contact Jacobians J (n_c, 6, m), B = H J and
        w_dJ = Σ_i ⟨w_i, ∂J_i/∂θ⟩ (:meth:`contract`), read-only (docs/exact-stiffness.md §0).

        One product gives every Γ term: with Q_i = [J_i, −A_i], Σ_i Q_iᵀ Γ(w_i) Q_i = [[Σ JᵀΓJ, −Σ JᵀΓA],
        [−Σ AᵀΓJ, Σ AᵀΓA]]; its mixed block is W_θx, its last block, symmetrised, W_xx (kept if W_xx was not
        computed yet)."""
        nc, _, m = J.shape
        n = B.shape[0]
        Q = np.empty((nc, 6, m + 6))   # Q_i = [J_i, −A_i]: the mixed block is then W_θx itself, the last one W_xx's
        Q[:, :, :m] = J
        np.negative(self.A, out=Q[:, :, m:])
        Qf = Q.reshape(6 * nc, m + 6)
        P = np.dot(Qf.T, (self.Gam @ Q).reshape(6 * nc, m + 6))   # np.dot: @'s BLAS gemm, less dispatch
        G = w_dJ + P[:m, :m]
        rhs = np.concatenate((B.T, P[:m, m:]), axis=1)
        if "W_xx" not in self.__dict__:
            Wxx = P[m:, m:] + P[m:, m:].T
            Wxx *= 0.5
            self.__dict__["W_xx"] = _readonly(Wxx)
        rhs.setflags(write=False)
        return _readonly(G), rhs[:, n:], rhs

    def Gbig(self) -> np.ndarray:
        """blkdiag Γ(w_i) (6n_c × 6n_c)."""
        return block_diagonal(self.Gam)

    def embed(self, K_c: np.ndarray) -> np.ndarray:
        """K_p = Hᵀ K_c H (eq. 3.21) for a transmitted contact stiffness K_c (n × n), in concatenated contact
        coordinates (planar: [l, n, ω] per contact)."""
        if self.layout is not None and self.positive and not self.planar:
            nc = self.A.shape[0]
            Kp = np.zeros((6 * nc, 6 * nc))
            Kp.put(self.layout.scatter, K_c)
            return Kp
        Kp = self.H.T @ K_c @ self.H
        return self.P @ Kp @ self.P.T if self.P is not None else Kp

    def transmitted(self, X: np.ndarray) -> np.ndarray:
        """The transmitted rows of a stacked (6n_c, ...) array, with their signs: H X."""
        out = X[self.rows]
        return out if self.positive else self.signs.reshape((-1,) + (1,) * (X.ndim - 1)) * out


def stacked_contact_matrices(rows, signs, bounds, wrenches, C, A, planar: bool, layout=None) -> ContactMatrices:
    """:class:`ContactMatrices` from stacked data: transmitted rows and signs (n,), contact bounds (n_c + 1,),
    wrenches (n_c, 6), C̃ (n × n) and ^P_BJ_i (n_c, 6, 6), all read-only (they are kept, not copied); ``layout``
    the contacts' :class:`~pingrasp.hand_tables.KindsLayout` if known."""
    return ContactMatrices(rows, signs, bounds, wrenches, C, A, planar, layout)


def contact_matrices(H_list, wrenches: np.ndarray, compliances, A: np.ndarray, planar: bool) -> ContactMatrices:
    """Assemble :class:`ContactMatrices` from per-contact data.

    Parameters
    ----------
    H_list : sequence of (n_i, 6) arrays
        Selection matrices H_i (rows of the identity, or of the planar rows with a sign).
    wrenches : (n_c, 6) array
        Contact wrenches Hᵢᵀ fᵢ in P_i axes.
    compliances : sequence of (n_i, n_i) arrays
        H_i C_s,i H_iᵀ.
    A : (n_c, 6, 6) array
        ^P_BJ_i.
    planar : bool

    Examples
    --------
    >>> from pingrasp.contacts import selection_matrix
    >>> cm = contact_matrices([selection_matrix("point")], np.array([[0, 0, 1.0, 0, 0, 0]]), [np.zeros((3, 3))],
    ...                       np.eye(6)[None], False)
    >>> cm.rows.tolist(), cm.W_xx[:3, 3:].tolist()
    ([0, 1, 2], [[0.0, -0.5, 0.0], [0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
    """
    nc = len(H_list)
    rows, signs, bounds = [], [], [0]
    for i, H in enumerate(H_list):
        k = np.argmax(np.abs(H), axis=1)
        rows.append(6 * i + k)
        signs.append(H[np.arange(H.shape[0]), k])
        bounds.append(bounds[-1] + H.shape[0])
    rows, signs = np.concatenate(rows).astype(int), np.concatenate(signs).astype(float)
    A = np.array(A, dtype=float)
    wrenches = np.array(wrenches, dtype=float).reshape(nc, 6)
    C = block_diagonal(compliances)
    for a in (rows, signs, A, wrenches, C):
        a.flags.writeable = False
    return ContactMatrices(rows, signs, _readonly(np.array(bounds)), wrenches, C, A, planar)
