"""The common case of a grasp's construction in few numpy calls (issue 11): what :class:`pingrasp.Grasp` builds for a
spatial hand whose contacts give their normals, forces and structural compliances as plain float arrays.

Each small numpy call costs microseconds, more than the arithmetic it does on a few contacts, so this path reads
the contacts' inputs once, validates them in bulk (one bound test per kind of input) and computes the contact axes
of all contacts in plain Python floats. Anything else — a missing or doubtful value, a point or tangent given, a
planar hand, a component compliance model, a contact on a link no actuated joint moves — returns None, and the
caller takes the general path (:func:`pingrasp.grasp_contacts.resolve_contacts`), which words every error and
handles every case. The two paths compute the same quantities by the same formulas (tests/test_grasp_lean.py
compares them); nothing is cached across grasps except what depends on the hand and the contacts' frames and kinds
(:meth:`pingrasp.hand_tables.HandTables.contact_layout`), never on a contact's (mutable) arrays.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .errors import InvalidGraspError
from .grasp_contacts import ContactSet, adjoint
from .hand_tables import hand_tables
from .io.arguments import MAX_MAGNITUDE
from .kernel import kernel_contact_frames, kernel_contact_inputs, kernel_rigid_pose
from .validation import check_array

__all__ = ["resolve_common", "contact_axes_list", "bounded", "as_se3", "pose_parts", "configuration"]

_OFF_DIAGONAL = 1.0 - np.eye(6)
_OFF_DIAGONAL.flags.writeable = False
_MAX, _MIN = np.maximum.reduce, np.minimum.reduce   # the ufunc reductions: ndarray.max() wraps them in Python


def bounded(a: np.ndarray) -> bool:
    """Every entry finite and within ±MAX_MAGNITUDE (NaN propagates through the maximum and compares false): the
    test of :func:`pingrasp.io.arguments.is_bounded`, in two numpy calls.

    Examples
    --------
    >>> bounded(np.array([1.0, -2.0])), bounded(np.array([1.0, np.nan]))
    (True, False)
    """
    return bool(_MAX(np.abs(a), None) <= MAX_MAGNITUDE)


def _plain(a, shape: tuple) -> bool:
    """A float64 ndarray of this shape (what the bulk path reads without conversion)."""
    return type(a) is np.ndarray and a.dtype.char == "d" and a.shape == shape


def contact_axes_list(normals: list) -> list | None:
    """Contact axes [[l, m, n] as columns] of each normal (a list of 3-lists of floats), as
    :func:`pingrasp.grasp_contacts.contact_frames` makes them without tangents (n normalised; l the world axis least
    aligned with n, projected on the tangent plane; m = n × l), in Python floats; None if a normal is zero, not
    finite or beyond ±MAX_MAGNITUDE (the general path then words the error).

    Examples
    --------
    >>> contact_axes_list([[0.0, 0.0, 2.0]])
    [[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]]
    """
    out = []
    for x, y, z in normals:
        if not (abs(x) <= MAX_MAGNITUDE and abs(y) <= MAX_MAGNITUDE and abs(z) <= MAX_MAGNITUDE):
            return None
        s = math.sqrt(x * x + y * y + z * z)
        if not s > 1e-12:
            return None
        n0, n1, n2 = x / s, y / s, z / s
        a0, a1, a2 = abs(n0), abs(n1), abs(n2)
        if a0 <= a1 and a0 <= a2:     # argmin |n| (the first of equal ones), t = e − (e·n) n
            t0, t1, t2 = 1.0 - n0 * n0, 0.0 - n0 * n1, 0.0 - n0 * n2
        elif a1 <= a2:
            t0, t1, t2 = 0.0 - n1 * n0, 1.0 - n1 * n1, 0.0 - n1 * n2
        else:
            t0, t1, t2 = 0.0 - n2 * n0, 0.0 - n2 * n1, 1.0 - n2 * n2
        tn = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        l0, l1, l2 = t0 / tn, t1 / tn, t2 / tn
        out.append([[l0, n1 * l2 - n2 * l1, n0], [l1, n2 * l0 - n0 * l2, n1], [l2, n0 * l1 - n1 * l0, n2]])
    return out


def _forces(contacts, bounds) -> np.ndarray | None | bool:
    """The concatenated forces when every contact gives a float array of its size within the bound (None: no
    contact gives one); False otherwise (the general path)."""
    forces = [c.force for c in contacts]
    missing = 0
    for i, f in enumerate(forces):
        if f is None:
            missing += 1
        elif not _plain(f, (bounds[i + 1] - bounds[i],)):
            return False
    if missing:   # none given: no forces; some: the general path fills the zeros
        return None if missing == len(forces) else False
    out = np.concatenate(forces)
    return out if bounded(out) else False


def _compliances(contacts) -> np.ndarray | None | bool:
    """C_s,i (n_c, 6, 6) when every given one is a float 6×6 array within the bound, symmetric and positive
    semi-definite by inspection (diagonal, non-negative); None when all contacts are rigid; False otherwise (the
    general path checks them, with an eigenvalue test)."""
    Cs = None
    for i, c in enumerate(contacts):
        C = c.structural_compliance
        if C is None:
            continue
        if not _plain(C, (6, 6)):
            return False
        if Cs is None:
            Cs = np.zeros((len(contacts), 6, 6))
        Cs[i] = C
    if Cs is None:
        return None
    if not bounded(Cs) or np.count_nonzero(Cs * _OFF_DIAGONAL) or not _MIN(Cs.reshape(-1, 36)[:, ::7], None) >= 0.0:
        return False
    return Cs


def resolve_common(lay, oMi, object_pose, contacts):
    """:func:`pingrasp.grasp_contacts.resolve_contacts` for the common case of the module docstring: the
    :class:`ContactSet` (with the contact points at the frames' origins, so no far-contact distances), or None.

    ``lay``: the contacts' :class:`~pingrasp.hand_tables.ContactLayout`; ``oMi``: the joints' world placements of
    the kinematic state; ``object_pose``: (pin.SE3, R_B, p_B), the object pose and its rotation and translation."""
    if not all(lay.chains):
        return None
    inputs = kernel_contact_inputs(contacts, lay.kinds.bounds)   # read in one compiled call (None: kernel off)
    if inputs is False:
        return None
    if inputs is None:
        given = _given_inputs(contacts, lay.kinds.bounds_list)
        if given is None:
            return None
        normals, forces, Cs = given
    else:
        N, given_mask, forces, Cs = inputs
    jids = lay.joint_ids
    T_j = np.array([oMi[j].homogeneous for j in jids])
    pose, R_B, p_B = object_pose
    T_f = T_j @ lay.placements   # numpy's product on both paths: the default normals (+z) tie-break alike
    if inputs is None:
        R_OP, points, Ad = _contact_frames(T_j, T_f, normals, R_B, p_B)
    else:   # the same, compiled
        frames = kernel_contact_frames(T_j, T_f, N, given_mask, R_B, p_B)
        if frames is None:   # a normal to refuse, or an unexpected layout: the general path
            return None
        R_OP, points, Ad = frames
    if R_OP is None:
        return None
    n_c = len(contacts)
    cs = ContactSet(lay.kinds, jids, Ad[0], Ad[1], forces, Cs, lay.chains, tuple(contacts),
                    frame_parts=(R_OP, points, pose, T_j), points=points)
    if Cs is None:
        cs.given_rigid = (True,) * n_c
    else:   # diagonal C_s,i: H_i C_s,i H_iᵀ is the diagonal of C on contact i's rows
        d, b = cs.C.diagonal().tolist(), lay.kinds.bounds_list
        cs.given_rigid = tuple(not any(d[b[i]:b[i + 1]]) for i in range(n_c))
    return cs


def _given_inputs(contacts, bounds: list) -> tuple | None:
    """(normals (3-lists, None for the frame's +z), forces or None, C_s,i (n_c, 6, 6) or None) of contacts that give
    no point and no tangent and plain float arrays (the numpy reading of :func:`resolve_common`, the reference of
    :func:`pingrasp.kernel.kernel_contact_inputs`); None for the general path."""
    normals = []
    for c in contacts:
        if c.point is not None or c.tangent is not None:
            return None
        if c.normal is None:
            normals.append(None)
        elif _plain(c.normal, (3,)):
            normals.append(c.normal.tolist())
        else:
            return None
    forces = _forces(contacts, bounds)
    Cs = _compliances(contacts) if forces is not False else False
    return None if Cs is False else (normals, forces, Cs)


def _contact_frames(T_j, T_f, normals, R_B, p_B) -> tuple:
    """(R_OP, points, [Ad(X_PB), Ad(X_Fj)]) of :func:`resolve_common` in numpy for joints at T_j and contact frames at
    T_f (the reference of :func:`pingrasp.kernel.kernel_contact_frames`); (None, None, None) for a normal to
    refuse."""
    if None in normals:   # the frame's +z axis
        z = T_f[:, :3, 2].tolist()
        normals = [z[i] if v is None else v for i, v in enumerate(normals)]
    axes = contact_axes_list(normals)
    if axes is None:
        return None, None, None
    R_OP = np.array(axes)
    points = T_f[:, :3, 3]
    # X_PB = X_BP⁻¹ and X_Fj = X_jF⁻¹: rotation R_OPᵀ R, translation R_OPᵀ (origin − p)
    n_c = len(normals)
    R_PO = R_OP.transpose(0, 2, 1)
    rot, org = np.empty((2, n_c, 3, 3)), np.empty((2, n_c, 3, 1))
    np.matmul(R_PO, R_B, out=rot[0])
    np.matmul(R_PO, T_j[:, :3, :3], out=rot[1])
    np.subtract(p_B, points, out=org[0, :, :, 0])
    np.subtract(T_j[:, :3, 3], points, out=org[1, :, :, 0])
    return R_OP, points, adjoint(rot, np.matmul(R_PO, org)[..., 0])   # [Ad(X_PB) = ^P_BJ_i (eq. 1.4), Ad(X_Fj)]


def as_se3(pose, name: str = "object_pose") -> pin.SE3:
    """A pin.SE3 from a pin.SE3, a 4×4 homogeneous matrix or None (identity), validated (a new object).

    Rotations that are orthonormal to round-off are kept; others (printed, rounded) are re-orthonormalised by an
    SVD.

    Examples
    --------
    >>> as_se3(np.eye(4)).translation.tolist()
    [0.0, 0.0, 0.0]
    """
    return pose_parts(pose, name)[0]


def pose_parts(pose, name: str = "object_pose") -> tuple:
    """(:func:`as_se3`, its rotation, its translation): a float 4×4 array that is a rigid transform to round-off is
    read in Python floats (one conversion; the rotation and translation returned are views of it, for immediate
    use); anything else, or a rotation whose orthonormality error is near the re-orthonormalisation threshold, takes
    :func:`_as_se3` (which words the errors)."""
    if type(pose) is np.ndarray and pose.dtype.char == "d" and pose.shape == (4, 4):
        verdict = kernel_rigid_pose(pose)   # the same test, compiled (None: off)
        if verdict is not None:
            if verdict == 1 or (verdict == 2 and float(np.abs(pose[:3, :3].T @ pose[:3, :3] - _EYE3).max()) <= 4e-16):
                R, t = pose[:3, :3], pose[:3, 3]
                return pin.SE3(R, t), R, t
            M = _as_se3(pose, name)
            return M, M.rotation, M.translation
        (a, b, c, x), (d, e, f, y), (g, h, i, z), bottom = rows = pose.tolist()
        if math.isfinite(sum(rows[0]) + sum(rows[1]) + sum(rows[2])) and bottom == [0.0, 0.0, 0.0, 1.0] \
                and max(abs(x), abs(y), abs(z)) <= MAX_MAGNITUDE \
                and a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) >= 0:
            err = max(abs(a * a + d * d + g * g - 1.0), abs(b * b + e * e + h * h - 1.0),
                      abs(c * c + f * f + i * i - 1.0), abs(a * b + d * e + g * h), abs(a * c + d * f + g * i),
                      abs(b * c + e * f + h * i))
            # RᵀR − I in another summation order than numpy's differs by at most an ulp of 1 (2.2e-16): below
            # 1.5e-16 numpy's error is below the 4e-16 threshold too; near it, numpy's error decides
            if err < 1.5e-16 or (err < 7e-16 and float(np.abs(pose[:3, :3].T @ pose[:3, :3] - _EYE3).max()) <= 4e-16):
                R, t = pose[:3, :3], pose[:3, 3]
                return pin.SE3(R, t), R, t
    M = _as_se3(pose, name)
    return M, M.rotation, M.translation


def _as_se3(pose, name: str) -> pin.SE3:
    """:func:`as_se3` (the general path)."""
    if pose is None:
        return pin.SE3.Identity()
    M = check_array(pose.homogeneous if isinstance(pose, pin.SE3) else pose, name, (4, 4))
    R = M[:3, :3]
    err = float(np.abs(R.T @ R - _EYE3).max())
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    bottom = M[3].tolist()
    if err > 1e-6 or det < 0 or max(abs(bottom[0]), abs(bottom[1]), abs(bottom[2]), abs(bottom[3] - 1.0)) > 1e-9:
        raise InvalidGraspError(f"{name} must be a homogeneous transform with a rotation block (orthonormal, det +1)")
    t = M[:3, 3].tolist()
    if max(abs(t[0]), abs(t[1]), abs(t[2])) > MAX_MAGNITUDE:   # lengths² in K_J would overflow to inf, then NaN
        raise InvalidGraspError(f"{name}'s translation {t} is too large: numbers are limited to ±{MAX_MAGNITUDE:g} "
                                "(SI units)")
    if err > 4e-16:   # re-orthonormalise printed rotations
        U, _, Vt = np.linalg.svd(R)
        R = U @ Vt
    return pin.SE3(R, M[:3, 3])


_EYE3 = np.eye(3)
_EYE3.flags.writeable = False


def configuration(hand, q) -> np.ndarray:
    """``hand.configuration(q)`` (a new array); for a hand whose configuration is its actuated joint values (no
    loops, no mimic joints, nq = nv, every joint actuated), a float array over the actuated joints within the
    magnitude bound is that configuration, permuted to the tangent order (one bound test instead of the general
    path's passes)."""
    simple = hand_tables(hand).memo("grasp.configuration_is_values", lambda: bool(
        not hand.loops and not hand.mimic and hand.model.nq == hand.model.nv and hand.model.nv > 0
        and sorted(hand.actuated_v.tolist()) == list(range(hand.model.nv))))
    if simple and type(q) is np.ndarray and q.dtype.char == "d" and q.shape == (hand.model.nv,) and bounded(q):
        out = np.empty(q.shape)
        out[hand.actuated_v] = q
        return out
    return hand.configuration(q)
