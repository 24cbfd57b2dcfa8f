"""Strategies to make a grasp resist slipping (thesis §4.5): sensitivities, recommendations, internal forces.

The measures α and δV of a contact depend on the load f_b, on the joint stiffness K_θ (through K_e and K_p in
δf = −K_p ^P_BJ K_e⁻¹ f_b, eq. 4.5) and on the nominal grasp forces f₀. :func:`slip_sensitivity` gives their
first derivatives with respect to

* the entries of K_θ that a coupling pattern allows (``"none"``, ``"intra"``, ``"full"`` or a mask; SPEC §1):
  dK_e = Yᵀ ΔK_θ Y with Y from the exact stiffness (:func:`pingrasp.stiffness.stiffness_terms`), and
  dK_c = Zᵀ ΔK_θ Z, Z = C_θ Bᵀ K_c, for the transmitted contact stiffness K_c = (B C_θ Bᵀ + C̃)⁻¹ (eq. 3.21);
* the internal grasp forces, the null space of the grasp map G = Dᵀ (D = H ^P_BJ): a uniform *squeeze* and,
  per contact, the least internal force that raises that contact's normal force by 1 N while the others keep
  equilibrium (the thesis's strategy 3). These hold δf fixed: the change of K_J with the preload is not
  included (K_e is held at its value, as in §4.5);
* the load: its components and its magnitude.

:meth:`SlipSensitivity.recommend` turns them into tables like the thesis's Tables 4.1, 4.2 and 4.4
("increase", "decrease", "—" for no effect, "conditional" when the sign changes across the given loads),
ranked by the effect of a change of each parameter by its own scale. :func:`optimize_internal_forces`
goes one step further: the internal forces that maximise the smallest :func:`~pingrasp.max_load` over a
set of directions, within the friction cones and a force budget, as a linear program over inscribed
polyhedral cones (exact evaluation of the result afterwards).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import InvalidGraspError, SingularConfigurationError
from ..results import Result
from ..spatial import PLANAR_TWIST_ROWS
from ..stiffness import stiffness_terms
from ..synthesis import coupling_mask
from .norms import friction_norm, friction_norm_gradient, friction_norm_hessian
from .slip import check_loads, friction_parameters, grasp_setup, slip_analysis

__all__ = ["SlipSensitivity", "Recommendations", "slip_sensitivity", "grasp_map", "internal_force_basis",
           "transmitted_selection"]


# ---------------------------------------------------------------------------------------------
# grasp map and internal forces
# ---------------------------------------------------------------------------------------------

def transmitted_selection(setup) -> np.ndarray:
    """(n_c·d, n) matrix placing the stacked transmitted components (contact by contact, in H order) into the
    concatenated contact coordinates."""
    n_c, d = len(setup.kinds), setup.d
    n = sum(len(r) for r in setup.rows)
    S = np.zeros((n_c * d, n))
    k = 0
    for i, rows in enumerate(setup.rows):
        for r in rows:
            S[i * d + r, k] = 1.0
            k += 1
    return S


def grasp_map(grasp) -> np.ndarray:
    """G (d × n): object wrench (B, about its origin) of the stacked transmitted contact forces, G = Σ ^P_BJᵢᵀ Hᵢᵀ."""
    setup = grasp_setup(grasp)
    S = transmitted_selection(setup)
    return setup.J.reshape(-1, setup.d).T @ S


def internal_force_basis(grasp, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal basis (n × k) of the null space of the grasp map: transmitted forces with zero resultant."""
    G = grasp_map(grasp)
    _, sv, Vt = np.linalg.svd(G)
    rank = int((sv > rtol * max(sv.max() if sv.size else 0.0, 1e-300)).sum())
    return Vt[rank:].T.copy()


def _stacked_forces(setup) -> np.ndarray:
    return np.concatenate([setup.f0[i, r] for i, r in enumerate(setup.rows)])


