"""Coupling patterns of K_θ and the parametrisation of K_θ by its free entries (thesis §3.5.2, SPEC §3).

A coupling pattern says which entries of the joint stiffness K_θ the servos may set: ``"none"`` (diagonal, one
servo per joint), ``"intra"`` (coupling within each finger chain), ``"full"`` or an explicit mask (e.g. coupled
tendons). The synthesis optimises over the free entries of the upper triangle, x = vech(K_θ) restricted to the
pattern (:class:`FreeEntries`).

Examples
--------
>>> from pingrasp.synthesis import generic_grasp
>>> g = generic_grasp("point", 2)                       # two fingers of 3 joints
>>> coupling_mask(g, "intra").astype(int)
array([[1, 1, 1, 0, 0, 0],
       [1, 1, 1, 0, 0, 0],
       [1, 1, 1, 0, 0, 0],
       [0, 0, 0, 1, 1, 1],
       [0, 0, 0, 1, 1, 1],
       [0, 0, 0, 1, 1, 1]])
>>> p = FreeEntries(coupling_mask(g, "intra"))
>>> p.n                                                  # 2 blocks of 3 x 3: 6 + 6 free entries
12
>>> K = p.unvech(np.arange(1.0, 13.0))
>>> bool(np.array_equal(p.vech(K), np.arange(1.0, 13.0))), float(p.effort(p.vech(K))) == float(np.sum(K * K))
(True, True)
>>> [b.tolist() for b in mask_blocks(coupling_mask(g, "intra"))]
[[0, 1, 2], [3, 4, 5]]
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidGraspError

__all__ = ["coupling_mask", "FreeEntries", "mask_blocks"]


def _chain_roots(m: int, chains: list[list[int]]) -> np.ndarray:
    """Union–find over joint indices: joints on one chain (or on chains sharing a joint) get one root."""
    parent = list(range(m))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for idx in chains:
        for a in idx[1:]:
            parent[find(a)] = find(idx[0])
    return np.array([find(i) for i in range(m)])


def coupling_mask(grasp, coupling="full") -> np.ndarray:
    """Boolean m×m pattern of the free entries of K_θ over ``grasp.joint_names``.

    Parameters
    ----------
    grasp : Grasp or MatrixGrasp
    coupling : {"none", "intra", "full"} or (m, m) bool array
        ``"none"``: diagonal; ``"intra"``: block-diagonal per finger chain (each contact's ``joint_names``;
        chains sharing a joint are merged into one block); ``"full"``; or an explicit symmetric boolean m×m
        array (its diagonal must be free).

    Returns
    -------
    ndarray (m, m) of bool

    Raises
    ------
    InvalidGraspError
        Unknown pattern name, wrong shape, non-boolean, asymmetric mask or a fixed diagonal entry.

    Examples
    --------
    >>> from pingrasp.synthesis import generic_grasp
    >>> coupling_mask(generic_grasp("frictionless", 3), "none").astype(int)
    array([[1, 0, 0],
           [0, 1, 0],
           [0, 0, 1]])
    """
    names = list(grasp.joint_names)
    m = len(names)
    if isinstance(coupling, str):
        if coupling == "none":
            return np.eye(m, dtype=bool)
        if coupling == "full":
            return np.ones((m, m), dtype=bool)
        if coupling == "intra":
            chains = [[names.index(j) for j in s.joint_names if j in names] for s in grasp.contacts]
            roots = _chain_roots(m, chains)
            return roots[:, None] == roots[None, :]
        raise InvalidGraspError(f"coupling must be 'none', 'intra', 'full' or an {m}x{m} boolean mask, "
                                f"got {coupling!r}")
    mask = np.asarray(coupling)
    if mask.shape != (m, m):
        raise InvalidGraspError(f"a coupling mask must be {m}x{m} over grasp.joint_names {names}, "
                                f"got shape {mask.shape}")
    if mask.dtype != bool:
        if not np.all(np.isin(mask, (0, 1))):
            raise InvalidGraspError("a coupling mask must be boolean (True where K_theta may be non-zero)")
        mask = mask.astype(bool)
    if not np.array_equal(mask, mask.T):
        i, j = np.argwhere(mask != mask.T)[0]
        raise InvalidGraspError(f"the coupling mask must be symmetric: entry [{i},{j}] differs from [{j},{i}]")
    if not mask.diagonal().all():
        k = int(np.argmin(mask.diagonal()))
        raise InvalidGraspError(f"the coupling mask must leave the diagonal free (joint {names[k]!r} has no stiffness, "
                                "so K_theta could not be positive definite)")
    return mask


class FreeEntries:
    """x = the free entries of K_θ (upper triangle within the pattern), K_θ = unvech(x).

    Attributes
    ----------
    m : int
        Joints.
    I, J : ndarray of int
        Row and column of each free entry (I ≤ J).
    n : int
        Number of free entries.
    diag : ndarray of bool
        Which free entries are diagonal.
    dpos : ndarray of int
        Positions of K_ii in x, in joint order.
    fro : ndarray
        1 on the diagonal, 2 off it: ‖K_θ‖_F² = Σ fro_k x_k².
    flat : dict
        Flat indices into m×m matrices for the pairwise gathers X[I_a, J_b] of the second-order terms,
        keyed by ("I"|"J", "I"|"J").

    Examples
    --------
    >>> p = FreeEntries(np.ones((2, 2), bool))
    >>> p.I.tolist(), p.J.tolist(), p.fro.tolist()
    ([0, 0, 1], [0, 1, 1], [1.0, 2.0, 1.0])
    >>> p.unvech(np.array([1.0, 2.0, 3.0]))
    array([[1., 2.],
           [2., 3.]])
    """

    def __init__(self, mask: np.ndarray):
        self.m = mask.shape[0]
        self.I, self.J = np.nonzero(np.triu(mask))
        self.n = self.I.size
        self.diag = self.I == self.J
        dpos = np.nonzero(self.diag)[0]
        self.dpos = dpos[np.argsort(self.I[dpos])]
        self.fro = np.where(self.diag, 1.0, 2.0)
        m = self.m
        self.flat = {(a, b): (u[:, None] * m + v[None, :]) for a, u in (("I", self.I), ("J", self.J))
                     for b, v in (("I", self.I), ("J", self.J))}

    def vech(self, K: np.ndarray) -> np.ndarray:
        """The free entries of K (upper triangle within the pattern)."""
        return K[self.I, self.J]

    def unvech(self, x: np.ndarray) -> np.ndarray:
        """The symmetric m×m matrix with free entries x and zeros outside the pattern."""
        K = np.zeros((self.m, self.m))
        K[self.I, self.J] = x
        K[self.J, self.I] = x
        return K

    def effort(self, x: np.ndarray) -> float:
        """‖unvech(x)‖_F² = Σ fro_k x_k² (the servo effort the tie-break minimises)."""
        return float((self.fro * x * x).sum())


def mask_blocks(mask: np.ndarray) -> list[np.ndarray] | None:
    """The diagonal blocks of a block-diagonal mask (each block full), or None for other patterns.

    Examples
    --------
    >>> mask_blocks(np.eye(2, dtype=bool))
    [array([0]), array([1])]
    >>> print(mask_blocks(np.array([[1, 1, 0], [1, 1, 1], [0, 1, 1]], bool)))     # tridiagonal: not blocks
    None
    """
    m = mask.shape[0]
    seen, blocks = np.zeros(m, bool), []
    for i in range(m):
        if not seen[i]:
            b = np.nonzero(mask[i])[0]
            if seen[b].any() or not mask[np.ix_(b, b)].all():
                return None
            seen[b] = True
            blocks.append(b)
    block_mask = np.zeros_like(mask)
    for b in blocks:
        block_mask[np.ix_(b, b)] = True
    return blocks if np.array_equal(block_mask, mask) else None
