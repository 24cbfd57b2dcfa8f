"""Closed kinematic loops: the constraint, and one batched solver for the passive joints.

A loop closure declares that the origins of two frames coincide: ``r(q) = P (p_a(q) − p_b(q)) = 0`` in world
coordinates, with ``P`` (k×3) the k independent directions (k = the loop's passive joints), chosen once at the
reference configuration from the SVD of ∂(p_a − p_b)/∂ψ (the xy rows for a planar loop). The passive joints ψ
carry no spring and follow the actuated ones.

**Branch.** A loop has several assembly modes. pingrasp keeps the one of each loop's ``reference`` values:
a solution counts only if, for every loop on its own, ``sign det(∂r_l/∂ψ_l)`` equals that loop's sign at the
reference (comparing the product over loops would let two flipped loops pass). Solutions on another branch are
retried by continuation from the reference.

:class:`LoopSolver` solves many configurations at once (damped Newton over an (N, n) array with batched
residuals and k×k solves; continuation from the reference for the points where Newton fails; for large
batches, seeding from the nearest assembled configuration). :meth:`pingrasp.Hand.configuration` calls it with
N = 1, the workspace maps with N in the thousands. It holds no state between calls: seeds are arguments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .chain_kinematics import ChainKinematics

__all__ = ["LoopClosure", "LoopSolver", "wrap_angle", "small_det", "small_solve", "singular_value_ratio"]


@dataclass(frozen=True)
class LoopClosure:
    """A loop-closure constraint (module docstring): frames ``frame_a`` and ``frame_b`` (Pinocchio frame ids)
    coincide; ``passive_v`` are the tangent indices of the passive joints; ``projection`` is P (k×3)."""

    name: str
    frame_a: int
    frame_b: int
    actuated: tuple
    passive: tuple
    passive_v: np.ndarray
    reference: np.ndarray
    projection: np.ndarray


def wrap_angle(x):
    """Angles wrapped to [−π, π)."""
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


# Batched LAPACK calls cost ~1 µs per tiny matrix: closed forms for the 1×1 and 2×2 loop systems.
def small_det(A: np.ndarray) -> np.ndarray:
    """Determinants of a stack (N, k, k)."""
    k = A.shape[-1]
    if k == 1:
        return A[:, 0, 0].copy()
    if k == 2:
        return A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
    return np.linalg.det(A)


def small_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve A x = b for stacks A (N, k, k), b (N, k) or (N, k, c); A must be non-singular."""
    k = A.shape[-1]
    vec = b.ndim == 2
    bb = b[..., None] if vec else b
    if k == 1:
        x = bb / A[:, :1, :1]
    elif k == 2:
        d = small_det(A)[:, None]
        x = np.stack([A[:, 1, 1, None] * bb[:, 0] - A[:, 0, 1, None] * bb[:, 1],
                      A[:, 0, 0, None] * bb[:, 1] - A[:, 1, 0, None] * bb[:, 0]], axis=1) / d[:, None]
    else:
        x = np.linalg.solve(A, bb)
    return x[..., 0] if vec else x


def singular_value_ratio(A: np.ndarray) -> np.ndarray:
    """σ_min/σ_max of each matrix of a stack (N, k, k) (closed form for 1×1 and 2×2)."""
    k = A.shape[-1]
    if k == 1:
        return np.ones(A.shape[0])
    if k == 2:
        f2 = (A ** 2).sum(axis=(1, 2))
        d = np.abs(small_det(A))
        disc = np.sqrt(np.maximum(f2 ** 2 - 4 * d ** 2, 0.0))
        smax2 = 0.5 * (f2 + disc)
        return np.sqrt(np.where(smax2 > 0, d ** 2 / np.maximum(smax2, 1e-300) ** 2, 0.0))
    s = np.linalg.svd(A, compute_uv=False)
    return s[:, -1] / np.maximum(s[:, 0], 1e-300)


