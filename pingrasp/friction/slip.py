"""Contact force changes under a load and the thesis's measures of the onset of slip (§4.3–4.4).

A load f_b on the object (B coordinates, about B's origin) displaces it by δx_b = K_e⁻¹ f_b and changes
the contact forces by (eq. 4.5, in SPEC §1 signs: forces by the fingers on the object, normals into the
object)

    δf = −K_p ^P_BJ δx_b,        f = f₀ + δf.

Each contact's *friction load* ℓ = (f_l, f_m, m_n) is then compared with its limit surface at its new
normal force f_n′ = f_n + δf_n, at fixed μ and λ (the thesis's A = μ f_n/m_max of eqs. 4.4, 4.11–4.12
held constant): with the friction-load norms ν of :mod:`pingrasp.friction.norms`,

* worst-case-finger measure α = ν(ℓ)/(μ f_n′) (eqs. 4.9, 4.12 and the ellipse variant; slip at α = 1);
* progression measure δV = V(f) − V(f₀) with V = ν(ℓ) − μ f_n = μ f_n (α − 1) (eqs. 4.13–4.14, 4.21–4.22),
  its first-order form δV_lin (eqs. 4.15, 4.23, B.3), the vector measure u = ∂δV_lin/∂δx_b (eq. 4.16) and
  dV = u·dq (eq. 4.17).

**Preload note.** With a preload, K_e = K_b + K_J, and this δf (SPEC §6 fixes the thesis's eq. 4.5) balances
Σ ^P_BJᵢᵀ δfᵢ = −K_b δx_b, not −f_b: the part K_J δx_b of the load is carried by the change of grasp
geometry, which eq. 4.5 does not attribute to any contact. The two agree when the preload is zero or K_J = 0
(e.g. grasps from :meth:`pingrasp.Grasp.from_matrices` without Jacobian derivatives). See docs/slip.md.
"""

from __future__ import annotations

import dataclasses
import warnings
import weakref

import numpy as np

from ..analysis import analyze
from ..contacts import PLANAR_CONTACT_ROWS
from ..io.arguments import check_bounded_array, check_number
from ..errors import GraspWarning, InvalidGraspError, SingularConfigurationError
from ..grasp import Grasp, MatrixGrasp
from ..results import Result, freeze
from ..spatial import PLANAR_TWIST_ROWS
from ..stiffness import grasp_stiffness
from .norms import MODELS, friction_norm, friction_norm_derivative, friction_norm_gradient

__all__ = ["SlipAnalysis", "slip_analysis", "contact_maps", "FRICTION_MODELS"]

#: Friction models accepted by the slip measures (point contacts always use "cone").
FRICTION_MODELS = MODELS

_AXES6 = ("fx", "fy", "fz", "mx", "my", "mz")
_AXES3 = ("fx", "fy", "mz")


# ---------------------------------------------------------------------------------------------
# grasp data
# ---------------------------------------------------------------------------------------------

def contact_maps(grasp) -> np.ndarray:
    """^P_BJᵢ of every contact (eq. 1.4): (n_c, 6, 6), planar (n_c, 3, 3) from [x, y, θz] to [l, n, ω].

    For a :class:`~pingrasp.Grasp` it is ``X_BP.inverse().action``; for a grasp from
    :meth:`~pingrasp.Grasp.from_matrices` the J_B that was passed. (The one place that reads a grasp's contact
    maps: ``grasp.contact_transforms`` where the grasp has it, else the per-contact placements.)
    """
    if not isinstance(grasp, (Grasp, MatrixGrasp)):
        raise InvalidGraspError(f"grasp must be a pingrasp.Grasp (or from Grasp.from_matrices), got {type(grasp).__name__}")
    A = getattr(grasp, "contact_transforms", None)
    if A is None:
        A = grasp.A if isinstance(grasp, MatrixGrasp) else [s.X_BP.inverse().action for s in grasp.contacts]
    A = np.asarray(A, dtype=float)
    if grasp.planar:
        return PLANAR_CONTACT_ROWS @ A @ np.eye(6)[:, PLANAR_TWIST_ROWS]
    return A


