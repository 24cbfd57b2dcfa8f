"""Friction limit surfaces of one contact (thesis §4.2.2 and §5.2.3; SPEC §6).

A contact with normal force ``f_n > 0``, Coulomb coefficient ``μ`` and torsion limit ``m_max`` can sustain
the friction load ``ℓ = (f_l, f_m, m_n)`` (tangential force and normal moment, by the finger on the object,
in P axes) while ``ℓ`` is inside its limit surface; on the surface it slides with the slip twist
``ξ = (v_l, v_m, ω_n)`` (the finger's motion relative to the object at the contact) along the surface's
outward normal at ``ℓ`` (maximum dissipation, thesis eqs. 5.8–5.14: ``ℓ`` and ``ξ`` point the same way).

``pg.limit_surface(model, mu, f_n, ...)`` builds a :class:`LimitSurface`:

* ``gauge(load)``: ``s ≥ 0`` with ``load/s`` on the surface (the thesis's ratio α, eqs. 4.9 and 4.12);
* ``load(twist)``: the load that slides with ``twist``, ``argmax {ℓ·ξ : ℓ in the surface}``;
* ``twist(load)``: the unit slip twist (Euclidean norm 1 in SI numbers) along the outward normal at the
  surface point ``load/gauge(load)``; ``normal(load)`` is the gradient of the gauge itself;
* ``normal_cone(load)`` and ``project_twist(load, twist)``: the set of slip twists at kinks (the
  decoupled cylinder's rims, the linearized bicone's rim and apexes), for sliding integrators.

All are vectorised over the leading axes of ``(…, 3)`` arrays. Internally every surface works in the
normalised coordinates of eq. 5.8, ``x = (f_l/(μ f_n), f_m/(μ f_n), m_n/m_max)`` and ``η = (v_l, v_m, λ ω_n)``
with ``λ = m_max/(μ f_n)`` (eq. 5.11); ``ℓ·ξ = μ f_n (x·η)``. Angles of twists (``psi``) are measured there.
A surface scales with ``f_n`` and ``μ`` at fixed λ (SPEC §6–7: ``m_max′ = λ μ′ f_n′``), so it is a homothety:
``gauge(ℓ)`` at ``f_n′`` is ``gauge(ℓ)·f_n/f_n′`` (the ``f_n=`` arguments and :meth:`LimitSurface.with_normal_force`).
"""

from __future__ import annotations

import dataclasses
import difflib
from typing import Any, Callable

import numpy as np

from ..io.arguments import check_bounded_array, check_number
from ..errors import InvalidGraspError
from ..results import Result
from ..validation import check_array
from .limit_models import ConeShape, DecoupledShape, EllipseShape, LinearizedShape, meridian

__all__ = ["LimitSurface", "NormalCone", "limit_surface", "LIMIT_SURFACE_MODELS", "PRESSURE_MODELS"]

LIMIT_SURFACE_MODELS = ("cone", "decoupled", "ellipse", "linearized", "exact")
PRESSURE_MODELS = ("uniform", "hertz", "parabolic")
_ANALYTIC = {"cone": ConeShape, "decoupled": DecoupledShape, "ellipse": EllipseShape,
             "linearized": LinearizedShape}


@dataclasses.dataclass(frozen=True, eq=False)
class NormalCone(Result):
    """The set of slip twists normal to a limit surface at given loads (in normalised twist coordinates).

    All our surfaces are axisymmetric about the n axis (sampled exact surfaces excepted, whose normal is
    reported as a single ray). At a load whose tangential part points along ``axis`` (unit, in the (l, m)
    plane), the normal cone is the fan of twists ``η = (cos ψ·axis, sin ψ)`` (``η = (v_l, v_m, λ ω_n)``) with
    ``psi_min ≤ ψ ≤ psi_max``. Where ``apex`` is True (the load has no tangential part) the cone is that fan
    revolved about the n axis (``axis`` is then ``(1, 0)`` by convention): the linearized model's apexes
    give a circular cone of half-angle 45° about ±n.

    Attributes
    ----------
    axis : (…, 2) unit tangential direction of the load.
    psi_min, psi_max : (…) boundary angles ψ (radians, in [−π/2, π/2]); equal where the surface is smooth.
    apex : (…) bool, the load is on the n axis.
    generators : (…, 2, 3) the raw unit slip twists ``(v_l, v_m, ω_n)`` at ``psi_min`` and ``psi_max`` in
        the ``axis`` meridian (Euclidean norm 1).
    """

    axis: np.ndarray
    psi_min: np.ndarray
    psi_max: np.ndarray
    apex: np.ndarray
    generators: np.ndarray

    @property
    def smooth(self) -> np.ndarray:
        """True where the normal is unique."""
        return self.psi_min == self.psi_max


