"""Actuation coupling: underactuated and synergy-driven hands, θ = θ₀ + S (z − z₀) (docs/actuation.md).

An :class:`Actuation` says how actuator (or synergy) coordinates z drive a hand's joints θ: the matrix
S = ∂θ/∂z, the actuator stiffness K_z, and a joint compliance C_0 in series (the joint servos or the fingers'
own compliance; SynGrasp's *soft synergies*, Gabiccini et al. 2011, Prattichizzo et al. 2013, Malvezzi et al.
2015). Minimising the actuation potential over z gives the joint compliance the grasp sees
(docs/actuation.md eq. 2.3)::

    C_θ = S C_z Sᵀ + C_0,        C_z = K_z⁻¹

exactly — the actuation potential is quadratic and does not depend on the object — so K_e (K_J included) of a
grasp driven this way is that of the same grasp with K_θ = C_θ⁻¹ (:meth:`Actuation.joint_stiffness`), and over
a grasp's joints C_θ is the corresponding block (joints off the contacts' chains are free).

Where C_θ is singular (rigid couplings: C_0 = 0 with fewer actuators than joints, like a tendon or a
transmission driving several joints) there is no finite K_θ: :class:`ActuatedGrasp` is then the grasp over
the actuator coordinates z and the joint-spring coordinates y (e = θ − S z = U y on the range of C_0), with
J_θ T, T = [S, U], and stiffness diag(K_z, (Uᵀ C_0 U)⁻¹) (docs/actuation.md §4). It is a
:class:`~pingrasp.grasp.Grasp`: :func:`~pingrasp.stiffness.grasp_stiffness` gives its exact K_e, and
:func:`synthesize_actuators` the actuator stiffness K_z for a desired K_e.
"""

from __future__ import annotations

import dataclasses
import warnings
from typing import Sequence

import numpy as np

from .errors import InvalidGraspError, URDFWarning
from .grasp import Grasp, check_grasp
from .results import Result
from .io.arguments import check_bounded_array, check_names, check_type
from .validation import check_array, check_positive_definite, check_positive_semidefinite

__all__ = ["Actuation", "ActuatedGrasp", "synthesize_actuators", "SPRING_PREFIX"]

#: Prefix of the joint-spring coordinates of an :class:`ActuatedGrasp` (``"spring:<joint>"``).
SPRING_PREFIX = "spring:"


