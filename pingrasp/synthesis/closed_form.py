"""The thesis's closed-form reverse procedure (§3.5.1, §3.5.3; eqs. 3.49, 3.53, 3.56, A.8): a baseline for
:func:`pingrasp.synthesize`.

Examples
--------
>>> from pingrasp.synthesis import generic_grasp
>>> import pingrasp as pg
>>> g = generic_grasp("complete", 2, compliance=0.01)
>>> r = closed_form_synthesis(g, pg.grasp_stiffness(g).K_e)
>>> r.method, r.positive_definite in (True, False), r.status in ("exact", "inexact", "indefinite", "ill_posed")
('3.56', True, True)
>>> D = np.vstack([np.eye(3), np.eye(3)])                  # two rigid point contacts seen from B
>>> K_p = minimum_norm_contact_stiffness(D, np.eye(3))
>>> bool(np.allclose(D.T @ K_p @ D, np.eye(3)))           # eq. 3.53 reproduces K_b
True
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidGraspError
from ..spatial import PLANAR_TWIST_ROWS
from ..stiffness import stiffness_terms
from ..validation import check_symmetric
from .arguments import check_real
from .objective import Objective
from .result import ClosedFormResult
from .tolerances import TOLERANCES

__all__ = ["minimum_norm_contact_stiffness", "closed_form_synthesis"]

#: K_θ is positive definite when λ_min > 1e-12 |λ_max| (below that it is numerically singular)
_PD_RTOL = 1e-12


def minimum_norm_contact_stiffness(D: np.ndarray, K_b: np.ndarray) -> np.ndarray:
    """Eq. 3.53: the minimum-Frobenius-norm K_p with Dᵀ K_p D = K_b, K_p = D (DᵀD)⁻¹ K_b (DᵀD)⁻¹ Dᵀ.

    D stacks the transmitted rows H ^P_B J of all contacts, so K_p satisfies the contact constraints of
    §3.5.1 by construction; a singular DᵀD (not force closure) uses the pseudo-inverse (eq. 3.52)."""
    Dp = np.linalg.pinv(D)
    Kp = Dp.T @ K_b @ Dp
    return 0.5 * (Kp + Kp.T)


def _joint_stiffness(terms, Kp: np.ndarray, method: str) -> np.ndarray:
    """Step 3: K_θ from K_p by eq. 3.56 (C_θ = B*(K_p⁻¹ − C̃)B*ᵀ) or A.8 (K_θ = [B* Ω B*ᵀ]⁻¹ − Bᵀ C̃⁻¹ B)."""
    B, Ct = terms.B, terms.C
    Bp = np.linalg.pinv(B)
    if method == "3.56":
        Cf = np.linalg.pinv(Kp, hermitian=True)
        C_theta = Bp @ (Cf - Ct) @ Bp.T
        C_theta = 0.5 * (C_theta + C_theta.T)
        K_theta = np.linalg.pinv(C_theta, hermitian=True)
    else:
        try:
            Cti = np.linalg.inv(Ct)
        except np.linalg.LinAlgError:
            raise InvalidGraspError("method 'A.8' needs invertible contact structural compliance H C_s Hᵀ; "
                                    "use method='3.56' for rigid contacts") from None
        Omega = Ct - Ct @ Kp @ Ct
        K_theta = np.linalg.pinv(Bp @ Omega @ Bp.T, hermitian=True) - B.T @ Cti @ B
    return 0.5 * (K_theta + K_theta.T)


def closed_form_synthesis(grasp, K_desired, method: str = "3.56", r_c=None, K_p=None) -> ClosedFormResult:
    """The thesis's closed-form reverse procedure (§3.5.1, §3.5.3): a baseline for :func:`pingrasp.synthesize`.

    1. K_b = K_e^d − K_J (eq. 3.35 backwards), with K_J at the grasp's own K_θ (exact when K_J does not
       depend on K_θ: no redundancy, or zero preload).
    2. K_p: minimum norm (eq. 3.53) in transmitted contact coordinates.
    3. K_θ: ``method="3.56"``: C_θ = B* (K_p⁻¹ − C̃) B*ᵀ (eqs. 3.54–3.56, K_p inverted on its non-singular
       subspace; works for rigid contacts); ``method="A.8"``: K_θ = [B* Ω B*ᵀ]⁻¹ − Bᵀ C̃⁻¹ B with
       Ω = C̃ − C̃ K_p C̃ (eqs. 3.47, 3.49, A.8; needs C̃ invertible).

    The result is generally full (no coupling pattern) and may be indefinite (eq. 3.46):
    ``positive_definite`` says whether it is a valid servo setting, ``status`` whether its forward K_e
    reproduces the target.

    ``K_p`` (n × n, transmitted contact coordinates) replaces step 2 by a contact stiffness of your choice
    (the thesis's A.4.4 constructs one satisfying eqs. 3.47–3.48); step 3 then inverts it exactly when it is
    the K_p of some K_θ and B has full column rank.
    """
    if method not in ("3.56", "A.8"):
        raise InvalidGraspError(f"method must be '3.56' or 'A.8', got {method!r}")
    terms = stiffness_terms(grasp)
    d = 3 if terms.planar else 6
    K_d = check_symmetric(check_real(K_desired, "K_desired"), "K_desired", d)
    K_g = np.asarray(grasp.joint_stiffness, float)
    K_e0, _, _, _ = terms.solve(K_g, geometric=True)
    K_b0, _, _, _ = terms.solve(K_g, geometric=False)
    K_b = K_d - (K_e0 - K_b0)
    Dm = terms.D[:, PLANAR_TWIST_ROWS] if terms.planar else terms.D
    if K_p is None:
        Kp = minimum_norm_contact_stiffness(Dm, K_b)
    else:
        Kp = check_symmetric(check_real(K_p, "K_p"), "K_p", Dm.shape[0])
    K_theta = _joint_stiffness(terms, Kp, method)
    lam = np.linalg.eigvalsh(K_theta)
    pd = bool(lam[0] > _PD_RTOL * max(abs(lam[-1]), 1e-300))
    K_e, rel, status = None, None, "indefinite"
    message = (f"K_theta is indefinite (lambda_min {lam[0]:.3g}): not a valid servo setting (eq. 3.46); "
               "pingrasp.synthesize finds the closest positive definite one")
    if pd:
        ob = Objective(grasp, K_d, r_c, None, terms)
        ev = ob.evaluate(K_theta)
        status = "ill_posed"
        message = "K_theta is positive definite but the forward problem is singular or not a stable minimum there"
        if ev is not None and ev.well_posed:
            K_e = ev.K_e
            rel = float(np.sqrt(ev.fit / ob.target_norm2)) if ob.target_norm2 > 0 else None
            exact = rel <= TOLERANCES.exact if rel is not None else ev.fit == 0.0
            status = "exact" if exact else "inexact"
            size = f"relative residual {rel:.3g}" if rel is not None else f"fit {ev.fit:.3g} to the zero target"
            message = (f"K_theta reproduces the target ({size})" if exact else
                       f"K_theta is positive definite but its forward K_e misses the target ({size}): K_J depends on "
                       "K_theta, or the target is not reachable")
    return ClosedFormResult(K_p=Kp, K_b=K_b, K_theta=K_theta, positive_definite=pd, K_e=K_e, relative_residual=rel,
                            method=method, status=status, message=message)
