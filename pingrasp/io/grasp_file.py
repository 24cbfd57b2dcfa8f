"""Grasp files: a grasp described in YAML (JSON is valid YAML).

```yaml
hand: jpl                      # bundled or example-robot-data name, or
                               # {urdf: path (relative to this file), fingertips: {finger: frame}, package_dirs: [..]}
q: {f1_j2: 0.5236}             # radians, by joint name; omitted joints take the hand's default
object: {position: [0, 0, 0.07], rpy: [0, 0, 0]}   # B in O; or {matrix: 4x4}
contacts:
  - {finger: f1, kind: soft, point: [..], normal: [..], tangent: [..], force: [fl, fm, fn, mn],
     mu: 0.7, m_max: 0.007, structural_compliance: {diag: [..]}}
  - {frame: link_2.0, kind: point, force: [fl, fm, fn]}
joint_stiffness: {diag: [..]}  # or {matrix: [[..]]} in grasp.joint_names order, or {by_joint: {name: k}}
characteristic_length: 0.1     # r_c (m), optional
target: {K_e: [[..]], scaled: true, coupling: full}  # optional, for `pingrasp synthesize`
```

``rpy`` is roll–pitch–yaw in radians, R = Rz(yaw) Ry(pitch) Rx(roll). ``structural_compliance`` is
``{diag: [6]}``, ``{matrix: 6x6}`` (planar: 3 / 3x3 on [l, n, ω]) in fingertip (= contact)
coordinates, or a component model (thesis eq. 3.19)::

    structural_compliance:
      joints: {f1_j2: 3.1e-5}                      # cable/joint compliance, rad/(N·m)
      links: [{frame: f1_link2, beam: {length: 0.05, E: 7e10, area: 2e-5, I: 3e-11}},
              {frame: f1_link3, diag: [..]}]      # or matrix: 6x6, at that frame (x along the link)
      tip: {diag: [..]}                            # or matrix

Every problem raises :class:`~pingrasp.errors.GraspFileError` naming the file and the field, e.g.
``grasp.yaml: contacts[1].force: must have the 3 components (f_l, f_m, f_n) of a point contact, got 4``.
Unknown keys are errors, with a did-you-mean hint. Numbers may be written ``1e-4`` (YAML 1.1 would
read that as a string; it is accepted here).
"""

from __future__ import annotations

import difflib
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from ..compliance import StructuralCompliance, beam_compliance
from ..contacts import CONTACT_KINDS, Contact, component_names
from ..errors import GraspFileError, PingraspError
from ..grasp import Grasp
from ..hand import Hand
from .fields import FieldReader, describe
from .files import input_path, read_bounded
from .yaml_lines import MAX_BYTES, parse_yaml

__all__ = ["GraspFile", "Target", "load_grasp", "read_grasp_file", "grasp_from_dict", "parse_target", "read_text",
           "COUPLINGS"]

COUPLINGS = ("none", "intra", "full")

_TOP_KEYS = ("hand", "q", "object", "contacts", "joint_stiffness", "characteristic_length", "target",
             "name", "description")
_HAND_KEYS = ("urdf", "fingertips", "package_dirs", "name")
_OBJECT_KEYS = ("position", "rpy", "matrix")
_CONTACT_KEYS = ("finger", "frame", "kind", "point", "normal", "tangent", "force", "mu", "m_max",
                 "structural_compliance", "name")
_COMPONENT_KEYS = ("joints", "links", "tip")
_LINK_KEYS = ("frame", "matrix", "diag", "beam")
_BEAM_KEYS = ("length", "E", "area", "I", "G", "J_torsion", "poisson")
_TARGET_KEYS = ("K_e", "scaled", "coupling")


# --------------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Target:
    """A desired object stiffness for synthesis (the ``target:`` block).

    Attributes
    ----------
    K_e : ndarray
        The matrix as written in the file (scaled by r_c when ``scaled``).
    scaled : bool
        ``K_e`` is K† = S K Sᵀ (docs/conventions.md), all entries in N/m.
    coupling : str or None
        ``"none"``, ``"intra"``, ``"full"`` or None (not given).
    r_c : float or None
        The characteristic length used to unscale (required when ``scaled``).
    """

    K_e: np.ndarray
    scaled: bool = False
    coupling: str | None = None
    r_c: float | None = None

    @property
    def K_desired(self) -> np.ndarray:
        """The desired K_e unscaled, in B coordinates (what :func:`pingrasp.synthesize` takes)."""
        if not self.scaled:
            return np.array(self.K_e)
        from ..analysis import unscaled
        return unscaled(self.K_e, self.r_c)