@dataclasses.dataclass(frozen=True)
class _Setup:
    """Everything of a grasp that slip measures need and that does not depend on the load or friction."""

    planar: bool
    d: int                   # 6, planar 3
    labels: tuple
    kinds: tuple
    K_e: np.ndarray
    K_b: np.ndarray
    K_inv: np.ndarray        # K_e⁻¹ (pseudo-inverse on the range of a singular K_e)
    null: np.ndarray         # (k, d) directions K_e cannot resist
    J: np.ndarray            # (n_c, d, d) ^P_BJᵢ
    M: np.ndarray            # (n_c, d, d) δfᵢ = Mᵢ δx_b = −(K_p ^P_BJ)ᵢ δx_b
    T: np.ndarray            # (n_c, d, d) δfᵢ = Tᵢ f_b
    f0: np.ndarray           # (n_c, d) nominal contact wrenches in contact coordinates
    rows: tuple              # per contact: positions of its transmitted components in its d coordinates
    idx: tuple               # positions of (f_l, f_m, f_n, m_n) in the d coordinates (None: absent)
    T4: np.ndarray           # (4 n_c, d): rows f_l of every contact's δf per f_b, then f_m, m_n, f_n (0: absent)
    f4: np.ndarray           # (4, n_c): the same components of f₀
    T_tr: np.ndarray         # (n, d): the stacked transmitted components of δf per f_b
    f_tr: np.ndarray         # (n,): stacked transmitted f₀
    splits: np.ndarray       # where each contact's transmitted block starts in the stack (n_c − 1 entries)
    memo: dict               # friction parameters and u per (model, mu, m_max) already evaluated

    def with_forces(self, f0: np.ndarray) -> "_Setup":
        """The same grasp data with other nominal contact wrenches (n_c, d) (same K_e: K_J is not re-evaluated)."""
        f4 = np.zeros((4, len(self.kinds)))
        for k, pos in enumerate((self.idx[0], self.idx[1], self.idx[3], self.idx[2])):
            if pos is not None:
                f4[k] = f0[:, pos]
        f_tr = np.concatenate([f0[i][r] for i, r in enumerate(self.rows)])
        return dataclasses.replace(self, f0=freeze(np.array(f0, dtype=float)), f4=freeze(f4), f_tr=freeze(f_tr), memo={})

    def friction_rows(self, X: np.ndarray) -> tuple:
        """(f_l, f_m, f_n, m_n) of contact-coordinate arrays X (…, n_c, d); absent components are 0."""
        zero = np.zeros(X.shape[:-1])
        return tuple(zero if k is None else X[..., k] for k in self.idx)


_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def grasp_setup(grasp) -> _Setup:
    """The cached :class:`_Setup` of a grasp (grasps do not change after construction)."""
    try:
        return _CACHE[grasp]
    except (KeyError, TypeError):
        pass
    if not isinstance(grasp, (Grasp, MatrixGrasp)):
        raise InvalidGraspError(f"grasp must be a pingrasp.Grasp (or from Grasp.from_matrices), got {type(grasp).__name__}")
    s = grasp_stiffness(grasp)
    planar = bool(grasp.planar)
    d = 3 if planar else 6
    n_c = len(grasp.contacts)
    J = contact_maps(grasp)
    Kp = np.asarray(s.K_p)
    M = -(Kp @ J.reshape(n_c * d, d)).reshape(n_c, d, d)
    K_e = np.asarray(s.K_e)
    a = analyze(K_e)
    if not a.is_stable:
        warnings.warn(f"K_e is not positive semi-definite (smallest eigenvalue {a.eigenvalues[0]:.4g}): the grasp is "
                      "unstable and its slip measures describe an equilibrium it cannot keep", GraspWarning, stacklevel=3)
    if a.force_closure:
        K_inv = np.linalg.inv(K_e)
    else:
        V = a.eigenvectors[:, np.abs(a.eigenvalues) > 1e-9 * np.abs(a.eigenvalues).max()]
        ev = np.einsum("ij,jk,ki->i", V.T, K_e, V)
        K_inv = (V / ev) @ V.T
    K_inv = 0.5 * (K_inv + K_inv.T)
    T = M @ K_inv
    P = PLANAR_CONTACT_ROWS if planar else np.eye(6)
    f0 = np.array([P @ c.wrench for c in grasp.contacts])
    rows = tuple(np.argmax(np.abs(P @ c.H.T), axis=0) for c in grasp.contacts)
    idx = (0, None, 1, None) if planar else (0, 1, 2, 5)
    order = (idx[0], idx[1], idx[3], idx[2])
    T4 = np.zeros((4, n_c, d))
    f4 = np.zeros((4, n_c))
    for k, pos in enumerate(order):
        if pos is not None:
            T4[k] = T[:, pos]
            f4[k] = f0[:, pos]
    T_tr = np.vstack([T[i][r] for i, r in enumerate(rows)])
    f_tr = np.concatenate([f0[i][r] for i, r in enumerate(rows)])
    splits = np.cumsum([len(r) for r in rows])[:-1]
    setup = _Setup(planar, d, tuple(c.label for c in grasp.contacts), tuple(c.kind for c in grasp.contacts),
                   K_e, np.asarray(s.K_b), K_inv, a.singular_directions, J, M, T, f0, rows, idx,
                   T4.reshape(4 * n_c, d), f4, T_tr, f_tr, splits, {})
    for f in dataclasses.fields(setup):
        freeze(getattr(setup, f.name))      # (memo is a dict: not an array)
    try:
        _CACHE[grasp] = setup
    except TypeError:
        pass
    return setup


