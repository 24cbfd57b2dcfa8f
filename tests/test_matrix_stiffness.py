"""The quick path of matrix grasps (pingrasp/matrix_stiffness.py) against the general route and a textbook formula.

* K_b, K_p and the joint motion of random matrix grasps (every contact kind, rigid and compliant contacts, spatial
  and planar) from ``grasp_stiffness`` (the quick path) against ``StiffnessTerms.solve`` (the general route) and
  against thesis eqs. 3.18–3.22 written out with dense H and block-diagonal matrices, to 1e-12 relative;
* a grasp built on the quick path against the same grasp built by the general validators (nested lists as inputs
  go that way): every stored quantity equal;
* hostile inputs: as arrays (quick-path candidates) they fail with the same error and message as as lists (the
  general validators), and near-symmetric K_θ or C_s are symmetrised the same way.
"""

import warnings

import numpy as np
import pytest
import scipy.linalg

import pingrasp as pg
from pingrasp.kernel import set_kernel_enabled

# transmitted components of each kind (thesis eq. 3.6), in the inputs' contact coordinates: independent of pingrasp
SPATIAL = {"frictionless": [2], "point": [0, 1, 2], "soft": [0, 1, 2, 5], "complete": [0, 1, 2, 3, 4, 5]}
PLANAR = {"frictionless": [1], "point": [0, 1], "soft": [0, 1, 2], "complete": [0, 1, 2]}


def _random_spd(rng, n, scale=1.0):
    A = rng.normal(size=(n, n))
    return scale * (A @ A.T + n * np.eye(n))


def random_matrix_grasp(seed, planar=False, compliance="none", forces=False):
    """Arguments of Grasp.from_matrices: 1–4 contacts of random kinds, enough joints per finger for rigid contacts,
    a fully coupled K_θ; ``compliance`` none / mixed (some contacts, some singular) / all."""
    rng = np.random.default_rng(seed)
    d, table = (3, PLANAR) if planar else (6, SPATIAL)
    nc = int(rng.integers(1, 5))
    kinds = [str(k) for k in rng.choice(list(table), nc)]
    Js, As, Cs, fs = [], [], [], []
    for i, k in enumerate(kinds):
        compliant = compliance == "all" or (compliance == "mixed" and i % 2 == 0)
        n_i = len(table[k])
        # a singular C_s (i % 3 == 0) leaves rigid directions: those fingers need the joints of a rigid contact
        m_i = int(rng.integers(1, d + 1)) if compliant and i % 3 else int(rng.integers(n_i, d + 1))
        Js.append(rng.normal(size=(d, m_i)))
        As.append(rng.normal(size=(d, d)))
        if compliant:
            G = rng.normal(size=(d, int(rng.integers(1, d + 1)))) * 0.1   # rank ≤ d: singular ones too
            Cs.append(G @ G.T + (np.diag(rng.uniform(0.0, 0.1, d)) if i % 3 else 0.0))
        else:
            Cs.append(None)
        fs.append(rng.normal(size=n_i))
    m = sum(J.shape[1] for J in Js)
    return dict(J_theta=Js, J_B=As, kinds=kinds, joint_stiffness=_random_spd(rng, m, 10.0),
                structural_compliance=None if compliance == "none" else Cs, forces=fs if forces else None)


def textbook(args, planar):
    """Thesis eqs. 3.18–3.22 with dense matrices: H C_f Hᵀ = H J_θ K_θ⁻¹ J_θᵀ Hᵀ + H C_s Hᵀ, K_p = Hᵀ (H C_f Hᵀ)⁻¹ H,
    K_b = ^P_BJᵀ K_p ^P_BJ; the joint deflection per object displacement K_θ⁻¹ J_θᵀ K_p ^P_BJ."""
    d, table = (3, PLANAR) if planar else (6, SPATIAL)
    H = scipy.linalg.block_diag(*[np.eye(d)[table[k]] for k in args["kinds"]])
    J = scipy.linalg.block_diag(*args["J_theta"])
    A = np.vstack(args["J_B"])
    Cs = args["structural_compliance"] or [None] * len(args["kinds"])
    C = scipy.linalg.block_diag(*[np.zeros((d, d)) if c is None else c for c in Cs])
    Ct = np.linalg.inv(args["joint_stiffness"])
    Kp = H.T @ np.linalg.inv(H @ (J @ Ct @ J.T + C) @ H.T) @ H
    return Kp, A.T @ Kp @ A, Ct @ J.T @ Kp @ A


