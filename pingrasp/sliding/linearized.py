"""Sliding on the linearized limit surface (eq. 4.4) through its faces, rim and apexes (normal cones).

Normalised coordinates (as in ``pingrasp.friction``): the load x = (f̃_l, f̃_m, m̃/λ) = P ℓ̃ and the slip twist
η = (v_l, v_m, λ ω) = P⁻¹ ṙ, P = diag(1, 1, 1/λ), pair as ℓ̃·ṙ = x·η; the surface is the bicone
|x_f| + |x_3| ≤ 1 and the stiffness becomes M = P K̃ P. A sliding contact obeys the projected dynamics

    x' = Π_T(x)(z) in the M⁻¹ metric,   η = M⁻¹ (z − x') ∈ N(x),   z = M τ − (ċ/c) x,   τ = P⁻¹ t̂,

(Moreau's sweeping process: the trial rate z is projected onto the tangent cone T of the surface at x, the
remainder is the slip twist in the normal cone N). The surface has three kinds of points:

* **faces** (±x_3 > 0, x_f ≠ 0): normal n = (x̂_f, ±1); η = μ n, μ = nᵀz/(nᵀMn) (a smooth ODE in x);
* the **rim** x = (ê(θ), 0): N = the fan {(s ê, w): |w| ≤ s}; solve M(s ê, w) + θ'(ê⊥, 0) = z for (s, w, θ');
  the load runs along the rim while the fan contains the twist, and leaves onto a face when w = ±s;
* the **apexes** x = (0, 0, ±1): N = {±w ≥ |v|}; the load sits there, and r follows the frame with
  η = M⁻¹z, while that twist is in the cone — for a straight frame motion at an affine f_n its direction is
  constant, so an apex holds for the whole stretch.

Each mode is integrated by LSODA (Adams/BDF switching on stiffness) with events (stick: the push nᵀz or the
rim rate s falls to 0; rim and apex arrivals; leaving the rim) — at a constant normal force the rim is in closed
form; at each event the next mode is the tangent-cone projection of z there
(:func:`decide`). An apex is "reached" within a distance 1e-9 (normalised) of it. The error estimate repeats
the integration with a hundred times tighter tolerances (as in ``integrate.py``).

Examples
--------
>>> import numpy as np, pingrasp as pg
>>> r = pg.slide(np.diag([100.0, 50.0, 0.5]), [[0, 0, 0], [0.02, 0.0, 0.0]], 1.0, 0.5, m_max=0.005,
...              model="linearized")
>>> r.status, np.round(r.r[-1], 6).tolist()
('ok', [0.015, 0.0, 0.0])
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .integrate import SmoothSlide
from .surfaces import Linearized

__all__ = ["decide", "pushes", "integrate_linearized", "drop_linearized", "STICK", "FACE_UP", "FACE_DOWN",
           "RIM", "APEX_UP", "APEX_DOWN"]

STICK, FACE_UP, FACE_DOWN, RIM, APEX_UP, APEX_DOWN = "stick", "face+", "face-", "rim", "apex+", "apex-"
_KINK = 1e-10            # a point this close (normalised) to the rim or an apex is on it
_APEX_REACH = 1e-9       # face flows that come this close to an apex are snapped onto it
_PUSH = 1e-9             # relative threshold of an outward push


def _classify(x):
    f = math.hypot(x[0], x[1])
    if f <= _KINK:
        return APEX_UP if x[2] > 0 else APEX_DOWN
    if abs(x[2]) <= _KINK:
        return RIM
    return FACE_UP if x[2] > 0 else FACE_DOWN


def _apex_exit(z, M, sg):
    """Leaving an apex along a face: the azimuth ψ of the tangent-cone projection of z (1-D root search)."""
    Mi = np.linalg.inv(M)

    def parts(psi):
        e = np.array([math.cos(psi), math.sin(psi), 0.0])
        n = np.array([e[0], e[1], sg])
        Mn = M @ n
        g = float(n @ z) / float(n @ Mn)
        d = z - g * Mn
        return e, g, d

    def h(psi):
        e, g, d = parts(psi)
        return -math.sin(psi) * d[0] + math.cos(psi) * d[1]

    grid = np.linspace(0.0, 2 * math.pi, 73)
    vals = [h(p) for p in grid]
    best, best_cost = None, math.inf
    for a, b, ha, hb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if ha == 0.0 or ha * hb < 0:
            psi = a if ha == 0.0 else brentq(h, a, b, xtol=1e-14)
            e, g, d = parts(psi)
            if g > 0 and float(e @ d) > 0:
                cost = float((z - d) @ Mi @ (z - d))
                if cost < best_cost:
                    best, best_cost = psi, cost
    return best


def decide(x, z, M):
    """Mode entered at the surface point ``x`` (normalised) under the trial rate ``z`` (stiffness M): the
    tangent-cone projection of z (STICK when z already points into the surface). Returns (mode, extra):
    extra is the exit azimuth for an apex left along a face, else None."""
    kind = _classify(x)
    zn = float(np.linalg.norm(z))
    if zn == 0.0:
        return STICK, None
    if kind in (FACE_UP, FACE_DOWN):
        sg = 1.0 if kind == FACE_UP else -1.0
        f = math.hypot(x[0], x[1])
        n = np.array([x[0] / f, x[1] / f, sg])
        return (kind if float(n @ z) > _PUSH * zn * float(np.linalg.norm(n)) else STICK), None
    if kind == RIM:
        f = math.hypot(x[0], x[1])
        e = np.array([x[0] / f, x[1] / f, 0.0])
        npl, nmi = e + np.array([0, 0, 1.0]), e - np.array([0, 0, 1.0])
        a_p, a_m = float(npl @ z), float(nmi @ z)
        tol = _PUSH * zn * math.sqrt(2.0)
        if a_p <= tol and a_m <= tol:
            return STICK, None
        Mp, Mm = M @ npl, M @ nmi
        al = a_p / float(npl @ Mp)
        if al > 0 and float(nmi @ (z - al * Mp)) <= tol:
            return FACE_UP, None
        be = a_m / float(nmi @ Mm)
        if be > 0 and float(npl @ (z - be * Mm)) <= tol:
            return FACE_DOWN, None
        return RIM, None
    sg = 1.0 if kind == APEX_UP else -1.0
    eta = np.linalg.solve(M, z)
    if sg * eta[2] >= math.hypot(eta[0], eta[1]) * (1 - 1e-12):
        return kind, None
    if math.hypot(z[0], z[1]) + sg * z[2] <= _PUSH * zn:
        return STICK, None
    psi = _apex_exit(z, M, sg)
    if psi is None:                          # no exit found: the twist is (numerically) on the cone's edge
        return kind, None
    return (FACE_UP if sg > 0 else FACE_DOWN), psi


def pushes(surf: Linearized, Kt: np.ndarray, z: np.ndarray, lt: np.ndarray) -> bool:
    """True when the frame motion (trial rate ``z`` of the unit load ``lt``, K̃ = ``Kt``) makes it slide."""
    p = np.array([1.0, 1.0, 1.0 / surf.lam])
    return decide(p * lt, p * z, p[:, None] * Kt * p[None, :])[0] != STICK


class _Problem:
    """The normalised data of one straight stretch (as Python floats for the right-hand sides)."""

    def __init__(self, surf, K, t, c0, dc):
        self.p = np.array([1.0, 1.0, 1.0 / surf.lam])
        self.PKP = self.p[:, None] * K * self.p[None, :]
        self.tau = t / self.p
        self.c0, self.dc = c0, dc
        self.P = self.PKP.tolist()
        self.Pt = (self.PKP @ self.tau).tolist()
        Ms = self.PKP[:2, :2] - np.outer(self.PKP[:2, 2], self.PKP[2, :2]) / self.PKP[2, 2]
        self.Ms = Ms.tolist()                                   # Schur complement at c = 1 (the rim)
        self.Mst = (Ms @ self.tau[:2]).tolist()

    def M(self, U):
        return self.PKP / (self.c0 + self.dc * U)

    def z(self, U, x):
        return (self.PKP @ self.tau - self.dc * x) / (self.c0 + self.dc * U)


def _ivp(rhs, U0, y0, U_end, U_eval, events, rtol):
    """LSODA with events: (U and y at the ``U_eval`` reached, the final state, the event times/states)."""
    y0 = np.asarray(y0, dtype=float)
    U_eval = np.asarray(U_eval, dtype=float)
    grid = np.append(U_eval, U_end) if not len(U_eval) or U_eval[-1] < U_end else U_eval
    sol = solve_ivp(rhs, (U0, U_end), y0, method="LSODA", t_eval=grid, events=events, rtol=rtol, atol=rtol)
    if sol.status == -1:
        raise RuntimeError(sol.message)
    ts = np.asarray(sol.t, dtype=float)
    ys = np.asarray(sol.y, dtype=float).reshape(y0.size, -1)
    for te, ye in zip(sol.t_events, sol.y_events):
        if te.size:
            y_end = ye[0]
            break
    else:
        y_end = ys[:, -1]
    keep = min(len(ts), len(U_eval))
    return ts[:keep], ys[:, :keep], y_end, sol


def _face(pb, sg, U0, x0, U_end, U_eval, rtol):
    P, Pt, c0, dc = pb.P, pb.Pt, pb.c0, pb.dc

    def parts(U, y):
        """(x, n, z, Mn) in Python floats: x on the face, n = (x̂_f, ±1), z, M n."""
        g = math.hypot(y[0], y[1]) + abs(y[2])
        x0_, x1, x2 = y[0] / g, y[1] / g, y[2] / g
        f = math.hypot(x0_, x1)
        n = (x0_ / f, x1 / f, sg)
        c = c0 + dc * U
        z = ((Pt[0] - dc * x0_) / c, (Pt[1] - dc * x1) / c, (Pt[2] - dc * x2) / c)
        Mn = tuple((P[i][0] * n[0] + P[i][1] * n[1] + P[i][2] * n[2]) / c for i in range(3))
        return (x0_, x1, x2), n, z, Mn

    def rate(n, z, Mn):
        return max(n[0] * z[0] + n[1] * z[1] + n[2] * z[2], 0.0) / (n[0] * Mn[0] + n[1] * Mn[1] + n[2] * Mn[2])

    def rhs(U, y):
        x, n, z, Mn = parts(U, y)
        mu = rate(n, z, Mn)
        return [z[0] - mu * Mn[0], z[1] - mu * Mn[1], z[2] - mu * Mn[2]]

    def ev_push(U, y):
        x, n, z, Mn = parts(U, y)
        return (n[0] * z[0] + n[1] * z[1] + n[2] * z[2]) / (math.sqrt(z[0] ** 2 + z[1] ** 2 + z[2] ** 2) + 1e-300)

    def ev_rim(U, y):
        return sg * y[2] / (math.hypot(y[0], y[1]) + abs(y[2]))

    def ev_apex(U, y):
        g = math.hypot(y[0], y[1]) + abs(y[2])
        return math.hypot(y[0], y[1]) / g - _APEX_REACH

    for ev in (ev_push, ev_rim, ev_apex):
        ev.terminal, ev.direction = True, -1
    ts, ys, y_end, sol = _ivp(rhs, U0, x0, U_end, U_eval, (ev_push, ev_rim, ev_apex), rtol)
    xs, rates = [], []
    for U, y in zip(ts, ys.T):
        x, n, z, Mn = parts(U, y)
        xs.append(x)
        rates.append(np.array(n) * rate(n, z, Mn))
    xs, rates = np.array(xs).reshape(-1, 3), np.array(rates).reshape(-1, 3)
    for i, name in enumerate(("stick", "rim", "apex")):
        if sol.t_events[i].size:
            xe = np.array(parts(sol.t_events[i][0], sol.y_events[i][0])[0])
            if name == "rim":
                xe = np.array([xe[0], xe[1], 0.0]) / math.hypot(xe[0], xe[1])
            if name == "apex":
                xe = np.array([0.0, 0.0, sg])
            return ts, xs, rates, float(sol.t_events[i][0]), xe, name
    return ts, xs, rates, U_end, np.array(parts(U_end, y_end)[0]), "end"


def _rim_terms(pb, U, th):
    """On the rim at angle θ: (ê, s, w, θ') from the Schur-reduced point finger (see :func:`_rim_closed`):
    êᵀM_s(τ_f − sê) = ċ/c (the radial balance), θ' = ê⊥ᵀM_s(τ_f − sê), w = τ₃ + M₃f(τ_f − sê)/M₃₃."""
    c = pb.c0 + pb.dc * U
    ce, se = math.cos(th), math.sin(th)
    Ms, Mst, P, tau = pb.Ms, pb.Mst, pb.P, pb.tau
    Me = (Ms[0][0] * ce + Ms[0][1] * se, Ms[1][0] * ce + Ms[1][1] * se)
    s = (ce * Mst[0] + se * Mst[1] - pb.dc) / (ce * Me[0] + se * Me[1])
    dth = (-se * (Mst[0] - s * Me[0]) + ce * (Mst[1] - s * Me[1])) / c
    w = tau[2] + (P[2][0] * (tau[0] - s * ce) + P[2][1] * (tau[1] - s * se)) / P[2][2]
    return ce, se, s, w, dth


def _rim(pb, U0, x0, U_end, U_eval, rtol):
    th0 = math.atan2(x0[1], x0[0])

    def rhs(U, y):
        return [_rim_terms(pb, U, y[0])[4]]

    def ev_stick(U, y):
        return _rim_terms(pb, U, y[0])[2]

    def ev_up(U, y):
        t = _rim_terms(pb, U, y[0])
        return t[3] - t[2]

    def ev_down(U, y):
        t = _rim_terms(pb, U, y[0])
        return -t[3] - t[2]

    ev_stick.terminal, ev_stick.direction = True, -1
    ev_up.terminal, ev_up.direction = True, 1
    ev_down.terminal, ev_down.direction = True, 1
    ts, ys, y_end, sol = _ivp(rhs, U0, [th0], U_end, U_eval, (ev_stick, ev_up, ev_down), rtol)
    xs, rates = [], []
    for U, th in zip(ts, ys[0]):
        ce, se, s, w, _ = _rim_terms(pb, U, th)
        xs.append((ce, se, 0.0))
        rates.append((s * ce, s * se, w))
    xs, rates = np.array(xs).reshape(-1, 3), np.array(rates).reshape(-1, 3)
    for i, name in enumerate(("stick", "leave", "leave")):
        if sol.t_events[i].size:
            th = sol.y_events[i][0][0]
            return ts, xs, rates, float(sol.t_events[i][0]), np.array([math.cos(th), math.sin(th), 0.0]), name
    th = float(y_end[0])
    return ts, xs, rates, U_end, np.array([math.cos(th), math.sin(th), 0.0]), "end"


def _rim_closed(pb, U0, x0, U_end, U_eval):
    """The rim at a constant normal force in closed form. On the rim the moment stays zero, so the rotation
    slips freely: m' = 0 gives η₃ = τ₃ + M₃₃⁻¹M₃f(τ_f − s ê), and the tangential load moves on the unit circle
    exactly as a point finger's with the Schur complement M_s = M_ff − M_f3 M₃₃⁻¹ M_3f driven by τ_f
    (``closed_form.pursuit_planar``). It holds while the twist (s ê, η₃) stays in the fan |η₃| ≤ s."""
    from .closed_form import pursuit_planar
    M = pb.M(U0)
    Ms = M[:2, :2] - np.outer(M[:2, 2], M[2, :2]) / M[2, 2]
    tf, t3 = pb.tau[:2], pb.tau[2]
    speed = float(np.linalg.norm(tf))
    that = tf / speed
    e0 = x0[:2] / math.hypot(x0[0], x0[1])

    def state(U):
        U = np.atleast_1d(np.asarray(U, dtype=float))
        e, _ = pursuit_planar(Ms, that, e0, (U - U0) * speed)
        Ke = e @ Ms.T
        s = (Ke @ tf) / np.einsum("ij,ij->i", e, Ke)
        w = t3 + (M[2, :2] @ (tf[:, None] - s * e.T)) / M[2, 2]
        return e, s, w

    def leave(U):
        e, s, w = state(U)
        return float(abs(w[0]) - s[0])

    grid = np.union1d(np.linspace(U0, U_end, 65), np.asarray(U_eval, dtype=float))
    e, s, w = state(grid)
    h = np.abs(w) - s
    out = np.flatnonzero(h > 1e-12 * np.maximum(s, 1e-300))
    U_stop, reason = U_end, "end"
    if out.size:
        i = int(out[0])
        U_stop = grid[0] if i == 0 else brentq(leave, grid[i - 1], grid[i], xtol=1e-15)
        reason = "leave"
    keep = np.asarray(U_eval, dtype=float)
    keep = keep[keep <= U_stop]
    e, s, w = state(keep) if keep.size else (np.zeros((0, 2)), np.zeros(0), np.zeros(0))
    xs = np.column_stack([e, np.zeros(len(keep))])
    rates = np.column_stack([s[:, None] * e, w])
    ee = state(U_stop)[0][0]
    return keep, xs, rates, float(U_stop), np.array([ee[0], ee[1], 0.0]), reason


def _run(surf, K, t, c0, dc, U_end, U_eval, lt0, rtol, max_switches=200):
    """One integration at tolerance ``rtol``: (lt (m, 3), rates dr/dU (m, 3), U_stop or None, lt_end)."""
    pb = _Problem(surf, K, t, c0, dc)
    U_eval = np.asarray(U_eval, dtype=float)
    x = pb.p * np.asarray(lt0, dtype=float)
    x = x / (math.hypot(x[0], x[1]) + abs(x[2]))
    U, i_eval = 0.0, 0
    out_x, out_eta = [], []
    previous = None
    for _ in range(max_switches):
        mode, psi = decide(x, pb.z(U, x), pb.M(U))
        if mode == STICK:
            break
        if psi is not None:                                  # leaving an apex along a face
            sg = 1.0 if mode == FACE_UP else -1.0
            x = np.array([2 * _APEX_REACH * math.cos(psi), 2 * _APEX_REACH * math.sin(psi), sg * (1 - 2 * _APEX_REACH)])
        elif mode == previous and mode in (FACE_UP, FACE_DOWN) and _classify(x) == RIM:
            mode = RIM                                       # arrived at the rim from this face: hold it there
        pending = U_eval[i_eval:]
        if mode in (APEX_UP, APEX_DOWN):
            eta = np.linalg.solve(pb.M(U), pb.z(U, x))
            for Ue in pending:
                out_x.append(x.copy())
                out_eta.append(eta * (pb.c0 + pb.dc * U) / (pb.c0 + pb.dc * Ue))
            i_eval, U, reason = len(U_eval), U_end, "end"
        else:
            if mode == RIM and pb.dc == 0.0 and np.linalg.norm(pb.tau[:2]) > 0:
                ts, xs, etas, U_new, x_new, reason = _rim_closed(pb, U, x, U_end, pending)
            elif mode == RIM:
                ts, xs, etas, U_new, x_new, reason = _rim(pb, U, x, U_end, pending, rtol)
            else:
                sg = 1.0 if mode == FACE_UP else -1.0
                if _classify(x) == RIM:                      # nudge off the rim into the face
                    x = np.array([x[0] * (1 - 1e-12), x[1] * (1 - 1e-12), sg * 1e-12])
                ts, xs, etas, U_new, x_new, reason = _face(pb, sg, U, x, U_end, pending, rtol)
            out_x.extend(xs)
            out_eta.extend(etas)
            i_eval += len(ts)
            U, x = U_new, x_new
        previous = mode
        if reason in ("end", "stick") or U >= U_end:
            break
    else:
        raise RuntimeError(f"more than {max_switches} mode changes on one straight stretch")
    lt = np.array(out_x).reshape(-1, 3) / pb.p
    rates = np.array(out_eta).reshape(-1, 3) * pb.p
    stopped = U < U_end
    return lt, rates, (U if stopped else None), x / pb.p


def integrate_linearized(surf: Linearized, K, t, c0, dc, U_end, U_eval, lt0, tol=1e-8) -> SmoothSlide:
    """Slide on the linearized surface along r_e(U) = r_e(0) + U t̂ (as ``integrate.integrate_smooth``);
    the result also carries ``rates`` (m, 3), dr/dU at the evaluation points."""
    try:
        fine = _run(surf, K, t, c0, dc, U_end, U_eval, lt0, tol * 1e-2)
        coarse = _run(surf, K, t, c0, dc, U_end, U_eval, lt0, tol)
    except (RuntimeError, np.linalg.LinAlgError) as exc:
        return SmoothSlide(np.zeros((0, 3)), None, np.asarray(lt0, float), np.zeros(0), np.inf, False,
                           f"linearized-surface integration failed: {exc}")
    lt, rates, U_stop, lt_end = fine
    Kinv = np.linalg.inv(K)
    c = c0 + dc * np.asarray(U_eval, float)[: lt.shape[0]]
    msg = ""
    if coarse[0].shape == lt.shape:
        err = np.linalg.norm((coarse[0] - lt) @ Kinv.T, axis=1) * c
    else:
        err, msg = np.full(lt.shape[0], np.inf), "the stick event moved between the two tolerances"
    c_end = c0 + dc * (U_stop if U_stop is not None else U_end)
    err_end = float(np.linalg.norm(Kinv @ (coarse[3] - lt_end)) * c_end)
    return SmoothSlide(lt, U_stop, lt_end, err, err_end, True, msg, rates)


def drop_linearized(surf: Linearized, K, l0, c_start, c_end, tol=1e-8) -> tuple[np.ndarray, float]:
    """The μ_s → μ_k drop at a fixed frame on the linearized surface (see ``integrate.drop_smooth``)."""
    lt0 = np.asarray(l0, dtype=float) / c_start
    res = integrate_linearized(surf, K, np.zeros(3), c_start, c_end - c_start, 1.0, np.zeros(0), lt0, tol)
    if not res.ok:
        raise RuntimeError(res.message)
    return res.lt_end * c_end, res.error_end
