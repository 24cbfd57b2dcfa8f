"""A primal–dual interior-point method for convex QPs over the PD cone of a patterned K_θ (the SDP case).

For rigid contacts and a square, non-singular B = H J_θ the exact grasp stiffness is affine in K_θ
(``docs/synthesis.md`` §2), so the synthesis problem of SPEC §3 is a semidefinite program: a convex quadratic in
the free entries z of K_θ over the cone K_θ ⪰ ε I. This module solves the problem class

    min ½ zᵀHz + gᵀz + ‖R z + q‖²   s.t.   E z = e,   S(z) = unvech(z) − ε I ⪰ 0,   lo ≤ z_k ≤ hi  (some entries)

by Mehrotra's predictor–corrector method with the HKM search direction (Helmberg–Rendl–Vanderbei–Wolkowicz,
Kojima–Shindoh–Hara, Monteiro; the direction of SDPT3). With the dual matrix Z ⪰ 0 of the LMI and the duals w of
the bounds, the KKT conditions are

    ∇f(z) − 𝒜*Z − w_lo + w_hi + Eᵀy = 0,   E z = e,   S Z = μ I,   s w = μ   (μ → 0),

with (𝒜*Z)_k = ⟨Z, E_k⟩ (E_k the basis matrix of entry k). The HKM linearisation of S Z = σμI eliminates
ΔZ = σμ S⁻¹ − Z − sym(S⁻¹ ΔS Z) − sym(S⁻¹ ΔS_a ΔZ_a) (the last term is Mehrotra's corrector), so that each
iteration solves one symmetric positive definite system in Δz,

    (∇²f + M + D) Δz + Eᵀ Δy = rhs,   E Δz = −(E z − e),   M_kl = tr(E_k S⁻¹ E_l Z),   D = w/s on the bounds,

by a Cholesky factorisation and a small Schur complement on the equalities: a structured factorisation over the
n free entries (n = 136 for a 16-joint hand), no cone solver. A block-diagonal pattern splits the LMI into one
per block (M is block-diagonal), and 1×1 blocks are plain bounds z_k ≥ ε. The iterates stay strictly inside
the cone and the bounds (fraction-to-the-boundary steps), so every iterate is an admissible K_θ.

The least-squares part ‖R z + q‖² is kept apart from H because the synthesis's fit can be a tiny fraction of
‖q‖² (a target almost within reach): its gradient 2Rᵀ(Rz + q) is then accurate where H z + g, with H = 2RᵀR and
g = 2Rᵀq, would cancel to round-off, and the stopping tests are relative to the objective f itself.

Examples
--------
>>> from pingrasp.synthesis.pattern import FreeEntries
>>> p = FreeEntries(np.ones((2, 2), bool))                  # z = (K_00, K_01, K_11)
>>> prob = LMIProblem(H=np.eye(3), g=-np.array([0.5, 1.0, 0.5]), margin=0.1)
>>> sol = solve_lmi_qp(prob, p, z0=np.array([1.0, 0.0, 1.0]))
>>> sol.status, np.round(sol.z, 6).tolist()   # [[0.5, 1], [1, 0.5]] (λ = −0.5, 1.5) moved onto λ_min = 0.1
('solved', [0.7, 0.6, 0.7])
>>> bool(np.linalg.eigvalsh(p.unvech(sol.z))[0] > 0.1)      # strictly inside the cone
True
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..results import Result
from .pattern import FreeEntries, mask_blocks
from .tolerances import TOLERANCES, InteriorPointTolerances

__all__ = ["LMIProblem", "LMISolution", "ConeBlock", "cone_blocks", "face_point", "lmi_newton_matrix", "solve_lmi_qp"]

_lapack = scipy.linalg.lapack
_dpotrf, _dpotrs, _dtrtri, _dsyev = _lapack.dpotrf, _lapack.dpotrs, _lapack.dtrtri, _lapack.dsyev


@dataclass(frozen=True, eq=False)
class LMIProblem:
    """min f(z) = ½ zᵀHz + gᵀz + ‖R z + q‖² s.t. E z = e, unvech(z) ⪰ ``margin`` I, lb ≤ z[box] ≤ ub
    (R, q optional; infinite bounds are dropped)."""

    H: np.ndarray
    g: np.ndarray
    margin: float
    R: np.ndarray | None = None
    q: np.ndarray | None = None
    E: np.ndarray | None = None
    e: np.ndarray | None = None
    box: np.ndarray | None = None
    lb: np.ndarray | None = None
    ub: np.ndarray | None = None

    def objective(self, z: np.ndarray) -> float:
        f = float(0.5 * z @ self.H @ z + self.g @ z)
        if self.R is not None:
            r = self.R @ z + self.q
            f += float(r @ r)
        return f

    def gradient(self, z: np.ndarray) -> np.ndarray:
        grad = self.H @ z + self.g
        if self.R is not None:
            grad += 2.0 * (self.R.T @ (self.R @ z + self.q))
        return grad

    def hessian(self) -> np.ndarray:
        return self.H if self.R is None else self.H + 2.0 * (self.R.T @ self.R)


@dataclass(frozen=True, eq=False)
class LMISolution(Result):
    """Result of :func:`solve_lmi_qp`.

    Attributes
    ----------
    z : ndarray
        The last iterate (strictly inside the cone and the bounds).
    y : ndarray
        Multipliers of E z = e.
    z_face : ndarray or None
        z moved onto the face that the iterate identifies as active (:func:`face_point`; None if none is): the
        interior-point iterate stops at a distance ~μ / Z from the face; the caller may take this point when its
        objective is not worse and it is admissible.
    status : str
        ``"solved"`` (gap and residuals within tolerance, or within ``acceptable`` times them when round-off
        stops the iteration), ``"max_iter"``, ``"time_limit"`` or ``"stalled"`` (the steps collapsed or the
        Newton system became singular before that: for an equality-constrained problem, the sign of an empty
        feasible set). ``z`` is the best iterate (smallest largest ratio of gap and residuals to their
        tolerances).
    iterations : int
    gap : float
        ⟨S, Z⟩ + sᵀw relative to |f(z)| (at least ``gap_floor``).
    primal_residual, dual_residual : float
        max |E z − e| relative to 1 + max |e|; the largest KKT stationarity residual times 1 + max |z|
        (its share in the objective error) relative to |f(z)|.
    message : str
    """

    z: np.ndarray
    y: np.ndarray
    z_face: np.ndarray | None
    status: str
    iterations: int
    gap: float
    primal_residual: float
    dual_residual: float
    message: str


def lmi_newton_matrix(p: FreeEntries, G: np.ndarray, Z: np.ndarray) -> np.ndarray:
    """M_kl = tr(E_k G E_l Z) over the free entries (G = S⁻¹): the HKM term 𝒜* sym(G 𝒜(Δz) Z) as a matrix.

    With E_k = e_a e_bᵀ + e_b e_aᵀ (E_k = e_a e_aᵀ on the diagonal) and G, Z symmetric,
    tr(E_k G E_l Z) = G_bc Z_ad + G_bd Z_ac + G_ac Z_bd + G_ad Z_bc for k = (a, b), l = (c, d), halved for each
    diagonal index: four vectorised gathers.

    Examples
    --------
    >>> p = FreeEntries(np.ones((3, 3), bool))
    >>> rng = np.random.default_rng(0)
    >>> G, Z = (lambda A: A @ A.T)(rng.normal(size=(3, 3))), (lambda A: A @ A.T)(rng.normal(size=(3, 3)))
    >>> Ek = [p.unvech(np.eye(p.n)[k]) for k in range(p.n)]
    >>> M_ref = np.array([[np.trace(a @ G @ b @ Z) for b in Ek] for a in Ek])
    >>> bool(np.allclose(lmi_newton_matrix(p, G, Z), M_ref))
    True
    """
    return ConeBlock(np.arange(p.m), np.arange(p.n), p).newton_matrix(G, Z)


class ConeBlock:
    """One LMI block: joints ``joints`` of K_θ, the entries ``entries`` of z in it, their local pattern ``p``."""

    def __init__(self, joints: np.ndarray, entries: np.ndarray, p: FreeEntries):
        self.joints, self.entries, self.p = joints, entries, p
        f = p.flat
        self.JI, self.IJ, self.JJ, self.II = f[("J", "I")], f[("I", "J")], f[("J", "J")], f[("I", "I")]
        h = np.where(p.diag, 0.5, 1.0)
        self.hh = np.outer(h, h)
        self.flat = None              # positions of the block in the n × n Newton matrix (set by _Cone)
        self.full = p.n == p.m * (p.m + 1) // 2     # every entry free (a block of a block-diagonal pattern)
        self.diag = np.arange(p.m) * (p.m + 1)

    def newton_matrix(self, G: np.ndarray, Z: np.ndarray) -> np.ndarray:
        # the terms G_bc Z_ad and G_ad Z_bc are transposes of each other (G, Z symmetric)
        Gf, Zf = G.ravel(), Z.ravel()
        T = Gf[self.JI] * Zf[self.IJ]
        M = Gf[self.JJ] * Zf[self.II]
        M += Gf[self.II] * Zf[self.JJ]
        M += T
        M += T.T
        M *= self.hh
        return M

    def matrix(self, zb: np.ndarray, margin: float) -> np.ndarray:
        """S = unvech(z_b) − margin I."""
        S = self.p.unvech(zb)
        S.ravel()[self.diag] -= margin
        return S


def cone_blocks(p: FreeEntries) -> tuple[list[ConeBlock], np.ndarray]:
    """The LMI blocks of the pattern (one per block of size ≥ 2 of a block-diagonal pattern, else one for all
    joints) and the entries of its 1×1 blocks (plain bounds z_k ≥ ε)."""
    mask = np.zeros((p.m, p.m), bool)
    mask[p.I, p.J] = mask[p.J, p.I] = True
    blocks = mask_blocks(mask)
    if blocks is None or len(blocks) == 1:
        return [ConeBlock(np.arange(p.m), np.arange(p.n), p)], np.zeros(0, int)
    pos = np.full((p.m, p.m), -1)
    pos[p.I, p.J] = np.arange(p.n)
    out, scalars = [], []
    for b in blocks:
        if b.size == 1:
            scalars.append(pos[b[0], b[0]])
            continue
        pb = FreeEntries(np.ones((b.size, b.size), bool))
        out.append(ConeBlock(b, pos[b[pb.I], b[pb.J]], pb))
    return out, np.array(scalars, int)


def _chol_inv(X: np.ndarray):
    """L⁻¹ for the lower Cholesky factor L of X, or None if X is not (numerically) positive definite."""
    L, info = _dpotrf(X, lower=1, clean=1)
    if info != 0:
        return None
    Li, info = _dtrtri(L, lower=1)
    return Li if info == 0 else None


def _max_step(Li: np.ndarray, D: np.ndarray) -> float:
    """Largest α with X + αD ⪰ 0 (X ≻ 0, Li = L⁻¹): −1/λ_min(L⁻¹ D L⁻ᵀ), inf if λ_min ≥ 0."""
    w = _dsyev(Li @ D @ Li.T, compute_v=0)[0]
    return math.inf if w[0] >= 0 else -1.0 / w[0]


def _max_step_vec(s: np.ndarray, ds: np.ndarray) -> float:
    neg = ds < 0
    return float((-s[neg] / ds[neg]).min()) if neg.any() else math.inf


class _Cone:
    """The constraint structure of a problem: the LMI blocks and the bounds, s = sgn ⊙ z[iv] − c > 0 (sgn = +1
    for a lower bound c, −1 for an upper bound −c)."""

    def __init__(self, prob: LMIProblem, p: FreeEntries):
        self.blocks, scalars = cone_blocks(p)
        n = self.n = p.n
        for b in self.blocks:
            b.flat = (b.entries[:, None] * n + b.entries[None, :]).ravel()
        self.single = len(self.blocks) == 1 and self.blocks[0].entries.size == n
        lo = np.full(n, -np.inf)
        hi = np.full(n, np.inf)
        if prob.box is not None:
            if prob.lb is not None:
                lo[prob.box] = prob.lb
            if prob.ub is not None:
                hi[prob.box] = prob.ub
        # in an LMI block a lower bound at or below the margin is implied (diag K ≥ λ_min > ε)
        lo[scalars] = np.maximum(lo[scalars], prob.margin)
        in_blocks = np.zeros(n, bool)
        for b in self.blocks:
            in_blocks[b.entries] = True
        lo[in_blocks & (lo <= prob.margin)] = -np.inf
        il, iu = np.nonzero(np.isfinite(lo))[0], np.nonzero(np.isfinite(hi))[0]
        self.iv = np.concatenate([il, iu])
        self.sgn = np.concatenate([np.ones(il.size), -np.ones(iu.size)])
        self.c = np.concatenate([lo[il], -hi[iu]])
        self.nu = sum(b.p.m for b in self.blocks) + self.iv.size

    def scatter(self, v: np.ndarray) -> np.ndarray:
        """Σ over the bounds of v at their entries (an n-vector; an entry may have two bounds)."""
        return np.bincount(self.iv, weights=v, minlength=self.n)


class _Iterate:
    """z, the block duals Z_b, the bound duals w and slacks s, y; with S_b, the inverse Cholesky factors of S_b
    and Z_b, and G_b = S_b⁻¹ (``inside`` False: not strictly inside the cone)."""

    def __init__(self, cone: _Cone, margin: float, z, Zs, w, y):
        self.z, self.Zs, self.w, self.y = z, Zs, w, y
        self.Ss = [b.matrix(z[b.entries], margin) for b in cone.blocks]
        self.LiS = [_chol_inv(S) for S in self.Ss]
        self.LiZ = [_chol_inv(Z) for Z in Zs]
        self.inside = all(L is not None for L in self.LiS) and all(L is not None for L in self.LiZ)
        self.Gs = [L.T @ L for L in self.LiS] if self.inside else None
        self.s = cone.sgn * z[cone.iv] - cone.c

    def complementarity(self) -> float:
        return sum(float(np.vdot(S, Z)) for S, Z in zip(self.Ss, self.Zs)) + float(self.s @ self.w)


class _Solver:
    """Mehrotra's predictor–corrector iteration on one :class:`LMIProblem` (see the module docstring)."""

    def __init__(self, prob: LMIProblem, p: FreeEntries, tol: InteriorPointTolerances):
        self.prob, self.p, self.tol = prob, p, tol
        self.cone = _Cone(prob, p)
        self.hessian = prob.hessian()
        self.ne = 0 if prob.E is None else prob.E.shape[0]

    def start(self, z0: np.ndarray) -> _Iterate | None:
        """Primal z0 (strictly feasible), duals on the central path at μ0 ~ the size of the gradient."""
        cone, prob = self.cone, self.prob
        probe = _Iterate(cone, prob.margin, z0, [np.eye(b.p.m) for b in cone.blocks], np.ones(cone.iv.size),
                         np.zeros(self.ne))
        if not probe.inside or (probe.s <= 0).any():
            return None
        grad = float(np.abs(prob.gradient(z0)).max())
        scale = max([float(np.abs(b.p.fro * G[b.p.I, b.p.J]).max()) for b, G in zip(cone.blocks, probe.Gs)]
                    + [float((1.0 / probe.s).max(initial=0.0))])
        mu0 = max(grad / max(scale, 1e-300), self.tol.min_start_mu)
        return _Iterate(cone, prob.margin, z0, [mu0 * G for G in probe.Gs], mu0 / probe.s, probe.y)

    def residuals(self, it: _Iterate):
        """(r_d, r_p): stationarity and the equality residual."""
        prob, cone = self.prob, self.cone
        r = prob.gradient(it.z) - cone.scatter(cone.sgn * it.w)
        for b, Z in zip(cone.blocks, it.Zs):
            r[b.entries] -= b.p.fro * Z[b.p.I, b.p.J]
        if self.ne:
            r += prob.E.T @ it.y
            return r, prob.E @ it.z - prob.e
        return r, np.zeros(0)

    def factorise(self, it: _Iterate):
        """Cholesky of H + M + D and of the Schur complement on E; None if either is not positive definite."""
        cone, prob = self.cone, self.prob
        if cone.single:
            N = self.hessian + cone.blocks[0].newton_matrix(it.Gs[0], it.Zs[0])
        else:
            N = self.hessian.copy()
            for b, G, Z in zip(cone.blocks, it.Gs, it.Zs):
                N.ravel()[b.flat] += b.newton_matrix(G, Z).ravel()
        N[np.diag_indices(cone.n)] += cone.scatter(it.w / it.s)
        LN, info = _dpotrf(N, lower=1, clean=1)
        if info != 0:
            return None
        if not self.ne:
            return LN, None, None
        NiEt = _dpotrs(LN, np.ascontiguousarray(prob.E.T), lower=1)[0]
        LY, info = _dpotrf(prob.E @ NiEt, lower=1, clean=1)
        return (LN, NiEt, LY) if info == 0 else None

    def direction(self, it: _Iterate, fac, r_d, r_p, sigma_mu: float, corr=None):
        """(Δz, ΔS_b, ΔZ_b, Δw, Δs, Δy) for the centring target σμ; ``corr``: Mehrotra's second-order terms."""
        cone, prob = self.cone, self.prob
        LN, NiEt, LY = fac
        Cs, cv = corr if corr is not None else ([0.0] * len(cone.blocks), 0.0)
        Rs = [sigma_mu * G - Z - C for G, Z, C in zip(it.Gs, it.Zs, Cs)]
        t = (sigma_mu - it.s * it.w - cv) / it.s
        rhs = cone.scatter(cone.sgn * t) - r_d
        for b, R in zip(cone.blocks, Rs):
            rhs[b.entries] += b.p.fro * R[b.p.I, b.p.J]
        dz = _dpotrs(LN, rhs, lower=1)[0]
        dy = np.zeros(0)
        if self.ne:
            dy = _dpotrs(LY, prob.E @ dz + r_p, lower=1)[0]
            dz = dz - NiEt @ dy
        dSs = [b.p.unvech(dz[b.entries]) for b in cone.blocks]
        dZs = []
        for R, G, dS, Z in zip(Rs, it.Gs, dSs, it.Zs):
            T = G @ dS @ Z
            dZs.append(R - 0.5 * (T + T.T))
        ds = cone.sgn * dz[cone.iv]
        return dz, dSs, dZs, t - it.w / it.s * ds, ds, dy

    def step_length(self, it: _Iterate, d) -> float:
        """Largest step keeping S, Z, the slacks and the bound duals positive."""
        _, dSs, dZs, dw, ds, _ = d
        a = min(_max_step_vec(it.s, ds), _max_step_vec(it.w, dw))
        for L, D in zip(it.LiS, dSs):
            a = min(a, _max_step(L, D))
        for L, D in zip(it.LiZ, dZs):
            a = min(a, _max_step(L, D))
        return a

    def step(self, it: _Iterate, r_d, r_p, mu: float) -> _Iterate | None:
        """One predictor–corrector step from ``it``; None if the Newton system is singular or the step collapses."""
        fac = self.factorise(it)
        if fac is None:
            return None
        # predictor (σ = 0), Mehrotra's centring σ = (μ_aff/μ)³, corrector with the second-order terms
        da = self.direction(it, fac, r_d, r_p, 0.0)
        a = min(1.0, self.step_length(it, da))
        _, dSs, dZs, dw, ds, _ = da
        mu_aff = (sum(float(np.vdot(S + a * dS, Z + a * dZ)) for S, dS, Z, dZ in zip(it.Ss, dSs, it.Zs, dZs))
                  + float((it.s + a * ds) @ (it.w + a * dw)))
        sigma = min(1.0, max(mu_aff / (mu * self.cone.nu), 0.0) ** 3)
        Cs = []
        for G, dS, dZ in zip(it.Gs, dSs, dZs):
            T = G @ dS @ dZ
            Cs.append(0.5 * (T + T.T))
        d = self.direction(it, fac, r_d, r_p, sigma * mu, (Cs, ds * dw))
        alpha = min(1.0, self.tol.step_fraction * self.step_length(it, d))
        if alpha < self.tol.min_step:
            return None
        dz, _, dZs, dw, _, dy = d
        new = _Iterate(self.cone, self.prob.margin, it.z + alpha * dz, [Z + alpha * dZ for Z, dZ in zip(it.Zs, dZs)],
                       it.w + alpha * dw, it.y + alpha * dy if self.ne else it.y)
        return new if new.inside else None


