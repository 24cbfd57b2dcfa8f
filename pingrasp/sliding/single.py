"""Quasistatic stick/slip of one contact driven through a stiffness (thesis ch. 5, SPEC §7): ``pg.slide``.

Model (SPEC §7). Coordinates r = (x, y) (point finger) or (x, y, φ) (soft finger) in the contact plane; the
frame (the finger's undeflected position) follows the reference r_e(τ), taken as straight segments between
samples; the load is ℓ = K (r_e − r) (eqs. 5.16–5.19). The contact

* **sticks** (ṙ = 0) while ℓ is inside the static surface (μ_s f_n; eq. 5.30: r_e − r = K⁻¹ℓ);
* **slips** when ℓ reaches it; a drop μ_s → μ_k is resolved at once: the contact slides, the frame fixed,
  until ℓ is on the kinetic surface (the static one with μ_k at the same λ);
* **slides** with ℓ on the kinetic surface and ṙ along its outward normal (maximum dissipation,
  eqs. 5.8–5.14; eq. 5.21: dr/dτ + Ξ r = Ξ r_e), the rate fixed by the consistency condition;
* **sticks again** as soon as the reference stops pushing ℓ outward (to first order: at a corner whose
  new direction is tangent to the surface or points inward, at a pause, or inside a segment).

Between events: closed forms where they exist (``closed_form.py``: the pursuit curve of an isotropic point
finger, its exact anisotropic counterpart, the soft finger with K ∝ diag(1, 1, λ²), the onset as a quadratic
root, the drop by a matrix exponential), else the LSODA integration of ``integrate.py`` (Adams/BDF, switching
to the stiff methods when needed; reporting its error) or, for the linearized surface, the normal-cone
integration of ``linearized.py``.
Straight runs of collinear segments are evaluated in bulk, and sticking stretches are scanned vectorised over
samples, so that the Python-level work grows with the number of events and of direction changes, not samples.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import GraspWarning
from ..results import Result, freeze
from . import closed_form as cf
from .integrate import drop_smooth, integrate_smooth
from ..io.arguments import check_number
from .inputs import check_slide_inputs
from .surfaces import rows_times, rowdot, scale_rows

__all__ = ["slide", "SlideResult", "SlideEvent"]


class SlideEvent(NamedTuple):
    """A change of contact state: ``index`` i of the segment (sample i to i+1) it lies on, ``kind``
    ("slip" | "stick"), and ``r``, ``r_e`` at the event (a slip's r is the position before the drop)."""

    index: int
    kind: str
    r: np.ndarray
    r_e: np.ndarray


@dataclass(frozen=True, eq=False)
class SlideResult(Result):
    """Trajectory of one sliding contact (SPEC §7), sampled at the reference samples.

    Sample values are the state *arriving* at the sample (the left limit): ``r[0]`` is the start, and an event
    located exactly at a sample shows in the following samples.

    Attributes
    ----------
    r : (N, k) contact position (x, y[, φ]).
    load : (N, k) ℓ = K (r_e − r) (f_x, f_y[, m_n]).
    sliding : (N,) bool, the contact slid into the sample (ℓ on the kinetic surface, ṙ ≠ 0).
    events : list of :class:`SlideEvent` (index, kind, r, r_e), in order.
    twist : (N, k) slip twist dr/dτ (τ = sample index + fraction), along the outward normal of the kinetic
        surface at ``load``; zero while sticking.
    alpha : (N,) gauge of ``load`` on the static surface (ch. 4's α: < 1 sticking, μ_k/μ_s while sliding).
    error : (N,) estimated error of ``r`` (integrated stretches; 0 for closed forms and sticking).
    analytic : (N,) bool, ``r`` from a closed form (or sticking) rather than the integrator.
    reference, f_n : (N, k), (N,) the inputs, per sample.
    event_tau : (n_events,) τ of each event; event_load : (n_events, k) ℓ at each event (before a drop).
    model, mu, mu_k, lam : the surface ("circle" for k = 2), coefficients, λ = m_max/(μ f_n) (soft fingers).
    status : "ok" | "failed" (integrator failure: later samples NaN); message : summary.
    """

    r: np.ndarray
    load: np.ndarray
    sliding: np.ndarray
    events: list
    twist: np.ndarray
    alpha: np.ndarray
    error: np.ndarray
    analytic: np.ndarray
    reference: np.ndarray
    f_n: np.ndarray
    event_tau: np.ndarray
    event_load: np.ndarray
    model: str
    mu: float
    mu_k: float
    lam: float | None
    status: str
    message: str


# --------------------------------------------------------------------------------------------
# the simulation
# --------------------------------------------------------------------------------------------

_PUSH_TOL = 1e-9          # relative: below it the frame is taken as no longer pushing the load outward


class _Slide:
    """State machine over the samples (one instance per call)."""

    def __init__(self, K, ref, fn, mus, muk, surf, r0, tol):
        self.K, self.Kinv, self.ref, self.fn = K, np.linalg.inv(K), ref, fn
        self.mus, self.muk, self.surf, self.tol = mus, muk, surf, tol
        self.N, self.k = ref.shape
        self.quad = surf.D1 is not None
        self.d = np.diff(ref, axis=0)
        self.dfn = np.diff(fn)
        L2 = rowdot(self.d, self.d)
        L = np.sqrt(L2)
        scale = max(float(ref.max()), -float(ref.min()), float(L.max()) if L.size else 0.0, 1e-300)
        self.pause = L <= 1e-13 * scale
        if self.pause.any():
            Ls, self.L = np.where(self.pause, 1.0, L), np.where(self.pause, 0.0, L)
        else:
            Ls = self.L = L
        # consecutive segments are collinear when |d_i × d_i+1| ≤ 1e-9 |d_i| |d_i+1| and they point the same way
        a, b = self.d[:-1], self.d[1:]
        cross2 = (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) ** 2
        if self.k == 3:
            cross2 += (a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]) ** 2 + (a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]) ** 2
        same = (rowdot(a, b) > 0) & (cross2 <= 1e-18 * L2[:-1] * L2[1:]) & ~self.pause[1:] & ~self.pause[:-1]
        if self.dfn.any():                      # a normal force affine along the whole run
            slope = np.where(self.pause, 0.0, self.dfn / Ls)
            same &= np.isclose(slope[1:], slope[:-1], rtol=1e-9, atol=1e-12 * fn.max() / scale)
        else:
            slope = np.zeros_like(L)
        last = np.append(np.flatnonzero(~same), len(L) - 1)[: len(L)]   # the last segment of every run
        marker = np.full(len(L), len(L))
        marker[last] = last
        self.run_end = np.minimum.accumulate(marker[::-1])[::-1]       # last segment of each segment's run
        self.slope = slope
        N, k = self.N, self.k
        self.R = np.empty((N, k))             # samples past a failure are set to NaN in finish()
        self.Lo = np.empty((N, k))
        self.reached = 0                      # the last sample filled
        self.S = np.zeros(N, dtype=bool)
        self.T = np.zeros((N, k))
        self.E = np.zeros(N)
        self.A = np.ones(N, dtype=bool)
        self.G = np.empty(N)                 # gauge of the load on the static surface (alpha)
        self.events, self.ev_tau, self.ev_load = [], [], []
        self.r = np.array(r0, dtype=float)
        self.lt = None                       # unit kinetic-surface load while sliding
        self.sliding = False
        self.status, self.notes = "ok", []
        self.n_closed = self.n_integrated = 0
        self.R[0], self.Lo[0] = self.r, K @ (ref[0] - self.r)

    # ---- small helpers ------------------------------------------------------------------------
    def re_at(self, seg, u):
        return self.ref[seg] + u * self.d[seg]

    def fn_at(self, seg, u):
        return self.fn[seg] + u * self.dfn[seg]

    def event(self, seg, u, kind, load):
        self.events.append(SlideEvent(int(seg), kind, freeze(self.r.copy()), freeze(self.re_at(seg, u))))
        self.ev_tau.append(seg + u)
        self.ev_load.append(np.array(load, dtype=float))

    def fill_stuck(self, js, loads=None, gauges=None):
        """Sticking samples ``js`` (a slice; each sample is filled once, so S, T, E, A keep their initial
        sticking values); ``loads`` already in ``self.Lo[js]`` when None."""
        self.reached = max(self.reached, js.stop - 1)
        for i in range(self.k):
            self.R[js, i] = self.r[i]
        if loads is not None:
            self.Lo[js] = loads
        self.G[js] = self.surf.gauge(self.Lo[js]) if gauges is None else gauges

    def drop(self, l_on, fn_here, c_start=None):
        """Load after the μ_s → μ_k drop (or from any load outside the kinetic surface) at a fixed frame."""
        c_end = self.muk * fn_here
        if c_start is None:
            c_start = float(self.surf.gauge(l_on))
        if c_start <= c_end * (1 + 1e-14):
            return l_on * (c_end / c_start), 0.0
        if self.quad:
            return cf.drop_quadratic(self.surf.D1, self.K, l_on, c_end), 0.0
        if self.surf.smooth:
            return drop_smooth(self.surf, self.K, l_on, c_start, c_end, self.tol)
        from .linearized import drop_linearized
        try:
            return drop_linearized(self.surf, self.K, l_on, c_start, c_end, self.tol)
        except RuntimeError as exc:
            self.status = "failed"
            self.notes.append(f"the μ_s → μ_k drop could not be integrated ({exc}); taken radially")
            return l_on * (c_end / c_start), np.inf

    # ---- sticking ----------------------------------------------------------------------------
    def stick_scan(self, seg, u):
        """Fill sticking samples from seg+1; return (segment, u) of the next onset, or None."""
        j0, chunk = seg + 1, 64
        while j0 < self.N:
            j1 = min(self.N, j0 + chunk)
            loads = self.Lo[j0:j1]                       # written in place; later samples overwrite the rest
            rows_times(self.ref[j0:j1], self.K, self.r, out=loads)
            c = self.mus * self.fn[j0:j1]
            g = self.surf.gauge(loads)
            out = np.flatnonzero(g - c > 1e-12 * c)
            if out.size:
                first = j0 + int(out[0])
                self.fill_stuck(slice(j0, first), None, g[: first - j0])
                s = first - 1
                return s, self.locate_onset(s, u if s == seg else 0.0)
            self.fill_stuck(slice(j0, j1), None, g)
            j0, chunk = j1, chunk * 4
        return None

    def locate_onset(self, s, u0):
        A = self.K @ (self.ref[s] - self.r)
        B = self.K @ self.d[s]
        c0, dc = self.mus * self.fn[s], self.mus * self.dfn[s]
        if self.quad:
            u = cf.onset_quadratic(self.surf.D1, A, B, c0, dc, u0)
            if u is not None:
                return u
        from scipy.optimize import brentq, minimize_scalar

        def H(x):
            return float(self.surf.gauge(A + x * B)) - (c0 + dc * x)

        tol = 1e-12 * c0
        lo = u0
        if H(u0) > -tol:                                  # on the surface: exit now, or dip in and out later
            m = minimize_scalar(H, bounds=(u0, 1.0), method="bounded", options={"xatol": 1e-12})
            if m.fun >= -tol:
                return u0
            lo = m.x
        return brentq(H, lo, 1.0, xtol=1e-15, rtol=1e-15)

    def onset(self, s, u):
        fn_here = self.fn_at(s, u)
        l_on = self.K @ (self.re_at(s, u) - self.r)
        self.event(s, u, "slip", l_on)
        l_k, err = self.drop(l_on, fn_here) if self.muk < self.mus else (l_on, 0.0)
        dropped = self.muk < self.mus
        self.r = self.re_at(s, u) - self.Kinv @ l_k
        lt = l_k / (self.muk * fn_here)
        self.lt = lt / float(self.surf.gauge(lt))
        self.sliding = True
        self.pending_error = err
        return dropped

    # ---- sliding -----------------------------------------------------------------------------
    def trial(self, seg, u):
        """(K̃, z, dc) of the frame motion on segment ``seg`` at fraction u, per unit of its parameter."""
        c = self.muk * self.fn_at(seg, u)
        if self.pause[seg]:
            t, dc = np.zeros(self.k), self.muk * self.dfn[seg]
        else:
            t, dc = self.d[seg] / self.L[seg], self.muk * self.slope[seg]
        Kt = self.K / c
        return Kt, Kt @ t - (dc / c) * self.lt, c, dc, t

    def pushing(self, seg, u):
        Kt, z, c, dc, t = self.trial(seg, u)
        if not self.surf.smooth:
            from .linearized import pushes
            return pushes(self.surf, Kt, z, self.lt)
        n = self.surf.normal(self.lt)
        nz = float(n @ z)
        return nz > _PUSH_TOL * np.linalg.norm(n) * np.linalg.norm(z) and nz > 0.0

    def rates(self, lt, c, dc, t, dU):
        """Slip twists dr/dτ at unit loads ``lt`` (m, k): μ n · dU/dτ (eq. (B) of ``integrate.py``)."""
        n = self.surf.normal(lt)
        z = (self.K @ t)[None, :] / c[:, None] - (dc / c)[:, None] * lt
        Kn = (n @ self.K.T) / c[:, None]
        mu = np.maximum(rowdot(n, z), 0.0) / rowdot(n, Kn)
        return mu[:, None] * n * dU[:, None]

    def nudge(self, seg, u0):
        """A slip whose onset is tangent to the surface (the frame pushes the load out only to second order,
        e.g. a right-angle corner with μ_k = μ_s): take one tiny catching-up step (frame moved by 1e-9 of the
        segment, load brought back onto the kinetic surface at that fixed frame) and slide on from there."""
        self.n_nudges = getattr(self, "n_nudges", 0) + 1
        if self.n_nudges > 10_000:
            self.status = "failed"
            self.notes.append(f"at tau = {seg + u0:.6g}: the contact keeps stopping and restarting (10000 "
                              f"tangent onsets); giving up")
            return None
        u = min(u0 + 1e-9, 0.5 * (u0 + 1.0))
        l = self.K @ (self.re_at(seg, u) - self.r)
        l_k, err = self.drop(l, self.fn_at(seg, u))
        self.r = self.re_at(seg, u) - self.Kinv @ l_k
        lt = l_k / (self.muk * self.fn_at(seg, u))
        self.lt = lt / float(self.surf.gauge(lt))
        self.pending_error += err
        return seg, u

    def slide_run(self, seg, u0, fresh=False):
        """Slide from (seg, u0) over the run of collinear segments; return the new position."""
        e = int(self.run_end[seg])
        n_js = e + 1 - seg
        if self.pause[seg]:
            Useg_end = np.array([1.0 - u0])
            dU = np.ones(1)
        else:
            Useg_end = np.cumsum(self.L[seg: e + 1]) - u0 * self.L[seg]
            dU = self.L[seg: e + 1]
        U_end = float(Useg_end[-1])
        Kt, z, c0, dc, t = self.trial(seg, u0)
        lt_stop = U_stop = engine_rates = None
        analytic, err = True, np.zeros(n_js)
        if self.pause[seg] and self.quad:
            c1 = c0 + dc * U_end
            lt = (cf.drop_quadratic(self.surf.D1, self.K, c0 * self.lt, c1) / c1)[None, :]
        elif self.quad and dc == 0.0 and cf.is_normalized_isotropic(self.surf.D1, self.K):
            lt, engine_rates = cf.pursuit_normalized(self.surf.D1, Kt, t, self.lt, Useg_end)
        elif self.quad and dc == 0.0 and self.k == 2:
            lt, engine_rates = cf.pursuit_planar(Kt, t, self.lt, Useg_end)
        else:
            analytic = False
            if self.surf.smooth:
                res = integrate_smooth(self.surf, self.K, t, c0, dc, U_end, Useg_end, self.lt, self.tol)
            else:
                from .linearized import integrate_linearized
                res = integrate_linearized(self.surf, self.K, t, c0, dc, U_end, Useg_end, self.lt, self.tol)
            if not res.ok:
                self.status = "failed"
                self.notes.append(f"at tau = {seg + u0:.6g}: {res.message}")
                return None
            if res.message:
                self.notes.append(f"at tau = {seg + u0:.6g}: {res.message}")
            lt, err, U_stop, lt_stop = res.lt, res.error, res.U_stop, res.lt_end
            engine_rates = getattr(res, "rates", None)
            if fresh and U_stop is not None and U_stop <= 1e-12 * max(U_end, 1e-300):
                return self.nudge(seg, u0)
        m = lt.shape[0]
        c = c0 + dc * Useg_end[:m] if dc else np.full(m, c0)
        jm = slice(seg + 1, seg + 1 + m)
        loads = scale_rows(lt, c, out=self.Lo[jm])
        self.reached = max(self.reached, seg + m)
        np.subtract(self.ref[jm], rows_times(loads, self.Kinv), out=self.R[jm])
        self.S[jm], self.G[jm] = True, c
        if not analytic:
            self.A[jm] = False
        if not analytic or self.pending_error:
            self.E[jm] = err[:m] + self.pending_error
        if engine_rates is not None:
            scale_rows(engine_rates[:m], dU[:m], out=self.T[jm])
        else:
            self.T[jm] = self.rates(lt, c, dc, t, dU[:m])
        self.n_closed += analytic
        self.n_integrated += not analytic
        if U_stop is None:
            self.lt = lt[-1] / float(self.surf.gauge(lt[-1]))
            self.r = self.R[e + 1].copy()
            return e + 1, 0.0
        # stick event inside the run: find its segment and fraction
        i = int(np.searchsorted(Useg_end, U_stop, side="left"))
        i = min(i, e - seg)
        s = seg + i
        start = (Useg_end[i - 1] if i > 0 else 0.0)
        u = (u0 if i == 0 else 0.0) + (U_stop - start) / (dU[i] if not self.pause[s] else 1.0)
        u = min(max(u, 0.0), 1.0)
        c_stop = c0 + dc * U_stop
        self.lt = lt_stop
        self.r = self.re_at(s, u) - self.Kinv @ (lt_stop * c_stop)
        self.event(s, u, "stick", lt_stop * c_stop)
        self.sliding = False
        return s, u

    # ---- point finger along a curve: one segment at a time, in scalars ---------------------------
    _CHAIN_MAX_RUN = 8      # collinear runs at least this long are evaluated in bulk by slide_run instead

    def chainable(self, seg):
        return (self.k == 2 and not self.pause[seg] and self.dfn[seg] == 0.0
                and self.run_end[seg] - seg + 1 < self._CHAIN_MAX_RUN)

    def chain(self, seg, u0, fresh):
        """Slide a point finger segment by segment (closed form per segment, eq. (A) of ``closed_form.py``)
        while the segments are short runs at constant f_n; return the new position."""
        import math
        if not hasattr(self, "_theta"):
            self._theta = np.arctan2(self.d[:, 1], self.d[:, 0]).tolist()
            self._Ll, self._dfl, self._fnl = self.L.tolist(), self.dfn.tolist(), self.fn.tolist()
            self._pl, self._rel = self.pause.tolist(), self.run_end.tolist()
        K = self.K
        kxx, kyy, kxy = float(K[0, 0]), float(K[1, 1]), float(K[0, 1])
        ev = np.linalg.eigvalsh(K)
        psi = math.atan2(self.lt[1], self.lt[0])
        js, psis, mus, Ls, cs = [], [], [], [], []
        s, u = seg, u0
        th, dfl, Ll = self._theta, self._dfl, self._Ll
        while s < self.N - 1 and not self._pl[s] and dfl[s] == 0.0 and \
                (s == seg or self._rel[s] - s + 1 < self._CHAIN_MAX_RUN):
            c = self.muk * self._fnl[s]
            ct, st = math.cos(th[s]), math.sin(th[s])
            k11 = (ct * ct * kxx + 2 * ct * st * kxy + st * st * kyy) / c        # K̃ in (t̂, t̂⊥) axes
            k22 = (st * st * kxx - 2 * ct * st * kxy + ct * ct * kyy) / c
            k12 = (ct * st * (kyy - kxx) + (ct * ct - st * st) * kxy) / c
            phi = math.remainder(psi - th[s], 2 * math.pi)
            cp, sp = math.cos(phi), math.sin(phi)
            if not fresh:
                kt = math.hypot(k11, k12)                       # |K̃ t̂|; e·K̃t̂ = k11 cos φ + k12 sin φ
                if k11 * cp + k12 * sp <= _PUSH_TOL * kt:
                    break
            fresh = False
            phi = cf.planar_step(k11, k22, k12, ev[0] / c, ev[1] / c, phi, Ll[s] * (1.0 - u))
            cp, sp = math.cos(phi), math.sin(phi)
            psi = th[s] + phi
            mus.append((k11 * cp + k12 * sp) / (k11 * cp * cp + 2 * k12 * cp * sp + k22 * sp * sp))
            js.append(s + 1)
            psis.append(psi)
            Ls.append(Ll[s])
            cs.append(c)
            s, u = s + 1, 0.0
        if js:
            jj = np.array(js)
            self.reached = max(self.reached, js[-1])
            e = np.stack([np.cos(psis), np.sin(psis)], axis=1)
            loads = e * np.array(cs)[:, None]
            self.R[jj] = self.ref[jj] - loads @ self.Kinv.T
            self.Lo[jj], self.S[jj], self.A[jj] = loads, True, True
            self.G[jj] = cs
            self.E[jj] = self.pending_error
            self.T[jj] = e * (np.array(mus) * np.array(Ls))[:, None]
            self.lt = e[-1]
            self.r = self.R[jj[-1]].copy()
            self.n_closed += 1
        return s, u

    # ---- driver --------------------------------------------------------------------------------
    def run(self):
        self.pending_error = 0.0
        l0 = self.Lo[0]
        g0 = float(self.surf.gauge(l0)) / (self.mus * self.fn[0])
        seg, u, fresh = 0, 0.0, False
        if g0 > 1 + 1e-9:
            warnings.warn(f"the load at the start is outside the static friction surface (gauge {g0:.6g}); "
                          f"the contact slips at once", GraspWarning, stacklevel=3)
            self.event(0, 0.0, "slip", l0)
            l_k, self.pending_error = self.drop(l0, self.fn[0], c_start=g0 * self.mus * self.fn[0])
            self.r = self.ref[0] - self.Kinv @ l_k
            self.lt = l_k / (self.muk * self.fn[0])
            self.lt = self.lt / float(self.surf.gauge(self.lt))
            self.sliding = True
        while seg < self.N - 1:
            if not self.sliding:
                hit = self.stick_scan(seg, u)
                if hit is None:
                    break
                seg, u = hit
                if u >= 1.0:                   # onset at the sample itself: it is reached sticking
                    self.fill_stuck(slice(seg + 1, seg + 2), (self.K @ (self.ref[seg + 1] - self.r))[None])
                dropped = self.onset(seg, u)
                fresh = not dropped            # the onset itself proves the outward push (no drop)
                if u >= 1.0:
                    seg, u, fresh = seg + 1, 0.0, False
                continue
            if not fresh and not self.pushing(seg, u):
                self.event(seg, u, "stick", self.lt * self.muk * self.fn_at(seg, u))
                self.sliding, self.pending_error = False, 0.0
                continue
            if self.chainable(seg):            # the push at (seg, u) is established: the chain moves on
                seg, u = self.chain(seg, u, True)
                fresh = False
                self.pending_error = 0.0
                continue
            pos = self.slide_run(seg, u, fresh)
            fresh = False
            if pos is None:
                break
            self.pending_error = 0.0
            seg, u = pos
            if u >= 1.0 and seg < self.N - 1:
                seg, u = seg + 1, 0.0
        return self

    def finish(self):
        """NaN in the samples a failure left unreached; the static gauge α."""
        if self.reached < self.N - 1:
            self.R[self.reached + 1:] = self.Lo[self.reached + 1:] = np.nan
            self.G[self.reached + 1:] = np.nan
        return self

    def alpha(self):
        self.G[0] = self.surf.gauge(self.Lo[0])
        return self.G / (self.mus * self.fn)