def _close(a, b, rtol=1e-12):
    scale = max(np.abs(b).max(), 1e-300)
    assert np.abs(a - b).max() <= rtol * scale, f"differ by {np.abs(a - b).max() / scale:.2e} relative"


CASES = [(seed, planar, compliance) for planar in (False, True) for compliance in ("none", "mixed", "all")
         for seed in range(6)]


@pytest.mark.parametrize("seed,planar,compliance", CASES)
def test_quick_path_against_general_route_and_textbook(seed, planar, compliance):
    args = random_matrix_grasp(seed, planar, compliance, forces=seed % 2 == 1)
    g = pg.Grasp.from_matrices(**args)
    assert "matrix_terms" in g.__dict__ and "_contact_set" not in g.__dict__   # the quick path, nothing built yet
    compiled = pg.grasp_stiffness(g, geometric=False)    # pingrasp.kernel's first_order (tests/test_kernel.py)
    previous = set_kernel_enabled(False)                 # the quick path's numpy code against the general route
    try:
        s = pg.grasp_stiffness(g, geometric=False)
        assert s == pg.grasp_stiffness(g)                 # no derivatives: geometric=True gives K_b too
    finally:
        set_kernel_enabled(previous)
    for f in ("K_p", "K_b", "joint_motion"):              # the kernel: the same to rounding
        _close(getattr(compiled, f), getattr(s, f), 1e-12)
    # the general route: StiffnessTerms on the grasp's contact matrices
    t = pg.stiffness_terms(g, second_order=False)
    K, motion, Kc, ok = t.solve(g.joint_stiffness, geometric=False)
    if planar:
        motion = motion[:, [0, 1, 5]]
    assert ok and s.well_posed
    # the same LAPACK and BLAS calls in the same order: the same bits
    assert np.array_equal(s.K_b, K) and np.array_equal(s.K_p, t.K_p(Kc)) and np.array_equal(s.joint_motion, motion)
    # the textbook formula
    Kp, Kb, dtheta = textbook(args, planar)
    _close(s.K_b, Kb, 1e-10)    # dense inverses of the textbook: a few digits of conditioning looser
    _close(s.K_p, Kp, 1e-10)
    _close(s.joint_motion, dtheta, 1e-10)
    assert s.K_e is s.K_b and not s.K_J.any() and s.K_b.shape == ((3, 3) if planar else (6, 6))
    assert np.array_equal(s.K_b, s.K_b.T)


@pytest.mark.parametrize("seed,planar,compliance", CASES[::3])
def test_quick_path_with_another_joint_stiffness(seed, planar, compliance):
    args = random_matrix_grasp(seed, planar, compliance)
    g = pg.Grasp.from_matrices(**args)
    K2 = _random_spd(np.random.default_rng(100 + seed), g.n_joints)
    s = pg.grasp_stiffness(g, geometric=False, joint_stiffness=K2)
    for other in (g.with_joint_stiffness(K2), pg.Grasp.from_matrices(**dict(args, joint_stiffness=K2))):
        r = pg.grasp_stiffness(other, geometric=False)
        _close(s.K_b, r.K_b)
        _close(s.K_p, r.K_p)
    _close(s.K_b, textbook(dict(args, joint_stiffness=K2), planar)[1], 1e-10)


def _as_lists(args):
    """The same arguments as nested lists: Grasp.from_matrices then takes the general validators."""
    out = dict(args)
    for key in ("J_theta", "J_B", "structural_compliance"):
        if out.get(key) is not None:
            out[key] = [None if x is None else np.asarray(x).tolist() for x in out[key]]
    out["joint_stiffness"] = np.asarray(args["joint_stiffness"]).tolist()
    return out


