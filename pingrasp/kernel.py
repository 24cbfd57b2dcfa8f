"""The compiled kernel (issue 11): ``pingrasp.kernel_c``, C built with the package when a C compiler is at hand
(optional), and the Python side of each of its calls.

One call each for: K_p, K_b, K_J, K_e and the joint motion of a spatial URDF grasp (:func:`kernel_stiffness_parts`,
:func:`pingrasp.grasp_stiffness`), a matrix grasp's K_b (:func:`kernel_first_order`), the block elimination of a batch
and its cond(B_i) (:func:`kernel_solve_batch`, :func:`kernel_condition_numbers`, :func:`pingrasp.batch_stiffness`),
and a grasp's construction: its object pose's test, its contacts' given arrays, frames and Jacobians, the numbers of
its checks and K_θ's certificate (:func:`kernel_rigid_pose`, :func:`kernel_contact_inputs`,
:func:`kernel_contact_frames`, :func:`kernel_joint_jacobians`, :func:`kernel_check_numbers`,
:func:`kernel_certified`). Each replaces one numpy stage, which stays the reference (``tests/test_kernel.py``
compares the two on many grasps) and takes every case the kernel hands back: a K_θ + G or a contact compliance that
is not positive definite (buckling, kinematic locking, with their warnings and errors), non-finite results,
planar hands, actuated grasps, sizes or memory layouts the kernel does not take. Both evaluate the same formulas
(eqs. 1.4, 3.2, 3.21, 3.22, 3.35; docs/exact-stiffness.md §0 and §6) with the same tests; the sums are ordered
differently (BLAS against plain loops), so the results differ by rounding, except the contact axes and the pose test,
which are the numpy path's bit for bit (docs/performance.md §6).

Set the environment variable ``PINGRASP_KERNEL=0`` (before import) or call :func:`set_kernel_enabled` to use the numpy
path throughout (one setting for the whole process, every thread).

Examples
--------
>>> import pingrasp as pg
>>> previous = set_kernel_enabled(False)      # the numpy path (e.g. to compare)
>>> kernel_enabled()
False
>>> _ = set_kernel_enabled(previous)
"""

from __future__ import annotations

import os

import numpy as np

from .io.arguments import MAX_MAGNITUDE

try:
    from . import kernel_c
except ImportError:   # built without a C compiler: the numpy path throughout
    kernel_c = None

__all__ = ["kernel_available", "kernel_enabled", "set_kernel_enabled", "kernel_stiffness_parts",
           "kernel_contact_inputs", "kernel_contact_frames", "kernel_joint_jacobians", "kernel_check_numbers",
           "kernel_first_order", "kernel_certified", "kernel_solve_batch", "kernel_condition_numbers",
           "kernel_rigid_pose"]

#: The sizes pingrasp.kernel_c.stiffness takes (kernel_c.h; larger grasps take the numpy path).
MAX_CONTACTS, MAX_JOINTS = (kernel_c.MAX_CONTACTS, kernel_c.MAX_JOINTS) if kernel_c is not None else (0, 0)
#: Process-wide (every thread sees one setting): PINGRASP_KERNEL=0 (or false, no, off) at import turns the kernel off.
_STATE = {"enabled": kernel_c is not None
          and os.environ.get("PINGRASP_KERNEL", "1").strip().lower() not in ("0", "false", "no", "off")}


def kernel_available() -> bool:
    """The compiled kernel was built and imports."""
    return kernel_c is not None


def kernel_enabled() -> bool:
    """:func:`pingrasp.grasp_stiffness` uses the compiled kernel where it can."""
    return _STATE["enabled"]


def set_kernel_enabled(enabled: bool) -> bool:
    """Use the compiled kernel (if built) or not; returns the previous setting."""
    previous = _STATE["enabled"]
    _STATE["enabled"] = bool(enabled) and kernel_c is not None
    return previous


