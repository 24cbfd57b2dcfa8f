"""Self-checks of the numerical K_e oracle (tests/oracle.py) against closed forms, built directly with Pinocchio.

1. frictionless pusher on a flat face (exact-stiffness.md §8.1), rigid and compliant, contact point off B;
2. Example 3.2 (eqs. 3.39-3.41, §8.2), unit and non-unit distal links;
3. a closed-loop planar five-bar with a fingertip point contact, zero force: K_e = K_b (rigid, PD, singular C);
4. the value-Hessian route agrees with the gradient route (with preload, incl. the five-bar).
"""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from oracle import OracleProblem, oracle_stiffness, oracle_value_hessian  # noqa: E402

H_POINT = np.eye(6)[:3]
H_FRICTIONLESS = np.eye(6)[2:3]
H_PLANAR_POINT = np.eye(6)[[0, 2]]
PLANAR = [0, 1, 5]


def skew(u):
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def rel_err(A, B):
    return float(np.max(np.abs(A - B)) / np.max(np.abs(B)))


def frame_with_normal(n, hint=None):
    """Rotation with columns (l, m, n), right-handed, n given."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    hint = np.array([0.3, -0.8, 0.5]) if hint is None else np.asarray(hint, float)
    l = hint - (hint @ n) * n
    l /= np.linalg.norm(l)
    m = np.cross(n, l)
    return np.column_stack([l, m, n])


def make_contact(model, q, jid, Xb, X_BP, H, force, compliance):
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    placement = data.oMi[jid].inverse() * Xb * X_BP
    return SimpleNamespace(joint_id=jid, placement=placement, X_BP=X_BP, H=np.asarray(H, float),
                           force=np.asarray(force, float), compliance=np.asarray(compliance, float))


def make_grasp(model, q, sprung_v, Ktheta, Xb, contacts, loops=(), planar=False):
    return SimpleNamespace(hand=SimpleNamespace(model=model, loops=list(loops)), q=np.asarray(q, float),
                           joint_indices_v=np.asarray(sprung_v, int), joint_stiffness=np.asarray(Ktheta, float),
                           object_pose=Xb, contacts=list(contacts), planar=planar)


# ---------------------------------------------------------------------------------------------------------
# 1. frictionless pusher
def pusher(k, fn, c, seed):
    rng = np.random.default_rng(seed)
    Xb = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    r = rng.normal(size=3) * 0.5
    X_BP = pin.SE3(frame_with_normal(n), r)
    XP = Xb * X_BP
    RP = XP.rotation
    Rj = RP[:, [2, 0, 1]]  # joint x axis = world normal
    q0 = 0.07
    s = 0.3
    model = pin.Model()
    jp = pin.SE3(Rj, XP.translation - (s + q0) * Rj[:, 0])
    jid = model.addJoint(0, pin.JointModelPX(), jp, "push")
    q = np.array([q0])
    ct = make_contact(model, q, jid, Xb, X_BP, H_FRICTIONLESS, [fn], [[c]])
    g = make_grasp(model, q, [0], [[k]], Xb, [ct])
    D = np.concatenate([n, np.cross(r, n)])[None, :]
    W = np.zeros((6, 6))
    W[:3, 3:] = skew(n)
    W[3:, :3] = -skew(n)
    W[3:, 3:] = np.outer(n, r) + np.outer(r, n) - 2 * (n @ r) * np.eye(3)
    K = k / (1 + k * c) * D.T @ D + 0.5 * fn * W
    return g, K


@pytest.mark.parametrize("c", [0.0, 2e-3])
def test_pusher(c):
    for seed in (1, 2):
        g, K_ref = pusher(k=350.0, fn=3.5, c=c, seed=seed)
        K, info = oracle_stiffness(g, return_info=True)
        assert info.nominal_residual < 1e-12
        assert info.max_stationarity < 1e-10
        assert rel_err(K, K_ref) < 1e-9, (rel_err(K, K_ref), info)
        # the force terms alone are resolved, too
        assert np.max(np.abs(K - K_ref)) < 1e-6 * 3.5


# ---------------------------------------------------------------------------------------------------------
# 2. Example 3.2
def example_3_2(r, L, ka, kb, kc, fn, seed=0):
    rng = np.random.default_rng(seed)
    T = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))  # hand + object in a random world pose
    model = pin.Model()
    contacts_spec = []
    for side in (-1.0, 1.0):  # finger 1: x < 0, finger 2 mirrored
        base = T * pin.SE3(np.eye(3), np.array([side * (r + L), -1.0, 0.0]))
        j1 = model.addJoint(0, pin.JointModelRX(), base, f"a{side:+.0f}")
        j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3.Identity(), f"b{side:+.0f}")
        j3 = model.addJoint(j2, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([0.0, 1.0, 0.0])), f"c{side:+.0f}")
        n = np.array([-side, 0.0, 0.0])  # into the object
        X_BP = pin.SE3(frame_with_normal(n, hint=[0.0, 1.0, 0.0]), np.array([side * r, 0.0, 0.0]))
        contacts_spec.append((j3, X_BP))
    q = np.zeros(model.nq)
    cts = [make_contact(model, q, j, T, X_BP, H_POINT, [0.0, 0.0, fn], np.zeros((3, 3))) for j, X_BP in contacts_spec]
    Kth = np.diag([ka, kb, kc, ka, kb, kc])
    g = make_grasp(model, q, np.arange(6), Kth, T, cts)
    Kb = 2 * np.array([
        [kb + kc, 0, 0, 0, 0, -r * kc / L],
        [0, kc / L**2, 0, 0, 0, 0],
        [0, 0, ka, 0, 0, 0],
        [0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, r**2 * ka, 0],
        [-r * kc / L, 0, 0, 0, 0, r**2 * kc / L**2],
    ])
    KJ = 2 * np.diag([0, -fn / L, 0, 0, -r * fn, -r * fn * (1 + r / L)])
    return g, Kb, KJ


def test_example_3_2_closed_form_Kb():
    """The printed eq. 3.39 (L = 1) equals the generalised K_b used below."""
    r, ka, kb, kc = 0.7, 3.0, 2.0, 1.5
    _, Kb, _ = example_3_2(r, 1.0, ka, kb, kc, 0.0)
    Kb_printed = 2 * np.array([[kb + kc, 0, 0, 0, 0, -r * kc], [0, kc, 0, 0, 0, 0], [0, 0, ka, 0, 0, 0],
                               [0, 0, 0, 0, 0, 0], [0, 0, 0, 0, r**2 * ka, 0], [-r * kc, 0, 0, 0, 0, r**2 * kc]])
    assert np.allclose(Kb, Kb_printed, atol=1e-15)


@pytest.mark.parametrize("L,seed", [(1.0, 0), (0.5, 1), (1.3, 2)])
def test_example_3_2(L, seed):
    rng = np.random.default_rng(100 + seed)
    r = rng.uniform(0.3, 1.2)
    ka, kb, kc = rng.uniform(1.0, 4.0, size=3)
    fn = rng.uniform(0.2, 1.0)
    g, Kb, KJ = example_3_2(r, L, ka, kb, kc, fn, seed)
    K, info = oracle_stiffness(g, return_info=True)
    Ke = Kb + KJ
    assert info.nominal_residual < 1e-12
    assert rel_err(K, Ke) < 1e-9, (rel_err(K, Ke), info)
    assert np.max(np.abs((K - Kb) - KJ)) / np.max(np.abs(KJ)) < 1e-7
    assert abs(K[3, 3]) < 1e-8 * np.max(np.abs(Ke))  # free rotation about the contact line
    # zero force: K_e = K_b
    g0, Kb0, _ = example_3_2(r, L, ka, kb, kc, 0.0, seed)
    assert rel_err(oracle_stiffness(g0), Kb0) < 1e-9


# ---------------------------------------------------------------------------------------------------------
# 3. closed loop: planar five-bar
L0, L1, L2, L3, L4, L5 = 0.1194, 0.0953, 0.0635, 0.080, 0.1333, 0.215


def five_bar_model():
    model = pin.Model()
    t1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "theta1")
    p1 = model.addJoint(t1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([L1, 0, 0])), "psi1")
    t2 = model.addJoint(0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([L0, 0, 0])), "theta2")
    p2 = model.addJoint(t2, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([L2, 0, 0])), "psi2")
    fa = model.addFrame(pin.Frame("link4_j4", p1, pin.SE3(np.eye(3), np.array([L4, 0, 0])), pin.FrameType.OP_FRAME))
    fb = model.addFrame(pin.Frame("link3_j4", p2, pin.SE3(np.eye(3), np.array([L3, 0, 0])), pin.FrameType.OP_FRAME))
    ft = model.addFrame(pin.Frame("fingertip", p1, pin.SE3(np.eye(3), np.array([L5, 0, 0])), pin.FrameType.OP_FRAME))
    return model, dict(t1=t1, p1=p1, t2=t2, p2=p2, fa=fa, fb=fb, ft=ft)


def assemble(model, ids, th1, th2):
    data = model.createData()
    q = np.array([th1, np.deg2rad(9.724) - th1, th2, np.deg2rad(114.296) - th2])
    P = np.eye(3)[:2]
    for _ in range(30):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        r = P @ (data.oMf[ids["fa"]].translation - data.oMf[ids["fb"]].translation)
        Jc = P @ (pin.getFrameJacobian(model, data, ids["fa"], pin.LOCAL_WORLD_ALIGNED)
                  - pin.getFrameJacobian(model, data, ids["fb"], pin.LOCAL_WORLD_ALIGNED))[:3]
        q[[1, 3]] -= np.linalg.solve(Jc[:, [1, 3]], r)
        if np.max(np.abs(r)) < 1e-17:
            break
    return q, Jc


def five_bar_grasp(compliance, force, Kth, normal_angle=2.2, H=H_PLANAR_POINT):
    model, ids = five_bar_model()
    q, Jc = assemble(model, ids, np.deg2rad(90), np.deg2rad(45))
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    tip = data.oMf[ids["ft"]].translation.copy()
    assert np.allclose(tip[:2], [0.2119, 0.1316], atol=1e-4)
    n = np.array([np.cos(normal_angle), np.sin(normal_angle), 0.0])
    l = np.array([n[1], -n[0], 0.0])
    R_P = np.column_stack([l, np.cross(n, l), n])  # m = -z
    Xb = pin.SE3(pin.exp3(np.array([0, 0, 0.3])), np.array([0.25, 0.1, 0.0]))
    X_BP = Xb.inverse() * pin.SE3(R_P, tip)
    ct = make_contact(model, q, ids["p1"], Xb, X_BP, H, force, compliance)
    loop = SimpleNamespace(frame_a=ids["fa"], frame_b=ids["fb"], projection=np.eye(3)[:2], passive_v=[1, 3])
    g = make_grasp(model, q, [0, 2], Kth, Xb, [ct], loops=[loop], planar=True)
    # first-order reference: S from the loop-closure Jacobian, K_b = D^T (B C B^T + C~)^-1 D
    S = np.zeros((4, 2))
    S[[0, 2], [0, 1]] = 1.0
    S[[1, 3], :] = -np.linalg.solve(Jc[:, [1, 3]], Jc[:, [0, 2]])
    pin.computeJointJacobians(model, data, q)
    Jq = pin.getFrameJacobian(model, data, ct.joint_id, ct.placement, pin.LOCAL)
    B = H @ Jq @ S
    D = H @ X_BP.inverse().action
    Kb = D.T @ np.linalg.solve(B @ np.linalg.solve(Kth, B.T) + np.asarray(compliance), D)
    return g, Kb


KTH_5 = np.array([[2.0, 0.3], [0.3, 1.5]])
C_PD = np.array([[2e-3, 5e-4], [5e-4, 1e-3]])
u = np.array([0.6, 0.8])
C_SING = 3e-3 * np.outer(u, u)


@pytest.mark.parametrize("name,C", [("rigid", np.zeros((2, 2))), ("pd", C_PD), ("singular", C_SING)])
def test_five_bar_zero_force(name, C):
    g, Kb = five_bar_grasp(C, [0.0, 0.0], KTH_5)
    K, info = oracle_stiffness(g, directions=PLANAR, return_info=True)
    assert info.max_stationarity < 1e-10
    assert rel_err(K, Kb[np.ix_(PLANAR, PLANAR)]) < 1e-9, (name, rel_err(K, Kb[np.ix_(PLANAR, PLANAR)]), info)
    if name == "pd":  # compliant: the full 6x6 problem is well posed too
        K6 = oracle_stiffness(g)
        assert np.max(np.abs(K6 - Kb)) < 1e-8 * np.max(np.abs(Kb))


# ---------------------------------------------------------------------------------------------------------
# 4. value-Hessian route vs gradient route (with preload); plus internal derivative checks
def test_value_route_agrees():
    cases = [
        (pusher(k=350.0, fn=3.5, c=2e-3, seed=3)[0], None),
        (example_3_2(0.6, 0.8, 2.0, 3.0, 1.5, 0.7, 5)[0], None),
        (five_bar_grasp(C_PD, [0.4, 2.0], KTH_5)[0], PLANAR),
        (five_bar_grasp(np.zeros((2, 2)), [-0.3, 1.5], KTH_5)[0], PLANAR),
        (five_bar_grasp(C_SING, [0.2, 1.0], KTH_5)[0], PLANAR),
    ]
    for g, dirs in cases:
        Kg, ig = oracle_stiffness(g, directions=dirs, return_info=True)
        Kv = oracle_value_hessian(g, directions=dirs)
        assert ig.asymmetry < 1e-8
        assert rel_err(Kv, Kg) < 1e-6, (rel_err(Kv, Kg), ig)


def test_first_order_derivatives():
    """The analytic first derivatives in OracleProblem.evaluate match finite differences of U and c."""
    rng = np.random.default_rng(7)
    for g in (five_bar_grasp(C_PD, [0.4, 2.0], KTH_5)[0], example_3_2(0.6, 0.8, 2.0, 3.0, 1.5, 0.7, 5)[0],
              pusher(k=350.0, fn=3.5, c=2e-3, seed=3)[0]):
        prob = OracleProblem(g)
        z = rng.normal(size=prob.nz) * 0.05
        dx = rng.normal(size=6) * 0.05
        ev = prob.evaluate(z, dx)
        h = 1e-6
        # central differences in each coordinate of z (against gz, Cz) and of δx (against gx, Cx)
        for wrt, g_an, C_an in ((0, ev.gz, ev.Cz), (1, ev.gx, ev.Cx)):
            for k in range(g_an.size):
                args_p, args_m = [z.copy(), dx.copy()], [z.copy(), dx.copy()]
                args_p[wrt][k] += h
                args_m[wrt][k] -= h
                ep, em = prob.evaluate(*args_p), prob.evaluate(*args_m)
                assert abs((ep.U - em.U) / (2 * h) - g_an[k]) < 1e-7 * (1 + abs(g_an[k]))
                assert np.allclose((ep.c - em.c) / (2 * h), C_an[:, k], atol=1e-8)


# ---------------------------------------------------------------------------------------------------------
# 5. a random spatial hand (soft / point / complete contacts, rigid / PD / rank-deficient C, coupled K_theta,
#    preload with moments, a continuous (nq = 2) joint): internal consistency of the oracle
JOINTS = [pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ, pin.JointModelPY, pin.JointModelRUBZ]


def random_hand(seed):
    rng = np.random.default_rng(seed)
    model = pin.Model()
    Xb = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.1)
    specs = [  # (joint types, H, compliance rank or None for rigid)
        ([0, 2, 4, 1], np.eye(6)[[0, 1, 2, 5]], None),  # soft, rigid, 4 joints (one continuous)
        ([2, 0, 3], np.eye(6)[:3], 3),  # point, PD compliance
        ([1, 2], np.eye(6), 4),  # complete, rank-4 compliance: rigid on a 2-dim null space
    ]
    tips = []
    for types, H, rank in specs:
        parent = 0
        base = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.1)
        for t in types:
            jp = base if parent == 0 else pin.SE3(pin.exp3(rng.normal(size=3) * 0.5), rng.normal(size=3) * 0.1)
            parent = model.addJoint(parent, JOINTS[t](), jp, f"j{model.njoints}")
        tips.append(parent)
    q = pin.neutral(model)
    q = pin.integrate(model, q, rng.normal(size=model.nv) * 0.4)
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    cts = []
    for (types, H, rank), jid in zip(specs, tips):
        XF = data.oMi[jid] * pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3) * 0.05)
        X_BP = Xb.inverse() * XF
        n = H.shape[0]
        f = np.zeros(6)
        f[:3] = rng.normal(size=3) * 0.5
        f[2] = 2.0 + rng.uniform()
        f[3:] = rng.normal(size=3) * 0.01
        f = H @ f
        if rank is None:
            C = np.zeros((n, n))
        else:
            A = rng.normal(size=(n, rank)) * 0.03
            C = A @ A.T
        cts.append(make_contact(model, q, jid, Xb, X_BP, H, f, C))
    m = model.nv
    A = rng.normal(size=(m, m))
    Kth = A @ A.T + m * np.eye(m)
    return make_grasp(model, q, np.arange(m), Kth, Xb, cts)


@pytest.mark.parametrize("seed", [13, 17])
def test_random_hand_consistency(seed):
    g = random_hand(seed)
    Kg, ig = oracle_stiffness(g, return_info=True)
    assert ig.nominal_residual < 1e-12
    assert ig.max_stationarity < 1e-10 and ig.max_constraint < 1e-14
    assert ig.asymmetry < 1e-9 and ig.richardson_delta < 1e-6
    Kv = oracle_value_hessian(g)
    assert rel_err(Kv, Kg) < 1e-6, rel_err(Kv, Kg)
    # full Newton (Hessian refreshed every iteration) converges to the same point as the chord iteration
    prob = OracleProblem(g)
    e = np.zeros(6)
    e[4] = 1e-5
    z1 = prob.solve(e)[0]
    z2 = prob.solve(e, full_newton=True)[0]
    assert np.max(np.abs(z1 - z2)) < 1e-14


def test_random_hand_stiff_adaptive_step():
    """A stiff, strongly nonlinear grasp (cond(K_e) ~ 1e6): K(h) and K(2h) differ by ~1e-2 at h = 1e-5; the
    adaptive step brings the symmetry defect and the error estimate to ~1e-9."""
    g = random_hand(11)
    K, info = oracle_stiffness(g, return_info=True)
    assert info.richardson_delta > 1e-3
    assert info.extra["h"] < 1e-6
    assert info.extra["adapt_error_estimate"] < 1e-7 and info.asymmetry < 1e-7


@pytest.mark.parametrize("maker", [
    lambda: random_hand(13),
    lambda: five_bar_grasp(C_PD, [0.4, 2.0], KTH_5)[0],
    lambda: example_3_2(0.6, 0.8, 2.0, 3.0, 1.5, 0.7, 5)[0],
])
def test_gradient_at_nominal_is_minus_net_wrench(maker):
    """dU*/ddx at dx = 0 is minus the net wrench of the fingers on the object (B coordinates): checks the
    force signs, the rest values and the multipliers (loop force included)."""
    g = maker()
    prob = OracleProblem(g)
    assert prob.nominal_residual < 1e-12
    gr, _ = prob.envelope_gradient(np.zeros(6))
    z = prob.solve(np.zeros(6))[0]
    assert np.max(np.abs(z)) < 1e-12  # the nominal configuration is the solution at dx = 0
    w = sum(ct.X_BP.inverse().action.T @ ct.H.T @ ct.force for ct in g.contacts)
    assert np.allclose(gr, -w, atol=1e-12 * max(1.0, np.max(np.abs(w))))
