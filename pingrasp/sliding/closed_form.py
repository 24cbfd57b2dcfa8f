"""Closed forms of single-contact sliding along one straight frame motion (thesis §5.2.6, eqs. 5.21–5.29).

Notation (unit surface of ``surfaces.py``): the load is ℓ = c ℓ̃ with c = μ f_n and ℓ̃ on the unit surface;
K̃ = K/c; the frame moves as r_e(U) = r_e(0) + U t̂ with U the distance travelled and t̂ a unit vector.

Sliding (eq. 5.21 with normality): ṙ = μ n(ℓ̃) with n the outward normal and the rate μ ≥ 0 fixed by the
consistency condition (ℓ̃ stays on the surface): with z = K̃ t̂ (constant c)

    dℓ̃/dU = z − μ K̃ n,   μ = nᵀz / (nᵀK̃n).                                           (A)

In the arc-length parameter this is eq. 5.21 with a constant Ξ (so eq. 5.26 holds in that parameter); the
frame's position as a function of arc length is what (A) adds. (A) has closed-form solutions:

* **normalised pursuit** — for the quadratic surfaces ℓ̃ᵀD₁ℓ̃ ≤ 1 with M = S K̃ S ∝ I (S = D₁^½): the point
  finger with an isotropic spring (D₁ = I, K = kI) and the soft finger with K = k·diag(1, 1, λ²). With
  y = Sℓ̃ on the unit sphere and ĉ = S⁻¹t̂/|S⁻¹t̂|, (A) reads y' = m(c − (yᵀc) y): y turns toward ĉ on a great
  circle, its angle α to ĉ obeying α' = −m|c| sin α, so

      tan(α/2) = tan(α₀/2) · exp(−m |S⁻¹t̂| U).

  For the point finger this is the classic pursuit curve (tractrix) of a disk dragged at the distance
  d = μ f_n / k behind the frame: tan(φ/2) = tan(φ₀/2) e^{−U/d}, φ the angle of the load to the motion.
* **planar anisotropic** — the point finger with any symmetric PD K: writing ℓ̃ = (cos θ, sin θ) and
  φ = θ − θ_t, (A) becomes φ' = −det K̃ sin φ / (eᵀK̃e), separable. With w = ln tan(|φ|/2), s = sgn φ₀ and
  K̃ in (t̂, t̂⊥) axes = [[k₁₁, k₁₂], [k₁₂, k₂₂]], β = (k₁₁ − k₂₂)/2:

      G(w) = k₁₁ w − 2β tanh w + 2 k₁₂ s sech w,     G(w(U)) = G(w₀) − det(K̃) U,

  G' = eᵀK̃e ∈ [λ_min, λ_max] > 0, solved for w by a safeguarded Newton iteration (vectorised over U).

Also: the onset of slip along a straight sticking segment for the quadratic surfaces (a quadratic in the
segment parameter), the μ_s → μ_k drop at a fixed frame (ℓ(σ) = exp(−K D₁ σ) ℓ₀: the normal D₁ℓ is linear
in ℓ), and the thesis's own approximation, eq. 5.26 with a constant Ξ (:func:`lti_solution`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["onset_quadratic", "drop_quadratic", "pursuit_normalized", "pursuit_planar", "is_normalized_isotropic",
           "planar_step", "lti_solution"]


def onset_quadratic(D1: np.ndarray, A: np.ndarray, B: np.ndarray, c0: float, dc: float,
                    u0: float = 0.0) -> float | None:
    """First u in [u0, 1] where the load ℓ(u) = A + uB reaches the surface √(ℓᵀD₁ℓ) = c0 + dc·u from inside.

    ``√(ℓᵀD₁ℓ) − c(u)`` is convex in u (a norm of an affine map minus an affine map), so when it is ≤ 0 at u0
    the exit is its largest root; the roots are those of the quadratic ℓᵀD₁ℓ − c² (c > 0). Returns None when
    there is no root in [u0, 1].

    Examples
    --------
    >>> onset_quadratic(np.ones(2), np.zeros(2), np.array([2.0, 0.0]), 1.0, 0.0)   # |2u| = 1
    0.5
    """
    a = float(B @ (D1 * B)) - dc * dc
    b = 2.0 * (float(A @ (D1 * B)) - c0 * dc)
    cc = float(A @ (D1 * A)) - c0 * c0
    scale = max(abs(a), abs(b), abs(cc), 1e-300)
    if abs(a) <= 1e-14 * scale:
        roots = [-cc / b] if abs(b) > 1e-14 * scale else []
    else:
        disc = b * b - 4.0 * a * cc
        if disc < 0.0:
            if disc < -1e-12 * b * b - 1e-300:
                return None
            disc = 0.0
        q = -0.5 * (b + np.copysign(np.sqrt(disc), b))
        roots = [q / a] + ([cc / q] if q != 0.0 else [])
    tol = 1e-12
    good = [min(max(r, u0), 1.0) for r in roots if u0 - tol <= r <= 1.0 + tol]
    return float(max(good)) if good else None


def drop_quadratic(D1: np.ndarray, K: np.ndarray, l0: np.ndarray, c_end: float) -> np.ndarray:
    """The load after sliding at a fixed frame until √(ℓᵀD₁ℓ) = c_end (the μ_s → μ_k drop, SPEC §7).

    Normality with a fixed frame: ṙ ∥ D₁ℓ and dℓ = −K dr, so ℓ(σ) = exp(−K D₁ σ) ℓ₀. With S = D₁^½ and
    y = Sℓ: y(σ) = exp(−Mσ) y₀, M = S K S (symmetric PD); |y(σ)|² = Σ aᵢ² e^{−2Λᵢσ} is convex and
    decreasing, so Newton's method from σ = 0 converges monotonically.

    Examples
    --------
    >>> drop_quadratic(np.ones(2), 85.0 * np.eye(2), np.array([0.0, -1.125]), 0.9175)   # radial
    array([ 0.    , -0.9175])
    """
    S = np.sqrt(D1)
    y0 = S * l0
    if y0 @ y0 <= c_end * c_end:
        return np.array(l0, dtype=float)
    lam, Q = np.linalg.eigh(S[:, None] * K * S[None, :])
    a2 = (Q.T @ y0) ** 2
    sig = 0.0
    for _ in range(200):
        e = np.exp(-2.0 * lam * sig)
        h = a2 @ e - c_end * c_end
        dh = -2.0 * (lam * a2) @ e
        step = -h / dh
        sig += step
        if abs(step) <= 1e-15 * max(sig, 1e-300):
            break
    y = Q @ (np.exp(-lam * sig) * (Q.T @ y0))
    y *= c_end / np.linalg.norm(y)                        # on the surface to rounding
    return y / S


def is_normalized_isotropic(D1: np.ndarray, K: np.ndarray, rtol: float = 1e-12) -> bool:
    """True when S K S ∝ I (S = D₁^½): the normalised-pursuit closed form applies."""
    S = np.sqrt(D1)
    M = S[:, None] * K * S[None, :]
    m = np.trace(M) / len(D1)
    return bool(np.abs(M - m * np.eye(len(D1))).max() <= rtol * abs(m))


def pursuit_normalized(D1: np.ndarray, Kt: np.ndarray, t: np.ndarray, lt0: np.ndarray,
                       U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit-surface loads ℓ̃(U) (n, k) of the normalised pursuit (module docstring) and the slip rates dr/dU
    (n, k) = (yᵀc) S y; K̃ = ``Kt`` with S K̃ S = m I, ``lt0`` on the surface with the frame pushing."""
    S = np.sqrt(D1)
    m = float(np.trace(S[:, None] * Kt * S[None, :])) / len(D1)
    cvec = t / S
    cn = np.linalg.norm(cvec)
    chat = cvec / cn
    y0 = S * lt0
    y0 = y0 / np.linalg.norm(y0)
    ca = float(y0 @ chat)
    w = y0 - ca * chat
    sa = np.linalg.norm(w)
    U = np.asarray(U, dtype=float)
    if sa <= 1e-300:
        what, a0 = np.zeros_like(chat), 0.0
    else:
        what, a0 = w / sa, np.arctan2(sa, ca)
    q = np.tan(0.5 * a0) * np.exp(-m * cn * U)                # q = tan(α/2)
    q2 = q * q
    ca = (1.0 - q2) / (1.0 + q2)
    sa = 2.0 * q / (1.0 + q2)
    k = len(D1)
    lt, rate = np.empty((U.size, k)), np.empty((U.size, k))
    cc = cn * ca
    for i in range(k):                                        # column by column (see surfaces.scale_rows)
        y = ca * chat[i] + sa * what[i]
        np.divide(y, S[i], out=lt[:, i])
        np.multiply(cc, y * S[i], out=rate[:, i])
    return lt, rate


