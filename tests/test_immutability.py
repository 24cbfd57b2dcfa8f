"""Read-only hands, grasps and results (issue 8): no hidden state, thread-safe use, no stale caches."""

import json
import threading

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.kernel import set_kernel_enabled
from grasps import allegro_grasp, five_bar_grasp, hand, jpl_rivet_grasp


def test_hand_cannot_be_modified():
    h = hand("five_bar")
    for attr, value in (("name", "x"), ("planar", False), ("loops", ()), ("new_attribute", 1)):
        with pytest.raises(AttributeError, match="immutable"):
            setattr(h, attr, value)
    with pytest.raises(TypeError):
        h.fingers["extra"] = "tip"
    assert not h.reference_values.flags.writeable and not h.actuated_v.flags.writeable


def test_hand_configuration_does_not_depend_on_earlier_calls():
    """The loop solver starts from the reference every time (no hidden seed): same input, same output."""
    h = hand("five_bar")
    q = {"left_theta1": np.radians(100.0), "left_theta2": np.radians(30.0)}
    first = h.configuration(q)
    for t1, t2 in np.radians([[60.0, 100.0], [110.0, 40.0], [80.0, 10.0]]):
        h.configuration({"left_theta1": t1, "left_theta2": t2})
    with pytest.raises(pg.SingularConfigurationError):   # outside the workspace: no trace left either
        h.configuration({"left_theta1": np.radians(40.0), "left_theta2": np.radians(120.0)})
    assert np.array_equal(h.configuration(q), first)


def test_one_hand_from_four_threads_gives_the_serial_results():
    h = hand("five_bar")
    rng = np.random.default_rng(5)
    thetas = np.radians(np.column_stack([rng.uniform(65, 90, 60), rng.uniform(0, 110, 60)]))
    qs = [{"left_theta1": a, "left_theta2": b, "right_theta1": a, "right_theta2": b} for a, b in thetas]
    serial = [h.fingertip_jacobian_derivative(q, "left") for q in qs]
    results = [[None] * len(qs) for _ in range(4)]
    errors = []

    def work(k):
        try:
            order = np.random.default_rng(k).permutation(len(qs))
            for i in order:
                results[k][i] = h.fingertip_jacobian_derivative(qs[i], "left")
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for k in range(4):
        for i in range(len(qs)):
            assert np.array_equal(results[k][i], serial[i]), (k, i)
    assert np.array_equal(h.fingertip_jacobian_derivative(qs[0], "left"), serial[0])  # and stays right


def test_grasp_is_read_only_and_copies_do_not_go_stale():
    """The stale-cache bug: after grasp_stiffness(g), assigning g.joint_stiffness = 2K kept the old C_θ."""
    g = jpl_rivet_grasp(kind="soft", preload=1.0)
    s1 = pg.grasp_stiffness(g)
    K = np.asarray(g.joint_stiffness)
    with pytest.raises(AttributeError, match="read-only"):
        g.joint_stiffness = 2 * K
    with pytest.raises(ValueError):
        g.joint_stiffness[0, 0] = 1.0
    g2 = g.with_joint_stiffness(2 * K)
    s2 = pg.grasp_stiffness(g2)
    fresh = pg.grasp_stiffness(pg.Grasp(g.hand, g.joint_values, g.object_pose, [c.contact for c in g.contacts], 2 * K))
    assert np.allclose(s2.K_e, fresh.K_e, rtol=1e-12, atol=1e-9) and np.allclose(s2.K_b, fresh.K_b, rtol=1e-12)
    assert not np.allclose(s2.K_e, s1.K_e)
    assert np.array_equal(pg.grasp_stiffness(g).K_e, s1.K_e)   # the original is unchanged


