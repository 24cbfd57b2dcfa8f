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

import math
import sys
import warnings

import numpy as np

from .errors import GraspWarning
from .hand_tables import hand_tables
from .kernel import kernel_check_numbers

__all__ = ["check_grasp_physics", "graspwarnings_ignored", "BALANCE_RTOL", "FAR_CONTACT", "CONDITION_WARN"]

#: A resultant above this fraction of the sum of the contact force magnitudes counts as unbalanced (forces
#: typed into a grasp file with three digits are a few per mille off; a wrong normal is tens of per cent off).
BALANCE_RTOL = 0.02
#: A contact point farther from its frame's origin than max(absolute, relative × the finger's reach) (m, –).
FAR_CONTACT = (0.05, 0.5)
#: cond(B_i) above which a finger counts as near-singular.
CONDITION_WARN = 1e4


def graspwarnings_ignored() -> bool:
    """The warnings filters in force ignore every GraspWarning (e.g. ``warnings.simplefilter("ignore",
    pg.GraspWarning)`` in a planner that scores thousands of candidates): the first filter whose category covers
    GraspWarning says "ignore" and tests neither the message nor the module. False whenever that is not certain.

    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", GraspWarning)
    ...     graspwarnings_ignored()
    True
    """
    if getattr(sys.flags, "context_aware_warnings", False):   # Python ≥ 3.14: filters may live in a context
        return False
    for action, message, category, module, lineno in warnings.filters:
        if issubclass(GraspWarning, category):
            return action == "ignore" and message is None and module is None and not lineno
    return False


def _warn(message) -> None:
    """Raise a GraspWarning; ``message`` a string, or a function that makes it (not called when the filters ignore
    GraspWarnings: wording a doubtful grasp's warnings costs more than building it)."""
    if callable(message):
        if graspwarnings_ignored():
            return
        message = message()
    warnings.warn(message, GraspWarning, stacklevel=4)


def check_friction(contacts, wrenches=None) -> None:
    """Friction cone, pulling contacts and soft-finger torsion limit of each contact's preload.

    ``contacts``: ContactStates, or Contacts with their wrenches (n_c × 6, array or nested lists) in ``wrenches``."""
    if wrenches is None:
        wrenches = [st.wrench.tolist() for st in contacts]
        contacts = [st.contact for st in contacts]
    elif isinstance(wrenches, np.ndarray):
        wrenches = wrenches.tolist()
    for c, w in zip(contacts, wrenches):   # a few scalar tests per contact, on Python floats
        fn, ft = w[2], math.hypot(w[0], w[1])
        if fn < 0:
            _warn(lambda: f"contact {c.label} pulls on the object (f_n = {fn:.4g} < 0); the stiffness assumes it "
                  "sticks")
        elif c.kind != "complete" and c.mu is not None and ft > c.mu * fn * (1 + 1e-9):
            _warn(lambda: f"contact {c.label}: tangential force {ft:.4g} exceeds mu*f_n = {c.mu * fn:.4g} "
                  "(outside the friction cone; it would slide)")
        if c.kind == "soft" and c.m_max is not None and abs(w[5]) > c.m_max * (1 + 1e-9):
            _warn(lambda: f"contact {c.label}: torsion {abs(w[5]):.4g} exceeds m_max = {c.m_max:.4g}")


def check_balance(resultant, wrenches, lever: float, summed: bool = False) -> None:
    """The contact forces' resultant (6-vector, B axes) against their magnitudes (moments over ``lever``, m);
    arrays or (nested) lists. ``summed``: ``wrenches`` is already Σ_i |w_i| per component (6 numbers)."""
    lever = max(lever, 1e-9)
    if isinstance(wrenches, np.ndarray):
        wrenches = wrenches.tolist()
    if summed:
        scale = sum(wrenches[:3]) + sum(wrenches[3:]) / lever
    else:
        scale = sum(abs(x) for w in wrenches for x in w[:3]) + sum(abs(x) for w in wrenches for x in w[3:]) / lever
    if scale == 0.0:
        return
    r = resultant.tolist() if isinstance(resultant, np.ndarray) else list(resultant)
    size = sum(abs(x) for x in r[:3]) + sum(abs(x) for x in r[3:]) / lever
    if size > BALANCE_RTOL * scale:
        _warn(lambda: f"the contact forces do not balance: their resultant on the object is {[round(x, 4) for x in r]} "
              "(B axes, [f; m]); the grasp assumes an external load balances it. Check the contact normals (the "
              "default is the frame's +z axis) and forces")


def check_far_contacts(labels, offsets: np.ndarray, reaches: np.ndarray) -> None:
    """Contact points farther from their frame than :data:`FAR_CONTACT` allows."""
    limit = np.maximum(FAR_CONTACT[0], FAR_CONTACT[1] * reaches)
    for i in np.flatnonzero(offsets > limit):
        _warn(lambda: f"contact {labels[i]}: the contact point is {offsets[i]:.3g} m from its frame's origin (the "
              f"finger reaches {reaches[i]:.3g} m); check the point and the frame")


