"""Per-hand lookup tables for the hot paths, derived once from an immutable :class:`~pingrasp.hand.Hand`.

Building a grasp asks the same questions of the hand every time: which Pinocchio joint carries the contact's
frame, where the frame sits on it, which actuated joints move it, which joints support it. Each answer costs
microseconds through the Pinocchio bindings (``model.frames[i]`` and ``model.supports[j]`` copy C++ objects),
more than the arithmetic they feed. A hand never changes, so the answers are computed once and kept here, in a
table per hand (held weakly: a table dies with its hand).

:func:`hand_tables` returns the table; :meth:`HandTables.contact_frame` resolves a contact's frame (by finger or
frame name) to a :class:`FrameInfo`.
"""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass

import numpy as np

from .contacts import selection_matrix
from .results import ReadOnlyState

__all__ = ["FrameInfo", "HandTables", "hand_tables", "ContactLayout", "kinds_layout"]


def _frozen(a) -> np.ndarray:
    a = np.array(a)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class FrameInfo(ReadOnlyState):
    """A Pinocchio frame of a hand with the data the grasp construction needs (arrays read-only).

    Attributes
    ----------
    frame : int
        Pinocchio frame id.
    joint : int
        Its parent joint (0: the fixed base).
    placement : ndarray (4, 4)
        The frame's pose on its joint.
    chain : tuple of str
        The actuated joints that move the frame (:meth:`Hand.chain_joints`).
    chain_index : ndarray of int
        Their positions in ``hand.actuated_joint_names``.
    support_v : ndarray of int
        Tangent indices of the joints from the root to ``joint`` (Pinocchio's ``supports``, base excluded).
    root_joint : int
        The first joint of that path (0 for a frame on the base).
    root_origin : ndarray (3,) or None
        The root joint's world origin when it is constant (a revolute root on the base does not move its own
        origin); None when it moves (a prismatic root).
    """

    frame: int
    joint: int
    placement: np.ndarray
    chain: tuple
    chain_index: np.ndarray
    support_v: np.ndarray
    root_joint: int
    root_origin: np.ndarray | None


