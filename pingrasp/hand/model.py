"""The :class:`Hand`: an immutable Pinocchio model plus fingers, joint order, defaults and loop closures.

Pinocchio's model/data discipline: a ``Hand`` holds the model and what never changes (names, orders, loops,
the loop solver); every computation creates its own ``pin.Data`` (:class:`pingrasp.kinematics.Kinematics`),
so one hand can be used from several threads at once. Nothing in a hand changes after construction; the loop
solver's starting guesses are arguments (``seed=``), not hidden state.

Joint order is always by name: Pinocchio reorders URDF joints (the Allegro hand comes out 0–3, 12–15, 4–7,
8–11). ``Hand.actuated_joint_names`` follows the order of the ``<joint>`` elements in the URDF file.
"""

from __future__ import annotations

import contextlib
import difflib
import queue
import warnings
from pathlib import Path
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

from ..errors import InvalidGraspError, SingularConfigurationError, URDFError, URDFWarning
from ..io.arguments import check_bounded_array, check_count, check_flag, check_number
from ..pinocchio_compat import frame_jacobian, joint_jacobian
from ..spatial import PLANAR_TWIST_ROWS
from .loops import LoopClosure, LoopSolver, singular_value_ratio
from .mimic import MimicCoupling, compose_mimic
from .detect import detect_fingers
from .inputs import check_movable, finite_vector, from_urdf_arguments
from .reduction import lock_above
from .registry import bundled_hands, ERD_HANDS, locate_hand
from .transmissions import unused_transmissions
from .urdf import build_model, read_urdf

__all__ = ["Hand"]


def _frozen(a) -> np.ndarray:
    a = np.array(a)
    a.flags.writeable = False
    return a


