"""Placing contacts: fingertip poses, and fingertip grasps of an object with balanced internal forces.

:func:`fingertip_grasp` builds a :class:`~pingrasp.grasp.Grasp` for a hand at a configuration, a set of fingers
and an object (a point, a :class:`Sphere` or a :class:`Box`):

1. each finger's tip frame (:func:`fingertip_pose`) gives a contact point: the tip itself for a point object,
   the closest point of the object's surface otherwise;
2. each contact normal points into the object (docs/conventions.md): at the centre for a point or a sphere, the
   inward normal of the nearest face for a box;
3. the object frame B is placed at the object's centre (world axes; the box's axes for a box);
4. the contact forces are internal: in the null space of the grasp map G = [^P_BJ_iᵀ H_iᵀ] (thesis eqs.
   3.12–3.13; zero resultant), inside the friction cones, found by :func:`balanced_forces` — a linear program
   that maximises the smallest margin to the cones' boundaries (an inscribed pyramid of each Coulomb cone) with
   the normal forces summing to a budget ``grip``.

The contact frames F_i ride the fingers' distal links at the contact points; the surface is locally flat there
(docs/exact-stiffness.md §12.4).
"""

from __future__ import annotations

import numbers
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin
from scipy.optimize import linprog

from .contacts import Contact, contact_axes, selection_matrix
from .errors import GraspWarning, InvalidGraspError
from .grasp import Grasp
from .hand import Hand
from .results import Result
from .spatial import PLANAR_TWIST_ROWS
from .io.arguments import check_bounded_array, check_flag, check_names, check_number, check_optional_number
from .validation import check_array, check_vector

__all__ = ["Sphere", "Box", "BalancedForces", "fingertip_pose", "fingertip_poses", "balanced_forces",
           "fingertip_grasp", "grasp_joint_names", "mid_configuration"]

#: Facets of the pyramid inscribed in each friction cone (its half-angle is μ·cos(π/N) instead of μ).
PYRAMID_FACETS = 16


@dataclass(frozen=True)
class Sphere:
    """A spherical object: centre (world, m) and radius (m)."""

    center: Sequence[float]
    radius: float

    def __post_init__(self):
        check_bounded_array(check_vector(self.center, "sphere center", 3), "sphere center")
        check_number(self.radius, "sphere radius", positive=True)


@dataclass(frozen=True)
class Box:
    """A box: centre (world, m), half extents along its axes (m) and rotation (3×3, its axes as columns in
    world coordinates; default the world axes)."""

    center: Sequence[float]
    half_extents: Sequence[float]
    rotation: Sequence | None = None

    def __post_init__(self):
        check_bounded_array(check_vector(self.center, "box center", 3), "box center")
        h = check_bounded_array(check_vector(self.half_extents, "box half_extents", 3), "box half_extents")
        if np.any(h <= 0):
            raise InvalidGraspError(f"box half_extents must be positive, got {list(h)}")
        if self.rotation is not None:
            R = check_array(self.rotation, "box rotation", (3, 3))
            if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0:
                raise InvalidGraspError("box rotation must be a rotation matrix (orthonormal, det +1)")

    @property
    def axes(self) -> np.ndarray:
        return np.eye(3) if self.rotation is None else np.asarray(self.rotation, dtype=float)


@dataclass(frozen=True, eq=False)
class BalancedForces(Result):
    """Result of :func:`balanced_forces`.

    Attributes
    ----------
    forces : tuple of (k_i,) arrays
        Transmitted force of each contact in its P_i coordinates (components of its kind, eq. 3.6).
    margin : float
        The smallest margin to the friction boundary, μ' f_n − |⟨a, f_t⟩| over the inscribed pyramid's facets
        (μ' = μ cos(π/N)), or f_n for frictionless contacts (N). Positive: every contact strictly sticks.
    resultant : (6,) array
        Net wrench of the forces on the object in B (zero up to the LP's tolerance).
    status : str
        ``"balanced"`` (margin > 0), ``"marginal"`` (balanced, some contact on its cone's boundary) or
        ``"infeasible"`` (no internal force has positive normal forces summing to the budget; forces are zero).
    message : str
    """

    forces: tuple
    margin: float
    resultant: np.ndarray
    status: str
    message: str


def _tip_frame(hand: Hand, finger: str):
    return hand.model.frames[hand.finger_frame_id(finger)]


