"""Stiffness maps of a finger's workspace: K_p and its eigenvalues over many joint configurations at once.

The thesis motivates the joint-space servo design with the stiffness map of the work space (§2.1) and
computes the five-bar's Jacobian over θ1 ∈ [35°, 125°], θ2 ∈ [−20°, 125°] (Appendix A.8).
:func:`stiffness_map` evaluates, for every row of an (N, m) array of the finger's actuated joints,

    J = fingertip_jacobian(θ, finger)  (world-aligned axes at the fingertip, loops closed)
    K_p = Hᵀ (H (J C_θ Jᵀ + C_s) Hᵀ)⁻¹ H          (eq. 3.21, general form)

with the contact axes of ``kind`` taken along the world axes: (l, m, n) = (x, y, z) in space, and
(l, n) = (x, y) for planar hands (the planar coordinates [l, n, ω] = [x, y, θz]). ``structural_compliance``
is given in the same world-aligned fingertip axes and is constant over the map.

The default ``backend="numpy"`` evaluates all configurations at once (:mod:`pingrasp.maps.batch`): the
loop closures by the hand's batched loop solver, with the hand's branch rule, points that cannot be assembled
on the branch flagged ``assembled = False`` and carrying NaN. ``backend="pinocchio"`` is the general per-point
path through the public API, which the tests compare with the fast path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..contacts import transmitted_rows
from ..errors import InvalidGraspError
from ..hand import Hand
from ..results import Result
from ..spatial import PLANAR_TWIST_ROWS
from ..stiffness import contact_compliance, embed_contact_stiffness
from ..io.arguments import check_bounded_array, check_joint_stiffness
from ..threads import single_threaded_blas
from ..validation import check_positive_semidefinite
from .batch import FingerBatchKinematics, fingertip_jacobians_per_point

__all__ = ["StiffnessMap", "stiffness_map", "MAP_MEASURES", "MAX_MAP_POINTS"]

MAP_MEASURES = ("condition", "log_condition", "min_eigenvalue", "max_eigenvalue", "trace")

#: Largest number of configurations one map evaluates (about 1 GB of intermediate arrays for a 4-joint finger).
MAX_MAP_POINTS = 2_000_000


@dataclass(frozen=True, eq=False)
class StiffnessMap(Result):
    """Result of :func:`stiffness_map`. Arrays are over the N configurations (rows of ``thetas``).

    Attributes
    ----------
    thetas : (N, m) array, columns ``joint_names``
    joint_names : tuple of str
    K_p : (N, k, k) array
        Fingertip stiffness in world-aligned axes (k = 6; planar hands 3 on [x, y, θz]); zero rows and
        columns for non-transmitted components; NaN where not assembled or singular.
    eigenvalues : (N, n) array
        Eigenvalues of the transmitted block (ascending).
    condition : (N,) array
        Largest / smallest eigenvalue of the transmitted block (inf where singular, NaN where unassembled).
    assembled : (N,) bool array
        The loop closures could be assembled on their reference branch (always True for open chains).
    singular : (N,) bool array
        Assembled, but H C_f Hᵀ is singular (a singular finger configuration without structural compliance).
    position : (N, 3) array
        Fingertip position (world), NaN where not assembled.
    jacobian : (N, k, m) array
        World-aligned fingertip Jacobian (planar: rows [x, y, θz]).
    kind : str
    grid_shape : tuple
        Leading shape of ``thetas`` as given (results reshape to ``grid_shape``).
    """

    thetas: np.ndarray
    joint_names: tuple
    K_p: np.ndarray
    eigenvalues: np.ndarray
    condition: np.ndarray
    assembled: np.ndarray
    singular: np.ndarray
    position: np.ndarray
    jacobian: np.ndarray
    kind: str
    grid_shape: tuple

    def measure(self, name: str) -> np.ndarray:
        """One scalar per configuration: ``"condition"``, ``"log_condition"`` (log10), ``"min_eigenvalue"``,
        ``"max_eigenvalue"``, ``"trace"`` (of the transmitted block)."""
        ev = self.eigenvalues
        if not isinstance(name, str):
            raise InvalidGraspError(f"measure must be one of {', '.join(MAP_MEASURES)}; got {name!r:.60}")
        if name == "condition":
            return self.condition
        if name == "log_condition":
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.log10(self.condition)
        if name == "min_eigenvalue":
            return ev[:, 0]
        if name == "max_eigenvalue":
            return ev[:, -1]
        if name == "trace":
            return ev.sum(axis=1)
        raise InvalidGraspError(f"measure must be one of {', '.join(MAP_MEASURES)}; got {name!r}")


@single_threaded_blas
def stiffness_map(hand: Hand, finger: str, thetas, joint_stiffness, kind: str = "point",
                  structural_compliance=None, *, backend: str = "auto") -> StiffnessMap:
    """K_p, its eigenvalues and condition number over an array of joint configurations.

    Parameters
    ----------
    hand : Hand
    finger : str
    thetas : (..., m) array_like
        Values of ``hand.joint_names(finger)`` (rad / m); other joints take the hand's default. Any
        leading shape (e.g. a meshgrid); results are flattened to N rows and ``grid_shape`` remembers it.
    joint_stiffness : (m, m) or (m,) array_like
        K_θ of the finger (diagonal if a vector), symmetric positive definite.
    kind : {"frictionless", "point", "soft", "complete"}
        Transmitted components, on world-aligned contact axes (module docstring).
    structural_compliance : (6, 6) / (3, 3) planar / diagonal vector, optional
        C_s at the fingertip, world-aligned axes, constant over the map.
    backend : {"auto", "numpy", "pinocchio"}
        ``"numpy"``: vectorised kinematics (fast path); ``"pinocchio"``: per-point public API;
        ``"auto"``: numpy when the model's joints allow it.

    Returns
    -------
    StiffnessMap

    Examples
    --------
    >>> import numpy as np, pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> m = stiffness_map(hand, "left", np.radians([[57.0, 0.0]]), [1.43, 1.51])
    >>> m.K_p[0, :2, :2].round(1).tolist()          # §3.8 / Table 3.4
    [[241.7, -50.5], [-50.5, 143.9]]
    """
    if not isinstance(hand, Hand):
        raise InvalidGraspError(f"hand must be a pingrasp.Hand, got {type(hand).__name__}")
    names = tuple(hand.joint_names(finger))
    m = len(names)
    th = check_bounded_array(thetas, f"thetas (..., {m}) over {list(names)}")
    if th.ndim == 1 and m > 1 or th.shape[-1:] != (m,):
        raise InvalidGraspError(f"thetas must have shape (..., {m}) over the joints {list(names)} of finger "
                                f"{finger!r}, got {th.shape}")
    if th.size > MAX_MAP_POINTS * m:
        raise InvalidGraspError(f"a stiffness map of {th.size // m:,} configurations exceeds the limit of "
                                f"{MAX_MAP_POINTS:,}; use a coarser grid")
    grid_shape = th.shape[:-1]
    th = th.reshape(-1, m)
    K = check_joint_stiffness(joint_stiffness, names)
    planar = hand.planar
    d = 3 if planar else 6
    # contact axes along the world's: (l, m, n) = (x, y, z); planar (l, n) = (x, y), rows of [x, y, θz]
    H = np.eye(d)[transmitted_rows(kind, planar)]
    Cs = np.zeros((d, d))
    if structural_compliance is not None:
        C = check_bounded_array(structural_compliance, "structural_compliance")
        if C.ndim == 1:
            C = np.diag(C)
        if planar and C.shape == (6, 6):
            C = C[np.ix_(PLANAR_TWIST_ROWS, PLANAR_TWIST_ROWS)]
        Cs = check_positive_semidefinite(C, "structural_compliance (world-aligned fingertip axes)", d)

    if not isinstance(backend, str) or backend not in ("auto", "numpy", "pinocchio"):
        raise InvalidGraspError(f"backend must be 'auto', 'numpy' or 'pinocchio', got {backend!r}")
    if backend == "pinocchio":
        p, J, ok = fingertip_jacobians_per_point(hand, finger, th)
    else:
        bk = FingerBatchKinematics(hand, finger)
        V, ok = bk.solve(th)
        p, J = bk.jacobian(V)
        p[~ok] = np.nan
        J[~ok] = np.nan
    if planar:
        J = J[:, PLANAR_TWIST_ROWS]
    n = H.shape[0]
    B = np.einsum("ra,nam->nrm", H, J)
    M = contact_compliance(np.where(ok[:, None, None], B, 0.0), K, H @ Cs @ H.T)   # eqs. 3.18, 3.20
    Mf = np.where(ok[:, None, None], M, np.eye(n))
    w, U = np.linalg.eigh(Mf)
    singular = ok & (w[:, 0] <= 1e-12 * np.abs(w[:, -1]))
    good = ok & ~singular
    inv_w = np.where(good[:, None], 1.0 / np.where(good[:, None], w, 1.0), np.nan)
    Kc = np.einsum("nij,nj,nkj->nik", U, inv_w, U)
    K_p = embed_contact_stiffness(Kc, H)                                                # eq. 3.21
    ev = inv_w[:, ::-1]
    cond = np.where(good, ev[:, -1] / ev[:, 0], np.nan)
    cond[singular] = np.inf
    ev = np.where(singular[:, None], np.inf, ev)
    K_p[singular] = np.nan
    return StiffnessMap(thetas=th, joint_names=names, K_p=K_p, eigenvalues=ev, condition=cond, assembled=ok,
                        singular=singular, position=p, jacobian=J, kind=kind, grid_shape=tuple(grid_shape))


