"""The synthesis objective: the scaled, weighted fit of K_e(K_θ) to a target, its Jacobian and its curvature.

The fit (SPEC §3) is F(K_θ) = ‖W ⊙ (S (K_e(K_θ) − K_d) Sᵀ)‖_F² + ρ ‖K_θ‖_F² with the exact K_e of the forward
procedure (K_J included) and S the characteristic-length scaling of eqs. 3.36–3.37. It is written as a sum of
squares over the upper triangle, r = w ⊙ vech(S (K_e − K_d) Sᵀ) with √2 on the off-diagonal entries, so that
‖r‖² is the Frobenius norm.

At a fixed configuration and preload, dK_e = Yᵀ ΔK_θ Y with Y the joint motion of the forward solve
(``docs/synthesis.md``, from the exact-stiffness derivation), so the Jacobian of r is one vectorised product of
the rows of Y S ᵀ; the second-order term comes from dY = −P ΔK_θ Y with P = [𝒦⁻¹]_θθ, the joint block of the
inverse of the forward procedure's KKT matrix.

Examples
--------
>>> import pingrasp as pg
>>> from pingrasp.synthesis import generic_grasp
>>> from pingrasp.synthesis.pattern import FreeEntries
>>> g = generic_grasp("soft", 2, compliance=0.01)
>>> K_d = 2.0 * pg.grasp_stiffness(g).K_e
>>> ob = Objective(g, K_d)
>>> ev = ob.evaluate(np.asarray(g.joint_stiffness))
>>> ev.well_posed, round(float(ob.relative_residual(ev)), 6)      # K_e is half the target: relative miss 1/2
(True, 0.5)
>>> ob.jacobian(ev.joint_motion, FreeEntries(np.ones((8, 8), bool))).shape   # 21 entries of K_e, 36 of K_θ
(21, 36)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis import scaling_matrix
from ..errors import InvalidGraspError, SingularConfigurationError
from ..grasp import Grasp
from ..kernel import kernel_stiffness_parts
from ..spatial import PLANAR_TWIST_ROWS
from ..stiffness import stiffness_terms
from ..validation import check_array, check_symmetric
from .arguments import check_real
from .pattern import FreeEntries

__all__ = ["Evaluation", "Objective", "synthesis_objective"]


@dataclass(frozen=True, slots=True)
class Evaluation:
    """The forward procedure at one K_θ, as the synthesis needs it.

    Attributes
    ----------
    K_e : ndarray (d, d)
        Exact grasp stiffness (unscaled, B coordinates, K_J included).
    residual : ndarray
        r = w ⊙ vech(S (K_e − K_d) Sᵀ) (√2 on off-diagonal entries).
    joint_motion : ndarray (m, d)
        Y Sᵀ: the joint motion per object twist of the forward solve, in scaled coordinates.
    well_posed : bool
        Whether the forward solve is well posed (a stable minimum).
    kkt_block : ndarray (m, m) or None
        P = [𝒦⁻¹]_θθ when the evaluation was asked for second-order data.
    fit : float
        ‖r‖² = ‖W ⊙ S (K_e − K_d) Sᵀ‖_F².
    """

    K_e: np.ndarray
    residual: np.ndarray
    joint_motion: np.ndarray
    well_posed: bool
    kkt_block: np.ndarray | None
    fit: float


class Objective:
    """Scaled, weighted residual r(K_θ) of the fit to ``K_desired`` and its derivatives.

    Parameters
    ----------
    grasp : Grasp or MatrixGrasp
    K_desired : (d, d) array_like
        Target K_e (unscaled, B coordinates), symmetric.
    r_c : float, optional
        Characteristic length of the scaling S (eqs. 3.36–3.37); None: S = I.
    weights : (d, d) array_like, optional
        Non-negative entry weights, symmetrised as √((W_ij² + W_ji²)/2).
    terms : StiffnessTerms, optional
        The grasp's stiffness terms, if already computed.
    """

    def __init__(self, grasp, K_desired, r_c=None, weights=None, terms=None):
        # the grasp's own terms: its forward map is grasp_stiffness's (the compiled kernel, pingrasp.kernel, where
        # it applies), so that a result's K_e is what a user recomputes
        self.forward_grasp = grasp if terms is None and type(grasp) is Grasp else None
        self.terms = terms if terms is not None else stiffness_terms(grasp)
        self.planar = self.terms.planar
        d = 3 if self.planar else 6
        self.d = d
        self.K_d = check_symmetric(check_real(K_desired, "K_desired"), "K_desired", d)
        self.S = np.eye(d) if r_c is None else scaling_matrix(r_c, d)
        if weights is None:
            Wsq = np.ones((d, d))
        else:
            W = check_array(check_real(weights, "weights"), "weights", (d, d))
            if np.any(W < 0):
                raise InvalidGraspError("weights must be non-negative")
            if not np.any(W > 0):   # nothing to fit: every K_theta would be an "exact" fit
                raise InvalidGraspError("weights are all zero: give a positive weight to at least one entry of "
                                        "K_desired (None weighs all entries equally)")
            Wsq = 0.5 * (W ** 2 + W.T ** 2)
        self.Wsq = Wsq
        self.pa, self.pb = np.triu_indices(d)
        self.w = np.sqrt(Wsq[self.pa, self.pb]) * np.where(self.pa == self.pb, 1.0, np.sqrt(2.0))
        self.target = (self.S @ self.K_d @ self.S.T)[self.pa, self.pb] * self.w
        with np.errstate(over="ignore"):
            self.target_norm2 = float(self.target @ self.target)
        if not np.isfinite(self.target_norm2) or self.target_norm2 > 1e200:
            raise InvalidGraspError("K_desired is too large to fit (its squared norm overflows); give it in SI units "
                                    "(N/m, N·m/rad) and unscaled")

    def evaluate(self, K_theta: np.ndarray, second: bool = False) -> Evaluation | None:
        """The forward procedure at K_θ, or None if the stiffness problem is singular there.

        With ``second``, also P = [𝒦⁻¹]_θθ (m × m): dY = −P ΔK_θ Y, so d²K_e[Δ₁, Δ₂] = −Yᵀ(Δ₁PΔ₂ + Δ₂PΔ₁)Y.
        """
        try:
            parts = kernel_stiffness_parts(self.forward_grasp, K_theta, True) if self.forward_grasp else None
            K_e, Y, ok = self.terms.K_e(K_theta) if parts is None else (parts[3], -parts[4], True)
            P = None
            if second:
                P = np.linalg.inv(self.terms.kkt_matrix(K_theta))[:self.terms.m, :self.terms.m]
        except (SingularConfigurationError, np.linalg.LinAlgError):
            return None
        if self.planar:
            Y = Y[:, PLANAR_TWIST_ROWS]
        r = self.residual(K_e)
        return Evaluation(K_e, r, Y @ self.S.T, ok, P, float(r @ r))

    def residual(self, K_e: np.ndarray) -> np.ndarray:
        """r = w ⊙ vech(S (K_e − K_d) Sᵀ) of a grasp stiffness K_e (d × d)."""
        return (self.S @ K_e @ self.S.T)[self.pa, self.pb] * self.w - self.target

    def relative_residual(self, ev: Evaluation) -> float:
        """‖r‖ / ‖w ⊙ vech(S K_d Sᵀ)‖ (the numerator alone when the weighted target is zero)."""
        return np.sqrt(ev.fit / self.target_norm2) if self.target_norm2 > 0 else np.sqrt(ev.fit)

    def jacobian(self, Ys: np.ndarray, p: FreeEntries) -> np.ndarray:
        """∂r/∂x (n_out × n_free): columns w ⊙ vech(S Yᵀ E_k Y Sᵀ), one vectorised product."""
        Yi, Yj = Ys[p.I], Ys[p.J]
        A = Yi[:, self.pa] * Yj[:, self.pb] + Yj[:, self.pa] * Yi[:, self.pb]
        A[p.diag] *= 0.5
        return A.T * self.w[:, None]

    def second_order(self, K_theta: np.ndarray, ev: Evaluation, p: FreeEntries, weights=None) -> np.ndarray:
        """Σ_k w_k ∇²r_k over the free entries (n_free × n_free).

        With w = r (the default) the non-Gauss–Newton part of ½∇²‖r‖²; with Lagrange multipliers w the curvature
        of the constraint r = 0 (the least-effort tie-break).
        """
        P = ev.kkt_block
        if P is None:
            P = np.linalg.inv(self.terms.kkt_matrix(K_theta))[:self.terms.m, :self.terms.m]
        c = np.where(self.pa == self.pb, 1.0, 2.0)
        R = np.zeros((self.d, self.d))
        v = (ev.residual if weights is None else weights) * self.w / c
        R[self.pa, self.pb] = v
        R[self.pb, self.pa] = v                      # R̂ = Wsq ⊙ S(K_e − K_d)Sᵀ
        Ys = ev.joint_motion
        M = Ys @ R @ Ys.T
        f, Mf, Pf = p.flat, M.ravel(), np.ascontiguousarray(P).ravel()
        T = (Mf[f["I", "J"]] * Pf[f["J", "I"]] + Mf[f["I", "I"]] * Pf[f["J", "J"]]
             + Mf[f["J", "J"]] * Pf[f["I", "I"]] + Mf[f["J", "I"]] * Pf[f["I", "J"]])
        h = np.where(p.diag, 0.5, 1.0)
        T *= h[:, None] * h[None, :]
        return -(T + T.T)


def synthesis_objective(grasp, K_theta, K_desired, r_c=None, weights=None, rho=0.0) -> float:
    """F(K_θ) = ‖W ⊙ S (K_e(K_θ) − K_d) Sᵀ‖_F² + rho ‖K_θ‖_F² (SPEC §3), evaluated by the forward procedure.

    ``inf`` if the stiffness problem is singular at K_θ. ``SynthesisResult.objective`` is this value at the
    returned K_θ with ``rho = result.rho``.

    Examples
    --------
    >>> import pingrasp as pg
    >>> from pingrasp.synthesis import generic_grasp
    >>> g = generic_grasp("soft", 2, compliance=0.01)
    >>> K_e = pg.grasp_stiffness(g).K_e
    >>> synthesis_objective(g, g.joint_stiffness, K_e) < 1e-20 * float(np.sum(K_e ** 2))
    True
    """
    ob = Objective(grasp, K_desired, r_c, weights)
    K = np.asarray(K_theta, float)
    ev = ob.evaluate(K)
    if ev is None:
        return np.inf
    return float(ev.fit + rho * np.sum(K * K))
