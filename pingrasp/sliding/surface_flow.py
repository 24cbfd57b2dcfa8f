"""Stick/slip of one contact on a plane or a sphere, driven through a load law (the core of ``slide_finger`` and
``slide_on_surface``; docs/sliding.md, "On a sphere, and on a URDF finger").

The contact point x lies on the object's surface S (a plane or a sphere, normal n(x) into the object,
curvature κ = 0 or 1/R); the load on the object is w = (f, [m_n]): the force by the finger (world axes) and, for
a soft finger, the moment about n. A **load law** gives w as a function of a state y (joint angles, or the
contact point itself) and of the reference parameter τ = sample + u, and its rates

    ẇ = ẇ_e − K_x ξ,        ẏ = ẏ_e + Y_x ξ,                                                 (1)

for a contact motion ξ = (ẋ, [φ̇]) (ẋ tangent to S): ẇ_e and ẏ_e are the rates at a fixed contact (the frame
or servo references moving), K_x the stiffness seen by the contact motion at the current configuration.
With f_n = n·f, f_t = f − f_n n and the unit limit surface g̃ of ``surfaces.py`` evaluated on the friction load
ℓ = (|f_t|, 0, [m_n]) (every surface used here is isotropic in the tangent plane), the contact

* **sticks** (ξ = 0) while Φ_s = g̃(ℓ) − μ_s f_n < 0;
* **slides** with Φ_k = g̃(ℓ) − μ_k f_n = 0 and ξ = s ν̄, ν̄ = (ν₁ ê, [ν₃]) the outward normal of the surface
  at ℓ (normality, eqs. 5.8–5.14; ê = f_t/|f_t|), s ≥ 0 fixed by the consistency condition Φ̇ = 0:

      s = (c·ẇ_e − μ̇ f_n) / (c·K_x ν̄ − κ (f_n |ν_x|² + μ f_t·ν_x)),    c = ∂Φ/∂w = (ν_x − μ n, [ν₃]).   (2)

  The κ term is the sphere's: as the contact moves, n turns (ṅ = −κ ẋ), which changes the split of f into
  f_n and f_t at a fixed force. For a constant stiffness on a plane, (2) is eq. (B) of ``integrate.py``, i.e.
  eq. 5.21; here K_x, f_n and n may all change along the path (eq. 5.21 with Ξ(τ));
* **sticks again** when the numerator of (2) reaches zero (the references stop pushing the load outward).
  Unlike a constant stiffness on a plane, a varying K_x or a curved surface can stop a contact inside a
  segment: that event is located by the integrator.

A μ_s → μ_k drop at onset is the flow (2) at a fixed frame with μ falling from μ_s to μ_k (μ̇ < 0, pseudo-time
σ ∈ [0, 1]). Separation (f_n → 0) and unstable sliding (denominator of (2) ≤ 0: the surface's curvature beats
the stiffness along the slip) stop the simulation with a clear status.

Sticking onsets are located inside their segment: by Brent's method on Φ_s(u) when the state is fixed while
sticking (for a load affine in u, Φ_s is convex along the segment, so its first root is bracketed by the
segment's end), by the integrator's event location when the law moves the state while sticking (redundant
fingers). Sliding stretches are integrated by LSODA with the state projected back onto S and onto Φ_k = 0 at
their end; a second integration with 100× looser tolerances estimates the error (reported in x).

Examples
--------
>>> Plane([0, 0, 0], [0, 0, -1]).normal
(0.0, 0.0, -1.0)
>>> g = Geometry(Plane([0, 0, 0], [0, 0, -1]))
>>> float(g.gap(np.array([0.0, 0.0, 0.01])))
0.01
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import GraspWarning, InvalidGraspError
from ..validation import check_vector

__all__ = ["Plane", "Geometry", "FlowRun", "FlowEvent", "MAX_EVALUATIONS", "outside_friction_note", "budget_note"]

_PUSH_TOL = 1e-9
#: Default budget of a run: evaluations of the law (kinematics and stiffness at a state). A run that spends it
#: ends with status "failed" instead of running on (μ = 1e-12 or 1e5 samples on a finger ran for minutes).
MAX_EVALUATIONS = 200_000


def budget_note(spent: str, tau: float) -> str:
    """The message of a sliding run that spent its budget (``spent``: "N evaluations", "N steps") at ``tau``."""
    return (f"stopped after {spent} near tau = {tau:.6g} (the run's budget; raise max_evaluations, or sample the "
            "path more coarsely): the samples after it are NaN")


def outside_friction_note(alpha: np.ndarray) -> str | None:
    """A note when a reported sample's load is outside the static friction surface (gauge α > 1 + 1e-6): the run
    lost its accuracy (μ = 1e-12 reported α up to 7e6 with status "ok"); None when all are inside."""
    finite = alpha[np.isfinite(alpha)]
    if finite.size and finite.max() > 1 + 1e-6:
        i = int(np.nanargmax(np.where(np.isfinite(alpha), alpha, -np.inf)))
        return (f"sample {i}'s load is outside the friction surface (alpha = {alpha[i]:.3g} > 1): the integration "
                "lost its accuracy (a friction coefficient this small is frictionless in practice)")
    return None


class _BudgetSpent(Exception):
    """Raised by :class:`_CountedLaw` when a run has spent its evaluations (caught by :meth:`FlowRun.run`)."""


class _CountedLaw:
    """A law whose ``at`` counts its calls against a budget; everything else is the law's own."""

    def __init__(self, law, budget: int):
        self._law, self.budget, self.used = law, budget, 0

    def at(self, y, seg, u, rates):
        self.used += 1
        if self.used > self.budget:
            raise _BudgetSpent(seg + u)
        return self._law.at(y, seg, u, rates)

    def __getattr__(self, name):
        return getattr(self._law, name)


