"""Reading and validating the inputs of :func:`pingrasp.batch_stiffness`: every per-grasp array given once (for
all grasps) or with a leading batch axis N, checked in bulk with messages that name the argument (and the first
offending grasp), as :class:`pingrasp.Grasp` checks one grasp.

Contact points, normals and tangents are stacked as (N or 1, n_c, 3) arrays with NaN rows where neither the
argument nor the :class:`~pingrasp.Contact` gives one (the frame's origin, its +z axis and the deterministic
tangent then apply); a planar hand's 2-vectors get z = 0 for normals and tangents and the frame's z for points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .compliance import StructuralCompliance
from .contacts import PLANAR_CONTACT_ROWS, component_names
from .errors import InvalidGraspError
from .grasp_contacts import contact_list
from .hand import Hand
from .hand_tables import hand_tables
from .validation import check_array, check_positive_definite, check_positive_semidefinite

__all__ = ["BatchInputs", "read_inputs"]


@dataclass
class BatchInputs:
    """The validated inputs of one :func:`pingrasp.batch_stiffness` call (module docstring)."""

    hand: Hand
    contacts: list
    layout: object
    planar: bool
    N: int
    q: np.ndarray            # (N, n_a)
    R_B: np.ndarray          # (N, 3, 3)
    p_B: np.ndarray          # (N, 3)
    points: np.ndarray | None
    normals: np.ndarray | None
    tangents: np.ndarray | None
    forces: np.ndarray       # (N or 1, n)
    K: np.ndarray            # (m, m) or (N, m, m)
    C: np.ndarray            # (n, n)


def _batch_size(sizes: dict) -> int:
    """The common N of the batched arguments (name -> leading size, None when given once)."""
    given = {k: v for k, v in sizes.items() if v is not None}
    if not given:
        return 1
    N = max(given.values())
    bad = [f"{k} ({v})" for k, v in given.items() if v != N]
    if bad:
        raise InvalidGraspError(f"batched arguments must share their first dimension N = {N}; got " + ", ".join(bad))
    if N == 0:
        raise InvalidGraspError("a batch needs at least one grasp (N = 0)")
    return N


def _stack(value, name: str, n_c: int, planar: bool, contacts, attr: str):
    """(N or 1, n_c, 3) rows of ``value`` or of each contact's ``attr`` (NaN where none); and the batch size."""
    if value is not None:
        arr = check_array(value, name)
        if arr.ndim not in (2, 3) or arr.shape[-2] != n_c or arr.shape[-1] not in ((2, 3) if planar else (3,)):
            raise InvalidGraspError(f"{name} must have shape (N, {n_c}, 3) or ({n_c}, 3) (one row per contact"
                                    f"{'; 2-vectors on a planar hand' if planar else ''}), got {arr.shape}")
        N = arr.shape[0] if arr.ndim == 3 else None
        arr = arr.reshape((-1,) + arr.shape[-2:])
    else:
        rows = [getattr(c, attr) for c in contacts]
        if all(r is None for r in rows):
            return None, None
        arr = np.full((1, n_c, 3), np.nan)
        for i, (c, r) in enumerate(zip(contacts, rows)):
            if r is not None:
                v = check_array(r, f"{attr} of contact {c.label}")
                if v.shape not in ((2,), (3,)) or v.size == 2 and not planar:
                    raise InvalidGraspError(f"{attr} of contact {c.label} must be a vector of length "
                                            f"{'2 or 3' if planar else '3'}, got shape {v.shape}")
                arr[0, i, :v.size] = v
                if v.size == 2:
                    arr[0, i, 2] = 0.0 if attr != "point" else np.nan
        N = None
    if arr.shape[-1] == 2:
        pad = np.full(arr.shape[:-1] + (1,), np.nan if attr == "point" else 0.0)
        arr = np.concatenate([arr, pad], axis=-1)
    return arr, N


