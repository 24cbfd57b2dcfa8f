"""The compiled stiffness kernel (pingrasp.kernel, issue 11) against the numpy path it replaces, which stays the
reference: the same K_p, K_b, K_J, K_e and joint motion to rounding on many grasps (open chains with factored
Hessians, mimic grippers with ∂J/∂θ itself, every contact kind, first and second order), the same warnings and errors
where it hands the case back (buckling, locking), and bad input to the extension itself refused with a ValueError.

Set ``PINGRASP_KERNEL=0`` to run the suite on the numpy path alone; then these tests skip. Otherwise a missing
kernel (the package built without a C compiler) fails here rather than passing untested."""

import dataclasses
import os
import threading
import warnings

import numpy as np
import pytest

import pingrasp as pg
from grasps import allegro_grasp, balanced_allegro_grasp, grasp_inputs, jpl_rivet_grasp, locked_allegro_grasp
from pingrasp.hand_tables import hand_tables
from pingrasp import kernel
from pingrasp.placement import fingertip_grasp, mid_configuration
from pingrasp.stiffness import StiffnessTerms

pytestmark = pytest.mark.skipif(os.environ.get("PINGRASP_KERNEL") == "0", reason="PINGRASP_KERNEL=0")
FIELDS = ("K_p", "K_b", "K_J", "K_e", "joint_motion")


@pytest.fixture(autouse=True)
def _kernel_built():
    """Every test here needs the kernel: without it they would compare the numpy path with itself."""
    assert kernel.kernel_available(), ("pingrasp.kernel_c did not build (a C compiler is needed at install time); "
                                       "PINGRASP_KERNEL=0 runs the suite on the numpy path alone")
    assert kernel.kernel_enabled()


def test_sizes_and_layouts_beyond_the_kernel_take_the_numpy_path():
    """More contacts than the kernel takes, and a K_θ kept in Fortran order (a float32 input converted): the numpy
    path, the same numbers (found in review: both raised the kernel's ValueError)."""
    g = allegro_grasp(2, kinds=("soft",) * 4, preload=1.0)
    K32 = np.asfortranarray(np.array(g.joint_stiffness, dtype=np.float32))
    gf = g.with_joint_stiffness(K32)
    assert not gf.joint_stiffness.flags.c_contiguous
    _assert_same(*_both(gf))
    previous = kernel.MAX_CONTACTS
    kernel.MAX_CONTACTS = 3
    try:
        assert kernel.kernel_stiffness_parts(g, g.joint_stiffness, True) is None
        _assert_same(*_both(g))
    finally:
        kernel.MAX_CONTACTS = previous


def _both(g, **kw):
    """grasp_stiffness on the numpy path, on the numpy path with K_θ perturbed by 2 ulps (its own rounding
    sensitivity: a motion that cancels to zero is rounding noise on either path), and on the kernel."""
    K = kw.pop("joint_stiffness", g.joint_stiffness)
    previous = kernel.set_kernel_enabled(False)
    try:
        ref = pg.grasp_stiffness(g, joint_stiffness=K, **kw)
        nudged = pg.grasp_stiffness(g, joint_stiffness=K * (1 + 4.4e-16), **kw)
    finally:
        kernel.set_kernel_enabled(previous)
    return ref, pg.grasp_stiffness(g, joint_stiffness=K, **kw), nudged


def _assert_same(ref, out, nudged=None, rtol=1e-10):
    """Each field to rtol of its own largest entry (K_J: of K_e's, as K_J = K_e − K_b cancels), plus 100 times the
    numpy path's own change under the 2-ulp nudge of K_θ."""
    for f in FIELDS:
        a, b = getattr(ref, f), getattr(out, f)
        scale = np.abs(ref.K_e if f == "K_J" else a).max()
        noise = 0.0 if nudged is None else 100 * np.abs(a - getattr(nudged, f)).max()
        assert a.shape == b.shape and np.abs(a - b).max() <= rtol * scale + noise, f
        assert not b.flags.writeable
    assert out.well_posed == ref.well_posed


