"""Reverse stiffness synthesis: joint servo stiffness K_θ for a desired grasp stiffness (thesis §3.5, SPEC §3).

Problem (SPEC §3): find a symmetric K_θ over ``grasp.joint_names`` minimising

    F(K_θ) = ‖W ⊙ (S (K_e(K_θ) − K_e^d) Sᵀ)‖_F² + ρ ‖K_θ‖_F²

subject to the coupling pattern (entries outside it are zero), bounds on diag(K_θ) and
λ_min(K_θ) ≥ ε, with the same exact K_e(K_θ) as the forward procedure (K_J included).

Algorithm
---------
* Variables: the free entries of K_θ (upper triangle restricted to the pattern), x = vech(K_θ).
* Gauss–Newton: at fixed (θ₀, f) the exact K_e satisfies dK_e = Yᵀ ΔK_θ Y (notes/exact-stiffness.md
  eq. 6.1), so r(x + δ) ≈ r(x) + A δ with A built from Y by one vectorised product. Each outer
  iteration solves the convex QP ``min ½‖A z − b‖² + ½ρ‖z‖²`` over the new K_θ = unvech(z), with a
  trust region (a box on z − x) and a ratio test. For rigid square grasps Y does not depend on
  K_θ (Y = B⁻¹D), K_e is affine and one outer iteration is exact.
* Positive definiteness by cutting planes vᵀ K_θ v ≥ ε on the eigenvectors of violating eigenvalues
  (an outer approximation of the PSD cone), accumulated across outer iterations, each QP a dense
  proxsuite QP warm-started from the previous solution. A final step toward the current (feasible)
  point guarantees λ_min ≥ ε: no indefinite K_θ is ever returned.
* The regularisation ρ is a tie-break (SPEC §4): the fit alone first (Levenberg–Marquardt); when it
  reaches the target, the least-effort exact fit (min ‖K_θ‖_F² subject to the fit, PD and bounds) by a
  sequential QP with the linearised fit as equality constraints; otherwise (closest) the full objective
  fit + ρ‖K_θ‖² is minimised, with a final fit polish kept only if it makes the target exact.

The thesis's closed-form route (eqs. 3.49, 3.53, 3.56, A.8) is :func:`closed_form_synthesis`, and the
count of Table 3.3 is :func:`controllable_dimension`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import proxsuite
import scipy.linalg

from .analysis import scaling_matrix
from .serialization import to_jsonable
from .spatial import PLANAR_TWIST_ROWS
from .errors import InfeasibleError, InvalidGraspError, SingularConfigurationError
from .grasp import Grasp, MatrixGrasp
from .stiffness import stiffness_terms
from .validation import check_array, check_symmetric

__all__ = ["SynthesisResult", "ClosedFormResult", "synthesize", "closed_form_synthesis", "minimum_norm_contact_stiffness",
           "controllable_dimension", "coupling_mask", "minimum_fingers", "generic_grasp", "TABLE_3_3", "TABLE_3_3_MEASURED", "synthesis_objective"]

_PQ = proxsuite.proxqp
_dposv = scipy.linalg.lapack.dposv       # Cholesky solve without scipy's wrapper checks (small systems)
EXACT_TOL = 1e-6
_DEBUG = bool(int(__import__("os").environ.get("PGDEBUG", "0")))

#: Table 3.3 as printed: minimum number of fingers needed to control all 21 entries of K_e, per contact kind
#: and coupling, for generic (non-singular, generic placement) fingers with as many joints as transmitted
#: components (frictionless 1, point 3, soft 4) and rigid contacts (see :func:`minimum_fingers`).
#: The soft row and the inter-finger column reproduce (point, full: 2 fingers control the 15 entries of the
#: non-singular subset, 3 all 21). Without inter-finger coupling, contacts that transmit no moment cannot
#: reach 21: every term of K_b is Tᵢᵀ Pᵢ Tᵢ with Tᵢ = [I, −r̂ᵢ] and Pᵢ symmetric, so tr(K_vω) = −Σ tr(Pᵢ r̂ᵢ) = 0
#: (at most 20 entries), and for point contacts with intra-finger coupling a force along the line joining two
#: contacts cancels between them (C(n, 2) null combinations: 3 fingers 15, 4 fingers 18, 5 fingers 20).
#: :data:`TABLE_3_3_MEASURED` lists what :func:`controllable_dimension` gives: (fingers, entries reached).
TABLE_3_3 = {
    "frictionless": {"none": 21, "intra": 21, "full": 6},
    "point": {"none": 7, "intra": 4, "full": 3},
    "soft": {"none": 6, "intra": 3, "full": 2},
}

TABLE_3_3_MEASURED = {
    "frictionless": {"none": (20, 20), "intra": (20, 20), "full": (6, 21)},
    "point": {"none": (7, 20), "intra": (5, 20), "full": (3, 21)},
    "soft": {"none": (6, 21), "intra": (3, 21), "full": (2, 21)},
}


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SynthesisResult:
    """Result of :func:`synthesize` (SPEC §4).

    Attributes
    ----------
    K_theta : ndarray (m, m)
        Joint stiffness over ``joint_names``; symmetric, in the coupling pattern, λ_min ≥ pd_margin.
    K_e : ndarray (6, 6) (planar (3, 3))
        Achieved exact grasp stiffness (unscaled, B coordinates), K_J included.
    K_desired : ndarray
        The target (unscaled).
    status : str
        ``"exact"`` (relative residual ≤ 1e-6), ``"closest"`` (the best admissible K_θ; ``message`` says
        what could not be met) or ``"infeasible"`` (no admissible K_θ keeps the grasp stable).
    residual : ndarray
        K_e − K_desired per entry (unscaled).
    relative_residual : float
        ‖W ⊙ S (K_e − K_d) Sᵀ‖_F / ‖W ⊙ S K_d Sᵀ‖_F (the numerator alone when the weighted target is zero).
    min_eigenvalue : float
        λ_min(K_θ).
    iterations : int
        Gauss–Newton (outer) iterations, polish included.
    qp_solves, cuts, qp_iterations : int
        QPs solved, PD cutting planes added, proxsuite iterations in total.
    objective : float
        F(K_θ) = fit + rho ‖K_θ‖_F² at the returned K_θ (scaled and weighted).
    fit : float
        ‖W ⊙ S (K_e − K_d) Sᵀ‖_F².
    rho : float
        The absolute regularisation weight used (``regularization`` × the mean curvature of the fit term
        at the start point).
    uncontrollable_directions : ndarray (k, d, d)
        Orthonormal (Frobenius) basis of the symmetric matrices, in the scaled coordinates S K Sᵀ, that no
        change of K_θ within the coupling pattern can produce at the solution (left null space of the
        linearised map ΔK_θ ↦ S Yᵀ ΔK_θ Y Sᵀ).
    uncontrollable_fraction : float
        Share of the scaled target's norm lying in those directions relative to the achieved K_e
        (‖P_null (S (K_d − K_e) Sᵀ)‖ / ‖S K_d Sᵀ‖).
    fixed_motions : ndarray (d, k)
        Object twists (B coordinates, columns orthonormal) that the joints cannot follow: D δx lies in the
        left null space of B = H J_θ, the null space of Ω (eqs. 3.47–3.48, A.9). Along them the stiffness is
        set by the contacts (zero if not transmitted) and the structural compliance alone.
    pd_active, bounds_active : bool
        Whether λ_min(K_θ) or a diagonal bound is at its limit.
    message : str
        One line: what was achieved and what could not be met.
    coupling_mask : ndarray (m, m) bool
    joint_names : tuple of str
    time : float
        Wall time in seconds.
    """

    K_theta: np.ndarray
    K_e: np.ndarray
    K_desired: np.ndarray
    status: str
    residual: np.ndarray
    relative_residual: float
    min_eigenvalue: float
    iterations: int
    qp_solves: int
    cuts: int
    qp_iterations: int
    objective: float
    fit: float
    rho: float
    uncontrollable_directions: np.ndarray
    uncontrollable_fraction: float
    fixed_motions: np.ndarray
    pd_active: bool
    bounds_active: bool
    message: str
    coupling_mask: np.ndarray
    joint_names: tuple
    time: float = 0.0

    def as_dict(self) -> dict:
        """All fields as JSON-ready Python objects (matrices as nested lists)."""
        return to_jsonable(self.__dict__)


@dataclass(frozen=True)
class ClosedFormResult:
    """Result of :func:`closed_form_synthesis` (the thesis's route, eqs. 3.49/3.53/3.56/A.8).

    Attributes
    ----------
    K_p : ndarray (n, n)
        Minimum-norm transmitted contact stiffness (eq. 3.53 restricted to the transmitted rows, so that it
        satisfies the contact constraints of §3.5.1 by construction).
    K_b : ndarray
        The servo/structural target K_b = K_e^d − K_J (eq. 3.35 backwards), K_J taken at the grasp's K_θ.
    K_theta : ndarray (m, m)
        Symmetric joint stiffness from eq. 3.56 (or A.8); generally full (the closed form has no coupling
        pattern) and possibly indefinite.
    positive_definite : bool
        Whether K_theta is positive definite (if not, it is not a valid servo setting: eq. 3.46).
    K_e : ndarray or None
        Forward K_e of K_theta when it is positive definite and the grasp is well posed.
    relative_residual : float or None
    method : str
    """

    K_p: np.ndarray
    K_b: np.ndarray
    K_theta: np.ndarray
    positive_definite: bool
    K_e: np.ndarray | None
    relative_residual: float | None
    method: str

    def as_dict(self) -> dict:
        return to_jsonable(self.__dict__)


# ---------------------------------------------------------------------------------------------
# coupling patterns and vech parametrisation
# ---------------------------------------------------------------------------------------------

def coupling_mask(grasp, coupling="full") -> np.ndarray:
    """Boolean m×m pattern of the free entries of K_θ over ``grasp.joint_names``.

    ``"none"``: diagonal; ``"intra"``: block-diagonal per finger chain (each contact's ``joint_names``;
    chains sharing a joint are merged into one block); ``"full"``; or an explicit symmetric boolean
    m×m array (its diagonal must be free).
    """
    names = list(grasp.joint_names)
    m = len(names)
    if isinstance(coupling, str):
        if coupling == "none":
            return np.eye(m, dtype=bool)
        if coupling == "full":
            return np.ones((m, m), dtype=bool)
        if coupling == "intra":
            parent = list(range(m))

            def find(i):
                while parent[i] != i:
                    parent[i] = parent[parent[i]]
                    i = parent[i]
                return i
            for s in grasp.contacts:
                idx = [names.index(j) for j in s.joint_names if j in names]
                for a in idx[1:]:
                    parent[find(a)] = find(idx[0])
            roots = np.array([find(i) for i in range(m)])
            return roots[:, None] == roots[None, :]
        raise InvalidGraspError(f"coupling must be 'none', 'intra', 'full' or an {m}x{m} boolean mask, got {coupling!r}")
    mask = np.asarray(coupling)
    if mask.shape != (m, m):
        raise InvalidGraspError(f"a coupling mask must be {m}x{m} over grasp.joint_names {names}, got shape {mask.shape}")
    if mask.dtype != bool:
        if not np.all(np.isin(mask, (0, 1))):
            raise InvalidGraspError("a coupling mask must be boolean (True where K_theta may be non-zero)")
        mask = mask.astype(bool)
    if not np.array_equal(mask, mask.T):
        i, j = np.argwhere(mask != mask.T)[0]
        raise InvalidGraspError(f"the coupling mask must be symmetric: entry [{i},{j}] differs from [{j},{i}]")
    if not mask.diagonal().all():
        k = int(np.argmin(mask.diagonal()))
        raise InvalidGraspError(f"the coupling mask must leave the diagonal free (joint {names[k]!r} has no stiffness, "
                                "so K_theta could not be positive definite)")
    return mask


def _free_entries(mask: np.ndarray):
    I, J = np.nonzero(np.triu(mask))
    return I, J


class _Param:
    """x = free entries of K_θ (upper triangle in the pattern); K = unvech(x)."""

    def __init__(self, mask):
        self.m = mask.shape[0]
        self.I, self.J = _free_entries(mask)
        self.n = self.I.size
        self.diag = self.I == self.J
        self.dpos = np.nonzero(self.diag)[0]          # positions of K_ii in x, in joint order
        order = np.argsort(self.I[self.dpos])
        self.dpos = self.dpos[order]
        self.fro = np.where(self.diag, 1.0, 2.0)       # ‖K‖_F² = Σ fro_k x_k²
        m = self.m
        # flat indices into m×m matrices for the pairwise gathers of the second-order terms: X[I_a, J_b] etc.
        self.flat = {(a, b): (u[:, None] * m + v[None, :]) for a, u in (("I", self.I), ("J", self.J))
                     for b, v in (("I", self.I), ("J", self.J))}

    def vech(self, K):
        return K[self.I, self.J]

    def unvech(self, x):
        K = np.zeros((self.m, self.m))
        K[self.I, self.J] = x
        K[self.J, self.I] = x
        return K

    def cut(self, v):
        """Row c with cᵀx = vᵀ K v."""
        return v[self.I] * v[self.J] * self.fro


# ---------------------------------------------------------------------------------------------
# the objective (shared by the synthesis, its tests and the benchmark reference)
# ---------------------------------------------------------------------------------------------

class _Objective:
    """Scaled/weighted residual r(K_θ) = w ⊙ vech(S (K_e − K_d) Sᵀ) (√2 on off-diagonals) and its Jacobian."""

    def __init__(self, grasp, K_desired, r_c=None, weights=None, terms=None):
        self.terms = terms if terms is not None else stiffness_terms(grasp)
        self.planar = self.terms.planar
        d = 3 if self.planar else 6
        self.d = d
        self.K_d = check_symmetric(K_desired, "K_desired", d)
        self.S = np.eye(d) if r_c is None else scaling_matrix(r_c, d)
        if weights is None:
            Wsq = np.ones((d, d))
        else:
            W = check_array(weights, "weights", (d, d))
            if np.any(W < 0):
                raise InvalidGraspError("weights must be non-negative")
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

    def evaluate(self, K_theta, second: bool = False):
        """(K_e, r, Ys, well_posed, P) or None if the stiffness problem is singular at K_θ.

        P = [𝒦⁻¹]_θθ (m × m) when ``second``: dY = −P ΔK_θ Y, so d²K_e[Δ₁, Δ₂] = −Yᵀ(Δ₁PΔ₂ + Δ₂PΔ₁)Y."""
        try:
            K_e, Y, ok = self.terms.K_e(K_theta)
            P = None
            if second:
                P = np.linalg.inv(self.terms.kkt_matrix(K_theta))[:self.terms.m, :self.terms.m]
        except (SingularConfigurationError, np.linalg.LinAlgError):
            return None
        if self.planar:
            Y = Y[:, PLANAR_TWIST_ROWS]
        Ys = Y @ self.S.T
        r = (self.S @ K_e @ self.S.T)[self.pa, self.pb] * self.w - self.target
        return K_e, r, Ys, ok, P

    def second_order(self, K_theta, ev, p: "_Param", weights=None):
        """Σ_k w_k ∇²r_k over the free entries (n_free × n_free): with w = r (default) the non-Gauss–Newton part
        of ½∇²‖r‖², with Lagrange multipliers w the curvature of the constraint r = 0."""
        P = ev[4]
        if P is None:
            P = np.linalg.inv(self.terms.kkt_matrix(K_theta))[:self.terms.m, :self.terms.m]
        c = np.where(self.pa == self.pb, 1.0, 2.0)
        R = np.zeros((self.d, self.d))
        v = (ev[1] if weights is None else weights) * self.w / c
        R[self.pa, self.pb] = v
        R[self.pb, self.pa] = v                      # R̂ = Wsq ⊙ S(K_e − K_d)Sᵀ
        Ys = ev[2]
        M = Ys @ R @ Ys.T
        f, Mf, Pf = p.flat, M.ravel(), np.ascontiguousarray(P).ravel()
        T = (Mf[f["I", "J"]] * Pf[f["J", "I"]] + Mf[f["I", "I"]] * Pf[f["J", "J"]]
             + Mf[f["J", "J"]] * Pf[f["I", "I"]] + Mf[f["J", "I"]] * Pf[f["I", "J"]])
        h = np.where(p.diag, 0.5, 1.0)
        T *= h[:, None] * h[None, :]
        return -(T + T.T)

    def jacobian(self, Ys, p: _Param):
        """∂r/∂x (n_out × n_free): columns vech(S Yᵀ E_k Y Sᵀ) ⊙ w, one vectorised product."""
        Yi, Yj = Ys[p.I], Ys[p.J]
        A = Yi[:, self.pa] * Yj[:, self.pb] + Yj[:, self.pa] * Yi[:, self.pb]
        A[p.diag] *= 0.5
        return A.T * self.w[:, None]


def synthesis_objective(grasp, K_theta, K_desired, r_c=None, weights=None, rho=0.0) -> float:
    """F(K_θ) = ‖W ⊙ S (K_e(K_θ) − K_d) Sᵀ‖_F² + rho ‖K_θ‖_F² (SPEC §3), evaluated by the forward procedure."""
    ob = _Objective(grasp, K_desired, r_c, weights)
    K = np.asarray(K_theta, float)
    ev = ob.evaluate(K)
    if ev is None:
        return np.inf
    return float(ev[1] @ ev[1] + rho * np.sum(K * K))


# ---------------------------------------------------------------------------------------------
# QP with PD cutting planes
# ---------------------------------------------------------------------------------------------

class _CutQP:
    """min ½ zᵀHz + gᵀz  s.t.  lb ≤ z ≤ ub,  C z ≥ ε_c (accumulated PD cuts), in normalised units."""

    def __init__(self, p: _Param, kappa: float, eps: float, max_cut_rounds: int = 30):
        self.p = p
        self.kappa = kappa
        self.eps = eps                                 # target margin, absolute
        self.eps_c = eps + max(1e-7 * kappa, 1e-6 * eps)   # cuts slightly beyond ε: λ_min ≥ ε is reached finitely
        self.cuts = np.zeros((0, p.n))            # unit rows c, c·z ≥ level  ⇔  vᵀ K_θ v ≥ ε_c
        self.cut_levels = np.zeros(0)
        self.cut_vecs = np.zeros((0, p.m))        # the unit vectors v of the cuts (joint space)
        self.cut_norms = np.zeros(0)              # ‖c(v)‖ before normalisation
        self.last_hs = 1.0                        # objective scale of the last QP (its duals are in those units)
        self.deadline = np.inf
        self.last_duals = np.zeros(0)
        self.last_eq_duals = np.zeros(0)
        self.pruned = 0
        self.n_added = 0
        self.max_cut_rounds = max_cut_rounds
        self.qp_solves = 0
        self.qp_iterations = 0
        self.failures = 0

    def _proxqp(self, H, g, lb, ub, x0, E=None, e=None):
        n, nc = self.p.n, len(self.cuts)
        ne = 0 if E is None else E.shape[0]
        hs = max(float(np.max(np.diag(H))), 1e-300)
        self.last_hs = hs
        C, lo = self.cuts, self.cut_levels
        # diagonal lower bounds of 0 are implied by the PD margin: a box only for real bounds or a trust region
        box = bool(np.any(np.isfinite(ub)) or np.any(lb > 0))
        if box:
            x0 = np.clip(x0, lb, ub)
        # the QP is posed in the step u = (z − x0)/s, normalised so that H ~ 1 and the gradient or the constraint
        # violation at x0 ~ 1: proxsuite's tolerances are absolute, and near convergence (gradient 1e-12) it
        # would otherwise accept x0 after one iteration whatever the conditioning
        g0 = H @ x0 + g
        s = float(np.max(np.abs(g0))) / hs
        if ne:
            s = max(s, float(np.max(np.abs(E @ x0 - e))))
        if nc:
            s = max(s, float(np.max(lo - C @ x0)))
        if not np.isfinite(s):
            return None
        if s <= 1e-300:
            self.last_duals = np.zeros(nc)
            return x0
        Hu, gu = H / hs, g0 / (s * hs)
        Eu = E
        eu = (e - E @ x0) / s if ne else None
        lou = (lo - C @ x0) / s
        lbu, ubu = (lb - x0) / s, (ub - x0) / s
        best = None
        # 1st try: warm start from u = 0, unpreconditioned (the QP is normalised: unit cut rows, orthonormal E;
        # the preconditioner would cost more than the solve); 2nd (if the KKT check fails): cold, preconditioned
        for attempt in range(2):
            if attempt == 1 and time.perf_counter() > self.deadline:
                break
            qp = _PQ.dense.QP(n, ne, nc, box)
            st_ = qp.settings
            st_.eps_abs = 1e-10
            st_.eps_rel = 0.0
            st_.max_iter = 400
            st_.max_iter_in = 100
            st_.initial_guess = (_PQ.InitialGuess.WARM_START if attempt == 0
                                 else _PQ.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS)
            # a small primal proximal weight: the fit Hessians are rank-deficient + tiny ρ (cond ~1e7-1e10);
            # proxsuite's default 1e-6 needs ~200 iterations there, 1e-9 two to four, same objective
            boxes = dict(l_box=lbu, u_box=ubu) if box else {}
            qp.init(Hu, gu, Eu, eu, C if nc else None, lou if nc else None, np.full(nc, np.inf) if nc else None,
                    rho=1e-9, compute_preconditioner=(attempt == 1), **boxes)
            if attempt == 0:
                # warm start: u = 0 and, without a box, the previous QP's multipliers (the cut pool keeps them
                # aligned; new cuts start at 0). Box QPs: x only (passing z corrupts the heap in proxsuite 0.8)
                y0 = self.last_eq_duals / s if ne and self.last_eq_duals.size == ne else None
                z0 = self.last_duals / s if nc and not box and self.last_duals.size == nc else None
                qp.solve(np.zeros(n), y0, z0)
            else:
                qp.solve()
            self.qp_solves += 1
            self.qp_iterations += int(qp.results.info.iter)
            status = qp.results.info.status
            if _DEBUG:
                print(f"      qp n={n} cuts={nc} iter={qp.results.info.iter} status={status} attempt={attempt} s={s:.2e}")
            if status != _PQ.QPSolverOutput.PROXQP_SOLVED:
                continue
            u, z = np.array(qp.results.x), np.array(qp.results.z)
            zc = z[:nc]
            # KKT check (proxsuite 0.8 sometimes stops early after a warm start from x alone, with an inactive
            # cut carrying a multiplier): stationarity and complementarity
            res = Hu @ u + gu + C.T @ zc
            if box:
                res = res + z[nc:]
            if ne:
                res = res + Eu.T @ np.array(qp.results.y)
            kkt = np.abs(res).max()
            slack = C @ u - lou
            comp = float(np.max(np.abs(zc) * np.maximum(slack, 0.0))) if nc else 0.0
            # duals in the units of the objective divided by hs; the box exactly (proxsuite meets it to its
            # tolerance in u, i.e. s·1e-10 in z)
            z_new = x0 + s * u
            best = (np.clip(z_new, lb, ub) if box else z_new, s * zc, s * np.array(qp.results.y) if ne else np.zeros(0))
            if kkt <= 1e-6 * max(1.0, np.abs(gu).max()) and comp <= 1e-8:
                break
        if best is None:
            self.failures += 1
            return None
        self.last_duals, self.last_eq_duals = best[1], best[2]
        if _DEBUG and best[1].size:
            print("      duals", np.array2string(best[1], precision=3))
        return best[0]

    def prune(self, z):
        """Drop cuts that were inactive in the last QP (zero dual, positive slack at z): the pool stays small and
        proxsuite well conditioned; dropped cuts come back if they are violated again."""
        nc = len(self.cuts)
        if nc <= 2 * self.p.m or self.last_duals.size != nc:
            return
        slack = self.cuts @ z - self.cut_levels
        keep = (np.abs(self.last_duals) > 1e-12) | (slack <= 1e-9 * max(np.max(np.abs(self.cut_levels)), 1e-300))
        if keep.all():
            return
        idx = np.nonzero(keep)[0]
        self.cuts, self.cut_levels = self.cuts[idx], self.cut_levels[idx]
        self.cut_vecs, self.cut_norms = self.cut_vecs[idx], self.cut_norms[idx]
        self.last_duals = self.last_duals[idx]
        self.pruned += nc - idx.size

    def add_cuts(self, K, level):
        """Cuts vᵀ K_θ v ≥ ε_c on the eigenvectors of K with eigenvalue < level, and on (v_a ± v_b)/√2 for each pair
        of them; returns how many were new.

        Every such cut is valid for any unit v (K_θ ⪰ ε I implies it), so extra cuts never exclude an admissible
        K_θ. The pair cuts matter on a face where k eigenvalues sit at ε: the eigenvector cuts alone pin only
        the k diagonal entries of Vᵀ K_θ V, the pairs also its off-diagonal entries, so the polyhedral
        approximation is exact at the face in one round instead of gaining one direction per round."""
        lam, V = np.linalg.eigh(K)
        low = np.nonzero(lam < level)[0]
        vecs = [V[:, k] for k in low]
        if 2 <= low.size <= 6:
            s = np.sqrt(0.5)
            for a in range(low.size):
                for b in range(a + 1, low.size):
                    vecs += [s * (V[:, low[a]] + V[:, low[b]]), s * (V[:, low[a]] - V[:, low[b]])]
        if not vecs:
            return 0
        Vc = np.array(vecs)
        I, J = self.p.I, self.p.J
        Cn = Vc[:, I] * Vc[:, J] * self.p.fro                # rows c(v): c·x = vᵀ K v
        nrm = np.linalg.norm(Cn, axis=1)
        Cn /= nrm[:, None]
        # drop (near-)duplicates of the pool and of each other (one Gram matrix, then a greedy pass on it)
        new = np.ones(Cn.shape[0], bool)
        if self.cuts.shape[0]:
            new = np.max(Cn @ self.cuts.T, axis=1) <= 1.0 - 1e-9
        cand = np.nonzero(new)[0]
        Gc = Cn[cand] @ Cn[cand].T
        if np.any(np.triu(Gc, 1) > 1.0 - 1e-9):
            keep = []
            for k in range(cand.size):
                if not keep or np.max(Gc[k, keep]) <= 1.0 - 1e-9:
                    keep.append(k)
            keep = cand[keep]
        else:
            keep = cand
        added = keep.size
        if added:
            self.cuts = np.concatenate([self.cuts, Cn[keep]])
            self.cut_levels = np.concatenate([self.cut_levels, self.eps_c / self.kappa / nrm[keep]])
            self.cut_vecs = np.concatenate([self.cut_vecs, Vc[keep]])
            self.cut_norms = np.concatenate([self.cut_norms, nrm[keep]])
            self.last_duals = np.concatenate([self.last_duals, np.zeros(added)])
            self.n_added += added
        return added

    def curvature(self, K):
        """Hessian (z units, the QP's unscaled objective) of −Σ μ_j λ_j(K_θ): the curvature of the PD face.

        An eigenvalue at the face moves to second order as ∇²λ_j[Δ, Δ] = 2 Σ_l (u_jᵀ Δ v_l)² / (λ_j − λ_l) over
        the eigenvectors v_l off the face (eigenvalue perturbation). The linear cuts miss this term, so that
        without it the QP steps slide along their facets and the cuts converge only linearly on a curved face
        (several eigenvalues at ε); with it, the sequential QP takes Newton steps on the face. The
        multipliers μ_j are the duals of the active cuts in the last QP."""
        n = self.p.n
        mu = -self.last_duals * self.last_hs                 # proxsuite: z < 0 on an active lower bound
        act = np.nonzero(mu > 1e-12 * self.last_hs)[0] if mu.size == len(self.cut_vecs) else np.zeros(0, int)
        if act.size == 0:
            return None
        lam, V = np.linalg.eigh(K)
        gap = lam - self.eps
        off = gap > 1e-3 * max(gap[-1], 1e-300)
        if not off.any():
            return None
        U = self.cut_vecs[act]                                              # (a, m)
        w = 2.0 * mu[act] * self.kappa / self.cut_norms[act]
        Vo, go = V[:, off], gap[off]
        I, J = self.p.I, self.p.J
        # rows c(u, v) with c·x = uᵀ unvech(x) v, for every (active cut, off-face eigenvector) pair
        R = U[:, None, I] * Vo.T[None, :, J] + U[:, None, J] * Vo.T[None, :, I]
        R[:, :, self.p.diag] *= 0.5
        R *= np.sqrt(w[:, None] / go[None, :])[:, :, None]
        R = R.reshape(-1, n)
        return R.T @ R

    def solve(self, H, g, lb, ub, x0, E=None, e=None):
        """Return (z, feasible): z minimises the QP over the cuts (and E z = e if given, E with orthonormal rows);
        feasible = λ_min(unvech(z κ)) ≥ ε."""
        z = None
        self.prune(x0)
        # warm start of the outer approximation: the soft eigenvectors of the current (feasible) K_θ; these cuts
        # are valid everywhere, and near an active PD face they hold its tangent, so few rounds follow
        self.add_cuts(self.p.unvech(x0 * self.kappa), 4.0 * self.eps_c)
        for _ in range(self.max_cut_rounds):
            if not self.cuts.shape[0]:
                z = self._unconstrained(H, g, E, e)
                if z is None or np.any(z < lb) or np.any(z > ub):
                    z = self._proxqp(H, g, lb, ub, x0, E, e)
            else:
                z = self._proxqp(H, g, lb, ub, x0 if z is None else z, E, e)
            if z is None:
                return None, False
            K = self.p.unvech(z * self.kappa)
            if np.linalg.eigvalsh(K)[0] >= self.eps:
                return z, True
            added = self.add_cuts(K, self.eps_c)
            if not added or time.perf_counter() > self.deadline:
                break
        return z, False

    def _unconstrained(self, H, g, E, e):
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


def _pd_step(K0, K1, eps):
    """Largest t ∈ [0, 1] with λ_min(K0 + t (K1 − K0)) ≥ ε, given λ_min(K0) ≥ ε (bisection; concave λ_min)."""
    if np.linalg.eigvalsh(K1)[0] >= eps:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(40):
        t = 0.5 * (lo + hi)
        if np.linalg.eigvalsh(K0 + t * (K1 - K0))[0] >= eps:
            lo = t
        else:
            hi = t
    return lo


# ---------------------------------------------------------------------------------------------
# synthesize
# ---------------------------------------------------------------------------------------------

def _min_norm_step(A: np.ndarray, r: np.ndarray) -> np.ndarray:
    """δ ≈ A⁺ r, the minimum-norm Gauss–Newton step, as Aᵀ (A Aᵀ + τ I)⁻¹ r (a small Cholesky solve instead of an
    SVD; τ = 1e-12 of the mean diagonal only regularises the rank-deficient cases, where r lies in the range)."""
    G = A @ A.T
    G[np.diag_indices_from(G)] += 1e-12 * max(float(np.trace(G)) / G.shape[0], 1e-300)
    _, y, info = _dposv(G, r)
    if info != 0:
        return np.linalg.lstsq(A, r, rcond=1e-10)[0]
    return A.T @ y


def _minimum_effort(ob: _Objective, p: _Param, qp: _CutQP, x, ev, kappa: float, lb_n, ub_n, linear_map: bool,
                    tol: float, max_iter: int):
    """The tie-break for an achievable target: min ‖K_θ‖_F² subject to the exact fit r(K_θ) = 0, PD and bounds.

    Sequential QP on the fit manifold, started from an exact fit x. Each step solves
    min Σ fro z² + ½ δzᵀ H_λ δz  s.t.  V_rᵀ δz = V_rᵀ δz_GN (the fit's linearisation on the range of A, rows
    orthonormal), the PD cuts and the bounds, where H_λ = Σ λ_k ∇²r_k is the curvature of the fit manifold
    weighted by the least-squares multipliers λ of the current point (exact Newton–Lagrange steps, quadratic
    convergence; dropped where it makes the reduced Hessian indefinite). The step is then pulled back onto the
    manifold by minimum-norm Gauss–Newton steps and kept only if the fit stays within ``tol``, K_θ admissible
    and the effort lower. Affine maps (rigid square grasps) need one QP. Returns (x, ev, iterations)."""
    F_s = ob.target_norm2 if ob.target_norm2 > 0 else 1.0
    fit_ok = (lambda e: float(e[1] @ e[1]) <= tol ** 2 * F_s)
    effort = (lambda v: float(np.sum(p.fro * v * v)))
    n_it = 0
    E0 = effort(x)
    eye = np.where(p.diag, 1.0, 0.0)

    def project(x1):
        """Back onto the admissible exact fits: the PD margin by eigenvalue clipping restricted to the pattern
        (plus a diagonal shift for what the restriction lost; second order in the step on a curved face), the
        fit by minimum-norm Gauss–Newton; None if it fails."""
        # the QP meets the box only to proxsuite's tolerance (1e-10 in z), beyond the 1e-12 test below
        x1 = x1.copy()
        x1[p.dpos] = np.clip(x1[p.dpos], lb_n[p.dpos] * kappa, ub_n[p.dpos] * kappa)
        for _ in range(8):
            lam, V = np.linalg.eigh(p.unvech(x1))
            lmin = lam[0]
            if lmin < qp.eps:
                # the nearest K_θ ⪰ ε I (eigenvalue clipping), restricted to the pattern, then a diagonal shift
                # for what the restriction lost (none for full coupling)
                x1 = x1 + p.vech((V * np.maximum(qp.eps_c - lam, 0.0)) @ V.T)
                l2 = np.linalg.eigvalsh(p.unvech(x1))[0]
                if l2 < qp.eps_c:
                    x1 = x1 + (qp.eps_c - l2) * eye
            if (np.any(x1[p.dpos] < lb_n[p.dpos] * kappa - 1e-12 * kappa)
                    or np.any(x1[p.dpos] > ub_n[p.dpos] * kappa + 1e-12 * kappa)):
                return None, None
            ev1 = ob.evaluate(p.unvech(x1))
            if ev1 is None or not ev1[3]:
                return None, None
            if fit_ok(ev1):                 # (λ_min ≥ ε holds here, clipped if needed)
                return x1, ev1
            # diagonal entries that sit on a bound stay there in the restoration step
            Ar = ob.jacobian(ev1[2], p)
            at_b = np.zeros(p.n, bool)
            dd = x1[p.dpos]
            at_b[p.dpos] = ((dd <= lb_n[p.dpos] * kappa + 1e-9 * kappa) | (dd >= ub_n[p.dpos] * kappa - 1e-9 * kappa))
            Ar[:, at_b] = 0.0
            x1 = x1 - _min_norm_step(Ar, ev1[1])
        return None, None

    for _ in range(max_iter):
        if time.perf_counter() > qp.deadline:
            break
        n_it += 1
        z0 = x / kappa
        Az = ob.jacobian(ev[2], p) * kappa
        U, sv, Vt = np.linalg.svd(Az, full_matrices=False)
        rank = int(np.sum(sv > 1e-9 * sv[0])) if sv.size and sv[0] > 0 else 0
        if rank == p.n:
            break                                   # the fit fixes K_θ: nothing to trade
        Hq = np.diag(2.0 * p.fro)
        if not linear_map:
            lam = -(U[:, :rank] @ ((Vt[:rank] @ (2.0 * p.fro * z0)) / sv[:rank]))   # Aᵀλ = −∇E (least squares)
            H2 = ob.second_order(p.unvech(x), ev, p, weights=lam) * kappa ** 2
            N = Vt[rank:].T
            try:
                np.linalg.cholesky(N.T @ (Hq + H2) @ N)
                Hq = Hq + H2
            except np.linalg.LinAlgError:
                pass
        Hpd = qp.curvature(p.unvech(x))
        if Hpd is not None:
            Hq = Hq + Hpd
        gq = -(Hq - np.diag(2.0 * p.fro)) @ z0
        E = Vt[:rank]
        e = E @ z0 - (U[:, :rank].T @ ev[1]) / sv[:rank]
        z, feasible = qp.solve(Hq, gq, lb_n, ub_n, z0, E, e)
        if z is None:
            break
        dz = z - z0
        pred = -(2.0 * float(np.sum(p.fro * z0 * dz)) + 0.5 * float(dz @ Hq @ dz)) * kappa ** 2
        if pred <= 1e-7 * E0 and fit_ok(ev):
            break                                   # converged: the model promises no useful decrease
        accepted = False
        for _ in range(6):                         # backtracking on the manifold step
            x1, ev1 = project(z * kappa)
            if ev1 is not None and (effort(x1) < effort(x) or not fit_ok(ev)):
                accepted = True
                break
            z = 0.5 * (z + z0)
        if _DEBUG:
            print(f"  effort it: accepted={accepted} E={effort(x1) if accepted else None} rank={rank}/{p.n} "
                  f"feas={feasible} cuts={qp.cuts.shape[0]} pred={pred:.3g}")
        if not accepted:
            break
        E_old = effort(x)
        x, ev = x1, ev1
        actual = E_old - effort(x)
        # stop when converged, or in the Newton regime (the model predicted the decrease to 10 %: the next
        # decrease would be of the order of this one squared)
        if linear_map or actual <= 1e-8 * E0 or (actual <= 1e-4 * E0 and abs(actual / pred - 1.0) < 0.1):
            break
        # or when the decrease is small and the model no longer predicts it (backtracked steps on a curved face
        # of a large pattern: each further iteration buys < 1e-4 of the effort at the price of the first ones)
        if actual <= 1e-4 * E0 and actual < 0.5 * pred:
            break
    return x, ev, n_it


def _bounds(bounds, m, eps, names):
    lo = np.zeros(m)
    hi = np.full(m, np.inf)
    if bounds is not None:
        try:
            b_lo, b_hi = bounds
        except (TypeError, ValueError):
            raise InvalidGraspError("bounds must be a (lo, hi) pair of numbers or of per-joint arrays") from None
        lo = np.broadcast_to(np.asarray(-np.inf if b_lo is None else b_lo, float), (m,)).copy()
        hi = np.broadcast_to(np.asarray(np.inf if b_hi is None else b_hi, float), (m,)).copy()
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
            raise InvalidGraspError("bounds contain NaN")
        bad = np.nonzero(lo > hi)[0]
        if bad.size:
            k = bad[0]
            raise InvalidGraspError(f"bounds: lower bound {lo[k]:.6g} exceeds upper bound {hi[k]:.6g} for joint {names[k]!r}")
    bad = np.nonzero(hi < eps)[0]
    if bad.size:
        k = bad[0]
        raise InfeasibleError(f"the upper bound {hi[k]:.6g} on the servo stiffness of joint {names[k]!r} is below the "
                              f"positive-definiteness margin {eps:.6g} (λ_min(K_θ) ≤ min diag K_θ); raise the bound "
                              "or lower pd_margin")
    return lo, hi


def _start_point(grasp, p: _Param, mask, lo, hi, eps, ob: _Objective):
    """A feasible, well-posed start: the grasp's K_θ in the pattern, else diagonal versions of it, stiffer if needed."""
    K_g = np.asarray(grasp.joint_stiffness, float)
    d = np.clip(np.diag(K_g), np.maximum(lo, eps * 1.01), hi)
    cands = [np.where(mask, K_g, 0.0), np.diag(d)]
    for s in (10.0, 100.0, 1e3, 1e4):
        cands.append(np.diag(np.clip(d * s, np.maximum(lo, eps * 1.01), hi)))
    for K in cands:
        if np.any(K.diagonal() < lo) or np.any(K.diagonal() > hi):
            continue
        if np.linalg.eigvalsh(K)[0] < eps:
            continue
        ev = ob.evaluate(K)
        if ev is not None and ev[3]:
            return K, ev
    return None, None


def _mask_blocks(mask: np.ndarray):
    """The diagonal blocks of a block-diagonal mask (each block full), or None for other patterns."""
    m = mask.shape[0]
    seen, blocks = np.zeros(m, bool), []
    for i in range(m):
        if not seen[i]:
            b = np.nonzero(mask[i])[0]
            if seen[b].any() or not mask[np.ix_(b, b)].all():
                return None
            seen[b] = True
            blocks.append(b)
    block_mask = np.zeros_like(mask)
    for b in blocks:
        block_mask[np.ix_(b, b)] = True
    return blocks if np.array_equal(block_mask, mask) else None


def _face_refinement(ob: "_Objective", p: "_Param", K: np.ndarray, blocks, eps: float, rho: float, deadline: float,
                     lo: np.ndarray, hi: np.ndarray, scale: float, max_iter: int = 200):
    """Refine a closest solution: saddle-free Newton (|Hessian| plus a Levenberg–Marquardt damping, ratio test) on
    K_θ = L Lᵀ + ε' I with L block-lower-triangular, which is positive definite with margin ε' > ε by
    construction and keeps a block-diagonal pattern.

    Eigenvector cuts approximate a curved PD face (several eigenvalues at ε) by facets, and the cut-QP steps
    crawl along the flat valleys of unreachable targets (fit saturating as K_θ grows, only ρ bounding it);
    this smooth parametrisation follows both. At the face L is singular and the tail converges linearly:
    the iteration stops at a predicted decrease of 1e-9 of F. With x = vech(K_θ(v)) quadratic in v = entries of L,
    ∇_v F = Dᵀ g and ∇²_v F = Dᵀ H D + 2 (Ĝ ⊗ 1)[same column of L], where D = ∂x/∂v, g and H the gradient and
    exact Hessian of F in x (_Objective.second_order) and Ĝ the symmetric matrix of g. Returns the refined K_θ
    or None."""
    m = K.shape[0]
    eps1 = eps * (1.0 + 1e-9)
    idx = [(b[i], b[j]) for b in blocks for i in range(len(b)) for j in range(i + 1)]
    ra = np.array([a for a, _ in idx])          # L[ra, cb] are the variables
    cb = np.array([c for _, c in idx])
    I, J = p.I, p.J
    eqIa, eqJa = (I[:, None] == ra[None, :]), (J[:, None] == ra[None, :])
    same_col = cb[:, None] == cb[None, :]
    cfac = np.where(p.diag, 1.0, 2.0)

    def state(v):
        L = np.zeros((m, m))
        L[ra, cb] = v
        Kv = L @ L.T + eps1 * np.eye(m)
        ev = ob.evaluate(Kv)
        if ev is None or not ev[3]:
            return None
        x = p.vech(Kv)
        return L, Kv, x, ev, (float(ev[1] @ ev[1]) + rho * float(np.sum(p.fro * x * x))) / scale

    def derivatives(st):
        L, Kv, x, ev, _ = st
        A = ob.jacobian(ev[2], p)
        g = (2.0 * A.T @ ev[1] + 2.0 * rho * p.fro * x) / scale
        H = (2.0 * (A.T @ A + ob.second_order(Kv, ev, p)) + np.diag(2.0 * rho * p.fro)) / scale
        D = eqIa * L[J][:, cb] + L[I][:, cb] * eqJa
        G = np.zeros((m, m))
        G[I, J] = g / cfac
        G[J, I] = g / cfac
        Hv = D.T @ H @ D + 2.0 * G[np.ix_(ra, ra)] * same_col
        return D.T @ g, 0.5 * (Hv + Hv.T)

    # start at K (raised to the margin ε' if it sits between ε and ε')
    lift = max(eps1 - float(np.linalg.eigvalsh(K)[0]), 0.0) + 1e-12 * np.abs(K).max()
    try:
        L0 = np.linalg.cholesky(K + (lift - eps1) * np.eye(m))
    except np.linalg.LinAlgError:
        return None
    st = state(L0[ra, cb])
    if st is None:
        return None
    v = L0[ra, cb]
    mu = 1e-8
    grad, Hv = derivatives(st)
    for _ in range(max_iter):
        if time.perf_counter() > deadline:
            break
        if not (np.all(np.isfinite(Hv)) and np.all(np.isfinite(grad))):
            break
        dscale = max(float(np.mean(np.abs(np.diag(Hv)))), 1e-300)
        # saddle-free Newton: |Hv| (eigenvalues by absolute value) plus the damping μ, so that the negative
        # curvature of the factorisation's saddles near the face is followed downhill instead of damping
        # every direction
        w, Q = np.linalg.eigh(Hv)
        step = -Q @ ((Q.T @ grad) / (np.abs(w) + mu * dscale))
        pred = -float(grad @ step + 0.5 * step @ Hv @ step)
        if pred <= 1e-9 * st[4]:        # the tail converges only linearly (L is singular at the face)
            break
        new = state(v + step)
        ratio = (st[4] - new[4]) / pred if new is not None else -1.0
        if ratio < 1e-4:
            mu = max(10.0 * mu, 1e-8)
            if mu > 1e8:
                break
            continue
        v, st = v + step, new
        if _DEBUG:
            print(f"    face newton F={st[4]:.12e} pred={pred:.3g} ratio={ratio:.3f} mu={mu:.2g} "
                  f"lam/eps={np.linalg.eigvalsh(st[1])[:3] / eps}")
        mu = mu / 10.0 if ratio > 0.75 else (mu * 4.0 if ratio < 0.25 else mu)
        grad, Hv = derivatives(st)
    K1 = 0.5 * (st[1] + st[1].T)
    l1 = float(np.linalg.eigvalsh(K1)[0])          # L Lᵀ rounds at ~u‖K‖, which can exceed ε' − ε
    if l1 < eps1:
        K1 = K1 + (eps1 - l1 + 4 * np.finfo(float).eps * np.abs(K1).max()) * np.eye(m)
        if np.linalg.eigvalsh(K1)[0] < eps:
            return None
    if np.any(K1.diagonal() < lo) or np.any(K1.diagonal() > hi):
        return None
    return K1


def synthesize(grasp, K_desired, coupling="full", r_c=None, weights=None, regularization: float = 1e-6,
               pd_margin: float | None = None, bounds=None, max_iter: int = 50, effort_rounds: int = 20,
               time_limit: float = 10.0) -> SynthesisResult:
    """Joint servo stiffness K_θ achieving a desired grasp stiffness as closely as possible (thesis §3.5, SPEC §3).

    Minimises ``‖W ⊙ (S (K_e(K_θ) − K_d) Sᵀ)‖_F² + ρ ‖K_θ‖_F²`` over symmetric K_θ in the coupling pattern,
    with bounds on diag(K_θ) and λ_min(K_θ) ≥ pd_margin, using the exact K_e (K_J included) of
    :func:`pingrasp.grasp_stiffness`, so that forward(synthesize(K)) reproduces an achievable K.

    Parameters
    ----------
    grasp : Grasp or MatrixGrasp
        The grasp (configuration, contacts, preload). Its ``joint_stiffness`` is the start point.
    K_desired : (6, 6) array_like (planar: (3, 3))
        Target K_e, unscaled, B coordinates, symmetric (it may be indefinite: the result is then the closest
        positive-definite-K_θ solution).
    coupling : {"none", "intra", "full"} or (m, m) bool array
        Pattern of the free entries of K_θ (diagonal; block-diagonal per finger chain; full; explicit mask,
        e.g. for coupled tendons).
    r_c : float, optional
        Characteristic length: the fit is measured on S K Sᵀ (eqs. 3.36–3.37, SPEC §1). Only scales the
        objective.
    weights : (d, d) array_like, optional
        Non-negative entry weights W (symmetrised as √((W_ij² + W_ji²)/2)).
    regularization : float
        Relative weight of the low-effort term: ρ = regularization × the mean curvature of the fit term
        (mean diagonal of AᵀA) at the start point. A tie-break: an achievable target is reproduced and,
        among the exact fits, the one of least ‖K_θ‖_F² returned (any regularization > 0 gives the same
        exact result); it only weighs in when the target is out of reach (``"closest"``). 0: the first
        exact fit found.
    pd_margin : float, optional
        ε in λ_min(K_θ) ≥ ε, absolute, joint-stiffness units. Default: 1e-3 × the mean diagonal of the grasp's
        joint stiffness; at least 1e-9 of it (smaller margins give numerically singular K_θ).
    bounds : (lo, hi), optional
        Bounds on the servo stiffnesses diag(K_θ): numbers or per-joint arrays (None for no bound).
    max_iter : int
        Gauss–Newton iterations (the whole run is bounded: QPs have iteration limits, cut rounds are capped).
    effort_rounds : int
        Sequential-QP iterations of the least-effort tie-break after an exact fit (0: the first exact fit
        found).
    time_limit : float
        Wall-clock bound in seconds: the iterations stop there and the best admissible K_θ so far is returned
        (proxsuite reports some infeasible or degenerate QPs only by running to its iteration limit).

    Returns
    -------
    SynthesisResult

    Raises
    ------
    InvalidGraspError
        Malformed target, weights, coupling or bounds.
    InfeasibleError
        The bounds contradict the positive-definiteness margin.
    SingularConfigurationError
        Rigid contacts lock the fingers (the stiffness is infinite for every K_θ).

    Notes
    -----
    Contact constraints and joint constraints (eqs. 3.47–3.48): directions of K_e outside the range of
    ΔK_θ ↦ Yᵀ ΔK_θ Y (within the pattern) cannot be set by the servos; they are reported in
    ``uncontrollable_directions``, and the object motions that the joints cannot follow (null space of Ω, the
    left null space of B) in ``fixed_motions``. A positive definite K_θ always gives a positive semidefinite
    K_b (Appendix A.5), so the PD constraint is the thesis's "safe approach" of §3.5.

    Algorithm: Levenberg–Marquardt/Gauss–Newton steps on the free entries, each a proxsuite dense QP
    with eigenvector cutting planes vᵀ K_θ v ≥ ε (outer approximation of the PD cone; pair cuts
    (v_a ± v_b)/√2 on small clusters of low eigenvalues; the face's curvature from the cut duals in the QP
    Hessian). An exact fit is followed by the tie-break: least ‖K_θ‖_F² on the exact-fit manifold, a
    sequential QP whose equality constraints are the linearised fit (see ``_minimum_effort``). For block
    patterns (``"intra"``, ``"full"``) an unreachable target is refined by Newton's method in the
    parametrisation K_θ = L Lᵀ + ε′ I (ε′ ≳ ε, L block-lower-triangular, PD by construction), followed by
    a few cut-QP steps; the better admissible point is kept.
    """
    t_start = time.perf_counter()
    if not isinstance(grasp, (Grasp, MatrixGrasp)):
        raise InvalidGraspError(f"synthesize needs a pingrasp.Grasp, got {type(grasp).__name__}")
    ob = _Objective(grasp, K_desired, r_c, weights)
    names = tuple(grasp.joint_names)
    m = len(names)
    mask = coupling_mask(grasp, coupling)
    p = _Param(mask)
    K_g = np.asarray(grasp.joint_stiffness, float)
    kappa = float(np.mean(np.abs(np.diag(K_g))))
    if pd_margin is None:
        eps = 1e-3 * kappa
    else:
        eps = float(pd_margin)
        if not np.isfinite(eps) or eps <= 0:
            raise InvalidGraspError(f"pd_margin must be a positive number (joint-stiffness units), got {pd_margin!r}")
        if eps < 1e-9 * kappa:
            raise InvalidGraspError(f"pd_margin {eps:.3g} is below 1e-9 of the grasp's mean joint stiffness {kappa:.3g}: "
                                    "a K_theta with that margin is numerically singular (the forward procedure rejects "
                                    "it); use a margin of at least 1e-9 of the joint stiffness scale")
    regularization = float(regularization)
    if not np.isfinite(regularization) or regularization < 0:
        raise InvalidGraspError(f"regularization must be non-negative, got {regularization!r}")
    lo, hi = _bounds(bounds, m, eps, names)

    K0, ev0 = _start_point(grasp, p, mask, lo, hi, eps, ob)
    if K0 is None and ob.terms.locked_components():
        raise SingularConfigurationError(ob.terms.locking_message())
    if K0 is None:
        K = np.diag(np.clip(np.diag(K_g), np.maximum(lo, eps), hi))
        return _result(grasp, ob, p, mask, K, None, "infeasible", 0, None, 0.0, eps, lo, hi, t_start,
                       "no admissible K_theta keeps this grasp stable (the hand buckles under the preload for every "
                       "K_theta tried within the bounds): raise the upper bounds or reduce the contact forces")
    A0 = ob.jacobian(ev0[2], p)
    # normalisation: variables z = x / κ, objective / F_s
    F_s = ob.target_norm2 if ob.target_norm2 > 0 else max(float(ev0[1] @ ev0[1]), 1e-300)
    curv = float(np.mean(np.sum(A0 * A0, axis=0)))
    rho = regularization * curv
    qp = _CutQP(p, kappa, eps)
    qp.deadline = t_start + float(time_limit)
    lb_n = np.full(p.n, -np.inf)
    ub_n = np.full(p.n, np.inf)
    lb_n[p.dpos] = np.maximum(lo, -np.inf) / kappa
    ub_n[p.dpos] = hi / kappa

    def F_of(x, ev, rho_, center):
        dx = x - center
        return float(ev[1] @ ev[1]) + rho_ * float(np.sum(p.fro * dx * dx))

    def gauss_newton(x, ev, rho_, proximal, iters_left, delta0=np.inf, mu0=1e-3, stop_rel=0.01 * EXACT_TOL,
                     stall=False):
        """Trust-region (Gauss–)Newton on F; proximal=True damps toward the current point (polish).

        The model Hessian is the exact one, AᵀA + Σ r_k ∇²r_k + ρ (d²K_e from 𝒦⁻¹, see _Objective.second_order),
        when it is positive definite, else the Gauss–Newton AᵀA + ρ."""
        delta = delta0
        mu = mu0            # Levenberg–Marquardt damping μ·curv‖z − x‖² (relative to the fit's mean curvature)
        it = 0
        A = ob.jacobian(ev[2], p)
        zero = np.zeros(p.n)
        sF = np.sqrt(F_s)
        shrink = 0.0        # last accepted fit ratio F_new / F_old: Gauss–Newton alone while it converges fast
        while it < iters_left and time.perf_counter() < qp.deadline:
            it += 1
            center = x if proximal else zero
            rho_n = rho_ * kappa ** 2 / F_s
            An = A * (kappa / sF)
            H_gn = An.T @ An
            H_gn[np.diag_indices(p.n)] += rho_n * p.fro
            Hq = H_gn
            # the non-Gauss–Newton term is proportional to the residual: skip it near an exact fit and while
            # Gauss–Newton contracts the residual fast (a reachable target)
            if not linear_map and float(ev[1] @ ev[1]) > 1e-6 * F_s and shrink > 0.25:
                H2 = ob.second_order(K_of(x), ev, p) * (kappa ** 2 / F_s)
                Hn = H_gn + H2
                try:
                    np.linalg.cholesky(Hn)
                    Hq = Hn
                except np.linalg.LinAlgError:
                    pass
            # gradient of ½F (normalised), model ½ zᵀ Hq z + gq·z around z0 = x / κ, plus the LM damping
            z0 = x / kappa
            grad = An.T @ (ev[1] / sF) + rho_n * p.fro * ((x - center) / kappa)
            Hd = Hq.copy()
            Hpd = qp.curvature(K_of(x))      # the PD face's curvature (Lagrangian term; not part of the model of F)
            if Hpd is not None:
                Hd += Hpd
            Hd[np.diag_indices(p.n)] += mu * curv * kappa ** 2 / F_s * p.fro
            gq = grad - Hd @ z0
            lb = lb_n.copy()
            ub = ub_n.copy()
            if np.isfinite(delta):
                lb = np.maximum(lb, z0 - delta)
                ub = np.minimum(ub, z0 + delta)
            z, feasible = qp.solve(Hd, gq, lb, ub, z0)
            if z is None:
                # proxsuite hit its iteration limit (a degenerate or nearly unbounded QP): a tighter trust region
                delta = 0.25 * (delta if np.isfinite(delta) else 1.0)
                if delta <= 1e-10:
                    break
                continue
            x_new = z * kappa
            K_cur, K_new = K_of(x), K_of(x_new)
            if not feasible:
                t = _pd_step(K_cur, K_new, eps)
                x_new = x + t * (x_new - x)
                K_new = K_of(x_new)
            dz = (x_new - x) / kappa
            pred = -F_s * float(2.0 * grad @ dz + dz @ Hq @ dz)     # decrease of the model of F
            m_old = F_of(x, ev, rho_, center)
            if pred <= 1e-15 * F_s + 1e-11 * m_old or np.max(np.abs(dz)) <= 1e-13:
                if mu <= 1e-10:
                    break
                mu = 1e-12          # converged at this damping: confirm with (almost) none
                continue
            ev_new = ob.evaluate(K_new)
            if ev_new is None or not ev_new[3]:
                delta = 0.25 * np.max(np.abs(dz))
                mu = max(10 * mu, 1e-6)
                continue
            actual = m_old - F_of(x_new, ev_new, rho_, center)
            ratio = actual / pred
            if _DEBUG:
                print(f"    it {it} F={m_old / F_s:.10e} pred={pred / F_s:.3e} act={actual / F_s:.3e} ratio={ratio:.3f} "
                      f"delta={delta:.3g} newton={Hq is not H_gn} feas={feasible} cuts={qp.cuts.shape[0]} "
                      f"lam={np.linalg.eigvalsh(K_new)[0]:.4g} step={np.max(np.abs(dz)):.3g}")
            if ratio < 1e-4:
                delta = 0.25 * np.max(np.abs(dz))
                mu = max(10 * mu, 1e-6)
                if delta <= 1e-13:
                    break
                continue
            if ratio > 0.5:
                mu = max(mu / 10, 1e-12)
            elif ratio < 0.25:
                mu = 4 * mu
            A = ob.jacobian(ev_new[2], p)
            slow = shrink > 0.5
            shrink = float(ev_new[1] @ ev_new[1]) / max(float(ev[1] @ ev[1]), 1e-300)
            x, ev = x_new, ev_new
            if stall and slow and shrink > 0.5 and float(ev[1] @ ev[1]) > 1e-4 * F_s:
                break            # two steps in a row less than halved the fit, still 1 % away: unreachable
            if ratio > 0.75 and np.isfinite(delta) and np.max(np.abs(dz)) >= 0.5 * delta:
                delta = 3.0 * delta
            if linear_map and not proximal and feasible and not np.isfinite(delta):
                break            # K_e affine in K_θ: the QP just solved is the exact problem
            if actual <= 1e-15 * F_s + 1e-11 * m_old and mu <= 1e-10:
                break
            if rho_ == 0.0 and float(ev[1] @ ev[1]) <= stop_rel ** 2 * F_s:
                break            # the target is reproduced well inside the "exact" tolerance
        return x, ev, it

    K_of = p.unvech
    terms = ob.terms
    # rigid square grasps: Y = B⁻¹D does not depend on K_θ, K_e is affine (notes/exact-stiffness.md §6)
    linear_map = bool(not np.any(terms.C) and terms.B.shape[0] == terms.B.shape[1]
                      and np.linalg.matrix_rank(terms.B) == terms.B.shape[0])
    x, ev = p.vech(K0), ev0
    fit_of = (lambda e: float(e[1] @ e[1]))
    rel_of = (lambda e: np.sqrt(fit_of(e) / F_s) if ob.target_norm2 > 0 else np.sqrt(fit_of(e)))
    x_start, ev_start = x, ev
    # phase 1: the fit alone (Levenberg–Marquardt: trust-region (Gauss–)Newton damped toward the current K_θ).
    # Achievable targets end here "exact"; the effort tie-break then moves along the exact fits.
    blocks = _mask_blocks(mask)
    face_refinable = blocks is not None and len(blocks) < m
    if face_refinable:
        qp.max_cut_rounds = 6     # on a PD face the cuts crawl: the Newton refinement of phase 2 takes over
    n1 = min(max_iter, 6 if face_refinable else 30)
    tie_break = rho > 0 and effort_rounds > 0

    def least_effort(x, ev):
        # the tie-break: least effort among the exact fits (SPEC: ρ must not stop an exact target)
        rounds, qp.max_cut_rounds = qp.max_cut_rounds, 2    # the projection restores λ_min ≥ ε; more rounds crawl
        out = _minimum_effort(ob, p, qp, x, ev, kappa, lb_n, ub_n, linear_map, 0.1 * EXACT_TOL, effort_rounds)
        qp.max_cut_rounds = rounds
        return out

    def fit_polish(x, ev):
        """The fit alone from (x, ev), then (with a tie-break) the least-effort SQP, whose equality
        constraints finish the fit; returns the result if it is exact, else None."""
        stop = 1e-4 if tie_break else 0.01 * EXACT_TOL
        x3, ev3, k = gauss_newton(x, ev, 0.0, True, 10, mu0=1e-6, stop_rel=stop)
        # the SQP's restoration (undamped minimum-norm Gauss–Newton) converges from farther than these
        # trust-region steps, which alternate on strongly curved fits; worth trying when the fit still
        # shrinks (an unreachable target's residual stalls)
        if tie_break and (rel_of(ev3) <= 1e-4 or (rel_of(ev3) <= 3e-3 and rel_of(ev3) <= 0.5 * rel_of(ev))):
            x4, ev4, k4 = least_effort(x3, ev3)
            k += k4
            if rel_of(ev4) <= 0.1 * EXACT_TOL:
                x3, ev3 = x4, ev4
        return (x3, ev3, k) if rel_of(ev3) <= EXACT_TOL else (None, None, k)

    # with a tie-break the fit stops at 1e-4: the least-effort SQP, whose equality constraints are the
    # linearised fit, finishes it (and the fit resumes if that does not end exact)
    stop1 = 1e-4 if tie_break else 0.01 * EXACT_TOL
    # (block patterns: the Newton refinement of phase 2 handles unreachable targets better than the cut-QP
    # steps, so the fit phase gives up as soon as it stalls)
    x, ev, n_it = gauss_newton(x, ev, 0.0, not linear_map, n1, mu0=1e-6, stop_rel=stop1, stall=face_refinable)
    # a block pattern's short fit phase continues while it still contracts the fit 100× per round (a reachable
    # target far from the start), so that ρ in phase 2 does not stop it short of exact
    f_prev = fit_of(ev_start)
    while face_refinable and n_it < min(max_iter, 30) and rel_of(ev) > stop1 and fit_of(ev) < 0.01 * f_prev:
        f_prev = fit_of(ev)
        x, ev, k = gauss_newton(x, ev, 0.0, not linear_map, 6, mu0=1e-6, stop_rel=stop1, stall=True)
        n_it += k
    if tie_break and rel_of(ev) <= 1e-4:
        x1, ev1, k = least_effort(x, ev)
        n_it += k
        if rel_of(ev1) <= 0.1 * EXACT_TOL:
            x, ev = x1, ev1
        else:
            x, ev, k = gauss_newton(x, ev, 0.0, True, n1, mu0=1e-6)
            n_it += k
            if rel_of(ev) <= 0.1 * EXACT_TOL:
                x, ev, k = least_effort(x, ev)
                n_it += k
    qp.max_cut_rounds = 30
    # an exact (≤ EXACT_TOL) point so far: ρ in phase 2 must not turn it into a 'closest' result
    best_exact = min([c for c in ((x, ev), (x_start, ev_start)) if rel_of(c[1]) <= EXACT_TOL],
                     key=lambda c: float(np.sum(p.fro * c[0] ** 2)), default=None)
    if rel_of(ev) > 0.1 * EXACT_TOL:
        # phase 2: not achievable — minimise the full objective fit + ρ‖K_θ‖² (bounded even when the fit's
        # infimum needs an infinite servo stiffness), from the better start in that objective
        F1 = F_of(x, ev, rho, np.zeros(p.n))
        F0 = F_of(x_start, ev_start, rho, np.zeros(p.n))
        xs, evs = (x, ev) if F1 <= F0 else (x_start, ev_start)
        if face_refinable:
            # coupled block patterns: Newton in K_θ = L Lᵀ + ε'I from the fit phase's point (PD by construction,
            # smooth on a curved PD face and along the flat valleys of unreachable targets, where the cut-QP
            # steps crawl)
            x2, ev2 = xs, evs
            K_ref = _face_refinement(ob, p, p.unvech(x2), blocks, eps, rho, qp.deadline, lo, hi, scale=F_s)
            refined = False
            if K_ref is not None:
                ev_ref = ob.evaluate(K_ref)
                if (ev_ref is not None and ev_ref[3]
                        and F_of(p.vech(K_ref), ev_ref, rho, np.zeros(p.n)) < F_of(x2, ev2, rho, np.zeros(p.n))):
                    x2, ev2, refined = p.vech(K_ref), ev_ref, True
            if not refined:
                # the refinement failed (time limit, bounds): cut-QP steps instead (they only accept improvements)
                x2, ev2, k = gauss_newton(x2, ev2, rho, False, max_iter)
                n_it += k
        else:
            x2, ev2, k = gauss_newton(xs, evs, rho, False, max_iter)
            n_it += k
        # near the target (or exact already): a fit polish without ρ, kept only if exact (ρ is only a tie-break;
        # an exact fit found here still gets the least-effort tie-break)
        if rel_of(ev2) < 3e-2:
            x3, ev3, k = fit_polish(x2, ev2)
            n_it += k
            if x3 is not None:
                x2, ev2 = x3, ev3
        x, ev = x2, ev2
        if rel_of(ev) > EXACT_TOL and best_exact is not None:
            x, ev = best_exact
            x3, ev3, k = fit_polish(x, ev)
            n_it += k
            if x3 is not None:
                x, ev = x3, ev3
    rel = rel_of(ev)
    status = "exact" if rel <= EXACT_TOL else "closest"
    return _result(grasp, ob, p, mask, p.unvech(x), ev, status, n_it, qp, rho, eps, lo, hi, t_start, None)


def _result(grasp, ob, p, mask, K, ev, status, n_it, qp, rho, eps, lo, hi, t_start, message):
    d = ob.d
    if ev is None:
        ev = ob.evaluate(K)
    if ev is not None:
        K_e, r, Ys = ev[0], ev[1], ev[2]
        A = ob.jacobian(Ys, p)
        fit = float(r @ r)
    else:
        K_e = np.full((d, d), np.nan)
        A = np.zeros((ob.target.size, p.n))
        r = np.full(ob.target.size, np.nan)
        fit = np.inf
    lam = float(np.linalg.eigvalsh(K)[0])
    # uncontrollable directions of the scaled K_e (left null space of the unweighted map)
    A_s = A / np.where(ob.w > 0, ob.w, 1.0)[:, None] * np.where(ob.pa == ob.pb, 1.0, np.sqrt(2.0))[:, None]
    U, sv, _ = np.linalg.svd(A_s, full_matrices=True)
    rank = int(np.sum(sv > 1e-9 * max(sv.max() if sv.size else 0.0, 1e-300)))
    null = U[:, rank:]
    dirs = np.zeros((null.shape[1], d, d))
    off = ob.pa != ob.pb
    for k in range(null.shape[1]):
        u = null[:, k].copy()
        u[off] /= np.sqrt(2.0)
        M = np.zeros((d, d))
        M[ob.pa, ob.pb] = u
        M[ob.pb, ob.pa] = u
        dirs[k] = M
    Kd_s = ob.S @ ob.K_d @ ob.S.T
    dev = (ob.S @ (ob.K_d - K_e) @ ob.S.T)[ob.pa, ob.pb] * np.where(off, np.sqrt(2.0), 1.0) if ev is not None else None
    tn = np.linalg.norm(Kd_s)
    frac = float(np.linalg.norm(null.T @ dev) / tn) if (dev is not None and tn > 0) else 0.0
    # fixed motions: null space of Bᵀ D (eqs. 3.47–3.48, A.9)
    terms = ob.terms
    Dm = terms.D[:, PLANAR_TWIST_ROWS] if ob.planar else terms.D
    M = terms.B.T @ Dm
    _, s2, Vt = np.linalg.svd(M)
    tol2 = 1e-9 * max(np.linalg.norm(terms.B) * np.linalg.norm(Dm), 1e-300)
    r2 = int(np.sum(s2 > tol2))
    fixed = Vt[r2:].T
    diagK = K.diagonal()
    at_lo = np.isfinite(lo) & (lo > 0) & (diagK <= np.where(np.isfinite(lo), lo, 0.0) * (1 + 1e-7) + 1e-12)
    at_hi = np.isfinite(hi) & (diagK >= np.where(np.isfinite(hi), hi, 0.0) * (1 - 1e-7) - 1e-12)
    bounds_active = bool(np.any(at_lo) or np.any(at_hi))
    pd_active = bool(lam <= eps * (1 + 1e-4) + 1e-9 * max(np.abs(diagK).max(), 1e-300))
    rel = float(np.sqrt(fit / ob.target_norm2)) if ob.target_norm2 > 0 else float(np.sqrt(fit))
    objective = fit + rho * float(np.sum(K * K))
    if message is None:
        message = _message(status, rel, frac, pd_active, bounds_active, mask, ob, K_e, eps)
    return SynthesisResult(
        K_theta=K, K_e=K_e, K_desired=ob.K_d.copy(), status=status, residual=K_e - ob.K_d, relative_residual=rel,
        min_eigenvalue=lam, iterations=int(n_it), qp_solves=qp.qp_solves if qp else 0, cuts=qp.n_added if qp else 0,
        qp_iterations=qp.qp_iterations if qp else 0, objective=objective, fit=fit, rho=float(rho),
        uncontrollable_directions=dirs, uncontrollable_fraction=frac, fixed_motions=fixed, pd_active=pd_active,
        bounds_active=bounds_active, message=message, coupling_mask=mask.copy(), joint_names=tuple(grasp.joint_names),
        time=time.perf_counter() - t_start)


def _message(status, rel, frac, pd_active, bounds_active, mask, ob, K_e, eps) -> str:
    if status == "exact":
        return f"target reproduced (relative residual {rel:.2g})"
    reasons = []
    if frac > 1e-6:
        kind = "diagonal" if mask.sum() == mask.shape[0] else ("full" if mask.all() else "restricted")
        reasons.append(f"{100 * frac:.3g}% of the target lies in directions the joints cannot set with {kind} coupling "
                       "(contact/joint constraints, eqs. 3.47-3.48; see uncontrollable_directions)")
    Kd_ev = np.linalg.eigvalsh(ob.S @ ob.K_d @ ob.S.T)
    if Kd_ev[0] < -1e-12 * max(abs(Kd_ev[-1]), 1e-300):
        reasons.append("the target is indefinite, which a positive definite K_theta cannot give without geometric "
                       "softening (Appendix A.5)")
    if pd_active:
        reasons.append(f"positive definiteness is active (lambda_min(K_theta) = pd_margin {eps:.3g})")
    if bounds_active:
        reasons.append("a servo stiffness bound is active")
    if not reasons:
        reasons.append("the achievable set does not contain the target")
    S = ob.S
    dev = np.abs(S @ (K_e - ob.K_d) @ S.T)
    i, j = np.unravel_index(np.argmax(dev), dev.shape)
    return (f"closest admissible K_e: relative residual {rel:.3g}, largest miss at entry [{i},{j}]; "
            + "; ".join(reasons))


# ---------------------------------------------------------------------------------------------
# closed-form baseline (eqs. 3.49, 3.53, 3.56, A.8)
# ---------------------------------------------------------------------------------------------

def minimum_norm_contact_stiffness(D: np.ndarray, K_b: np.ndarray) -> np.ndarray:
    """Eq. 3.53: the minimum-Frobenius-norm K_p with Dᵀ K_p D = K_b, K_p = D (DᵀD)⁻¹ K_b (DᵀD)⁻¹ Dᵀ.

    D stacks the transmitted rows H ^P_B J of all contacts, so K_p satisfies the contact constraints of
    §3.5.1 by construction; a singular DᵀD (not force closure) uses the pseudo-inverse (eq. 3.52)."""
    Dp = np.linalg.pinv(D)
    Kp = Dp.T @ K_b @ Dp
    return 0.5 * (Kp + Kp.T)


def closed_form_synthesis(grasp, K_desired, method: str = "3.56", r_c=None, K_p=None) -> ClosedFormResult:
    """The thesis's closed-form reverse procedure (§3.5.1, §3.5.3): a baseline for :func:`synthesize`.

    1. K_b = K_e^d − K_J (eq. 3.35 backwards), with K_J at the grasp's own K_θ (exact when K_J does not
       depend on K_θ: no redundancy, or zero preload).
    2. K_p: minimum norm (eq. 3.53) in transmitted contact coordinates.
    3. K_θ: ``method="3.56"``: C_θ = B* (K_p⁻¹ − C̃) B*ᵀ (eqs. 3.54–3.56, K_p inverted on its non-singular
       subspace; works for rigid contacts); ``method="A.8"``: K_θ = [B* Ω B*ᵀ]⁻¹ − Bᵀ C̃⁻¹ B with
       Ω = C̃ − C̃ K_p C̃ (eqs. 3.47, 3.49, A.8; needs C̃ invertible).

    The result is generally full (no coupling pattern) and may be indefinite (eq. 3.46):
    ``positive_definite`` says whether it is a valid servo setting.

    ``K_p`` (n × n, transmitted contact coordinates) replaces step 2 by a contact stiffness of your choice
    (the thesis's A.4.4 constructs one satisfying eqs. 3.47–3.48); step 3 then inverts it exactly when it is
    the K_p of some K_θ and B has full column rank.
    """
    if method not in ("3.56", "A.8"):
        raise InvalidGraspError(f"method must be '3.56' or 'A.8', got {method!r}")
    terms = stiffness_terms(grasp)
    d = 3 if terms.planar else 6
    K_d = check_symmetric(K_desired, "K_desired", d)
    K_g = np.asarray(grasp.joint_stiffness, float)
    K_e0, _, _, _ = terms.solve(K_g, geometric=True)
    K_b0, _, _, _ = terms.solve(K_g, geometric=False)
    K_J = K_e0 - K_b0
    K_b = K_d - K_J
    Dm = terms.D[:, PLANAR_TWIST_ROWS] if terms.planar else terms.D
    if K_p is None:
        Kp = minimum_norm_contact_stiffness(Dm, K_b)
    else:
        Kp = check_symmetric(K_p, "K_p", Dm.shape[0])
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
    K_theta = 0.5 * (K_theta + K_theta.T)
    lam = np.linalg.eigvalsh(K_theta)
    pd = bool(lam[0] > 1e-12 * max(abs(lam[-1]), 1e-300))
    K_e, rel = None, None
    if pd:
        ob = _Objective(grasp, K_d, r_c, None, terms)
        ev = ob.evaluate(K_theta)
        if ev is not None and ev[3]:
            K_e = ev[0]
            rel = float(np.sqrt((ev[1] @ ev[1]) / ob.target_norm2)) if ob.target_norm2 > 0 else None
    return ClosedFormResult(K_p=Kp, K_b=K_b, K_theta=K_theta, positive_definite=pd, K_e=K_e, relative_residual=rel,
                            method=method)


# ---------------------------------------------------------------------------------------------
# controllability (Table 3.3)
# ---------------------------------------------------------------------------------------------

def controllable_dimension(grasp, coupling="full", rtol: float = 1e-9) -> int:
    """How many independent entries of K_b the joint servos can set under a coupling pattern (Table 3.3).

    The rank of the linear map ΔK_θ ↦ ΔK_b = Y_bᵀ ΔK_θ Y_b (K_θ restricted to the pattern), Y_b the joint
    motion of the forward procedure (eqs. 3.18–3.22) at the grasp's K_θ; with rigid contacts and square
    non-singular B (the thesis's setting) the map is linear and the count exact. At most 21 (planar 6).
    """
    terms = stiffness_terms(grasp, second_order=False)
    K = np.asarray(grasp.joint_stiffness, float)
    _, motion, _, _ = terms.solve(K, geometric=False)
    Y = motion[:, PLANAR_TWIST_ROWS] if terms.planar else motion
    p = _Param(coupling_mask(grasp, coupling))
    d = Y.shape[1]
    pa, pb = np.triu_indices(d)
    Yi, Yj = Y[p.I], Y[p.J]
    A = Yi[:, pa] * Yj[:, pb] + Yj[:, pa] * Yi[:, pb]
    sv = np.linalg.svd(A, compute_uv=False)
    if sv.size == 0:
        return 0
    return int(np.sum(sv > rtol * sv.max()))


_N_ROWS = {"frictionless": 1, "point": 3, "soft": 4, "complete": 6}


def generic_grasp(kind: str, n_fingers: int, joints_per_finger: int | None = None, seed: int = 0,
                  compliance: float = 0.0) -> MatrixGrasp:
    """A generic grasp at matrix level: n_fingers contacts of one kind at random points/normals on a unit ball,
    random (non-singular) finger Jacobians with ``joints_per_finger`` joints (default: the contact's transmitted
    components, so that B_i is square), rigid contacts unless ``compliance`` > 0 (C_s = compliance · I)."""
    rng = np.random.default_rng(seed)
    mj = _N_ROWS[kind] if joints_per_finger is None else int(joints_per_finger)
    Js, As = [], []
    for _ in range(n_fingers):
        r = rng.normal(size=3)
        r *= rng.uniform(0.5, 1.5) / np.linalg.norm(r)
        n = -r / np.linalg.norm(r) + 0.7 * rng.normal(size=3)     # inward, generically not through the centre
        n /= np.linalg.norm(n)
        Q, _ = np.linalg.qr(np.column_stack([rng.normal(size=3), rng.normal(size=3), n]))
        Ax = np.column_stack([Q[:, 1], Q[:, 0], n]) if np.linalg.det(np.column_stack([Q[:, 1], Q[:, 0], n])) > 0 \
            else np.column_stack([Q[:, 0], Q[:, 1], n])
        R = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        A = np.block([[Ax.T, Ax.T @ R.T], [np.zeros((3, 3)), Ax.T]])
        As.append(A)
        Js.append(rng.normal(size=(6, mj)))
    m = mj * n_fingers
    Cs = None if compliance <= 0 else [compliance * np.eye(6)] * n_fingers
    return Grasp.from_matrices(Js, As, [kind] * n_fingers, np.eye(m), structural_compliance=Cs)


def minimum_fingers(kind: str, coupling: str, joints_per_finger: int | None = None, target: int = 21,
                    max_fingers: int = 30, seed: int = 0) -> int | None:
    """Smallest number of generic fingers (see :func:`generic_grasp`) whose servos control ``target`` independent
    entries of K_b under ``coupling`` (Table 3.3 for the defaults); None if not reached by ``max_fingers``."""
    for nf in range(1, max_fingers + 1):
        if controllable_dimension(generic_grasp(kind, nf, joints_per_finger, seed), coupling) >= target:
            return nf
    return None
