"""The event-driven simulation behind :func:`pingrasp.grasp_sliding` (module docstring of ``grasp_sliding``):
exact sticking stretches, the linear complementarity problem of the sliding faces at every change, and the
integration of the slips with the active set fixed between events.

Examples
--------
>>> subsets([2, 5])
[(), (2,), (5,), (2, 5)]
"""

from __future__ import annotations

import itertools

import numpy as np

from ..results import freeze
from .surface_flow import budget_note

__all__ = ["GraspRun", "subsets"]

#: the normalised det(−M) below which a set of sliding faces is singular (rounding noise: a fold at the onset, an
#: absorbed slip), and the fraction of its value when the set started sliding at which a load-controlled grasp is
#: taken to collapse (the slip rates grow like its inverse; at a fold of the load path det ∝ √(t* − t), so the run
#: stops within 1e-10 of the sliding stretch of the fold, whatever the set's conditioning: two contacts whose
#: slips nearly cancel start at 1e-4, and an absolute 1e-5 stopped seed 7 of the matrix case 0.003 short of it)
_COLLAPSE = 1e-5
#: the normalised det(−M) below which a set that is not sliding yet is singular (rounding noise: a fold at the
#: onset). Not _COLLAPSE: a consistent set can start well-posed yet small by this measure, e.g. both nappes of a
#: linearized contact at its rim (rows that differ only in the torsion entry: 3.2e-6 on an Allegro grasp); it is
#: then followed until its own det falls to _COLLAPSE of its start
_ENTER = 1e-9
#: default cap on the right-hand-side evaluations of all the sliding stretches of one run (each is a handful of
#: small dense solves; 10⁵ is a few seconds): past it the run ends with status "failed" rather than running on
MAX_EVALUATIONS = 100_000
#: cap on the events (face changes, pauses past a touching face) of one run, for the same reason
MAX_EVENTS = 10_000
#: length (m; rad for torsion slips) against which slips are integrated to tol absolutely
_SLIP_LENGTH = 1e-3


class _Budget(Exception):
    """Raised inside the integrator when the run's evaluation budget is spent."""


def subsets(items):
    """All subsets of ``items``, smallest first (the candidate active sets, the most sticking first)."""
    items = list(items)
    return [c for k in range(len(items) + 1) for c in itertools.combinations(items, k)]


