"""Least-dissipation engine for several contacts on one planar object (thesis ch. 6, eqs. 6.1, 6.3–6.5).

The object's twist t = (v_x, v_y, ω_z) of a reference point minimises the dissipated power

    D(t) = Σ_i h_i(ξ_i(t)),   ξ_i(t) = u_i − A_i t,   h_i(ξ) = max_{ℓ ∈ L_i} ℓ·ξ = ξ·load_i(ξ),

where u_i is finger i's twist at its contact point p_i, A_i t = (v + ω ẑ × p_i, ω) the object's twist there
and L_i the limit surface's set (the support function h_i is convex and positively homogeneous). D is
convex, and 0 ∈ ∂D(t) is exactly the equilibrium Σ_i A_iᵀ ℓ_i = 0 of friction loads ℓ_i ∈ ∂h_i(ξ_i): a
sliding contact carries load_i(ξ_i) (maximum dissipation, normality), a sticking one (ξ_i = 0) any load
inside L_i (∂h_i(0) = L_i). This is the multi-finger form of eq. 6.1 (f = ∂P/∂v) with no external force.

An optional equality wᵀt = 1 turns the same engine into the applied-load problem of §6.4.2: fixed fingers,
an external wrench s·w of fixed direction; s = min D on that plane is the magnitude at which the object
starts to move (the Lagrange multiplier of the constraint), and the minimiser is its motion.

The method uses only the surfaces' ``load`` (and the caller's ``gauge`` for certificates):

1. the twists at which the object moves with one finger (ξ_j = 0 for a moment-bearing contact j) are
   exact candidates: each is tested by its KKT conditions (the sticking load, from equilibrium, inside L_j);
2. otherwise a damped Newton method on D smoothed at ξ = 0 (√(h² + ε²) − ε, ε → 0) with a tiny least-slip
   regulariser, then an active-set solve on the contacts whose slip vanished: their slip (all of it, or the
   linear part for a point finger) is held at zero and the rest minimised on that affine subspace; the
   sticking loads follow from equilibrium (their multipliers);
3. if the KKT conditions still fail (kinks of polyhedral surfaces), a cutting-plane LP on loads sampled on
   the surfaces (column generation) whose dual gives exact-equilibrium loads inside the surfaces.

Everything runs in units scaled by a length L (spread of the contacts and the surfaces' λ), a twist scale V
and a load scale F, about the contacts' centroid; the caller un-scales. Where the least-dissipation twist is
not unique (e.g. two point fingers pulled apart along their line), the regulariser picks the one with the
least Σ|ξ_i|² (slip measured with angular parts times L), in the spirit of the thesis's minimum-norm choice
(eq. 6.7, D.2); the result says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Solution", "Problem", "solve"]

_ZERO = 1e-13          # scaled slip below which a contact is exactly sticking (no load call)
_STICK = 1e-7          # scaled slip below which a smoothed solution's contact is taken as sticking
_TOL_EQ = 1e-9         # scaled equilibrium residual accepted as optimal
_TOL_GAUGE = 1e-9      # gauge excess accepted for a sticking load
_EPS_SCHEDULE = (1e-2, 1e-4, 1e-6, 1e-8, 1e-10)
_RHO = 1e-9            # least-slip regulariser weight (scaled units)


def _perp(p: np.ndarray) -> np.ndarray:
    """ẑ × p for planar points (..., 2)."""
    return np.stack([-p[..., 1], p[..., 0]], axis=-1)


@dataclass
class Problem:
    """A scaled least-dissipation problem (internal; built by :func:`planar.planar_sliding`).

    p: (n, 2) points relative to the centroid / L; u: (n, 3) finger twists (v/V, L ω/V); loads: n callables
    mapping scaled slip twists (..., 3) to scaled loads (f/F, m/(F L)); full: (n,) bool, the surface resists
    a moment; gauges: n callables on scaled loads; w: optional (3,) scaled constraint row (wᵀt = 1).
    """

    p: np.ndarray
    u: np.ndarray
    loads: list
    full: np.ndarray
    gauges: list
    w: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.p)
        self.n = n
        # A_i t = (v + ω ẑ×p_i, ω): rows (n, 3, 3)
        A = np.zeros((n, 3, 3))
        A[:, 0, 0] = A[:, 1, 1] = A[:, 2, 2] = 1.0
        A[:, :2, 2] = _perp(self.p)
        self.A = A
        # diag(h(e_x)², h(e_y)², h(e_ω)²): curvature of the smoothed h near ξ = 0 (exact for the ellipse)
        self.M = np.zeros((n, 3))
        for i, f in enumerate(self.loads):
            e = np.eye(3) if self.full[i] else np.eye(3)[:2]        # a point finger ignores ω
            self.M[i, :len(e)] = np.einsum("kj,kj->k", e, f(e)) ** 2

    # ---------------------------------------------------------------- kinematics and statics
    def slips(self, t: np.ndarray) -> np.ndarray:
        """ξ_i = u_i − A_i t for twists t (..., 3) -> (..., n, 3)."""
        t = np.asarray(t, float)
        obj = np.einsum("nij,...j->...ni", self.A, t)
        return self.u - obj

    def moving(self, xi: np.ndarray) -> np.ndarray:
        """Slip that a contact's surface responds to: all of ξ, or its linear part for a point finger."""
        lin = np.linalg.norm(xi[..., :2], axis=-1)
        full = np.linalg.norm(xi, axis=-1)
        return np.where(self.full, full, lin)

    def contact_loads(self, xi: np.ndarray) -> np.ndarray:
        """load_i(ξ_i) for slips (..., n, 3); zero where the contact does not slip."""
        out = np.zeros(xi.shape)
        mov = self.moving(xi) > _ZERO
        for i, f in enumerate(self.loads):
            m = mov[..., i]
            if np.any(m):
                out[..., i, :][m] = f(xi[..., i, :][m])
        return out

    def wrench(self, loads: np.ndarray) -> np.ndarray:
        """Σ_i A_iᵀ ℓ_i: the loads' resultant about the centroid (..., 3)."""
        return np.einsum("nji,...nj->...i", self.A, loads)

    def dissipation(self, t: np.ndarray) -> np.ndarray:
        xi = self.slips(t)
        return np.einsum("...ni,...ni->...", xi, self.contact_loads(xi))

    # ---------------------------------------------------------------- smoothed objective
    def objective(self, t: np.ndarray, eps: float, rho: float, hess: bool = True):
        """Smoothed, regularised dissipation Σ φ_ε(h_i) + ρ/2 Σ|ξ_i|², its gradient and Hessian in t."""
        xi = self.slips(t)
        mov = self.moving(xi) > _ZERO
        n = self.n
        val, g, H = 0.0, np.zeros(3), np.zeros((3, 3))
        for i in range(n):
            Ai, x = self.A[i], xi[i]
            gi, Hi = rho * x, rho * np.eye(3)
            val += 0.5 * rho * x @ x
            if mov[i]:
                if hess:
                    d = 1e-6 * np.linalg.norm(x)
                    pts = np.vstack([x, x + d * np.eye(3), x - d * np.eye(3)])
                    ls = self.loads[i](pts)
                    li, J = ls[0], (ls[1:4] - ls[4:7]).T / (2 * d)
                    J = 0.5 * (J + J.T)
                else:
                    li = self.loads[i](x[None])[0]
                h = float(x @ li)
                if eps > 0:
                    s = np.hypot(h, eps)
                    val += s - eps
                    gi = gi + (h / s) * li
                    if hess:
                        Hi = Hi + (h / s) * J + (eps * eps / s ** 3) * np.outer(li, li)
                else:
                    val += h
                    gi = gi + li
                    if hess:
                        Hi = Hi + J
            elif eps > 0 and hess:
                Hi = Hi + np.diag(self.M[i]) / eps
            g -= Ai.T @ gi
            if hess:
                H += Ai.T @ Hi @ Ai
        return val, g, H