def describe_direction(v, planar: bool) -> str:
    """A direction as its dominant components, e.g. '+1.00 mx' (loads) in the axes fx … mz."""
    v = np.asarray(v, dtype=float)
    v = v / max(np.abs(v).max(), 1e-300)
    if v[int(np.argmax(np.abs(v)))] < 0:
        v = -v
    labels = _AXES3 if planar else _AXES6
    n = np.linalg.norm(v)
    parts = [f"{x / n:+.2f} {lab}" for x, lab in zip(v, labels) if abs(x) >= 0.05]
    return " ".join(parts)


def check_loads(setup: _Setup, f_b, name: str = "f_b") -> tuple[np.ndarray, bool]:
    """Loads as an (N, d) float array and whether one load (d,) was given; refuses NaN, wrong shapes and loads
    that a singular K_e cannot resist (naming those directions)."""
    d = setup.d
    F = check_bounded_array(f_b, name)
    single = F.ndim == 1
    if F.ndim not in (1, 2) or F.shape[-1] != d:
        raise InvalidGraspError(f"{name} must be a {'planar ' if setup.planar else ''}wrench of {d} components "
                                f"({', '.join(_AXES3 if setup.planar else _AXES6)}) or an (N, {d}) array of them, "
                                f"got shape {F.shape}")
    F = F[None] if single else F
    if setup.null.shape[0]:
        comp = F @ setup.null.T
        size = np.linalg.norm(F, axis=1)
        bad = np.nonzero(np.linalg.norm(comp, axis=1) > 1e-8 * np.maximum(size, 1e-300))[0]
        if bad.size:
            i = int(bad[0])
            dirs = "; ".join(describe_direction(v, setup.planar) for v in setup.null)
            where = "" if single else f" {name}[{i}]"
            raise SingularConfigurationError(
                f"the grasp cannot resist the load{where}: K_e is singular (rank {d - setup.null.shape[0]} of {d}) "
                f"and the load has a component {float(np.linalg.norm(comp[i])):.4g} along the direction(s) it cannot "
                f"resist: {dirs}; remove that component or make the grasp force-closure")
    return F, single


# ---------------------------------------------------------------------------------------------
# friction parameters
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Friction:
    """Per-contact friction data of one evaluation: model, μ (1 for frictionless contacts, unused), μ in V (0
    for frictionless contacts), torsion coefficient a = 1/λ (0: cone), and the zero tolerance at f₀."""

    model: str
    mu: np.ndarray
    mu_V: np.ndarray
    a: np.ndarray
    tol: np.ndarray


