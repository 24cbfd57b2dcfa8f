"""An independent small-step return-mapping simulation of a grasp's sliding, for tests of ``pg.grasp_sliding``.

Written only from the grasp's public first-order matrices (B, C_θ, D, C̃, H and the preloads), not from the
stiffness problem, the complementarity problem or the integrator of ``pingrasp.sliding``:

    λ = K_c (B θ_r − D x − σ),   K_c = (B C_θ Bᵀ + C̃)⁻¹          (eq. 4.5 with slips; thesis eq. 4.14's K_p)
    Dᵀλ = −f_b on the free object components, x = motion on the held ones    (the object's balance)

and each contact's load f₀ + Hᵀλ on or inside its friction surface scaled by its current normal force (the
ellipse √(f_l² + f_m² + (m_n/λ_i)²) ≤ μ f_n, points the cone). A step is backward Euler (the return mapping of
plasticity): the slip increment is along the surface's normal at the end of the step, σ′ − σ = Σ s_i ∇Φ_i(F′),
s_i ≥ 0, Φ_i(F′) = 0 on the active contacts; one square system (σ′, s) solved by MINPACK, the active set
adjusted until no s is negative and no other contact is outside. First-order accurate in the step.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.optimize import root

__all__ = ["return_mapping"]


def return_mapping(g, free, mu, lam, nsub, *, loads=None, refs=None, motion=None):
    """dx_b (N, 6) and contact wrenches (N, n_c, 6) at the samples, ``nsub`` backward-Euler steps per segment.

    ``free``: the object components that carry ``loads`` (the others follow ``motion``); ``mu``, ``lam``: per
    contact (λ_i = m_max/(μ f_n⁰), any positive value for point contacts)."""
    cm = g.contact_matrices
    B, D, C = g.transmitted_jacobian, cm.D, cm.C
    Kc = np.linalg.inv(B @ g.joint_compliance @ B.T + C)
    E = cm.H.T.reshape(len(g.contacts), 6, -1)                     # λ -> contact wrench [f; m] in P_i
    f0 = np.array([c.wrench for c in g.contacts])
    soft = [c.kind == "soft" for c in g.contacts]
    free = np.asarray(free, dtype=bool)
    n_s = max(len(a) for a in (loads, refs, motion) if a is not None)
    loads = np.zeros((n_s, 6)) if loads is None else np.asarray(loads, float)
    refs = np.zeros((n_s, B.shape[1])) if refs is None else np.asarray(refs, float)
    motion = np.zeros((n_s, 6)) if motion is None else np.asarray(motion, float)
    Df, Dh = D[:, free], D[:, ~free]
    Kff = Df.T @ Kc @ Df
    R = np.linalg.solve(Kff, Df.T @ Kc) if free.any() else np.zeros((0, len(Kc)))     # x_free per λ-space input
    Kff_inv = np.linalg.inv(Kff) if free.any() else np.zeros((0, 0))
    EKc = np.einsum("idn,nk->idk", E, Kc)

    def state(sig, fb, th_r, xh):
        x = np.where(free, 0.0, xh)
        u = B @ th_r - Dh @ x[~free] - sig
        x[free] = R @ u + Kff_inv @ fb[free]
        return x, f0 + EKc @ (u - Df @ x[free])

    def face(F, i):                                   # Φ_i and its flow direction in σ (normality)
        f = F[i]
        mn = f[5] if soft[i] else 0.0
        gauge = np.sqrt(f[0] ** 2 + f[1] ** 2 + (mn / lam[i]) ** 2)
        return gauge - mu[i] * f[2], E[i].T @ (np.array([f[0], f[1], 0, 0, 0, mn / lam[i] ** 2]) / gauge)

    def outside(F, among):
        return [i for i in among if face(F, i)[0] > 1e-12 * mu[i] * f0[i, 2]]

    fscale = float(np.max(np.asarray(mu) * f0[:, 2]))

    def solve(sig, inp, active):
        """(σ′, s) with the contacts ``active`` sliding to the end of the step, or None (MINPACK failed)."""
        def res(z):
            new, s_ = z[:-len(active)], z[-len(active):]
            F = state(new, *inp)[1]
            flows = [face(F, i) for i in active]
            return np.concatenate([new - sig - sum(si * fl[1] for si, fl in zip(s_, flows)), [fl[0] for fl in flows]])
        sol = root(res, np.concatenate([sig, np.zeros(len(active))]), method="hybr", options={"xtol": 1e-14})
        if np.abs(sol.fun).max() > 1e-9 * fscale:
            return None
        return sol.x[:-len(active)], sol.x[-len(active):]

    def consistent(got, inp, active):
        return got is not None and not (got[1] < -1e-9 * np.abs(got[1]).max()).any() and not outside(
            state(got[0], *inp)[1], [i for i in range(len(soft)) if i not in active])

    def step(sig, inp):
        """The slips at the end of one backward-Euler step to the inputs ``inp``, or None (no consistent set).
        The active set: from the contacts outside at the trial state, dropping those with s < 0 and adding
        those pushed outside; if that cycles, every set, fewest contacts first."""
        out = outside(state(sig, *inp)[1], range(len(soft)))
        active, seen = out, set()
        while active and tuple(active) not in seen:
            seen.add(tuple(active))
            got = solve(sig, inp, active)
            if got is None:
                break
            if consistent(got, inp, active):
                return got[0]
            active = [i for i, si in zip(active, got[1]) if si > -1e-9 * np.abs(got[1]).max()] + outside(
                state(got[0], *inp)[1], [i for i in range(len(soft)) if i not in active])
        if not out:
            return sig
        for n in range(1, len(soft) + 1):
            for active in itertools.combinations(out + [i for i in range(len(soft)) if i not in out], n):
                got = solve(sig, inp, list(active))
                if consistent(got, inp, active):
                    return got[0]
        return None

    def advance(sig, a, b, depth=0):
        """From inputs a to b in one step, halving it where a contact starts sliding inside a long step and
        the step's complementarity problem has no consistent active set (the friction cone's dependence on
        the normal force makes it non-associative)."""
        new = step(sig, b)
        if new is not None:
            return new
        if depth == 10:
            raise AssertionError("the return mapping found no consistent active set in a step of 1/1024")
        mid = [0.5 * (x + y) for x, y in zip(a, b)]
        return advance(advance(sig, a, mid, depth + 1), mid, b, depth + 1)

    sig = np.zeros(B.shape[0])
    path = [state(sig, loads[0], refs[0], motion[0])]
    for k in range(n_s - 1):
        inputs = [[x[k] + j / nsub * (x[k + 1] - x[k]) for x in (loads, refs, motion)] for j in range(nsub + 1)]
        for a, b in zip(inputs[:-1], inputs[1:]):
            sig = advance(sig, a, b)
        path.append(state(sig, loads[k + 1], refs[k + 1], motion[k + 1]))
    return np.array([p[0] for p in path]), np.array([p[1] for p in path])
