"""The exact limit surface of Coulomb friction over an axisymmetric pressure on a disk (thesis §4.2.2).

A contact patch of radius a carries the normal pressure p(ρ) (normalised: ∫p dA = f_n). When the finger
slips relative to the object with the twist ξ = (v, ω) (v in the (l, m) plane, ω about n), the surface
element at x slips with u(x) = v + ω ẑ × x and carries the friction μ p(x) û(x) (Coulomb, along the slip:
SPEC §6's sign convention, load and twist pointing the same way). The friction load is

    f = μ ∫ p û dA,        m_n = μ ∫ p (x × û)·ẑ dA.

For v ≠ 0 the motion is a rotation about the point c = ẑ × v/ω at distance d = |v|/|ω| from the centre; by
axisymmetry f is parallel to v. With ρ, φ polar coordinates about the centre (φ from the direction of c) and
r = |x − c| = √(ρ² + d² − 2ρd cos φ), per ring of radius ρ (x·ẑ-moments written with r² identities):

    ∫₀^{2π} (d − ρ cos φ)/r dφ = [J + (d² − ρ²) I]/(2d),   ∫₀^{2π} (ρ² − dρ cos φ)/r dφ = [J + (ρ² − d²) I]/2,

with I = ∫ dφ/r = 4K(m)/(ρ + d), J = ∫ r dφ = 4(ρ + d)E(m) and m = 4ρd/(ρ + d)² (complete elliptic integrals
of the first and second kind, parameter m). In u = ρ/(ρ + d), w = d/(ρ + d) = 1 − u (so m = 4uw) and with
D(m) = (K − E)/m these are the cancellation-free forms

    A_F(ρ, d) = 4K − 8uD,        A_M(ρ, d) = ρ (4K − 8wD),

and f/(μ f_n) = ∫₀^a p̃ ρ A_F dρ, m_n/(μ f_n) = ∫₀^a p̃ ρ A_M dρ (p̃ = p/f_n). Checks: d → ∞ (translation)
gives A_F = 2π, A_M = 0; d = 0 (spin) gives A_F = 0, A_M = 2πρ, hence m_max = μ∫pρ dA (2a/3, 3πa/16, 8a/15
times μ f_n for the uniform, Hertz and parabolic disks). K is taken from 1 − m = ((d − ρ)/(d + ρ))² directly
(``ellipkm1``), D from its power series below m = 0.1, so both stay accurate where K diverges (ρ → d) and
where D = (K − E)/m would cancel (m → 0).

The ρ-integral has a (ρ − d) log|ρ − d| kink at ρ = d and the Hertz pressure a square-root edge at ρ = a:
it is split at ρ = d and each piece integrated by Gauss–Legendre after the smoothstep map
ρ = lo + (hi − lo)(3s² − 2s³), which makes both endpoint singularities smooth (a geometric map on
[d, a] when d < a/4 resolves the scale d near the spin). 32 nodes per piece give ~1e-11 against adaptive
quadrature over all rotation centres (tests/test_limit_surface_exact.py).

The inverse problem (``gauge``, ``normal``) is 1-D: the section curve in the (|f′|, m′) quarter plane is
parametrised by the normalised twist angle ψ = atan2(λ|ω|, |v|) ∈ [0, π/2], whose load angle increases with
ψ. A table of 129 exact points brackets the root and gives a cubic first guess; a vectorised safeguarded
secant iteration refines it to ~1e-15 (three or four evaluations); the
gauge is then the polar-duality ratio (x·η)/(x_s·η) at that ψ, second order in the error of ψ.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from scipy import special

from ..errors import InvalidGraspError

__all__ = ["AxisymmetricPatch", "axisymmetric_patch", "ring_integrals", "NODES_PER_PIECE"]

NODES_PER_PIECE = 32
_TABLE = 129

# D(m) = (K − E)/m = (π/2) Σ_{k≥1} a_k² 2k/(2k − 1) m^(k−1), a_k = C(2k, k)/4^k; 18 terms reach 1e-18 at m = 0.1
_D_SERIES = np.array([0.5 * math.pi * (math.comb(2 * k, k) / 4 ** k) ** 2 * 2 * k / (2 * k - 1)
                      for k in range(1, 19)])[::-1]

#: built-in pressures on the unit disk: shape p(r) (unnormalised) and its first polar moment ∫p̃ r dA
_BUILTIN = {
    "uniform": (lambda r: np.ones_like(r), 2.0 / 3.0, 1.0 / math.pi),
    "hertz": (lambda r: np.sqrt(np.clip(1.0 - r * r, 0.0, None)), 3.0 * math.pi / 16.0, 1.5 / math.pi),
    "parabolic": (lambda r: np.clip(1.0 - r * r, 0.0, None), 8.0 / 15.0, 2.0 / math.pi),
}


def _smoothstep_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre on [0, 1] through σ(s) = 3s² − 2s³: nodes σ(s_i), weights w_i σ′(s_i)."""
    x, w = np.polynomial.legendre.leggauss(n)
    s = 0.5 * (x + 1.0)
    return s * s * (3.0 - 2.0 * s), 0.5 * w * 6.0 * s * (1.0 - s)