def kernel_stiffness_parts(grasp, K_theta: np.ndarray, geometric: bool) -> tuple | None:
    """(K_p, K_b, K_J, K_e, joint motion, True) of a spatial URDF grasp (a :class:`pingrasp.Grasp` built from a
    hand) from the compiled kernel, or None when the kernel is off or does not cover the case (the caller then takes
    the numpy path, which also words the errors).

    ``K_theta``: a validated K_θ (m × m); ``geometric``: include K_J (needs the grasp's second-order kinematics)."""
    d = grasp.__dict__
    cs = d.get("_contact_set")
    if not _STATE["enabled"] or cs is None or cs.joint_adjoints is None or grasp.planar or not cs.layout.positive:
        return None
    J = d["contact_jacobians"]
    nc, _, m = J.shape
    if nc > MAX_CONTACTS or m > MAX_JOINTS or grasp.hand.model.nv > MAX_JOINTS:   # the kernel's sizes
        return None
    T = d.get("_joint_hessians")
    raw = gather = adjoints = dJ = None
    if geometric:
        if T is not None and "contact_jacobian_derivatives" not in d:
            raw, gather, adjoints = T.raw, T.contraction_indices, cs.joint_adjoints
        else:
            dJ = grasp.contact_jacobian_derivatives
            if dJ is None:   # no second-order kinematics: K_e = K_b (as the numpy path)
                geometric = False
            elif not dJ.flags.c_contiguous:
                dJ = np.ascontiguousarray(dJ)
    k6 = 6 * nc
    out = np.empty(k6 * k6 + 108 + 6 * m)
    try:   # arrays in another layout than the kernel reads (a K_θ given in Fortran order, say): the numpy path
        status = kernel_c.stiffness(nc, m, grasp.hand.model.nv, geometric, J, cs.J_B, cs.wrenches, cs.rows, cs.C,
                                    K_theta, raw, gather, adjoints, dJ, out)
    except (ValueError, BufferError):
        return None
    if status:
        return None
    q = k6 * k6
    return (out[:q].reshape(k6, k6), out[q:q + 36].reshape(6, 6), out[q + 36:q + 72].reshape(6, 6),
            out[q + 72:q + 108].reshape(6, 6), out[q + 108:].reshape(m, 6), True)


def kernel_contact_inputs(contacts, bounds: np.ndarray):
    """(normals (n_c, 3), given (n_c,) int64, forces (n,) or None, C_s,i (n_c, 6, 6) or None) of contacts that give
    no point and no tangent, and normals, forces and structural compliances (diagonal, non-negative) as plain float64
    arrays within ±MAX_MAGNITUDE, read in one call (``bounds``: the contacts' transmitted-row bounds); what
    :func:`pingrasp.grasp_lean.resolve_common` reads in numpy. None when the kernel is off, False for the general
    path (which words every error)."""
    if not _STATE["enabled"]:
        return None
    n_c = len(contacts)
    N, given, Cs = np.empty((n_c, 3)), np.empty(n_c, dtype=np.int64), np.empty((n_c, 6, 6))
    forces = np.empty(int(bounds[-1]))
    try:
        flags = kernel_c.contact_inputs(tuple(contacts), np.ndarray, bounds, MAX_MAGNITUDE, N, given, forces, Cs)
    except (ValueError, BufferError, TypeError):
        return False
    if flags < 0:
        return False
    return N, given, (forces if flags & 1 else None), (Cs if flags & 2 else None)