def _per_contact(value, n_c: int, name: str, labels) -> list:
    if value is None:
        return [None] * n_c
    if np.ndim(value) == 0:
        return [value] * n_c
    vals = list(value)
    if len(vals) != n_c:
        raise InvalidGraspError(f"{name} needs one entry per contact ({n_c}: {', '.join(labels)}), got {len(vals)}")
    return vals



def friction_parameters(grasp, setup: _Setup, model: str, mu=None, m_max=None) -> Friction:
    """Check the model and each contact's μ (and m_max where the model uses torsion) and build :class:`Friction`.

    ``mu`` / ``m_max`` override the contacts' values: a number for all contacts or one entry per contact
    (None keeps the contact's own).
    """
    if not isinstance(model, str) or model not in MODELS:
        raise InvalidGraspError(f"model must be one of {', '.join(MODELS)} (point contacts always use the cone), "
                                f"got {model!r}")
    n_c = len(setup.kinds)
    mus = _per_contact(mu, n_c, "mu", setup.labels)
    mms = _per_contact(m_max, n_c, "m_max", setup.labels)
    mu_a, mu_v, a = np.ones(n_c), np.zeros(n_c), np.zeros(n_c)
    for i, (c, kind, label) in enumerate(zip(grasp.contacts, setup.kinds, setup.labels)):
        if kind == "frictionless":
            continue
        m = mus[i] if mus[i] is not None else c.contact.mu
        if m is None:
            raise InvalidGraspError(f"contact {label} ({kind}) has no friction coefficient: set Contact(mu=...) "
                                    "(mu: in the grasp file) or pass mu=")
        mu_a[i] = mu_v[i] = check_number(m, f"mu of contact {label}", positive=True)
        if setup.planar or kind == "point" or model == "cone":
            continue        # planar contacts have no torsion about their normal
        mm = mms[i] if mms[i] is not None else c.contact.m_max
        if mm is None:
            raise InvalidGraspError(f"contact {label} ({kind}) has no torsion limit m_max, which the {model!r} model "
                                    "needs: set Contact(m_max=...) or pass m_max= (or use model='cone')")
        mm = check_number(mm, f"m_max of contact {label}", positive=True)
        f_n = setup.f0[i, setup.idx[2]]
        if f_n <= 0:
            raise InvalidGraspError(f"contact {label} has nominal normal force f_n = {f_n:.4g} <= 0, so lambda = "
                                    "m_max/(mu f_n) is undefined: give it a compressive force")
        a[i] = mu_a[i] * f_n / mm        # the thesis's A (eq. 4.4), held at its nominal value
    f_l, f_m, f_n, m_n = setup.friction_rows(setup.f0)
    scale = mu_a * np.abs(f_n) + np.sqrt(f_l ** 2 + f_m ** 2 + (a * m_n) ** 2)
    return Friction(model, mu_a, mu_v, a, 1e-12 * scale + 1e-300)


# ---------------------------------------------------------------------------------------------
# slip analysis
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class SlipAnalysis(Result):
    """Result of :func:`slip_analysis` (one load: no leading axis; N loads: a leading axis of N).

    Attributes
    ----------
    model : str
        Friction model of the soft (and complete) contacts; point contacts use the cone.
    contacts : tuple of str
        Contact labels, in grasp order.
    load : ndarray (d,) or (N, d)
        f_b as given.
    dx_b : ndarray (d,) or (N, d)
        δx_b = K_e⁻¹ f_b.
    delta_f, forces : tuple of ndarray
        Per contact, its transmitted components (P_i axes, SPEC §1 signs): δf (eq. 4.5) and f₀ + δf.
    normal_force : ndarray (…, n_c)
        f_n′ = f_n + δf_n.
    friction_load : ndarray (…, n_c, 3)
        (f_l, f_m, m_n) of the new forces (planar: (f_l, 0, 0)).
    alpha : ndarray (…, n_c)
        α (eqs. 4.9, 4.12): the gauge of the friction load under the new normal force; 0 for a pressing
        frictionless contact, inf for a contact with f_n′ ≤ 0.
    delta_V, delta_V_linear : ndarray (…, n_c)
        δV exact (eqs. 4.14, 4.22, V = ν − μ f_n) and to first order (eqs. 4.15, 4.23).
    u : ndarray (n_c, d)
        ∂δV_lin/∂δx_b at δx_b = 0 (eq. 4.16); at a non-smooth nominal point (see ``nonsmooth``) the least-norm
        subgradient.
    dV : ndarray (…, n_c)
        u·δx_b (eq. 4.17 for the motion the load causes; ``u @ dq`` for another motion dq).
    worst_contact : int or ndarray (N,)
        Index of the contact with the largest α.
    separating : ndarray (…, n_c) bool
        Contacts with f_n′ ≤ 0.
    nonsmooth : ndarray (n_c,) bool
        Contacts whose V has no gradient at f₀ (zero tangential force or zero torsion on a model with |m_n|):
        there δV_lin is the one-sided derivative and u a subgradient.
    """

    model: str
    contacts: tuple
    load: np.ndarray
    dx_b: np.ndarray
    delta_f: tuple
    forces: tuple
    normal_force: np.ndarray
    friction_load: np.ndarray
    alpha: np.ndarray
    delta_V: np.ndarray
    delta_V_linear: np.ndarray
    u: np.ndarray
    dV: np.ndarray
    worst_contact: object
    separating: np.ndarray
    nonsmooth: np.ndarray

    def __post_init__(self) -> None:
        super().__post_init__()
        for seq in (self.delta_f, self.forces):
            for a in seq:
                freeze(a)


