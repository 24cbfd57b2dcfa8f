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
from .validation import check_array, check_symmetric, check_vector

__all__ = ["ContactState", "resolve_contacts", "contact_frames", "adjoint"]


@dataclass(frozen=True)
class ContactState:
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


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (n, 3) arrays (np.cross costs ~50 µs of axis juggling at these sizes)."""
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def contact_frames(normals: np.ndarray, tangents: list) -> np.ndarray:
    """Contact axes (n, 3, 3), columns (l, m, n): n = the normal, l = the tangent projected on the tangent plane
    (None: the world axis least aligned with n, projected, a deterministic completion), m = n × l.

    Examples
    --------
    >>> contact_frames(np.array([[0.0, 0.0, 2.0]]), [None])[0].tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    norm = np.sqrt((normals * normals).sum(axis=1))
    bad = np.flatnonzero(~(norm > 1e-12))
    if bad.size:
        raise InvalidGraspError(f"contact normal must be a non-zero finite vector, got {normals[bad[0]].tolist()}")
    n = normals / norm[:, None]
    t = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    for i, tan in enumerate(tangents):
        if tan is not None:
            t[i] = tan
    t = t - (t * n).sum(axis=1)[:, None] * n
    tn = np.sqrt((t * t).sum(axis=1))
    given = np.array([tan is not None for tan in tangents])
    ref = np.array([np.linalg.norm(tan) if tan is not None else 1.0 for tan in tangents])
    bad = np.flatnonzero(given & ~(tn > 1e-9 * np.maximum(ref, 1e-300)))
    if bad.size:
        raise InvalidGraspError(f"contact tangent {tangents[bad[0]].tolist()} is parallel to the normal "
                                f"{normals[bad[0]].tolist()}")
    ll = t / tn[:, None]
    return np.stack([ll, _cross(n, ll), n], axis=2)