# ---------------------------------------------------------------------------------------------
# sensitivities
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class SlipSensitivity(Result):
    """Result of :func:`slip_sensitivity` (a leading axis N when several loads were given).

    Attributes
    ----------
    model : str
    contacts : tuple of str
    load : ndarray (d,) or (N, d)
    parameters : tuple of str
        Names: ``K_theta[a,b]`` (a joint-stiffness entry, symmetric perturbation), a group name (``groups=``),
        ``squeeze`` (uniform internal squeeze, per N of mean normal force), ``f_n[label]`` (that contact's
        normal force raised by 1 N by internal forces), ``f_b[fx]`` … (load components), ``|f_b|`` (the load
        scaled by 1 + s).
    kinds : tuple of str
        Per parameter: "K_theta", "internal" or "load".
    scales : ndarray (p,)
        The change of each parameter that the ranking compares (|K_ab|, the mean normal force, |f_b|, 1).
    alpha, delta_V, delta_V_linear : ndarray (…, n_c)
        The measures at the load (as :func:`~pingrasp.slip_analysis`).
    d_alpha, d_delta_V, d_delta_V_linear : ndarray (…, n_c, p)
        Their derivatives with respect to each parameter (δV_lin through ∇ν(ℓ₀) for the internal forces).
    internal_basis : ndarray (n, k)
        Orthonormal basis of the internal forces (stacked transmitted components).
    d_alpha_d_internal, d_delta_V_d_internal, d_delta_V_linear_d_internal : ndarray (…, n_c, k)
        Derivatives along that basis.
    nonsmooth : ndarray (…, n_c) bool
        Contacts at a kink of their surface (zero tangential force or torsion, loaded or nominal) or separated:
        there the derivative is the least-norm subgradient (separated: 0).
    """

    model: str
    contacts: tuple
    load: np.ndarray
    parameters: tuple
    kinds: tuple
    scales: np.ndarray
    alpha: np.ndarray
    delta_V: np.ndarray
    delta_V_linear: np.ndarray
    d_alpha: np.ndarray
    d_delta_V: np.ndarray
    d_delta_V_linear: np.ndarray
    internal_basis: np.ndarray
    d_alpha_d_internal: np.ndarray
    d_delta_V_d_internal: np.ndarray
    d_delta_V_linear_d_internal: np.ndarray
    nonsmooth: np.ndarray

    def recommend(self, measure: str = "alpha", rtol: float = 1e-9) -> "Recommendations":
        """What to change to lower ``measure`` ("alpha", "delta_V", "delta_V_linear") at each contact (Tables 4.1,
        4.2, 4.4).

        For each contact and parameter: "decrease" if the measure grows with the parameter at every given load,
        "increase" if it falls, "conditional" if the sign differs between loads, "—" if it has no effect (below
        ``rtol`` of that contact's largest effect). Effects are |derivative| × the parameter's scale, averaged
        over the loads; each contact's parameters are ranked by it.
        """
        if measure not in ("alpha", "delta_V", "delta_V_linear"):
            raise InvalidGraspError(f"measure must be 'alpha', 'delta_V' or 'delta_V_linear', got {measure!r}")
        S = getattr(self, "d_" + measure)
        S = S.reshape((-1,) + S.shape[-2:])                        # (N, n_c, p)
        eff = np.abs(S) * self.scales
        big = eff.max(axis=(0, 2), keepdims=True)
        zero = eff <= rtol * np.maximum(big, 1e-300)
        pos = np.all((S > 0) | zero, axis=0)
        neg = np.all((S < 0) | zero, axis=0)
        none = np.all(zero, axis=0)
        actions = np.where(none, "—", np.where(pos, "decrease", np.where(neg, "increase", "conditional")))
        effects = eff.mean(axis=0)
        order = tuple(tuple(int(k) for k in np.argsort(-effects[i], kind="stable")) for i in range(effects.shape[0]))
        return Recommendations(measure, self.contacts, self.parameters, actions, effects, order)