@pytest.mark.parametrize("seed,planar,compliance", CASES[::2])
def test_quick_grasp_equals_general_grasp(seed, planar, compliance):
    args = random_matrix_grasp(seed, planar, compliance, forces=True)
    quick, general = pg.Grasp.from_matrices(**args), pg.Grasp.from_matrices(**_as_lists(args))
    assert "matrix_terms" in quick.__dict__ and "matrix_terms" not in general.__dict__
    for name in ("joint_names", "planar", "n_joints"):
        assert getattr(quick, name) == getattr(general, name)
    for name in ("joint_stiffness", "contact_jacobians", "contact_transforms", "transmitted_jacobian", "resultant",
                 "joint_compliance"):
        assert np.array_equal(getattr(quick, name), getattr(general, name)), name
    assert quick.contact_jacobian_derivatives is None and general.contact_jacobian_derivatives is None
    a, b = quick.stacked_contacts, general.stacked_contacts
    for name in ("J_B", "forces", "wrenches", "structural_compliances", "C", "points", "frames", "rows", "signs"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.kinds == b.kinds and a.chains == b.chains and a.contacts == b.contacts and a.rigid == b.rigid
    assert repr(quick) == repr(general) and quick.jacobian_condition == general.jacobian_condition
    for sa, sb in zip(quick.contacts, general.contacts):
        assert sa.contact == sb.contact and sa.joint_names == sb.joint_names
        for name in ("frames", "J_B", "H", "force", "wrench", "structural_compliance", "compliance"):
            assert np.array_equal(getattr(sa, name), getattr(sb, name)), name
    ca, cb = quick.contact_matrices, general.contact_matrices
    for name in ("D", "C", "W_xx", "H"):
        assert np.array_equal(getattr(ca, name), getattr(cb, name)), name
    sq, sg = pg.grasp_stiffness(quick), pg.grasp_stiffness(general)
    assert sq == sg   # the same LAPACK calls in the same order
    for g in (quick, general):
        with pytest.raises(AttributeError, match="read-only"):
            g.joint_stiffness = np.eye(g.n_joints)
        with pytest.raises(ValueError):
            g.contact_jacobians[0, 0, 0] = 1.0
        with pytest.raises(ValueError):
            g.joint_stiffness[0, 0] = 1.0


def test_example_32_printed_values():
    """Example 3.2 with the second finger mirrored (the doctest of grasp_stiffness and the benchmark's row; A.4.2,
    ^P_BJ_1 misprint fixed): the diagonal of eq. 3.39, 2(kb+kc), 2kc, 2ka, 0, 2r²ka, 2r²kc."""
    r, (ka, kb, kc) = 0.5, (3.0, 2.0, 1.0)
    J1 = np.array([[0, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 1, 1], [-1, 0, 0]], float)
    A1 = np.array([[0, -1, 0, 0, 0, r], [0, 0, 1, 0, r, 0], [-1, 0, 0, 0, 0, 0],
                   [0, 0, 0, 0, -1, 0], [0, 0, 0, 0, 0, 1], [0, 0, 0, -1, 0, 0]], float)
    F, M = np.diag([1, 1, -1, 1, 1, -1.0]), np.diag([-1, 1, 1, 1, -1, -1.0])
    g = pg.Grasp.from_matrices([J1, F @ J1 @ np.diag([-1, 1, 1.0])], [A1, F @ A1 @ M], ["point"] * 2,
                               np.diag([ka, kb, kc] * 2))
    assert "matrix_terms" in g.__dict__
    K_b = pg.grasp_stiffness(g, geometric=False).K_b
    assert np.allclose(K_b.diagonal(), [2 * (kb + kc), 2 * kc, 2 * ka, 0, 2 * r * r * ka, 2 * r * r * kc], atol=1e-12)


def _outcome(build):
    try:
        g = build()
        return "ok", g
    except pg.PingraspError as exc:
        return type(exc).__name__, str(exc)


J6 = np.eye(6)[:, :3]
HOSTILE = {   # name -> (J_theta, J_B, kinds, joint_stiffness, keyword arguments)
    "nan J": ([np.where(J6 == 1, np.nan, J6)], [np.eye(6)], ["point"], np.eye(3), {}),
    "inf J_B": ([J6], [np.full((6, 6), np.inf)], ["point"], np.eye(3), {}),
    "huge J": ([J6 * 2e100], [np.eye(6)], ["point"], np.eye(3), {}),
    "huge J_B": ([J6], [np.full((6, 6), 1e300)], ["point"], np.eye(3), {}),
    "bound J": ([J6 * 0.999e100], [np.eye(6)], ["point"], np.eye(3), {}),
    "nan K": ([J6], [np.eye(6)], ["point"], np.diag([1.0, np.nan, 1.0]), {}),
    "huge K": ([J6], [np.eye(6)], ["point"], np.eye(3) * 1e200, {}),
    "indefinite K": ([J6], [np.eye(6)], ["point"], np.diag([1.0, -1.0, 1.0]), {}),
    "ill-conditioned K": ([J6], [np.eye(6)], ["point"], np.diag([1.0, 1e-13, 1.0]), {}),
    "conditioned K": ([J6], [np.eye(6)], ["point"], np.diag([1.0, 1e-11, 1.0]), {}),
    "asymmetric K": ([J6], [np.eye(6)], ["point"], np.array([[2, 1, 0], [0, 2, 0], [0, 0, 2.0]]), {}),
    "near-symmetric K": ([J6], [np.eye(6)], ["point"], np.array([[2, 1 + 1e-12, 0], [1, 2, 0], [0, 0, 2.0]]), {}),
    "zero K": ([J6], [np.eye(6)], ["point"], np.zeros((3, 3)), {}),
    "K shape": ([J6], [np.eye(6)], ["point"], np.eye(4), {}),
    "J_B shape": ([J6], [np.eye(5)], ["point"], np.eye(3), {}),
    "J rows": ([np.eye(5)[:, :3]], [np.eye(6)], ["point"], np.eye(3), {}),
    "no joints": ([np.zeros((6, 0))], [np.eye(6)], ["frictionless"], np.eye(0), {}),
    "bad kind": ([J6], [np.eye(6)], ["sticky"], np.eye(3), {}),
    "list kind": ([J6], [np.eye(6)], [["point"]], np.eye(3), {}),
    "lengths": ([J6, J6], [np.eye(6)], ["point"], np.eye(6), {}),
    "complex J": ([J6 * 1j], [np.eye(6)], ["point"], np.eye(3), {}),
    "int J": ([np.eye(6, 3, dtype=int)], [np.eye(6)], ["point"], np.eye(3), {}),
    "indefinite C": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(structural_compliance=[-np.eye(6)])),
    "asymmetric C": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(structural_compliance=[np.triu(np.ones((6, 6)))])),
    "near-symmetric C": ([J6], [np.eye(6)], ["point"], np.eye(3),
                         dict(structural_compliance=[np.eye(6) + np.triu(np.full((6, 6), 1e-12), 1)])),
    "singular C": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(structural_compliance=[np.diag([1.0, 0, 0, 0, 0, 1])])),
    "rank-one C": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(structural_compliance=[np.ones((6, 6))])),
    "C shape": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(structural_compliance=[np.eye(3)])),
    "nan C": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(structural_compliance=[np.eye(6) * np.nan])),
    "C lengths": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(structural_compliance=[None, None])),
    "C dict": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(structural_compliance={"a": 1})),
    "forces size": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(forces=[[0, 1.0]])),
    "forces nan": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(forces=[[0, np.nan, 1.0]])),
    "forces dict": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(forces={"a": 1})),
    "forces and bad K": ([J6], [np.eye(6)], ["point"], -np.eye(3), dict(forces=[[0, 1.0]])),
    "forces bad type": ([J6], [np.eye(6)], ["point"], np.eye(3), dict(forces=5)),
    "planar huge": ([np.eye(3) * 1e101], [np.eye(3)], ["point"], np.eye(3), {}),
    "planar forces": ([np.eye(3)], [np.eye(3)], ["point"], np.eye(3), dict(forces=[[0, 1.0]])),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_inputs_fail_as_on_the_general_path(name):
    Js, As, kinds, K, kw = HOSTILE[name]
    quick = _outcome(lambda: pg.Grasp.from_matrices(Js, As, kinds, K, **kw))
    listed = {k: (v if not isinstance(v, list) else [None if x is None else np.asarray(x).tolist() for x in v])
              for k, v in kw.items()}
    general = _outcome(lambda: pg.Grasp.from_matrices([np.asarray(J).tolist() for J in Js],
                                                      [np.asarray(A).tolist() for A in As], kinds,
                                                      np.asarray(K).tolist() if np.size(K) else K, **listed))
    if name == "complex J":   # as a list, complex numbers fail numpy's float conversion; as an array, by dtype
        assert quick[0] == general[0] == "InvalidGraspError" and "J_theta[0]" in quick[1]
        return
    assert quick[0] == general[0], (quick, general)
    if name == "no joints":   # was a ValueError from a reshape in grasp_stiffness
        assert "at least one joint" in quick[1]
    if quick[0] != "ok":
        assert quick[1] == general[1]
        return
    gq, gg = quick[1], general[1]
    assert np.array_equal(gq.joint_stiffness, gg.joint_stiffness)
    assert np.array_equal(gq.stacked_contacts.structural_compliances, gg.stacked_contacts.structural_compliances)
    assert _outcome(lambda: pg.grasp_stiffness(gq).K_b.tolist()) == _outcome(lambda: pg.grasp_stiffness(gg).K_b.tolist())