@dataclasses.dataclass(frozen=True, eq=False)
class LimitSurface(Result):
    """A friction limit surface; build it with :func:`limit_surface`.

    Attributes
    ----------
    model : "cone" | "decoupled" | "ellipse" | "linearized" | "exact".
    mu, f_n : Coulomb coefficient and normal force (N).
    m_max : largest normal moment (N·m), 0 for "cone"; lam : λ = m_max/(μ f_n) (m, eq. 5.11).
    pressure, radius : the pressure model ("uniform", "hertz", "parabolic", "callable", "samples") and disk
        radius a (m) when the surface (or its m_max) came from a pressure distribution, else None.
    points, weights : sampled pressures only: the (N, 2) points in the (l, m) plane (m) and the fraction of
        f_n each carries (sums to 1).

    Examples
    --------
    >>> import pingrasp as pg
    >>> ls = pg.limit_surface("ellipse", mu=0.5, f_n=2.0, m_max=0.01)
    >>> ls.lam
    0.01
    >>> ls.load([1.0, 0.0, 100.0]).round(6).tolist()   # twist angle atan2(λω, |v|) = 45°
    [0.707107, 0.0, 0.007071]
    >>> float(ls.gauge([0.5, 0.0, 0.0])), ls.twist([1.0, 0.0, 0.0]).tolist()
    (0.5, [1.0, 0.0, 0.0])
    """

    model: str
    mu: float
    f_n: float
    m_max: float
    lam: float
    pressure: str | None = None
    radius: float | None = None
    points: np.ndarray | None = None
    weights: np.ndarray | None = None
    _shape: Any = dataclasses.field(default=None, repr=False)

    _private_fields = ("_shape",)

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        base = all(_fields_equal(getattr(self, f.name), getattr(other, f.name))
                   for f in dataclasses.fields(self) if f.name != "_shape")
        return base and self._shape == other._shape

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------ scaling
    @property
    def f_max(self) -> float:
        """The largest tangential force μ f_n (N)."""
        return self.mu * self.f_n

    def with_normal_force(self, f_n: float) -> "LimitSurface":
        """The same surface at normal force ``f_n`` with μ and λ fixed (SPEC §6: ``m_max′ = λ μ f_n′``)."""
        f_n = check_number(f_n, "f_n", positive=True)
        return dataclasses.replace(self, f_n=f_n, m_max=self.lam * self.mu * f_n)

    def with_mu(self, mu: float) -> "LimitSurface":
        """The same surface with Coulomb coefficient ``mu`` (e.g. kinetic μ_k) at the same λ (SPEC §7:
        ``m_max′ = λ μ′ f_n``, as ``m_max = μ∫p ρ dA`` scales with μ)."""
        mu = check_number(mu, "mu", positive=True)
        return dataclasses.replace(self, mu=mu, m_max=self.lam * mu * self.f_n)

    # ------------------------------------------------------------------ coordinates
    def _factor(self, f_n, lead: tuple) -> np.ndarray:
        """f_n′/f_n with a trailing axis, checked to broadcast against the leading shape of the loads or
        twists (the surface is a homothety in f_n at fixed λ)."""
        arr = check_array(f_n, "f_n")
        if np.any(arr <= 0):
            raise InvalidGraspError(f"f_n must be positive (a separating contact has no limit surface); "
                                    f"got min {arr.min():.6g}")
        try:
            np.broadcast_shapes(lead, arr.shape)
        except ValueError:
            raise InvalidGraspError(f"f_n of shape {arr.shape} does not broadcast against loads/twists of "
                                    f"leading shape {lead}") from None
        return (arr / self.f_n)[..., None]

    def _scale(self) -> np.ndarray:
        return np.array([self.f_max, self.f_max, self.m_max])

    def _x(self, load, name: str = "load", f_n=None) -> np.ndarray:
        """Raw loads -> normalised loads (for "cone" the moment is dropped)."""
        arr = _vectors(load, name)
        x = arr / np.where(self._scale() > 0, self._scale(), np.inf)
        return x if f_n is None else x / self._factor(f_n, arr.shape[:-1])

    def _eta(self, twist, name: str = "twist") -> np.ndarray:
        """Raw slip twists -> normalised twists η = (v_l, v_m, λ ω_n); zero twists are refused."""
        arr = _vectors(twist, name)
        eta = arr * np.array([1.0, 1.0, self.lam])
        if self.model == "cone":
            bad = np.hypot(eta[..., 0], eta[..., 1]) == 0
            what = ("has v_l = v_m = 0: a point contact (model 'cone') transmits no moment, so its load "
                    "is set by the tangential slip velocity only")
        else:
            bad = ~np.any(eta != 0, axis=-1)
            what = "is zero: the load of a zero slip twist is undefined (a sticking contact carries any load inside the surface)"
        _refuse(bad, name, what)
        return eta

    def _raw_twist(self, eta: np.ndarray, unit: bool = True) -> np.ndarray:
        w = eta[..., 2] / self.lam if self.lam > 0 else np.zeros_like(eta[..., 2])
        xi = np.concatenate([eta[..., :2], w[..., None]], axis=-1)
        if not unit:
            return xi
        n = np.linalg.norm(xi, axis=-1, keepdims=True)
        return xi / np.where(n > 0, n, 1.0)

    def _nonzero_load(self, load, name: str = "load") -> np.ndarray:
        x = self._x(load, name)
        if self.model == "cone":
            bad = np.hypot(x[..., 0], x[..., 1]) == 0
            what = "has no tangential part: the normal of the Coulomb cone is undefined there"
        else:
            bad = ~np.any(x != 0, axis=-1)
            what = "is zero: the normal of a limit surface is undefined at the origin"
        _refuse(bad, name, what)
        return x

    # ------------------------------------------------------------------ the surface
    def gauge(self, load, f_n=None) -> np.ndarray:
        """``s ≥ 0`` such that ``load/s`` is on the surface (1 on it, < 1 inside; thesis α of eqs. 4.9, 4.12).

        ``load``: (…, 3) friction loads (f_l, f_m, m_n). ``f_n``: optional normal forces, broadcast against
        the leading axes (e.g. one per load, or many for one load); the surface is evaluated at ``f_n``
        with μ and λ fixed (SPEC §6)."""
        return self._shape.gauge(self._x(load, "load", f_n))[()]

    def load(self, twist, f_n=None) -> np.ndarray:
        """(…, 3) loads on the surface that slide with the (…, 3) slip twists (v_l, v_m, ω_n): the maximiser
        of the dissipation ℓ·ξ over the surface (eqs. 5.8–5.14). Zero twists are refused."""
        eta = self._eta(twist)
        x = self._shape.load(eta)
        scale = self._scale()
        if f_n is not None:
            x = x * self._factor(f_n, eta.shape[:-1])
        return x * scale

    def dissipation(self, twist, f_n=None) -> np.ndarray:
        """The largest frictional power ``max ℓ·ξ`` over the surface (its support function), (…)."""
        xi = _vectors(twist, "twist")
        return np.sum(self.load(xi, f_n) * xi, axis=-1)

    def twist(self, load) -> np.ndarray:
        """(…, 3) unit slip twists (Euclidean norm 1 of (v_l, v_m, ω_n) in SI numbers) along the outward normal
        at the surface point ``load/gauge(load)`` (normality). At kinks: the bisector of the normal cone
        (see :meth:`normal_cone`). Zero loads are refused."""
        return self._raw_twist(self._shape.normal(self._nonzero_load(load)))

    def normal(self, load, f_n=None) -> np.ndarray:
        """The gradient of the gauge with respect to the raw load, (…, 3), units 1/N, 1/N, 1/(N·m).

        It is parallel to :meth:`twist` and satisfies ``normal(ℓ)·ℓ = gauge(ℓ)`` (Euler, the gauge being
        homogeneous of degree 1). At kinks it is the subgradient along the normal cone's bisector."""
        x = self._nonzero_load(load)
        eta = self._shape.normal(x)
        g = self._shape.gauge(x)
        # ∇_x G = η G/(x·η) for any normal η at x; the raw gradient is ∇_x G / scale
        grad_x = eta * (g / np.sum(x * eta, axis=-1))[..., None]
        grad = grad_x / np.where(self._scale() > 0, self._scale(), np.inf)
        if f_n is not None:
            grad = grad / self._factor(f_n, x.shape[:-1])
        return grad

    def normal_cone(self, load) -> NormalCone:
        """The normal cone at the surface points ``load/gauge(load)``: see :class:`NormalCone`."""
        x = self._nonzero_load(load)
        axis, psi_min, psi_max, apex = self._shape.cone(x)
        psi = np.stack([psi_min, psi_max], axis=-1)
        eta = np.concatenate([np.cos(psi)[..., None] * axis[..., None, :], np.sin(psi)[..., None]], axis=-1)
        if self.model == "cone":
            eta[..., 2] = 0.0
        return NormalCone(axis, psi_min, psi_max, apex, self._raw_twist(eta))

    def project_twist(self, load, twist) -> np.ndarray:
        """The slip twist in the normal cone at ``load`` nearest to ``twist`` (Euclidean in normalised
        coordinates η = (v_l, v_m, λ ω_n)), returned in raw units with its magnitude (not normalised).

        A ``twist`` already in the cone is returned unchanged; one in the polar cone (no admissible slip
        has a positive component along it) gives zeros. Use it where a sliding integrator wants the
        admissible slip closest to a demanded one at an edge or apex."""
        x = self._nonzero_load(load)
        d = _vectors(twist, "twist") * np.array([1.0, 1.0, self.lam])
        x, d = np.broadcast_arrays(x, d)
        axis, psi_min, psi_max, apex = self._shape.cone(x)
        dt, de = meridian(d)
        # at an apex the cone is revolved about n: work in the twist's own meridian
        e = np.where(apex[..., None], de, axis)
        a = np.sum(d[..., :2] * e, axis=-1)
        b = d[..., 2]
        pa, pb = _project_fan(a, b, psi_min, psi_max)
        eta = np.concatenate([pa[..., None] * e, pb[..., None]], axis=-1)
        return self._raw_twist(eta, unit=False)


