"""First-order variation of the grasp stiffness with the joints: ΔJ_θ, ∂J_θ/∂x, ΔK_p, ΔK_b, dK_e (thesis §3.6, A.7).

Definition (``stiffness_variation``). The grasp is moved along the joint path
``θ(t) = θ₀ + t·dθ`` (loops re-closed on their branch) with

* the **contact frames F_i attached to their links** (same placement on the parent joint), and the
  object contact frames re-placed to coincide with them, ``P_i(t) = F_i(θ(t))`` — the contact axes
  turn (and the contact point moves) with the fingertip;
* the **object pose** X_b, the **contact forces** f_i (numbers in the turning P_i axes), the
  structural compliances C_s,i (in F_i axes) and the joint stiffness K_θ **held fixed**.

Then, with the forward quantities of docs/exact-stiffness.md evaluated on that path,

``dK_p``
    ``d/dt K_p(t)`` in the turning contact coordinates (concatenated, as ``grasp_stiffness().K_p``).
    General form with structural compliance (the correct, symmetric version of eqs. 3.61/A.12)::

        H C_f Hᵀ = B C_θ Bᵀ + C̃,  K_c = (H C_f Hᵀ)⁻¹,  dB = H ΔJ_θ (eq. 3.57)
        dK_c = −K_c (dB C_θ Bᵀ + B C_θ dBᵀ) K_c = −(K_c dB B* + B*ᵀ dBᵀ K_c),  B* = C_θ Bᵀ K_c

    ``B*`` is the C_θ-weighted right inverse of B (B⁻¹ for square B and C_s = 0, where it reduces
    to the corrected eq. 3.61 of docs/thesis-errata.md E8 ``−(B⁻ᵀ ΔBᵀ K_p + K_p ΔB B⁻¹)``); redundant fingers need
    no other generalized inverse.
``dK_b``
    Eq. 3.62/A.14: ``Σ ^P_BJ_iᵀ dK_p ^P_BJ_i`` with ^P_B J_i **fixed**, as the thesis assumes
    (no sliding or rolling on the object: the transformation is constant relative to it).
``dK_b_moving``
    ``d/dt K_b(t)`` with ^P_B J_i(t) following the re-placed P_i(t):
    ``d(^P_BJ_i) = −ad(ξ_i) ^P_BJ_i``, ξ_i = J_θ,i dθ the fingertip twist in F_i coordinates.
``dK_e``
    ``d/dt K_e(t)``, the directional derivative of the exact K_e (docs/exact-stiffness.md §0) of the moved grasp.
    By differentiating ``K_e = W_xx − Nᵀ 𝒦⁻¹ N`` (docs/exact-stiffness.md §0)::

        dK_e = dW_xx − dNᵀ X − Xᵀ dN + Xᵀ d𝒦 X,   X = 𝒦⁻¹ N

    Every block derivative is analytic (ΔJ from Pinocchio's kinematic Hessians through the loop
    closures, d^P_BJ from the twist) except ``dG``, the derivative of the joint-space geometric
    stiffness, which needs third-order kinematics that Pinocchio does not provide: it is a
    Richardson-extrapolated central difference of the analytic G along dθ (error ~1e-10 relative).
``dK_J`` = ``dK_e − dK_b_moving``.

The model is that of docs/exact-stiffness.md: sticking contacts, locally flat object surfaces, no rolling.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from .errors import GraspWarning, InvalidGraspError, SingularConfigurationError
from .grasp import Grasp, MatrixGrasp, check_grasp
from .results import Result
from .spatial import twist_cross_matrix
from .stiffness import StiffnessTerms, contact_compliance, embed_contact_stiffness, joint_geometric_stiffness
from .io.arguments import check_bounded_array, check_flag, check_number
from .validation import check_array

__all__ = ["StiffnessVariation", "stiffness_variation", "corrected_delta_K_p", "jacobian_derivative_cartesian",
           "jacobian_change"]


# --------------------------------------------------------------------------------------------
# eqs. 3.57–3.61 as stand-alone matrix functions
# --------------------------------------------------------------------------------------------

def jacobian_change(dJ_dtheta: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
    """ΔJ_θ = Σ_k ∂J_θ/∂θ_k dθ_k (eq. 3.57).

    Parameters
    ----------
    dJ_dtheta : (r, m, m) array, ``[:, j, k] = ∂J[:, j]/∂θ_k``
        e.g. :meth:`pingrasp.Hand.fingertip_jacobian_derivative`.
    dtheta : (m,) array
    """
    dJ_dtheta = np.asarray(dJ_dtheta, dtype=float)
    dtheta = check_array(dtheta, "dtheta", (dJ_dtheta.shape[2],))
    return np.einsum("ajk,k->aj", dJ_dtheta, dtheta)


def jacobian_derivative_cartesian(dJ_dtheta: np.ndarray, J: np.ndarray, overconstrained: str = "raise",
                                  rcond: float = 1e-10) -> np.ndarray:
    """∂J_θ/∂x = ∂J_θ/∂θ · J* (eq. 3.60), from ∂J/∂θ = ∂J/∂x · J (eq. 3.59).

    Parameters
    ----------
    dJ_dtheta : (r, m, m) array
        ``[:, j, l] = ∂J[:, j]/∂θ_l``.
    J : (r, m) array
        The Jacobian whose rows are the Cartesian coordinates x (for a grasp: the transmitted rows
        B = H J_θ, footnote 6 of §3.6: dx_tr = B δθ).
    overconstrained : {"raise", "least_norm"}
        What to do when J has rank < r (more constrained coordinates than independent joint
        motions: eq. 3.59 has no exact solution). ``"least_norm"`` returns the Moore–Penrose
        estimate ∂J/∂θ · J⁺.

    Returns
    -------
    (r, m, r) array ``[:, j, k] = ∂J[:, j]/∂x_k``. For a square invertible J, J* = J⁻¹ (Example 3.5);
    for redundant fingers (rank r < m) J* = J⁺ = Jᵀ(JJᵀ)⁻¹, the minimum-norm right inverse.

    Raises
    ------
    SingularConfigurationError
        J is rank-deficient in its rows and ``overconstrained="raise"``.
    """
    J = check_array(J, "J")
    dJ_dtheta = np.asarray(dJ_dtheta, dtype=float)
    r, m = J.shape
    if dJ_dtheta.shape != (r, m, m):
        raise InvalidGraspError(f"dJ_dtheta must have shape ({r}, {m}, {m}) for J of shape {J.shape}, "
                                f"got {dJ_dtheta.shape}")
    s = np.linalg.svd(J, compute_uv=False)
    rank = int((s > rcond * max(s.max(initial=0.0), 1e-300)).sum())
    if rank < r:
        if overconstrained == "raise":
            raise SingularConfigurationError(
                f"J has rank {rank} < {r} rows: the finger is over-constrained (or singular), so ∂J/∂x of eq. 3.60 "
                "does not exist; pass overconstrained='least_norm' for the least-norm estimate, or use a contact "
                "kind that transmits fewer components")
        if overconstrained != "least_norm":
            raise InvalidGraspError(f"overconstrained must be 'raise' or 'least_norm', got {overconstrained!r}")
    Jstar = np.linalg.pinv(J, rcond=rcond)
    return np.einsum("ajl,lk->ajk", dJ_dtheta, Jstar)


def corrected_delta_K_p(B: np.ndarray, dB: np.ndarray, K_theta: np.ndarray,
                        C_tilde: np.ndarray | None = None) -> np.ndarray:
    """ΔK_c, the first-order change of (B C_θ Bᵀ + C̃)⁻¹ for B → B + dB (eq. 3.61/A.12, corrected).

    ``−(K_c dB B* + B*ᵀ dBᵀ K_c)`` with ``K_c = (B C_θ Bᵀ + C̃)⁻¹`` and ``B* = C_θ Bᵀ K_c``. For square
    B and C̃ = 0 this is the corrected (docs/thesis-errata.md E8) ``ΔK_p = −(B⁻ᵀ ΔBᵀ K_p + K_p ΔB B⁻¹)``: the printed eq. 3.61 is
    not symmetric. Transmitted coordinates (n × n); ``K_p = Hᵀ K_c H``.
    """
    B = check_array(B, "B")
    n, m = B.shape
    dB = check_array(dB, "dB", (n, m))
    K_theta = check_array(K_theta, "K_theta", (m, m))
    C_t = np.zeros((n, n)) if C_tilde is None else check_array(C_tilde, "C_tilde", (n, n))
    M = contact_compliance(B, K_theta, C_t)
    try:
        Kc = np.linalg.inv(M)
    except np.linalg.LinAlgError:
        raise SingularConfigurationError("B C_θ Bᵀ + C̃ is singular: the contact components are not all "
                                         "transmitted; add structural compliance or move off the singularity") from None
    Bstar = np.linalg.solve(K_theta, B.T) @ Kc
    dK = -(Kc @ dB @ Bstar + Bstar.T @ dB.T @ Kc)
    return 0.5 * (dK + dK.T)


# --------------------------------------------------------------------------------------------
# grasp-level variation
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class StiffnessVariation(Result):
    """Result of :func:`stiffness_variation` (definitions in the module docstring).

    Attributes
    ----------
    dtheta : (m,) array
        The joint change, over ``grasp.joint_names``.
    dJ_theta : (n_c, 6, m) array
        ΔJ_θ,i (eq. 3.57) of each contact frame, LOCAL (F_i) axes, columns ``grasp.joint_names``.
    dB : (n, m) array
        ΔB = H ΔJ_θ on the transmitted rows.
    dK_p : array like ``grasp_stiffness().K_p`` (6n_c × 6n_c; planar 3n_c × 3n_c)
    dK_b, dK_b_moving, dK_e, dK_J : (6, 6) arrays (planar (3, 3)), B coordinates
    dJ_B : (n_c, 6, 6) array
        d(^P_B J_i) of the re-placed contact frames (zero in eq. 3.62's convention).
    condition : dict
        cond(B_i) per contact label (:attr:`Grasp.jacobian_condition`).
    B_blocks, dB_dtheta : lists
        Per contact: B_i = H_i J_θ,i on its own joints (n_i × m_i) and ∂B_i/∂θ (n_i, m_i, m_i), the
        inputs of :meth:`dJ_dx`.
    """

    dtheta: np.ndarray
    dJ_theta: np.ndarray
    dB: np.ndarray
    dK_p: np.ndarray
    dK_b: np.ndarray
    dK_b_moving: np.ndarray
    dK_e: np.ndarray
    dK_J: np.ndarray
    dJ_B: np.ndarray
    condition: dict
    B_blocks: list = field(repr=False)
    dB_dtheta: list = field(repr=False)

    def dJ_dx(self, contact: int = 0, overconstrained: str = "raise") -> np.ndarray:
        """∂B_i/∂x_tr = ∂B_i/∂θ · B_i* (eq. 3.60) of one contact, (n_i, m_i, n_i); see
        :func:`jacobian_derivative_cartesian` (raises for over-constrained fingers by default)."""
        return jacobian_derivative_cartesian(self.dB_dtheta[contact], self.B_blocks[contact], overconstrained)

    _private_fields = ("B_blocks", "dB_dtheta")


def _parse_dtheta(grasp, dtheta) -> np.ndarray:
    m = grasp.n_joints
    if isinstance(dtheta, Mapping):
        out = np.zeros(m)
        for name, val in dtheta.items():
            if name not in grasp.joint_names:
                raise InvalidGraspError(f"dtheta names joint {name!r}, which is not one of the grasp's joints "
                                        f"{list(grasp.joint_names)}")
            out[grasp.joint_names.index(name)] = check_number(val, f"dtheta[{name!r}]")
        return out
    return check_bounded_array(dtheta, f"dtheta (over grasp.joint_names {list(grasp.joint_names)})", (m,))


def stiffness_variation(grasp, dtheta, *, cond_warn: float = 1e4, third_order_step: float = 2e-4,
                        geometric: bool = True) -> StiffnessVariation:
    """First-order change of K_p, K_b and K_e for a joint change dθ (thesis §3.6, eqs. 3.57–3.62, A.7).

    Parameters
    ----------
    grasp : Grasp or MatrixGrasp
        A MatrixGrasp needs ``jacobian_derivatives`` (its ^P_B J are fixed: dK_b_moving = dK_b, and
        dK_e is computed without the third-order term, which matrices cannot supply).
    dtheta : (m,) array_like over ``grasp.joint_names``, or dict name -> rad (missing joints 0)
    cond_warn : float
        Warn (:class:`GraspWarning`) when a contact's cond(B_i) exceeds it: near a singular
        configuration K and ΔK grow like 1/σ_min² and the first-order estimate is valid only for
        very small dθ (§3.6: "larger errors when the configuration is nearly singular").
    third_order_step : float
        Joint step (rad, along dθ/|dθ|) of the central difference of G used for dK_e.
    geometric : bool
        False skips dK_e (dK_e = dK_J = NaN) and the second evaluation of the kinematics.

    Returns
    -------
    StiffnessVariation
        Linear in dθ. See the module docstring for the precise definitions of each field.

    Raises
    ------
    SingularConfigurationError
        ``B C_θ Bᵀ + C̃`` is singular (locked rigid contacts), or a perturbed loop cannot be closed.

    Examples
    --------
    >>> import numpy as np, pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> q = {"left_theta1": np.radians(57.0), "left_theta2": 0.0}
    >>> g = pg.Grasp(hand, q, None, [pg.Contact(finger="left", kind="point", normal=[0, 1])], np.diag([1.43, 1.51]))
    >>> v = stiffness_variation(g, [1e-3, 0.0])
    >>> bool(np.allclose(v.dK_p, v.dK_p.T))
    True
    """
    check_grasp(grasp, "stiffness_variation")
    dth = _parse_dtheta(grasp, dtheta)
    cond_warn = check_number(cond_warn, "cond_warn", positive=True, allow_inf=True)
    third_order_step = check_number(third_order_step, "third_order_step", positive=True, maximum=1.0)
    geometric = check_flag(geometric, "geometric")
    is_matrix = isinstance(grasp, MatrixGrasp)
    if grasp.contact_jacobian_derivatives is None:
        raise InvalidGraspError("stiffness_variation on Grasp.from_matrices needs jacobian_derivatives "
                                "(∂J_θ,i/∂θ in contact axes)")
    J, dJ = grasp.contact_jacobians, grasp.contact_jacobian_derivatives
    terms = StiffnessTerms(grasp, grasp.contact_matrices, J, dJ)
    const = terms.const
    nc, _, m = J.shape
    K_theta = np.asarray(grasp.joint_stiffness)
    C_theta = np.linalg.inv(K_theta)

    # eq. 3.57: ΔJ_θ (LOCAL axes, total derivative through the loop closures)
    dJ_dir = np.einsum("iajk,k->iaj", dJ, dth)
    dB = const.signs[:, None] * dJ_dir.reshape(6 * nc, m)[const.rows]
    B, D, Ct = terms.B, terms.D, terms.C

    # general K_p form (eq. 3.21) and its first-order change (corrected eq. 3.61)
    M = contact_compliance(B, K_theta, Ct)
    try:
        np.linalg.cholesky(M)                # K_p exists only for M ≻ 0 (else the contacts lock)
    except np.linalg.LinAlgError:
        raise SingularConfigurationError(terms.locking_message()) from None
    Kc = np.linalg.inv(M)
    dM = dB @ C_theta @ B.T
    dM = dM + dM.T
    dKc = -Kc @ dM @ Kc
    dKc = 0.5 * (dKc + dKc.T)
    dK_p = embed_contact_stiffness(dKc, const.H, const.P)
    dK_b6 = D.T @ dKc @ D                                            # eq. 3.62, ^P_B J fixed

    # moving contact frames: d(^P_B J_i) = −ad(ξ_i) ^P_B J_i, ξ_i = J_i dθ
    A = const.A
    if is_matrix:
        dA = np.zeros_like(A)
    else:
        dA = -twist_cross_matrix(J @ dth) @ A
    dD = const.signs[:, None] * dA.reshape(6 * nc, 6)[const.rows]
    Kb_y = Kc @ D
    dK_b_moving6 = dK_b6 + dD.T @ Kb_y + Kb_y.T @ dD

    # dK_e by differentiating K_e = W_xx − Nᵀ 𝒦⁻¹ N
    if geometric:
        dG = _dG_matrix(J, dJ_dir, const) if is_matrix else _dG(grasp, terms, dth, third_order_step)
        dK_e = terms.object_coordinates(_dK_e(terms, K_theta, J, dJ_dir, dA, dB, dD, dG))
        dK_J = dK_e - terms.object_coordinates(dK_b_moving6)
    else:
        shape = (3, 3) if terms.planar else (6, 6)
        dK_e = dK_J = np.full(shape, np.nan)
    B_blocks, dB_dth, cond = _contact_blocks(grasp, const, B, dJ)
    worst = max(cond, key=cond.get)
    if cond[worst] > cond_warn:
        warnings.warn(f"contact {worst} is near a singular configuration (cond(B) = {cond[worst]:.3g} > {cond_warn:g}): "
                      "K and ΔK grow like 1/σ_min² and the first-order ΔK holds only for very small dθ",
                      GraspWarning, stacklevel=2)

    return StiffnessVariation(dtheta=dth, dJ_theta=dJ_dir, dB=dB, dK_p=dK_p, dK_b=terms.object_coordinates(dK_b6),
                              dK_b_moving=terms.object_coordinates(dK_b_moving6), dK_e=dK_e, dK_J=dK_J, dJ_B=dA,
                              condition=cond, B_blocks=B_blocks, dB_dtheta=dB_dth)


def _dG(grasp: Grasp, terms: StiffnessTerms, dth: np.ndarray, step: float) -> np.ndarray:
    """dG/dt along θ₀ + t dθ: Richardson-extrapolated central difference of the analytic G (the third-order
    kinematics ∂T/∂θ are not available from Pinocchio); F_i placements and wrenches fixed."""
    nrm = np.linalg.norm(dth)
    m = grasp.n_joints
    if nrm == 0.0:
        return np.zeros((m, m))
    const = terms.const

    def G_at(t):
        J, dJ = grasp.contact_jacobians_at(grasp.configuration_at(t * dth))
        G = joint_geometric_stiffness(const, J, dJ)
        return 0.5 * (G + G.T)

    h = step / nrm
    d1 = (G_at(h) - G_at(-h)) / (2 * h)
    d2 = (G_at(h / 2) - G_at(-h / 2)) / h
    return (4 * d2 - d1) / 3


def _dK_e(terms: StiffnessTerms, K_theta, J, dJ_dir, dA, dB, dD, dG) -> np.ndarray:
    """dK_e = dW_xx − dNᵀ X − Xᵀ dN + Xᵀ d𝒦 X with X = 𝒦⁻¹ N (6×6; module docstring and docs/exact-stiffness.md
    eq. 9.4)."""
    const = terms.const
    nc, _, m = J.shape
    A, Gam = const.A, const.Gam
    symG = 0.5 * (Gam + Gam.transpose(0, 2, 1))
    dW_xx = np.einsum("iba,ibc,icd->ad", dA, symG, A) + np.einsum("iba,ibc,icd->ad", A, symG, dA)
    Jf = J.reshape(6 * nc, m)
    dJf = dJ_dir.reshape(6 * nc, m)
    dW_tx = dJf.T @ const.negGamA - Jf.T @ (Gam @ dA).reshape(6 * nc, 6)
    dN = np.vstack([dW_tx, -dD])
    Kkt = terms.kkt_matrix(K_theta)
    dKkt = np.zeros_like(Kkt)
    dKkt[:m, :m] = dG
    dKkt[:m, m:] = dB.T
    dKkt[m:, :m] = dB
    try:
        X = np.linalg.solve(Kkt, terms.N)
    except np.linalg.LinAlgError:
        raise SingularConfigurationError(terms.locking_message()) from None
    dKe6 = dW_xx - dN.T @ X - X.T @ dN + X.T @ dKkt @ X
    return 0.5 * (dKe6 + dKe6.T)


def _dG_matrix(J, dJ_dir, const) -> np.ndarray:
    """dG of a matrix grasp: matrices carry no third-order data, so only the terms that first and second
    derivatives give."""
    nc, _, m = J.shape
    Gam = const.Gam
    Jf, dJf = J.reshape(6 * nc, m), dJ_dir.reshape(6 * nc, m)
    X1 = dJf.T @ (Gam @ J).reshape(6 * nc, m) + Jf.T @ (Gam @ dJ_dir).reshape(6 * nc, m)
    return 0.5 * (X1 + X1.T)


def _contact_blocks(grasp, const, B, dJ):
    """Per contact: B_i = H_i J_θ,i on its own joints, ∂B_i/∂θ (the inputs of eq. 3.60) and cond(B_i)."""
    B_blocks, dB_dth, cond = [], [], {}
    r = 0
    for i, s in enumerate(grasp.contacts):
        n_i = s.H.shape[0]
        cols = [grasp.joint_names.index(j) for j in s.joint_names]
        rows = const.rows[r:r + n_i] - 6 * i
        sg = const.signs[r:r + n_i]
        Bi = B[r:r + n_i][:, cols]
        B_blocks.append(Bi)
        dB_dth.append(sg[:, None, None] * dJ[i][rows][:, cols][:, :, cols])
        sv = np.linalg.svd(Bi, compute_uv=False)
        cond[s.label] = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
        r += n_i
    return B_blocks, dB_dth, cond
