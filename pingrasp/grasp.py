"""Grasps: a hand at a configuration, an object pose, contacts and a joint stiffness.

A :class:`Grasp` resolves at construction everything that does not change with the joint stiffness: the
assembled configuration and its :class:`~pingrasp.kinematics.Kinematics` (first and second order, kept), the
contact frames P_i (on the object) and F_i (on the fingers, coinciding with P_i at the nominal
configuration), the transformations ^P_BJ_i (eq. 1.4), the selections H_i (eq. 3.6), the contact forces, the
structural compliances and the contact Jacobians J_θ,i with their derivatives (eq. 3.2, in F_i axes).

A grasp is **read-only**: its attributes are properties, its arrays are read-only, and another joint
stiffness gives another grasp (:meth:`Grasp.with_joint_stiffness`), so cached quantities can never go stale.
:meth:`Grasp.from_matrices` builds a thesis-style grasp from matrices; it is a :class:`Grasp` too (a
:class:`MatrixGrasp`, with no hand), so every function accepts both and rejects anything else the same way
(:func:`check_grasp`).
"""

from __future__ import annotations

from functools import cached_property
from typing import Sequence

import numpy as np
import pinocchio as pin

from .contacts import PLANAR_CONTACT_ROWS, Contact, component_names, selection_matrix
from .errors import InvalidGraspError
from .grasp_checks import check_grasp_physics
from .grasp_contacts import ContactState, resolve_contacts
from .grasp_matrices import ContactMatrices, contact_matrices as build_contact_matrices
from .hand import Hand
from .kinematics import Kinematics
from .spatial import PLANAR_TWIST_ROWS
from .validation import check_array, check_positive_definite, check_positive_semidefinite, check_vector