def _poses(object_pose, planar: bool):
    """Object rotations (N, 3, 3) and positions (N, 3) (re-orthonormalised like :func:`pingrasp.grasp.as_se3`)."""
    if object_pose is None:
        return np.eye(3)[None], np.zeros((1, 3)), None
    M = check_array(getattr(object_pose, "homogeneous", object_pose), "object_pose")
    if M.ndim not in (2, 3) or M.shape[-2:] != (4, 4):
        raise InvalidGraspError(f"object_pose must be a 4x4 transform or an (N, 4, 4) stack, got shape {M.shape}")
    N = M.shape[0] if M.ndim == 3 else None
    M = M.reshape(-1, 4, 4)
    R = M[:, :3, :3]
    err = np.abs(R.swapaxes(1, 2) @ R - np.eye(3)).max(axis=(1, 2))
    bottom = np.abs(M[:, 3] - [0, 0, 0, 1.0]).max(axis=1)
    bad = np.flatnonzero((err > 1e-6) | (np.linalg.det(R) < 0) | (bottom > 1e-9))
    if bad.size:
        raise InvalidGraspError(f"object_pose{'' if N is None else f'[{bad[0]}]'} must be a homogeneous transform with "
                                "a rotation block (orthonormal, det +1)")
    redo = np.flatnonzero(err > 4e-16)
    if redo.size:   # re-orthonormalise printed rotations
        U, _, Vt = np.linalg.svd(R[redo])
        R = R.copy()
        R[redo] = U @ Vt
    if planar and np.any(np.abs(R[:, 2, 2] - 1.0) > 1e-9):
        raise InvalidGraspError("the hand is planar (xy plane): object_pose must be a rotation about z")
    return R, M[:, :3, 3].copy(), N


def _forces(forces, contacts, layout, planar: bool):
    n = layout.kinds.n
    if forces is not None:
        F = check_array(forces, "forces")
        if F.ndim not in (1, 2) or F.shape[-1] != n:
            raise InvalidGraspError(f"forces must have shape (N, {n}) or ({n},): the transmitted components of every "
                                    f"contact, concatenated in contact order; got {F.shape}")
        return F.reshape(-1, n), (F.shape[0] if F.ndim == 2 else None)
    b = layout.kinds.bounds_list
    F = np.zeros((1, n))
    for i, c in enumerate(contacts):
        if c.force is not None:
            f = check_array(c.force, f"force of contact {c.label}")
            if f.shape != (b[i + 1] - b[i],):
                raise InvalidGraspError(f"force of contact {c.label} ({c.kind}{', planar' if planar else ''}) must have "
                                        f"the {b[i + 1] - b[i]} components {component_names(c.kind, planar)}, got "
                                        f"shape {f.shape}")
            F[0, b[i]:b[i + 1]] = f
    return F, None


def _compliance(contacts, layout, planar: bool) -> np.ndarray:
    """C̃ = blkdiag(H_i C_s,i H_iᵀ) (n × n) of the contacts' structural compliances (matrices)."""
    kinds = layout.kinds
    Cs = np.zeros((len(contacts), 6, 6))
    for i, c in enumerate(contacts):
        C = c.structural_compliance
        if C is None:
            continue
        if isinstance(C, StructuralCompliance):
            raise InvalidGraspError(f"contact {c.label}: batch_stiffness takes structural compliances as matrices; "
                                    "evaluate the component model with pingrasp.Grasp, or pass its matrix")
        arr = check_array(C, f"structural_compliance of contact {c.label}")
        arr = np.diag(arr) if arr.ndim == 1 else arr
        if planar and arr.shape == (3, 3):
            arr = PLANAR_CONTACT_ROWS.T @ check_positive_semidefinite(arr, f"structural_compliance of contact {c.label}",
                                                                     3) @ PLANAR_CONTACT_ROWS
        Cs[i] = check_positive_semidefinite(arr, f"structural_compliance of contact {c.label} (6x6, F_i coordinates)", 6)
    Ct = np.zeros((kinds.n, kinds.n))
    Ct.put(kinds.block_target, Cs.take(kinds.block_source))
    return Ct if kinds.positive else Ct * (kinds.signs[:, None] * kinds.signs)


