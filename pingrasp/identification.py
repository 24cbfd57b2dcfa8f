"""Identification of a joint stiffness matrix from torque/deflection data (thesis §3.8, eq. 3.66).

The thesis fits K_θ = [τ₁ … τ_N][δθ₁ … δθ_N]* (eq. 3.66), a plain least-squares fit that need be
neither symmetric nor positive definite (eq. 3.67 is not symmetric). :func:`identify_joint_stiffness`
solves the same least-squares problem over symmetric K_θ with λ_min(K_θ) ≥ ε, as a proxsuite QP in
vech(K_θ) with eigenvector cutting planes, and reports eq. 3.66's unconstrained fit beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .threads import single_threaded_blas
from .errors import InfeasibleError, InvalidGraspError
from .results import Result
from .io.arguments import check_count, check_number
from .synthesis.arguments import check_real
from .synthesis.cut_qp import QPProblem, QPSettings, cut_rows, kkt_residuals, solve_qp
from .validation import check_array

__all__ = ["IdentificationResult", "IdentificationTolerances", "identify_joint_stiffness", "eigenvalue_errors",
           "MAX_MARGIN_RATIO"]

#: Largest pd_margin relative to the largest entry of the unconstrained fit (a floor far above the data's
#: stiffness is no fit at all, and the QP then crawls).
MAX_MARGIN_RATIO = 1e6


@dataclass(frozen=True)
class IdentificationTolerances:
    """The thresholds of :func:`identify_joint_stiffness`, each with its reason."""

    #: default PD margin: 1e-9 of the largest entry of the unconstrained fit (a K_θ just positive definite;
    #: a measured stiffness has no margin of its own)
    default_margin: float = 1e-9
    #: cuts at ε + 1e-9·scale, slightly beyond the margin, so that the cut loop ends after finitely many rounds
    overshoot: float = 1e-9
    #: proxsuite on the normalised least-squares QP (H ~ 1): a tight absolute tolerance (the fit is compared with
    #: the unconstrained optimum to 1e-9) and a generous iteration limit (the QPs are tiny: m(m+1)/2 variables)
    eps_abs: float = 1e-12
    max_iter: int = 5000
    proximal: float = 1e-10
    #: KKT acceptance of a solve (proxsuite 0.8 sometimes declares a QP solved with every cut inactive):
    #: stationarity ≤ 1e-8 of max(1, |g|), slack ≥ −1e-9, complementarity ≤ 1e-11 (normalised units)
    kkt_stationarity: float = 1e-8
    kkt_slack: float = 1e-9
    kkt_complementarity: float = 1e-11


IDENTIFICATION_TOLERANCES = IdentificationTolerances()


def eigenvalue_errors(K, K_reference) -> np.ndarray:
    """Relative errors |λ_i(K) − λ_i(K_ref)| / |λ_i(K_ref)| of the ascending eigenvalues (§3.8's check).

    A non-symmetric K (eq. 3.67 as printed) uses the real parts of its eigenvalues.

    Examples
    --------
    >>> (100 * eigenvalue_errors([[1.417, -0.075], [-0.081, 1.49]], np.diag([1.43, 1.51]))).round(2).tolist()
    [4.38, 1.96]
    """
    K = np.asarray(check_real(K, "K"), float)
    Kr = np.asarray(check_real(K_reference, "K_reference"), float)
    if K.shape != Kr.shape or K.ndim != 2 or K.shape[0] != K.shape[1]:
        raise InvalidGraspError(f"eigenvalue_errors needs two square matrices of one shape, got {K.shape} and "
                                f"{Kr.shape}")
    ev = np.sort(np.linalg.eigvals(K).real)
    evr = np.sort(np.linalg.eigvals(Kr).real)
    return np.abs(ev - evr) / np.abs(evr)


@dataclass(frozen=True, eq=False)
class IdentificationResult(Result):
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
    status : str
        ``"optimal"``: the least-squares optimum over symmetric K_θ with λ_min ≥ pd_margin (the cut loop ended
        feasible); ``"shifted"``: the cut rounds ran out (``max_cuts``) and the last iterate was shifted by
        (pd_margin − λ_min) I to meet the margin (close to, not exactly, the optimum).
    message : str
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
    status: str
    message: str


def _pd_least_squares(Hn, gn, x, unvech, I, J, fro, eps, scale, max_cuts, tol):
    """Cutting planes vᵀ K v ≥ ε_c on the eigenvectors of violating eigenvalues, each round a cold proxsuite solve
    (preconditioned, then unpreconditioned if the KKT check fails); returns (x, cuts, proxsuite iterations)."""
    eps_c = eps + tol.overshoot * scale
    cuts = np.zeros((0, I.size))
    qp_iter = 0
    for _ in range(max_cuts):
        lam, V = np.linalg.eigh(unvech(x))
        if lam[0] >= eps:
            break
        cuts = np.concatenate([cuts, cut_rows(V[:, lam < eps_c].T, I, J, fro)[0]])
        problem = QPProblem(H=Hn, g=gn, C=cuts / scale, l=np.full(cuts.shape[0], eps_c / scale))
        x_new = None
        for precondition in (True, False):
            # cold start: proxsuite 0.8 warm-started from x alone declared some of these QPs solved with every cut
            # inactive (measured); the KKT check below catches the rest and retries unpreconditioned
            sol = solve_qp(problem, QPSettings(eps_abs=tol.eps_abs, max_iter=tol.max_iter, proximal=tol.proximal,
                                               warm_start=False, precondition=precondition))
            qp_iter += sol.iterations
            if sol.status != "solved":
                continue
            x_new = sol.x
            stationarity, complementarity, min_slack = kkt_residuals(problem, sol)
            if (stationarity <= tol.kkt_stationarity * max(1.0, np.abs(gn).max()) and min_slack >= -tol.kkt_slack
                    and complementarity <= tol.kkt_complementarity):
                break
        if x_new is None:
            raise InfeasibleError("the positive-definite least-squares fit did not converge (proxsuite stopped at its "
                                  "iteration limit); check the data for outliers or lower pd_margin")
        x = x_new
    return x, cuts.shape[0], qp_iter


@single_threaded_blas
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
        Mismatched shapes, NaN, complex data, a non-numeric margin, or too few / degenerate deflections (the
        deflections must span all m joints).
    InfeasibleError
        proxsuite did not solve a QP of the cut loop.

    Notes
    -----
    Variables x = vech(K_θ) (upper triangle); ‖K_θ Δ − T‖_F² is a least-squares problem in x with one row per
    (sample, joint). Positive definiteness: cutting planes vᵀ K_θ v ≥ ε on eigenvectors of violating eigenvalues
    (outer approximation of the PSD cone), each round a dense proxsuite QP (:mod:`pingrasp.synthesis.cut_qp`).

    Examples
    --------
    >>> D = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    >>> r = identify_joint_stiffness(D @ np.array([[2.0, 0.5], [0.5, 1.0]]), D)
    >>> r.status, np.round(r.K_theta, 9).tolist()
    ('optimal', [[2.0, 0.5], [0.5, 1.0]])
    """
    tol = IDENTIFICATION_TOLERANCES
    T = check_array(check_real(torques, "torques"), "torques")
    Dl = check_array(check_real(deflections, "deflections"), "deflections")
    if T.ndim != 2 or T.shape != Dl.shape:
        raise InvalidGraspError(f"torques and deflections must both be (N samples, m joints) arrays of one shape, got "
                                f"{T.shape} and {Dl.shape}")
    max_cuts = check_count(max_cuts, "max_cuts")
    N, m = T.shape
    if np.linalg.matrix_rank(Dl) < m:
        raise InvalidGraspError(f"the {N} deflection samples span only {np.linalg.matrix_rank(Dl)} of the {m} joint "
                                "directions; add samples that deflect every joint (load in more directions)")
    # eq. 3.66: K = [τ][δθ]*  with columns = samples
    K_un = T.T @ np.linalg.pinv(Dl.T)
    scale = max(np.abs(K_un).max(), 1e-300)
    if pd_margin is None:
        eps = tol.default_margin * scale
    else:
        eps = check_number(pd_margin, "pd_margin", nonnegative=True)
        if eps > MAX_MARGIN_RATIO * scale:   # proxsuite then crawls (28 s at 1e12 times the scale; 1e300 hung)
            raise InvalidGraspError(f"pd_margin = {eps:g} exceeds {MAX_MARGIN_RATIO:g} times the largest fitted "
                                    f"stiffness ({scale:.4g}): no data can support such a floor; lower pd_margin")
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
    fro = np.where(I == J, 1.0, 2.0)
    x = np.linalg.lstsq(A, b, rcond=None)[0]

    def unvech(x):
        K = np.zeros((m, m))
        K[I, J] = x
        K[J, I] = x
        return K

    x, n_cuts, qp_iter = _pd_least_squares(H / h_scale, g / h_scale, x, unvech, I, J, fro, eps, scale, max_cuts, tol)
    K = unvech(x)
    lam = np.linalg.eigvalsh(K)
    status = "optimal"
    message = (f"symmetric least-squares fit; the PD margin {eps:.3g} is active ({n_cuts} cuts)" if n_cuts
               else "symmetric least-squares fit; positive definite with margin without constraints")
    if lam[0] < eps:                      # finite termination: a diagonal shift keeps symmetry (tiny)
        status = "shifted"
        message = (f"the {max_cuts} cut rounds ran out: the last iterate was shifted by {eps - lam[0]:.3g} I to meet "
                   f"the PD margin {eps:.3g} (raise max_cuts for the optimum)")
        K = K + (eps - lam[0]) * np.eye(m)
        lam = np.linalg.eigvalsh(K)
    res = float(np.sqrt(np.mean((Dl @ K.T - T) ** 2)))
    res_un = float(np.sqrt(np.mean((Dl @ K_un.T - T) ** 2)))
    errs = errs_un = None
    if reference is not None:
        Kr = check_array(check_real(reference, "reference"), "reference", (m, m))
        errs, errs_un = eigenvalue_errors(K, Kr), eigenvalue_errors(K_un, Kr)
    return IdentificationResult(K_theta=K, K_unconstrained=K_un, residual=res, residual_unconstrained=res_un,
                                min_eigenvalue=float(lam[0]), eigenvalue_errors=errs,
                                eigenvalue_errors_unconstrained=errs_un, cuts=n_cuts, qp_iterations=qp_iter,
                                status=status, message=message)
