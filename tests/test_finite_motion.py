"""nominal_configuration (thesis §3.7): the four methods on growing bias forces, and a direct solve.

Oracle: for force-only contacts (frictionless, point) the equilibrium (*) of pingrasp.finite_motion is
stationary for the potential V(θ) = ½(θ−θ_e)ᵀK_θ(θ−θ_e) + Σ (R_P f_i)·p_i(θ) (a dead load in fixed
axes). The oracle finds it with scipy from forward kinematics only (Pinocchio FK of the contact point,
finite-difference gradients): no Jacobians, Hessians or pingrasp Newton.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
import scipy.optimize

import pingrasp as pg
from pingrasp.finite_motion import NOMINAL_METHODS, nominal_configuration

import grasps

warnings.filterwarnings("ignore", category=pg.GraspWarning)


def joint_dict(hand, q):
    v = pin.difference(hand.model, pin.neutral(hand.model), q)
    return {n: float(v[hand.model.joints[hand.model.getJointId(n)].idx_v]) for n in list(hand.model.names)[1:]}


def direct_solve(grasp, forces):
    hand = grasp.hand
    base = joint_dict(hand, grasp.q)
    th_e = np.array([base[n] for n in grasp.joint_names])
    data = hand.model.createData()
    loads = [s.X_OP.rotation @ (s.H.T @ f)[:3] for s, f in zip(grasp.contacts, forces)]
    K = grasp.joint_stiffness

    def V(th):
        q = dict(base)
        q.update(zip(grasp.joint_names, th))
        qf = hand.configuration(q)
        pin.forwardKinematics(hand.model, data, qf)
        pot = 0.5 * (th - th_e) @ K @ (th - th_e)
        for s, load in zip(grasp.contacts, loads):
            pot += load @ (data.oMi[s.joint_id] * s.placement).translation
        return pot

    def grad(th, h=1e-6):
        g = np.zeros_like(th)
        for k in range(th.size):
            e = np.zeros_like(th)
            e[k] = h
            g[k] = (V(th + e) - V(th - e)) / (2 * h)
        return g

    sol = scipy.optimize.root(grad, th_e, method="hybr", tol=1e-11)
    assert np.linalg.norm(grad(sol.x)) < 1e-9 * max(np.abs(K).max(), 1.0), sol.message
    hand.configuration(base)
    return sol.x, th_e


CASES = {
    "five_bar_point": lambda: grasps.five_bar_grasp(kind="point", preload=1.0, compliance=False),
    "five_bar_frictionless": lambda: grasps.five_bar_grasp(kind="frictionless", preload=1.0, compliance=False, seed=2),
    "jpl_point": lambda: grasps.jpl_rivet_grasp(kind="point", preload=1.0, compliance=False),
    "allegro_point": lambda: grasps.allegro_grasp(seed=3, kinds=("point", "point", "frictionless"),
                                                  fingers=("index", "middle", "thumb"), compliance="none"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_exact_matches_direct_solve(case):
    g = CASES[case]()
    forces = [2.0 * np.array(s.force) for s in g.contacts]
    r = nominal_configuration(g, forces, method="exact")
    ref, th_e = direct_solve(g, forces)
    assert np.linalg.norm(r.theta - ref) < 1e-6 * np.linalg.norm(ref - th_e)
    assert np.linalg.norm(ref - th_e) > 1e-3          # the deflection is not trivial
    assert r.residual < 1e-10 and r.error == 0.0


@pytest.mark.parametrize("case", ["five_bar_point", "jpl_point"])
def test_approximations_converge_as_force_shrinks(case):
    g = CASES[case]()
    base = [np.array(s.force) for s in g.contacts]
    scales = [2.0, 1.0, 0.5, 0.25, 0.125]
    errs = {m: [] for m in NOMINAL_METHODS}
    gap = []
    for sc in scales:
        f = [sc * b for b in base]
        res = {m: nominal_configuration(g, f, method=m) for m in NOMINAL_METHODS}
        for m in NOMINAL_METHODS:
            errs[m].append(res[m].relative_error)
        # the four reports agree on the exact solution they compare against
        for m in NOMINAL_METHODS:
            assert np.allclose(res[m].exact_theta, res["exact"].theta, atol=1e-12)
        gap.append(np.linalg.norm(res["integrate"].theta - res["average_jacobian"].theta)
                   / np.linalg.norm(res["exact"].dtheta))
    for m in ("constant_jacobian", "average_jacobian", "integrate"):
        e = np.array(errs[m])
        assert np.all(e > 0)
        # relative error O(|f|): decreasing, and asymptotically halving with the force
        assert np.all(e[1:] < e[:-1]), (m, e)
        assert np.all(e[2:] / e[1:-1] < 0.6) and np.all(e[2:] / e[1:-1] > 0.4), (m, e)
        assert e[-1] < 0.2 * e[0]
    assert np.all(np.array(errs["exact"]) == 0.0)
    # the average Jacobian catches half the second-order correction, as eq. 3.64 does (§3.7 analysis)
    ratio = np.array(errs["average_jacobian"]) / np.array(errs["constant_jacobian"])
    assert np.allclose(ratio[-2:], 0.5, atol=0.05)
    gap = np.array(gap)
    assert np.all(gap[1:] / gap[:-1] < 0.3)           # |integrate − average| is O(|f|³)


def test_geometric_integration_converges_to_exact():
    g = CASES["five_bar_point"]()
    f = [1.5 * np.array(s.force) for s in g.contacts]
    e4 = nominal_configuration(g, f, method="integrate", geometric=True, steps=2).relative_error
    e16 = nominal_configuration(g, f, method="integrate", geometric=True, steps=8).relative_error
    assert e16 < 1e-6 and e16 < e4
    plain = nominal_configuration(g, f, method="integrate", steps=64)
    assert plain.relative_error > 1e-3                  # eq. 3.64's K_p omits the finger's geometric stiffness


def test_input_forms_and_errors():
    g = CASES["five_bar_point"]()
    a = nominal_configuration(g, None, method="constant_jacobian")
    flat = np.concatenate([s.force for s in g.contacts])
    b = nominal_configuration(g, flat, method="constant_jacobian", compare=False)
    assert np.allclose(a.theta, b.theta) and b.error is None
    assert a.fingertip_displacement.shape == (2, 3)
    with pytest.raises(pg.InvalidGraspError, match="method must be one of"):
        nominal_configuration(g, None, method="newton")
    with pytest.raises(pg.InvalidGraspError, match="one force per contact"):
        nominal_configuration(g, [[1.0, 0.0]])
    with pytest.raises(pg.InvalidGraspError, match="bias force of contact"):
        nominal_configuration(g, [[1.0], [0.0]])
    zero = nominal_configuration(g, [np.zeros(2), np.zeros(2)], method="exact")
    assert np.allclose(zero.dtheta, 0.0)
