"""Batches of grasps of one hand: K_b, K_e and their analysis for many configurations and contact sets in one
vectorised call (issue 11).

:func:`batch_stiffness` takes what :class:`pingrasp.Grasp` takes, with a leading batch axis N on the per-grasp
data: joint values (N, n_a), object poses (N, 4, 4), contact points, normals, tangents (N, n_c, 3), forces (N, n)
and joint stiffnesses (N, m, m); any of them may instead be given once for all grasps. The contacts' frames
(fingers) and kinds are the same for the whole batch (a list of :class:`~pingrasp.Contact`, whose point, normal,
tangent, force, μ, m_max and structural compliance are the defaults for every grasp). Every quantity is the
one of :func:`pingrasp.grasp_stiffness` (the same definitions, eqs. 3.14–3.35, docs/exact-stiffness.md), computed
for all grasps at once:

* kinematics by :class:`~pingrasp.batch_kinematics.GraspBatchKinematics` (closed-form second order, mimic joints
  and closed loops through the hand's actuation matrix and batched loop solver);
* the contact matrices D, C̃, Γ(w_i), G, W_θx, W_xx as stacked arrays (each contact over its own chain, scattered
  onto the grasp's joints by one-hot products);
* K_b = Dᵀ (B C_θ Bᵀ + C̃)⁻¹ D and K_e = W_xx − Nᵀ 𝒦⁻¹ N by batched block elimination (Cholesky where
  K_θ + G ≻ 0; an eigenvalue count and a dense solve of 𝒦 for the grasps where it is not);
* the analysis of K_e by :func:`~pingrasp.batch_analysis.batch_analyze`.

A grasp whose stiffness does not exist (loops that do not assemble, rigid contacts that lock the fingers, a
singular 𝒦) is flagged in ``singular`` with NaN matrices, and the construction checks of a single grasp
(:mod:`pingrasp.grasp_checks`) are summarised in one :class:`~pingrasp.errors.GraspWarning` per kind of doubt.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .batch_analysis import BatchAnalysis, batch_analyze
from .batch_checks import batch_checks
from .batch_inputs import BatchInputs, read_inputs
from .batch_kinematics import GraspBatchKinematics
from .batch_linalg import cho_solve, cholesky, solve_lower, solve_upper
from .errors import GraspWarning
from .grasp_contacts import adjoint, contact_frames
from .grasp_matrices import gamma_matrices
from .hand_tables import hand_tables
from .kernel import kernel_solve_batch
from .results import Result
from .threads import single_threaded_blas
from .spatial import PLANAR_TWIST_ROWS

__all__ = ["BatchStiffness", "batch_stiffness"]

_potrf, _potrs = scipy.linalg.lapack.dpotrf, scipy.linalg.lapack.dpotrs


@dataclass(frozen=True, eq=False)
class BatchStiffness(Result):
    """Result of :func:`batch_stiffness` (N grasps; d = 6, or 3 for planar hands).

    Attributes
    ----------
    joint_names : tuple of str
        The grasps' joints (the columns of ``joint_motion`` and of K_θ).
    K_b, K_J, K_e : ndarray (N, d, d)
        As :class:`~pingrasp.GraspStiffness` for each grasp; NaN where ``singular``.
    joint_motion : ndarray (N, m, d)
        ∂θ*/∂δx_b of each grasp.
    well_posed : ndarray (N,) of bool
        False where the hand buckles under the preload (K_e is then the saddle's Hessian).
    singular : ndarray (N,) of bool
        No stiffness: the loops do not assemble, rigid contacts lock the fingers, or 𝒦 is singular.
    analysis : BatchAnalysis
        :func:`~pingrasp.batch_analysis.batch_analyze` of K_e.
    message : str
        What was flagged ("" if nothing).
    """

    joint_names: tuple
    K_b: np.ndarray
    K_J: np.ndarray
    K_e: np.ndarray
    joint_motion: np.ndarray
    well_posed: np.ndarray
    singular: np.ndarray
    analysis: BatchAnalysis
    message: str


@single_threaded_blas
def batch_stiffness(hand, q, contacts, joint_stiffness, object_pose=None, *, points=None, normals=None,
                    tangents=None, forces=None, geometric: bool = True, analysis: bool = True) -> BatchStiffness:
    """K_b, K_J, K_e and the analysis of N grasps of one hand in one vectorised call (module docstring).

    Parameters
    ----------
    hand : Hand
    q : (N, n_a) or (n_a,) array_like
        Actuated joint values over ``hand.actuated_joint_names`` (closed loops are assembled).
    contacts : sequence of Contact
        The contacts (frames and kinds) of every grasp; their points, normals, tangents and forces are the
        defaults for the arrays below, their μ, m_max and structural compliances (matrices) apply to all.
    joint_stiffness : (m, m) or (N, m, m) array_like
        K_θ over ``result.joint_names`` (symmetric positive definite).
    object_pose : None, (4, 4) or (N, 4, 4) array_like
    points, normals, tangents : (N, n_c, 3) or (n_c, 3) array_like, optional
        World contact points, normals into the object and tangents (planar hands: 2-vectors accepted).
    forces : (N, n) or (n,) array_like, optional
        The transmitted forces of all contacts, concatenated in contact order (as each ``Contact.force``).
    geometric : bool
        Include K_J (False: K_e = K_b).
    analysis : bool
        Analyse K_e (eigenvalues, stability, force closure, center of compliance).

    Examples
    --------
    Two configurations of the JPL hand pinching with compliant fingertips f1 and thumb, against the single-grasp
    path:

    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("jpl")
    >>> contacts = [pg.Contact(finger=f, kind="point", normal=n, structural_compliance=1e-3 * np.eye(6))
    ...             for f, n in (("f1", [0, 1, 0]), ("thumb", [0, -1, 0]))]
    >>> q = np.array([[0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 0.1, 0.2, 0.3], [0.0, 0.3, 0.2, 0.0, 0.0, 0.0, 0.0, 0.3, 0.2]])
    >>> r = pg.batch_stiffness(hand, q, contacts, np.eye(6))
    >>> r.joint_names, r.K_e.shape
    (('f1_j1', 'f1_j2', 'f1_j3', 'thumb_j1', 'thumb_j2', 'thumb_j3'), (2, 6, 6))
    >>> K_e = pg.grasp_stiffness(pg.Grasp(hand, q[1], None, contacts, np.eye(6))).K_e
    >>> bool(np.allclose(r.K_e[1], K_e, rtol=1e-10, atol=1e-12 * np.abs(K_e).max()))
    True
    """
    inp = read_inputs(hand, q, contacts, joint_stiffness, object_pose, points, normals, tangents, forces)
    lay, planar = inp.layout, inp.planar
    tables = hand_tables(hand)
    kin = tables.memo(("batch_kinematics", id(lay)), lambda: GraspBatchKinematics(hand, lay))
    values, assembled = kin.values(inp.q)
    fk, st, T_j = kin.forward(values)
    T_f = T_j @ lay.placements
    P, R_OP = _contact_geometry(inp, T_f)
    J_B = _object_transforms(R_OP, P, inp.R_B, inp.p_B)
    W = np.zeros((inp.N, len(contacts) * 6))
    W[:, lay.kinds.rows] = inp.forces * lay.kinds.signs
    W = W.reshape(inp.N, len(contacts), 6)
    J, wdJ = kin.jacobians(st, P, R_OP, W if geometric else None)
    terms = _stacked_terms(kin, lay.kinds, J, wdJ, J_B, W)
    flags = batch_checks(inp, kin, values, st, P, T_f, J_B, W, J)
    out = _solve(terms, inp.C, inp.K, geometric, assembled)
    K_b, K_e, motion, well_posed, singular = out
    if planar:
        rows = PLANAR_TWIST_ROWS
        K_b, K_e, motion = K_b[:, rows][:, :, rows], K_e[:, rows][:, :, rows], motion[:, :, rows]
    message = _message(flags, assembled, singular, well_posed)
    if message:
        warnings.warn(f"batch_stiffness: {message}", GraspWarning, stacklevel=3)   # the caller of the wrapper
    result_analysis = batch_analyze(K_e) if analysis else None
    return BatchStiffness(joint_names=lay.joint_names, K_b=K_b, K_J=K_e - K_b, K_e=K_e, joint_motion=motion,
                          well_posed=well_posed, singular=singular, analysis=result_analysis, message=message)


def _contact_geometry(inp: BatchInputs, T_f: np.ndarray):
    """Contact points (N, n_c, 3) and contact axes R_OP (N, n_c, 3, 3) (defaults: the frames' origins and +z)."""
    N, n_c = T_f.shape[:2]
    origin, z = T_f[..., :3, 3], T_f[..., :3, 2]
    P = origin if inp.points is None else np.where(np.isnan(inp.points), origin, inp.points)
    Nrm = z if inp.normals is None else np.where(np.isnan(inp.normals), z, inp.normals)
    if inp.planar:
        Nrm = np.array(Nrm)
        Nrm[..., 2] = 0.0
        tang = np.stack([Nrm[..., 1], -Nrm[..., 0], np.zeros(Nrm.shape[:2])], axis=-1)   # l × n = +z
        given = np.ones(N * n_c, dtype=bool)
    elif inp.tangents is None:
        tang, given = np.zeros((N, n_c, 3)), np.zeros(N * n_c, dtype=bool)
    else:
        given = np.broadcast_to(~np.isnan(inp.tangents[..., 0]), (N, n_c)).ravel()
        tang = np.broadcast_to(np.nan_to_num(inp.tangents), (N, n_c, 3))
    Nrm = np.ascontiguousarray(np.broadcast_to(Nrm, (N, n_c, 3))).reshape(-1, 3)
    R_OP = contact_frames(Nrm, np.ascontiguousarray(tang).reshape(-1, 3), given, per_grasp=n_c)
    return np.ascontiguousarray(np.broadcast_to(P, (N, n_c, 3))), R_OP.reshape(N, n_c, 3, 3)


def _object_transforms(R_OP: np.ndarray, P: np.ndarray, R_B: np.ndarray, p_B: np.ndarray) -> np.ndarray:
    """^P_BJ_i = Ad(X_BP⁻¹) (N, n_c, 6, 6) (eq. 1.4): rotation R_OPᵀ R_B, translation R_OPᵀ (p_B − p)."""
    R_PO = R_OP.swapaxes(-1, -2)
    return adjoint(R_PO @ R_B[:, None], (R_PO @ (p_B[:, None, :] - P)[..., None])[..., 0])


@dataclass
class _Terms:
    B: np.ndarray       # (N, n, m)
    D: np.ndarray       # (N, n, 6)
    G: np.ndarray       # (N, m, m) or None
    W_tx: np.ndarray    # (N, m, 6) or None
    W_xx: np.ndarray    # (N, 6, 6) or None


def _stacked_terms(kin: GraspBatchKinematics, kinds, J, wdJ, J_B, W) -> _Terms:
    """B, D and (second order, with wdJ = ⟨w_i, ∂J_i/∂θ⟩ (N, n_c, k, k)) G, W_θx, W_xx of every grasp
    (docs/exact-stiffness.md §0), each contact computed over its chain (k columns) and scattered onto the grasp's m
    joints by exact one-hot products."""
    N, n_c, _, k = J.shape
    m = len(kin.layout.joint_names)
    rows, signs = kinds.rows, kinds.signs
    Jr = J.reshape(N, 6 * n_c, k)[:, rows]                                # transmitted rows, chain columns
    if not kinds.positive:
        Jr *= signs[:, None]
    B = np.zeros((N, rows.size, m))
    B[:, kin.b_rows, kin.b_cols] = Jr[:, kin.b_rows, kin.b_chain]
    Af = J_B.reshape(N, 6 * n_c, 6)
    D = Af[:, rows] if kinds.positive else Af[:, rows] * signs[:, None]
    if wdJ is None:
        return _Terms(B, D, None, None, None)
    Gam, symGam = gamma_matrices(W)                                        # (N, n_c, 6, 6)
    Q = np.concatenate([J, J_B], axis=3)                                   # [J_i A_i] (N, n_c, 6, k + 6)
    QGQ = Q.swapaxes(-1, -2) @ (Gam @ Q)                                   # Q_iᵀ Γ_i Q_i
    local = (wdJ + QGQ[:, :, :k, :k]).reshape(N, n_c * k * k)
    G = (local @ kin.one_hot_pairs).reshape(N, m, m)
    local = QGQ[:, :, :k, k:].reshape(N, n_c * k, 6).transpose(1, 0, 2).reshape(n_c * k, N * 6)
    W_tx = -(kin.one_hot_flat.T @ local).reshape(m, N, 6).transpose(1, 0, 2)   # −Σ Jᵀ Γ A, scattered
    W_xx = (J_B.swapaxes(-1, -2) @ (symGam @ J_B)).sum(axis=1)
    return _Terms(B, D, G, W_tx, W_xx)


def _solve(t: _Terms, C: np.ndarray, K: np.ndarray, geometric: bool, assembled: np.ndarray):
    """K_b, K_e, joint motion, well_posed and singular of every grasp by batched block elimination (the algebra of
    :meth:`pingrasp.StiffnessTerms.solve`), the dense KKT route for the grasps whose K_θ + G is not positive
    definite.

    With W = L Lᵀ and V = L⁻¹ [Bᵀ N₁]: S = C̃ + V_Bᵀ V_B, u = V_Bᵀ V_N + D, K_e = W_xx − V_Nᵀ V_N + uᵀ S⁻¹ u and the
    joint motion −L⁻ᵀ (V_N − V_B S⁻¹u): one forward substitution serves S, u and N₁ᵀ W⁻¹ N₁."""
    N, n, m = t.B.shape
    second = geometric and t.G is not None
    done = kernel_solve_batch(t.B, t.D, C, K, *((t.G, t.W_tx, t.W_xx) if second else ()))   # compiled (None: off)
    if done is not None:
        return _kernel_results(done, t, C, K, second, assembled)
    K_b, motion = np.full((N, 6, 6), np.nan), np.full((N, m, 6), np.nan)
    well_posed = np.ones(N, dtype=bool)
    Bt = t.B.swapaxes(1, 2)
    if K.ndim == 2:   # one K_θ for all: one factorisation, one solve with every grasp's columns
        L, _ = _potrf(K, lower=1, clean=1)
        Z, _ = _potrs(L, Bt.transpose(1, 0, 2).reshape(m, N * n), lower=1)
        Z = Z.reshape(m, N, n).transpose(1, 0, 2)                          # C_θ Bᵀ
    else:
        Z = cho_solve(cholesky(K)[0], Bt)
    S = t.B @ Z + C
    Ls, ok = cholesky(S, 1e-11)
    ok &= assembled
    Y = solve_lower(Ls, t.D)                                               # K_b = Dᵀ S⁻¹ D = Yᵀ Y
    K_b[ok] = (Y.swapaxes(1, 2) @ Y)[ok]
    if not geometric or t.G is None:
        motion[ok] = (Z @ solve_upper(Ls, Y))[ok]
        K_e = K_b
    else:
        K_e = np.full((N, 6, 6), np.nan)
        Wtt = K + t.G
        Lw, pd = cholesky(Wtt)
        V = solve_lower(Lw, np.concatenate([Bt, t.W_tx], axis=2))
        VB, VN = V[:, :, :n], V[:, :, n:]
        Se = VB.swapaxes(1, 2) @ VB + C
        Lse, fine = cholesky(Se, 1e-11)
        u = VB.swapaxes(1, 2) @ VN + t.D
        ye = cho_solve(Lse, u)
        Ke = t.W_xx - VN.swapaxes(1, 2) @ VN + u.swapaxes(1, 2) @ ye
        x = solve_upper(Lw, VN - VB @ ye)
        good = ok & pd & fine
        K_e[good], motion[good] = Ke[good], -x[good]
        ok &= ~pd | fine
        for i in np.flatnonzero(ok & ~pd):   # K_θ + G indefinite: inertia of 𝒦 and a dense solve
            K_e[i], motion[i], well_posed[i], ok[i] = _dense(Wtt[i], t.B[i], C, t.W_tx[i], t.D[i], t.W_xx[i])
    K_b = 0.5 * (K_b + K_b.swapaxes(1, 2))
    K_e = K_b if K_e is K_b else 0.5 * (K_e + K_e.swapaxes(1, 2))
    singular = ~ok
    for a in (K_b, K_e, motion):
        a[singular] = np.nan
    return K_b, K_e, motion, well_posed & ok, singular


def _kernel_results(done: tuple, t: _Terms, C: np.ndarray, K: np.ndarray, second: bool, assembled: np.ndarray):
    """:func:`_solve`'s results from :func:`pingrasp.kernel.kernel_solve_batch`'s (the same block elimination per
    grasp): the dense KKT route for the grasps whose K_θ + G is not positive definite, NaN for those without a
    stiffness."""
    K_b, K_e, motion, status = done
    ok = assembled & ((status == 0) | (status == 3))
    well_posed = np.ones(status.size, dtype=bool)
    if not second:
        K_e = K_b
    else:
        for i in np.flatnonzero(ok & (status == 3)):   # K_θ + G indefinite: inertia of 𝒦 and a dense solve
            Wtt = (K if K.ndim == 2 else K[i]) + t.G[i]
            K_e[i], motion[i], well_posed[i], ok[i] = _dense(Wtt, t.B[i], C, t.W_tx[i], t.D[i], t.W_xx[i])
            K_e[i] = 0.5 * (K_e[i] + K_e[i].T)
    singular = ~ok
    for a in (K_b, K_e, motion):
        a[singular] = np.nan
    return K_b, K_e, motion, well_posed & ok, singular


def _dense(Wtt, B, C, W_tx, D, W_xx):
    """K_e of one grasp from the full KKT matrix (docs/exact-stiffness.md §11): (K_e, joint motion, well_posed, ok)."""
    m, n = Wtt.shape[0], B.shape[0]
    Kkt = np.block([[Wtt, B.T], [B, -C]])
    N = np.vstack([W_tx, -D])
    ev = np.linalg.eigvalsh(Kkt)
    if np.abs(ev).min() < 1e-11 * max(np.abs(ev).max(), 1e-300):
        return np.nan, np.nan, False, False
    X = np.linalg.solve(Kkt, N)
    return W_xx - N.T @ X, -X[:m], bool((ev > 0).sum() == m and (ev < 0).sum() == n), True


def _message(flags: str, assembled: np.ndarray, singular: np.ndarray, well_posed: np.ndarray) -> str:
    parts = [flags] if flags else []
    N = assembled.size
    for mask, what in ((~assembled, "do not assemble their closed loops"),
                       (singular & assembled, "have no stiffness (rigid contacts lock the fingers, or a singular "
                                              "configuration): NaN"),
                       (~well_posed & ~singular, "buckle under their preload (K_e is the saddle's Hessian)")):
        if mask.any():
            first = ", ".join(map(str, np.flatnonzero(mask)[:8].tolist()))
            parts.append(f"{int(mask.sum())} of {N} grasps {what} (grasps {first}{', ...' if mask.sum() > 8 else ''})")
    return "; ".join(parts)
