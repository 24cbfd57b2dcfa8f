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
3. contacts sliding on an edge of a polyhedral surface (the linearized double cone's generators, the
   decoupled cylinder's rims) are found by two loads that dissipate equally at their slip; the slip is held
   on the plane (ℓ_A − ℓ_B)·ξ = 0, re-taken at each new slip, with the load moving along the edge as its
   multiplier;
4. if the KKT conditions still fail, a cutting-plane LP on loads sampled on the surfaces
   (:mod:`pingrasp.sliding.multi_cuts`), whose solution locates the edges for step 3 or, failing that, is
   returned (exact equilibrium inside the surfaces, twist to ~1e-5).

Everything runs in units scaled by a length L (spread of the contacts and the surfaces' λ), a twist scale V
and a load scale F, about the contacts' centroid; the caller un-scales. Where the least-dissipation twist is
not unique (e.g. two point fingers pulled apart along their line), the regulariser picks the one with the
least Σ|ξ_i|² (slip measured with angular parts times L), in the spirit of the thesis's minimum-norm choice
(eq. 6.7, D.2); the result says so.

Examples
--------
One finger drags a card past a fixed finger: the card turns about the fixed finger and moves with the other
(both stick):

>>> import pingrasp as pg
>>> cone = pg.limit_surface("cone", 0.5, 1.0)
>>> w = pg.planar_sliding([[0.0, 0.05], [0.0, -0.05]], [[0.01, 0, 0], [0.0, 0, 0]], [cone, cone])
>>> w.status, [round(float(x), 6) for x in w.twist], w.sliding.tolist()
('optimal', [0.005, 0.0, -0.1], [False, False])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .multi_cuts import cutting_plane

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
                    # steps relative to each part's own size (a point finger's tiny linear slip must not
                    # be swamped by its irrelevant rotation)
                    nl, nx = np.linalg.norm(x[:2]), np.linalg.norm(x)
                    d = 1e-6 * np.array([nl if nl > 1e-3 * nx else nx] * 2 + [nx])
                    pts = np.vstack([x, x + np.diag(d), x - np.diag(d)])
                    ls = self.loads[i](pts)
                    li, J = ls[0], (ls[1:4] - ls[4:7]).T / (2 * d)[None, :]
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


# -------------------------------------------------------------------- active sets
# An active set is a set of (contact, part) with part "lin" (the linear slip (v_x, v_y) held at zero) or
# "ang" (the rotational slip held at zero); both parts is a sticking contact, and a point finger sticks with
# "lin" alone. Partial sets are the kinks of the decoupled surface (rotating without linear slip, or the
# reverse). The loads' components along held parts are Lagrange multipliers, the others come from load(ξ).
_PART = {"lin": (0, 1), "ang": (2,)}


def _parts(prob: Problem, i: int) -> list[str]:
    return ["lin", "ang"] if prob.full[i] else ["lin"]


def _stick_all(prob: Problem, contacts) -> set:
    return {(int(i), q) for i in contacts for q in _parts(prob, i)}


def _constraints(prob: Problem, S) -> tuple[np.ndarray, np.ndarray, list]:
    """Rows C and right-hand sides d of the held slips in S (plus wᵀt = 1), and each row's (contact, comp).

    A part may also be a face ("face", r): the slip held on the plane r·ξ_i = 0, r = ℓ_A − ℓ_B the
    difference of two loads that dissipate equally there (an edge of a polyhedral surface); its multiplier
    moves the load along r, i.e. along the face."""
    rows, rhs, owner = [], [], []
    for i, q in sorted(S, key=lambda iq: (iq[0], str(iq[1]))):
        if isinstance(q, tuple):
            r = np.array(q[1])
            rows.append(r @ prob.A[i])
            rhs.append(r @ prob.u[i])
            owner.append((i, q))
            continue
        for c in _PART[q]:
            rows.append(prob.A[i][c])
            rhs.append(prob.u[i][c])
            owner.append((i, c))
    if prob.w is not None:
        rows.append(prob.w)
        rhs.append(1.0)
        owner.append((-1, -1))
    if not rows:
        return np.zeros((0, 3)), np.zeros(0), owner
    return np.array(rows), np.array(rhs), owner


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
    return x + N @ (N.T @ (t_ref - x)), N


def _newton(prob: Problem, t0: np.ndarray, N: np.ndarray, eps_schedule, rho: float) -> tuple[np.ndarray, int]:
    """Damped Newton on the smoothed objective over t0 + span(N); returns t and the iteration count.

    A stage ends when the gradient vanishes, the decrease stalls, or the line search fails (a kink the
    smoothing does not cover: the active-set step that follows deals with it)."""
    z = np.zeros(N.shape[1])
    its = 0
    if N.shape[1] == 0:
        return t0, 0
    for eps in eps_schedule:
        short = 0
        for _ in range(80):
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
            a, new = 1.0, None
            for _ls in range(10):
                trial = prob.objective(t0 + N @ (z + a * step), eps, rho, hess=False)[0]
                if trial <= val + 1e-4 * a * slope:
                    new = trial
                    break
                a *= 0.3
            if new is None:
                break
            z = z + a * step
            short = short + 1 if a < 1 else 0
            if short >= 12 or val - new <= 1e-15 * (1 + abs(val)):
                break
    return t0 + N @ z, its


def _polish(prob: Problem, t0: np.ndarray, N: np.ndarray) -> np.ndarray:
    """A few unregularised Newton steps on D over the non-flat directions of span(N) (removes the bias of
    the regulariser where D is curved, keeps its tie-break where D is flat)."""
    t = t0.copy()
    for _ in range(6):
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
def _multipliers(prob: Problem, t: np.ndarray, S, C: np.ndarray, owner: list):
    """Loads at t: load(ξ) on the free parts, multipliers on the held parts (and the constraint's force).

    Solves Cᵀλ = −(resultant of the free parts). Where λ is not unique (statically indeterminate sticking
    contacts) the split with the least Σ gauge² is taken. Returns (loads (n, 3), force)."""
    xi = prob.slips(t)
    loads = prob.contact_loads(xi)
    held = [(i, c) for i, c in owner if i >= 0]
    for i, c in held:
        if not isinstance(c, tuple):
            loads[i, c] = 0.0
    w = -prob.wrench(loads)
    if len(C) == 0:
        return loads, 0.0
    lam, *_ = np.linalg.lstsq(C.T, w, rcond=None)
    _, s, Vt = np.linalg.svd(C.T)
    rank = int(np.sum(s > 1e-10 * max(s[0], 1.0)))
    Nl = Vt[rank:].T
    who = sorted({i for i, _ in held})

    def fill(lv):
        out = loads.copy()
        for (i, c), x in zip(owner, lv):
            if i >= 0 and isinstance(c, tuple):
                out[i] += x * np.array(c[1])
            elif i >= 0:
                out[i, c] = x
        return out

    if Nl.shape[1] > 0 and who:
        from scipy.optimize import minimize

        def cost(y):
            ls = fill(lam + Nl @ y)
            return sum(float(prob.gauges[i](ls[i][None])[0]) ** 2 for i in who)

        res = minimize(cost, np.zeros(Nl.shape[1]), method="BFGS", options={"gtol": 1e-12, "maxiter": 200})
        lam = lam + Nl @ res.x
    force = float(lam[-1]) if prob.w is not None else 0.0
    return fill(lam), force


def _check(prob: Problem, loads: np.ndarray, force: float, S) -> tuple[bool, float, dict]:
    """KKT test: equilibrium residual, and the gauges of the contacts with held parts (≤ 1)."""
    eq = float(np.linalg.norm(prob.wrench(loads) + (force * prob.w if prob.w is not None else 0.0)))
    g = {i: float(prob.gauges[i](loads[i][None])[0]) for i in sorted({i for i, _ in S})}
    return (eq <= _TOL_EQ and all(v <= 1 + _TOL_GAUGE for v in g.values())), eq, g


def _active_set(prob: Problem, S, t_ref: np.ndarray):
    """Minimise D with the slips in S held at zero; returns (t, loads, force, ok, gauges, N, its) or None."""
    C, d, owner = _constraints(prob, S)
    sub = _subspace(C, d, t_ref)
    if sub is None:
        return None
    t0, N = sub
    its = 0
    if N.shape[1] > 0:
        t0, its = _newton(prob, t0, N, (_EPS_SCHEDULE[-1], 0.0), _RHO)
        t0 = _polish(prob, t0, N)
    loads, force = _multipliers(prob, t0, S, C, owner)
    ok, _, g = _check(prob, loads, force, S)
    return t0, loads, force, ok, g, N, its


def _small_parts(prob: Problem, t: np.ndarray, tol: float) -> set:
    """(contact, part) whose slip is below tol at t."""
    xi = prob.slips(t)
    out = set()
    for i in range(prob.n):
        if np.linalg.norm(xi[i, :2]) <= tol:
            out.add((i, "lin"))
        if prob.full[i] and abs(xi[i, 2]) <= tol:
            out.add((i, "ang"))
    return out


def _faces(prob: Problem, t: np.ndarray) -> set:
    """Sliding contacts whose slip is (nearly) on an edge of their surface: two loads sampled just around the
    slip dissipate (nearly) the most and differ by a finite amount. Returns {(i, ("face", r))}."""
    xi = prob.slips(t)
    out = set()
    for i in np.flatnonzero(prob.moving(xi) > _STICK):
        x = xi[i]
        # tiny steps that keep the slip's direction of linear motion (the meridian of an isotropic surface:
        # they land on the exact vertices of an edge there), and steps along the axes
        mer = np.array([[x[0], x[1], 0.0], [0.0, 0.0, x[2]]])
        ax = 1e-6 * np.linalg.norm(x) * np.eye(3)
        pts = x + np.vstack([np.zeros((1, 3)), 1e-2 * mer, -1e-2 * mer, ax, -ax])
        if not prob.full[i]:
            pts = pts[np.linalg.norm(pts[:, :2], axis=1) > 0]
        L = prob.loads[i](pts)
        h0 = float(L[0] @ x)
        size = float(np.abs(L).max())
        top = L[L @ x >= h0 - 1e-4 * size * np.linalg.norm(x)]
        if len(top) < 2:
            continue
        d = np.linalg.norm(top[:, None] - top[None], axis=-1)
        a, b = np.unravel_index(np.argmax(d), d.shape)
        if d[a, b] > 0.1 * size:
            out.add((int(i), ("face", tuple(top[a] - top[b]))))
    return out


def _face_refine(prob: Problem, S, t: np.ndarray, max_iter: int = 8):
    """Active set S plus the edges found at t, the edges' planes re-taken at each new slip (Newton-like on
    the edge manifold); returns an _active_set tuple that satisfies the KKT conditions, or None."""
    for _ in range(max_iter):
        F = _faces(prob, t)
        if not F:
            return None
        out = _active_set(prob, set(S) | F, t)
        if out is None:
            return None
        t = out[0]
        if out[3]:
            return out
    return out if out is not None and out[3] else None


def _flat(prob: Problem, t: np.ndarray, N: np.ndarray) -> bool:
    """Whether D is flat (to 1e-10) along some direction of span(N) at t: a non-unique minimiser."""
    if N.shape[1] == 0:
        return False
    _, _, H = prob.objective(t, 0.0, 0.0)
    ev, Q = np.linalg.eigh(N.T @ H @ N)
    D0 = prob.dissipation(t)
    for k in np.flatnonzero(ev <= 1e-6 * max(ev.max(), 1.0)):
        dirn = N @ Q[:, k]
        rise = max(prob.dissipation(t + 1e-2 * dirn), prob.dissipation(t - 1e-2 * dirn)) - D0
        if rise <= 1e-10 * max(1.0, abs(D0)):
            return True
    return False


def _flat_at_boundary(prob: Problem, t: np.ndarray, loads: np.ndarray, S) -> bool:
    """Whether a held contact whose load is on its surface (gauge 1) can start to slip, along its surface's
    normal at that load, without changing D: then the minimiser is a segment (e.g. Ex. 6.2 at 60°)."""
    D0 = float(prob.dissipation(t))
    for i in sorted({i for i, _ in S}):
        g0 = float(prob.gauges[i](loads[i][None])[0])
        if g0 < 1 - 1e-9:
            continue
        h = 1e-6 * max(np.linalg.norm(loads[i]), 1e-12)
        pts = loads[i] + h * np.vstack([np.eye(3), -np.eye(3)])
        gv = prob.gauges[i](pts)
        n = (gv[:3] - gv[3:]) / (2 * h)                  # outward normal of the surface at the load
        if not prob.full[i]:
            d = np.array([-n[0], -n[1], 0.0])
        else:
            d = -np.linalg.solve(prob.A[i], n)
        d /= max(np.linalg.norm(d), 1e-300)
        if prob.w is not None:                          # stay on the constraint plane
            d = d - prob.w * (prob.w @ d) / (prob.w @ prob.w)
        if float(prob.dissipation(t + 1e-2 * d)) - D0 <= 1e-10 * max(1.0, abs(D0)):
            return True
    return False


# -------------------------------------------------------------------- driver
def _active_set_moves(prob: Problem, S, t: np.ndarray, tried: set):
    """Active-set iterations from S: drop the contact whose load left its surface, add slips that vanished."""
    its = 0
    for _ in range(prob.n + 2):
        key = frozenset(S)
        if key in tried:
            break
        tried.add(key)
        out = _active_set(prob, S, t)
        if out is None:
            break
        t1, loads, force, ok, g, N, its1 = out
        its += its1
        if ok:
            unique = not (_flat(prob, t1, N) or _flat_at_boundary(prob, t1, loads, S))
            return Solution(t1, loads, prob.moving(prob.slips(t1)) <= _ZERO, force, unique, "active-set", its), its
        over = [i for i, v in g.items() if v > 1 + _TOL_GAUGE]
        new = _small_parts(prob, t1, _STICK) - S
        if over:
            drop = max(over, key=g.get)
            S = {(i, q) for i, q in S if i != drop}
        elif new:
            S = S | new
        else:
            break
    return None, its


def _sticking_candidates(prob: Problem):
    """The object moving with one moment-bearing finger (exact KKT tests, best dissipation first), then
    pivoting about one point finger (a one-dimensional Newton solve each)."""
    full = np.flatnonzero(prob.full)
    if not len(full):
        return _pivot_candidates(prob), []
    T = prob.u[full].copy()
    T[:, :2] -= T[:, 2:3] * _perp(prob.p[full])
    D = prob.dissipation(T)
    for k in np.argsort(D):
        if D[k] > D.min() + 1e-12 * max(1.0, D.min()):
            break
        S = _stick_all(prob, np.flatnonzero(prob.moving(prob.slips(T[k])) <= _ZERO))
        out = _active_set(prob, S, T[k])
        if out is not None and out[3]:
            t, loads, force, _, _, N, its = out
            unique = not (_flat(prob, t, N) or _flat_at_boundary(prob, t, loads, S))
            return Solution(t, loads, prob.moving(prob.slips(t)) <= _ZERO, force, unique,
                            "sticking-candidate", its), list(T)
    return _pivot_candidates(prob), list(T)


def _pivot_candidates(prob: Problem) -> Solution | None:
    """The object pivoting about one point finger that sticks (its linear slip held at zero)."""
    lsq = np.linalg.lstsq(prob.A.reshape(-1, 3), prob.u.reshape(-1), rcond=None)[0]
    for j in np.flatnonzero(~prob.full):
        S = {(int(j), "lin")}
        out = _active_set(prob, S, lsq)
        if out is not None and out[3]:
            t, loads, force, _, _, N, its = out
            unique = not (_flat(prob, t, N) or _flat_at_boundary(prob, t, loads, S))
            return Solution(t, loads, prob.moving(prob.slips(t)) <= _ZERO, force, unique,
                            "sticking-candidate", its)
    return None


def solve(prob: Problem) -> Solution:
    """Least-dissipation twist and loads of a scaled problem (see the module docstring)."""
    n = prob.n
    cand = []
    deferred = None
    if prob.w is None:
        sol, cand = _sticking_candidates(prob)
        if sol is not None and sol.unique:
            return sol
        deferred = sol                  # a tie: let the least-slip regularised path choose among the minimisers
    # smoothed Newton from the best start (the candidates, the least-squares rigid fit of the fingers)
    C, d, _ = _constraints(prob, set())
    t_base, N0 = _subspace(C, d, np.zeros(3))
    starts = cand + [np.linalg.lstsq(prob.A.reshape(-1, 3), prob.u.reshape(-1), rcond=None)[0]]
    starts = np.array([t_base + N0 @ (N0.T @ (s - t_base)) for s in starts])
    t_start = starts[int(np.argmin(prob.dissipation(starts)))]
    t_start = t_start + N0 @ (N0.T @ (1e-3 * np.ones(3)))          # off any sticking kink
    t, its = _newton(prob, t_start, N0, _EPS_SCHEDULE, _RHO)
    # active sets: first the slips that vanished, then each contact's parts in order of smallness
    xi = prob.slips(t)
    size = {(i, q): float(np.linalg.norm(xi[i, list(_PART[q])])) for i in range(n) for q in _parts(prob, i)}
    seeds = [_small_parts(prob, t, _STICK)]
    for i in sorted(range(n), key=lambda i: float(prob.moving(xi)[i])):
        seeds.append(_stick_all(prob, [i]))
    seeds += [{ip} for ip in sorted(size, key=size.get) if prob.full[ip[0]]]
    tried = set()
    for S in seeds[:3 * n + 1]:
        out, its1 = _active_set_moves(prob, S, t, tried)
        its += its1
        if out is not None:
            if deferred is not None:
                out.unique = False
            return out
    if deferred is not None:
        return deferred
    # contacts sliding on an edge of a polyhedral surface: the Newton point is usually close enough
    out = _face_refine(prob, _small_parts(prob, t, _STICK), t)
    if out is not None:
        t1, loads1, force1, _, _, N, its3 = out
        return Solution(t1, loads1, prob.moving(prob.slips(t1)) <= _ZERO, force1, not _flat(prob, t1, N),
                        "edge active set", its + its3)
    best = cutting_plane(prob, t)
    if best is None:
        loads = prob.contact_loads(prob.slips(t))
        return Solution(t, loads, prob.moving(prob.slips(t)) <= _STICK, 0.0, True, "failed", its)
    t, loads, force, its2 = best
    # the cutting planes locate the edges on which contacts slide; solve exactly on them
    out = _face_refine(prob, _small_parts(prob, t, 1e-6), t)
    if out is not None:
        t1, loads1, force1, _, _, N, its3 = out
        return Solution(t1, loads1, prob.moving(prob.slips(t1)) <= _ZERO, force1, not _flat(prob, t1, N),
                        "cutting-plane + edge active set", its + its2 + its3)
    return Solution(t, loads, prob.moving(prob.slips(t)) <= _STICK, force, True, "cutting-plane", its + its2)