def _numpy_solve_forbidden(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("the numpy path was taken")
    monkeypatch.setattr(StiffnessTerms, "solve", fail)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("kinds", [("soft",) * 4, ("soft", "point", "frictionless", "soft"),
                                   ("complete", "point", "soft", "point")])
def test_allegro_grasps_match_the_numpy_path(seed, kinds):
    g = allegro_grasp(seed, kinds=kinds, preload=1.0)
    for geometric in (True, False):
        _assert_same(*_both(g, geometric=geometric))
    K = np.diag(np.random.default_rng(seed).uniform(0.5, 3.0, g.n_joints))   # another K_θ than the grasp's
    _assert_same(*_both(g, joint_stiffness=K))


def test_the_kernel_path_is_taken(monkeypatch):
    """The common spatial case never reaches StiffnessTerms.solve (a test of the dispatch, not only of the values)."""
    g = allegro_grasp(3, kinds=("soft",) * 4, preload=1.0)
    ref, _, nudged = _both(g)
    _numpy_solve_forbidden(monkeypatch)
    _assert_same(ref, pg.grasp_stiffness(g), nudged)
    with pytest.raises(AssertionError, match="numpy path"):   # the planar five-bar takes the numpy path
        pg.grasp_stiffness(pg.Grasp(pg.Hand.load("five_bar"), None, None,
                                    [pg.Contact(finger="left", kind="point", normal=[0, 1], force=[0, 1.0])],
                                    np.eye(2)))


def test_jpl_example_31_matches_the_numpy_path():
    for kind in ("complete", "soft", "point"):
        _assert_same(*_both(jpl_rivet_grasp(kind=kind, preload=1.0)))


@pytest.mark.parametrize("name", ["panda_hand", "pr2_right_gripper", "talos_left_gripper"])
def test_mimic_grippers_match_the_numpy_path(name, monkeypatch):
    """Mimic followers: ∂J/∂θ comes as dJ itself (not factored), the kernel's other contraction."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.errors.URDFWarning)
        hand = pg.Hand.load(name)
    g = fingertip_grasp(hand, mid_configuration(hand), None, kind="point", mu=0.5, grip=2.0, joint_stiffness=2.0,
                        structural_compliance=np.full(6, 1e-4))
    assert "contact_jacobian_derivatives" in g.__dict__ and g.__dict__.get("_joint_hessians") is None
    ref, out, nudged = _both(g)
    _assert_same(ref, out, nudged)
    _numpy_solve_forbidden(monkeypatch)
    _assert_same(ref, pg.grasp_stiffness(g), nudged)


def test_buckling_and_locking_are_handed_back():
    """K_θ + G indefinite (buckling) and rigid rows the joints cannot reach (locking): the kernel returns them to the
    numpy path, which gives the saddle's Hessian with its warning, and the locking error, as before."""
    g = allegro_grasp(1, kinds=("point",) * 4, compliance="none", preload=60.0, coupling="none")
    soft = g.with_joint_stiffness(0.3 * np.eye(16))
    with pytest.warns(pg.GraspWarning, match="buckling"):
        s = pg.grasp_stiffness(soft)
    assert not s.well_posed and np.all(np.isfinite(s.K_e))
    locked = locked_allegro_grasp()
    with pytest.raises(pg.SingularConfigurationError, match="lock the fingers.*finger 'index'"):
        pg.grasp_stiffness(locked)


def test_threads_get_the_same_result():
    """The kernel releases the GIL while it computes; concurrent calls on one grasp agree."""
    g = allegro_grasp(5, kinds=("soft",) * 4, preload=1.0)
    ref = pg.grasp_stiffness(g).K_e
    results = []

    def work():
        results.extend(pg.grasp_stiffness(g).K_e for _ in range(50))

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 200 and all(np.array_equal(r, ref) for r in results)


def test_the_extension_refuses_bad_buffers():
    """Wrong sizes, dtypes, layouts and indices: a ValueError (never a crash or an out-of-bounds read)."""
    from pingrasp import kernel_c

    nc, m, nv, n = 1, 3, 3, 3
    args = dict(J=np.zeros((nc, 6, m)), A=np.eye(6)[None], W=np.zeros((nc, 6)), rows=np.arange(3), C=np.eye(3),
                K=np.eye(m), raw=None, gather=None, AdF=None, dJ=np.zeros((nc, 6, m, m)),
                out=np.empty(36 * nc * nc + 108 + 6 * m))
    call = lambda **kw: kernel_c.stiffness(nc, m, nv, True, *{**args, **kw}.values())   # noqa: E731
    assert call() == 0
    bad = [dict(J=np.zeros((nc, 6, m + 1))), dict(rows=np.arange(3.0)), dict(rows=np.array([0, 1, 99])),
           dict(rows=np.array([0, 1, -1])), dict(C=np.eye(4)), dict(K=np.ones((m, m + 1))[:, :m]),
           dict(out=np.empty(3)), dict(dJ=None), dict(K=np.eye(m, dtype=np.float32))]
    for kw in bad:
        with pytest.raises((ValueError, TypeError, BufferError)):
            call(**kw)
    assert call(K=np.full((m, m), np.nan)) != 0          # handed back (the numpy path words the error)
    with pytest.raises(ValueError):
        kernel_c.stiffness(0, m, nv, True, *args.values())
    with pytest.raises(TypeError):
        kernel_c.stiffness(nc, m)
    ro = args["out"].copy()
    ro.setflags(write=False)
    with pytest.raises((ValueError, BufferError)):
        call(out=ro)


def _built(flag, *args):
    """A Grasp built with the kernel on or off, and the messages of the warnings its construction gave."""
    previous = kernel.set_kernel_enabled(flag)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            g = pg.Grasp(*args)
    finally:
        kernel.set_kernel_enabled(previous)
    return g, [str(w.message) for w in caught]


@pytest.mark.parametrize("seed", range(8))
def test_construction_matches_the_numpy_path(seed):
    """Contact frames, adjoints, Jacobians, the joints' Hessians and the construction warnings (these grasps are
    unbalanced and some joints leave their limits: both paths must say so, in the same words)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g0 = allegro_grasp(seed, kinds=("soft", "point", "frictionless", "point"), preload=1.0)
    args = grasp_inputs(g0)
    (a, wa), (b, wb) = _built(False, *args), _built(True, *args)
    assert wa == wb and wa
    for name in ("J_B", "joint_adjoints", "points", "wrenches", "C"):
        x, y = getattr(a.stacked_contacts, name), getattr(b.stacked_contacts, name)
        assert np.abs(x - y).max() <= 1e-13 * max(np.abs(x).max(), 1.0), name
    assert np.abs(a.contact_jacobians - b.contact_jacobians).max() <= 1e-13
    assert np.abs(a.contact_jacobian_derivatives - b.contact_jacobian_derivatives).max() <= 1e-13
    for sa, sb in zip(a.contacts, b.contacts):
        assert np.abs(sa.X_OP.homogeneous - sb.X_OP.homogeneous).max() <= 1e-14


def test_condition_filter_matches_lapack():
    """The kernel's Jacobi cond(B_i) against LAPACK's singular values, from well conditioned to singular B_i of
    every shape up to 6 × 8 (the filter only has to be right within the 2× margin the checks give it)."""
    from pingrasp import kernel_c

    rng = np.random.default_rng(0)
    worst = 0.0
    for r in range(1, 7):
        for c in range(1, 9):
            for cond in (1.0, 1e2, 1e5, 1e9, np.inf):
                k = min(r, c)
                U, _ = np.linalg.qr(rng.normal(size=(r, r)))
                V, _ = np.linalg.qr(rng.normal(size=(c, c)))
                sv = np.geomspace(1.0, 1.0 / cond, k) if np.isfinite(cond) else np.r_[np.ones(k - 1), 0.0][:k]
                B = (U[:, :k] * sv) @ V[:, :k].T
                out = np.empty(15)
                kernel_c.check_numbers(np.zeros((1, 6)), np.eye(6)[None], np.zeros((1, 3)), np.zeros(3), B.ravel(),
                                       np.arange(r * c), np.array([[r, c]]), np.zeros(1), np.zeros(1), np.ones(1),
                                       out)
                ref = np.linalg.svd(B, compute_uv=False)
                expected = ref[0] / ref[-1] if ref[-1] > 0 else np.inf
                if expected < 1e10:   # both are accurate to ~1e-16 cond (LAPACK's σ_min to ~ε σ_max too)
                    worst = max(worst, abs(out[14] / expected - 1) / (1e-16 * expected + 1e-15))
                else:
                    assert out[14] > 1e10
    assert worst < 100


def test_near_singular_fingers_warn_as_before():
    """A rigid contact on a nearly stretched finger (cond(B) ~ 1e5–1e7): the warning, its number from LAPACK."""
    h = pg.Hand.load("jpl")
    q = {n: 1e-3 for n in h.actuated_joint_names}
    contacts = [pg.Contact(finger="f1", kind="point", normal=[0, 1, 0], force=[0, 0, 1.0])]
    (a, wa), (b, wb) = _built(False, h, q, None, contacts, np.eye(3)), _built(True, h, q, None, contacts, np.eye(3))
    assert wa == wb and any("near a singular configuration" in w for w in wb)


def test_matrix_grasps_match_the_numpy_path():
    """Example 3.2 (eq. 3.39's printed diagonal) and random matrix grasps of every kind, rigid and compliant, spatial
    and planar, with and without another K_θ: the kernel's first_order against the numpy path."""
    from bench_speed_inputs import example_32

    Js, As, kinds, Km = example_32()
    g = pg.Grasp.from_matrices(Js, As, kinds, Km)
    ref, out, nudged = _both(g, geometric=False)
    _assert_same(ref, out, nudged)
    assert out.K_b.round(9).diagonal().tolist() == [6.0, 2.0, 6.0, 0.0, 1.5, 0.5]
    rng = np.random.default_rng(4)
    for trial in range(40):
        planar = trial % 4 == 3
        d, kind_set = (3, pg.CONTACT_KINDS[:3]) if planar else (6, pg.CONTACT_KINDS)
        nc = int(rng.integers(1, 4))
        m_i = [int(rng.integers(3, 6)) for _ in range(nc)]
        J = [rng.normal(size=(d, k)) for k in m_i]
        A = [np.linalg.qr(rng.normal(size=(d, d)))[0] for _ in range(nc)]
        ks = [kind_set[int(rng.integers(len(kind_set)))] for _ in range(nc)]
        M = rng.normal(size=(sum(m_i),) * 2)
        K = M @ M.T + np.eye(sum(m_i))
        Cs = [np.diag(rng.uniform(1e-3, 1e-2, d)) for _ in range(nc)] if trial % 2 else None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", pg.GraspWarning)
            g = pg.Grasp.from_matrices(J, A, ks, K, structural_compliance=Cs)
            try:
                ref, out, nudged = _both(g, geometric=False)
            except pg.SingularConfigurationError:   # locked: both paths must refuse it
                with pytest.raises(pg.SingularConfigurationError):
                    pg.grasp_stiffness(g, geometric=False)
                continue
        _assert_same(ref, out, nudged)


@pytest.mark.parametrize("cond", [1.0, 1e3, 1e9, 1e11, 4e11, 6e11, 0.9e12, 1.1e12, 1e14, -1.0])
def test_certificate_decides_as_the_numpy_one(cond):
    """The kernel's positive-definiteness certificate against validation.certified_cholesky's (LAPACK): the same
    verdict away from its bound (cond ≈ 5e11), and never a certificate for a matrix the eigenvalue test refuses."""
    from pingrasp.validation import certified_cholesky, check_positive_definite

    rng = np.random.default_rng(7)
    for m in (1, 3, 8, 16):
        Q, _ = np.linalg.qr(rng.normal(size=(m, m)))
        ev = np.geomspace(1.0, 1.0 / cond, m) if cond > 0 else np.r_[np.ones(m - 1), -0.5]
        K = (Q * ev) @ Q.T
        K = 0.5 * (K + K.T)
        ours, (_, theirs) = kernel.kernel_certified(K), certified_cholesky(K)
        if ours:
            check_positive_definite(K, "K")              # raises if the certificate were wrong
        if m > 1 and not 3e11 < cond < 8e11:
            assert ours == theirs
    for bad in (np.full((3, 3), np.nan), np.triu(np.ones((3, 3))) + np.eye(3), np.zeros((2, 2)), np.eye(3) * 1e200,
                np.eye(3)[:, :2].copy(), np.ones(5)):
        assert kernel.kernel_certified(bad) is False


def test_ignored_graspwarnings_are_not_worded():
    """Under warnings.simplefilter("ignore", GraspWarning) the checks skip the wording (a planner's doubtful
    candidates cost no message formatting); with any other filter the warnings come as before, word for word."""
    from pingrasp.grasp_checks import graspwarnings_ignored

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g0 = allegro_grasp(0, kinds=("soft",) * 4, preload=1.0)   # unbalanced, three joints beyond their limits
    args = grasp_inputs(g0)
    _, words = _built(True, *args)
    assert len(words) == 4
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", pg.GraspWarning)
        assert graspwarnings_ignored()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("ignore", pg.GraspWarning)
            pg.Grasp(*args)
        assert caught == []
    for spec in (dict(action="ignore", message="joint"), dict(action="ignore", module="pingrasp"),
                 dict(action="error"), dict(action="default")):
        with warnings.catch_warnings():
            warnings.filterwarnings(category=pg.GraspWarning, **spec)
            assert not graspwarnings_ignored()
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.GraspWarning)
        with pytest.raises(pg.GraspWarning, match="do not balance"):
            pg.Grasp(*args)


def _outcome(flag, *args):
    """What a construction gives with the kernel on or off: the stacked contact arrays and the warnings, or the
    exception's type and words."""
    try:
        g, words = _built(flag, *args)
    except pg.PingraspError as exc:
        return type(exc).__name__, str(exc)
    cs = g.stacked_contacts
    return words, [np.asarray(a).round(12).tolist() for a in (cs.J_B, cs.forces, cs.C, g.contact_jacobians)]


def test_contact_inputs_of_every_form_match_the_numpy_path():
    """Normals, forces and compliances as plain arrays, lists, non-contiguous views, 2-D arrays, with NaN, beyond
    the magnitude bound, non-diagonal or negative compliances, forces on some contacts only, points and tangents:
    the same grasp, or the same error in the same words, with the kernel on and off."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g0 = allegro_grasp(1, kinds=("soft", "point", "soft", "frictionless"), preload=1.0, compliance="all")
    hand, q, X, contacts, K = grasp_inputs(g0)
    c0 = contacts[0]
    pad = np.diag([1e-4, 1e-4, 2e-4, 1e-2, 1e-2, 2e-2])
    wide = np.zeros((3, 2))
    wide[:, 0] = c0.normal
    variants = {
        "as given": {},
        "list normal": dict(normal=list(c0.normal)),
        "strided normal": dict(normal=wide[:, 0]),
        "no normal": dict(normal=None),
        "zero normal": dict(normal=np.zeros(3)),
        "NaN normal": dict(normal=np.array([np.nan, 0, 1.0])),
        "2-D force": dict(force=np.asarray(c0.force)[None]),
        "NaN force": dict(force=np.array([0, 0, np.nan, 0])),
        "huge force": dict(force=np.array([0, 0, 1e101, 0])),
        "no force here": dict(force=None),
        "list compliance": dict(structural_compliance=pad.tolist()),
        "negative compliance": dict(structural_compliance=-pad),
        "coupled compliance": dict(structural_compliance=pad + 1e-5 * (np.ones((6, 6)) - np.eye(6))),
        "a point": dict(point=g0.contacts[0].X_OP.translation),
        "a tangent": dict(tangent=g0.contacts[0].X_OP.rotation[:, 0]),
    }
    for name, change in variants.items():
        cts = [dataclasses.replace(c0, **change)] + contacts[1:]
        assert _outcome(False, hand, q, X, cts, K) == _outcome(True, hand, q, X, cts, K), name
    no_forces = [dataclasses.replace(c, force=None) for c in contacts]
    assert _outcome(False, hand, q, X, no_forces, K) == _outcome(True, hand, q, X, no_forces, K)


def test_default_normals_tie_break_as_the_numpy_path():
    """Frames whose +z axis has round-off-sized components that tie (π/2 rotations of a URDF): the default contact
    axes are the numpy path's bit for bit (found in review: the kernel's own T_j · placement rounded otherwise and
    picked another tangent, K_e off by more than its size)."""
    from pingrasp.grasp_lean import _contact_frames

    rng = np.random.default_rng(3)
    n = 200
    T_j = np.tile(np.eye(4), (n, 1, 1))
    T_f = np.tile(np.eye(4), (n, 1, 1))
    for i in range(n):
        a, b = rng.integers(0, 4, 2) * (np.pi / 2)
        Rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
        Rz = np.array([[np.cos(b), -np.sin(b), 0], [np.sin(b), np.cos(b), 0], [0, 0, 1]])
        T_f[i, :3, :3] = Rz @ Rx                      # entries like 6e-17 and 1e-33 where a 0 should be
        T_f[i, :3, 3] = rng.normal(size=3)
    R_B, p_B = np.eye(3), np.zeros(3)
    R_ref, x_ref, Ad_ref = _contact_frames(T_j, T_f, [None] * n, R_B, p_B)
    R_k, x_k, Ad_k = kernel.kernel_contact_frames(T_j, T_f, np.zeros((n, 3)), np.zeros(n, dtype=np.int64), R_B, p_B)
    assert np.array_equal(R_ref, R_k) and np.array_equal(x_ref, x_k)
    assert np.abs(Ad_ref - Ad_k).max() <= 1e-15 * max(np.abs(Ad_ref).max(), 1.0)


def test_index_arrays_that_alias_outputs_do_not_crash():
    """Index arrays sharing memory with an output (direct calls only: the library never does this): the indices are
    copied before they are checked, so the outputs' writes cannot turn them into out-of-range ones (found in
    review: out-of-bounds reads and writes)."""
    from pingrasp import kernel_c

    n, m, nd = 3, 3, 3
    out = np.zeros(nd * nd + 36 + 6 * m)
    scatter = out[nd * nd:nd * nd + n * n].view(np.int64)   # the K_b block of out
    scatter[:] = np.arange(n * n)
    assert kernel_c.first_order(np.eye(n) * 1e-3, np.eye(n, 6) * 1e5, None, np.eye(m), scatter, nd, out) == 0
    buf = np.zeros(2 * 6 * m)
    tv = buf[:m].view(np.int64)                               # J_out's first entries
    tv[:] = [0, 1, 2]
    kernel_c.joint_jacobians([np.ones((6, 1000))] * 2, None, np.ones((2, 6, 6)) * 1e300, tv, True, buf, None)
    out = np.zeros(15)
    gathers = out[:2].view(np.int64)                          # the resultant's entries
    gathers[:] = [0, 1]
    kernel_c.check_numbers(np.ones((1, 6)), np.eye(6)[None], np.zeros((1, 3)), np.zeros(3), np.ones(2), gathers,
                           np.array([[1, 2]]), np.zeros(1), np.zeros(1), np.ones(1), out)


def test_batch_stiffness_matches_the_numpy_path():
    """batch_stiffness through kernel_c.solve_batch against its numpy block elimination: 200 Allegro grasps (the
    fingertips pressing towards their centroid) with one K_θ and with one K_θ per grasp, first and second order, a
    buckling grasp (the dense route) and a locked one among them."""
    rng = np.random.default_rng(5)
    hand = pg.Hand.load("allegro_right_hand")
    fingers = ("index", "middle", "ring", "thumb")
    contacts = [pg.Contact(finger=f, kind="soft", mu=0.8,
                           structural_compliance=np.diag([2e-4] * 3 + [2e-2] * 3) if i % 2 == 0 else None)
                for i, f in enumerate(fingers)]
    N = 200
    Q = rng.uniform(0.25, 0.9, (N, 16))
    Q[:, hand.actuated_joint_names.index("joint_12.0")] = rng.uniform(1.0, 1.3, N)
    tips = np.array([[hand.kinematics(Q[k], second_order=False).data.oMf[hand.finger_frame_id(f)].translation
                      for f in fingers] for k in range(N)])
    center = tips.mean(axis=1)
    X = np.tile(np.eye(4), (N, 1, 1))
    X[:, :3, 3] = center
    normals = center[:, None] - tips
    F = np.zeros((N, 4, 4))
    F[:, :, 2] = rng.uniform(0.5, 1.5, (N, 4))
    F[0, :, 2] = 2000.0                                   # a large preload: K_θ + G indefinite (buckling)
    A = rng.normal(size=(N, 16, 16)) * 0.3
    Ks = A @ A.transpose(0, 2, 1) + np.eye(16)
    for K in (Ks[0], Ks):
        for geometric in (True, False):
            kw = dict(normals=normals, forces=F.reshape(N, 16), geometric=geometric)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", pg.GraspWarning)
                previous = kernel.set_kernel_enabled(False)
                try:
                    ref = pg.batch_stiffness(hand, Q, contacts, 0.05 * K, X, **kw)
                finally:
                    kernel.set_kernel_enabled(previous)
                out = pg.batch_stiffness(hand, Q, contacts, 0.05 * K, X, **kw)
            assert np.array_equal(ref.well_posed, out.well_posed) and np.array_equal(ref.singular, out.singular)
            assert (~out.singular).sum() > 150
            for f in ("K_b", "K_e", "joint_motion"):
                a, b = getattr(ref, f), getattr(out, f)
                assert np.array_equal(np.isnan(a), np.isnan(b)), f
                good = ~out.singular
                scale = np.abs(ref.K_e[good]).max(axis=(1, 2))[:, None, None]
                assert (np.abs(a[good] - b[good]) / scale).max() <= 1e-9, f
            if geometric:   # grasp 0 went the dense route (a saddle), the others the block elimination
                assert not out.well_posed[0] and not out.singular[0] and out.well_posed[1:].sum() > 150


def test_batch_condition_numbers_decide_as_lapack():
    """batch_checks.condition_numbers through the Jacobi filter: the same flags as LAPACK's singular values on
    matrices from well conditioned to singular (values within 2× of the bound are LAPACK's own)."""
    from pingrasp.batch_checks import _lapack_conditions
    from pingrasp.grasp_checks import CONDITION_WARN

    rng = np.random.default_rng(2)
    U = np.linalg.qr(rng.normal(size=(500, 4, 4)))[0]
    V = np.linalg.qr(rng.normal(size=(500, 4, 4)))[0]
    conds = 10.0 ** rng.uniform(0, 8, 500)
    conds[::50] = np.inf
    sv = np.stack([np.ones(500), conds ** -0.3, conds ** -0.7, 1.0 / conds], axis=1)
    B = (U * sv[:, None, :]) @ V.transpose(0, 2, 1)
    ours = kernel.kernel_condition_numbers(B)
    ref = _lapack_conditions(B)
    assert np.array_equal(ours > 0.5 * CONDITION_WARN, ref > 0.5 * CONDITION_WARN)
    fine = ref < 1e6
    assert np.abs(ours[fine] / ref[fine] - 1).max() < 1e-8


def test_pose_test_decides_as_the_python_one():
    """grasp_lean.pose_parts with the compiled rigid_pose test and with its Python-float test: the same SE(3), bit
    for bit, on rotations exact, near the re-orthonormalisation threshold, printed, improper, and on bad poses."""
    import pinocchio as pin

    from pingrasp import grasp_lean

    rng = np.random.default_rng(11)
    poses = []
    for k in range(600):
        X = np.eye(4)
        X[:3, :3] = pin.exp3(rng.normal(size=3))
        X[:3, 3] = rng.normal(size=3) * 10.0 ** rng.integers(-3, 4)
        X[:3, :3] += rng.normal(scale=[0, 1e-16, 3e-16, 6e-16, 1e-12][k % 5], size=(3, 3))
        poses.append(X)
    poses += [np.diag([1.0, 1.0, -1.0, 1.0]), np.full((4, 4), np.nan), np.eye(4) * 2, np.eye(4)]
    poses[-1][:3, 3] = 1e101
    for X in poses:
        outcome = []
        for flag in (False, True):
            previous = kernel.set_kernel_enabled(flag)
            try:
                M, R, t = grasp_lean.pose_parts(X.copy())
                outcome.append((M.homogeneous.tolist(), np.array(R).tolist(), np.array(t).tolist()))
            except pg.InvalidGraspError as exc:
                outcome.append(str(exc))
            finally:
                kernel.set_kernel_enabled(previous)
        assert outcome[0] == outcome[1]


def test_warnings_name_the_same_caller_on_both_paths():
    """Every construction warning is attributed to the same file and line with the kernel on and off (module
    filters and the once/default registry see the same caller; found in review: the balance warning moved)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g0 = allegro_grasp(0, kinds=("soft",) * 4, preload=1.0)
    args = grasp_inputs(g0)
    where = []
    for flag in (False, True):
        previous = kernel.set_kernel_enabled(flag)
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                pg.Grasp(*args)
        finally:
            kernel.set_kernel_enabled(previous)
        where.append([(w.filename, w.lineno, w.category) for w in caught])
    assert where[0] == where[1] and len(where[0]) == 4
    assert all(f.endswith("grasp.py") for f, _, _ in where[1])


def test_synthesis_reports_the_public_forward_map():
    """synthesize's K_e and relative residual at its result are what grasp_stiffness gives at that K_θ."""
    g = jpl_rivet_grasp(kind="point", preload=0.0, compliance=False)
    K_d = pg.grasp_stiffness(g, joint_stiffness=2.0 * np.array(g.joint_stiffness)).K_e
    r = pg.synthesize(g, K_d, coupling="full")
    K_e = pg.grasp_stiffness(g, joint_stiffness=r.K_theta).K_e
    assert np.array_equal(r.K_e, K_e)
    rel = np.linalg.norm(K_e - K_d) / np.linalg.norm(K_d)
    assert r.relative_residual == pytest.approx(rel, rel=1e-6, abs=1e-14)


@pytest.mark.parametrize("column_major", [True, False])
def test_joint_jacobians_both_hessian_layouts(column_major):
    """kernel_c.joint_jacobians against its numpy formulas in both of the binding's Hessian layouts (this
    Pinocchio has one of them; the other is tested here on synthetic arrays)."""
    from pingrasp import kernel_c

    rng = np.random.default_rng(9)
    n, nv, tv = 3, 7, np.array([0, 2, 3, 6])
    Jj = [rng.normal(size=(6, nv)) for _ in range(n)]
    H = [rng.normal(size=(6, nv, nv)) for _ in range(n)]
    Ad = rng.normal(size=(n, 6, 6))
    J, raw = np.empty((n, 6, tv.size)), np.empty((nv * nv, n, 6))
    kernel_c.joint_jacobians(Jj, H, Ad, tv, column_major, J, raw)
    assert np.allclose(J, Ad @ np.array(Jj)[:, :, tv], rtol=1e-14, atol=1e-14)
    for i in range(n):
        ref = H[i].reshape(nv * nv, 6) if column_major else H[i].reshape(6, nv * nv).T
        assert np.array_equal(raw[:, i, :], ref)


def test_check_numbers_against_numpy():
    """The construction checks' numbers from the kernel against numpy: the preload resultant, the summed force
    magnitudes, the lever, the joint-limit count (a grasp inside its limits and one outside)."""
    for g in (balanced_allegro_grasp(1), allegro_grasp(0, kinds=("soft",) * 4, preload=1.0)):
        cs, hand = g.stacked_contacts, g.hand
        p_B = g.object_pose.translation
        limits = hand_tables(hand).actuated_limits
        rigid = tuple(i for i, r in enumerate(cs.rigid) if r)
        res, sums, lever, outside, conds = kernel.kernel_check_numbers(cs, p_B, g.contact_jacobians, g._layout, rigid,
                                                                       g.q, limits)
        assert np.allclose(res, cs.wrenches.reshape(-1) @ cs.J_B.reshape(-1, 6), rtol=1e-13, atol=1e-13)
        assert np.allclose(sums, np.abs(cs.wrenches).sum(axis=0), rtol=1e-15, atol=0)
        assert lever == pytest.approx(np.linalg.norm(cs.points - p_B, axis=1).max(), rel=1e-15)
        assert outside == int(((g.q < limits[0]) | (g.q > limits[1])).sum())
        assert np.allclose(conds, g.contact_condition_numbers(list(rigid)), rtol=1e-8)
