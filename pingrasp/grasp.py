"""Grasps: a hand at a configuration, an object pose, contacts and a joint stiffness.

A :class:`Grasp` resolves at construction everything that does not change with the joint stiffness: the
assembled configuration and its :class:`~pingrasp.kinematics.Kinematics` (first and second order, kept), the
contact frames P_i (on the object) and F_i (on the fingers, coinciding with P_i at the nominal
configuration), the transformations ^P_BJ_i (eq. 1.4), the selections H_i (eq. 3.6), the contact forces, the
structural compliances and the contact Jacobians J_θ,i with their derivatives (eq. 3.2, in F_i axes).

A grasp is **read-only**: its attributes are properties, its arrays are read-only, and another joint
stiffness gives another grasp (:meth:`Grasp.with_joint_stiffness`), so cached quantities can never go stale.
:meth:`Grasp.from_matrices` builds a thesis-style grasp from matrices; it is a :class:`Grasp` too (a
:class:`MatrixGrasp`, with no hand), so every function accepts both and rejects anything else the same way
(:func:`check_grasp`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin
import scipy.linalg

from .contacts import PLANAR_CONTACT_ROWS, Contact, component_names, selection_matrix
from .errors import InvalidGraspError
from .grasp_checks import check_grasp_physics
from .grasp_contacts import ContactSet, ContactState, contact_list, resolve_contacts
from .grasp_lean import as_se3, resolve_common
from .grasp_lean import configuration as _configuration, pose_parts as _pose_parts
from .grasp_matrices import ContactMatrices, cached_attribute, stacked_contact_matrices
from .hand import Hand
from .hand_tables import hand_tables, kinds_layout
from .io.arguments import check_bounded_array, is_bounded
from .kernel import kernel_certified, kernel_enabled
from .kinematics import Kinematics
from .matrix_stiffness import MatrixTerms, matrix_layout, matrix_terms_of, quick_matrix_terms
from .results import ReadOnlyState, freeze, locked_copy
from .spatial import PLANAR_TWIST_ROWS
from .validation import (check_array, check_positive_definite, check_positive_semidefinite, check_vector,
                         positive_definite_factor)

__all__ = ["Grasp", "MatrixGrasp", "ContactState", "as_se3", "check_grasp"]


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def check_grasp(grasp, caller: str, needs_hand: bool = False) -> "Grasp":
    """Return ``grasp`` if it is a :class:`Grasp` (with a hand if ``needs_hand``), else raise
    :class:`InvalidGraspError` saying what ``caller`` needs."""
    if not isinstance(grasp, Grasp):
        raise InvalidGraspError(f"{caller} needs a pingrasp.Grasp, got {type(grasp).__name__}")
    if needs_hand and grasp.hand is None:
        raise InvalidGraspError(f"{caller} needs a grasp on a hand (pingrasp.Grasp(hand, ...)); this one was built "
                                "from matrices (Grasp.from_matrices) and has no kinematics to move")
    return grasp


class Grasp(ReadOnlyState):
    """A grasp of an object by a hand. Read-only.

    Parameters
    ----------
    hand : Hand
    q : dict or array_like or None
        Joint values by name (omitted joints take the hand's default) or an array over
        ``hand.actuated_joint_names``; closed loops are assembled.
    object_pose : pin.SE3 or (4, 4) array_like or None
        Object frame B in world O. Planar hands need a rotation about z.
    contacts : sequence of Contact
    joint_stiffness : (m, m) array_like
        K_θ over ``grasp.joint_names`` (symmetric positive definite; any coupling).

    Notes
    -----
    Contacts stick and the object surface is locally flat at each P_i: no rolling of round fingertips and no
    surface curvature terms enter K_J (curvature changes K_J substantially; docs/exact-stiffness.md §12.4).

    Doubtful physics raises a :class:`~pingrasp.errors.GraspWarning` (:mod:`pingrasp.grasp_checks`): a force
    outside its friction cone, a pulling contact or a torsion beyond ``m_max`` (the stiffness is still that of a
    sticking contact, which such a grasp would not keep), contact forces that do not balance, a contact point far
    from its frame, a near-singular finger, joint values outside the URDF limits.

    Examples
    --------
    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> g = pg.Grasp(hand, {"left_theta1": np.radians(57.0), "left_theta2": 0.0}, None,
    ...              [pg.Contact(finger="left", kind="point", normal=[0, 1])], np.diag([1.43, 1.51]))
    >>> g.joint_names
    ('left_theta1', 'left_theta2')
    >>> g.joint_stiffness = np.eye(2)
    Traceback (most recent call last):
    ...
    AttributeError: a Grasp is read-only (cannot set 'joint_stiffness'); use grasp.with_joint_stiffness(K) or build a new Grasp
    """

    def __init__(self, hand: Hand, q, object_pose, contacts: Sequence[Contact], joint_stiffness):
        if not isinstance(hand, Hand):
            raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
        contacts = contact_list(contacts)
        s = self.__dict__
        s["hand"], s["planar"] = hand, bool(hand.planar)
        s["q"] = _readonly(_configuration(hand, q))   # a new array
        pose, R_B, p_B = _pose_parts(object_pose)
        s["_object_pose"] = pose                       # handed out as copies (pin.SE3 is mutable)
        if self.planar and abs(R_B[2, 2] - 1.0) > 1e-9:
            raise InvalidGraspError("the hand is planar (xy plane): object_pose must be a rotation about z")
        with hand.scratch_data() as data:   # the kinematics are used here, once; the grasp keeps their results
            kin = Kinematics(hand, self.q, second_order=True, data=data)
            cs = offsets = reaches = None
            if not self.planar:   # the common case in few numpy calls (pingrasp.grasp_lean), else the general path
                layout = hand_tables(hand).contact_layout(contacts, False)
                cs = resolve_common(layout, data.oMi, (pose, R_B, p_B), contacts)
            if cs is None:
                cs, layout, offsets, reaches = resolve_contacts(hand, kin, pose, contacts, self.planar)
            if layout.shared_joints:   # contacts on one link: each point once
                _check_distinct(cs)
            s["joint_names"] = layout.joint_names
            J, T, dJ = kin.local_jacobians_factored(cs.joint_ids, cs.joint_adjoints, layout.columns)
        s["_contact_set"], s["_layout"], s["_joint_hessians"] = cs, layout, T
        J.setflags(write=False)
        s["contact_jacobians"] = J
        if dJ is not None:
            dJ.setflags(write=False)
            s["contact_jacobian_derivatives"] = dJ
        s.update(self._stiffness_state(joint_stiffness))
        check_grasp_physics(self, cs, offsets, reaches, p_B, layout)

    def __setattr__(self, key, value):
        raise AttributeError(f"a Grasp is read-only (cannot set {key!r}); use grasp.with_joint_stiffness(K) or "
                             "build a new Grasp")

    def __delattr__(self, key):
        raise AttributeError("a Grasp is read-only")

    # ---- construction helpers ----------------------------------------------------------

    def _check_stiffness(self, K) -> tuple:
        """K_θ validated (a copy) and its lower Cholesky factor (None if the positive-definiteness test did not make
        it; :func:`pingrasp.validation.positive_definite_factor`)."""
        m = len(self.joint_names)
        K = check_array(K, "joint_stiffness")
        if K.shape != (m, m):
            raise InvalidGraspError(
                f"joint_stiffness must be {m}x{m} over grasp.joint_names {list(self.joint_names)}, got shape {K.shape}")
        return positive_definite_factor(K, "joint_stiffness", validated=True)

    def _stiffness_state(self, joint_stiffness) -> dict:
        """``joint_stiffness`` (K_θ validated, as a locked copy) and, when the validation factored it,
        ``_joint_factor`` (that array and its locked Cholesky factor, for :meth:`joint_factor`). With the compiled
        kernel on, a float64 array that its certificate passes is taken as it is (the kernel factors K_θ itself)."""
        m = len(self.joint_names)
        if kernel_enabled() and type(joint_stiffness) is np.ndarray and joint_stiffness.dtype.char == "d" \
                and joint_stiffness.shape == (m, m):
            K = locked_copy(joint_stiffness)
            if kernel_certified(K):   # False also for a Fortran-ordered copy: the path below decides
                return {"joint_stiffness": K}
        K, L = self._check_stiffness(joint_stiffness)
        K = locked_copy(K)
        return {"joint_stiffness": K} if L is None else {"joint_stiffness": K, "_joint_factor": (K, locked_copy(L))}

    def joint_factor(self, K_theta: np.ndarray) -> np.ndarray | None:
        """The lower Cholesky factor of ``K_theta`` (LAPACK potrf) if it is this grasp's own joint stiffness array and
        construction factored it (else None)."""
        pair = self.__dict__.get("_joint_factor")
        return pair[1] if pair is not None and pair[0] is K_theta else None

    @property
    def object_pose(self) -> pin.SE3:
        """The object frame B in the world, a new pin.SE3 each time (pin.SE3 is mutable; the grasp's own copy
        defines its contact frames)."""
        return pin.SE3(self._object_pose)

    # ---- derived quantities (cached: a grasp never changes) -----------------------------

    @cached_attribute
    def contacts(self) -> tuple:
        """The resolved contacts (:class:`ContactState`, read-only views of the grasp's stacked contact arrays)."""
        return self._contact_set.states()

    @property
    def stacked_contacts(self) -> ContactSet:
        """The contacts as stacked read-only arrays (:class:`~pingrasp.grasp_contacts.ContactSet`); built from
        ``contacts`` for subclasses that set only those."""
        cs = self.__dict__.get("_contact_set")
        if cs is None:
            cs = self.__dict__["_contact_set"] = ContactSet.from_states(self.contacts, self.planar)
        return cs

    @cached_attribute
    def contact_matrices(self) -> ContactMatrices:
        """H, D = H ^P_BJ, C̃, Γ(w_i), W_xx of the contacts (:mod:`pingrasp.grasp_matrices`)."""
        cs = self.stacked_contacts
        return stacked_contact_matrices(cs.rows, cs.signs, cs.bounds, cs.wrenches, cs.C, cs.J_B, self.planar,
                                        cs.layout)

    @property
    def contact_transforms(self) -> np.ndarray:
        """^P_BJ_i of every contact, (n_c, 6, 6) (eq. 1.4), read-only."""
        return self.stacked_contacts.J_B

    @cached_attribute
    def joint_compliance(self) -> np.ndarray:
        """C_θ = K_θ⁻¹ (eq. 3.15)."""
        return _frozen(np.linalg.inv(self.joint_stiffness))

    @property
    def joint_indices_v(self) -> np.ndarray:
        """Pinocchio tangent indices of ``joint_names``."""
        return np.array([self.hand.idx_v(n) for n in self.joint_names], dtype=int)

    @cached_attribute
    def transmitted_jacobian(self) -> np.ndarray:
        """B = H J_θ (n × m), the transmitted rows of the stacked contact Jacobians (eqs. 3.16–3.17), read-only."""
        J = self.contact_jacobians
        return _readonly(self.contact_matrices.transmitted(J.reshape(-1, J.shape[2])))

    @cached_attribute
    def contact_jacobian_derivatives(self) -> np.ndarray | None:
        """∂J_θ,i/∂θ of every contact frame (n_c, 6, m, m), ``[i, :, j, k] = ∂J_i[:, j]/∂θ_k`` in F_i axes (eq. 3.2;
        through the loop closures), read-only."""
        return _readonly(self._joint_hessians.derivatives(self._contact_set.joint_adjoints))

    @cached_attribute
    def geometric_terms(self) -> tuple | None:
        """(G, W_θx, [Bᵀ W_θx]): the joint-space geometric stiffness, the mixed term and the right-hand sides of
        the geometric solve (docs/exact-stiffness.md §0), read-only; None without ∂J_θ/∂θ."""
        const, T = self.contact_matrices, self.__dict__.get("_joint_hessians")
        if "contact_jacobian_derivatives" not in self.__dict__ and T is not None:
            # ⟨w_i, Ad_i T_i⟩ = ⟨Ad_iᵀ w_i, T_i⟩: contract the joints' Hessians without forming dJ
            w_dJ = T.contract(np.matmul(const.wrenches[:, None, :], self._contact_set.joint_adjoints)[:, 0])
        else:
            dJ = self.contact_jacobian_derivatives
            if dJ is None:
                return None
            w_dJ = const.contract(dJ)
        return const.geometric_terms(self.contact_jacobians, self.transmitted_jacobian, w_dJ)

    @cached_attribute
    def jacobian_condition(self) -> dict:
        """Condition number of B_i = H_i J_θ,i on each contact's own joints (large: near-singular finger; K_e
        grows like 1/σ_min² and its domain of validity shrinks)."""
        return dict(zip([c.label for c in self.stacked_contacts.contacts], self.contact_condition_numbers()))

    def contact_condition_numbers(self, indices=None) -> list:
        """cond(B_i) (:attr:`jacobian_condition`) of the contacts at these indices (None: all), as a list."""
        cs = self.stacked_contacts
        layout = self.__dict__.get("_layout")
        gathers = layout.condition_gathers if layout is not None else None
        return contact_conditions(self.contact_jacobians, cs, self.joint_names, gathers, indices, as_list=True)

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def joint_values(self) -> dict:
        """The assembled joint values (actuated and passive) by name."""
        v = self.hand.values_from_configuration(self.q)
        return {n: float(v[self.hand.idx_v(n)]) for n in self.hand.all_joint_names}

    @property
    def resultant(self) -> np.ndarray:
        """Net wrench of the contact forces on the object, in B coordinates (zero for internal preload).

        A wrench in P_i maps to B by the dual of the twist map ^P_BJ_i (eqs. 3.12–3.13)."""
        cs = self.stacked_contacts
        total = np.einsum("iab,ia->b", cs.J_B, cs.wrenches)
        return total[PLANAR_TWIST_ROWS] if self.planar else total

    def kinematics(self) -> Kinematics:
        """A :class:`~pingrasp.kinematics.Kinematics` of the hand at the grasp's configuration (built on request)."""
        return Kinematics(check_grasp(self, "kinematics", needs_hand=True).hand, self.q)

    def configuration_at(self, theta_offset) -> np.ndarray:
        """Full Pinocchio configuration of the hand at θ₀ + ``theta_offset`` (over ``joint_names``), the other joints
        as in the grasp, loops re-closed starting from the grasp's passive values."""
        hand = check_grasp(self, "configuration_at", needs_hand=True).hand
        values = hand.values_from_configuration(self.q)
        values[self.joint_indices_v] += check_vector(theta_offset, "theta_offset", self.n_joints)
        return hand.configuration(dict(zip(hand.actuated_joint_names, values[hand.actuated_v])), seed=self.q)

    def contact_jacobians_at(self, q, second_order: bool = True, rf=pin.LOCAL):
        """Jacobians (n_c, 6, m) and derivatives (n_c, 6, m, m) of this grasp's contact frames F_i (riding their links)
        at another configuration ``q`` (nq) of the hand, over ``joint_names`` (eq. 3.2)."""
        hand = check_grasp(self, "contact_jacobians_at", needs_hand=True).hand
        kin = Kinematics(hand, q, second_order=second_order)
        cols = np.array([hand.actuated_joint_names.index(n) for n in self.joint_names], dtype=int)
        return kin.contact_jacobians([(s.joint_id, s.placement) for s in self.contacts], cols, second_order, rf)

    def with_joint_stiffness(self, joint_stiffness) -> "Grasp":
        """The same grasp (contacts, configuration, kinematics: shared, they are read-only) with another K_θ."""
        new = object.__new__(type(self))
        keep = {k: v for k, v in self.__dict__.items()
                if k not in ("joint_stiffness", "joint_compliance", "_joint_factor")}
        new.__dict__.update(keep)
        new.__dict__.update(self._stiffness_state(joint_stiffness))
        return new

    def __repr__(self) -> str:
        kinds = ", ".join(f"{s.label}:{s.kind}" for s in self.contacts)
        name = self.hand.name if self.hand is not None else "matrices"
        return f"Grasp({name!r}, {len(self.contacts)} contacts [{kinds}], {self.n_joints} joints)"

    # ---- thesis-style grasps ------------------------------------------------------------

    @staticmethod
    def from_matrices(J_theta, J_B, kinds, joint_stiffness, structural_compliance=None, forces=None,
                      jacobian_derivatives=None) -> "MatrixGrasp":
        """A grasp given as raw matrices, as in the thesis's examples (eqs. 3.16–3.22).

        Parameters
        ----------
        J_theta : sequence of (6, m_i) arrays (planar: (3, m_i))
            Fingertip Jacobians in contact coordinates, one per contact (columns: that finger's joints; the
            fingers' joints are concatenated in order, eqs. 3.15/3.16).
        J_B : sequence of (6, 6) arrays (planar: (3, 3))
            ^P_BJ_i, object twist in B to contact twist in P_i (eq. 1.4).
        kinds : sequence of str
        joint_stiffness : (m, m) array, m = Σ m_i
        structural_compliance : sequence of (6, 6) arrays or None
        forces : sequence of transmitted force vectors, or None
        jacobian_derivatives : sequence of (6, m_i, m_i) arrays, optional
            ∂J_θ,i/∂θ in contact (LOCAL) axes. Without them K_J = 0 (K_e = K_b).
        """
        return MatrixGrasp(J_theta, J_B, kinds, joint_stiffness, structural_compliance, forces, jacobian_derivatives)


def _check_distinct(cs) -> None:
    seen = {}
    for c, jid, p in zip(cs.contacts, cs.joint_ids, np.round(cs.points, 9).tolist()):
        key = (jid, tuple(p))
        if key in seen:
            raise InvalidGraspError(f"contacts {seen[key]} and {c.label} are the same contact (same link and point); "
                                    "give each contact once")
        seen[key] = c.label


def contact_conditions(J: np.ndarray, cs, joint_names, gathers=None, indices=None, as_list: bool = False):
    """cond(B_i) of every contact (n_c,), or of those at ``indices``: B_i = H_i J_θ,i on the transmitted rows and the
    contact's own joints (its chain; row signs do not change it), from LAPACK's singular values (``inf`` for a
    rank-deficient B_i). ``gathers``: the flat indices of
    :attr:`pingrasp.hand_tables.ContactLayout.condition_gathers`, if known; ``as_list``: a list of floats instead of
    an array."""
    if gathers is not None and indices is not None:
        gathers = [gathers[i] for i in indices]
    elif gathers is None:
        position = {n: k for k, n in enumerate(joint_names)}
        b, local_rows, m = cs.layout.bounds_list, (cs.rows % 6).tolist(), J.shape[2]
        gathers = [((np.array(local_rows[b[i]:b[i + 1]])[:, None] * m + [position[n] for n in cs.chains[i]]
                     + i * 6 * m).ravel(), (b[i + 1] - b[i], len(cs.chains[i])))
                   for i in (range(len(cs)) if indices is None else indices)]
    Jf = J.ravel()
    out = []
    for idx, shape in gathers:
        if 0 in shape:
            out.append(np.inf)
            continue
        sv = _gesdd(Jf.take(idx).reshape(shape), compute_uv=0)[1].tolist()
        out.append(sv[0] / sv[-1] if sv[-1] > 0 else np.inf)
    return out if as_list else np.array(out)


_gesdd = scipy.linalg.lapack.dgesdd


class MatrixGrasp(Grasp):
    """A grasp given by matrices (:meth:`Grasp.from_matrices`): a :class:`Grasp` with no hand (``hand`` and ``q``
    are None), whose contact Jacobians and ^P_BJ_i are the given matrices.

    Plain float arrays without Jacobian derivatives take the quick path (:mod:`pingrasp.matrix_stiffness`): validated
    in bulk, the grasp keeps only what K_b needs (:attr:`matrix_terms`) and builds its contacts, contact Jacobians
    and contact matrices on first use. Anything else, and anything the quick tests cannot vouch for, goes through
    the general validators (the same errors, the same stored values)."""

    def __init__(self, J_theta, J_B, kinds, joint_stiffness, structural_compliance=None, forces=None,
                 jacobian_derivatives=None):
        terms = None
        if jacobian_derivatives is None:
            terms = quick_matrix_terms(J_theta, J_B, kinds, joint_stiffness, structural_compliance)
        if terms is not None and forces is not None and not (type(forces) in (list, tuple)
                                                             and len(forces) == len(terms.layout.kinds)):
            terms = None
        if terms is None:
            self._build(J_theta, J_B, kinds, joint_stiffness, structural_compliance, forces, jacobian_derivatives)
            return
        lay = terms.layout
        s = self.__dict__   # hand, q and contact_jacobian_derivatives: None (class attributes)
        s.update(planar=lay.planar, joint_names=_joint_names(terms.B.shape[1]), joint_stiffness=terms.K,
                 transmitted_jacobian=terms.B, matrix_terms=terms)
        if forces is not None:
            s["_forces"] = freeze(_matrix_forces(forces, lay.kinds, lay.planar))
        if structural_compliance is not None:
            s["_given_compliance"] = True

    hand = q = contact_jacobian_derivatives = None   # a quick-path grasp's; the general path sets its own
    _forces, _given_compliance = None, False

    def _build(self, J_theta, J_B, kinds, joint_stiffness, structural_compliance, forces, jacobian_derivatives):
        """The general construction: every argument through the validators of :mod:`pingrasp.validation`."""
        J_theta, J_B, kinds = _matrix_lists(J_theta, J_B, kinds, structural_compliance, forces, jacobian_derivatives)
        for kind in kinds:
            selection_matrix(kind)   # validates the kind
        J_theta = _matrices(J_theta, "J_theta", None)
        planar = J_theta[0].ndim == 2 and J_theta[0].shape[0] == 3
        d = 3 if planar else 6
        for i, Ji in enumerate(J_theta):
            if Ji.ndim != 2 or Ji.shape[0] != d:
                check_array(Ji, f"J_theta[{i}]", (d, None))
        J_B = _matrices(J_B, "J_B", (d, d))
        sizes = [Ji.shape[1] for Ji in J_theta]
        offsets = [0]
        for size in sizes:
            offsets.append(offsets[-1] + size)
        m = offsets[-1]
        if m == 0:
            raise InvalidGraspError("J_theta has no columns: a grasp needs at least one joint")
        nc = len(kinds)
        J = np.zeros((nc, 6, m))
        if planar:   # contact coordinates [l, n, ω] -> spatial P rows; object [x, y, θz] -> spatial B
            emb, embB = PLANAR_CONTACT_ROWS.T, np.eye(6)[:, PLANAR_TWIST_ROWS]
            A = emb @ np.asarray(J_B) @ embB.T
            for i, Ji in enumerate(J_theta):
                J[i, :, offsets[i]:offsets[i + 1]] = emb @ Ji
        else:
            emb, A = None, J_B if isinstance(J_B, np.ndarray) else np.array(J_B)
            for i, Ji in enumerate(J_theta):
                J[i, :, offsets[i]:offsets[i + 1]] = Ji
        names = _joint_names(m)
        dJ = None
        if jacobian_derivatives is not None:
            dJ = np.zeros((nc, 6, m, m))
            for i in range(nc):
                cols = slice(offsets[i], offsets[i + 1])
                dJi = check_bounded_array(jacobian_derivatives[i], f"jacobian_derivatives[{i}]",
                                          (d, sizes[i], sizes[i]))
                dJ[i][:, cols, cols] = dJi if emb is None else np.einsum("ab,bjk->ajk", emb, dJi)
        Cs = None
        if structural_compliance is not None:
            Cs = np.zeros((nc, 6, 6))
            for i, Ci in enumerate(structural_compliance):
                if Ci is not None:
                    Ci = check_positive_semidefinite(check_bounded_array(Ci, f"structural_compliance[{i}]"),
                                                     f"structural_compliance[{i}]", d)
                    Cs[i] = Ci if emb is None else emb @ Ci @ emb.T
        frames = _IDENTITY_FRAMES[:nc] if nc <= 8 else np.broadcast_to(np.eye(4), (nc, 3, 4, 4))
        cs = ContactSet(kinds_layout(kinds, planar), (-1,) * nc, A, None, _matrix_forces(forces, kinds, planar), Cs,
                        tuple(names[offsets[i]:offsets[i + 1]] for i in range(nc)), frames=frames,
                        points=np.zeros((nc, 3)))
        s = self.__dict__
        s.update(hand=None, planar=planar, q=None, joint_names=names, _contact_set=cs)
        J.flags.writeable = False
        if dJ is not None:
            dJ.flags.writeable = False
        s["contact_jacobians"], s["contact_jacobian_derivatives"] = J, dJ
        s["joint_stiffness"] = _frozen(check_positive_definite(joint_stiffness, "joint_stiffness", m))

    # ---- built on first use by quick-path grasps (the general path sets them at construction) ----

    @cached_attribute
    def matrix_terms(self) -> MatrixTerms:
        """B = H J_θ, D = H ^P_BJ and C̃ in the inputs' coordinates, with the index tables of the kinds: what K_b
        needs (:class:`~pingrasp.matrix_stiffness.MatrixTerms`)."""
        lay = matrix_layout(tuple(str(k) for k in self.stacked_contacts.kinds), self.planar)
        return matrix_terms_of(lay, self.transmitted_jacobian, self.contact_matrices.D, self.contact_matrices.C)

    @cached_attribute
    def contact_jacobians(self) -> np.ndarray:
        """J_θ,i of every contact over all joints (n_c, 6, m), in spatial contact coordinates, read-only."""
        J = self.matrix_terms.J
        return _readonly(PLANAR_CONTACT_ROWS.T @ J) if self.planar else J

    @cached_attribute
    def _contact_set(self) -> ContactSet:
        t = self.matrix_terms
        lay, nc = t.layout, len(t.layout.kinds)
        A, Cs = t.A, t.compliances
        if self.planar:   # contact coordinates [l, n, ω] -> spatial P rows; object [x, y, θz] -> spatial B
            emb = PLANAR_CONTACT_ROWS.T
            A = emb @ A @ _PLANAR_OBJECT
            Cs = None if Cs is None else emb @ Cs @ emb.T
        if Cs is None and self._given_compliance:
            Cs = np.zeros((nc, 6, 6))
        names, offsets = self.joint_names, np.cumsum((0,) + t.sizes).tolist()
        frames = _IDENTITY_FRAMES[:nc] if nc <= 8 else np.broadcast_to(np.eye(4), (nc, 3, 4, 4))
        return ContactSet(kinds_layout(lay.kinds, self.planar), (-1,) * nc, A, None, self._forces,
                          Cs, tuple(names[offsets[i]:offsets[i + 1]] for i in range(nc)),
                          frames=frames, points=np.zeros((nc, 3)))

    @property
    def stacked_contacts(self) -> ContactSet:
        return self._contact_set

    @property
    def object_pose(self) -> pin.SE3:
        """The identity (a matrix grasp's object frame is the one its ^P_BJ_i refer to), a new object each time."""
        return pin.SE3.Identity()

    @property
    def joint_indices_v(self) -> np.ndarray:
        return np.arange(self.n_joints)

    @property
    def joint_values(self) -> dict:
        raise InvalidGraspError("a grasp built from matrices has no joint values")


_IDENTITY_FRAMES = np.broadcast_to(np.eye(4), (8, 3, 4, 4))
_PLANAR_OBJECT = np.eye(6)[PLANAR_TWIST_ROWS]   # spatial B twist -> [x, y, θz]
_PLANAR_OBJECT.flags.writeable = False
_NAMES: dict = {}


def _joint_names(m: int) -> tuple:
    """("theta1", ..., "theta<m>"), kept per m."""
    names = _NAMES.get(m)
    if names is None:
        names = _NAMES[m] = tuple(f"theta{k + 1}" for k in range(m))
    return names


def _matrices(items, name: str, shape) -> list | np.ndarray:
    """Validated float matrices within ±MAX_MAGNITUDE: one stacked conversion and one bound test (it fails on NaN
    and inf too) when all are real arrays of one shape (a stack (n, ...)); otherwise each by
    :func:`check_bounded_array`, with its message (a list)."""
    if all(isinstance(x, np.ndarray) and x.dtype.kind in "fiu" for x in items):
        try:
            out = np.array(items, dtype=float)
        except ValueError:   # several shapes
            out = None
        if out is not None and out.ndim == 3 and (shape is None or out.shape[1:] == shape) \
                and is_bounded(out):
            return out
    return [check_bounded_array(x, f"{name}[{i}]", shape) for i, x in enumerate(items)]


def _matrix_forces(forces, kinds, planar: bool) -> np.ndarray | None:
    """The transmitted forces of a matrix grasp, concatenated (None: all zero)."""
    if forces is None or all(f is None for f in forces):
        return None
    out = []
    for i, (f, kind) in enumerate(zip(forces, kinds)):
        n_i = selection_matrix(kind, planar).shape[0]
        f = np.zeros(n_i) if f is None else check_bounded_array(f, f"forces[{i}]")
        if f.shape != (n_i,):
            raise InvalidGraspError(f"forces[{i}] ({kind}) must have {n_i} components "
                                    f"{component_names(kind, planar)}, got shape {f.shape}")
        out.append(f)
    return np.concatenate(out)


def _matrix_lists(J_theta, J_B, kinds, structural_compliance, forces, jacobian_derivatives):
    try:
        J_theta, J_B, kinds = list(J_theta), list(J_B), list(kinds)
    except TypeError:
        raise InvalidGraspError("J_theta, J_B and kinds must be sequences with one entry per contact") from None
    if not (len(J_theta) == len(J_B) == len(kinds)) or not J_theta:
        raise InvalidGraspError(f"J_theta, J_B and kinds need one entry per contact; got {len(J_theta)}, "
                                f"{len(J_B)}, {len(kinds)}")
    for name, seq in (("structural_compliance", structural_compliance), ("forces", forces),
                      ("jacobian_derivatives", jacobian_derivatives)):
        if seq is not None and (isinstance(seq, (str, dict)) or not hasattr(seq, "__len__") or len(seq) != len(kinds)):
            raise InvalidGraspError(f"{name} needs one entry per contact ({len(kinds)}), got {seq!r:.80}")
    return J_theta, J_B, kinds
