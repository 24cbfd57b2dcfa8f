"""Which fingers of a grasp slide, and how the object moves, under a load path, a prescribed object motion or moving
finger references (thesis ch. 4 onset + ch. 6 motion, on any URDF grasp): ``pg.grasp_sliding``.

**The model** (docs/grasp-sliding.md) is the exact stiffness problem of ch. 3 (SPEC §2) with the contacts'
rest positions shifted by their slips σ (the finger relative to the object, in the transmitted contact
components). Its Lagrangian, quadratic about the nominal grasp,

    L = ½θᵀ(K_θ + G)θ − θᵀK_θθ_r + θᵀW_θx x + ½xᵀW_xx x + λᵀ(Bθ − D x − σ) − ½λᵀC̃λ,

is stationary in the joint deflections θ and the contact force changes λ: 𝒦[θ; λ] = −N x + [K_θθ_r; σ] with
𝒦 = [[K_θ + G, Bᵀ], [B, −C̃]] and N = [W_θx; −D] (``pg.stiffness_terms``), and the load on the object is
f_b = ∂L/∂x = K_e x + Nᵀ𝒦⁻¹[K_θθ_r; σ]. With σ = 0 and θ_r = 0 this is x = K_e⁻¹ f_b (the exact K_e) and λ the
exact contact force changes: the multipliers of the stiffness problem, which include the load carried by the
change of geometry under the preload (the K_J of eq. 3.34). ``stiffness="first_order"`` drops G and the W terms
(K_e = K_b, λ = −K_p(^P_BJ x + σ): eq. 4.5, exact equilibrium Σ ^P_BJᵀλ = −f_b); ``"eq4.5"`` takes x from the exact
K_e and the forces from eq. 4.5, which is what ``pg.slip_analysis`` and ``pg.max_load`` compute (onsets equal
to theirs; the balance misses K_J x, docs/slip.md).

**Friction** (SPEC §6; the same surfaces as ``pg.slip_analysis``/``pg.max_load``): each contact's friction load
(f_l, f_m, m_n) of f₀ + λ stays inside its surface scaled by its current normal force at fixed λ = m_max/(μ f_n⁰).
Smooth faces Φ_j(f) ≤ 0: the cone ‖f_t‖ − μ f_n (point contacts always), the ellipse √(‖f_t‖² + (m_n/λ)²) − μ f_n,
the linearized surface's two nappes ‖f_t‖ ± m_n/λ − μ f_n, the decoupled surface's three faces, and for planar
grasps ±f_l − μ f_n. A sliding contact slips along the outward normal of its active faces (normality in the
friction components, Koiter's rule at an edge): σ̇ = Σ_j s_j ∇_ℓΦ_j, s_j ≥ 0.

**Rates.** With the inputs (load, held object components, references) moving along a straight segment, λ̇ = q̇ + Sσ̇
(q̇ the rate at fixed slips; S the slips' effect with the free object components re-balanced), so the active faces
obey the linear complementarity problem s ≥ 0, Φ̇_j = a_j·(q̇ + S Σ_k s_k b_k) ≤ 0, s_j Φ̇_j = 0 over the faces on
their surface. It is solved by enumerating the candidate sets (few faces touch their surface at once), and then
integrated (LSODA) over the slips with the active set fixed, with events: a face reaching its surface, an
active face unloading (s_j → 0), a contact separating (f_n → 0) and collapse (the active set's matrix becomes
singular: under load control the slips then carry no more load, the grasp fails). Sticking stretches are exact:
with σ fixed, λ is affine in τ and each Φ_j convex along the segment, so the first root is bracketed by the
segment's end (the same ray limit as ``pg.max_load``). **Mixed control**: ``held`` object components follow
``object_motion`` (a support or fixture; their reaction is reported in ``load``), the others carry ``load``.

Examples
--------
Example 4.1 (three point fingers on a ball, μ = 1): under the load (−1, −1, 0, 0, 0, 0)·t finger 1 slips first at
t = 1.5 (``pg.max_load``'s limit), and the grasp collapses when the other two cannot hold the rest:

>>> import numpy as np, pingrasp as pg
>>> from pingrasp.friction.examples import example_4_1
>>> r = pg.grasp_sliding(example_4_1(), np.outer([0, 3.0], [-1, -1, 0, 0, 0, 0]), mu=1.0, model="cone")
>>> round(float(r.onset_load @ [-1, -1, 0, 0, 0, 0]) / 2, 9), r.onset_contact, r.status
(1.5, 0, 'collapsed')
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import GraspWarning, InvalidGraspError, SingularConfigurationError
from ..io.arguments import check_bounded_array, check_count, check_number
from ..friction.slip import friction_parameters, grasp_setup
from ..results import Result, freeze
from ..spatial import PLANAR_TWIST_ROWS
from ..stiffness import stiffness_terms
from .grasp_run import MAX_EVALUATIONS, GraspRun

__all__ = ["grasp_sliding", "GraspSliding", "GraspSlideEvent", "OBJECT_AXES"]

OBJECT_AXES = {6: ("x", "y", "z", "rx", "ry", "rz"), 3: ("x", "y", "rz")}
_TOL = 1e-10


class GraspSlideEvent(NamedTuple):
    """``index`` the segment (sample i to i+1), ``tau`` = index + fraction, ``kind`` ("slip", "stick",
    "separate", "collapse"), ``contact`` (index into the grasp's contacts; None for a collapse)."""

    index: int
    tau: float
    kind: str
    contact: int | None


@dataclass(frozen=True, eq=False)
class GraspSliding(Result):
    """Result of :func:`grasp_sliding`, at the input samples (the state arriving at each sample).

    Attributes
    ----------
    load : (N, d) f_b on the object (B coordinates, about B's origin): the input, plus the supports' reactions in
        ``held`` components.
    dx_b : (N, d) object displacement (body twist δx_b).
    forces : (N, n_c, d) contact wrenches f₀ + λ by the fingers on the object, in contact coordinates
        ([f; m] in P_i, planar [l, n, ω]).
    normal_force : (N, n_c); friction_load : (N, n_c, 3) (f_l, f_m, m_n); alpha : (N, n_c) friction-load gauge
        under the current normal force (1 on the surface; inf when separated).
    sliding : (N, n_c) bool, the contact slid into the sample; slip : (N, n_c, d) accumulated slip σ of each
        contact (the finger relative to the object, contact coordinates).
    slip_rate : (N, n_c, d) dσ/dτ arriving at each sample; object_rate : (N, d) dδx_b/dτ.
    joint_deflection : (N, m) θ over ``grasp.joint_names`` (from the nominal configuration).
    equilibrium : (N,) the object's equilibrium residual |f_b − W_xx x − W_θxᵀθ + Dᵀλ| relative to the load and
        contact-force scale: rounding for "exact" and "first_order"; |K_J x| for "eq4.5".
    events : list of GraspSlideEvent; onset_tau, onset_contact, onset_load: the first slip (None if none).
    collapse_twist : (d,) or None, the object's motion direction at a collapse (unit, B coordinates).
    held : tuple of the held object components; contacts : labels; model; stiffness;
    status ("ok", "collapsed", "separated", "failed"), message.
    """

    load: np.ndarray
    dx_b: np.ndarray
    forces: np.ndarray
    normal_force: np.ndarray
    friction_load: np.ndarray
    alpha: np.ndarray
    sliding: np.ndarray
    slip: np.ndarray
    slip_rate: np.ndarray
    object_rate: np.ndarray
    joint_deflection: np.ndarray
    equilibrium: np.ndarray
    events: list
    onset_tau: float | None
    onset_contact: int | None
    onset_load: np.ndarray | None
    collapse_twist: np.ndarray | None
    held: tuple
    contacts: tuple
    model: str
    stiffness: str
    status: str
    message: str


class Faces:
    """The smooth faces Φ_j(f) ≤ 0 of every contact's friction surface, with their gradients in the transmitted
    force components (a_j) and flow directions in the slip components (b_j, friction components only)."""

    def __init__(self, setup, fr, E):
        self.E, self.planar, self.idx = E, setup.planar, setup.idx
        self.faces = []                      # (contact, kind, sign)
        for i, kind in enumerate(setup.kinds):
            if kind == "frictionless":
                continue
            if setup.planar:
                self.faces += [(i, "line", 1.0), (i, "line", -1.0)]
            elif kind == "point" or fr.model == "cone":
                self.faces.append((i, "cone", 1.0))
            elif fr.model == "ellipse":
                self.faces.append((i, "ellipse", 1.0))
            elif fr.model == "linearized":
                self.faces += [(i, "nappe", 1.0), (i, "nappe", -1.0)]
            else:                                                   # decoupled: |f_t| ≤ μ f_n, |m_n| ≤ m_max
                self.faces += [(i, "cone", 1.0), (i, "torsion", 1.0), (i, "torsion", -1.0)]
        self.mu, self.a = fr.mu, fr.a
        self.contact = np.array([f[0] for f in self.faces], dtype=int)

    def evaluate(self, F):
        """Φ (n_f,), a (n_f, n) and b (n_f, n) at contact wrenches F (n_c, d)."""
        il, im, i_n, imn = self.idx
        nf, d = len(self.faces), F.shape[1]
        phi, ac, bc = np.zeros(nf), np.zeros((nf, d)), np.zeros((nf, d))
        for j, (i, kind, sg) in enumerate(self.faces):
            f = F[i]
            mu, a = self.mu[i], self.a[i]
            fl, fm = f[il], (f[im] if im is not None else 0.0)
            mn = f[imn] if imn is not None else 0.0
            ft = np.hypot(fl, fm)
            el, em = (fl / ft, fm / ft) if ft > 0 else (0.0, 0.0)
            if kind == "line":
                phi[j], bc[j, il] = sg * fl - mu * f[i_n], sg
            elif kind == "cone":
                phi[j], bc[j, il] = ft - mu * f[i_n], el
                if im is not None:
                    bc[j, im] = em
            elif kind == "ellipse":
                g = np.sqrt(ft * ft + (a * mn) ** 2)
                phi[j] = g - mu * f[i_n]
                if g > 0:
                    bc[j, il], bc[j, im], bc[j, imn] = fl / g, fm / g, a * a * mn / g
            elif kind == "nappe":
                phi[j], bc[j, il], bc[j, im], bc[j, imn] = ft + sg * a * mn - mu * f[i_n], el, em, sg * a
            else:
                phi[j], bc[j, imn] = sg * a * mn - mu * f[i_n], sg * a
            ac[j] = bc[j]
            ac[j, i_n] = -mu
        E = self.E[self.contact]                         # (n_f, d, n): contact coordinates per transmitted row
        return phi, np.einsum("jd,jdn->jn", ac, E), np.einsum("jd,jdn->jn", bc, E)


STIFFNESS = ("exact", "first_order", "eq4.5")


class _Maps(NamedTuple):
    """The stiffness problem's pieces (module docstring): 𝒦 and N (object columns ``cols``), K_θ, W_xx, D, W_θx,
    and the maps of the Schur form with the object held: K = W_xx + NᵀX_x (the exact K_e, or K_b), F_r, F_s
    (f_b per θ_r, σ), L_x, L_r, L_s (λ per x, θ_r, σ) and T_x, T_r, T_s (θ per x, θ_r, σ)."""

    kkt: np.ndarray
    N: np.ndarray
    K_theta: np.ndarray
    W_xx: np.ndarray
    D: np.ndarray
    W_tx: np.ndarray
    K: np.ndarray
    F_r: np.ndarray
    F_s: np.ndarray
    L_x: np.ndarray
    L_r: np.ndarray
    L_s: np.ndarray
    T_x: np.ndarray
    T_r: np.ndarray
    T_s: np.ndarray


def _maps(grasp, second_order: bool, cols) -> _Maps:
    """The stiffness problem of the module docstring, with the second-order terms or without them."""
    terms = stiffness_terms(grasp, second_order=second_order)
    K_theta = np.asarray(grasp.joint_stiffness)
    m = terms.m
    kkt = terms.kkt_matrix(K_theta)
    try:
        Z = np.linalg.inv(kkt)
    except np.linalg.LinAlgError:
        raise SingularConfigurationError(terms.locking_message()) from None
    N = terms.N[:, cols]
    W_xx = np.asarray(terms.W_xx)[np.ix_(cols, cols)]
    X_x, X_r, X_s = -Z @ N, Z[:, :m] @ K_theta, Z[:, m:]
    K = W_xx + N.T @ X_x
    return _Maps(kkt, N, K_theta, W_xx, terms.D[:, cols], terms.W_tx[:, cols], 0.5 * (K + K.T), N.T @ X_r,
                 N.T @ X_s, X_x[m:], X_r[m:], X_s[m:], X_x[:m], X_r[:m], X_s[:m])


def _bordered_states(mp: _Maps, held, fb_in, x_in, th_r, sigma):
    """(x, f_b, θ, λ) for k states at once (rows of the (k, ·) inputs), from one solve of the stiffness problem
    bordered by the free object components' balance (unknowns θ, λ, x_f):

        [[𝒦, N_f], [N_fᵀ, W_xx,ff]] [θ; λ; x_f] = [K_θθ_r; σ; f_b,f] − [N_h; W_xx,fh] x_h

    (the three stationarity conditions of L: ∂L/∂θ = 0, ∂L/∂λ = 0, ∂L/∂x_f = f_b,f). This matrix is well
    conditioned where 𝒦 alone is not (cond 2e4 against 2e8 on an Allegro grasp with rigid contacts): slips the
    object follows (a thumb spinning the object with it) give λ = L_x x + L_s σ as the difference of terms 10⁵
    times larger than λ, whose rounding (10⁻⁶ N) made the sliding right-hand side rough and stalled the
    integration (docs/grasp-sliding.md, "Numerics")."""
    free = ~held
    m, nk = mp.K_theta.shape[0], mp.kkt.shape[0]                     # joints; joints + transmitted components
    x = np.where(held, x_in, 0.0)
    top = np.hstack([th_r @ mp.K_theta.T, sigma]) - x[:, held] @ mp.N[:, held].T
    bottom = fb_in[:, free] - x[:, held] @ mp.W_xx[np.ix_(free, held)].T
    A = np.block([[mp.kkt, mp.N[:, free]], [mp.N[:, free].T, mp.W_xx[np.ix_(free, free)]]])
    z = np.linalg.solve(A, np.hstack([top, bottom]).T).T
    th, lam = z[:, :m], z[:, m:nk]
    x[:, free] = z[:, nk:]
    fb = z[:, :nk] @ mp.N + x @ mp.W_xx.T                             # f_b = ∂L/∂x (the held reactions)
    fb[:, free] = fb_in[:, free]
    return x, fb, th, lam


def _schur_states(mp: _Maps, K_e, Kff_inv, held, fb_in, x_in, th_r, sigma):
    """(x, f_b, θ, λ) of ``stiffness="eq4.5"``: x balances the load through the exact K_e, the forces follow
    mp's (first-order) maps (eq. 4.5), so there is no single stiffness problem to solve."""
    free = ~held
    x = np.where(held, x_in, 0.0)
    rest = fb_in - x @ K_e.T - th_r @ mp.F_r.T - sigma @ mp.F_s.T
    x[:, free] = rest[:, free] @ Kff_inv.T
    fb = x @ K_e.T + th_r @ mp.F_r.T + sigma @ mp.F_s.T
    fb[:, free] = fb_in[:, free]
    return (x, fb, x @ mp.T_x.T + th_r @ mp.T_r.T + sigma @ mp.T_s.T,
            x @ mp.L_x.T + th_r @ mp.L_r.T + sigma @ mp.L_s.T)


class Model:
    """The linear maps of the module docstring, with the object's free/held split and the inputs.

    ``stiffness``: "exact" (the stiffness problem with G and the W terms: K_e and the exact multipliers),
    "first_order" (without them: K_b, λ = −K_p(^P_BJ x + σ), eq. 4.5 with a balanced load), "eq4.5" (x from the
    exact K_e, the contact forces from eq. 4.5: what ``pg.slip_analysis`` and ``pg.max_load`` compute; their
    balance misses K_J x, docs/slip.md's preload note).

    Every state is affine in the inputs and the slips, so it is formed once: the states at zero slip at every
    sample (straight between samples, as the inputs are) and the maps per unit slip, (x, f_b, θ, λ) =
    base(τ) + (X_σ, F_σ, T_σ, S) σ, with S = ∂λ/∂σ the slips' effect on the forces. The Schur form evaluated
    at each σ instead differences large terms in every right-hand side of the integration (``_bordered_states``)."""

    def __init__(self, grasp, stiffness, held, load, motion, refs):
        cols = np.asarray(PLANAR_TWIST_ROWS) if grasp.planar else np.arange(6)
        first = _maps(grasp, False, cols)
        exact = _maps(grasp, True, cols) if stiffness != "first_order" else first
        use = exact if stiffness == "exact" else first
        self.L_s, self.D, self.W_xx, self.W_tx = use.L_s, use.D, use.W_xx, use.W_tx
        self.K_e = exact.K
        self.m, self.n, self.d = use.T_x.shape[0], use.L_s.shape[0], self.K_e.shape[0]
        self.held = held
        self.free = ~held
        self.load, self.motion, self.refs = load, motion, refs
        Kff = self.K_e[np.ix_(self.free, self.free)]
        if self.free.any():
            w = np.linalg.eigvalsh(Kff)
            if w[0] <= 1e-12 * max(abs(w[-1]), 1e-300):
                raise SingularConfigurationError("the grasp cannot resist loads on the free object components (K_e is "
                                                 "singular or unstable there): hold those components (held=...) or "
                                                 "prescribe the object's motion")
        Kff_inv = np.linalg.inv(Kff) if self.free.any() else np.zeros((0, 0))
        n_s = load.shape[0]
        fb_in = np.vstack([load, np.zeros((self.n, self.d))])           # the samples, then one unit slip per row
        x_in = np.vstack([motion, np.zeros((self.n, self.d))])
        th_r = np.vstack([refs, np.zeros((self.n, self.m))])
        sigma = np.vstack([np.zeros((n_s, self.n)), np.eye(self.n)])
        if stiffness == "eq4.5":
            out = _schur_states(use, self.K_e, Kff_inv, held, fb_in, x_in, th_r, sigma)
        else:
            out = _bordered_states(use, held, fb_in, x_in, th_r, sigma)
        self.base = tuple(freeze(v[:n_s]) for v in out)                 # (x, f_b, θ, λ) at zero slip per sample
        maps = [v[n_s:].T for v in out]
        maps[1][self.free] = 0.0                                        # the free components carry the load
        self.X_s, self.F_sigma, self.T_sigma, self.S = (freeze(v) for v in maps)

    def state(self, sigma, seg, u):
        """(x, f_b, θ, λ) for slips σ at (seg, u): free components balance the load, held ones follow the motion."""
        base = (b[seg] + u * (b[seg + 1] - b[seg]) if b.shape[0] > 1 else b[0] for b in self.base)
        return tuple(v + M @ sigma for v, M in zip(base, (self.X_s, self.F_sigma, self.T_sigma, self.S)))

    def rates(self, seg):
        """(q̇, ẋ_q, S, X_s): λ̇ = q̇ + S σ̇ and ẋ = ẋ_q + X_s σ̇ along segment ``seg``."""
        x0, lam0 = self.base[0], self.base[3]
        if x0.shape[0] < 2:
            return np.zeros(self.n), np.zeros(self.d), self.S, self.X_s
        return lam0[seg + 1] - lam0[seg], x0[seg + 1] - x0[seg], self.S, self.X_s


def _inputs(N_ref, d, m, load, object_motion, joint_references, held, axes):
    arrays = []
    for name, value, width in (("load", load, d), ("object_motion", object_motion, d),
                               ("joint_references", joint_references, m)):
        if value is None:
            arrays.append(None)
            continue
        if isinstance(value, np.ndarray) and value.dtype == bool:   # True/False are not loads
            raise InvalidGraspError(f"{name} must be numbers, got a boolean array")
        A = check_bounded_array(value, name)
        if A.ndim != 2 or A.shape[1] != width or A.shape[0] < 1:
            raise InvalidGraspError(f"{name} must be an (N, {width}) array of N ≥ 1 samples, got shape {A.shape}")
        arrays.append(A)
    given = [a for a in arrays if a is not None]
    if not given:
        raise InvalidGraspError("give a load path (load=), a prescribed object motion (object_motion=) or moving "
                                "finger references (joint_references=)")
    N = given[0].shape[0]
    if any(a.shape[0] != N for a in given):
        raise InvalidGraspError(f"load, object_motion and joint_references must have the same number of samples, got "
                                f"{[a.shape[0] for a in given]}")
    if held is None:
        mask = np.full(d, object_motion is not None)
    else:
        if isinstance(held, str):
            names = [held]
        elif isinstance(held, (list, tuple)):
            names = list(held)
        else:                                # an int, a dict, a set (no order): say what is expected
            raise InvalidGraspError(f"held must be a list of object component names ({', '.join(axes)}), got "
                                    f"{type(held).__name__}")
        bad = [h for h in names if not isinstance(h, str) or h not in axes]
        if bad:
            raise InvalidGraspError(f"held names object components {', '.join(map(repr, bad))}; use {', '.join(axes)}")
        mask = np.array([a in names for a in axes])
    if object_motion is not None and not mask.any():
        raise InvalidGraspError("object_motion is given but no component is held (held=())")
    zeros = np.zeros((N, d))
    load_, motion_ = (arrays[0] if arrays[0] is not None else zeros), (arrays[1] if arrays[1] is not None else zeros)
    refs = arrays[2] if arrays[2] is not None else np.zeros((N, m))
    return load_, motion_, refs, mask


def grasp_sliding(grasp, load=None, *, object_motion=None, joint_references=None, held=None, model="ellipse",
                  mu=None, m_max=None, stiffness: str = "exact", tol: float = 1e-9,
                  max_evaluations: int = MAX_EVALUATIONS) -> GraspSliding:
    """Which contacts of a grasp slide, and how the object moves, along a quasistatic path (module docstring).

    Parameters
    ----------
    grasp : pingrasp.Grasp (or from ``Grasp.from_matrices``; its K_J is then zero unless derivatives were given).
    load : (N, d) load samples f_b on the object (B coordinates, about B's origin; d = 6, planar 3), straight
        between samples; the first sample is usually zero (the nominal grasp). Default zero.
    object_motion : (N, d) prescribed object displacement samples δx_b for the ``held`` components.
    joint_references : (N, m) servo reference offsets from the nominal over ``grasp.joint_names`` (moving fingers).
    held : object components ("x", "y", "z", "rx", "ry", "rz"; planar "x", "y", "rz") that follow
        ``object_motion`` (default: all of them when ``object_motion`` is given, none otherwise): a support or
        fixture. The others carry ``load``.
    model, mu, m_max : the friction surfaces of soft and complete contacts, as for ``pg.max_load`` ("ellipse",
        "linearized", "decoupled", "cone"; point contacts always use the cone).
    stiffness : "exact" (K_e and the exact contact force changes, the multipliers λ), "first_order" (K_b with
        eq. 4.5: K_J = 0) or "eq4.5" (K_e for the object, eq. 4.5 for the contacts: ``pg.max_load``'s model).
    tol : relative tolerance of the integration (in [1e-13, 1e-3]).
    max_evaluations : budget of state evaluations for the whole run (each a few small dense solves): a run that
        spends it stops with status "failed", a message and a GraspWarning, the later samples NaN.
    """
    setup = grasp_setup(grasp)
    fr = friction_parameters(grasp, setup, model, mu, m_max)
    d, axes = setup.d, OBJECT_AXES[setup.d]
    load_, motion_, refs, mask = _inputs(None, d, grasp.n_joints, load, object_motion, joint_references, held, axes)
    if not isinstance(stiffness, str) or stiffness not in STIFFNESS:
        raise InvalidGraspError(f"stiffness must be one of {', '.join(map(repr, STIFFNESS))}, got {stiffness!r}")
    tol = check_number(tol, "tol", minimum=1e-13, maximum=1e-3)
    max_evaluations = check_count(max_evaluations, "max_evaluations", minimum=1)
    mdl = Model(grasp, stiffness, mask, load_, motion_, refs)
    const = grasp.contact_matrices
    P = const.P if grasp.planar else np.eye(6 * len(setup.kinds))
    E = (P @ const.H.T).reshape(len(setup.kinds), d, mdl.n)
    faces = Faces(setup, fr, E)
    run = GraspRun(mdl, faces, setup.f0, E, tol, max_evaluations)
    _check_start(run)
    res = _result(run.run(), setup, tuple(a for a, h in zip(axes, mask) if h), fr.model, stiffness)
    if res.status not in ("ok", "collapsed"):
        warnings.warn(f"grasp_sliding: {res.message}", GraspWarning, stacklevel=2)
    return res


def _check_start(run: GraspRun) -> None:
    phi = run.evaluate(np.zeros(run.m.n), 0, 0.0)[5]
    bad = np.flatnonzero(phi > 1e-9 * run.face_scale)
    if bad.size:
        i = int(run.faces.contact[bad[0]])
        raise InvalidGraspError(f"at the first sample contact {i} is already outside its friction surface: start the "
                                "path from a load the grasp holds (e.g. zero)")


def _result(run: GraspRun, setup, held, model, stiffness) -> GraspSliding:
    N, n_c, d = run.N, len(setup.kinds), setup.d
    m = run.m.m
    out = {k: np.full(shape, np.nan) for k, shape in (
        ("load", (N, d)), ("dx_b", (N, d)), ("forces", (N, n_c, d)), ("slip", (N, n_c, d)),
        ("slip_rate", (N, n_c, d)), ("object_rate", (N, d)), ("joint_deflection", (N, m)), ("equilibrium", (N,)))}
    sliding = np.zeros((N, n_c), dtype=bool)
    E = run.E
    for i, (sigma, x, fb, th, lam, F, sl, dsig, dx) in enumerate(run.rows):
        out["load"][i], out["dx_b"][i], out["forces"][i] = fb, x, F
        out["slip"][i] = np.einsum("idn,n->id", E, sigma)
        out["slip_rate"][i], out["object_rate"][i] = np.einsum("idn,n->id", E, dsig), dx
        out["joint_deflection"][i], sliding[i] = th, sl
        res = fb - run.m.W_xx @ x - run.m.W_tx.T @ th + run.m.D.T @ lam
        out["equilibrium"][i] = np.linalg.norm(res) / max(np.linalg.norm(fb) + np.abs(lam).sum() + run.scale.max(), 1e-300)
    il, im, i_n, imn = setup.idx
    F = out["forces"]
    fn = F[..., i_n]
    zero = np.zeros(F.shape[:-1])
    fl = np.stack([F[..., il], F[..., im] if im is not None else zero, F[..., imn] if imn is not None else zero], -1)
    alpha = np.zeros((N, n_c))
    for i in range(len(run.rows)):
        phi = run.faces.evaluate(F[i])[0]
        for j, (c, _, _) in enumerate(run.faces.faces):
            mu = run.faces.mu[c]
            alpha[i, c] = max(alpha[i, c], (phi[j] + mu * fn[i, c]) / (mu * fn[i, c]) if fn[i, c] > 0 else np.inf)
    alpha[len(run.rows):] = np.nan
    alpha[:len(run.rows)][fn[:len(run.rows)] <= 0] = np.inf
    events = [GraspSlideEvent(int(s), float(t), k, c) for s, t, k, c in run.events]
    first = next((e for e in events if e.kind == "slip"), None)
    onset_load = None
    if first is not None:
        seg, u = first.index, first.tau - first.index
        onset_load = run.m.state(np.zeros(run.m.n), seg, u)[1] if not any(
            e.kind == "slip" and e.tau < first.tau for e in events) else None
    msg = (f"{N} samples, {len(events)} events ({sum(e.kind == 'slip' for e in events)} slip); "
           f"{run.n_integrated} sliding stretches integrated")
    if run.notes:
        msg += "; " + "; ".join(run.notes)
    return GraspSliding(
        load=out["load"], dx_b=out["dx_b"], forces=F, normal_force=fn, friction_load=fl, alpha=alpha, sliding=sliding,
        slip=out["slip"], slip_rate=out["slip_rate"], object_rate=out["object_rate"],
        joint_deflection=out["joint_deflection"], equilibrium=out["equilibrium"], events=events,
        onset_tau=None if first is None else first.tau, onset_contact=None if first is None else first.contact,
        onset_load=onset_load, collapse_twist=run.collapse_twist, held=held, contacts=setup.labels, model=model,
        stiffness=stiffness, status=run.status, message=msg)