class GraspRun:
    """One simulation over the samples of a :class:`pingrasp.sliding.grasp_sliding.Model`."""

    def __init__(self, model, faces, f0, E, tol, max_evaluations=MAX_EVALUATIONS):
        self.m, self.faces, self.f0, self.E, self.tol = model, faces, np.asarray(f0, dtype=float), E, tol
        self.max_evaluations, self.n_evaluations, self.n_steps = int(max_evaluations), 0, 0
        self.N = model.load.shape[0]
        c = np.array([faces.mu[i] * max(f0[i, faces.idx[2]], 0.0) for i in range(f0.shape[0])])
        self.scale = np.maximum(c, 1e-12 * max(c.max(initial=0.0), 1e-300) + 1e-300)
        self.face_scale = self.scale[faces.contact] if len(faces.faces) else np.zeros(0)
        self.events, self.rows = [], []
        self.status, self.notes, self.collapse_twist = "ok", [], None
        self.memo, self.rate_cache = {}, {}
        self.floor = {}                 # the active set -> its collapse threshold (_COLLAPSE × det when it started)
        self.n_integrated = 0

    # ---- evaluation ---------------------------------------------------------------------------
    def evaluate(self, sigma, seg, u):
        key = (sigma.tobytes(), seg, float(u))
        hit = self.memo.get(key)
        if hit is None:
            self.n_evaluations += 1
            if self.n_evaluations > self.max_evaluations:
                raise _Budget
            if len(self.memo) > 32:
                self.memo.clear()
            x, fb, th, lam = self.m.state(sigma, seg, u)
            F = self.f0 + np.einsum("idn,n->id", self.E, lam)
            phi, a, b = self.faces.evaluate(F)
            hit = self.memo[key] = (x, fb, th, lam, F, phi, a, b)
        return hit

    def normal_forces(self, F):
        return F[:, self.faces.idx[2]]

    def rates(self, seg):
        if seg not in self.rate_cache:
            self.rate_cache = {seg: self.m.rates(seg)}
        return self.rate_cache[seg]

    def active_rates(self, sigma, seg, u, active):
        """(s, σ̇, M) with the active set fixed: M s = −a_A q̇ (consistency of the active faces)."""
        *_, phi, a, b = self.evaluate(sigma, seg, u)
        q, _, S, _ = self.rates(seg)
        A = list(active)
        if not A:
            return np.zeros(0), np.zeros_like(sigma), np.zeros((0, 0))
        M = a[A] @ S @ b[A].T
        s = np.linalg.lstsq(M, -(a[A] @ q), rcond=1e-14)[0]      # finite up to a collapse (M singular)
        return s, b[A].T @ s, M

    def conditioning(self, a, b, A, S):
        """det(−M) of the active faces A (M = a_A S b_Aᵀ), normalised into [−1, 1]; 0 for an absorbed slip.

        Two bounds of |det M|, and the smaller ratio: Hadamard's over M's rows (rows that become dependent) and
        ∏‖a_j‖∏‖S b_j‖ (Cauchy–Binet: a face whose gradient turns orthogonal to the load change its slip
        causes, the fold of a 1×1 M, for which Hadamard's ratio is always ±1). An absorbed slip, S b_j = 0 up
        to rounding against L_s b_j (the same slip with the object held), is the collapse of a grasp that the
        sliding contacts leave free to move (two soft fingers, one sliding, Ex. 4.3): M is then rounding noise
        of either sign, and its inverse the runaway slip rate that stalled the integrator."""
        Y = S @ b[A].T
        y = np.linalg.norm(Y, axis=0)
        if (y <= 1e-8 * np.linalg.norm(self.m.L_s @ b[A].T, axis=0)).any():
            return 0.0
        M = a[A] @ Y
        bound = max(float(np.prod(np.linalg.norm(M, axis=1))), float(np.prod(np.linalg.norm(a[A], axis=1) * y)))
        return float(np.linalg.det(-M)) / max(bound, 1e-300)

    # ---- the complementarity problem ----------------------------------------------------------
    def lcp(self, sigma, seg, u):
        """The active faces at (seg, u): ``(active, collapsed)``."""
        *_, phi, a, b = self.evaluate(sigma, seg, u)
        cand = [j for j in range(len(phi)) if phi[j] > -1e-9 * self.face_scale[j]]
        if not cand:
            return (), False
        q, _, S, _ = self.rates(seg)
        r = a @ q
        rscale = np.abs(r).max() + 1e-300
        singular = False
        for A in subsets(cand):
            A = list(A)
            if A:
                if self.conditioning(a, b, A, S) <= self.floor.get(tuple(A), _ENTER):
                    singular = singular or bool((r[A] > 0).any())
                    continue
                s = np.linalg.solve(a[A] @ S @ b[A].T, -r[A])
                if (s < -1e-12 * (np.abs(s).max() + 1e-300)).any():
                    continue
                rate = r + (a @ S @ b[A].T) @ s
            else:
                rate = r
            rest = [j for j in cand if j not in A]
            if all(rate[j] <= 1e-9 * rscale for j in rest):
                return tuple(A), False
        return (), singular or True

    def pushing(self, sigma, seg, u):
        """Faces on their surface that the inputs push outward (at fixed slips)."""
        *_, phi, a, b = self.evaluate(sigma, seg, u)
        r = a @ self.rates(seg)[0]
        return [j for j in range(len(phi)) if phi[j] > -1e-9 * self.face_scale[j] and r[j] > 0]

    def collapse_direction(self, sigma, seg, u):
        """The object's motion at a collapse: a null vector of M over the candidate faces."""
        *_, phi, a, b = self.evaluate(sigma, seg, u)
        cand = [j for j in range(len(phi)) if phi[j] > -1e-9 * self.face_scale[j]]
        _, _, S, Xs = self.rates(seg)
        M = a[cand] @ S @ b[cand].T
        _, _, Vt = np.linalg.svd(M)
        s = Vt[-1] * (1.0 if Vt[-1].sum() >= 0 else -1.0)
        dx = Xs @ (b[cand].T @ s)
        nrm = np.linalg.norm(dx)
        return freeze(dx / nrm) if nrm > 0 else None

    # ---- sticking -------------------------------------------------------------------------------
    def stick_until(self, sigma, seg, u0):
        """First face reaching its surface or contact separating in (u0, 1] with the slips held: (u, kind, j)."""
        from scipy.optimize import brentq, minimize_scalar
        nf = len(self.faces.faces)

        def phi(j, t):
            return self.evaluate(sigma, seg, t)[5][j] / self.face_scale[j]

        def fn(i, t):
            return self.normal_forces(self.evaluate(sigma, seg, t)[4])[i] / self.scale[i]

        best = (None, None, None)
        end = self.evaluate(sigma, seg, 1.0)
        for i in np.flatnonzero(self.normal_forces(end[4]) <= 0):
            if fn(i, u0) > 0:
                t = brentq(lambda v: fn(i, v), u0, 1.0, xtol=1e-15)
                best = min(best, (t, "separate", int(i)), key=lambda h: 2.0 if h[0] is None else h[0])
        for j in range(nf):
            if end[5][j] <= 0:
                continue
            lo = u0
            on_surface = phi(j, u0) > -1e-9
            if on_surface and end[5][j] <= 1e-9 * self.face_scale[j]:
                continue                              # stays on its surface, not pushed out (a pause): it sticks
            if on_surface:                            # on the surface (it stopped there): look past its dip
                m = minimize_scalar(lambda v: phi(j, v), bounds=(u0, 1.0), method="bounded", options={"xatol": 1e-14})
                if m.fun > -1e-9:
                    return u0, "slip", j
                lo = float(m.x)
            t = brentq(lambda v: phi(j, v), lo, 1.0, xtol=1e-15)
            best = min(best, (t, "slip", j), key=lambda h: 2.0 if h[0] is None else h[0])
        return best

    # ---- sliding --------------------------------------------------------------------------------
    def slide(self, sigma, seg, u0, active):
        """Integrate the slips from (seg, u0) with ``active`` fixed: (u, kind, index, σ)."""
        from scipy.integrate import solve_ivp
        A = list(active)
        nf = len(self.faces.faces)
        n_c = self.f0.shape[0]
        load_controlled = bool(self.m.free.any())

        def rhs(t, y):
            return self.active_rates(y, seg, t, A)[1]

        # thresholds a little past zero, so that faces that have just stopped or started (Φ or s ≈ 0 at u0)
        # do not fire at the start of the stretch
        s0 = self.active_rates(sigma, seg, u0, A)[0]
        s_scale = float(np.abs(s0).max()) if s0.size else 1.0
        events, kinds = [], []
        for j in range(nf):
            if j in A:
                pos = A.index(j)
                ev = (lambda t, y, p=pos: self.active_rates(y, seg, t, A)[0][p] / s_scale + 1e-10)
                ev.direction = -1.0
                kinds.append(("unload", j))
            else:
                ev = (lambda t, y, j=j: self.evaluate(y, seg, t)[5][j] / self.face_scale[j] - 1e-10)
                ev.direction = 1.0
                kinds.append(("slip", j))
            ev.terminal, ev.kind = True, kinds[-1]
            events.append(ev)
        for i in range(n_c):
            ev = (lambda t, y, i=i: self.normal_forces(self.evaluate(y, seg, t)[4])[i] / self.scale[i])
            ev.terminal, ev.direction = True, -1.0
            events.append(ev)
            kinds.append(("separate", i))
        if load_controlled:
            S = self.rates(seg)[2]

            def ev_collapse(t, y):
                *_, a, b = self.evaluate(y, seg, t)
                return self.conditioning(a, b, A, S) - threshold
            threshold = self.floor.get(tuple(A), _COLLAPSE)
            ev_collapse.terminal, ev_collapse.direction = True, -1.0
            events.append(ev_collapse)
            kinds.append(("collapse", None))
        scale = max(float(np.abs(self.m.L_s).max()), 1e-300)
        # absolute slip accuracy: the slip that changes a force by μ f_n through the stiffest entry, but at least
        # tol × 1 mm (the stiffest entry, of a rigid contact with the object held, gives 5e-17 m on an Allegro grasp)
        atol = max(self.tol * float(self.scale.max()) / scale, self.tol * _SLIP_LENGTH)
        try:
            sol = solve_ivp(rhs, (u0, 1.0), sigma, method="LSODA", rtol=self.tol, atol=atol, events=events)
        except ValueError as exc:            # an event root scipy could not bracket (a zero-length last step)
            sol = type("Failed", (), {"status": -1, "message": str(exc)})()
        self.n_integrated += 1
        if sol.status < 0:
            self.status = "failed"
            self.notes.append(f"at tau = {seg + u0:.6g}: the integration failed ({sol.message})")
            return u0, "failed", None, sigma
        hits = [(float(te[0]), k, ye[0]) for te, ye, k in zip(sol.t_events, sol.y_events, kinds) if te.size]
        if not hits:
            return 1.0, "end", None, self.restore(sol.y[:, -1], seg, 1.0, A)
        t, (kind, index), y = min(hits, key=lambda h: h[0])
        return t, kind, index, self.restore(y, seg, t, A)

    def restore(self, sigma, seg, u, active):
        """One Newton step back onto the active faces (integration drift)."""
        A = list(active)
        if not A:
            return sigma
        *_, phi, a, b = self.evaluate(sigma, seg, u)
        _, _, S, _ = self.rates(seg)
        M = a[A] @ S @ b[A].T
        try:
            return sigma + b[A].T @ np.linalg.solve(M, -phi[A])
        except np.linalg.LinAlgError:
            return sigma

    # ---- driver and recording -------------------------------------------------------------------
    def record(self, sigma, seg, u, active):
        s, dsig, _ = self.active_rates(sigma, seg, u, active)
        x, fb, th, lam, F, phi, a, b = self.evaluate(sigma, seg, u)
        q, dxq, S, Xs = self.rates(seg)
        sliding = np.zeros(self.f0.shape[0], dtype=bool)
        for k, j in enumerate(active):
            sliding[self.faces.contact[j]] |= bool(s[k] > 0)
        self.rows.append((sigma.copy(), x, fb, th, lam, F, sliding, dsig, dxq + Xs @ dsig))

    def contact_changes(self, before, after, seg, u):
        cb = {int(self.faces.contact[j]) for j in before}
        ca = {int(self.faces.contact[j]) for j in after}
        for i in sorted(ca - cb):
            self.events.append((seg, seg + u, "slip", i))
        for i in sorted(cb - ca):
            self.events.append((seg, seg + u, "stick", i))

    def run(self):
        """Simulate the samples in order, within the budgets (``max_evaluations`` state evaluations, MAX_EVENTS + N
        steps): a run that spends one ends with status "failed" and the samples reached so far."""
        sigma = np.zeros(self.m.n)
        self.record(sigma, 0, 0.0, ())
        active, where = (), (0, 0.0)
        try:
            for seg in range(self.N - 1):
                u = 0.0
                if active and seg > 0:
                    # The inputs' rate changes at every sample (straight between samples): which contacts slide
                    # is decided again by the complementarity problem, so a load that turns back sticks the
                    # sliding contacts (elastic unloading) instead of running their slips backwards.
                    active = self.change(sigma, seg, 0.0, active)
                    if active is None:
                        break
                while self.status == "ok":
                    self.n_steps += 1
                    if self.n_steps > MAX_EVENTS + self.N:       # one step per sample, plus the events
                        raise _Budget
                    step = self.sliding_step(sigma, seg, u, active) if active else self.sticking_step(sigma, seg, u)
                    if step is None:
                        break
                    sigma, u, active = step
                    where = (seg, u)
                    if u >= 1.0:
                        break
                if self.status != "ok":
                    break
                self.record(sigma, seg, 1.0, active)
        except _Budget:
            self.status = "failed"
            spent = (f"{self.max_evaluations} state evaluations" if self.n_evaluations > self.max_evaluations
                     else f"{MAX_EVENTS + self.N} steps")
            self.notes.append(budget_note(spent, where[0] + where[1]))
        return self

    def change(self, sigma, seg, u, active):
        """Re-solve the complementarity problem at an event: the new active set, or None (collapse)."""
        new, collapsed = self.lcp(sigma, seg, u)
        if collapsed and self.m.free.any():
            self.contact_changes(active, active + tuple(self.pushing(sigma, seg, u)), seg, u)
            self.status = "collapsed"
            self.collapse_twist = self.collapse_direction(sigma, seg, u)
            self.events.append((seg, seg + u, "collapse", None))
            self.notes.append(f"the grasp collapses at tau = {seg + u:.6g}: the sliding contacts carry no more load")
            return None
        if collapsed:
            self.status = "failed"
            self.notes.append(f"at tau = {seg + u:.6g}: no consistent set of sliding contacts")
            return None
        self.contact_changes(active, new, seg, u)
        if new != tuple(active):   # a new set collapses at _COLLAPSE of its det now (an absolute _COLLAPSE at most)
            self.floor = {}
            if new:
                *_, a, b = self.evaluate(sigma, seg, u)
                self.floor[new] = _COLLAPSE * min(1.0, self.conditioning(a, b, list(new), self.rates(seg)[2]))
        return new

    def sticking_step(self, sigma, seg, u):
        t, kind, j = self.stick_until(sigma, seg, u)
        if t is None:
            return sigma, 1.0, ()
        if kind == "separate":
            return self.separated(seg, t, j)
        new = self.change(sigma, seg, t, ())
        if new is None:
            return None
        if not new:            # touched its surface without being pushed out: keep sticking past it
            nxt = min(1.0, t + 1e-9)
            return sigma, nxt, ()
        return sigma, t, new

    def sliding_step(self, sigma, seg, u, active):
        t, kind, index, sigma = self.slide(sigma, seg, u, active)
        if kind == "failed":
            return None
        if kind == "end":
            return sigma, 1.0, active
        if kind == "separate":
            return self.separated(seg, t, index)
        new = self.change(sigma, seg, t, active)
        if new is None:
            return None
        return sigma, t, new

    def separated(self, seg, t, i):
        self.status = "separated"
        self.events.append((seg, seg + t, "separate", int(i)))
        self.notes.append(f"contact {i} separates at tau = {seg + t:.6g} (its normal force reaches 0)")
        return None
