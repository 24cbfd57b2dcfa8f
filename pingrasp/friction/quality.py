"""Grasp quality metrics (beyond the thesis): Ferrari–Canny ε, grasp wrench space volume, σ_min, isotropy.

Each contact i contributes the wrenches G_i f of its unit-normal-force friction set
W_i = {f : ν(ℓ) ≤ μ f_n, 0 ≤ f_n ≤ 1} (cone, soft-finger surfaces at the contact's λ; frictionless: f_n only),
G_i = S ^P_BJᵢᵀ Hᵢᵀ mapping its transmitted components to the object wrench in B about B's origin, with torques
divided by a length ρ (S = diag(1, 1, 1, 1/ρ, 1/ρ, 1/ρ); default ρ: the largest contact distance from B's origin)
so that forces and torques compare. The grasp wrench space (GWS) is

* L1 (Σ f_n ≤ 1): conv(∪ᵢ G_i W_i), support function h(u) = maxᵢ hᵢ(u);
* L∞ (each f_n ≤ 1): the Minkowski sum ⊕ᵢ G_i W_i, h(u) = Σᵢ hᵢ(u),

with the closed-form contact support functions hᵢ(u) = max(0, v_n + μ ν*(v_ℓ)), v = G_iᵀ u, ν* the dual of the
model's friction-load norm (:func:`pingrasp.friction.norms.dual_friction_norm`). The Ferrari–Canny metric
ε = min over unit u of h(u) is the radius of the largest ball about the origin inside the GWS (0: not
force-closure). It is computed for the exact cones and surfaces: a polyhedral *inner* approximation
(``facets`` points around each tangential circle, vertices on the exact surface) gives a lower bound and
start directions, and local minimisations of the exact h on the sphere (SLSQP, smooth epigraph form) give the
value; ``epsilon_bounds`` reports (inner-polytope value, exact value found). The GWS volume is that of the
polyhedral approximation (it converges from below as ``facets`` grows).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import scipy.optimize
import scipy.spatial

from ..io.arguments import check_count, check_flag, check_number
from ..errors import InvalidGraspError
from ..results import Result
from .norms import MODELS
from .slip import friction_parameters, grasp_setup
from .strategies import transmitted_selection

__all__ = ["GraspQuality", "grasp_quality", "contact_wrench_sets", "MAX_FACETS"]

#: Most facets per friction surface (a 6-D hull has of the order of (contacts × facets)³ facets).
MAX_FACETS = 256


def _torque_scale(setup, torque_scale):
    if torque_scale is not None:
        return check_number(torque_scale, "torque_scale (a length)", positive=True)
    J = setup.J
    if setup.planar:
        A = J[:, :2, :2]
        r = np.einsum("iba,ib->ia", np.linalg.inv(A), J[:, :2, 2])       # (l, n)·(−r_y, r_x) = J[:2, 2]
        dist = np.linalg.norm(r, axis=1)
    else:
        Rt = np.einsum("iba,ibc->iac", J[:, :3, :3], J[:, :3, 3:])        # A (AᵀRᵀ) = Rᵀ = −skew(r)
        dist = np.linalg.norm(np.stack([Rt[:, 1, 2], Rt[:, 2, 0], Rt[:, 0, 1]], axis=1), axis=1)
    rho = float(dist.max())
    return rho if rho > 0 else 1.0


def _contact_maps_scaled(setup, rho):
    """Per contact: (d, 4) map of (f_l, f_m, f_n, m_n) to the scaled object wrench (absent components: zero)."""
    d = setup.d
    S = np.ones(d)
    S[(2 if setup.planar else 3):] = 1.0 / rho
    out = []
    for i in range(len(setup.kinds)):
        Gi = np.zeros((d, 4))
        for c, pos in enumerate(setup.idx):
            if pos is not None:
                Gi[:, c] = S * setup.J[i][pos, :]          # ^P_BJᵀ column of that contact component
        out.append(Gi)
    return np.array(out)


def _friction_points(model, kind, planar, mu, a, facets):
    """Vertices (r × 4) on (f_l, f_m, f_n, m_n), f_n = 1, of an inner polytope of the unit-normal-force section."""
    if kind == "frictionless":
        return np.array([[0, 0, 1.0, 0]])
    if planar:
        return np.array([[mu, 0, 1.0, 0], [-mu, 0, 1.0, 0]])
    k = int(facets)
    phi = 2 * np.pi * np.arange(k) / k
    ring = np.column_stack([mu * np.cos(phi), mu * np.sin(phi), np.ones(k), np.zeros(k)])
    if a == 0 or model == "cone":
        return ring
    m = mu / a                                          # torsion limit at f_n = 1: λ μ
    if model == "linearized":
        return np.vstack([ring, [[0, 0, 1.0, m], [0, 0, 1.0, -m]]])
    if model == "decoupled":
        return np.vstack([ring + [0, 0, 0, m], ring - [0, 0, 0, m]])
    if model == "ellipse":
        levels = max(2, k // 2)
        el = np.linspace(-np.pi / 2, np.pi / 2, levels + 1)[1:-1]
        pts = [np.array([[0, 0, 1.0, m], [0, 0, 1.0, -m]])]
        for e in el:
            pts.append(np.column_stack([mu * np.cos(e) * np.cos(phi), mu * np.cos(e) * np.sin(phi), np.ones(k),
                                        np.full(k, m * np.sin(e))]))
        return np.vstack(pts)
    raise InvalidGraspError(f"unknown friction model {model!r}")


def contact_wrench_sets(grasp, model: str = "ellipse", facets: int = 16, torque_scale=None, *, mu=None,
                        m_max=None) -> list[np.ndarray]:
    """Per contact, the scaled object wrenches (r × d) of the vertices of its inner polyhedral friction set at unit
    normal force (the primitive wrenches of the GWS)."""
    setup = grasp_setup(grasp)
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    rho = _torque_scale(setup, torque_scale)
    G = _contact_maps_scaled(setup, rho)
    return [_friction_points(model, setup.kinds[i], setup.planar, fr.mu[i], fr.a[i], facets) @ G[i].T
            for i in range(len(setup.kinds))]


@dataclasses.dataclass(frozen=True, eq=False)
class GraspQuality(Result):
    """Result of :func:`grasp_quality`.

    Attributes
    ----------
    model : str
    torque_scale : float
        ρ (m): wrenches are [f; m/ρ].
    facets : int
    epsilon_L1, epsilon_Linf : float
        Ferrari–Canny ε of the exact cones/surfaces (Σ f_n ≤ 1 and each f_n ≤ 1).
    epsilon_bounds_L1, epsilon_bounds_Linf : ndarray (2,)
        (inner-polytope ε, exact ε found): the first is a guaranteed lower bound.
    worst_direction_L1, worst_direction_Linf : ndarray (d,)
        Unit wrench direction (scaled) in which ε is attained.
    volume_L1, volume_Linf : float
        GWS volume of the polyhedral approximation (scaled units); nan where not computed.
    sigma_min, sigma_max, isotropy : float
        Singular values of the scaled grasp map G (d × n transmitted) and σ_min/σ_max.
    force_closure : bool
        ε_L1 > 0 (relative to the contact wrench size).
    """

    model: str
    torque_scale: float
    facets: int
    epsilon_L1: float
    epsilon_Linf: float
    epsilon_bounds_L1: np.ndarray
    epsilon_bounds_Linf: np.ndarray
    worst_direction_L1: np.ndarray
    worst_direction_Linf: np.ndarray
    volume_L1: float
    volume_Linf: float
    sigma_min: float
    sigma_max: float
    isotropy: float
    force_closure: bool


def _support(u, G, mu, a, kinds, model, planar):
    """Contact support functions φᵢ(u) = v_n + μ ν*(v_ℓ) (without the max with 0), u (…, d) -> (…, n_c)."""
    v = np.einsum("...d,idc->...ic", u, G)                       # (…, n_c, 4): (v_l, v_m, v_n, v_mn)
    vt = np.hypot(v[..., 0], v[..., 1])
    am = np.abs(v[..., 3])
    with np.errstate(divide="ignore", invalid="ignore"):
        lam_v = np.where(a > 0, am / np.where(a > 0, a, 1.0), 0.0)
    if model in ("cone",):
        dual = vt
    elif model == "linearized":
        dual = np.where(a > 0, np.maximum(vt, lam_v), vt)
    elif model == "ellipse":
        dual = np.where(a > 0, np.hypot(vt, lam_v), vt)
    else:
        dual = np.where(a > 0, vt + lam_v, vt)
    fric = np.array([k != "frictionless" for k in kinds])
    return v[..., 2] + np.where(fric, mu * dual, 0.0)


def _hull(points, d):
    """ConvexHull of points (with the origin), or None if they do not span d dimensions."""
    P = np.vstack([np.zeros((1, d)), points])
    if np.linalg.matrix_rank(P - P.mean(axis=0), tol=1e-9 * max(np.abs(P).max(), 1e-300)) < d:
        return None
    try:
        return scipy.spatial.ConvexHull(P, qhull_options="Qt Q12")
    except scipy.spatial.QhullError:
        return None


def _minkowski(sets, d, max_points=20000):
    """Vertices of the Minkowski sum of convex hulls (each including the origin), reduced hull by hull."""
    acc = np.zeros((1, d))
    for S in sets:
        P = np.vstack([np.zeros((1, d)), S])
        acc = (acc[:, None, :] + P[None, :, :]).reshape(-1, d)
        if acc.shape[0] > max_points:
            return None
        try:
            h = scipy.spatial.ConvexHull(acc, qhull_options="Qt Q12 QJ")
            acc = acc[h.vertices]
        except scipy.spatial.QhullError:
            acc = np.unique(np.round(acc, 12), axis=0)
    return acc


def _pieces(u, G, mu, a, fric, tors, model):
    """Smooth pieces of the contact support functions at u: values (q, n_c) and gradients (q, n_c, d), with
    max over the pieces = φᵢ(u) (pieces that do not apply are −inf)."""
    v = np.einsum("d,idc->ic", u, G)                               # (n_c, 4)
    g = G.transpose(0, 2, 1)                                       # (n_c, 4, d): ∂v/∂u
    vt = np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2) + 1e-300
    dvt = (v[:, :1] * g[:, 0] + v[:, 1:2] * g[:, 1]) / vt[:, None]
    inv_a = np.where(tors, 1.0 / np.where(tors, a, 1.0), 0.0)
    base, dbase = v[:, 2], g[:, 2]
    m_mu = np.where(fric, mu, 0.0)
    vals, grads = [], []
    if model == "ellipse":
        lam = v[:, 3] * inv_a
        r = np.sqrt(vt ** 2 + lam ** 2)
        vals.append(base + m_mu * r)
        grads.append(dbase + (m_mu / r)[:, None] * (vt[:, None] * dvt + (lam * inv_a)[:, None] * g[:, 3]))
    else:
        vals.append(base + m_mu * vt)
        grads.append(dbase + m_mu[:, None] * dvt)
        if model in ("linearized", "decoupled"):
            for sgn in (1.0, -1.0):
                extra = sgn * m_mu * v[:, 3] * inv_a
                dextra = (sgn * m_mu * inv_a)[:, None] * g[:, 3]
                if model == "linearized":
                    vals.append(np.where(tors, base + extra, -np.inf))
                    grads.append(dbase + dextra)
                else:
                    vals.append(np.where(tors, base + m_mu * vt + extra, -np.inf))
                    grads.append(dbase + m_mu[:, None] * dvt + dextra)
    return np.stack(vals), np.stack(grads)


def _local_min(u0, norm, G, mu, a, kinds, model, planar):
    """Minimise h(u) on the unit sphere from u0: SLSQP on the epigraph form with analytic Jacobians
    (L1: min s, s ≥ every piece; L∞: min Σ sᵢ, sᵢ ≥ 0 and sᵢ ≥ contact i's pieces). Returns (h(u), u)."""
    n_c, d = G.shape[0], G.shape[1]
    fric = np.array([k != "frictionless" for k in kinds])
    tors = fric & (a > 0) & (model != "cone") & (not planar)
    q = 3 if model in ("linearized", "decoupled") else 1
    nv = d + (1 if norm == "L1" else n_c)

    def cons(x):
        P, _ = _pieces(x[:d], G, mu, a, fric, tors, model)
        s = x[d] if norm == "L1" else x[d:][None, :]
        return np.where(np.isfinite(P), s - P, 1.0).ravel()

    def cons_jac(x):
        P, dP = _pieces(x[:d], G, mu, a, fric, tors, model)
        J = np.zeros((q, n_c, nv))
        J[..., :d] = -dP
        if norm == "L1":
            J[..., d] = 1.0
        else:
            J[..., d:] = np.eye(n_c)[None]
        J[~np.isfinite(P)] = 0.0
        return J.reshape(q * n_c, nv)

    c_obj = np.zeros(nv)
    c_obj[d:] = 1.0
    phi0 = np.maximum(_support(u0, G, mu, a, kinds, model, planar), 0.0)
    x0 = np.r_[u0, phi0.max()] if norm == "L1" else np.r_[u0, phi0]
    bounds = [(None, None)] * d + [(0.0, None)] * (nv - d)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = scipy.optimize.minimize(lambda x: c_obj @ x, x0, jac=lambda x: c_obj, method="SLSQP", bounds=bounds,
                                      constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac},
                                                   {"type": "eq", "fun": lambda x: x[:d] @ x[:d] - 1.0,
                                                    "jac": lambda x: np.r_[2 * x[:d], np.zeros(nv - d)]}],
                                      options={"maxiter": 150, "ftol": 1e-12 * max(1e-300, float(c_obj @ x0))})
    u = res.x[:d] / max(np.linalg.norm(res.x[:d]), 1e-300)
    phi = np.maximum(_support(u, G, mu, a, kinds, model, planar), 0.0)
    return (float(phi.max()) if norm == "L1" else float(phi.sum())), u


