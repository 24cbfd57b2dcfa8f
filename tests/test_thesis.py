"""Worked examples of the thesis, checked to the precision their printed numbers allow.

Values and misprints: docs/thesis-errata.md (recomputed independently).
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import pingrasp as pg
from grasps import ex32_grasp, hand

# --------------------------------------------------------------------------------------------
# Appendix A.8 and Table 3.4: the five-bar finger
# --------------------------------------------------------------------------------------------

A8_Q = {"left_theta1": math.radians(90.0), "left_theta2": math.radians(45.0)}


def test_a8_passive_angles_and_tip():
    h = hand("five_bar")
    v = h.joint_values(A8_Q)
    phi1 = math.degrees(v["left_theta1"] + v["left_psi1"])
    phi2 = math.degrees(v["left_theta2"] + v["left_psi2"])
    # printed 9.7°, 114.3°; recomputed 9.724°, 114.296° (docs/thesis-errata.md §3)
    assert phi1 == pytest.approx(9.724, abs=5e-4)
    assert phi2 == pytest.approx(114.296, abs=5e-4)
    kin = h.kinematics(A8_Q)
    tip = kin.data.oMf[h.model.getFrameId("left_fingertip")].translation
    # printed "x = 0.212 cm, y = 0.132 cm": the unit is m (misprint, docs/thesis-errata.md E2)
    assert tip[:2] == pytest.approx([0.2119, 0.1316], abs=5e-5)


def test_a8_jacobian():
    J = hand("five_bar").fingertip_jacobian(A8_Q, "left")
    # eq. A.15 is typeset as J_θᵀ; its numbers are J_θ (rows x, y; columns θ1, θ2) — docs/thesis-errata.md E1
    assert J[:2] == pytest.approx(np.array([[-0.08426, -0.01672], [-0.06441, 0.09757]]), abs=5e-6)
    # the thesis's 4-digit print agrees to its last digit
    assert J[:2] == pytest.approx(np.array([[-0.0842, -0.0167], [-0.0644, 0.0976]]), abs=1e-4)


def test_a8_jacobian_derivative_through_the_loop():
    dJ = hand("five_bar").fingertip_jacobian_derivative(A8_Q, "left")
    assert dJ[:2, :, 0] == pytest.approx(np.array([[-0.0100, 0.0154], [-0.1545, 0.0883]]), abs=5e-5)
    assert dJ[:2, :, 1] == pytest.approx(np.array([[0.0154, -0.0315], [0.0883, -0.0857]]), abs=5e-5)


def test_a8_closed_form_jacobian_eq_a15():
    """Eq. A.15 (transposed back) against the loop-closure Jacobian over the work space."""
    h = hand("five_bar")
    L1, L2, L4, L5 = 0.0953, 0.0635, 0.1333, 0.215
    for t1, t2 in [(90, 45), (57, 0), (45, 30), (100, 60), (70, 60)]:
        q = {"left_theta1": math.radians(t1), "left_theta2": math.radians(t2)}
        v = h.joint_values(q)
        th1, th2 = v["left_theta1"], v["left_theta2"]
        p1, p2 = th1 + v["left_psi1"], th2 + v["left_psi2"]
        k = L5 / (L4 * math.sin(p2 - p1))
        JT = np.array([[-L1 * math.sin(th1) - L1 * k * math.sin(p1) * math.sin(th1 - p2),
                        L1 * math.cos(th1) + L1 * k * math.cos(p1) * math.sin(th1 - p2)],
                       [-L2 * k * math.sin(p1) * math.sin(p2 - th2), L2 * k * math.cos(p1) * math.sin(p2 - th2)]])
        assert h.fingertip_jacobian(q, "left")[:2] == pytest.approx(JT.T, abs=1e-12)


def test_table_3_4_and_section_3_8_kp():
    h = hand("five_bar")
    q = {"left_theta1": math.radians(57.0), "left_theta2": 0.0}
    v = h.joint_values(q)
    # Table 3.4 prints φ2 = 83°; the recomputed value is 88.35° (misprint, docs/thesis-errata.md E3)
    assert math.degrees(v["left_theta1"] + v["left_psi1"]) == pytest.approx(0.018, abs=5e-4)
    assert math.degrees(v["left_theta2"] + v["left_psi2"]) == pytest.approx(88.35, abs=5e-3)
    J = h.fingertip_jacobian(q, "left")[:2]
    # Table 3.4 prints J[0,0] = +0.08: the sign is a misprint (docs/thesis-errata.md E4)
    assert J == pytest.approx(np.array([[-0.0799, 0.0], [-0.0281, 0.1024]]), abs=5e-5)
    # §3.8: K_p = J⁻ᵀ K_θ J⁻¹ with K_θ = diag(1.43, 1.51) (eq. 3.65) -> printed [[242, -50], [-50, 144]].
    # Through the API: a rigid point contact at the tip with normal +y, so that (l, n) = (x, y).
    tip = h.kinematics(q).data.oMf[h.model.getFrameId("left_fingertip")].translation[:2]
    g = pg.Grasp(h, q, None, [pg.Contact(finger="left", kind="point", point=tip, normal=[0, 1])],
                 np.diag([1.43, 1.51]))
    Kp = pg.grasp_stiffness(g).K_p[:2, :2]
    assert Kp == pytest.approx(np.array([[241.7, -50.5], [-50.5, 143.9]]), abs=0.05)
    assert Kp == pytest.approx(np.array([[242, -50], [-50, 144]]), abs=0.6)


def test_five_bar_other_assembly_mode_is_rejected_or_kept_off_branch():
    """The documented branch is elbow-out; the hand never silently switches to φ = (−43.83°, −148.40°)."""
    h = hand("five_bar")
    v = h.joint_values({**A8_Q, "left_psi1": math.radians(-43.83 - 90), "left_psi2": math.radians(-148.40 - 45)})
    assert math.degrees(v["left_theta1"] + v["left_psi1"]) == pytest.approx(9.724, abs=5e-4)


# --------------------------------------------------------------------------------------------
# Example 3.2 at matrix level (A.4.2, eq. 3.39)
# --------------------------------------------------------------------------------------------


def _ex32_matrices(r):
    J1 = np.array([[0, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 1, 1], [-1, 0, 0]], float)
    # A.4.2 prints row 1 of both Aᵀ copies in ^P_B J_1 as [0 -1 1]; it is [0 -1 0] (docs/thesis-errata.md E6)
    JB1 = np.array([[0, -1, 0, 0, 0, r], [0, 0, 1, 0, r, 0], [-1, 0, 0, 0, 0, 0],
                    [0, 0, 0, 0, -1, 0], [0, 0, 0, 0, 0, 1], [0, 0, 0, -1, 0, 0]], float)
    return J1, JB1


def _PBJ(axes, r):
    """^P_B J = [[Aᵀ, AᵀRᵀ], [0, Aᵀ]] (eq. 1.4), axes as columns, R = skew(r)."""
    A = np.column_stack(axes)
    R = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    return np.block([[A.T, A.T @ R.T], [np.zeros((3, 3)), A.T]])


def test_pbj_formula_reproduces_a42_printed_matrix():
    r = 0.7
    _, JB1 = _ex32_matrices(r)
    # the thesis's contact axes of finger 1: l = −y, m = z, n = −x (outward normal), contact at (−r, 0, 0)
    assert _PBJ([(0, -1, 0), (0, 0, 1), (-1, 0, 0)], (-r, 0, 0)) == pytest.approx(JB1)


@pytest.mark.parametrize("seed", range(5))
def test_ex32_matrix_level_per_finger_and_total_kb(seed):
    rng = np.random.default_rng(seed)
    ka, kb, kc = rng.uniform(0.5, 5, 3)
    r = rng.uniform(0.2, 2)
    J1, JB1 = _ex32_matrices(r)
    K = np.diag([ka, kb, kc])
    one = pg.Grasp.from_matrices([J1], [JB1], ["point"], K)
    # A.4.2, per-finger K_b for i = 1
    Kb1 = np.array([[kb + kc, kc, 0, 0, 0, -r * kc], [kc, kc, 0, 0, 0, -r * kc], [0, 0, ka, 0, r * ka, 0],
                    [0, 0, 0, 0, 0, 0], [0, 0, r * ka, 0, r * r * ka, 0], [-r * kc, -r * kc, 0, 0, 0, r * r * kc]])
    assert pg.grasp_stiffness(one).K_b == pytest.approx(Kb1, abs=1e-10)
    # finger 2 by symmetry: axes (−y, −z, +x) at (r, 0, 0), same J_θ in its own axes
    JB2 = _PBJ([(0, -1, 0), (0, 0, -1), (1, 0, 0)], (r, 0, 0))
    two = pg.Grasp.from_matrices([J1, J1], [JB1, JB2], ["point", "point"], np.diag([ka, kb, kc] * 2))
    eq339 = 2 * np.array([[kb + kc, 0, 0, 0, 0, -r * kc], [0, kc, 0, 0, 0, 0], [0, 0, ka, 0, 0, 0], [0, 0, 0, 0, 0, 0],
                          [0, 0, 0, 0, r * r * ka, 0], [-r * kc, 0, 0, 0, 0, r * r * kc]])
    s = pg.grasp_stiffness(two)
    assert s.K_b == pytest.approx(eq339, abs=1e-10)
    assert s.K_J == pytest.approx(np.zeros((6, 6)))  # no derivatives given: K_J = 0 (SPEC §4)
    # the singular direction printed with eq. 3.39: rotation about x
    assert np.abs(pg.analyze(s.K_b).singular_directions) == pytest.approx(np.array([[0, 0, 0, 1, 0, 0.]]))


# --------------------------------------------------------------------------------------------
# Example 3.2 at URDF level: K_e = eq. 3.41 and both stability thresholds
# --------------------------------------------------------------------------------------------


def _eq341(ka, kb, kc, r, fn, L=1.0):
    Kb = 2 * np.array([[kb + kc, 0, 0, 0, 0, -r * kc], [0, kc, 0, 0, 0, 0], [0, 0, ka, 0, 0, 0], [0, 0, 0, 0, 0, 0],
                       [0, 0, 0, 0, r * r * ka, 0], [-r * kc, 0, 0, 0, 0, r * r * kc]])
    # eq. 3.40 for L = 1; the general distal length L: docs/thesis-errata.md §2
    KJ = 2 * np.diag([0, -fn / L, 0, 0, -r * fn, -r * fn * (1 + r / L)])
    return Kb, KJ


@pytest.mark.parametrize("seed", range(4))
def test_ex32_urdf_level_ke_eq341(seed):
    rng = np.random.default_rng(100 + seed)
    ka, kb, kc = rng.uniform(0.5, 5, 3)
    r = float(np.round(rng.uniform(0.2, 1.5), 3))
    fn = rng.uniform(0.01, 0.3) * min(ka, kc)
    s = pg.grasp_stiffness(ex32_grasp(r=r, k=(ka, kb, kc), f_n=fn))
    Kb, KJ = _eq341(ka, kb, kc, r, fn)
    assert s.K_b == pytest.approx(Kb, abs=1e-9)
    assert s.K_J == pytest.approx(KJ, abs=1e-9)
    # eq. 3.41 is printed with five columns (misprint); this is its six-column form
    assert s.K_e == pytest.approx(Kb + KJ, abs=1e-9)


def test_ex32_distal_length_l():
    s = pg.grasp_stiffness(ex32_grasp(r=0.4, k=(2.0, 1.5, 1.0), f_n=0.1, L=0.5))
    _, KJ = _eq341(2.0, 1.5, 1.0, 0.4, 0.1, L=0.5)
    assert s.K_J == pytest.approx(KJ, abs=1e-9)


@pytest.mark.parametrize("k", [(0.3, 2.0, 3.0), (3.0, 2.0, 1.0)])
def test_ex32_stability_thresholds(k):
    ka, kb, kc = k
    r = 0.6
    t1 = r * ka                                   # K_e[θy, θy] = 2 r (r k_a − f_n)
    t2 = (r * kc / (r + 1)) * (kb / (kb + kc))    # det of the (x, θz) block

    def lam(fn):  # smallest eigenvalue on the range (rotation about x is free: drop it)
        K = pg.grasp_stiffness(ex32_grasp(r=r, k=k, f_n=fn)).K_e
        keep = [0, 1, 2, 4, 5]
        return np.linalg.eigvalsh(K[np.ix_(keep, keep)])[0]

    first = min(t1, t2)
    assert lam(0.98 * first) > 0 > lam(1.02 * first)
    assert brentq(lam, 0.5 * first, 0.999 * max(t1, t2) if t1 != t2 else 1.5 * first, xtol=1e-14) == pytest.approx(
        first, rel=1e-9)
    assert pg.analyze(pg.grasp_stiffness(ex32_grasp(r=r, k=k, f_n=0.9 * first)).K_e).is_stable
    assert not pg.analyze(pg.grasp_stiffness(ex32_grasp(r=r, k=k, f_n=1.1 * first)).K_e).is_stable


def test_ex32_second_threshold_block():
    """The coupled (x, θz) block loses definiteness exactly at f_n = (r k_c/(r+1)) (k_b/(k_b+k_c))."""
    ka, kb, kc, r = 10.0, 2.0, 1.0, 0.5
    t2 = (r * kc / (r + 1)) * (kb / (kb + kc))

    def det(fn):
        K = pg.grasp_stiffness(ex32_grasp(r=r, k=(ka, kb, kc), f_n=fn)).K_e
        return np.linalg.det(K[np.ix_([0, 5], [0, 5])])

    assert brentq(det, 0.1 * t2, 2 * t2, xtol=1e-15) == pytest.approx(t2, rel=1e-10)


# --------------------------------------------------------------------------------------------
# Scaling by the characteristic length (eqs. 3.36–3.37, SPEC §1)
# --------------------------------------------------------------------------------------------


def test_scaling_convention_matches_a41_numbers():
    # A.4.1 prints K_b (N/m, N·m) and §3.4.5 its scaled K_b† (×10² N/m) for r_c = 0.1 m:
    Kb = np.array([[2490, 0, 0, 0, 258, 0], [0, 28900, 0, 191, 0, 0], [0, 0, 61610, 0, 0, 0],
                   [0, 191, 0, 22, 0, 0], [258, 0, 0, 0, 37, 0], [0, 0, 0, 0, 0, 35]], float)
    Kdag = 100 * np.array([[24.9, 0, 0, 0, 25.8, 0], [0, 289.0, 0, 19.1, 0, 0], [0, 0, 616.1, 0, 0, 0],
                           [0, 19.1, 0, 22, 0, 0], [25.8, 0, 0, 0, 37, 0], [0, 0, 0, 0, 0, 35]])
    # eq. 3.37 is printed as K_e = S K† Sᵀ; the printed numbers follow K† = S K Sᵀ (SPEC §1)
    assert pg.scaled(Kb, 0.1) == pytest.approx(Kdag, rel=5e-3)
    assert pg.unscaled(pg.scaled(Kb, 0.1), 0.1) == pytest.approx(Kb)
    assert pg.scaled(np.eye(3), 0.5) == pytest.approx(np.diag([1, 1, 4.0]))  # planar [x, y, θz]
