"""Resolving a grasp's contacts: frames, contact axes, transformations, forces and compliances, for all contacts
at once (the construction path of :class:`pingrasp.Grasp`).

For contact i on a frame F rigidly attached to joint j: the contact point p_i and the axes R_OP,i = (l, m, n)
(n = the normal into the object, docs/conventions.md) in world coordinates; P_i in B is X_BP = X_B⁻¹ X_OP; the
transformation ^P_BJ_i = Ad(X_BP⁻¹) (eq. 1.4: object body twist in B → twist of P_i in P_i axes); the fingertip
contact frame F_i coincides with P_i and rides joint j with placement X_j⁻¹ X_OP. The geometry is computed
with stacked numpy arrays (a loop of small numpy calls per contact dominated the construction of small grasps).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .compliance import StructuralCompliance
from .contacts import PLANAR_CONTACT_ROWS, Contact, component_names, selection_matrix
from .errors import InvalidGraspError
from .grasp_checks import FAR_CONTACT
from .hand.chain_kinematics import skew_stack
from .hand_tables import hand_tables, kinds_layout
from .io.arguments import check_bounded_array, is_bounded
from .results import ReadOnlyState
from .validation import check_symmetric, check_vector

__all__ = ["ContactState", "ContactSet", "resolve_contacts", "contact_frames", "contact_list", "adjoint", "skew_stack"]


@dataclass(frozen=True)
class ContactState(ReadOnlyState):
    """A contact resolved in a grasp (all arrays read-only).

    Attributes
    ----------
    contact : Contact
        The user's description.
    joint_id : int
        Pinocchio joint that carries the fingertip contact frame F_i (−1 for matrix grasps).
    frames : ndarray (3, 4, 4)
        Homogeneous transforms of P_i in world, of P_i in B, and of F_i on its joint (:attr:`X_OP`,
        :attr:`X_BP`, :attr:`placement` as ``pin.SE3``).
    J_B : ndarray (6, 6)
        ^P_BJ_i: object body twist in B → twist of P_i in P_i coordinates (eq. 1.4).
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
    frames: np.ndarray
    J_B: np.ndarray
    H: np.ndarray
    force: np.ndarray
    wrench: np.ndarray
    structural_compliance: np.ndarray
    compliance: np.ndarray
    joint_names: tuple

    @property
    def X_OP(self) -> pin.SE3:
        """Object contact frame P_i in world O."""
        return pin.SE3(self.frames[0])

    @property
    def X_BP(self) -> pin.SE3:
        """P_i in the object frame B."""
        return pin.SE3(self.frames[1])

    @property
    def placement(self) -> pin.SE3:
        """F_i relative to the frame of joint ``joint_id``."""
        return pin.SE3(self.frames[2])

    @property
    def kind(self) -> str:
        return self.contact.kind

    @property
    def label(self) -> str:
        return self.contact.label


def contact_list(contacts) -> list:
    """The contacts as a list, checked: a non-empty sequence of :class:`~pingrasp.Contact` (else
    :class:`~pingrasp.errors.InvalidGraspError`).

    Examples
    --------
    >>> len(contact_list([Contact(finger="f1")]))
    1
    """
    if contacts is None or isinstance(contacts, (str, Contact)) or not hasattr(contacts, "__iter__"):
        raise InvalidGraspError(f"contacts must be a list of pingrasp.Contact objects, got {type(contacts).__name__}")
    contacts = [c.contact if isinstance(c, ContactState) else c for c in contacts]   # grasp.contacts reused
    if not contacts:
        raise InvalidGraspError("a grasp needs at least one contact")
    for c in contacts:
        if not isinstance(c, Contact):
            raise InvalidGraspError(f"contacts must be pingrasp.Contact objects, got {type(c).__name__}")
    return contacts


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


_EYE3 = np.eye(3)
_EYE3.flags.writeable = False
_OFF_DIAGONAL = 1.0 - np.eye(6)
_OFF_DIAGONAL.flags.writeable = False


