"""Batches of grasps (issue 11): pg.batch_stiffness against pg.grasp_stiffness grasp by grasp (open chains, mimic
joints, closed loops, planar, compliant and rigid, preloaded), the oracle on a few, the analysis against pg.analyze,
flags for singular, buckling and unassembled grasps, the batched construction checks, and bad input."""

import warnings

import numpy as np
import pytest

import pingrasp as pg
from fixtures.mimic_hand import mimic_hand_urdf
from grasps import hand
from oracle import oracle_stiffness

NF = {"frictionless": 1, "point": 3, "soft": 4, "complete": 6}
S = pg.analysis.scaling_matrix(0.05)


def _rel(a, b, planar=False):
    s = S[np.ix_([0, 1, 5], [0, 1, 5])] if planar else S
    return np.abs(s @ (a - b) @ s.T).max() / max(np.abs(s @ b @ s.T).max(), 1e-300)


def _single(h, contacts, k, Q, X, P, Nrm, F, K):
    """The k-th grasp of a batch, built through the public single-grasp API."""
    b = np.cumsum([0] + [NF[c.kind] if not h.planar else len(pg.selection_matrix(c.kind, True)) for c in contacts])
    cts = [pg.Contact(finger=c.finger, frame=c.frame, kind=c.kind, mu=c.mu, m_max=c.m_max,
                      structural_compliance=c.structural_compliance,
                      point=None if P is None else P[k, i], normal=Nrm[k, i], force=F[k, b[i]:b[i + 1]])
           for i, c in enumerate(contacts)]
    return pg.Grasp(h, Q[k], X[k], cts, K if K.ndim == 2 else K[k])


def allegro_batch(N, seed=0, kinds=("soft", "point", "frictionless", "soft"), compliant=(True, False, False, True),
                  per_grasp_K=False):
    rng = np.random.default_rng(seed)
    h = hand("allegro_right_hand")
    fingers = ("index", "middle", "ring", "thumb")
    contacts = [pg.Contact(finger=f, kind=kd, mu=0.8, m_max=0.02,
                           structural_compliance=np.diag(np.r_[rng.uniform(1e-4, 1e-3, 3), rng.uniform(1e-2, 1e-1, 3)])
                           if c else None) for f, kd, c in zip(fingers, kinds, compliant)]
    n_a = len(h.actuated_joint_names)
    Q = rng.uniform(0.25, 0.9, (N, n_a))
    Q[:, h.actuated_joint_names.index("joint_12.0")] = rng.uniform(1.0, 1.3, N)
    tips = np.array([[h.kinematics(Q[k], second_order=False).data.oMf[h.finger_frame_id(f)].translation for f in fingers]
                     for k in range(N)])
    center = tips.mean(axis=1)
    X = np.tile(np.eye(4), (N, 1, 1))
    X[:, :3, 3] = center + rng.normal(scale=0.005, size=(N, 3))
    Nrm = center[:, None] - tips + rng.normal(scale=0.01, size=(N, 4, 3))
    F = []
    for kd in kinds:
        f = rng.normal(scale=0.1, size=(N, NF[kd]))
        f[:, {1: 0, 3: 2, 4: 2, 6: 2}[NF[kd]]] = rng.uniform(0.5, 1.5, N)
        F.append(f)
    F = np.concatenate(F, axis=1)
    A = rng.normal(size=(16, 16)) * 0.3
    K = A @ A.T + np.diag(rng.uniform(0.5, 2, 16))
    if per_grasp_K:
        K = K[None] * rng.uniform(0.5, 2.0, (N, 1, 1))
    return h, contacts, Q, X, None, Nrm, F, K