@dataclasses.dataclass(frozen=True, eq=False)
class Recommendations(Result):
    """Result of :meth:`SlipSensitivity.recommend`.

    Attributes
    ----------
    measure : str
    contacts, parameters : tuple of str
    actions : ndarray (n_c, p) of str
        "increase", "decrease", "conditional" or "—" (no effect), to lower the measure at that contact.
    effects : ndarray (n_c, p)
        |∂measure/∂parameter| × the parameter's scale (mean over the loads).
    ranking : tuple of tuple of int
        Per contact, the parameters from the largest effect down.
    """

    measure: str
    contacts: tuple
    parameters: tuple
    actions: np.ndarray
    effects: np.ndarray
    ranking: tuple

    def table(self, parameters=None) -> list[str]:
        """Text rows like the thesis's Tables 4.1/4.2/4.4: one row per contact, one column per parameter."""
        cols = list(range(len(self.parameters))) if parameters is None else [self.parameters.index(p) for p in parameters]
        short = {"increase": "inc", "decrease": "dec", "conditional": "cond", "—": "—"}
        head = [self.measure] + [self.parameters[k] for k in cols]
        rows = [[c] + [short[str(self.actions[i, k])] for k in cols] for i, c in enumerate(self.contacts)]
        w = [max(len(r[j]) for r in [head] + rows) + 2 for j in range(len(head))]
        return ["".join(f"{x:<{w[j]}}" for j, x in enumerate(r)).rstrip() for r in [head] + rows]

    def best(self, contact: int, top: int = 3) -> list[tuple[str, str, float]]:
        """The ``top`` most effective (parameter, action, effect) for a contact (actions with an effect only)."""
        out = []
        for k in self.ranking[contact]:
            if self.actions[contact, k] != "—":
                out.append((self.parameters[k], str(self.actions[contact, k]), float(self.effects[contact, k])))
            if len(out) == top:
                break
        return out


def _measure_gradients(setup, fr, forces):
    """∂α/∂f and ∂δV/∂f of each contact in its d contact coordinates at ``forces`` (N, n_c, d)."""
    f_l, f_m, f_n, m_n = setup.friction_rows(forces)
    g, kink = friction_norm_gradient(fr.model, np.stack([f_l, f_m, m_n], -1), fr.a, fr.tol)
    pressing = f_n > 0
    fn_safe = np.where(pressing, f_n, 1.0)
    alpha = friction_norm(fr.model, f_l, f_m, m_n, fr.a) / (fr.mu * fn_safe)
    Ga = np.zeros(forces.shape)
    GV = np.zeros(forces.shape)
    for comp, k in zip((0, 1, 2), (setup.idx[0], setup.idx[1], setup.idx[3])):
        if k is None:
            continue
        GV[..., k] = g[..., comp]
        Ga[..., k] = g[..., comp] / (fr.mu * fn_safe)
    GV[..., setup.idx[2]] = -fr.mu_V
    Ga[..., setup.idx[2]] = -alpha / fn_safe
    Ga = np.where(pressing[..., None], Ga, 0.0)
    return Ga, GV, (kink & (fr.mu_V > 0)) | ~pressing


def _nominal_gradient(setup, fr):
    """∇V and ∇²ν at f₀ in contact coordinates: (n_c, d) and (n_c, d, d)."""
    f_l, f_m, f_n, m_n = setup.friction_rows(setup.f0)
    load = np.stack([f_l, f_m, m_n], -1)
    g, _ = friction_norm_gradient(fr.model, load, fr.a, fr.tol)
    H3 = friction_norm_hessian(fr.model, load, fr.a, fr.tol)
    n_c, d = len(setup.kinds), setup.d
    G = np.zeros((n_c, d))
    H = np.zeros((n_c, d, d))
    pos = [(c, k) for c, k in zip((0, 1, 2), (setup.idx[0], setup.idx[1], setup.idx[3])) if k is not None]
    for c, k in pos:
        G[:, k] = g[:, c]
        for c2, k2 in pos:
            H[:, k, k2] = H3[:, c, c2]
    G[:, setup.idx[2]] = -fr.mu_V
    return G, H