def _rowdot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products of (n, 3) arrays, one matrix product."""
    return (a[:, None, :] @ b[:, :, None])[:, 0, 0]


def contact_frames(normals: np.ndarray, tangents, given: np.ndarray | None = None,
                   per_grasp: int | None = None) -> np.ndarray:
    """Contact axes (n, 3, 3), columns (l, m, n): n = the normal, l = the tangent projected on the tangent plane
    (None: the world axis least aligned with n, projected, a deterministic completion), m = n × l.

    ``tangents``: a list of n 3-vectors or None; or, with the boolean mask ``given`` (n,), an (n, 3) array whose
    rows count where ``given`` is True (batches). ``per_grasp``: contacts per grasp of a batch's stacked normals,
    so that an error names the grasp and the contact.

    Examples
    --------
    >>> contact_frames(np.array([[0.0, 0.0, 2.0]]), [None])[0].tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    norm = np.sqrt(_rowdot(normals, normals))
    if not all(x > 1e-12 for x in norm.tolist()):   # also NaN
        bad = int(np.flatnonzero(~(norm > 1e-12))[0])
        where = f"contact {bad}" if per_grasp is None else f"grasp {bad // per_grasp}, contact {bad % per_grasp}"
        raise InvalidGraspError(f"contact normal must be a non-zero finite vector ({where}, counted from 0), "
                                f"got {normals[bad].tolist()}")
    out = np.empty((normals.shape[0], 3, 3))
    n = out[:, :, 2]
    np.divide(normals, norm[:, None], out=n)
    t = _EYE3[np.abs(n).argmin(axis=1)]
    if given is None:
        idx = [i for i, tan in enumerate(tangents) if tan is not None]
        if idx:
            t[idx] = [tangents[i] for i in idx]
    else:
        idx = np.flatnonzero(given)
        t[idx] = tangents[idx]
    t -= _rowdot(t, n)[:, None] * n
    tn = np.sqrt(_rowdot(t, t))
    if len(idx):
        tan = np.array([tangents[i] for i in idx]) if given is None else tangents[idx]
        ref = np.sqrt(np.einsum("ij,ij->i", tan, tan))
        bad = np.flatnonzero(~(tn[idx] > 1e-9 * np.maximum(ref, 1e-300)))
        if bad.size:
            i = idx[bad[0]]
            raise InvalidGraspError(f"contact tangent {np.asarray(tan[bad[0]]).tolist()} is parallel to the normal "
                                    f"{normals[i].tolist()}")
    np.divide(t, tn[:, None], out=out[:, :, 0])
    out[:, :, 1] = (skew_stack(n) @ out[:, :, 0, None])[:, :, 0]
    return out


