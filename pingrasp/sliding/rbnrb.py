"""Rigid-body (RB) and non-rigid-body (NRB) parts of the contacts' motions (thesis §6.3, Appendix D.1–D.2).

For n contacts of a planar grasp, stack each contact's twist components that the contact transmits: all of
(v_x, v_y, ω_z) for a soft finger, (v_x, v_y) for a point finger (the selection H of eq. 3.6). The object's
twist t at the reference point (0, 0) maps to the contacts by J_c = H ^P_B J (eq. 6.6), J_c t = the object's
twists at the contacts (here in world axes: ^P_B J_i = A_i with A_i t = (v + ω ẑ × p_i, ω)).

* The **weighted pseudo-inverse** J_c* = (J_cᵀ W J_c)⁻¹ J_cᵀ W (eq. 6.7) with the weighting matrix of D.1,
  W = blockdiag(H W_i Hᵀ): W_i = diag(I, −R_i²) (eq. D.2; R_i = skew(r_i), r_i the contact from the
  reference point; in the plane −R_i² restricted to ω_z is |r_i|²) or diag(I, r_c² I) (eq. D.3).
* Any stacked contact-velocity vector X splits into RB = J_c J_c* X (a rigid motion of the contacts) and
  NRB = X − RB (no net rigid motion, J_c* NRB = 0; Definition 6.1). RB and NRB are W-orthogonal (Theorem 6.2)
  and ½XᵀWX = ½RBᵀW RB + ½NRBᵀW NRB (eq. 6.28).
* **Minimising g** (eqs. 6.18–6.24): with finger velocities V and slips V_slip, v'_b = J_c* H V_slip solves
  J_cᵀW(J_c v'_b − H V_slip) = 0 (6.24); then RB V_slip = J_c v'_b (6.26), RB V = V + V_slip − J_c v'_b
  (6.25), v_h = J_c* RB V (Definition 6.2) and v_b = v_h + v'_b (Definition 6.3).

Sign: the thesis's v_slip is the object's motion relative to the finger (eq. 6.4: v_i = J v_b − v_slip,i);
pingrasp's slip twist ξ_i (SPEC §6) is the finger relative to the object, so V_slip = −ξ here.
The thesis's Ex. 6.4 (eqs. 6.40–6.42 and D.4) is reproduced by the D.2 weights, not by D.3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidGraspError
from ..results import Result
from ..io.arguments import check_bounded_array, check_number

__all__ = ["weighting_matrix", "contact_jacobian", "weighted_pseudo_inverse", "rbnrb_decomposition",
           "RBNRBDecomposition", "minimize_g", "GMinimization"]


def _kinds(kinds, n: int) -> list[str]:
    if kinds is None:
        return ["soft"] * n
    if isinstance(kinds, str):
        kinds = [kinds] * n
    if not isinstance(kinds, (list, tuple, np.ndarray)) or np.ndim(kinds) != 1:
        raise InvalidGraspError(f"kinds must be 'soft' or 'point' or one of them per contact, got {kinds!r:.60}")
    kinds = list(kinds)
    if len(kinds) != n or any(not isinstance(k, str) or k not in ("soft", "point") for k in kinds):
        raise InvalidGraspError(f"kinds must be 'soft' or 'point' (one for all contacts or one per contact, "
                                f"n = {n}), got {kinds!r}")
    return kinds


def _points(points) -> np.ndarray:
    p = check_bounded_array(points, "points", (None, 2))
    if len(p) == 0:
        raise InvalidGraspError("points must hold at least one contact point, got shape 0x2")
    return p


def contact_jacobian(points, kinds=None) -> np.ndarray:
    """J_c = H ^P_B J (eq. 6.6) for planar contacts at ``points`` (n, 2) about (0, 0), world axes.

    Rows per contact: (v_x, v_y, ω_z) of the object at p_i for "soft", (v_x, v_y) for "point".

    Examples
    --------
    >>> contact_jacobian([[0.0, 2.0]], "soft")
    array([[ 1.,  0., -2.],
           [ 0.,  1.,  0.],
           [ 0.,  0.,  1.]])
    """
    p = _points(points)
    rows = []
    for (x, y), k in zip(p, _kinds(kinds, len(p))):
        A = np.array([[1.0, 0.0, -y], [0.0, 1.0, x], [0.0, 0.0, 1.0]])
        rows.append(A if k == "soft" else A[:2])
    return np.vstack(rows)


def weighting_matrix(points, kinds=None, r_c: float | None = None) -> np.ndarray:
    """The concatenated weighting matrix W of eq. D.1, restricted to the transmitted components.

    ``r_c=None``: eq. D.2, W_i = diag(I, −R_i²), i.e. diag(1, 1, |r_i|²) in the plane (r_i = p_i, the contact
    from the reference point (0, 0)); a number: eq. D.3, diag(1, 1, r_c²). Point contacts keep (1, 1).

    Examples
    --------
    >>> weighting_matrix([[3.0, 4.0], [0.0, -1.0]]).diagonal().tolist()
    [1.0, 1.0, 25.0, 1.0, 1.0, 1.0]
    >>> weighting_matrix([[3.0, 4.0]], r_c=0.5).diagonal().tolist()
    [1.0, 1.0, 0.25]
    """
    p = _points(points)
    r_c = None if r_c is None else check_number(r_c, "r_c", positive=True)
    d = []
    for (x, y), k in zip(p, _kinds(kinds, len(p))):
        d += [1.0, 1.0] + ([x * x + y * y if r_c is None else float(r_c) ** 2] if k == "soft" else [])
    return np.diag(d)


def weighted_pseudo_inverse(J, W) -> np.ndarray:
    """(Jᵀ W J)⁻¹ Jᵀ W (eq. 6.7): the left inverse that returns the minimum-W-norm fit (D.2).

    Examples
    --------
    >>> weighted_pseudo_inverse(np.array([[1.0], [1.0]]), np.diag([1.0, 3.0])).tolist()
    [[0.25, 0.75]]
    """
    J = check_bounded_array(J, "J", (None, None))
    W = check_bounded_array(W, "W", (J.shape[0], J.shape[0]))
    G = J.T @ W @ J
    ev = np.linalg.eigvalsh(0.5 * (G + G.T))
    if ev[0] <= 1e-12 * max(ev[-1], 1e-300):
        raise InvalidGraspError("JᵀWJ is singular: the contacts (with these weights) do not determine a rigid "
                                "twist; a D.2 weight vanishes for a soft contact at the reference point, and "
                                "point contacts need two distinct points")
    return np.linalg.solve(G, J.T @ W)


def _setup(points, kinds, r_c):
    p = _points(points)
    k = _kinds(kinds, len(p))
    J = contact_jacobian(p, k)
    W = weighting_matrix(p, k, r_c)
    return p, k, J, W, weighted_pseudo_inverse(J, W)


def _stack(x, name: str, p: np.ndarray, kinds: list[str]) -> np.ndarray:
    """(n, 3) per-contact twists -> the stacked transmitted components (H x)."""
    a = check_bounded_array(x, name, (len(p), 3))
    return np.concatenate([row if k == "soft" else row[:2] for row, k in zip(a, kinds)])


def _unstack(x: np.ndarray, kinds: list[str]) -> np.ndarray:
    out, i = np.zeros((len(kinds), 3)), 0
    for j, k in enumerate(kinds):
        m = 3 if k == "soft" else 2
        out[j, :m] = x[i:i + m]
        i += m
    return out


@dataclass(frozen=True, eq=False)
class RBNRBDecomposition(Result):
    """RB/NRB split of per-contact twists (:func:`rbnrb_decomposition`).

    rb, nrb : (n, 3) parts (point contacts' ω_z entries are 0: not transmitted); twist : (3,) the rigid twist
    at (0, 0) whose contact twists are rb (J_c* X); W, J, pinv : the weighting matrix, J_c and J_c*;
    orthogonality : rbᵀ W nrb (0 by Theorem 6.2).
    """

    rb: np.ndarray
    nrb: np.ndarray
    twist: np.ndarray
    W: np.ndarray
    J: np.ndarray
    pinv: np.ndarray
    orthogonality: float


def rbnrb_decomposition(points, twists, kinds=None, r_c: float | None = None) -> RBNRBDecomposition:
    """Split per-contact twists (n, 3) into rigid-body and non-rigid-body parts (Definition 6.1, eq. 6.13).

    Examples
    --------
    Two soft contacts moving apart along x: no rigid part at all (a pure NRB motion).

    >>> d = rbnrb_decomposition([[-1.0, 0.0], [1.0, 0.0]], [[-1.0, 0, 0], [1.0, 0, 0]])
    >>> bool(np.abs(d.rb).max() < 1e-15), d.nrb[:, 0].tolist()
    (True, [-1.0, 1.0])
    """
    p, k, J, W, P = _setup(points, kinds, r_c)
    X = _stack(twists, "twists", p, k)
    t = P @ X
    rb = J @ t
    nrb = X - rb
    return RBNRBDecomposition(rb=_unstack(rb, k), nrb=_unstack(nrb, k), twist=t, W=W, J=J, pinv=P,
                              orthogonality=float(rb @ W @ nrb))


@dataclass(frozen=True, eq=False)
class GMinimization(Result):
    """The minimisation of g (eqs. 6.18–6.28) for given finger twists and slips (:func:`minimize_g`).

    v_b_prime : v'_b (eq. 6.24); v_h : the fingers' common rigid motion (Definition 6.2); v_b : v_h + v'_b;
    rb_v, nrb_v, rb_slip, nrb_slip : (n, 3) parts of V and of the thesis's V_slip = −slip (eqs. 6.25, 6.26;
    nrb_v + nrb_slip = 0 is eq. 6.15); g : ½ NRBᵀ W NRB (eq. 6.19); E : ½ VᵀWV = ½ RBᵀW RB + g (eq. 6.28);
    compatibility : |J_c v_b − H(V + V_slip)| (0 when the slips are those of a rigid object, eq. 6.5).
    """

    v_b_prime: np.ndarray
    v_h: np.ndarray
    v_b: np.ndarray
    rb_v: np.ndarray
    nrb_v: np.ndarray
    rb_slip: np.ndarray
    nrb_slip: np.ndarray
    g: float
    E: float
    compatibility: float


def minimize_g(points, finger_twists, slip, kinds=None, r_c: float | None = None) -> GMinimization:
    """Solve eq. 6.24 for v'_b and the RB/NRB motions (eqs. 6.25, 6.26) of the given finger twists and slips.

    ``slip`` is pingrasp's slip twist ξ_i (finger relative to object at p_i, SPEC §6); the thesis's
    V_slip = −ξ. Weights: D.2 (``r_c=None``) or D.3.

    Examples
    --------
    The symmetric business card (Ex. 6.3) with r = 1, v = 1, λ cot ψ = 1: ω = −v/(r + λ cot ψ) = −0.5.

    >>> om = -0.5
    >>> V = [[1.0, 0, 0], [-1.0, 0, 0]]                        # fingers at (0, ±1) moving ±x
    >>> xi = [[1 + om, 0, -om], [-1 - om, 0, -om]]             # finger twist minus the card's at the contact
    >>> m = minimize_g([[0, 1], [0, -1]], V, xi)
    >>> m.v_b.tolist(), round(m.compatibility, 12)
    ([0.0, 0.0, -0.5], 0.0)
    """
    p, k, J, W, P = _setup(points, kinds, r_c)
    V = _stack(finger_twists, "finger_twists", p, k)
    Vs = -_stack(slip, "slip", p, k)
    vbp = P @ Vs                                   # eq. 6.24
    rb_slip = J @ vbp                              # eq. 6.26
    rb_v = V + Vs - J @ vbp                        # eq. 6.25
    v_h = P @ rb_v                                 # Definition 6.2 (rb_v = J v_h when V + V_slip is rigid)
    v_b = v_h + vbp                                # Definition 6.3
    nrb_v, nrb_slip = V - rb_v, Vs - rb_slip
    g = 0.5 * float(nrb_v @ W @ nrb_v)
    return GMinimization(v_b_prime=vbp, v_h=v_h, v_b=v_b, rb_v=_unstack(rb_v, k), nrb_v=_unstack(nrb_v, k),
                         rb_slip=_unstack(rb_slip, k), nrb_slip=_unstack(nrb_slip, k), g=g,
                         E=0.5 * float(V @ W @ V), compatibility=float(np.linalg.norm(J @ v_b - (V + Vs))))
