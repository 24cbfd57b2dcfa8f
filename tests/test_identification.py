"""Joint stiffness identification (thesis §3.8, eqs. 3.65–3.67)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from pingrasp.errors import InvalidGraspError
from pingrasp.identification import eigenvalue_errors, identify_joint_stiffness

K_365 = np.diag([1.43, 1.51])                               # commanded (eq. 3.65)
K_367 = np.array([[1.417, -0.075], [-0.081, 1.49]])          # measured, as printed (eq. 3.67)
J_TABLE_3_4 = np.array([[-0.0799, 0.0], [-0.0281, 0.1024]])  # θ = (57°, 0°), thesis-notes (J[0,0] sign fixed)


def _experiment(K, noise=0.0, seed=0):
    """§3.8's protocol: 100 g (0.98 N) along [1 0], [0 1], [1 1]/√2, five runs each: τ = J_θᵀ f, δθ = K⁻¹ τ."""
    rng = np.random.default_rng(seed)
    forces = [0.98 * np.array(d) for d in ([1, 0], [0, 1], [2 ** -0.5, 2 ** -0.5]) for _ in range(5)]
    tau = np.array([J_TABLE_3_4.T @ f for f in forces])
    dth = np.array([np.linalg.solve(K, t) for t in tau])
    return tau, dth * (1 + noise * rng.standard_normal(dth.shape))


def test_eigenvalue_errors_of_eq_3_67():
    assert np.round(100 * eigenvalue_errors(K_367, K_365), 2).tolist() == [4.38, 1.96]


def test_identify_reproduces_section_3_8():
    tau, dth = _experiment(K_367)
    r = identify_joint_stiffness(tau, dth, reference=K_365)
    # eq. 3.66 recovers the printed (non-symmetric) 3.67 and its eigenvalue errors 4.38 %, 1.96 %
    assert np.allclose(r.K_unconstrained, K_367, atol=1e-12)
    assert np.round(100 * r.eigenvalue_errors_unconstrained, 2).tolist() == [4.38, 1.96]
    # the symmetric PD fit stays close: errors within 0.05 percentage points of those
    assert np.allclose(r.K_theta, r.K_theta.T)
    assert r.min_eigenvalue > 0
    assert np.all(np.abs(100 * r.eigenvalue_errors - [4.38, 1.96]) < 0.05)
    # it is the least-squares optimum over symmetric matrices: the 3-parameter normal equations
    X = np.array([[d[0], d[1], 0] for d in dth] + [[0, d[0], d[1]] for d in dth])
    y = np.r_[tau[:, 0], tau[:, 1]]
    k = np.linalg.lstsq(X, y, rcond=None)[0]
    assert np.allclose(r.K_theta, [[k[0], k[1]], [k[1], k[2]]], atol=1e-9)


def test_noisy_data_close_to_commanded():
    tau, dth = _experiment(K_365, noise=0.002, seed=3)      # 0.1–0.2 % deflection scatter (§3.8)
    r = identify_joint_stiffness(tau, dth, reference=K_365)
    assert np.all(r.eigenvalue_errors < 0.01)


def test_pd_constraint_active_matches_cholesky_reference():
    rng = np.random.default_rng(1)
    K_true = np.array([[1.0, 0.0, 2.0], [0.0, 2.0, 0.5], [2.0, 0.5, 1.0]])       # indefinite
    D = rng.normal(size=(12, 3))
    T = D @ K_true.T + 0.01 * rng.normal(size=(12, 3))
    eps = 0.05
    r = identify_joint_stiffness(T, D, pd_margin=eps)
    assert r.min_eigenvalue >= eps * (1 - 1e-9) and r.cuts > 0
    assert np.allclose(r.K_theta, r.K_theta.T)

    rows, cols = np.tril_indices(3)

    def f(v):
        L = np.zeros((3, 3))
        L[rows, cols] = v
        K = L @ L.T + eps * np.eye(3)
        E = D @ K - T              # K symmetric: (K δθ)ᵀ = δθᵀ K
        G = D.T @ E
        G = G + G.T
        return float(np.sum(E * E)), (2 * G @ L)[rows, cols]

    best = min((scipy.optimize.minimize(f, rng.normal(size=6), jac=True, method="BFGS", options=dict(gtol=1e-12))
                for _ in range(5)), key=lambda s: s.fun)
    ours = float(np.sum((D @ r.K_theta - T) ** 2))
    assert (ours - best.fun) / best.fun <= 1e-6


def test_bad_input():
    with pytest.raises(InvalidGraspError, match="shape"):
        identify_joint_stiffness(np.ones((5, 2)), np.ones((5, 3)))
    with pytest.raises(InvalidGraspError, match="span"):
        identify_joint_stiffness(np.ones((5, 2)), np.ones((5, 2)))
    with pytest.raises(InvalidGraspError, match="NaN"):
        identify_joint_stiffness(np.full((5, 2), np.nan), np.eye(5)[:, :2])