def test_matrix_grasp_is_a_grasp_and_wrong_inputs_fail_the_same_way():
    g = pg.Grasp.from_matrices([np.eye(3)], [np.eye(3)], ["point"], np.eye(3))
    assert isinstance(g, pg.Grasp) and g.hand is None
    for fn in (pg.grasp_stiffness, lambda x: pg.stiffness_variation(x, [0.0]), lambda x: pg.synthesize(x, np.eye(6)),
               lambda x: pg.nominal_configuration(x), lambda x: pg.batch_grasp_stiffness(x, np.eye(3)[None])):
        with pytest.raises(pg.InvalidGraspError, match="needs a pingrasp.Grasp"):
            fn("not a grasp")
    with pytest.raises(pg.InvalidGraspError, match="grasp on a hand"):
        pg.nominal_configuration(g)


def test_results_are_read_only_comparable_and_serialisable():
    g = allegro_grasp(0, kinds=("soft",) * 4, preload=1.0)
    s, s_again = pg.grasp_stiffness(g), pg.grasp_stiffness(g)
    assert isinstance(s, pg.Result) and s == s_again and not (s != s_again)
    assert s != pg.grasp_stiffness(g.with_joint_stiffness(2 * np.asarray(g.joint_stiffness)))
    assert (s == "something else") is False
    with pytest.raises(ValueError):
        s.K_e[0, 0] = 0.0
    with pytest.raises(TypeError):
        hash(s)
    json.dumps(s.as_dict())
    a = pg.analyze(s.K_e)
    assert a == pg.analyze(s.K_e) and json.dumps(a.as_dict())
    v = pg.stiffness_variation(five_bar_grasp(), [1e-3, 0.0, 0.0, 0.0])
    assert "B_blocks" not in v.as_dict() and v == v


def test_types_returned_by_public_functions_are_exported():
    g = five_bar_grasp()
    returned = [pg.grasp_stiffness(g), pg.analyze(pg.grasp_stiffness(g).K_e), pg.stiffness_variation(g, [1e-3, 0.0, 0.0, 0.0]),
                pg.nominal_configuration(g, method="constant_jacobian"), g, g.hand, g.contacts[0],
                pg.stiffness_map(g.hand, "left", np.radians([[57.0, 0.0]]), [1.43, 1.51]),
                pg.stiffness_terms(g), g.kinematics()]
    for obj in returned:
        assert getattr(pg, type(obj).__name__, None) is type(obj), type(obj).__name__


