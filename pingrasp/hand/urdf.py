"""Reading URDF files: the checks pingrasp makes before Pinocchio sees a file, urdfdom's own error messages,
and the ``pingrasp:`` extension elements.

Pinocchio's URDF parser (urdfdom) reports its reasons on C-level stderr, not in the exception, and crashes the
interpreter on some malformed trees (a kinematic cycle). So the XML is read once with lxml first:
:func:`read_urdf` checks the tree (every joint names existing, distinct parent and child links; every link has
at most one parent; no cycle; a single root), the joint axes and the extension elements, and returns a
:class:`UrdfDescription`; only then :func:`build_model` hands the file to Pinocchio, capturing urdfdom's
messages into the :class:`~pingrasp.errors.URDFError`.

Extension elements (namespace ``urn:pingrasp:urdf``, ignored by every other URDF reader)::

    <robot name="..." xmlns:pingrasp="urn:pingrasp:urdf">
      <pingrasp:finger name="left" tip="left_fingertip"/>
      <pingrasp:loop_closure name="left" frame_a="left_link4_j4" frame_b="left_link3_j4"
                             actuated="left_theta1 left_theta2" passive="left_psi1 left_psi2" reference="0.1 1.2"/>
      <pingrasp:default joint="left_theta1" value="1.5708"/>
      <pingrasp:planar/>   <!-- optional: a planar hand, reported on [x, y, θz] -->
    </robot>
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import tempfile
import threading
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import pinocchio as pin
from lxml import etree

from ..errors import URDFError, URDFWarning
from ..io.arguments import MAX_MAGNITUDE
from .transmissions import read_transmissions
from .xacro_input import expand_xacro, is_xacro

__all__ = ["PINGRASP_URDF_NS", "UrdfDescription", "read_urdf", "build_model", "capture_c_stderr", "MAX_URDF_BYTES",
           "MAX_JOINTS", "MAX_MOVABLE_JOINTS", "MAX_AXIS_NORM"]

PINGRASP_URDF_NS = "urn:pingrasp:urdf"
_NS = {"pg": PINGRASP_URDF_NS}

#: Largest URDF file read (the biggest example-robot-data URDF is under 1 MB; meshes are separate files).
MAX_URDF_BYTES = 50_000_000
#: Most ``<joint>`` elements of any type (fixed joints become frames: cheap).
MAX_JOINTS = 2_000
#: Most movable joints (revolute, continuous, prismatic, planar, floating). ``pin.Model.createData`` costs time
#: and memory cubic in the number of joints (measured on a serial chain: 0.6 s and 0.5 GB at 200 joints, 6 s
#: and 4 GB at 400, 19.6 GB reported at 1000); a hand has tens of joints and the largest example-robot-data
#: robot (TIAGo) 101, so 200 keeps every real robot and bounds a hostile file to about a second and 0.6 GB.
MAX_MOVABLE_JOINTS = 200
#: Largest joint-axis norm: Pinocchio normalises the axis with a squared norm, which overflows to inf above
#: ~1e154 and turns the axis into zeros (an all-zero Jacobian column).
MAX_AXIS_NORM = 1e100
_MOVABLE = ("revolute", "continuous", "prismatic", "planar", "floating")


@dataclass(frozen=True)
class UrdfDescription:
    """What pingrasp reads from a URDF file besides the kinematics that Pinocchio builds.

    Attributes
    ----------
    path : Path
    robot_name : str
    joint_order : tuple of str
        Joint names in file order (Pinocchio reorders them; pingrasp's actuated order is this one).
    joint_types : dict
        Joint name -> URDF type.
    mimic : dict
        Follower joint name -> (leader, multiplier, offset) for ``<mimic>`` tags on movable joints.
    fingers : dict
        Finger name -> tip frame from ``<pingrasp:finger>``.
    loops : tuple of dict
        Attributes of each ``<pingrasp:loop_closure>``.
    defaults : dict
        Joint name -> default value from ``<pingrasp:default>``.
    joint_links : dict
        Joint name -> (parent link, child link).
    planar : bool
        The file declares ``<pingrasp:planar/>`` (a planar hand in the world xy plane).
    transmissions : tuple of Transmission
        The ``<transmission>`` elements (:mod:`pingrasp.hand.transmissions`).
    """

    path: Path
    robot_name: str
    joint_order: tuple
    joint_types: dict
    mimic: dict = field(default_factory=dict)
    fingers: dict = field(default_factory=dict)
    loops: tuple = ()
    defaults: dict = field(default_factory=dict)
    joint_links: dict = field(default_factory=dict)
    planar: bool = False
    transmissions: tuple = ()

    def joints_below(self, link: str) -> set[str]:
        """Names of the joints downstream of ``link`` (in the subtree it is the root of)."""
        children: dict[str, list] = {}
        for j, (p, c) in self.joint_links.items():
            children.setdefault(p, []).append((j, c))
        out, pending = set(), [link]
        while pending:
            for j, c in children.get(pending.pop(), []):
                out.add(j)
                pending.append(c)
        return out


def _number(text, what: str, path: Path) -> float:
    try:
        val = float(text)
    except (TypeError, ValueError):
        raise URDFError(f"{path.name}: {what} must be a number, got {text!r}") from None
    if not math.isfinite(val):
        raise URDFError(f"{path.name}: {what} must be finite, got {text!r}")
    return val


def _check_tree(root, path: Path) -> None:
    """One parent per link, distinct parent and child, existing links, no cycle (before Pinocchio sees it)."""
    links = [ln.get("name") for ln in root.findall("link")]
    link_set = set(links)
    parent_of: dict[str, str] = {}
    for j in root.findall("joint"):
        name = j.get("name")
        parent, child = j.find("parent"), j.find("child")
        p = parent.get("link") if parent is not None else None
        c = child.get("link") if child is not None else None
        if not p or not c:
            raise URDFError(f"{path.name}: joint {name!r} needs <parent link=...> and <child link=...>")
        for role, ln in (("parent", p), ("child", c)):
            if ln not in link_set:
                raise URDFError(f"{path.name}: the {role} link {ln!r} of joint {name!r} is not defined")
        if p == c:
            raise URDFError(f"{path.name}: joint {name!r} has the same parent and child link {p!r}")
        if c in parent_of:
            raise URDFError(f"{path.name}: link {c!r} has two parent joints (the second is {name!r}); a URDF is a "
                            "tree: write a closed loop as the open tree plus a <pingrasp:loop_closure>")
        parent_of[c] = p
    for start in parent_of:  # follow the parents: a cycle revisits a link
        seen, ln = {start}, parent_of[start]
        while ln in parent_of:
            if ln in seen:
                raise URDFError(f"{path.name}: the joints form a kinematic cycle through link {ln!r}; a URDF is a "
                                "tree: cut the loop and add a <pingrasp:loop_closure>")
            seen.add(ln)
            ln = parent_of[ln]


def _check_axes(root, path: Path) -> None:
    for j in root.findall("joint"):
        if j.get("type") in ("revolute", "continuous", "prismatic"):
            ax = j.find("axis")
            if ax is None or ax.get("xyz") is None:
                continue  # URDF default (1, 0, 0)
            parts = ax.get("xyz").split()
            vals = [_number(v, f"axis of joint {j.get('name')!r}", path) for v in parts]
            norm = math.hypot(*vals) if len(vals) == 3 else 0.0
            if len(vals) != 3 or norm < 1e-9:
                raise URDFError(f"{path.name}: joint {j.get('name')!r} has axis {ax.get('xyz')!r}; it must be a "
                                "non-zero 3-vector")
            if norm > MAX_AXIS_NORM:
                raise URDFError(f"{path.name}: joint {j.get('name')!r} has axis {ax.get('xyz')!r}, too long to "
                                f"normalise (norm above {MAX_AXIS_NORM:g}); write it as a unit vector")


def _check_origins(root, path: Path) -> None:
    """Joint origins: three finite numbers each, lengths within ±MAX_MAGNITUDE (an origin 1e300 m away gave an
    infinite stiffness: the lengths enter K_b squared)."""
    for j in root.findall("joint"):
        o = j.find("origin")
        if o is None:
            continue
        for attr in ("xyz", "rpy"):
            text = o.get(attr)
            if text is None:
                continue
            vals = [_number(v, f"origin {attr} of joint {j.get('name')!r}", path) for v in text.split()]
            if len(vals) != 3:
                raise URDFError(f"{path.name}: joint {j.get('name')!r} has origin {attr}={text!r}; it must be "
                                "three numbers")
            if max(map(abs, vals)) > MAX_MAGNITUDE:
                raise URDFError(f"{path.name}: joint {j.get('name')!r} has origin {attr}={text!r}; numbers are "
                                f"limited to ±{MAX_MAGNITUDE:g} (SI units: metres, radians)")


def _check_limits(root, path: Path) -> None:
    """A ``<limit>`` whose lower bound exceeds its upper bound is ignored (pingrasp then knows no limits for
    the joint): say so."""
    for j in root.findall("joint"):
        lim = j.find("limit")
        if lim is None or j.get("type") not in ("revolute", "prismatic"):
            continue
        try:
            lo, hi = float(lim.get("lower", "0")), float(lim.get("upper", "0"))
        except ValueError:
            continue   # urdfdom reports it
        if lo > hi:
            warnings.warn(f"{path.name}: joint {j.get('name')!r} has lower limit {lo:g} above its upper limit "
                          f"{hi:g}; its limits are ignored", URDFWarning, stacklevel=4)


def _extensions(root, path: Path):
    fingers: dict[str, str] = {}
    for e in root.iterfind("pg:finger", _NS):
        name, tip = e.get("name"), e.get("tip")
        if not name or not tip:
            raise URDFError(f"{path.name}: <pingrasp:finger> needs both name= and tip= (got name={name!r}, "
                            f"tip={tip!r})")
        if name in fingers:
            raise URDFError(f"{path.name}: finger {name!r} is declared twice")
        fingers[name] = tip
    loops = tuple(dict(e.attrib) for e in root.iterfind("pg:loop_closure", _NS))
    defaults: dict[str, float] = {}
    for e in root.iterfind("pg:default", _NS):
        joint = e.get("joint")
        if not joint:
            raise URDFError(f"{path.name}: <pingrasp:default> needs joint=")
        if joint in defaults:
            raise URDFError(f"{path.name}: <pingrasp:default joint={joint!r}> is given twice")
        defaults[joint] = _number(e.get("value"), f"<pingrasp:default joint={joint!r}> value", path)
    return fingers, loops, defaults


def _mimic_tags(root, path: Path) -> dict:
    out = {}
    for j in root.findall("joint"):
        m = j.find("mimic")
        if m is None or j.get("type") not in ("revolute", "continuous", "prismatic"):
            continue  # mimic tags on fixed joints have no effect
        mult = _number(m.get("multiplier", "1"), f"mimic multiplier of {j.get('name')!r}", path)
        off = _number(m.get("offset", "0"), f"mimic offset of {j.get('name')!r}", path)
        out[j.get("name")] = (m.get("joint"), mult, off)
    return out


def read_urdf(path) -> UrdfDescription:
    """Parse and check a URDF file (see the module docstring); raises :class:`URDFError` naming the problem.

    Examples
    --------
    >>> from pingrasp.hand.registry import bundled_dir
    >>> d = read_urdf(bundled_dir() / "five_bar.urdf")
    >>> d.joint_order[:2], sorted(d.fingers)
    (('left_theta1', 'left_psi1'), ['left', 'right'])
    """
    from ..io.files import input_path, read_bounded   # at call time: pingrasp.io imports this package

    path = input_path(path, "URDF file", URDFError)
    if is_xacro(path):
        path = expand_xacro(path)      # needs the xacro package; else an error saying how to expand it
    data = read_bounded(path, MAX_URDF_BYTES, "URDF file", URDFError)
    parser = etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False)
    try:
        root = etree.fromstring(data, parser, base_url=path.name)
    except (etree.XMLSyntaxError, ValueError) as exc:
        raise URDFError(f"{path.name} is not valid XML: {exc}") from None
    if root is None:
        raise URDFError(f"{path.name} is not valid XML: the document is empty")
    if root.tag != "robot":
        raise URDFError(f"{path.name} is not a URDF: its root element is <{root.tag}>, not <robot>")
    joints = root.findall("joint")
    n_movable = sum(j.get("type") in _MOVABLE for j in joints)
    if len(joints) > MAX_JOINTS or n_movable > MAX_MOVABLE_JOINTS:
        raise URDFError(f"{path.name} has {len(joints)} joints, {n_movable} of them movable; pingrasp models robots "
                        f"of up to {MAX_JOINTS} joints and {MAX_MOVABLE_JOINTS} movable ones (pingrasp.hand.urdf."
                        "MAX_MOVABLE_JOINTS: a Pinocchio model's data grows with the cube of the number of joints)")
    _check_tree(root, path)
    _check_axes(root, path)
    _check_origins(root, path)
    _check_limits(root, path)
    fingers, loops, defaults = _extensions(root, path)
    return UrdfDescription(path=path, robot_name=root.get("name") or path.stem,
                           joint_order=tuple(j.get("name") for j in joints),
                           joint_types={j.get("name"): j.get("type") for j in joints},
                           mimic=_mimic_tags(root, path), fingers=fingers, loops=loops, defaults=defaults,
                           joint_links={j.get("name"): (j.find("parent").get("link"), j.find("child").get("link"))
                                        for j in joints},
                           planar=root.find("pg:planar", _NS) is not None,
                           transmissions=read_transmissions(root, path))


_STDERR_LOCK = threading.Lock()


@contextlib.contextmanager
def capture_c_stderr():
    """Capture C-level stderr (file descriptor 2) inside the block; yields a function returning the text.

    urdfdom reports its reasons through console_bridge on fd 2. The lock serialises captures between threads
    (fd 2 is process-wide)."""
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
            captured["text"] = tmp.read(100_000).decode(errors="replace")


def _urdfdom_reason(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    errors = [re.sub(r"^Error:\s*", "", ln) for ln in lines if "rror" in ln] or lines
    errors = [e for e in errors if not e.startswith("at line")] or errors
    return "; ".join(dict.fromkeys(errors))[:400]


def build_model(path) -> pin.Model:
    """``pin.buildModelFromUrdf`` with urdfdom's own reason in the :class:`URDFError` (call :func:`read_urdf`
    first: it rejects the trees that crash urdfdom)."""
    path = Path(path)
    out = None
    with capture_c_stderr() as stderr:
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (ValueError, RuntimeError) as exc:
            model, out = None, str(exc)
    if model is None:
        reason = _urdfdom_reason(stderr()) or out
        raise URDFError(f"{path.name} is not a valid URDF: {reason}")
    return model