def _k_theta_parameters(grasp, coupling, groups):
    names = list(grasp.joint_names)
    mask = coupling_mask(grasp, coupling)
    pairs = [(i, j) for i in range(len(names)) for j in range(i, len(names)) if mask[i, j]]
    K = np.asarray(grasp.joint_stiffness)
    if groups is None:
        labels = [f"K_theta[{names[i]},{names[j]}]" for i, j in pairs]
        W = np.eye(len(pairs))
    else:
        if not isinstance(groups, dict) or not groups:
            raise InvalidGraspError("groups must be a non-empty dict: name -> list of (joint, joint) entries of K_theta")
        labels, W = [], np.zeros((len(pairs), len(groups)))
        for g_idx, (gname, members) in enumerate(groups.items()):
            labels.append(str(gname))
            for mem in members:
                try:
                    a, b = (names.index(str(x)) for x in mem)
                except (ValueError, TypeError):
                    raise InvalidGraspError(f"group {gname!r}: {mem!r} is not a pair of joints of {names}") from None
                key = (min(a, b), max(a, b))
                if key not in pairs:
                    raise InvalidGraspError(f"group {gname!r}: K_theta[{names[a]},{names[b]}] is not free in the "
                                            f"coupling pattern {coupling!r}")
                W[pairs.index(key), g_idx] = 1.0
    scale = np.array([abs(K[i, j]) if K[i, j] != 0 else np.sqrt(abs(K[i, i] * K[j, j])) for i, j in pairs])
    gscale = (W.T @ scale) / np.maximum(W.sum(axis=0), 1)
    return pairs, labels, W, gscale


def _k_theta_force_derivatives(grasp, setup, pairs, dx):
    """dδf/dK_θ,ab for each free pair: (N, P, n_c, d)."""
    terms = stiffness_terms(grasp)
    K_theta = np.asarray(grasp.joint_stiffness)
    K_e, Y, _ = terms.K_e(K_theta)
    cols = PLANAR_TWIST_ROWS if setup.planar else slice(None)
    Y = Y[:, cols]
    D = terms.D[:, cols]
    C_theta = np.linalg.inv(K_theta)
    Kc = np.linalg.inv(terms.B @ C_theta @ terms.B.T + terms.C)
    Z = C_theta @ terms.B.T @ Kc                                   # (m, n)
    I, J = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    off = (I != J)[:, None, None]
    dKe = np.einsum("pa,pb->pab", Y[I], Y[J])
    dKe = np.where(off, dKe + dKe.transpose(0, 2, 1), dKe)         # Yᵀ (E_ab + E_ba) Y
    dKc = np.einsum("pa,pb->pab", Z[I], Z[J])
    dKc = np.where(off, dKc + dKc.transpose(0, 2, 1), dKc)
    ddx = -np.einsum("ab,pbc,nc->npa", setup.K_inv, dKe, dx)       # d(K_e⁻¹ f_b) = −K_e⁻¹ dK_e δx
    Ddx = dx @ D.T                                                  # (N, n)
    ddf = -np.einsum("pab,nb->npa", dKc, Ddx) - np.einsum("ab,npb->npa", Kc @ D, ddx)
    S = transmitted_selection(setup)
    return np.einsum("kt,npt->npk", S, ddf).reshape(dx.shape[0], len(pairs), len(setup.kinds), setup.d)