def _writeable_arrays(obj, seen=None, path="g"):
    """Paths of the writeable ndarrays reachable from obj's __dict__/__slots__, tuples, lists and dicts."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return []
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return [path] if obj.flags.writeable else []
    items = []
    if isinstance(obj, dict):
        items = list(obj.items())
    elif isinstance(obj, (tuple, list)):
        items = list(enumerate(obj))
    elif type(obj).__module__.startswith("pingrasp"):
        items = list(getattr(obj, "__dict__", {}).items())
        items += [(s, getattr(obj, s)) for s in getattr(type(obj), "__slots__", ()) if hasattr(obj, s)]
    return [p for k, v in items for p in _writeable_arrays(v, seen, f"{path}.{k}")]


def test_unpickled_and_deep_copied_grasps_and_results_stay_read_only():
    """Pickle restores __dict__ with fresh writeable arrays: a copy whose K_θ could be written would go stale
    against its cached Cholesky factor (found in review: grasp_stiffness kept the old K_b). Every array reached
    from a matrix grasp (quick and general construction, its contact matrices built) and from its result is
    read-only again after pickle.loads and copy.deepcopy, and the copies give the same stiffness."""
    import copy
    import pickle
    J = [[[0, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 1, 1], [-1, 0, 0]],
         [[0, 1, -1], [1, 0, 0], [0, -1, 0], [0, 0, 0], [0, -1, 1], [-1, 0, 0]]]
    A = [np.eye(6).tolist(), np.diag([1, 1, -1, 1, 1, -1.]).tolist()]
    args = dict(J_theta=J, J_B=A, kinds=["soft", "point"], joint_stiffness=np.diag([3, 2, 1, 3, 2, 1.]).tolist(),
                structural_compliance=[(1e-3 * np.eye(6)).tolist(), None], forces=[[0.01, 0, 1, 0], [0, 0, 1]])
    as_arrays = {k: ([None if x is None else np.array(x, float) for x in v] if isinstance(v, list) and k != "kinds"
                     and k != "joint_stiffness" else v) for k, v in args.items()}
    as_arrays["joint_stiffness"] = np.array(args["joint_stiffness"])
    paths = []
    for build in (lambda: pg.Grasp.from_matrices(**as_arrays),       # plain float arrays: the quick path
                  lambda: pg.Grasp.from_matrices(**args)):           # nested lists: the general path
        g = build()
        quick_path = "matrix_terms" in g.__dict__
        K = pg.grasp_stiffness(g, geometric=False)
        g.contact_matrices, g.stacked_contacts                     # built lazily on the quick path
        copies = ((pickle.loads(pickle.dumps(g)), pickle.loads(pickle.dumps(K))), (copy.deepcopy(g), copy.deepcopy(K)))
        for h, r in copies:
            assert _writeable_arrays(h) == [] and _writeable_arrays(r, path="r") == []
            assert pg.grasp_stiffness(h, geometric=False) == K and r == K
            with pytest.raises(ValueError, match="read-only"):
                h.joint_stiffness[0, 0] = 1.0
        paths.append(quick_path)
    assert paths == [True, False]


def test_cached_factor_and_pose_cannot_be_edited_behind_the_grasp():
    """Found in review: K_θ's cached Cholesky factor was handed out writeable (L *= 2 changed every later K_b),
    K_θ itself could be un-frozen (setflags(write=True)) and edited while its factor stayed, and object_pose was
    the grasp's own mutable pin.SE3 (editing it before the contact frames were first read moved them)."""
    previous = set_kernel_enabled(False)   # the factor is kept on the numpy path (the kernel factors K_θ itself)
    try:
        g = allegro_grasp(0, kinds=("soft",) * 4, preload=1.0)
    finally:
        set_kernel_enabled(previous)
    K_b = pg.grasp_stiffness(g).K_b
    L = g.joint_factor(g.joint_stiffness)
    assert L is not None and not L.flags.writeable
    for a in (L, g.joint_stiffness, g.with_joint_stiffness(2 * g.joint_stiffness).joint_stiffness):
        with pytest.raises(ValueError):
            a.setflags(write=True)
    fresh = allegro_grasp(0, kinds=("soft",) * 4, preload=1.0)
    pose = fresh.object_pose
    pose.translation = pose.translation + 1.0                  # the caller's copy only
    assert np.array_equal(fresh.object_pose.translation, g.object_pose.translation)
    assert np.array_equal(fresh.contacts[0].X_BP.homogeneous, g.contacts[0].X_BP.homogeneous)
    assert np.array_equal(pg.grasp_stiffness(g).K_b, K_b)


def test_urdf_hands_and_grasps_pickle_for_multiprocessing():
    """A Hand pickles as its constructor's arguments (the Pinocchio model pickles; mappingproxies and caches are
    rebuilt), so URDF grasps can go to worker processes: the copy gives the same stiffness bit for bit, for a
    hand with a closed loop (five-bar), the JPL hand and the Allegro; and a mimic hand's coupling survives."""
    import copy
    import pickle
    for g in (allegro_grasp(0, kinds=("soft",) * 4, preload=1.0), five_bar_grasp(), jpl_rivet_grasp()):
        for h in (pickle.loads(pickle.dumps(g)), copy.deepcopy(g)):
            assert h.hand is not g.hand and h.hand.name == g.hand.name
            assert pg.grasp_stiffness(h) == pg.grasp_stiffness(g)
            assert len(h.hand.loops) == len(g.hand.loops)
    m = pg.Hand.load("baxter_left_gripper")                         # a mimic joint (the second finger)
    n = pickle.loads(pickle.dumps(m))
    assert m.follower_joint_names and n.follower_joint_names == m.follower_joint_names
    assert np.array_equal(n.actuation_matrix, m.actuation_matrix)