def slide(stiffness, reference, f_n, mu, mu_k=None, m_max=None, model="ellipse", start=None, *,
          tol: float = 1e-8) -> SlideResult:
    """Quasistatic sliding of one contact driven through a stiffness (thesis ch. 5; SPEC §7).

    Parameters
    ----------
    stiffness : (k, k) symmetric positive definite K (k = 2: point finger (x, y); k = 3: soft finger
        (x, y, φ)), N/m, N/rad, N·m/rad.
    reference : (N, k) samples of the frame position r_e (m, rad), straight segments between samples; a
        repeated sample is a pause (a sliding contact sticks there unless f_n falls).
    f_n : normal force (N), a number or (N,) samples (linear between samples).
    mu, mu_k : static and kinetic Coulomb coefficients (mu_k ≤ mu; default mu_k = mu).
    m_max : soft finger: torsion limit under ``mu`` and f_n[0]; λ = m_max/(μ f_n) is held fixed (SPEC §6).
    model : soft finger surface: "ellipse" (eq. 4.3) or "linearized" (eq. 4.4). k = 2 always uses the
        Coulomb circle |ℓ| ≤ μ f_n.
    start : (k,) r at the first sample (default: reference[0], an unloaded spring).
    tol : relative tolerance of the numerical integration (where no closed form applies).

    Returns
    -------
    SlideResult

    Examples
    --------
    Ex. 5.3 with the path's vertices only (f_n = 2.5 N, k = 85 N/m, μ_s = 0.45, μ_k = 0.367):

    >>> tr = slide(85.0 * np.eye(2), [[0, 0.040], [0, 0], [0.05, 0]], 2.5, 0.45, mu_k=0.367)
    >>> [(e.index, e.kind) for e in tr.events]
    [(0, 'slip'), (1, 'stick'), (1, 'slip')]
    >>> np.round(1e3 * tr.events[0].r_e[1], 3), np.round(1e3 * tr.r[1, 1], 3), np.round(tr.event_load[2], 4)
    (np.float64(26.765), np.float64(10.794), array([ 0.651 , -0.9175]))
    """
    K, ref, fn, mus, muk, lam, surf, r0 = check_slide_inputs(stiffness, reference, f_n, mu, mu_k, m_max, model, start)
    tol = check_number(tol, "tol", positive=True, maximum=0.1)
    sim = _Slide(K, ref, fn, mus, muk, surf, r0, tol).run().finish()
    n_slip = sum(e.kind == "slip" for e in sim.events)
    msg = (f"{sim.N} samples, {len(sim.events)} events ({n_slip} slip, {len(sim.events) - n_slip} stick); "
           f"{sim.n_closed} sliding stretches in closed form, {sim.n_integrated} integrated")
    if sim.n_integrated:
        msg += f" (largest error estimate {np.nanmax(sim.E):.3g})"
    if sim.notes:
        msg += "; " + "; ".join(sim.notes)
    if sim.status == "failed":
        warnings.warn(f"slide: {msg}", GraspWarning, stacklevel=2)
    ev_load = np.array(sim.ev_load).reshape(-1, sim.k)
    return SlideResult(
        r=sim.R, load=sim.Lo, sliding=sim.S, events=sim.events, twist=sim.T, alpha=sim.alpha(), error=sim.E,
        analytic=sim.A, reference=ref, f_n=fn, event_tau=np.array(sim.ev_tau, dtype=float), event_load=ev_load,
        model=surf.name, mu=mus, mu_k=muk, lam=lam, status=sim.status, message=msg)
