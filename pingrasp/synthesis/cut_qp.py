"""Convex QPs with positive-definiteness cutting planes, solved by proxsuite (shared by synthesis and identification).

Two layers, with building separate from solving (as in qpsolvers):

* :class:`QPProblem` (min ½ xᵀHx + gᵀx s.t. E x = e, C x ≥ l, lb ≤ x ≤ ub), :class:`QPSettings`, and
  :func:`solve_qp`, which runs one proxsuite dense solve and returns a :class:`QPSolution` with a ``status``
  and its KKT residuals (:func:`kkt_residuals`);
* the PD cuts: the constraint λ_min(K) ≥ ε on a symmetric K = unvech(x) is approximated from outside by the
  half-spaces vᵀ K v ≥ ε for unit vectors v (each is implied by K ⪰ ε I, so no admissible K is cut off).
  :func:`cut_rows` gives the rows c(v) with c(v)·x = vᵀ K v; :class:`CutPool` keeps the cuts of a synthesis
  run (eigenvector cuts, pair cuts, pruning, a hard cap, the curvature of the PD face from the cut multipliers).
  :class:`~pingrasp.synthesis.subproblem.CutQP` solves the synthesis's QP subproblems over the pool, adding cuts
  on the eigenvectors of violated eigenvalues until λ_min ≥ ε (``docs/synthesis.md``).

Examples
--------
>>> prob = QPProblem(H=np.eye(2), g=np.array([-1.0, 1.0]), C=np.array([[0.0, 1.0]]), l=np.zeros(1))
>>> sol = solve_qp(prob, QPSettings(eps_abs=1e-12, max_iter=100))
>>> sol.status, (np.round(sol.x, 9) + 0.0).tolist()      # min ½‖x‖² − x₀ + x₁ with x₁ ≥ 0
('solved', [1.0, 0.0])
>>> stationarity, complementarity, _ = kkt_residuals(prob, sol)
>>> bool(stationarity < 1e-9 and complementarity < 1e-9)
True
>>> I, J = np.triu_indices(2)
>>> rows, norms = cut_rows(np.array([[1.0, 0.0]]), I, J, np.where(I == J, 1.0, 2.0))
>>> rows.tolist()                                         # c·vech(K) = K_00 for v = e₀
[[1.0, 0.0, 0.0]]
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import proxsuite

from ..results import Result
from .pattern import FreeEntries
from .tolerances import TOLERANCES, CutQPTolerances

__all__ = ["QPProblem", "QPSettings", "QPSolution", "solve_qp", "kkt_residuals", "cut_rows", "pd_cut_vectors",
           "CutPool", "largest_pd_step"]

_PQ = proxsuite.proxqp
_STATUS = {
    _PQ.QPSolverOutput.PROXQP_SOLVED: "solved",
    _PQ.QPSolverOutput.PROXQP_MAX_ITER_REACHED: "max_iter",
    _PQ.QPSolverOutput.PROXQP_PRIMAL_INFEASIBLE: "primal_infeasible",
    _PQ.QPSolverOutput.PROXQP_DUAL_INFEASIBLE: "dual_infeasible",
    _PQ.QPSolverOutput.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: "closest_primal_feasible",
    _PQ.QPSolverOutput.PROXQP_NOT_RUN: "not_run",
}


# ---------------------------------------------------------------------------------------------
# one QP: problem, settings, solve
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class QPProblem:
    """min ½ xᵀHx + gᵀx  s.t.  E x = e,  C x ≥ l,  lb ≤ x ≤ ub (the box only when ``lb`` is given)."""

    H: np.ndarray
    g: np.ndarray
    E: np.ndarray | None = None
    e: np.ndarray | None = None
    C: np.ndarray | None = None
    l: np.ndarray | None = None
    lb: np.ndarray | None = None
    ub: np.ndarray | None = None
    #: the dimensions (variables, equalities, inequalities) and whether there is a box, set from the arrays
    n: int = field(init=False)
    n_eq: int = field(init=False)
    n_in: int = field(init=False)
    has_box: bool = field(init=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "n", self.H.shape[0])
        set_(self, "n_eq", 0 if self.E is None else self.E.shape[0])
        set_(self, "n_in", 0 if self.C is None else self.C.shape[0])
        set_(self, "has_box", self.lb is not None)


@dataclass(frozen=True)
class QPSettings:
    """proxsuite settings of one solve.

    Attributes
    ----------
    eps_abs : float
        Absolute tolerance (proxsuite's ``eps_rel`` is 0).
    max_iter : int
        Outer (augmented Lagrangian) iterations.
    max_iter_in : int or None
        Inner (semi-smooth Newton) iterations per outer one; None: proxsuite's default.
    proximal : float
        Primal proximal weight ρ of proxsuite's ``init``.
    warm_start : bool
        Start from the x0, y0, z0 given to :func:`solve_qp` (else the equality-constrained initial guess).
    precondition : bool
        Let proxsuite equilibrate the problem.
    """

    eps_abs: float
    max_iter: int
    max_iter_in: int | None = None
    proximal: float = 1e-9
    warm_start: bool = False
    precondition: bool = True


@dataclass(frozen=True, eq=False)
class QPSolution(Result):
    """Result of :func:`solve_qp`.

    Attributes
    ----------
    x : ndarray
    y : ndarray
        Multipliers of E x = e.
    z : ndarray
        Multipliers of C x ≥ l (proxsuite's sign: ≤ 0 on an active lower bound).
    z_box : ndarray
        Multipliers of the box (empty without one).
    status : str
        ``"solved"``, ``"max_iter"``, ``"primal_infeasible"``, ``"dual_infeasible"``,
        ``"closest_primal_feasible"`` or ``"not_run"``.
    iterations : int
        proxsuite iterations (inner, in total).
    outer_iterations : int
        proxsuite's outer (augmented Lagrangian) iterations, which ``QPSettings.max_iter`` bounds.
    message : str
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    z_box: np.ndarray
    status: str
    iterations: int
    outer_iterations: int
    message: str

    def __post_init__(self) -> None:
        # the base class's loop over dataclasses.fields() costs ~10 µs, once per QP: freeze the arrays directly
        for a in (self.x, self.y, self.z, self.z_box):
            a.flags.writeable = False


def solve_qp(problem: QPProblem, settings: QPSettings, x0=None, y0=None, z0=None,
             schedule: Callable[[], tuple[int, int] | None] | None = None) -> QPSolution:
    """Solve ``problem`` with proxsuite's dense solver.

    With ``settings.warm_start``, x0 (and optionally the multipliers y0, z0) start the solve. proxsuite 0.8
    corrupts its heap when given z0 on a box QP: pass z0 only without a box.

    ``schedule`` runs the solve in chunks (proxsuite resumes from its previous iterate): before each chunk it
    returns that chunk's (outer, inner) iteration limits, or None to stop (status ``"time_limit"``); the total
    stays within ``settings.max_iter`` outer iterations. A schedule that returns (max_iter, max_iter_in) solves in
    one chunk, as without one. (proxsuite has no time limit of its own: this is how a deadline is kept.)

    Examples
    --------
    >>> prob = QPProblem(H=np.eye(2), g=np.array([-1.0, -1.0]), C=np.array([[1.0, 1.0]]), l=np.array([3.0]))
    >>> sol = solve_qp(prob, QPSettings(eps_abs=1e-12, max_iter=100), schedule=lambda: None)
    >>> sol.status, sol.iterations
    ('time_limit', 0)
    """
    n, ne, nc, box = problem.n, problem.n_eq, problem.n_in, problem.has_box
    qp = _PQ.dense.QP(n, ne, nc, box)
    st = qp.settings
    st.eps_abs = settings.eps_abs
    st.eps_rel = 0.0
    limits = (settings.max_iter, settings.max_iter_in) if schedule is None else schedule()
    if limits is None:
        return QPSolution(x=np.zeros(n), y=np.zeros(ne), z=np.zeros(nc), z_box=np.zeros(n if box else 0),
                          status="time_limit", iterations=0, outer_iterations=0,
                          message="proxsuite not run: no time left")
    st.max_iter = min(limits[0], settings.max_iter)
    if limits[1] is not None:
        st.max_iter_in = limits[1]
    st.initial_guess = (_PQ.InitialGuess.WARM_START if settings.warm_start
                        else _PQ.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS)
    boxes = dict(l_box=problem.lb, u_box=problem.ub) if box else {}
    qp.init(problem.H, problem.g, problem.E, problem.e, problem.C if nc else None, problem.l if nc else None,
            np.full(nc, np.inf) if nc else None, rho=settings.proximal,
            compute_preconditioner=settings.precondition, **boxes)
    if settings.warm_start:
        qp.solve(x0, y0, z0)
    else:
        qp.solve()
    res = qp.results
    iterations, outer = int(res.info.iter), int(res.info.iter_ext)
    stopped = False
    while (schedule is not None and res.info.status == _PQ.QPSolverOutput.PROXQP_MAX_ITER_REACHED
           and outer < settings.max_iter):
        limits = schedule()
        if limits is None:
            stopped = True
            break
        st.max_iter = min(limits[0], settings.max_iter - outer)
        if limits[1] is not None:
            st.max_iter_in = limits[1]
        st.initial_guess = _PQ.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.solve()
        iterations, outer = iterations + int(res.info.iter), outer + int(res.info.iter_ext)
    status = "time_limit" if stopped else _STATUS.get(res.info.status, str(res.info.status))
    z = np.array(res.z)
    return QPSolution(x=np.array(res.x), y=np.array(res.y) if ne else np.zeros(0), z=z[:nc], z_box=z[nc:],
                      status=status, iterations=iterations, outer_iterations=outer,
                      message=f"proxsuite: {status} after {iterations} iterations")


def kkt_residuals(problem: QPProblem, sol: QPSolution) -> tuple[float, float, float]:
    """(stationarity, complementarity, min slack) of a solution: max |Hx + g + Cᵀz + z_box + Eᵀy|,
    max |z_i| · max(slack_i, 0) and min (C x − l) (0 and +inf without inequalities)."""
    res = problem.H @ sol.x + problem.g
    if problem.n_in:
        res = res + problem.C.T @ sol.z
    if problem.has_box:
        res = res + sol.z_box
    if problem.n_eq:
        res = res + problem.E.T @ sol.y
    stationarity = float(np.abs(res).max())
    if not problem.n_in:
        return stationarity, 0.0, np.inf
    slack = problem.C @ sol.x - problem.l
    return stationarity, float((np.abs(sol.z) * np.maximum(slack, 0.0)).max()), float(slack.min())


# ---------------------------------------------------------------------------------------------
# PD cuts
# ---------------------------------------------------------------------------------------------

def cut_rows(vectors: np.ndarray, I: np.ndarray, J: np.ndarray, fro: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows c(v) (one per row v of ``vectors``) with c(v)·x = vᵀ unvech(x) v, over the entries (I, J) with
    weights ``fro`` (1 on the diagonal, 2 off it), and their norms."""
    rows = vectors[:, I] * vectors[:, J] * fro
    return rows, np.linalg.norm(rows, axis=1)


def pd_cut_vectors(K: np.ndarray, level: float, max_pair_cluster: int) -> np.ndarray:
    """Unit vectors v (rows) for cuts vᵀ K v ≥ ε: the eigenvectors of K with eigenvalue < level and, for clusters
    of 2..max_pair_cluster of them, the pairs (v_a ± v_b)/√2.

    On a face where k eigenvalues sit at ε the eigenvector cuts alone pin only the k diagonal entries of Vᵀ K V;
    the pairs also pin its off-diagonal entries, so that the polyhedral approximation is exact at the face in one
    round instead of gaining one direction per round.

    Examples
    --------
    >>> pd_cut_vectors(np.diag([0.0, 0.0, 5.0]), 1.0, 6).round(3).tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.707, 0.707, 0.0], [0.707, -0.707, 0.0]]
    """
    lam, V = np.linalg.eigh(K)
    low = np.nonzero(lam < level)[0]
    vecs = [V[:, k] for k in low]
    if 2 <= low.size <= max_pair_cluster:
        s = np.sqrt(0.5)
        for a in range(low.size):
            for b in range(a + 1, low.size):
                vecs += [s * (V[:, low[a]] + V[:, low[b]]), s * (V[:, low[a]] - V[:, low[b]])]
    return np.array(vecs) if vecs else np.zeros((0, K.shape[0]))


def largest_pd_step(K0: np.ndarray, K1: np.ndarray, eps: float, steps: int) -> float:
    """Largest t ∈ [0, 1] with λ_min(K0 + t (K1 − K0)) ≥ ε, given λ_min(K0) ≥ ε (bisection; λ_min is concave).

    Examples
    --------
    >>> largest_pd_step(np.eye(2), np.diag([1.0, -1.0]), 0.5, 40)      # λ_min = 1 − 2t ≥ 0.5
    0.25
    """
    if np.linalg.eigvalsh(K1)[0] >= eps:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(steps):
        t = 0.5 * (lo + hi)
        if np.linalg.eigvalsh(K0 + t * (K1 - K0))[0] >= eps:
            lo = t
        else:
            hi = t
    return lo


class CutPool:
    """The PD cuts c·z ≥ level ⇔ vᵀ K_θ v ≥ ε_c accumulated over one synthesis run (unit rows, z = x / κ).

    Attributes
    ----------
    rows : ndarray (k, n_free)
        Unit rows c.
    levels : ndarray (k,)
        ε_c / κ / ‖c(v)‖.
    vectors : ndarray (k, m)
        The unit vectors v of the cuts (joint space).
    norms : ndarray (k,)
        ‖c(v)‖ before normalisation.
    duals : ndarray (k,)
        Multipliers of the cuts in the last solved QP, in that QP's objective units divided by ``scale``
        (proxsuite's sign: ≤ 0 when active).
    scale : float
        Objective scale (largest diagonal entry of H) of the last QP built.
    n_added : int
        Cuts added in all.
    eps, eps_c : float
        The PD margin and the level of the cuts, slightly beyond it (see :class:`CutQPTolerances`).
    """

    def __init__(self, p: FreeEntries, kappa: float, eps: float, tol: CutQPTolerances = TOLERANCES.qp):
        self.p = p
        self.kappa = kappa
        self.eps = eps
        self.tol = tol
        self.eps_c = eps + max(tol.overshoot_scale * kappa, tol.overshoot_margin * eps)
        self.rows = np.zeros((0, p.n))
        self.levels = np.zeros(0)
        self.vectors = np.zeros((0, p.m))
        self.norms = np.zeros(0)
        self.duals = np.zeros(0)
        self.scale = 1.0
        self.n_added = 0

    def __len__(self) -> int:
        return self.rows.shape[0]

    def prune(self, z: np.ndarray) -> None:
        """Drop cuts that were inactive in the last QP (zero dual, positive slack at z): the pool stays small and
        proxsuite well conditioned; dropped cuts come back if they are violated again."""
        nc = len(self)
        if nc <= self.tol.prune_per_joint * self.p.m or self.duals.size != nc:
            return
        slack = self.rows @ z - self.levels
        keep = ((np.abs(self.duals) > self.tol.prune_dual)
                | (slack <= self.tol.prune_slack * max(np.abs(self.levels).max(), 1e-300)))
        if keep.all():
            return
        self._keep(np.nonzero(keep)[0])

    def _keep(self, idx: np.ndarray) -> None:
        self.rows, self.levels = self.rows[idx], self.levels[idx]
        self.vectors, self.norms = self.vectors[idx], self.norms[idx]
        self.duals = self.duals[idx]

    def add(self, K: np.ndarray, level: float) -> int:
        """Cuts vᵀ K_θ v ≥ ε_c on the eigenvectors of K with eigenvalue < level, and on (v_a ± v_b)/√2 for each pair
        of them; returns how many were new.

        Every such cut is valid for any unit v (K_θ ⪰ ε I implies it), so extra cuts never exclude an admissible
        K_θ. The pair cuts matter on a face where k eigenvalues sit at ε: the eigenvector cuts alone pin only
        the k diagonal entries of Vᵀ K_θ V, the pairs also its off-diagonal entries, so the polyhedral
        approximation is exact at the face in one round instead of gaining one direction per round."""
        Vc = pd_cut_vectors(K, level, self.tol.max_pair_cluster)
        if not Vc.shape[0]:
            return 0
        Cn, nrm = cut_rows(Vc, self.p.I, self.p.J, self.p.fro)
        Cn /= nrm[:, None]
        keep = self._new_rows(Cn)
        added = keep.size
        if added:
            self.rows = np.concatenate([self.rows, Cn[keep]])
            self.levels = np.concatenate([self.levels, self.eps_c / self.kappa / nrm[keep]])
            self.vectors = np.concatenate([self.vectors, Vc[keep]])
            self.norms = np.concatenate([self.norms, nrm[keep]])
            self.duals = np.concatenate([self.duals, np.zeros(added)])
            self.n_added += added
            self._cap(added)
        return added

    @property
    def max_rows(self) -> int:
        """The pool's hard cap (see :class:`CutQPTolerances`)."""
        return max(self.tol.max_rows_per_variable * self.p.n, self.tol.min_max_rows)

    def _cap(self, newest: int) -> None:
        """Keep at most :attr:`max_rows` cuts: drop the oldest inactive ones (zero dual in the last QP), then the
        oldest; the ``newest`` cuts, just added for a violated eigenvalue, go last. Dropping a cut never excludes
        an admissible K_θ (the pool only gets looser) and a dropped cut comes back if it is violated again."""
        k, cap = len(self), self.max_rows
        if k <= cap:
            return
        old = np.arange(k - newest)
        inactive = np.abs(self.duals[:old.size]) <= self.tol.prune_dual
        order = np.concatenate([old[inactive], old[~inactive], np.arange(old.size, k)])
        self._keep(np.sort(order[k - cap:]))

    def _new_rows(self, Cn: np.ndarray) -> np.ndarray:
        """Indices of the unit rows that are not (near-)duplicates of the pool or of each other (one Gram matrix,
        then a greedy pass on it)."""
        close = 1.0 - self.tol.duplicate_cosine
        new = np.ones(Cn.shape[0], bool)
        if self.rows.shape[0]:
            new = (Cn @ self.rows.T).max(axis=1) <= close
        cand = np.nonzero(new)[0]
        Gc = Cn[cand] @ Cn[cand].T
        if not (np.triu(Gc, 1) > close).any():
            return cand
        keep = []
        for k in range(cand.size):
            if not keep or Gc[k, keep].max() <= close:
                keep.append(k)
        return cand[keep]

    def curvature(self, K: np.ndarray) -> np.ndarray | None:
        """Hessian (z units, the QP's unscaled objective) of −Σ μ_j λ_j(K_θ): the curvature of the PD face.

        An eigenvalue at the face moves to second order as ∇²λ_j[Δ, Δ] = 2 Σ_l (u_jᵀ Δ v_l)² / (λ_j − λ_l) over
        the eigenvectors v_l off the face (eigenvalue perturbation). The linear cuts miss this term, so that
        without it the QP steps slide along their facets and the cuts converge only linearly on a curved face
        (several eigenvalues at ε); with it, the sequential QP takes Newton steps on the face. The
        multipliers μ_j are the duals of the active cuts in the last QP."""
        n = self.p.n
        mu = -self.duals * self.scale                 # proxsuite: z < 0 on an active lower bound
        act = (np.nonzero(mu > self.tol.curvature_dual * self.scale)[0] if mu.size == len(self.vectors)
               else np.zeros(0, int))
        if act.size == 0:
            return None
        lam, V = np.linalg.eigh(K)
        gap = lam - self.eps
        off = gap > self.tol.curvature_gap * max(gap[-1], 1e-300)
        if not off.any():
            return None
        U = self.vectors[act]                                              # (a, m)
        w = 2.0 * mu[act] * self.kappa / self.norms[act]
        Vo, go = V[:, off], gap[off]
        I, J = self.p.I, self.p.J
        # rows c(u, v) with c·x = uᵀ unvech(x) v, for every (active cut, off-face eigenvector) pair
        R = U[:, None, I] * Vo.T[None, :, J] + U[:, None, J] * Vo.T[None, :, I]
        R[:, :, self.p.diag] *= 0.5
        R *= np.sqrt(w[:, None] / go[None, :])[:, :, None]
        R = R.reshape(-1, n)
        return R.T @ R
