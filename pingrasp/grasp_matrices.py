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

from dataclasses import dataclass

import numpy as np

from .contacts import PLANAR_CONTACT_ROWS
from .spatial import skew

__all__ = ["ContactMatrices", "contact_matrices", "geometric_wrench_matrix", "block_diagonal"]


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


@dataclass(frozen=True)
class ContactMatrices:
    """K_θ- and configuration-independent data of a grasp's contacts (read-only arrays).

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

    rows: np.ndarray
    signs: np.ndarray
    H: np.ndarray
    A: np.ndarray
    D: np.ndarray
    C: np.ndarray
    W: np.ndarray
    Gam: np.ndarray
    negGamA: np.ndarray
    W_xx: np.ndarray
    positive: bool
    P: np.ndarray | None
    sizes: np.ndarray

    def Gbig(self) -> np.ndarray:
        """blkdiag Γ(w_i) (6n_c × 6n_c)."""
        return block_diagonal(self.Gam)

    def transmitted(self, X: np.ndarray) -> np.ndarray:
        """The transmitted rows of a stacked (6n_c, ...) array, with their signs: H X."""
        out = X[self.rows]
        return out if self.positive else self.signs.reshape((-1,) + (1,) * (X.ndim - 1)) * out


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
    """
    nc = len(H_list)
    rows, signs = [], []
    for i, H in enumerate(H_list):
        k = np.argmax(np.abs(H), axis=1)
        rows.append(6 * i + k)
        signs.append(H[np.arange(H.shape[0]), k])
    rows, signs = np.concatenate(rows).astype(int), np.concatenate(signs).astype(float)
    n = rows.size
    Hs = np.zeros((n, 6 * nc))
    Hs[np.arange(n), rows] = signs
    A = np.asarray(A, dtype=float)
    wrenches = np.asarray(wrenches, dtype=float).reshape(nc, 6)
    Gam = np.zeros((nc, 6, 6))
    f, mo = wrenches[:, :3], wrenches[:, 3:]
    for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):  # skew(f) and ½ skew(m), vectorised over contacts
        Gam[:, a, 3 + b] = -f[:, c]
        Gam[:, b, 3 + a] = f[:, c]
        Gam[:, 3 + a, 3 + b] = -0.5 * mo[:, c]
        Gam[:, 3 + b, 3 + a] = 0.5 * mo[:, c]
    symG = 0.5 * (Gam + Gam.transpose(0, 2, 1))
    Af = A.reshape(6 * nc, 6)
    P = block_diagonal([PLANAR_CONTACT_ROWS] * nc) if planar else None
    out = ContactMatrices(rows=rows, signs=signs, H=Hs, A=A, D=signs[:, None] * Af[rows],
                          C=block_diagonal(compliances), W=wrenches.reshape(-1), Gam=Gam,
                          negGamA=-(Gam @ A).reshape(6 * nc, 6), W_xx=np.einsum("iba,ibc,icd->ad", A, symG, A),
                          positive=bool(np.all(signs > 0)), P=P,
                          sizes=np.array([H.shape[0] for H in H_list], dtype=int))
    for name in ("rows", "signs", "H", "A", "D", "C", "W", "Gam", "negGamA", "W_xx", "sizes"):
        getattr(out, name).flags.writeable = False
    return out