def kernel_contact_frames(T_j: np.ndarray, T_f: np.ndarray, normals: np.ndarray, given: np.ndarray,
                          R_B: np.ndarray, p_B: np.ndarray):
    """The contact axes R_OP (n, 3, 3), the contact points (n, 3) and the adjoints [^P_BJ_i, Ad(X_Fj)] (2, n, 6, 6)
    of contacts at the origins of frames placed at ``T_f`` (n, 4, 4) on joints placed at ``T_j`` (n, 4, 4), with
    ``normals`` (n, 3) where ``given`` (n,) int64 is non-zero, else the frame's +z axis, for an object at (R_B, p_B):
    what :func:`pingrasp.grasp_lean.resolve_common` computes, in one call. None when the kernel is off, an array is
    not in its layout, or a normal is zero, not finite or beyond ±MAX_MAGNITUDE (the general path words the
    error)."""
    if not _STATE["enabled"]:
        return None
    n = len(given)
    out = np.empty(84 * n)
    try:
        if kernel_c.contact_frames(T_j, T_f, normals, given, np.ascontiguousarray(R_B),
                                   np.ascontiguousarray(p_B), MAX_MAGNITUDE, out):
            return None
    except (ValueError, BufferError):   # an unexpected layout or size
        return None
    return out[:9 * n].reshape(n, 3, 3), out[9 * n:12 * n].reshape(n, 3), out[12 * n:].reshape(2, n, 6, 6)


def kernel_joint_jacobians(jacobians: list, hessians: list | None, adjoints: np.ndarray, tv: np.ndarray,
                           column_major: bool):
    """(J (n, 6, m), raw (nv², n, 6) or None): the frames' Jacobians J_i = Ad_i Jj_i[:, tv] from the joints' LOCAL
    Jacobians (a list of (6, nv) arrays) and their adjoints (n, 6, 6), and the joints' Hessians (a list of
    (6, nv, nv) arrays as the binding returns them) in :class:`pingrasp.kinematics.JointHessians`' layout; None
    when the kernel is off."""
    if not _STATE["enabled"]:
        return None
    n, nv, m = len(jacobians), jacobians[0].shape[1], tv.size
    J = np.empty((n, 6, m))
    raw = np.empty((nv * nv, n, 6)) if hessians is not None else None
    try:
        kernel_c.joint_jacobians(jacobians, hessians, adjoints, tv, column_major, J, raw)
    except (ValueError, BufferError, TypeError):   # an unexpected layout from the binding: the numpy path
        return None
    return J, raw


def kernel_check_numbers(cs, p_B: np.ndarray, J: np.ndarray, layout, rigid: tuple, values: np.ndarray,
                         limits: tuple):
    """The numbers :func:`pingrasp.grasp_checks.check_grasp_physics` tests, in one call: (resultant Σ ^P_BJ_iᵀ w_i
    (6-list), Σ_i |w_i| per component (6-list), max_i |p_i − p_B|, how many joint values lie outside ``limits``
    (lower, upper), [cond(B_i) of the contacts at indices ``rigid``]), or None when the kernel is off. The condition
    numbers come from Jacobi rotations: a filter, which the checks confirm with LAPACK near their threshold. None too
    when a B_i is empty or has more than 8 rows or columns."""
    if not _STATE["enabled"]:
        return None
    idx, shapes, small = layout.stacked_condition_gathers(rigid)
    if not small:   # a B_i with no joint or more than 8 (a finger on an arm): the numpy path
        return None
    out = np.empty(14 + len(rigid))
    try:
        kernel_c.check_numbers(cs.wrenches, cs.J_B, np.ascontiguousarray(cs.points), np.ascontiguousarray(p_B), J,
                               idx, shapes, np.ascontiguousarray(values), limits[0], limits[1], out)
    except (ValueError, BufferError):
        return None
    v = out.tolist()
    return v[:6], v[6:12], v[12], int(v[13]), v[14:]


def kernel_first_order(B: np.ndarray, D: np.ndarray, C: np.ndarray | None, K_theta: np.ndarray, scatter: np.ndarray,
                       nd: int):
    """(K_p (nd × nd), K_b (6 × 6), joint motion (m × 6)) of a matrix grasp from B = H J_θ (n × m), D = H ^P_BJ
    (n × 6), C̃ (n × n, None: rigid) and K_θ, with K_c's entries at ``scatter`` in K_p (eqs. 3.18–3.22): what
    :func:`pingrasp.matrix_stiffness.matrix_stiffness_parts` computes, in one call. None when the kernel is off or
    the arrays are not in its layout; False when K_θ or H C_f Hᵀ is not positive definite (the caller decides)."""
    if not _STATE["enabled"]:
        return None
    m = B.shape[1]
    out = np.empty(nd * nd + 36 + 6 * m)
    try:
        status = kernel_c.first_order(B, D, C, K_theta, scatter, nd, out)
    except (ValueError, BufferError):
        return None
    if status:
        return False
    q = nd * nd
    return out[:q].reshape(nd, nd), out[q:q + 36].reshape(6, 6), out[q + 36:].reshape(m, 6)