def _load_scales(setup, F) -> np.ndarray:
    """Scale of each load component: the largest force (resp. moment) of the loads; if the loads have none,
    the other times the mean contact distance from B's origin (N and N·m are not comparable otherwise)."""
    nf = 2 if setup.planar else 3
    fs, ms = float(np.linalg.norm(F[:, :nf], axis=1).max()), float(np.linalg.norm(F[:, nf:], axis=1).max())
    # contact points in B from ^P_BJ = [[Aᵀ, AᵀRᵀ], [0, Aᵀ]]: R = A (AᵀRᵀ)ᵀ... r from the skew part
    J = setup.J
    if setup.planar:   # rows [l, n] of the velocity of the point: v + ω ẑ × r, so (l,n)·(−r_y, r_x) = J[:2, 2]
        A = J[:, :2, :2]
        r = np.einsum("iab,ia->ib", np.linalg.inv(A).transpose(0, 2, 1), J[:, :2, 2])
        dist = float(np.mean(np.linalg.norm(r, axis=1))) or 1.0
    else:
        At = J[:, :3, :3]
        Rt = np.einsum("iab,ibc->iac", At.transpose(0, 2, 1), J[:, :3, 3:])       # Rᵀ = A · (AᵀRᵀ)
        r = np.stack([Rt[:, 1, 2], Rt[:, 2, 0], Rt[:, 0, 1]], axis=1)          # Rᵀ = −skew(r)
        dist = float(np.mean(np.linalg.norm(r, axis=1))) or 1.0
    if fs == 0 and ms == 0:
        fs, ms = 1.0, dist
    fs = fs or ms / dist
    ms = ms or fs * dist
    return np.r_[np.full(nf, fs), np.full(setup.d - nf, ms)]


