"""How many entries of K_b the joint servos can set under a coupling pattern (thesis Table 3.3, §3.5.2).

Examples
--------
>>> controllable_dimension(generic_grasp("point", 2), "full")     # the 15 entries of the non-singular subset
15
>>> minimum_fingers("soft", "full")                                # Table 3.3: two soft fingers, inter-finger coupling
2
"""

from __future__ import annotations

import numpy as np

from ..grasp import Grasp, MatrixGrasp
from ..io.arguments import check_number
from ..spatial import PLANAR_TWIST_ROWS
from ..stiffness import stiffness_terms
from .pattern import FreeEntries, coupling_mask

__all__ = ["TABLE_3_3", "TABLE_3_3_MEASURED", "controllable_dimension", "generic_grasp", "minimum_fingers"]

#: Table 3.3 as printed: minimum number of fingers needed to control all 21 entries of K_e, per contact kind
#: and coupling, for generic (non-singular, generic placement) fingers with as many joints as transmitted
#: components (frictionless 1, point 3, soft 4) and rigid contacts (see :func:`minimum_fingers`).
#: The soft row and the inter-finger column reproduce (point, full: 2 fingers control the 15 entries of the
#: non-singular subset, 3 all 21). Without inter-finger coupling, contacts that transmit no moment cannot
#: reach 21: every term of K_b is Tᵢᵀ Pᵢ Tᵢ with Tᵢ = [I, −r̂ᵢ] and Pᵢ symmetric, so tr(K_vω) = −Σ tr(Pᵢ r̂ᵢ) = 0
#: (at most 20 entries), and for point contacts with intra-finger coupling a force along the line joining two
#: contacts cancels between them (C(n, 2) null combinations: 3 fingers 15, 4 fingers 18, 5 fingers 20).
#: :data:`TABLE_3_3_MEASURED` lists what :func:`controllable_dimension` gives: (fingers, entries reached).
TABLE_3_3 = {
    "frictionless": {"none": 21, "intra": 21, "full": 6},
    "point": {"none": 7, "intra": 4, "full": 3},
    "soft": {"none": 6, "intra": 3, "full": 2},
}

TABLE_3_3_MEASURED = {
    "frictionless": {"none": (20, 20), "intra": (20, 20), "full": (6, 21)},
    "point": {"none": (7, 20), "intra": (5, 20), "full": (3, 21)},
    "soft": {"none": (6, 21), "intra": (3, 21), "full": (2, 21)},
}

#: transmitted components per contact kind (the joints of a generic finger)
_N_ROWS = {"frictionless": 1, "point": 3, "soft": 4, "complete": 6}


def controllable_dimension(grasp, coupling="full", rtol: float = 1e-9) -> int:
    """How many independent entries of K_b the joint servos can set under a coupling pattern (Table 3.3).

    The rank of the linear map ΔK_θ ↦ ΔK_b = Y_bᵀ ΔK_θ Y_b (K_θ restricted to the pattern), Y_b the joint
    motion of the forward procedure (eqs. 3.18–3.22) at the grasp's K_θ; with rigid contacts and square
    non-singular B (the thesis's setting) the map is linear and the count exact. At most 21 (planar 6).
    Singular values above ``rtol`` of the largest count.

    Examples
    --------
    >>> [controllable_dimension(generic_grasp("soft", 2), c) for c in ("none", "intra", "full")]
    [8, 17, 21]
    """
    rtol = check_number(rtol, "rtol", nonnegative=True, maximum=1.0)
    terms = stiffness_terms(grasp, second_order=False)
    K = np.asarray(grasp.joint_stiffness, float)
    _, motion, _, _ = terms.solve(K, geometric=False)
    Y = motion[:, PLANAR_TWIST_ROWS] if terms.planar else motion
    p = FreeEntries(coupling_mask(grasp, coupling))
    d = Y.shape[1]
    pa, pb = np.triu_indices(d)
    Yi, Yj = Y[p.I], Y[p.J]
    A = Yi[:, pa] * Yj[:, pb] + Yj[:, pa] * Yi[:, pb]
    sv = np.linalg.svd(A, compute_uv=False)
    if sv.size == 0:
        return 0
    return int(np.sum(sv > rtol * sv.max()))


def generic_grasp(kind: str, n_fingers: int, joints_per_finger: int | None = None, seed: int = 0,
                  compliance: float = 0.0) -> MatrixGrasp:
    """A generic grasp at matrix level: n_fingers contacts of one kind at random points/normals on a unit ball,
    random (non-singular) finger Jacobians with ``joints_per_finger`` joints (default: the contact's transmitted
    components, so that B_i is square), rigid contacts unless ``compliance`` > 0 (C_s = compliance · I).

    Examples
    --------
    >>> g = generic_grasp("point", 2)
    >>> g.joint_names
    ('theta1', 'theta2', 'theta3', 'theta4', 'theta5', 'theta6')
    """
    rng = np.random.default_rng(seed)
    mj = _N_ROWS[kind] if joints_per_finger is None else int(joints_per_finger)
    Js, As = [], []
    for _ in range(n_fingers):
        r = rng.normal(size=3)
        r *= rng.uniform(0.5, 1.5) / np.linalg.norm(r)
        n = -r / np.linalg.norm(r) + 0.7 * rng.normal(size=3)     # inward, generically not through the centre
        n /= np.linalg.norm(n)
        Q, _ = np.linalg.qr(np.column_stack([rng.normal(size=3), rng.normal(size=3), n]))
        Ax = np.column_stack([Q[:, 1], Q[:, 0], n]) if np.linalg.det(np.column_stack([Q[:, 1], Q[:, 0], n])) > 0 \
            else np.column_stack([Q[:, 0], Q[:, 1], n])
        R = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        A = np.block([[Ax.T, Ax.T @ R.T], [np.zeros((3, 3)), Ax.T]])
        As.append(A)
        Js.append(rng.normal(size=(6, mj)))
    m = mj * n_fingers
    Cs = None if compliance <= 0 else [compliance * np.eye(6)] * n_fingers
    return Grasp.from_matrices(Js, As, [kind] * n_fingers, np.eye(m), structural_compliance=Cs)


def minimum_fingers(kind: str, coupling: str, joints_per_finger: int | None = None, target: int = 21,
                    max_fingers: int = 30, seed: int = 0) -> int | None:
    """Smallest number of generic fingers (see :func:`generic_grasp`) whose servos control ``target`` independent
    entries of K_b under ``coupling`` (Table 3.3 for the defaults); None if not reached by ``max_fingers``."""
    for nf in range(1, max_fingers + 1):
        if controllable_dimension(generic_grasp(kind, nf, joints_per_finger, seed), coupling) >= target:
            return nf
    return None