def test_locking_error_is_the_general_one():
    # a rigid point contact on a 2-joint finger: the joints cannot move the three components
    g = pg.Grasp.from_matrices([np.eye(6)[:, :2]], [np.eye(6)], ["point"], np.eye(2))
    assert "matrix_terms" in g.__dict__
    with pytest.raises(pg.SingularConfigurationError, match="lock the fingers") as quick:
        pg.grasp_stiffness(g, geometric=False)
    general = _outcome(lambda: pg.stiffness_terms(g, second_order=False).solve(g.joint_stiffness, geometric=False))
    assert general == ("SingularConfigurationError", str(quick.value))


@pytest.mark.parametrize("K", [np.diag([1.0, -1.0, 1.0]), np.eye(4), [[1, 0, 0], [0, 1, 0], [0, 0, np.nan]],
                               np.diag([1.0, 1e-13, 1.0]), np.diag([2.0, 1e-11, 1.0]), [[2, 0, 0], [0, 2, 0], [0, 0, 2]]])
def test_joint_stiffness_argument_like_the_general_route(K):
    g = pg.Grasp.from_matrices([np.eye(6)[:, :3]], [np.eye(6)], ["point"], np.eye(3))
    quick = _outcome(lambda: pg.grasp_stiffness(g, geometric=False, joint_stiffness=K).K_b.tolist())
    listed = pg.Grasp.from_matrices([np.eye(6)[:, :3].tolist()], [np.eye(6).tolist()], ["point"], np.eye(3).tolist())
    assert "matrix_terms" not in listed.__dict__
    general = _outcome(lambda: pg.grasp_stiffness(listed, geometric=False, joint_stiffness=K).K_b.tolist())
    assert quick == general


@pytest.mark.parametrize("as_lists", [False, True])
def test_inputs_that_underflow_are_an_error_not_nan(as_lists):
    """J_θ entries of 1e-160 (a valid float, far out of any unit's range): J C_θ Jᵀ underflows and K_b was all NaN
    with only numpy's RuntimeWarning; now a SingularConfigurationError that names the scales, on both paths."""
    J, A, K = [np.eye(6)[:, :3] * 1e-160], [np.eye(6)], np.eye(3)
    if as_lists:
        J, A, K = [J[0].tolist()], [A[0].tolist()], K.tolist()
    g = pg.Grasp.from_matrices(J, A, ["point"], K)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for geometric in (False, True):
            with pytest.raises(pg.SingularConfigurationError, match="not finite in double precision.*1e-160"):
                pg.grasp_stiffness(g, geometric=geometric)
