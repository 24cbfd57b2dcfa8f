"""Closed-form friction-load norms of the thesis's contact models, and their limits along a ray.

At fixed μ and λ (SPEC §6: each limit surface scales with its normal force), the four closed-form
models of eqs. 4.1–4.4 are all of the form

    ν(ℓ) ≤ μ f_n,     ℓ = (f_l, f_m, m_n),   a = 1/λ = μ f_n⁰ / m_max   (the thesis's A, eq. 4.4)

with a *friction-load norm* ν that does not depend on f_n:

==============  =================================  ======================
model           ν(ℓ)                               thesis
==============  =================================  ======================
``cone``        ‖f_t‖                              eq. 4.1 (point contact)
``decoupled``   max(‖f_t‖, a|m_n|)                 eq. 4.2
``ellipse``     √(‖f_t‖² + (a m_n)²)               eq. 4.3
``linearized``  ‖f_t‖ + a|m_n|                     eqs. 4.4, 4.11
==============  =================================  ======================

(‖f_t‖ = √(f_l² + f_m²).) With a = 0 every model reduces to the cone, which is how point contacts
are handled. The worst-case-finger measure is α = ν(ℓ)/(μ f_n) (eqs. 4.9, 4.12) and the potential
of the progression measure is V = ν(ℓ) − μ f_n = μ f_n (α − 1) (eqs. 4.13, 4.21).

Along a ray of loads the contact force is affine in the load factor t, ℓ(t) = ℓ₀ + t ℓ₁ and
f_n(t) = n₀ + t n₁, so the largest admissible t solves ν(ℓ₀ + t ℓ₁) ≤ μ (n₀ + t n₁): one convex
condition in one variable. Every model above is a Euclidean norm of an affine function bounded by
an affine function, or an intersection of such conditions (|m| = max(m, −m)), so each limit is the
root of a quadratic (:func:`ray_limit`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["MODELS", "friction_norm", "friction_norm_derivative", "friction_norm_gradient",
           "friction_norm_hessian", "dual_friction_norm", "ray_limit"]

#: The closed-form models of thesis eqs. 4.1–4.4 (point contacts always use "cone").
MODELS = ("cone", "decoupled", "ellipse", "linearized")

_RTOL = 1e-12


def friction_norm(model: str, f_l, f_m, m_n, a) -> np.ndarray:
    """ν(ℓ) of the table in the module docstring, broadcast over all arguments.

    Examples
    --------
    Example 4.3's left finger after the load (f_l = −0.75, m_n = 0.1 in thesis axes, A = 3, μ f_n = 1.05):

    >>> float(friction_norm("linearized", -0.75, 0.0, 0.1, 3.0)) / 1.05   # α₁ of Table 4.3
    1.0
    """
    ft = np.hypot(f_l, f_m)
    am = np.abs(np.multiply(a, m_n))
    if model == "cone":
        return ft + 0.0 * am
    if model == "linearized":
        return ft + am
    if model == "ellipse":
        return np.hypot(ft, am)
    if model == "decoupled":
        return np.maximum(ft, am)
    raise ValueError(f"unknown friction model {model!r}")


def _abs_derivative(x, dx, tol):
    """One-sided derivative of |x| along dx: sgn(x) dx, or |dx| where x = 0."""
    return np.where(np.abs(x) > tol, np.sign(x) * dx, np.abs(dx))


def _norm_derivative(f_l, f_m, df_l, df_m, tol):
    """One-sided derivative of ‖(f_l, f_m)‖ along (df_l, df_m)."""
    ft = np.hypot(f_l, f_m)
    safe = np.where(ft > tol, ft, 1.0)
    return np.where(ft > tol, (f_l * df_l + f_m * df_m) / safe, np.hypot(df_l, df_m))


def friction_norm_derivative(model: str, load, dload, a, tol) -> np.ndarray:
    """The one-sided directional derivative ν′(ℓ; δℓ), first order and positively homogeneous in δℓ.

    This is the first-order term of eqs. 4.15/4.23: f·δf/‖f‖ for the tangential force (‖δf_t‖ where
    f_t = 0), and a·sgn(m_n) δm_n for the torsion (a|δm_n| where m_n = 0, as eq. 4.23 gives there).
    ``load`` and ``dload`` are (…, 3) arrays (f_l, f_m, m_n); ``tol`` (broadcastable to ``load[..., 0]``)
    decides which components count as zero.
    """
    f_l, f_m, m = load[..., 0], load[..., 1], load[..., 2]
    df_l, df_m, dm = dload[..., 0], dload[..., 1], dload[..., 2]
    dft = _norm_derivative(f_l, f_m, df_l, df_m, tol)
    if model == "cone":
        return dft
    am, adm = a * m, a * dm
    if model == "linearized":
        return dft + _abs_derivative(am, adm, tol)
    ft = np.hypot(f_l, f_m)
    if model == "ellipse":
        nu = np.hypot(ft, am)
        safe = np.where(nu > tol, nu, 1.0)
        return np.where(nu > tol, (f_l * df_l + f_m * df_m + am * adm) / safe,
                        np.sqrt(df_l ** 2 + df_m ** 2 + adm ** 2))
    if model == "decoupled":
        dam = _abs_derivative(am, adm, tol)
        aam = np.abs(am)
        return np.where(ft > aam + tol, dft, np.where(aam > ft + tol, dam, np.maximum(dft, dam)))
    raise ValueError(f"unknown friction model {model!r}")


def friction_norm_gradient(model: str, load, a, tol) -> tuple[np.ndarray, np.ndarray]:
    """(∇ν(ℓ), nonsmooth): the gradient of ν at ℓ ((…, 3) in (f_l, f_m, m_n)), and where ν has no
    gradient (f_t = 0, or m_n = 0 for the models with |m_n|, or the decoupled model's corner) the
    element of least norm of its subdifferential, flagged ``nonsmooth``."""
    f_l, f_m, m = load[..., 0], load[..., 1], load[..., 2]
    ft = np.hypot(f_l, f_m)
    ft_safe = np.where(ft > tol, ft, 1.0)
    g_t = np.stack([np.where(ft > tol, f_l / ft_safe, 0.0), np.where(ft > tol, f_m / ft_safe, 0.0)], axis=-1)
    a = np.broadcast_to(a, ft.shape)
    am = a * m
    torsion = a > 0
    g_m = np.where(np.abs(am) > tol, a * np.sign(m), 0.0)
    kink_t = ft <= tol
    kink_m = torsion & (np.abs(am) <= tol)
    if model == "cone":
        return np.concatenate([g_t, np.zeros(ft.shape + (1,))], axis=-1), kink_t
    if model == "linearized":
        return np.concatenate([g_t, g_m[..., None]], axis=-1), kink_t | kink_m
    if model == "ellipse":
        nu = np.hypot(ft, am)
        safe = np.where(nu > tol, nu, 1.0)
        g = np.stack([f_l / safe, f_m / safe, a * am / safe], axis=-1)
        return np.where((nu > tol)[..., None], g, 0.0), nu <= tol
    if model == "decoupled":
        aam = np.abs(am)
        g1 = np.concatenate([g_t, np.zeros(ft.shape + (1,))], axis=-1)
        g2 = np.concatenate([np.zeros(ft.shape + (2,)), g_m[..., None]], axis=-1)
        tie = np.abs(ft - aam) <= tol
        # least-norm point of the segment [g1, g2] (the subdifferential of the max at a tie)
        d = g2 - g1
        dd = np.einsum("...k,...k->...", d, d)
        tau = np.clip(-np.einsum("...k,...k->...", g1, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        g_tie = g1 + tau[..., None] * d
        g = np.where((ft > aam)[..., None], g1, g2)
        return np.where(tie[..., None], g_tie, g), tie | (kink_t & (ft >= aam)) | (kink_m & (aam >= ft))
    raise ValueError(f"unknown friction model {model!r}")


def friction_norm_hessian(model: str, load, a, tol) -> np.ndarray:
    """∇²ν(ℓ) (…, 3, 3) where ν is smooth: (I − ẑẑᵀ)/‖z‖ pulled back through the weights of the Euclidean part
    (z = f_t for the cone, the linearized model and the decoupled model's force branch; z = (f_t, a m_n) for the
    ellipse); |m_n| and the decoupled torsion branch are piecewise linear (zero). Zero where ‖z‖ = 0."""
    load = np.asarray(load, dtype=float)
    a = np.broadcast_to(np.asarray(a, dtype=float), load.shape[:-1])
    w = np.stack([np.ones_like(a), np.ones_like(a), a if model == "ellipse" else np.zeros_like(a)], -1)
    z = w * load
    nz = np.sqrt(np.einsum("...k,...k->...", z, z))
    safe = np.where(nz > tol, nz, 1.0)
    zh = z / safe[..., None]
    eye = np.eye(3) * (w[..., :, None] > 0) * (w[..., None, :] > 0)
    H = w[..., :, None] * (eye - zh[..., :, None] * zh[..., None, :]) * w[..., None, :] / safe[..., None, None]
    H = np.where((nz > tol)[..., None, None], H, 0.0)
    if model == "decoupled":
        torsion_active = np.abs(a * load[..., 2]) > np.hypot(load[..., 0], load[..., 1])
        H = np.where(torsion_active[..., None, None], 0.0, H)
    elif model not in MODELS:
        raise ValueError(f"unknown friction model {model!r}")
    return H


def dual_friction_norm(model: str, v_l, v_m, v_m_n, a) -> np.ndarray:
    """ν*(v) = max{v·ℓ : ν(ℓ) ≤ 1}, the support function of the unit friction set (used by the grasp
    quality metrics). Torsion directions are unbounded when a = 0 (cone: ν ignores m_n); the caller
    only passes v_m_n = 0 there."""
    vt = np.hypot(v_l, v_m)
    am = np.abs(v_m_n)
    a = np.asarray(a, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam_v = np.where(a > 0, am / np.where(a > 0, a, 1.0), np.where(am > 0, np.inf, 0.0))
    if model == "cone":
        return vt
    if model == "linearized":      # ν = ‖f_t‖ + a|m|  ->  ν* = max(‖v_t‖, |v_m|/a)
        return np.maximum(vt, lam_v)
    if model == "ellipse":         # ν = ‖(f_t, a m)‖  ->  ν* = ‖(v_t, v_m/a)‖
        return np.hypot(vt, lam_v)
    if model == "decoupled":       # ν = max(‖f_t‖, a|m|)  ->  ν* = ‖v_t‖ + |v_m|/a
        return vt + lam_v
    raise ValueError(f"unknown friction model {model!r}")


# ---------------------------------------------------------------------------------------------
# limits along a ray
# ---------------------------------------------------------------------------------------------

def _linear_limit(c, e):
    """sup{t ≥ 0 : c + t e ≥ 0} (0 when c < 0 already, inf when e ≥ 0)."""
    c, e = np.broadcast_arrays(np.asarray(c, float), np.asarray(e, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(e < 0, -c / np.where(e < 0, e, -1.0), np.inf)
    feasible = c >= -_RTOL * np.abs(c)
    return np.where(feasible, np.maximum(t, 0.0), 0.0)


def _norm_affine_limit(p, q, c, e):
    """sup{t ≥ 0 : ‖p + t q‖ ≤ c + t e} for (…, k) vectors p, q and (…) scalars c, e; 0 if t = 0 fails.

    φ(t) = ‖p + t q‖ − (c + t e) is convex with φ(0) ≤ 0, so the admissible set is an interval [0, t*]:
    t* is the root where φ crosses zero upward, which is the upward root of
    Q(t) = ‖p + t q‖² − (c + t e)² = A t² + B t + C on the nappe c + t e ≥ 0, or the apex t = −c/e.
    """
    A = np.einsum("...k,...k->...", q, q) - e * e
    B = 2.0 * (np.einsum("...k,...k->...", p, q) - c * e)
    pp = np.einsum("...k,...k->...", p, p)
    C = pp - c * c
    scale = np.maximum(pp, c * c)
    feasible = (c >= 0) & (C <= 1e-12 * scale)
    disc = B * B - 4.0 * A * C
    sq = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # upward root (Q' > 0): (−B + √disc)/(2A), in the cancellation-free form for B > 0
        r_big = (-B + sq) / (2.0 * A)
        r_small = 2.0 * C / (-B - sq)
        r = np.where(B > 0, r_small, r_big)
        r = np.where(A == 0, np.where(B > 0, -C / np.where(B > 0, B, 1.0), np.inf), r)
    r = np.where(np.isnan(r), np.inf, r)
    lhs = c + e * np.where(np.isfinite(r), r, 0.0)
    valid = (disc > 0) & np.isfinite(r) & (lhs > 1e-9 * (np.abs(c) + np.abs(e * np.where(np.isfinite(r), r, 0.0))))
    t = np.where(valid, np.maximum(r, 0.0), np.inf)
    # one Newton step on φ itself: the quadratic's root loses half the digits where disc ≈ 0 (rays that pass near
    # the cone's apex); where ‖p + t q‖ ≈ 0 the apex value −c/e below is the accurate one
    tf = np.where(np.isfinite(t), t, 0.0)
    v = p + tf[..., None] * q
    nv = np.sqrt(np.einsum("...k,...k->...", v, v))
    dphi = np.einsum("...k,...k->...", v, q) / np.where(nv > 0, nv, 1.0) - e
    good = np.isfinite(t) & (t > 0) & (nv > 1e-6 * (np.abs(c) + np.abs(e * tf))) & (dphi > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_new = tf - (nv - c - e * tf) / np.where(good, dphi, 1.0)
    t = np.where(good & (t_new >= 0), t_new, t)
    # no friction load at all (p = q = 0, e.g. frictionless contacts): only the normal force limits
    none = (pp == 0) & (np.einsum("...k,...k->...", q, q) == 0)
    t = np.where(none, np.inf, t)
    t = np.minimum(t, _linear_limit(c, e))
    return np.where(feasible, t, 0.0)


def ray_limit(model: str, load0, load1, n0, n1, mu, a) -> tuple[np.ndarray, np.ndarray]:
    """Largest t ≥ 0 with ν(ℓ₀ + t ℓ₁) ≤ μ (n₀ + t n₁) for one of :data:`MODELS`, and whether that limit
    is a separation (the normal force reaches zero there) rather than a slip.

    ``load0``, ``load1``: (…, 3) friction loads (f_l, f_m, m_n) at t = 0 and per unit t; ``n0``, ``n1``,
    ``mu``, ``a``: (…) normal force, its rate, Coulomb coefficient and torsion coefficient a = 1/λ.
    Returns ``(t, separation)``; t = 0 if the contact is already outside its surface, inf if no t limits it.

    Examples
    --------
    A point contact at f = (0.2, 0, 1), μ = 0.5, loaded tangentially by (0.1, 0, 0) per unit t:
    (0.2 + 0.1 t) ≤ 0.5 gives t = 3.

    >>> t, sep = ray_limit("cone", np.array([0.2, 0, 0]), np.array([0.1, 0, 0]), 1.0, 0.0, 0.5, 0.0)
    >>> round(float(t), 12), bool(sep)
    (3.0, False)
    """
    load0, load1 = np.asarray(load0, float), np.asarray(load1, float)
    c, e = mu * np.asarray(n0, float), mu * np.asarray(n1, float)
    t_sep = _linear_limit(c, e)
    ft0, ft1 = load0[..., :2], load1[..., :2]
    am0, am1 = a * load0[..., 2], a * load1[..., 2]
    if model == "cone":
        t = _norm_affine_limit(ft0, ft1, c, e)
    elif model == "ellipse":
        t = _norm_affine_limit(np.concatenate([ft0, am0[..., None]], -1),
                               np.concatenate([ft1, am1[..., None]], -1), c, e)
    elif model == "linearized":    # ‖f_t‖ + a|m| ≤ μ f_n  ⇔  ‖f_t‖ ≤ μ f_n ∓ a m for both signs
        t = np.minimum(_norm_affine_limit(ft0, ft1, c - am0, e - am1),
                       _norm_affine_limit(ft0, ft1, c + am0, e + am1))
    elif model == "decoupled":
        t = np.minimum(_norm_affine_limit(ft0, ft1, c, e),
                       np.minimum(_linear_limit(c - am0, e - am1), _linear_limit(c + am0, e + am1)))
    else:
        raise ValueError(f"unknown friction model {model!r}")
    t = np.minimum(t, t_sep)
    separation = np.isfinite(t_sep) & (t >= t_sep * (1.0 - 1e-9))
    return t, separation