@dataclass(frozen=True)
class Plane:
    """A plane through ``point`` with unit ``normal`` pointing **into** the object (the direction the finger
    pushes), world coordinates; the finger is on the side −normal."""

    point: tuple
    normal: tuple

    def __post_init__(self):
        p = check_vector(self.point, "plane point", 3)
        n = check_vector(self.normal, "plane normal", 3)
        if np.linalg.norm(n) <= 0:
            raise InvalidGraspError("plane normal must be a non-zero vector (into the object)")
        object.__setattr__(self, "point", tuple(float(v) for v in p))
        object.__setattr__(self, "normal", tuple(float(v) for v in n / np.linalg.norm(n)))


class Geometry:
    """The surface of a :class:`Plane` or a ``pingrasp.Sphere`` (the finger outside it): gap, normal into the
    object, closest point, curvature κ."""

    def __init__(self, surface):
        from ..placement import Sphere
        if isinstance(surface, Plane):
            self.kind, self.p, self.n0 = "plane", np.array(surface.point), np.array(surface.normal)
            self.kappa = 0.0
        elif isinstance(surface, Sphere):
            self.kind, self.c, self.R = "sphere", np.array(surface.center, dtype=float), float(surface.radius)
            self.kappa = 1.0 / self.R
        else:
            raise InvalidGraspError(f"surface must be a pingrasp.sliding.Plane or a pingrasp.Sphere, got "
                                    f"{type(surface).__name__}")
        self.surface = surface

    def gap(self, x):
        """Distance outside the object (negative: inside)."""
        if self.kind == "plane":
            return -float(self.n0 @ (x - self.p))
        return float(np.linalg.norm(x - self.c)) - self.R

    def normal(self, x):
        if self.kind == "plane":
            return self.n0
        v = self.c - x
        return v / np.linalg.norm(v)

    def project(self, x):
        if self.kind == "plane":
            return x + self.gap(x) * self.n0
        v = x - self.c
        return self.c + self.R * v / np.linalg.norm(v)


