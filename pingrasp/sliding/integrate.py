"""Numerical sliding between events where no closed form exists (smooth limit surfaces).

Along one straight frame motion r_e(U) = r_e(0) + U t̂ with the surface scale c(U) = μ f_n(U) = c₀ + ċ U
(affine: the normal force is taken linear between samples), the unit-surface load ℓ̃ = ℓ/c of a sliding contact
obeys (eq. 5.21 with normality and the consistency condition that ℓ̃ stays on the surface):

    dℓ̃/dU = z − μ K̃ n(ℓ̃),   z = K̃ t̂ − (ċ/c) ℓ̃,   μ = nᵀz / (nᵀK̃n) ≥ 0,   K̃ = K/c,        (B)

and dr/dU = μ n: the slip twist is along the outward normal n. The contact keeps sliding while nᵀz > 0 (the
frame pushes the load outward); the zero crossing of nᵀz is a "stick" event. With t̂ = 0 and ċ < 0, (B) is the
μ_s → μ_k drop at a fixed frame (the surface shrinking from the static to the kinetic one).

(B) is integrated by scipy's Radau IIA (order 5, stiffly accurate, L-stable: anisotropic stiffnesses make (B)
stiff) with the state projected radially onto the surface (ℓ̃/g̃(ℓ̃), exact for a gauge) where the right-hand
side is evaluated and at the output. The error is estimated a posteriori by a second integration with a
hundred times tighter tolerances; the finer solution is returned and the difference, mapped to r
(Δr = K⁻¹ c Δℓ̃), is reported as its error estimate (an over-estimate of the returned solution's error).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .surfaces import UnitSurface

__all__ = ["SmoothSlide", "integrate_smooth", "drop_smooth"]


@dataclass
class SmoothSlide:
    """Result of :func:`integrate_smooth`: loads ``lt`` (m, k) at the first m evaluation points (those before
    a stick event), ``U_stop`` (the stick event, or None), ``lt_end`` (at U_stop or U_end), ``error`` (m,) the
    estimated error of r, ``error_end``, ``ok`` and ``message`` (integrator failure)."""

    lt: np.ndarray
    U_stop: float | None
    lt_end: np.ndarray
    error: np.ndarray
    error_end: float
    ok: bool = True
    message: str = ""


def _rhs_factory(surf: UnitSurface, K: np.ndarray, t: np.ndarray, c0: float, dc: float):
    def project(y):
        g = float(surf.gauge(y))
        return y / g if g > 0 else y

    def terms(U, y):
        lt = project(y)
        c = c0 + dc * U
        Kt = K / c
        n = surf.normal(lt)
        z = Kt @ t - (dc / c) * lt
        Kn = Kt @ n
        return lt, n, z, Kn

    def rhs(U, y):
        lt, n, z, Kn = terms(U, y)
        mu = max(float(n @ z), 0.0) / float(n @ Kn)
        return z - mu * Kn

    def push(U, y):
        lt, n, z, Kn = terms(U, y)
        return float(n @ z) / (np.linalg.norm(n) * (np.linalg.norm(z) + 1e-300))

    push.terminal = True
    push.direction = -1
    return rhs, push, project


def _solve(surf, K, t, c0, dc, U_end, U_eval, lt0, rtol, stop):
    rhs, push, project = _rhs_factory(surf, K, t, c0, dc)
    scale = np.ones(surf.k) if surf.lam is None else np.array([1.0, 1.0, surf.lam])
    extra = len(U_eval) == 0 or U_eval[-1] < U_end
    t_eval = np.append(U_eval, U_end) if extra else U_eval
    sol = solve_ivp(rhs, (0.0, U_end), np.asarray(lt0, dtype=float), method="Radau", t_eval=t_eval,
                    events=push if stop else None, rtol=rtol, atol=rtol * scale)
    if sol.status == -1:
        return None, sol.message
    lt = np.array([project(y) for y in sol.y.T]).reshape(-1, surf.k)
    if stop and sol.t_events[0].size:
        U_stop = float(sol.t_events[0][0])
        lt_end = project(sol.y_events[0][0])
        lt = lt[t_eval[: lt.shape[0]] <= U_stop]
        lt = lt[: len(U_eval)]
    else:
        U_stop = None
        lt_end = lt[-1]
        lt = lt[: len(U_eval)]
    return (lt, U_stop, lt_end), ""


def integrate_smooth(surf: UnitSurface, K: np.ndarray, t: np.ndarray, c0: float, dc: float, U_end: float,
                     U_eval: np.ndarray, lt0: np.ndarray, tol: float = 1e-8, stop: bool = True) -> SmoothSlide:
    """Integrate (B) from U = 0 (load ``lt0`` on the unit surface) to ``U_end``; loads at ``U_eval``
    (increasing, within [0, U_end]). ``stop``: end at a stick event (nᵀz ↓ 0)."""
    U_eval = np.asarray(U_eval, dtype=float)
    coarse, msg = _solve(surf, K, t, c0, dc, U_end, U_eval, lt0, tol, stop)
    fine, msg2 = _solve(surf, K, t, c0, dc, U_end, U_eval, lt0, tol * 1e-2, stop)
    if fine is None:
        k = surf.k
        return SmoothSlide(np.zeros((0, k)), None, np.asarray(lt0, dtype=float), np.zeros(0), np.inf, False,
                           f"Radau integration failed: {msg2}")
    lt, U_stop, lt_end = fine
    Kinv = np.linalg.inv(K)
    c = c0 + dc * U_eval[: lt.shape[0]]
    if coarse is not None and coarse[0].shape == lt.shape:
        err = np.linalg.norm((coarse[0] - lt) @ Kinv.T, axis=1) * c
    else:                                   # the two runs disagree on the stick event: report the whole jump
        err = np.full(lt.shape[0], np.nan)
    c_end = c0 + dc * (U_stop if U_stop is not None else U_end)
    err_end = (float(np.linalg.norm(Kinv @ (coarse[2] - lt_end)) * c_end)
               if coarse is not None and (coarse[1] is None) == (U_stop is None) else np.nan)
    if np.isnan(err_end) or np.isnan(err).any():
        return SmoothSlide(lt, U_stop, lt_end, np.nan_to_num(err, nan=np.inf), np.inf, True,
                           "the stick event moved between the two tolerances")
    return SmoothSlide(lt, U_stop, lt_end, err, err_end)


def drop_smooth(surf: UnitSurface, K: np.ndarray, l0: np.ndarray, c_start: float, c_end: float,
                tol: float = 1e-8) -> tuple[np.ndarray, float]:
    """The μ_s → μ_k drop at a fixed frame on a smooth surface: (B) with t̂ = 0 while the scale falls from
    ``c_start`` (ℓ₀ on that surface) to ``c_end``. Returns (ℓ at the end, its error estimate in r)."""
    lt0 = np.asarray(l0, dtype=float) / c_start
    res = integrate_smooth(surf, K, np.zeros(surf.k), c_start, c_end - c_start, 1.0, np.zeros(0), lt0, tol,
                           stop=False)
    return res.lt_end * c_end, res.error_end