def fingertip_pose(hand: Hand, q, finger: str) -> pin.SE3:
    """World pose of a finger's tip frame at ``q`` (dict by joint name, array over the actuated joints, or None
    for the default configuration; loops closed).

    Examples
    --------
    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> fingertip_pose(hand, {"left_theta1": np.pi / 2, "left_theta2": np.pi / 4}, "left").translation[:2].round(4)
    array([0.2119, 0.1316])
    """
    return fingertip_poses(hand, q, [finger])[finger]


def fingertip_poses(hand: Hand, q, fingers: Sequence[str] | None = None) -> dict[str, pin.SE3]:
    """World poses of several fingers' tip frames at one configuration (one forward kinematics)."""
    if not isinstance(hand, Hand):
        raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
    fingers = list(hand.finger_names if fingers is None else check_names(fingers, "fingers"))
    kin = hand.kinematics(q, second_order=False)
    out = {}
    for f in fingers:
        frame = _tip_frame(hand, f)
        out[f] = kin.placement(frame.parentJoint, frame.placement)
    return out


def mid_configuration(hand: Hand) -> dict[str, float]:
    """The middle of every actuated joint's limits (the default value for a joint without finite limits): a
    half-closed hand, away from the straight-finger singularities of the zero configuration.

    Examples
    --------
    >>> import pingrasp as pg
    >>> mid_configuration(pg.Hand.load("jpl"))["f1_j2"]     # limits (-1.5708, 1.5708)
    0.0
    """
    if not isinstance(hand, Hand):
        raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
    model, values, out = hand.model, hand.default_values(), {}
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for name in hand.actuated_joint_names:
        jm = model.joints[model.getJointId(name)]
        a, b = lo[jm.idx_q], hi[jm.idx_q]
        finite = jm.nq == 1 and np.isfinite(a) and np.isfinite(b) and a < b
        out[name] = round(float(0.5 * (a + b)), 4) if finite else float(values[jm.idx_v])
    return out


def grasp_joint_names(hand: Hand, fingers: Sequence[str]) -> tuple:
    """The joints a grasp with contacts on these fingers' tips has (``grasp.joint_names``, before building it)."""
    chain = set()
    for f in fingers:
        chain |= set(hand.chain_joints(_tip_frame(hand, f).parentJoint))
    return tuple(n for n in hand.actuated_joint_names if n in chain)


def _surface(obj, p: np.ndarray):
    """(contact point, inward normal) of the object's surface nearest to the tip position p."""
    if isinstance(obj, Sphere):
        c = np.asarray(obj.center, dtype=float)
        d = p - c
        if np.linalg.norm(d) < 1e-12:
            raise InvalidGraspError("a fingertip lies at the sphere's centre; the contact normal is undefined")
        u = d / np.linalg.norm(d)
        return c + obj.radius * u, -u
    if isinstance(obj, Box):
        c, R, h = np.asarray(obj.center, dtype=float), obj.axes, np.asarray(obj.half_extents, dtype=float)
        local = R.T @ (p - c)
        if np.all(np.abs(local) < h):      # inside: the nearest face
            k = int(np.argmin(h - np.abs(local)))
            s = 1.0 if local[k] >= 0 else -1.0
            point = local.copy()
            point[k] = s * h[k]
            return c + R @ point, -s * R[:, k]
        point = np.clip(local, -h, h)
        outside = np.abs(local) > h
        if outside.sum() == 1:             # facing one face: its normal
            k = int(np.argmax(outside))
            n = -np.sign(local[k]) * R[:, k]
        else:                              # an edge or a corner: towards it
            n = R @ (point - local)
            n /= np.linalg.norm(n)
        return c + R @ point, n
    c = np.asarray(obj, dtype=float)
    d = c - p
    if np.linalg.norm(d) < 1e-9:
        raise InvalidGraspError("a fingertip lies at the object point; the contact normal is undefined (give an "
                                "object centre away from the fingertips)")
    return p.copy(), d / np.linalg.norm(d)


def _object_frame(obj, tips: np.ndarray) -> pin.SE3:
    if isinstance(obj, Sphere):
        return pin.SE3(np.eye(3), np.asarray(obj.center, dtype=float))
    if isinstance(obj, Box):
        return pin.SE3(obj.axes.copy(), np.asarray(obj.center, dtype=float))
    return pin.SE3(np.eye(3), np.asarray(obj, dtype=float))


