"""The exact limit surface of Coulomb friction over sampled contact pressures (points with normal forces).

N points x_i in the (l, m) plane carry the fractions w_i of the normal force (Σw_i = 1). In normalised
coordinates (thesis eq. 5.8; λ = Σ w_i |x_i| = m_max/(μ f_n), y_i = x_i/λ) a normalised slip twist
η = (v, λω) makes point i slip with u_i = η_12 + η_3 ẑ × y_i, and

    h(η) = Σ w_i |u_i|                    (support function: the dissipation, /μ f_n)
    x(η) = ∇h = (Σ w_i û_i, Σ w_i (y_i × û_i)·ẑ)   (the load, maximum dissipation)

(the Minkowski sum of the points' Coulomb disks, thesis §4.2.2 property 1). A point at the instantaneous
centre of rotation (u_i = 0) contributes the middle of its disk (û_i = 0).

The gauge is found by polar duality: G(x) = max_η x·η/h(η) = 1/min{h(η) : x·η = 1}, a convex problem on a
plane in twist space (2 unknowns). It is solved for all loads at once by damped Newton steps on the
smoothed h_ε = Σ w_i √(|u_i|² + ε²) with ε lowered from 1e-2 to 1e-14 (h is not differentiable at twists
that rotate about a sample point; those are the flat faces of the surface). The result is then made exact
(ε = 0): any η gives the lower bound x·η/h(η) ≤ G(x), and we take the largest of the Newton iterate's and
of the two nearest "rotation about a sample" candidates, which are the optimum when the ray meets a face.
The maximiser η is the outward normal (the slip twist) at x/G(x). Non-degenerate samples (three or more
not on one line) give a smooth surface; degenerate ones have edges, where ``normal`` returns one element of
the normal cone.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import GraspWarning, InvalidGraspError
from ..validation import check_array

__all__ = ["SampledPatch", "sampled_patch"]

_CHUNK = 1 << 16          # loads × samples per block (cache-sized temporaries)
_EPS0, _EPS_MIN = 1e-2, 1e-14


class SampledPatch:
    """Sampled pressures and their exact limit surface, in normalised coordinates."""

    pressure = "samples"
    radius = None

    def __init__(self, points: np.ndarray, weights: np.ndarray):
        self.points = points
        self.weights = weights
        self.lam = float(np.sum(weights * np.hypot(points[:, 0], points[:, 1])))
        y = points / self.lam
        self._y = y
        self._jy = np.stack([-y[:, 1], y[:, 0]], axis=-1)       # ẑ × y_i
        self._w = weights

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, SampledPatch) and np.array_equal(self.points, other.points)
                and np.array_equal(self.weights, other.weights))

    def _blocks(self, n: int):
        step = max(1, _CHUNK // max(1, self._w.size))
        return [slice(i, min(i + step, n)) for i in range(0, n, step)]

    def _slip(self, eta):
        """(L, N) slip velocity components of the samples, u_i = η_12 + η_3 ẑ × y_i."""
        ux = eta[:, 0:1] + eta[:, 2:3] * self._jy[:, 0]
        uy = eta[:, 1:2] + eta[:, 2:3] * self._jy[:, 1]
        return ux, uy

    # ---------------------------------------------------------------- forward
    def load(self, eta: np.ndarray) -> np.ndarray:
        shape = eta.shape
        eta = eta.reshape(-1, 3)
        out = np.empty_like(eta)
        for blk in self._blocks(len(eta)):
            out[blk] = self._load_block(eta[blk])
        return out.reshape(shape)

    def _load_block(self, eta):
        ux, uy = self._slip(eta)
        n = np.hypot(ux, uy)
        inv = np.divide(1.0, n, out=np.zeros_like(n), where=n > 0)
        ux *= inv
        uy *= inv
        w, y = self._w, self._y
        return np.stack([ux @ w, uy @ w, uy @ (w * y[:, 0]) - ux @ (w * y[:, 1])], axis=-1)

    def support(self, eta: np.ndarray) -> np.ndarray:
        """h(η) = Σ w_i |u_i|, for (L, 3) twists."""
        ux, uy = self._slip(eta)
        return np.hypot(ux, uy) @ self._w

    # ---------------------------------------------------------------- inverse
    def _smoothed(self, eta, eps, hessian: bool):
        """h_ε, its gradient and (optionally) Hessian in η, for (L, 3) twists and (L,) ε."""
        ux, uy = self._slip(eta)
        s = np.sqrt(ux * ux + uy * uy + (eps * eps)[:, None])
        val = s @ self._w
        if not hessian:
            return val, None, None
        ws = self._w / s
        ux *= 1.0 / s                                   # û (smoothed)
        uy *= 1.0 / s
        c1, c2 = self._jy[:, 0], self._jy[:, 1]
        w = self._w
        grad = np.stack([ux @ w, uy @ w, ux @ (w * c1) + uy @ (w * c2)], axis=-1)
        m11, m12, m22 = (1 - ux * ux) * ws, -ux * uy * ws, (1 - uy * uy) * ws     # w (I − ûûᵀ)/s
        H = np.empty(eta.shape[:1] + (3, 3))
        H[:, 0, 0], H[:, 0, 1], H[:, 1, 1] = m11.sum(-1), m12.sum(-1), m22.sum(-1)
        H[:, 0, 2], H[:, 1, 2] = m11 @ c1 + m12 @ c2, m12 @ c1 + m22 @ c2
        H[:, 2, 2] = m11 @ (c1 * c1) + 2 * (m12 @ (c1 * c2)) + m22 @ (c2 * c2)
        H[:, 1, 0], H[:, 2, 0], H[:, 2, 1] = H[:, 0, 1], H[:, 0, 2], H[:, 1, 2]
        return val, grad, H

    def _solve(self, x: np.ndarray):
        """For non-zero loads (…, 3): the gauge and the unit normal twist η at x/G(x)."""
        shape = x.shape
        x = x.reshape(-1, 3)
        g = np.empty(len(x))
        eta = np.empty_like(x)
        for blk in self._blocks(len(x)):
            g[blk], eta[blk] = self._solve_block(x[blk])
        return g.reshape(shape[:-1]), eta.reshape(shape)

    def _newton(self, xh, basis):
        """Minimise h_ε(x̂/|x̂|² + B z) over z for all rows, ε lowered by 1e3 per converged level."""
        z = np.zeros((len(xh), 2))
        eps = np.full(len(xh), _EPS0)
        active = np.ones(len(xh), bool)
        for _ in range(100):
            idx = np.flatnonzero(active)
            if idx.size == 0:
                break
            B, zi, ei = basis[idx], z[idx], eps[idx]
            val, grad, H = self._smoothed(xh[idx] + np.einsum("lij,lj->li", B, zi), ei, True)
            gz = np.einsum("lij,li->lj", B, grad)
            Hz = np.einsum("lki,lkj->lij", B, np.einsum("lkm,lmj->lkj", H, B))
            Hz += (1e-13 * np.trace(Hz, axis1=1, axis2=2) + 1e-300)[:, None, None] * np.eye(2)
            step = -np.linalg.solve(Hz, gz[..., None])[..., 0]
            dec = np.maximum(-np.sum(gz * step, axis=-1), 0.0)      # Newton decrement²
            alpha = np.ones(idx.size)
            gain = np.zeros(idx.size)
            todo = np.arange(idx.size)
            for _ in range(30):                                     # backtracking (Armijo) on the rows left
                trial = zi[todo] + alpha[todo, None] * step[todo]
                f, _, _ = self._smoothed(xh[idx[todo]] + np.einsum("lij,lj->li", B[todo], trial), ei[todo], False)
                ok = f <= val[todo] - 1e-4 * alpha[todo] * dec[todo]
                zi[todo[ok]] = trial[ok]
                gain[todo[ok]] = val[todo[ok]] - f[ok]
                todo = todo[~ok]
                alpha[todo] *= 0.5
                if todo.size == 0:
                    break
            z[idx] = zi
            # a level is done when Newton has converged on it, or can no longer improve it measurably
            # (kinks, flat directions at edges: the candidates below and the lower bound take over)
            small_step = alpha * np.linalg.norm(step, axis=-1) <= 1e-13 * (1 + np.linalg.norm(zi, axis=-1))
            level_done = (dec <= 1e-3 * ei * ei) | (gain <= 1e-15 * val) | small_step
            at_floor = ei <= _EPS_MIN
            eps[idx] = np.where(level_done & ~at_floor, np.maximum(ei * 1e-3, _EPS_MIN), ei)
            active[idx] = ~(level_done & at_floor)
        if np.any(active):
            warnings.warn(f"sampled limit surface: the gauge of {int(active.sum())} load(s) did not converge in "
                          f"100 Newton steps; the best lower bound is returned", GraspWarning, stacklevel=6)
        return z

    def _solve_block(self, x):
        nx = np.linalg.norm(x, axis=-1)
        xh = x / nx[:, None]
        basis = _plane_basis(xh)                        # (L, 3, 2), orthonormal, ⊥ xh
        z = self._newton(xh, basis)
        eta = xh + np.einsum("lij,lj->li", basis, z)
        ratio = 1.0 / self.support(eta)                             # x̂·η = 1 on the plane
        # candidates: rotations about the two samples slipping slowest (faces of the surface)
        ux, uy = self._slip(eta)
        near = np.argsort(np.hypot(ux, uy), axis=1)[:, :2]
        for k in range(near.shape[1]):
            yk = self._y[near[:, k]]
            cand = np.stack([yk[:, 1], -yk[:, 0], np.ones(len(x))], axis=-1)    # u_k = 0
            proj = np.sum(xh * cand, axis=-1)
            cand = cand * np.where(proj < 0, -1.0, 1.0)[:, None]
            r = np.abs(proj) / self.support(cand)
            better = r > ratio
            ratio = np.where(better, r, ratio)
            eta = np.where(better[:, None], cand / np.abs(proj)[:, None], eta)
        return ratio * nx, eta / np.linalg.norm(eta, axis=-1, keepdims=True)

    def gauge(self, x: np.ndarray) -> np.ndarray:
        zero = ~np.any(x != 0, axis=-1)
        safe = np.where(zero[..., None], np.array([1.0, 0.0, 0.0]), x)
        g, _ = self._solve(safe)
        return np.where(zero, 0.0, g)

    def normal(self, x: np.ndarray) -> np.ndarray:
        return self._solve(x)[1]

    def cone(self, x: np.ndarray):
        eta = self.normal(x)
        v = np.hypot(eta[..., 0], eta[..., 1])
        axis = np.where((v > 0)[..., None], eta[..., :2] / np.where(v > 0, v, 1.0)[..., None], np.array([1.0, 0.0]))
        psi = np.arctan2(eta[..., 2], v)
        return axis, psi, psi.copy(), v == 0


def _plane_basis(xh: np.ndarray) -> np.ndarray:
    """(L, 3, 2) orthonormal bases of the planes orthogonal to the unit vectors xh."""
    k = np.argmin(np.abs(xh), axis=-1)
    a = np.eye(3)[k]
    b1 = a - np.sum(a * xh, axis=-1, keepdims=True) * xh
    b1 /= np.linalg.norm(b1, axis=-1, keepdims=True)
    b2 = np.cross(xh, b1)
    return np.stack([b1, b2], axis=-1)


def sampled_patch(pressure) -> SampledPatch:
    """Validate ``(points (N, 2), forces (N,))`` and normalise the forces to fractions of f_n.

    Examples
    --------
    >>> patch = sampled_patch(([[0.0, 0.01], [0.0, -0.01]], [1.0, 3.0]))
    >>> patch.weights.tolist()
    [0.25, 0.75]
    >>> sampled_patch(([[0.0, 0.01]], [-1.0]))
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: pressure forces must be non-negative; forces[0] = -1
    """
    if not isinstance(pressure, (tuple, list)) or len(pressure) != 2:
        raise InvalidGraspError("pressure must be 'uniform', 'hertz', 'parabolic', a callable p(ρ), or samples "
                                f"(points (N, 2), forces (N,)); got {type(pressure).__name__}")
    points = check_array(pressure[0], "pressure points", (None, 2))
    forces = check_array(pressure[1], "pressure forces", (points.shape[0],))
    if points.shape[0] == 0:
        raise InvalidGraspError("pressure samples are empty: give at least one point with a positive force")
    if np.any(forces < 0):
        i = int(np.argmax(forces < 0))
        raise InvalidGraspError(f"pressure forces must be non-negative; forces[{i}] = {forces[i]:.6g}")
    total = forces.sum()
    if not total > 0:
        raise InvalidGraspError("pressure forces sum to zero: the contact carries no normal force")
    weights = forces / total
    if not np.sum(weights * np.hypot(points[:, 0], points[:, 1])) > 0:
        raise InvalidGraspError("pressure samples all sit at the contact point (m_max = 0): use model 'cone'")
    if len(np.unique(points[weights > 0], axis=0)) < 2:
        raise InvalidGraspError("pressure samples need at least two distinct points with positive force (one "
                                "point is a point contact there: its loads do not fill a volume)")
    return SampledPatch(points, weights)