def slip_sensitivity(grasp, f_b, model: str = "linearized", coupling="full", *, groups=None, mu=None,
                     m_max=None) -> SlipSensitivity:
    """Derivatives of α and δV with respect to the joint stiffness, the internal forces and the load (§4.5).

    Parameters
    ----------
    grasp : Grasp
        A force-closure grasp (K_e invertible).
    f_b : (d,) or (N, d) array_like
        The expected load(s).
    model, mu, m_max
        As for :func:`~pingrasp.slip_analysis`.
    coupling : "none" | "intra" | "full" | (m, m) bool array
        The K_θ entries that may change (:func:`pingrasp.synthesis.coupling_mask`).
    groups : dict, optional
        Tie K_θ entries into parameters that change together, e.g. the thesis's k22 of all fingers:
        ``{"k22": [("theta2", "theta2"), ("theta5", "theta5")]}``; then only the groups are listed.

    Examples
    --------
    Example 4.3: stiffening the left finger's joints raises its α (Table 4.4: decrease its K_θ):

    >>> import pingrasp as pg
    >>> from pingrasp.friction.examples import example_4_3
    >>> s = pg.slip_sensitivity(example_4_3(), [0.5, 0.5, 0, 0.2, 0, 0], coupling="none", mu=0.7, m_max=1.4 / 3,
    ...                         groups={"K_theta left": [(f"theta{k}", f"theta{k}") for k in range(1, 5)],
    ...                                 "K_theta right": [(f"theta{k}", f"theta{k}") for k in range(5, 9)]})
    >>> r = s.recommend("alpha")
    >>> [str(r.actions[0, r.parameters.index(p)]) for p in ("K_theta left", "squeeze", "|f_b|")]
    ['decrease', 'increase', 'decrease']
    """
    setup = grasp_setup(grasp)
    F, single = check_loads(setup, f_b)
    if setup.null.shape[0]:
        raise SingularConfigurationError("slip_sensitivity needs a force-closure grasp (K_e invertible); this K_e "
                                         f"is singular along {setup.null.shape[0]} direction(s)")
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    s = slip_analysis(grasp, F, model, mu=mu, m_max=m_max)
    n_c, d = len(setup.kinds), setup.d
    dx = np.atleast_2d(s.dx_b)
    delta = (F @ setup.T.reshape(n_c * d, d).T).reshape(F.shape[0], n_c, d)
    Ga, GV, kink = _measure_gradients(setup, fr, setup.f0 + delta)

    pairs, labels, W, kscale = _k_theta_parameters(grasp, coupling, groups)
    dK = _k_theta_force_derivatives(grasp, setup, pairs, dx)                       # (N, P, n_c, d)
    dK = np.einsum("npid,pg->ngid", dK, W)
    # internal forces: δf fixed, f₀ moves within the null space of the grasp map
    Sel = transmitted_selection(setup)
    Nb = internal_force_basis(grasp)
    normal_rows = np.array([k for k, (i, r) in enumerate((i, r) for i, rows in enumerate(setup.rows) for r in rows)
                            if r == setup.idx[2]])
    P = Nb @ Nb.T
    internal, inames = [], []
    sq = np.zeros(Sel.shape[1])
    sq[normal_rows] = 1.0
    q = P @ sq
    if q @ sq > 1e-9 * len(normal_rows):
        internal.append(q * len(normal_rows) / (q @ sq))
        inames.append("squeeze")
    for k, i in zip(normal_rows, [i for i, rows in enumerate(setup.rows) for r in rows if r == setup.idx[2]]):
        e = np.zeros(Sel.shape[1])
        e[k] = 1.0
        q = P @ e
        if q[k] > 1e-9:
            internal.append(q / q[k])
            inames.append(f"f_n[{setup.labels[i]}]")
    fscale = float(np.mean(np.abs(setup.f0[:, setup.idx[2]]))) or 1.0
    dI = (Sel @ np.array(internal).T).reshape(n_c, d, -1) if internal else np.zeros((n_c, d, 0))
    dB = (Sel @ Nb).reshape(n_c, d, -1)
    # load: components and magnitude
    axes = ("fx", "fy", "mz") if setup.planar else ("fx", "fy", "fz", "mx", "my", "mz")
    dL = setup.T                                                                     # (n_c, d, d): per component
    lscale = _load_scales(setup, F)

    def contract(G, internal_term=None):
        G = np.broadcast_to(G, delta.shape)
        a = np.einsum("nid,ngid->nig", G, dK)
        b = np.einsum("nid,idg->nig", G, dI) if internal_term is None else internal_term(dI)
        c = np.einsum("nid,idg->nig", G, dL)
        e = np.einsum("nid,nid->ni", G, delta)[..., None]
        basis = np.einsum("nid,idg->nig", G, dB) if internal_term is None else internal_term(dB)
        return np.concatenate([a, b, c, e], axis=-1), basis

    GV0, H0 = _nominal_gradient(setup, fr)
    d_alpha, d_alpha_int = contract(Ga)
    # δV = V(f₀ + δf) − V(f₀): an internal force q moves both terms, (∇V(f) − ∇V(f₀))·q
    d_dV, d_dV_int = contract(GV, lambda Q: np.einsum("nid,idg->nig", GV - GV0, Q))
    # δV_lin = ∇ν(ℓ₀)·δℓ − μ δf_n (eqs. 4.15, 4.23): f₀ enters through ∇ν(ℓ₀), i.e. through the Hessian of ν
    d_lin, d_lin_int = contract(GV0[None], lambda Q: np.einsum("nid,ide,ieg->nig", delta, H0, Q))
    params = tuple(labels) + tuple(inames) + tuple(f"f_b[{a}]" for a in axes) + ("|f_b|",)
    kinds = ("K_theta",) * len(labels) + ("internal",) * len(inames) + ("load",) * (d + 1)
    scales = np.concatenate([kscale, np.full(len(inames), fscale), lscale, [1.0]])
    out = dict(alpha=s.alpha, delta_V=s.delta_V, delta_V_linear=s.delta_V_linear, d_alpha=d_alpha, d_delta_V=d_dV,
               d_delta_V_linear=d_lin, d_alpha_d_internal=d_alpha_int, d_delta_V_d_internal=d_dV_int,
               d_delta_V_linear_d_internal=d_lin_int, nonsmooth=kink | s.nonsmooth)
    if single:
        out = {k: (v if k in ("alpha", "delta_V", "delta_V_linear") else v[0]) for k, v in out.items()}
    return SlipSensitivity(model, setup.labels, F[0].copy() if single else F, params, kinds, scales,
                           internal_basis=Nb, **out)