class FlowEvent:
    """An event of :class:`FlowRun`: segment ``index``, fraction ``u``, ``kind`` ("slip", "stick", "separate",
    "unstable"), state ``y``, contact point ``x`` and load ``w`` at the event (a slip's before the drop)."""

    __slots__ = ("index", "u", "kind", "y", "x", "w")

    def __init__(self, index, u, kind, y, x, w):
        self.index, self.u, self.kind = int(index), float(u), kind
        self.y, self.x, self.w = np.array(y, dtype=float), np.array(x, dtype=float), np.array(w, dtype=float)


class FlowRun:
    """The state machine over the reference samples for one law (one instance per call).

    ``law`` provides ``at(y, seg, u, rates)`` -> (x, w, dw_e, K_x, dy_e, Y_x) (rates None when not asked),
    ``project(y)`` (onto the surface), ``fixed_when_stuck`` (y does not move while sticking; otherwise also
    ``hold(y, x)``, back onto the held contact point x after a sticking integration), ``state_scale`` and
    ``affine`` (w affine in u at fixed y). ``surf`` is a unit surface (k = 2: circle; 3: soft finger)."""

    def __init__(self, law, geometry: Geometry, surf, mus: float, muk: float, n_samples: int, tol: float = 1e-9,
                 max_evaluations: int = MAX_EVALUATIONS):
        self.law, self.geo, self.surf = _CountedLaw(law, int(max_evaluations)), geometry, surf
        self.mus, self.muk, self.N, self.tol = mus, muk, n_samples, tol
        self.soft = surf.k == 3
        self.events: list[FlowEvent] = []
        self.status, self.notes = "ok", []
        self.rows = []                       # per sample: (y, sliding, slip twist, error)
        self.n_integrated = 0
        self.max_error = 0.0
        self.last_stick = None
        self.memo = {}

    # ---- friction quantities ---------------------------------------------------------------
    def friction(self, x, w, mu):
        """(Φ, f_n, n, c, ν̄, f_t) at a load: Φ = g̃(ℓ) − μ f_n and the slip direction ν̄ (module docstring).
        Scalar arithmetic: these are 3-vectors, evaluated thousands of times per stretch."""
        n = self.geo.normal(x)
        n0, n1, n2 = float(n[0]), float(n[1]), float(n[2])
        f0, f1, f2 = float(w[0]), float(w[1]), float(w[2])
        f_n = f0 * n0 + f1 * n1 + f2 * n2
        t0, t1, t2 = f0 - f_n * n0, f1 - f_n * n1, f2 - f_n * n2
        ft = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        m = float(w[3]) if self.soft else 0.0
        D1 = self.surf.D1
        if D1 is not None:                         # circle, ellipse: g = √(ℓᵀD₁ℓ), ∇g = D₁ℓ/g
            g = math.sqrt(D1[0] * ft * ft + (D1[2] * m * m if self.soft else 0.0))
            nu0, nu2 = (D1[0] * ft / g, (D1[2] * m / g if self.soft else 0.0)) if g > 0 else (0.0, 0.0)
        else:
            ell = np.array([ft, 0.0, m])
            g = float(self.surf.gauge(ell))
            nu = self.surf.normal(ell) if g > 0 else np.zeros(3)
            nu0, nu2 = float(nu[0]), float(nu[2])
        e = nu0 / ft if ft > 1e-300 else 0.0
        nu_x = (e * t0, e * t1, e * t2)
        if self.soft:
            nubar = np.array([nu_x[0], nu_x[1], nu_x[2], nu2])
            c = np.array([nu_x[0] - mu * n0, nu_x[1] - mu * n1, nu_x[2] - mu * n2, nu2])
        else:
            nubar = np.array(nu_x)
            c = np.array([nu_x[0] - mu * n0, nu_x[1] - mu * n1, nu_x[2] - mu * n2])
        return g - mu * f_n, f_n, n, c, nubar, np.array([t0, t1, t2])

    def slip_terms(self, y, seg, u, mu, moving=True):
        """(numerator, denominator, ν̄, x, w, f_n, Y_x, dy_e, scale) of eq. (2) at (y, seg, u); ``moving`` False:
        the frame fixed. The last few evaluations are memoised (the integrator's events ask at the same points)."""
        key = (np.asarray(y, dtype=float).tobytes(), seg, float(u), mu, moving, id(self.law))
        hit = self.memo.get(key)
        if hit is None:
            if len(self.memo) > 16:
                self.memo.clear()
            hit = self.memo[key] = self.compute_slip_terms(y, seg, u, mu, moving)
        return hit

    def compute_slip_terms(self, y, seg, u, mu, moving):
        x, w, dw_e, K_x, dy_e, Y_x = self.law.at(y, seg, u, True)
        phi, f_n, n, c, nubar, f_t = self.friction(x, w, mu)
        num = float(c @ dw_e) if moving else 0.0
        den = float(c @ (K_x @ nubar))
        if self.geo.kappa:
            nu_x = nubar[:3]
            den -= self.geo.kappa * (f_n * float(nu_x @ nu_x) + mu * float(f_t @ nu_x))
        scale = math.sqrt(float(c @ c) * float(dw_e @ dw_e)) if moving else 0.0
        return num, den, nubar, x, w, f_n, Y_x, (dy_e if moving else 0.0 * dy_e), scale

    # ---- recording -----------------------------------------------------------------------------
    def record(self, y, sliding, twist=None, error=0.0):
        k = 4 if self.soft else 3
        self.rows.append((np.array(y, dtype=float), bool(sliding), np.zeros(k) if twist is None else twist, error))

    def event(self, seg, u, kind, y):
        x, w = self.law.at(y, seg, u, False)[:2]
        self.events.append(FlowEvent(seg, u, kind, y, x, w))

    def fail(self, status, message):
        self.status = status
        self.notes.append(message)

    # ---- sticking ------------------------------------------------------------------------------
    def phi_s(self, y, seg, u):
        x, w = self.law.at(y, seg, u, False)[:2]
        phi, f_n = self.friction(x, w, self.mus)[:2]
        return phi, f_n

    def stick_until(self, y, seg, u0):
        """Stick from (seg, u0): (u, "slip"|"separate", y) of the first event in [u0, 1], or (None, None, y_end)."""
        if not self.law.fixed_when_stuck:
            return self.stick_integrate(y, seg, u0)
        from scipy.optimize import brentq, minimize_scalar
        scale = max(abs(self.phi_s(y, seg, u0)[1]), 1e-300) * self.mus

        def H(t):
            return self.phi_s(y, seg, t)[0] / scale

        def F(t):
            return self.phi_s(y, seg, t)[1] / scale

        lo = u0
        if H(u0) > -1e-12:              # on the static surface: leaving it now, or dipping in and out later
            num, push_scale = (lambda t: (t[0], t[-1]))(self.slip_terms(y, seg, u0, self.mus))
            if num > _PUSH_TOL * push_scale:
                return u0, "slip", y
            m = minimize_scalar(H, bounds=(u0, 1.0), method="bounded", options={"xatol": 1e-13})
            if m.fun >= -1e-12:         # no dip: it leaves only if the frame pushes it out to second order
                grid = np.linspace(u0, 1.0, 17)[1:]
                return (u0, "slip", y) if max(H(t) for t in grid) > 1e-12 else (None, None, y)
            lo = float(m.x)
        # Φ_s is convex along the segment when the load is affine in u: its end brackets the first root
        grid = np.array([lo, 1.0]) if self.law.affine else np.linspace(lo, 1.0, 17)
        for a, b in zip(grid[:-1], grid[1:]):
            ha, hb, fb = H(a), H(b), F(b)
            if hb <= 0 and fb > 0:
                continue
            u_slip = brentq(H, a, b, xtol=1e-15, rtol=1e-15) if hb > 0 and ha < 0 else (a if hb > 0 else None)
            u_sep = brentq(F, a, b, xtol=1e-15, rtol=1e-15) if fb <= 0 < F(a) else (a if fb <= 0 else None)
            if u_sep is not None and (u_slip is None or u_sep < u_slip):
                return u_sep, "separate", y
            return u_slip, "slip", y
        return None, None, y

    def stick_integrate(self, y, seg, u0):
        """Sticking with internal motion (ẏ = ẏ_e), events Φ_s = 0 and f_n = 0."""
        from scipy.integrate import solve_ivp

        def rhs(t, yy):
            return self.law.at(yy, seg, t, True)[4]

        def ev_slip(t, yy):
            return self.phi_s(yy, seg, t)[0]

        def ev_sep(t, yy):
            return self.phi_s(yy, seg, t)[1]

        ev_slip.terminal = ev_sep.terminal = True
        ev_slip.direction, ev_sep.direction = 1.0, -1.0
        if ev_slip(u0, y) > -1e-12 * max(abs(ev_sep(u0, y)), 1e-300):     # on the static surface:
            num, scale = (lambda t: (t[0], t[-1]))(self.slip_terms(y, seg, u0, self.mus))
            if num > _PUSH_TOL * scale:                                 # leaving it now
                return u0, "slip", y
        sol = solve_ivp(rhs, (u0, 1.0), y, method="LSODA", rtol=self.tol, atol=self.tol * self.law.state_scale,
                        events=(ev_slip, ev_sep))
        if sol.status < 0:
            self.fail("failed", f"at tau = {seg + u0:.6g}: the sticking integration failed ({sol.message})")
            return u0, "failed", y
        x_held = self.law.at(y, seg, u0, False)[0]
        for kind, te, ye in (("slip", sol.t_events[0], sol.y_events[0]), ("separate", sol.t_events[1], sol.y_events[1])):
            if te.size:
                return float(te[0]), kind, self.law.hold(ye[0], x_held)
        return None, None, self.law.hold(sol.y[:, -1], x_held)

    # ---- sliding -------------------------------------------------------------------------------
    def rhs_slide(self, seg, mu_of, moving):
        def rhs(t, yy):
            mu, dmu = mu_of(t)
            num, den, nubar, x, w, f_n, Y_x, dy_e, _ = self.slip_terms(yy, seg, t, mu, moving)
            s = max(num - dmu * f_n, 0.0) / den if den > 0 else 0.0
            return dy_e + Y_x @ (s * nubar)
        return rhs

    def integrate(self, y, seg, u0, u1, mu_of, moving, rtol):
        from scipy.integrate import solve_ivp

        def ev_stick(t, yy):
            return self.slip_terms(yy, seg, t, mu_of(t)[0], moving)[0]

        def ev_sep(t, yy):
            return self.slip_terms(yy, seg, t, mu_of(t)[0], moving)[5]

        def ev_unstable(t, yy):
            return self.slip_terms(yy, seg, t, mu_of(t)[0], moving)[1]

        events = [ev_sep, ev_unstable] + ([ev_stick] if moving else [])
        for ev in events:
            ev.terminal, ev.direction = True, -1.0
        dense = self.wants_dense_output(moving, rtol)
        sol = solve_ivp(self.rhs_slide(seg, mu_of, moving), (u0, u1), y, method="LSODA", rtol=rtol,
                        atol=rtol * self.law.state_scale, events=events, dense_output=dense)
        if dense:
            self.keep_dense_output(sol)
        return sol

    def wants_dense_output(self, moving: bool, rtol: float) -> bool:
        """Whether an integration keeps its interpolant (a subclass that fills samples from it says so; the
        steps are the same either way: LSODA's interpolant only reads its Nordsieck history)."""
        return False

    def keep_dense_output(self, sol) -> None:
        """Receives an integration's result when :meth:`wants_dense_output` said so."""

    def slide_until(self, y, seg, u0, mu_of=None, moving=True):
        """Slide from (seg, u0) to the segment's end or the first event: (u, kind, y, error)."""
        if mu_of is None:
            mu_of = lambda t: (self.muk, 0.0)          # noqa: E731
        fine = self.integrate(y, seg, u0, 1.0, mu_of, moving, self.tol)
        self.n_integrated += 1
        if fine.status < 0:
            self.fail("failed", f"at tau = {seg + u0:.6g}: the sliding integration failed ({fine.message})")
            return u0, "failed", y, np.inf
        kinds = ["separate", "unstable"] + (["stick"] if moving else [])
        hit = [(float(te[0]), k, ye[0]) for te, ye, k in zip(fine.t_events, fine.y_events, kinds) if te.size]
        u_end, kind, y_end = min(hit, key=lambda h: h[0]) if hit else (1.0, "end", fine.y[:, -1])
        coarse = self.integrate(y, seg, u0, u_end, mu_of, moving, self.tol * 100)
        x_f = self.law.at(y_end, seg, u_end, False)[0]
        x_c = self.law.at(coarse.y[:, -1], seg, float(coarse.t[-1]), False)[0]
        err = float(np.linalg.norm(x_f - x_c)) if coarse.status >= 0 else np.inf
        self.max_error = max(self.max_error, err)
        return u_end, kind, self.restore(y_end, seg, u_end, mu_of(u_end)[0]), err

    def restore(self, y, seg, u, mu):
        """Back onto the surface and onto Φ(μ) = 0 (integration drift), moving along the slip direction."""
        y = self.law.project(y)
        num, den, nubar, x, w, f_n, Y_x = self.slip_terms(y, seg, u, mu)[:7]
        phi = self.friction(x, w, mu)[0]
        if den > 0 and abs(phi) < 1e-3 * max(abs(mu * f_n), 1e-300):
            y = self.law.project(y + (phi / den) * (Y_x @ nubar))
        return y

    def drop(self, y, seg, u, mu0):
        """The fall of the surface from μ0 f_n to μ_k f_n with the frame held at (seg, u): eq. (2) with μ̇ < 0 over a
        pseudo-time σ ∈ [0, 1]. Returns (y, error estimate)."""
        if mu0 <= self.muk * (1 + 1e-14):
            return y, 0.0
        law = self.law
        self.law = _HeldFrame(law, u)
        try:
            _, kind, y_end, err = self.slide_until(y, seg, 0.0, mu_of=lambda t: (mu0 + (self.muk - mu0) * t,
                                                                               self.muk - mu0), moving=False)
        finally:
            self.law = law
        if kind == "failed":
            return y_end, np.inf
        if kind != "end":
            self.fail("separated" if kind == "separate" else "unstable",
                      f"at tau = {seg + u:.6g}: the contact {'separates' if kind == 'separate' else 'slides unstably'} "
                      f"while the friction falls from static to kinetic")
        return y_end, err

    # ---- driver --------------------------------------------------------------------------------
    def onset(self, y, seg, u):
        """A slip at (seg, u): the event, the drop to the kinetic surface; returns (y, error)."""
        self.event(seg, u, "slip", y)
        x, w = self.law.at(y, seg, u, False)[:2]
        phi, fn = self.friction(x, w, self.mus)[:2]
        return self.drop(y, seg, u, (phi + self.mus * fn) / fn)

    def pushing(self, y, seg, u):
        num, scale = (lambda t: (t[0], t[-1]))(self.slip_terms(y, seg, u, self.muk))
        return num > _PUSH_TOL * scale and num > 0

    def sticking_step(self, y, seg, u):
        """One sticking stretch: (y, seg, u, sliding, pending error) after it (or None on a terminal event)."""
        u_ev, kind, y = self.stick_until(y, seg, u)
        if kind is None:
            self.record(y, False)
            return y, seg + 1, 0.0, False, 0.0
        if kind in ("separate", "failed"):
            self.event(seg, u_ev, kind, y)
            if kind == "separate":
                self.fail("separated", f"the contact separates at tau = {seg + u_ev:.6g} (f_n reaches 0)")
            return None
        nudged = self.last_stick == (seg, u_ev)
        if nudged:            # a tangent onset: the frame pushes the load outward to second order only
            self.n_nudges += 1
            if self.n_nudges > 10_000:
                self.fail("failed", f"at tau = {seg + u_ev:.6g}: the contact keeps stopping and restarting")
                return None
            u_ev = min(u_ev + 1e-9, 0.5 * (u_ev + 1.0))
        y_before = y
        y, pending = self.onset(y, seg, u_ev)
        if self.status != "ok":
            return None
        # the onset itself proves the outward push when nothing dropped (as in single.py), and after a nudge
        self.fresh = nudged or pending == 0.0 and np.array_equal(y, y_before)
        if u_ev >= 1.0:                           # an onset at the sample: it is reached sticking
            self.record(y_before, False)
            return y, seg + 1, 0.0, True, pending
        return y, seg, u_ev, True, pending

    def sliding_step(self, y, seg, u, pending):
        """One sliding stretch from (seg, u): (y, seg, u, sliding, pending) after it, or None."""
        fresh, self.fresh = self.fresh, False
        if not fresh and not self.pushing(y, seg, u):
            self.event(seg, u, "stick", y)
            self.last_stick = (seg, u)
            return y, seg, u, False, 0.0
        u_end, kind, y, err = self.slide_until(y, seg, u)
        if kind == "failed":
            return None
        if kind in ("separate", "unstable"):
            self.event(seg, u_end, kind, y)
            self.fail("separated" if kind == "separate" else "unstable",
                      f"at tau = {seg + u_end:.6g}: " + ("the contact separates (f_n reaches 0)" if kind == "separate"
                                                         else "sliding is unstable (the surface's curvature exceeds "
                                                              "the stiffness along the slip)"))
            return None
        if kind == "stick" and u_end < 1.0:
            self.event(seg, u_end, "stick", y)
            self.last_stick = (seg, u_end)
            return y, seg, u_end, False, 0.0
        num, den, nubar = self.slip_terms(y, seg, 1.0, self.muk)[:3]
        s = max(num, 0.0) / den if den > 0 else 0.0
        self.record(y, True, s * nubar, err + pending)
        return y, seg + 1, 0.0, True, 0.0

    def run(self, y0):
        """Simulate from state ``y0`` at the first sample."""
        y = np.array(y0, dtype=float)
        self.record(y, False)
        self.n_nudges, self.fresh = 0, False
        phi0, fn0 = self.phi_s(y, 0, 0.0)
        if fn0 <= 0:
            self.fail("separated", "the start does not press the contact onto the surface (f_n <= 0)")
            return self
        state = (y, 0, 0.0, False, 0.0)
        if phi0 > 1e-9 * self.mus * fn0:
            warnings.warn("the load at the start is outside the static friction surface; the contact slips at once",
                          GraspWarning, stacklevel=4)
            y, pending = self.onset(y, 0, 0.0)
            state = (y, 0, 0.0, True, pending)
        try:
            while state is not None and state[1] < self.N - 1 and self.status == "ok":
                y, seg, u, sliding, pending = state
                state = self.sliding_step(y, seg, u, pending) if sliding else self.sticking_step(y, seg, u)
        except _BudgetSpent as spent:
            tau = float(spent.args[0])
            self.fail("failed", budget_note(f"{self.law.budget} evaluations", tau))
            warnings.warn(f"the sliding run spent its budget of {self.law.budget} evaluations near tau = {tau:.6g}",
                          GraspWarning, stacklevel=4)
        return self


class _HeldFrame:
    """A law seen with its frame held at fraction ``u`` of the segment (the drop's pseudo-time runs instead)."""

    def __init__(self, law, u):
        self.law, self.u = law, u
        self.fixed_when_stuck, self.affine, self.state_scale = law.fixed_when_stuck, law.affine, law.state_scale

    def at(self, y, seg, t, rates):
        return self.law.at(y, seg, self.u, rates)

    def project(self, y):
        return self.law.project(y)
