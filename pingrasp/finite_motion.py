"""Finite motions under bias forces: the nominal configuration reached from the undeflected one (thesis §3.7).

Setting (the definitions used by every method). The grasp's configuration ``grasp.q`` is the
**undeflected** (equilibrium, "x_e") configuration θ_e: the joint servos' rest position. Each contact
i receives a bias force: ``bias_forces[i]`` is the transmitted force **by the finger on the object**
(compression positive), in the contact axes P_i of the grasp, which stay **fixed in space**
(a dead load on the fingertip point F_i, which moves with the finger). The finger receives the opposite
wrench, so the nominal configuration θ₀ solves the joint-space equilibrium

    K_θ (θ₀ − θ_e) + Σ_i J_i(θ₀)ᵀ w_i = 0,       w_i = H_iᵀ f_i   (6-vector in P_i axes)     (*)

with J_i(θ) the Jacobian of the fingertip contact point F_i(θ) in the fixed P_i axes (loops closed).
In the thesis's notation the bias force on the finger is f₀ = −f and τ₀ = J_θᵀ f₀, Δθ = C_θ τ₀; this is
the relation θ_r = θ₀ + C_θ J_θᵀ f of docs/exact-stiffness.md read the other way. Structural compliance does not move
the joints and is ignored here.

Methods (``method=``):

``"constant_jacobian"``
    θ₀ ≈ θ_e − C_θ Σ J_i(θ_e)ᵀ w_i (§3.7, first estimate).
``"average_jacobian"``
    J̄_i = J_i + ½ ΔJ_i with ΔJ_i = ∂J_i/∂θ · Δθ (eq. 3.57) from the constant-Jacobian Δθ; then
    θ₀ ≈ θ_e − C_θ Σ J̄_iᵀ w_i.
``"integrate"``
    Eq. 3.64: the force is built up in small steps, each displacement along K_p⁻¹ f₀ with K_p
    updated. In joint space the step is dθ = C_θ J(θ)ᵀ f₀ ds (s from 0 to 1); integrated with
    ``steps`` classical Runge–Kutta steps. K_p = J⁻ᵀ K_θ J⁻¹ omits the force-dependent (geometric)
    stiffness of the finger, so eq. 3.64 does **not** converge to (*): to second order in f it lands
    where the average Jacobian does, half-way between the constant-Jacobian estimate and (*).
    ``geometric=True`` integrates the tangent stiffness instead (dθ/ds = −(K_θ + s⟨w, ∂J/∂θ⟩)⁻¹ Jᵀw),
    which converges to (*) as ``steps`` grows.
``"exact"``
    Newton's method on (*) (analytic Jacobian K_θ + Σ⟨w_i, ∂J_i/∂θ⟩, from Pinocchio's kinematic
    Hessians through the loops), started from the constant-Jacobian estimate.

Every result reports its torque residual in (*), and (``compare=True``) its distance from the exact
solution. All three approximations have an error O(|f|²), i.e. a relative error O(|f|) that vanishes as
the force shrinks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin

from .errors import InvalidGraspError, SingularConfigurationError
from .grasp import Grasp, check_grasp
from .kinematics import Kinematics
from .results import Result
from .io.arguments import check_bounded_array, check_count, check_flag

__all__ = ["NominalConfiguration", "nominal_configuration", "NOMINAL_METHODS"]

NOMINAL_METHODS = ("constant_jacobian", "average_jacobian", "integrate", "exact")
#: Most Runge–Kutta steps of ``"integrate"`` (each solves the stiffness problem four times).
MAX_STEPS = 10_000


@dataclass(frozen=True, eq=False)
class NominalConfiguration(Result):
    """Result of :func:`nominal_configuration`.

    Attributes
    ----------
    method : str
    theta : (m,) array
        Nominal values of ``grasp.joint_names`` (rad).
    theta_undeflected : (m,) array
        θ_e, the grasp's values.
    dtheta : (m,) array
        θ₀ − θ_e.
    q : (nq,) array
        Full Pinocchio configuration at θ₀ (loops closed).
    fingertip_displacement : (n_c, 3) array
        World displacement of each contact point F_i from θ_e to θ₀ (m).
    residual : float
        ‖K_θ(θ₀ − θ_e) + Σ J_i(θ₀)ᵀ w_i‖, the torque imbalance of (*) (N·m; ~0 for "exact").
    exact_theta : (m,) array or None
        The exact solution, when compared.
    error : float or None
        ‖θ₀ − θ_exact‖ (rad).
    relative_error : float or None
        error / ‖θ_exact − θ_e‖.
    iterations : int
        Newton iterations ("exact") or integration steps ("integrate"); 0 otherwise.
    """

    method: str
    theta: np.ndarray
    theta_undeflected: np.ndarray
    dtheta: np.ndarray
    q: np.ndarray
    fingertip_displacement: np.ndarray
    residual: float
    exact_theta: np.ndarray | None
    error: float | None
    relative_error: float | None
    iterations: int


class _Problem:
    """The equilibrium (*) of the module docstring for one grasp and one set of bias forces."""

    def __init__(self, grasp: Grasp, wrenches: np.ndarray):
        self.grasp = grasp
        self.hand = grasp.hand
        self.w = wrenches                                  # (n_c, 6) in P_i axes
        self.K = np.asarray(grasp.joint_stiffness)
        self.C = np.linalg.inv(self.K)
        values = self.hand.values_from_configuration(grasp.q)
        self.theta_e = values[grasp.joint_indices_v].copy()
        self.cols = np.array([self.hand.actuated_joint_names.index(n) for n in grasp.joint_names], dtype=int)
        self.frames = [(s.joint_id, s.placement) for s in grasp.contacts]
        # world-aligned Jacobians expressed in the fixed P_i axes: blkdiag(R_OPᵀ, R_OPᵀ)
        Rt = np.array([s.X_OP.rotation.T for s in grasp.contacts])
        self.rot = np.zeros((len(grasp.contacts), 6, 6))
        self.rot[:, :3, :3] = self.rot[:, 3:, 3:] = Rt

    def kinematics(self, theta: np.ndarray, second_order: bool):
        q = self.grasp.configuration_at(theta - self.theta_e)
        kin = Kinematics(self.hand, q, second_order=second_order)
        J, dJ = kin.contact_jacobians(self.frames, self.cols, second_order, pin.LOCAL_WORLD_ALIGNED)
        J = self.rot @ J
        if second_order:
            dJ = np.einsum("iab,ibjk->iajk", self.rot, dJ)
        p = np.array([kin.placement(jid, pl).translation for jid, pl in self.frames])
        return q, J, dJ, p

    def torque(self, J: np.ndarray) -> np.ndarray:
        """Σ J_iᵀ w_i."""
        return np.einsum("iaj,ia->j", J, self.w)

    def tangent(self, dJ: np.ndarray) -> np.ndarray:
        """Σ ⟨w_i, ∂J_i/∂θ⟩: [j, k] = Σ w_a ∂J_i[a, j]/∂θ_k."""
        return np.einsum("ia,iajk->jk", self.w, dJ)

    def residual(self, theta, J) -> np.ndarray:
        return self.K @ (theta - self.theta_e) + self.torque(J)

    # ---- methods -----------------------------------------------------------------------

    def constant(self):
        _, J, _, _ = self.kinematics(self.theta_e, False)
        return self.theta_e - self.C @ self.torque(J), 0

    def average(self):
        _, J, dJ, _ = self.kinematics(self.theta_e, True)
        d0 = -self.C @ self.torque(J)
        Jbar = J + 0.5 * np.einsum("iajk,k->iaj", dJ, d0)       # J̄ = J + ½ ΔJ (eq. 3.57)
        return self.theta_e - self.C @ self.torque(Jbar), 0

    def integrate(self, steps: int, geometric: bool):
        def rhs(s, theta):
            _, J, dJ, _ = self.kinematics(theta, geometric)
            tau = self.torque(J)
            if geometric:
                return -np.linalg.solve(self.K + s * self.tangent(dJ), tau)
            return -self.C @ tau

        theta = self.theta_e.copy()
        h = 1.0 / steps
        for k in range(steps):
            s = k * h
            k1 = rhs(s, theta)
            k2 = rhs(s + h / 2, theta + h / 2 * k1)
            k3 = rhs(s + h / 2, theta + h / 2 * k2)
            k4 = rhs(s + h, theta + h * k3)
            theta = theta + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return theta, steps

    def exact(self, tol: float = 1e-13, max_iter: int = 60):
        theta, _ = self.constant()
        scale = max(np.abs(self.K).max() * max(np.linalg.norm(theta - self.theta_e), 1e-12), 1e-300)
        _, J, dJ, _ = self.kinematics(theta, True)
        r = self.residual(theta, J)
        for it in range(1, max_iter + 1):
            if np.linalg.norm(r) <= tol * scale:
                return theta, it - 1
            Jac = self.K + self.tangent(dJ)
            try:
                step = -np.linalg.solve(Jac, r)
            except np.linalg.LinAlgError:
                raise SingularConfigurationError(
                    "the joint stiffness plus the bias forces' geometric stiffness is singular: the fingers buckle "
                    "under these bias forces; reduce them or stiffen K_θ") from None
            lam = 1.0
            while True:
                try:
                    _, Jn, dJn, _ = self.kinematics(theta + lam * step, True)
                    rn = self.residual(theta + lam * step, Jn)
                    if np.linalg.norm(rn) < np.linalg.norm(r) or lam < 1e-4:
                        break
                except SingularConfigurationError:
                    if lam < 1e-4:
                        raise
                lam *= 0.5
            theta, J, dJ, r = theta + lam * step, Jn, dJn, rn
        raise SingularConfigurationError(
            f"no equilibrium found under these bias forces after {max_iter} Newton iterations (torque residual "
            f"{np.linalg.norm(r):.3g} N·m): the deflection is too large for this joint stiffness or crosses a "
            "singular configuration; reduce the bias forces or stiffen K_θ")


def _wrenches(grasp: Grasp, bias_forces) -> np.ndarray:
    states = grasp.contacts
    if bias_forces is None:
        return np.array([s.wrench for s in states])
    sizes = [s.H.shape[0] for s in states]
    if isinstance(bias_forces, np.ndarray) and bias_forces.ndim <= 1 or np.isscalar(bias_forces) or (
            isinstance(bias_forces, Sequence) and bias_forces and np.isscalar(bias_forces[0])):
        flat = check_bounded_array(bias_forces, f"bias_forces (concatenated: {sum(sizes)} components)",
                                   (sum(sizes),))
        parts = np.split(flat, np.cumsum(sizes)[:-1])
    else:
        if not isinstance(bias_forces, (Sequence, np.ndarray)) or isinstance(bias_forces, (str, bytes)):
            raise InvalidGraspError(f"bias_forces must be one force per contact or a concatenated vector, got "
                                    f"{bias_forces!r:.80}")
        parts = list(bias_forces)
        if len(parts) != len(states):
            raise InvalidGraspError(f"bias_forces needs one force per contact ({len(states)}), got {len(parts)}")
    out = []
    for s, f, n_i in zip(states, parts, sizes):
        f = check_bounded_array(f, f"bias force of contact {s.label}", (n_i,))
        out.append(s.H.T @ f)
    return np.array(out)


def nominal_configuration(grasp: Grasp, bias_forces=None, method: str = "exact", *, steps: int = 16,
                          geometric: bool = False, compare: bool = True) -> NominalConfiguration:
    """Nominal configuration reached from the undeflected grasp configuration under bias forces (§3.7).

    Parameters
    ----------
    grasp : Grasp
        ``grasp.q`` is the undeflected configuration θ_e; its contact frames P_i give the (fixed) axes
        of the bias forces; ``grasp.joint_stiffness`` is K_θ.
    bias_forces : sequence of per-contact arrays, a concatenated (n,) array, or None
        Transmitted force by each finger on the object, components as ``Contact.force`` (compression positive).
        None: the grasp's contact forces.
    method : {"constant_jacobian", "average_jacobian", "integrate", "exact"}
        See the module docstring.
    steps : int
        Runge–Kutta steps of ``"integrate"``.
    geometric : bool
        ``"integrate"`` only: integrate the tangent stiffness (converges to "exact") instead of eq. 3.64's K_p.
    compare : bool
        Also solve the exact equilibrium and report ``error`` / ``relative_error``.

    Returns
    -------
    NominalConfiguration

    Raises
    ------
    SingularConfigurationError
        No equilibrium (buckling, a loop that cannot be closed along the way).

    Examples
    --------
    >>> import numpy as np, pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> g = pg.Grasp(hand, {"left_theta1": np.radians(57.0), "left_theta2": 0.0}, None,
    ...              [pg.Contact(finger="left", kind="point", normal=[0, 1])], np.diag([1.43, 1.51]))
    >>> r = nominal_configuration(g, [[0.0, 0.5]], method="constant_jacobian")
    >>> r.relative_error < 0.1
    True
    """
    check_grasp(grasp, "nominal_configuration", needs_hand=True)
    if not isinstance(method, str) or method not in NOMINAL_METHODS:
        raise InvalidGraspError(f"method must be one of {', '.join(NOMINAL_METHODS)}; got {method!r:.80}")
    steps = check_count(steps, "steps", minimum=1, maximum=MAX_STEPS)
    geometric, compare = check_flag(geometric, "geometric"), check_flag(compare, "compare")
    prob = _Problem(grasp, _wrenches(grasp, bias_forces))
    if method == "constant_jacobian":
        theta, its = prob.constant()
    elif method == "average_jacobian":
        theta, its = prob.average()
    elif method == "integrate":
        theta, its = prob.integrate(int(steps), geometric)
    else:
        theta, its = prob.exact()
    exact = theta if method == "exact" else (prob.exact()[0] if compare else None)
    q, J, _, p = prob.kinematics(theta, False)
    _, _, _, p0 = prob.kinematics(prob.theta_e, False)
    res = float(np.linalg.norm(prob.residual(theta, J)))
    err = rel = None
    if exact is not None:
        err = float(np.linalg.norm(theta - exact))
        rel = err / max(float(np.linalg.norm(exact - prob.theta_e)), 1e-300)
    return NominalConfiguration(method=method, theta=theta, theta_undeflected=prob.theta_e.copy(),
                                dtheta=theta - prob.theta_e, q=q, fingertip_displacement=p - p0, residual=res,
                                exact_theta=exact, error=err, relative_error=rel, iterations=its)
