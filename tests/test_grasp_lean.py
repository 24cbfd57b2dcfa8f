"""The lean construction path of a grasp (pingrasp.grasp_lean, issue 11) against the general path it short-cuts, and
the safety of what it keeps: no value of a contact's (mutable) arrays is cached, layouts are per contact structure,
the Cholesky factor of K_θ belongs to its array."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import lapack

import pingrasp as pg
from pingrasp.kernel import set_kernel_enabled
import pingrasp.grasp as grasp_module
import pingrasp.grasp_lean as grasp_lean
from pingrasp.errors import InvalidGraspError
from pingrasp.grasp_lean import contact_axes_list, resolve_common
from pingrasp.hand_tables import hand_tables
from pingrasp.validation import check_positive_definite, positive_definite_factor

from grasps import allegro_grasp, grasp_inputs, jpl_rivet_grasp

warnings.filterwarnings("ignore", category=pg.GraspWarning)


def _general(monkeypatch, *args):
    """The same grasp built by the general path only (resolve_common disabled)."""
    with monkeypatch.context() as m:
        m.setattr(grasp_module, "resolve_common", lambda *a: None)
        return pg.Grasp(*args)


def _close(a, b, rtol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    assert np.abs(a - b).max() <= rtol * max(np.abs(b).max(), 1.0)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("kinds", [("soft",) * 4, ("soft", "point", "frictionless", "complete")])
def test_lean_path_matches_the_general_path(monkeypatch, seed, kinds):
    g = allegro_grasp(seed, kinds=kinds, preload=1.0)
    args = grasp_inputs(g)
    lean, general = pg.Grasp(*args), _general(monkeypatch, *args)
    lay = hand_tables(args[0]).contact_layout(args[3], False)
    with args[0].scratch_data() as data:
        pg.kinematics.Kinematics(args[0], lean.q, data=data)
        assert resolve_common(lay, data.oMi, grasp_lean.pose_parts(args[2]), args[3]) is not None   # taken
    a, b = lean.stacked_contacts, general.stacked_contacts
    for name in ("J_B", "joint_adjoints", "forces", "wrenches", "structural_compliances", "C", "points", "frames"):
        _close(getattr(a, name), getattr(b, name))
    assert a.rigid == b.rigid and a.chains == b.chains and a.joint_ids == b.joint_ids
    _close(lean.contact_jacobians, general.contact_jacobians)
    _close(lean.contact_jacobian_derivatives, general.contact_jacobian_derivatives)
    ra, rb = pg.grasp_stiffness(lean), pg.grasp_stiffness(general)
    for name in ("K_p", "K_b", "K_e", "joint_motion"):
        _close(getattr(ra, name), getattr(rb, name), 1e-10)
    assert lean.jacobian_condition.keys() == general.jacobian_condition.keys()
    _close(list(lean.jacobian_condition.values()), list(general.jacobian_condition.values()), 1e-9)


def test_default_normals_and_unusual_inputs_fall_back_or_match(monkeypatch):
    g = allegro_grasp(1, kinds=("soft",) * 4)
    hand, q, X, contacts, K = grasp_inputs(g)
    variants = [
        [pg.Contact(finger=c.finger, kind=c.kind, force=c.force) for c in contacts],   # normals: the frames' +z
        [pg.Contact(finger=c.finger, kind=c.kind, normal=list(c.normal), force=list(c.force)) for c in contacts],
        [pg.Contact(finger=c.finger, kind=c.kind, normal=c.normal, tangent=[1.0, 0.0, 0.0], force=c.force)
         for c in contacts],
        [pg.Contact(finger=c.finger, kind=c.kind, normal=c.normal, force=c.force,
                    structural_compliance=np.full((6, 6), 1e-4) + np.eye(6) * 1e-3) for c in contacts],
        [pg.Contact(finger=c.finger, kind=c.kind, normal=c.normal.astype(np.float32), force=c.force) for c in contacts],
    ]
    for cts in variants:
        ga, gb = pg.Grasp(hand, q, X, cts, K), _general(monkeypatch, hand, q, X, cts, K)
        _close(ga.stacked_contacts.J_B, gb.stacked_contacts.J_B)
        try:
            rb = pg.grasp_stiffness(gb)
        except pg.errors.SingularConfigurationError as exc:   # the frames' +z normals lock these fingers
            with pytest.raises(pg.errors.SingularConfigurationError, match=str(exc)[:40]):
                pg.grasp_stiffness(ga)
            continue
        _close(pg.grasp_stiffness(ga).K_e, rb.K_e, 1e-10)


def test_mutating_inputs_after_construction_changes_nothing_built():
    g = allegro_grasp(2, kinds=("soft",) * 4)
    hand, q, X, contacts, K = grasp_inputs(g)
    normal, force = contacts[0].normal.copy(), contacts[0].force.copy()
    C = np.diag(np.r_[np.full(3, 1e-3), np.full(3, 1e-2)])
    cts = [pg.Contact(finger=contacts[0].finger, kind="soft", normal=normal, force=force, structural_compliance=C)]
    cts += contacts[1:]
    g1 = pg.Grasp(hand, q, X, cts, K)
    K1 = pg.grasp_stiffness(g1).K_e.copy()
    frames1 = g1.stacked_contacts.J_B.copy()
    normal[:] = [0.0, 0.0, 1.0]       # the user edits the arrays in place
    force *= 2.0
    C *= 10.0
    q[0] += 0.1
    X[:3, 3] += 0.01
    K *= 2.0
    g2 = pg.Grasp(hand, q, X, cts, K)
    fresh = [pg.Contact(finger=contacts[0].finger, kind="soft", normal=normal.copy(), force=force.copy(),
                        structural_compliance=C.copy())] + contacts[1:]
    g3 = pg.Grasp(hand, q.copy(), X.copy(), fresh, K.copy())
    np.testing.assert_array_equal(pg.grasp_stiffness(g1).K_e, K1)         # the first grasp kept its inputs
    np.testing.assert_array_equal(g1.stacked_contacts.J_B, frames1)
    np.testing.assert_array_equal(pg.grasp_stiffness(g2).K_e, pg.grasp_stiffness(g3).K_e)   # the second saw the edits
    assert not np.allclose(pg.grasp_stiffness(g2).K_e, K1)


def test_layouts_are_per_contact_structure():
    g = allegro_grasp(3, kinds=("soft",) * 4)
    hand, q, X, contacts, K = grasp_inputs(g)
    tables = hand_tables(hand)
    other = [pg.Contact(finger=c.finger, kind=k, normal=c.normal) for c, k in
             zip(contacts, ("point", "soft", "soft", "soft"))]
    same = [pg.Contact(finger=c.finger, kind=c.kind, normal=-c.normal) for c in contacts]
    assert tables.contact_layout(contacts, False) is tables.contact_layout(same, False)
    lay = tables.contact_layout(other, False)
    assert lay is not tables.contact_layout(contacts, False) and lay.kinds.n == 15
    g_other = pg.Grasp(hand, q, X, other, K)
    assert g_other.transmitted_jacobian.shape == (15, 16)
    assert pg.Grasp(hand, q, X, contacts, K).transmitted_jacobian.shape == (16, 16)


def test_joint_factor_belongs_to_its_stiffness_array():
    previous = set_kernel_enabled(False)   # the factor is kept on the numpy path (the kernel factors K_θ itself)
    try:
        g = jpl_rivet_grasp()
        K2 = 2.0 * np.array(g.joint_stiffness)
        g2 = g.with_joint_stiffness(K2)
    finally:
        set_kernel_enabled(previous)
    L = lapack.dpotrf(K2, lower=1, clean=1)[0]
    np.testing.assert_array_equal(g2.joint_factor(g2.joint_stiffness), L)
    assert g2.joint_factor(g.joint_stiffness) is None and g.joint_factor(g2.joint_stiffness) is None
    _close(pg.grasp_stiffness(g2).K_b, pg.grasp_stiffness(g, joint_stiffness=K2).K_b)


@pytest.mark.parametrize("cond", [1.0, 1e3, 1e9, 1e11, 0.9e12, 1.1e12, 1e14, -1.0])
def test_positive_definite_factor_decides_as_the_eigenvalue_test(cond):
    rng = np.random.default_rng(int(abs(np.log10(abs(cond)))) if cond > 0 else 99)
    Q, _ = np.linalg.qr(rng.normal(size=(8, 8)))
    ev = np.geomspace(1.0, 1.0 / cond, 8) if cond > 0 else np.r_[np.ones(7), -0.5]
    K = (Q * ev) @ Q.T
    K = 0.5 * (K + K.T)
    try:
        expected = check_positive_definite(K, "K")
    except InvalidGraspError as exc:
        with pytest.raises(InvalidGraspError, match=str(exc).split(";")[0]):
            positive_definite_factor(K, "K")
        return
    arr, L = positive_definite_factor(K, "K")
    np.testing.assert_array_equal(arr, expected)
    if L is not None:
        np.testing.assert_array_equal(L, lapack.dpotrf(K, lower=1, clean=1)[0])


def test_pose_fast_path_matches_the_general_path():
    rng = np.random.default_rng(5)
    for k in range(300):
        X = np.eye(4)
        X[:3, :3] = pin.exp3(rng.normal(size=3))
        X[:3, 3] = rng.normal(size=3)
        if k % 3 == 1:
            X[:3, :3] += rng.normal(scale=3e-16, size=(3, 3))   # near the re-orthonormalisation threshold
        elif k % 3 == 2:
            X[:3, :3] = np.round(X[:3, :3], 9)                    # printed: re-orthonormalised
        M, R, t = grasp_lean.pose_parts(X)
        ref = grasp_lean._as_se3(X.copy(), "object_pose")
        np.testing.assert_array_equal(M.homogeneous, ref.homogeneous)
        np.testing.assert_array_equal(R, ref.rotation)
        np.testing.assert_array_equal(t, ref.translation)
    for bad in (np.diag([1.0, 1.0, -1.0, 1.0]), np.full((4, 4), np.nan), np.eye(4) * 2):
        with pytest.raises(InvalidGraspError, match="object_pose"):
            grasp_lean.as_se3(bad)


def test_contact_axes_list_matches_contact_frames():
    from pingrasp.grasp_contacts import contact_frames

    rng = np.random.default_rng(7)
    N = rng.normal(size=(500, 3))
    N[::7, 0] = 0.0
    N[::5, 2] = 0.0
    np.testing.assert_allclose(np.array(contact_axes_list(N.tolist())), contact_frames(N, [None] * len(N)),
                               rtol=0, atol=1e-15)
    for bad in ([0.0, 0.0, 0.0], [np.nan, 0.0, 1.0], [1e101, 0.0, 1.0]):
        assert contact_axes_list([bad]) is None


@pytest.mark.parametrize("seed", range(3))
def test_joint_hessians_contract_and_gather_as_pinocchio_frames(seed):
    """The factored Hessians (kinematics.JointHessians) against the frames' own Pinocchio Hessians
    (Kinematics.contact_jacobians, one frame at a time): dJ and ⟨w, dJ⟩."""
    g = allegro_grasp(seed, kinds=("soft", "point", "soft", "complete"))
    assert "contact_jacobian_derivatives" not in g.__dict__          # factored: made on first use
    J_ref, dJ_ref = g.contact_jacobians_at(g.q)
    _close(g.contact_jacobians, J_ref)
    _close(g.contact_jacobian_derivatives, dJ_ref)
    w = g.contact_matrices.wrenches
    expected = np.einsum("ia,iajk->jk", w, dJ_ref)
    got = g._joint_hessians.contract(np.matmul(w[:, None, :], g.stacked_contacts.joint_adjoints)[:, 0])
    _close(got, expected)


@pytest.mark.parametrize("bad", [
    {"normal": np.array([np.nan, 0.0, 1.0])}, {"normal": np.zeros(3)}, {"normal": np.array([1e101, 0.0, 1.0])},
    {"force": np.array([0.0, 0.0, np.inf, 0.0])}, {"force": np.zeros(3)}, {"force": np.array([0.0, 0.0, 1e101, 0.0])},
    {"structural_compliance": np.full((6, 6), np.nan)}, {"structural_compliance": np.diag([np.inf] + [1e-3] * 5)},
    {"structural_compliance": np.diag([-1e-3] + [1e-3] * 5)},
    {"structural_compliance": np.diag([1e-3] * 6) + np.triu(np.full((6, 6), 1e-4), 1)},
    {"structural_compliance": np.diag([1e101] + [1e-3] * 5)}])
def test_bad_contact_inputs_fail_as_on_the_general_path(monkeypatch, bad):
    g = allegro_grasp(0, kinds=("soft",) * 4)
    hand, q, X, contacts, K = grasp_inputs(g)
    c = contacts[1]
    fields = {"finger": c.finger, "kind": c.kind, "normal": c.normal, "force": c.force, **bad}
    cts = [contacts[0], pg.Contact(**fields)] + contacts[2:]
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)   # no numpy warning on the way to the error
        with pytest.raises(InvalidGraspError) as general:
            _general(monkeypatch, hand, q, X, cts, K)
        with pytest.raises(InvalidGraspError) as lean:
            pg.Grasp(hand, q, X, cts, K)
    assert str(lean.value) == str(general.value)


def test_a_tiny_joint_stiffness_decides_without_numpy_warnings():
    """K_θ = 1e-308 I: ‖L⁻¹‖_F² overflowed in the factor's bound (a numpy RuntimeWarning escaped; found in
    review); the bound is now formed from scaled BLAS norms, and the decision is the eigenvalue test's."""
    from pingrasp.validation import check_positive_definite, positive_definite_factor
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        for s in (1e-300, 1e-308):
            K, L = positive_definite_factor(s * np.eye(16), "K")
            assert np.array_equal(K, check_positive_definite(s * np.eye(16), "K")) and L is not None


def test_a_degenerate_normal_error_names_the_contact():
    g = allegro_grasp(0, kinds=("soft",) * 4, preload=1.0)
    cs = [s.contact for s in g.contacts]
    cs[2] = pg.Contact(finger=cs[2].finger, kind="soft", mu=0.8, normal=np.array([1e-14, 0, 0.0]))
    q = g.hand.values_from_configuration(g.q)[g.hand.actuated_v]
    with pytest.raises(pg.InvalidGraspError, match=r"non-zero finite vector \(contact 2, counted from 0\)"):
        pg.Grasp(g.hand, q, g.object_pose.homogeneous, cs, g.joint_stiffness)
