"""Contacts: the four contact types of thesis eq. 3.6, their H matrices, and contact frames.

Contact coordinates are those of the contact frame P_i = (l, m, n), **n the surface normal
pointing into the object** (docs/conventions.md). Spatial twists and wrenches in P_i are
``[v_l, v_m, v_n, ω_l, ω_m, ω_n]`` and ``[f_l, f_m, f_n, m_l, m_m, m_n]``.

Planar hands use the coordinates ``[l, n, ω]`` with ``l = (n_y, −n_x)`` so that ``l × n = +z``;
the third spatial axis is then ``m = n × l = −z`` and the planar rotation ω about +z is ``−ω_m``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InvalidGraspError
from .io.arguments import check_flag, check_number
from .results import ReadOnlyState

__all__ = ["Contact", "CONTACT_KINDS", "selection_matrix", "transmitted_rows", "component_names",
           "PLANAR_CONTACT_ROWS", "contact_axes"]

CONTACT_KINDS = ("frictionless", "point", "soft", "complete")

# Transmitted components (thesis eq. 3.6, docs/conventions.md), as rows of the 6-vector in P_i coordinates.
_SPATIAL = {"frictionless": [2], "point": [0, 1, 2], "soft": [0, 1, 2, 5], "complete": [0, 1, 2, 3, 4, 5]}
# Planar: rows of [l, n, ω].
_PLANAR = {"frictionless": [1], "point": [0, 1], "soft": [0, 1, 2], "complete": [0, 1, 2]}

#: [l, n, ω] of a planar contact as rows of the spatial 6-vector: v_l, v_n, −ω_m (ω about +z = −m).
PLANAR_CONTACT_ROWS = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0], [0, 0, 0, 0, -1.0, 0]])

_COMPONENT_NAMES = ("f_l", "f_m", "f_n", "m_l", "m_m", "m_n")
_PLANAR_COMPONENT_NAMES = ("f_l", "f_n", "m_z")


def transmitted_rows(kind: str, planar: bool = False) -> list[int]:
    """Indices of the transmitted components among a contact's coordinates (eq. 3.6): of
    [l, m, n, ω_l, ω_m, ω_n] in space, of [l, n, ω] in the plane.

    Examples
    --------
    >>> transmitted_rows("soft"), transmitted_rows("point", planar=True)
    ([0, 1, 2, 5], [0, 1])
    """
    _check_kind(kind)
    return list((_PLANAR if planar else _SPATIAL)[kind])


def selection_matrix(kind: str, planar: bool = False) -> np.ndarray:
    """H_i of thesis eq. 3.6 as an (n_i × 6) matrix acting on spatial P_i coordinates.

    Planar contacts select rows of :data:`PLANAR_CONTACT_ROWS`.

    Examples
    --------
    >>> selection_matrix("soft").astype(int).tolist()
    [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 1, 0, 0, 0], [0, 0, 0, 0, 0, 1]]
    """
    _check_kind(kind)
    return _SELECTIONS[(kind, check_flag(planar, "planar"))]   # bool("no") is True: flags must be bools


def _frozen_rows(M: np.ndarray) -> np.ndarray:
    M = np.array(M, dtype=float)
    M.flags.writeable = False
    return M


#: H of every kind, spatial and planar, built once (read-only: callers share them)
_SELECTIONS = {(k, planar): _frozen_rows(PLANAR_CONTACT_ROWS[_PLANAR[k]] if planar else np.eye(6)[_SPATIAL[k]])
               for k in CONTACT_KINDS for planar in (False, True)}


def component_names(kind: str, planar: bool = False) -> tuple[str, ...]:
    """Names of the transmitted force components, e.g. ``('f_l', 'f_m', 'f_n', 'm_n')`` for soft."""
    if planar:
        return tuple(_PLANAR_COMPONENT_NAMES[i] for i in _PLANAR[kind])
    return tuple(_COMPONENT_NAMES[i] for i in _SPATIAL[kind])


def _check_kind(kind: str) -> None:
    if kind not in CONTACT_KINDS:
        raise InvalidGraspError(f"contact kind must be one of {', '.join(CONTACT_KINDS)}; got {kind!r}")


def contact_axes(normal: np.ndarray, tangent: np.ndarray | None = None) -> np.ndarray:
    """Rotation matrix with columns (l, m, n): n = normal (into the object), l = tangent projected
    onto the tangent plane (default: a deterministic completion), m = n × l (right-handed)."""
    n = np.asarray(normal, dtype=float)
    norm = np.linalg.norm(n)
    if not np.isfinite(norm) or norm < 1e-12:
        raise InvalidGraspError(f"contact normal must be a non-zero finite vector, got {normal!r}")
    n = n / norm
    if tangent is None:
        # the world axis least aligned with n, projected: deterministic and well conditioned
        e = np.eye(3)[int(np.argmin(np.abs(n)))]
        t = e - (e @ n) * n
    else:
        t = np.asarray(tangent, dtype=float)
        t = t - (t @ n) * n
        if not np.all(np.isfinite(t)) or np.linalg.norm(t) < 1e-9 * max(np.linalg.norm(tangent), 1e-300):
            raise InvalidGraspError(f"contact tangent {tangent!r} is parallel to the normal {normal!r}")
    l = t / np.linalg.norm(t)
    m = np.cross(n, l)
    return np.column_stack([l, m, n])


@dataclass(frozen=True)
class Contact(ReadOnlyState):
    """One contact between a finger (or any link) and the object.

    Parameters
    ----------
    finger : str, optional
        Finger whose fingertip frame carries the contact. Give ``finger`` or ``frame``.
    frame : str, optional
        Any frame of the hand (inner-link and power grasps); its chain's joints are the contact's.
    kind : {"frictionless", "point", "soft", "complete"}
        Contact type (thesis eq. 3.6; "complete" is the thesis's very-soft finger, H = I).
    point, normal, tangent : array_like, optional
        World coordinates at the grasp's configuration: contact point, normal **into the object**,
        tangent (the l axis). Defaults: the frame origin, the frame's +z axis, a deterministic
        completion. Planar hands take 2-vectors (or 3-vectors) and need the normal.
    force : array_like, optional
        Transmitted force by the finger on the object, components (f_l, f_m, f_n, m_l, m_m, m_n)
        filtered by ``kind`` (planar: (f_l, f_n, m_z) filtered). Compression is positive f_n.
    mu, m_max : float, optional
        Coulomb friction coefficient and soft-finger torsion limit (thesis eq. 5.11).
    structural_compliance : array_like or StructuralCompliance, optional
        C_s,i, 6×6 symmetric PSD in fingertip (= contact) coordinates (planar: 3×3 on [l, n, ω]),
        or a component model (:class:`pingrasp.compliance.StructuralCompliance`). None: rigid.

    Examples
    --------
    A soft finger on the fingertip of finger f1, pressing with 1 N along its normal (world +y):

    >>> c = Contact(finger="f1", kind="soft", normal=[0, 1, 0], force=[0, 0, 1.0, 0], mu=0.7, m_max=0.005)
    >>> c.label, c.mu
    ("finger 'f1'", 0.7)
    >>> Contact(finger="f1", mu="0.7")
    Traceback (most recent call last):
    ...
    pingrasp.errors.InvalidGraspError: contact mu must be a real number, got '0.7'
    """

    finger: str | None = None
    kind: str = "point"
    point: Any = None
    normal: Any = None
    tangent: Any = None
    force: Any = None
    mu: float | None = None
    m_max: float | None = None
    structural_compliance: Any = None
    frame: str | None = None
    name: str | None = field(default=None, compare=False)

    def __post_init__(self):
        _check_kind(self.kind)
        if (self.finger is None) == (self.frame is None):
            raise InvalidGraspError("a Contact needs exactly one of finger=... or frame=...")
        for attr in ("finger", "frame", "name"):
            val = getattr(self, attr)
            if val is not None and not isinstance(val, str):
                raise InvalidGraspError(f"contact {attr} must be a name (str), got {val!r:.80}")
        for attr in ("mu", "m_max"):   # a real number: "0.7" and True were accepted and failed later
            val = getattr(self, attr)
            if val is not None:
                object.__setattr__(self, attr, check_number(val, f"contact {attr}", nonnegative=True))

    @property
    def label(self) -> str:
        """Readable name used in messages: the given name, else the finger or frame."""
        return self.name or (f"finger {self.finger!r}" if self.finger else f"frame {self.frame!r}")
