"""Prediction on a sphere (or a plane) of a point or soft finger driven through a stiffness (§5.2.5, Ex. 5.5):
``pg.slide_on_surface``.

The planning problem on a sphere is :func:`pingrasp.plan_sphere_slide`; this is the prediction problem: given
the frame's motion r_e(τ) (and, for a soft finger, its rotation φ_e(τ) about the contact normal) find the
contact's motion r(τ) on the surface and the loads. The spring acts in world axes,

    w = (f, [m_n]) = K(τ) (r_e(τ) − r, [φ_e(τ) − φ]),                                        (eq. 5.31)

with K over (x, y, z[, θ_n]) constant (a Cartesian stiffness held fixed in the world: App. C.2's second case) or
given per reference sample (linear in between: e.g. a stiffness held constant in the moving contact frame,
App. C.2's first case, rotated into world axes at each sample; eq. 5.21 with Ξ(τ)). φ is the fingertip's
accumulated rotation about the contact normal (∫ω_n dτ, relative to the object). The normal force is whatever
the spring's normal deflection gives (the frame runs inside the object), so it changes with the contact's
position; the limit surface scales with it at fixed λ = m_max/(μ f_n) (SPEC §6), λ taken at the start.

Point fingers use the Coulomb circle; soft fingers the ellipse (eq. 5.32) or the exact surface of a uniform
pressure (``model="exact"``, ``surfaces.Meridian``). The linearized surface's edges and vertices need the
sweeping process of ``linearized.py``, which is written for a plane and a constant stiffness: it is not offered
here. The simulation is :class:`pingrasp.sliding.surface_flow.FlowRun` (events inside segments, integrated
sliding with error estimates). With a plane, a constant K and no normal–tangential coupling it is
:func:`pingrasp.slide` (the tests check that).

Examples
--------
A point finger dragged over a sphere of radius 5 cm by a frame 2 mm inside it (k = 200 N/m, μ = 0.5):

>>> import numpy as np, pingrasp as pg
>>> R = 0.05
>>> a = np.radians(np.linspace(0, 30, 7))
>>> ref = (R - 0.002) * np.stack([np.sin(a), np.zeros(7), np.cos(a)], 1)
>>> tr = pg.slide_on_surface(200.0 * np.eye(3), ref, pg.Sphere([0, 0, 0], R), 0.5)
>>> tr.status, tr.sliding.tolist()        # slips 1.2° into the first 5° step (stretch μ f_n/k = 1 mm)
('ok', [False, True, True, True, True, True, True])
>>> float(np.abs(np.linalg.norm(tr.r, axis=1) - R).max()) < 1e-12, round(float(tr.f_n[-1]), 3)
(True, 0.402)

Sliding, the contact trails the frame by Δφ with R·Δφ ≈ 1 mm, so f_n = k(R − |r_e| cos Δφ) is a little above
k · 2 mm.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import GraspWarning, InvalidGraspError
from ..results import Result, freeze
from ..io.arguments import check_count, check_number
from ..validation import check_array, check_positive_definite, check_vector
from .inputs import positive, soft_surface
from .single import SlideEvent
from .surface_flow import MAX_EVALUATIONS, FlowRun, Geometry, outside_friction_note
from .surfaces import Circle

__all__ = ["slide_on_surface", "SurfaceSlide"]


@dataclass(frozen=True, eq=False)
class SurfaceSlide(Result):
    """Result of :func:`slide_on_surface`, sampled at the reference samples (the state arriving at each sample).

    Attributes
    ----------
    r : (N, k) contact point (x, y, z) on the surface [and the fingertip's rotation φ about the normal].
    load : (N, k) w = (f_x, f_y, f_z[, m_n]): the force by the finger on the object (world) [and its moment
        about the normal].
    f_n : (N,) normal force n·f; normal : (N, 3) the surface normal at r (into the object).
    friction_load : (N, 2 or 3) (|f_t|, 0[, m_n]), the load the limit surface sees.
    sliding : (N,) bool; twist : (N, k) slip rate dr/dτ (along the normal of the kinetic surface).
    alpha : (N,) gauge of the friction load on the static surface (μ_s f_n).
    error : (N,) error estimate of r (integrated stretches); events : list of SlideEvent (index, kind, r, r_e);
    event_tau (n_events,), event_load (n_events, k); reference (N, k); stiffness (k, k) or (N, k, k);
    surface : "plane" | "sphere"; model, mu, mu_k, lam; status ("ok", "separated", "unstable", "failed"),
    message.
    """

    r: np.ndarray
    load: np.ndarray
    f_n: np.ndarray
    normal: np.ndarray
    friction_load: np.ndarray
    sliding: np.ndarray
    twist: np.ndarray
    alpha: np.ndarray
    error: np.ndarray
    events: list
    event_tau: np.ndarray
    event_load: np.ndarray
    reference: np.ndarray
    stiffness: np.ndarray
    surface: str
    model: str
    mu: float
    mu_k: float
    lam: float | None
    status: str
    message: str


class SpringLaw:
    """w = K(τ)(r_e(τ) − y): the state y is the contact point (and φ); K linear between samples."""

    def __init__(self, geometry: Geometry, K: np.ndarray, ref: np.ndarray):
        self.geo, self.ref = geometry, ref
        N, k = ref.shape
        self.per_sample = K.ndim == 3
        Ks = K if self.per_sample else np.broadcast_to(K, (N, k, k))
        # per segment (a single sample is one degenerate segment): start values and slopes
        self.K0 = np.array(Ks[:-1] if N > 1 else Ks)
        self.dK = np.diff(Ks, axis=0) if N > 1 else np.zeros((1, k, k))
        self.r0 = ref[:-1] if N > 1 else ref
        self.dref = np.diff(ref, axis=0) if N > 1 else np.zeros((1, k))
        self.K = K
        self.fixed_when_stuck, self.affine = True, not self.per_sample
        L = max(float(np.ptp(ref[:, :3], axis=0).max()), float(np.abs(ref[:, :3]).max()), 1e-3)
        self.state_scale = np.array([L] * 3 + [1.0] * (k - 3))
        self.Y, self.zero = np.eye(k), np.zeros(k)

    def at(self, y, seg, u, rates):
        d = self.dref[seg]
        K = self.K0[seg] + u * self.dK[seg] if self.per_sample else self.K0[seg]
        delta = self.r0[seg] + u * d - y
        w = K @ delta
        if not rates:
            return y[:3], w, None, None, None, None
        dw = K @ d + self.dK[seg] @ delta if self.per_sample else K @ d
        return y[:3], w, dw, K, self.zero, self.Y

    def project(self, y):
        out = np.array(y, dtype=float)
        out[:3] = self.geo.project(out[:3])
        return out


def _stiffness(stiffness, N: int, k: int) -> np.ndarray:
    K = check_array(stiffness, "stiffness")
    if K.shape == (k, k):
        return check_positive_definite(K, "stiffness")
    if K.shape == (N, k, k):
        for i in range(N):
            check_positive_definite(K[i], f"stiffness[{i}]")
        return 0.5 * (K + np.swapaxes(K, 1, 2))
    raise InvalidGraspError(f"stiffness must be ({k}, {k}) or ({N}, {k}, {k}) over (x, y, z{', theta_n' * (k == 4)}) "
                            f"in world axes, got shape {K.shape}")


def settle(law: SpringLaw, geometry: Geometry, y_guess: np.ndarray) -> np.ndarray:
    """The contact state at the first sample with no friction load: x on S with K(r_e − x) along the normal
    (and m_n = 0): where a frictionless contact would rest."""
    from scipy.optimize import least_squares

    def res(z):
        y = law.project(z)
        x, w = law.at(y, 0, 0.0, False)[:2]
        n = geometry.normal(x)
        f_t = w[:3] - (n @ w[:3]) * n
        return np.concatenate([f_t, w[3:]]) / max(np.linalg.norm(w), 1e-300)

    sol = least_squares(res, law.project(y_guess), xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return law.project(sol.x)


def slide_on_surface(stiffness, reference, surface, mu, mu_k=None, m_max=None, model="ellipse", start=None, *,
                     tol: float = 1e-9, max_evaluations: int = MAX_EVALUATIONS) -> SurfaceSlide:
    """Prediction for a point or soft finger on a sphere or a plane (§5.2.5, Ex. 5.5): the contact's motion.

    Parameters
    ----------
    stiffness : (k, k) or (N, k, k) symmetric PD stiffness in world axes over (x, y, z) (point finger, k = 3) or
        (x, y, z, θ_n) (soft finger, k = 4; θ_n the rotation about the contact normal), N/m, N, N·m/rad.
    reference : (N, k) frame samples (r_e[, φ_e]), straight segments between samples (m, rad): r_e inside the
        object by the spring's normal deflection.
    surface : ``pingrasp.Sphere(center, radius)`` (the finger outside it) or ``pingrasp.sliding.Plane(point,
        normal)`` (normal into the object).
    mu, mu_k : static and kinetic coefficients (mu_k ≤ mu; default mu); m_max : soft finger: torsion limit under
        ``mu`` at the start's normal force (λ = m_max/(μ f_n) is then held fixed); model : "ellipse" | "exact".
    start : (k,) the contact state at the first sample (projected onto the surface); default: where a
        frictionless contact would rest under the first frame sample (zero friction load).
    tol : relative tolerance of the integration, in [1e-13, 1e-3].
    max_evaluations : budget of the run (evaluations of the spring law); a run that spends it ends with status
        "failed" and NaN samples after the point reached.

    Returns
    -------
    SurfaceSlide
    """
    ref = check_array(reference, "reference")
    if ref.ndim != 2 or ref.shape[1] not in (3, 4) or ref.shape[0] < 1:
        raise InvalidGraspError(f"reference must be an (N, 3) (point finger) or (N, 4) (soft finger) array of frame "
                                f"samples, got shape {ref.shape}")
    N, k = ref.shape
    K = _stiffness(stiffness, N, k)
    geo = Geometry(surface)
    mus = positive(mu, "mu")
    muk = mus if mu_k is None else positive(mu_k, "mu_k")
    if muk > mus * (1 + 1e-12):
        raise InvalidGraspError(f"mu_k (kinetic, {muk:g}) must not exceed mu (static, {mus:g})")
    muk = min(muk, mus)
    tol = check_number(tol, "tol", minimum=1e-13, maximum=1e-3)
    max_evaluations = check_count(max_evaluations, "max_evaluations", minimum=1, maximum=10 ** 9)
    law = SpringLaw(geo, K, ref)
    y0 = settle(law, geo, ref[0]) if start is None else law.project(check_vector(start, "start", k))
    fn0 = float(geo.normal(y0[:3]) @ law.at(y0, 0, 0.0, False)[1][:3])
    if fn0 <= 0:
        raise InvalidGraspError("the first reference sample does not press the contact onto the surface (normal force "
                                f"{fn0:.4g} N at the start): put the frame inside the object")
    lam = None
    if k == 3:
        if m_max is not None:
            warnings.warn("m_max is ignored for a point finger (k = 3: Coulomb circle)", GraspWarning, stacklevel=2)
        surf = Circle()
    else:
        if m_max is None:
            raise InvalidGraspError("m_max is required for a soft finger (k = 4); it sets lambda = m_max/(mu f_n)")
        if model == "linearized":
            raise InvalidGraspError("model 'linearized' is not supported on a curved surface (its edges need the "
                                    "plane's sweeping process): use 'ellipse' or 'exact', or pg.slide on a plane")
        lam = positive(m_max, "m_max") / (mus * fn0)
        surf = soft_surface(model, lam, mus, fn0)
    run = FlowRun(law, geo, surf, mus, muk, N, tol, max_evaluations).run(y0)
    return _result(run, law, geo, ref, K, surf, mus, muk, lam)


def _result(run: FlowRun, law: SpringLaw, geo: Geometry, ref, K, surf, mus, muk, lam) -> SurfaceSlide:
    N, k = ref.shape
    m = len(run.rows)
    Y = np.full((N, k), np.nan)
    S, E = np.zeros(N, dtype=bool), np.full(N, np.nan)
    T = np.full((N, k), np.nan)
    for i, (y, sl, tw, err) in enumerate(run.rows):
        Y[i], S[i], T[i], E[i] = y, sl, tw, err
    W = np.full((N, k), np.nan)
    nrm = np.full((N, 3), np.nan)
    fn = np.full(N, np.nan)
    fl = np.full((N, surf.k), np.nan)
    alpha = np.full(N, np.nan)
    for i in range(m):
        seg, u = (i, 0.0) if i < N - 1 else (N - 2, 1.0)
        x, w = law.at(Y[i], max(seg, 0), u if N > 1 else 0.0, False)[:2]
        W[i] = w
        phi, fn[i], nrm[i], _, _, f_t = run.friction(x, w, mus)
        ft = float(np.linalg.norm(f_t))
        fl[i] = [ft, 0.0, w[3]] if k == 4 else [ft, 0.0]
        alpha[i] = float(surf.gauge(fl[i])) / (mus * fn[i])
    ev = [SlideEvent(e.index, e.kind, freeze(e.y.copy()), freeze(law.r0[e.index] + e.u * law.dref[e.index]))
          for e in run.events]
    n_slip = sum(e.kind == "slip" for e in run.events)
    msg = (f"{N} samples on a {geo.kind}, {len(run.events)} events ({n_slip} slip); {run.n_integrated} stretches "
           f"integrated (largest error estimate {run.max_error:.3g} m)")
    if run.notes:
        msg += "; " + "; ".join(run.notes)
    status, outside = run.status, outside_friction_note(alpha)
    if outside is not None and status == "ok":
        status, msg = "failed", msg + "; " + outside
    if status != "ok":
        warnings.warn(f"slide_on_surface: {msg}", GraspWarning, stacklevel=3)
    return SurfaceSlide(
        r=Y, load=W, f_n=fn, normal=nrm, friction_load=fl, sliding=S, twist=T, alpha=alpha, error=E, events=ev,
        event_tau=np.array([e.index + e.u for e in run.events], dtype=float),
        event_load=np.array([e.w for e in run.events], dtype=float).reshape(-1, k), reference=ref, stiffness=K,
        surface=geo.kind, model="circle" if k == 3 else surf.name, mu=mus, mu_k=muk, lam=lam, status=status,
        message=msg)
