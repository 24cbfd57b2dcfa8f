"""One synthesis problem: the checked arguments, an admissible start point and the scales of the iteration.

:func:`check_synthesis_arguments` turns the arguments of :func:`pingrasp.synthesize` into a
:class:`SynthesisSpec` (objective, coupling pattern, PD margin, bounds) or raises a clear error;
:func:`start_point` finds an admissible, well-posed K_θ to start from; :meth:`SynthesisProblem.create` adds what
depends on the start: the normalisation of the variables (z = x / κ) and of the objective (F_s), the
regularisation weight ρ, the bounds in z units, whether K_e is affine in K_θ, and the deadline.

Examples
--------
>>> from pingrasp.synthesis import generic_grasp
>>> g = generic_grasp("soft", 2, compliance=0.01)
>>> import pingrasp as pg
>>> spec = check_synthesis_arguments(g, 2 * pg.grasp_stiffness(g).K_e, "intra", None, None, 1e-6, None, None, 1.0)
>>> spec.entries.n, round(spec.eps / spec.kappa, 9)         # 2 blocks of 4 joints; default margin 1e-3 κ
(20, 0.001)
>>> K0, ev0 = start_point(g, spec)
>>> bool(np.array_equal(K0, g.joint_stiffness)), ev0.well_posed
(True, True)
>>> pb = SynthesisProblem.create(spec, ev0, regularization=1e-6, deadline=float("inf"))
>>> pb.linear_map, pb.face_refinable            # compliant contacts: K_e is not affine in K_θ
(False, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidGraspError
from ..grasp import Grasp, MatrixGrasp
from ..io.arguments import check_count, check_number
from .arguments import check_bounds, check_real
from .objective import Evaluation, Objective
from .pattern import FreeEntries, coupling_mask, mask_blocks
from .tolerances import TOLERANCES, SynthesisTolerances

__all__ = ["SynthesisSpec", "SynthesisProblem", "check_synthesis_arguments", "check_iteration_limits",
           "start_point"]


@dataclass(frozen=True, eq=False)
class SynthesisSpec:
    """The checked arguments of one synthesis.

    Attributes
    ----------
    objective : Objective
    mask : ndarray (m, m) of bool
        Coupling pattern.
    entries : FreeEntries
        The free entries of K_θ in the pattern.
    kappa : float
        Mean diagonal of the grasp's K_θ: the unit of the QP variables.
    eps : float
        PD margin, absolute.
    lo, hi : ndarray (m,)
        Bounds on diag(K_θ).
    tol : SynthesisTolerances
    """

    objective: Objective
    mask: np.ndarray
    entries: FreeEntries
    kappa: float
    eps: float
    lo: np.ndarray
    hi: np.ndarray
    tol: SynthesisTolerances


def check_synthesis_arguments(grasp, K_desired, coupling, r_c, weights, regularization, pd_margin, bounds,
                              time_limit, tol: SynthesisTolerances = TOLERANCES) -> SynthesisSpec:
    """Check the arguments of :func:`pingrasp.synthesize` (raising :class:`InvalidGraspError` naming the bad one,
    :class:`InfeasibleError` for bounds below the margin) and return the :class:`SynthesisSpec`."""
    if not isinstance(grasp, (Grasp, MatrixGrasp)):
        raise InvalidGraspError(f"synthesize needs a pingrasp.Grasp, got {type(grasp).__name__}")
    check_number(time_limit, "time_limit", positive=True, allow_inf=True)
    check_number(regularization, "regularization", nonnegative=True)
    if r_c is not None:
        check_real(r_c, "r_c")
    ob = Objective(grasp, K_desired, r_c, weights)
    names = tuple(grasp.joint_names)
    mask = coupling_mask(grasp, coupling)
    K_g = np.asarray(grasp.joint_stiffness, float)
    kappa = float(np.mean(np.abs(np.diag(K_g))))
    if pd_margin is None:
        eps = tol.default_margin * kappa
    else:
        eps = check_number(pd_margin, "pd_margin (joint-stiffness units)", positive=True)
        if eps < tol.min_margin * kappa:
            raise InvalidGraspError(f"pd_margin {eps:.3g} is below 1e-9 of the grasp's mean joint stiffness "
                                    f"{kappa:.3g}: a K_theta with that margin is numerically singular (the forward "
                                    "procedure rejects it); use a margin of at least 1e-9 of the joint stiffness scale")
    lo, hi = check_bounds(bounds, len(names), eps, names)
    return SynthesisSpec(ob, mask, FreeEntries(mask), kappa, eps, lo, hi, tol)


def check_iteration_limits(max_iter, effort_rounds) -> tuple[int, int]:
    """``max_iter`` and ``effort_rounds`` as non-negative ints (else :class:`InvalidGraspError`)."""
    return check_count(max_iter, "max_iter"), check_count(effort_rounds, "effort_rounds")


def start_point(grasp, spec: SynthesisSpec) -> tuple[np.ndarray, Evaluation] | tuple[None, None]:
    """A feasible, well-posed start: the grasp's K_θ in the pattern, else diagonal versions of it, stiffer if needed;
    (None, None) if none of them is admissible and well posed."""
    K_g = np.asarray(grasp.joint_stiffness, float)
    lo, hi, eps, tol = spec.lo, spec.hi, spec.eps, spec.tol
    d = np.clip(np.diag(K_g), np.maximum(lo, eps * tol.start_margin), hi)
    candidates = [np.where(spec.mask, K_g, 0.0), np.diag(d)]
    for s in tol.start_stiffening:
        candidates.append(np.diag(np.clip(d * s, np.maximum(lo, eps * tol.start_margin), hi)))
    for K in candidates:
        if (K.diagonal() < lo).any() or (K.diagonal() > hi).any():
            continue
        if np.linalg.eigvalsh(K)[0] < eps:
            continue
        ev = spec.objective.evaluate(K)
        if ev is not None and ev.well_posed:
            return K, ev
    return None, None


@dataclass(frozen=True, eq=False)
class SynthesisProblem:
    """A synthesis problem ready to iterate: the spec plus the scales set at the start point.

    Attributes
    ----------
    spec : SynthesisSpec
    objective, entries, kappa, eps, tol
        The spec's, for brevity.
    lb, ub : ndarray (n_free,)
        Bounds on the QP variables z = x / κ (the diagonal bounds; ±inf off the diagonal).
    fit_scale : float
        F_s: the squared norm of the weighted target (the start's fit if the target is zero).
    curvature : float
        Mean curvature of the fit term at the start (mean diagonal of AᵀA).
    rho : float
        Absolute regularisation weight: ``regularization`` × ``curvature``.
    linear_map : bool
        Rigid square grasps: Y = B⁻¹D does not depend on K_θ, K_e is affine in K_θ.
    blocks : list of ndarray or None
        The blocks of a block-diagonal pattern.
    deadline : float
        ``time.perf_counter()`` value of the time limit.
    """

    spec: SynthesisSpec
    objective: Objective
    entries: FreeEntries
    kappa: float
    eps: float
    tol: SynthesisTolerances
    lb: np.ndarray
    ub: np.ndarray
    fit_scale: float
    curvature: float
    rho: float
    linear_map: bool
    blocks: list | None
    deadline: float

    @classmethod
    def create(cls, spec: SynthesisSpec, ev0: Evaluation, regularization: float, deadline: float) -> SynthesisProblem:
        """The problem started at ``ev0`` (the evaluation of :func:`start_point`'s K_θ)."""
        ob, p, kappa = spec.objective, spec.entries, spec.kappa
        A0 = ob.jacobian(ev0.joint_motion, p)
        F_s = ob.target_norm2 if ob.target_norm2 > 0 else max(ev0.fit, 1e-300)
        curv = float(np.mean(np.sum(A0 * A0, axis=0)))
        lb = np.full(p.n, -np.inf)
        ub = np.full(p.n, np.inf)
        lb[p.dpos] = np.maximum(spec.lo, -np.inf) / kappa
        ub[p.dpos] = spec.hi / kappa
        terms = ob.terms
        linear_map = bool(not np.any(terms.C) and terms.B.shape[0] == terms.B.shape[1]
                          and np.linalg.matrix_rank(terms.B) == terms.B.shape[0])
        return cls(spec=spec, objective=ob, entries=p, kappa=kappa, eps=spec.eps, tol=spec.tol, lb=lb, ub=ub,
                   fit_scale=F_s, curvature=curv, rho=float(regularization) * curv, linear_map=linear_map,
                   blocks=mask_blocks(spec.mask), deadline=deadline)

    @property
    def face_refinable(self) -> bool:
        """Coupled block patterns ("intra", "full"): the Newton face refinement applies."""
        return self.blocks is not None and len(self.blocks) < self.entries.m

    def relative(self, ev: Evaluation) -> float:
        """Relative residual of an evaluation (see :meth:`Objective.relative_residual`)."""
        return self.objective.relative_residual(ev)

    def merit(self, x: np.ndarray, ev: Evaluation, rho: float, center: np.ndarray | None = None) -> float:
        """fit + ρ ‖K_θ(x) − K_θ(center)‖_F² (center None: 0)."""
        dx = x if center is None else x - center
        return ev.fit + rho * self.entries.effort(dx)
