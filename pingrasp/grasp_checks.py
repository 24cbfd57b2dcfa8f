"""Doubtful physics in a grasp, found at construction: each check raises a :class:`~pingrasp.errors.GraspWarning`
(the grasp is still computed: the user decides).

* a contact force outside its friction cone (|f_t| > μ f_n), a pulling contact (f_n < 0), a soft-finger
  torsion beyond ``m_max``: the stiffness is that of a sticking contact, which such a grasp would not keep;
* the contact forces of a grasp with several contacts that do not balance: the object is then held by an external
  load equal and opposite to their resultant (often a sign that a default normal, the frame's +z, does not point
  at the object; a single contact is taken to push an object held otherwise, as in the thesis's chapter 5);
* a contact point far from its frame (a typo in the point, or the wrong frame);
* a near-singular finger with a rigid contact (large cond(B_i), C̃_i = 0): K grows like 1/σ_min² and its domain of
  validity shrinks (with structural compliance the stiffness stays bounded by it, and no warning is given);
* joint values outside the URDF limits.
"""

from __future__ import annotations

import warnings

import numpy as np

from .errors import GraspWarning

__all__ = ["check_grasp_physics", "BALANCE_RTOL", "FAR_CONTACT", "CONDITION_WARN"]

#: A resultant above this fraction of the sum of the contact force magnitudes counts as unbalanced (forces
#: typed into a grasp file with three digits are a few per mille off; a wrong normal is tens of per cent off).
BALANCE_RTOL = 0.02
#: A contact point farther from its frame's origin than max(absolute, relative × the finger's reach) (m, –).
FAR_CONTACT = (0.05, 0.5)
#: cond(B_i) above which a finger counts as near-singular.
CONDITION_WARN = 1e4


def _warn(message: str) -> None:
    warnings.warn(message, GraspWarning, stacklevel=4)


def check_friction(contacts) -> None:
    """Friction cone, pulling contacts and soft-finger torsion limit of each contact's preload."""
    for st in contacts:
        c, w = st.contact, st.wrench
        fn, ft = w[2], float(np.hypot(w[0], w[1]))
        if fn < 0:
            _warn(f"contact {c.label} pulls on the object (f_n = {fn:.4g} < 0); the stiffness assumes it sticks")
        elif c.kind != "complete" and c.mu is not None and ft > c.mu * fn * (1 + 1e-9):
            _warn(f"contact {c.label}: tangential force {ft:.4g} exceeds mu*f_n = {c.mu * fn:.4g} "
                  "(outside the friction cone; it would slide)")
        if c.kind == "soft" and c.m_max is not None and abs(w[5]) > c.m_max * (1 + 1e-9):
            _warn(f"contact {c.label}: torsion {abs(w[5]):.4g} exceeds m_max = {c.m_max:.4g}")


def check_balance(resultant: np.ndarray, wrenches: np.ndarray, lever: float) -> None:
    """The contact forces' resultant (6-vector, B axes) against their magnitudes (moments over ``lever``, m)."""
    scale = np.abs(wrenches[:, :3]).sum() + np.abs(wrenches[:, 3:]).sum() / max(lever, 1e-9)
    if scale == 0.0:
        return
    size = np.abs(resultant[:3]).sum() + np.abs(resultant[3:]).sum() / max(lever, 1e-9)
    if size > BALANCE_RTOL * scale:
        _warn(f"the contact forces do not balance: their resultant on the object is {np.round(resultant, 4).tolist()} "
              "(B axes, [f; m]); the grasp assumes an external load balances it. Check the contact normals (the "
              "default is the frame's +z axis) and forces")


def check_far_contacts(labels, offsets: np.ndarray, reaches: np.ndarray) -> None:
    """Contact points farther from their frame than :data:`FAR_CONTACT` allows."""
    limit = np.maximum(FAR_CONTACT[0], FAR_CONTACT[1] * reaches)
    for i in np.flatnonzero(offsets > limit):
        _warn(f"contact {labels[i]}: the contact point is {offsets[i]:.3g} m from its frame's origin (the finger "
              f"reaches {reaches[i]:.3g} m); check the point and the frame")


def check_conditioning(conditions: dict, rigid: dict) -> None:
    """Fingers near a singular configuration (cond(B_i) > :data:`CONDITION_WARN`) at rigid contacts."""
    for label, cond in conditions.items():
        if cond > CONDITION_WARN and rigid[label]:
            _warn(f"contact {label} is near a singular configuration (cond(B) = {cond:.3g}): its stiffness grows "
                  "like 1/σ_min² and holds only for very small motions")


def check_joint_limits(hand, values: np.ndarray) -> None:
    """Actuated joint values outside the URDF position limits."""
    lo, hi = hand.joint_limits
    a = hand.actuated_v
    bad = np.flatnonzero((values[a] < lo[a] - 1e-9) | (values[a] > hi[a] + 1e-9))
    for k in bad[:5]:
        v = a[k]
        _warn(f"joint {hand.actuated_joint_names[k]!r} = {values[v]:.4g} is outside its URDF limits "
              f"[{lo[v]:.4g}, {hi[v]:.4g}]")


def check_grasp_physics(grasp, offsets: np.ndarray, reaches: np.ndarray) -> None:
    """Every check of the module docstring on a freshly built grasp.

    Examples
    --------
    >>> import warnings, pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     g = pg.Grasp(hand, {"left_theta1": np.radians(57.0), "left_theta2": 0.0}, None,
    ...                  [pg.Contact(finger="left", kind="point", normal=[0, 1], force=[0.5, 1.0], mu=0.3)],
    ...                  np.diag([1.43, 1.51]))
    >>> "outside the friction cone" in str(w[0].message)
    True
    """
    check_friction(grasp.contacts)
    wrenches = np.array([s.wrench for s in grasp.contacts])
    lever = float(np.max(np.linalg.norm(np.array([s.frames[1, :3, 3] for s in grasp.contacts]), axis=1), initial=0.0))
    if len(grasp.contacts) > 1:
        resultant = np.einsum("iab,ia->b", grasp.contact_transforms, wrenches)   # spatial, also for planar grasps
        check_balance(resultant, wrenches, max(lever, 1e-3))
    check_far_contacts([s.label for s in grasp.contacts], offsets, reaches)
    check_conditioning(grasp.jacobian_condition, {s.label: not np.any(s.compliance) for s in grasp.contacts})
    check_joint_limits(grasp.hand, grasp.hand.values_from_configuration(grasp.q))