def _stiffness_matrix(K, n: int, what: str, names: Sequence[str]) -> np.ndarray:
    """A number (k·I), a vector (diagonal), a dict name -> value (diagonal) or an n×n matrix."""
    if isinstance(K, dict):
        unknown = set(K) - set(names)
        if unknown:
            raise InvalidGraspError(f"{what}: unknown names {sorted(unknown)}; expected some of {list(names)}")
        missing = [n_ for n_ in names if n_ not in K]
        if missing:
            raise InvalidGraspError(f"{what}: no value for {missing}")
        K = [K[n_] for n_ in names]
    arr = check_bounded_array(K, what)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.ndim == 1:
        if arr.shape != (n,):
            raise InvalidGraspError(f"{what} must have {n} entries ({list(names)}), got {arr.shape[0]}")
        arr = np.diag(arr)
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class Actuation(Result):
    """How actuators drive a hand's joints: θ − θ₀ = S (z − z₀) + e, with springs K_z on z and C_0 on e.

    Attributes
    ----------
    joint_names : tuple of str
        The joints driven (actuated joints of the hand, or of a matrix grasp).
    actuator_names : tuple of str
    S : (n_j, n_z) array
        ∂θ/∂z.
    actuator_stiffness : (n_z, n_z) array
        K_z, symmetric positive definite (actuator units: N·m/rad of motor rotation, or N·m/(unit synergy)).
    joint_compliance : (n_j, n_j) array
        C_0, symmetric positive semi-definite (0: the joints follow the actuators rigidly).
    source : str
        ``"matrix"`` or ``"transmissions"``.

    Examples
    --------
    Two joints driven by one synergy (ratios 1 and 0.5, K_z = 4) in series with joint servos of compliance
    0.1: C_θ = S C_z Sᵀ + C_0.

    >>> a = Actuation(("j1", "j2"), ("s",), np.array([[1.0], [0.5]]), np.array([[4.0]]), 0.1 * np.eye(2))
    >>> a.compliance(("j1", "j2")).round(4).tolist()
    [[0.35, 0.125], [0.125, 0.1625]]
    """

    joint_names: tuple
    actuator_names: tuple
    S: np.ndarray
    actuator_stiffness: np.ndarray
    joint_compliance: np.ndarray
    source: str = "matrix"

    def __post_init__(self):
        for what in ("joint_names", "actuator_names"):
            object.__setattr__(self, what, check_names(getattr(self, what), f"Actuation {what}", allow_empty=True))
        nj, nz = len(self.joint_names), len(self.actuator_names)
        for what, names in (("joint_names", self.joint_names), ("actuator_names", self.actuator_names)):
            if len(set(names)) != len(names) or not all(isinstance(n, str) and n for n in names):
                raise InvalidGraspError(f"Actuation {what} must be distinct non-empty strings, got {list(names)}")
        if nz == 0 or nj == 0:
            raise InvalidGraspError("an Actuation needs at least one joint and one actuator")
        object.__setattr__(self, "S", check_bounded_array(self.S, "S (joints × actuators)", (nj, nz)))
        object.__setattr__(self, "actuator_stiffness",
                           check_positive_definite(self.actuator_stiffness, "actuator_stiffness K_z", nz))
        object.__setattr__(self, "joint_compliance",
                           check_positive_semidefinite(self.joint_compliance, "joint_compliance C_0", nj))
        super().__post_init__()

    # ---- construction ------------------------------------------------------------------

    @classmethod
    def synergies(cls, hand, S, actuator_stiffness, joint_compliance=None, joints: Sequence[str] | None = None,
                  actuators: Sequence[str] | None = None) -> "Actuation":
        """Synergies or an underactuation given as a matrix.

        Parameters
        ----------
        hand : Hand
        S : (n_j, n_z) array_like
            ∂θ/∂z over ``joints`` (default: all of ``hand.actuated_joint_names``).
        actuator_stiffness : number, (n_z,) or (n_z, n_z) array_like, or dict actuator -> value
            K_z.
        joint_compliance : number, (n_j,) or (n_j, n_j) array_like, optional
            C_0 (default 0: rigid coupling).
        actuators : sequence of str, optional
            Names of the z coordinates (default ``synergy1``, ``synergy2``, ...).
        """
        from .hand import Hand

        check_type(hand, "hand", Hand, "a pingrasp.Hand")
        joints = tuple(hand.actuated_joint_names if joints is None else check_names(joints, "joints"))
        unknown = [j for j in joints if j not in hand.actuated_joint_names]
        if unknown:
            raise InvalidGraspError(f"Actuation joints must be actuated joints of hand {hand.name!r}; not: {unknown}")
        S = check_bounded_array(S, "S (joints × actuators)")
        if S.ndim != 2 or S.shape[0] != len(joints):
            raise InvalidGraspError(f"S must be {len(joints)} × n_z (rows: {list(joints)[:6]}...), got shape "
                                    f"{S.shape}")
        actuators = check_names(actuators, "actuators") if actuators is not None else tuple(f"synergy{k + 1}" for k in range(S.shape[1]))
        K_z = _stiffness_matrix(actuator_stiffness, len(actuators), "actuator_stiffness", actuators)
        C_0 = _stiffness_matrix(0.0 if joint_compliance is None else joint_compliance, len(joints),
                                "joint_compliance", joints)
        return cls(joints, actuators, S, K_z, C_0, "matrix")

    @classmethod
    def from_transmissions(cls, hand, actuator_stiffness, joint_compliance=None) -> "Actuation":
        """The actuation the hand's URDF ``<transmission>`` elements declare (:mod:`pingrasp.hand.transmissions`).

        Every actuated joint of the hand is driven: by the actuators of its transmissions, or, without one, by
        an actuator of its own named after it (ratio 1). Transmissions of types pingrasp does not read leave
        their joints that way, with a :class:`~pingrasp.errors.URDFWarning`. Mimic followers are not in S
        (the hand's mimic coupling moves them).

        Parameters
        ----------
        hand : Hand
            Loaded from a URDF file (``hand.urdf_path``).
        actuator_stiffness, joint_compliance
            As for :meth:`synergies`, over the actuators in the order of ``actuator_names``.
        """
        from .hand.urdf import read_urdf

        if hand.urdf_path is None:
            raise InvalidGraspError(f"hand {hand.name!r} has no URDF file to read transmissions from")
        transmissions = read_urdf(hand.urdf_path).transmissions
        joints = tuple(hand.actuated_joint_names)
        ratios: dict = {}
        for t in transmissions:
            r = t.ratios()
            if r is None:
                if any(j in joints for j in t.joints):
                    warnings.warn(f"{hand.urdf_path.name}: transmission {t.name!r} of type {t.type or '(none)'!r} is "
                                  "not used (pingrasp reads SimpleTransmission, DifferentialTransmission, "
                                  "FourBarLinkageTransmission and Hey5Reducer); its joints keep actuators of "
                                  "their own", URDFWarning, stacklevel=2)
                continue
            for (j, a), v in r.items():
                if j in joints:
                    ratios[(j, a)] = ratios.get((j, a), 0.0) + v
        driven = {j for j, _ in ratios}
        actuators = list(dict.fromkeys(a for _, a in ratios)) + [j for j in joints if j not in driven]
        if len(set(actuators)) != len(actuators):
            raise InvalidGraspError(f"{hand.urdf_path.name}: an actuator has the name of a joint without a "
                                    "transmission; rename it")
        S = np.zeros((len(joints), len(actuators)))
        for (j, a), v in ratios.items():
            S[joints.index(j), actuators.index(a)] = v
        for j in joints:
            if j not in driven:
                S[joints.index(j), actuators.index(j)] = 1.0
        K_z = _stiffness_matrix(actuator_stiffness, len(actuators), "actuator_stiffness", actuators)
        C_0 = _stiffness_matrix(0.0 if joint_compliance is None else joint_compliance, len(joints),
                                "joint_compliance", joints)
        return cls(joints, tuple(actuators), S, K_z, C_0, "transmissions")

    # ---- joint space ---------------------------------------------------------------------

    def rows(self, joint_names: Sequence[str]) -> np.ndarray:
        """Indices into ``joint_names`` of the given joints (every one must be driven)."""
        missing = [j for j in joint_names if j not in self.joint_names]
        if missing:
            raise InvalidGraspError(f"the actuation does not drive joints {missing}; give S rows for every joint of "
                                    "the grasp")
        return np.array([self.joint_names.index(j) for j in joint_names], dtype=int)

    def compliance(self, joint_names: Sequence[str]) -> np.ndarray:
        """C_θ = S C_z Sᵀ + C_0 over ``joint_names`` (docs/actuation.md eq. 2.3)."""
        r = self.rows(joint_names)
        S = self.S[r]
        C = S @ np.linalg.solve(self.actuator_stiffness, S.T) + self.joint_compliance[np.ix_(r, r)]
        return 0.5 * (C + C.T)

    def joint_stiffness(self, joint_names: Sequence[str]) -> np.ndarray:
        """K_θ = C_θ⁻¹ over ``joint_names``, the joint stiffness the actuation gives a grasp with these joints.

        Raises :class:`InvalidGraspError` where C_θ is singular (rigid coupling): use :class:`ActuatedGrasp`."""
        C = self.compliance(joint_names)
        ev = np.linalg.eigvalsh(C)
        if ev[0] <= 1e-12 * max(ev[-1], 1e-300):
            raise InvalidGraspError(
                f"the actuation couples joints {list(joint_names)[:6]}... rigidly (C_theta = S C_z S^T + C_0 is "
                f"singular: {int(np.sum(ev <= 1e-12 * max(ev[-1], 1e-300)))} rigid directions); there is no finite "
                "joint stiffness: use pingrasp.ActuatedGrasp(grasp, actuation)")
        K = np.linalg.inv(C)
        return 0.5 * (K + K.T)