def adjoint(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Spatial transformations (..., 6, 6) [[R, p̂ R], [0, R]] of the SE(3) elements (R (..., 3, 3), p (..., 3)):
    Pinocchio's ``SE3.action`` (twists [v; ω] of the child frame → parent frame).

    Examples
    --------
    >>> adjoint(np.eye(3)[None], np.array([[0.0, 0.0, 1.0]]))[0, :3, 3:].tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    """
    out = np.zeros(R.shape[:-2] + (6, 6))
    out[..., :3, :3] = R
    out[..., 3:, 3:] = R
    np.matmul(skew_stack(p), R, out=out[..., :3, 3:])
    return out


def _rows(contacts, attr: str, defaults: np.ndarray, sizes, what: str) -> np.ndarray:
    """Stack the 3-vectors ``getattr(c, attr)`` of the contacts over ``defaults`` (rows for None; ``defaults``
    itself when no contact gives one), validated in bulk: one conversion and one finiteness test for all contacts
    (per-contact checks only to word an error)."""
    given = [(i, getattr(c, attr)) for i, c in enumerate(contacts) if getattr(c, attr) is not None]
    if not given:
        return defaults
    if len(given) == len(contacts) and 3 in sizes:   # all given: no defaults to keep
        try:
            vals = np.array([v for _, v in given], dtype=float)
            if vals.shape == (len(contacts), 3) and is_bounded(vals):
                return vals
        except (TypeError, ValueError, OverflowError):
            pass
    out = defaults.copy()
    try:
        vals = np.array([v for _, v in given], dtype=float)
        ok = vals.ndim == 2 and vals.shape[1] in sizes and is_bounded(vals)
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:  # mixed sizes, or a bad value: one by one, with the validator's message
        for i, v in given:
            x = check_vector(v, f"{what} of contact {contacts[i].label}", sizes)
            out[i, :x.size] = check_bounded_array(x, f"{what} of contact {contacts[i].label}")
        return out
    out[[i for i, _ in given], :vals.shape[1]] = vals
    return out


def _points_and_normals(contacts, R_f, p_f, planar: bool):
    sizes = (2, 3) if planar else (3,)
    points = _rows(contacts, "point", p_f, sizes, "point")
    if not planar:
        normals = _rows(contacts, "normal", R_f[:, :, 2], sizes, "normal")
        tangents = [None if c.tangent is None else
                    check_bounded_array(check_vector(c.tangent, f"tangent of contact {c.label}", 3),
                                        f"tangent of contact {c.label}") for c in contacts]
        return points, normals, tangents
    for c in contacts:
        if c.normal is None:
            raise InvalidGraspError(f"contact {c.label}: a planar hand needs the contact normal (a 2-vector)")
    normals = _rows(contacts, "normal", np.zeros((len(contacts), 3)), sizes, "normal")
    given3 = [c for c in contacts if np.size(c.normal) == 3]
    if given3 and np.any(np.abs(normals[:, 2]) > 1e-9 * np.linalg.norm(normals, axis=1)):
        bad = int(np.argmax(np.abs(normals[:, 2])))
        raise InvalidGraspError(f"contact {contacts[bad].label}: the normal of a planar contact must lie in the xy plane")
    normals[:, 2] = 0.0
    tangents = [np.array([nv[1], -nv[0], 0.0]) for nv in normals]  # l = (n_y, -n_x): l × n = +z
    return points, normals, tangents


def _forces(contacts, layout, planar: bool) -> np.ndarray | None:
    """The contacts' transmitted forces, concatenated (validated in bulk; None when no contact has one)."""
    b = layout.bounds_list
    sizes = [b[i + 1] - b[i] for i in range(len(contacts))]
    forces = [c.force for c in contacts]
    if all(f is None for f in forces):
        return None
    try:
        if all(type(f) is np.ndarray and f.shape == (n_i,) for f, n_i in zip(forces, sizes)):
            out = np.concatenate(forces).astype(float, copy=False)
        else:
            flat = []
            for f, n_i in zip(forces, sizes):
                if f is None:
                    flat.extend([0.0] * n_i)
                elif len(f) != n_i:
                    raise ValueError
                else:
                    flat.extend(f)
            out = np.array(flat, dtype=float)
        if out.shape == (sum(sizes),) and is_bounded(out):
            return out
    except (TypeError, ValueError, OverflowError):
        pass
    for c, n_i in zip(contacts, sizes):  # find the culprit
        if c.force is None:
            continue
        f = check_bounded_array(c.force, f"force of contact {c.label}")
        if f.shape != (n_i,):
            raise InvalidGraspError(
                f"force of contact {c.label} ({c.kind}{', planar' if planar else ''}) must have the {n_i} components "
                f"{component_names(c.kind, planar)}, got shape {f.shape}")
    raise InvalidGraspError("contact forces must be numbers")  # pragma: no cover - the loop names the culprit


def _structural_compliance(c, hand, kin, X_OP, placement, joint_id, joint_names, planar) -> np.ndarray | None:
    """C_s,i in F_i axes (6×6), None for a rigid contact; checked for symmetry here, for PSD in bulk later."""
    C = c.structural_compliance
    if C is None:
        return None
    if isinstance(C, StructuralCompliance):
        cols = [hand.actuated_joint_names.index(n) for n in joint_names]
        J = kin.frame_jacobian(joint_id, placement, pin.LOCAL)[:, cols]
        return C.matrix(hand, kin, X_OP, J, joint_names)
    arr = check_bounded_array(C, f"structural_compliance of contact {c.label}")
    if arr.ndim == 1:
        arr = np.diag(arr)
    if planar and arr.shape == (3, 3):
        arr = check_symmetric(arr, f"structural_compliance of contact {c.label}", 3)
        return PLANAR_CONTACT_ROWS.T @ arr @ PLANAR_CONTACT_ROWS
    return check_symmetric(arr, f"structural_compliance of contact {c.label} (6x6, F_i coordinates)", 6)


def _bulk_compliances(contacts, planar: bool):
    """The given structural compliances as one (k, 6, 6) stack and their contact indices, when every one is a plain
    finite symmetric 6×6 float matrix (the common case: one conversion and one test for all); None otherwise (then
    each is read by :func:`_structural_compliance`, with its message)."""
    vals = [c.structural_compliance for c in contacts]
    idx = [i for i, v in enumerate(vals) if v is not None]
    if not idx:
        return None, idx
    vals = [vals[i] for i in idx]
    if planar or not all(type(v) is np.ndarray and v.shape == (6, 6) and v.dtype == np.float64 for v in vals):
        return None
    Cs = np.array(vals)
    if not is_bounded(Cs):                          # NaN, inf or too large: worded one by one
        return None
    if (Cs * _OFF_DIAGONAL).any() and not (Cs == Cs.transpose(0, 2, 1)).all():   # diagonal ones are symmetric
        return None
    return Cs, idx


def _check_compliances_psd(contacts, Cs: np.ndarray, given) -> None:
    """Positive semi-definite structural compliances, all in one batched eigenvalue call."""
    idx = [i for i, g in enumerate(given) if g]
    if not idx:
        return
    ev = np.linalg.eigvalsh(Cs[idx])
    scale = np.maximum(np.abs(ev).max(axis=1), 1e-300)
    bad = np.flatnonzero(ev[:, 0] < -1e-10 * scale)
    if bad.size:
        c = contacts[idx[bad[0]]]
        raise InvalidGraspError(f"structural_compliance of contact {c.label} must be positive semi-definite; its "
                                f"smallest eigenvalue is {ev[bad[0], 0]:.6g}")


_ZEROS: dict = {}


def _zeros(shape: tuple) -> np.ndarray:
    """A read-only array of zeros of this shape, shared (nothing can write into it)."""
    z = _ZEROS.get(shape)
    if z is None:
        z = np.zeros(shape)
        z.flags.writeable = False
        if len(_ZEROS) > 256:
            _ZEROS.clear()
        _ZEROS[shape] = z
    return z


class ContactSet(ReadOnlyState):
    """The contacts of a grasp resolved with stacked, read-only arrays (what :class:`ContactState` views).

    Attributes
    ----------
    layout : KindsLayout
        Transmitted rows, signs and bounds of the contacts' kinds (:func:`pingrasp.hand_tables.kinds_layout`).
    kinds : tuple of str
    contacts : tuple of Contact
        The user's contacts (matrix grasps: ``Contact(finger="finger<i>", kind=...)``, made on first use).
    joint_ids : tuple of int
    frames : (n_c, 3, 4, 4) array
        X_OP, X_BP and the placement of F_i on its joint (:class:`ContactState`; made on first use).
    points : (n_c, 3) array
        The contact points in world coordinates.
    J_B : (n_c, 6, 6) array
        ^P_BJ_i (eq. 1.4).
    joint_adjoints : (n_c, 6, 6) array or None
        Ad(X_jF⁻¹): a joint's LOCAL twist → the twist of F_i in F_i axes (None for matrix grasps).
    rows, signs, bounds : arrays
        As in the layout.
    forces : (n,) array
    wrenches : (n_c, 6) array
    structural_compliances : (n_c, 6, 6) array
    C : (n, n) array
        blkdiag(H_i C_s,i H_iᵀ) (eq. 3.20).
    chains : tuple of tuples of str
    """

    __slots__ = ("layout", "given_contacts", "joint_ids", "given_frames", "frame_parts", "points", "J_B",
                 "joint_adjoints", "forces", "wrenches", "structural_compliances", "C", "chains", "given_rigid")

    def __init__(self, layout, joint_ids, J_B, joint_adjoints, forces, Cs, chains, contacts=None, frames=None,
                 frame_parts=None, points=None):
        n_c, n = len(layout.kinds), layout.n
        if forces is None:   # shared read-only zeros
            forces, wrenches = _zeros((n,)), _zeros((n_c, 6))
        else:
            wrenches = np.zeros((n_c, 6))
            wrenches.put(layout.rows, forces if layout.positive else layout.signs * forces)
        if Cs is not None:
            C = np.zeros((n, n))
            C.put(layout.block_target, Cs.take(layout.block_source))
            if not layout.positive:
                C *= layout.signs[:, None] * layout.signs
        else:
            Cs, C = _zeros((n_c, 6, 6)), _zeros((n, n))
        self.layout, self.given_contacts, self.joint_ids, self.chains = layout, contacts, tuple(joint_ids), chains
        self.given_frames, self.frame_parts, self.points = frames, frame_parts, points
        self.J_B, self.joint_adjoints, self.forces = J_B, joint_adjoints, forces
        self.wrenches, self.structural_compliances, self.C = wrenches, Cs, C
        self.given_rigid = None   # set by a builder that knows it (pingrasp.grasp_lean)
        for a in (J_B, joint_adjoints, forces, wrenches, Cs, C, points):
            if a is not None:
                a.setflags(write=False)

    @classmethod
    def from_states(cls, states, planar: bool) -> "ContactSet":
        """The stacked arrays of a sequence of :class:`ContactState` (the per-contact views, stacked back)."""
        states = tuple(states)
        kinds = [st.kind for st in states]
        forces = np.concatenate([st.force for st in states]) if any(st.force.any() for st in states) else None
        Cs = np.array([st.structural_compliance for st in states])
        frames = np.array([st.frames for st in states])
        frames.flags.writeable = False
        return cls(kinds_layout(kinds, planar), [st.joint_id for st in states], np.array([st.J_B for st in states]),
                   None, forces, Cs if Cs.any() else None, tuple(st.joint_names for st in states),
                   contacts=tuple(st.contact for st in states), frames=frames, points=frames[:, 0, :3, 3].copy())

    def __len__(self) -> int:
        return len(self.layout.kinds)

    kinds = property(lambda self: self.layout.kinds)
    rows = property(lambda self: self.layout.rows)
    signs = property(lambda self: self.layout.signs)
    bounds = property(lambda self: self.layout.bounds)

    @property
    def H(self) -> tuple:
        """H_i of every contact (eq. 3.6)."""
        return tuple(selection_matrix(k, self.layout.planar) for k in self.layout.kinds)

    @property
    def rigid(self) -> tuple:
        """Per contact: no structural compliance on its transmitted components (C̃_i = 0)."""
        if self.given_rigid is not None:
            return self.given_rigid
        lay = self.layout
        n_c = len(lay.kinds)
        if self.C is _ZEROS.get(self.C.shape):
            return (True,) * n_c
        nz = (self.structural_compliances.take(lay.block_source) != 0.0).tolist()   # the blocks H_i C_s,i H_iᵀ
        b, out, k = lay.bounds_list, [], 0
        for i in range(n_c):
            size = (b[i + 1] - b[i]) ** 2
            out.append(not any(nz[k:k + size]))
            k += size
        return tuple(out)

    @property
    def contacts(self) -> tuple:
        if self.given_contacts is None:
            self.given_contacts = tuple(Contact(finger=f"finger{i + 1}", kind=k) for i, k in enumerate(self.kinds))
        return self.given_contacts

    @property
    def frames(self) -> np.ndarray:
        if self.given_frames is None:
            self.given_frames = _frames(*self.frame_parts)
        return self.given_frames

    def states(self) -> tuple:
        """One :class:`ContactState` per contact, holding read-only views of the stacked arrays."""
        b, C, f, H, frames = self.layout.bounds_list, self.C, self.forces, self.H, self.frames
        return tuple(ContactState(c, self.joint_ids[i], frames[i], self.J_B[i], H[i], f[b[i]:b[i + 1]],
                                  self.wrenches[i], self.structural_compliances[i], C[b[i]:b[i + 1], b[i]:b[i + 1]],
                                  self.chains[i]) for i, c in enumerate(self.contacts))


def _frames(R_OP: np.ndarray, points: np.ndarray, object_pose: pin.SE3, T_j: np.ndarray) -> np.ndarray:
    """X_OP, X_BP = X_B⁻¹ X_OP and X_jF = X_j⁻¹ X_OP of every contact, (n_c, 3, 4, 4), read-only."""
    n_c = R_OP.shape[0]
    R_B, p_B = object_pose.rotation, object_pose.translation
    R_j, p_j = T_j[:, :3, :3], T_j[:, :3, 3]
    frames = np.zeros((n_c, 3, 4, 4))
    frames[:, :, 3, 3] = 1.0
    frames[:, 0, :3, :3], frames[:, 0, :3, 3] = R_OP, points
    frames[:, 1, :3, :3], frames[:, 1, :3, 3] = R_B.T @ R_OP, (points - p_B) @ R_B
    frames[:, 2, :3, :3] = R_j.transpose(0, 2, 1) @ R_OP
    frames[:, 2, :3, 3] = ((points - p_j)[:, None, :] @ R_j)[:, 0]
    frames.flags.writeable = False
    return frames


def _compliances(contacts, hand, kin, frame_parts, jids, chains, planar: bool) -> np.ndarray | None:
    """C_s,i of every contact (n_c, 6, 6), zero for rigid ones (None: all rigid); checks each contact's chain
    (raising for a contact that no actuated joint moves) in the contacts' order, as the per-contact path did."""
    n_c = len(contacts)
    for c, chain in zip(contacts, chains):
        if not chain:
            raise InvalidGraspError(f"contact {c.label} is on a link that no actuated joint moves")
    bulk = _bulk_compliances(contacts, planar)
    if bulk is not None:
        vals, idx = bulk
        if not idx:
            return None
        Cs = np.zeros((n_c, 6, 6))
        Cs[idx] = vals
        if vals.min() >= 0 and not (vals * _OFF_DIAGONAL).any():
            return Cs   # diagonal with non-negative entries (its eigenvalues): positive semi-definite
        _check_compliances_psd(contacts, Cs, [i in idx for i in range(n_c)])
        return Cs
    frames = _frames(*frame_parts)
    Cs, given = np.zeros((n_c, 6, 6)), [False] * n_c
    for i, c in enumerate(contacts):
        if c.structural_compliance is not None:
            Cs[i] = _structural_compliance(c, hand, kin, pin.SE3(frames[i, 0]), pin.SE3(frames[i, 2]), jids[i],
                                           chains[i], planar)
            given[i] = True
    _check_compliances_psd(contacts, Cs, given)
    return Cs



def resolve_contacts(hand, kin, object_pose: pin.SE3, contacts, planar: bool):
    """The :class:`ContactSet` of a grasp's contacts at the kinematic state ``kin`` (module docstring), the
    contacts' :class:`~pingrasp.hand_tables.ContactLayout`, and for the construction checks each contact point's
    distance from its frame's origin and the distance of that origin from the first joint of its chain (the finger's
    reach; None when every point is its frame's origin).

    All contacts are computed stacked, in a fixed number of numpy calls (a loop of small numpy calls per contact
    dominated the construction of small grasps)."""
    lay = hand_tables(hand).contact_layout(contacts, planar)
    jids = lay.joint_ids
    oMi = kin.data.oMi
    T_j = np.array([oMi[j].homogeneous for j in jids])
    T_f = T_j @ lay.placements
    p_f = T_f[:, :3, 3]
    points, normals, tangents = _points_and_normals(contacts, T_f[:, :3, :3], p_f, planar)
    R_OP = contact_frames(normals, tangents)
    n_c = len(contacts)
    # X_PB = X_BP⁻¹ and X_Fj = X_jF⁻¹ share their form: rotation R_OPᵀ R, translation R_OPᵀ (origin − p)
    R_PO = R_OP.transpose(0, 2, 1)
    rot, org = np.empty((2, n_c, 3, 3)), np.empty((2, n_c, 3, 1))
    rot[0], rot[1] = R_PO @ object_pose.rotation, R_PO @ T_j[:, :3, :3]
    org[0, :, :, 0], org[1, :, :, 0] = object_pose.translation - points, T_j[:, :3, 3] - points
    Ad = adjoint(rot, (R_PO @ org)[..., 0])                   # [Ad(X_PB) = ^P_BJ_i (eq. 1.4), Ad(X_Fj)]
    forces = _forces(contacts, lay.kinds, planar)
    parts = (R_OP, points, object_pose, T_j)
    Cs = _compliances(contacts, hand, kin, parts, jids, lay.chains, planar)
    offsets = reaches = None
    if points is not p_f:
        gap = points - p_f
        offsets = np.sqrt((gap * gap).sum(axis=1))
        if (offsets > FAR_CONTACT[0]).any():   # closer points are never far
            roots = lay.root_origins if lay.root_origins is not None else np.array(
                [oMi[i.root_joint].translation for i in lay.infos])
            gap = p_f - roots
            reaches = np.sqrt((gap * gap).sum(axis=1))
    cs = ContactSet(lay.kinds, jids, Ad[0], Ad[1], forces, Cs, lay.chains, tuple(contacts), frame_parts=parts,
                    points=points)
    return cs, lay, offsets, reaches

