"""Hands loaded from URDF: fingers, joints, closed loops, fingertip Jacobians and their derivatives.

A :class:`Hand` wraps a Pinocchio model built from a URDF file. Fingers are kinematic chains
from the palm to fingertip frames. Closed-loop fingers (such as the five-bar finger of thesis
Appendix A.8) are written as the open tree plus a namespaced element

.. code-block:: xml

    <robot name="..." xmlns:pingrasp="urn:pingrasp:urdf">
      <pingrasp:loop_closure name="left" frame_a="left_link4_j4" frame_b="left_link3_j4"
                             actuated="left_theta1 left_theta2" passive="left_psi1 left_psi2"
                             reference="0.1 1.2"/>
      <pingrasp:finger name="left" tip="left_fingertip"/>
      <pingrasp:default joint="left_theta1" value="1.5708"/>
    </robot>

declaring that the origins of two frames coincide. The passive joints carry no spring and are
solved from the actuated ones by Newton's method (:meth:`Hand.configuration`).

**Branch choice.** A loop has several assembly modes. pingrasp keeps the one of the loop's
``reference`` passive values: Newton starts from the last solution (initially the reference)
and the result must have the same sign of ``det(∂r/∂ψ)`` as the reference; a solution on the
other branch is retried by continuation from the reference, and rejected with
:class:`~pingrasp.errors.SingularConfigurationError` if it cannot be reached.

Joint order is always by name: Pinocchio reorders URDF joints (the Allegro hand comes out
0–3, 12–15, 4–7, 8–11). ``Hand.actuated_joint_names`` follows the order of the ``<joint>``
elements in the URDF file.
"""

from __future__ import annotations

import contextlib
import difflib
import os
import re
import tempfile
import threading
from dataclasses import dataclass
from importlib import resources
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin
from lxml import etree

from .spatial import PLANAR_TWIST_ROWS as _PLANAR_ROWS
from .errors import InvalidGraspError, SingularConfigurationError, URDFError

__all__ = ["Hand", "Kinematics", "LoopClosure", "bundled_hands", "example_robot_data_hands", "frame_jacobian",
           "kinematic_hessian", "PINGRASP_URDF_NS"]

PINGRASP_URDF_NS = "urn:pingrasp:urdf"

# example-robot-data hands pingrasp knows by name: URDF sub-path and fingertip frames.
_ERD_HANDS = {
    "allegro_right_hand": ("allegro_hand_description/urdf/allegro_right_hand.urdf",
                           {"index": "link_3.0_tip", "middle": "link_7.0_tip",
                            "ring": "link_11.0_tip", "thumb": "link_15.0_tip"}),
    "allegro_left_hand": ("allegro_hand_description/urdf/allegro_left_hand.urdf",
                          {"index": "link_3.0_tip", "middle": "link_7.0_tip",
                           "ring": "link_11.0_tip", "thumb": "link_15.0_tip"}),
    "finger_edu": ("finger_edu_description/robots/finger_edu.urdf", {"finger": "finger_tip_link"}),
}


# --------------------------------------------------------------------------------------------
# locating URDF files
# --------------------------------------------------------------------------------------------

def _bundled_dir() -> Path:
    """Folder of the bundled URDFs: installed as package ``pingrasp.urdf``, or ``urdf/`` of a checkout."""
    try:
        path = Path(str(resources.files("pingrasp.urdf")))
        if path.is_dir() and any(path.glob("*.urdf")):
            return path
    except (ModuleNotFoundError, TypeError):
        pass
    return Path(__file__).resolve().parent.parent / "urdf"


def bundled_hands() -> list[str]:
    """Names of the hands shipped with pingrasp (``urdf/*.urdf``)."""
    return sorted(p.stem for p in _bundled_dir().glob("*.urdf"))


def _erd_share() -> Path | None:
    """The ``share`` folder that contains ``example-robot-data/`` (its meshes' package root)."""
    try:
        dist = distribution("example-robot-data")
    except PackageNotFoundError:
        return None
    share = Path(dist.locate_file("cmeel.prefix/share"))
    if (share / "example-robot-data").is_dir():
        return share
    for f in dist.files or []:  # other layouts (conda, robotpkg): find it through the RECORD
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and "robots" in parts:
            i = parts.index("example-robot-data")
            return Path(dist.locate_file(Path(*parts[:i])))
    return None


def example_robot_data_hands() -> list[str]:
    """Names of the example-robot-data hands that are installed and known to pingrasp."""
    share = _erd_share()
    if share is None:
        return []
    return [n for n, (sub, _) in _ERD_HANDS.items() if (share / "example-robot-data/robots" / sub).is_file()]


# --------------------------------------------------------------------------------------------
# URDF parsing with urdfdom's own error messages
# --------------------------------------------------------------------------------------------