@dataclass(frozen=True)
class GraspFile:
    """Everything a grasp file holds: the grasp and the optional synthesis inputs."""

    grasp: Grasp
    characteristic_length: float | None = None
    target: Target | None = None
    path: Path | None = None
    name: str | None = None
    description: str | None = None


# --------------------------------------------------------------------------------------------
# YAML with line numbers
# --------------------------------------------------------------------------------------------

# --------------------------------------------------------------------------------------------
# the parser
# --------------------------------------------------------------------------------------------

class _Parser(FieldReader):
    """The sections of a grasp file."""

    def _resolve(self, p, path) -> Path:
        try:
            p = input_path(p, "file")
        except GraspFileError as exc:
            raise self.error(path, str(exc)) from None
        try:
            p = p.expanduser()
        except RuntimeError:   # ~user of an unknown user: keep the path as written
            pass
        return p if p.is_absolute() else self.base_dir / p

    # ---- sections ----------------------------------------------------------------------

    def hand(self, value, path=("hand",)) -> Hand:
        if isinstance(value, str):
            try:
                return _load_hand_by_name(value)
            except PingraspError as exc:
                raise self.error(path, str(exc)) from None
        self.mapping(value, path, _HAND_KEYS, required=("urdf",))
        urdf = self._resolve(self.string(value["urdf"], path + ("urdf",)), path + ("urdf",))
        try:
            found, exists = urdf.is_file(), urdf.exists()
        except OSError:   # a name too long for the file system, a symlink loop
            found = exists = False
        if not found:
            what = "is not a regular file (a directory, FIFO or device)" if exists else "not found"
            raise self.error(path + ("urdf",), f"URDF file {what}: {str(urdf)[:300]}")
        tips = value.get("fingertips")
        if tips is not None:
            if not isinstance(tips, Mapping):
                raise self.error(path + ("fingertips",), f"must be a mapping finger name -> frame name, "
                                                         f"got {describe(tips)}")
            tips = {str(k): self.string(v, path + ("fingertips", k)) for k, v in tips.items()}
            if not tips:
                raise self.error(path + ("fingertips",), "must name at least one finger")
        dirs = value.get("package_dirs")
        if dirs is not None:
            if isinstance(dirs, str):
                dirs = [dirs]
            if not isinstance(dirs, list):
                raise self.error(path + ("package_dirs",), f"must be a list of folders, got {describe(dirs)}")
            dirs = [str(self._resolve(self.string(d, path + ("package_dirs", i)), path + ("package_dirs", i)))
                    for i, d in enumerate(dirs)]
        name = value.get("name")
        if name is not None:
            name = self.string(name, path + ("name",))
        try:
            return Hand.from_urdf(urdf, fingertips=tips, package_dirs=dirs, name=name)
        except PingraspError as exc:
            raise self.error(path, str(exc)) from None

    def q(self, value, hand: Hand, path=("q",)) -> dict:
        if value is None:
            return {}
        if isinstance(value, list):
            names = hand.actuated_joint_names
            vals = self.vector(value, path, len(names), f" (the actuated joints {', '.join(names)})")
            return dict(zip(names, vals))
        if not isinstance(value, Mapping):
            raise self.error(path, f"must be a mapping joint name -> value (rad), got {describe(value)}")
        joints = [n for n in hand.model.names[1:]]
        out = {}
        for k, v in value.items():
            if k not in joints:
                close = difflib.get_close_matches(str(k), joints, n=1, cutoff=0.6)
                hint = f" (did you mean {close[0]!r}?)" if close else f"; joints: {', '.join(joints)}"
                raise self.error(path + (k,), f"unknown joint {k!r} of hand {hand.name!r}{hint}")
            out[k] = self.number(v, path + (k,))
        return out

    def object_pose(self, value, planar: bool, path=("object",)) -> np.ndarray:
        X = np.eye(4)
        if value is None:
            return X
        self.mapping(value, path, _OBJECT_KEYS)
        if "matrix" in value:
            if "position" in value or "rpy" in value:
                raise self.error(path, "give either matrix or position/rpy, not both")
            M = self.matrix(value["matrix"], path + ("matrix",), 4)
            R = M[:3, :3]
            if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
                raise self.error(path + ("matrix",), "the upper-left 3x3 block must be a rotation (orthonormal, det +1)")
            if np.abs(M[3] - [0, 0, 0, 1]).max() > 1e-9:
                raise self.error(path + ("matrix",), f"the last row must be [0, 0, 0, 1], got {M[3].tolist()}")
            X = M
        else:
            if "position" in value:
                p = self.vector(value["position"], path + ("position",), (2, 3) if planar else 3)
                X[:len(p), 3] = p
            if "rpy" in value:
                import pinocchio as pin
                rpy = self.vector(value["rpy"], path + ("rpy",), 3, " (roll, pitch, yaw in radians)")
                X[:3, :3] = pin.rpy.rpyToMatrix(*rpy)
        if planar and abs(X[2, 2] - 1) > 1e-9:
            raise self.error(path, "the hand is planar (xy plane): the object may only rotate about z "
                                   "(rpy: [0, 0, yaw])")
        return X

    def contacts(self, value, hand: Hand, path=("contacts",)) -> list[Contact]:
        if not isinstance(value, list) or not value:
            raise self.error(path, f"must be a non-empty list of contacts, got {describe(value)}")
        return [self.contact(c, hand, path + (i,)) for i, c in enumerate(value)]

    def contact(self, value, hand: Hand, path) -> Contact:
        self.mapping(value, path, _CONTACT_KEYS)
        planar = hand.planar
        finger, frame = value.get("finger"), value.get("frame")
        if (finger is None) == (frame is None):
            raise self.error(path, "give exactly one of finger (a fingertip) or frame (any link frame)")
        if finger is not None:
            finger = self.string(str(finger) if isinstance(finger, (int, float)) else finger, path + ("finger",))
            if finger not in hand.fingers:
                close = difflib.get_close_matches(finger, hand.finger_names, n=1, cutoff=0.5)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise self.error(path + ("finger",), f"unknown finger {finger!r} of hand {hand.name!r}{hint}; "
                                                     f"fingers: {', '.join(hand.finger_names)}")
            joint_id = hand.model.frames[hand.model.getFrameId(hand.fingers[finger])].parentJoint
        else:
            frame = self.string(frame, path + ("frame",))
            if not hand.model.existFrame(frame):
                names = [f.name for f in hand.model.frames]
                close = difflib.get_close_matches(frame, names, n=3, cutoff=0.6)
                hint = f" (did you mean {', '.join(map(repr, close))}?)" if close else ""
                raise self.error(path + ("frame",), f"unknown frame {frame!r} in hand {hand.name!r}{hint}")
            joint_id = hand.model.frames[hand.model.getFrameId(frame)].parentJoint
        chain = hand.chain_joints(joint_id)
        if not chain:
            raise self.error(path, "the contact is on a link that no actuated joint moves")
        kind = value.get("kind", "point")
        if kind not in CONTACT_KINDS:
            close = difflib.get_close_matches(str(kind), CONTACT_KINDS, n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise self.error(path + ("kind",), f"must be one of {', '.join(CONTACT_KINDS)}, got {kind!r}{hint}")
        dim = (2, 3) if planar else 3
        point = normal = tangent = force = None
        if value.get("point") is not None:
            point = self.vector(value["point"], path + ("point",), dim)
        if value.get("normal") is not None:
            normal = self.vector(value["normal"], path + ("normal",), dim)
            if np.linalg.norm(normal) < 1e-12:
                raise self.error(path + ("normal",), "must be non-zero (the direction into the object)")
            if planar and normal.size == 3 and abs(normal[2]) > 1e-9 * np.linalg.norm(normal):
                raise self.error(path + ("normal",), "a planar contact's normal must lie in the xy plane")
        elif planar:
            raise self.error(path, "missing required key 'normal' (a planar contact needs its normal, a 2-vector)")
        if value.get("tangent") is not None:
            if planar:
                raise self.error(path + ("tangent",), "a planar contact's tangent is fixed (l = (n_y, -n_x)); "
                                                      "remove it")
            tangent = self.vector(value["tangent"], path + ("tangent",), 3)
            n = normal if normal is not None else None
            if n is not None:
                t = tangent - (tangent @ n) / (n @ n) * n
                if np.linalg.norm(t) < 1e-9 * max(np.linalg.norm(tangent), 1e-300):
                    raise self.error(path + ("tangent",), "is parallel to the normal")
        if value.get("force") is not None:
            names = component_names(kind, planar)
            f = value["force"]
            if not isinstance(f, list):
                raise self.error(path + ("force",), f"must be a list of the {len(names)} components "
                                                    f"({', '.join(names)}), got {describe(f)}")
            if len(f) != len(names):
                comp = "component" if len(names) == 1 else "components"
                raise self.error(path + ("force",),
                                 f"must have the {len(names)} {comp} ({', '.join(names)}) of "
                                 f"a {kind}{' planar' if planar else ''} contact, got {len(f)}")
            force = self.vector(f, path + ("force",), len(names))
        mu = m_max = None
        if value.get("mu") is not None:
            mu = self.number(value["mu"], path + ("mu",), nonnegative=True)
        if value.get("m_max") is not None:
            m_max = self.number(value["m_max"], path + ("m_max",), nonnegative=True)
        Cs = None
        if value.get("structural_compliance") is not None:
            Cs = self.structural_compliance(value["structural_compliance"], hand, chain,
                                            path + ("structural_compliance",))
        name = value.get("name")
        if name is not None:
            name = self.string(str(name), path + ("name",))
        try:
            return Contact(finger=finger, frame=frame, kind=kind, point=point, normal=normal, tangent=tangent,
                           force=force, mu=mu, m_max=m_max, structural_compliance=Cs, name=name)
        except PingraspError as exc:
            raise self.error(path, str(exc)) from None

    def structural_compliance(self, value, hand, chain, path):
        n = 3 if hand.planar else 6
        if isinstance(value, Mapping) and any(k in value for k in _COMPONENT_KEYS):
            if hand.planar:
                raise self.error(path, "component models (joints/links/tip) are for spatial hands; give "
                                       "{diag: [l, n, w]} or {matrix: 3x3} for a planar contact")
            self.mapping(value, path, _COMPONENT_KEYS)
            joints = {}
            if value.get("joints") is not None:
                jv = value["joints"]
                if not isinstance(jv, Mapping):
                    raise self.error(path + ("joints",), f"must be a mapping joint name -> compliance, "
                                                         f"got {describe(jv)}")
                for k, c in jv.items():
                    if k not in chain:
                        raise self.error(path + ("joints", k), f"joint {k!r} does not move this contact "
                                                               f"(its joints: {', '.join(chain)})")
                    joints[k] = self.number(c, path + ("joints", k), nonnegative=True)
            links = []
            if value.get("links") is not None:
                lv = value["links"]
                if not isinstance(lv, list):
                    raise self.error(path + ("links",), f"must be a list of {{frame, matrix|diag|beam}}, "
                                                        f"got {describe(lv)}")
                for i, link in enumerate(lv):
                    p = path + ("links", i)
                    self.mapping(link, p, _LINK_KEYS, required=("frame",))
                    frame = self.string(link["frame"], p + ("frame",))
                    if not hand.model.existFrame(frame):
                        names = [f.name for f in hand.model.frames]
                        close = difflib.get_close_matches(frame, names, n=3, cutoff=0.6)
                        hint = f" (did you mean {', '.join(map(repr, close))}?)" if close else ""
                        raise self.error(p + ("frame",), f"unknown frame {frame!r} in hand {hand.name!r}{hint}")
                    given = [k for k in ("matrix", "diag", "beam") if k in link]
                    if len(given) != 1:
                        raise self.error(p, "give exactly one of matrix, diag or beam")
                    if given[0] == "beam":
                        b = self.mapping(link["beam"], p + ("beam",), _BEAM_KEYS, required=("length", "E", "area", "I"))
                        kw = {k: self.number(b[k], p + ("beam", k), positive=(k != "poisson")) for k in b}
                        try:
                            C = beam_compliance(**kw)
                        except PingraspError as exc:
                            raise self.error(p + ("beam",), str(exc)) from None
                    else:
                        C = self.square({given[0]: link[given[0]]}, p, 6, "psd")
                    links.append((frame, C))
            tip = None
            if value.get("tip") is not None:
                tip = self.square(value["tip"], path + ("tip",), 6, "psd")
            return StructuralCompliance(joints=joints, links=tuple(links), tip=tip)
        what = " (l, n, w of a planar contact)" if hand.planar else " (F_i coordinates)"
        return self.square(value, path, n, "psd", what=what)

    def joint_stiffness(self, value, joint_names, path=("joint_stiffness",)) -> np.ndarray:
        m = len(joint_names)
        order = f" (grasp.joint_names: {', '.join(joint_names)})"
        if isinstance(value, Mapping) and "by_joint" in value:
            self.mapping(value, path, ("by_joint",))
            bj = value["by_joint"]
            p = path + ("by_joint",)
            if not isinstance(bj, Mapping):
                raise self.error(p, f"must be a mapping joint name -> stiffness, got {describe(bj)}")
            for k in bj:
                if k not in joint_names:
                    close = difflib.get_close_matches(str(k), joint_names, n=1, cutoff=0.6)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    raise self.error(p + (k,), f"joint {k!r} is not a joint of this grasp{hint}{order}")
            missing = [j for j in joint_names if j not in bj]
            if missing:
                raise self.error(p, f"missing the stiffness of {', '.join(missing)}{order}")
            d = [self.number(bj[j], p + (j,), positive=True) for j in joint_names]
            return np.diag(d)
        if value is None:
            raise self.error((), f"missing required key 'joint_stiffness'{order}")
        return self.square(value, path, m, "pd", what=order)

    def target(self, value, r_c, n, path=("target",)) -> Target:
        self.mapping(value, path, _TARGET_KEYS, required=("K_e",))
        scaled = value.get("scaled", False)
        if not isinstance(scaled, bool):
            raise self.error(path + ("scaled",), f"must be true or false, got {describe(scaled)}")
        if scaled and r_c is None:
            raise self.error(path + ("scaled",), "a scaled target needs characteristic_length (r_c)")
        coupling = value.get("coupling")
        if coupling is not None and coupling not in COUPLINGS:
            raise self.error(path + ("coupling",), f"must be one of {', '.join(COUPLINGS)}, got {coupling!r}")
        K = self.square(value["K_e"], path + ("K_e",), n, None)
        return Target(K_e=K, scaled=scaled, coupling=coupling, r_c=r_c)


_HAND_CACHE: dict[str, Hand] = {}


def _load_hand_by_name(name: str) -> Hand:
    # hands are immutable (no hidden state): one per name can be shared between grasp files and threads
    hand = _HAND_CACHE.get(name)
    if hand is None:
        hand = _HAND_CACHE.setdefault(name, Hand.load(name))
    return hand


def _grasp_joint_names(hand: Hand, contacts) -> list[str]:
    chain = set()
    for c in contacts:
        fid = hand.finger_frame_id(c.finger) if c.finger is not None else hand.frame_id(c.frame)
        chain.update(hand.chain_joints(hand.model.frames[fid].parentJoint))
    return [n for n in hand.actuated_joint_names if n in chain]


# --------------------------------------------------------------------------------------------
# entry points
# --------------------------------------------------------------------------------------------

def _build(data, base_dir: Path, source: str, path: Path | None = None) -> GraspFile:
    P = _Parser(source, data, Path(base_dir))
    if data is None:
        raise GraspFileError(f"{source}: the file is empty; it needs hand, contacts and joint_stiffness")
    P.mapping(data, (), _TOP_KEYS, required=("hand", "contacts"))
    hand = P.hand(data["hand"])
    q = P.q(data.get("q"), hand)
    X = P.object_pose(data.get("object"), hand.planar)
    contacts = P.contacts(data["contacts"], hand)
    joint_names = _grasp_joint_names(hand, contacts)
    K = P.joint_stiffness(data.get("joint_stiffness"), joint_names)
    r_c = None
    if data.get("characteristic_length") is not None:
        r_c = P.number(data["characteristic_length"], ("characteristic_length",), positive=True)
    target = None
    if data.get("target") is not None:
        target = P.target(data["target"], r_c, 3 if hand.planar else 6)
    name = None if data.get("name") is None else P.string(data["name"], ("name",))
    desc = None if data.get("description") is None else P.string(data["description"], ("description",))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            grasp = Grasp(hand, q, X, contacts, K)
        except PingraspError as exc:
            raise GraspFileError(f"{source}: {exc}") from None
    for w in caught:  # re-issue with the file name, once each
        warnings.warn(f"{source}: {w.message}", w.category, stacklevel=3)
    return GraspFile(grasp=grasp, characteristic_length=r_c, target=target, path=path,
                     name=name, description=desc)


def grasp_from_dict(data, base_dir=".", source: str = "<grasp>") -> Grasp:
    """A :class:`~pingrasp.grasp.Grasp` from an already-parsed grasp description (see the module doc).

    ``base_dir`` resolves relative URDF paths; ``source`` prefixes error messages."""
    return _build(data, Path(base_dir), source).grasp


def parse_grasp_dict(data, base_dir=".", source: str = "<grasp>") -> GraspFile:
    """Like :func:`grasp_from_dict`, returning the whole :class:`GraspFile`."""
    return _build(data, Path(base_dir), source)


def read_text(path, what: str = "grasp file") -> str:
    """The text of a grasp, target or slide file: a regular UTF-8 file of at most :data:`MAX_BYTES` bytes
    (:func:`pingrasp.io.files.read_bounded`); anything else is a :class:`GraspFileError`."""
    data = read_bounded(path, MAX_BYTES, what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GraspFileError(f"{path}: not a text (UTF-8) file: {exc.reason} at byte {exc.start}") from None


def read_grasp_file(path) -> GraspFile:
    """Read a grasp file: the grasp plus ``characteristic_length`` and ``target`` (for synthesis)."""
    path = input_path(path)
    text = read_text(path)
    data = parse_yaml(text, path.name)
    return _build(data, path.resolve().parent, path.name, path)


def load_grasp(path) -> Grasp:
    r"""A YAML (or JSON) grasp file -> :class:`~pingrasp.grasp.Grasp`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> text = ("hand: five_bar\ncontacts: [{finger: left, kind: point, normal: [0, 1]}]\n"
    ...         "joint_stiffness: {diag: [1.43, 1.51]}\n")
    >>> with tempfile.TemporaryDirectory() as d:
    ...     (pathlib.Path(d) / "g.yaml").write_text(text)
    ...     load_grasp(pathlib.Path(d) / "g.yaml").joint_names
    109
    ('left_theta1', 'left_theta2')

    Raises
    ------
    GraspFileError
        Missing file, YAML syntax error (with its line), or any invalid field (named, with its line).
    """
    return read_grasp_file(path).grasp


def parse_target(path, n: int, r_c: float | None = None) -> Target:
    """Read a target file: a YAML with a ``target:`` block (or the block's keys at the top level).

    ``n`` is the stiffness size (6, planar 3); ``r_c`` the grasp's characteristic length, used
    unless the file gives its own ``characteristic_length``."""
    path = input_path(path, "target file")
    data = parse_yaml(read_text(path, "target file"), path.name)
    P = _Parser(path.name, data, path.resolve().parent)
    if data is None:
        raise GraspFileError(f"{path.name}: the file is empty; it needs a target: {{K_e: ..}} block")
    if isinstance(data, Mapping) and "target" in data:
        P.mapping(data, (), _TOP_KEYS)
        if data.get("characteristic_length") is not None:
            r_c = P.number(data["characteristic_length"], ("characteristic_length",), positive=True)
        return P.target(data["target"], r_c, n)
    return P.target(data, r_c, n, path=())
