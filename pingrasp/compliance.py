"""Structural compliance of fingers from components (thesis §3.4.2, eq. 3.19, Appendix A.1–A.3).

C_s = Σ_j J_l,j C_l,j J_l,jᵀ + C_tip (eq. 3.19): link compliances C_l (cantilever beams, eq. A.1)
carried to the fingertip frame by the 6×6 transformation J_l (eq. A.3), plus the fingertip's own
compliance. Cable (joint) compliances act like a series servo compliance and enter as
J_θ diag(c) J_θᵀ. Thesis Table 3.2 lists typical Stanford/JPL values (cable 3.1e-5, joint and link
1.0e-5, fingertip 1.1e-4 m/N).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

from .errors import InvalidGraspError
from .io.arguments import check_bounded_array, check_number, check_optional_number
from .validation import check_positive_semidefinite

__all__ = ["beam_compliance", "transform_compliance", "StructuralCompliance"]


def beam_compliance(length: float, E: float, area: float, I: float, G: float | None = None,
                    J_torsion: float | None = None, poisson: float = 0.3) -> np.ndarray:
    """Compliance of a cantilever link at its free end, in link coordinates (x along the link), eq. A.1.

    Rows/columns ``[x, y, z, θx, θy, θz]``; E Young's modulus, G = E / (2(1+ν)) the shear modulus,
    I the area moment (both bending axes), J_torsion the torsion constant (default 2I, a round section).

    Examples
    --------
    >>> C = beam_compliance(0.05, 7e10, 1e-5, 1e-10)
    >>> float(round(C[1, 1] / (0.05**3 / (3 * 7e10 * 1e-10)), 12)), float(round(C[1, 5] / C[5, 5], 6))  # L³/3EI; L/2
    (1.0, 0.025)
    """
    L, E, area, I = (check_number(v, f"beam {n}", positive=True)
                     for n, v in (("length", length), ("E", E), ("area", area), ("I", I)))
    G = check_optional_number(G, "beam G", positive=True)
    J_torsion = check_optional_number(J_torsion, "beam J_torsion", positive=True)
    poisson = check_number(poisson, "beam poisson ratio")
    if not -1.0 < poisson <= 0.5:   # ν = -1 would divide by zero in G = E / (2(1 + ν))
        raise InvalidGraspError(f"beam poisson ratio must lie in (-1, 0.5], got {poisson!r}")
    G = E / (2 * (1 + poisson)) if G is None else G
    Jt = 2 * I if J_torsion is None else J_torsion
    with np.errstate(over="ignore", under="ignore"):
        C = _beam_matrix(L, E, area, I, G, Jt)
    if not np.all(np.isfinite(C)):
        raise InvalidGraspError(f"beam compliance overflows for length={L:g}, E={E:g}, area={area:g}, I={I:g}: the "
                                "parameters are out of any physical range (SI units: m, Pa, m², m⁴)")
    return C


def _beam_matrix(L, E, area, I, G, Jt) -> np.ndarray:
    C = np.zeros((6, 6))
    C[0, 0] = L / (E * area)
    C[1, 1] = C[2, 2] = L**3 / (3 * E * I)
    C[3, 3] = L / (G * Jt)
    C[4, 4] = C[5, 5] = L / (E * I)
    C[1, 5] = C[5, 1] = L**2 / (2 * E * I)
    C[2, 4] = C[4, 2] = -L**2 / (2 * E * I)
    return C


def transform_compliance(C: np.ndarray, X_FI: pin.SE3) -> np.ndarray:
    """Carry a compliance from frame I to frame F (eq. 3.19/A.3): ``Ad C Adᵀ``, Ad = ``X_FI.action``.

    A twist ``δx_I`` (I coordinates) is the twist ``Ad δx_I`` in F; a wrench at F acts on I as
    ``Adᵀ w``; hence ``C_F = Ad C_I Adᵀ``."""
    if not isinstance(X_FI, pin.SE3):
        raise InvalidGraspError(f"X_FI must be a pinocchio.SE3 (the pose of frame I in F), got {type(X_FI).__name__}")
    C = check_bounded_array(C, "compliance C", (6, 6))
    Ad = X_FI.action
    out = Ad @ C @ Ad.T
    if not np.all(np.isfinite(out)):
        raise InvalidGraspError("the transformed compliance overflows: X_FI's translation or C is too large")
    return out


@dataclass(frozen=True)
class StructuralCompliance:
    """Component model of a finger's structural compliance (eq. 3.19).

    Parameters
    ----------
    joints : dict, optional
        Joint name -> cable/joint compliance (rad/(N·m) for revolute joints).
    links : sequence of (frame, C), optional
        Link compliances: ``C`` 6×6 at the named frame (x along the link, e.g. from
        :func:`beam_compliance`), carried to the contact frame.
    tip : array_like, optional
        Fingertip compliance, 6×6 (or its 6 diagonal entries) in contact coordinates.
    """

    joints: Mapping[str, float] = field(default_factory=dict)
    links: Sequence[tuple[str, np.ndarray]] = ()
    tip: np.ndarray | Sequence[float] | None = None

    def __post_init__(self):
        """Validate the components once, when the model is built (not at each grasp)."""
        if not isinstance(self.joints, Mapping):
            raise InvalidGraspError(f"StructuralCompliance joints must map joint names to compliances, got "
                                    f"{type(self.joints).__name__}")
        joints = {}
        for name, c in self.joints.items():
            if not isinstance(name, str):
                raise InvalidGraspError(f"StructuralCompliance joints must be named by strings, got {name!r:.60}")
            joints[name] = check_number(c, f"joint compliance of {name!r}", nonnegative=True)
        if isinstance(self.links, (str, bytes, Mapping)) or not isinstance(self.links, (list, tuple)):
            raise InvalidGraspError(f"StructuralCompliance links must be a list of (frame name, 6x6 compliance) "
                                    f"pairs, got {self.links!r:.80}")
        links = []
        for item in self.links:
            if not isinstance(item, (tuple, list)) or len(item) != 2 or not isinstance(item[0], str):
                raise InvalidGraspError(f"StructuralCompliance links must be (frame name, 6x6 compliance) pairs, "
                                        f"got {item!r:.80}")
            check_bounded_array(item[1], f"link compliance at {item[0]!r}")
            links.append((item[0], check_positive_semidefinite(item[1], f"link compliance at {item[0]!r}", 6)))
        tip = None
        if self.tip is not None:
            tip = check_bounded_array(self.tip, "fingertip compliance")
            if tip.shape == (6,):
                if np.any(tip < 0):
                    raise InvalidGraspError(f"fingertip compliance entries must be non-negative, got {tip.tolist()}")
                tip = np.diag(tip)
            tip = check_positive_semidefinite(tip, "fingertip compliance (6 entries or 6x6)", 6)
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "links", tuple(links))
        object.__setattr__(self, "tip", tip)

    def matrix(self, hand, kin, X_OF: pin.SE3, J_local: np.ndarray, joint_names: Sequence[str]) -> np.ndarray:
        """C_s (6×6, contact coordinates) at the configuration of ``kin`` for a contact frame at X_OF.

        ``J_local`` is the contact's 6 × len(joint_names) Jacobian in contact coordinates."""
        C = np.zeros((6, 6))
        for joint, c in self.joints.items():
            if joint not in joint_names:
                raise InvalidGraspError(f"structural compliance names joint {joint!r}, which does not move this "
                                        f"contact (its joints: {', '.join(joint_names)})")
            col = J_local[:, list(joint_names).index(joint)]
            C += c * np.outer(col, col)
        for frame, C_l in self.links:
            fid = hand.frame_id(frame, what="structural compliance link frame")
            C += transform_compliance(C_l, X_OF.inverse() * kin.frame_placement(fid))
        if self.tip is not None:
            C += self.tip
        return 0.5 * (C + C.T)