class HandTables:
    """Lookup tables of one hand (module docstring). Build with :func:`hand_tables`.

    Attributes
    ----------
    actuated_position : dict
        Actuated joint name -> its position in ``hand.actuated_joint_names``.
    precedes : ndarray (nv, nv) of bool
        ``precedes[u, v]``: tangent joint u lies strictly before joint v on v's path from the root (u supports v).

    Examples
    --------
    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("jpl")
    >>> info = hand_tables(hand).contact_frame(pg.Contact(finger="f1"))
    >>> info.chain, hand_tables(hand) is hand_tables(hand)
    (('f1_j1', 'f1_j2', 'f1_j3'), True)
    """

    def __init__(self, hand):
        self.hand = hand
        model = hand.model
        self.actuated_position = {n: i for i, n in enumerate(hand.actuated_joint_names)}
        self.precedes = np.zeros((model.nv, model.nv), dtype=bool)
        supports = [list(model.supports[j]) for j in range(model.njoints)]
        idx_v = [model.joints[j].idx_v for j in range(model.njoints)]
        for j in range(1, model.njoints):
            for k in supports[j][1:-1]:
                self.precedes[idx_v[k], idx_v[j]] = True
        self.precedes.flags.writeable = False
        self._supports, self._idx_v = supports, idx_v
        self._frames: dict = {}
        self._by_name: dict = {}
        self._joint_sets: dict = {}
        self._layouts: dict = {}
        self._memo: dict = {}
        self._lock = threading.Lock()

    def memo(self, key, factory):
        """A value derived from this (immutable) hand, computed by ``factory()`` once per ``key`` and kept."""
        out = self._memo.get(key)
        if out is None:
            out = factory()
            with self._lock:
                if len(self._memo) > 256:
                    self._memo.clear()
                self._memo[key] = out
        return out

    @property
    def actuated_limits(self) -> tuple:
        """(lower, upper) URDF limits over the tangent coordinates widened by 1e-9, ±inf off the actuated joints:
        one comparison tests every actuated joint (:func:`pingrasp.grasp_checks.check_joint_limits`)."""
        limits = self.__dict__.get("_limits")
        if limits is None:
            lo, hi = self.hand.joint_limits
            a = self.hand.actuated_v
            low, up = np.full(lo.shape, -np.inf), np.full(hi.shape, np.inf)
            low[a], up[a] = lo[a] - 1e-9, hi[a] + 1e-9
            limits = self.__dict__["_limits"] = (_frozen(low), _frozen(up))
        return limits

    def frame_info(self, frame_id: int) -> FrameInfo:
        """The :class:`FrameInfo` of a Pinocchio frame id (computed once)."""
        info = self._frames.get(frame_id)
        if info is None:
            hand, model = self.hand, self.hand.model
            frame = model.frames[frame_id]
            j = frame.parentJoint
            chain = tuple(hand.chain_joints(j))
            path = [k for k in self._supports[j] if k > 0]
            root = path[0] if path else 0
            origin = None
            if root and model.parents[root] == 0 and model.joints[root].shortname().startswith("JointModelR"):
                origin = _frozen(model.jointPlacements[root].translation)
            info = FrameInfo(frame_id, j, _frozen(frame.placement.homogeneous), chain,
                             _frozen(np.array([self.actuated_position[n] for n in chain], dtype=int)),
                             _frozen(np.array([self._idx_v[k] for k in path], dtype=int)), root, origin)
            with self._lock:
                self._frames[frame_id] = info
        return info

    def contact_frame(self, contact) -> FrameInfo:
        """The frame that carries a contact (``contact.finger``'s fingertip frame, or ``contact.frame``); unknown
        names raise :class:`~pingrasp.errors.InvalidGraspError` (from the hand, naming the contact)."""
        key = (contact.finger, contact.frame)
        fid = self._by_name.get(key)
        if fid is None:
            hand = self.hand
            fid = (hand.finger_frame_id(contact.finger) if contact.finger is not None
                   else hand.frame_id(contact.frame, what=f"contact {contact.label}"))
            self._by_name[key] = fid
        return self.frame_info(fid)


    def grasp_joints(self, chains) -> tuple:
        """The joints of a grasp whose contacts have these chains: (names in actuated-joint order, their positions in
        ``hand.actuated_joint_names`` as a read-only int array)."""
        key = tuple(chains)
        out = self._joint_sets.get(key)
        if out is None:
            union = set().union(*key)
            names = tuple(n for n in self.hand.actuated_joint_names if n in union)
            out = (names, _frozen(np.array([self.actuated_position[n] for n in names], dtype=int)))
            with self._lock:
                if len(self._joint_sets) > 1024:
                    self._joint_sets.clear()
                self._joint_sets[key] = out
        return out


    def contact_layout(self, contacts, planar: bool) -> "ContactLayout":
        """The :class:`ContactLayout` of a list of contacts (by their frames and kinds; computed once per
        structure). Unknown finger or frame names raise :class:`~pingrasp.errors.InvalidGraspError`."""
        key = tuple((c.finger, c.frame, c.kind) for c in contacts)
        lay = self._layouts.get(key)
        if lay is None:
            infos = [self.contact_frame(c) for c in contacts]
            lay = ContactLayout(self, infos, [c.kind for c in contacts], planar)
            with self._lock:
                if len(self._layouts) > 1024:
                    self._layouts.clear()
                self._layouts[key] = lay
        return lay


class KindsLayout(ReadOnlyState):
    """Where the transmitted components of a list of contact kinds sit (eq. 3.6), as read-only index arrays.

    Attributes
    ----------
    rows, signs : (n,) arrays
        Transmitted rows of the stacked 6n_c contact vector and their signs (planar ω is −ω_m).
    bounds : (n_c + 1,) int array
        Contact i owns the transmitted rows ``bounds[i]:bounds[i + 1]``.
    positive : bool
        All signs are +1.
    block_source, block_target : int arrays
        ``C.flat[block_target] = Cs.flat[block_source]`` gathers blkdiag(H_i C_s,i H_iᵀ) (n × n) from the stacked
        C_s,i (n_c, 6, 6) (times the signs' outer product when not ``positive``).
    scatter : int array
        ``K.flat[scatter] = K_c.flat`` embeds an n × n matrix in the 6n_c × 6n_c contact space (Hᵀ K_c H).
    """

    def __init__(self, kinds, planar: bool):
        rows, signs, bounds = [], [], [0]
        for i, kind in enumerate(kinds):
            H = selection_matrix(kind, planar)
            k = np.argmax(np.abs(H), axis=1)
            rows += (6 * i + k).tolist()
            signs += H[np.arange(H.shape[0]), k].tolist()
            bounds.append(bounds[-1] + H.shape[0])
        n_c, n = len(kinds), bounds[-1]
        self.kinds, self.planar, self.n = tuple(kinds), bool(planar), n
        self.rows, self.signs, self.bounds = _frozen(np.array(rows, dtype=int)), _frozen(np.array(signs, dtype=float)), \
            _frozen(np.array(bounds, dtype=int))
        self.bounds_list = tuple(bounds)
        self.positive = bool(np.all(self.signs > 0))
        src, dst = [], []
        for i in range(n_c):
            local = [r - 6 * i for r in rows[bounds[i]:bounds[i + 1]]]
            for a, ra in enumerate(local):
                for b, rb in enumerate(local):
                    src.append(36 * i + 6 * ra + rb)
                    dst.append((bounds[i] + a) * n + bounds[i] + b)
        self.block_source, self.block_target = _frozen(np.array(src, dtype=int)), _frozen(np.array(dst, dtype=int))
        r = np.array(rows, dtype=int)
        self.scatter = _frozen((r[:, None] * (6 * n_c) + r[None, :]).ravel())