def _spring_coordinates(C0: np.ndarray, joint_names: Sequence[str]):
    """(U, K_y, names) of the compliant joint directions e = U y (range of C_0), K_y = (Uᵀ C_0 U)⁻¹."""
    scale = max(np.abs(C0).max(), 0.0)
    if scale == 0.0:
        return np.zeros((len(joint_names), 0)), np.zeros((0, 0)), ()
    if np.count_nonzero(C0 - np.diag(np.diag(C0))) == 0:      # diagonal: one spring per compliant joint
        idx = [k for k in range(len(joint_names)) if C0[k, k] > 1e-12 * scale]
        U = np.eye(len(joint_names))[:, idx]
        return U, np.diag(1.0 / C0.diagonal()[idx]), tuple(f"{SPRING_PREFIX}{joint_names[k]}" for k in idx)
    ev, V = np.linalg.eigh(C0)
    keep = ev > 1e-12 * ev.max()
    U = V[:, keep]
    return U, np.diag(1.0 / ev[keep]), tuple(f"{SPRING_PREFIX}{k + 1}" for k in range(int(keep.sum())))


class ActuatedGrasp(Grasp):
    """A grasp over actuator coordinates: the same contacts, configuration and forces as ``grasp``, its joints
    replaced by the actuators z and the joint springs y of ``actuation`` (θ − θ₀ = S z + U y).

    ``joint_names`` are ``actuation.actuator_names`` followed by ``spring:<joint>`` coordinates (one per
    compliant joint for a diagonal C_0, ``spring:1``, ... along the eigenvectors otherwise); ``joint_stiffness``
    is diag(K_z, K_y). Every function taking a Grasp takes it — :func:`~pingrasp.stiffness.grasp_stiffness`
    gives the exact K_e of the actuated hand, also for rigid couplings, and
    :func:`~pingrasp.variation.stiffness_variation` its change for an actuator move — except those that need
    joint indices (nominal configurations, the oracle), which take ``base``.

    Examples
    --------
    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("jpl")
    >>> q = {n: 0.4 * (k % 3 != 0) for k, n in enumerate(hand.actuated_joint_names)}      # bent fingers
    >>> g = pg.fingertip_grasp(hand, q, kind="point", mu=0.7, grip=2.0)
    >>> S = np.kron(np.eye(3), np.array([[1.0], [0.6], [0.3]]))        # one synergy per finger
    >>> act = Actuation.synergies(hand, S, [2.0, 2.0, 3.0], joint_compliance=0.2)
    >>> ag = ActuatedGrasp(g, act)
    >>> ag.joint_names[:4]
    ('synergy1', 'synergy2', 'synergy3', 'spring:f1_j1')
    >>> K_eq = g.with_joint_stiffness(act.joint_stiffness(g.joint_names))    # C_θ = S C_z Sᵀ + C_0
    >>> bool(np.allclose(pg.grasp_stiffness(ag).K_e, pg.grasp_stiffness(K_eq).K_e, rtol=1e-9))
    True
    """

    def __init__(self, grasp: Grasp, actuation: Actuation):
        check_grasp(grasp, "ActuatedGrasp")
        if isinstance(grasp, ActuatedGrasp):
            raise InvalidGraspError("the grasp is already an ActuatedGrasp; pass its .base")
        if not isinstance(actuation, Actuation):
            raise InvalidGraspError(f"actuation must be a pingrasp.Actuation, got {type(actuation).__name__}")
        names = tuple(grasp.joint_names)
        rows = actuation.rows(names)
        S_g = actuation.S[rows]
        U, K_y, spring_names = _spring_coordinates(actuation.joint_compliance[np.ix_(rows, rows)], names)
        T = np.hstack([S_g, U])
        coords = tuple(actuation.actuator_names) + spring_names
        J = np.einsum("iaj,jb->iab", grasp.contact_jacobians, T)
        dJ = grasp.contact_jacobian_derivatives
        if dJ is not None:
            dJ = np.einsum("iajk,jb,kc->iabc", dJ, T, T, optimize=True)
        states = []
        for st in grasp.contacts:
            cols = [names.index(j) for j in st.joint_names]
            moves = np.abs(T[cols]).max(axis=0) > 0 if cols else np.zeros(len(coords), bool)
            states.append(dataclasses.replace(st, joint_names=tuple(c for c, m in zip(coords, moves) if m)))
        K = np.zeros((len(coords),) * 2)
        nz = len(actuation.actuator_names)
        K[:nz, :nz] = actuation.actuator_stiffness
        K[nz:, nz:] = K_y
        s = self.__dict__
        s.update(hand=grasp.hand, planar=grasp.planar, q=grasp.q, _object_pose=grasp.object_pose,
                 kinematics=grasp.kinematics, joint_names=coords, contacts=tuple(states),
                 contact_jacobians=_frozen(J), contact_jacobian_derivatives=None if dJ is None else _frozen(dJ),
                 joint_stiffness=_frozen(K), base=grasp, actuation=actuation, coordinate_map=_frozen(T))

    @property
    def actuator_stiffness(self) -> np.ndarray:
        """K_z, the actuator block of ``joint_stiffness``."""
        n = len(self.actuation.actuator_names)
        return self.joint_stiffness[:n, :n]

    def with_actuator_stiffness(self, K_z) -> "ActuatedGrasp":
        """The same grasp with another actuator stiffness K_z (the joint springs kept)."""
        n = len(self.actuation.actuator_names)
        K = np.array(self.joint_stiffness)
        K[:n, :n] = _stiffness_matrix(K_z, n, "actuator_stiffness", self.actuation.actuator_names)
        return self.with_joint_stiffness(K)

    def equivalent_joint_compliance(self) -> np.ndarray:
        """C_θ = T K⁻¹ Tᵀ over ``base.joint_names`` (= S C_z Sᵀ + C_0 for the grasp's current K)."""
        T = self.coordinate_map
        C = T @ np.linalg.solve(self.joint_stiffness, T.T)
        return 0.5 * (C + C.T)

    @property
    def joint_indices_v(self) -> np.ndarray:
        raise InvalidGraspError("an ActuatedGrasp's coordinates are actuators and joint springs, not joints (no "
                                "tangent indices); use grasp.base")

    def configuration_at(self, theta_offset) -> np.ndarray:
        """The hand's configuration with the coordinates (actuators, springs) moved by ``theta_offset``: the
        joints of ``base`` moved by T · offset (loops re-closed)."""
        off = check_array(theta_offset, f"offset over {list(self.joint_names)[:4]}...", (self.n_joints,))
        return self.base.configuration_at(self.coordinate_map @ off)

    def contact_jacobians_at(self, q, second_order: bool = True, rf=None):
        """Contact Jacobians (n_c, 6, k) over the coordinates at another configuration q: ``base``'s times T (and
        their derivatives, (n_c, 6, k, k))."""
        import pinocchio as pin

        J, dJ = self.base.contact_jacobians_at(q, second_order, pin.LOCAL if rf is None else rf)
        T = self.coordinate_map
        J = np.einsum("iaj,jb->iab", J, T)
        if dJ is not None:
            dJ = np.einsum("iajk,jb,kc->iabc", dJ, T, T, optimize=True)
        return J, dJ

    def __repr__(self) -> str:
        return (f"ActuatedGrasp({self.base!r}, {len(self.actuation.actuator_names)} actuators, "
                f"{len(self.joint_names) - len(self.actuation.actuator_names)} joint springs)")


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def synthesize_actuators(grasp: ActuatedGrasp, K_desired, coupling: str = "full", bounds=None, **kwargs):
    """Actuator stiffness K_z for a desired K_e: :func:`~pingrasp.synthesis.synthesize` over the actuator block
    of an :class:`ActuatedGrasp`, its joint springs held (thesis §3.5 with the actuators as the servos).

    Parameters
    ----------
    grasp : ActuatedGrasp
        Its joint springs must be one per joint (a diagonal C_0, or none).
    K_desired : (6, 6) array_like (planar (3, 3))
    coupling : {"none", "full"} or (n_z, n_z) bool array
        Pattern of K_z (diagonal, full, explicit).
    bounds : (lo, hi), optional
        Bounds on diag(K_z).
    **kwargs
        Passed to :func:`~pingrasp.synthesis.synthesize` (``r_c``, ``weights``, ``regularization``,
        ``pd_margin``, ...).

    Returns
    -------
    SynthesisResult
        Over ``grasp.joint_names``: ``K_theta[:n_z, :n_z]`` is K_z, the spring block the one held.
    """
    from .synthesis import synthesize

    if not isinstance(grasp, ActuatedGrasp):
        raise InvalidGraspError(f"synthesize_actuators needs a pingrasp.ActuatedGrasp, got {type(grasp).__name__}")
    nz, m = len(grasp.actuation.actuator_names), len(grasp.joint_names)
    if any(not n.startswith(SPRING_PREFIX) or n[len(SPRING_PREFIX):].isdigit() for n in grasp.joint_names[nz:]):
        raise InvalidGraspError("synthesize_actuators holds the joint springs through bounds, which needs one "
                                "spring per joint (a diagonal joint_compliance)")
    if isinstance(coupling, str):
        if coupling not in ("none", "full"):
            raise InvalidGraspError(f"actuator coupling must be 'none', 'full' or an {nz}x{nz} mask, got {coupling!r}")
        block = np.eye(nz, dtype=bool) if coupling == "none" else np.ones((nz, nz), dtype=bool)
    else:
        block = np.asarray(coupling, dtype=bool)
        if block.shape != (nz, nz):
            raise InvalidGraspError(f"an actuator coupling mask must be {nz}x{nz}, got shape {block.shape}")
    mask = np.eye(m, dtype=bool)
    mask[:nz, :nz] = block
    lo, hi = np.zeros(m), np.full(m, np.inf)
    if bounds is not None:
        lo[:nz], hi[:nz] = bounds
    springs = np.diag(grasp.joint_stiffness)[nz:]
    lo[nz:], hi[nz:] = springs, springs
    return synthesize(grasp, K_desired, coupling=mask, bounds=(lo, hi), **kwargs)