@dataclass
class Solution:
    """Scaled solution: twist t about the centroid, loads (n, 3), sticking (n,) bool, diagnostics."""

    t: np.ndarray
    loads: np.ndarray
    sticking: np.ndarray
    force: float            # multiplier of wᵀt = 1 (applied-load problems), else 0
    unique: bool
    method: str
    iterations: int


# -------------------------------------------------------------------- affine subspaces and Newton
def _constraints(prob: Problem, S) -> tuple[np.ndarray, np.ndarray, list]:
    """Rows C, right-hand sides d of 'contacts in S do not slip' (plus wᵀt = 1), and each row's owner."""
    rows, rhs, owner = [], [], []
    for i in S:
        k = 3 if prob.full[i] else 2
        rows.append(prob.A[i][:k])
        rhs.append(prob.u[i][:k])
        owner += [i] * k
    if prob.w is not None:
        rows.append(prob.w[None])
        rhs.append(np.ones(1))
        owner.append(-1)
    if not rows:
        return np.zeros((0, 3)), np.zeros(0), owner
    return np.vstack(rows), np.concatenate(rhs), owner


def _subspace(C: np.ndarray, d: np.ndarray, t_ref: np.ndarray):
    """Point of {C t = d} nearest t_ref and a basis N of its directions, or None if inconsistent."""
    if len(C) == 0:
        return t_ref.copy(), np.eye(3)
    U, s, Vt = np.linalg.svd(C)
    rank = int(np.sum(s > 1e-10 * max(s[0], 1.0)))
    y = U.T @ d
    if np.any(np.abs(y[rank:]) > 1e-9 * (1 + np.abs(d).max())):
        return None
    x = Vt[:rank].T @ (y[:rank] / s[:rank])
    N = Vt[rank:].T
    t0 = x + N @ (N.T @ (t_ref - x))
    return t0, N


