"""Limit surfaces of one sliding contact, scaled to μ f_n = 1 (the sliding code's working form).

The sliding code works with the **unit surface**: loads ℓ̃ = ℓ / (μ f_n), so that the tangential force limit
is 1 and the torsion limit is λ = m_max/(μ f_n) (eq. 5.11, a length). Every surface of SPEC §6 scales this way
at fixed μ and λ (the gauge is positively homogeneous: g_{μ,f_n}(ℓ) = g̃(ℓ/(μ f_n))), so one unit surface
serves the static (μ_s) and kinetic (μ_k) surfaces and any normal force f_n(τ).

These are small private adapters with exactly what the sliding code needs on its hot paths (scalar and
batched gauge, outward normal, load of a twist) plus, for the two quadratic surfaces, their matrix D₁
(ℓ̃ᵀ D₁ ℓ̃ ≤ 1) on which the closed forms rest. The public limit-surface objects are
``pingrasp.limit_surface`` (SPEC §6); :func:`wrap_limit_surface` adapts one of those (e.g. the exact model
of a pressure distribution) to this interface.

* :class:`Circle` — the Coulomb circle |f̃| ≤ 1 of a point finger (k = 2; eq. 4.1 in the contact plane).
* :class:`Ellipse` — |f̃|² + (m̃/λ)² ≤ 1 (eq. 4.3 / 5.32), k = 3.
* :class:`Linearized` — |f̃| + |m̃|/λ ≤ 1 (eq. 4.4), k = 3: a double cone with a rim |f̃| = 1 (an edge)
  and two apexes (0, 0, ±λ) (vertices), handled by its normal cones (see ``linearized.py``).

Examples
--------
>>> rowdot(np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([[1.0, 1.0], [1.0, 0.0]])).tolist()
[3.0, 3.0]
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["UnitSurface", "Circle", "Ellipse", "Linearized", "Meridian", "wrap_limit_surface", "rowdot",
           "scale_rows", "rows_times"]


def rowdot(a: np.ndarray, b: np.ndarray, w=None) -> np.ndarray:
    """Σᵢ wᵢ aᵢ bᵢ over the last axis, column by column (for k ≤ 3 this is several times faster than einsum)."""
    a, b = np.asarray(a), np.asarray(b)
    out = a[..., 0] * b[..., 0] * (1.0 if w is None else w[0])
    for i in range(1, a.shape[-1]):
        out = out + a[..., i] * b[..., i] * (1.0 if w is None else w[i])
    return out


def scale_rows(a: np.ndarray, s, out=None) -> np.ndarray:
    """a * s[:, None] for (n, k) a and (n,) or scalar s, column by column (numpy's broadcasting over a
    trailing axis of 2 or 3 is an order of magnitude slower than same-shape arithmetic)."""
    out = np.empty_like(a) if out is None else out
    for i in range(a.shape[1]):
        np.multiply(a[:, i], s, out=out[:, i])
    return out


def rows_times(a: np.ndarray, M: np.ndarray, shift=None, out=None) -> np.ndarray:
    """(a − shift) @ Mᵀ for (n, k) a, (k, k) M and an optional (k,) shift, column by column."""
    k = a.shape[1]
    cols = [a[:, j] - shift[j] for j in range(k)] if shift is not None else [a[:, j] for j in range(k)]
    out = np.empty((a.shape[0], M.shape[0])) if out is None else out
    for i in range(M.shape[0]):
        o = out[:, i]
        np.multiply(cols[0], M[i, 0], out=o)
        for j in range(1, k):
            o += cols[j] * M[i, j]
    return out


class UnitSurface:
    """Interface: a convex limit surface at μ f_n = 1 in (f_l, f_m[, m_n]) coordinates.

    Attributes: ``k`` (2 or 3), ``lam`` (λ, metres; ``None`` for the circle), ``name``, ``D1`` (the diagonal of
    D₁ for the quadratic surfaces, else ``None``), ``smooth`` (False for the linearized surface).
    """

    k: int = 3
    lam: float | None = None
    name: str = ""
    D1: np.ndarray | None = None
    smooth: bool = True

    def gauge(self, l: np.ndarray) -> np.ndarray:
        """(..., k) loads -> (...) gauge g̃ (1 on the surface, < 1 inside)."""
        raise NotImplementedError

    def normal(self, l: np.ndarray) -> np.ndarray:
        """(..., k) loads (on the surface) -> the outward normal, the gradient of the gauge (the slip twist
        direction by normality, eqs. 5.8–5.14)."""
        raise NotImplementedError

    def load(self, twist: np.ndarray) -> np.ndarray:
        """(..., k) slip twists -> the unit-surface load that slides with that twist (maximum dissipation)."""
        raise NotImplementedError


class _Quadratic(UnitSurface):
    """ℓ̃ᵀ D₁ ℓ̃ ≤ 1 with D₁ diagonal."""

    def gauge(self, l):
        l = np.asarray(l, dtype=float)
        return np.sqrt(rowdot(l, l, self.D1))

    def normal(self, l):
        l = np.asarray(l, dtype=float)
        g = self.gauge(l)
        return (l * self.D1) / np.where(g > 0, g, 1.0)[..., None]

    def load(self, twist):
        xi = np.asarray(twist, dtype=float)
        w = xi / self.D1                                    # D₁⁻¹ ξ: the load is parallel to it (normality)
        s = np.sqrt(rowdot(xi, w))
        return w / np.where(s > 0, s, 1.0)[..., None]


class Circle(_Quadratic):
    """Coulomb circle of a point finger, |f̃| ≤ 1 (k = 2)."""

    k, name = 2, "circle"

    def __init__(self) -> None:
        self.D1 = np.ones(2)


class Ellipse(_Quadratic):
    """Elliptical limit surface |f̃|² + (m̃/λ)² ≤ 1 (eqs. 4.3, 5.32), k = 3."""

    k, name = 3, "ellipse"

    def __init__(self, lam: float) -> None:
        self.lam = float(lam)
        self.D1 = np.array([1.0, 1.0, 1.0 / self.lam ** 2])


class Linearized(UnitSurface):
    """Linearized limit surface |f̃| + |m̃|/λ ≤ 1 (eq. 4.4), k = 3.

    Its outward normal is (f̂, ±1/λ) on the two conical faces; on the rim |f̃| = 1, m̃ = 0 the normal cone is
    the fan {(s f̂, ω): |ω| ≤ s/λ} and at the apexes (0, 0, ±λ) the cone {±ω λ ≥ |v|}. :meth:`normal` returns
    the face normal (the rim and apexes are dealt with in ``linearized.py``).
    """

    k, name, smooth = 3, "linearized", False

    def __init__(self, lam: float) -> None:
        self.lam = float(lam)

    def gauge(self, l):
        l = np.asarray(l, dtype=float)
        return np.hypot(l[..., 0], l[..., 1]) + np.abs(l[..., 2]) / self.lam

    def normal(self, l):
        l = np.asarray(l, dtype=float)
        f = np.hypot(l[..., 0], l[..., 1])
        safe = np.where(f > 0, f, 1.0)
        return np.stack([l[..., 0] / safe, l[..., 1] / safe, np.sign(l[..., 2]) / self.lam], axis=-1)

    def load(self, twist):
        """Maximum dissipation max_ℓ ξᵀℓ = max(|v|, λ|ω|): the rim point (v̂, 0) when |v| > λ|ω|, the apex
        (0, 0, λ sgn ω) when λ|ω| > |v|; on the tie |v| = λ|ω| every point of the face's generator
        dissipates the same, and the midpoint (v̂/2, λ sgn(ω)/2) is returned."""
        xi = np.asarray(twist, dtype=float)
        v = np.hypot(xi[..., 0], xi[..., 1])
        w = self.lam * np.abs(xi[..., 2])
        vhat = xi[..., :2] / np.where(v > 0, v, 1.0)[..., None]
        sg = np.sign(xi[..., 2])
        rim = np.concatenate([vhat, np.zeros_like(v)[..., None]], axis=-1)
        apex = np.stack([np.zeros_like(v), np.zeros_like(v), self.lam * sg], axis=-1)
        tie = 0.5 * (rim + apex)
        scale = np.maximum(v, w)
        close = np.abs(v - w) <= 1e-12 * np.where(scale > 0, scale, 1.0)
        return np.where(close[..., None], tie, np.where((v > w)[..., None], rim, apex))


class _Wrapped(UnitSurface):
    """A ``pingrasp.limit_surface`` object seen at μ f_n = 1 (its gauge is homogeneous of degree 1)."""

    def __init__(self, ls, mu_fn: float) -> None:
        self.ls, self.s0 = ls, float(mu_fn)
        self.k, self.name = 3, str(getattr(ls, "model", "surface"))
        self.lam = float(ls.lam)
        self.smooth = self.name not in ("linearized", "decoupled")

    def gauge(self, l):
        return np.asarray(self.ls.gauge(np.asarray(l, dtype=float) * self.s0), dtype=float)

    def normal(self, l):
        # the gradient of g̃(ℓ̃) = g(s₀ ℓ̃) is s₀ ∇g (``LimitSurface.normal`` is the gauge's gradient)
        return np.asarray(self.ls.normal(np.asarray(l, dtype=float) * self.s0), dtype=float) * self.s0

    def load(self, twist):
        return np.asarray(self.ls.load(np.asarray(twist, dtype=float)), dtype=float) / self.s0


class _Piecewise:
    """Cubic splines on consecutive intervals, evaluated piece by piece (a function smooth on each piece);
    :meth:`scalar` evaluates one point in plain Python (the integrators call it one load at a time)."""

    def __init__(self, pieces):
        from scipy.interpolate import CubicSpline
        self.edges = np.array([p[0][0] for p in pieces[1:]])
        self.splines = [CubicSpline(x, y) for x, y in pieces]
        self._edges = self.edges.tolist()
        self._knots = [sp.x.tolist() for sp in self.splines]
        self._coef = [sp.c.T.tolist() for sp in self.splines]

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        idx = np.searchsorted(self.edges, x)
        out = np.empty_like(x)
        for i, sp in enumerate(self.splines):
            m = idx == i
            if m.any():
                out[m] = sp(x[m])
        return out

    def scalar(self, x: float) -> float:
        from bisect import bisect_right
        p = bisect_right(self._edges, x)
        knots = self._knots[p]
        j = min(max(bisect_right(knots, x) - 1, 0), len(knots) - 2)
        a, b, c, d = self._coef[p][j]
        h = x - knots[j]
        return ((a * h + b) * h + c) * h + d


class Meridian(UnitSurface):
    """An axisymmetric limit surface (the exact model of an axisymmetric pressure) through its meridian.

    The sliding integrator evaluates the gauge and the normal thousands of times per stretch, one load at a
    time; the exact model computes them by iteration (about a millisecond each). An axisymmetric surface is
    fixed by one curve: the meridian load (a, b) = (|f̃|, m̃/λ) of the normalised twist (cos ψ, sin ψ),
    ψ ∈ [−π/2, π/2]. It is tabulated once from the surface's own ``load`` (Chebyshev-spaced in ψ) and
    interpolated by cubic splines in the polar angle β = atan2(b, a) of the load: the radius ρ(β) gives the
    gauge |x|/ρ(β), and ψ(β) the normal (normality: the twist angle of the surface point). For a pressure on a
    disk of radius a the meridian is less smooth where the centre of rotation crosses the rim of the patch,
    ψ = ±atan(λ/a); the splines are split there. ``max_error`` is the largest gauge error of the table against
    ``ls.gauge`` at the midpoints between nodes.
    """

    name, k = "exact", 3

    def __init__(self, ls, n: int = 400) -> None:
        self.lam = float(ls.lam)
        s0 = ls.mu * ls.f_n
        cut = [] if getattr(ls, "radius", None) is None else [float(np.arctan(self.lam / ls.radius))]
        knots = [-0.5 * np.pi] + [-c for c in cut] + cut + [0.5 * np.pi]
        pieces_beta, pieces_psi, mids = [], [], []
        for lo, hi in zip(knots[:-1], knots[1:]):
            # Chebyshev-spaced, stopping 1e-4² of the piece short of its ends: the exact model's load is NaN
            # exactly where the rotation centre is on the rim for Hertz and parabolic pressures (friction-ls)
            psi = lo + (hi - lo) * 0.5 * (1.0 - np.cos(np.linspace(1e-4, np.pi - 1e-4, n)))
            tw = np.stack([np.cos(psi), np.zeros(n), np.sin(psi) / self.lam], axis=1)
            L = np.asarray(ls.load(tw), dtype=float) / s0
            a, b = np.abs(L[:, 0]), L[:, 2] / self.lam
            beta = np.arctan2(b, a)
            pieces_beta.append((beta, np.stack([np.hypot(a, b), psi], axis=1)))
            pieces_psi.append((psi, np.stack([a, b], axis=1)))
            mids.append(0.5 * (beta[1:] + beta[:-1]))
        self._by_beta = [_Piecewise([(x, y[:, i]) for x, y in pieces_beta]) for i in range(2)]
        self._by_psi = [_Piecewise([(x, y[:, i]) for x, y in pieces_psi]) for i in range(2)]
        mid = np.concatenate(mids)
        x = np.stack([np.cos(mid), np.zeros_like(mid), self.lam * np.sin(mid)], axis=1) * self._rho(mid)[:, None]
        self.max_error = float(np.abs(np.asarray(ls.gauge(x * s0)) - 1.0).max())

    def _rho(self, beta):
        return self._by_beta[0](beta)

    def _polar(self, l):
        l = np.asarray(l, dtype=float)
        t = np.hypot(l[..., 0], l[..., 1])
        s = l[..., 2] / self.lam
        return l, t, s, np.arctan2(s, t)

    def gauge(self, l):
        if np.ndim(l) == 1:
            t, s = math.hypot(l[0], l[1]), l[2] / self.lam
            return math.hypot(t, s) / self._by_beta[0].scalar(math.atan2(s, t))
        l, t, s, beta = self._polar(l)
        return np.hypot(t, s) / self._rho(beta)

    def normal(self, l):
        if np.ndim(l) == 1:
            return self._normal1(l)
        l, t, s, beta = self._polar(l)
        psi = self._by_beta[1](beta)
        safe = np.where(t > 0, t, 1.0)
        e0, e1 = np.where(t > 0, l[..., 0] / safe, 1.0), np.where(t > 0, l[..., 1] / safe, 0.0)
        eta = np.stack([np.cos(psi) * e0, np.cos(psi) * e1, np.sin(psi)], axis=-1)    # normalised normal
        g = np.hypot(t, s) / self._rho(beta)
        xdot = t * np.cos(psi) + s * np.sin(psi)
        grad_x = eta * (g / xdot)[..., None]                   # ∇_x g with x = (f̃, m̃/λ); ∇_ℓ̃ = P ∇_x
        grad_x[..., 2] /= self.lam
        return grad_x

    def _normal1(self, l):
        t, s = math.hypot(l[0], l[1]), l[2] / self.lam
        beta = math.atan2(s, t)
        psi = self._by_beta[1].scalar(beta)
        g = math.hypot(t, s) / self._by_beta[0].scalar(beta)
        e0, e1 = (l[0] / t, l[1] / t) if t > 0 else (1.0, 0.0)
        cp, sp = math.cos(psi), math.sin(psi)
        q = g / (t * cp + s * sp)
        return np.array([cp * e0 * q, cp * e1 * q, sp * q / self.lam])

    def load(self, twist):
        xi = np.asarray(twist, dtype=float)
        v = np.hypot(xi[..., 0], xi[..., 1])
        psi = np.arctan2(self.lam * xi[..., 2], v)
        safe = np.where(v > 0, v, 1.0)
        a, b = self._by_psi[0](np.atleast_1d(psi)).reshape(psi.shape), self._by_psi[1](
            np.atleast_1d(psi)).reshape(psi.shape)
        return np.stack([a * np.where(v > 0, xi[..., 0] / safe, 1.0), a * np.where(v > 0, xi[..., 1] / safe, 0.0),
                         self.lam * b], axis=-1)


def wrap_limit_surface(ls, mu: float, f_n: float) -> UnitSurface:
    """Adapt a limit-surface object built for (``mu``, ``f_n``) (SPEC §6: ``gauge``, ``normal``, ``load``,
    ``lam``) to the unit-surface interface."""
    return _Wrapped(ls, mu * f_n)