class Hand:
    """A hand: a Pinocchio model plus fingers (chains to fingertip frames) and loop closures.

    Build it with :meth:`Hand.load` (bundled or example-robot-data hands by name) or :meth:`Hand.from_urdf`.
    A hand is immutable; kinematic queries take the configuration as an argument.

    Attributes
    ----------
    name : str
    model : pinocchio.Model
        Kinematic model (shared; do not modify it).
    fingers : mapping
        Finger name -> fingertip frame name (read-only).
    planar : bool
        A planar hand (declared: ``planar=True`` or ``<pingrasp:planar/>``; every joint must move in the world xy
        plane): Jacobians and stiffnesses on ``[x, y, θz]``. A hand whose joints merely happen to move in a plane
        (a parallel gripper) stays spatial unless declared.
    actuated_joint_names, passive_joint_names, follower_joint_names : tuple of str
        The sprung (servoed) joints, in URDF file order; the loops' passive joints; the mimic followers.
    loops : tuple of LoopClosure
    mimic : MimicCoupling
        The composed mimic relations (:mod:`pingrasp.hand.mimic`); false when there are none.
    actuation_matrix : (nv, n_a) array
        ∂q/∂θ without the loops: 1 at each actuated joint's row, the multiplier at each follower's row.

    Examples
    --------
    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("jpl")                          # bundled; pingrasp hands lists the others
    >>> sorted(hand.fingers), hand.actuated_joint_names[:3], hand.planar
    (['f1', 'f2', 'thumb'], ('f1_j1', 'f1_j2', 'f1_j3'), False)
    >>> hand.fingertip_jacobian(None, "f1").shape                # 6 x the finger's 3 joints
    (6, 3)
    """

    def __init__(self, model: pin.Model, name: str, fingers: Mapping[str, str], *,
                 joint_order: Sequence[str] | None = None, loops: Sequence[Mapping] = (),
                 defaults: Mapping[str, float] | None = None, urdf_path: Path | None = None,
                 package_dirs: Sequence[str] | None = None, mimic: Mapping | None = None, planar: bool = False):
        s = self.__dict__  # attributes are written once, here; __setattr__ refuses afterwards
        # what __reduce__ rebuilds the hand from (pickle, copy.deepcopy, multiprocessing): the validated state
        # holds mappingproxies and caches that do not pickle, the constructor's arguments do
        s["_init_args"] = ((model, name, dict(fingers) if isinstance(fingers, Mapping) else fingers),
                           dict(joint_order=joint_order, loops=tuple(dict(lp) for lp in loops) if loops else (),
                                defaults=dict(defaults) if defaults else None, urdf_path=urdf_path,
                                package_dirs=package_dirs, mimic=dict(mimic) if mimic else None, planar=planar))
        if not isinstance(name, str) or not name:
            raise URDFError(f"a hand's name must be a non-empty string, got {name!r:.80}")
        if not isinstance(model, pin.Model):
            raise URDFError(f"model must be a pinocchio.Model, got {type(model).__name__}")
        check_movable(model, name)
        s["name"], s["model"], s["urdf_path"] = name, model, urdf_path
        s["package_dirs"] = tuple(package_dirs or ())
        names = list(model.names)[1:]
        for jid in range(1, model.njoints):
            if model.joints[jid].nv != 1:
                raise URDFError(
                    f"joint {model.names[jid]!r} has {model.joints[jid].nv} degrees of freedom "
                    f"({model.joints[jid].shortname()}); pingrasp models fixed-base hands with revolute, "
                    "continuous and prismatic joints only")
        order = [n for n in (joint_order or names) if n in names]
        order += [n for n in names if n not in order]
        s["all_joint_names"] = tuple(order)
        s["_frame_ids"] = _frame_index(model)
        s["_index_v"] = {n: model.joints[model.getJointId(n)].idx_v for n in names}
        # no continuous joints: a configuration equals its tangent values (saves pin.integrate on hot paths)
        s["_q_is_values"] = model.nq == model.nv
        for j, val in (defaults or {}).items():
            if j not in names:
                fixed = any(f.name == j and f.type == pin.FrameType.FIXED_JOINT for f in model.frames)
                what = "a fixed joint" if fixed else "an unknown joint"
                raise URDFError(f"{name}: a default value is given for {what}, {j!r} (defaults are for movable "
                                "joints)")
            if not np.isfinite(val):
                raise URDFError(f"{name}: the default value of joint {j!r} must be finite, got {val!r}")
        s["_defaults"] = MappingProxyType(dict(defaults or {}))
        loops = tuple(self._make_loop(spec, i) for i, spec in enumerate(loops))
        passive = [n for lp in loops for n in lp.passive]
        if len(set(passive)) != len(passive):
            raise URDFError(f"{name}: a passive joint belongs to two loop closures")
        relations = compose_mimic(mimic or {}, set(names), name)
        for f in relations:
            if f in (defaults or {}):
                raise URDFError(f"{name}: a default value is given for {f!r}, which follows {relations[f][0]!r} "
                                "(a mimic joint); give the default of the leader instead")
        for f, (leader, _, _) in relations.items():
            if f in passive or leader in passive:
                raise URDFError(f"{name}: joint {f!r} mimics {leader!r}, but a loop's passive joint cannot take part "
                                "in a mimic coupling")
        s["mimic"] = MimicCoupling.from_relations(relations, {n: self.idx_v(n) for n in names})
        s["passive_joint_names"] = tuple(n for n in order if n in passive)
        s["follower_joint_names"] = tuple(n for n in order if n in relations)
        s["actuated_joint_names"] = tuple(n for n in order if n not in passive and n not in relations)
        s["actuated_v"] = _frozen(np.array([self.idx_v(n) for n in self.actuated_joint_names], dtype=int))
        s["passive_v"] = _frozen(np.array([self.idx_v(n) for n in self.passive_joint_names], dtype=int))
        S0 = np.zeros((model.nv, len(self.actuated_v)))
        S0[self.actuated_v, np.arange(len(self.actuated_v))] = 1.0
        if self.mimic:
            S0[self.mimic.follower_v, [self.actuated_joint_names.index(n) for n in self.mimic.leaders]] = \
                self.mimic.multiplier
        s["actuation_matrix"] = _frozen(S0)
        fingers = dict(fingers)
        for finger, tip in fingers.items():
            if not isinstance(finger, str) or not finger:
                raise URDFError(f"{name}: finger names must be non-empty strings, got {finger!r}")
            self.frame_id(tip, what=f"fingertip of finger {finger!r}")
        s["fingers"] = MappingProxyType(fingers)
        s["loops"], s["reference_values"], s["loop_solver"] = self._init_loops(loops)
        if planar and not self._moves_in_plane():
            raise URDFError(f"{name}: declared planar, but not every joint moves in the world xy plane (revolute "
                            "axes along z, prismatic axes in xy)")
        s["planar"] = bool(planar)

    def __setattr__(self, key, value):
        raise AttributeError(f"a Hand is immutable (cannot set {key!r}); build a new one")

    def __reduce__(self):
        """Pickled as its constructor's arguments (the Pinocchio model pickles; the rest is rebuilt)."""
        args, kwargs = self._init_args
        return _rebuild_hand, (type(self), args, kwargs)

    def __delattr__(self, key):
        raise AttributeError("a Hand is immutable")

    # ---- construction ------------------------------------------------------------------

    @classmethod
    def load(cls, name: str) -> "Hand":
        """Load a hand by name: a bundled one (:func:`bundled_hands`) or an example-robot-data hand
        (:data:`~pingrasp.hand.registry.ERD_HANDS`: ``"allegro_right_hand"``, ``"panda_hand"``,
        ``"talos_left_gripper"``, ...; ``pingrasp hands`` lists them). Hands on arms and humanoids are loaded with
        their ``root`` (everything above the palm locked).

        Examples
        --------
        >>> Hand.load("jpl").finger_names
        ['f1', 'f2', 'thumb']
        """
        if not isinstance(name, str):
            raise URDFError(f"a hand name must be a string, got {name!r}")
        found = locate_hand(name)
        if found is None:
            known = ", ".join(bundled_hands() + list(ERD_HANDS))
            raise URDFError(f"unknown hand {name!r:.80}; known hands: {known}; or give a URDF path")
        return cls.from_urdf(found.path, fingertips=found.fingertips, package_dirs=found.package_dirs, name=name,
                             root=found.root)

    @classmethod
    def from_urdf(cls, path, fingertips: Mapping[str, str] | None = None,
                  package_dirs: Sequence[str] | None = None, name: str | None = None, root: str | None = None,
                  planar: bool | None = None) -> "Hand":
        """Build a hand from a URDF file.

        Parameters
        ----------
        path : path-like
            The URDF file (closed loops: :mod:`pingrasp.hand.loops`, extension elements:
            :mod:`pingrasp.hand.urdf`).
        fingertips : dict, optional
            Finger name -> fingertip frame. Default: the file's ``<pingrasp:finger>`` elements, else the fingers
            found in the tree (:mod:`pingrasp.hand.detect`): below ``root`` if given, else those of the robot's
            hands (:func:`~pingrasp.hand.detect.find_hands`), else the distal links of every branch.
        package_dirs : list of str, optional
            Folders that resolve ``package://`` mesh URIs (visualisation only; the kinematics never loads meshes).
        root : str, optional
            A link of the hand (its palm or wrist): every joint above it is locked at its default value and
            becomes part of the fixed base (a hand on an arm or a humanoid).
        planar : bool, optional
            Model the hand in the world xy plane (default: the file's ``<pingrasp:planar/>``).
        """
        fingertips, package_dirs, planar = from_urdf_arguments(fingertips, package_dirs, name, root, planar)
        desc = read_urdf(path)
        model = build_model(desc.path)
        check_movable(model, desc.path.name)
        defaults = dict(desc.defaults)
        if root is not None:
            model, defaults = lock_above(model, desc, root, defaults)
        if fingertips is None:
            fingertips = desc.fingers or detect_fingers(desc, model, root)
        if not fingertips:
            raise URDFError(f"{desc.path.name}: no fingertips given and none detected; pass fingertips={{name: frame}}")
        hand = cls(model, name or model.name or desc.path.stem, fingertips, joint_order=desc.joint_order,
                   loops=desc.loops, defaults=defaults, urdf_path=desc.path, package_dirs=package_dirs,
                   mimic=desc.mimic, planar=desc.planar if planar is None else bool(planar))
        for msg in unused_transmissions(desc.transmissions, set(desc.joint_types), hand.actuated_joint_names):
            warnings.warn(f"{desc.path.name}: {msg}", URDFWarning, stacklevel=2)
        return hand

    def _make_loop(self, spec: Mapping, index: int) -> LoopClosure:
        name = spec.get("name") or f"loop{index}"
        for key in ("frame_a", "frame_b", "actuated", "passive"):
            if not spec.get(key):
                raise URDFError(f"{self.name}: <pingrasp:loop_closure name={name!r}> lacks the attribute {key!r}")
        passive = tuple(spec["passive"].split())
        actuated = tuple(spec["actuated"].split())
        for j in passive + actuated:
            if not self.model.existJointName(j):
                raise URDFError(f"{self.name}: loop {name!r} names unknown joint {j!r}")
        both = sorted(set(passive) & set(actuated))
        if both or len(set(passive)) != len(passive) or len(set(actuated)) != len(actuated):
            what = (f"joint {both[0]!r} is both actuated and passive" if both else "a joint is listed twice")
            raise URDFError(f"{self.name}: loop {name!r}: {what}; each joint of a loop is either actuated or passive, "
                            "once")
        ref = spec.get("reference")
        try:
            reference = np.array([float(v) for v in ref.split()]) if ref else np.zeros(len(passive))
        except ValueError:
            raise URDFError(f"{self.name}: loop {name!r} reference must be numbers, got {ref!r}") from None
        if reference.size != len(passive) or not np.all(np.isfinite(reference)):
            raise URDFError(f"{self.name}: loop {name!r} needs {len(passive)} finite reference values (one per "
                            f"passive joint), got {ref!r}")
        return LoopClosure(name, self.frame_id(spec["frame_a"], what=f"frame_a of loop {name!r}"),
                           self.frame_id(spec["frame_b"], what=f"frame_b of loop {name!r}"), actuated, passive,
                           _frozen([self.idx_v(j) for j in passive]).astype(int), _frozen(reference), np.eye(3))

    def _init_loops(self, loops):
        """Fix each loop's constraint directions at its reference configuration; build the loop solver."""
        if not loops:
            return (), None, None
        values = self.default_values()
        for lp in loops:
            values[lp.passive_v] = lp.reference
        model, data = self.model, self.model.createData()
        pin.computeJointJacobians(model, data, self.configuration_from_values(values))
        out = []
        for lp in loops:
            fa, fb = model.frames[lp.frame_a], model.frames[lp.frame_b]
            R = (frame_jacobian(model, data, fa.parentJoint, fa.placement, pin.LOCAL_WORLD_ALIGNED)
                 - frame_jacobian(model, data, fb.parentJoint, fb.placement, pin.LOCAL_WORLD_ALIGNED))[:3, lp.passive_v]
            U, sv, _ = np.linalg.svd(R)
            k = len(lp.passive)
            if sv.size < k or sv[k - 1] < 1e-9 * max(sv[0], 1e-300):
                raise URDFError(f"{self.name}: loop {lp.name!r} is singular at its reference configuration; "
                                "its passive joints cannot be solved there (check the reference values)")
            out.append(LoopClosure(lp.name, lp.frame_a, lp.frame_b, lp.actuated, lp.passive, lp.passive_v,
                                   lp.reference, _frozen(U[:, :k].T)))
        out = tuple(out)
        return out, _frozen(values), LoopSolver(model, out, values)

    def _moves_in_plane(self) -> bool:
        model, data = self.model, self.model.createData()
        pin.computeJointJacobians(model, data, self.configuration_from_values(self.default_values()))
        z = np.array([0.0, 0.0, 1.0])
        for jid in range(1, model.njoints):
            J = joint_jacobian(model, data, jid, pin.WORLD)[:, model.joints[jid].idx_v]
            ang, lin = J[3:], J[:3]
            if np.linalg.norm(ang) > 1e-12:
                if np.linalg.norm(np.cross(ang, z)) > 1e-9:
                    return False
            elif abs(lin @ z) > 1e-9:
                return False
        return True

    # ---- names and indices -------------------------------------------------------------

    @property
    def mimic_couplings(self) -> tuple:
        """(follower_v, leader_v, multiplier) of every mimic follower (tangent indices; q_f = m q_L + b)."""
        return tuple(zip(self.mimic.follower_v.tolist(), self.mimic.leader_v.tolist(), self.mimic.multiplier.tolist()))

    @property
    def finger_names(self) -> list[str]:
        """Finger names, in the order they were declared."""
        return list(self.fingers)

    def idx_v(self, joint: str) -> int:
        """Tangent-space index of a joint, by name."""
        v = self._index_v.get(joint) if isinstance(joint, str) else None
        if v is None:
            close = difflib.get_close_matches(str(joint), list(self._index_v), n=3, cutoff=0.6)
            hint = f" (did you mean {', '.join(close)}?)" if close else f"; joints: {', '.join(self.all_joint_names)}"
            raise InvalidGraspError(f"unknown joint {joint!r} of hand {self.name!r}{hint}")
        return v

    def frame_id(self, frame: str, what: str = "frame") -> int:
        """Pinocchio frame index of a frame name, with a readable error. A link and a joint may share a name
        (SO-100, Z1): the name then means the link's frame."""
        fid = self._frame_ids.get(frame) if isinstance(frame, str) else None
        if fid is None:
            close = difflib.get_close_matches(str(frame), list(self._frame_ids), n=5, cutoff=0.6)
            hint = f" (did you mean {', '.join(close[:5])}?)" if close else ""
            raise InvalidGraspError(f"{what}: unknown frame {frame!r} in hand {self.name!r}{hint}")
        return fid

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) position limits over the tangent coordinates (nv; ±inf where there is none, e.g.
        continuous joints), read-only."""
        cached = self.__dict__.get("_joint_limits")
        if cached is None:
            model = self.model
            lo, hi = np.full(model.nv, -np.inf), np.full(model.nv, np.inf)
            for jid in range(1, model.njoints):
                jm = model.joints[jid]
                if jm.nq == 1:
                    a, b = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
                    if np.isfinite(a) and np.isfinite(b) and a < b:
                        lo[jm.idx_v], hi[jm.idx_v] = a, b
            cached = self.__dict__["_joint_limits"] = (_frozen(lo), _frozen(hi))
        return cached

    def frame_placement(self, frame_id: int) -> np.ndarray:
        """Homogeneous transform (4×4, read-only) of a Pinocchio frame relative to its parent joint."""
        cache = self.__dict__.setdefault("_frame_placements", {})   # derived from the immutable model
        T = cache.get(frame_id) if type(frame_id) is int else None
        if T is None:
            frame_id = check_count(frame_id, "frame_id", maximum=self.model.nframes - 1)
            T = cache[frame_id] = _frozen(self.model.frames[frame_id].placement.homogeneous)
        return T

    def finger_frame_id(self, finger: str) -> int:
        """Pinocchio frame index of a finger's fingertip frame."""
        if not isinstance(finger, str) or finger not in self.fingers:
            raise InvalidGraspError(f"unknown finger {finger!r} of hand {self.name!r}; fingers: "
                                    f"{', '.join(self.fingers)}")
        return self._frame_ids[self.fingers[finger]]

    def chain_joints(self, joint_id: int) -> list[str]:
        """Actuated joints that move a frame on joint ``joint_id``, in actuated-joint order.

        The joints from the root to ``joint_id``; a passive joint of a loop on that chain brings in all the
        loop's actuated joints (the frame follows the whole loop); a mimic follower brings in its leader."""
        cache = self.__dict__.setdefault("_chains", {})   # derived from immutable data: safe to share
        if type(joint_id) is not int or joint_id not in cache:
            joint_id = check_count(joint_id, "joint_id", maximum=self.model.njoints - 1)
        if joint_id not in cache:
            cache[joint_id] = tuple(self._compute_chain_joints(joint_id))
        return list(cache[joint_id])

    def _compute_chain_joints(self, joint_id: int) -> list[str]:
        model = self.model
        names = set()
        pending = [model.names[j] for j in model.supports[joint_id] if j > 0]
        seen = set()
        while pending:
            j = pending.pop()
            if j in seen:
                continue
            seen.add(j)
            for lp in self.loops:
                if j in lp.passive:
                    for fid in (lp.frame_a, lp.frame_b):
                        pending += [model.names[k] for k in model.supports[model.frames[fid].parentJoint] if k > 0]
                    pending += list(lp.actuated)
            leader = self.mimic.leader_of(j)
            if leader is not None:   # a follower moves with its leader
                names.add(leader)
            elif j not in self.passive_joint_names:
                names.add(j)
        return [n for n in self.actuated_joint_names if n in names]

    def joint_names(self, finger: str) -> list[str]:
        """Actuated joints of a finger's chain (the columns of its Jacobian), in actuated-joint order."""
        return self.chain_joints(self.model.frames[self.finger_frame_id(finger)].parentJoint)

    # ---- configurations ----------------------------------------------------------------

    def default_values(self) -> np.ndarray:
        """Default joint values (tangent coordinates, length nv): the URDF's ``<pingrasp:default>``, else 0
        clipped into the joint limits (loops not closed). A new array at every call."""
        cached = self.__dict__.get("_default_values")
        if cached is None:
            cached = self.__dict__["_default_values"] = _frozen(self._compute_default_values())
        return cached.copy()

    def _compute_default_values(self) -> np.ndarray:
        model = self.model
        v = np.zeros(model.nv)
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        for jid in range(1, model.njoints):
            jm = model.joints[jid]
            if jm.nq == 1 and np.isfinite(lo[jm.idx_q]) and np.isfinite(hi[jm.idx_q]) and lo[jm.idx_q] < hi[jm.idx_q]:
                v[jm.idx_v] = np.clip(0.0, lo[jm.idx_q], hi[jm.idx_q])
        for j, val in self._defaults.items():
            v[self.idx_v(j)] = val
        return self.mimic.apply(v)

    def configuration_from_values(self, values: np.ndarray) -> np.ndarray:
        """Tangent values (nv) -> Pinocchio configuration (nq; continuous joints are (cos, sin) pairs)."""
        values = finite_vector(values, "joint values", self.model.nv)
        if self._q_is_values:
            return values
        return pin.integrate(self.model, pin.neutral(self.model), values)

    def values_from_configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration (nq) -> tangent values (nv)."""
        q = finite_vector(q, "configuration q", self.model.nq)
        if self._q_is_values:
            return q
        return pin.difference(self.model, pin.neutral(self.model), q)

    def joint_values(self, q) -> dict[str, float]:
        """Assembled joint values by name (actuated and passive) for a configuration ``q``."""
        v = self.values_from_configuration(self.configuration(q))
        return {n: float(v[self.idx_v(n)]) for n in self.all_joint_names}

    def _values_of(self, q) -> tuple[np.ndarray, bool]:
        """Tangent values for a user's ``q`` (dict by name, array over the actuated joints, or None), and
        whether passive values were given (they seed the loop solver)."""
        values = self.default_values()
        if q is None:
            return values, False
        if isinstance(q, Mapping):
            seeded = False
            for name, val in q.items():
                if not isinstance(name, str):
                    raise InvalidGraspError(f"q must map joint names (str) to values, got key {name!r}")
                val = check_number(val, f"joint value of {name!r}")
                if self.mimic and name in self.follower_joint_names:
                    leader = self.mimic.leader_of(name)
                    raise InvalidGraspError(f"joint {name!r} follows {leader!r} (a mimic joint); give {leader!r} instead")
                values[self.idx_v(name)] = val
                seeded = seeded or name in self.passive_joint_names
            return self.mimic.apply(values), seeded
        if isinstance(q, (str, bytes)) or not isinstance(q, (list, tuple, np.ndarray)):
            raise InvalidGraspError(f"q must be a dict name->value or an array of numbers, got {q!r:.80}")
        arr = check_bounded_array(q, "q")
        n = len(self.actuated_joint_names)
        if arr.shape != (n,):
            hint = (" (a full Pinocchio configuration? pass grasp.joint_values, a dict by name)" if arr.shape == (self.model.nq,) else "")
            raise InvalidGraspError(f"q must be a dict name->value or an array of the {n} actuated joints "
                                    f"{list(self.actuated_joint_names)}, got shape {arr.shape}{hint}")
        if not np.all(np.isfinite(arr)):
            raise InvalidGraspError("q contains NaN or infinite values")
        values[self.actuated_v] = arr
        return self.mimic.apply(values), False

    def configuration(self, q=None, *, seed=None) -> np.ndarray:
        """Full Pinocchio configuration (nq) for ``q``, with every loop closed.

        ``q`` is a dict joint name -> value (rad or m; omitted joints take their default; passive values, if
        given, seed the loop solver), an array of ``actuated_joint_names`` values, or ``None`` for the default
        configuration. ``seed`` (a configuration, nq) starts the loop solver there instead of at the loops'
        reference values; the solution must still lie on the reference branch.

        Examples
        --------
        >>> hand = Hand.load("five_bar")
        >>> v = hand.joint_values({"left_theta1": np.pi / 2, "left_theta2": np.pi / 4})
        >>> round(float(np.degrees(v["left_theta1"] + v["left_psi1"])), 3)    # thesis A.8: φ1 = 9.724°
        9.724
        """
        values, seeded = self._values_of(q)
        if self.loops:
            if seed is not None:
                start = self.values_from_configuration(finite_vector(seed, "seed (a configuration, nq)",
                                                                      self.model.nq))
                values[self.passive_v] = start[self.passive_v]
                seeded = True
            elif not seeded:
                values[self.passive_v] = self.reference_values[self.passive_v]
            values = self._close_loops(values)
        return self.configuration_from_values(values)

    def _close_loops(self, values: np.ndarray) -> np.ndarray:
        out, ok = self.loop_solver.close(values[None], seeded=True)
        if not ok[0]:
            r, Rp = self.loop_solver.residual(out[:, self.loop_solver.kin.v_index])
            act = {n: round(float(values[self.idx_v(n)]), 6) for lp in self.loops for n in lp.actuated}
            if np.abs(r).max() < 1e-10 and singular_value_ratio(Rp)[0] < 1e-8:
                raise SingularConfigurationError(
                    f"hand {self.name!r}: the loop closure is singular at {act}; the passive joints are not "
                    "determined by the actuated ones")
            raise SingularConfigurationError(
                f"hand {self.name!r}: the loop closures cannot be assembled on their reference branch at {act} "
                "(the actuated joints are outside the loop's workspace or at a singular configuration)")
        return out[0]

    # ---- kinematics --------------------------------------------------------------------

    @contextlib.contextmanager
    def scratch_data(self):
        """A ``pin.Data`` of this hand's model for the duration of a ``with`` block, from a pool.

        Creating a Data costs ~150 µs on the Allegro hand, more than the kinematics computed into it. The pool
        only recycles buffers: every user overwrites what it reads (``computeJointJacobians`` first), so no
        result depends on an earlier call, and each thread gets its own buffer."""
        pool = self.__dict__.get("_data_pool")
        if pool is None:
            pool = self.__dict__.setdefault("_data_pool", queue.SimpleQueue())
        try:
            data = pool.get_nowait()
        except queue.Empty:
            data = self.model.createData()
        try:
            yield data
        finally:
            pool.put(data)

    def kinematics(self, q, second_order: bool = True):
        """:class:`pingrasp.kinematics.Kinematics` at ``q`` (Jacobians and Hessians computed once)."""
        from ..kinematics import Kinematics

        return Kinematics(self, self.configuration(q), second_order=check_flag(second_order, "second_order"))

    def fingertip_jacobian(self, q, finger: str, frame: str = "world_aligned") -> np.ndarray:
        """Fingertip Jacobian J_θ (eq. 3.2), 6×m_i (planar hands: 3×m_i on [x, y, θz]).

        Columns are ``joint_names(finger)``; the point is the fingertip frame origin; axes are the hand base's
        (``"world_aligned"``, Pinocchio LOCAL_WORLD_ALIGNED) or the fingertip frame's (``"local"``). For
        closed-loop fingers the passive joints follow the loop closure (docs/exact-stiffness.md eq. 9.1:
        J_θ = J_q S).

        Examples
        --------
        >>> hand = Hand.load("five_bar")
        >>> import math
        >>> J = hand.fingertip_jacobian({"left_theta1": math.pi / 2, "left_theta2": math.pi / 4}, "left")
        >>> J[:2].round(4).tolist()   # thesis A.8 (rows x, y)
        [[-0.0843, -0.0167], [-0.0644, 0.0976]]
        """
        rf = _reference_frame(frame)
        frame_ = self.model.frames[self.finger_frame_id(finger)]
        cols = [self.actuated_joint_names.index(n) for n in self.joint_names(finger)]
        kin = self.kinematics(q, second_order=False)
        J = kin.frame_jacobian(frame_.parentJoint, frame_.placement, rf)[:, cols]
        return J[PLANAR_TWIST_ROWS] if self.planar else J

    def fingertip_jacobian_derivative(self, q, finger: str, frame: str = "world_aligned") -> np.ndarray:
        """∂J_θ/∂θ of :meth:`fingertip_jacobian`: array (6, m_i, m_i) (planar: (3, m_i, m_i)) with
        ``[:, j, k] = ∂J[:, j]/∂θ_k``, the total derivative through loop closures (docs/exact-stiffness.md
        eq. 9.2; thesis eq. 3.57 uses it for ΔJ_θ)."""
        rf = _reference_frame(frame)
        frame_ = self.model.frames[self.finger_frame_id(finger)]
        cols = [self.actuated_joint_names.index(n) for n in self.joint_names(finger)]
        kin = self.kinematics(q, second_order=True)
        dJ = kin.frame_jacobian_derivative(frame_.parentJoint, frame_.placement, rf)[:, cols][:, :, cols]
        return dJ[PLANAR_TWIST_ROWS] if self.planar else dJ

    def __repr__(self) -> str:
        loops = f", {len(self.loops)} loop closures" if self.loops else ""
        return (f"Hand({self.name!r}, fingers={self.finger_names}, {len(self.actuated_joint_names)} actuated "
                f"joints{loops}{', planar' if self.planar else ''})")


def _reference_frame(frame: str):
    try:
        return {"world_aligned": pin.LOCAL_WORLD_ALIGNED, "local": pin.LOCAL}[frame]
    except (KeyError, TypeError):
        raise InvalidGraspError(f"frame must be 'world_aligned' or 'local', got {frame!r}") from None


def _frame_index(model: pin.Model) -> dict:
    """Frame name -> index; where a link and a joint share a name, the link's (BODY) frame wins."""
    out: dict[str, int] = {}
    for i, f in enumerate(model.frames):
        if f.name not in out or f.type == pin.FrameType.BODY:
            out[f.name] = i
    return out


def _rebuild_hand(cls, args, kwargs):
    """:meth:`Hand.__reduce__`'s constructor call (keyword-only arguments)."""
    return cls(*args, **kwargs)