__all__ = ["Grasp", "MatrixGrasp", "ContactState", "as_se3", "check_grasp"]


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def as_se3(pose, name: str = "object_pose") -> pin.SE3:
    """A pin.SE3 from a pin.SE3, a 4×4 homogeneous matrix or None (identity), validated.

    Examples
    --------
    >>> as_se3(np.eye(4)).translation.tolist()
    [0.0, 0.0, 0.0]
    """
    if pose is None:
        return pin.SE3.Identity()
    M = check_array(pose.homogeneous if isinstance(pose, pin.SE3) else pose, name, (4, 4))
    R = M[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0 or np.abs(M[3] - [0, 0, 0, 1]).max() > 1e-9:
        raise InvalidGraspError(f"{name} must be a homogeneous transform with a rotation block (orthonormal, det +1)")
    U, _, Vt = np.linalg.svd(R)  # re-orthonormalise printed rotations
    return pin.SE3(U @ Vt, M[:3, 3].copy())


def check_grasp(grasp, caller: str, needs_hand: bool = False) -> "Grasp":
    """Return ``grasp`` if it is a :class:`Grasp` (with a hand if ``needs_hand``), else raise
    :class:`InvalidGraspError` saying what ``caller`` needs."""
    if not isinstance(grasp, Grasp):
        raise InvalidGraspError(f"{caller} needs a pingrasp.Grasp, got {type(grasp).__name__}")
    if needs_hand and grasp.hand is None:
        raise InvalidGraspError(f"{caller} needs a grasp on a hand (pingrasp.Grasp(hand, ...)); this one was built "
                                "from matrices (Grasp.from_matrices) and has no kinematics to move")
    return grasp


class Grasp:
    """A grasp of an object by a hand. Read-only.

    Parameters
    ----------
    hand : Hand
    q : dict or array_like or None
        Joint values by name (omitted joints take the hand's default) or an array over
        ``hand.actuated_joint_names``; closed loops are assembled.
    object_pose : pin.SE3 or (4, 4) array_like or None
        Object frame B in world O. Planar hands need a rotation about z.
    contacts : sequence of Contact
    joint_stiffness : (m, m) array_like
        K_θ over ``grasp.joint_names`` (symmetric positive definite; any coupling).

    Notes
    -----
    Contacts stick and the object surface is locally flat at each P_i: no rolling of round fingertips and no
    surface curvature terms enter K_J (curvature changes K_J substantially; docs/exact-stiffness.md §12.4).

    Doubtful physics raises a :class:`~pingrasp.errors.GraspWarning` (:mod:`pingrasp.grasp_checks`): a force
    outside its friction cone, a pulling contact or a torsion beyond ``m_max`` (the stiffness is still that of a
    sticking contact, which such a grasp would not keep), contact forces that do not balance, a contact point far
    from its frame, a near-singular finger, joint values outside the URDF limits.

    Examples
    --------
    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> g = pg.Grasp(hand, {"left_theta1": np.radians(57.0), "left_theta2": 0.0}, None,
    ...              [pg.Contact(finger="left", kind="point", normal=[0, 1])], np.diag([1.43, 1.51]))
    >>> g.joint_names
    ('left_theta1', 'left_theta2')
    >>> g.joint_stiffness = np.eye(2)
    Traceback (most recent call last):
    ...
    AttributeError: a Grasp is read-only (cannot set 'joint_stiffness'); use grasp.with_joint_stiffness(K) or build a new Grasp
    """

    def __init__(self, hand: Hand, q, object_pose, contacts: Sequence[Contact], joint_stiffness):
        if not isinstance(hand, Hand):
            raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
        contacts = _contact_list(contacts)
        s = self.__dict__
        s["hand"], s["planar"] = hand, bool(hand.planar)
        s["q"] = _frozen(hand.configuration(q))
        s["object_pose"] = as_se3(object_pose)
        if self.planar and abs(self.object_pose.rotation[2, 2] - 1.0) > 1e-9:
            raise InvalidGraspError("the hand is planar (xy plane): object_pose must be a rotation about z")
        with hand.scratch_data() as data:   # the kinematics are used here, once; the grasp keeps their results
            kin = Kinematics(hand, self.q, second_order=True, data=data)
            states, offsets, reaches = resolve_contacts(hand, kin, self.object_pose, contacts, self.planar)
            _check_distinct(states)
            chain = set().union(*(st.joint_names for st in states))
            s["joint_names"] = tuple(n for n in hand.actuated_joint_names if n in chain)
            s["contacts"] = states
            cols = np.array([hand.actuated_joint_names.index(n) for n in self.joint_names], dtype=int)
            J, dJ = kin.contact_jacobians([(st.joint_id, st.placement) for st in states], cols, second_order=True)
        s["contact_jacobians"], s["contact_jacobian_derivatives"] = _frozen(J), _frozen(dJ)
        s["joint_stiffness"] = _frozen(self._check_stiffness(joint_stiffness))
        check_grasp_physics(self, offsets, reaches)

    def __setattr__(self, key, value):
        raise AttributeError(f"a Grasp is read-only (cannot set {key!r}); use grasp.with_joint_stiffness(K) or "
                             "build a new Grasp")

    def __delattr__(self, key):
        raise AttributeError("a Grasp is read-only")

    # ---- construction helpers ----------------------------------------------------------

    def _check_stiffness(self, K) -> np.ndarray:
        m = len(self.joint_names)
        K = check_array(K, "joint_stiffness")
        if K.shape != (m, m):
            raise InvalidGraspError(
                f"joint_stiffness must be {m}x{m} over grasp.joint_names {list(self.joint_names)}, got shape {K.shape}")
        return check_positive_definite(K, "joint_stiffness")

    # ---- derived quantities (cached: a grasp never changes) -----------------------------

    @cached_property
    def contact_matrices(self) -> ContactMatrices:
        """H, D = H ^P_BJ, C̃, Γ(w_i), W_xx of the contacts (:mod:`pingrasp.grasp_matrices`)."""
        st = self.contacts
        return build_contact_matrices([s.H for s in st], np.array([s.wrench for s in st]), [s.compliance for s in st],
                                self.contact_transforms, self.planar)

    @property
    def contact_transforms(self) -> np.ndarray:
        """^P_BJ_i of every contact, (n_c, 6, 6) (eq. 1.4)."""
        return np.array([s.J_B for s in self.contacts])

    @cached_property
    def joint_compliance(self) -> np.ndarray:
        """C_θ = K_θ⁻¹ (eq. 3.15)."""
        return _frozen(np.linalg.inv(self.joint_stiffness))

    @property
    def joint_indices_v(self) -> np.ndarray:
        """Pinocchio tangent indices of ``joint_names``."""
        return np.array([self.hand.idx_v(n) for n in self.joint_names], dtype=int)

    @property
    def transmitted_jacobian(self) -> np.ndarray:
        """B = H J_θ (n × m), the transmitted rows of the stacked contact Jacobians (eqs. 3.16–3.17)."""
        J = self.contact_jacobians
        return self.contact_matrices.transmitted(J.reshape(-1, J.shape[2]))

    @cached_property
    def jacobian_condition(self) -> dict:
        """Condition number of B_i = H_i J_θ,i on each contact's own joints (large: near-singular finger; K_e
        grows like 1/σ_min² and its domain of validity shrinks)."""
        B, out, r = self.transmitted_jacobian, {}, 0
        for st in self.contacts:
            n_i = st.H.shape[0]
            cols = [self.joint_names.index(j) for j in st.joint_names]
            out[st.label] = float(np.linalg.cond(B[r:r + n_i, cols]))
            r += n_i
        return out

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def joint_values(self) -> dict:
        """The assembled joint values (actuated and passive) by name."""
        v = self.hand.values_from_configuration(self.q)
        return {n: float(v[self.hand.idx_v(n)]) for n in self.hand.all_joint_names}

    @property
    def resultant(self) -> np.ndarray:
        """Net wrench of the contact forces on the object, in B coordinates (zero for internal preload).

        A wrench in P_i maps to B by the dual of the twist map ^P_BJ_i (eqs. 3.12–3.13)."""
        total = np.einsum("iab,ia->b", self.contact_transforms, np.array([s.wrench for s in self.contacts]))
        return total[PLANAR_TWIST_ROWS] if self.planar else total

    def kinematics(self) -> Kinematics:
        """A :class:`~pingrasp.kinematics.Kinematics` of the hand at the grasp's configuration (built on request)."""
        return Kinematics(check_grasp(self, "kinematics", needs_hand=True).hand, self.q)

    def configuration_at(self, theta_offset) -> np.ndarray:
        """Full Pinocchio configuration of the hand at θ₀ + ``theta_offset`` (over ``joint_names``), the other joints
        as in the grasp, loops re-closed starting from the grasp's passive values."""
        hand = check_grasp(self, "configuration_at", needs_hand=True).hand
        values = hand.values_from_configuration(self.q)
        values[self.joint_indices_v] += check_vector(theta_offset, "theta_offset", self.n_joints)
        return hand.configuration(dict(zip(hand.actuated_joint_names, values[hand.actuated_v])), seed=self.q)

    def contact_jacobians_at(self, q, second_order: bool = True, rf=pin.LOCAL):
        """Jacobians (n_c, 6, m) and derivatives (n_c, 6, m, m) of this grasp's contact frames F_i (riding their links)
        at another configuration ``q`` (nq) of the hand, over ``joint_names`` (eq. 3.2)."""
        hand = check_grasp(self, "contact_jacobians_at", needs_hand=True).hand
        kin = Kinematics(hand, q, second_order=second_order)
        cols = np.array([hand.actuated_joint_names.index(n) for n in self.joint_names], dtype=int)
        return kin.contact_jacobians([(s.joint_id, s.placement) for s in self.contacts], cols, second_order, rf)

    def with_joint_stiffness(self, joint_stiffness) -> "Grasp":
        """The same grasp (contacts, configuration, kinematics: shared, they are read-only) with another K_θ."""
        new = object.__new__(type(self))
        keep = {k: v for k, v in self.__dict__.items() if k not in ("joint_stiffness", "joint_compliance")}
        new.__dict__.update(keep)
        new.__dict__["joint_stiffness"] = _frozen(self._check_stiffness(joint_stiffness))
        return new

    def __repr__(self) -> str:
        kinds = ", ".join(f"{s.label}:{s.kind}" for s in self.contacts)
        name = self.hand.name if self.hand is not None else "matrices"
        return f"Grasp({name!r}, {len(self.contacts)} contacts [{kinds}], {self.n_joints} joints)"

    # ---- thesis-style grasps ------------------------------------------------------------

    @staticmethod
    def from_matrices(J_theta, J_B, kinds, joint_stiffness, structural_compliance=None, forces=None,
                      jacobian_derivatives=None) -> "MatrixGrasp":
        """A grasp given as raw matrices, as in the thesis's examples (eqs. 3.16–3.22).

        Parameters
        ----------
        J_theta : sequence of (6, m_i) arrays (planar: (3, m_i))
            Fingertip Jacobians in contact coordinates, one per contact (columns: that finger's joints; the
            fingers' joints are concatenated in order, eqs. 3.15/3.16).
        J_B : sequence of (6, 6) arrays (planar: (3, 3))
            ^P_BJ_i, object twist in B to contact twist in P_i (eq. 1.4).
        kinds : sequence of str
        joint_stiffness : (m, m) array, m = Σ m_i
        structural_compliance : sequence of (6, 6) arrays or None
        forces : sequence of transmitted force vectors, or None
        jacobian_derivatives : sequence of (6, m_i, m_i) arrays, optional
            ∂J_θ,i/∂θ in contact (LOCAL) axes. Without them K_J = 0 (K_e = K_b).
        """
        return MatrixGrasp(J_theta, J_B, kinds, joint_stiffness, structural_compliance, forces, jacobian_derivatives)


def _contact_list(contacts) -> list:
    if contacts is None or isinstance(contacts, (str, Contact)) or not hasattr(contacts, "__iter__"):
        raise InvalidGraspError(f"contacts must be a list of pingrasp.Contact objects, got {type(contacts).__name__}")
    contacts = list(contacts)
    if not contacts:
        raise InvalidGraspError("a grasp needs at least one contact")
    for c in contacts:
        if not isinstance(c, Contact):
            raise InvalidGraspError(f"contacts must be pingrasp.Contact objects, got {type(c).__name__}")
    return contacts


def _check_distinct(states) -> None:
    seen = {}
    for st in states:
        key = (st.joint_id, tuple(np.round(st.frames[0, :3, 3], 9).tolist()))
        if key in seen:
            raise InvalidGraspError(f"contacts {seen[key]} and {st.label} are the same contact (same link and point); "
                                    "give each contact once")
        seen[key] = st.label


class MatrixGrasp(Grasp):
    """A grasp given by matrices (:meth:`Grasp.from_matrices`): a :class:`Grasp` with no hand (``hand`` and ``q``
    are None), whose contact Jacobians and ^P_BJ_i are the given matrices."""

    def __init__(self, J_theta, J_B, kinds, joint_stiffness, structural_compliance=None, forces=None,
                 jacobian_derivatives=None):
        J_theta, J_B, kinds = _matrix_lists(J_theta, J_B, kinds, structural_compliance, forces, jacobian_derivatives)
        first = check_array(J_theta[0], "J_theta[0]")
        planar = first.ndim == 2 and first.shape[0] == 3
        d = 3 if planar else 6
        emb = PLANAR_CONTACT_ROWS.T if planar else np.eye(6)  # contact coords -> spatial P rows
        embB = np.eye(6)[:, PLANAR_TWIST_ROWS] if planar else np.eye(6)
        sizes = [check_array(J, f"J_theta[{i}]", (d, None)).shape[1] for i, J in enumerate(J_theta)]
        m, offsets = sum(sizes), np.cumsum([0] + sizes)
        names = tuple(f"theta{k + 1}" for k in range(m))
        nc = len(kinds)
        J = np.zeros((nc, 6, m))
        dJ = np.zeros((nc, 6, m, m))
        states = []
        for i, kind in enumerate(kinds):
            H = selection_matrix(kind, planar)
            cols = slice(offsets[i], offsets[i + 1])
            J[i][:, cols] = emb @ check_array(J_theta[i], f"J_theta[{i}]")
            A = emb @ check_array(J_B[i], f"J_B[{i}]", (d, d)) @ embB.T  # planar [x, y, θz] -> [l, n, ω], embedded
            if jacobian_derivatives is not None:
                dJi = check_array(jacobian_derivatives[i], f"jacobian_derivatives[{i}]", (d, sizes[i], sizes[i]))
                dJ[i][:, cols, cols] = np.einsum("ab,bjk->ajk", emb, dJi)
            f = np.zeros(H.shape[0]) if forces is None or forces[i] is None else check_array(forces[i], f"forces[{i}]")
            if f.shape != (H.shape[0],):
                raise InvalidGraspError(f"forces[{i}] ({kind}) must have {H.shape[0]} components "
                                        f"{component_names(kind, planar)}, got shape {f.shape}")
            Cs = np.zeros((6, 6))
            if structural_compliance is not None and structural_compliance[i] is not None:
                Cs = emb @ check_positive_semidefinite(structural_compliance[i], f"structural_compliance[{i}]", d) @ emb.T
            states.append(ContactState(Contact(finger=f"finger{i + 1}", kind=kind), -1, _frozen(np.tile(np.eye(4), (3, 1, 1))),
                                       _frozen(A), H, _frozen(f), _frozen(H.T @ f), _frozen(Cs), _frozen(H @ Cs @ H.T),
                                       names[cols]))
        s = self.__dict__
        s.update(hand=None, planar=planar, q=None, object_pose=pin.SE3.Identity(),
                 joint_names=names, contacts=tuple(states), contact_jacobians=_frozen(J))
        s["contact_jacobian_derivatives"] = _frozen(dJ) if jacobian_derivatives is not None else None
        s["joint_stiffness"] = _frozen(check_positive_definite(joint_stiffness, "joint_stiffness", m))

    @property
    def joint_indices_v(self) -> np.ndarray:
        return np.arange(self.n_joints)

    @property
    def joint_values(self) -> dict:
        raise InvalidGraspError("a grasp built from matrices has no joint values")


def _matrix_lists(J_theta, J_B, kinds, structural_compliance, forces, jacobian_derivatives):
    try:
        J_theta, J_B, kinds = list(J_theta), list(J_B), list(kinds)
    except TypeError:
        raise InvalidGraspError("J_theta, J_B and kinds must be sequences with one entry per contact") from None
    if not (len(J_theta) == len(J_B) == len(kinds)) or not J_theta:
        raise InvalidGraspError(f"J_theta, J_B and kinds need one entry per contact; got {len(J_theta)}, "
                                f"{len(J_B)}, {len(kinds)}")
    for name, seq in (("structural_compliance", structural_compliance), ("forces", forces),
                      ("jacobian_derivatives", jacobian_derivatives)):
        if seq is not None and (isinstance(seq, (str, dict)) or not hasattr(seq, "__len__") or len(seq) != len(kinds)):
            raise InvalidGraspError(f"{name} needs one entry per contact ({len(kinds)}), got {seq!r:.80}")
    return J_theta, J_B, kinds
