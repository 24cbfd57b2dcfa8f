"""The thesis's slip examples (Ex. 4.1–4.3) as grasps in SPEC conventions (thesis Appendix B).

The thesis writes contact quantities in axes whose normal points *out of* the object; SPEC §1 puts n into
the object. The contact frames below keep the thesis's l axis and flip m and n (a rotation by π about l),
so every contact vector, twist or wrench maps by T = diag(1, −1, −1, 1, −1, −1) (planar Ex. 4.2: the
thesis's (n, l, θ) become SPEC's (l, n, ω) = (l, −n, θ)). Appendices B.1 and B.3 also write forces *on
the finger* (δf = +K_p J δx), Ex. 4.3 forces on the object: the conversions are spelled out per example.
The fingers are given at the level the thesis gives them (K_p or J_θ and K_θ), through
:meth:`pingrasp.Grasp.from_matrices`; none of these grasps has a K_J (the thesis neglects it, B.1).

Examples
--------
Ex. 4.3's nominal forces in SPEC axes (the thesis's f_p1 = (−1, 0, −2, 0, 0, 0) with m and n flipped):

>>> g = example_4_3()
>>> [c.kind for c in g.contacts], g.contacts[0].force.tolist()
(['soft', 'soft'], [-1.0, 0.0, 2.0, 0.0])
>>> float(contact_map(np.eye(3), [1.0, 0, 0])[1, 5])   # v_m of a point at x = 1 under ω_z: +1
1.0
"""

from __future__ import annotations

import numpy as np

from ..analysis import unscaled
from ..grasp import Grasp
from ..spatial import skew

__all__ = ["example_4_1", "example_4_2", "example_4_3", "contact_map", "THESIS_TO_SPEC"]

#: Thesis contact axes (l, m, n outward) -> SPEC axes (l, −m, −n), on [f; m] or [v; ω].
THESIS_TO_SPEC = np.diag([1.0, -1, -1, 1, -1, -1])


def contact_map(axes, point) -> np.ndarray:
    """^P_BJ = [[Aᵀ, AᵀRᵀ], [0, Aᵀ]] (eq. 1.4) for contact axes A (columns l, m, n in B) at ``point``."""
    A = np.asarray(axes, dtype=float)
    R = skew(np.asarray(point, dtype=float))
    J = np.zeros((6, 6))
    J[:3, :3] = A.T
    J[:3, 3:] = A.T @ R.T
    J[3:, 3:] = A.T
    return J


def example_4_1(k=(1.0, 1.0, 1.0), f: float = 1.0, R: float = 1.0) -> Grasp:
    """Ex. 4.1: a ball of radius R held by three point fingers 120° apart on a great circle (Fig. 4.5, B.1).

    ``k``: the fingertip stiffness K_pᵢ in the thesis's contact axes, either (k11, k22, k33) (diagonal) or a
    symmetric 3×3 matrix; all three fingers alike. ``f``: the initial normal force of each finger. The
    thesis's Aᵢᵀ of B.1 give l = y for every finger and outward normals n₁ = x, n₂,₃ = (−1/2, 0, ∓√3/2).
    Each finger is one joint per contact component (J_θ = I on (l, m, n), so K_p = K_θ).
    """
    K_t = np.diag(k) if np.ndim(k) == 1 else np.asarray(k, dtype=float)
    T = THESIS_TO_SPEC[:3, :3]
    K_s = T @ K_t @ T
    s3 = np.sqrt(3.0) / 2
    A_T = [np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0.0]]).T]
    for j in (2, 3):
        A_T.append(np.array([[0, 1, 0], [(-1) ** j * s3, 0, -0.5], [-0.5, 0, (-1) ** (j - 1) * s3]]).T)
    J_B, J_theta = [], []
    for A in A_T:
        J_B.append(contact_map(A @ T, R * A[:, 2]))       # SPEC axes (l, −m, −n), point R·n_outward
        J_theta.append(np.eye(6)[:, :3])
    Kth = np.zeros((9, 9))
    for i in range(3):
        Kth[3 * i:3 * i + 3, 3 * i:3 * i + 3] = K_s
    g = Grasp.from_matrices(J_theta=J_theta, J_B=J_B, kinds=["point"] * 3, joint_stiffness=Kth,
                            forces=[[0.0, 0.0, f]] * 3)
    return g