def check_conditioning(conditions: dict, rigid: dict) -> None:
    """Fingers near a singular configuration (cond(B_i) > :data:`CONDITION_WARN`) at rigid contacts."""
    for label, cond in conditions.items():
        if cond > CONDITION_WARN and rigid[label]:
            _warn(lambda: f"contact {label} is near a singular configuration (cond(B) = {cond:.3g}): its stiffness "
                  "grows like 1/σ_min² and holds only for very small motions")


def check_joint_limits(hand, values: np.ndarray, bounds=None) -> None:
    """Actuated joint values (tangent values, nv) outside the URDF position limits (the first five, in actuated-joint
    order). ``bounds``: (lower, upper) over the tangent coordinates with the tolerance applied and ±inf off the
    actuated joints (:attr:`pingrasp.hand_tables.HandTables.actuated_limits`), to test all joints in one go."""
    lo, hi = hand.joint_limits
    if bounds is None:
        a = hand.actuated_v
        low, up = np.full(lo.shape, -np.inf), np.full(hi.shape, np.inf)
        low[a], up[a] = lo[a] - 1e-9, hi[a] + 1e-9
        bounds = (low, up)
    vals = values.tolist()   # a few comparisons on Python floats
    out = [v for v, (x, a, b) in enumerate(zip(vals, bounds[0].tolist(), bounds[1].tolist())) if x < a or x > b]
    if not out or graspwarnings_ignored():
        return
    position = hand_tables(hand).memo("grasp_checks.actuated_position",
                                      lambda: {v: k for k, v in enumerate(hand.actuated_v.tolist())})
    lo, hi = lo.tolist(), hi.tolist()
    for k, v in sorted((position[v], v) for v in out)[:5]:
        _warn(lambda: f"joint {hand.actuated_joint_names[k]!r} = {vals[v]:.4g} is outside its URDF limits "
              f"[{lo[v]:.4g}, {hi[v]:.4g}]")


def check_grasp_physics(grasp, cs, offsets: np.ndarray | None, reaches: np.ndarray | None, p_B=None,
                        layout=None) -> None:
    """Every check of the module docstring on a freshly built grasp with contact set ``cs``
    (:class:`~pingrasp.grasp_contacts.ContactSet`); ``reaches`` is None when no contact point is farther than
    ``FAR_CONTACT[0]`` from its frame's origin; ``p_B`` the object's position and ``layout`` the contacts'
    :class:`~pingrasp.hand_tables.ContactLayout`, if at hand (then the numbers come from the compiled kernel,
    :func:`pingrasp.kernel.kernel_check_numbers`, when it is on).

    Only rigid contacts can be near-singular fingers (with structural compliance the stiffness stays bounded), so
    cond(B_i) is computed for them only (:attr:`pingrasp.Grasp.jacobian_condition` gives every contact's, on demand).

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
    contacts, wrenches = cs.contacts, cs.wrenches.tolist()
    check_friction(contacts, wrenches)
    hand = grasp.hand
    values = grasp.q if hand.model.nq == hand.model.nv else hand.values_from_configuration(grasp.q)
    limits = hand_tables(hand).actuated_limits
    rigid = tuple(i for i, r in enumerate(cs.rigid) if r)
    numbers = None
    if layout is not None and p_B is not None and cs.points is not None:   # the numbers in one compiled call
        numbers = kernel_check_numbers(cs, p_B, grasp.contact_jacobians, layout, rigid, values, limits)
    if len(contacts) > 1:   # called from here on both paths: the warning names the same caller (stacklevel)
        resultant, sums, lever = _balance_numbers(grasp, cs, p_B) if numbers is None else numbers[:3]
        check_balance(resultant, sums, max(lever, 1e-3), summed=True)
    if reaches is not None:   # some contact point is farther than FAR_CONTACT[0] from its frame
        check_far_contacts([c.label for c in contacts], offsets, reaches)
    # the kernel's cond(B_i) filter: LAPACK's values decide (and are printed) wherever it comes within 2× of the bound
    if rigid and (numbers is None or max(numbers[4]) > 0.5 * CONDITION_WARN):
        conds = grasp.contact_condition_numbers(list(rigid))
        if max(conds) > CONDITION_WARN:   # name them: a label given twice is its last contact's
            labels = [c.label for c in contacts]
            last = {label: i for i, label in enumerate(labels)}
            check_conditioning({labels[i]: c for i, c in zip(rigid, conds) if last[labels[i]] == i},
                               dict.fromkeys(labels, True))
    if numbers is None or numbers[3]:
        check_joint_limits(hand, values, limits)


def _balance_numbers(grasp, cs, p_B) -> tuple:
    """(resultant Σ_i ^P_BJ_iᵀ w_i, Σ_i |w_i| per component, max_i |p_i − p_B|) of a contact set: what
    :func:`pingrasp.kernel.kernel_check_numbers` gives, in numpy (the path of :func:`check_grasp_physics` without
    the kernel)."""
    p_B = (grasp.object_pose.translation if p_B is None else p_B).tolist()
    lever = max(math.dist(p, p_B) for p in cs.points.tolist())   # |p_BP|: rotations keep lengths
    resultant = cs.wrenches.reshape(-1) @ cs.J_B.reshape(-1, 6)   # Σ_i ^P_BJ_iᵀ w_i, spatial also when planar
    return resultant, np.abs(cs.wrenches).sum(axis=0).tolist(), lever