def _check_object(obj, tips: np.ndarray, planar: bool):
    if obj is None:
        return tips.mean(axis=0)
    if isinstance(obj, (Sphere, Box)):
        return obj
    c = check_vector(obj, "object (a centre point, a Sphere or a Box)", (2, 3) if planar else 3)
    return np.append(c, tips[0, 2]) if c.size == 2 else c


def _component_roles(H: np.ndarray):
    """Indices of the normal, tangential and torsional components among the rows of H (P_i coordinates)."""
    normal = [r for r in range(H.shape[0]) if abs(H[r, 2]) > 0.5]
    tangent = [r for r in range(H.shape[0]) if abs(H[r, 0]) > 0.5 or abs(H[r, 1]) > 0.5]
    moment = [r for r in range(H.shape[0]) if np.abs(H[r, 3:]).max() > 0.5]
    return normal[0], tangent, moment


def balanced_forces(contact_frames: Sequence[pin.SE3], kinds: Sequence[str], mu=0.5, grip: float = 1.0,
                    planar: bool = False, m_max=None) -> BalancedForces:
    """Internal contact forces (zero resultant) deepest inside the friction cones, for a normal-force budget.

    Maximises t subject to G f = 0 (G = [^P_BJ_iᵀ H_iᵀ], thesis eqs. 3.12–3.13), Σ f_n = ``grip`` and, for every
    contact, μ' f_n − ⟨a_j, f_t⟩ ≥ t on the facets a_j of the pyramid inscribed in its cone
    (μ' = μ cos(π/N), N = :data:`PYRAMID_FACETS`; planar contacts: the two exact edges), f_n ≥ t for
    frictionless ones, and |m_n| ≤ m_max for soft contacts (m_n = 0 without m_max; moments of complete contacts
    are 0). scipy's HiGHS solves the LP.

    Parameters
    ----------
    contact_frames : sequence of pin.SE3
        P_i in the object frame B (X_BP).
    kinds : sequence of str
    mu : float or sequence of float
        Coulomb coefficients (ignored for frictionless contacts).
    grip : float
        Sum of the normal forces (N).
    planar : bool
        Planar contacts and balance in [x, y, θz].
    m_max : float or sequence of float, optional
        Soft-finger torsion limits (N·m).

    Examples
    --------
    Two opposite point contacts on x squeeze with half the budget each:

    >>> P1 = pin.SE3(contact_axes(np.array([1.0, 0, 0])), np.array([-0.05, 0, 0]))
    >>> P2 = pin.SE3(contact_axes(np.array([-1.0, 0, 0])), np.array([0.05, 0, 0]))
    >>> r = balanced_forces([P1, P2], ["point", "point"], mu=0.5, grip=2.0)
    >>> r.status, [np.abs(f).round(6).tolist() for f in r.forces], round(r.margin, 4)   # margin 0.5·cos(π/16)
    ('balanced', [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]], 0.4904)
    """
    kinds = list(check_names(kinds, "kinds"))
    n = len(kinds)
    if isinstance(contact_frames, pin.SE3) or not isinstance(contact_frames, (list, tuple)) or \
            not all(isinstance(X, pin.SE3) for X in contact_frames):
        raise InvalidGraspError(f"contact_frames must be a list of pinocchio.SE3 (the poses X_BP), got "
                                f"{contact_frames!r:.80}")
    if len(contact_frames) != n:
        raise InvalidGraspError(f"balanced_forces needs one contact frame per kind; got {len(contact_frames)} frames "
                                f"and {n} kinds")
    for X in contact_frames:
        check_bounded_array(X.translation, "contact frame position")
    mus = _per_contact_numbers(mu, n, "mu", nonnegative=True)
    mmax = [None] * n if m_max is None else list(_per_contact_numbers(m_max, n, "m_max", nonnegative=True))
    grip = check_number(grip, "grip (the normal-force budget)", positive=True)
    planar = check_flag(planar, "planar")
    Hs = [selection_matrix(k, planar) for k in kinds]
    sizes = [H.shape[0] for H in Hs]
    offsets = np.cumsum([0] + sizes)
    nf = int(offsets[-1])
    G = np.hstack([np.asarray(X.inverse().action).T @ H.T for X, H in zip(contact_frames, Hs)])
    rows = PLANAR_TWIST_ROWS if planar else np.arange(6)
    A_eq = [np.append(G[rows], np.zeros((rows.size, 1)), axis=1)]
    b_eq = [np.zeros(rows.size)]
    budget = np.zeros(nf + 1)
    A_ub, b_ub, bounds = [], [], [(None, None)] * nf + [(None, None)]
    facets = np.linspace(0.0, 2 * np.pi, PYRAMID_FACETS, endpoint=False)
    for i, (H, kind) in enumerate(zip(Hs, kinds)):
        o = offsets[i]
        jn, jt, jm = _component_roles(H)
        budget[o + jn] = 1.0
        row = np.zeros(nf + 1)
        row[o + jn], row[-1] = -1.0, 1.0           # t − f_n ≤ 0
        A_ub.append(row)
        b_ub.append(0.0)
        if jt and kind != "frictionless":
            dirs = [np.array([1.0]), np.array([-1.0])] if len(jt) == 1 else \
                [np.array([np.cos(a), np.sin(a)]) for a in facets]
            mu_in = mus[i] if len(jt) == 1 else mus[i] * np.cos(np.pi / PYRAMID_FACETS)
            for a in dirs:                           # ⟨a, f_t⟩ − μ' f_n + t ≤ 0
                row = np.zeros(nf + 1)
                row[[o + j for j in jt]] = a
                row[o + jn], row[-1] = -mu_in, 1.0
                A_ub.append(row)
                b_ub.append(0.0)
        for j in jm:                                 # torsion within m_max (soft), other moments zero
            lim = mmax[i] if (kind == "soft" and mmax[i] is not None) else 0.0
            bounds[o + j] = (-lim, lim)
    A_eq.append(budget[None])
    b_eq.append(np.array([grip]))
    res = linprog(-np.eye(nf + 1)[-1], A_ub=np.array(A_ub), b_ub=np.array(b_ub), A_eq=np.vstack(A_eq),
                  b_eq=np.concatenate(b_eq), bounds=bounds, method="highs")
    if res.status != 0 or res.x is None:
        zero = tuple(np.zeros(s) for s in sizes)
        return BalancedForces(zero, -np.inf, np.zeros(6), "infeasible",
                              "no internal force with positive normal forces exists for these contacts (the normals "
                              "cannot balance each other: the object is not enclosed by the fingers)")
    f, t = res.x[:nf], float(res.x[-1])
    forces = tuple(f[offsets[i]:offsets[i + 1]].copy() for i in range(n))
    resultant = G @ f
    tol = 1e-9 * grip
    status = "balanced" if t > tol else "marginal" if t > -tol else "infeasible"
    message = {"balanced": f"internal forces inside the friction cones (smallest margin {t:.4g} N)",
               "marginal": "balanced only with a contact on its friction cone's boundary (margin 0)",
               "infeasible": f"no internal force keeps every contact inside its friction cone (best margin {t:.4g} "
                             "N): more friction, other fingers or another object placement is needed"}[status]
    return BalancedForces(forces, t, resultant, status, message)


