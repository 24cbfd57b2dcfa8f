"""Identification of a joint stiffness matrix from torque/deflection data (thesis §3.8, eq. 3.66).

The thesis fits K_θ = [τ₁ … τ_N][δθ₁ … δθ_N]* (eq. 3.66), a plain least-squares fit that need be
neither symmetric nor positive definite (eq. 3.67 is not symmetric). :func:`identify_joint_stiffness`
solves the same least-squares problem over symmetric K_θ with λ_min(K_θ) ≥ ε, as a proxsuite QP in
vech(K_θ) with eigenvector cutting planes, and reports eq. 3.66's unconstrained fit beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import proxsuite

from .serialization import to_jsonable
from .errors import InfeasibleError, InvalidGraspError
from .validation import check_array

__all__ = ["IdentificationResult", "identify_joint_stiffness", "eigenvalue_errors"]

_PQ = proxsuite.proxqp


def eigenvalue_errors(K, K_reference) -> np.ndarray:
    """Relative errors |λ_i(K) − λ_i(K_ref)| / |λ_i(K_ref)| of the ascending eigenvalues (§3.8's check).

    A non-symmetric K (eq. 3.67 as printed) uses the real parts of its eigenvalues.

    Examples
    --------
    >>> (100 * eigenvalue_errors([[1.417, -0.075], [-0.081, 1.49]], np.diag([1.43, 1.51]))).round(2).tolist()
    [4.38, 1.96]
    """
    K = np.asarray(K, float)
    Kr = np.asarray(K_reference, float)
    if K.shape != Kr.shape or K.ndim != 2 or K.shape[0] != K.shape[1]:
        raise InvalidGraspError(f"eigenvalue_errors needs two square matrices of one shape, got {K.shape} and {Kr.shape}")
    ev = np.sort(np.linalg.eigvals(K).real)
    evr = np.sort(np.linalg.eigvals(Kr).real)
    return np.abs(ev - evr) / np.abs(evr)


@dataclass(frozen=True)
class IdentificationResult:
    """Result of :func:`identify_joint_stiffness`.

    Attributes
    ----------
    K_theta : ndarray (m, m)
        Symmetric positive definite least-squares fit (λ_min ≥ pd_margin).
    K_unconstrained : ndarray (m, m)
        Eq. 3.66: [τ][δθ]*, the plain least-squares fit (generally not symmetric).
    residual : float
        RMS of K_θ δθ_i − τ_i over samples and joints.
    residual_unconstrained : float
        The same for eq. 3.66's fit.
    min_eigenvalue : float
    eigenvalue_errors : ndarray or None
        Relative eigenvalue errors of K_θ against ``reference`` (§3.8), if given.
    eigenvalue_errors_unconstrained : ndarray or None
        The same for eq. 3.66's fit.
    cuts, qp_iterations : int
    """

    K_theta: np.ndarray
    K_unconstrained: np.ndarray
    residual: float
    residual_unconstrained: float
    min_eigenvalue: float
    eigenvalue_errors: np.ndarray | None
    eigenvalue_errors_unconstrained: np.ndarray | None
    cuts: int
    qp_iterations: int

    def as_dict(self) -> dict:
        return to_jsonable(self.__dict__)


def identify_joint_stiffness(torques, deflections, pd_margin: float | None = None, reference=None,
                             max_cuts: int = 200) -> IdentificationResult:
    """Fit a symmetric positive definite K_θ with τ_i ≈ K_θ δθ_i (eq. 3.66, §3.8).

    Parameters
    ----------
    torques, deflections : (N, m) array_like
        One sample per row: joint torques τ_i and joint deflections δθ_i (the thesis's eq. 3.66 stacks them as
        columns; pass the transpose of those matrices).
    pd_margin : float, optional
        λ_min(K_θ) ≥ pd_margin (N·m/rad). Default 1e-9 × the scale of the unconstrained fit.
    reference : (m, m) array_like, optional
        Commanded stiffness (e.g. eq. 3.65) for the eigenvalue-error check of §3.8.
    max_cuts : int
        Bound on the cutting-plane rounds.

    Returns
    -------
    IdentificationResult

    Raises
    ------
    InvalidGraspError
        Mismatched shapes, NaN, or too few / degenerate deflections (the deflections must span all m joints).

    Notes
    -----
    Variables x = vech(K_θ) (upper triangle); ‖K_θ Δ − T‖_F² is a least-squares problem in x with one row per
    (sample, joint). Positive definiteness: cutting planes vᵀ K_θ v ≥ ε on eigenvectors of violating eigenvalues
    (outer approximation of the PSD cone), each round a dense proxsuite QP warm-started from the last.
    """
    T = check_array(torques, "torques")
    Dl = check_array(deflections, "deflections")
    if T.ndim != 2 or T.shape != Dl.shape:
        raise InvalidGraspError(f"torques and deflections must both be (N samples, m joints) arrays of one shape, got "
                                f"{T.shape} and {Dl.shape}")
    N, m = T.shape
    if np.linalg.matrix_rank(Dl) < m:
        raise InvalidGraspError(f"the {N} deflection samples span only {np.linalg.matrix_rank(Dl)} of the {m} joint "
                                "directions; add samples that deflect every joint (load in more directions)")
    # eq. 3.66: K = [τ][δθ]*  with columns = samples
    K_un = T.T @ np.linalg.pinv(Dl.T)
    scale = max(np.abs(K_un).max(), 1e-300)
    eps = 1e-9 * scale if pd_margin is None else float(pd_margin)
    if not np.isfinite(eps) or eps < 0:
        raise InvalidGraspError(f"pd_margin must be a non-negative number, got {pd_margin!r}")
    I, J = np.triu_indices(m)
    nv = I.size
    # (K δθ)_a = Σ_b K_ab δθ_b ; design matrix rows (sample s, joint a), columns entries (i, j)
    E = np.zeros((m, nv, m))          # E[a, k, b] = ∂K_ab/∂x_k
    E[I, np.arange(nv), J] = 1.0
    E[J, np.arange(nv), I] = 1.0
    A = np.einsum("akb,sb->sak", E, Dl).reshape(N * m, nv)
    b = T.reshape(N * m)
    H = A.T @ A
    g = -A.T @ b
    h_scale = max(np.abs(H).max(), 1e-300)
    Hn, gn = H / h_scale, g / h_scale
    fro = np.where(I == J, 1.0, 2.0)
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    cuts: list[np.ndarray] = []
    qp_iter = 0

    def unvech(x):
        K = np.zeros((m, m))
        K[I, J] = x
        K[J, I] = x
        return K

    eps_c = eps + 1e-9 * scale
    for _ in range(max_cuts):
        K = unvech(x)
        lam, V = np.linalg.eigh(K)
        if lam[0] >= eps:
            break
        for k in np.nonzero(lam < eps_c)[0]:
            cuts.append(V[I, k] * V[J, k] * fro)
        C = np.array(cuts)
        x_new = None
        for precondition in (True, False):
            qp = _PQ.dense.QP(nv, 0, C.shape[0], False)
            st = qp.settings
            st.eps_abs = 1e-12
            st.eps_rel = 0.0
            st.max_iter = 5000
            # cold start: proxsuite 0.8 warm-started from x alone declared some of these QPs solved with every cut
            # inactive (measured); the stationarity check below catches the rest and retries unpreconditioned
            st.initial_guess = _PQ.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            Cn, ln = C / scale, np.full(C.shape[0], eps_c / scale)
            qp.init(Hn, gn, None, None, Cn, ln, np.full(C.shape[0], np.inf), rho=1e-10,
                    compute_preconditioner=precondition)
            qp.solve()
            qp_iter += int(qp.results.info.iter)
            if qp.results.info.status != _PQ.QPSolverOutput.PROXQP_SOLVED:
                continue
            xs, zs = np.array(qp.results.x), np.array(qp.results.z)
            kkt = np.abs(Hn @ xs + gn + Cn.T @ zs).max()
            x_new = xs
            slack = Cn @ xs - ln
            comp = np.max(np.abs(zs) * np.maximum(slack, 0.0))       # complementarity
            if kkt <= 1e-8 * max(1.0, np.abs(gn).max()) and slack.min() >= -1e-9 and comp <= 1e-11:
                break
        if x_new is None:
            raise InfeasibleError("the positive-definite least-squares fit did not converge (proxsuite stopped at its "
                                  "iteration limit); check the data for outliers or lower pd_margin")
        x = x_new
    K = unvech(x)
    lam = np.linalg.eigvalsh(K)
    if lam[0] < eps:                      # finite termination: a diagonal shift keeps symmetry (tiny)
        K = K + (eps - lam[0]) * np.eye(m)
        lam = np.linalg.eigvalsh(K)
    res = float(np.sqrt(np.mean((Dl @ K.T - T) ** 2)))
    res_un = float(np.sqrt(np.mean((Dl @ K_un.T - T) ** 2)))
    errs = errs_un = None
    if reference is not None:
        Kr = check_array(reference, "reference", (m, m))
        errs, errs_un = eigenvalue_errors(K, Kr), eigenvalue_errors(K_un, Kr)
    return IdentificationResult(K_theta=K, K_unconstrained=K_un, residual=res, residual_unconstrained=res_un,
                                min_eigenvalue=float(lam[0]), eigenvalue_errors=errs,
                                eigenvalue_errors_unconstrained=errs_un, cuts=len(cuts), qp_iterations=qp_iter)
