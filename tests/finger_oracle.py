"""An independent integrator of a URDF fingertip sliding on a surface (tests only; docs/sliding-urdf.md).

It shares nothing with ``pingrasp.sliding.finger`` but the model's statement: forward kinematics straight from
Pinocchio (``forwardKinematics`` + ``updateFramePlacement``), the force
from the servo law at the actual configuration, and Coulomb friction:

* the Jacobian is Pinocchio's ``computeFrameJacobian`` (LOCAL_WORLD_ALIGNED), used only to turn the friction
  force into joint torques and the slip direction into joint rates;
* sticking: θ fixed (three joints); the onset is the first root of Φ_s(τ) = |f_t| − μ_s f_n, found by sampling
  each segment and Brent's method;
* sliding: θ̇ = s J⁻¹ ê (the contact moves along its friction force), s from dΦ_k/dτ = 0 written with finite
  differences: s = −∂_τΦ / (∇_θΦ · J⁻¹ê) (no curvature formula, no stiffness matrix, no Hessian), integrated by
  scipy's DOP853 with events for the stick (∂_τΦ = 0);
* the μ_s → μ_k drop: the same flow at a fixed frame with μ falling linearly over a pseudo-time.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp
from scipy.optimize import brentq


class OracleFinger:
    def __init__(self, hand, frame, joint_names, K_theta=None, K_c=None, frames=None, refs=None, surface=None,
                 mus=0.5, muk=0.5):
        self.model = hand.model
        self.data = self.model.createData()
        self.fid = self.model.getFrameId(frame)
        self.q0 = hand.configuration(None)
        self.iq = [self.model.joints[self.model.getJointId(n)].idx_q for n in joint_names]
        self.iv = [self.model.joints[self.model.getJointId(n)].idx_v for n in joint_names]
        self.K_theta, self.K_c, self.frames, self.refs = K_theta, K_c, frames, refs
        self.surface, self.mus, self.muk = surface, mus, muk

    def fk(self, th):
        q = self.q0.copy()
        q[self.iq] = th
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.fid).translation.copy()

    def jac(self, th):
        q = self.q0.copy()
        q[self.iq] = th
        J = pin.computeFrameJacobian(self.model, self.data, q, self.fid, pin.LOCAL_WORLD_ALIGNED)
        return np.asarray(J)[:3, self.iv]

    def normal(self, x):
        kind, a, b = self.surface
        return np.asarray(b, float) if kind == "plane" else (np.asarray(a, float) - x) / np.linalg.norm(a - x)

    def force(self, th, tau):
        i = min(int(tau), len(self.refs) - 2)
        u = tau - i
        if self.K_theta is not None:
            ref = self.refs[i] + u * (self.refs[i + 1] - self.refs[i])
            return np.linalg.solve(self.jac(th).T, self.K_theta @ (ref - th))
        xe = self.frames[i] + u * (self.frames[i + 1] - self.frames[i])
        return self.K_c @ (xe - self.fk(th))

    def phi(self, th, tau, mu):
        f = self.force(th, tau)
        n = self.normal(self.fk(th))
        fn = f @ n
        return np.linalg.norm(f - fn * n) - mu * fn, f, n, fn

    def slip_dir(self, th, tau):
        _, f, n, fn = self.phi(th, tau, 0.0)
        ft = f - fn * n
        return np.linalg.solve(self.jac(th), ft / np.linalg.norm(ft))

    def dphi_dtau(self, th, tau, mu, h=1e-7):
        return (self.phi(th, tau + h, mu)[0] - self.phi(th, tau - h, mu)[0]) / (2 * h)

    def dphi_along(self, th, tau, mu, v, h=1e-7):
        return (self.phi(th + h * v, tau, mu)[0] - self.phi(th - h * v, tau, mu)[0]) / (2 * h)

    def slide_rhs(self, tau, th):
        v = self.slip_dir(th, tau)
        s = -self.dphi_dtau(th, tau, self.muk) / self.dphi_along(th, tau, self.muk, v)
        return max(s, 0.0) * v

    def drop(self, th, tau):
        def rhs(sig, y):
            mu = self.mus + (self.muk - self.mus) * sig
            v = self.slip_dir(y, tau)
            _, _, _, fn = self.phi(y, tau, mu)
            return ((self.muk - self.mus) * fn / self.dphi_along(y, tau, mu, v)) * v
        return solve_ivp(rhs, (0, 1), th, method="DOP853", rtol=1e-9, atol=1e-12).y[:, -1]

    def run(self, th0, n_grid=64):
        """θ at every sample and the events (tau, kind)."""
        th, out, events, sliding = np.array(th0, float), [np.array(th0, float)], [], False
        N = len(self.refs)
        for i in range(N - 1):
            t = float(i)
            while t < i + 1:
                if not sliding:
                    grid = np.linspace(t, i + 1, n_grid + 1)
                    vals = [self.phi(th, g, self.mus)[0] for g in grid]
                    hit = next((k for k in range(1, len(grid)) if vals[k] > 0), None)
                    if hit is None:
                        t = i + 1
                        break
                    t = brentq(lambda g: self.phi(th, g, self.mus)[0], grid[hit - 1], grid[hit], xtol=1e-14)
                    events.append((t, "slip"))
                    if self.muk < self.mus:
                        th = self.drop(th, t)
                    sliding = True
                    continue
                if self.dphi_dtau(th, min(t + 1e-7, i + 1 - 1e-9), self.muk) <= 0:
                    events.append((t, "stick"))
                    sliding = False
                    continue

                def ev(tau, y):
                    return self.dphi_dtau(y, tau, self.muk)
                ev.terminal, ev.direction = True, -1
                sol = solve_ivp(self.slide_rhs, (t, i + 1), th, method="DOP853", rtol=1e-9, atol=1e-12, events=ev)
                th = sol.y[:, -1]
                if sol.t_events[0].size:
                    t = float(sol.t_events[0][0])
                    events.append((t, "stick"))
                    sliding = False
                else:
                    t = i + 1
            out.append(th.copy())
        return np.array(out), events


class OracleRedundant(OracleFinger):
    """Joint-space control with any number of joints on a plane, written in the contact point p instead of θ:
    the finger's configuration for (p, τ) is the equilibrium K_θ(θ_r − θ) = Jᵀ f, x(θ) = p, solved from scratch
    by ``scipy.optimize.root`` (from the last solution); sticking holds p, sliding moves p along ê with the rate
    from the finite-difference consistency condition on Φ(p, τ)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.guess = None

    def equilibrium(self, p, tau):
        from scipy.optimize import root
        i = min(int(tau), len(self.refs) - 2)
        ref = self.refs[i] + (tau - i) * (self.refs[i + 1] - self.refs[i])
        m = len(ref)

        def F(z):
            th, f = z[:m], z[m:]
            return np.concatenate([self.K_theta @ (ref - th) - self.jac(th).T @ f, 1e3 * (self.fk(th) - p)])

        sol = root(F, self.guess, method="hybr", options={"xtol": 1e-14})
        self.guess = sol.x
        return sol.x[:m], sol.x[m:]

    def phi_p(self, p, tau, mu):
        th, f = self.equilibrium(p, tau)
        n = np.asarray(self.surface[2], float)
        fn = f @ n
        return np.linalg.norm(f - fn * n) - mu * fn, f, n, fn, th

    def rhs_p(self, tau, p, mu, h=1e-7):
        _, f, n, fn, _ = self.phi_p(p, tau, mu)
        e = (f - fn * n) / np.linalg.norm(f - fn * n)
        dt = (self.phi_p(p, tau + h, mu)[0] - self.phi_p(p, tau - h, mu)[0]) / (2 * h)
        dp = (self.phi_p(p + h * e, tau, mu)[0] - self.phi_p(p - h * e, tau, mu)[0]) / (2 * h)
        return max(-dt / dp, 0.0) * e, dt

    def run_p(self, th0, f0):
        """θ at every sample and the events, for μ_k = μ_s (no drop)."""
        self.guess = np.concatenate([th0, f0])
        p, mu = self.fk(th0), self.mus
        out, events, sliding = [np.array(th0, float)], [], False
        for i in range(len(self.refs) - 1):
            t = float(i)
            while t < i + 1:
                if not sliding:
                    grid = np.linspace(t, i + 1, 33)
                    vals = [self.phi_p(p, g, mu)[0] for g in grid]
                    hit = next((k for k in range(1, len(grid)) if vals[k] > 0), None)
                    if hit is None:
                        break
                    t = brentq(lambda g: self.phi_p(p, g, mu)[0], grid[hit - 1], grid[hit], xtol=1e-13)
                    events.append((t, "slip"))
                    sliding = True
                    continue
                if self.rhs_p(min(t + 1e-7, i + 1 - 1e-9), p, mu)[1] <= 0:
                    events.append((t, "stick"))
                    sliding = False
                    continue

                def ev(tau, y):
                    return self.rhs_p(tau, y, mu)[1]
                ev.terminal, ev.direction = True, -1
                sol = solve_ivp(lambda tau, y: self.rhs_p(tau, y, mu)[0], (t, i + 1), p, method="DOP853",
                                rtol=1e-9, atol=1e-12, events=ev)
                p = sol.y[:, -1]
                t = float(sol.t_events[0][0]) if sol.t_events[0].size else i + 1
                if sol.t_events[0].size:
                    events.append((t, "stick"))
                    sliding = False
            out.append(self.phi_p(p, i + 1.0, mu)[4])
        return np.array(out), events
