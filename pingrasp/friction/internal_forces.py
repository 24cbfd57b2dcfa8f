"""Internal grasp forces that maximise the smallest load limit over a set of directions (beyond thesis §4.5).

The thesis's strategy 3 raises the worst finger's normal force and rebalances the others. Here the whole
redistribution is optimised: with f₀(c) = f₀ + N c (N an orthonormal basis of the internal forces, the null
space of the grasp map, so the resultant of f₀ is kept) and the contact force changes δf_j per unit load
along each direction d_j (eq. 4.5, independent of f₀ at fixed K_e), find

    maximise t   subject to   f₀,ᵢ(c) + t δf_ij ∈ Cᵢ  and  f₀,ᵢ(c) ∈ Cᵢ  for every contact i and direction j,
                              Σᵢ f_n,ᵢ(c) ≤ budget  (or every f_n,ᵢ ≤ budget),

Cᵢ being contact i's friction set {ν(ℓ) ≤ μ f_n} (a convex cone: the surfaces scale with f_n at fixed λ).
The problem is jointly linear in (c, t) over convex cones: a second-order cone program. It is solved as a
linear program (scipy's HiGHS) over *inscribed* polyhedral cones with ``facets`` facets around the tangential
circle (the ellipse: a hull of points on its boundary), so the LP's t is a guaranteed lower bound; the forces
found are then evaluated exactly (:func:`pingrasp.friction.limits.contact_limits`' closed forms). The gap to
the exact cones closes like 1 − cos(π/facets). K_e (and so K_J's dependence on the preload) is held fixed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.optimize

from ..io.arguments import check_choice, check_count, check_number
from .quality import MAX_FACETS
from ..errors import InvalidGraspError
from ..results import Result
from .limits import check_nonzero, limits_along
from .slip import check_loads, friction_parameters, grasp_setup
from .strategies import internal_force_basis, transmitted_selection

__all__ = ["InternalForces", "optimize_internal_forces", "inscribed_friction_facets"]


def inscribed_friction_facets(model: str, kind: str, planar: bool, mu: float, a: float, facets: int):
    """Rows (R, Q) with R f + Q r ≤ 0 an inner polyhedral approximation of {ν(ℓ) ≤ μ f_n} on f = (f_l, f_m, f_n,
    m_n) and auxiliary variables r (exact for planar and frictionless contacts).

    The ellipse ‖(f_t, a m_n)‖ ≤ μ f_n uses one auxiliary r ≥ ‖f_t‖ (an inscribed polygon) and an inscribed
    polygon of the half disk ‖(r, a m_n)‖ ≤ μ f_n, r ≥ 0; the other models need none (Q has no columns).
    """
    none = np.zeros((0,))
    if kind == "frictionless":
        return np.array([[0, 0, -1.0, 0]]), none.reshape(1, 0)
    if planar:
        return np.array([[1.0, 0, -mu, 0], [-1.0, 0, -mu, 0]]), none.reshape(2, 0)
    k = int(facets)
    phi = 2 * np.pi * np.arange(k) / k
    u = np.column_stack([np.cos(phi), np.sin(phi)])
    c = np.cos(np.pi / k)
    cone = np.column_stack([u, np.full(k, -mu * c), np.zeros(k)])      # u·f_t ≤ μ cos(π/k) f_n
    if a == 0 or model == "cone":
        return cone, none.reshape(k, 0)
    if model == "linearized":                                        # u·f_t + cos(π/k)(±a m − μ f_n) ≤ 0
        R = np.vstack([np.column_stack([u, np.full(k, -mu * c), np.full(k, s * a * c)]) for s in (1.0, -1.0)])
        return R, none.reshape(2 * k, 0)
    if model == "decoupled":
        R = np.vstack([cone, [[0, 0, -mu, a], [0, 0, -mu, -a]]])
        return R, none.reshape(k + 2, 0)
    if model == "ellipse":
        h = max(2, k // 2)
        psi = -np.pi / 2 + (np.arange(h) + 0.5) * np.pi / h             # facet normals of the half-disk polygon
        ch = np.cos(np.pi / (2 * h))
        R = np.vstack([np.column_stack([u, np.zeros((k, 2))]),                                    # u·f_t ≤ c r
                       np.column_stack([np.zeros((h, 2)), np.full(h, -mu * ch), a * np.sin(psi)]),  # (r, a m) polygon
                       np.zeros((1, 4))])                                                          # −r ≤ 0
        Q = np.r_[np.full(k, -c), np.cos(psi), [-1.0]][:, None]
        return R, Q
    raise InvalidGraspError(f"unknown friction model {model!r}")


@dataclasses.dataclass(frozen=True, eq=False)
class InternalForces(Result):
    """Result of :func:`optimize_internal_forces`.

    Attributes
    ----------
    status : "optimal" | "unbounded" | "infeasible"
        "unbounded": no direction limits the load once the internal forces are chosen (magnitude inf).
    message : str
    contacts : tuple of str
    forces : tuple of ndarray
        The new nominal forces per contact (transmitted components, P_i axes); same resultant as before.
    internal : ndarray (k,)
        Coefficients on ``basis`` (forces = old + basis @ internal, stacked).
    basis : ndarray (n, k)
    magnitude : float
        The smallest exact max_load over the directions with the new forces.
    magnitudes : ndarray (N,)
        Exact max_load per direction with the new forces; ``contact`` the limiting contact (−1: none).
    lp_magnitude : float
        The LP optimum over the inscribed cones (a lower bound of ``magnitude``).
    baseline_magnitude : float, baseline_magnitudes : ndarray (N,)
        The same with the grasp's own forces.
    budget : float
    facets : int
    """

    status: str
    message: str
    contacts: tuple
    forces: tuple
    internal: np.ndarray
    basis: np.ndarray
    magnitude: float
    magnitudes: np.ndarray
    contact: np.ndarray
    lp_magnitude: float
    baseline_magnitude: float
    baseline_magnitudes: np.ndarray
    budget: float
    facets: int

    def __post_init__(self) -> None:
        super().__post_init__()
        for a in self.forces:
            a.flags.writeable = False


def optimize_internal_forces(grasp, directions, model: str = "linearized", *, budget=None, budget_norm: str = "sum",
                             facets: int = 32, mu=None, m_max=None) -> InternalForces:
    """Internal forces (within the friction cones and a force budget) that maximise min_j max_load(d_j).

    Parameters
    ----------
    grasp : Grasp
    directions : (N, d) array_like
        Load directions to protect against (their scale sets the units of the magnitudes).
    model, mu, m_max
        As for :func:`~pingrasp.slip_analysis` (λ of each soft contact is kept at its nominal value).
    budget : float, optional
        Bound on the normal forces: their sum (``budget_norm="sum"``, default: the grasp's current sum) or each
        of them (``"max"``, default: the current largest).
    facets : int
        Facets of the inscribed polyhedral cones (≥ 4); the result converges as it grows.

    Examples
    --------
    Example 4.3 under forces in four x–y directions: its own forces are already the best for their total
    squeeze (the budget by default); allowing 3 N per finger, the optimum squeezes to 3 N:

    >>> import numpy as np, pingrasp as pg
    >>> from pingrasp.friction.examples import example_4_3
    >>> th = np.radians([0, 90, 180, 270]); D = np.zeros((4, 6)); D[:, 0], D[:, 1] = np.cos(th), np.sin(th)
    >>> r = pg.optimize_internal_forces(example_4_3(), D, mu=0.7, m_max=1.4 / 3)
    >>> r.status, round(r.baseline_magnitude, 4), round(r.magnitude, 4)
    ('optimal', 1.1429, 1.1429)
    >>> r = pg.optimize_internal_forces(example_4_3(), D, mu=0.7, m_max=1.4 / 3, budget=3.0, budget_norm="max")
    >>> round(r.magnitude, 4), [round(float(f[2]), 6) for f in r.forces]
    (3.1429, [3.0, 3.0])
    """
    setup = grasp_setup(grasp)
    D, single = check_loads(setup, directions, "directions")
    if single:
        D = D.reshape(1, -1)
    check_nonzero(D, "directions")
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    facets = check_count(facets, "facets", minimum=4, maximum=MAX_FACETS)
    budget_norm = check_choice(budget_norm, "budget_norm", ("sum", "max"))
    d = setup.d
    Sel = transmitted_selection(setup)                     # (n_c d, n)
    Nb = internal_force_basis(grasp)
    f0 = Sel.T @ setup.f0.reshape(-1)                      # stacked transmitted
    fn_rows = np.array([k for k in range(Sel.shape[1]) if np.argmax(Sel[:, k]) % d == setup.idx[2]])
    if budget is None:
        budget = float(f0[fn_rows].sum() if budget_norm == "sum" else f0[fn_rows].max())
    budget = check_number(budget, "budget", positive=True)
    t_base, _ = limits_along(setup, fr, D)
    base = t_base.min(axis=1)
    A, b, n_x = _lp_rows(setup, fr, Sel, Nb, f0, D, fn_rows, budget, budget_norm, facets)
    k = Nb.shape[1]
    finite = base[np.isfinite(base)]
    t_cap = 1e6 * max(1.0, float(finite.max()) if finite.size else 1.0)
    bounds = [(None, None)] * k + [(0.0, t_cap)] + [(None, None)] * (n_x - k - 1)
    cost = np.zeros(n_x)
    cost[k] = -1.0
    res = scipy.optimize.linprog(cost, A_ub=A, b_ub=b, bounds=bounds, method="highs")
    if res.status != 0:
        why = ("no internal forces within the budget keep every contact inside its friction cone (raise the budget)"
               if res.status == 2 else f"the LP solver failed: {res.message}")
        return _result(setup, "infeasible", why, Nb, np.zeros(k), f0, Sel, fr, D, np.nan, base, budget, facets)
    t = float(res.x[k])
    # tie-break among the LP optima: the least change of the internal forces (min Σ|c|, c = p − q)
    A2 = np.hstack([A[:, :k], -A[:, :k], A[:, k:]])
    row_t = np.zeros(A2.shape[1])
    row_t[2 * k] = -1.0
    A2 = np.vstack([A2, row_t])
    b2 = np.r_[b, -t * (1 - 1e-9)]
    cost2 = np.r_[np.ones(2 * k), np.zeros(n_x - k)]
    bounds2 = [(0, None)] * (2 * k) + bounds[k:]
    res2 = scipy.optimize.linprog(cost2, A_ub=A2, b_ub=b2, bounds=bounds2, method="highs")
    if res2.status == 0:
        res = res2
        res.x = np.r_[res2.x[:k] - res2.x[k:2 * k], res2.x[2 * k:]]
    c = res.x[:k]
    status = "unbounded" if t >= t_cap * (1 - 1e-9) else "optimal"
    msg = ("no direction limits the load with these internal forces" if status == "unbounded" else
           f"LP over inscribed cones with {facets} facets: t >= {t:.6g}")
    out = _result(setup, status, msg, Nb, c, f0, Sel, fr, D, t, base, budget, facets)
    if out.magnitude < out.baseline_magnitude and _within_budget(f0[fn_rows], budget, budget_norm):
        # the inscribed cones can rank the grasp's own forces below the LP's; the exact evaluation decides
        return _result(setup, status, msg + "; the grasp's own forces are better (exact evaluation) and are kept",
                       Nb, np.zeros(k), f0, Sel, fr, D, t, base, budget, facets)
    return out


def _within_budget(fn, budget, norm) -> bool:
    return bool((fn.sum() if norm == "sum" else fn.max()) <= budget * (1 + 1e-12))


def _lp_rows(setup, fr, Sel, Nb, f0, D, fn_rows, budget, budget_norm, facets):
    """A x ≤ b over x = (c, t, auxiliary r per contact and state), rows normalised."""
    n_c, d = len(setup.kinds), setup.d
    k = Nb.shape[1]
    nd = D.shape[0]
    dF = (D @ setup.T.reshape(n_c * d, d).T) @ Sel              # (N, n): δf per unit load, stacked
    blocks, rhs, n_aux = [], [], 0
    for i in range(n_c):
        R4, Q = inscribed_friction_facets(fr.model, setup.kinds[i], setup.planar, fr.mu[i], fr.a[i], facets)
        E = np.zeros((4, Sel.shape[1]))                          # (f_l, f_m, f_n, m_n) of contact i from stacked
        for comp, pos in enumerate(setup.idx):
            if pos is not None:
                col = np.nonzero(Sel[i * d + pos])[0]
                if col.size:
                    E[comp, col[0]] = 1.0
        R = R4 @ E
        RN, r0 = R @ Nb, -(R @ f0)
        q = Q.shape[1]
        for s_idx in range(nd + 1):                              # state 0: nominal forces; then each direction
            tcol = np.zeros((len(R), 1)) if s_idx == 0 else (R @ dF[s_idx - 1])[:, None]
            blocks.append((np.hstack([RN, tcol]), Q, n_aux))
            rhs.append(r0)
            n_aux += q
    n_x = k + 1 + n_aux
    rows = []
    for M, Q, off in blocks:
        full = np.zeros((M.shape[0], n_x))
        full[:, :k + 1] = M
        full[:, k + 1 + off:k + 1 + off + Q.shape[1]] = Q
        rows.append(full)
    if budget_norm == "sum":
        row = np.zeros((1, n_x))
        row[0, :k] = Nb[fn_rows].sum(axis=0)
        rows.append(row)
        rhs.append([budget - f0[fn_rows].sum()])
    else:
        row = np.zeros((len(fn_rows), n_x))
        row[:, :k] = Nb[fn_rows]
        rows.append(row)
        rhs.append(budget - f0[fn_rows])
    A = np.vstack(rows)
    b = np.concatenate([np.atleast_1d(x) for x in rhs])
    nrm = np.linalg.norm(A, axis=1)
    keep = nrm > 1e-14 * max(nrm.max(), 1e-300)
    if np.any(~keep & (b < 0)):
        A = np.vstack([A[keep], np.zeros((1, n_x))])             # an unsatisfiable constant row: infeasible
        b = np.r_[b[keep] / nrm[keep], -1.0]
        return A, b, n_x
    return A[keep] / nrm[keep, None], b[keep] / nrm[keep], n_x


def _result(setup, status, message, Nb, c, f0, Sel, fr, D, t_lp, base, budget, facets):
    f_new = f0 + Nb @ c
    new_full = (Sel @ f_new).reshape(setup.f0.shape)
    setup2 = setup.with_forces(new_full)
    t_new, _ = limits_along(setup2, fr, D)
    mags = t_new.min(axis=1)
    contact = np.where(np.isfinite(mags), np.argmin(t_new, axis=1), -1)
    splits = np.cumsum([len(r) for r in setup.rows])[:-1]
    forces = tuple(np.array(x) for x in np.split(f_new, splits))
    return InternalForces(status, message, setup.labels, forces, np.asarray(c, float), Nb, float(mags.min()), mags,
                          contact, float(t_lp), float(base.min()), base, float(budget), int(facets))