def alpha_and_V(fr: Friction, f_l, f_m, f_n, m_n) -> tuple[np.ndarray, np.ndarray]:
    """α and V = ν − μ f_n of friction loads (…, n_c) under their normal forces."""
    nu = friction_norm(fr.model, f_l, f_m, m_n, fr.a)
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = np.where(f_n > 0, nu / (fr.mu * np.where(f_n > 0, f_n, 1.0)), np.inf)
    return alpha, nu - fr.mu_V * f_n


def progression_gradient(setup: _Setup, fr: Friction) -> tuple[np.ndarray, np.ndarray]:
    """(u, nonsmooth): u = ∂δV_lin/∂δx_b at f₀ (eq. 4.16), (n_c, d), and the contacts where V has no gradient."""
    f_l, f_m, f_n, m_n = setup.friction_rows(setup.f0)
    g, nonsmooth = friction_norm_gradient(fr.model, np.stack([f_l, f_m, m_n], -1), fr.a, fr.tol)
    M_l, M_m, M_n, M_t = setup.friction_rows(setup.M.transpose(0, 2, 1))
    u = g[:, :1] * M_l + g[:, 1:2] * M_m + g[:, 2:] * M_t - fr.mu_V[:, None] * M_n
    return u, nonsmooth & (fr.mu_V > 0)


def _friction_terms(grasp, setup, model, mu, m_max):
    """(Friction, u, nonsmooth, (u K_e⁻¹)ᵀ, V₀) for one (model, mu, m_max), memoised on the grasp's setup."""
    key = (model, _memo_key(mu), _memo_key(m_max)) if isinstance(model, str) else (None, None, None)
    if None not in key and key in setup.memo:
        return setup.memo[key]
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    u, nonsmooth = progression_gradient(setup, fr)
    _, V0 = alpha_and_V(fr, setup.f4[0], setup.f4[1], setup.f4[3], setup.f4[2])
    out = (fr, freeze(u), freeze(nonsmooth), freeze((u @ setup.K_inv).T.copy()), freeze(V0))
    if None not in key and len(setup.memo) < 64:
        setup.memo[key] = out
    return out


def _memo_key(value):
    """A hashable exact key for a mu/m_max argument (None: not memoisable)."""
    if value is None:
        return ("none",)
    try:
        if np.ndim(value) == 0:
            return ("scalar", float(value))
        return ("seq",) + tuple(None if v is None else float(v) for v in value)
    except (TypeError, ValueError, OverflowError):   # not memoisable: friction_parameters says what is wrong
        return None