def _project_fan(a, b, lo, hi):
    """Euclidean projection of the 2-D points (a, b) onto the fans {r(cos ψ, sin ψ): r ≥ 0, lo ≤ ψ ≤ hi}."""
    phi = np.arctan2(b, a)
    inside = (phi >= lo) & (phi <= hi) & ((a != 0) | (b != 0))
    best_a, best_b = np.zeros_like(a), np.zeros_like(b)
    best_d = a * a + b * b           # distance² to the apex (the projection when nothing is closer)
    for psi in (lo, hi):
        c, s = np.cos(psi), np.sin(psi)
        r = np.maximum(a * c + b * s, 0.0)
        dist = (a - r * c) ** 2 + (b - r * s) ** 2
        closer = dist < best_d
        best_a, best_b = np.where(closer, r * c, best_a), np.where(closer, r * s, best_b)
        best_d = np.minimum(dist, best_d)
    return np.where(inside, a, best_a), np.where(inside, b, best_b)


def _fields_equal(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return a is not None and b is not None and np.shape(a) == np.shape(b) and bool(np.array_equal(a, b))
    return a == b



#: Most loads or twists one call evaluates: the exact surfaces take about 45 µs each (1e6: some 45 s), the
#: closed-form models far less; split larger sets into batches.
MAX_VECTORS = 1_000_000


def _vectors(value, name: str) -> np.ndarray:
    arr = check_bounded_array(value, name)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise InvalidGraspError(f"{name} must have shape (..., 3) (components l, m, n-moment/rotation), "
                                f"got shape {arr.shape}")
    if arr.size > 3 * MAX_VECTORS:
        raise InvalidGraspError(f"{name} holds {arr.size // 3} vectors; one call evaluates at most {MAX_VECTORS:,} "
                                "(bounded time): split them into batches")
    return arr


def _refuse(bad: np.ndarray, name: str, what: str) -> None:
    if np.any(bad):
        idx = tuple(int(i) for i in np.argwhere(bad)[0]) if np.ndim(bad) else ()
        where = f"{name}[{', '.join(map(str, idx))}]" if idx else name
        raise InvalidGraspError(f"{where} {what}")


def _check_model(model) -> str:
    if not isinstance(model, str) or model not in LIMIT_SURFACE_MODELS:
        close = difflib.get_close_matches(str(model).lower(), LIMIT_SURFACE_MODELS, n=1, cutoff=0.5)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise InvalidGraspError(f"model must be one of {', '.join(map(repr, LIMIT_SURFACE_MODELS))}; "
                                f"got {model!r}{hint}")
    return model


def limit_surface(model: str, mu: float, f_n: float, m_max: float | None = None, radius: float | None = None,
                  pressure: str | Callable | tuple | None = None) -> LimitSurface:
    """Build the friction limit surface of one contact (thesis §4.2.2, SPEC §6).

    Parameters
    ----------
    model : "cone" (point contact, eq. 4.1, m_n ignored), "decoupled" (eq. 4.2: |f_t| ≤ μ f_n and
        |m_n| ≤ m_max), "ellipse" (eq. 4.3: |f′|² + m′² ≤ 1), "linearized" (eq. 4.4: |f′| + |m′| ≤ 1, i.e.
        A = μ f_n/m_max), or "exact" (Coulomb friction integrated over a planar patch).
    mu, f_n : Coulomb coefficient and normal force, both > 0.
    m_max : torsion limit (N·m, > 0) of the soft models. Instead of it, give ``radius`` (and ``pressure``,
        default "uniform"): m_max is then the first polar moment μ∫p ρ dA of that pressure.
    radius : disk radius a (m) of the pressure models.
    pressure : "uniform", "hertz" (p ∝ √(1 − ρ²/a²)), "parabolic" (p ∝ 1 − ρ²/a²) or a callable p(ρ)
        (vectorised over ndarrays, ≥ 0 on [0, a], smooth inside the disk: kinks or jumps at ρ < a lower the
        accuracy of the ρ quadrature, an edge at ρ = a does not) on the disk of ``radius``; or samples
        ``(points, forces)``: (N, 2) points in the (l, m) plane about the contact point and (N,) normal
        forces ≥ 0. Any pressure is normalised to carry ``f_n``.

    Examples
    --------
    The ellipse (eq. 4.3) with μ f_n = 1 N and m_max = 0.01 N·m: a load (f_l, f_m, m_n) = (0.5, 0, 0.005) has
    |f′|² + m′² = 0.25 + 0.25, so its gauge is √0.5; a pure sliding twist gets the load μ f_n along it
    (maximum dissipation); the exact uniform disk of radius a has m_max = (2/3) μ f_n a:

    >>> import pingrasp as pg
    >>> ls = pg.limit_surface("ellipse", 0.5, 2.0, m_max=0.01)
    >>> ls.gauge([[0.5, 0, 0.005], [1.0, 0, 0]]).round(6).tolist(), ls.load([1.0, 0, 0]).round(6).tolist()
    ([0.707107, 1.0], [1.0, 0.0, 0.0])
    >>> round(float(pg.limit_surface("exact", 0.5, 2.0, radius=0.01).m_max), 8)     # (2/3)(0.5)(2)(0.01)
    0.00666667
    """
    model = _check_model(model)
    mu = check_number(mu, "mu", positive=True)
    f_n = check_number(f_n, "f_n", positive=True)
    if model == "cone":
        for name, val in (("m_max", m_max), ("radius", radius), ("pressure", pressure)):
            if val is not None:
                raise InvalidGraspError(f"{name} is not used by model 'cone' (a point contact transmits no "
                                        f"moment); use 'ellipse', 'linearized', 'decoupled' or 'exact'")
        return LimitSurface("cone", mu, f_n, 0.0, 0.0, _shape=ConeShape())
    if model == "exact":
        if m_max is not None:
            raise InvalidGraspError("m_max is not an input of model 'exact': it is the first polar moment "
                                    "μ∫p ρ dA of the pressure (give radius and pressure instead)")
        return _exact_surface(mu, f_n, radius, pressure)
    if m_max is not None:
        if radius is not None or pressure is not None:
            raise InvalidGraspError("give either m_max or radius (with pressure), not both")
        m_max = check_number(m_max, "m_max", positive=True)
        return LimitSurface(model, mu, f_n, m_max, m_max / (mu * f_n), _shape=_ANALYTIC[model]())
    if radius is None and pressure is None:
        raise InvalidGraspError(f"model {model!r} (a soft contact) needs m_max > 0, or radius and pressure "
                                f"to compute it")
    patch = _patch(radius, pressure)
    lam = patch.lam
    return LimitSurface(model, mu, f_n, lam * mu * f_n, lam, pressure=patch.pressure, radius=patch.radius,
                        points=patch.points, weights=patch.weights, _shape=_ANALYTIC[model]())


def _patch(radius, pressure):
    """The normalised contact patch of a pressure description (exact_disk / exact_samples)."""
    from .exact_disk import axisymmetric_patch
    from .exact_samples import sampled_patch

    if pressure is not None and not isinstance(pressure, str) and not callable(pressure):
        if radius is not None:
            raise InvalidGraspError("radius is not used with sampled pressures (points, forces)")
        return sampled_patch(pressure)
    return axisymmetric_patch(check_number(radius, "radius", positive=True) if radius is not None else _missing_radius(),
                              "uniform" if pressure is None else pressure)


def _missing_radius():
    raise InvalidGraspError("radius is required with a named or callable pressure (the disk radius a, m)")


def _exact_surface(mu, f_n, radius, pressure) -> LimitSurface:
    if radius is None and pressure is None:
        raise InvalidGraspError("model 'exact' needs a pressure: radius (with pressure 'uniform', 'hertz', "
                                "'parabolic' or a callable p(ρ)) or pressure=(points, forces)")
    patch = _patch(radius, pressure)
    lam = patch.lam
    return LimitSurface("exact", mu, f_n, lam * mu * f_n, lam, pressure=patch.pressure, radius=patch.radius,
                        points=patch.points, weights=patch.weights, _shape=patch)
