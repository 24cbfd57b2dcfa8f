"""The synthesis of a rigid square grasp as a semidefinite program, solved by the interior-point method.

For rigid contacts and a square, non-singular B = H J_θ, Y = B⁻¹D does not depend on K_θ and the exact K_e is
affine in K_θ (``docs/synthesis.md`` §2): the residual is r(z) = A z + b with a constant Jacobian A, and the two
problems that :func:`pingrasp.synthesize` solves (SPEC §3, §4) are convex, over K_θ ⪰ ε I, the pattern and the
bounds on diag K_θ:

* **closest**: min ‖A z + b‖² + ρ ‖K_θ‖_F² (the weighted, scaled fit plus the regularisation);
* **least effort** (the tie-break of a reachable target): min ‖K_θ‖_F² s.t. A z + b = 0 on the range of A
  (orthonormal rows V_rᵀ z = −Σ_r⁻¹ U_rᵀ b), the exact fits.

:class:`AffineSynthesis` solves them by :func:`~pingrasp.synthesis.interior_point.solve_lmi_qp` and decides
the status as the iterative run does: a target is reached ("exact") when the least-effort problem is feasible
(its fit ≤ ``effort_fit``, 1e-7). It is tried when the target lies in the range of A (to ``effort_fit``) and
passes a necessary condition of reachability (:meth:`AffineSynthesis.may_be_reachable`:
S (K_d − K_c) Sᵀ ⪰ ε YsᵀYs, which every K_θ ⪰ εI gives, and with full coupling and no bounds also sufficient):
first by PD cutting planes (:meth:`AffineSynthesis.cut_least_effort`: exact for the SDP when it ends inside the
cone, which a few QPs do when one or two eigenvalues are on the face), else by the interior-point method.
Otherwise, or if that SDP has no solution, the closest SDP gives the result. The interior-point iterates are
strictly inside the PD cone; where the margin is active the solution is moved onto it, λ_min(K_θ) = ε(1 + 1e-9)
(the interior-point method's face point, kept when it is admissible and no worse), so that ``pd_active`` reports
it.

Examples
--------
>>> import pingrasp as pg
>>> from pingrasp.synthesis import generic_grasp
>>> from pingrasp.synthesis.problem import SynthesisProblem, check_synthesis_arguments, start_point
>>> g = generic_grasp("point", 3)                              # 3 rigid point contacts, 9 joints: B square
>>> K_d = pg.grasp_stiffness(g, joint_stiffness=2.0 * np.eye(9)).K_e.copy()
>>> K_d[0, 0] = -K_d[0, 0]                                     # indefinite: out of reach
>>> spec = check_synthesis_arguments(g, K_d, "full", None, None, 1e-6, None, None, 10.0)
>>> K0, ev0 = start_point(g, spec)
>>> pb = SynthesisProblem.create(spec, ev0, 1e-6, float("inf"))
>>> out = AffineSynthesis(pb, pb.entries.vech(K0), ev0).run()
>>> pb.linear_map, out.status, bool(np.linalg.eigvalsh(pb.entries.unvech(out.x))[0] > pb.eps)
(True, 'closest', True)
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .interior_point import LMIProblem, LMISolution, solve_lmi_qp
from .objective import Evaluation
from .problem import SynthesisProblem
from .result import SolveCounts
from .subproblem import CutQP

__all__ = ["AffineOutcome", "AffineSynthesis"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class AffineOutcome:
    """What :meth:`AffineSynthesis.run` found: the free entries x of K_θ, their evaluation, the status, the
    iterations (interior point and cut QPs) and the solver counters."""

    x: np.ndarray
    ev: Evaluation
    status: str
    iterations: int
    counts: SolveCounts


class AffineSynthesis:
    """The SDP case of the synthesis (see the module docstring).

    Parameters
    ----------
    problem : SynthesisProblem
        A problem with ``linear_map`` (K_e affine in K_θ).
    x0 : ndarray
        Free entries of the start K_θ; ``ev0`` its evaluation, where the (constant) Jacobian is taken. The
        interior-point method itself starts from a central point of the cone and the box.
    """

    def __init__(self, problem: SynthesisProblem, x0: np.ndarray, ev0: Evaluation):
        pb = self.pb = problem
        p, kappa, ob = pb.entries, pb.kappa, pb.objective
        self.tol = pb.tol
        s = np.sqrt(pb.fit_scale)
        self.A = ob.jacobian(ev0.joint_motion, p) * (kappa / s)      # ∂(r/√F_s)/∂z, z = x/κ
        self.b = ev0.residual / s - self.A @ (x0 / kappa)            # r(z)/√F_s = A z + b
        self.Ys, self.K0, self.K_e0 = ev0.joint_motion, p.unvech(x0), ev0.K_e
        self.rho_z = pb.rho * kappa ** 2 / pb.fit_scale               # ρ in z units, objective / F_s
        self.margin = pb.eps / kappa * (1.0 + self.tol.face.margin_lift)
        self.x0 = x0
        self.box = p.dpos
        self.solves = 0
        self.iterations = 0
        self.qp = CutQP(p, kappa, pb.eps, pb.deadline, self.tol.qp)

    # ---------------------------------------------------------------------------------------------
    def central_start(self) -> np.ndarray | None:
        """A diagonal K_θ well inside the cone and the box (z units: the mean servo stiffness, 1, pulled into
        [lo + 0.1 min(width, 1), lo + 0.9 width] per joint, lo = max(lower bound, margin)), or None if the box
        has no interior above the margin (a servo fixed by its bounds)."""
        pb, dpos = self.pb, self.pb.entries.dpos
        lo = np.maximum(pb.lb[dpos], self.margin)
        hi = pb.ub[dpos]
        if np.any(hi <= lo * (1.0 + 1e-6)):
            return None
        width = hi - lo                                   # inf without an upper bound
        d = np.clip(max(1.0, 2.0 * self.margin), lo + 0.1 * np.minimum(width, 1.0), lo + 0.9 * width)
        z = np.zeros(pb.entries.n)
        z[dpos] = d
        return z

    def _solve(self, H, g, z0, R=None, q=None, E=None, e=None) -> LMISolution:
        pb = self.pb
        prob = LMIProblem(H=H, g=g, margin=self.margin, R=R, q=q, E=E, e=e, box=self.box, lb=pb.lb[pb.entries.dpos],
                          ub=pb.ub[pb.entries.dpos])
        sol = solve_lmi_qp(prob, pb.entries, z0, self.tol.sdp, pb.deadline)
        self.solves += 1
        self.iterations += sol.iterations
        if logger.isEnabledFor(logging.DEBUG):
            logger.debug("%s", sol.message)
        return sol

    def closest(self, z0: np.ndarray) -> LMISolution:
        """min ‖A z + b‖² + ρ‖K_θ‖² / κ² (objective / F_s) over the cone and the box."""
        fro = self.pb.entries.fro
        return self._solve(np.diag(2.0 * self.rho_z * fro), np.zeros(fro.size), z0, R=self.A, q=self.b)

    def exact_fits(self):
        """(E, e, miss): the exact fits V_rᵀ z = e on the range of A and the relative residual that no K_θ can
        remove (the target's share outside the range)."""
        U, sv, Vt = np.linalg.svd(self.A, full_matrices=False)
        rank = int(np.sum(sv > self.tol.least_effort.rank * sv[0])) if sv.size and sv[0] > 0 else 0
        Ur = U[:, :rank]
        c = Ur.T @ self.b
        miss = float(np.linalg.norm(self.b - Ur @ c))
        return Vt[:rank], -c / sv[:rank], miss

    def cut_least_effort(self, E, e) -> AffineOutcome | None:
        """The least-effort SDP by PD cutting planes (:class:`~pingrasp.synthesis.subproblem.CutQP`, at most
        ``sdp.cut_rounds`` rounds from the start K_θ), when that ends inside the cone: the cuts are an outer
        approximation of it, so a minimiser over them that lies in the cone minimises over the cone too. The first
        round has no cuts (the minimum-norm exact fit); with one or two eigenvalues on the face the pair cuts make
        the approximation exact there in a round or two, far cheaper than the interior-point solve. None if it does
        not end inside the cone (several eigenvalues on a curved face: the cuts crawl), or does not fit."""
        pb = self.pb
        fro = pb.entries.fro
        z, feasible = self.qp.solve(np.diag(2.0 * fro), np.zeros(fro.size), pb.lb, pb.ub, self.x0 / pb.kappa, E, e,
                                    max_rounds=self.tol.sdp.cut_rounds)
        if z is None or not feasible:
            return None
        return self._exact(z)

    def least_effort(self, z0, E, e) -> LMISolution:
        """min Σ fro z² (= ‖K_θ‖_F² / κ²) s.t. E z = e over the cone and the box."""
        fro = self.pb.entries.fro
        return self._solve(np.diag(2.0 * fro), np.zeros(fro.size), z0, E=E, e=e)

    def may_be_reachable(self) -> bool:
        """A necessary condition for an exact fit, with all weights positive: S K_d Sᵀ − S K_c Sᵀ ⪰ ε Ysᵀ Ys, where
        S K_e Sᵀ = S K_c Sᵀ + Ysᵀ K_θ Ys (Ys = Y Sᵀ constant) and K_θ ⪰ ε I. A negative eigenvalue −λ puts the target
        at least λ (Frobenius) from every reachable K_e, a weighted relative residual of at least w_min λ / ‖W ⊙ S K_d
        Sᵀ‖; the condition fails when that exceeds ``effort_fit``. (With full coupling and no bounds it is also
        sufficient: K_θ = εI + Ys (YsᵀYs)⁻¹ (M − ε YsᵀYs)(YsᵀYs)⁻¹ Ysᵀ.)"""
        ob = self.pb.objective
        w_min = float(np.sqrt(ob.Wsq.min()))
        if w_min <= 0 or ob.target_norm2 <= 0:
            return True
        Ys, K0 = self.Ys, self.K0
        Tc = ob.S @ self.K_e0 @ ob.S.T - Ys.T @ K0 @ Ys
        M = ob.S @ ob.K_d @ ob.S.T - Tc - self.pb.eps * (Ys.T @ Ys)
        lam = float(np.linalg.eigvalsh(0.5 * (M + M.T))[0])
        return w_min * max(-lam, 0.0) <= self.tol.effort_fit * np.sqrt(ob.target_norm2)

    # ---------------------------------------------------------------------------------------------
    def admissible(self, z: np.ndarray) -> bool:
        """Within the bounds and λ_min ≥ the margin (ε lifted by 1e-9 relative, in z units)."""
        pb, p = self.pb, self.pb.entries
        d = z[p.dpos]
        return bool(np.all(d >= pb.lb[p.dpos]) and np.all(d <= pb.ub[p.dpos])
                    and np.linalg.eigvalsh(p.unvech(z))[0] >= self.margin)

    def counts(self) -> SolveCounts:
        """QPs and interior-point solves, cuts, and their iterations so far."""
        qp = self.qp
        return SolveCounts(qp.qp_solves + self.solves, qp.pool.n_added, qp.qp_iterations + self.iterations)

    def _outcome(self, z, status) -> AffineOutcome | None:
        """The result at z, K_θ = κ unvech(z) (None if the forward problem is not well posed there)."""
        x = z * self.pb.kappa
        ev = self.pb.objective.evaluate(self.pb.entries.unvech(x))
        if ev is None or not ev.well_posed:
            return None
        return AffineOutcome(x=x, ev=ev, status=status, iterations=self.iterations + self.qp.qp_solves,
                             counts=self.counts())

    def _on_face(self, sol: LMISolution, value) -> np.ndarray:
        """The solution's face point (:attr:`LMISolution.z_face`) when it is admissible and ``value`` (of z) is not
        worse there (1e-10 relative), else z: the interior-point iterate stops at ~μ/Z from the face, so that the PD
        margin of a solution on the face would not be reported active."""
        z_f = sol.z_face
        if z_f is None or not self.admissible(z_f):
            return sol.z
        v = value(sol.z)
        return z_f if value(z_f) <= v + 1e-10 * abs(v) else sol.z

    def model_objective(self, z: np.ndarray) -> float:
        """(fit + ρ‖K_θ‖²) / F_s at z from the affine model (exact here)."""
        r = self.A @ z + self.b
        return float(r @ r) + self.rho_z * self.pb.entries.effort(z)

    def model_miss(self, z: np.ndarray, E: np.ndarray, e: np.ndarray) -> float:
        """max |E z − e|: how far z is from the exact fits."""
        return float(np.abs(E @ z - e).max())

    def _exact(self, z) -> AffineOutcome | None:
        out = self._outcome(z, "exact")
        if out is not None and self.pb.relative(out.ev) <= self.tol.effort_fit:
            return out
        return None

    def run(self) -> AffineOutcome | None:
        """The least-effort exact fit if the target is reachable, else the closest solution; None if the
        interior-point method failed (the caller then runs the iterative synthesis)."""
        z0 = self.central_start()
        if z0 is None:
            return None
        E, e, miss = self.exact_fits() if self.may_be_reachable() else (None, None, np.inf)
        if miss <= self.tol.effort_fit and E.shape[0]:
            out = self.cut_least_effort(E, e)
            if out is None:
                out = self._least_effort_fit(z0, E, e)
            if out is not None:
                return out
        sol = self.closest(z0)
        if sol.status == "stalled":
            return None                       # (max_iter, time_limit: the iterate is admissible, the best so far)
        out = self._outcome(self._on_face(sol, self.model_objective), "closest")
        if out is None:
            return None
        rel = self.pb.relative(out.ev)
        return AffineOutcome(x=out.x, ev=out.ev, status="exact" if rel <= self.tol.exact else "closest",
                             iterations=out.iterations, counts=out.counts)

    def _least_effort_fit(self, z0, E, e) -> AffineOutcome | None:
        sol = self.least_effort(z0, E, e)
        if sol.status != "solved":
            return None
        miss = self.model_miss(sol.z, E, e)

        def effort(z):          # the face point must stay on the exact fits as well as the iterate
            return self.pb.entries.effort(z) if self.model_miss(z, E, e) <= 2.0 * miss + 1e-12 else np.inf
        return self._exact(self._on_face(sol, effort))