_SIGMA, _WSIGMA = _smoothstep_rule(NODES_PER_PIECE)


def _d_of_m(m: np.ndarray, k: np.ndarray) -> np.ndarray:
    """D(m) = (K − E)/m, from its series for m < 0.1 and from K (given) and E otherwise."""
    out = np.empty_like(m)
    small = m < 0.1
    ms = m[small]
    series = np.full_like(ms, _D_SERIES[0])
    for c in _D_SERIES[1:]:
        series = series * ms + c
    out[small] = series
    big = ~small
    mb = m[big]
    out[big] = (k[big] - special.ellipe(mb)) / mb
    return out


def ring_integrals(r: np.ndarray, d_sin: np.ndarray, d_cos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angular integrals A_F and A_M/ρ of one ring (module docstring), for rotation centres at distance
    ``d = d_cos/d_sin`` (``d_sin = 0`` is a translation, ``d_cos = 0`` a spin about the centre).

    Examples
    --------
    >>> a_f, a_m = ring_integrals(np.array([0.5, 0.5]), np.array([0.0, 1.0]), np.array([1.0, 0.0]))
    >>> np.round(a_f / np.pi, 12).tolist(), np.round(a_m / np.pi, 12).tolist()   # translation, spin
    ([2.0, 0.0], [0.0, 2.0])
    """
    num_u = r * d_sin
    inv = 1.0 / (num_u + d_cos)
    u = num_u * inv
    w = d_cos * inv
    y = (d_cos - num_u) * inv
    y *= y                                    # 1 − m, exact even where ρ ≈ d
    # a node on the rotation centre's ring (ρ = d in floating point: the centre on the rim, where the second
    # piece of the radial split has zero length) would give K(1) = inf and inf − inf; its weight is zero there,
    # so any finite value does: K at 1 − m = 1e-300 is 347
    np.maximum(y, 1e-300, out=y)
    m = np.minimum(4.0 * u * w, 1.0)
    k = special.ellipkm1(y)
    dm = _d_of_m(m, k)
    return 4.0 * k - 8.0 * u * dm, 4.0 * k - 8.0 * w * dm


class AxisymmetricPatch:
    """An axisymmetric pressure on a disk and its exact limit surface, in normalised coordinates.

    ``p_unit(r)`` is the pressure shape on the unit disk (any positive scale); everything is computed in
    units of the radius, so the normalised surface does not depend on ``radius``.
    """

    def __init__(self, pressure: str, radius: float, p_unit: Callable, norm: float | None = None,
                 lam_unit: float | None = None, source: Callable | None = None):
        self.pressure = pressure
        self.source = source              # the user's callable p(ρ), for comparisons
        self.radius = radius
        self.points = None
        self.weights = None
        self._p = p_unit
        if norm is None:       # numerical normalisation with the same smoothstep rule, 64 nodes
            sig, wsig = _smoothstep_rule(64)
            pv = p_unit(sig)
            norm = 1.0 / (2.0 * math.pi * np.sum(wsig * pv * sig))
            lam_unit = 2.0 * math.pi * norm * np.sum(wsig * pv * sig * sig)
        self._norm = norm                 # p̃ = norm · p_unit carries unit total force
        self.lam_unit = lam_unit          # λ/a = ∫p̃ r dA
        self.lam = lam_unit * radius
        psi = np.linspace(0.0, 0.5 * math.pi, _TABLE)
        t, s = self.section(psi)
        t[-1], s[0] = 0.0, 0.0
        self._psi_tab = psi
        self._theta_tab = np.arctan2(s, t)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, AxisymmetricPatch) and self.pressure == other.pressure
                and self.radius == other.radius and self.source is other.source)

    # ---------------------------------------------------------------- forward: twist angle -> load
    def section(self, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normalised load (|f′|, m′) on the section curve for normalised twist angles ψ ∈ [0, π/2]."""
        psi = np.asarray(psi, dtype=float)
        sn, cs = np.sin(psi), np.cos(psi)
        cs = np.where(psi >= 0.5 * math.pi, 0.0, cs)
        lam = self.lam_unit
        d_sin, d_cos = sn[..., None], lam * cs[..., None]           # d = d_cos/d_sin (units of a)
        with np.errstate(divide="ignore"):
            b = np.where(sn > 0, np.minimum(lam * cs / np.where(sn > 0, sn, 1.0), 1.0), 1.0)[..., None]
        sig, wsig = _SIGMA, _WSIGMA
        # piece 1: [0, b]; an empty piece gets harmless nodes and zero weights
        r1 = np.where(b > 0, b, 0.5) * sig
        w1 = b * wsig
        # piece 2: [b, 1], geometric when the rotation centre is near the middle
        geo = (b > 0) & (b < 0.25)
        logr = np.log(np.where(geo, 1.0 / np.where(geo, b, 1.0), 1.0))
        r2_geo = b * np.exp(logr * sig)
        r2_lin = b + (1.0 - b) * sig
        r2 = np.where(geo, r2_geo, np.where(b < 1.0, r2_lin, 0.5 * sig))
        w2 = np.where(geo, r2_geo * logr * wsig, (1.0 - b) * wsig)
        r = np.concatenate([r1, r2], axis=-1)
        wr = np.concatenate([w1, w2], axis=-1) * self._norm * self._p(r) * r
        a_f, a_m = ring_integrals(r, d_sin, d_cos)
        t = np.sum(wr * a_f, axis=-1)
        s = np.sum(wr * r * a_m, axis=-1) / lam
        return t, s

    def load(self, eta: np.ndarray) -> np.ndarray:
        """Normalised loads on the surface for normalised twists η = (v_l, v_m, λ ω_n) (non-zero)."""
        v = np.hypot(eta[..., 0], eta[..., 1])
        psi = np.arctan2(np.abs(eta[..., 2]), v)
        t, s = self.section(psi)
        t = np.where(v > 0, t, 0.0)
        e = eta[..., :2] / np.where(v > 0, v, 1.0)[..., None]
        return np.concatenate([t[..., None] * e, (s * np.sign(eta[..., 2]))[..., None]], axis=-1)

    # ---------------------------------------------------------------- inverse: load direction -> twist angle
    def _solve(self, x: np.ndarray):
        """ψ of the surface point on the ray through each load, the load's (t, |m′|) and the surface
        point's section values (t_s, s_s) at that ψ."""
        tx = np.hypot(x[..., 0], x[..., 1]).ravel()
        sx = np.abs(x[..., 2]).ravel()
        theta = np.arctan2(sx, tx)
        j = np.clip(np.searchsorted(self._theta_tab, theta) - 1, 0, _TABLE - 2)
        lo, hi = self._psi_tab[j], self._psi_tab[j + 1]
        flo, fhi = self._theta_tab[j] - theta, self._theta_tab[j + 1] - theta
        # first guess: cubic inverse interpolation ψ(θ) through four table points
        k = np.clip(j - 1, 0, _TABLE - 4)[:, None] + np.arange(4)
        th4, ps4 = self._theta_tab[k], self._psi_tab[k]
        guess = np.zeros_like(theta)
        for a in range(4):
            others = [b for b in range(4) if b != a]
            basis = np.prod([(theta - th4[:, b]) / (th4[:, a] - th4[:, b]) for b in others], axis=0)
            guess += basis * ps4[:, a]
        psi = np.where(theta >= 0.5 * math.pi, 0.5 * math.pi, np.where(theta <= 0, 0.0, guess))
        t_s = np.where(theta >= 0.5 * math.pi, 0.0, 1.0)
        s_s = 1.0 - t_s
        done = (theta <= 0) | (theta >= 0.5 * math.pi)
        # safeguarded secant: the guess, a step with the bracket's slope, then secants between the last two
        # iterates; a step leaving the bracket [lo, hi] (always containing the root) bisects it
        p_prev = np.full_like(theta, np.nan)
        f_prev = np.full_like(theta, np.nan)
        f_last = np.full_like(theta, np.nan)
        for it in range(60):
            act = np.flatnonzero(~done)
            if act.size == 0:
                break
            a, b = lo[act], hi[act]
            if it == 0:
                p = psi[act]
            else:
                pl, fl, pp, fp = psi[act], f_last[act], p_prev[act], f_prev[act]
                slope = (b - a) / np.where(fhi[act] > flo[act], fhi[act] - flo[act], 1.0)
                sec = np.isfinite(fp) & (fl != fp)
                slope = np.where(sec, (pl - pp) / np.where(sec, fl - fp, 1.0), slope)
                p = pl - fl * slope
            p = np.where((p <= a) | (p >= b) | ~np.isfinite(p), 0.5 * (a + b), p)
            t, s = self.section(p)
            f = np.arctan2(s, t) - theta[act]
            if it > 0:
                p_prev[act], f_prev[act] = psi[act], f_last[act]
            psi[act], f_last[act], t_s[act], s_s[act] = p, f, t, s
            left = f < 0
            lo[act], flo[act] = np.where(left, p, a), np.where(left, f, flo[act])
            hi[act], fhi[act] = np.where(left, b, p), np.where(left, fhi[act], f)
            done[act] = (np.abs(f) <= 2e-16) | (hi[act] - lo[act] <= 4e-16) | (np.abs(p - p_prev[act]) <= 1e-15)
        lead = x.shape[:-1]
        return psi.reshape(lead), tx.reshape(lead), sx.reshape(lead), t_s.reshape(lead), s_s.reshape(lead)

    def gauge(self, x: np.ndarray) -> np.ndarray:
        psi, tx, sx, t, s = self._solve(x)
        c, sn = np.cos(psi), np.sin(psi)
        h = t * c + s * sn                       # support: the dissipation x_s·η of the unit twist at ψ
        return (tx * c + sx * sn) / h

    def normal(self, x: np.ndarray) -> np.ndarray:
        t, e = _meridian(x)
        psi = self._solve(x)[0]
        return np.concatenate([np.cos(psi)[..., None] * e, (np.sin(psi) * np.sign(x[..., 2]))[..., None]], -1)

    def cone(self, x: np.ndarray):
        t, e = _meridian(x)
        psi = self._solve(x)[0]
        psi = psi * np.where(x[..., 2] < 0, -1.0, 1.0)
        return e, psi, psi.copy(), t == 0


def _meridian(x):
    t = np.hypot(x[..., 0], x[..., 1])
    e = np.where((t > 0)[..., None], x[..., :2] / np.where(t > 0, t, 1.0)[..., None], np.array([1.0, 0.0]))
    return t, e


def _callable_pressure(p: Callable, radius: float) -> Callable:
    """Check a user pressure p(ρ) on [0, radius] and return it as a shape on the unit disk."""
    probe = np.linspace(0.0, 1.0, 257)
    try:
        vals = np.asarray(p(probe * radius), dtype=float)
    except Exception as exc:  # noqa: BLE001 - any failure of user code is reported as bad input
        raise InvalidGraspError(f"pressure callable failed on an array of radii: {exc}") from None
    if vals.shape != probe.shape:
        raise InvalidGraspError(f"pressure callable must map an array of radii to an array of the same shape "
                                f"(vectorised), got shape {vals.shape} for input {probe.shape}")
    if not np.all(np.isfinite(vals)):
        raise InvalidGraspError("pressure callable returned NaN or infinite values on [0, radius]")
    if np.any(vals < 0):
        i = int(np.argmax(vals < 0))
        raise InvalidGraspError(f"pressure must be non-negative; p({probe[i] * radius:.6g}) = {vals[i]:.6g}")
    if not np.any(vals > 0):
        raise InvalidGraspError("pressure callable is zero on [0, radius]: the contact carries no force")

    def p_unit(r):
        out = np.asarray(p(r * radius), dtype=float)
        return np.maximum(out, 0.0)

    return p_unit


def axisymmetric_patch(radius: float, pressure: str | Callable) -> AxisymmetricPatch:
    """The patch of a named pressure ("uniform", "hertz", "parabolic") or a callable p(ρ) on a disk."""
    if isinstance(pressure, str):
        if pressure not in _BUILTIN:
            import difflib
            close = difflib.get_close_matches(pressure.lower(), list(_BUILTIN), n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise InvalidGraspError(f"pressure must be one of 'uniform', 'hertz', 'parabolic', a callable "
                                    f"p(ρ) or samples (points, forces); got {pressure!r}{hint}")
        shape, lam_unit, norm = _BUILTIN[pressure]
        return AxisymmetricPatch(pressure, radius, shape, norm, lam_unit)
    p_unit = _callable_pressure(pressure, radius)
    return AxisymmetricPatch("callable", radius, p_unit, source=pressure)
