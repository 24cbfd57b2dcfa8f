"""Grasps: a hand at a configuration, an object pose, contacts and a joint stiffness.

A :class:`Grasp` resolves everything that does not change with the joint stiffness once, at
construction: the assembled configuration, the contact frames P_i (on the object) and F_i (on
the fingers, coinciding with P_i at the nominal configuration), the transformations
^P_B J_i (eq. 1.4), the selection matrices H_i (eq. 3.6), the contact forces and the structural
compliances. Inputs are copied and frozen; a grasp is not modified after construction.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import cached_property
from typing import Sequence

import numpy as np
import pinocchio as pin

from .compliance import StructuralCompliance
from .contacts import PLANAR_CONTACT_ROWS, Contact, component_names, contact_axes, selection_matrix
from .errors import GraspWarning, InvalidGraspError
from .hand import Hand, Kinematics
from .spatial import PLANAR_TWIST_ROWS as _PLANAR_ROWS
from .validation import check_array, check_positive_definite, check_positive_semidefinite, check_vector

__all__ = ["Grasp", "ContactState", "GraspWarning", "as_se3"]



def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def as_se3(pose, name: str = "object_pose") -> pin.SE3:
    """A pin.SE3 from a pin.SE3, a 4×4 homogeneous matrix or None (identity), validated."""
    if pose is None:
        return pin.SE3.Identity()
    M = check_array(pose.homogeneous if isinstance(pose, pin.SE3) else pose, name, (4, 4))
    R = M[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0 or np.abs(M[3] - [0, 0, 0, 1]).max() > 1e-9:
        raise InvalidGraspError(f"{name} must be a homogeneous transform with a rotation block (orthonormal, det +1)")
    U, _, Vt = np.linalg.svd(R)  # re-orthonormalise printed rotations
    return pin.SE3(U @ Vt, M[:3, 3].copy())


@dataclass(frozen=True)
class ContactState:
    """A contact resolved in a grasp (all arrays read-only).

    Attributes
    ----------
    contact : Contact
        The user's description.
    joint_id : int
        Pinocchio joint that carries the fingertip contact frame F_i.
    placement : pin.SE3
        F_i relative to that joint's frame.
    X_OP, X_BP : pin.SE3
        Object contact frame P_i in world and in B.
    H : ndarray (n_i, 6)
        Selection of the transmitted components (eq. 3.6) on spatial P_i coordinates.
    force : ndarray (n_i,)
        Transmitted force by the finger on the object.
    wrench : ndarray (6,)
        ``Hᵀ f``, the full contact wrench [f; m] in P_i.
    structural_compliance : ndarray (6, 6)
        C_s,i in F_i coordinates.
    compliance : ndarray (n_i, n_i)
        ``H C_s Hᵀ`` (zero: rigid contact).
    joint_names : tuple of str
        Actuated joints that move F_i.
    """

    contact: Contact
    joint_id: int
    placement: pin.SE3
    X_OP: pin.SE3
    X_BP: pin.SE3
    H: np.ndarray
    force: np.ndarray
    wrench: np.ndarray
    structural_compliance: np.ndarray
    compliance: np.ndarray
    joint_names: tuple

    @property
    def kind(self) -> str:
        return self.contact.kind

    @property
    def label(self) -> str:
        return self.contact.label


class Grasp:
    """A grasp of an object by a hand (SPEC §4).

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
    Contacts stick and the object surface is locally flat at each P_i: no rolling of round
    fingertips and no surface curvature terms enter K_J (curvature changes K_J substantially;
    notes/exact-stiffness.md §12.4).

    A contact force outside its friction cone (|f_t| > μ f_n), a pulling contact (f_n < 0) or a
    soft-finger torsion beyond ``m_max`` raises a :class:`GraspWarning`: the stiffness is still that
    of a sticking contact, which such a grasp would not keep.
    """

    def __init__(self, hand: Hand, q, object_pose, contacts: Sequence[Contact], joint_stiffness):
        if not isinstance(hand, Hand):
            raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
        if contacts is None or isinstance(contacts, (str, Contact)) or not hasattr(contacts, "__iter__"):
            raise InvalidGraspError(f"contacts must be a list of pingrasp.Contact objects, got {type(contacts).__name__}")
        contacts = list(contacts)
        if not contacts:
            raise InvalidGraspError("a grasp needs at least one contact")
        for c in contacts:
            if not isinstance(c, Contact):
                raise InvalidGraspError(f"contacts must be pingrasp.Contact objects, got {type(c).__name__}")
        self.hand = hand
        self.planar = hand.planar
        self.q = _frozen(hand.configuration(q))
        self.object_pose = as_se3(object_pose)
        if self.planar:
            R = self.object_pose.rotation
            if abs(R[2, 2] - 1.0) > 1e-9:
                raise InvalidGraspError("the hand is planar (xy plane): object_pose must be a rotation about z")
        kin = Kinematics(hand, self.q)
        states = [self._resolve(c, kin) for c in contacts]
        seen = {}
        for s in states:
            key = (s.joint_id, tuple(np.round(s.X_OP.translation, 9)))
            if key in seen:
                raise InvalidGraspError(f"contacts {seen[key]} and {s.label} are the same contact (same link and point); "
                                        "give each contact once")
            seen[key] = s.label
        chain = set().union(*(s.joint_names for s in states))
        self.joint_names = tuple(n for n in hand.actuated_joint_names if n in chain)
        self.joint_indices_v = np.array([hand.idx_v(n) for n in self.joint_names], dtype=int)
        self.contacts = tuple(states)
        m = len(self.joint_names)
        self.joint_stiffness = _frozen(self._check_stiffness(joint_stiffness, m))
        self._check_friction()

    # ---- construction helpers ----------------------------------------------------------

    def _check_stiffness(self, K, m):
        K = check_array(K, "joint_stiffness")
        if K.shape != (m, m):
            raise InvalidGraspError(
                f"joint_stiffness must be {m}x{m} over grasp.joint_names {list(self.joint_names)}, got shape {K.shape}")
        return check_positive_definite(K, "joint_stiffness")

    def _resolve(self, c: Contact, kin: Kinematics) -> ContactState:
        hand, model = self.hand, self.hand.model
        if c.finger is not None:
            fid = hand._finger_tip(c.finger)
        else:
            fid = hand.frame_id(c.frame, what=f"contact {c.label}")
        frame = model.frames[fid]
        X_frame = kin.data.oMi[frame.parentJoint] * frame.placement
        dim = 2 if self.planar else 3
        if c.point is None:
            point = X_frame.translation.copy()
        else:
            p = check_vector(c.point, f"point of contact {c.label}", (dim, 3))
            point = np.append(p, X_frame.translation[2]) if p.size == 2 else p
        if self.planar:
            if c.normal is None:
                raise InvalidGraspError(f"contact {c.label}: a planar hand needs the contact normal (a 2-vector)")
            n = check_vector(c.normal, f"normal of contact {c.label}", (2, 3))
            if n.size == 3 and abs(n[2]) > 1e-9 * np.linalg.norm(n):
                raise InvalidGraspError(f"contact {c.label}: the normal of a planar contact must lie in the xy plane")
            n = np.array([n[0], n[1], 0.0])
            if np.linalg.norm(n) < 1e-12:
                raise InvalidGraspError(f"contact {c.label}: the normal must be non-zero")
            n /= np.linalg.norm(n)
            R_OP = contact_axes(n, np.array([n[1], -n[0], 0.0]))  # l = (n_y, -n_x): l × n = +z
        else:
            normal = X_frame.rotation[:, 2] if c.normal is None else check_vector(
                c.normal, f"normal of contact {c.label}", 3)
            tangent = None if c.tangent is None else check_vector(c.tangent, f"tangent of contact {c.label}", 3)
            R_OP = contact_axes(normal, tangent)
        X_OP = pin.SE3(R_OP, point)
        X_BP = self.object_pose.inverse() * X_OP
        placement = kin.data.oMi[frame.parentJoint].inverse() * X_OP
        H = selection_matrix(c.kind, self.planar)
        n_i = H.shape[0]
        if c.force is None:
            f = np.zeros(n_i)
        else:
            f = check_array(c.force, f"force of contact {c.label}")
            if f.shape != (n_i,):
                raise InvalidGraspError(
                    f"force of contact {c.label} ({c.kind}{', planar' if self.planar else ''}) must have the "
                    f"{n_i} components {component_names(c.kind, self.planar)}, got shape {f.shape}")
        joint_names = tuple(hand.chain_joints(frame.parentJoint))
        if not joint_names:
            raise InvalidGraspError(f"contact {c.label} is on a link that no actuated joint moves")
        Cs = self._structural_compliance(c, kin, X_OP, placement, frame.parentJoint, joint_names)
        return ContactState(c, frame.parentJoint, placement, X_OP, X_BP, _frozen(H), _frozen(f), _frozen(H.T @ f),
                            _frozen(Cs), _frozen(H @ Cs @ H.T), joint_names)

    def _structural_compliance(self, c, kin, X_OP, placement, joint_id, joint_names) -> np.ndarray:
        C = c.structural_compliance
        if C is None:
            return np.zeros((6, 6))
        if isinstance(C, StructuralCompliance):
            cols = [self.hand.actuated_joint_names.index(n) for n in joint_names]
            J = kin.frame_jacobian(joint_id, placement, pin.LOCAL)[:, cols]
            return C.matrix(self.hand, kin, X_OP, J, joint_names)
        arr = check_array(C, f"structural_compliance of contact {c.label}")
        if arr.ndim == 1:
            arr = np.diag(arr)
        if self.planar and arr.shape == (3, 3):
            arr = check_positive_semidefinite(arr, f"structural_compliance of contact {c.label}", 3)
            return PLANAR_CONTACT_ROWS.T @ arr @ PLANAR_CONTACT_ROWS
        return check_positive_semidefinite(arr, f"structural_compliance of contact {c.label} (6x6, F_i coordinates)", 6)

    def _check_friction(self):
        for s in self.contacts:
            c, w = s.contact, s.wrench
            fn = w[2]
            ft = np.hypot(w[0], w[1])
            if fn < 0:
                warnings.warn(f"contact {c.label} pulls on the object (f_n = {fn:.4g} < 0); the stiffness assumes it "
                              "sticks", GraspWarning, stacklevel=3)
            elif c.kind != "complete" and c.mu is not None and ft > c.mu * fn * (1 + 1e-9):
                warnings.warn(f"contact {c.label}: tangential force {ft:.4g} exceeds mu*f_n = {c.mu * fn:.4g} "
                              "(outside the friction cone; it would slide)", GraspWarning, stacklevel=3)
            if c.kind == "soft" and c.m_max is not None and abs(w[5]) > c.m_max * (1 + 1e-9):
                warnings.warn(f"contact {c.label}: torsion {abs(w[5]):.4g} exceeds m_max = {c.m_max:.4g}",
                              GraspWarning, stacklevel=3)

    # ---- derived quantities ------------------------------------------------------------

    @cached_property
    def _constants(self):
        from .stiffness import contact_constants
        A = np.array([s.X_BP.inverse().action for s in self.contacts])
        return contact_constants(self.contacts, A, self.planar)

    @cached_property
    def _compliance_theta(self) -> np.ndarray:
        """C_θ = K_θ⁻¹ (eq. 3.15)."""
        return np.linalg.inv(self.joint_stiffness)

    @cached_property
    def _restriction(self) -> np.ndarray | None:
        # the grasp's joints among Pinocchio's tangent coordinates (None: all of them, in order)
        tv = self.joint_indices_v
        return None if np.array_equal(tv, np.arange(self.hand.model.nv)) else tv

    @cached_property
    def _data(self) -> pin.Data:
        # scratch Pinocchio data reused by the stiffness computations of this grasp (not thread-safe)
        return self.hand.model.createData()

    @cached_property
    def jacobian_condition(self) -> dict[str, float]:
        """Condition number of B_i = H_i J_θ,i on each contact's own joints (large: near-singular finger;
        K_e grows like 1/σ_min² and its domain of validity shrinks)."""
        from .stiffness import stiffness_terms
        terms = stiffness_terms(self, second_order=False)
        out, r = {}, 0
        for s in self.contacts:
            n_i = s.H.shape[0]
            cols = [self.joint_names.index(j) for j in s.joint_names]
            out[s.label] = float(np.linalg.cond(terms.B[r:r + n_i, cols]))
            r += n_i
        return out

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def joint_values(self) -> dict[str, float]:
        """The assembled joint values (actuated and passive) by name."""
        v = self.hand._values_from_q(self.q)
        return {n: float(v[self.hand.idx_v(n)]) for n in self.hand._joint_order}

    @property
    def resultant(self) -> np.ndarray:
        """Net wrench of the contact forces on the object, in B coordinates (zero for internal preload)."""
        total = np.zeros(6)
        for s in self.contacts:
            # a wrench in P maps to B by the dual of the twist map ^P_B J (eq. 3.12–3.13)
            total += s.X_BP.inverse().action.T @ s.wrench
        return total[_PLANAR_ROWS] if self.planar else total

    def with_joint_stiffness(self, joint_stiffness) -> "Grasp":
        """A copy of this grasp with another K_θ (same contacts and configuration)."""
        new = object.__new__(Grasp)
        new.__dict__.update({k: v for k, v in self.__dict__.items() if k != "_compliance_theta"})
        new.joint_stiffness = _frozen(self._check_stiffness(joint_stiffness, self.n_joints))
        return new

    def __repr__(self) -> str:
        kinds = ", ".join(f"{s.label}:{s.kind}" for s in self.contacts)
        return f"Grasp({self.hand.name!r}, {len(self.contacts)} contacts [{kinds}], {self.n_joints} joints)"

    # ---- thesis-style grasps ------------------------------------------------------------

    @staticmethod
    def from_matrices(J_theta, J_B, kinds, joint_stiffness, structural_compliance=None, forces=None,
                      jacobian_derivatives=None) -> "MatrixGrasp":
        """A grasp given as raw matrices, as in the thesis's examples (eqs. 3.16–3.22).

        Parameters
        ----------
        J_theta : sequence of (6, m_i) arrays (planar: (3, m_i))
            Fingertip Jacobians in contact coordinates, one per contact (columns: that finger's joints;
            the fingers' joints are concatenated in order, eq. 3.15/3.16).
        J_B : sequence of (6, 6) arrays (planar: (3, 3))
            ^P_B J_i, object twist in B to contact twist in P_i (eq. 1.4).
        kinds : sequence of str
        joint_stiffness : (m, m) array, m = Σ m_i
        structural_compliance : sequence of (6, 6) arrays or None
        forces : sequence of transmitted force vectors, or None
        jacobian_derivatives : sequence of (6, m_i, m_i) arrays, optional
            ∂J_θ,i/∂θ in contact (LOCAL) axes. Without them K_J = 0 (K_e = K_b).
        """
        return MatrixGrasp(J_theta, J_B, kinds, joint_stiffness, structural_compliance, forces, jacobian_derivatives)


class MatrixGrasp:
    """A grasp given by matrices (:meth:`Grasp.from_matrices`); accepted by :func:`grasp_stiffness`."""

    def __init__(self, J_theta, J_B, kinds, joint_stiffness, structural_compliance=None, forces=None,
                 jacobian_derivatives=None):
        J_theta, J_B, kinds = list(J_theta), list(J_B), list(kinds)
        if not (len(J_theta) == len(J_B) == len(kinds)) or not J_theta:
            raise InvalidGraspError(f"J_theta, J_B and kinds need one entry per contact; got {len(J_theta)}, "
                                    f"{len(J_B)}, {len(kinds)}")
        for name, seq in (("structural_compliance", structural_compliance), ("forces", forces),
                          ("jacobian_derivatives", jacobian_derivatives)):
            if seq is not None and (isinstance(seq, (str, dict)) or not hasattr(seq, "__len__")
                                    or len(seq) != len(kinds)):
                raise InvalidGraspError(f"{name} needs one entry per contact ({len(kinds)}), got {seq!r:.80}")
        first = check_array(J_theta[0], "J_theta[0]")
        self.planar = first.ndim == 2 and first.shape[0] == 3
        d = 3 if self.planar else 6
        emb = PLANAR_CONTACT_ROWS.T if self.planar else np.eye(6)  # contact coords -> spatial P rows
        embB = np.eye(6)[:, _PLANAR_ROWS] if self.planar else np.eye(6)
        sizes = []
        for i, J in enumerate(J_theta):
            sizes.append(check_array(J, f"J_theta[{i}]", (d, None)).shape[1])
        m = sum(sizes)
        offsets = np.cumsum([0] + sizes)
        self.joint_names = tuple(f"theta{k + 1}" for k in range(m))
        self.joint_stiffness = _frozen(check_positive_definite(joint_stiffness, "joint_stiffness", m))
        self.J = np.zeros((len(kinds), 6, m))
        self.dJ = np.zeros((len(kinds), 6, m, m)) if jacobian_derivatives is not None else None
        self.A = np.zeros((len(kinds), 6, 6))
        states = []
        for i, kind in enumerate(kinds):
            H = selection_matrix(kind, self.planar)
            cols = slice(offsets[i], offsets[i + 1])
            self.J[i][:, cols] = emb @ check_array(J_theta[i], f"J_theta[{i}]")
            A = check_array(J_B[i], f"J_B[{i}]", (d, d))
            # planar ^P_B J maps [x, y, θz] to [l, n, ω]; embed it in the spatial maps
            self.A[i] = emb @ A @ embB.T
            if self.dJ is not None:
                dJi = check_array(jacobian_derivatives[i], f"jacobian_derivatives[{i}]", (d, sizes[i], sizes[i]))
                self.dJ[i][:, cols, cols] = np.einsum("ab,bjk->ajk", emb, dJi)
            n_i = H.shape[0]
            f = np.zeros(n_i) if forces is None or forces[i] is None else check_array(forces[i], f"forces[{i}]")
            if f.shape != (n_i,):
                raise InvalidGraspError(f"forces[{i}] ({kind}) must have {n_i} components "
                                        f"{component_names(kind, self.planar)}, got shape {f.shape}")
            Cs = np.zeros((6, 6))
            if structural_compliance is not None and structural_compliance[i] is not None:
                Ci = check_positive_semidefinite(structural_compliance[i], f"structural_compliance[{i}]", d)
                Cs = emb @ Ci @ emb.T
            states.append(ContactState(Contact(finger=f"finger{i + 1}", kind=kind), -1, pin.SE3.Identity(),
                                       pin.SE3.Identity(), pin.SE3.Identity(), _frozen(H), _frozen(f),
                                       _frozen(H.T @ f), _frozen(Cs), _frozen(H @ Cs @ H.T),
                                       self.joint_names[cols]))
        self.contacts = tuple(states)

    @cached_property
    def _constants(self):
        from .stiffness import contact_constants
        return contact_constants(self.contacts, self.A, self.planar)

    @cached_property
    def _compliance_theta(self) -> np.ndarray:
        return np.linalg.inv(self.joint_stiffness)

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def with_joint_stiffness(self, joint_stiffness) -> "MatrixGrasp":
        new = object.__new__(MatrixGrasp)
        new.__dict__.update({k: v for k, v in self.__dict__.items() if k != "_compliance_theta"})
        new.joint_stiffness = _frozen(check_positive_definite(joint_stiffness, "joint_stiffness", self.n_joints))
        return new