def slip_analysis(grasp, f_b, model: str = "linearized", *, mu=None, m_max=None) -> SlipAnalysis:
    """Contact force changes and slip measures of a grasp under a load or a batch of loads (SPEC §6).

    Parameters
    ----------
    grasp : Grasp
        Any grasp (:class:`~pingrasp.Grasp` or :meth:`~pingrasp.Grasp.from_matrices`); its K_e and K_p come
        from :func:`~pingrasp.grasp_stiffness`.
    f_b : (d,) or (N, d) array_like
        External wrench(es) on the object in B coordinates about B's origin (d = 6, planar 3).
    model : {"linearized", "ellipse", "decoupled", "cone"}
        Limit surface of the soft and complete contacts (eqs. 4.4, 4.3, 4.2; "cone" drops the torsion).
        Point contacts always use the Coulomb cone (eq. 4.1), frictionless contacts have none.
    mu, m_max : float or sequence, optional
        Override the contacts' friction coefficient and torsion limit (a number for all, or one entry per
        contact; None entries keep the contact's value). m_max is read at the nominal normal force: λ =
        m_max/(μ f_n) stays fixed as f_n changes.

    Raises
    ------
    InvalidGraspError
        NaN or mis-shaped loads, a contact without μ, a soft contact without m_max, an unknown model.
    SingularConfigurationError
        A load with a component along a direction that a singular K_e cannot resist.

    Examples
    --------
    Example 4.3 (two soft fingers on a block; thesis values in its outward-normal axes, here in SPEC axes):

    >>> import pingrasp as pg
    >>> from pingrasp.friction.examples import example_4_3
    >>> g = example_4_3()
    >>> s = pg.slip_analysis(g, [0.5, 0.5, 0, 0.2, 0, 0], mu=0.7, m_max=1.4 / 3)   # A = μ f_n / m_max = 3
    >>> s.alpha.round(6).tolist(), s.delta_V.round(6).tolist()     # Table 4.3
    ([1.0, 0.75], [0.4, 0.05])
    >>> (s.delta_f[0].round(6) + 0.0).tolist()    # thesis δf_p1 = [0.25, 0, 0.5, 0, 0, 0.1] with n, m flipped
    [0.25, 0.0, -0.5, -0.1]
    """
    setup = grasp_setup(grasp)
    F, single = check_loads(setup, f_b)
    n_c, N = len(setup.kinds), F.shape[0]
    fr, u, nonsmooth, W, V0 = _friction_terms(grasp, setup, model, mu, m_max)
    dx = F @ setup.K_inv.T
    # f_l, f_m, m_n, f_n of δf and of the new forces (component-major blocks), one product
    d4 = (F @ setup.T4.T).reshape(N, 4, n_c)
    f4 = d4 + setup.f4
    alpha, V = alpha_and_V(fr, f4[:, 0], f4[:, 1], f4[:, 3], f4[:, 2])
    # where V is smooth at f₀, δV_lin = u·δx_b = dV: one product with W = (u K_e⁻¹)ᵀ
    dV = F @ W
    dV_lin = dV.copy()
    k = np.nonzero(nonsmooth)[0]
    if k.size:      # the one-sided first order of eqs. 4.15/4.23 at the kinks
        dV_lin[:, k] = friction_norm_derivative(fr.model, setup.f4[:3, k].T, d4[:, :3, k].transpose(0, 2, 1), fr.a[k],
                                                fr.tol[k]) - fr.mu_V[k] * d4[:, 3, k]
    d_tr = F @ setup.T_tr.T
    f_tr = d_tr + setup.f_tr
    worst = np.argmax(alpha, axis=1)
    f_n = f4[:, 3]
    out = dict(dx_b=dx, normal_force=f_n, friction_load=f4[:, :3].transpose(0, 2, 1), alpha=alpha, delta_V=V - V0,
               delta_V_linear=dV_lin, dV=dV, separating=f_n <= 0)
    if single:
        out = {key: v[0] for key, v in out.items()}
        d_tr, f_tr = d_tr[0], f_tr[0]
        worst = int(worst[0])
    return SlipAnalysis(model=model, contacts=setup.labels, load=F[0] if single else F,
                        delta_f=tuple(np.split(d_tr, setup.splits, axis=-1)),
                        forces=tuple(np.split(f_tr, setup.splits, axis=-1)),
                        u=u, worst_contact=worst, nonsmooth=nonsmooth, **out)
