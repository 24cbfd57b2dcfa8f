"""Long reference paths for :func:`pingrasp.slide_finger`: straight runs merged, the samples filled in bulk.

The simulation of ``slide_finger`` (:class:`pingrasp.sliding.surface_flow.FlowRun`) works segment by segment: a
sliding stretch is integrated (twice, for the error estimate) and restored onto the surface at every segment's
end. On a densely sampled path (a servo trajectory recorded at 1 kHz, a line cut into 10⁵ samples) this costs
some 25 evaluations of the finger's kinematics per sample, about 0.3 ms each: the 50,000-evaluation budget ends
after a few thousand samples. Yet the motion is rate-independent (quasistatic: every rate in eq. (1) of
``surface_flow`` and in eq. 5.21 is linear in dθ_r/dτ), so samples lying on one straight line in the reference
space carry no information beyond the line's ends. Hence:

* :func:`merged_vertices` keeps the samples where the reference turns or pauses (and the ends); the samples
  between two kept ones lie on their chord (to 1e-10 of its length) in increasing order, and their position
  along it is their fraction u of the merged segment;
* :class:`DenseFlowRun` runs the unchanged state machine on the merged path and keeps the dense output of each
  sliding stretch's integration (LSODA's interpolant, within the integration's tolerance);
* :func:`fill_samples` gives every sample its state: the merged vertices' from the run, a sticking sample the held
  state (the joints do not move while a three-joint finger or a Cartesian-controlled one sticks), a sliding one
  the stretch's interpolant, put back onto the surface and onto the kinetic friction cone by the same two
  corrections as ``FlowRun.restore`` (the least joint change to the surface; a step along the slip direction
  to Φ_k = 0), vectorised over the samples with :class:`FingerBatch`.

A path with no straight runs (every sample a turn) keeps every sample and costs what it did.
"""

from __future__ import annotations

import numpy as np

from ..errors import SingularConfigurationError, URDFError
from ..hand.chain_kinematics import ChainKinematics
from .surface_flow import FlowRun

__all__ = ["FingerBatch", "merged_vertices", "DenseFlowRun", "fill_samples", "batch_gap_normal",
           "joint_loads", "slip_rates", "inv3", "sample_position"]

#: Two consecutive reference steps continue one straight run when their unit directions differ by less than this.
_TURN = 1e-9
#: A merged run's samples lie on its chord to this fraction of its length.
_CHORD_RTOL = 1e-10


class FingerBatch:
    """x(θ) (N, 3), J(θ) (N, 3, m) and ∂J/∂θ (N, 3, m, m) of a :class:`~pingrasp.sliding.finger.FingerKinematics`
    for a stack of configurations θ (N, m): vectorised (:class:`~pingrasp.hand.chain_kinematics.ChainKinematics`,
    the point Hessians of its docstring) on open chains, checked against the Pinocchio path at construction; a
    loop over the Pinocchio path on hands with closed loops or non-1-DoF joints.

    Examples
    --------
    >>> import numpy as np, pingrasp as pg
    >>> from pingrasp.sliding.finger import FingerKinematics
    >>> kin = FingerKinematics(pg.Hand.load("jpl"), "f1")
    >>> fb = FingerBatch(kin)
    >>> th = np.array([[0.0, 0.2, 0.9], [0.1, 0.3, 0.8]])
    >>> x, J, dJ = fb(th, second_order=True)
    >>> fb.vectorised, bool(np.allclose(J[1], kin(th[1])[1], atol=1e-12))
    (True, True)
    """

    def __init__(self, kin):
        self.kin, self.ck = kin, None
        hand = kin.hand
        if hand.loops:
            return
        try:
            ck = ChainKinematics(hand.model, [kin.joint_id])
        except URDFError:
            return
        self.offset = np.array(kin.placement.translation, dtype=float)
        # tangent columns of the chain as functions of the finger's joints: 1 (actuated) or the multiplier (mimic)
        self.S = np.array(hand.actuation_matrix)[ck.v_index][:, kin.cols]
        self.identity = self.S.shape[0] == self.S.shape[1] and np.array_equal(self.S, np.eye(self.S.shape[0]))
        values = hand.default_values()
        values[hand.actuated_v] = kin.base
        self.values0, self.finger_v = values, np.asarray(hand.actuated_v)[kin.cols]
        self.ck = ck
        probe = kin.base[kin.cols] + 0.1 * np.arange(1, kin.m + 1)
        try:
            ref = kin(probe, second_order=True)
        except SingularConfigurationError:      # a singular probe: keep the loop, which is always right
            self.ck = None
            return
        x, J, dJ = (a[0] for a in self(probe[None], second_order=True))
        scale = max(float(np.abs(ref[1]).max()), 1e-12)
        if not (np.abs(x - ref[0]).max() <= 1e-10 * max(1.0, float(np.abs(ref[0]).max()))
                and np.abs(J - ref[1]).max() <= 1e-10 * scale and np.abs(dJ - ref[2]).max() <= 1e-9 * scale):
            self.ck = None

    @property
    def vectorised(self) -> bool:
        return self.ck is not None

    def __call__(self, theta, second_order: bool = False):
        theta = np.atleast_2d(np.asarray(theta, dtype=float))
        if self.ck is None:
            out = [self.kin(t, second_order) for t in theta]
            x, J = np.array([o[0] for o in out]), np.array([o[1] for o in out])
            return x, J, (np.array([o[2] for o in out]) if second_order else None)
        hand, ck = self.kin.hand, self.ck
        values = np.broadcast_to(self.values0, (theta.shape[0], self.values0.size)).copy()
        values[:, self.finger_v] = theta
        hand.mimic.apply(values)
        fk = ck.forward(values[:, ck.v_index])
        x, Jq = ck.point(fk, self.kin.joint_id, self.offset)
        J = Jq[:, :3] @ self.S
        dJ = None
        if second_order:                         # ∂²x/∂θ_j∂θ_k = Sᵀ (∂²x/∂q∂q) S (the mimic map is linear)
            H = ck.point_hessians(Jq, ck.precedes)
            dJ = H if self.identity else self.S.T @ H @ self.S
        return x, J, dJ


