"""Cutting-plane fallback of the least-dissipation engine (:mod:`pingrasp.sliding.multi_solver`).

Used when the Newton and active-set steps do not certify a solution (in practice: contacts sliding on an edge
of a polyhedral surface, located here and then solved exactly on that edge by the engine). A box-step
cutting-plane (Kelley) method on the convex dissipation D(t) = Σ h_i(ξ_i(t)): each cut ℓ·(u_i − A_i t) ≤ s_i
uses a load ℓ sampled on surface i, so the LP's model is a lower bound of D and its dual weights give loads
inside the surfaces in exact equilibrium (scipy.optimize.linprog, HiGHS).

Examples
--------
The fallback is used by :func:`pingrasp.planar_sliding` only when its certificates fail; its answers carry
``method == "cutting-plane"``:

>>> import pingrasp as pg
>>> lin = pg.limit_surface("linearized", 0.5, 1.0, m_max=0.004)
>>> w = pg.planar_sliding([[0.0, 0.03], [0.0, -0.03]], [[0.01, 0.002, 0.1], [-0.01, 0.0, 0.0]], [lin, lin])
>>> w.status in ("optimal", "inaccurate") and abs(w.equilibrium_residual) < 1e-6
True
"""

from __future__ import annotations

import numpy as np

__all__ = ["cutting_plane"]

_ZERO = 1e-13          # as in multi_solver: slip below which a contact is sticking (no load call)


def cutting_plane(prob, t0: np.ndarray, max_iter: int = 150):
    """Box-step cutting-plane method on D with LP duals as loads (exact equilibrium inside the surfaces).

    Each contact's cuts ℓ·(u_i − A_i t) ≤ s_i use loads sampled on its surface: a grid of directions, the
    loads just around t0 (both sides of any kink there) and the load at every iterate. The LP's dual weights
    give loads in the convex hull of the samples (inside the surface) in exact equilibrium."""
    from scipy.optimize import linprog

    n = prob.n
    g = np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1])).reshape(3, -1).T
    dirs = g[np.any(g != 0, axis=1)]
    lin = np.any(dirs[:, :2] != 0, axis=1)
    cuts = [[f(dirs if prob.full[i] else dirs[lin])] for i, f in enumerate(prob.loads)]
    for delta in (1e-2, 1e-4, 1e-6):
        around = prob.slips(t0 + delta * np.vstack([dirs, np.zeros((1, 3))]))
        la = prob.contact_loads(around)
        mov = prob.moving(around) > _ZERO
        for i in range(n):
            cuts[i].append(la[mov[:, i], i])
    centre, Dc = t0.copy(), float(prob.dissipation(t0))
    radius, best = 1e-2, None
    opts = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}
    for it in range(max_iter):
        L = [np.vstack(c) for c in cuts]
        m = np.array([len(x) for x in L])
        A_ub = np.zeros((m.sum(), 3 + n))
        b_ub = np.zeros(m.sum())
        start = np.concatenate([[0], np.cumsum(m)])
        for i in range(n):
            sl = slice(start[i], start[i + 1])
            A_ub[sl, :3] = -L[i] @ prob.A[i]
            A_ub[sl, 3 + i] = -1.0
            b_ub[sl] = -L[i] @ prob.u[i]
        bounds = [(c - radius, c + radius) for c in centre] + [(0, None)] * n
        eq = {} if prob.w is None else {"A_eq": np.concatenate([prob.w, np.zeros(n)])[None], "b_eq": [1.0]}
        res = linprog(np.concatenate([np.zeros(3), np.ones(n)]), A_ub=A_ub, b_ub=b_ub, bounds=bounds,
                      method="highs", options=opts, **eq)
        if res.status != 0:
            break
        t, model = res.x[:3], res.fun
        box_active = np.any(np.abs(t - centre) >= radius * (1 - 1e-9))
        Dt = float(prob.dissipation(t))
        lam = -res.ineqlin.marginals
        loads = np.array([lam[start[i]:start[i + 1]] @ L[i] for i in range(n)])
        force = float(res.eqlin.marginals[0]) if prob.w is not None else 0.0
        if not box_active:
            best = (t, loads, force, it + 1)
            if min(Dt, Dc) - model <= 1e-10 * max(1.0, abs(Dc)):
                break
        xi = prob.slips(t)
        lt = prob.contact_loads(xi)
        for i in np.flatnonzero(prob.moving(xi) > _ZERO):
            cuts[i].append(lt[i][None])
        if Dt < Dc - 0.1 * (Dc - model):
            centre, Dc = t, Dt
            if box_active:
                radius *= 4.0
        elif box_active:
            radius *= 0.5
    return best
