"""Thin, checked wrappers around the Pinocchio calls whose Python bindings need care.

* ``pin.getFrameJacobian`` drops the unit axis when the model has one degree of freedom: :func:`frame_jacobian`
  always returns (6, nv).
* eigenpy 3.13 returns the (6, nv, nv) kinematic Hessian tensor with its column-major buffer in a C-ordered
  array, so every index reading of the raw array is wrong. :func:`kinematic_hessian` returns the tensor in the
  documented layout ``T[:, j, k] = ∂J[:, j]/∂q_k``; which reading is right is decided once per process by
  comparing both against a finite difference of the Jacobian (so a fixed eigenpy does not break us).

Nothing here keeps state other than that one cached decision.
"""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin

__all__ = ["frame_jacobian", "joint_jacobian", "kinematic_hessian", "hessian_is_column_major"]


def frame_jacobian(model: pin.Model, data: pin.Data, *args) -> np.ndarray:
    """``pin.getFrameJacobian(model, data, *args)`` as a (6, nv) array, also when nv = 1.

    Examples
    --------
    >>> model = pin.Model(); jid = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    >>> data = model.createData(); pin.computeJointJacobians(model, data, np.zeros(1)).shape  # Pinocchio: (6,)
    (6,)
    >>> frame_jacobian(model, data, jid, pin.SE3(np.eye(3), np.array([1.0, 0, 0])), pin.LOCAL_WORLD_ALIGNED).ravel().tolist()
    [0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    """
    return np.asarray(pin.getFrameJacobian(model, data, *args)).reshape(6, model.nv)


def joint_jacobian(model: pin.Model, data: pin.Data, joint_id: int, rf) -> np.ndarray:
    """``pin.getJointJacobian`` as a (6, nv) array (after ``computeJointJacobians``)."""
    return np.asarray(pin.getJointJacobian(model, data, joint_id, rf)).reshape(6, model.nv)


@functools.lru_cache(maxsize=1)
def hessian_is_column_major() -> bool:
    """Whether this eigenpy returns the kinematic Hessian tensor with a column-major buffer (decided once).

    Both readings are compared with a central difference of the LOCAL_WORLD_ALIGNED Jacobian of a 3-joint
    chain; if neither matches, Pinocchio's layout is unknown and we refuse to guess."""
    model = pin.Model()
    jid = 0
    rng = np.random.default_rng(0)
    for k, axis in enumerate([pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ()]):
        jid = model.addJoint(jid, axis, pin.SE3(np.eye(3), np.array([0.1, 0.2 * k, 0.3])), f"j{k}")
        model.appendBodyToJoint(jid, pin.Inertia(1.0, rng.normal(size=3) * 0.01, np.eye(3)), pin.SE3.Identity())
    data = model.createData()
    q = np.array([0.3, -0.7, 1.1])
    pin.computeJointJacobians(model, data, q)
    pin.computeJointKinematicHessians(model, data)
    raw = np.array(pin.getJointKinematicHessian(model, data, jid, pin.LOCAL_WORLD_ALIGNED))
    column_major = raw.ravel(order="K").reshape((6, 3, 3), order="F")
    h = 1e-6
    fd = np.zeros((6, 3, 3))
    for k in range(3):
        e = np.eye(3)[k] * h
        for sign in (1.0, -1.0):
            pin.computeJointJacobians(model, data, q + sign * e)
            fd[:, :, k] += sign * joint_jacobian(model, data, jid, pin.LOCAL_WORLD_ALIGNED) / (2 * h)
    err_raw, err_cm = np.abs(raw - fd).max(), np.abs(column_major - fd).max()
    if min(err_raw, err_cm) > 1e-6:
        raise RuntimeError(f"Pinocchio's kinematic Hessians match no known layout (errors {err_raw:.3g}, "
                           f"{err_cm:.3g}); pingrasp cannot compute K_J with this Pinocchio/eigenpy")
    return bool(err_cm < err_raw)


def kinematic_hessian(model: pin.Model, data: pin.Data, joint_id: int, placement: pin.SE3, rf) -> np.ndarray:
    """``T[:, j, k] = ∂J[:, j]/∂q_k`` (6, nv, nv) of the frame at ``placement`` on joint ``joint_id``, in
    reference frame ``rf``, after ``pin.computeJointKinematicHessians`` (the total derivative of the matrix
    ``getFrameJacobian`` returns; docs/exact-stiffness.md §9)."""
    raw = np.asarray(pin.getFrameKinematicHessian(model, data, joint_id, placement, rf))
    nv = model.nv
    if hessian_is_column_major():
        return raw.ravel(order="K").reshape((6, nv, nv), order="F")
    return raw.reshape((6, nv, nv))
