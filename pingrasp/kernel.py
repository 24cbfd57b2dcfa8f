"""The compiled stiffness kernel (issue 11): K_p, K_b, K_J, K_e and the joint motion of a spatial URDF grasp in one
call of ``pingrasp.kernel_c`` (C, built with the package when a C compiler is at hand; optional).

:func:`pingrasp.grasp_stiffness` takes this path when it can and the numpy path of
:class:`pingrasp.stiffness.StiffnessTerms` otherwise; the numpy path stays the reference (``tests/test_kernel.py``
compares the two on many grasps) and handles every case the kernel hands back: a K_θ + G or a contact compliance
that is not positive definite (buckling, kinematic locking, with their warnings and errors), non-finite results,
planar hands, matrix and actuated grasps. Both evaluate the same formulas in the same order (eqs. 3.21, 3.22, 3.35;
docs/exact-stiffness.md §0 and §6); their results differ by rounding only.

Set the environment variable ``PINGRASP_KERNEL=0`` (before import) or call :func:`set_kernel_enabled` to use the numpy
path throughout.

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

try:
    from . import kernel_c
except ImportError:   # built without a C compiler: the numpy path throughout
    kernel_c = None

__all__ = ["kernel_available", "kernel_enabled", "set_kernel_enabled", "kernel_stiffness_parts"]

_STATE = {"enabled": kernel_c is not None and os.environ.get("PINGRASP_KERNEL", "1") != "0"}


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
    status = kernel_c.stiffness(nc, m, grasp.hand.model.nv, geometric, J, cs.J_B, cs.wrenches, cs.rows, cs.C,
                               K_theta, raw, gather, adjoints, dJ, out)
    if status:
        return None
    q = k6 * k6
    return (out[:q].reshape(k6, k6), out[q:q + 36].reshape(6, 6), out[q + 36:q + 72].reshape(6, 6),
            out[q + 72:q + 108].reshape(6, 6), out[q + 108:].reshape(m, 6), True)