_STDERR_LOCK = threading.Lock()


@contextlib.contextmanager
def _capture_fd2():
    """Capture C-level stderr (urdfdom reports its reasons through console_bridge there)."""
    with _STDERR_LOCK, tempfile.TemporaryFile(mode="w+b") as tmp:
        try:
            saved = os.dup(2)
        except OSError:  # no fd 2 (embedded interpreters): nothing to capture
            yield lambda: ""
            return
        os.dup2(tmp.fileno(), 2)
        captured = {"text": ""}
        try:
            yield lambda: captured["text"]
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            captured["text"] = tmp.read().decode(errors="replace")


def _urdfdom_reason(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    errors = [re.sub(r"^Error:\s*", "", ln) for ln in lines if "rror" in ln] or lines
    errors = [e for e in errors if not e.startswith("at line")] or errors
    return "; ".join(dict.fromkeys(errors))[:400]


def _build_model(path: Path) -> pin.Model:
    out = None
    with _capture_fd2() as stderr:
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (ValueError, RuntimeError) as exc:
            model, out = None, str(exc)
    if model is None:
        reason = _urdfdom_reason(stderr()) or out
        raise URDFError(f"{path.name} is not a valid URDF: {reason}")
    return model


def _read_extensions(path: Path):
    """Parse the XML once: joint file order and types, mimic joints, pingrasp extension elements."""
    try:
        root = etree.parse(str(path)).getroot()
    except etree.XMLSyntaxError as exc:
        raise URDFError(f"{path.name} is not valid XML: {exc}") from None
    joints = [(j.get("name"), j.get("type")) for j in root.findall("joint")]
    mimic = [j.get("name") for j in root.findall("joint") if j.find("mimic") is not None]
    ns = {"pg": PINGRASP_URDF_NS}
    fingers = {e.get("name"): e.get("tip") for e in root.iterfind("pg:finger", ns)}
    loops = [dict(e.attrib) for e in root.iterfind("pg:loop_closure", ns)]
    defaults = {}
    for e in root.iterfind("pg:default", ns):
        try:
            defaults[e.get("joint")] = float(e.get("value"))
        except (TypeError, ValueError):
            raise URDFError(f"{path.name}: <pingrasp:default joint={e.get('joint')!r}> needs a numeric value") from None
    return joints, mimic, fingers, loops, defaults


# --------------------------------------------------------------------------------------------
# Pinocchio's kinematic Hessian layout
# --------------------------------------------------------------------------------------------

_HESSIAN_FIX: list[bool] = []


def _hessian_needs_fix() -> bool:
    """Detect once whether eigenpy returns the (6, nv, nv) Hessian tensor in column-major scramble.

    eigenpy 3.13 copies the Eigen::Tensor buffer (column-major) into a C-ordered array. We
    compare both readings against a finite difference of the Jacobian on a 3-joint chain, so a
    fixed eigenpy does not silently break the derivatives.
    """
    if not _HESSIAN_FIX:
        model = pin.Model()
        jid = 0
        for k, axis in enumerate([pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ()]):
            jid = model.addJoint(jid, axis, pin.SE3(np.eye(3), np.array([0.1, 0.2 * k, 0.3])), f"j{k}")
            model.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
        data = model.createData()
        q = np.array([0.3, -0.7, 1.1])
        pin.computeJointJacobians(model, data, q)
        pin.computeJointKinematicHessians(model, data)
        raw = np.array(pin.getJointKinematicHessian(model, data, jid, pin.LOCAL_WORLD_ALIGNED))
        fixed = raw.ravel(order="K").reshape((6, 3, 3), order="F")
        h = 1e-6
        fd = np.zeros((6, 3, 3))
        for k in range(3):
            e = np.eye(3)[k] * h
            jp = pin.computeJointJacobian(model, data, q + e, jid)
            jm = pin.computeJointJacobian(model, data, q - e, jid)
            # LWA Jacobian = blkdiag(R, R) @ LOCAL Jacobian
            pin.forwardKinematics(model, data, q + e)
            Rp = data.oMi[jid].rotation.copy()
            pin.forwardKinematics(model, data, q - e)
            Rm = data.oMi[jid].rotation.copy()
            lwa = lambda J, R: np.vstack([R @ J[:3], R @ J[3:]])  # noqa: E731
            fd[:, :, k] = (lwa(jp, Rp) - lwa(jm, Rm)) / (2 * h)
        err_raw, err_fixed = np.abs(raw - fd).max(), np.abs(fixed - fd).max()
        if min(err_raw, err_fixed) > 1e-6:
            raise RuntimeError(f"Pinocchio kinematic Hessians match no known layout (errors {err_raw}, {err_fixed})")
        _HESSIAN_FIX.append(err_fixed < err_raw)
    return _HESSIAN_FIX[0]


def frame_jacobian(model: pin.Model, data: pin.Data, *args) -> np.ndarray:
    """``pin.getFrameJacobian`` as a (6, nv) array also when nv = 1 (Pinocchio then drops the unit axis)."""
    return np.asarray(pin.getFrameJacobian(model, data, *args)).reshape(6, model.nv)


def kinematic_hessian(model: pin.Model, data: pin.Data, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
    """``T[:, j, k] = ∂J[:, j]/∂q_k`` of the frame at ``placement`` on joint ``joint_id`` (after
    ``computeJointKinematicHessians``), shape (6, nv, nv), in the layout-fixed form."""
    raw = np.asarray(pin.getFrameKinematicHessian(model, data, joint_id, placement, rf))
    nv = model.nv
    if _hessian_needs_fix():
        return raw.ravel(order="K").reshape((6, nv, nv), order="F")
    return raw.reshape((6, nv, nv))


# --------------------------------------------------------------------------------------------
# Hand
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class LoopClosure:
    """A loop-closure constraint: the origins of two frames coincide.

    ``r(q) = projection @ (p_a(q) − p_b(q)) = 0`` in world coordinates; ``projection`` (k×3) keeps
    the k independent directions (k = number of passive joints), chosen once at the reference
    configuration from the SVD of ∂(p_a − p_b)/∂ψ (the xy rows for a planar loop).
    """

    name: str
    frame_a: int
    frame_b: int
    actuated: tuple[str, ...]
    passive: tuple[str, ...]
    passive_v: np.ndarray
    reference: np.ndarray
    projection: np.ndarray


def _wrap(x):
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


class Hand:
    """A hand: a Pinocchio model plus fingers (chains to fingertip frames) and loop closures.

    Build it with :meth:`Hand.load` (bundled or example-robot-data hands by name) or
    :meth:`Hand.from_urdf`. A hand is immutable; kinematic queries take the configuration as an
    argument.

    Attributes
    ----------
    name : str
    model : pinocchio.Model
        Kinematic model (do not modify).
    fingers : dict[str, str]
        Finger name -> fingertip frame name.
    planar : bool
        True if every joint moves in the world xy plane (revolute axes ∥ z, prismatic axes ⊥ z);
        planar hands report Jacobians and stiffnesses on ``[x, y, θz]``.
    """

    def __init__(self, model: pin.Model, name: str, fingers: Mapping[str, str], *,
                 joint_order: Sequence[str] | None = None, loops: Sequence[Mapping] = (),
                 defaults: Mapping[str, float] | None = None, urdf_path: Path | None = None,
                 package_dirs: Sequence[str] | None = None):
        self.name = name
        self.model = model
        self.urdf_path = urdf_path
        self.package_dirs = list(package_dirs or [])
        self._data = model.createData()
        names = list(model.names)[1:]
        for jid in range(1, model.njoints):
            if model.joints[jid].nv != 1:
                raise URDFError(
                    f"joint {model.names[jid]!r} has {model.joints[jid].nv} degrees of freedom "
                    f"({model.joints[jid].shortname()}); pingrasp models fixed-base hands with revolute, "
                    "continuous and prismatic joints only")
        order = [n for n in (joint_order or names) if n in names]
        order += [n for n in names if n not in order]
        self._joint_order = order
        self._defaults = dict(defaults or {})
        for j in self._defaults:
            if j not in names:
                raise URDFError(f"{name}: default value given for unknown joint {j!r}")
        self.loops = tuple(self._make_loop(spec) for spec in loops)
        passive = [n for lp in self.loops for n in lp.passive]
        if len(set(passive)) != len(passive):
            raise URDFError(f"{name}: a passive joint belongs to two loop closures")
        self.passive_joint_names = tuple(n for n in order if n in passive)
        self.actuated_joint_names = tuple(n for n in order if n not in passive)
        self._act_v = np.array([self.idx_v(n) for n in self.actuated_joint_names], dtype=int)
        self._pas_v = np.array([self.idx_v(n) for n in self.passive_joint_names], dtype=int)
        # passive joints whose angle wraps (1-dof revolute; continuous joints are (cos, sin) in Pinocchio)
        self._passive_revolute = np.array(
            [model.joints[model.getJointId(n)].shortname().startswith("JointModelR")
             and model.joints[model.getJointId(n)].nq == 1 for n in self.passive_joint_names], dtype=bool)
        self.fingers = {}
        for finger, tip in fingers.items():
            self.fingers[finger] = tip
            self.frame_id(tip, what=f"fingertip of finger {finger!r}")
        self._loop_solution = {}
        if self.loops:
            self._init_loops()
        self.planar = self._detect_planar()

    # ---- construction ------------------------------------------------------------------

    @classmethod
    def load(cls, name: str) -> "Hand":
        """Load a hand by name: a bundled one (:func:`bundled_hands`) or an example-robot-data hand
        (``"allegro_right_hand"``, ``"allegro_left_hand"``, ``"finger_edu"``)."""
        path = _bundled_dir() / f"{name}.urdf"
        if path.is_file():
            return cls.from_urdf(path, name=name)
        if name in _ERD_HANDS:
            share = _erd_share()
            sub, tips = _ERD_HANDS[name]
            if share is None or not (share / "example-robot-data/robots" / sub).is_file():
                raise URDFError(f"hand {name!r} needs the example-robot-data package (pip install example-robot-data)")
            return cls.from_urdf(share / "example-robot-data/robots" / sub, fingertips=tips,
                                 package_dirs=[str(share)], name=name)
        known = ", ".join(bundled_hands() + list(_ERD_HANDS))
        raise URDFError(f"unknown hand {name!r}; known hands: {known}; or give a URDF path")

    @classmethod
    def from_urdf(cls, path, fingertips: Mapping[str, str] | None = None,
                  package_dirs: Sequence[str] | None = None, name: str | None = None) -> "Hand":
        """Build a hand from a URDF file.

        Parameters
        ----------
        path : path-like
            The URDF file (closed loops: see the module docstring).
        fingertips : dict, optional
            Finger name -> fingertip frame. Default: the file's ``<pingrasp:finger>`` elements,
            else every leaf link that follows a movable joint, named after the link.
        package_dirs : list of str, optional
            Folders that resolve ``package://`` mesh URIs (visualisation only; the kinematics
            never loads meshes).
        """
        path = Path(path)
        if not path.is_file():
            raise URDFError(f"URDF file not found: {path}")
        joints, mimic, ext_fingers, loops, defaults = _read_extensions(path)
        if mimic:
            raise URDFError(
                f"{path.name}: mimic joints are not supported ({', '.join(mimic)}); model the coupling in the "
                "joint stiffness matrix or as a <pingrasp:loop_closure>")
        model = _build_model(path)
        if fingertips is None:
            fingertips = ext_fingers or cls._detect_fingertips(model)
        if not fingertips:
            raise URDFError(f"{path.name}: no fingertips given and none detected; pass fingertips={{name: frame}}")
        return cls(model, name or model.name or path.stem, fingertips, joint_order=[j for j, _ in joints],
                   loops=loops, defaults=defaults, urdf_path=path, package_dirs=package_dirs)

    @staticmethod
    def _detect_fingertips(model: pin.Model) -> dict[str, str]:
        """Leaf BODY frames (links with no child link) below at least one movable joint."""
        parents = {model.frames[f.parentFrame].name for f in model.frames if f.parentFrame < len(model.frames)}
        tips = {}
        for f in model.frames:
            if f.type == pin.FrameType.BODY and f.parentJoint > 0:
                has_child = any(g.parentFrame == model.getFrameId(f.name) and g.type == pin.FrameType.BODY
                                for g in model.frames if g.name != f.name)
                if not has_child and f.name not in parents - {f.name}:
                    tips[f.name] = f.name
        return tips

    def _make_loop(self, spec: Mapping) -> LoopClosure:
        name = spec.get("name", f"loop{len(getattr(self, 'loops', ()))}")
        for key in ("frame_a", "frame_b", "actuated", "passive"):
            if not spec.get(key):
                raise URDFError(f"{self.name}: <pingrasp:loop_closure name={name!r}> lacks the attribute {key!r}")
        passive = tuple(spec["passive"].split())
        actuated = tuple(spec["actuated"].split())
        for j in passive + actuated:
            if not self.model.existJointName(j):
                raise URDFError(f"{self.name}: loop {name!r} names unknown joint {j!r}")
        ref = spec.get("reference")
        try:
            reference = np.array([float(v) for v in ref.split()]) if ref else np.zeros(len(passive))
        except ValueError:
            raise URDFError(f"{self.name}: loop {name!r} reference must be numbers, got {ref!r}") from None
        if reference.size != len(passive):
            raise URDFError(f"{self.name}: loop {name!r} has {len(passive)} passive joints but "
                            f"{reference.size} reference values")
        return LoopClosure(name, self.frame_id(spec["frame_a"], what=f"frame_a of loop {name!r}"),
                           self.frame_id(spec["frame_b"], what=f"frame_b of loop {name!r}"),
                           actuated, passive, np.array([self.idx_v(j) for j in passive]), reference, np.eye(3))

    def _init_loops(self):
        """Fix each loop's constraint directions and branch sign at its reference configuration."""
        values = self.default_values()
        loops = []
        for lp in self.loops:
            values[lp.passive_v] = lp.reference
            q = self._q_from_values(values)
            R = self._point_constraint_jacobian(q, lp)[:, lp.passive_v]  # 3 × k
            U, s, _ = np.linalg.svd(R)
            k = len(lp.passive)
            if s.size < k or s[k - 1] < 1e-9 * max(s[0], 1e-300):
                raise URDFError(f"{self.name}: loop {lp.name!r} is singular at its reference configuration; "
                                "its passive joints cannot be solved there (check the reference values)")
            loops.append(LoopClosure(lp.name, lp.frame_a, lp.frame_b, lp.actuated, lp.passive, lp.passive_v,
                                     lp.reference, U[:, :k].T.copy()))
        self.loops = tuple(loops)
        values = self.default_values()
        for lp in self.loops:
            values[lp.passive_v] = lp.reference
        self._reference_values = values
        R = self._constraint_jacobian(self._q_from_values(values))
        self._branch_sign = np.sign(np.linalg.det(R[:, self._pas_v]))
        self._loop_solution[None] = values.copy()

    def _detect_planar(self) -> bool:
        data = self._data
        pin.computeJointJacobians(self.model, data, self._q_from_values(self.default_values()))
        z = np.array([0.0, 0.0, 1.0])
        for jid in range(1, self.model.njoints):
            J = np.asarray(pin.getJointJacobian(self.model, data, jid, pin.WORLD)).reshape(6, -1)[:, self.model.joints[jid].idx_v]
            ang, lin = J[3:], J[:3]
            if np.linalg.norm(ang) > 1e-12:
                if np.linalg.norm(np.cross(ang, z)) > 1e-9:
                    return False
            elif abs(lin @ z) > 1e-9:
                return False
        return True

    # ---- names and indices -------------------------------------------------------------

    @property
    def finger_names(self) -> list[str]:
        """Finger names, in the order they were declared."""
        return list(self.fingers)

    def idx_v(self, joint: str) -> int:
        """Tangent-space index of a joint, by name."""
        if not self.model.existJointName(joint):
            raise InvalidGraspError(f"unknown joint {joint!r} of hand {self.name!r}; joints: "
                                    f"{', '.join(self._joint_order)}")
        return self.model.joints[self.model.getJointId(joint)].idx_v

    def frame_id(self, frame: str, what: str = "frame") -> int:
        """Pinocchio frame index of a frame name, with a readable error."""
        if not isinstance(frame, str) or not self.model.existFrame(frame):
            close = difflib.get_close_matches(str(frame), [f.name for f in self.model.frames], n=5, cutoff=0.6)
            hint = f" (did you mean {', '.join(close[:5])}?)" if close else ""
            raise InvalidGraspError(f"{what}: unknown frame {frame!r} in hand {getattr(self, 'name', '?')!r}{hint}")
        return self.model.getFrameId(frame)

    def _finger_tip(self, finger: str) -> int:
        if finger not in self.fingers:
            raise InvalidGraspError(f"unknown finger {finger!r} of hand {self.name!r}; fingers: "
                                    f"{', '.join(self.fingers)}")
        return self.model.getFrameId(self.fingers[finger])

    def chain_joints(self, joint_id: int) -> list[str]:
        """Actuated joints that move a frame on joint ``joint_id``, in actuated-joint order.

        The joints from the root to ``joint_id``; a passive joint of a loop on that chain brings in
        all the loop's actuated joints (the frame follows the whole loop)."""
        names = set()
        pending = [self.model.names[j] for j in self.model.supports[joint_id] if j > 0]
        seen = set()
        while pending:
            j = pending.pop()
            if j in seen:
                continue
            seen.add(j)
            for lp in self.loops:
                if j in lp.passive:
                    for fid in (lp.frame_a, lp.frame_b):
                        pending += [self.model.names[k] for k in self.model.supports[self.model.frames[fid].parentJoint] if k > 0]
                    pending += list(lp.actuated)
            if j not in self.passive_joint_names:
                names.add(j)
        return [n for n in self.actuated_joint_names if n in names]

    def joint_names(self, finger: str) -> list[str]:
        """Actuated joints of a finger's chain (the columns of its Jacobian), in actuated-joint order."""
        return self.chain_joints(self.model.frames[self._finger_tip(finger)].parentJoint)

    # ---- configurations ----------------------------------------------------------------

    def default_values(self) -> np.ndarray:
        """Default joint values (tangent coordinates, length nv): the URDF's ``<pingrasp:default>``,
        else 0 clipped into the joint limits."""
        v = np.zeros(self.model.nv)
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        for jid in range(1, self.model.njoints):
            jm = self.model.joints[jid]
            if jm.nq == 1 and np.isfinite(lo[jm.idx_q]) and np.isfinite(hi[jm.idx_q]) and lo[jm.idx_q] < hi[jm.idx_q]:
                v[jm.idx_v] = np.clip(0.0, lo[jm.idx_q], hi[jm.idx_q])
        for j, val in self._defaults.items():
            v[self.idx_v(j)] = val
        return v

    def _q_from_values(self, values: np.ndarray) -> np.ndarray:
        # tangent values -> configuration (continuous joints are (cos, sin) pairs in Pinocchio)
        return pin.integrate(self.model, pin.neutral(self.model), values)

    def _values_from_q(self, q: np.ndarray) -> np.ndarray:
        return pin.difference(self.model, pin.neutral(self.model), q)

    def joint_values(self, q) -> dict[str, float]:
        """Assembled joint values by name (actuated and passive) for a configuration ``q``."""
        v = self._values_from_q(self.configuration(q))
        return {n: float(v[self.idx_v(n)]) for n in self._joint_order}

    def configuration(self, q=None) -> np.ndarray:
        """Full Pinocchio configuration (nq) for ``q``, with every loop closed.

        ``q`` is a dict joint name -> value (rad or m; omitted joints take their default; passive
        values, if given, seed the loop solver), an array of ``actuated_joint_names`` values, or
        ``None`` for the default configuration.
        """
        values = self.default_values()
        seeded = False
        if q is None:
            pass
        elif isinstance(q, Mapping):
            for name, val in q.items():
                if not isinstance(name, str):
                    raise InvalidGraspError(f"q must map joint names (str) to values, got key {name!r}")
                try:
                    val = float(val)
                except (TypeError, ValueError):
                    raise InvalidGraspError(f"joint value of {name!r} must be a number, got {val!r}") from None
                if not np.isfinite(val):
                    raise InvalidGraspError(f"joint value of {name!r} is {val}")
                values[self.idx_v(name)] = val
                seeded |= name in self.passive_joint_names
        else:
            try:
                arr = np.asarray(q, dtype=float)
            except (TypeError, ValueError):
                raise InvalidGraspError(f"q must be a dict name->value or an array of numbers, got {q!r:.80}") from None
            if arr.shape != (len(self.actuated_joint_names),):
                hint = (" (a full Pinocchio configuration? pass grasp.joint_values, a dict by name)"
                        if arr.shape == (self.model.nq,) else "")
                raise InvalidGraspError(
                    f"q must be a dict name->value or an array of the {len(self.actuated_joint_names)} actuated "
                    f"joints {list(self.actuated_joint_names)}, got shape {arr.shape}{hint}")
            if not np.all(np.isfinite(arr)):
                raise InvalidGraspError("q contains NaN or infinite values")
            values[self._act_v] = arr
        if self.loops:
            values = self._close_loops(values, seeded)
        return self._q_from_values(values)

    # ---- loop closure ------------------------------------------------------------------

    def _point_constraint_jacobian(self, q: np.ndarray, lp: LoopClosure) -> np.ndarray:
        model, data = self.model, self._data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        Ja = frame_jacobian(model, data, lp.frame_a, pin.LOCAL_WORLD_ALIGNED)
        Jb = frame_jacobian(model, data, lp.frame_b, pin.LOCAL_WORLD_ALIGNED)
        return (Ja - Jb)[:3]

    def _constraint(self, q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self._data, q)
        return np.concatenate([lp.projection @ (self._data.oMf[lp.frame_a].translation
                                                - self._data.oMf[lp.frame_b].translation) for lp in self.loops])

    def _constraint_jacobian(self, q: np.ndarray) -> np.ndarray:
        """R = ∂r/∂q (n_c × nv) after computeJointJacobians at q."""
        model, data = self.model, self._data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        rows = []
        for lp in self.loops:
            Ja = frame_jacobian(model, data, lp.frame_a, pin.LOCAL_WORLD_ALIGNED)
            Jb = frame_jacobian(model, data, lp.frame_b, pin.LOCAL_WORLD_ALIGNED)
            rows.append(lp.projection @ (Ja - Jb)[:3])
        return np.vstack(rows)

    def _newton(self, values: np.ndarray, iters: int = 50) -> tuple[np.ndarray, bool]:
        pv = self._pas_v
        revolute = self._passive_revolute
        v = values.copy()
        polished = False
        for _ in range(iters):
            q = self._q_from_values(v)
            r = self._constraint(q)
            if np.abs(r).max() < 1e-12:
                if polished:  # one Newton step past the tolerance reaches round-off (quadratic convergence)
                    return v, True
                polished = True
            R = self._constraint_jacobian(q)[:, pv]
            step = np.linalg.lstsq(R, -r, rcond=None)[0]
            nrm = np.linalg.norm(step)
            if nrm > 0.5:  # damp large steps so Newton does not jump branches
                step *= 0.5 / nrm
            v[pv] += step
            v[pv[revolute]] = _wrap(v[pv[revolute]])
        q = self._q_from_values(v)
        return v, bool(np.abs(self._constraint(q)).max() < 1e-10)

    def _on_branch(self, values: np.ndarray) -> bool:
        R = self._constraint_jacobian(self._q_from_values(values))[:, self._pas_v]
        return bool(np.sign(np.linalg.det(R)) == self._branch_sign)

    def _close_loops(self, values: np.ndarray, seeded: bool) -> np.ndarray:
        start = values.copy()
        if not seeded:
            start[self._pas_v] = self._loop_solution.get(None, self._reference_values)[self._pas_v]
        sol, ok = self._newton(start)
        if not (ok and self._on_branch(sol)):
            # continuation from the reference configuration keeps the documented branch
            sol = self._reference_values.copy()
            ok = True
            for t in np.linspace(0.0, 1.0, 21)[1:]:
                target = self._reference_values + t * (values - self._reference_values)
                target[self._pas_v] = sol[self._pas_v]
                sol, ok = self._newton(target)
                if not ok:
                    break
            if not (ok and self._on_branch(sol)):
                act = {n: round(float(values[self.idx_v(n)]), 6) for lp in self.loops for n in lp.actuated}
                raise SingularConfigurationError(
                    f"hand {self.name!r}: the loop closures cannot be assembled on their reference branch at {act} "
                    "(the actuated joints are outside the loop's workspace or at a singular configuration)")
        R = self._constraint_jacobian(self._q_from_values(sol))[:, self._pas_v]
        s = np.linalg.svd(R, compute_uv=False)
        if s[-1] < 1e-8 * s[0]:
            raise SingularConfigurationError(
                f"hand {self.name!r}: the loop closure is singular at this configuration (cond {s[0] / s[-1]:.3g}); "
                "the passive joints are not determined by the actuated ones")
        self._loop_solution[None] = sol.copy()
        return sol

    # ---- kinematics --------------------------------------------------------------------

    def kinematics(self, q) -> "Kinematics":
        """Kinematic state at ``q`` (Jacobians and Hessians computed once, then cached)."""
        return Kinematics(self, self.configuration(q))

    def fingertip_jacobian(self, q, finger: str, frame: str = "world_aligned") -> np.ndarray:
        """Fingertip Jacobian J_θ (eq. 3.2), 6×m_i (planar hands: 3×m_i on [x, y, θz]).

        Columns are ``joint_names(finger)``; the point is the fingertip frame origin; axes are the
        hand base's (``"world_aligned"``, Pinocchio LOCAL_WORLD_ALIGNED) or the fingertip frame's
        (``"local"``). For closed-loop fingers the passive joints follow the loop closure (eq. 9.1 of
        notes/exact-stiffness.md: J_θ = J_q S).

        Examples
        --------
        >>> hand = Hand.load("five_bar")
        >>> import math
        >>> J = hand.fingertip_jacobian({"left_theta1": math.pi / 2, "left_theta2": math.pi / 4}, "left")
        >>> J[:2].round(4).tolist()   # thesis A.8 (rows x, y)
        [[-0.0843, -0.0167], [-0.0644, 0.0976]]
        """
        fid = self._finger_tip(finger)
        kin = self.kinematics(q)
        cols = [self.actuated_joint_names.index(n) for n in self.joint_names(finger)]
        J = kin.frame_jacobian(self.model.frames[fid].parentJoint, self.model.frames[fid].placement,
                               _reference_frame(frame))[:, cols]
        return J[_PLANAR_ROWS] if self.planar else J

    def fingertip_jacobian_derivative(self, q, finger: str, frame: str = "world_aligned") -> np.ndarray:
        """∂J_θ/∂θ of :meth:`fingertip_jacobian`: array (6, m_i, m_i) (planar: (3, m_i, m_i)) with
        ``[:, j, k] = ∂J[:, j]/∂θ_k``, the total derivative through loop closures (eq. 9.2 of
        notes/exact-stiffness.md; thesis eq. 3.57 uses it for ΔJ_θ)."""
        fid = self._finger_tip(finger)
        kin = self.kinematics(q)
        cols = [self.actuated_joint_names.index(n) for n in self.joint_names(finger)]
        dJ = kin.frame_jacobian_derivative(self.model.frames[fid].parentJoint, self.model.frames[fid].placement,
                                           _reference_frame(frame))[:, cols][:, :, cols]
        return dJ[_PLANAR_ROWS] if self.planar else dJ

    def __repr__(self) -> str:
        loops = f", {len(self.loops)} loop closures" if self.loops else ""
        return (f"Hand({self.name!r}, fingers={self.finger_names}, {len(self.actuated_joint_names)} actuated "
                f"joints{loops}{', planar' if self.planar else ''})")


def _reference_frame(frame: str):
    try:
        return {"world_aligned": pin.LOCAL_WORLD_ALIGNED, "local": pin.LOCAL}[frame]
    except (KeyError, TypeError):
        raise InvalidGraspError(f"frame must be 'world_aligned' or 'local', got {frame!r}") from None


class Kinematics:
    """First- and second-order kinematics of a hand at one assembled configuration.

    Runs Pinocchio's ``computeJointJacobians`` and ``computeJointKinematicHessians`` once and
    maps joint-space quantities to the actuated joints through the loop closures:
    ``S = ∂q/∂θ`` (nv × n_a) and ``∂S/∂θ`` (notes/exact-stiffness.md eqs. 9.1–9.2).
    """

    def __init__(self, hand: Hand, q: np.ndarray, second_order: bool = True, data: pin.Data | None = None):
        self.hand = hand
        self.second_order = second_order
        self.q = np.array(q, dtype=float)
        self.q.flags.writeable = False
        model = hand.model
        self.data = data = model.createData() if data is None else data
        pin.computeJointJacobians(model, data, self.q)
        pin.updateFramePlacements(model, data)
        if second_order or hand.loops:
            pin.computeJointKinematicHessians(model, data)
        nv, na = model.nv, len(hand._act_v)
        S = np.zeros((nv, na))
        S[hand._act_v, np.arange(na)] = 1.0
        self.loop_force_map = None
        if hand.loops:
            R, hess = [], []
            for lp in hand.loops:
                Ja = frame_jacobian(model, data, lp.frame_a, pin.LOCAL_WORLD_ALIGNED)
                Jb = frame_jacobian(model, data, lp.frame_b, pin.LOCAL_WORLD_ALIGNED)
                fa, fb = model.frames[lp.frame_a], model.frames[lp.frame_b]
                Ta = kinematic_hessian(model, data, fa.parentJoint, fa.placement, pin.LOCAL_WORLD_ALIGNED)
                Tb = kinematic_hessian(model, data, fb.parentJoint, fb.placement, pin.LOCAL_WORLD_ALIGNED)
                R.append(lp.projection @ (Ja - Jb)[:3])
                hess.append(np.einsum("ca,ajk->cjk", lp.projection, (Ta - Tb)[:3]))
            R = np.vstack(R)
            self.constraint_hessian = np.concatenate(hess)  # ∇²r, (n_c, nv, nv), symmetric in (j, k)
            Rp = R[:, hand._pas_v]
            self.R_passive_inv = np.linalg.inv(Rp)
            S[hand._pas_v] = -self.R_passive_inv @ R[:, hand._act_v]
            # ∂²ψ/∂θ_j∂θ_k = −R_ψ⁻¹ S_jᵀ ∇²r S_k  (eq. 9.1)
            d2psi = -np.einsum("pc,cab,aj,bk->pjk", self.R_passive_inv, self.constraint_hessian, S, S)
            dS = np.zeros((nv, na, na))
            dS[hand._pas_v] = d2psi
            self.dS = dS
        else:
            self.dS = None
        self.S = S

    def placement(self, joint_id: int, placement: pin.SE3) -> pin.SE3:
        """World pose of a frame rigidly attached to a joint."""
        return self.data.oMi[joint_id] * placement

    def frame_jacobian_q(self, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
        """6 × nv Jacobian over all joints (no loop closure)."""
        return frame_jacobian(self.hand.model, self.data, joint_id, placement, rf)

    def frame_hessian_q(self, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
        """(6, nv, nv) kinematic Hessian over all joints, ``T[:, j, k] = ∂J[:, j]/∂q_k``."""
        return kinematic_hessian(self.hand.model, self.data, joint_id, placement, rf)

    def frame_jacobian(self, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
        """6 × n_a Jacobian over the actuated joints, through the loop closures (J_q S)."""
        return self.frame_jacobian_q(joint_id, placement, rf) @ self.S

    def frame_jacobian_derivative(self, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
        """(6, n_a, n_a): ∂(J_q S)[:, j]/∂θ_k = Σ_b T[:, :, b] S_bk S + J_q ∂S/∂θ_k (eq. 9.2)."""
        T = self.frame_hessian_q(joint_id, placement, rf)
        S = self.S
        dJ = np.einsum("acb,cj,bk->ajk", T, S, S, optimize=True)
        if self.dS is not None:
            dJ += np.einsum("ac,cjk->ajk", self.frame_jacobian_q(joint_id, placement, rf), self.dS)
        return dJ
