"""A URDF finger driven by joint servo references sliding on a plane or a sphere (thesis ch. 5, App. C.2):
``pg.slide_finger``.

The fingertip point x(θ) (a frame on the finger; by default its fingertip frame origin) touches the object's
surface; the finger's joints θ are servoed to references θ_r(τ) (straight segments between samples). Two
controllers (App. C.2):

* ``control="joint"`` — **joint-space stiffness**: τ = K_θ (θ_r − θ). The force on the object follows from the
  finger's equilibrium J(θ)ᵀ f = K_θ (θ_r − θ) at the *actual* configuration, so the fingertip stiffness
  K_p = (J C_θ Jᵀ)⁻¹ (= J⁻ᵀ K_θ J⁻¹ for three joints, eq. 3.21) changes as the fingertip moves. The rates
  (eq. (1) of ``surface_flow``) come from differentiating the equilibrium:
  [[K_θ + G, Jᵀ], [J, 0]] [θ̇; ḟ] = [K_θ θ̇_r; ẋ], G = Σ_a f_a ∂²x_a/∂θ∂θ (Pinocchio's kinematic Hessians),
  so the stiffness seen by the sliding contact is K_x = J⁻ᵀ(K_θ + G)J⁻¹: the first-order K_p plus the
  load-dependent term of a preloaded finger (the K_J of ch. 3). Dropping G, fixing the normal force and the
  normal, gives eq. 5.21 with Ξ(τ) = K_p(θ(τ))/(μ f_n dτ/ds). With more than three joints the finger's
  self-motion under load is part of the state (it moves while the contact sticks).
* ``control="cartesian"`` — **Cartesian stiffness** (Salisbury): τ = Jᵀ K_c (x_e − x(θ)) with a constant world
  stiffness K_c, so f = K_c (x_e − x). The frame x_e runs straight between the fingertip positions of the joint
  references, x_e,i = x(θ_r,i) (the controller interpolates in Cartesian space). Default K_c: the joint-space
  K_p at the middle reference sample (App. C.2 matches the two cases mid-way). Joints follow by θ̇ = J⁺ẋ.

The contact is a point contact with Coulomb friction (μ_s, μ_k); the normal force is whatever the servo's push
into the surface gives (``preload`` shifts the references so that the finger presses with that force at the
start). The fingertip is a point: no rolling of a round fingertip (SPEC §2). The simulation is
:class:`pingrasp.sliding.surface_flow.FlowRun`: sticking onsets located by Brent's method inside their
segment, sliding integrated (LSODA) with the stick, separation and instability events, the state projected
back onto the surface after each stretch, an error estimate from a second, looser integration. Straight runs of
reference samples (joint references under joint control, the frames under Cartesian control) are one segment of
the simulation, the samples inside them filled from the stretches' dense output and restored in bulk
(:mod:`pingrasp.sliding.finger_paths`): a path cut into 10⁵ samples costs what its vertices cost (redundant
fingers, which move while sticking, are still simulated sample by sample). The tests check
it against an independent integrator of the full nonlinear system (forward kinematics only, finite-difference
derivatives) and against :func:`pingrasp.slide` where the two models coincide.

Examples
--------
The JPL hand's first finger pressed (1 N) against a plane and dragged by its first joint:

>>> import numpy as np, pingrasp as pg
>>> hand = pg.Hand.load("jpl")
>>> th0 = np.array([0.0, 0.2, 0.9])                              # bent (straight is singular)
>>> refs = th0 + np.outer(np.linspace(0, 1, 5), [0.12, 0.0, 0.0])
>>> tip = pg.sliding.finger.FingerKinematics(hand, "f1")(th0)[0]
>>> plane = pg.sliding.Plane([0, 0, tip[2]], [0, 0, -1])         # the plane through the tip, object above
>>> tr = pg.slide_finger(hand, "f1", refs, plane, 0.5, joint_stiffness=[10, 5.65, 3.66], preload=1.0)
>>> tr.status, tr.sliding.tolist(), [e.kind for e in tr.events]
('ok', [False, True, True, True, True], ['slip'])
>>> bool(np.abs(tr.x[:, 2] - tip[2]).max() < 1e-12), round(float(tr.f_n[0]), 6)
(True, 1.0)
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import GraspWarning, InvalidGraspError, SingularConfigurationError
from ..hand import Hand
from ..kinematics import Kinematics
from ..results import Result, freeze
from ..io.arguments import check_count, check_joint_stiffness, check_number
from ..validation import check_array, check_positive_definite, check_vector
from .inputs import positive
from .single import SlideEvent
from .finger_paths import (DenseFlowRun, FingerBatch, batch_gap_normal, fill_samples, inv3, joint_loads,
                           merged_vertices, sample_position, slip_rates)
from .surface_flow import Geometry, outside_friction_note
from .surfaces import Circle

__all__ = ["slide_finger", "FingerSlide", "FingerKinematics", "finger_inverse_kinematics"]

#: Default budget of :func:`slide_finger`: evaluations of the finger's kinematics, Hessians and stiffness by the
#: simulation (about 0.3 ms each: some 15 s), the slide_on_surface default being for a much cheaper law. Straight
#: runs of samples count as one segment (``finger_paths``); the per-sample report after the run is vectorised and
#: not counted.
FINGER_EVALUATIONS = 50_000

#: Merge straight runs of reference samples into one segment of the simulation (``finger_paths``). False: every
#: sample is a segment (the slower path it replaces, kept as the reference the tests compare with).
MERGE_STRAIGHT_RUNS = True


@dataclass(frozen=True, eq=False)
class FingerSlide(Result):
    """Result of :func:`slide_finger`, sampled at the reference samples (the state arriving at each sample).

    Attributes
    ----------
    theta : (N, m) joint path, columns ``joint_names``.
    x : (N, 3) contact point (world); frame : (N, 3) the undeflected fingertip position x(θ_r) (joint control)
        or the Cartesian frame x_e (Cartesian control).
    force : (N, 3) force by the finger on the object (world); f_n : (N,) its normal component; friction : (N,)
        its tangential magnitude; normal : (N, 3) the surface normal at x (into the object).
    torque : (N, m) joint torques of the servo (K_θ(θ_r − θ), or Jᵀ K_c (x_e − x)).
    K_p : (N, 3, 3) fingertip stiffness (world axes) at each sample's configuration: (J C_θ Jᵀ)⁻¹ under joint
        control (eq. 3.21), the constant K_c under Cartesian control.
    sliding : (N,) bool; twist : (N, 3) slip velocity dx/dτ; alpha : (N,) |f_t| / (μ_s f_n).
    error : (N,) error estimate of x; events : list of SlideEvent (index, kind, r = x, r_e = frame at the event);
    event_tau, event_force : (n_events,), (n_events, 3).
    joint_references : (N, m) the references used (after the ``preload`` shift); joint_names : tuple;
    control, surface, mu, mu_k, status ("ok", "separated", "unstable", "failed"), message.
    """

    theta: np.ndarray
    x: np.ndarray
    frame: np.ndarray
    force: np.ndarray
    f_n: np.ndarray
    friction: np.ndarray
    normal: np.ndarray
    torque: np.ndarray
    K_p: np.ndarray
    sliding: np.ndarray
    twist: np.ndarray
    alpha: np.ndarray
    error: np.ndarray
    events: list
    event_tau: np.ndarray
    event_force: np.ndarray
    joint_references: np.ndarray
    joint_names: tuple
    control: str
    surface: str
    mu: float
    mu_k: float
    status: str
    message: str


class FingerKinematics:
    """x(θ), J(θ) = ∂x/∂θ (3 × m, world axes) and ∂J/∂θ of a point on a finger, over the actuated joints of its
    chain (the other joints at the hand's defaults; loops closed). The last evaluation is memoised."""

    def __init__(self, hand: Hand, finger: str, frame: str | None = None):
        if not isinstance(hand, Hand):
            raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
        if hand.planar:
            raise InvalidGraspError(f"hand {hand.name!r} is planar: slide_finger models a spatial fingertip on a "
                                    "plane or a sphere")
        fid = hand.finger_frame_id(finger) if frame is None else hand.frame_id(frame, "frame")
        f = hand.model.frames[fid]
        self.hand, self.joint_id, self.placement = hand, f.parentJoint, f.placement
        self.joint_names = tuple(hand.chain_joints(f.parentJoint))
        if len(self.joint_names) < 3:
            raise InvalidGraspError(f"the point of finger {finger!r} moves with {len(self.joint_names)} joints; a "
                                    "point contact that sticks needs at least 3 (x, y, z)")
        self.cols = np.array([hand.actuated_joint_names.index(n) for n in self.joint_names], dtype=int)
        self.base = hand.values_from_configuration(hand.configuration(None))[hand.actuated_v]
        self.m = len(self.cols)
        self.memo = {}

    def configuration(self, theta):
        a = self.base.copy()
        a[self.cols] = theta
        return self.hand.configuration(a)

    def __call__(self, theta, second_order: bool = False):
        key = (np.asarray(theta, dtype=float).tobytes(), second_order)
        hit = self.memo.get(key) or (None if second_order else self.memo.get((key[0], True)))
        if hit is not None:
            return hit
        with self.hand.scratch_data() as data:
            kin = Kinematics(self.hand, self.configuration(theta), second_order=second_order, data=data)
            x = kin.placement(self.joint_id, self.placement).translation.copy()
            J = kin.frame_jacobian(self.joint_id, self.placement, pin.LOCAL_WORLD_ALIGNED)[:3, self.cols]
            dJ = None
            if second_order:
                dJ = kin.frame_jacobian_derivative(self.joint_id, self.placement,
                                                   pin.LOCAL_WORLD_ALIGNED)[:3][:, self.cols][:, :, self.cols]
        JJ = J @ J.T          # rank < 3 when det(J Jᵀ) vanishes against its diagonal (Hadamard's bound)
        if np.linalg.det(JJ) <= 1e-18 * max(float(np.prod(np.diag(JJ))), 1e-300):
            raise SingularConfigurationError(f"the finger is at a singular configuration {np.round(theta, 6).tolist()}"
                                             " (its Jacobian has rank < 3): the fingertip cannot be held on the surface")
        out = (x, J, dJ)
        self.memo = {key: out} if len(self.memo) > 8 else {**self.memo, key: out}
        return out


def finger_inverse_kinematics(kin: FingerKinematics, target, theta0, tol: float = 1e-13, max_iter: int = 50):
    """θ with x(θ) = target, by Newton steps of least joint change from θ0 (redundant fingers keep the rest)."""
    th = np.array(theta0, dtype=float)
    for _ in range(max_iter):
        x, J, _ = kin(th)
        r = np.asarray(target, dtype=float) - x
        if np.linalg.norm(r) <= tol:
            return th
        th = th + np.linalg.lstsq(J, r, rcond=None)[0]
    raise InvalidGraspError(f"the fingertip cannot reach {np.round(target, 6).tolist()} from the given references "
                            "(inverse kinematics did not converge)")


class _FingerLaw:
    """Common parts: the state is θ; projection onto the surface by least-change joint steps."""

    def __init__(self, kin: FingerKinematics, geometry: Geometry):
        self.kin, self.geo = kin, geometry
        self.state_scale = 1.0

    def project(self, theta):
        th = np.array(theta, dtype=float)
        for _ in range(4):
            x, J, _ = self.kin(th)
            gap = self.geo.gap(x)
            if abs(gap) <= 1e-15:
                break
            th = th + np.linalg.lstsq(J, gap * self.geo.normal(x), rcond=None)[0]
        return th


    def hold(self, theta, x_target):
        """Back onto the held contact point (integration drift while sticking with self-motion)."""
        th = np.array(theta, dtype=float)
        for _ in range(3):
            x, J, _ = self.kin(th)
            r = x_target - x
            if np.abs(r).max() <= 1e-16:
                break
            th = th + np.linalg.lstsq(J, r, rcond=None)[0]
        return th


class JointLaw(_FingerLaw):
    """Joint-space stiffness control: J(θ)ᵀ f = K_θ (θ_r − θ) (module docstring)."""

    def __init__(self, kin, geometry, K_theta, refs):
        super().__init__(kin, geometry)
        self.K, self.ref, self.dref = K_theta, refs, np.diff(refs, axis=0)
        self.fixed_when_stuck = self.affine = kin.m == 3

    def at(self, th, seg, u, rates):
        d = self.dref[seg] if len(self.dref) else np.zeros(self.kin.m)
        tau = self.K @ (self.ref[seg] + u * d - th)
        x, J, dJ = self.kin(th, second_order=rates)
        f = np.linalg.solve(J @ J.T, J @ tau)                  # J^T f = tau (exact for three joints)
        if not rates:
            return x, f, None, None, None, None
        m = self.kin.m
        G = np.einsum("a,ajk->jk", f, dJ)
        kkt = np.zeros((m + 3, m + 3))
        kkt[:m, :m] = self.K + 0.5 * (G + G.T)
        kkt[:m, m:], kkt[m:, :m] = J.T, J
        Z = np.linalg.inv(kkt)
        P, Q, R = Z[:m, :m], Z[:m, m:], Z[m:, m:]
        Kd = self.K @ d
        return x, f, Q.T @ Kd, -R, P @ Kd, Q

    def torque(self, th, seg, u):
        d = self.dref[seg] if len(self.dref) else 0.0
        return self.K @ (self.ref[seg] + u * d - th)

    def merged(self, kept):
        """The law on the kept samples only (``finger_paths.merged_vertices``)."""
        return JointLaw(self.kin, self.geo, self.K, self.ref[kept])


class CartesianLaw(_FingerLaw):
    """Cartesian stiffness control: f = K_c (x_e − x(θ)), x_e straight between the samples' fingertip points."""

    def __init__(self, kin, geometry, K_c, frames):
        super().__init__(kin, geometry)
        self.K, self.ref, self.dref = K_c, frames, np.diff(frames, axis=0)
        self.fixed_when_stuck = self.affine = True

    def at(self, th, seg, u, rates):
        d = self.dref[seg] if len(self.dref) else np.zeros(3)
        x, J, _ = self.kin(th)
        f = self.K @ (self.ref[seg] + u * d - x)
        if not rates:
            return x, f, None, None, None, None
        Y = np.linalg.inv(J) if self.kin.m == 3 else J.T @ np.linalg.inv(J @ J.T)     # θ̇ = J⁺ ẋ
        return x, f, self.K @ d, self.K, np.zeros(self.kin.m), Y

    def torque(self, th, seg, u):
        x, J, _ = self.kin(th)
        return J.T @ self.at(th, seg, u, False)[1]

    def merged(self, kept):
        return CartesianLaw(self.kin, self.geo, self.K, self.ref[kept])


def _settle(law, geo: Geometry, theta_guess):
    """The start with no friction load: the finger resting on the surface under the first references."""
    from scipy.optimize import least_squares

    def res(z):
        th = z[:-1] if isinstance(law, JointLaw) else z
        x, f = law.at(th, 0, 0.0, False)[:2]
        n = geo.normal(x)
        if isinstance(law, JointLaw):
            J = law.kin(th)[1]
            eq = J.T @ (z[-1] * n) - law.torque(th, 0, 0.0)
            return np.concatenate([eq / max(np.abs(law.K).max(), 1e-300), [geo.gap(x) * 1e3]])
        return np.concatenate([(f - (n @ f) * n) / max(np.abs(law.K).max(), 1e-300), [geo.gap(x)]])

    z0 = np.concatenate([theta_guess, [1.0]]) if isinstance(law, JointLaw) else np.array(theta_guess, float)
    sol = least_squares(res, z0, xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
    th = law.project(sol.x[:-1] if isinstance(law, JointLaw) else sol.x)
    return th


def _tip_stiffness(kin: FingerKinematics, K_theta, theta):
    """K_p = (J C_θ Jᵀ)⁻¹ at θ (eq. 3.21 with C_s = 0, world axes)."""
    J = kin(theta)[1]
    return np.linalg.inv(J @ np.linalg.solve(K_theta, J.T))


def slide_finger(hand, finger, joint_references, surface, mu, mu_k=None, *, joint_stiffness, control="joint",
                 cartesian_stiffness=None, preload=None, start=None, frame=None, tol: float = 1e-9,
                 max_evaluations: int = FINGER_EVALUATIONS) -> FingerSlide:
    """A finger's fingertip, driven by joint servo references, sliding on a plane or a sphere (thesis ch. 5).

    Parameters
    ----------
    hand : pingrasp.Hand (spatial); finger : its finger name.
    joint_references : (N, m) servo references θ_r over the joints moving the fingertip (``FingerSlide.joint_names``:
        ``hand.joint_names(finger)`` for the fingertip frame), straight segments between samples; a repeated
        sample is a pause.
    surface : ``pingrasp.sliding.Plane(point, normal)`` (normal into the object) or ``pingrasp.Sphere(center,
        radius)`` (the finger outside it).
    mu, mu_k : static and kinetic Coulomb coefficients (mu_k ≤ mu; default mu_k = mu).
    joint_stiffness : (m, m) or (m,) servo stiffness K_θ (N·m/rad), symmetric positive definite.
    control : "joint" (joint-space stiffness) or "cartesian" (constant Cartesian stiffness; App. C.2).
    cartesian_stiffness : (3, 3) K_c for ``control="cartesian"`` (default: (J C_θ Jᵀ)⁻¹ at the middle reference).
    preload : normal force (N) at the start: the references are shifted (joint control: by a constant joint
        offset; Cartesian: the frame by a constant offset) so that the finger, resting on the surface below the
        first reference's fingertip point, presses with this force and no friction load. Default: the
        references as given (they must push the fingertip into the surface).
    start : (m,) joint configuration at the first sample (its fingertip is put on the surface); default: the
        finger at rest on the surface with no friction load.
    frame : a frame of the hand to take as the contact point (default: the finger's fingertip frame).
    tol : relative tolerance of the integration, in [1e-13, 1e-3].
    max_evaluations : budget of the run (evaluations of the finger's kinematics and stiffness); a run that spends it
        ends with status "failed" and NaN samples after the point reached.
    """
    tol = check_number(tol, "tol", minimum=1e-13, maximum=1e-3)
    max_evaluations = check_count(max_evaluations, "max_evaluations", minimum=1, maximum=10 ** 9)
    kin = FingerKinematics(hand, finger, frame)
    m, names = kin.m, kin.joint_names
    refs = check_array(joint_references, "joint_references")
    if refs.ndim != 2 or refs.shape[1] != m or refs.shape[0] < 1:
        raise InvalidGraspError(f"joint_references must be an (N, {m}) array over {list(names)}, got shape "
                                f"{refs.shape}")
    K_theta = check_joint_stiffness(joint_stiffness, names)
    if control not in ("joint", "cartesian"):
        raise InvalidGraspError(f"control must be 'joint' or 'cartesian', got {control!r}")
    geo = Geometry(surface)
    mus = positive(mu, "mu")
    muk = mus if mu_k is None else positive(mu_k, "mu_k")
    if muk > mus * (1 + 1e-12):
        raise InvalidGraspError(f"mu_k (kinetic, {muk:g}) must not exceed mu (static, {mus:g})")
    muk = min(muk, mus)
    batch = FingerBatch(kin)
    law = _build_law(kin, batch, geo, K_theta, refs, control, cartesian_stiffness, preload)
    # straight runs of samples are one segment of the simulation when the joints hold still while sticking
    kept, u = (merged_vertices(law.ref) if law.fixed_when_stuck and MERGE_STRAIGHT_RUNS
               else (np.arange(refs.shape[0]), np.r_[np.zeros(refs.shape[0] - 1), 1.0][-refs.shape[0]:]))
    sim = law.merged(kept) if len(kept) < refs.shape[0] else law
    th0 = _settle(sim, geo, law_guess(law, refs)) if start is None else sim.project(check_vector(start, "start", m))
    fn0 = float(geo.normal(sim.at(th0, 0, 0.0, False)[0]) @ sim.at(th0, 0, 0.0, False)[1])
    if fn0 <= 0:
        raise InvalidGraspError(f"the first references do not press the fingertip onto the surface (normal force "
                                f"{fn0:.4g} N at the start): push them into the surface or give preload=")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run = DenseFlowRun(sim, geo, Circle(), mus, muk, len(kept), tol, max_evaluations).run(th0)
    for w in caught:                      # the run's τ is on the merged path: said again on the samples
        warnings.warn(_on_samples(str(w.message), kept, u), w.category, stacklevel=2)
    return _result(run, kept, u, law, batch, geo, K_theta, control, mus, muk)


_TAU = re.compile(r"tau = ([-+0-9.eE]+)")


def _on_samples(text: str, kept, u) -> str:
    """A run's message with its "tau = …" (on the merged path) given on the reference samples."""
    def on_samples(match):
        t = float(match.group(1))
        seg = min(max(int(t), 0), max(len(kept) - 2, 0))
        i, w = sample_position(kept, u, seg, t - seg)
        return f"tau = {i + w:.6g}"
    return _TAU.sub(on_samples, text)


def law_guess(law, refs):
    return refs[0] if isinstance(law, JointLaw) else finger_inverse_kinematics(
        law.kin, law.geo.project(law.ref[0]), refs[0])


def _build_law(kin, batch, geo, K_theta, refs, control, K_c, preload):
    """The law, with the references shifted for ``preload``."""
    th_c = None
    if preload is not None:
        P = positive(preload, "preload")
        th_c = finger_inverse_kinematics(kin, geo.project(kin(refs[0])[0]), refs[0])
    if control == "joint":
        if th_c is not None:
            x, J, _ = kin(th_c)
            refs = refs + (th_c + np.linalg.solve(K_theta, J.T @ (P * geo.normal(x))) - refs[0])
        return JointLaw(kin, geo, K_theta, refs)
    frames = batch(refs)[0]
    if K_c is None:
        K_c = _tip_stiffness(kin, K_theta, refs[(len(refs) - 1) // 2])
        K_c = 0.5 * (K_c + K_c.T)
    else:
        K_c = check_positive_definite(check_array(K_c, "cartesian_stiffness", (3, 3)), "cartesian_stiffness")
    if th_c is not None:
        x = kin(th_c)[0]
        frames = frames + (x + np.linalg.solve(K_c, P * geo.normal(x)) - frames[0])
    law = CartesianLaw(kin, geo, K_c, frames)
    law.joint_refs = refs
    return law


def _loads(law, batch, geo, th, idx, second_order=False):
    """x, J, ∂J/∂θ, the normal, the force and the servo torque at joint states ``th`` (M, m) of samples ``idx``,
    the references at the samples (``law.at(θ, i, 0)``), vectorised."""
    x, J, dJ = batch(th, second_order)
    n = np.array(batch_gap_normal(geo, x)[1])
    if isinstance(law, JointLaw):
        f, tq = joint_loads(J, law.K, law.ref[idx], th)
    else:
        f = (law.ref[idx] - x) @ law.K.T
        tq = (J.swapaxes(-1, -2) @ f[..., None])[..., 0]
    return x, J, dJ, n, f, tq


def _restore_samples(law, batch, geo, muk, idx, th, max_steps: int = 6):
    """Interpolated sliding states (three joints) back onto the surface and onto Φ_k = 0, and their twists.

    The two corrections of ``FlowRun.restore`` (the least joint change to the surface; a step along the slip
    direction ν̄ to Φ_k = 0) as one Newton step per round through J⁻¹: Δx = gap n + β ν̄ with
    β = (Φ_k − gap c·K_x n)/den (the normal step changes the load by −K_x n gap), K_x and den of eq. (2) of
    ``surface_flow`` (with the load term G) at the interpolated state: the states move by ~1e-9, the fixed point
    is exact and the rate quadratic. Rounds repeat on the samples not yet within 1e-15 m of the surface and
    1e-12 μ_k f_n of the cone. The twist dx/dτ = s ν̄ is eq. (2) at the end of the segment arriving at each sample
    (∂J/∂θ from the interpolated state, 1e-9 away)."""
    joint = isinstance(law, JointLaw)
    th = np.array(th, dtype=float)
    x, J, dJ, n, f, _ = _loads(law, batch, geo, th, idx, joint)
    _, _, _, den, c, K_x = slip_rates(f, n, J, dJ, np.zeros_like(f), law.K, geo.kappa, muk)
    cKn = np.einsum("ni,nij,nj->n", c, K_x, n)
    inv_den = np.where(den > 0, 1.0 / np.where(den > 0, den, 1.0), 0.0)
    active = np.arange(th.shape[0])
    for step in range(max_steps + 1):
        if step:
            t, i = th[active], idx[active]
            x[active], J[active], _, n[active], f[active], _ = _loads(law, batch, geo, t, i)
        xa, na, fa = x[active], n[active], f[active]
        gap = batch_gap_normal(geo, xa)[0]
        phi, nu = slip_rates(fa, na, J[active], None, np.zeros_like(fa), law.K, geo.kappa, muk)[:2]
        fn = np.einsum("ij,ij->i", fa, na)
        done = (np.abs(gap) <= 1e-15) & (np.abs(phi) <= 1e-12 * muk * np.abs(fn))
        active = active[~done]
        if not active.size or step == max_steps:
            break
        gap, phi, nu = gap[~done], phi[~done], nu[~done]
        dx = gap[:, None] * n[active] + ((phi - gap * cKn[active]) * inv_den[active])[:, None] * nu
        th[active] += np.einsum("nij,nj->ni", inv3(J[active]), dx)
    prev = np.maximum(idx - 1, 0)
    if joint:
        dw_e = np.einsum("nji,nj->ni", inv3(J), (law.ref[idx] - law.ref[prev]) @ law.K.T)     # J⁻ᵀ K_θ dθ_r
    else:
        dw_e = (law.ref[idx] - law.ref[prev]) @ law.K.T
    _, nu, num, den = slip_rates(f, n, J, dJ, dw_e, law.K, geo.kappa, muk)[:4]
    s = np.where(den > 0, np.maximum(num, 0.0) / np.where(den > 0, den, 1.0), 0.0)
    return th, s[:, None] * nu


def _result(run, kept, u, law, batch, geo, K_theta, control, mus, muk) -> FingerSlide:
    """The per-sample result (every sample, ``finger_paths.fill_samples``), loads and stiffness vectorised."""
    N, m = law.ref.shape[0], batch.kin.m
    th, S, T, E = fill_samples(run, kept, u, lambda idx, t: _restore_samples(law, batch, geo, muk, idx, t), N)
    X, F, nrm, tq = np.full((N, 3), np.nan), np.full((N, 3), np.nan), np.full((N, 3), np.nan), np.full((N, m), np.nan)
    Kp = np.full((N, 3, 3), np.nan)
    ok = np.flatnonzero(np.isfinite(th).all(axis=1))
    if ok.size:
        X[ok], J, _, nrm[ok], F[ok], tq[ok] = _loads(law, batch, geo, th[ok], ok)
        JCJ = J @ np.linalg.inv(K_theta) @ J.swapaxes(-1, -2)                                   # eq. 3.21
        Kp[ok] = (inv3(JCJ) if control == "joint" else law.K)
    fn = np.einsum("ij,ij->i", F, nrm)
    ft = np.linalg.norm(F - fn[:, None] * nrm, axis=1)
    frames = batch(law.ref)[0] if control == "joint" else law.ref
    refs = law.ref if control == "joint" else law.joint_refs
    dframes = np.diff(frames, axis=0)
    where = [sample_position(kept, u, e.index, e.u) for e in run.events]       # on the samples, not the merged path
    ev = [SlideEvent(i, e.kind, freeze(e.x.copy()), freeze(frames[i] + w * (dframes[i] if len(dframes) else 0.0)))
          for e, (i, w) in zip(run.events, where)]
    n_slip = sum(e.kind == "slip" for e in run.events)
    msg = (f"{N} samples, {control} stiffness control on a {geo.kind}, {len(run.events)} events ({n_slip} slip); "
           f"{run.n_integrated} stretches integrated over {len(kept) - 1} segments, {run.law.used} evaluations "
           f"(largest error estimate {run.max_error:.3g} m)")
    if run.notes:
        msg += "; " + "; ".join(_on_samples(note, kept, u) for note in run.notes)
    status, outside = run.status, outside_friction_note(ft / (mus * fn))
    if outside is not None and status == "ok":
        status, msg = "failed", msg + "; " + outside
    if status != "ok":
        warnings.warn(f"slide_finger: {msg}", GraspWarning, stacklevel=3)
    return FingerSlide(
        theta=th, x=X, frame=frames, force=F, f_n=fn, friction=ft, normal=nrm, torque=tq, K_p=Kp, sliding=S,
        twist=T, alpha=ft / (mus * fn), error=E, events=ev,
        event_tau=np.array([i + w for i, w in where], dtype=float),
        event_force=np.array([e.w[:3] for e in run.events], dtype=float).reshape(-1, 3), joint_references=refs,
        joint_names=batch.kin.joint_names, control=control, surface=geo.kind, mu=mus, mu_k=muk, status=status,
        message=msg)
