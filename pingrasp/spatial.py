"""Small spatial-algebra helpers shared by the modules (twists and wrenches are [linear; angular])."""

from __future__ import annotations

import numpy as np

__all__ = ["skew", "twist_cross_matrix", "PLANAR_TWIST_ROWS"]

#: [v_x, v_y, ω_z]: the rows of a spatial 6-vector that a planar grasp keeps (docs/conventions.md).
PLANAR_TWIST_ROWS = np.array([0, 1, 5])


def skew(u) -> np.ndarray:
    """û, the cross-product matrix: ``skew(u) @ v == np.cross(u, v)``.

    Examples
    --------
    >>> skew([1.0, 2.0, 3.0]) @ np.array([0.0, 0.0, 1.0])
    array([ 2., -1.,  0.])
    """
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def twist_cross_matrix(xi: np.ndarray) -> np.ndarray:
    """ad(ξ) = [[ω̂, v̂], [0, ω̂]] for twists ξ = [v; ω] of shape (..., 6) -> (..., 6, 6) (the matrix of the
    twist cross product ``ξ ×``, Pinocchio's ``Motion.action`` of it).

    Examples
    --------
    >>> twist_cross_matrix(np.array([0, 0, 0, 0, 0, 1.0])) @ np.array([1.0, 0, 0, 0, 0, 0])
    array([0., 1., 0., 0., 0., 0.])
    """
    xi = np.asarray(xi, dtype=float)
    out = np.zeros(xi.shape[:-1] + (6, 6))
    v, w = xi[..., :3], xi[..., 3:]
    for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        for r0, c0, u in ((0, 0, w), (0, 3, v), (3, 3, w)):
            out[..., r0 + a, c0 + b] = -u[..., c]
            out[..., r0 + b, c0 + a] = u[..., c]
    return out
