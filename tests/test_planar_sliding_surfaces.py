"""Stand-in limit surfaces and a brute-force least-dissipation oracle for the planar-sliding tests.

The stand-ins implement the contract planar_sliding relies on (SPEC §6: vectorised ``load(twist)`` — the load
on the surface that slides with that twist — and ``gauge(load)``, plus ``m_max``) for the analytic models, in
world (f_x, f_y, m_z) / (v_x, v_y, ω_z) components. They are checked here against brute force (maximum
dissipation over a dense sample of the surface), so that the solver tests rest on verified surfaces. The
oracle minimises the dissipated power from the closed-form support functions h(ξ), not from ``load``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import pingrasp as pg


class StandIn:
    """Common parts: a = μ f_n (N), b = m_max (N·m)."""

    def __init__(self, a: float, b: float = 0.0):
        self.a, self.b = float(a), float(b)
        self.m_max = self.b
        self.lam = self.b / self.a

    @staticmethod
    def _split(x):
        x = np.asarray(x, float)
        return x[..., :2], x[..., 2]


class Cone(StandIn):
    """Point finger: |f| ≤ μ f_n, no moment (SPEC "cone")."""

    def __init__(self, a: float):
        super().__init__(a, 0.0)

    def support(self, xi):
        v, _ = self._split(xi)
        return self.a * np.linalg.norm(v, axis=-1)

    def load(self, xi):
        v, _ = self._split(xi)
        f = self.a * v / np.linalg.norm(v, axis=-1, keepdims=True)
        return np.concatenate([f, np.zeros(f.shape[:-1] + (1,))], axis=-1)

    def gauge(self, load):
        f, _ = self._split(load)
        return np.linalg.norm(f, axis=-1) / self.a


class Ellipse(StandIn):
    """|f'|² + m'² ≤ 1 (eq. 4.3)."""

    def support(self, xi):
        v, w = self._split(xi)
        return np.sqrt(self.a ** 2 * np.sum(v * v, axis=-1) + self.b ** 2 * w * w)

    def load(self, xi):
        v, w = self._split(xi)
        h = self.support(xi)[..., None]
        return np.concatenate([self.a ** 2 * v, (self.b ** 2 * w)[..., None]], axis=-1) / h

    def gauge(self, load):
        f, m = self._split(load)
        return np.sqrt(np.sum(f * f, axis=-1) / self.a ** 2 + m * m / self.b ** 2)


class Linearized(StandIn):
    """|f'| + |m'| ≤ 1 (eq. 4.4): a double cone, h = max(a|v|, b|ω|)."""

    def support(self, xi):
        v, w = self._split(xi)
        return np.maximum(self.a * np.linalg.norm(v, axis=-1), self.b * np.abs(w))

    def load(self, xi):
        v, w = self._split(xi)
        nv = np.linalg.norm(v, axis=-1, keepdims=True)
        rim = self.a * nv >= self.b * np.abs(w)[..., None]
        f = np.where(rim, self.a * v / np.where(nv > 0, nv, 1.0), 0.0)
        m = np.where(rim[..., 0], 0.0, self.b * np.sign(w))
        return np.concatenate([f, m[..., None]], axis=-1)

    def gauge(self, load):
        f, m = self._split(load)
        return np.linalg.norm(f, axis=-1) / self.a + np.abs(m) / self.b


class Decoupled(StandIn):
    """|f| ≤ μ f_n and |m| ≤ m_max (eq. 4.2): h = a|v| + b|ω|."""

    def support(self, xi):
        v, w = self._split(xi)
        return self.a * np.linalg.norm(v, axis=-1) + self.b * np.abs(w)

    def load(self, xi):
        v, w = self._split(xi)
        nv = np.linalg.norm(v, axis=-1, keepdims=True)
        f = self.a * v / np.where(nv > 0, nv, 1.0)
        return np.concatenate([f, (self.b * np.sign(w))[..., None]], axis=-1)

    def gauge(self, load):
        f, m = self._split(load)
        return np.maximum(np.linalg.norm(f, axis=-1) / self.a, np.abs(m) / self.b)


class Patch(StandIn):
    """Exact Coulomb friction of sampled pressure points x_k (local, about the contact) with forces N_k:
    h(ξ) = μ Σ N_k |v + ω ẑ × x_k| (a sum of norms). Its gauge is found by brute force (tests only)."""

    def __init__(self, mu: float, pts, forces):
        self.mu, self.x, self.N = float(mu), np.asarray(pts, float), np.asarray(forces, float)
        a = mu * self.N.sum()
        b = mu * np.sum(self.N * np.linalg.norm(self.x, axis=1))
        super().__init__(a, b)

    def _vel(self, xi):
        v, w = self._split(xi)
        return v[..., None, :] + w[..., None, None] * np.stack([-self.x[:, 1], self.x[:, 0]], -1)

    def support(self, xi):
        return self.mu * np.sum(self.N * np.linalg.norm(self._vel(xi), axis=-1), axis=-1)

    def load(self, xi):
        s = self._vel(xi)
        s = s / np.linalg.norm(s, axis=-1, keepdims=True)
        f = self.mu * np.einsum("k,...kj->...j", self.N, s)
        m = self.mu * np.einsum("k,...k->...", self.N, self.x[:, 0] * s[..., 1] - self.x[:, 1] * s[..., 0])
        return np.concatenate([f, m[..., None]], axis=-1)

    def gauge(self, load):
        """max_ξ ℓ·ξ / h(ξ) (the polar of the support function): best of a scaled sample, then refined."""
        load = np.asarray(load, float)
        d = _sphere(2000) * np.array([1.0, 1.0, 1.0 / self.lam])
        flat = load.reshape(-1, 3)
        out = np.empty(len(flat))
        for j, ell in enumerate(flat):
            vals = d @ ell / self.support(d)
            k = int(np.argmax(vals))
            if not np.any(ell):
                out[j] = 0.0
                continue
            r = minimize(lambda x: -(x @ ell) / self.support(x), d[k], method="Nelder-Mead",
                         options={"xatol": 1e-12, "fatol": 1e-15, "maxiter": 3000})
            out[j] = max(vals[k], -r.fun)
        return out.reshape(load.shape[:-1])


def _sphere(n: int, seed: int = 7) -> np.ndarray:
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def random_surface(rng, kind: str | None = None):
    kind = kind or rng.choice(["cone", "ellipse", "linearized", "decoupled"])
    a = rng.uniform(0.5, 2.0)
    b = a * rng.uniform(0.01, 0.05)
    return {"cone": lambda: Cone(a), "ellipse": lambda: Ellipse(a, b), "linearized": lambda: Linearized(a, b),
            "decoupled": lambda: Decoupled(a, b)}[kind]()


# ---------------------------------------------------------------------------------------------- oracle
def oracle_dissipation(t, points, twists, surfaces) -> float:
    """Σ h_i(u_i − A_i t) from the closed-form support functions."""
    p, u = np.asarray(points, float), np.asarray(twists, float)
    t = np.asarray(t, float)
    vel = t[:2] + t[2] * np.column_stack([-p[:, 1], p[:, 0]])
    xi = u - np.column_stack([vel, np.full(len(p), t[2])])
    return float(sum(s.support(x) for s, x in zip(surfaces, xi)))


def oracle_minimum(points, twists, surfaces, starts: int = 12, seed: int = 0) -> tuple[float, np.ndarray]:
    """Brute force: Nelder–Mead on the nonsmooth objective from many random starts plus every finger's twist
    carried to (0, 0) (the candidates where one contact sticks), each restarted until it stops improving."""
    rng = np.random.default_rng(seed)
    p, u = np.asarray(points, float), np.asarray(twists, float)
    scale = np.abs(u).max() + 1e-300
    x0s = [np.array([ui[0] + ui[2] * pi[1], ui[1] - ui[2] * pi[0], ui[2]]) for pi, ui in zip(p, u)]
    x0s += [rng.normal(size=3) * scale for _ in range(starts)]
    best = (np.inf, None)
    for x0 in x0s:
        x = x0
        for _ in range(6):
            r = minimize(oracle_dissipation, x, args=(p, u, surfaces), method="Nelder-Mead",
                         options={"xatol": 1e-12, "fatol": 1e-14, "maxiter": 4000, "maxfev": 8000})
            if np.allclose(r.x, x, atol=1e-13):
                break
            x = r.x
        if r.fun < best[0]:
            best = (float(r.fun), r.x)
    return best


# ---------------------------------------------------------------------------------------------- self-checks
@pytest.mark.parametrize("kind", ["cone", "ellipse", "linearized", "decoupled", "patch"])
def test_stand_in_surfaces_follow_maximum_dissipation(kind):
    """load(ξ) is on the surface (gauge 1) and dissipates at least as much as any sampled surface point."""
    rng = np.random.default_rng(11)
    if kind == "patch":
        pts = rng.uniform(-0.01, 0.01, size=(40, 2))
        ls = Patch(0.8, pts, rng.uniform(0.5, 1.5, 40))
    else:
        ls = random_surface(rng, kind)
    xi = rng.normal(size=(50, 3)) * np.array([1.0, 1.0, 30.0])
    load = ls.load(xi)
    np.testing.assert_allclose(ls.gauge(load), 1.0, atol=1e-8 if kind == "patch" else 1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", load, xi), ls.support(xi), rtol=1e-12)
    # surface samples: load of many twists, scaled onto the surface; none dissipates more than load(ξ)
    samples = ls.load(_sphere(3000) * np.array([1.0, 1.0, 1.0 / max(ls.lam, 1e-3)]))
    assert np.all(samples @ xi.T <= np.einsum("ij,ij->i", load, xi) * (1 + 1e-12) + 1e-12)


def test_oracle_finds_known_minimum():
    """The symmetric business card (Ex. 6.3) with ellipses: ω = −v r/(r² + λ²) (λ cot ψ = λ²/r)."""
    r, v, lam = 0.02, 1e-3, 0.01
    s = [Ellipse(1.0, lam), Ellipse(1.0, lam)]
    val, t = oracle_minimum([[0, r], [0, -r]], [[v, 0, 0], [-v, 0, 0]], s, starts=4)
    assert t[2] == pytest.approx(-v * r / (r * r + lam * lam), rel=1e-6)


def test_pingrasp_is_this_worktree():
    assert hasattr(pg, "planar_sliding")