def face_point(cone: _Cone, it: _Iterate) -> np.ndarray | None:
    """The iterate moved onto its active face (a purification step), None if nothing is active.

    Near the solution S Z ≈ μ I: the eigenvalues s_j of S_b (eigenvectors v_j) that go to 0 keep a positive dual
    v_jᵀ Z_b v_j, the others have a dual going to 0. An eigenvalue is taken as active when s_j / ‖S‖ < v_jᵀ Z v_j /
    ‖Z‖ (scale free: S is in the units of z, Z in those of the objective), ‖·‖ the largest eigenvalue or slack
    (dual) over the blocks and the bounds. The active eigenvalues are set to a few ulps of ‖S_b‖ (S_b + Σ (t − s_j)
    v_j v_jᵀ, within the block, so in the pattern; not for a pattern that is not block-diagonal, where the
    change would leave it), then the bounds active by the same test are met exactly. The objective changes by
    ≈ −Σ s_j v_jᵀZv_j ≤ 0 to first order."""
    eig = [np.linalg.eigh(S) for S in it.Ss]
    duals = [np.einsum("ij,ik,kj->j", V, Z, V) for (_, V), Z in zip(eig, it.Zs)]
    s_scale = max([float(lam[-1]) for lam, _ in eig] + [float(it.s.max(initial=0.0))])
    z_scale = max([float(d.max()) for d in duals] + [float(it.w.max(initial=0.0))])
    if not (s_scale > 0 and z_scale > 0):
        return None
    z = it.z.copy()
    changed = False
    for b, (lam, V), dual in zip(cone.blocks, eig, duals):
        act = lam / s_scale < dual / z_scale
        if act.any() and b.full:
            t = 8.0 * np.finfo(float).eps * max(float(np.abs(lam).max()), 1.0)
            D = (V[:, act] * (t - lam[act])) @ V[:, act].T
            z[b.entries] += D[b.p.I, b.p.J]
            changed = True
    act = it.s / s_scale < it.w / z_scale
    if act.any():
        z[cone.iv[act]] = cone.sgn[act] * cone.c[act]
        changed = True
    return z if changed else None


