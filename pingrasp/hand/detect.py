"""Finding the hands of a robot and the fingers of a hand, from the URDF tree (docs/hands.md).

The tree is the URDF's: links joined by joints (:class:`~pingrasp.hand.urdf.UrdfDescription`). Links joined by
fixed joints form one rigid **body**; movable joints (revolute, continuous, prismatic) join bodies.

* A **finger** of a link P is a *leaf body* below P (a body below a movable joint with no movable joint under
  it); its **chain** is the movable joints from P to it, and its **tip** the link of the leaf body farthest from
  P at the default configuration, so that fixed tip frames (the Allegro's ``link_3.0_tip``) are followed.
* A **stub** is a one-joint leaf beside fingers of two or more joints that reaches less than
  :data:`STUB_REACH` of the farthest tip: the loose links of four-bar linkages written as open trees (PR2's
  parallel links, the knuckles and motor links of Robotiq-style and TALOS grippers) and zero-length motor
  joints (PAL's Hey5). Stubs are not fingers.
* A **hand** (:func:`find_hands`) is the first body, going down from the robot's root, whose fingers (at least
  two, in at least two branches) are all within :data:`MAX_REACH` of their common ancestor link, the **palm**,
  with no arm, leg, head, sensor or wheel word in their names, and which either has three or more fingers of
  two or more joints, or says gripper, finger, jaw, hand, ... in its names. A body with a single one-joint
  leaf named so (``jaw``, ``gripperMover``) is a **single-jaw gripper**: the moving jaw plus the body itself as
  the fixed jaw, both moved by the arm (such a hand has no ``root``).

Finger names: an anatomical word (thumb, index, middle, ring, little, pinky) that is found on exactly one
finger's chain; otherwise what is left of the tip link names without their common prefix and suffix (``l``,
``r`` become ``left``, ``right``; a number n becomes ``finger<n>``, or keeps a one- or two-letter word it is
glued to, ``f1``); the tip link name if that is not unique.
Fingers are listed in the URDF order of their last joint. Everything here is deterministic: it depends on the
file only.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import URDFError
from ..results import Result
from .urdf import UrdfDescription

__all__ = ["FoundHand", "Finger", "MAX_REACH", "STUB_REACH", "detect_fingers", "find_fingers", "find_hands",
           "finger_names", "name_tokens"]

MOVABLE = ("revolute", "continuous", "prismatic")
#: Largest palm-to-fingertip distance of a hand (m): a human hand's longest is about 0.19 m, the largest
#: grippers' about 0.25 m; quadruped legs and humanoid arms are longer.
MAX_REACH = 0.3
#: A one-joint leaf that reaches less than this fraction of the farthest tip is a linkage stub, not a finger.
STUB_REACH = 0.8

_ANATOMY = ("thumb", "index", "middle", "ring", "little", "pinky")
#: Words that say a chain is an arm, a leg, a head, a sensor or a vehicle part, not a finger.
_NOT_FINGER = {"arm", "forearm", "shoulder", "elbow", "wrist", "leg", "thigh", "calf", "shank", "hip", "knee",
               "ankle", "foot", "feet", "toe", "head", "neck", "eye", "torso", "chest", "waist", "spine",
               "pelvis", "wheel", "caster", "rotor", "propeller", "imu", "camera", "lidar", "laser"}
#: Word fragments that say a body is a hand or a gripper.
_GRIPPER_WORDS = ("finger", "gripper", "jaw", "hand", "claw", "thumb", "pinch", "palm", "knuckle", "phalan",
                  "grasp")


def name_tokens(name: str) -> list[str]:
    """Lower-case words of a URDF name: split at non-alphanumerics, lower→upper case and letter↔digit changes.

    Examples
    --------
    >>> name_tokens("LFinger13Link"), name_tokens("r_gripper_l_finger_tip_link")[:3]
    (['l', 'finger', '13', 'link'], ['r', 'gripper', 'l'])
    """
    parts = re.split(r"[^A-Za-z0-9]+", name)
    out = []
    for p in parts:
        out += re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+", p)
    return [t.lower() for t in out if t]


@dataclass(frozen=True)
class Finger:
    """A finger found in the tree: its name, tip frame (a link), and the movable joints and links from the
    palm to the tip (in order). ``reach``: palm-to-tip distance at the default configuration (m)."""

    name: str
    tip: str
    joints: tuple
    links: tuple
    reach: float


@dataclass(frozen=True, eq=False)
class FoundHand(Result):
    """A hand or gripper found by :func:`find_hands`.

    Attributes
    ----------
    palm : str
        The link the fingers branch from (their common ancestor).
    root : str or None
        The ``root=`` to give :meth:`pingrasp.Hand.from_urdf` (the palm); None for a single-jaw gripper, whose
        fixed jaw only the arm moves.
    fingers : dict
        Finger name -> tip frame, in URDF order.
    joints : tuple of str
        The movable joints of the fingers (in URDF order).
    kind : str
        ``"hand"``, ``"gripper"`` or ``"single_jaw_gripper"``.
    side : str or None
        ``"left"`` or ``"right"`` when the palm's name says so.
    """

    palm: str
    root: str | None
    fingers: dict
    joints: tuple
    kind: str
    side: str | None = None
    chains: tuple = field(default=(), repr=False)

    _private_fields = ("chains",)


class _Tree:
    """The link tree of a URDF with positions at the default configuration (from the Pinocchio model)."""

    def __init__(self, desc: UrdfDescription, model: pin.Model):
        self.desc = desc
        self.order = {j: i for i, j in enumerate(desc.joint_order)}
        self.children: dict[str, list] = {}
        self.parent: dict[str, tuple] = {}
        for j in desc.joint_order:
            p, c = desc.joint_links[j]
            self.children.setdefault(p, []).append((j, c))
            self.parent[c] = (j, p)
        links = list(dict.fromkeys([ln for j in desc.joint_order for ln in desc.joint_links[j]]))
        self.links = links or [desc.robot_name]
        self.roots = [ln for ln in self.links if ln not in self.parent]
        self.position = _link_positions(model)

    def movable(self, joint: str) -> bool:
        return self.desc.joint_types.get(joint) in MOVABLE

    def body_links(self, link: str) -> list[str]:
        """``link`` and the links fixed to it below it (its rigid body's part at and below ``link``)."""
        out, pending = [], [link]
        while pending:
            ln = pending.pop(0)
            out.append(ln)
            pending += [c for j, c in self.children.get(ln, []) if not self.movable(j)]
        return out

    def leaves(self, link: str) -> list[tuple[str, tuple, tuple]]:
        """(leaf link, movable joints, links) of every leaf body below ``link`` (the chains from ``link``)."""
        out = []
        stack = [(link, (), ())]
        while stack:
            ln, joints, path = stack.pop()
            movable_below = False
            for fixed_link in self.body_links(ln):
                for j, c in self.children.get(fixed_link, []):
                    if self.movable(j):
                        movable_below = True
                        stack.append((c, joints + (j,), path + (c,)))
            if not movable_below and joints:
                out.append((ln, joints, path))
        return sorted(out, key=lambda leaf: self.order[leaf[1][-1]])

    def distance(self, a: str, b: str) -> float:
        pa, pb = self.position.get(a), self.position.get(b)
        return float(np.linalg.norm(pa - pb)) if pa is not None and pb is not None else 0.0

    def tip_of(self, leaf: str, palm: str) -> str:
        """The link of a leaf body farthest from the palm (the leaf link itself on ties)."""
        best, best_d = leaf, self.distance(leaf, palm)
        for ln in self.body_links(leaf)[1:]:
            d = self.distance(ln, palm)
            if d > best_d + 1e-9:
                best, best_d = ln, d
        return best

    def common_ancestor(self, links: list[str]) -> str:
        paths = []
        for ln in links:
            path = [ln]
            while path[-1] in self.parent:
                path.append(self.parent[path[-1]][1])
            paths.append(path[::-1])
        lca = paths[0][0]
        for level in zip(*paths):
            if len(set(level)) != 1:
                break
            lca = level[0]
        return lca


def _link_positions(model: pin.Model) -> dict[str, np.ndarray]:
    """World positions of the BODY frames at the default configuration (0, clipped into the joint limits)."""
    q = pin.neutral(model)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        if jm.nq == 1:
            i = jm.idx_q
            if np.isfinite(lo[i]) and np.isfinite(hi[i]) and lo[i] <= hi[i]:
                q[i] = np.clip(0.0, lo[i], hi[i])
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    out = {}
    for i, f in enumerate(model.frames):
        if f.type == pin.FrameType.BODY or f.name not in out:
            out[f.name] = np.array(data.oMf[i].translation)
    return out


def _fingers_below(tree: _Tree, link: str) -> list[Finger]:
    """The fingers below ``link`` (stubs removed), named after their tips; reaches from the fingers' common
    ancestor (from ``link`` for a single leaf)."""
    leaves = tree.leaves(link)
    if not leaves:
        return []
    palm = tree.common_ancestor([leaf for leaf, _, _ in leaves]) if len(leaves) > 1 else link
    raw = []
    for leaf, joints, path in leaves:
        tip = tree.tip_of(leaf, palm)
        raw.append(Finger(tip, tip, joints, path, tree.distance(tip, palm)))
    longest = max(len(f.joints) for f in raw)
    far = max(f.reach for f in raw)
    return [f for f in raw if not (len(f.joints) == 1 and longest >= 2 and f.reach < STUB_REACH * far)]


def finger_names(tips: list[str], chains: list[tuple] | None = None) -> list[str]:
    """Readable, unique, deterministic names for fingers with these tip links (see the module docstring).

    ``chains``: for each finger, the names along its chain (joints and links) searched for anatomical words.

    Examples
    --------
    >>> finger_names(["r_gripper_l_finger_tip_link", "r_gripper_r_finger_tip_link"])
    ['left', 'right']
    >>> finger_names(["panda_leftfinger", "panda_rightfinger"])
    ['left', 'right']
    >>> finger_names(["a_thumb_tip", "a_index_tip", "a_f3_tip"], [["thumb_j"], ["index_j"], ["f3_j"]])
    ['thumb', 'index', 'f3']
    """
    chains = chains or [[t] for t in tips]
    names: list[str | None] = [None] * len(tips)
    found = []
    for chain, tip in zip(chains, tips):
        words = {w for n in list(chain) + [tip] for w in name_tokens(n) if w in _ANATOMY}
        found.append(words.pop() if len(words) == 1 else None)
    for i, w in enumerate(found):
        if w is not None and found.count(w) == 1:
            names[i] = w
    stems = _strip_affixes(tips)
    for i, n in enumerate(names):
        if n is None:
            names[i] = stems[i]
    if len(set(names)) != len(names):
        names = [_clean(t) for t in tips]
    if len(set(names)) != len(names):  # names differing only in case or punctuation
        names = list(tips)
    return names


def _strip_affixes(tips: list[str]) -> list[str]:
    if len(tips) < 2:
        return [_clean(t) for t in tips]
    pre = len(_common_prefix(tips))
    suf = len(_common_prefix([t[::-1] for t in tips]))
    while pre and not all(_word_boundary(t, pre) for t in tips):
        pre -= 1   # cut between words, not through one ("f10", "f11" keep "10", "11")
    while suf and not all(_word_boundary(t, len(t) - suf) for t in tips):
        suf -= 1
    out = []
    for t in tips:
        stem = _clean(t[pre:len(t) - suf] if len(t) - suf > pre else "").strip("_")
        side = re.match(r"(left|right)(?=[a-z_]*$)", stem)
        if stem in ("l", "r"):
            stem = {"l": "left", "r": "right"}[stem]
        elif side and len({_clean(x[pre:len(x) - suf]).replace("left", "").replace("right", "") for x in tips}) == 1:
            stem = side.group(1)   # "leftfinger", "rightfinger" -> "left", "right"
        elif stem.isdigit():   # a number: keep a short word glued to it ("f1"), else "finger<n>"
            glued = re.search(r"([A-Z]?[a-z]+|[A-Z]+)$", t[:pre])
            stem = f"{glued.group(1).lower()}{stem}" if glued and len(glued.group(1)) <= 2 else f"finger{stem}"
        out.append(stem or _clean(t))
    return out


def _word_boundary(name: str, k: int) -> bool:
    """Whether position k of a name falls between two words (see :func:`name_tokens`)."""
    if k <= 0 or k >= len(name):
        return True
    a, b = name[k - 1], name[k]
    if not a.isalnum() or not b.isalnum() or a.isdigit() != b.isdigit():
        return True
    if a.islower() and b.isupper():
        return True
    return a.isupper() and b.isupper() and k + 1 < len(name) and name[k + 1].islower()   # "LFinger" = L|Finger


def _common_prefix(names: list[str]) -> str:
    first, last = min(names), max(names)
    k = 0
    while k < min(len(first), len(last)) and first[k] == last[k]:
        k += 1
    return first[:k]


def _clean(name: str) -> str:
    return re.sub(r"[^a-z0-9_]+", "_", name.lower()).strip("_") or name


def _named(fingers: list[Finger]) -> list[Finger]:
    names = finger_names([f.tip for f in fingers], [f.joints + f.links for f in fingers])
    return [Finger(n, f.tip, f.joints, f.links, f.reach) for n, f in zip(names, fingers)]


def find_fingers(desc: UrdfDescription, model: pin.Model, root: str | None = None) -> list[Finger]:
    """The fingers below link ``root`` (default: the hands :func:`find_hands` finds, else every leaf of the
    tree), named; see the module docstring."""
    tree = _Tree(desc, model)
    if root is not None:
        return _named(_fingers_below(tree, root))
    hands = _find(tree)
    if not hands:
        fingers = [f for r in tree.roots for f in _fingers_below(tree, r)]
        return _named(fingers)
    if len(hands) == 1:
        return list(hands[0].chains)
    out = []
    for k, h in enumerate(hands):
        label = h.side or _clean(h.palm)
        if sum(1 for g in hands if (g.side or _clean(g.palm)) == label) > 1:
            label = f"{label}{k + 1}"
        out += [Finger(f"{label}_{f.name}", f.tip, f.joints, f.links, f.reach) for f in h.chains]
    return out


def detect_fingers(desc: UrdfDescription, model: pin.Model, root: str | None = None) -> dict[str, str]:
    """Finger name -> tip frame for :meth:`pingrasp.Hand.from_urdf` (:func:`find_fingers` as a dict)."""
    return {f.name: f.tip for f in find_fingers(desc, model, root)}


def find_hands(urdf, model: pin.Model | None = None) -> list[FoundHand]:
    """The hands and grippers of a robot (see the module docstring), in URDF order.

    Parameters
    ----------
    urdf : path-like or UrdfDescription
    model : pinocchio.Model, optional
        The robot's model (built from the file when not given).

    Examples
    --------
    >>> from pingrasp.hand.registry import bundled_dir
    >>> [(h.palm, list(h.fingers)) for h in find_hands(bundled_dir() / "jpl.urdf")]
    [('palm', ['f1', 'f2', 'thumb'])]
    """
    from .urdf import build_model, read_urdf

    desc = urdf if isinstance(urdf, UrdfDescription) else read_urdf(urdf)
    if model is None:
        model = build_model(desc.path)
    elif not isinstance(model, pin.Model):
        raise URDFError(f"model must be the robot's pinocchio.Model (or None: built from the file), got "
                        f"{type(model).__name__}")
    return _find(_Tree(desc, model))


def _find(tree: _Tree) -> list[FoundHand]:
    hands: list[FoundHand] = []
    pending = list(reversed(tree.roots))
    while pending:
        link = pending.pop()
        found = _hands_at(tree, link)
        if found:
            hands += found
            continue
        below = [c for ln in tree.body_links(link) for j, c in tree.children.get(ln, []) if tree.movable(j)]
        pending += reversed(below)
    return hands


def _words(names) -> set[str]:
    return {w for n in names for w in name_tokens(n)}


def _says_gripper(names) -> bool:
    return any(frag in w for w in _words(names) for frag in _GRIPPER_WORDS)


def _hands_at(tree: _Tree, body: str) -> list[FoundHand]:
    """The hands whose palms lie in the body of link ``body``: one, or one per side where the fingers are mounted
    on links named for two sides (two hands on one rigid base)."""
    fingers = _fingers_below(tree, body)
    if not fingers:
        return []
    if len(fingers) == 1:
        jaw = _single_jaw(tree, body, fingers[0])
        return [jaw] if jaw is not None else []
    mount_side = [_side(tree, tree.desc.joint_links[f.joints[0]][0], []) for f in fingers]
    if len(set(mount_side) - {None}) > 1:
        groups = [[f for f, sd in zip(fingers, mount_side) if sd == side] for side in ("left", "right", None)]
        return [h for grp in groups if grp for h in [_hand_of(tree, body, grp)] if h is not None]
    hand = _hand_of(tree, body, fingers)
    return [hand] if hand is not None else []


def _hand_of(tree: _Tree, body: str, fingers: list[Finger]) -> FoundHand | None:
    """The hand these fingers (of the body of link ``body``) make, or None (see the module docstring)."""
    if len({f.joints[0] for f in fingers}) < 2:
        return None   # one branch only: the palm is further down
    palm = tree.common_ancestor([f.tip for f in fingers])
    fingers = [Finger(f.name, f.tip, f.joints, f.links, tree.distance(f.tip, palm)) for f in fingers]
    names = [n for f in fingers for n in f.joints + f.links]
    if any(f.reach > MAX_REACH for f in fingers) or _words(names) & _NOT_FINGER:
        return None
    gripper_named = _says_gripper(names + tree.body_links(body))
    dexterous = len(fingers) >= 3 and all(len(f.joints) >= 2 for f in fingers)
    if not (gripper_named or dexterous):
        return None
    fingers = _named(fingers)
    words = _words(names + [palm])
    kind = "gripper" if any("gripper" in w or "jaw" in w for w in words) or len(fingers) < 3 else "hand"
    joints = tuple(j for j in tree.desc.joint_order if any(j in f.joints for f in fingers))
    return FoundHand(palm=palm, root=palm, fingers={f.name: f.tip for f in fingers}, joints=joints, kind=kind,
                     side=_side(tree, palm, fingers), chains=tuple(fingers))


def _single_jaw(tree: _Tree, body: str, jaw: Finger) -> FoundHand | None:
    """A body whose only movable child is a one-joint leaf named like a jaw: a gripper with one fixed jaw."""
    if len(jaw.joints) != 1:
        return None
    moving = [jaw.joints[0], jaw.tip] + list(jaw.links)
    if not _says_gripper(moving) or _words(moving) & _NOT_FINGER:
        return None
    joint = jaw.joints[0]
    palm = tree.desc.joint_links[joint][0]
    if jaw.reach > MAX_REACH or _words([palm]) & _NOT_FINGER:
        return None
    fingers = [Finger("jaw", jaw.tip, jaw.joints, jaw.links, jaw.reach), Finger("fixed_jaw", palm, (), (), 0.0)]
    return FoundHand(palm=palm, root=None, fingers={"jaw": jaw.tip, "fixed_jaw": palm}, joints=(joint,),
                     kind="single_jaw_gripper", side=_side(tree, palm, fingers), chains=tuple(fingers))


def _side(tree: _Tree, palm: str, fingers: list[Finger]) -> str | None:
    for names in ([palm], [f.tip for f in fingers]):
        words = _words(names)
        left, right = bool(words & {"left", "l"}), bool(words & {"right", "r"})
        if left != right:
            return "left" if left else "right"
    return None