def _epsilon(norm, hull, G, mu, a, kinds, model, planar, d, lower=None, starts=3):
    """(lower bound, exact ε found, direction). Local minimisations start from the ``starts`` distinct facet
    normals of the inner ``hull`` nearest the origin and from the best of 512 fixed pseudo-random directions; the
    lower bound is ``hull``'s own ε unless given."""
    if hull is None:
        return 0.0, 0.0, np.zeros(d)
    eq = hull.equations
    offsets = -eq[:, -1]
    if lower is None:
        lower = max(0.0, float(offsets.min()))
    cand = []
    for k in np.argsort(offsets):
        n = eq[k, :d] / np.linalg.norm(eq[k, :d])
        if all(n @ c < 1 - 1e-6 for c in cand):
            cand.append(n)
        if len(cand) == starts:
            break
    U = np.random.default_rng(0).normal(size=(512, d))
    U /= np.linalg.norm(U, axis=1, keepdims=True)

    def h(U):
        phi = np.maximum(_support(U, G, mu, a, kinds, model, planar), 0.0)
        return phi.max(axis=-1) if norm == "L1" else phi.sum(axis=-1)
    cand.append(U[int(np.argmin(h(U)))])
    hval = h(np.array(cand))
    best, best_u = float(hval.min()), cand[int(np.argmin(hval))]
    if best <= 0:
        return 0.0, 0.0, best_u
    for u0 in cand:
        val, u = _local_min(u0, norm, G, mu, a, kinds, model, planar)
        if val < best:
            best, best_u = val, u
    return lower, max(best, lower), best_u