def _compare(h, contacts, Q, X, P, Nrm, F, K, tol=1e-8, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        r = pg.batch_stiffness(h, Q, contacts, K, X, points=P, normals=Nrm[..., :2] if h.planar else Nrm, forces=F, **kw)
        for k in range(Q.shape[0]):
            s = pg.grasp_stiffness(_single(h, contacts, k, Q, X, P, Nrm, F, K), geometric=kw.get("geometric", True))
            assert _rel(r.K_b[k], s.K_b, h.planar) < tol, k
            assert _rel(r.K_e[k], s.K_e, h.planar) < tol, k
            assert np.allclose(r.joint_motion[k], s.joint_motion, rtol=1e-6, atol=1e-8 * np.abs(s.joint_motion).max())
            assert r.well_posed[k] == s.well_posed and not r.singular[k]
    return r


def test_allegro_batch_matches_grasp_by_grasp():
    r = _compare(*allegro_batch(12))
    assert r.K_e.shape == (12, 6, 6) and r.joint_names == tuple(hand("allegro_right_hand").actuated_joint_names)
    assert not r.K_e.flags.writeable and np.array_equal(r.K_J, r.K_e - r.K_b)


@pytest.mark.parametrize("kinds, compliant", [(("complete",) * 4, (True,) * 4), (("soft",) * 4, (False,) * 4),
                                              (("point", "point", "frictionless", "point"), (True, False, True, False))])
def test_allegro_batch_kinds_and_compliances(kinds, compliant):
    _compare(*allegro_batch(6, seed=3, kinds=kinds, compliant=compliant))


def test_per_grasp_joint_stiffness_and_first_order():
    args = allegro_batch(5, seed=4, per_grasp_K=True)
    _compare(*args)
    r = _compare(*args, geometric=False)
    assert np.array_equal(r.K_e, r.K_b) and not np.any(r.K_J)


def test_batch_analysis_matches_analyze():
    h, contacts, Q, X, P, Nrm, F, K = allegro_batch(8, seed=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        r = pg.batch_stiffness(h, Q, contacts, K, X, normals=Nrm, forces=F)
    for k in range(8):
        a = pg.analyze(r.K_e[k])
        b = r.analysis
        assert np.allclose(b.eigenvalues[k], a.eigenvalues, rtol=1e-10, atol=1e-12 * np.abs(a.eigenvalues).max())
        assert (b.is_stable[k], b.force_closure[k], b.rank[k]) == (a.is_stable, a.force_closure, a.rank)
        assert np.allclose(b.center_of_compliance[k], a.center_of_compliance, atol=1e-9)
        assert abs(b.coupling_residual[k] - a.coupling_residual) < 1e-9


def test_batch_analyze_singular_planar_and_nan_rows():
    rng = np.random.default_rng(0)
    Ks = []
    for i in range(12):
        A = rng.normal(size=(6, 6))
        K = A @ A.T
        if i % 4 == 1:
            K[:, 3] = K[3, :] = 0.0
        if i % 4 == 2:
            v = rng.normal(size=(6, 1))
            K = v @ v.T - np.diag([0, 0, 0, 0, 0, 0.1])
        Ks.append(K)
    b = pg.batch_analyze(np.array(Ks))
    for k, K in enumerate(Ks):
        a = pg.analyze(K)
        assert (b.is_stable[k], b.force_closure[k], b.rank[k]) == (a.is_stable, a.force_closure, a.rank)
        assert np.allclose(b.center_of_compliance[k], a.center_of_compliance, atol=1e-8)
        assert np.allclose(np.abs(b.eigenvectors[k][:, b.null_space[k]].T), np.abs(a.singular_directions), atol=1e-8)
    planar = np.array([np.diag([1.0, 2.0, 0.5]), np.array([[2.0, 0.1, 0.3], [0.1, 1.0, -0.2], [0.3, -0.2, 0.4]])])
    bp = pg.batch_analyze(planar)
    for k in range(2):
        assert np.allclose(bp.center_of_compliance[k], pg.analyze(planar[k]).center_of_compliance, atol=1e-12)
    bn = pg.batch_analyze(np.stack([np.eye(6), np.full((6, 6), np.nan)]))
    assert bn.force_closure.tolist() == [True, False] and np.isnan(bn.eigenvalues[1]).all()
    with pytest.raises(pg.InvalidGraspError, match="shape"):
        pg.batch_analyze(np.eye(6))


def _five_bar_batch(N, seed=0, kind="point", compliant=True, preload=1.0):
    rng = np.random.default_rng(seed)
    h = hand("five_bar")
    C = np.diag([3e-4, 5e-4, 8e-4]) if compliant else None
    contacts = [pg.Contact(finger="left", kind=kind, structural_compliance=C),
                pg.Contact(finger="right", kind=kind, structural_compliance=C)]
    names = h.actuated_joint_names
    Q = np.zeros((N, len(names)))
    for f in ("left", "right"):
        Q[:, names.index(f"{f}_theta1")] = np.radians(90 + rng.uniform(-6, 6, N))
        Q[:, names.index(f"{f}_theta2")] = np.radians(45 + rng.uniform(-6, 6, N))
    P = np.zeros((N, 2, 3))
    for k in range(N):
        kin = h.kinematics(Q[k], second_order=False)
        for i, f in enumerate(("left", "right")):
            P[k, i] = kin.data.oMf[h.finger_frame_id(f)].translation
    X = np.tile(np.eye(4), (N, 1, 1))
    X[:, :2, 3] = P[:, :, :2].mean(axis=1)
    Nrm = np.zeros((N, 2, 3))
    Nrm[:, 0, 0], Nrm[:, 1, 0] = 1.0, -1.0
    Nrm[:, :, 1] = rng.normal(scale=0.1, size=(N, 2))
    n_i = len(pg.selection_matrix(kind, True))
    F = np.zeros((N, 2 * n_i))
    F[:, [0 if n_i == 1 else 1, n_i + (0 if n_i == 1 else 1)]] = preload
    if n_i > 1:
        F[:, [0, n_i]] = rng.normal(scale=0.1 * preload, size=(N, 2))
    A = rng.normal(size=(4, 4)) * 0.3
    return h, contacts, Q, X, P, Nrm, F, A @ A.T + np.diag(rng.uniform(0.5, 2, 4))


@pytest.mark.parametrize("kind, compliant", [("point", True), ("soft", True), ("frictionless", False), ("point", False)])
def test_five_bar_closed_loops_planar(kind, compliant):
    _compare(*_five_bar_batch(5, kind=kind, compliant=compliant))


@pytest.fixture(scope="module")
def mhand(tmp_path_factory):
    return pg.Hand.from_urdf(mimic_hand_urdf(tmp_path_factory.mktemp("mimic")), fingertips={"a": "tip_a", "b": "tip_b"})


@pytest.mark.parametrize("kind", ["point", "soft", "complete"])
def test_mimic_joints(mhand, kind):
    rng = np.random.default_rng(len(kind))
    N = 4
    names = mhand.actuated_joint_names
    Q = np.array([[0.3, -0.4, 0.2, 0.5]]) + rng.uniform(-0.1, 0.1, (N, 4))
    assert names == ("a1", "a2", "b1", "b3")
    P, X, Nrm = np.zeros((N, 2, 3)), np.tile(np.eye(4), (N, 1, 1)), np.zeros((N, 2, 3))
    for k in range(N):
        kin = mhand.kinematics(Q[k], second_order=False)
        pa, pb = (kin.data.oMf[mhand.finger_frame_id(f)].translation for f in "ab")
        P[k] = pa, pb
        X[k, :3, 3] = 0.5 * (pa + pb)
        Nrm[k] = (pb - pa), (pa - pb)
    F = np.zeros((N, 2 * NF[kind]))
    F[:, [2, NF[kind] + 2]] = 1.5
    contacts = [pg.Contact(finger=f, kind=kind, mu=1.0, structural_compliance=np.diag(rng.uniform(1e-4, 1e-3, 6)))
                for f in "ab"]
    A = rng.normal(size=(4, 4)) * 0.3
    _compare(mhand, contacts, Q, X, P, Nrm, F, A @ A.T + np.diag(rng.uniform(0.5, 2.0, 4)))


def test_oracle_spot_checks(mhand):
    """The batch's K_e against the independent oracle, on a closed-loop and an open-chain grasp of a batch."""
    for args in (_five_bar_batch(3, seed=2), allegro_batch(2, seed=7, kinds=("soft",) * 4, compliant=(True,) * 4)):
        h, contacts, Q, X, P, Nrm, F, K = args
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pg.GraspWarning)
            r = pg.batch_stiffness(h, Q, contacts, K, X, points=P, normals=Nrm[..., :2] if h.planar else Nrm, forces=F)
            k = Q.shape[0] - 1
            K_o = oracle_stiffness(_single(h, contacts, k, Q, X, P, Nrm, F, K), directions=[0, 1, 5] if h.planar else None)
        assert _rel(r.K_e[k], K_o, h.planar) < 1e-5


def test_shared_inputs_broadcast():
    h, contacts, Q, X, P, Nrm, F, K = allegro_batch(3, seed=8)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        r1 = pg.batch_stiffness(h, Q[0], contacts, K, X[0], normals=Nrm[0], forces=F[0])
        r3 = pg.batch_stiffness(h, np.repeat(Q[:1], 3, 0), contacts, K, X[0], normals=Nrm[:1].repeat(3, 0), forces=F[0])
        c_def = [pg.Contact(finger=c.finger, kind=c.kind, normal=Nrm[0, i], structural_compliance=c.structural_compliance)
                 for i, c in enumerate(contacts)]
        r0 = pg.batch_stiffness(h, Q[0], c_def, K, X[0], forces=F[0])
    assert r1.K_e.shape == (1, 6, 6) and np.allclose(r3.K_e, r1.K_e[0], rtol=1e-12, atol=1e-12)
    assert np.allclose(r0.K_e, r1.K_e, rtol=1e-12, atol=1e-12)


def test_singular_and_unassembled_grasps_are_flagged_not_raised():
    h, contacts, Q, X, P, Nrm, F, K = allegro_batch(3, seed=9, kinds=("complete",) * 4, compliant=(False,) * 4)
    with pytest.warns(pg.GraspWarning, match="3 of 3 grasps have no stiffness"):
        r = pg.batch_stiffness(h, Q, contacts, K, X, normals=Nrm, forces=F)
    assert r.singular.all() and np.isnan(r.K_e).all() and not r.well_posed.any()
    assert not r.analysis.force_closure.any()
    h5, contacts5, Q5, X5, P5, N5, F5, K5 = _five_bar_batch(3, seed=1)
    Q5[1, 0] = np.radians(40.0)
    Q5[1, 1] = np.radians(120.0)   # outside the loop's workspace
    with pytest.warns(pg.GraspWarning, match="do not assemble"):
        r5 = pg.batch_stiffness(h5, Q5, contacts5, K5, X5, points=P5, normals=N5[..., :2], forces=F5)
    assert r5.singular.tolist() == [False, True, False] and np.isfinite(r5.K_e[[0, 2]]).all()


def test_buckling_is_flagged():
    h, contacts, Q, X, P, Nrm, F, K = allegro_batch(2, seed=10, kinds=("soft",) * 4, compliant=(True,) * 4)
    K = 1e-3 * K   # soft joints under a large preload: K_θ + G indefinite
    F = 50.0 * F
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        r = pg.batch_stiffness(h, Q, contacts, K, X, normals=Nrm, forces=F)
        for k in range(2):
            s = pg.grasp_stiffness(_single(h, contacts, k, Q, X, P, Nrm, F, K))
            assert r.well_posed[k] == s.well_posed
            assert _rel(r.K_e[k], s.K_e) < 1e-7
    assert not r.well_posed.all()


_KINDS_OF_DOUBT = {"friction": ("pulls on the object", "outside the friction cone", "exceeds m_max"),
                   "balance": ("do not balance",), "far": ("from its frame's origin",),
                   "singular": ("near a singular configuration",), "limits": ("outside its URDF limits",)}
_BATCH_LINES = {"friction": "friction cone", "balance": "do not balance", "far": "far from its frame",
                "singular": "near a singular configuration", "limits": "outside the URDF limits"}


def _flagged(message: str, key: str) -> set:
    for part in message.split("; "):
        if _BATCH_LINES[key] in part:
            return {int(x) for x in part.rsplit("(grasps ", 1)[1].rstrip(")").split(", ")}
    return set()


def test_construction_checks_match_the_single_grasp_warnings():
    h, contacts, Q, X, P, Nrm, F, K = allegro_batch(6, seed=11)
    contacts = [pg.Contact(finger=c.finger, kind=c.kind, mu=[None, 2.0, None, 0.3][i], m_max=[0.05, None, None, 0.1][i],
                           structural_compliance=c.structural_compliance) for i, c in enumerate(contacts)]
    F[0, 2] = -0.5                       # grasp 0: a pulling contact
    F[2, 8] = 0.0                        # grasp 2: frictionless contact with no force (balance changes)
    P = np.array([[_tip(h, Q[k], f) for f in ("index", "middle", "ring", "thumb")] for k in range(6)])
    P[3, 1] += [0.0, 0.2, 0.0]           # grasp 3: a point far from its frame
    Q[4] = np.clip(Q[4], -0.4, 0.4)      # grasp 4: inside the limits but for the thumb
    with pytest.warns(pg.GraspWarning) as rec:
        r = pg.batch_stiffness(h, Q, contacts, K, X, points=P, normals=Nrm, forces=F)
    assert len(rec) == 1 and r.message in str(rec[0].message)
    single = {key: set() for key in _KINDS_OF_DOUBT}
    for k in range(6):
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            _single(h, contacts, k, Q, X, P, Nrm, F, K)
        for key, phrases in _KINDS_OF_DOUBT.items():
            if any(p in str(x.message) for x in w for p in phrases):
                single[key].add(k)
    for key in _KINDS_OF_DOUBT:
        assert _flagged(r.message, key) == single[key], key
    assert single["friction"] and single["far"] and single["limits"]


def _tip(h, q, finger):
    return h.kinematics(q, second_order=False).data.oMf[h.finger_frame_id(finger)].translation


def test_bad_input_gets_clear_errors():
    h, contacts, Q, X, P, Nrm, F, K = allegro_batch(2, seed=12)
    call = lambda **kw: pg.batch_stiffness(**{**dict(hand=h, q=Q, contacts=contacts, joint_stiffness=K,
                                                    object_pose=X, normals=Nrm, forces=F), **kw})
    for kw, match in ((dict(q=Q[:, :5]), "q must have shape"), (dict(q=np.full_like(Q, np.nan)), "q contains NaN"),
                      (dict(object_pose=X[:1].repeat(3, 0)), "share their first dimension"),
                      (dict(joint_stiffness=-K), "positive definite"), (dict(joint_stiffness=np.eye(3)), "16x16"),
                      (dict(forces=F[:, :5]), "forces must have shape"), (dict(normals=Nrm[:, :2]), "normals must have"),
                      (dict(contacts=[]), "at least one contact"), (dict(hand="allegro"), "must be a pingrasp.Hand"),
                      (dict(contacts=[pg.Contact(finger="pinky")]), "unknown finger"),
                      (dict(object_pose=2 * X), "homogeneous transform")):
        with pytest.raises(pg.InvalidGraspError, match=match):
            call(**kw)
    comp = [pg.Contact(finger=c.finger, kind=c.kind, structural_compliance=pg.StructuralCompliance()) for c in contacts]
    with pytest.raises(pg.InvalidGraspError, match="as matrices"):
        call(contacts=comp)
    h5 = hand("five_bar")
    with pytest.raises(pg.InvalidGraspError, match="planar hand needs the contact normal"):
        pg.batch_stiffness(h5, np.zeros(4), [pg.Contact(finger="left")], np.eye(2))
