"""The thesis's analytic friction limit surfaces in normalised coordinates (thesis §4.2.2, eqs. 4.1–4.4).

Everything here works in the normalised coordinates of SPEC §6 and thesis §5.2.3:

* load ``x = (f_l/(μ f_n), f_m/(μ f_n), m_n/m_max)`` (the dimensionless load ``f′`` of eq. 5.8);
* slip twist ``η = (v_l, v_m, λ ω_n)`` with ``λ = m_max/(μ f_n)`` (eq. 5.11).

These pair like the raw quantities: ``ℓ·ξ = μ f_n (x·η)``, so maximum dissipation and normality read the same
in both. Each surface is the unit level set of a gauge ``G(x)`` (positively homogeneous, convex), and
``load(η) = argmax {x·η : G(x) ≤ 1}`` (maximum dissipation), ``normal(x)`` = the outward unit normal (in η
space) at the surface point ``x/G(x)``. All four surfaces are axisymmetric: with ``t = |x_12|`` and
``s = x_3``, the meridian section is

========== =================== ======================= ===============================
model       gauge G             support h(η)            kinks (normal cones)
========== =================== ======================= ===============================
cone        t            (4.1)  |η_12|                  none (m_n is not transmitted)
decoupled   max(t, |s|)  (4.2)  |η_12| + |η_3|          the two rims t = |s| = 1
ellipse     √(t² + s²)   (4.3)  |η|                     none
linearized  t + |s|      (4.4)  max(|η_12|, |η_3|)      the rim s = 0 and the apexes t = 0
========== =================== ======================= ===============================

Where the load is set-valued (a twist normal to a flat part or a cone side), ``load`` returns the middle
of that face: the centre of the decoupled cylinder's top disk (pure spin), the mid-height of its side
(pure translation), and the mid-point of a linearized cone generatrix (twist at ψ = ±45°). Where the normal
is set-valued (kinks), ``normal`` returns the bisector of the normal cone and ``cone`` describes the whole
cone by the meridian angles ψ = atan2(η_3, η_12·axis) of its boundary rays (see
:func:`pingrasp.friction.limit_surface.LimitSurface.normal_cone`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["ConeShape", "DecoupledShape", "EllipseShape", "LinearizedShape", "meridian", "KINK_TOL"]

#: A load is on a kink (edge, rim, apex) when it is within this fraction of its gauge of it: loads that
#: come out of ``load()`` on an edge are there only to rounding.
KINK_TOL = 1e-10

_HALF_PI = 0.5 * np.pi
_QUARTER_PI = 0.25 * np.pi


def meridian(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``t = |x_12|`` and the unit tangential direction ``e = x_12/t`` (``(1, 0)`` where ``t = 0``).

    Examples
    --------
    >>> t, e = meridian(np.array([[3.0, 4.0, 1.0], [0.0, 0.0, 2.0]]))
    >>> t.tolist(), e.tolist()
    ([5.0, 0.0], [[0.6, 0.8], [1.0, 0.0]])
    """
    t = np.hypot(x[..., 0], x[..., 1])
    safe = np.where(t > 0, t, 1.0)
    e = np.where((t > 0)[..., None], x[..., :2] / safe[..., None], np.array([1.0, 0.0]))
    return t, e