def pursuit_planar(Kt: np.ndarray, t: np.ndarray, lt0: np.ndarray,
                   U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit-circle loads ℓ̃(U) (n, 2) for a point finger with any symmetric PD K̃ = ``Kt`` (module docstring)
    and the slip rates dr/dU = (eᵀK̃t̂ / eᵀK̃e) e; ``lt0`` on the circle with the frame pushing."""
    U = np.asarray(U, dtype=float)
    th_t = np.arctan2(t[1], t[0])
    phi0 = float(np.arctan2(t[0] * lt0[1] - t[1] * lt0[0], t[0] * lt0[0] + t[1] * lt0[1]))
    R = np.array([[t[0], -t[1]], [t[1], t[0]]])
    Kr = R.T @ Kt @ R
    k11, k22, k12 = Kr[0, 0], Kr[1, 1], Kr[0, 1]
    if phi0 == 0.0:
        phi = np.zeros_like(U)
    else:
        beta, s = 0.5 * (k11 - k22), np.sign(phi0)
        det = k11 * k22 - k12 * k12
        ev = np.linalg.eigvalsh(Kr)

        def G(w):
            return k11 * w - 2.0 * beta * np.tanh(w) + 2.0 * k12 * s / np.cosh(w)

        w0 = np.log(np.tan(0.5 * abs(phi0)))
        drop = det * U
        target = G(w0) - drop
        lo, hi = w0 - drop / ev[0], w0 - drop / ev[1] + 0.0 * U    # G' ∈ [λmin, λmax] brackets w
        w = np.clip(w0 - drop / k11, lo, hi)
        for _ in range(100):
            sech = 1.0 / np.cosh(w)
            g = G(w) - target
            lo = np.where(g < 0, w, lo)
            hi = np.where(g > 0, w, hi)
            gp = k11 - 2.0 * beta * sech * sech - 2.0 * k12 * s * sech * np.tanh(w)
            wn = w - g / gp
            wn = np.where((wn < lo) | (wn > hi), 0.5 * (lo + hi), wn)
            done = np.abs(wn - w) <= 1e-15 * (1.0 + np.abs(w))
            w = wn
            if done.all():
                break
        phi = s * 2.0 * np.arctan(np.exp(w))
    cp, sp = np.cos(phi), np.sin(phi)
    ct, st = np.cos(th_t), np.sin(th_t)
    e, rate = np.empty((U.size, 2)), np.empty((U.size, 2))
    e[:, 0] = ct * cp - st * sp
    e[:, 1] = st * cp + ct * sp
    mu = (k11 * cp + k12 * sp) / (k11 * cp * cp + 2.0 * k12 * cp * sp + k22 * sp * sp)
    np.multiply(mu, e[:, 0], out=rate[:, 0])
    np.multiply(mu, e[:, 1], out=rate[:, 1])
    return e, rate


def planar_step(k11: float, k22: float, k12: float, lmin: float, lmax: float, phi0: float, U: float) -> float:
    """Scalar :func:`pursuit_planar` for one segment: the load angle φ to the motion after a distance U, from
    φ₀, with K̃ = [[k11, k12], [k12, k22]] in (t̂, t̂⊥) axes (eigenvalues ``lmin``, ``lmax``). For the
    isotropic case (k12 = 0, k11 = k22 = k) this is tan(φ/2) = tan(φ₀/2) e^{−kU} in closed form.

    Examples
    --------
    >>> phi = planar_step(2.0, 2.0, 0.0, 2.0, 2.0, 1.0, 0.5)
    >>> bool(abs(math.tan(phi / 2) - math.tan(0.5) * math.exp(-1.0)) < 1e-15)
    True
    """
    if phi0 == 0.0 or U == 0.0:
        return phi0
    if k12 == 0.0 and k11 == k22:
        return 2.0 * math.atan(math.tan(0.5 * phi0) * math.exp(-k11 * U))
    s = 1.0 if phi0 > 0 else -1.0
    beta = 0.5 * (k11 - k22)
    drop = (k11 * k22 - k12 * k12) * U
    w0 = math.log(math.tan(0.5 * abs(phi0)))
    target = k11 * w0 - 2.0 * beta * math.tanh(w0) + 2.0 * k12 * s / math.cosh(w0) - drop
    lo, hi = w0 - drop / lmin, w0 - drop / lmax
    w = min(max(w0 - drop / k11, lo), hi)
    for _ in range(100):
        sech = 1.0 / math.cosh(w)
        th = math.tanh(w)
        g = k11 * w - 2.0 * beta * th + 2.0 * k12 * s * sech - target
        if g < 0:
            lo = w
        elif g > 0:
            hi = w
        wn = w - g / (k11 - 2.0 * beta * sech * sech - 2.0 * k12 * s * sech * th)
        if not lo <= wn <= hi:
            wn = 0.5 * (lo + hi)
        if abs(wn - w) <= 1e-15 * (1.0 + abs(w)):
            w = wn
            break
        w = wn
    return s * 2.0 * math.atan(math.exp(w))


def lti_solution(xi, r0, tau, r_e) -> np.ndarray:
    """The thesis's approximate solution, eq. 5.26: dr/dτ + Ξ r = Ξ r_e(τ) with a **constant** Ξ.

    ``xi``: a number or a symmetric (k, k) matrix (Ξ = K / (μ f_n dτ/ds), eq. 5.21, taken constant as the
    thesis does in eqs. 5.28–5.29); ``r0``: r at ``tau[0]``; ``tau`` (n,) increasing; ``r_e`` (n, k) samples,
    taken as linear between samples. The integral is exact for that input (first-order hold):
    with e = r − r_e, e(τ+h) = e^{−Ξh} e(τ) − Ξ⁻¹(I − e^{−Ξh}) ṙ_e.

    Examples
    --------
    >>> tau = np.linspace(0.0, 5.0, 6)
    >>> r = lti_solution(2.0, [0.0], tau, tau[:, None])       # ramp input: r → τ − 1/ξ
    >>> bool(abs(r[-1, 0] - (5.0 - 0.5 + 0.5 * np.exp(-10.0))) < 1e-12)
    True
    """
    tau = np.asarray(tau, dtype=float)
    r_e = np.asarray(r_e, dtype=float)
    k = r_e.shape[1]
    Xi = np.asarray(xi, dtype=float) * (np.eye(k) if np.ndim(xi) == 0 else 1.0)
    lam, Q = np.linalg.eigh(0.5 * (Xi + Xi.T))
    out = np.empty_like(r_e)
    out[0] = r0
    e = Q.T @ (np.asarray(r0, dtype=float) - r_e[0])
    for i in range(len(tau) - 1):
        h = tau[i + 1] - tau[i]
        v = Q.T @ ((r_e[i + 1] - r_e[i]) / h) if h > 0 else np.zeros(k)
        ex = np.exp(-lam * h)
        e = ex * e - (-np.expm1(-lam * h)) / lam * v
        out[i + 1] = r_e[i + 1] + Q @ e
    return out