def merged_vertices(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The samples to keep of a piecewise-linear path (N, d) and every sample's fraction along its merged segment.

    Returns ``(keep, u)``: ``keep`` the kept sample indices (the ends, the turns, both ends of a pause); ``u`` (N,)
    the fraction of each sample along the merged segment that ends at or after it (0 at its start, 1 at the kept
    sample that ends it; kept samples have 0, except the last, 1).

    >>> P = np.array([[0.0, 0], [1, 0], [2, 0], [4, 0], [4, 1], [4, 1], [4, 3]])
    >>> keep, u = merged_vertices(P)
    >>> keep.tolist(), u.round(3).tolist()
    ([0, 3, 4, 5, 6], [0.0, 0.25, 0.5, 0.0, 0.0, 0.0, 1.0])
    """
    P = np.asarray(points, dtype=float)
    N = P.shape[0]
    if N <= 2:
        return np.arange(N), np.arange(N, dtype=float)
    d = np.diff(P, axis=0)
    L = np.linalg.norm(d, axis=1)
    pause = L <= 0
    e = d / np.where(pause, 1.0, L)[:, None]
    keep = np.zeros(N, dtype=bool)
    keep[[0, -1]] = True
    # a turn smaller than the samples' own rounding is none: a step of length L between samples of size |P| has
    # its direction rounded by ~eps|P|/L (finely sampled straight lines would otherwise keep every sample)
    Lmin = np.maximum(np.minimum(L[1:], L[:-1]), 1e-300)
    turn_tol = _TURN + 16 * np.finfo(float).eps * np.abs(P).max() / Lmin
    keep[1:-1] = pause[1:] | pause[:-1] | (np.linalg.norm(e[1:] - e[:-1], axis=1) > turn_tol)
    kept = _split_bent_runs(P, np.flatnonzero(keep))
    return kept, _fractions(P, kept)


def _fractions(P, kept):
    """u of every sample along its merged segment (module docstring)."""
    N = P.shape[0]
    run = np.clip(np.searchsorted(kept, np.arange(N), side="right") - 1, 0, len(kept) - 2)
    a, b = kept[run], kept[run + 1]
    D = P[b] - P[a]
    DD = np.einsum("ij,ij->i", D, D)
    u = np.einsum("ij,ij->i", P - P[a], D) / np.where(DD > 0, DD, 1.0)
    u[DD <= 0] = 0.0
    u[kept] = 0.0
    u[-1] = 1.0
    return u


def _split_bent_runs(P, kept):
    """Split the merged runs whose samples leave their chord (a slow turn under the local test) or go back along
    it, at the farthest sample, until every run is straight (module docstring)."""
    kept = list(kept)
    while True:
        k = np.asarray(kept)
        u = _fractions(P, k)
        run = np.clip(np.searchsorted(k, np.arange(P.shape[0]), side="right") - 1, 0, len(k) - 2)
        a, b = k[run], k[run + 1]
        D = P[b] - P[a]
        off = np.linalg.norm(P - P[a] - u[:, None] * D, axis=1)
        bad = off > _CHORD_RTOL * np.linalg.norm(D, axis=1)
        step = np.diff(u)
        back = np.zeros(P.shape[0], dtype=bool)
        back[1:] = (step < 0) & ~np.isin(np.arange(1, P.shape[0]), k)
        bad |= back
        bad[k] = False
        if not bad.any():
            return k
        new = set()
        for r in np.unique(run[bad]):
            lo, hi = k[r], k[r + 1]
            new.add(lo + 1 + int(np.argmax(off[lo + 1:hi] + back[lo + 1:hi])))
        kept = sorted(set(kept) | new)


class DenseFlowRun(FlowRun):
    """:class:`FlowRun` that keeps each sliding stretch: ``stretches`` holds (segment, u0, u_end, interpolant,
    error estimate) of every moving stretch integrated (its fine integration's dense output)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.stretches, self._fine = [], None

    def wants_dense_output(self, moving: bool, rtol: float) -> bool:
        """The fine moving integration keeps its dense output (the coarse error estimate does not)."""
        return moving and rtol == self.tol

    def keep_dense_output(self, sol) -> None:
        self._fine = sol

    def slide_until(self, y, seg, u0, mu_of=None, moving=True):
        self._fine = None
        out = super().slide_until(y, seg, u0, mu_of, moving)
        if moving and self._fine is not None and out[1] != "failed" and self._fine.sol is not None:
            self.stretches.append((seg, float(u0), float(out[0]), self._fine.sol, float(out[3])))
        return out


def batch_gap_normal(geo, x):
    """Gap (N,) and normal into the object (N, 3) of a :class:`~pingrasp.sliding.surface_flow.Geometry` at points
    x (N, 3) (``Geometry.gap`` and ``Geometry.normal``, vectorised)."""
    if geo.kind == "plane":
        return -(x - geo.p) @ geo.n0, np.broadcast_to(geo.n0, x.shape)
    v = geo.c - x
    r = np.linalg.norm(v, axis=1)
    return r - geo.R, v / r[:, None]


def inv3(A: np.ndarray) -> np.ndarray:
    """Inverses of a stack of 3 × 3 matrices (N, 3, 3) by their adjugates, entry by entry (numpy's batched
    ``inv`` on 3 × 3 blocks is some 10× slower).

    >>> A = np.array([[[2.0, 1, 0], [0, 1, 0], [1, 0, 3]]])
    >>> bool(np.allclose(inv3(A)[0] @ A[0], np.eye(3)))
    True
    """
    a = [[A[:, i, k] for k in range(3)] for i in range(3)]
    C = [[a[(i + 1) % 3][(k + 1) % 3] * a[(i + 2) % 3][(k + 2) % 3]
          - a[(i + 1) % 3][(k + 2) % 3] * a[(i + 2) % 3][(k + 1) % 3] for k in range(3)] for i in range(3)]
    det = a[0][0] * C[0][0] + a[0][1] * C[0][1] + a[0][2] * C[0][2]
    out = np.empty_like(A)
    for i in range(3):
        for k in range(3):
            out[:, i, k] = C[k][i] / det
    return out


def _matvec(M, v):
    return np.einsum("nij,nj->ni", M, v)


def joint_loads(J, K, refs, theta):
    """Force f (N, 3) with Jᵀ f = K_θ (θ_r − θ) in the least-squares sense (``JointLaw.at``) and the torque."""
    tau = (refs - theta) @ K.T
    if J.shape[-1] == 3:
        return _matvec(inv3(J).swapaxes(-1, -2), tau), tau
    JJ = J @ J.swapaxes(-1, -2)
    return np.linalg.solve(JJ, (J @ tau[..., None]))[..., 0], tau


def slip_rates(f, n, J, dJ, dw_e, K_c, kappa, mu):
    """(Φ, slip direction ν̄ (N, 3), num, den, c = ∂Φ/∂f, K_x) of eq. (2) of ``surface_flow`` for a point contact
    on the circle,
    three joints: K_x = J⁻ᵀ (K_θ + G) J⁻¹ with G = Σ_a f_a ∂²x_a/∂θ² (joint control, ``K_c`` the (m, m) K_θ and
    ``dJ`` given) or the constant ``K_c`` (Cartesian control, ``dJ`` None)."""
    f_n = np.einsum("ij,ij->i", f, n)
    f_t = f - f_n[:, None] * n
    ft = np.linalg.norm(f_t, axis=1)
    nu = f_t / np.where(ft > 1e-300, ft, 1.0)[:, None]
    c = nu - mu * n
    if dJ is None:
        Kx = np.broadcast_to(K_c, (f.shape[0], 3, 3))
    else:
        G = np.einsum("na,najk->njk", f, dJ)
        Jinv = inv3(J)
        Kx = Jinv.swapaxes(-1, -2) @ (K_c + 0.5 * (G + G.swapaxes(-1, -2))) @ Jinv
    num = np.einsum("ij,ij->i", c, dw_e)
    den = np.einsum("ni,nij,nj->n", c, Kx, nu) - kappa * (f_n + mu * np.einsum("ij,ij->i", f_t, nu))
    return ft - mu * f_n, nu, num, den, c, Kx


def fill_samples(run, kept, u, interior, N):
    """Every sample's (θ, sliding, slip twist, error) from a :class:`DenseFlowRun` on the merged path (module
    docstring). ``interior(idx, theta)`` -> (θ, twist) restores the interpolated sliding states (M, m) of samples
    ``idx`` onto the surface and the kinetic cone and gives their twists. The merged vertices' twists, per merged
    segment, are scaled to their last sample's step (the rates are linear in it). Samples after the point the
    run reached are NaN."""
    m, k = len(run.rows[0][0]), len(run.rows[0][2])
    th, T = np.full((N, m), np.nan), np.full((N, k), np.nan)
    S, E = np.zeros(N, dtype=bool), np.full(N, np.nan)
    seg = np.clip(np.searchsorted(kept, np.arange(N), side="right") - 1, 0, max(len(kept) - 2, 0))
    tau = seg + u
    tau[kept] = np.arange(len(kept), dtype=float)
    reached = len(run.rows) - 1
    # sticking samples hold the state of the last sample or stick event before them
    anchors = [(float(k), r[0]) for k, r in enumerate(run.rows)] + [
        (e.index + e.u, e.y) for e in run.events if e.kind == "stick"]
    anchors.sort(key=lambda a: a[0])
    a_tau = np.array([a[0] for a in anchors])
    a_y = np.array([a[1] for a in anchors])
    last = max([reached] + [e.index + e.u for e in run.events])
    ok = tau <= last
    pick = np.clip(np.searchsorted(a_tau, tau, side="right") - 1, 0, len(anchors) - 1)
    th[ok] = a_y[pick[ok]]
    slide_idx, slide_y, slide_err = [], [], []
    for s, u0, u1, interp, err in run.stretches:
        inside = np.flatnonzero((seg == s) & (u > u0) & (u <= u1))
        inside = inside[~np.isin(inside, kept)]
        if inside.size:
            slide_idx.append(inside)
            slide_y.append(interp(u[inside]).T)
            slide_err.append(np.full(inside.size, err))
    if slide_idx:
        idx = np.concatenate(slide_idx)
        th[idx], T[idx] = interior(idx, np.concatenate(slide_y))
        S[idx], E[idx] = True, np.concatenate(slide_err)
    E[ok & ~S] = 0.0
    T[ok & ~S] = 0.0
    for j, (y, sl, tw, err) in enumerate(run.rows):
        i = kept[j]
        th[i], S[i], E[i] = y, sl, err
        T[i] = tw * (1.0 - u[i - 1] if i > 0 and i - 1 != kept[j - 1] else 1.0)
    return th, S, T, E


def sample_position(kept, u, seg: int, frac: float) -> tuple[int, float]:
    """(sample segment, fraction) of the point at fraction ``frac`` of merged segment ``seg``.

    >>> keep, u = merged_vertices(np.array([[0.0], [1.0], [3.0], [4.0]]))
    >>> sample_position(keep, u, 0, 0.5)
    (1, 0.5)
    """
    if len(kept) < 2:
        return int(seg), float(frac)
    a, b = int(kept[seg]), int(kept[seg + 1])
    t = np.array(u[a:b + 1], dtype=float)
    t[0], t[-1] = 0.0, 1.0
    i = min(max(int(np.searchsorted(t, frac, side="right")) - 1, 0), b - a - 1)
    w = (frac - t[i]) / (t[i + 1] - t[i]) if t[i + 1] > t[i] else 0.0
    return a + i, float(min(max(w, 0.0), 1.0))
