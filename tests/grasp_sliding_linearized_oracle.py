"""An independent implicit return mapping of a grasp's sliding on the linearized limit surface, for tests of
``pg.grasp_sliding(..., model="linearized")``.

The stiffness model is :class:`ExactOracle`'s (tests/grasp_sliding_exact_oracle.py: the full stationarity system
of the Lagrangian from ``pg.stiffness_terms``, solved as written; contact wrenches F_i = f₀,i + E_i λ). Only the
friction law differs, written here from its equations (SPEC §6, eq. 4.4 with A = μ f_n⁰/m_max held fixed, the
surface scaling with the current f_n; no code of ``pingrasp.sliding``). The friction load ℓ_i = (f_l, f_m, m_n)
of a soft contact must satisfy both faces (the two nappes of eq. 4.4, ‖f_t‖ + a_i|m_n| ≤ μ_i f_n)

    Φ_i,± = ‖f_t‖ ± a_i m_n − μ_i f_n ≤ 0,      a_i = μ_i f_n⁰/m_max,i,   ∇_ℓΦ_i,± = (f_t/‖f_t‖, ±a_i)

and a point contact its cone Φ_i = ‖f_t‖ − μ_i f_n ≤ 0 (one face, ∇ = f_t/‖f_t‖). The two nappes meet on the
rim m_n = 0, ‖f_t‖ = μ f_n: an edge, where both can be active (the apexes, f_t = 0, are not covered).

Sliding is a backward-Euler step of the normality rule (Koiter's rule at an edge): from the slips σ_k to the
inputs at t_{k+1}, find σ_{k+1} and multipliers s_j ≥ 0 of the active face set A such that

    σ_{k+1} − σ_k = Σ_{j∈A} s_j E_{c(j)}ᵀ ∇_ℓΦ_j(F_{k+1})     (the slip in the faces' normal cone, at the END)
    Φ_j(F_{k+1}) = 0  (j ∈ A),    Φ_j(F_{k+1}) ≤ 0  (j ∉ A, the other face of a sliding contact included)

(complementarity face by face): a square system in the active contacts' friction slip increments and the s_j
(per contact its 3 (soft) or 2 (point) slip rows plus one s per active face), solved by MINPACK. The face set
starts from the faces outside at the trial state, drops those with s < 0, adds those pushed outside; failing
that every set of faces is tried, fewest first. First-order accurate in the step.

Events, per face as in the ellipse oracle per contact: a face's onset is the root t, inside the step, of Φ_j at
the end of the implicit step from the step's start to t with the previous step's face set, a face's stop is where
its multiplier rate s_j/h extrapolates linearly to zero, and the step is split at either (so the error stays a
smooth function of h: a face joining at the rim mid-step would otherwise add an O(h) error that depends on where
in the step it falls). ``r.events`` of ``grasp_sliding`` is per contact (a contact's first active face is its
"slip", its last face leaving its "stick"; a second face joining a sliding contact is no event), and so is the
oracle's ``events``; the face changes are in ``face_events`` [(tau, "on" | "off", (contact, sign))].

``flow_torsion=k`` scales the torsion entry of the flow direction (±k a instead of ±a; a non-associative, wrong
flow rule) to show the tests can fail.
"""

from __future__ import annotations

import numpy as np
from grasp_sliding_exact_oracle import ExactOracle, OracleRun, step_end_root
from scipy.optimize import root

__all__ = ["LinearizedOracle"]