def _newton(prob: Problem, t0: np.ndarray, N: np.ndarray, eps_schedule, rho: float) -> tuple[np.ndarray, int]:
    """Damped Newton on the smoothed objective over t0 + span(N); returns t and the iteration count."""
    z = np.zeros(N.shape[1])
    its = 0
    if N.shape[1] == 0:
        return t0, 0
    for eps in eps_schedule:
        for _ in range(60):
            t = t0 + N @ z
            val, g, H = prob.objective(t, eps, rho)
            gz, Hz = N.T @ g, N.T @ H @ N
            its += 1
            if np.linalg.norm(gz) <= 1e-15:
                break
            try:
                step = np.linalg.solve(Hz + 1e-15 * (np.trace(Hz) + 1) * np.eye(len(z)), -gz)
            except np.linalg.LinAlgError:
                step = -gz
            slope = gz @ step
            if slope >= 0:
                step, slope = -gz, -gz @ gz
            a = 1.0
            while a > 1e-12:
                if prob.objective(t0 + N @ (z + a * step), eps, rho, hess=False)[0] <= val + 1e-4 * a * slope:
                    break
                a *= 0.5
            else:
                break
            z = z + a * step
            if a * np.linalg.norm(step) <= 1e-15 * (1 + np.linalg.norm(z)):
                break
    return t0 + N @ z, its


def _polish(prob: Problem, t0: np.ndarray, N: np.ndarray) -> np.ndarray:
    """A few unregularised Newton steps on D over the non-flat directions of span(N) (removes the bias of
    the regulariser where D is curved, keeps its tie-break where D is flat)."""
    t = t0.copy()
    for _ in range(8):
        val, g, H = prob.objective(t, 0.0, 0.0)
        gz, Hz = N.T @ g, N.T @ H @ N
        ev, Q = np.linalg.eigh(Hz)
        keep = ev > 1e-8 * max(ev.max(initial=0.0), 1e-300)
        if not np.any(keep) or np.linalg.norm(gz) <= 1e-15:
            break
        step = -(Q[:, keep] / ev[keep]) @ (Q[:, keep].T @ gz)
        t_new = t + N @ step
        if prob.dissipation(t_new) > val + 1e-14 * (1 + abs(val)):
            break
        t = t_new
    return t


# -------------------------------------------------------------------- multipliers (sticking loads)
def _sticking_loads(prob: Problem, t: np.ndarray, S, C: np.ndarray, owner: list):
    """Loads of the contacts in S (and the constraint multiplier) balancing the sliding contacts at t.

    Solves Cᵀλ = −Σ_{i∉S} A_iᵀ ℓ_i. Where λ is not unique (statically indeterminate sticking contacts) the
    split with the least Σ gauge² is taken. Returns (loads (n, 3), force, equilibrium residual)."""
    xi = prob.slips(t)
    loads = prob.contact_loads(xi)
    loads[list(S)] = 0.0
    w = -prob.wrench(loads)
    force = 0.0
    if len(C) == 0:
        return loads, force, float(np.linalg.norm(w))
    lam, *_ = np.linalg.lstsq(C.T, w, rcond=None)
    U, s, Vt = np.linalg.svd(C.T)
    rank = int(np.sum(s > 1e-10 * max(s[0], 1.0)))
    Nl = Vt[rank:].T
    stick = [i for i in S]

    def unpack(lv):
        out = np.zeros((len(stick), 3))
        k = 0
        for j, i in enumerate(stick):
            m = 3 if prob.full[i] else 2
            out[j, :m] = lv[k:k + m]
            k += m
        return out, (lv[-1] if prob.w is not None else 0.0)

    if Nl.shape[1] > 0 and stick:
        from scipy.optimize import minimize

        def cost(y):
            ls, _ = unpack(lam + Nl @ y)
            return sum(float(prob.gauges[i](ls[j][None])[0]) ** 2 for j, i in enumerate(stick))

        res = minimize(cost, np.zeros(Nl.shape[1]), method="BFGS", options={"gtol": 1e-12, "maxiter": 200})
        lam = lam + Nl @ res.x
    ls, force = unpack(lam)
    for j, i in enumerate(stick):
        loads[i] = ls[j]
    resid = float(np.linalg.norm(prob.wrench(loads) + (force * prob.w if prob.w is not None else 0.0)))
    return loads, float(force), resid