_KINDS: dict = {}


def kinds_layout(kinds, planar: bool) -> KindsLayout:
    """The :class:`KindsLayout` of a tuple of contact kinds (computed once per tuple).

    Examples
    --------
    >>> lay = kinds_layout(("soft", "frictionless"), False)
    >>> lay.rows.tolist(), lay.bounds.tolist()
    ([0, 1, 2, 5, 8], [0, 4, 5])
    """
    key = (tuple(kinds), bool(planar))
    lay = _KINDS.get(key)
    if lay is None:
        lay = KindsLayout(*key)
        if len(_KINDS) > 4096:
            _KINDS.clear()
        _KINDS[key] = lay
    return lay


class ContactLayout(ReadOnlyState):
    """Everything about a grasp's contacts that depends only on their frames and kinds (read-only arrays), built
    once per structure by :meth:`HandTables.contact_layout`.

    Attributes
    ----------
    kinds : KindsLayout
    infos : tuple of FrameInfo
    joint_ids : tuple of int
    shared_joints : bool
        Two contacts are on one link (they must then be at different points).
    placements : (n_c, 4, 4) array
        The frames' poses on their joints.
    chains : tuple of tuples of str
    joint_names : tuple of str
        The grasp's joints: the union of the chains, in actuated-joint order.
    columns : int array
        Their positions in ``hand.actuated_joint_names``.
    root_origins : (n_c, 3) array or None
        Constant world origins of the chains' first joints (None if one of them moves).
    condition_gathers : tuple of (int array, shape)
        Per contact, the flat indices into the stacked contact Jacobians (n_c, 6, m) of B_i = H_i J_θ,i on its
        transmitted rows and its chain's columns, and B_i's shape.
    """

    def __init__(self, tables: HandTables, infos, kinds, planar: bool):
        self.kinds = kinds_layout(kinds, planar)
        self.infos = tuple(infos)
        self.joint_ids = tuple(i.joint for i in infos)
        self.shared_joints = len(set(self.joint_ids)) < len(self.joint_ids)
        self.placements = _frozen(np.array([i.placement for i in infos]))
        self.chains = tuple(i.chain for i in infos)
        self.joint_names, self.columns = tables.grasp_joints(self.chains)
        roots = [i.root_origin for i in infos]
        self.root_origins = None if any(r is None for r in roots) else _frozen(np.array(roots))
        position = {n: k for k, n in enumerate(self.joint_names)}
        b, rows, m = self.kinds.bounds_list, (self.kinds.rows % 6).tolist(), len(self.joint_names)
        self.condition_gathers = tuple(
            (_frozen((np.array(rows[b[i]:b[i + 1]], dtype=int)[:, None] * m
                      + np.array([position[n] for n in self.chains[i]], dtype=int) + i * 6 * m).ravel()),
             (b[i + 1] - b[i], len(self.chains[i]))) for i in range(len(infos)))
        self._stacked_gathers = {}

    def stacked_condition_gathers(self, indices: tuple) -> tuple:
        """(flat indices, shapes (k, 2), small): :attr:`condition_gathers` of the contacts at ``indices``
        concatenated, and their B_i shapes, as int64 arrays, and whether every B_i has 1 to 8 rows and columns (what
        :func:`pingrasp.kernel.kernel_check_numbers` takes); cached per index tuple."""
        out = self._stacked_gathers.get(indices)
        if out is None:
            picked = [self.condition_gathers[i] for i in indices]
            idx = np.concatenate([g for g, _ in picked]) if picked else np.zeros(0, dtype=np.int64)
            small = all(1 <= r <= 8 and 1 <= c <= 8 for _, (r, c) in picked)
            shapes = np.array([s for _, s in picked], dtype=np.int64).reshape(-1, 2)
            out = (_frozen(idx.astype(np.int64)), _frozen(shapes), small)
            if len(self._stacked_gathers) < 64:
                self._stacked_gathers[indices] = out
        return out


_TABLES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_TABLES_LOCK = threading.Lock()


def hand_tables(hand) -> HandTables:
    """The :class:`HandTables` of ``hand`` (built on first use, kept while the hand lives)."""
    try:
        return _TABLES[hand]
    except KeyError:
        pass
    with _TABLES_LOCK:
        t = _TABLES.get(hand)
        if t is None:
            t = _TABLES[hand] = HandTables(hand)
    return t
