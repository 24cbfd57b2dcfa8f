"""Numerical sliding between events where no closed form exists (smooth limit surfaces).

Along one straight frame motion r_e(U) = r_e(0) + U t̂ with the surface scale c(U) = μ f_n(U) = c₀ + ċ U
(affine: the normal force is taken linear between samples), the unit-surface load ℓ̃ = ℓ/c of a sliding contact
obeys (eq. 5.21 with normality and the consistency condition that ℓ̃ stays on the surface):

    dℓ̃/dU = z − μ K̃ n(ℓ̃),   z = K̃ t̂ − (ċ/c) ℓ̃,   μ = nᵀz / (nᵀK̃n) ≥ 0,   K̃ = K/c,        (B)

and dr/dU = μ n: the slip twist is along the outward normal n. The contact keeps sliding while nᵀz > 0 (the
frame pushes the load outward) and sticks where that fails. With t̂ = 0 and ċ < 0, (B) is the
μ_s → μ_k drop at a fixed frame (the surface shrinking from the static to the kinetic one).

No stick event can occur inside a straight stretch once the load slides (for a normal force affine in U):
on the boundary nᵀz = 0 of the sliding region, (B) reduces to ℓ̃' = z, and with K̃' = −(ċ/c)K̃, (ċ/c)' = −(ċ/c)²
one finds z' = −2(ċ/c) z, so d(nᵀz)/dU = zᵀ(∇n)z − 2(ċ/c) nᵀz = zᵀ(∇n)z ≥ 0 (the gauge's Hessian ∇n is positive
semi-definite): the region is forward invariant. A contact stops only where the frame turns or the slope of
f_n changes, i.e. at samples, where ``single.py`` checks the push. The stretches are therefore integrated
without event location by LSODA (ODEPACK: Adams methods, switching to the stiff BDF methods when the stiffness
— strongly anisotropic K in the surface's normalised coordinates, e.g. a small patch with λ² k_xy ≪ k_φ —
demands it), with the state projected radially onto the surface wherever the right-hand side is evaluated and
at the output (ℓ̃/g̃(ℓ̃), exact for a gauge; for the quadratic surfaces the state is y = D₁^½ ℓ̃ on the unit
sphere: y' = w − μ M y, w = M S⁻¹t̂ − (ċ/c) y, M = S K S / c).

The error is estimated a posteriori by a second integration with a hundred times tighter tolerances; the finer
solution is returned, and the difference mapped to r (Δr = K⁻¹ c Δℓ̃) is reported as its error estimate (an
over-estimate of the returned solution's error).

Examples
--------
An anisotropic soft finger on the ellipse has no closed form while it slides; that segment is integrated
(``analytic`` False) and its error estimate reported:

>>> import numpy as np, pingrasp as pg
>>> r = pg.slide(np.diag([100.0, 50.0, 0.5]), [[0, 0, 0], [0.02, 0.0, 0.0]], 1.0, 0.5, m_max=0.005)
>>> r.status, r.sliding.tolist(), r.analytic.tolist(), np.round(r.r[-1], 6).tolist()
('ok', [False, True], [True, False], [0.015, 0.0, 0.0])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import odeint

from .surfaces import UnitSurface

__all__ = ["SmoothSlide", "integrate_smooth", "drop_smooth"]


@dataclass
class SmoothSlide:
    """Result of an integration: loads ``lt`` (m, k) at the first m evaluation points (those before a stick
    event, which only the linearized surface's rim reports), ``U_stop`` (that event, or None), ``lt_end`` (at
    U_stop or U_end), ``error`` (m,) the estimated error of r, ``error_end``, ``ok`` and ``message``; ``rates``
    (m, k) dr/dU when the integrator provides them."""

    lt: np.ndarray
    U_stop: float | None
    lt_end: np.ndarray
    error: np.ndarray
    error_end: float
    ok: bool = True
    message: str = ""
    rates: np.ndarray | None = field(default=None)


class _Flow:
    """(B) in the coordinates of the integration, with its projection and load map."""

    def __init__(self, surf: UnitSurface, K: np.ndarray, t: np.ndarray, c0: float, dc: float):
        self.surf, self.c0, self.dc, self.k = surf, c0, dc, surf.k
        if surf.D1 is not None:
            self.S = np.sqrt(surf.D1)
            M1 = self.S[:, None] * K * self.S[None, :]
            self.M1, self.Mc1 = M1.tolist(), (M1 @ (t / self.S)).tolist()
        else:
            self.S, self.K, self.Kt = None, K, K @ t

    def to_state(self, lt):
        return self.S * lt if self.S is not None else np.asarray(lt, dtype=float)

    def to_load(self, y):
        if self.S is not None:
            return np.asarray(y) / math.sqrt(float(np.dot(y, y))) / self.S
        g = float(self.surf.gauge(y))
        return np.asarray(y) / g if g > 0 else np.asarray(y)

    def terms(self, U, y):
        """(n, w, Mn): normal, trial rate and stiffness times normal (general surfaces)."""
        c = self.c0 + self.dc * U
        lt = self.to_load(y)
        n = self.surf.normal(lt)
        return n, self.Kt / c - (self.dc / c) * lt, self.K @ n / c

    def rhs(self, U, y):
        if self.S is not None:
            return self._rhs_sphere(U, y)
        n, w, Mn = self.terms(U, y)
        mu = max(float(n @ w), 0.0) / float(n @ Mn)
        return w - mu * Mn

    def _rhs_sphere(self, U, y):
        """y' = w − μ M y on the unit sphere, unrolled in Python floats (k = 2 or 3; called very often)."""
        c = self.c0 + self.dc * U
        M, Mc, e = self.M1, self.Mc1, self.dc / c
        if self.k == 2:
            a, b = y
            nrm = math.sqrt(a * a + b * b)
            a, b = a / nrm, b / nrm
            w0, w1 = Mc[0] / c - e * a, Mc[1] / c - e * b
            m0, m1 = (M[0][0] * a + M[0][1] * b) / c, (M[1][0] * a + M[1][1] * b) / c
            mu = max(a * w0 + b * w1, 0.0) / (a * m0 + b * m1)
            return [w0 - mu * m0, w1 - mu * m1]
        a, b, g = y
        nrm = math.sqrt(a * a + b * b + g * g)
        a, b, g = a / nrm, b / nrm, g / nrm
        w0, w1, w2 = Mc[0] / c - e * a, Mc[1] / c - e * b, Mc[2] / c - e * g
        m0 = (M[0][0] * a + M[0][1] * b + M[0][2] * g) / c
        m1 = (M[1][0] * a + M[1][1] * b + M[1][2] * g) / c
        m2 = (M[2][0] * a + M[2][1] * b + M[2][2] * g) / c
        mu = max(a * w0 + b * w1 + g * w2, 0.0) / (a * m0 + b * m1 + g * m2)
        return [w0 - mu * m0, w1 - mu * m1, w2 - mu * m2]