class LinearizedOracle(ExactOracle):
    """The linearized surface of the module docstring for one grasp and held mask (spatial grasps)."""

    def __init__(self, grasp, mu, m_max, held=None, *, flow_torsion=1.0, **kw):
        super().__init__(grasp, mu, m_max, held, **kw)
        # faces (contact, sign): +1/−1 the nappes of a soft contact, 0 a point contact's cone
        self.faces = [(i, s) for i in self.friction for s in ((0,) if self.kinds[i] == "point" else (1, -1))]
        self.flow_torsion = float(flow_torsion)

    # ---- the surface ---------------------------------------------------------------------------------------

    def face(self, F, j):
        """Φ_j and the flow direction in contact c(j)'s friction rows (the gradient ∇_ℓΦ_j, torsion × k)."""
        i, sg = self.faces[j]
        f = F[i]
        ft = np.hypot(f[0], f[1])
        mn = f[5] if self.kinds[i] != "point" else 0.0
        phi = ft + sg * self.a[i] * mn - self.mu[i] * f[2]
        grad = np.array([f[0] / max(ft, 1e-300), f[1] / max(ft, 1e-300), sg * self.a[i] * self.flow_torsion])
        return phi, grad[:2 if self.kinds[i] == "point" else 3]

    def phi(self, F, i):
        """Contact i's largest face value ‖f_t‖ + a|m_n| − μ f_n (eq. 4.4; no gradient: use :meth:`face`)."""
        return max(self.face(F, j)[0] for j, (c, _) in enumerate(self.faces) if c == i), None

    def faces_outside(self, F, among):
        return [j for j in among if self.face(F, j)[0] > 1e-12 * self.scale]

    def contacts_of(self, faces):
        return tuple(sorted({self.faces[j][0] for j in faces}))

    # ---- one implicit step ---------------------------------------------------------------------------------

    def solve_faces(self, sigma, inp, faces):
        """(σ′, s) with the faces ``faces`` active at the end of the step, or None (no solution found)."""
        faces = sorted(faces)
        contacts = self.contacts_of(faces)
        sizes = [self.slip_rows[i].shape[0] for i in contacts]
        cuts = np.cumsum([0] + sizes)
        nz = cuts[-1]

        def slips(z):
            return self.slipped(sigma, contacts, cuts, z)

        def residual(z):
            F = self.state(slips(z), *inp)[4]
            s = z[nz:]
            flow = [z[a:b].copy() for a, b in zip(cuts[:-1], cuts[1:])]
            on = []
            for k, j in enumerate(faces):
                ph, grad = self.face(F, j)
                flow[contacts.index(self.faces[j][0])] -= s[k] * grad
                on.append(ph / self.mu[self.faces[j][0]])
            return np.concatenate(flow + [np.array(on)])

        sol = root(residual, np.zeros(nz + len(faces)), method="hybr", options={"xtol": 1e-15})
        res = residual(sol.x)
        # the ellipse oracle's acceptance: Φ/μ to 1e-9 of the force scale, the flow rule to 1e-10 relative
        if not np.all(np.isfinite(sol.x)) or np.abs(res[nz:]).max() > 1e-9 * self.scale or np.abs(
                res[:nz]).max() > 1e-10 * max(np.abs(sol.x[:nz]).max(), 1e-12):
            return None
        return slips(sol.x), sol.x[nz:]

    def others_outside(self, F, faces):
        """The faces not in ``faces`` that F puts outside (``consistent`` of the ellipse oracle, face by face)."""
        return self.faces_outside(F, [j for j in range(len(self.faces)) if j not in faces])

    def step_faces(self, sigma, inp):
        """(σ′, active face set, multipliers s) at the end of one implicit step to ``inp``, or None (no consistent set)."""
        return self.active_set_search(sigma, inp, range(len(self.faces)), self.faces_outside, self.solve_faces)

    def step(self, sigma, inp):
        """(σ′, sliding contacts) of one step (the interface of :class:`ExactOracle`)."""
        got = self.step_faces(sigma, inp)
        return None if got is None else (got[0], self.contacts_of(got[1]))

    # ---- a run ---------------------------------------------------------------------------------------------

    def run(self, nsub, **inputs) -> OracleRun:
        """The reference along the samples (:meth:`ExactOracle.run`); ``face_events`` as well."""
        out = super().run(nsub, **inputs)
        out.face_events = sorted(self._last.face_events)
        return out

    def _advance(self, sigma, t0, t1, inputs, track, depth):
        """σ at t1 from σ at t0: one implicit step, split at a face onset or stop estimated inside it, halved
        where no face set is consistent (:meth:`ExactOracle._advance`, face by face)."""
        if not hasattr(track, "faces"):                # the run's track: carry the face bookkeeping on it
            track.faces, track.face_rates, track.face_events = (), {}, []
        self._last = track
        got = self.step_faces(sigma, inputs(t1))
        if got is None:
            if depth == 12:
                raise AssertionError(f"the return mapping found no consistent active set near tau = {t1}")
            mid = 0.5 * (t0 + t1)
            return self._advance(self._advance(sigma, t0, mid, inputs, track, depth + 1), mid, t1, inputs, track,
                                 depth + 1)
        new, faces, s = got
        starts = {j: self._face_onset(sigma, j, inputs, t0, t1, track.faces) for j in faces if j not in track.faces}
        stops = {j: self._stop(track.face_rates[j], t0, t1) for j in track.faces if j not in faces}
        for j, t in stops.items():        # an abrupt stop (the inputs turn at a sample): already off before t
            if t > t0 and j not in (self.step_faces(sigma, inputs(t)) or (None, (), None))[1]:
                stops[j] = t0
        split = min(list(starts.values()) + list(stops.values()) + [t1])
        if split - t0 > 1e-3 * (t1 - t0) and t1 - split > 1e-3 * (t1 - t0) and depth < 12:
            mid = self._advance(sigma, t0, split, inputs, track, depth + 1)
            return self._advance(mid, split, t1, inputs, track, depth + 1)
        before, after = self.contacts_of(track.faces), self.contacts_of(faces)
        for j, t in starts.items():
            track.face_events.append((t, "on", self.faces[j]))
            track.face_rates[j] = []
        for j, t in stops.items():
            track.face_events.append((t, "off", self.faces[j]))
            del track.face_rates[j]
        for i in after:
            if i not in before:
                track.events.append((min(t for j, t in starts.items() if self.faces[j][0] == i), "slip", i))
        for i in before:
            if i not in after:
                track.events.append((max(t for j, t in stops.items() if self.faces[j][0] == i), "stick", i))
        for j, sj in zip(faces, s):
            track.face_rates[j].append((t1, sj / (t1 - t0)))
        track.faces, track.active = faces, after
        return new

    def _face_onset(self, sigma, j, inputs, t0, t1, before):
        """τ where face j reaches its surface inside the step: the root in t of Φ_j at the end of the implicit
        step from t0 to t with the face set ``before`` of the previous step (j not in it)."""
        def f(t):
            got = self.solve_faces(sigma, inputs(t), before) if before else (sigma,)
            if got is None:
                raise ArithmeticError
            return self.face(self.state(got[0], *inputs(t))[4], j)[0]
        return step_end_root(f, t0, t1, lambda: t0)     # the previous set has no step to some t: no split