def solve_lmi_qp(prob: LMIProblem, p: FreeEntries, z0: np.ndarray, tol: InteriorPointTolerances = TOLERANCES.sdp,
                 deadline: float = math.inf) -> LMISolution:
    """Solve ``prob`` (see :class:`LMIProblem`; the cone is that of the pattern of ``p``) from a strictly feasible
    z0 (unvech(z0) ≻ margin·I, strictly inside the bounds); E z0 = e is not required (infeasible start).

    A z0 outside the cone or the bounds gives status ``"stalled"`` with z = z0 (no exception).
    """
    solver = _Solver(prob, p, tol)
    z0 = np.asarray(z0, float)
    it = solver.start(z0)
    ne = solver.ne
    if it is None:
        return LMISolution(z=z0.copy(), y=np.zeros(ne), z_face=None, status="stalled", iterations=0, gap=math.inf,
                           primal_residual=math.inf, dual_residual=math.inf,
                           message="interior point: the start is not strictly inside the cone and the bounds")
    e_scale = 1.0 + (float(np.abs(prob.e).max(initial=0.0)) if ne else 0.0)
    status, k = "max_iter", 0
    best = None                   # (worst of the three measures, iterate, gap, primal, dual)
    for k in range(tol.max_iter + 1):
        r_d, r_p = solver.residuals(it)
        mu = it.complementarity() / solver.cone.nu
        f_scale = max(abs(prob.objective(it.z)), tol.gap_floor)
        gap = mu * solver.cone.nu / f_scale
        rd_n = float(np.abs(r_d).max()) * (1.0 + float(np.abs(it.z).max())) / f_scale
        rp_n = float(np.abs(r_p).max(initial=0.0)) / e_scale
        merit = max(gap / tol.gap, rd_n / tol.dual, rp_n / tol.primal)
        if best is None or merit < best[0]:
            best = (merit, it, gap, rp_n, rd_n)
        if merit <= 1.0:
            status = "solved"
            break
        if k == tol.max_iter:
            break
        if time.perf_counter() > deadline:
            status = "time_limit"
            break
        new = solver.step(it, r_d, r_p, mu)
        if new is None:
            # round-off near the end (the Newton matrix is singular to working precision): the best iterate,
            # accepted when it is within ``acceptable`` of the tolerances
            status = "solved" if best[0] <= tol.acceptable else "stalled"
            break
        it = new
    merit, it, gap, rp_n, rd_n = best
    return LMISolution(z=it.z, y=it.y, z_face=face_point(solver.cone, it), status=status, iterations=k, gap=gap, primal_residual=rp_n,
                       dual_residual=rd_n, message=f"interior point: {status} after {k} iterations (gap {gap:.2g}, "
                                                   f"primal {rp_n:.2g}, dual {rd_n:.2g})")
