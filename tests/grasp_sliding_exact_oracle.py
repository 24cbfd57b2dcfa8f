"""An independent implicit return mapping of a grasp's sliding under the exact stiffness model, for tests of
``pg.grasp_sliding(..., stiffness="exact")``.

Written from the model's equations (docs/grasp-sliding.md), with the grasp's stiffness data from
``pg.stiffness_terms`` (B, C̃, D, G, W_θx, W_xx; with ``second_order=False`` or ``drop_G`` a deliberately wrong
model, to show the tests can fail), and no code of ``pingrasp.sliding`` (no Schur complements, no rates, no
complementarity problem, no integrator). A state is the stationary point of the quadratic Lagrangian

    L = ½θᵀ(K_θ + G)θ − θᵀK_θθ_r + θᵀW_θx x + ½xᵀW_xx x + λᵀ(Bθ − D x − σ) − ½λᵀC̃λ − f_bᵀx

in (θ, λ) and in the free object components of x, the held ones prescribed: one linear system

    [[K_θ + G, Bᵀ,  W_θx],    [θ]   [K_θ θ_r]
     [B,       −C̃,  −D  ],  · [λ] = [σ      ]        (the held rows of x replaced by x_h = motion)
     [W_θxᵀ,   −Dᵀ, W_xx]]    [x]   [f_b    ]

solved as written (one dense factorisation of the whole matrix; the held components' reaction is the last block
row evaluated at the solution). Contact wrenches F_i = f₀,i + E_i λ (E = Hᵀ per contact, contact coordinates).

Friction (SPEC §6, ellipse): the friction load ℓ_i = (f_l, f_m, m_n) of F_i must satisfy
Φ_i = √(f_l² + f_m² + (a_i m_n)²) − μ_i f_n ≤ 0, a_i = μ_i f_n⁰/m_max,i (point contacts: the cone, m_n absent).
Sliding is a backward-Euler (implicit) step of the normality rule on small load increments: from slips σ_k to the
inputs at t_{k+1}, find the slips σ_{k+1} and multipliers s_i ≥ 0 of the sliding set A such that

    σ_{k+1} − σ_k = Σ_{i∈A} s_i E_iᵀ ∇_ℓΦ_i(F_{k+1})     (slip increment along the outward normal, at the END)
    Φ_i(F_{k+1}) = 0  (i ∈ A),    Φ_j(F_{k+1}) ≤ 0  (j ∉ A)                (complementarity)

a square system in the active contacts' friction slip increments and s (4 unknowns per soft contact, 3 per point
contact), solved by MINPACK (``scipy.optimize.root``). The active set starts from the contacts outside at the
trial state (σ_k at the new inputs), drops those with s < 0, adds those pushed outside; if that cycles, every
set is tried, fewest contacts first. First-order accurate in the step.

Events: a contact's slip onset is the first step where it joins the active set; its τ is the root t, inside
that step, of Φ_i at the end of the implicit step from the step's start to t with the previous step's sliding
set (i not sliding yet), found by brentq, and the step is split there. (Not Φ_i along the step with the step's
own increment of the other slips: once i slides those may slide with it far more than before, and that root
then falls at the start of the step, whatever h.) A stop is the first step where a sliding contact leaves the
set; its τ is where the slip rate of its last two sliding steps extrapolates linearly to zero (clipped to the
step). Both first-order in the step.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, root

import pingrasp as pg

__all__ = ["ExactOracle", "OracleRun", "richardson"]

_FRICTION_ROWS = {"point": [0, 1], "soft": [0, 1, 5], "complete": [0, 1, 5]}   # (f_l, f_m[, m_n]) in [f; m]


@dataclass
class OracleRun:
    """The reference at the input samples: ``load`` (N, 6) f_b (the reaction in held components), ``dx_b`` (N, 6),
    ``forces`` (N, n_c, 6), ``slip`` (N, n_c, 6) (contact coordinates), ``events`` [(tau, kind, contact)]."""

    load: np.ndarray
    dx_b: np.ndarray
    forces: np.ndarray
    slip: np.ndarray
    theta: np.ndarray
    events: list


def richardson(coarse, fine):
    """The first-order Richardson extrapolation 2·fine − coarse of two arrays (or event τ lists)."""
    return 2 * np.asarray(fine, float) - np.asarray(coarse, float)


class _Track:
    """The sliding set of the last accepted step, the slip rates of each sliding stretch, the events so far."""

    def __init__(self):
        self.active, self.rates, self.events = (), {}, []


class ExactOracle:
    """The linear model of the module docstring for one grasp and held mask (spatial grasps, ellipse surface).
    ``frozen_onsets=True`` brings back the first onset estimate (``_onset_frozen``), to show that it leaks."""

    def __init__(self, grasp, mu, m_max, held=None, *, second_order=True, drop_G=False, frozen_onsets=False):
        if grasp.planar:
            raise ValueError("the oracle covers spatial grasps")
        terms = pg.stiffness_terms(grasp, second_order=second_order)
        cm = grasp.contact_matrices
        K_t = np.asarray(grasp.joint_stiffness, float)
        B, C, D = np.asarray(terms.B), np.asarray(terms.C), np.asarray(terms.D)
        G = np.zeros_like(K_t) if drop_G else np.asarray(terms.G)
        W_tx, W_xx = np.asarray(terms.W_tx), np.asarray(terms.W_xx)
        m, n = B.shape[1], B.shape[0]
        self.m, self.n = m, n
        self.held = np.zeros(6, bool) if held is None else np.asarray(held, bool)
        # the full stationarity system (θ, λ, x), rows of the held x replaced by x = x_h
        M = np.block([[K_t + G, B.T, W_tx], [B, -C, -D], [W_tx.T, -D.T, W_xx]])
        self.balance = M[m + n:].copy()                    # ∂L/∂x + f_b = 0 rows: f_b = this · [θ; λ; x]
        for k in np.flatnonzero(self.held):
            M[m + n + k] = 0.0
            M[m + n + k, m + n + k] = 1.0
        self.Minv = np.linalg.inv(M)
        self.K_t = K_t
        kinds = [c.kind for c in grasp.contacts]
        self.kinds = kinds
        self.E = np.asarray(cm.H).T.reshape(len(kinds), 6, n)               # λ -> [f; m] of each contact in P_i
        self.f0 = np.array([c.wrench for c in grasp.contacts], float)
        nc = len(kinds)
        mu = np.broadcast_to(np.asarray(mu, float), (nc,))
        mm = np.broadcast_to(np.asarray(m_max if m_max is not None else 1.0, float), (nc,))
        self.mu = mu
        self.a = np.where([k == "point" for k in kinds], 0.0, mu * self.f0[:, 2] / mm)
        self.friction = [i for i, k in enumerate(kinds) if k in _FRICTION_ROWS]
        # each friction contact's slip directions in σ: the transmitted rows of its friction components
        self.slip_rows = {i: self.E[i][_FRICTION_ROWS[kinds[i]]] for i in self.friction}      # (k_i, n)
        self.scale = float(np.max(mu * self.f0[:, 2]))
        self.frozen_onsets = frozen_onsets

    # ---- the model -----------------------------------------------------------------------------------------

    def state(self, sigma, load, refs, motion):
        """(θ, λ, x, f_b, F) at slips σ and inputs (f_b on the free components, θ_r, x on the held ones)."""
        rhs = np.concatenate([self.K_t @ refs, sigma, np.where(self.held, motion, load)])
        z = self.Minv @ rhs
        th, lam, x = z[:self.m], z[self.m:self.m + self.n], z[self.m + self.n:]
        fb = self.balance @ z
        return th, lam, x, fb, self.f0 + self.E @ lam

    def phi(self, F, i):
        """Φ_i (ellipse; cone for point contacts) and its gradient in the friction load ℓ_i."""
        f = F[i]
        mn = f[5] if self.kinds[i] != "point" else 0.0
        g = np.sqrt(f[0] ** 2 + f[1] ** 2 + (self.a[i] * mn) ** 2)
        grad = np.array([f[0], f[1], self.a[i] ** 2 * mn]) / max(g, 1e-300)
        return g - self.mu[i] * f[2], grad[:len(_FRICTION_ROWS[self.kinds[i]])]

    def outside(self, F, among):
        return [i for i in among if self.phi(F, i)[0] > 1e-12 * self.scale]

    # ---- one implicit step ---------------------------------------------------------------------------------

    def slipped(self, sigma, contacts, cuts, z):
        """σ with contact contacts[k]'s slip increment z[cuts[k]:cuts[k+1]] (its friction rows) added."""
        new = sigma.copy()
        for i, a, b in zip(contacts, cuts[:-1], cuts[1:]):
            new = new + self.slip_rows[i].T @ z[a:b]
        return new

    def solve_active(self, sigma, inp, active):
        """(σ′, s) with the contacts ``active`` sliding to the end of the step, or None (no solution found)."""
        sizes = [len(_FRICTION_ROWS[self.kinds[i]]) for i in active]
        cuts = np.cumsum([0] + sizes)

        def slips(z):
            return self.slipped(sigma, active, cuts, z)

        def residual(z):
            F = self.state(slips(z), *inp)[4]
            s = z[cuts[-1]:]
            out = []
            for k, (i, a, b) in enumerate(zip(active, cuts[:-1], cuts[1:])):
                ph, grad = self.phi(F, i)
                out += [z[a:b] - s[k] * grad, [ph / self.mu[i]]]
            return np.concatenate(out)

        sol = root(residual, np.zeros(cuts[-1] + len(active)), method="hybr", options={"xtol": 1e-15})
        # residuals: Φ/μ (N) to 1e-9 of the force scale (far below the tests' tolerances, and within MINPACK's
        # reach on stiff contacts: a slip of 1e-15 m changes a force by 1e-11 N), the flow rule to 1e-10 relative
        res = residual(sol.x)
        ends = cuts[1:] + np.arange(1, len(active) + 1)            # the Φ rows, after each contact's flow rows
        on = np.abs(res[ends - 1]).max()
        flow = np.abs(np.delete(res, ends - 1)).max()
        if not np.all(np.isfinite(sol.x)) or on > 1e-9 * self.scale or flow > 1e-10 * max(
                np.abs(sol.x[:cuts[-1]]).max(), 1e-12):
            return None
        return slips(sol.x), sol.x[cuts[-1]:]

    def consistent(self, got, inp, active):
        if got is None:
            return False
        s = got[1]
        if (s < -1e-10 * max(np.abs(s).max(), 1e-300)).any():
            return False
        return not self.others_outside(self.state(got[0], *inp)[4], active)

    def others_outside(self, F, active):
        """The friction contacts not in ``active`` that F puts outside their surfaces."""
        return self.outside(F, [i for i in self.friction if i not in active])

    def step(self, sigma, inp):
        """(σ′, active set) at the end of one implicit step to ``inp``, or None (no consistent set)."""
        got = self.active_set_search(sigma, inp, self.friction, self.outside,
                                     lambda s, i, key: self.solve_active(s, i, list(key)))
        return None if got is None else got[:2]

    def active_set_search(self, sigma, inp, candidates, outside, solve):
        """(σ′, active set, multipliers s) of one implicit step to ``inp`` over ``candidates`` (contacts here, faces
        in the linearized oracle), or None: first the set the step's trial puts outside, pruned of negative
        multipliers and grown by what each solve puts outside (``outside(F, indices)``); then every set in turn.
        ``solve(σ, inp, sorted tuple)`` gives (σ′, s) or None; :meth:`consistent` decides."""
        out = outside(self.state(sigma, *inp)[4], candidates)
        if not out:
            return sigma, (), np.zeros(0)
        tried = {}

        def attempt(active):
            key = tuple(sorted(active))
            if key not in tried:
                got = solve(sigma, inp, key)
                tried[key] = got, self.consistent(got, inp, key)
            return tried[key]

        active = list(out)
        while active and tuple(sorted(active)) not in tried:
            got, ok = attempt(active)
            if ok:
                return got[0], tuple(sorted(active)), got[1]
            if got is None:
                break
            F = self.state(got[0], *inp)[4]
            keep = [i for i, si in zip(sorted(active), got[1]) if si >= -1e-10 * max(np.abs(got[1]).max(), 1e-300)]
            active = keep + outside(F, [i for i in candidates if i not in active])
        rest = [i for i in candidates if i not in out]
        for k in range(1, len(candidates) + 1):
            for active in itertools.combinations(out + rest, k):
                got, ok = attempt(active)
                if ok:
                    return got[0], tuple(sorted(active)), got[1]
        return None

    # ---- a run ---------------------------------------------------------------------------------------------

    def run(self, nsub, *, load=None, refs=None, motion=None):
        """The reference along the samples with ``nsub`` implicit steps per segment (see :class:`OracleRun`)."""
        given = [a for a in (load, refs, motion) if a is not None]
        N = len(given[0])
        load = np.zeros((N, 6)) if load is None else np.asarray(load, float)
        refs = np.zeros((N, self.m)) if refs is None else np.asarray(refs, float)
        motion = np.zeros((N, 6)) if motion is None else np.asarray(motion, float)

        def inputs(t):
            k = min(int(np.floor(t)), N - 2)
            u = t - k
            return tuple(A[k] + u * (A[k + 1] - A[k]) for A in (load, refs, motion))

        sigma = np.zeros(self.n)
        rows, sigmas = [self.state(sigma, *inputs(0.0))], [sigma]
        track = _Track()
        h = 1.0 / nsub
        for k in range(N - 1):
            for j in range(nsub):
                sigma = self._advance(sigma, k + j * h, k + (j + 1) * h, inputs, track, 0)
            rows.append(self.state(sigma, *inputs(float(k + 1))))
            sigmas.append(sigma)
        return OracleRun(load=np.array([r[3] for r in rows]), dx_b=np.array([r[2] for r in rows]),
                         forces=np.array([r[4] for r in rows]), slip=np.einsum("idn,kn->kid", self.E, sigmas),
                         theta=np.array([r[0] for r in rows]), events=sorted(track.events))

    def _advance(self, sigma, t0, t1, inputs, track, depth):
        """σ at t1 from σ at t0: one implicit step, split at a slip onset or stop estimated inside it (so that the
        steps meet the events and the error stays a smooth function of the step), halved where no active set is
        consistent (a long step across an onset: the surface's dependence on f_n makes the flow non-associative)."""
        got = self.step(sigma, inputs(t1))
        if got is None:
            if depth == 12:
                raise AssertionError(f"the return mapping found no consistent active set near tau = {t1}")
            mid = 0.5 * (t0 + t1)
            return self._advance(self._advance(sigma, t0, mid, inputs, track, depth + 1), mid, t1, inputs, track,
                                 depth + 1)
        new, active = got
        starts = {i: self._onset(sigma, new, i, inputs, t0, t1, track.active) for i in active if i not in track.active}
        stops = {i: self._stop(track.rates[i], t0, t1) for i in track.active if i not in active}
        for i, t in stops.items():        # an abrupt stop (the inputs turn at a sample): still stuck before t
            if t > t0 and i not in (self.step(sigma, inputs(t)) or (None, ()))[1]:
                stops[i] = t0
        split = min(list(starts.values()) + list(stops.values()) + [t1])
        if split - t0 > 1e-3 * (t1 - t0) and t1 - split > 1e-3 * (t1 - t0) and depth < 12:
            mid = self._advance(sigma, t0, split, inputs, track, depth + 1)
            return self._advance(mid, split, t1, inputs, track, depth + 1)
        for i, t in starts.items():
            track.events.append((t, "slip", i))
            track.rates[i] = []
        for i, t in stops.items():
            track.events.append((t, "stick", i))
            del track.rates[i]
        for i in active:
            track.rates[i].append((t1, np.linalg.norm(self.slip_rows[i] @ (new - sigma)) / (t1 - t0)))
        track.active = active
        return new

    def _onset(self, sigma, new, i, inputs, t0, t1, before):
        """τ where contact i reaches its surface inside the step: the root in t of Φ_i at the end of the implicit
        step from t0 to t with the sliding set ``before`` of the previous step (i not in it), i.e. the step that
        ends on i's surface. (The step's own increment of the other slips is no predictor: once i slides they
        may slide with it, 4000 times further on seed 7 of the matrix case, and Φ_i with only σ_i frozen then
        crosses 0 right after t0, so the onset fell on the start of its step at every h.)"""
        if self.frozen_onsets:
            return self._onset_frozen(sigma, new, i, inputs, t0, t1)
        before = [j for j in before if j != i]

        def f(t):
            got = self.solve_active(sigma, inputs(t), before) if before else (sigma,)
            if got is None:
                raise ArithmeticError
            return self.phi(self.state(got[0], *inputs(t))[4], i)[0]
        # the previous set has no step to some t: the old estimate
        return step_end_root(f, t0, t1, lambda: self._onset_frozen(sigma, new, i, inputs, t0, t1))

    def _onset_frozen(self, sigma, new, i, inputs, t0, t1):
        """The first estimate (``frozen_onsets=True``): Φ_i's root along the step with the other slips and the
        inputs linear in it and σ_i frozen."""
        frozen = self._without(new - sigma, i)

        def f(t):
            u = (t - t0) / (t1 - t0)
            return self.phi(self.state(sigma + u * frozen, *inputs(t))[4], i)[0]
        a, b = f(t0), f(t1)
        return brentq(f, t0, t1, xtol=1e-14) if a < 0 < b else (t0 if a >= 0 else t1)

    def _without(self, dsig, i):
        """The slip increment with contact i's own friction rows zeroed."""
        out = dsig.copy()
        out[np.flatnonzero(np.abs(self.slip_rows[i]).sum(axis=0))] = 0.0
        return out

    @staticmethod
    def _stop(rates, t0, t1):
        """τ where the slip rate's linear extrapolation from the last two sliding steps reaches 0 (in [t0, t1])."""
        if len(rates) < 2:
            return t0
        (ta, ra), (tb, rb) = rates[-2], rates[-1]
        if rb >= ra:
            return t0
        return float(np.clip(tb + rb * (tb - ta) / (ra - rb), t0, t1))


def step_end_root(f, t0: float, t1: float, on_failure):
    """The root in (t0, t1) of f(t), a surface function at the end of an implicit step from t0 to t: brentq when
    f changes sign, t0 when the face is already on or past its surface at t0, t1 when it never reaches it;
    ``on_failure()`` when a step to some t has no solution (f raises ArithmeticError)."""
    try:
        a, b = f(t0), f(t1)
        if a < 0 < b:
            return brentq(f, t0, t1, xtol=1e-14)
    except ArithmeticError:
        return on_failure()
    return t0 if a >= 0 else t1
