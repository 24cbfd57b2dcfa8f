"""Inputs shared by benchmarks/bench_speed.py and the tests: Example 3.2's matrices (A.4.2, misprint fixed)."""

import numpy as np


def example_32():
    """Example 3.2's matrices (A.4.2, misprint fixed; the doctest of pingrasp.grasp_stiffness): J_θ,i, ^P_BJ_i,
    the contact kinds and K_θ = diag(3, 2, 1, 3, 2, 1)."""
    r = 0.5
    J1 = np.array([[0, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 1, 1], [-1, 0, 0]], float)
    A1 = np.array([[0, -1, 0, 0, 0, r], [0, 0, 1, 0, r, 0], [-1, 0, 0, 0, 0, 0],
                   [0, 0, 0, 0, -1, 0], [0, 0, 0, 0, 0, 1], [0, 0, 0, -1, 0, 0]], float)
    M = np.diag([-1, 1, 1, 1, -1, -1.0])
    A2 = np.diag([1, 1, -1, 1, 1, -1.0]) @ A1 @ M
    J2 = np.diag([1, 1, -1, 1, 1, -1.0]) @ J1 @ np.diag([-1, 1, 1.0])
    return [J1, J2], [A1, A2], ["point", "point"], np.diag([3, 2, 1, 3, 2, 1.0])