def _solve(flow: _Flow, U_end, U_eval, lt0, rtol):
    """One LSODA integration: (lt at U_eval, lt at U_end) or (None, message)."""
    y0 = flow.to_state(np.asarray(lt0, dtype=float))
    grid = np.concatenate([[0.0], U_eval, [] if (len(U_eval) and U_eval[-1] >= U_end) else [U_end]])
    ys, info = odeint(flow.rhs, y0, grid, rtol=rtol, atol=rtol, tfirst=True, full_output=True, mxstep=100000)
    if info["message"] != "Integration successful.":
        return None, f"LSODA: {info['message']}"
    lt = np.array([flow.to_load(y) for y in ys[1:]]).reshape(-1, flow.k)
    return (lt[: len(U_eval)], lt[-1] if len(lt) else flow.to_load(y0)), ""


def integrate_smooth(surf: UnitSurface, K: np.ndarray, t: np.ndarray, c0: float, dc: float, U_end: float,
                     U_eval: np.ndarray, lt0: np.ndarray, tol: float = 1e-8) -> SmoothSlide:
    """Integrate (B) from U = 0 (load ``lt0`` on the unit surface) to ``U_end``; loads at ``U_eval``
    (increasing, within (0, U_end])."""
    U_eval = np.asarray(U_eval, dtype=float)
    flow = _Flow(surf, K, t, c0, dc)
    coarse, msg = _solve(flow, U_end, U_eval, lt0, tol)
    fine, msg2 = _solve(flow, U_end, U_eval, lt0, tol * 1e-2)
    if fine is None:
        return SmoothSlide(np.zeros((0, surf.k)), None, np.asarray(lt0, dtype=float), np.zeros(0), np.inf, False,
                           f"integration failed ({msg2})")
    lt, lt_end = fine
    Kinv = np.linalg.inv(K)
    c = c0 + dc * U_eval
    if coarse is None:
        return SmoothSlide(lt, None, lt_end, np.full(lt.shape[0], np.inf), np.inf, True,
                           f"no error estimate ({msg})")
    err = np.linalg.norm((coarse[0] - lt) @ Kinv.T, axis=1) * c
    err_end = float(np.linalg.norm(Kinv @ (coarse[1] - lt_end)) * (c0 + dc * U_end))
    return SmoothSlide(lt, None, lt_end, err, err_end)


def drop_smooth(surf: UnitSurface, K: np.ndarray, l0: np.ndarray, c_start: float, c_end: float,
                tol: float = 1e-8) -> tuple[np.ndarray, float]:
    """The μ_s → μ_k drop at a fixed frame on a smooth surface: (B) with t̂ = 0 while the scale falls from
    ``c_start`` (ℓ₀ on that surface) to ``c_end``. Returns (ℓ at the end, its error estimate in r)."""
    lt0 = np.asarray(l0, dtype=float) / c_start
    res = integrate_smooth(surf, K, np.zeros(surf.k), c_start, c_end - c_start, 1.0, np.zeros(0), lt0, tol)
    return res.lt_end * c_end, res.error_end