def adjoint(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Spatial transformations (n, 6, 6) [[R, p̂ R], [0, R]] of the SE(3) elements (R (n,3,3), p (n,3)): Pinocchio's
    ``SE3.action`` (twists [v; ω] of the child frame → parent frame)."""
    n = R.shape[0]
    P = np.zeros((n, 3, 3))
    P[:, 0, 1], P[:, 0, 2], P[:, 1, 2] = -p[:, 2], p[:, 1], -p[:, 0]
    P[:, 1, 0], P[:, 2, 0], P[:, 2, 1] = p[:, 2], -p[:, 1], p[:, 0]
    out = np.zeros((n, 6, 6))
    out[:, :3, :3] = out[:, 3:, 3:] = R
    out[:, :3, 3:] = P @ R
    return out


def _rows(contacts, attr: str, defaults: np.ndarray, sizes, what: str) -> np.ndarray:
    """Stack the 3-vectors ``getattr(c, attr)`` of the contacts over ``defaults`` (rows for None), validated in
    bulk: one conversion and one finiteness test for all contacts (per-contact checks only to word an error)."""
    out = defaults.copy()
    given = [(i, getattr(c, attr)) for i, c in enumerate(contacts) if getattr(c, attr) is not None]
    if not given:
        return out
    try:
        vals = np.array([v for _, v in given], dtype=float)
        ok = vals.ndim == 2 and vals.shape[1] in sizes and np.isfinite(vals).all()
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:  # mixed sizes, or a bad value: one by one, with the validator's message
        for i, v in given:
            x = check_vector(v, f"{what} of contact {contacts[i].label}", sizes)
            out[i, :x.size] = x
        return out
    out[[i for i, _ in given], :vals.shape[1]] = vals
    return out


def _points_and_normals(contacts, R_f, p_f, planar: bool):
    sizes = (2, 3) if planar else (3,)
    points = _rows(contacts, "point", p_f, sizes, "point")
    if not planar:
        normals = _rows(contacts, "normal", R_f[:, :, 2], sizes, "normal")
        tangents = [None if c.tangent is None else check_vector(c.tangent, f"tangent of contact {c.label}", 3)
                    for c in contacts]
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


def _forces(contacts, H_list, planar: bool) -> np.ndarray:
    """The contacts' transmitted forces, concatenated (validated in bulk)."""
    sizes = [H.shape[0] for H in H_list]
    flat = []
    try:
        for c, n_i in zip(contacts, sizes):
            if c.force is None:
                flat.extend([0.0] * n_i)
            elif len(c.force) != n_i:
                raise ValueError
            else:
                flat.extend(c.force)
        out = np.array(flat, dtype=float)
        if out.shape == (sum(sizes),) and np.isfinite(out).all():
            return out
    except (TypeError, ValueError, OverflowError):
        pass
    for c, n_i in zip(contacts, sizes):  # find the culprit
        if c.force is None:
            continue
        f = check_array(c.force, f"force of contact {c.label}")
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
    arr = check_array(C, f"structural_compliance of contact {c.label}")
    if arr.ndim == 1:
        arr = np.diag(arr)
    if planar and arr.shape == (3, 3):
        arr = check_symmetric(arr, f"structural_compliance of contact {c.label}", 3)
        return PLANAR_CONTACT_ROWS.T @ arr @ PLANAR_CONTACT_ROWS
    return check_symmetric(arr, f"structural_compliance of contact {c.label} (6x6, F_i coordinates)", 6)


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


def _homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def resolve_contacts(hand, kin, object_pose: pin.SE3, contacts, planar: bool):
    """The :class:`ContactState` of every contact of a grasp at the kinematic state ``kin`` (module docstring),
    and for the construction checks each contact point's distance from its frame's origin and the distance of
    that origin from the first joint of its chain (the finger's reach).

    The arrays of all contacts are computed stacked and frozen once; each state holds read-only views."""
    model = hand.model
    fids = [hand.finger_frame_id(c.finger) if c.finger is not None else hand.frame_id(c.frame, what=f"contact {c.label}")
            for c in contacts]
    jids = [model.frames[f].parentJoint for f in fids]
    T_j = np.array([kin.data.oMi[j].homogeneous for j in jids])
    T_f = T_j @ np.array([hand.frame_placement(f) for f in fids])
    points, normals, tangents = _points_and_normals(contacts, T_f[:, :3, :3], T_f[:, :3, 3], planar)
    R_OP = contact_frames(normals, tangents)
    R_B, p_B = object_pose.rotation, object_pose.translation
    R_BP, p_BP = R_B.T @ R_OP, (points - p_B) @ R_B
    R_PB = R_BP.transpose(0, 2, 1)
    J_B = adjoint(R_PB, -(R_PB @ p_BP[:, :, None])[:, :, 0])      # Ad(X_BP⁻¹), eq. 1.4
    R_j, p_j = T_j[:, :3, :3], T_j[:, :3, 3]
    frames = np.stack([_homogeneous(R_OP, points), _homogeneous(R_BP, p_BP),
                       _homogeneous(R_j.transpose(0, 2, 1) @ R_OP, ((points - p_j)[:, None, :] @ R_j)[:, 0])], axis=1)
    H_list = [selection_matrix(c.kind, planar) for c in contacts]
    forces = _forces(contacts, H_list, planar)
    n_c = len(contacts)
    Cs, given, chains = np.zeros((n_c, 6, 6)), [False] * n_c, []
    for i, c in enumerate(contacts):
        chains.append(tuple(hand.chain_joints(jids[i])))
        if not chains[-1]:
            raise InvalidGraspError(f"contact {c.label} is on a link that no actuated joint moves")
        if c.structural_compliance is not None:
            C = _structural_compliance(c, hand, kin, pin.SE3(frames[i, 0]), pin.SE3(frames[i, 2]), jids[i],
                                       chains[-1], planar)
            Cs[i], given[i] = C, True
    _check_compliances_psd(contacts, Cs, given)
    origins = T_f[:, :3, 3]
    roots = np.array([kin.data.oMi[model.supports[j][1]].translation for j in jids])
    offsets = np.sqrt(((points - origins) ** 2).sum(axis=1))
    reaches = np.sqrt(((origins - roots) ** 2).sum(axis=1))
    return _states(contacts, jids, frames, J_B, H_list, forces, Cs, chains), offsets, reaches


def _states(contacts, jids, frames, J_B, H_list, forces, Cs, chains) -> tuple:
    sizes = np.cumsum([0] + [H.shape[0] for H in H_list])
    wrenches = np.zeros((len(contacts), 6))
    for i, H in enumerate(H_list):
        wrenches[i] = H.T @ forces[sizes[i]:sizes[i + 1]]
    compliances = [H @ Cs[i] @ H.T for i, H in enumerate(H_list)]
    for a in (frames, J_B, forces, wrenches, Cs):
        a.flags.writeable = False
    return tuple(ContactState(c, jids[i], frames[i], J_B[i], H_list[i], forces[sizes[i]:sizes[i + 1]], wrenches[i],
                              Cs[i], _frozen(compliances[i]), chains[i]) for i, c in enumerate(contacts))