def _assemble(e: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The 3-vector ``a·(e, 0) + b·(0, 0, 1)``."""
    return np.concatenate([a[..., None] * e, b[..., None]], axis=-1)


def _single_ray(x: np.ndarray, n: np.ndarray):
    """Normal-cone description of a smooth point with unit normal ``n``."""
    t, e = meridian(x)
    psi = np.arctan2(n[..., 2], np.sum(n[..., :2] * e, axis=-1))
    return e, psi, psi.copy(), t == 0


class EllipseShape:
    """Thesis eq. 4.3, ``|f′|² + m′² ≤ 1``: the unit sphere in normalised coordinates (Fig. 5.3b)."""

    name = "ellipse"

    def gauge(self, x):
        return np.linalg.norm(x, axis=-1)

    def load(self, eta):
        # eq. 5.8: the normalised load is parallel to the normalised twist on the unit sphere
        return eta / np.linalg.norm(eta, axis=-1, keepdims=True)

    def normal(self, x):
        return x / np.linalg.norm(x, axis=-1, keepdims=True)

    def cone(self, x):
        return _single_ray(x, self.normal(x))


class ConeShape:
    """Thesis eq. 4.1, ``|f_t| ≤ μ f_n``: a point contact, no moment transmitted (m_n and ω_n ignored)."""

    name = "cone"

    def gauge(self, x):
        return np.hypot(x[..., 0], x[..., 1])

    def load(self, eta):
        t, e = meridian(eta)
        return _assemble(e, np.ones_like(t), np.zeros_like(t))

    def normal(self, x):
        t, e = meridian(x)
        return _assemble(e, np.ones_like(t), np.zeros_like(t))

    def cone(self, x):
        t, e = meridian(x)
        z = np.zeros_like(t)
        return e, z, z.copy(), np.zeros(t.shape, bool)


class DecoupledShape:
    """Thesis eq. 4.2, ``|f_t| ≤ μ f_n`` and ``|m_n| ≤ m_max``: a cylinder with two sharp rims."""

    name = "decoupled"

    def gauge(self, x):
        return np.maximum(np.hypot(x[..., 0], x[..., 1]), np.abs(x[..., 2]))

    def load(self, eta):
        # support h(η) = |η_12| + |η_3|, maximised at (η̂_12, sign η_3); a zero part picks the face's middle
        t, e = meridian(eta)
        return _assemble(e, (t > 0).astype(float), np.sign(eta[..., 2]))

    def _parts(self, x):
        t, e = meridian(x)
        s = x[..., 2]
        g = np.maximum(t, np.abs(s))
        edge = np.abs(t - np.abs(s)) <= KINK_TOL * g
        side = (t > np.abs(s)) & ~edge
        return t, e, s, edge, side

    def normal(self, x):
        t, e, s, edge, side = self._parts(x)
        sg = np.sign(s)
        a = np.where(edge, np.sqrt(0.5), np.where(side, 1.0, 0.0))
        b = np.where(edge, np.sqrt(0.5) * sg, np.where(side, 0.0, sg))
        return _assemble(e, a, b)

    def cone(self, x):
        t, e, s, edge, side = self._parts(x)
        top = np.where(s >= 0, _HALF_PI, -_HALF_PI)
        psi_min = np.where(side, 0.0, np.where(edge, np.minimum(0.0, top), top))
        psi_max = np.where(side, 0.0, np.where(edge, np.maximum(0.0, top), top))
        return e, psi_min, psi_max, t == 0


class LinearizedShape:
    """Thesis eq. 4.4, ``f_t + A|m_n| ≤ μ f_n`` with A = μ f_n/m_max, i.e. ``|f′| + |m′| ≤ 1``: a bicone
    with a rim (s = 0) and two apexes (t = 0), the convex hull of the rim circle and the apexes."""

    name = "linearized"

    def gauge(self, x):
        return np.hypot(x[..., 0], x[..., 1]) + np.abs(x[..., 2])

    def load(self, eta):
        # support h(η) = max(|η_12|, |η_3|): the rim wins when |η_12| > |η_3|, the apex when smaller;
        # a tie (ψ = ±45°) is a whole generatrix: its mid-point.
        t, e = meridian(eta)
        s = eta[..., 2]
        tie = t == np.abs(s)
        a = np.where(tie, 0.5, (t > np.abs(s)).astype(float))
        b = np.where(tie, 0.5 * np.sign(s), np.where(t > np.abs(s), 0.0, np.sign(s)))
        return _assemble(e, a, b)

    def _parts(self, x):
        t, e = meridian(x)
        s = x[..., 2]
        g = t + np.abs(s)
        rim = np.abs(s) <= KINK_TOL * g
        apex = (t <= KINK_TOL * g) & ~rim
        return t, e, s, rim, apex

    def normal(self, x):
        t, e, s, rim, apex = self._parts(x)
        sg = np.sign(s)
        a = np.where(rim, 1.0, np.where(apex, 0.0, np.sqrt(0.5)))
        b = np.where(rim, 0.0, np.where(apex, sg, np.sqrt(0.5) * sg))
        return _assemble(e, a, b)

    def cone(self, x):
        t, e, s, rim, apex = self._parts(x)
        sg = np.where(s >= 0, 1.0, -1.0)
        face = sg * _QUARTER_PI
        # rim: the fan between the two cone sides; apex: the circular cone between the side and the axis
        psi_min = np.where(rim, -_QUARTER_PI, np.where(apex, np.minimum(face, sg * _HALF_PI), face))
        psi_max = np.where(rim, _QUARTER_PI, np.where(apex, np.maximum(face, sg * _HALF_PI), face))
        e = np.where(apex[..., None], np.array([1.0, 0.0]), e)
        return e, psi_min, psi_max, apex