def _per_contact_numbers(value, n: int, name: str, **kw) -> np.ndarray:
    """A number for every contact, or one per contact."""
    if isinstance(value, (list, tuple, np.ndarray)) and np.ndim(value) == 1:
        if len(value) != n:
            raise InvalidGraspError(f"{name} must be a number or one number per contact ({n}), got {len(value)}")
        return np.array([check_number(v, f"{name}[{i}]", **kw) for i, v in enumerate(value)])
    return np.full(n, check_number(value, name, **kw))


def fingertip_grasp(hand: Hand, q=None, fingers: Sequence[str] | None = None, obj=None, *, kind: str = "point",
                    mu: float = 0.5, grip: float = 1.0, joint_stiffness=1.0, structural_compliance=None,
                    m_max: float | None = None) -> Grasp:
    """A fingertip grasp of an object, with balanced internal forces (see the module docstring).

    Parameters
    ----------
    hand : Hand
    q : dict, array or None
        The hand's configuration (as for :class:`~pingrasp.grasp.Grasp`).
    fingers : sequence of str, optional
        The fingers that touch the object (default: all of the hand's).
    obj : point (3,), Sphere, Box or None
        The object. A point: contacts at the fingertips, normals towards it. A sphere or a box: contacts at the
        surface points nearest the fingertips, inward surface normals. None: the centroid of the fingertips.
        The object frame B is its centre (world axes; a box's own axes).
    kind : str
        Contact kind of every contact (thesis eq. 3.6).
    mu : float
        Coulomb coefficient (given to the contacts and to :func:`balanced_forces`).
    grip : float
        Sum of the normal contact forces (N).
    joint_stiffness : float, (m, m) array, or an object with ``joint_stiffness(joint_names)``
        K_θ over the grasp's joints (:func:`grasp_joint_names`): a number k gives k·I; an
        :class:`~pingrasp.actuation.Actuation` gives the K_θ its actuators and synergies induce.
    structural_compliance : array_like, optional
        C_s of every contact (6×6 or its diagonal, F_i coordinates): e.g. soft fingertip pads. Underactuated
        and one-motor grippers need it (or frictionless contacts) for a finite K_e: rigid contacts lock them.
    m_max : float, optional
        Soft-finger torsion limit.

    Returns
    -------
    Grasp
        A :class:`~pingrasp.grasp.GraspWarning` is raised when no internal force keeps every contact strictly
        inside its friction cone.

    Examples
    --------
    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("jpl")
    >>> g = fingertip_grasp(hand, None, ["f1", "f2", "thumb"], kind="soft", mu=0.7, grip=3.0, m_max=0.01)
    >>> float(np.abs(g.resultant).max()) < 1e-9, g.joint_names == grasp_joint_names(hand, ["f1", "f2", "thumb"])
    (True, True)
    """
    if not isinstance(hand, Hand):
        raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
    fingers = list(hand.finger_names if fingers is None else check_names(fingers, "fingers", allow_empty=True))
    if not fingers:
        raise InvalidGraspError("fingertip_grasp needs at least one finger")
    mu = check_number(mu, "mu", nonnegative=True)
    m_max = check_optional_number(m_max, "m_max", nonnegative=True)
    if len(set(fingers)) != len(fingers):
        raise InvalidGraspError(f"fingers must be distinct, got {fingers}")
    poses = fingertip_poses(hand, q, fingers)
    tips = np.array([poses[f].translation for f in fingers])
    obj = _check_object(obj, tips, hand.planar)
    X_OB = _object_frame(obj, tips)
    points, normals = zip(*(_surface(obj, p) for p in tips))
    frames, contacts_geom = [], []
    for p, nrm in zip(points, normals):
        if hand.planar:
            nrm = np.array([nrm[0], nrm[1], 0.0])
            if np.linalg.norm(nrm) < 1e-9:
                raise InvalidGraspError("a planar contact normal must lie in the xy plane (the object is above or "
                                        "below a fingertip)")
            nrm /= np.linalg.norm(nrm)
            R = contact_axes(nrm, np.array([nrm[1], -nrm[0], 0.0]))
        else:
            R = contact_axes(nrm)
        frames.append(X_OB.inverse() * pin.SE3(R, p))
        contacts_geom.append((p, nrm, R))
    internal = balanced_forces(frames, [kind] * len(fingers), mu=mu, grip=grip, planar=hand.planar, m_max=m_max)
    if internal.status != "balanced":
        warnings.warn(f"{hand.name}: {internal.message}", GraspWarning, stacklevel=2)
    contacts = []
    for f, (p, nrm, R), force in zip(fingers, contacts_geom, internal.forces):
        if hand.planar:
            point, normal, tangent = p[:2], nrm[:2], None
        else:
            point, normal, tangent = p, nrm, R[:, 0]
        contacts.append(Contact(finger=f, kind=kind, point=point, normal=normal, tangent=tangent, force=force,
                                mu=mu, m_max=m_max, structural_compliance=structural_compliance))
    names = grasp_joint_names(hand, fingers)
    return Grasp(hand, q, X_OB, contacts, _joint_stiffness(joint_stiffness, names))


def _joint_stiffness(K, names: tuple) -> np.ndarray:
    if hasattr(K, "joint_stiffness") and callable(K.joint_stiffness):
        return K.joint_stiffness(names)
    if np.ndim(K) == 0 and not isinstance(K, (str, bytes)):
        if K is None or not isinstance(K, (numbers.Real, np.ndarray)):
            raise InvalidGraspError(f"joint_stiffness must be a number, a matrix or an Actuation, got {K!r:.60}")
        return check_number(K, "joint_stiffness", positive=True) * np.eye(len(names))
    return check_bounded_array(K, "joint_stiffness", (len(names), len(names)))