def _check(prob: Problem, t: np.ndarray, loads: np.ndarray, force: float) -> tuple[bool, float, float]:
    """KKT test: equilibrium residual and the largest gauge of the sticking contacts' loads."""
    xi = prob.slips(t)
    stick = prob.moving(xi) <= _ZERO
    eq = float(np.linalg.norm(prob.wrench(loads) + (force * prob.w if prob.w is not None else 0.0)))
    gmax = 0.0
    for i in np.flatnonzero(stick):
        gmax = max(gmax, float(prob.gauges[i](loads[i][None])[0]))
    return (eq <= _TOL_EQ and gmax <= 1 + _TOL_GAUGE), eq, gmax


def _active_set(prob: Problem, S, t_ref: np.ndarray):
    """Minimise D with the contacts in S held sticking; returns (t, loads, force, ok, N, its) or None."""
    C, d, owner = _constraints(prob, S)
    sub = _subspace(C, d, t_ref)
    if sub is None:
        return None
    t0, N = sub
    its = 0
    if N.shape[1] > 0:
        t0, its = _newton(prob, t0, N, _EPS_SCHEDULE[-1:] + (0.0,), _RHO)
        t0 = _polish(prob, t0, N)
    loads, force, _ = _sticking_loads(prob, t0, S, C, owner)
    ok, eq, gmax = _check(prob, t0, loads, force)
    return t0, loads, force, ok, N, its


def _flat(prob: Problem, t: np.ndarray, N: np.ndarray) -> bool:
    """Whether D is flat (to 1e-10) along some direction of span(N) at t: a non-unique minimiser."""
    if N.shape[1] == 0:
        return False
    _, _, H = prob.objective(t, 0.0, 0.0)
    ev, Q = np.linalg.eigh(N.T @ H @ N)
    D0 = prob.dissipation(t)
    for k in np.flatnonzero(ev <= 1e-6 * max(ev.max(), 1.0)):
        dirn = N @ Q[:, k]
        s = 1e-2
        rise = max(prob.dissipation(t + s * dirn), prob.dissipation(t - s * dirn)) - D0
        if rise <= 1e-10 * max(1.0, abs(D0)):
            return True
    return False


