"""Forward grasp stiffness: K_p, K_b, K_J and the exact K_e (thesis §3.4, docs/exact-stiffness.md).

Forward procedure (eqs. 3.17–3.22), with B = H J_θ, D = H ^P_B J and C̃ = H C_s Hᵀ:

    H C_f Hᵀ = B C_θ Bᵀ + C̃                 (eqs. 3.18, 3.20)
    K_p      = Hᵀ (H C_f Hᵀ)⁻¹ H              (eq. 3.21)
    K_b      = ^P_B Jᵀ K_p ^P_B J = Dᵀ (B C_θ Bᵀ + C̃)⁻¹ D   (eq. 3.22)

The exact effective stiffness K_e is the Hessian of the grasp potential minimised over the
joints (derivation in docs/exact-stiffness.md §0): with the joint-space geometric
stiffness G, the mixed term W_θx and the object-side term W_xx,

    𝒦 = [[K_θ + G, Bᵀ], [B, −C̃]],   N = [[W_θx], [−D]],   K_e = W_xx − Nᵀ 𝒦⁻¹ N,

and K_J = K_e − K_b (eqs. 3.14, 3.34, 3.35). One formula covers rigid (C̃ = 0), compliant and
partly rigid contacts. G needs ∂J_θ/∂θ, from Pinocchio's kinematic Hessians (through the loop
closures for closed-loop fingers), so K_J is exact, not a finite difference.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .contacts import component_names
from .errors import GraspWarning, InvalidGraspError, SingularConfigurationError
from .grasp import Grasp, MatrixGrasp, check_grasp
from .grasp_matrices import ContactMatrices
from .io.arguments import check_flag
from .kernel import kernel_stiffness_parts
from .matrix_stiffness import matrix_stiffness_parts
from .results import Result, read_only_eye
from .threads import single_threaded_blas
from .spatial import PLANAR_TWIST_ROWS
from .validation import check_array, check_positive_definite

__all__ = ["GraspStiffness", "StiffnessTerms", "grasp_stiffness", "stiffness_terms", "batch_grasp_stiffness",
           "joint_geometric_stiffness", "contact_compliance", "embed_contact_stiffness"]


@dataclass(frozen=True, eq=False)
class GraspStiffness(Result):
    """Result of :func:`grasp_stiffness`.

    Attributes
    ----------
    K_p : ndarray (6n, 6n) (planar: (3n, 3n))
        Contact stiffness (eq. 3.21) in concatenated contact coordinates; zero rows and columns for
        non-transmitted components.
    K_b, K_J, K_e : ndarray (6, 6) (planar: (3, 3))
        Servo/structural stiffness (eq. 3.22), geometric term (eq. 3.34) and K_e = K_b + K_J
        (eq. 3.35), in object coordinates B.
    joint_motion : ndarray (m, 6) (planar: (m, 3))
        ∂θ*/∂δx_b: joint deflection per object displacement at the minimum of the potential.
    well_posed : bool
        False when the hand itself is unstable under the preload (the stationary point of the
        potential is a saddle: buckling); K_e is then the saddle's Hessian.
    """

    K_p: np.ndarray
    K_b: np.ndarray
    K_J: np.ndarray
    K_e: np.ndarray
    joint_motion: np.ndarray
    well_posed: bool


_potrf, _potrs, _posv = scipy.linalg.lapack.dpotrf, scipy.linalg.lapack.dpotrs, scipy.linalg.lapack.dposv
_dot = np.dot


def joint_geometric_stiffness(const: ContactMatrices, J: np.ndarray, dJ: np.ndarray) -> np.ndarray:
    """G = Σ_i ⟨w_i, ∂J_i/∂θ⟩ + J_iᵀ Γ(w_i) J_i (docs/exact-stiffness.md §0; with total derivatives ∂J_i/∂θ
    through loop closures it includes the loop forces, eq. 9.3). J (n_c, 6, k), dJ (n_c, 6, k, k); symmetric
    up to round-off."""
    return const.geometric_stiffness(J, dJ)


def contact_compliance(B: np.ndarray, K_theta: np.ndarray, C_tilde: np.ndarray) -> np.ndarray:
    """H C_f Hᵀ = B C_θ Bᵀ + C̃ (eqs. 3.18, 3.20), for one grasp (n × m) or a stack (..., n × m) of them."""
    BT = np.swapaxes(B, -1, -2)
    M = B @ np.linalg.solve(K_theta, BT) + C_tilde
    return 0.5 * (M + np.swapaxes(M, -1, -2))


def embed_contact_stiffness(K_c: np.ndarray, H: np.ndarray, P: np.ndarray | None = None) -> np.ndarray:
    """K_p = Hᵀ (H C_f Hᵀ)⁻¹ H (eq. 3.21) from K_c = (H C_f Hᵀ)⁻¹ (n × n, or a stack (..., n, n)): zero rows and
    columns for the non-transmitted components. ``P`` (planar grasps) maps the spatial rows to [l, n, ω].

    Examples
    --------
    >>> embed_contact_stiffness(np.array([[2.0]]), np.array([[0, 0, 1.0]])).tolist()
    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 2.0]]
    """
    Kp = H.T @ K_c @ H
    return P @ Kp @ P.T if P is not None else Kp


def _kkt(A: np.ndarray, B: np.ndarray, D: np.ndarray) -> np.ndarray:
    """[[A, Bᵀ], [B, D]] assembled in place (np.block costs more than the solve at these sizes)."""
    m, n = A.shape[0], B.shape[0]
    K = np.empty((m + n, m + n))
    K[:m, :m] = A
    K[:m, m:] = B.T
    K[m:, :m] = B
    K[m:, m:] = D
    return K


def _cholesky(M: np.ndarray, rtol: float | None = 1e-11):
    """Lower Cholesky factor (LAPACK potrf, no wrapper overhead), or None if M is not positive definite
    to the relative tolerance ``rtol`` (smallest squared pivot over the largest diagonal entry)."""
    L, info = _potrf(M, lower=1, clean=1)
    if info != 0:
        return None
    return L if rtol is None or min(L.diagonal().tolist()) ** 2 > rtol * max(M.diagonal().tolist()) else None


def _pivots_positive(L: np.ndarray, M: np.ndarray, info: int, rtol: float = 1e-11) -> bool:
    """The Cholesky factorisation of M succeeded (LAPACK ``info`` 0) with every squared pivot of its factor L above
    ``rtol`` times M's largest diagonal entry (:func:`_cholesky`'s test)."""
    return info == 0 and min(L.diagonal().tolist()) ** 2 > rtol * max(M.diagonal().tolist())


def _cho_solve(L: np.ndarray, b: np.ndarray) -> np.ndarray:
    x, info = _potrs(L, b, lower=1)
    return x




class StiffnessTerms:
    """Everything of the stiffness of one grasp that does not depend on K_θ.

    ``B`` (n × m), ``D`` (n × 6), ``C`` = C̃ (n × n), ``G`` (m × m), ``W_tx`` (m × 6), ``W_xx`` (6 × 6);
    see the module docstring. Build once with :func:`stiffness_terms` and evaluate K_b / K_e for
    many joint stiffnesses (synthesis, sampling).
    """

    def __init__(self, grasp, const: ContactMatrices, J: np.ndarray, dJ: np.ndarray | None):
        # J (n_c, 6, m) and dJ (n_c, 6, m, m): contact Jacobians over the grasp's joints and their derivatives,
        # in contact axes
        nc, m = J.shape[0], J.shape[2]
        Jf = J.reshape(6 * nc, m)
        G = W_tx = None
        if dJ is not None:
            # G is symmetric up to round-off (the structure equation); the factorisations read one triangle
            G, W_tx = joint_geometric_stiffness(const, J, dJ), Jf.T @ const.negGamA
        self._setup(grasp, const, const.transmitted(Jf), G, W_tx)

    @classmethod
    def from_arrays(cls, grasp, const: ContactMatrices, B: np.ndarray, G: np.ndarray | None = None,
                    W_tx: np.ndarray | None = None) -> "StiffnessTerms":
        """Terms from B (n × m) and, for the second order, G (m × m) and W_θx (m × 6) already computed (they are
        kept, not copied: pass read-only arrays)."""
        self = cls.__new__(cls)
        self._setup(grasp, const, B, G, W_tx)
        return self

    def _setup(self, grasp, const, B, G, W_tx) -> None:
        self.grasp, self.const, self.planar = grasp, const, bool(grasp.planar)
        self.second_order = G is not None
        self.B, self.D, self.C = B, const.D, const.C
        self.m, self.n = B.shape[1], const.D.shape[0]
        self._G, self._W_tx, self._rhs = G, W_tx, None

    @property
    def G(self) -> np.ndarray:
        """Joint-space geometric stiffness (m × m; zero without the second order)."""
        return self._G if self._G is not None else np.zeros((self.m, self.m))

    @property
    def W_tx(self) -> np.ndarray:
        """W_θx (m × 6; zero without the second order)."""
        return self._W_tx if self._W_tx is not None else np.zeros((self.m, 6))

    @property
    def W_xx(self) -> np.ndarray:
        """W_xx (6 × 6; zero without the second order)."""
        return self.const.W_xx if self.second_order else np.zeros((6, 6))

    @property
    def N(self) -> np.ndarray:
        return np.vstack([self.W_tx, -self.D])

    # ---- evaluation --------------------------------------------------------------------

    def object_coordinates(self, K: np.ndarray) -> np.ndarray:
        """A 6×6 object-space matrix in the grasp's output coordinates (planar: the [x, y, θz] block)."""
        return K[np.ix_(PLANAR_TWIST_ROWS, PLANAR_TWIST_ROWS)] if self.planar else K

    def contact_compliance(self, K_theta: np.ndarray) -> np.ndarray:
        """H C_f Hᵀ = B C_θ Bᵀ + C̃ (eqs. 3.18, 3.20), n × n."""
        return contact_compliance(self.B, K_theta, self.C)

    def kkt_matrix(self, K_theta: np.ndarray) -> np.ndarray:
        """𝒦 = [[K_θ + G, Bᵀ], [B, −C̃]] (docs/exact-stiffness.md §6)."""
        return _kkt(K_theta + self.G, self.B, -self.C)

    def solve(self, K_theta: np.ndarray, geometric: bool = True, C_theta: np.ndarray | None = None,
              joint_motion: bool = True):
        """Solve the stiffness problem for one K_θ.

        Returns ``(K, joint_motion, Kc, well_posed)``: K = K_e (K_b if not geometric), the joint
        motion ∂θ*/∂δx (m × 6), the transmitted contact stiffness (H C_f Hᵀ)⁻¹ when available, and
        whether 𝒦 has the inertia (m, n, 0) of a well-posed minimum. ``C_theta`` = K_θ⁻¹, if known,
        saves a factorisation on the first-order path. ``joint_motion=False`` skips the joint motion of the
        first-order path (returned as None; :func:`grasp_stiffness` takes it from the geometric solve).

        Block elimination: with W = K_θ + G ≻ 0 (Cholesky) and S = C̃ + B W⁻¹ Bᵀ ≻ 0, 𝒦 has
        inertia (m, n, 0) and 𝒦⁻¹N follows from the two factors; otherwise an eigenvalue count and
        a dense solve of 𝒦 decide (docs/exact-stiffness.md §6, §11). The 2-D products are ``np.dot`` (the same
        BLAS gemm as ``@``, without the matmul ufunc's dispatch, which costs more than the product at these sizes).
        """
        geometric = geometric and self.second_order
        B, D, n = self.B, self.D, self.n
        if geometric:   # factor K_θ + G and solve for [Bᵀ, W_θx] in one LAPACK call (posv = potrf + potrs)
            _, Z, info = _posv(K_theta + self._G, self._stacked_rhs(), lower=1)
            if info != 0:
                return self._solve_indefinite(K_theta, geometric)
        elif C_theta is not None:
            Z = _dot(C_theta, B.T)
        else:   # the grasp's own K_θ was factored when the grasp was built (the same potrf call)
            factor = getattr(self.grasp, "joint_factor", None)
            L = factor(K_theta) if factor is not None else None
            if L is None:
                L = _cholesky(K_theta, rtol=None)
                if L is None:
                    return self._solve_indefinite(K_theta, geometric)
            Z = _cho_solve(L, B.T)
        WiBt = Z[:, :n]
        S = _dot(B, WiBt)                            # S = C̃ + B W⁻¹ Bᵀ (eqs. 3.18, 3.20 with W = K_θ [+ G])
        S += self.C
        # 𝒦 [θ'; λ'] = −N with [x; y] = 𝒦⁻¹N: the joint motion is −x
        if geometric:
            WiN1 = Z[:, n:]
            rhs = _dot(B, WiN1)
            rhs += D
            Ls, y, info = _posv(S, rhs, lower=1)          # N2 = −D
            if not _pivots_positive(Ls, S, info):
                raise SingularConfigurationError(self.locking_message())
            motion = _dot(WiBt, y)
            motion -= WiN1                           # −x, x = W⁻¹N1 − W⁻¹Bᵀ y
            K = _dot(self._W_tx.T, motion)           # K_e = W_xx − Nᵀ𝒦⁻¹N (docs/exact-stiffness.md §0)
            K += self.const.W_xx
            K += _dot(D.T, y)
            Kc = None
        else:
            Ls, Kc, info = _posv(S, read_only_eye(n), lower=1)
            if not _pivots_positive(Ls, S, info):
                raise SingularConfigurationError(self.locking_message())
            y = _dot(Kc, D)                          # K_b = Dᵀ (H C_f Hᵀ)⁻¹ D (eq. 3.22)
            motion = _dot(WiBt, y) if joint_motion else None   # −x, x = −W⁻¹Bᵀ y
            K = _dot(D.T, y)
        K += K.T
        K *= 0.5
        return (self.object_coordinates(K) if self.planar else K), motion, Kc, True

    def set_stacked_rhs(self, rhs: np.ndarray) -> None:
        """Give [Bᵀ, W_θx] if already built (read-only; :func:`stiffness_terms` passes the grasp's)."""
        self._rhs = rhs

    def _stacked_rhs(self) -> np.ndarray:
        """[Bᵀ, W_θx] (m × (n + 6)), the right-hand sides of the geometric solve (built once per terms)."""
        if self._rhs is None:
            self._rhs = np.hstack([self.B.T, self._W_tx])
        return self._rhs

    def _solve_indefinite(self, K_theta: np.ndarray, geometric: bool):
        """:meth:`solve` when K_θ + G is not positive definite: the inertia of 𝒦 by an eigenvalue count (buckling:
        not well posed), 𝒦⁻¹N by a dense solve (docs/exact-stiffness.md §11)."""
        Wtt = K_theta + self._G if geometric else K_theta
        Kkt = _kkt(Wtt, self.B, -self.C)
        N = np.vstack([self._W_tx if geometric else np.zeros((self.m, 6)), -self.D])
        ev = np.linalg.eigvalsh(Kkt)
        if np.abs(ev).min() < 1e-11 * max(np.abs(ev).max(), 1e-300):
            raise SingularConfigurationError(self.locking_message())
        well_posed = bool((ev > 0).sum() == self.m and (ev < 0).sum() == self.n)
        X = np.linalg.solve(Kkt, N)
        K = (self.const.W_xx if geometric else 0.0) - N.T @ X
        return self.object_coordinates(0.5 * (K + K.T)), -X[:self.m], None, well_posed

    def K_e(self, K_theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """(K_e, Y = [𝒦⁻¹N]_θ (m×6), well_posed). Y gives dK_e = Yᵀ ΔK_θ Y (docs/exact-stiffness.md eq. 6.1)."""
        K, motion, _, ok = self.solve(K_theta, geometric=True)
        return K, -motion, ok

    def locked_components(self) -> list[str]:
        """The rigid contact components the joints cannot move (kinematic locking; empty if none). Locking does
        not depend on K_θ: no joint stiffness makes such a grasp's stiffness finite."""
        rigid_rows, labels = [], []
        r = 0
        for s in self.grasp.contacts:
            n_i = s.H.shape[0]
            ev, V = np.linalg.eigh(s.compliance)
            names = component_names(s.kind, self.planar)
            for k in range(n_i):
                if ev[k] <= 1e-12 * max(np.abs(ev).max(), 1e-300) or not np.any(ev):
                    rigid_rows.append(V[:, k] @ self.B[r:r + n_i])
                    labels.append(f"{s.label} {names[int(np.argmax(np.abs(V[:, k])))]}")
            r += n_i
        if rigid_rows:
            U, sv, _ = np.linalg.svd(np.array(rigid_rows))
            tol = 1e-9 * max(sv.max() if sv.size else 0.0, 1e-300)
            deficient = [U[:, k] for k in range(len(rigid_rows)) if k >= sv.size or sv[k] <= tol]
            return sorted({labels[int(np.argmax(np.abs(u)))] for u in deficient})
        return []

    def locking_message(self) -> str:
        """Name the contact components that the rigid rows cannot reach (kinematic locking)."""
        worst = self.locked_components()
        if worst:
            return (f"the rigid contacts lock the fingers: the joints cannot produce the motion along "
                    f"{', '.join(worst)}; add structural compliance to that contact, choose a contact kind with "
                    "fewer components, or move away from the singular configuration")
        return ("the grasp's stiffness problem is singular: a finger is at a singular configuration, or the joint "
                "stiffness plus preload is singular on the feasible joint motions")

    def K_p(self, Kc: np.ndarray) -> np.ndarray:
        """K_p = Hᵀ (H C_f Hᵀ)⁻¹ H (eq. 3.21), concatenated contact coordinates."""
        return self.const.embed(Kc)


def stiffness_terms(grasp, second_order: bool = True) -> StiffnessTerms:
    """The K_θ-independent terms of a grasp's stiffness (from the grasp's kinematics; B, G and W_θx are computed
    once per grasp and shared by its terms, read-only)."""
    check_grasp(grasp, "stiffness_terms")
    geometric = grasp.geometric_terms if check_flag(second_order, "second_order") else None
    if geometric is not None:
        G, W_tx, rhs = geometric
        terms = StiffnessTerms.from_arrays(grasp, grasp.contact_matrices, grasp.transmitted_jacobian, G, W_tx)
        terms.set_stacked_rhs(rhs)
        return terms
    return StiffnessTerms.from_arrays(grasp, grasp.contact_matrices, grasp.transmitted_jacobian)


def grasp_stiffness(grasp, geometric: bool = True, joint_stiffness=None) -> GraspStiffness:
    """K_p, K_b, K_J and K_e of a grasp (docs/exact-stiffness.md; thesis eqs. 3.14–3.35).

    Parameters
    ----------
    grasp : Grasp or MatrixGrasp
    geometric : bool
        Include the geometric term K_J (kinematic Hessians). False gives K_e = K_b and skips the
        second-order kinematics.
    joint_stiffness : (m, m) array_like, optional
        Use this K_θ instead of ``grasp.joint_stiffness``.

    Raises
    ------
    SingularConfigurationError
        Rigid contacts lock the fingers (more rigid components than the joints can move).

    Examples
    --------
    Example 3.2 at matrix level (A.4.2, with its misprint in ^P_B J_1 row 1 fixed), k = (3, 2, 1), r = 0.5:

    >>> import numpy as np, pingrasp as pg
    >>> r = 0.5
    >>> J1 = np.array([[0, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 1, 1], [-1, 0, 0]], float)
    >>> A1 = np.array([[0, -1, 0, 0, 0, r], [0, 0, 1, 0, r, 0], [-1, 0, 0, 0, 0, 0],
    ...                [0, 0, 0, 0, -1, 0], [0, 0, 0, 0, 0, 1], [0, 0, 0, -1, 0, 0]], float)
    >>> M = np.diag([-1, 1, 1, 1, -1, -1.])       # mirror x -> -x acting on twists
    >>> A2 = np.diag([1, 1, -1, 1, 1, -1.]) @ A1 @ M   # finger 2 mirrored (its a and c axes flip)
    >>> J2 = np.diag([1, 1, -1, 1, 1, -1.]) @ J1 @ np.diag([-1, 1, 1.])
    >>> g = pg.Grasp.from_matrices([J1, J2], [A1, A2], ["point", "point"], np.diag([3, 2, 1, 3, 2, 1.]))
    >>> pg.grasp_stiffness(g).K_b.round(6).diagonal().tolist()      # eq. 3.39: 2(kb+kc), 2kc, 2ka, 0, 2r²ka, 2r²kc
    [6.0, 2.0, 6.0, 0.0, 1.5, 0.5]
    """
    if type(grasp) is MatrixGrasp and (geometric is False or (geometric is True and
                                                              grasp.contact_jacobian_derivatives is None)):
        parts = matrix_stiffness_parts(grasp.matrix_terms, grasp.joint_stiffness, joint_stiffness)  # K_b in one pass
        if parts is not None:   # None: the general route below decides (another K_θ's checks, locking errors)
            return GraspStiffness.from_values(*_finite(parts, grasp))
    check_grasp(grasp, "grasp_stiffness")
    check_flag(geometric, "geometric")
    if joint_stiffness is None:
        K_theta = grasp.joint_stiffness
    else:
        K_theta = check_positive_definite(check_array(joint_stiffness, "joint_stiffness", (grasp.n_joints,) * 2),
                                          "joint_stiffness")
    parts = kernel_stiffness_parts(grasp, K_theta, geometric) if type(grasp) is Grasp else None
    if parts is not None:   # the compiled kernel (pingrasp.kernel): the same formulas in one call
        return GraspStiffness.from_values(*parts)
    terms = stiffness_terms(grasp, second_order=geometric)
    K_b, motion, Kc, _ = terms.solve(K_theta, geometric=False, joint_motion=not terms.second_order)
    if terms.second_order:
        K_e, motion, _, well_posed = terms.solve(K_theta, geometric=True)
        if not well_posed:
            warnings.warn("the hand is unstable under this preload (the potential's stationary point is a saddle: "
                          "buckling); K_e is the saddle's Hessian", GraspWarning, stacklevel=2)
    else:
        K_e, well_posed = K_b, True
    if terms.planar:
        motion = motion[:, PLANAR_TWIST_ROWS]
    return GraspStiffness.from_values(*_finite((terms.K_p(Kc), K_b, K_e - K_b, K_e, motion, well_posed), grasp))


def _finite(parts: tuple, grasp) -> tuple:
    """The stiffness parts (K_p, K_b, K_J, K_e, ...) if K_p and K_e are finite (one sum each: NaN and ±inf
    propagate), else the error that says why: inputs whose scales over- or underflow in double precision (found
    in review: J_θ entries of 1e-160 gave an all-NaN K_b with only numpy's RuntimeWarning)."""
    if math.isfinite(float(parts[0].sum()) + float(parts[3].sum())):
        return parts
    J, K = np.abs(grasp.transmitted_jacobian), np.abs(grasp.joint_stiffness)
    nz = lambda a: f"{a[a > 0].min():.3g}–{a.max():.3g}" if (a > 0).any() else "0"   # noqa: E731
    raise SingularConfigurationError(
        f"the grasp's stiffness is not finite in double precision: its inputs' scales over- or underflow (|J_θ| "
        f"entries {nz(J)}, |K_θ| entries {nz(K)}); express them in units that keep the entries nearer 1 "
        "(e.g. mm or m, N·mm or N·m)")


@single_threaded_blas
def batch_grasp_stiffness(grasp, joint_stiffnesses, geometric: bool = True) -> np.ndarray:
    """K_e for a stack of joint stiffnesses (N, m, m) -> (N, 6, 6) (planar: (N, 3, 3)), one batched solve.

    The kinematics are computed once; use it to sample or scan joint stiffnesses."""
    check_grasp(grasp, "batch_grasp_stiffness")
    check_flag(geometric, "geometric")
    Ks = check_array(joint_stiffnesses, "joint_stiffnesses", (None, grasp.n_joints, grasp.n_joints))
    if Ks.shape[0] == 0:                    # an empty batch: an empty stack of K_e, not np.max of nothing
        d = 3 if grasp.planar else 6
        return np.zeros((0, d, d))
    if np.abs(Ks - Ks.transpose(0, 2, 1)).max() > 1e-8 * max(np.abs(Ks).max(), 1e-300):
        raise InvalidGraspError("joint_stiffnesses must be symmetric matrices")
    lam = np.linalg.eigvalsh(Ks)
    bad = np.nonzero(lam[:, 0] <= 1e-12 * np.maximum(np.abs(lam[:, -1]), 1e-300))[0]
    if bad.size:
        raise InvalidGraspError(f"joint_stiffnesses[{bad[0]}] is not positive definite (smallest eigenvalue "
                                f"{lam[bad[0], 0]:.6g})")
    terms = stiffness_terms(grasp, second_order=geometric)
    m, n = terms.m, terms.n
    Kkt = np.zeros((Ks.shape[0], m + n, m + n))
    Kkt[:, :m, :m] = Ks + terms.G
    Kkt[:, :m, m:] = terms.B.T
    Kkt[:, m:, :m] = terms.B
    Kkt[:, m:, m:] = -terms.C
    try:
        X = np.linalg.solve(Kkt, np.broadcast_to(terms.N, (Ks.shape[0],) + terms.N.shape))
    except np.linalg.LinAlgError:
        raise SingularConfigurationError(terms.locking_message()) from None
    Ke = terms.W_xx - np.einsum("ai,nib->nab", terms.N.T, X)
    Ke = 0.5 * (Ke + Ke.transpose(0, 2, 1))
    return Ke[:, PLANAR_TWIST_ROWS][:, :, PLANAR_TWIST_ROWS] if terms.planar else Ke