def _joint_stiffness(K, m: int, names):
    K = check_array(K, "joint_stiffness")
    if K.shape == (m, m):
        return check_positive_definite(K, "joint_stiffness"), None
    if K.ndim != 3 or K.shape[1:] != (m, m):
        raise InvalidGraspError(f"joint_stiffness must be {m}x{m} (or an (N, {m}, {m}) stack) over the grasps' joints "
                                f"{list(names)}, got shape {K.shape}")
    asym = np.abs(K - K.swapaxes(1, 2)).max(axis=(1, 2))
    bad = np.flatnonzero(asym > 1e-8 * np.maximum(np.abs(K).max(axis=(1, 2)), 1e-300))
    if bad.size:
        raise InvalidGraspError(f"joint_stiffness[{bad[0]}] must be symmetric")
    K = 0.5 * (K + K.swapaxes(1, 2))
    lam = np.linalg.eigvalsh(K)
    bad = np.flatnonzero(lam[:, 0] <= 1e-12 * np.maximum(np.abs(lam[:, -1]), 1e-300))
    if bad.size:
        raise InvalidGraspError(f"joint_stiffness[{bad[0]}] must be positive definite; its smallest eigenvalue is "
                                f"{lam[bad[0], 0]:.6g}")
    return K, K.shape[0]


def read_inputs(hand, q, contacts, joint_stiffness, object_pose, points, normals, tangents, forces) -> BatchInputs:
    """Validate the arguments of :func:`pingrasp.batch_stiffness` (module docstring).

    Examples
    --------
    >>> import pingrasp as pg
    >>> inp = read_inputs(pg.Hand.load("jpl"), np.zeros((5, 9)), [pg.Contact(finger="f1", normal=[0, 1, 0])],
    ...                   np.eye(3), None, None, None, None, None)
    >>> inp.N, inp.q.shape, inp.normals.shape, inp.points is None
    (5, (5, 9), (1, 1, 3), True)
    """
    if not isinstance(hand, Hand):
        raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
    contacts = contact_list(contacts)
    planar = bool(hand.planar)
    layout = hand_tables(hand).contact_layout(contacts, planar)
    for c, chain in zip(contacts, layout.chains):
        if not chain:
            raise InvalidGraspError(f"contact {c.label} is on a link that no actuated joint moves")
    if planar and normals is None:
        for c in contacts:
            if c.normal is None:
                raise InvalidGraspError(f"contact {c.label}: a planar hand needs the contact normal (a 2-vector)")
    n_a, n_c = len(hand.actuated_joint_names), len(contacts)
    Q = check_array(q, "q")
    if Q.ndim not in (1, 2) or Q.shape[-1] != n_a:
        raise InvalidGraspError(f"q must have shape (N, {n_a}) or ({n_a},): values of the actuated joints "
                                f"{list(hand.actuated_joint_names)}, got {Q.shape}")
    R_B, p_B, N_pose = _poses(object_pose, planar)
    P, N_p = _stack(points, "points", n_c, planar, contacts, "point")
    Nr, N_n = _stack(normals, "normals", n_c, planar, contacts, "normal")
    T, N_t = _stack(tangents, "tangents", n_c, planar, contacts, "tangent") if not planar else (None, None)
    F, N_f = _forces(forces, contacts, layout, planar)
    K, N_k = _joint_stiffness(joint_stiffness, len(layout.joint_names), layout.joint_names)
    N = _batch_size({"q": Q.shape[0] if Q.ndim == 2 else None, "object_pose": N_pose, "points": N_p,
                     "normals": N_n, "tangents": N_t, "forces": N_f, "joint_stiffness": N_k})
    if planar and Nr is not None and np.any(np.abs(Nr[..., 2]) > 1e-9 * np.sqrt(np.nansum(Nr * Nr, axis=-1))):
        raise InvalidGraspError("the normal of a planar contact must lie in the xy plane")
    Q = np.broadcast_to(Q.reshape(-1, n_a), (N, n_a))
    R_B, p_B = np.broadcast_to(R_B, (N, 3, 3)), np.broadcast_to(p_B, (N, 3))
    return BatchInputs(hand, contacts, layout, planar, N, Q, R_B, p_B, P, Nr, T, F,
                       K, _compliance(contacts, layout, planar))