def kernel_certified(K: np.ndarray) -> bool | None:
    """K (a C-contiguous float64 square array) finite, exactly symmetric and certified positive definite by the test
    of :func:`pingrasp.validation.certified_cholesky`, in one call (without keeping the factor, which the kernel's
    solves do not need); None when the kernel is off, False when this test cannot tell (the caller's own tests
    decide)."""
    if not _STATE["enabled"]:
        return None
    try:
        return kernel_c.certified_positive_definite(K)
    except (ValueError, BufferError):
        return False


def kernel_solve_batch(B: np.ndarray, D: np.ndarray, C: np.ndarray, K: np.ndarray, G=None, W_tx=None, W_xx=None):
    """(K_b (N, 6, 6), K_e (N, 6, 6), joint motion (N, m, 6), status (N,) int64) of N grasps by
    :mod:`pingrasp.batch`'s block elimination, grasp by grasp in one call: B (N, n, m), D (N, n, 6), C̃ (n, n) (one
    for all grasps), K_θ (m, m) or (N, m, m), and for the second order G (N, m, m), W_θx (N, m, 6), W_xx (N, 6, 6).
    status per grasp: 0 done, 1 K_θ, 2 or 4 H C_f Hᵀ not positive definite (no stiffness), 3 K_θ + G not positive
    definite (K_b done, K_e the caller's dense route). None when the kernel is off or the arrays do not fit it."""
    if not _STATE["enabled"]:
        return None
    N, n, m = B.shape
    Kb, Ke, motion = np.empty((N, 6, 6)), np.empty((N, 6, 6)), np.empty((N, m, 6))
    status = np.empty(N, dtype=np.int64)
    c = np.ascontiguousarray
    second = (c(G), c(W_tx), c(W_xx)) if G is not None else (None, None, None)
    try:
        kernel_c.solve_batch(N, n, m, c(B), c(D), c(C), c(K), *second, Kb, Ke, motion, status)
    except (ValueError, BufferError, TypeError):
        return None
    return Kb, Ke, motion, status


def kernel_condition_numbers(B: np.ndarray) -> np.ndarray | None:
    """cond(B_k) (K,) of a stack of matrices B (K, r, c), 1 ≤ r, c ≤ 8, by Jacobi rotations (a filter: a caller
    confirms values near its bound with LAPACK; ``inf`` for a rank-deficient or non-finite B_k); None when the
    kernel is off or the shapes do not fit it."""
    if not _STATE["enabled"] or B.ndim != 3 or not (1 <= B.shape[1] <= 8 and 1 <= B.shape[2] <= 8) or not B.shape[0]:
        return None
    K, r, c = B.shape
    out = np.empty(K)
    shapes = np.empty((K, 2), dtype=np.int64)
    shapes[:] = (r, c)
    try:
        kernel_c.condition_numbers(np.ascontiguousarray(B), np.arange(K * r * c, dtype=np.int64), shapes, out)
    except (ValueError, BufferError):
        return None
    return out


def kernel_rigid_pose(M: np.ndarray) -> int | None:
    """The verdict of :func:`pingrasp.grasp_lean.pose_parts`' test on a float64 4×4 array, in one call: 1 a rigid
    transform to round-off, 2 numpy's orthonormality error decides, 0 the general path; None when the kernel is off
    or M is not C-contiguous."""
    if not _STATE["enabled"]:
        return None
    try:
        return kernel_c.rigid_pose(M, MAX_MAGNITUDE)
    except (ValueError, BufferError):
        return None
