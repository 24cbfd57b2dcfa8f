"""The synthesis's QP subproblems over the PD cut pool, and the iteration budget that keeps its time limit.

:class:`CutQP` solves min ½ zᵀHz + gᵀz over the box, optional equality constraints and the cuts of a
:class:`~pingrasp.synthesis.cut_qp.CutPool`, adding cuts on the eigenvectors of violated eigenvalues until
λ_min ≥ ε. Each QP is built (:meth:`CutQP.build_step`, a :class:`StepProblem` in normalised units) separately from
its solve (:func:`~pingrasp.synthesis.cut_qp.solve_qp` under the :class:`IterationBudget`'s schedule).

Examples
--------
>>> from pingrasp.synthesis.pattern import FreeEntries
>>> p = FreeEntries(np.ones((2, 2), bool))
>>> qp = CutQP(p, kappa=1.0, eps=0.5)
>>> z, feasible = qp.solve(np.eye(3), -np.array([0.2, 0.0, 0.2]), np.full(3, -np.inf), np.full(3, np.inf),
...                        np.array([1.0, 0.0, 1.0]))
>>> feasible, bool(np.linalg.eigvalsh(p.unvech(z))[0] >= 0.5)   # min ½‖z − (0.2, 0, 0.2)‖² with K ⪰ 0.5 I
(True, True)
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .cut_qp import CutPool, QPProblem, QPSettings, kkt_residuals, solve_qp
from .pattern import FreeEntries
from .tolerances import TOLERANCES, CutQPTolerances

__all__ = ["IterationBudget", "StepProblem", "CutQP"]

logger = logging.getLogger(__name__)


def _median(values: list[float]) -> float:
    """Median of a short list (numpy's costs ~20 µs per call, once per QP solve here)."""
    s = sorted(values)
    k = len(s)
    return s[k // 2] if k % 2 else 0.5 * (s[k // 2 - 1] + s[k // 2])


class IterationBudget:
    """proxsuite iteration limits that keep a deadline: the ``schedule`` of :func:`solve_qp`.

    proxsuite 0.8 has no time limit of its own, and a degenerate QP runs to ``max_iter`` outer iterations of up
    to ``max_iter_in`` inner ones each: seconds on the 136-variable QPs of a 16-joint hand, far beyond a time limit
    of 0.2 s. The costs are measured on this run's solves (d = variables + constraints):

    * an outer iteration (its factorisation, O(d³)): the median of seconds / outer iterations over the recent
      solves of ≥ 3 outer iterations with ≤ 2 inner ones each (the ordinary solves) and of the prior a + b d³
      (so that one or two slow first solves do not decide alone);
    * an inner iteration (O(d²)): the median of (seconds − outer cost) / inner iterations over recent solves with
      ≥ 5 inner iterations per outer one (the degenerate solves); before there is one, ``inner_cost_ratio`` of
      the outer cost (measured: 0.04–0.06);

    Medians, because a machine shared with other work stretches single solves tenfold at random. The worst case
    of an outer iteration is its own cost plus ``max_iter_in`` inner ones.

    * Far from the deadline (``max_iter`` worst-case outer iterations fit in ``time_fraction`` of the time left) a
      solve runs in one chunk with the configured limits: nothing changes.
    * Closer, it runs in chunks of k outer iterations whose worst case fits in ``chunk_fraction`` of the time
      left, re-planned before each chunk and stopped when there is no time for one: the run then ends within
      about a chunk of its deadline.

    Examples
    --------
    >>> b = IterationBudget(TOLERANCES.qp)
    >>> b.chunk(d=30, remaining=float("inf")), b.chunk(d=30, remaining=10.0)      # far from a deadline
    ((400, 100), (400, 100))
    >>> b.record(d=100, seconds=0.01, outer_iterations=50, inner_iterations=60)    # 200 µs per outer iteration
    >>> b.record(d=100, seconds=1.0, outer_iterations=50, inner_iterations=60)     # preempted: an outlier
    >>> b.record(d=100, seconds=0.01, outer_iterations=50, inner_iterations=60)
    >>> round(b.worst_outer(100), 6)                 # median(prior 220 µs, 200, 200, 20000) + 100 inner at 10-11 µs
    0.00231
    >>> b.record(d=100, seconds=0.26, outer_iterations=50, inner_iterations=5000)  # degenerate: 50 µs per inner one
    >>> round(b.worst_outer(100), 6)
    0.0052
    >>> b.chunk(d=100, remaining=5.0), b.chunk(d=100, remaining=2.0)   # 400 x 5.2 ms: ≤ 2.5 s, > 1 s
    ((400, 100), (38, 100))
    >>> print(b.chunk(d=100, remaining=0.03))                     # not even one outer iteration in 3 ms
    None
    """

    _MIN_OUTER = 3
    _MEMORY = 8

    def __init__(self, tol: CutQPTolerances):
        self.tol = tol
        self.outer_samples: list[float] = []          # seconds per outer iteration / d³
        self.inner_samples: list[float] = []          # seconds per inner iteration / d², from degenerate solves
        self._worst: dict[int, float] = {}            # worst_outer by size, until the next measurement

    def record(self, d: int, seconds: float, outer_iterations: int, inner_iterations: int) -> None:
        """A solve of size d took ``seconds`` for that many proxsuite outer and inner iterations."""
        if outer_iterations < self._MIN_OUTER:
            return
        self._worst = {}
        if inner_iterations <= 2 * outer_iterations:
            self.outer_samples = (self.outer_samples + [seconds / outer_iterations / d ** 3])[-self._MEMORY:]
        elif inner_iterations >= 5 * outer_iterations:
            inner = max(seconds - self.outer_cost(d) * outer_iterations, 0.0) / inner_iterations / d ** 2
            self.inner_samples = (self.inner_samples + [inner])[-self._MEMORY:]

    def outer_cost(self, d: int) -> float:
        """Seconds per ordinary outer iteration at size d."""
        prior = self.tol.outer_cost_base / d ** 3 + self.tol.outer_cost_cube
        return _median([prior] + self.outer_samples) * d ** 3

    def inner_cost(self, d: int) -> float:
        """Seconds per inner iteration at size d."""
        if not self.inner_samples:
            return self.tol.inner_cost_ratio * self.outer_cost(d)
        return _median(self.inner_samples) * d ** 2

    def worst_outer(self, d: int) -> float:
        """Seconds of a worst-case outer iteration (with ``max_iter_in`` inner ones) at size d."""
        return self.outer_cost(d) + self.tol.max_iter_in * self.inner_cost(d)

    def chunk(self, d: int, remaining: float) -> tuple[int, int] | None:
        """(outer, inner) iteration limits of the next chunk of a solve of size d with ``remaining`` seconds left;
        None: no time for one outer iteration."""
        tol = self.tol
        if not math.isfinite(remaining):
            return tol.max_iter, tol.max_iter_in
        worst = self._worst.get(d)
        if worst is None:
            worst = self._worst[d] = self.worst_outer(d)
        if tol.max_iter * worst <= tol.time_fraction * remaining:
            return tol.max_iter, tol.max_iter_in
        outer = int(tol.chunk_fraction * max(remaining, 0.0) // worst)
        return (min(outer, tol.max_iter), tol.max_iter_in) if outer >= 1 else None


@dataclass(frozen=True, eq=False)
class StepProblem:
    """A synthesis QP posed in the normalised step u = (z − x0)/s, with H/hs ~ 1 and the gradient or the
    constraint violation at x0 ~ 1: proxsuite's tolerances are absolute, and near convergence (gradient 1e-12)
    it would otherwise accept x0 after one iteration whatever the conditioning.

    Attributes
    ----------
    qp : QPProblem
        The QP in u (cuts as rows ≥ (level − c·x0)/s; the box, if any, in u).
    x0 : ndarray
        The warm start (clipped to the box), in z units.
    scale : float
        s (inf or NaN when the data are not finite; ≤ 1e-300 when x0 solves the QP).
    hs : float
        The objective scale, largest diagonal entry of H.
    lb, ub : ndarray or None
        The box in z units (None without a box).
    """

    qp: QPProblem
    x0: np.ndarray
    scale: float
    hs: float
    lb: np.ndarray | None
    ub: np.ndarray | None


class CutQP:
    """The synthesis's QP subproblems min ½ zᵀHz + gᵀz s.t. lb ≤ z ≤ ub, [E z = e], over the PD cut pool.

    Keeps the counters of a synthesis run (QPs solved, proxsuite iterations) and the multipliers of the last
    solve, which warm-start the next one.

    Parameters
    ----------
    p : FreeEntries
    kappa : float
        Unit of the variables: z = x / κ.
    eps : float
        PD margin: a solution is feasible when λ_min(unvech(κ z)) ≥ ε.
    deadline : float
        ``time.perf_counter()`` value after which no second attempt and no further cut round is started.
    tol : CutQPTolerances
    """

    def __init__(self, p: FreeEntries, kappa: float, eps: float, deadline: float = np.inf,
                 tol: CutQPTolerances = TOLERANCES.qp):
        self.p = p
        self.kappa = kappa
        self.tol = tol
        self.pool = CutPool(p, kappa, eps, tol)
        self.deadline = deadline
        self.budget = IterationBudget(tol)
        # 1st attempt warm and unpreconditioned, 2nd cold and preconditioned (see _solve_normalised)
        self.settings = tuple(QPSettings(eps_abs=tol.eps_abs, max_iter=tol.max_iter, max_iter_in=tol.max_iter_in,
                                         proximal=tol.proximal, warm_start=warm, precondition=not warm)
                              for warm in (True, False))
        self.eq_duals = np.zeros(0)
        self.qp_solves = 0
        self.qp_iterations = 0

    @property
    def eps(self) -> float:
        return self.pool.eps

    @property
    def eps_c(self) -> float:
        return self.pool.eps_c

    def build_step(self, H, g, lb, ub, x0, E=None, e=None) -> StepProblem:
        """The QP in the normalised step from x0 (see :class:`StepProblem`); the box only for real bounds or a
        trust region (diagonal lower bounds of 0 are implied by the PD margin)."""
        # (ndarray methods rather than numpy functions: these QPs are small and solved often, and the function
        # wrappers cost more than the reductions)
        hs = max(float(H.diagonal().max()), 1e-300)
        C, lo = self.pool.rows, self.pool.levels
        ne, nc = (0 if E is None else E.shape[0]), C.shape[0]
        box = bool(np.isfinite(ub).any() or (lb > 0).any())
        if box:
            x0 = np.clip(x0, lb, ub)
        g0 = H @ x0 + g
        s = float(np.abs(g0).max()) / hs
        if ne:
            s = max(s, float(np.abs(E @ x0 - e).max()))
        gap = lo - C @ x0
        if nc:
            s = max(s, float(gap.max()))
        if not math.isfinite(s) or s <= 1e-300:
            return StepProblem(QPProblem(H, g), x0, s, hs, lb if box else None, ub if box else None)
        qp = QPProblem(H=H / hs, g=g0 / (s * hs), E=E, e=(e - E @ x0) / s if ne else None, C=C,
                       l=gap / s, lb=(lb - x0) / s if box else None, ub=(ub - x0) / s if box else None)
        return StepProblem(qp, x0, s, hs, lb if box else None, ub if box else None)

    def solve_step(self, H, g, lb, ub, x0, E=None, e=None) -> np.ndarray | None:
        """One QP over the current cuts; z or None (not finite, or proxsuite failed twice)."""
        step = self.build_step(H, g, lb, ub, x0, E, e)
        self.pool.scale = step.hs
        if not math.isfinite(step.scale):
            return None
        if step.scale <= 1e-300:
            self.pool.duals = np.zeros(len(self.pool))
            return step.x0
        return self._solve_normalised(step)

    def _solve_normalised(self, step: StepProblem) -> np.ndarray | None:
        """1st try: warm start from u = 0, unpreconditioned (the QP is normalised: unit cut rows, orthonormal E;
        the preconditioner would cost more than the solve); 2nd (if the KKT check fails): cold, preconditioned."""
        qp, s, tol = step.qp, step.scale, self.tol
        n, ne, nc, box = qp.n, qp.n_eq, qp.n_in, qp.has_box
        best = None
        for attempt in range(2):
            now = time.perf_counter()
            if attempt == 1 and now > self.deadline:
                break
            d = n + ne + nc
            settings = self.settings[attempt]
            # warm start: u = 0 and, without a box, the previous QP's multipliers (the cut pool keeps them
            # aligned; new cuts start at 0). Box QPs: x only (passing z corrupts the heap in proxsuite 0.8)
            y0 = self.eq_duals / s if ne and self.eq_duals.size == ne else None
            z0 = self.pool.duals / s if nc and not box and self.pool.duals.size == nc else None
            sol = solve_qp(qp, settings, np.zeros(n), y0, z0,
                           schedule=lambda: self.budget.chunk(d, self.deadline - time.perf_counter()))
            self.budget.record(d, time.perf_counter() - now, sol.outer_iterations, sol.iterations)
            self.qp_solves += 1
            self.qp_iterations += sol.iterations
            if logger.isEnabledFor(logging.DEBUG):
                logger.debug("qp n=%d cuts=%d iter=%d status=%s attempt=%d s=%.2e", n, nc, sol.iterations, sol.status,
                             attempt, s)
            if sol.status != "solved":
                continue
            stationarity, complementarity, _ = kkt_residuals(qp, sol)
            # duals in the units of the objective divided by hs; the box exactly (proxsuite meets it to its
            # tolerance in u, i.e. s·1e-10 in z)
            z_new = step.x0 + s * sol.x
            best = (np.clip(z_new, step.lb, step.ub) if box else z_new, s * sol.z, s * sol.y if ne else np.zeros(0))
            if (stationarity <= tol.kkt_stationarity * max(1.0, float(np.abs(qp.g).max()))
                    and complementarity <= tol.kkt_complementarity):
                break
        if best is None:
            return None
        self.pool.duals, self.eq_duals = best[1], best[2]
        if logger.isEnabledFor(logging.DEBUG) and best[1].size:
            logger.debug("duals %s", np.array2string(best[1], precision=3))
        return best[0]

    def solve(self, H, g, lb, ub, x0, E=None, e=None, max_rounds: int = TOLERANCES.qp.max_rounds):
        """(z, feasible): z minimises the QP over the cuts (and E z = e if given, E with orthonormal rows), after
        at most ``max_rounds`` rounds of adding cuts; feasible = λ_min(unvech(κ z)) ≥ ε. (None, False) if a QP
        failed."""
        z = None
        self.pool.prune(x0)
        # warm start of the outer approximation: the soft eigenvectors of the current (feasible) K_θ; these cuts
        # are valid everywhere, and near an active PD face they hold its tangent, so few rounds follow
        self.pool.add(self.p.unvech(x0 * self.kappa), self.tol.warm_level * self.eps_c)
        for _ in range(max_rounds):
            if not self.pool.rows.shape[0]:
                z = self.unconstrained(H, g, E, e)
                if z is None or (z < lb).any() or (z > ub).any():
                    z = self.solve_step(H, g, lb, ub, x0, E, e)
            else:
                z = self.solve_step(H, g, lb, ub, x0 if z is None else z, E, e)
            if z is None:
                return None, False
            K = self.p.unvech(z * self.kappa)
            if np.linalg.eigvalsh(K)[0] >= self.eps:
                return z, True
            added = self.pool.add(K, self.eps_c)
            if not added or time.perf_counter() > self.deadline:
                break
        return z, False

    def unconstrained(self, H, g, E=None, e=None) -> np.ndarray | None:
        """The QP without cuts and bounds: Cholesky, or the KKT system with the equalities; None if singular."""
        self.qp_solves += 1
        try:
            if E is None:
                return -scipy.linalg.cho_solve(scipy.linalg.cho_factor(H, check_finite=False), g, check_finite=False)
            n, ne = self.p.n, E.shape[0]
            Kkt = np.zeros((n + ne, n + ne))
            Kkt[:n, :n] = H
            Kkt[:n, n:] = E.T
            Kkt[n:, :n] = E
            return np.linalg.solve(Kkt, np.concatenate([-g, e]))[:n]
        except np.linalg.LinAlgError:
            return None
