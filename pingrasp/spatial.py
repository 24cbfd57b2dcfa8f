"""Small spatial-algebra helpers shared by the modules (twists and wrenches are [linear; angular])."""

from __future__ import annotations

import numpy as np

__all__ = ["skew", "PLANAR_TWIST_ROWS"]

#: [v_x, v_y, ω_z]: the rows of a spatial 6-vector that a planar grasp keeps (SPEC §1).
PLANAR_TWIST_ROWS = np.array([0, 1, 5])


def skew(u) -> np.ndarray:
    """û, the cross-product matrix: ``skew(u) @ v == np.cross(u, v)``."""
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