def grasp_quality(grasp, model: str = "ellipse", *, facets: int = 8, torque_scale=None, mu=None, m_max=None,
                  volume_Linf: bool = False) -> GraspQuality:
    """Ferrari–Canny ε (L1 and L∞), GWS volumes, σ_min and isotropy of the grasp map (module docstring).

    Parameters
    ----------
    grasp : Grasp
    model : {"ellipse", "linearized", "decoupled", "cone"}
        Friction set of the soft (and complete) contacts at unit normal force (point contacts: the cone).
    facets : int
        Points around each tangential circle of the polyhedral approximation (≥ 3); the volumes and the lower
        bounds converge as it grows (the ellipse also uses facets/2 − 1 torsion levels). A 6-D hull has of the order
        of (contacts × facets)³ facets: 8 takes milliseconds, 32 about a second for three point contacts.
    torque_scale : float, optional
        ρ in m; default the largest contact distance from B's origin.
    mu, m_max
        As for :func:`~pingrasp.slip_analysis` (λ = m_max/(μ f_n) at the nominal normal force).
    volume_Linf : bool
        Also compute the L∞ volume (a Minkowski sum: costly in 6-D for several contacts; nan if it would exceed
        20,000 points). Without it, ``volume_Linf`` is nan and ε_L∞ starts from the L1 hull.

    Examples
    --------
    Example 4.1's three point fingers on a unit ball (μ = 0.5):

    >>> import pingrasp as pg
    >>> from pingrasp.friction.examples import example_4_1
    >>> q = pg.grasp_quality(example_4_1(), model="cone", mu=0.5)
    >>> q.force_closure, bool(q.epsilon_L1 > 0), bool(q.epsilon_Linf >= q.epsilon_L1)
    (True, True, True)
    """
    if not isinstance(model, str) or model not in MODELS:
        raise InvalidGraspError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    facets = check_count(facets, "facets", minimum=3, maximum=MAX_FACETS)
    volume_Linf = check_flag(volume_Linf, "volume_Linf")
    setup = grasp_setup(grasp)
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    rho = _torque_scale(setup, torque_scale)
    d = setup.d
    G = _contact_maps_scaled(setup, rho)
    kinds = setup.kinds
    sets = [_friction_points(model, kinds[i], setup.planar, fr.mu[i], fr.a[i], facets) @ G[i].T
            for i in range(len(kinds))]
    h1 = _hull(np.vstack(sets), d)
    lo1, eps1, u1 = _epsilon("L1", h1, G, fr.mu, fr.a, kinds, model, setup.planar, d)
    # L∞: the Minkowski sum's hull when it is affordable, else start from the L1 hull (L1 GWS ⊂ L∞ GWS, so ε_L1 is
    # a lower bound of ε_L∞)
    Ms = _minkowski(sets, d) if volume_Linf else None
    hinf = _hull(Ms, d) if Ms is not None else None
    if hinf is not None:
        loi, epsi, ui = _epsilon("Linf", hinf, G, fr.mu, fr.a, kinds, model, setup.planar, d)
    else:
        loi, epsi, ui = _epsilon("Linf", h1, G, fr.mu, fr.a, kinds, model, setup.planar, d, lower=lo1)
    # the grasp map over the transmitted components, scaled
    S = np.ones(d)
    S[(2 if setup.planar else 3):] = 1.0 / rho
    Gmap = (S[:, None] * setup.J.reshape(-1, d).T) @ transmitted_selection(setup)
    sv = np.linalg.svd(Gmap, compute_uv=False)
    smin = float(sv[d - 1]) if sv.size >= d else 0.0
    smax = float(sv[0]) if sv.size else 0.0
    scale = max(float(np.abs(np.vstack(sets)).max()), 1e-300)
    return GraspQuality(model, rho, facets, eps1, epsi, np.array([lo1, eps1]), np.array([loi, epsi]), u1, ui,
                        float(h1.volume) if h1 is not None else 0.0,
                        float(hinf.volume) if hinf is not None else np.nan,
                        smin, smax, smin / smax if smax > 0 else 0.0, bool(eps1 > 1e-9 * scale))
