"""Geometry tests of the bundled URDFs (urdf/five_bar.urdf, urdf/jpl.urdf) and of the Example 3.2 fixture.

These use only Pinocchio / numpy / lxml (and yourdfpy, MuJoCo when available), never the pingrasp package,
so that they check the model files independently of the library code. Joints are always indexed by name
(``model.joints[model.getJointId(name)].idx_v``): Pinocchio reorders URDF joints.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

from fixtures.ex32 import EX32_CONTACTS, EX32_J_THETA1, ex32_contacts, ex32_urdf

URDF_DIR = Path(__file__).resolve().parents[1] / "urdf"
FIVE_BAR = URDF_DIR / "five_bar.urdf"
JPL = URDF_DIR / "jpl.urdf"
NS = {"pingrasp": "urn:pingrasp:urdf"}
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
D2R = np.pi / 180.0

# Kao (1990) Table A.1 (cm -> m) and the mirror line of the right finger
L0, L1, L2, L3, L4, L5 = 0.1194, 0.0953, 0.0635, 0.080, 0.1333, 0.215
X_MIRROR = 0.2319

# Kao (1990) Appendix A.4.1: J_theta1 of the rivet grasp, thesis contact axes (l, m, n_outward)
J_THETA1_RIVET = np.array(
    [[0, -0.0728, -0.022], [-0.1329, 0, 0], [0, 0.0127, 0.0127], [-0.866, 0, 0], [0, 1, 1], [-0.5, 0, 0]]
)
# SPEC contact axes (l, m, n_in) = thesis (l, -m, -n_out): rows of a twist transform by this diagonal
SPEC_TO_THESIS = np.diag([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


# --------------------------------------------------------------------------------------------- helpers
def vidx(model, name):
    return model.joints[model.getJointId(name)].idx_v


def qidx(model, name):
    return model.joints[model.getJointId(name)].idx_q


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def ext(path, tag):
    """pingrasp extension elements of a URDF file (or URDF text)."""
    if isinstance(path, Path):
        root = etree.parse(str(path)).getroot()
    else:
        root = etree.fromstring(path.encode())
    return root.findall(f"pingrasp:{tag}", NS)


def default_q(model, path):
    q = pin.neutral(model)
    for e in ext(path, "default"):
        q[qidx(model, e.get("joint"))] = float(e.get("value"))
    return q


def frame_jac(model, data, q, frame, ref=LWA):
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    return pin.getFrameJacobian(model, data, model.getFrameId(frame), ref)


@pytest.fixture(scope="module")
def five_bar():
    model = pin.buildModelFromUrdf(str(FIVE_BAR))
    return model, model.createData()


@pytest.fixture(scope="module")
def jpl():
    model = pin.buildModelFromUrdf(str(JPL))
    return model, model.createData()


def loop_of(side):
    (e,) = [e for e in ext(FIVE_BAR, "loop_closure") if e.get("name") == side]
    return {
        "a": e.get("frame_a"),
        "b": e.get("frame_b"),
        "act": e.get("actuated").split(),
        "pas": e.get("passive").split(),
        "ref": np.array([float(v) for v in e.get("reference").split()]),
    }


def close_loop(model, data, side, theta, psi0=None, tol=1e-13):
    """Newton on the xy distance of the loop frames over the passive joints. Returns (q, psi)."""
    lp = loop_of(side)
    q = default_q(model, FIVE_BAR)
    for name, v in zip(lp["act"], theta):
        q[qidx(model, name)] = v
    psi = np.array(lp["ref"] if psi0 is None else psi0, float)
    cols = [vidx(model, n) for n in lp["pas"]]
    for _ in range(50):
        for name, v in zip(lp["pas"], psi):
            q[qidx(model, name)] = v
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        ia, ib = model.getFrameId(lp["a"]), model.getFrameId(lp["b"])
        e = (data.oMf[ia].translation - data.oMf[ib].translation)[:2]
        if np.linalg.norm(e) < tol:
            break
        R = (pin.getFrameJacobian(model, data, ia, LWA) - pin.getFrameJacobian(model, data, ib, LWA))[:2]
        psi = wrap(psi - np.linalg.solve(R[:, cols], e))
    else:
        raise AssertionError("loop closure did not converge")
    return q, psi


def five_bar_jtheta(model, data, side, q):
    """Fingertip xy Jacobian per actuated joint through the loop closure: S = [I; -R_psi^-1 R_theta]."""
    lp = loop_of(side)
    tip = [e.get("tip") for e in ext(FIVE_BAR, "finger") if e.get("name") == side][0]
    ja = [vidx(model, n) for n in lp["act"]]
    jp = [vidx(model, n) for n in lp["pas"]]
    R = (frame_jac(model, data, q, lp["a"]) - frame_jac(model, data, q, lp["b"]))[:2]
    dpsi = -np.linalg.solve(R[:, jp], R[:, ja])
    Jt = frame_jac(model, data, q, tip)[:2]
    tip_xy = data.oMf[model.getFrameId(tip)].translation[:2].copy()
    return Jt[:, ja] + Jt[:, jp] @ dpsi, tip_xy


# ---------------------------------------------------------------------------------- common structure
@pytest.mark.parametrize("source", ["five_bar", "jpl", "ex32"])
def test_structure_limits_inertias(source):
    if source == "ex32":
        text = ex32_urdf(0.3)
        model = pin.buildModelFromXML(text)
        root = etree.fromstring(text.encode())
    else:
        path = URDF_DIR / f"{source}.urdf"
        model = pin.buildModelFromUrdf(str(path))
        root = etree.parse(str(path)).getroot()
    assert root.nsmap.get("pingrasp") == NS["pingrasp"]
    # one tree, revolute joints with limits
    roots = {j.find("parent").get("link") for j in root.findall("joint")} - {
        j.find("child").get("link") for j in root.findall("joint")
    }
    assert roots == {"palm"}
    for j in root.findall("joint"):
        assert j.get("type") in ("revolute", "prismatic", "fixed")
        if j.get("type") != "fixed":
            lim = j.find("limit")
            assert lim is not None and float(lim.get("lower")) < float(lim.get("upper"))
            assert lim.get("effort") is not None and lim.get("velocity") is not None
    assert model.nq == model.nv == len([j for j in root.findall("joint") if j.get("type") != "fixed"])
    assert np.all(model.lowerPositionLimit < model.upperPositionLimit)
    # every link: positive mass, PD inertia satisfying the triangle inequality; no meshes
    for link in root.findall("link"):
        inertial = link.find("inertial")
        assert inertial is not None, link.get("name")
        assert float(inertial.find("mass").get("value")) > 0
        a = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
        I = np.array([[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]])
        ev = np.linalg.eigvalsh(I)
        assert ev.min() > 0, link.get("name")
        assert ev[0] + ev[1] >= ev[2] * (1 - 1e-12), link.get("name")
    assert not root.findall(".//mesh")
    # finger tips are frames
    for f in root.findall("pingrasp:finger", NS):
        assert model.existFrame(f.get("tip")), f.get("tip")
    for d in root.findall("pingrasp:default", NS):
        jid = model.getJointId(d.get("joint"))
        assert jid < model.njoints
        i = model.joints[jid].idx_q
        assert model.lowerPositionLimit[i] <= float(d.get("value")) <= model.upperPositionLimit[i]


# -------------------------------------------------------------------------------------------- five-bar
def test_five_bar_declarations(five_bar):
    model, data = five_bar
    assert {e.get("name"): e.get("tip") for e in ext(FIVE_BAR, "finger")} == {
        "left": "left_fingertip",
        "right": "right_fingertip",
    }
    names = set(model.names[1:])
    for side in ("left", "right"):
        lp = loop_of(side)
        assert model.existFrame(lp["a"]) and model.existFrame(lp["b"])
        assert set(lp["act"] + lp["pas"]) <= names
    # the default configuration is assembled (loop closed) on the reference branch
    q = default_q(model, FIVE_BAR)
    pin.framesForwardKinematics(model, data, q)
    for side in ("left", "right"):
        lp = loop_of(side)
        gap = data.oMf[model.getFrameId(lp["a"])].translation - data.oMf[model.getFrameId(lp["b"])].translation
        assert np.linalg.norm(gap) < 1e-9
        np.testing.assert_allclose([q[qidx(model, n)] for n in lp["pas"]], lp["ref"])
        np.testing.assert_allclose([q[qidx(model, n)] for n in lp["act"]], [np.pi / 2, np.pi / 4])


def test_five_bar_planar(five_bar):
    model, data = five_bar
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, model.nq)
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        for jid in range(1, model.njoints):
            # each joint column: rotation about +-z, no z translation anywhere
            J = pin.getJointJacobian(model, data, jid, LWA)
            col = J[:, model.joints[jid].idx_v]
            np.testing.assert_allclose(np.abs(col[5]), 1.0, atol=1e-12)
            np.testing.assert_allclose(col[[2, 3, 4]], 0.0, atol=1e-12)
        for f in model.frames:
            assert abs(data.oMf[model.getFrameId(f.name)].translation[2]) < 1e-12


def test_five_bar_link_lengths(five_bar):
    model, data = five_bar
    pin.framesForwardKinematics(model, data, pin.neutral(model))

    def p(frame):
        return data.oMf[model.getFrameId(frame)].translation

    def pj(joint):
        return data.oMi[model.getJointId(joint)].translation

    np.testing.assert_allclose(pj("left_theta1"), [0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(pj("left_theta2"), [L0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(pj("left_psi1") - pj("left_theta1")), L1)
    np.testing.assert_allclose(np.linalg.norm(pj("left_psi2") - pj("left_theta2")), L2)
    np.testing.assert_allclose(np.linalg.norm(p("left_link4_j4") - pj("left_psi1")), L4)
    np.testing.assert_allclose(np.linalg.norm(p("left_fingertip") - pj("left_psi1")), L5)
    np.testing.assert_allclose(np.linalg.norm(p("left_link3_j4") - pj("left_psi2")), L3)
    np.testing.assert_allclose(pj("right_theta1"), [2 * X_MIRROR, 0, 0], atol=1e-12)
    np.testing.assert_allclose(pj("right_theta2"), [2 * X_MIRROR - L0, 0, 0], atol=1e-12)


@pytest.mark.parametrize(
    "theta_deg, phi_deg, tip, J, atol_J",
    [
        # Appendix A.8 (recomputed values, docs/thesis-errata.md §3)
        ((90, 45), (9.724, 114.296), (0.2119, 0.1316), [[-0.08426, -0.01672], [-0.06441, 0.09757]], 5e-6),
        # Table 3.4 / §3.8 (phi2 = 88.35 deg, J[0,0] = -0.08: misprints fixed: docs/thesis-errata.md E3, E4)
        ((57, 0), (0.018, 88.35), (0.2669, 0.0800), [[-0.0799, 0.0], [-0.0281, 0.1024]], 1e-4),
    ],
)
def test_five_bar_thesis_values(five_bar, theta_deg, phi_deg, tip, J, atol_J):
    model, data = five_bar
    theta = np.array(theta_deg) * D2R
    q, psi = close_loop(model, data, "left", theta)
    phi = wrap(theta + psi) / D2R
    np.testing.assert_allclose(phi, phi_deg, atol=6e-3)
    Jl, tip_l = five_bar_jtheta(model, data, "left", q)
    np.testing.assert_allclose(tip_l, tip, atol=6e-5)
    np.testing.assert_allclose(Jl, J, atol=atol_J)
    # the thesis's closed form (A.15 transposed, A.18-A.19) at the same angles
    p1, p2 = phi * D2R
    t1, t2 = theta
    k = L5 / (L4 * np.sin(p2 - p1))
    J_closed = np.array(
        [
            [-L1 * np.sin(t1) - L1 * k * np.sin(p1) * np.sin(t1 - p2), -L2 * k * np.sin(p1) * np.sin(p2 - t2)],
            [L1 * np.cos(t1) + L1 * k * np.cos(p1) * np.sin(t1 - p2), L2 * k * np.cos(p1) * np.sin(p2 - t2)],
        ]
    )
    np.testing.assert_allclose(Jl, J_closed, atol=1e-12)
    np.testing.assert_allclose(tip_l, [L1 * np.cos(t1) + L5 * np.cos(p1), L1 * np.sin(t1) + L5 * np.sin(p1)], atol=1e-12)
    # right finger: the mirror image about x = X_MIRROR, same joint values
    qr, psir = close_loop(model, data, "right", theta)
    np.testing.assert_allclose(psir, psi, atol=1e-10)
    Jr, tip_r = five_bar_jtheta(model, data, "right", qr)
    np.testing.assert_allclose(tip_r, [2 * X_MIRROR - tip_l[0], tip_l[1]], atol=1e-12)
    np.testing.assert_allclose(Jr, np.diag([-1.0, 1.0]) @ Jl, atol=1e-12)


def test_five_bar_default_tips_and_stiffness(five_bar):
    model, data = five_bar
    q = default_q(model, FIVE_BAR)
    _, tl = five_bar_jtheta(model, data, "left", q)
    _, tr = five_bar_jtheta(model, data, "right", q)
    np.testing.assert_allclose(tr - tl, [0.04, 0.0], atol=5e-4)  # fingertips 4 cm apart, facing each other
    # §3.8: K_p = J^-T K_theta J^-1 at theta = (57, 0) deg with K_theta = diag(1.43, 1.51)
    qe, _ = close_loop(model, data, "left", np.array([57.0, 0.0]) * D2R)
    J, _ = five_bar_jtheta(model, data, "left", qe)
    Ji = np.linalg.inv(J)
    np.testing.assert_allclose(Ji.T @ np.diag([1.43, 1.51]) @ Ji, [[241.7, -50.5], [-50.5, 143.9]], atol=0.1)


def test_five_bar_other_assembly_mode(five_bar):
    model, data = five_bar
    theta = np.array([90.0, 45.0]) * D2R
    guess = np.array([-43.8, -148.4]) * D2R - theta
    _, psi = close_loop(model, data, "left", theta, psi0=guess)
    np.testing.assert_allclose(wrap(theta + psi) / D2R, [-43.83, -148.40], atol=6e-3)
    # and the reference is the elbow-out branch, not this one
    assert np.linalg.norm(wrap(psi - loop_of("left")["ref"])) > 0.5


# ------------------------------------------------------------------------------------------------- JPL
JPL_CONTACTS = {  # documented in urdf/README.md (world coordinates at the default configuration)
    "f1": {"point": [0, -0.015, 0.1], "normal": [0, 1, 0], "thesis": ([0, 0, 1], [-1, 0, 0], [0, -1, 0])},
    "thumb": {"point": [0, 0.015, 0.1], "normal": [0, -1, 0], "thesis": ([0, 0, 1], [1, 0, 0], [0, 1, 0])},
    "f2": {"point": [0.045, -0.015, 0.1], "normal": [0, 1, 0], "thesis": ([0, 0, 1], [-1, 0, 0], [0, -1, 0])},
}


def jpl_cols(model, f):
    return [vidx(model, f"{f}_j{k}") for k in (1, 2, 3)]


def test_jpl_declarations(jpl):
    model, _ = jpl
    assert {e.get("name"): e.get("tip") for e in ext(JPL, "finger")} == {
        "f1": "f1_tip",
        "f2": "f2_tip",
        "thumb": "thumb_tip",
    }
    q = default_q(model, JPL)
    for f in ("f1", "f2", "thumb"):
        np.testing.assert_allclose([q[qidx(model, f"{f}_j{k}")] for k in (1, 2, 3)], [0, np.pi / 6, 0])
        assert model.existFrame(f"{f}_contact")


@pytest.mark.parametrize("finger", ["f1", "thumb", "f2"])
def test_jpl_rivet_jacobian(jpl, finger):
    model, data = jpl
    q = default_q(model, JPL)
    cols = jpl_cols(model, finger)
    # (a) contact frame axes = SPEC (l, m, n_in); thesis axes = (l, -m, -n)
    J_local = frame_jac(model, data, q, f"{finger}_contact", pin.ReferenceFrame.LOCAL)[:, cols]
    np.testing.assert_allclose(SPEC_TO_THESIS @ J_local, J_THETA1_RIVET, atol=6e-4)
    # (b) the same from world-aligned Jacobians and the documented world axes
    c = JPL_CONTACTS[finger]
    A = np.column_stack(c["thesis"]).astype(float)
    J_w = frame_jac(model, data, q, f"{finger}_contact")[:, cols]
    J_th = np.vstack([A.T @ J_w[:3], A.T @ J_w[3:]])
    np.testing.assert_allclose(J_th, J_THETA1_RIVET, atol=6e-4)
    M = data.oMf[model.getFrameId(f"{finger}_contact")]
    np.testing.assert_allclose(M.translation, c["point"], atol=1e-9)
    np.testing.assert_allclose(M.rotation[:, 2], c["normal"], atol=1e-12)  # +z = inward normal
    np.testing.assert_allclose(M.rotation @ np.diag([1, -1, -1]), A, atol=1e-12)
    # fingertip sphere centre: 0.0127 m (the fingertip radius) above the contact, along the thesis l
    T = data.oMf[model.getFrameId(f"{finger}_tip")]
    np.testing.assert_allclose(T.translation - M.translation, 0.0127 * A[:, 0], atol=1e-12)
    np.testing.assert_allclose(T.rotation, M.rotation, atol=1e-12)


def test_jpl_dimensions(jpl):
    model, data = jpl
    q = default_q(model, JPL)
    pin.framesForwardKinematics(model, data, q)
    c = data.oMf[model.getFrameId("f1_contact")].translation
    pj = {k: data.oMi[model.getJointId(f"f1_j{k}")] for k in (1, 2, 3)}
    np.testing.assert_allclose(np.linalg.norm(c - pj[2].translation), 0.0739, atol=1e-4)
    np.testing.assert_allclose(np.linalg.norm(c - pj[3].translation), 0.0254, atol=1e-4)
    np.testing.assert_allclose(np.linalg.norm(pj[3].translation - pj[2].translation), 0.0508, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pj[2].translation - pj[1].translation), 0.0762, atol=1e-12)
    # joint-1 axis (URDF axis 0 0 -1): 30 deg out of the tangent plane, 0.1329 m from the contact
    u = pj[1].rotation @ np.array([0, 0, -1.0])
    n_out = np.array([0, -1.0, 0])
    np.testing.assert_allclose(np.degrees(np.arcsin(abs(u @ n_out))), 30.0, atol=1e-9)
    r = c - pj[1].translation
    np.testing.assert_allclose(np.linalg.norm(r - (r @ u) * u), 0.1329, atol=1e-4)
    # rivet symmetry: thumb = f1 turned 180 deg about the rivet axis (world z)
    Rz = pin.SE3(np.diag([-1.0, -1, 1]), np.zeros(3))
    for a, b in (("f1_contact", "thumb_contact"), ("f1_tip", "thumb_tip"), ("f1_link2", "thumb_link2")):
        Ma, Mb = data.oMf[model.getFrameId(a)], data.oMf[model.getFrameId(b)]
        assert (Rz * Ma).isApprox(Mb, 1e-12), (a, b)
    # fingertip spheres (radius 0.0127) do not overlap each other
    tips = [data.oMf[model.getFrameId(f"{f}_tip")].translation for f in ("f1", "f2", "thumb")]
    for i in range(3):
        for j in range(i + 1, 3):
            assert np.linalg.norm(tips[i] - tips[j]) > 2 * 0.0127


# ----------------------------------------------------------------------------------- Example 3.2 hand
@pytest.mark.parametrize("r", [0.3, 0.5, 1.7])
def test_ex32_jacobian(r):
    model = pin.buildModelFromXML(ex32_urdf(r))
    data = model.createData()
    q = pin.neutral(model)
    cts = ex32_contacts(r)
    for f in ("f1", "f2"):
        cols = [vidx(model, f"{f}_j{k}") for k in (1, 2, 3)]
        Jw = frame_jac(model, data, q, f"{f}_tip")[:, cols]
        M = data.oMf[model.getFrameId(f"{f}_tip")]
        np.testing.assert_allclose(M.translation, cts[f]["point"], atol=1e-12)
        np.testing.assert_allclose(M.rotation, cts[f]["spec_axes"], atol=1e-12)
        np.testing.assert_allclose(M.rotation[:, 2], cts[f]["normal"], atol=1e-12)
        A = cts[f]["thesis_axes"]
        J_th = np.vstack([A.T @ Jw[:3], A.T @ Jw[3:]])
        np.testing.assert_allclose(J_th, EX32_J_THETA1, atol=1e-12)
        J_local = frame_jac(model, data, q, f"{f}_tip", pin.ReferenceFrame.LOCAL)[:, cols]
        np.testing.assert_allclose(SPEC_TO_THESIS @ J_local, EX32_J_THETA1, atol=1e-12)
    assert set(EX32_CONTACTS) == {"f1", "f2"}


@pytest.mark.parametrize("L", [0.5, 2.0])
def test_ex32_distal_length(L):
    r = 0.4
    model = pin.buildModelFromXML(ex32_urdf(r, L))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    for f, s in (("f1", -1), ("f2", 1)):
        np.testing.assert_allclose(data.oMf[model.getFrameId(f"{f}_tip")].translation, [s * r, 0, 0], atol=1e-12)
        for k, y in ((1, -1.0), (2, -1.0), (3, 0.0)):
            np.testing.assert_allclose(data.oMi[model.getJointId(f"{f}_j{k}")].translation, [s * (r + L), y, 0], atol=1e-12)
    # joint axes in world: finger 1 (+x, +z, +z), finger 2 (-x, -z, -z)
    for f, s in (("f1", 1), ("f2", -1)):
        for k, ax in ((1, [1, 0, 0]), (2, [0, 0, 1]), (3, [0, 0, 1])):
            R = data.oMi[model.getJointId(f"{f}_j{k}")].rotation
            np.testing.assert_allclose(R @ _axis(model, f"{f}_j{k}"), s * np.array(ax, float), atol=1e-12)


def _axis(model, name):
    """Local axis of a revolute joint (Pinocchio turns URDF axes along x/y/z into RX/RY/RZ)."""
    return np.array(
        {"JointModelRX": [1.0, 0, 0], "JointModelRY": [0, 1.0, 0], "JointModelRZ": [0, 0, 1.0]}[
            model.joints[model.getJointId(name)].shortname()
        ]
    )


# -------------------------------------------------------------------------------- other loaders
@pytest.mark.parametrize("path", [FIVE_BAR, JPL], ids=["five_bar", "jpl"])
def test_yourdfpy_matches_pinocchio(path):
    yourdfpy = pytest.importorskip("yourdfpy")
    u = yourdfpy.URDF.load(str(path))
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    q = default_q(model, path)
    pin.framesForwardKinematics(model, data, q)
    u.update_cfg({name: q[qidx(model, name)] for name in model.names[1:]})
    for e in ext(path, "finger"):
        T = u.get_transform(e.get("tip"), "palm")
        M = data.oMf[model.getFrameId(e.get("tip"))]
        np.testing.assert_allclose(T[:3, 3], M.translation, atol=1e-12)
        np.testing.assert_allclose(T[:3, :3], M.rotation, atol=1e-9)


@pytest.mark.parametrize("path", [FIVE_BAR, JPL], ids=["five_bar", "jpl"])
def test_mujoco_loads(path):
    mujoco = pytest.importorskip("mujoco")
    m = mujoco.MjModel.from_xml_path(str(path))
    model = pin.buildModelFromUrdf(str(path))
    assert m.njnt == model.njoints - 1
    assert {m.joint(i).name for i in range(m.njnt)} == set(model.names[1:])
