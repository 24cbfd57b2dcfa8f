"""Grasp files (pingrasp.io, SPEC §5): the examples load, equal the Python API, and every bad field is named."""

from __future__ import annotations

import copy
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

import pingrasp as pg
from grasps import jpl_rivet_grasp
from pingrasp.io import Target, grasp_from_dict, load_grasp, parse_target, read_grasp_file

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
EXAMPLE_FILES = sorted(EXAMPLES.glob("*.yaml"))


def _data(name):
    return yaml.safe_load((EXAMPLES / name).read_text())


def _write(tmp_path, data, name="g.yaml"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def _K_e(g):
    return pg.grasp_stiffness(g).K_e


def _close(A, B, rtol=1e-10):
    A, B = np.asarray(A), np.asarray(B)
    assert np.abs(A - B).max() <= rtol * max(np.abs(B).max(), 1e-300), (A, B)


# ----------------------------------------------------------------------------------------- examples

def test_examples_present():
    assert {p.name for p in EXAMPLE_FILES} >= {"jpl_rivet.yaml", "allegro_four_finger.yaml", "five_bar.yaml"}


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.name)
def test_every_example_loads_and_is_stable(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error", pg.GraspWarning)   # the examples are physically sound
        gf = read_grasp_file(path)
        s = pg.grasp_stiffness(gf.grasp)
    assert isinstance(gf.grasp, pg.Grasp)
    assert s.well_posed
    a = pg.analyze(s.K_e)
    assert a.is_stable and a.force_closure
    assert gf.characteristic_length is not None and gf.characteristic_length > 0
    assert isinstance(load_grasp(path), pg.Grasp)


def test_bundled_demo_copy_matches_example():
    assert (ROOT / "pingrasp" / "data" / "jpl_rivet.yaml").read_text() == (EXAMPLES / "jpl_rivet.yaml").read_text()


def test_jpl_rivet_equals_python_api():
    gf = read_grasp_file(EXAMPLES / "jpl_rivet.yaml")
    ref = jpl_rivet_grasp(kind="complete", preload=1.0)
    assert gf.grasp.joint_names == ref.joint_names
    _close(gf.grasp.joint_stiffness, ref.joint_stiffness)
    for a, b in zip(gf.grasp.contacts, ref.contacts):
        _close(a.structural_compliance, b.structural_compliance, 1e-12)
        _close(a.X_BP.homogeneous, b.X_BP.homogeneous, 1e-12)
    _close(_K_e(gf.grasp), _K_e(ref), 1e-10)
    t = gf.target
    assert t.scaled and t.coupling == "full" and gf.characteristic_length == 0.1
    # the target is the K_e of this grasp with the K_θ documented in the file (Example 3.4 style)
    K_theta = 3 * np.array([[10, 0, 0, -4, 0, 0], [0, 5.65, 0, 0, -3, 0], [0, 0, 3.66, 0, 0, -2.0],
                            [-4, 0, 0, 10, 0, 0], [0, -3, 0, 0, 5.65, 0], [0, 0, -2, 0, 0, 3.66]])
    _close(t.K_desired, pg.grasp_stiffness(ref, joint_stiffness=K_theta).K_e, 1e-9)
    _close(pg.scaled(t.K_desired, 0.1), t.K_e)


def test_five_bar_equals_python_api():
    h = pg.Hand.load("five_bar")
    q = {"left_theta1": math.pi / 2, "left_theta2": math.pi / 4, "right_theta1": math.pi / 2,
         "right_theta2": math.pi / 4}
    X = np.eye(4)
    X[:2, 3] = [0.2319, 0.1316]
    C = np.diag([2e-4, 1e-4, 1e-2])
    contacts = [pg.Contact(finger="left", kind="point", normal=[1, 0], force=[0, 1.0], mu=0.5, structural_compliance=C),
                pg.Contact(finger="right", kind="point", normal=[-1, 0], force=[0, 1.0], mu=0.5,
                           structural_compliance=C)]
    ref = pg.Grasp(h, q, X, contacts, np.diag([1.43, 1.51, 1.43, 1.51]))
    g = load_grasp(EXAMPLES / "five_bar.yaml")
    assert g.planar and g.joint_names == ref.joint_names
    _close(_K_e(g), _K_e(ref))


def test_allegro_equals_python_api():
    d = _data("allegro_four_finger.yaml")
    h = pg.Hand.load("allegro_right_hand")
    contacts = [pg.Contact(finger=c["finger"], kind="soft", normal=c["normal"], force=c["force"], mu=c["mu"],
                           m_max=c["m_max"], structural_compliance=np.diag(c["structural_compliance"]["diag"]))
                for c in d["contacts"]]
    X = np.eye(4)
    X[:3, 3] = d["object"]["position"]
    K = np.diag([d["joint_stiffness"]["by_joint"][j] for j in h.actuated_joint_names])
    ref = pg.Grasp(h, d["q"], X, contacts, K)
    g = load_grasp(EXAMPLES / "allegro_four_finger.yaml")
    assert g.joint_names == ref.joint_names
    _close(_K_e(g), _K_e(ref))
    assert np.linalg.norm(g.resultant[:3]) < 0.1          # nearly balanced preload


def test_json_file_is_accepted(tmp_path):
    path = tmp_path / "g.json"
    path.write_text(json.dumps(_data("jpl_rivet.yaml")))
    _close(_K_e(load_grasp(path)), _K_e(load_grasp(EXAMPLES / "jpl_rivet.yaml")), 1e-14)


def test_grasp_from_dict():
    g = grasp_from_dict(_data("five_bar.yaml"))
    _close(_K_e(g), _K_e(load_grasp(EXAMPLES / "five_bar.yaml")), 1e-14)


# ----------------------------------------------------------------------------------------- formats

def _jpl_min(**extra):
    d = {"hand": "jpl", "object": {"position": [0, 0, 0.07]},
         "contacts": [{"finger": "f1", "kind": "point", "point": [0, -0.015, 0.1], "normal": [0, 1, 0],
                       "tangent": [0, 0, 1], "force": [0, 0, 1.0]},
                      {"finger": "thumb", "kind": "point", "point": [0, 0.015, 0.1], "normal": [0, -1, 0],
                       "tangent": [0, 0, 1], "force": [0, 0, 1.0]}],
         "joint_stiffness": {"diag": [10, 5.65, 3.66, 10, 5.65, 3.66]}}
    d.update(extra)
    return d


def test_hand_from_urdf_path_relative_to_file(tmp_path):
    sub = tmp_path / "grasps"
    sub.mkdir()
    urdf = ROOT / "urdf" / "jpl.urdf"
    rel = Path("..") / "hand.urdf"
    (tmp_path / "hand.urdf").write_text(urdf.read_text())
    d = _jpl_min(hand={"urdf": str(rel), "fingertips": {"f1": "f1_tip", "thumb": "thumb_tip"},
                       "package_dirs": ["."]})
    g = load_grasp(_write(sub, d))
    assert g.hand.finger_names == ["f1", "thumb"]
    _close(_K_e(g), _K_e(grasp_from_dict(_jpl_min())))


def test_object_matrix_and_rpy():
    rpy = [0.1, -0.2, 0.3]
    R = pin.rpy.rpyToMatrix(*rpy)
    Rz, Ry, Rx = (pin.utils.rotate(a, t) for a, t in (("z", rpy[2]), ("y", rpy[1]), ("x", rpy[0])))
    _close(R, Rz @ Ry @ Rx, 1e-14)
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R, [0, 0, 0.07]
    g1 = grasp_from_dict(_jpl_min(object={"position": [0, 0, 0.07], "rpy": rpy}))
    g2 = grasp_from_dict(_jpl_min(object={"matrix": X.tolist()}))
    _close(g1.object_pose.homogeneous, X, 1e-14)
    _close(_K_e(g1), _K_e(g2), 1e-12)


def test_joint_stiffness_forms():
    K = np.diag([10, 5.65, 3.66, 10, 5.65, 3.66])
    names = ["f1_j1", "f1_j2", "f1_j3", "thumb_j1", "thumb_j2", "thumb_j3"]
    a = grasp_from_dict(_jpl_min())
    b = grasp_from_dict(_jpl_min(joint_stiffness={"matrix": K.tolist()}))
    c = grasp_from_dict(_jpl_min(joint_stiffness={"by_joint": dict(zip(reversed(names), reversed(K.diagonal())))}))
    for g in (a, b, c):
        _close(g.joint_stiffness, K, 0)


def test_numbers_written_like_1e_4_are_numbers(tmp_path):
    text = (EXAMPLES / "five_bar.yaml").read_text().replace("2.0e-4", "2e-4")
    assert "2e-4" in text
    _close(_K_e(load_grasp(_write(tmp_path, text))), _K_e(load_grasp(EXAMPLES / "five_bar.yaml")), 1e-14)


def test_component_structural_compliance_matches_api():
    sc = {"joints": {"f1_j2": 3.1e-5}, "links": [{"frame": "f1_link2", "beam": {"length": 0.0508, "E": 7e10,
                                                                                  "area": 2e-5, "I": 3e-11}},
                                                 {"frame": "f1_link3", "diag": [1e-6] * 6}],
          "tip": {"diag": [1e-4, 1e-4, 1e-4, 1e-2, 1e-2, 1e-2]}}
    d = _jpl_min()
    d["contacts"][0]["structural_compliance"] = sc
    g = grasp_from_dict(d)
    model = pg.StructuralCompliance(joints={"f1_j2": 3.1e-5},
                                    links=[("f1_link2", pg.beam_compliance(0.0508, 7e10, 2e-5, 3e-11)),
                                           ("f1_link3", np.diag([1e-6] * 6))],
                                    tip=np.diag([1e-4, 1e-4, 1e-4, 1e-2, 1e-2, 1e-2]))
    ref = jpl_rivet_grasp(kind="point", preload=1.0, compliance=False, coupled=False)
    contacts = [pg.Contact(finger="f1", kind="point", point=[0, -0.015, 0.1], normal=[0, 1, 0], tangent=[0, 0, 1],
                           force=[0, 0, 1.0], structural_compliance=model), ref.contacts[1].contact]
    ref = pg.Grasp(ref.hand, None, ref.object_pose, contacts, ref.joint_stiffness)
    assert np.any(g.contacts[0].structural_compliance)
    _close(g.contacts[0].structural_compliance, ref.contacts[0].structural_compliance, 1e-12)
    _close(_K_e(g), _K_e(ref), 1e-10)


def test_frame_contact():
    d = _jpl_min()
    d["contacts"][0] = {"frame": "f1_contact", "kind": "point", "normal": [0, 1, 0], "force": [0, 0, 1.0]}
    g = grasp_from_dict(d)
    assert g.contacts[0].contact.frame == "f1_contact"
    assert "f1_j1" in g.joint_names


def test_target_file(tmp_path):
    p = _write(tmp_path, {"target": {"K_e": {"diag": [1, 2, 3, 4, 5, 6]}, "scaled": True, "coupling": "intra"}},
               "t.yaml")
    t = parse_target(p, 6, r_c=0.1)
    assert isinstance(t, Target) and t.coupling == "intra"
    _close(t.K_desired.diagonal(), [1, 2, 3, 0.04, 0.05, 0.06])
    p = _write(tmp_path, {"K_e": np.eye(3).tolist()}, "t2.yaml")      # bare block, unscaled
    _close(parse_target(p, 3).K_desired, np.eye(3))
    with pytest.raises(pg.GraspFileError, match="characteristic_length"):
        parse_target(_write(tmp_path, {"K_e": np.eye(6).tolist(), "scaled": True}, "t3.yaml"), 6)


def test_warnings_name_the_file(tmp_path):
    d = _jpl_min()
    d["contacts"][0]["force"] = [5.0, 0, 1.0]
    d["contacts"][0]["mu"] = 0.5
    with pytest.warns(pg.GraspWarning, match=r"g\.yaml: contact .*friction cone"):
        load_grasp(_write(tmp_path, d))


# ----------------------------------------------------------------------------------------- errors

def _set(path, value):
    def f(d):
        node = d
        for k in path[:-1]:
            node = node[k]
        if value is _DEL:
            del node[path[-1]]
        else:
            node[path[-1]] = value
        return d
    return f


_DEL = object()

BAD = [
    # missing fields
    (_set(("contacts",), _DEL), r"g\.yaml: missing required key 'contacts'"),
    (_set(("hand",), _DEL), "missing required key 'hand'"),
    (_set(("joint_stiffness",), _DEL), "missing required key 'joint_stiffness'.*f1_j1"),
    (_set(("contacts", 0, "finger"), _DEL), r"contacts\[0\]: give exactly one of finger"),
    (_set(("contacts",), []), "contacts: must be a non-empty list"),
    # wrong shapes
    (_set(("contacts", 1, "force"), [0, 0, 1, 0]),
     r"g\.yaml, line \d+: contacts\[1\]\.force: must have the 3 components \(f_l, f_m, f_n\) of a point contact, got 4"),
    (_set(("contacts", 0, "point"), [0, 1]), r"contacts\[0\]\.point: must have 3 entries, got 2"),
    (_set(("contacts", 0, "normal"), [0, 0, 0]), r"contacts\[0\]\.normal: must be non-zero"),
    (_set(("contacts", 0, "tangent"), [0, 2, 0]), r"contacts\[0\]\.tangent: is parallel to the normal"),
    (_set(("joint_stiffness",), {"diag": [1, 2, 3]}), r"joint_stiffness\.diag: must have 6 entries.*thumb_j3"),
    (_set(("joint_stiffness",), {"matrix": [[1, 0], [0, 1]]}), r"joint_stiffness\.matrix: must be 6x6"),
    (_set(("object",), {"position": [0, 0]}), r"object\.position: must have 3 entries"),
    (_set(("object",), {"matrix": (2 * np.eye(4)).tolist()}), r"object\.matrix: .*rotation"),
    (_set(("contacts", 0, "structural_compliance"), {"diag": [1e-4] * 5}),
     r"contacts\[0\]\.structural_compliance\.diag: must have 6 entries"),
    (_set(("contacts", 0, "structural_compliance"), {"matrix": [[1e-4] * 6] * 5}),
     r"structural_compliance\.matrix: must be 6x6"),
    # unknown keys and names
    (_set(("contacts", 0, "normals"), [0, 1, 0]), r"contacts\[0\]\.normals: unknown key 'normals' \(did you mean 'normal'\?\)"),
    (_set(("joint_stifness",), {"diag": [1] * 6}), r"joint_stifness: unknown key .*did you mean 'joint_stiffness'"),
    (_set(("object", "rpyy"), [0, 0, 0]), r"object\.rpyy: unknown key.*'rpy'"),
    (_set(("contacts", 0, "finger"), "f3"), r"contacts\[0\]\.finger: unknown finger 'f3'.*fingers: f1, f2, thumb"),
    (_set(("contacts", 0, "finger"), "thumbb"), r"unknown finger 'thumbb'.*did you mean 'thumb'"),
    (lambda d: (d["contacts"][0].pop("finger"), d["contacts"][0].update(frame="f1_tipp"), d)[-1],
     r"contacts\[0\]\.frame: unknown frame 'f1_tipp'.*did you mean"),
    (_set(("contacts", 0, "kind"), "soft_finger"), r"contacts\[0\]\.kind: must be one of .*did you mean 'soft'"),
    (_set(("hand",), "jpll"), r"hand: unknown hand 'jpll'"),
    (_set(("hand",), {"urdf": "nope.urdf"}), r"hand\.urdf: URDF file not found"),
    (_set(("q",), {"f1_j22": 0.1}), r"q\.f1_j22: unknown joint 'f1_j22'.*did you mean 'f1_j2'"),
    (_set(("joint_stiffness",), {"by_joint": {"f1_j1": 1}}), r"joint_stiffness\.by_joint: missing the stiffness of f1_j2"),
    (_set(("joint_stiffness",), {"by_joint": {"f2_j1": 1}}), r"joint_stiffness\.by_joint\.f2_j1: joint 'f2_j1' is not"),
    (_set(("joint_stiffness",), {"diag": [1] * 6, "matrix": np.eye(6).tolist()}), "give exactly one of diag or matrix"),
    # values
    (_set(("joint_stiffness",), {"matrix": (np.eye(6) + np.eye(6, k=1)).tolist()}),
     r"joint_stiffness\.matrix: must be symmetric: entry \[0\]\[1\]"),
    (_set(("joint_stiffness",), {"matrix": np.diag([1, 1, 1, 1, 1, -1.0]).tolist()}),
     r"joint_stiffness\.matrix: must be positive definite; its smallest eigenvalue is -1"),
    (_set(("joint_stiffness",), {"diag": [1, 1, 0, 1, 1, 1]}), r"joint_stiffness\.diag\[2\]: must be positive, got 0"),
    (_set(("joint_stiffness",), {"diag": [1, 1, ".nan", 1, 1, 1]}), r"joint_stiffness\.diag\[2\]: must be finite"),
    (_set(("joint_stiffness",), {"diag": [1, 1, float("nan"), 1, 1, 1]}), r"joint_stiffness\.diag\[2\]: must be finite"),
    (_set(("contacts", 0, "force"), [0, "one", 1]), r"contacts\[0\]\.force\[1\]: must be a number, got 'one'"),
    (_set(("contacts", 0, "mu"), -0.1), r"contacts\[0\]\.mu: must be non-negative"),
    (_set(("contacts", 0, "structural_compliance"), {"diag": [-1e-4] + [1e-4] * 5}),
     r"structural_compliance\.diag\[0\]: must be non-negative"),
    (_set(("contacts", 0, "structural_compliance"), {"matrix": (np.eye(6) - 2 * np.eye(6)[[0]].T @ np.eye(6)[[0]]).tolist()}),
     r"structural_compliance\.matrix: must be positive semi-definite"),
    (_set(("characteristic_length",), 0), r"characteristic_length: must be positive"),
    (_set(("target",), {"K_e": np.eye(6).tolist(), "coupling": "fully"}), r"target\.coupling: must be one of none"),
    (_set(("target",), {"K_e": np.eye(6).tolist(), "scaled": "yes"}), r"target\.scaled: must be true or false"),
    (_set(("target",), {"K_e": np.eye(6).tolist(), "scaled": True}), r"target\.scaled: a scaled target needs"),
    (_set(("target",), {"K_e": (np.eye(6) + np.eye(6, k=2)).tolist()}), r"target\.K_e: must be symmetric"),
    (_set(("target",), {"Ke": np.eye(6).tolist()}), r"target\.Ke: unknown key.*'K_e'"),
]


@pytest.mark.parametrize("mutate, message", BAD, ids=[m for _, m in BAD])
def test_bad_field_is_named(tmp_path, mutate, message):
    d = mutate(copy.deepcopy(_jpl_min()))
    path = _write(tmp_path, d)
    with pytest.raises(pg.GraspFileError, match=message) as err:
        load_grasp(path)
    assert "\n" not in str(err.value)
    assert isinstance(err.value, pg.PingraspError)


def test_planar_specific_errors(tmp_path):
    d = _data("five_bar.yaml")
    d["contacts"][0]["force"] = [0, 1, 0]
    with pytest.raises(pg.GraspFileError, match=r"contacts\[0\]\.force: must have the 2 components \(f_l, f_n\) "
                                                r"of a point planar contact, got 3"):
        load_grasp(_write(tmp_path, d))
    d = _data("five_bar.yaml")
    del d["contacts"][1]["normal"]
    with pytest.raises(pg.GraspFileError, match=r"contacts\[1\]: missing required key 'normal'"):
        load_grasp(_write(tmp_path, d))
    d = _data("five_bar.yaml")
    d["object"]["rpy"] = [0.1, 0, 0]
    with pytest.raises(pg.GraspFileError, match=r"object: the hand is planar"):
        load_grasp(_write(tmp_path, d))


def test_errors_from_grasp_construction_are_prefixed(tmp_path):
    d = _jpl_min()
    del d["contacts"][0]["normal"]            # the normal defaults to the fingertip frame's +z = (0, 1, 0) ...
    d["contacts"][0]["tangent"] = [0, 1, 0]   # ... which only Grasp construction finds parallel to the tangent
    with pytest.raises(pg.GraspFileError, match=r"^g\.yaml: .*parallel") as err:
        load_grasp(_write(tmp_path, d))
    assert "\n" not in str(err.value)


def test_malformed_yaml_reports_line(tmp_path):
    text = "hand: jpl\ncontacts:\n  - {finger: f1, kind: point\n  - finger: thumb\n"
    with pytest.raises(pg.GraspFileError, match=r"g\.yaml, line \d+ column \d+: YAML syntax error"):
        load_grasp(_write(tmp_path, text))
    with pytest.raises(pg.GraspFileError, match=r"line 2 .*duplicate key 'hand'"):
        load_grasp(_write(tmp_path, "hand: jpl\nhand: five_bar\n"))


def test_field_errors_report_line(tmp_path):
    text = (EXAMPLES / "five_bar.yaml").read_text().replace("kind: point, normal: [-1, 0]", "kind: pointy, normal: [-1, 0]")
    line = next(i + 1 for i, s in enumerate(text.splitlines()) if "pointy" in s)
    with pytest.raises(pg.GraspFileError, match=rf"g\.yaml, line {line}: contacts\[1\]\.kind"):
        load_grasp(_write(tmp_path, text))


def test_missing_empty_and_non_mapping_files(tmp_path):
    with pytest.raises(pg.GraspFileError, match="grasp file not found"):
        load_grasp(tmp_path / "none.yaml")
    with pytest.raises(pg.GraspFileError, match="is a directory"):
        load_grasp(tmp_path)
    with pytest.raises(pg.GraspFileError, match="empty"):
        load_grasp(_write(tmp_path, ""))
    with pytest.raises(pg.GraspFileError, match="must be a mapping"):
        load_grasp(_write(tmp_path, "- 1\n- 2\n"))