def _nearest(points: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Index of the nearest row of ``points`` for each row of ``queries`` (k-d tree)."""
    from scipy.spatial import cKDTree

    return cKDTree(points).query(queries)[1]


#: Residual (m) below which Newton stops, and at which a point counts as assembled.
NEWTON_TOL, ASSEMBLED_TOL = 1e-13, 1e-10
#: Smallest σ_min/σ_max of ∂r/∂ψ for which the passive joints are determined by the actuated ones.
SINGULAR_RATIO = 1e-8
#: Newton steps are capped at this norm (rad) so that Newton does not jump branches.
MAX_STEP = 0.5


class LoopSolver:
    """Solves the passive joints of all loops of a model for batches of configurations (module docstring).

    Parameters
    ----------
    model : pin.Model
    loops : sequence of LoopClosure
    reference_values : (nv,) array
        Tangent values of the reference configuration (each loop's passive joints at its ``reference``).

    Examples
    --------
    >>> import pingrasp as pg
    >>> hand = pg.Hand.load("five_bar")
    >>> V = np.tile(hand.reference_values, (3, 1))
    >>> V[:, hand.idx_v("left_theta1")] = np.radians([80.0, 90.0, 100.0])
    >>> V, ok = hand.loop_solver.close(V)
    >>> ok.tolist()
    [True, True, True]
    """

    def __init__(self, model, loops, reference_values: np.ndarray):
        self.loops = tuple(loops)
        ids = []
        for lp in self.loops:
            ids += [model.frames[lp.frame_a].parentJoint, model.frames[lp.frame_b].parentJoint]
        self.kin = ChainKinematics(model, ids)
        col_of_v = {v: c for c, v in enumerate(self.kin.v_index)}
        self.passive_v = np.concatenate([lp.passive_v for lp in self.loops]).astype(int)
        self.passive_cols = np.array([col_of_v[v] for v in self.passive_v], dtype=int)
        self.wrap = self.kin.revolute[self.passive_cols]
        self._frames = [(model.frames[lp.frame_a].parentJoint, model.frames[lp.frame_a].placement.translation.copy(),
                         model.frames[lp.frame_b].parentJoint, model.frames[lp.frame_b].placement.translation.copy(),
                         lp.projection) for lp in self.loops]
        sizes = [len(lp.passive) for lp in self.loops]
        bounds = np.cumsum([0] + sizes)
        self._blocks = [slice(bounds[i], bounds[i + 1]) for i in range(len(sizes))]
        self.reference = np.array(reference_values, dtype=float)
        r, Rp = self.residual(self.reference[None][:, self.kin.v_index])
        self.branch_signs = np.array([np.sign(small_det(Rp[:, b, b])[0]) for b in self._blocks])

    # ---- evaluation ----------------------------------------------------------------------

    def residual(self, V: np.ndarray):
        """Loop residual r (N, k) and R_ψ = ∂r/∂ψ (N, k, k) for chain values V (N, n_columns)."""
        fk = self.kin.forward(V)
        r, R = [], []
        for ja, oa, jb, ob, P in self._frames:
            pa, Ja = self.kin.point(fk, ja, oa, self.passive_cols)
            pb, Jb = self.kin.point(fk, jb, ob, self.passive_cols)
            r.append((pa - pb) @ P.T)
            R.append(P @ (Ja - Jb)[:, :3])
        return np.concatenate(r, axis=1), np.concatenate(R, axis=1)

    def on_branch(self, Rp: np.ndarray) -> np.ndarray:
        """Per point: every loop's own ``sign det(∂r_l/∂ψ_l)`` equals its sign at the reference."""
        ok = np.ones(Rp.shape[0], dtype=bool)
        for b, s in zip(self._blocks, self.branch_signs):
            ok &= np.sign(small_det(Rp[:, b, b])) == s
        return ok

    def assembled(self, V: np.ndarray) -> np.ndarray:
        """Per point: closed, on the reference branch, and not singular."""
        r, Rp = self.residual(V)
        return (np.abs(r).max(axis=1) < ASSEMBLED_TOL) & self.on_branch(Rp) & (
            singular_value_ratio(Rp) >= SINGULAR_RATIO)

    # ---- solving -------------------------------------------------------------------------

    def newton(self, V: np.ndarray, iters: int = 50, patience: tuple[int, int] = (12, 6)):
        """Damped Newton on the passive columns of V (chain values, updated in place). Returns (V, ok).

        A point whose residual is not halved over ``patience[1]`` iterations after iteration ``patience[0]`` is
        given up early: such points are outside the loop's workspace."""
        N = V.shape[0]
        active = np.ones(N, dtype=bool)
        pc = self.passive_cols
        hist = np.full((iters + 1, N), np.inf)
        for it in range(iters):
            idx = np.flatnonzero(active)
            if idx.size == 0:
                break
            r, Rp = self.residual(V[idx])
            res = np.abs(r).max(axis=1)
            hist[it, idx] = res
            done = res < NEWTON_TOL
            if it >= patience[0]:
                done |= res > 0.5 * hist[it - patience[1], idx]
            active[idx[done]] = False
            keep = ~done
            if not keep.any():
                break
            idx, r, Rp = idx[keep], r[keep], Rp[keep]
            det = small_det(Rp)
            Rp[~np.isfinite(det) | (np.abs(det) < 1e-300)] = np.eye(len(pc))
            step = -small_solve(Rp, r)
            nrm = np.linalg.norm(step, axis=1)
            big = nrm > MAX_STEP
            step[big] *= (MAX_STEP / nrm[big])[:, None]
            newp = V[idx][:, pc] + step
            newp[:, self.wrap] = wrap_angle(newp[:, self.wrap])
            V[np.ix_(idx, pc)] = newp
        return V, self.assembled(V)

    def _continuation(self, V: np.ndarray, steps: int = 20):
        """Close each row of V by continuation from the reference: the actuated values move from the
        reference's to V's in ``steps`` steps, Newton at each. Returns (V, ok)."""
        ref = self.reference[self.kin.v_index]
        target = V.copy()
        W = np.broadcast_to(ref, V.shape).copy()
        alive = np.ones(V.shape[0], dtype=bool)
        free = np.ones(V.shape[1], dtype=bool)
        free[self.passive_cols] = False
        for t in np.linspace(0.0, 1.0, steps + 1)[1:]:
            sub = np.flatnonzero(alive)
            if sub.size == 0:
                break
            W[np.ix_(sub, free)] = ref[free] + t * (target[sub][:, free] - ref[free])
            Ws, oks = self.newton(W[sub], patience=(4, 2))
            W[sub] = Ws
            alive[sub[~oks]] = False
        return W, alive

    def _close_local(self, V: np.ndarray):
        """Newton from V's passive values, then continuation from the reference for the failures."""
        V, ok = self.newton(V, patience=(6, 3))
        fail = np.flatnonzero(~ok)
        if fail.size:
            W, okw = self._continuation(V[fail])
            V[fail[okw]] = W[okw]
            ok[fail[okw]] = True
        return V, ok

    def close(self, values: np.ndarray, seeded: bool = True, n_seeds: int = 200):
        """Close the loops of every row of ``values`` (N, nv tangent values; returned as a new array) and flag
        the rows that are assembled on the reference branch: ``(values, ok)``.

        ``seeded``: the passive entries of ``values`` are the starting guesses; otherwise they start at the
        reference, and batches larger than ``n_seeds`` are solved from ``n_seeds`` evenly spaced rows closed
        from the reference, the others seeded from their nearest assembled row (a continuation across the
        array, for grids of configurations)."""
        values = np.array(values, dtype=float)
        cols = self.kin.v_index
        V = values[:, cols].copy()
        N = V.shape[0]
        if not seeded:
            V[:, self.passive_cols] = self.reference[self.passive_v]
        if seeded or N <= n_seeds:
            V, ok = self._close_local(V)
        else:
            pick = np.unique(np.linspace(0, N - 1, n_seeds).round().astype(int))
            Vs, oks = self._close_local(V[pick].copy())
            if oks.any():
                act = np.delete(np.arange(V.shape[1]), self.passive_cols)
                good = pick[oks]
                V[:, self.passive_cols] = Vs[oks][_nearest(V[good][:, act], V[:, act])][:, self.passive_cols]
                V, ok = self.newton(V, patience=(5, 2))
            else:
                V, ok = self._close_local(V)
            V, ok = self._reseed_failures(V, ok)
        values[:, cols] = V
        return values, ok

    def _reseed_failures(self, V: np.ndarray, ok: np.ndarray, rounds: int = 8):
        """Rounds of seeding each failure from its nearest assembled row, then Newton."""
        act = np.delete(np.arange(V.shape[1]), self.passive_cols)
        for _ in range(rounds):
            fail, good = np.flatnonzero(~ok), np.flatnonzero(ok)
            if fail.size == 0 or good.size == 0:
                break
            nn = _nearest(V[good][:, act], V[fail][:, act])
            W = V[fail].copy()
            W[:, self.passive_cols] = V[good[nn]][:, self.passive_cols]
            W, ok2 = self.newton(W, patience=(4, 2))
            if not ok2.any():
                break
            V[fail[ok2]] = W[ok2]
            ok[fail[ok2]] = True
        return V, ok