# -------------------------------------------------------------------- cutting planes (fallback)
def _cutting_plane(prob: Problem, t0: np.ndarray, max_iter: int = 300):
    """Box-step cutting-plane method on D with LP duals as loads (exact equilibrium inside the surfaces)."""
    from scipy.optimize import linprog

    n = prob.n
    dirs = np.vstack([np.eye(3), -np.eye(3), np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T])
    cuts = [[f(dirs)] for f in prob.loads]        # sampled surface points per contact
    centre, Dc = t0.copy(), float(prob.dissipation(t0))
    radius = 1.0
    best = None
    for it in range(max_iter):
        L = [np.vstack(c) for c in cuts]
        m = [len(x) for x in L]
        # variables (t, s): minimise Σ s_i with s_i ≥ ℓ_ik·(u_i − A_i t), s_i ≥ 0
        A_ub = np.zeros((sum(m), 3 + n))
        b_ub = np.zeros(sum(m))
        r = 0
        for i in range(n):
            A_ub[r:r + m[i], :3] = -L[i] @ prob.A[i]
            A_ub[r:r + m[i], 3 + i] = -1.0
            b_ub[r:r + m[i]] = -L[i] @ prob.u[i]
            r += m[i]
        bounds = [(c - radius, c + radius) for c in centre] + [(0, None)] * n
        A_eq = np.concatenate([prob.w, np.zeros(n)])[None] if prob.w is not None else None
        b_eq = np.ones(1) if prob.w is not None else None
        res = linprog(np.concatenate([np.zeros(3), np.ones(n)]), A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq,
                      bounds=bounds, method="highs",
                      options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
        if res.status != 0:
            break
        t, model = res.x[:3], res.fun
        box_active = np.any(np.abs(t - centre) >= radius * (1 - 1e-9))
        Dt = float(prob.dissipation(t))
        lam = -res.ineqlin.marginals
        loads = np.zeros((n, 3))
        r = 0
        for i in range(n):
            loads[i] = lam[r:r + m[i]] @ L[i]
            r += m[i]
        force = float(res.eqlin.marginals[0]) if prob.w is not None else 0.0
        if not box_active:
            best = (t, loads, force, it + 1)
            if min(Dt, Dc) - model <= 1e-12 * max(1.0, abs(Dc)):
                break
        xi = prob.slips(t)
        lt = prob.contact_loads(xi)
        mov = prob.moving(xi) > _ZERO
        for i in np.flatnonzero(mov):
            cuts[i].append(lt[i][None])
        if Dt < Dc - 0.1 * (Dc - model):
            centre, Dc = t, Dt
            if box_active:
                radius *= 2.0
        elif box_active:
            radius *= 0.5
    return best


# -------------------------------------------------------------------- driver
def solve(prob: Problem) -> Solution:
    """Least-dissipation twist and loads of a scaled problem (see the module docstring)."""
    n = prob.n
    constrained = prob.w is not None
    # 1. the object moves with one moment-bearing finger: exact candidates (one batched load call each)
    cand = []
    if not constrained:
        full = np.flatnonzero(prob.full)
        if len(full):
            T = prob.u[full].copy()
            T[:, :2] -= T[:, 2:3] * _perp(prob.p[full])
            D = prob.dissipation(T)
            for k in np.argsort(D):
                if D[k] > D.min() + 1e-12 * max(1.0, D.min()):
                    break
                S = list(np.flatnonzero(prob.moving(prob.slips(T[k])) <= _ZERO))
                out = _active_set(prob, S, T[k])
                if out is not None and out[3]:
                    t, loads, force, _, N, its = out
                    return Solution(t, loads, prob.moving(prob.slips(t)) <= _ZERO, force, not _flat(prob, t, N),
                                    "sticking-candidate", its)
            cand = list(T)
    # 2. smoothed Newton from the best start, then active sets from the contacts whose slip vanished
    starts = cand + [np.linalg.lstsq(prob.A.reshape(-1, 3), prob.u.reshape(-1), rcond=None)[0]]
    C, d, _ = _constraints(prob, [])
    sub0 = _subspace(C, d, np.zeros(3))
    t_base, N0 = sub0
    starts = [t_base + N0 @ (N0.T @ (s - t_base)) for s in starts]
    Ds = prob.dissipation(np.array(starts))
    t_start = starts[int(np.argmin(Ds))]
    t_start = t_start + N0 @ (N0.T @ (1e-3 * np.ones(3)))          # off any sticking kink
    t, its = _newton(prob, t_start, N0, _EPS_SCHEDULE, _RHO)
    slip = prob.moving(prob.slips(t))
    S = [i for i in np.argsort(slip) if slip[i] <= _STICK]
    tried = set()
    for _ in range(2 * n + 2):
        key = tuple(sorted(S))
        if key in tried:
            break
        tried.add(key)
        out = _active_set(prob, S, t)
        if out is None:
            if S:
                S = S[:-1]
                continue
            break
        t1, loads, force, ok, N, its1 = out
        its += its1
        if ok:
            return Solution(t1, loads, prob.moving(prob.slips(t1)) <= _ZERO, force, not _flat(prob, t1, N),
                            "active-set", its)
        # active-set moves: drop a sticking contact whose load left its surface, add one whose slip vanished
        g = {i: float(prob.gauges[i](loads[i][None])[0]) for i in S}
        over = [i for i in S if g[i] > 1 + _TOL_GAUGE]
        slip1 = prob.moving(prob.slips(t1))
        new = [i for i in np.argsort(slip1) if i not in S and slip1[i] <= _STICK]
        if over:
            S = [i for i in S if i != max(over, key=g.get)]
        elif new:
            S = S + [new[0]]
        else:
            break
    # 3. cutting planes
    best = _cutting_plane(prob, t)
    if best is None:
        loads = prob.contact_loads(prob.slips(t))
        return Solution(t, loads, prob.moving(prob.slips(t)) <= _STICK, 0.0, True, "failed", its)
    t, loads, force, its2 = best
    return Solution(t, loads, prob.moving(prob.slips(t)) <= _STICK, force, True, "cutting-plane", its + its2)