def example_4_2(k_theta1: float = 1.0, k_theta2: float = 1.0, f_n: float = 1.0, w: float = 0.5) -> Grasp:
    """Ex. 4.2 (Fig. 4.7, B.3): a planar body held by two point fingers of two joints each, K_θ = diag(k_θ1, k_θ2)
    per finger, contact points 1 unit from the center, weight w.

    The thesis's (n, l, θ) Jacobians of B.3 are mapped to SPEC's (l, n, ω) = (l, −n, θ). Its initial forces
    f₁ = (f_n, w/2, 0), f₂ = (f_n, −w/2, 0) act on the fingers: on the object, in SPEC axes,
    (f_l, f_n) = (−w/2, f_n) and (w/2, f_n).
    """
    P = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1.0]])     # thesis (n, l, θ) -> SPEC (l, n, ω)
    J1 = np.array([[2, 1], [0, -1], [1, 1.0]])
    J2 = np.array([[-2, -1], [0, -1], [1, 1.0]])
    B1 = np.array([[-1, 0, 0], [0, -1, 1], [0, 0, 1.0]])
    B2 = np.array([[1, 0, 0], [0, 1, 1], [0, 0, 1.0]])
    K = np.diag([k_theta1, k_theta2, k_theta1, k_theta2])
    return Grasp.from_matrices(J_theta=[P @ J1, P @ J2], J_B=[P @ B1, P @ B2], kinds=["point", "point"],
                               joint_stiffness=K, forces=[[-w / 2, f_n], [w / 2, f_n]])


def example_4_3(half_width: float = 0.025) -> Grasp:
    """Ex. 4.3 (Fig. 4.8): two four-joint soft fingers on a block, K_θ = diag(2, 2, 2, 1.25) N·m per finger
    (eq. 4.24), the scaled fingertip stiffness K_p₁† of eq. 4.25 (r_c = 25 mm), initial forces (thesis axes,
    on the object) f_p1 = (−1, 0, −2, 0, 0, 0), f_p2 = (1, 0, −2, 0, 0, 0).

    Figure 4.8 is missing from the text; the geometry that reproduces the printed δf_p (for any
    ``half_width``): finger 1 at (−w, 0, 0) with thesis axes l = −y, m = z, n = −x (outward), finger 2 its
    mirror image at (w, 0, 0) with l = y, m = z, n = x, so K_p₂ = F K_p₁ F, F = diag(−1, 1, 1, ·, ·, −1) on
    (l, m, n, m_n). The finger Jacobians are not printed either: J_θ is chosen so that K_p = B⁻ᵀ K_θ B⁻¹ is
    eq. 4.25 (B = L K_θ^½ with L Lᵀ = K_p⁻¹ on the transmitted block).
    """
    Kd = np.zeros((6, 6))
    Kd[0, 0], Kd[0, 2], Kd[2, 0], Kd[1, 1], Kd[2, 2] = 3200, 3200, 3200, 5200, 6400
    Kd[1, 5] = Kd[5, 1] = Kd[5, 5] = 2000
    K1 = unscaled(Kd, 0.025)
    F = np.diag([-1.0, 1, 1, 1, 1, -1])
    T = THESIS_TO_SPEC
    rows = [0, 1, 2, 5]
    K_theta = np.diag([2.0, 2, 2, 1.25])
    J_theta, J_B = [], []
    axes = [np.column_stack([[0, -1, 0], [0, 0, 1], [-1, 0, 0]]), np.column_stack([[0, 1, 0], [0, 0, 1], [1, 0, 0]])]
    for i, K_t in enumerate((K1, F @ K1 @ F)):
        K_s = (T @ K_t @ T)[np.ix_(rows, rows)]
        L = np.linalg.cholesky(np.linalg.inv(K_s))
        B = L @ np.sqrt(K_theta)
        Jt = np.zeros((6, 4))
        Jt[rows] = B
        J_theta.append(Jt)
        J_B.append(T @ contact_map(axes[i], [(-1) ** (i + 1) * half_width, 0, 0]))
    forces = [T @ np.array([-1.0, 0, -2, 0, 0, 0]), T @ np.array([1.0, 0, -2, 0, 0, 0])]
    return Grasp.from_matrices(J_theta=J_theta, J_B=J_B, kinds=["soft", "soft"],
                               joint_stiffness=np.kron(np.eye(2), K_theta), forces=[f[rows] for f in forces])
