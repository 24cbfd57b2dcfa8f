"""Independent numerical oracle for the exact grasp stiffness K_e (SPEC §2).

K_e is the Hessian at dx = 0 of U*(dx) = min_q U(q, dx), the grasp potential of SPEC §2 minimised over all
free joints (the sprung joints theta and the loops' passive joints), with rigid contacts d_i = 0 and loop
closures r(q) = 0 as equality constraints.

Only forward kinematics, first-order frame Jacobians and pin.log3 / pin.Jlog3 / pin.exp6 / pin.Jexp6 are used:
no kinematic Hessians, no second-order expansion and no Schur complement of the analytic formula.  The
stationarity (KKT) equations are solved by Newton's method whose Hessian of the Lagrangian is a central
difference of its (analytic, first-order) gradient; K_e is then a central difference (Richardson-extrapolated)
of the envelope gradient dU*/ddx = dL/ddx at the solution (`oracle_stiffness`), or a second difference of the
minimised value U*(dx) (`oracle_value_hessian`, a second, cruder route).

The grasp is read from a duck-typed object `g` with the attributes

* ``g.hand.model`` (pin.Model), ``g.hand.loops`` (each: ``frame_a``, ``frame_b``, ``projection`` (k x 3),
  ``passive_v``), ``g.hand.mimic_couplings`` (optional: (follower_v, leader_v, multiplier) of mimic joints,
  linear constraints q_f = m q_L + b), ``g.q`` (nominal, loops closed), ``g.joint_indices_v``, ``g.joint_stiffness``,
  ``g.object_pose`` (pin.SE3), ``g.planar`` (optional; the caller slices),
* ``g.contacts``: each with ``joint_id``, ``placement`` (F_i on that joint), ``X_BP`` (P_i in B), ``H``
  (n_i x 6), ``force`` (n_i,), ``compliance`` (n_i x n_i, PSD; zero = rigid, singular = rigid on its null space).

Do not import pingrasp here: this module must stay independent of the analytic code path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

__all__ = ["OracleProblem", "oracle_stiffness", "oracle_value_hessian", "OracleInfo"]


def _skew(u):
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def _jac(J, nv):
    """Pinocchio returns (6,) instead of (6, 1) when nv == 1."""
    return np.asarray(J).reshape(6, nv)


@dataclass
class OracleInfo:
    """Diagnostics of an oracle call."""

    K_raw: np.ndarray | None = None  # before symmetrisation
    asymmetry: float = 0.0  # max|K - K^T| / max|K|
    nominal_residual: float = 0.0  # relative KKT residual at the nominal configuration (equilibrium check)
    max_stationarity: float = 0.0  # worst |KKT stationarity residual| over all solves / largest gradient terms
    max_constraint: float = 0.0  # worst constraint residual over all solves (m / rad)
    max_iterations: int = 0
    solves: int = 0
    seconds: float = 0.0
    richardson_delta: float = 0.0  # max|K(h) - K(2h)| / max|K| (finite-difference error estimate)
    extra: dict = field(default_factory=dict)


@dataclass
class _Contact:
    jid: int
    placement: pin.SE3
    X_BP: pin.SE3
    Ad_PB: np.ndarray  # (X_BP^{-1}).action: body twist of B -> twist of P in P coordinates
    H: np.ndarray
    f: np.ndarray
    Qr: np.ndarray  # range of the compliance (spring coordinates y = Qr^T d)
    kr: np.ndarray  # spring stiffnesses (1 / eigenvalues)
    yr: np.ndarray  # rest values of y
    Q0: np.ndarray  # null space of the compliance (rigid rows Q0^T d = 0)


@dataclass
class _Eval:
    U: float
    gz: np.ndarray  # dU/dz
    gx: np.ndarray  # dU/ddx (partial)
    c: np.ndarray  # equality constraints
    Cz: np.ndarray  # dc/dz
    Cx: np.ndarray  # dc/ddx (partial)
    gscale: float = 0.0  # sum of the norms of the separate contributions to gz (for relative residuals)


class OracleProblem:
    """The minimisation problem of SPEC §2 for one grasp, in tangent coordinates z around g.q."""

    def __init__(self, g, h_hess: float = 1e-6):
        self.model = g.hand.model
        self.data = self.model.createData()
        self.q0 = np.array(g.q, dtype=float).copy()
        self.h_hess = float(h_hess)
        nv = self.model.nv
        sprung = [int(v) for v in np.asarray(g.joint_indices_v, dtype=int).ravel()]
        loops = list(getattr(g.hand, "loops", None) or [])
        mimic = [(int(f), int(ld), float(m)) for f, ld, m in (getattr(g.hand, "mimic_couplings", None) or ())
                 if int(ld) in sprung]  # followers of joints that move no contact do not matter
        passive = sorted(({int(v) for lp in loops for v in np.asarray(lp.passive_v, dtype=int).ravel()}
                          | {f for f, _, _ in mimic}) - set(sprung))
        self.V = np.array(sorted(set(sprung) | set(passive)), dtype=int)
        if len(set(sprung)) != len(sprung):
            raise ValueError("joint_indices_v has duplicates")
        if self.V.size and (self.V.min() < 0 or self.V.max() >= nv):
            raise ValueError("joint index out of range")
        pos = {v: i for i, v in enumerate(self.V)}
        self.sprung_pos = np.array([pos[v] for v in sprung], dtype=int)
        self.passive_pos = np.array([pos[v] for v in passive], dtype=int)
        self.nz = len(self.V)
        K = np.asarray(g.joint_stiffness, dtype=float)
        self.Ktheta = 0.5 * (K + K.T)
        if self.Ktheta.shape != (len(sprung), len(sprung)):
            raise ValueError("joint_stiffness shape does not match joint_indices_v")
        self.Xb = pin.SE3(g.object_pose)

        self.loops = []
        for lp in loops:
            P = np.atleast_2d(np.asarray(lp.projection, dtype=float))
            self.loops.append((int(lp.frame_a), int(lp.frame_b), P))
        self.mimic = [(pos[f], pos[ld], m) for f, ld, m in mimic]

        self.contacts = []
        for c in g.contacts:
            H = np.atleast_2d(np.asarray(c.H, dtype=float))
            f = np.asarray(c.force, dtype=float).ravel()
            n = H.shape[0]
            C = np.asarray(c.compliance, dtype=float).reshape(n, n) if c.compliance is not None else np.zeros((n, n))
            C = 0.5 * (C + C.T)
            w, Q = np.linalg.eigh(C)
            wmax = max(float(np.max(np.abs(w))) if n else 0.0, 0.0)
            rng = w > 1e-10 * wmax if wmax > 0 else np.zeros(n, dtype=bool)
            Qr, Q0 = Q[:, rng], Q[:, ~rng]
            kr = 1.0 / w[rng]
            yr = -w[rng] * (Qr.T @ f)  # Qr^T d^r with d^r = -C f
            X_BP = pin.SE3(c.X_BP)
            self.contacts.append(
                _Contact(int(c.joint_id), pin.SE3(c.placement), X_BP, X_BP.inverse().action, H, f, Qr, kr, yr, Q0)
            )
        self.n_rigid = sum(c.Q0.shape[1] for c in self.contacts)
        self.n_loop = sum(P.shape[0] for _, _, P in self.loops) + len(self.mimic)
        self.nc = self.n_rigid + self.n_loop
        self.dtheta_r = np.zeros(len(sprung))
        self._rest_values()

    # ------------------------------------------------------------------------------------------------------
    def _q(self, z):
        v = np.zeros(self.model.nv)
        v[self.V] = z
        return pin.integrate(self.model, self.q0, v), v

    def evaluate(self, z, dx) -> _Eval:
        """U, the constraints and their first derivatives at (z, dx): FK + first-order Jacobians only."""
        model, data = self.model, self.data
        q, v = self._q(z)
        pin.computeJointJacobians(model, data, q)  # also forward kinematics
        pin.updateFramePlacements(model, data)
        nv = model.nv
        dint = np.asarray(pin.dIntegrate(model, self.q0, v, pin.ArgumentPosition.ARG1)).reshape(nv, nv)[:, self.V]

        e_th = z[self.sprung_pos] - self.dtheta_r
        Ke = self.Ktheta @ e_th
        U = 0.5 * float(e_th @ Ke)
        gz = np.zeros(self.nz)
        gz[self.sprung_pos] += Ke
        gscale = float(np.linalg.norm(Ke))
        gx = np.zeros(6)
        c_list, Cz_list, Cx_list = [], [], []

        XPB = self.Xb * pin.exp6(dx)
        Jr = pin.Jexp6(np.asarray(dx, dtype=float))
        for ct in self.contacts:
            XF = data.oMi[ct.jid] * ct.placement
            JF = _jac(pin.getFrameJacobian(model, data, ct.jid, ct.placement, pin.LOCAL), nv) @ dint
            XP = XPB * ct.X_BP
            E = XP.inverse() * XF
            R = E.rotation.copy()
            t = E.translation.copy()
            phi = pin.log3(R)
            Jl = pin.Jlog3(R)
            e = np.concatenate([t, phi])
            de_dz = np.vstack([R @ JF[:3], Jl @ JF[3:]])
            M = np.zeros((6, 6))
            M[:3, :3] = -np.eye(3)
            M[:3, 3:] = _skew(t)
            M[3:, 3:] = -Jl @ R.T
            de_dx = M @ ct.Ad_PB @ Jr
            d = ct.H @ e
            dd_dz = ct.H @ de_dz
            dd_dx = ct.H @ de_dx
            if ct.Qr.shape[1]:
                s = ct.kr * (ct.Qr.T @ d - ct.yr)
                U += 0.5 * float((ct.Qr.T @ d - ct.yr) @ s)
                gc = (ct.Qr.T @ dd_dz).T @ s
                gz += gc
                gscale += float(np.linalg.norm(gc))
                gx += (ct.Qr.T @ dd_dx).T @ s
            if ct.Q0.shape[1]:
                c_list.append(ct.Q0.T @ d)
                Cz_list.append(ct.Q0.T @ dd_dz)
                Cx_list.append(ct.Q0.T @ dd_dx)
        for fa, fb, P in self.loops:
            pa = data.oMf[fa].translation.copy()
            pb = data.oMf[fb].translation.copy()
            Ja = _jac(pin.getFrameJacobian(model, data, fa, pin.LOCAL_WORLD_ALIGNED), nv)[:3] @ dint
            Jb = _jac(pin.getFrameJacobian(model, data, fb, pin.LOCAL_WORLD_ALIGNED), nv)[:3] @ dint
            c_list.append(P @ (pa - pb))
            Cz_list.append(P @ (Ja - Jb))
            Cx_list.append(np.zeros((P.shape[0], 6)))
        for pf, pl, m in self.mimic:  # z_f = m z_L (q0 satisfies q_f = m q_L + b)
            row = np.zeros((1, self.nz))
            row[0, pf], row[0, pl] = 1.0, -m
            c_list.append(row @ z)
            Cz_list.append(row)
            Cx_list.append(np.zeros((1, 6)))
        if c_list:
            c = np.concatenate(c_list)
            Cz = np.vstack(Cz_list)
            Cx = np.vstack(Cx_list)
        else:
            c, Cz, Cx = np.zeros(0), np.zeros((0, self.nz)), np.zeros((0, 6))
        return _Eval(U, gz, gx, c, Cz, Cx, gscale)

    # ------------------------------------------------------------------------------------------------------
    def _rest_values(self):
        """theta_r and the nominal multipliers so that (q0, dx=0) is stationary with the given forces."""
        self.dtheta_r = np.zeros(len(self.sprung_pos))
        z0 = np.zeros(self.nz)
        ev = self.evaluate(z0, np.zeros(6))
        # generalised contact force on all free joints: sum_i (dd_i/dz)^T f_i (spring part + rigid multiplier)
        # evaluate() with dtheta_r = 0 gives gz = (spring part) since Ktheta (0 - 0) = 0; add the rigid part
        lam_rigid = np.concatenate([ct.Q0.T @ ct.f for ct in self.contacts]) if self.n_rigid else np.zeros(0)
        Cz_rigid = ev.Cz[: self.n_rigid]
        gc = ev.gz + Cz_rigid.T @ lam_rigid
        Cz_loop = ev.Cz[self.n_rigid :]
        if self.n_loop:
            # passive rows: gc + Cz_loop^T mu = 0
            A = Cz_loop[:, self.passive_pos].T
            mu = np.linalg.lstsq(A, -gc[self.passive_pos], rcond=None)[0]
        else:
            mu = np.zeros(0)
        tau = gc + Cz_loop.T @ mu
        self.dtheta_r = np.linalg.solve(self.Ktheta, tau[self.sprung_pos]) if len(self.sprung_pos) else np.zeros(0)
        self.lam0 = np.concatenate([lam_rigid, mu])
        ev = self.evaluate(z0, np.zeros(6))
        F = ev.gz + ev.Cz.T @ self.lam0
        scale = ev.gscale + float(np.linalg.norm(np.abs(ev.Cz.T) @ np.abs(self.lam0))) + 1e-300
        self.nominal_residual = float(np.linalg.norm(F) / scale) if np.linalg.norm(F) > 0 else 0.0
        self.nominal_constraint = float(np.max(np.abs(ev.c))) if ev.c.size else 0.0
        self.nominal_eval = ev

    # ------------------------------------------------------------------------------------------------------
    def _grad_L_z(self, z, dx, lam):
        ev = self.evaluate(z, dx)
        return ev.gz + ev.Cz.T @ lam

    def kkt_matrix(self, z, dx, lam, ev=None):
        """[[W, Cz^T], [Cz, 0]], W = Hessian of L in z by central differences of its first-order gradient."""
        nz, nc, h = self.nz, self.nc, self.h_hess
        ev = self.evaluate(z, dx) if ev is None else ev
        W = np.zeros((nz, nz))
        for k in range(nz):
            zp = z.copy()
            zp[k] += h
            zm = z.copy()
            zm[k] -= h
            W[:, k] = (self._grad_L_z(zp, dx, lam) - self._grad_L_z(zm, dx, lam)) / (2 * h)
        W = 0.5 * (W + W.T)
        KKT = np.zeros((nz + nc, nz + nc))
        KKT[:nz, :nz] = W
        KKT[:nz, nz:] = ev.Cz.T
        KKT[nz:, :nz] = ev.Cz
        return KKT

    @staticmethod
    def _kkt_solve(KKT, rhs):
        try:
            step = np.linalg.solve(KKT, rhs)
            if np.all(np.isfinite(step)):
                return step
        except np.linalg.LinAlgError:
            pass
        return np.linalg.lstsq(KKT, rhs, rcond=1e-14)[0]

    def solve(self, dx, z0=None, lam0=None, maxit: int = 40, full_newton: bool = False):
        """Newton on the KKT equations of min U s.t. c = 0 at object displacement dx.

        By default the KKT matrix of the nominal point is reused (chord method: for |dx| ~ 1e-5 it contracts
        the error by ~1e-5 per iteration) and refreshed at the current point whenever progress is slow;
        full_newton=True refreshes it every iteration.  Iterates until the residual stagnates at round-off.
        Returns (z, lam, eval, stats), stats = (iterations, |stationarity residual|, size of its terms, max|c|)."""
        dx = np.asarray(dx, dtype=float)
        z = np.zeros(self.nz) if z0 is None else np.array(z0, dtype=float)
        lam = self.lam0.copy() if lam0 is None else np.array(lam0, dtype=float)
        nz, nc = self.nz, self.nc
        if not full_newton and getattr(self, "_KKT0", None) is None:
            self._KKT0 = self.kkt_matrix(np.zeros(nz), np.zeros(6), self.lam0)
        KKT = None if full_newton else self._KKT0
        hist = []
        it = 0
        last_step = np.inf
        while True:
            ev = self.evaluate(z, dx)
            Fs = ev.gz + ev.Cz.T @ lam
            rs = float(np.linalg.norm(Fs))
            rc = float(np.max(np.abs(ev.c))) if nc else 0.0
            hist.append((rs, rc))
            if it >= maxit or (rs == 0.0 and rc == 0.0) or last_step <= 1e-16:
                break
            slow = False
            if it >= 1:
                (rs1, rc1), (rs2, rc2) = hist[-2], hist[-1]
                slow = not (rs2 < 0.1 * rs1 or rc2 < 0.1 * rc1)
                if slow and it >= 2 and last_step <= 1e-12:
                    break  # stagnated at round-off
            if full_newton or slow or KKT is None:
                KKT = self.kkt_matrix(z, dx, lam, ev)
            step = self._kkt_solve(KKT, -np.concatenate([Fs, ev.c]))
            z = z + step[:nz]
            lam = lam + step[nz:]
            last_step = float(np.max(np.abs(step[:nz]))) if nz else 0.0
            it += 1
        scale = ev.gscale + float(np.linalg.norm(np.abs(ev.Cz.T) @ np.abs(lam)))
        return z, lam, ev, (it, rs, scale, rc)

    def envelope_gradient(self, dx, info: OracleInfo | None = None):
        """dU*/ddx = dL/ddx at the solution (envelope theorem), and U*(dx) = L at the solution."""
        z, lam, ev, (it, rs, scale, rc) = self.solve(dx)
        if info is not None:
            info.solves += 1
            info.max_iterations = max(info.max_iterations, it)
            info.extra["max_abs_stationarity"] = max(info.extra.get("max_abs_stationarity", 0.0), rs)
            info.extra["max_gradient_scale"] = max(info.extra.get("max_gradient_scale", 0.0), scale)
            # worst stationarity residual relative to the largest gradient terms seen over all solves
            info.max_stationarity = info.extra["max_abs_stationarity"] / max(info.extra["max_gradient_scale"], 1e-300)
            info.max_constraint = max(info.max_constraint, rc)
        g = ev.gx + ev.Cx.T @ lam
        value = ev.U + float(lam @ ev.c)
        return g, value


def _directions(directions):
    if directions is None:
        return np.arange(6)
    d = np.asarray(directions, dtype=int).ravel()
    if d.size == 0 or d.min() < 0 or d.max() > 5 or len(set(d.tolist())) != d.size:
        raise ValueError("directions must be distinct indices in 0..5")
    return d


def oracle_stiffness(g, h: float = 1e-5, directions=None, richardson: bool = True, return_info: bool = False,
                     h_hess: float = 1e-6, adapt: bool = True):
    """K_e by central differences of the envelope gradient dU*/ddx (Richardson with steps h and 2h).

    directions: indices of dx to perturb (default all six); the result is the len(directions)-square block
    (for planar hands pass [0, 1, 5]).  adapt: when K(h) and K(2h) differ by more than 1e-6 (relative), the step
    is reduced (h/4, h/16, ...) while the extrapolated estimates keep converging (info.extra["h"] is the step
    used, info.extra["adapt_error_estimate"] its error estimate).
    Returns the symmetrised matrix (and an OracleInfo if return_info)."""
    t0 = time.perf_counter()
    dirs = _directions(directions)
    prob = OracleProblem(g, h_hess=h_hess)
    info = OracleInfo(nominal_residual=prob.nominal_residual)
    n = dirs.size

    def column_set(step):
        K = np.zeros((n, n))
        for a, j in enumerate(dirs):
            e = np.zeros(6)
            e[j] = step
            gp, _ = prob.envelope_gradient(e, info)
            gm, _ = prob.envelope_gradient(-e, info)
            K[:, a] = (gp - gm)[dirs] / (2 * step)
        return K

    K1 = column_set(h)
    if richardson:
        K2 = column_set(2 * h)
        K = (4 * K1 - K2) / 3
        info.richardson_delta = float(np.max(np.abs(K1 - K2)) / max(np.max(np.abs(K)), 1e-300))
        info.extra["h"] = h
        if adapt and info.richardson_delta > 1e-6:
            # strongly nonlinear (stiff / near-singular) grasp: shrink h by 4 while the Richardson estimates
            # keep converging; the error estimate of an estimate is its distance to the next finer one
            hs, prev, best_err = h, K, np.inf
            for _ in range(4):
                hn = hs / 4
                Kn = (4 * column_set(hn) - column_set(2 * hn)) / 3
                err = float(np.max(np.abs(Kn - prev)) / max(np.max(np.abs(Kn)), 1e-300))
                if err >= best_err:
                    break  # round-off noise of the finer step now dominates
                best_err, K, info.extra["h"] = err, Kn, hn
                hs, prev = hn, Kn
                if err < 1e-10:
                    break
            info.extra["adapt_error_estimate"] = best_err
    else:
        K = K1
    info.K_raw = K.copy()
    mx = max(float(np.max(np.abs(K))), 1e-300)
    info.asymmetry = float(np.max(np.abs(K - K.T)) / mx)
    K = 0.5 * (K + K.T)
    info.seconds = time.perf_counter() - t0
    return (K, info) if return_info else K


def oracle_value_hessian(g, h: float = 1e-4, directions=None, return_info: bool = False, h_hess: float = 1e-6,
                         richardson: bool = True):
    """K_e from second differences of the minimised potential U*(dx) = L(z*, lam*, dx) itself (a second, cruder
    route; Richardson with steps h and 2h).  Same directions convention as oracle_stiffness."""
    t0 = time.perf_counter()
    dirs = _directions(directions)
    prob = OracleProblem(g, h_hess=h_hess)
    info = OracleInfo(nominal_residual=prob.nominal_residual)
    n = dirs.size

    def val(*pairs):
        e = np.zeros(6)
        for j, s in pairs:
            e[j] += s
        return prob.envelope_gradient(e, info)[1]

    U0 = val()

    def second_differences(step):
        K = np.zeros((n, n))
        for a, j in enumerate(dirs):
            K[a, a] = (val((j, step)) - 2 * U0 + val((j, -step))) / step**2
            for b in range(a):
                k = dirs[b]
                K[a, b] = K[b, a] = (
                    val((j, step), (k, step)) - val((j, step), (k, -step))
                    - val((j, -step), (k, step)) + val((j, -step), (k, -step))
                ) / (4 * step * step)
        return K

    K = second_differences(h)
    if richardson:
        K2 = second_differences(2 * h)
        info.richardson_delta = float(np.max(np.abs(K - K2)) / max(np.max(np.abs(K)), 1e-300))
        K = (4 * K - K2) / 3
    info.K_raw = K.copy()
    info.seconds = time.perf_counter() - t0
    return (K, info) if return_info else K
