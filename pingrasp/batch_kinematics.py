"""First- and second-order kinematics of a grasp's contact frames for many configurations of one hand at once.

:class:`pingrasp.Grasp` asks Pinocchio for one configuration at a time; :func:`pingrasp.batch_stiffness`
evaluates thousands. :class:`GraspBatchKinematics` runs the vectorised chain kinematics of
:mod:`pingrasp.hand.chain_kinematics` over an (N, n_v) array of joint values and returns, for each contact frame
F_i (placed at the contact point, axes R_OP,i), the Jacobian J_θ,i and its derivative ∂J_θ,i/∂θ in F_i axes over
the contact's own chain (eq. 3.2; docs/exact-stiffness.md eqs. 9.1–9.2):

* the LOCAL Jacobian over the joints on the contact's path, J_q = R_OPᵀ [v; ω] with v_c = a_c × (p − o_c);
* its derivative by the closed form T[:, c, d] = [J_c, J_d] for c before d, 0 otherwise (docs/performance.md §2);
* the map to the actuated joints, J_θ = J_q S and ∂J_θ/∂θ = Sᵀ T S + J_q ∂S/∂θ, with S the hand's
  ``actuation_matrix`` (mimic joints) and, through closed loops, S and ∂S/∂θ from the loop constraints'
  Jacobians and Hessians (eq. 9.1), the loops being closed by the hand's batched ``loop_solver``.

Each contact keeps only its chain's columns (k of them, padded): ``chain_columns`` maps them to the grasp's joints.
"""

from __future__ import annotations

import numpy as np

from .hand.chain_kinematics import ChainKinematics
from .hand.loops import small_solve

__all__ = ["GraspBatchKinematics"]


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class GraspBatchKinematics:
    """Batched kinematics of the contact frames of a :class:`~pingrasp.hand_tables.ContactLayout` (module
    docstring).

    Attributes
    ----------
    chain_columns : (n_c, k) int array
        Positions in ``layout.joint_names`` of each contact's chain joints, padded with 0.
    chain_mask : (n_c, k) array
        1 on the real entries of ``chain_columns``, 0 on the padding.

    Examples
    --------
    >>> import pingrasp as pg
    >>> from pingrasp.hand_tables import hand_tables
    >>> hand = pg.Hand.load("jpl")
    >>> lay = hand_tables(hand).contact_layout([pg.Contact(finger="f1"), pg.Contact(finger="thumb")], False)
    >>> bk = GraspBatchKinematics(hand, lay)
    >>> values, ok = bk.values(np.zeros((2, 9)))
    >>> bk.chain_columns.tolist(), ok.tolist()
    ([[0, 1, 2], [3, 4, 5]], [True, True])
    """

    def __init__(self, hand, layout):
        model = hand.model
        self.hand, self.layout = hand, layout
        self.loops = tuple(hand.loops)
        loop_joints = [model.frames[f].parentJoint for lp in self.loops for f in (lp.frame_a, lp.frame_b)]
        self.ck = ck = ChainKinematics(model, list(layout.joint_ids) + loop_joints)
        n_col = len(ck.joints)
        s = max(len(ck.supports[j]) for j in layout.joint_ids)
        sup = [ck.support_columns(j, s) for j in layout.joint_ids]
        self.support, self.support_mask = np.array([c for c, _ in sup]), np.array([m for _, m in sup])
        self.placements = layout.placements
        position = {n: i for i, n in enumerate(layout.joint_names)}
        k = max(len(c) for c in layout.chains)
        self.chain_columns = np.array([[position[n] for n in c] + [0] * (k - len(c)) for c in layout.chains], dtype=int)
        self.chain_mask = np.array([[1.0] * len(c) + [0.0] * (k - len(c)) for c in layout.chains])
        m, n_c = len(layout.joint_names), len(layout.chains)
        # one-hot scatters from each contact's chain columns to the grasp's joints (exact: products with 0 and 1)
        self.one_hot = np.zeros((n_c, k, m))
        self.one_hot[np.arange(n_c)[:, None], np.arange(k)[None, :], self.chain_columns] = self.chain_mask
        self.one_hot_flat = self.one_hot.reshape(n_c * k, m)
        self.one_hot_pairs = np.einsum("iaj,ibk->iabjk", self.one_hot, self.one_hot).reshape(n_c * k * k, m * m)
        # B's entries: transmitted row r (of contact r // 6... in layout order), grasp column, chain column
        kinds = layout.kinds
        r_idx, c_idx, k_idx = [], [], []
        for r, row in enumerate(kinds.rows.tolist()):
            i = row // 6
            for a in range(k):
                if self.chain_mask[i, a]:
                    r_idx.append(r)
                    c_idx.append(self.chain_columns[i, a])
                    k_idx.append(a)
        self.b_rows, self.b_cols, self.b_chain = np.array(r_idx), np.array(c_idx), np.array(k_idx)
        # ∂(column values)/∂θ over the grasp's joints, without the loops: 1 (actuated), the multiplier (mimic)
        self.S0 = np.array(hand.actuation_matrix)[ck.v_index][:, layout.columns]
        act = [hand.actuated_joint_names.index(n) for n in layout.joint_names]
        S0c = [np.array(hand.actuation_matrix)[ck.v_index][:, [act[p] for p in self.chain_columns[i]]]
               * self.chain_mask[i] for i in range(len(layout.joint_ids))]
        self.S0_contacts = np.array([S[self.support[i]] * self.support_mask[i][:, None] for i, S in enumerate(S0c)])
        self.precedes = ck.precedes[self.support[:, :, None], self.support[:, None, :]] \
            * (self.support_mask[:, :, None] * self.support_mask[:, None, :]).astype(bool)
        # open chains whose paths are their chains, in order: S is the identity and is skipped
        s_, k_ = self.S0_contacts.shape[1:]
        self.identity = not self.loops and s_ == k_ and np.array_equal(
            self.S0_contacts, np.eye(s_) * self.chain_mask[:, None, :])
        if self.loops:
            col = {v: c for c, v in enumerate(ck.v_index)}
            self.passive_cols = np.array([col[v] for lp in self.loops for v in lp.passive_v], dtype=int)
            self.loop_frames = []
            for lp in self.loops:
                fa, fb = model.frames[lp.frame_a], model.frames[lp.frame_b]
                masks = []
                for f in (fa, fb):
                    m_ = np.zeros(n_col)
                    m_[ck.supports[f.parentJoint]] = 1.0
                    masks.append(m_)
                self.loop_frames.append((fa.parentJoint, fa.placement.translation.copy(), masks[0],
                                         fb.parentJoint, fb.placement.translation.copy(), masks[1], lp.projection))
        self.default = hand.default_values()

    # ---- configurations -------------------------------------------------------------------

    def values(self, q: np.ndarray):
        """Tangent values (N, n_v) for actuated values q (N, n_a) (defaults elsewhere, mimic followers set, loops
        closed from their reference as :meth:`pingrasp.Hand.configuration` does) and whether each row assembled."""
        hand = self.hand
        values = np.broadcast_to(self.default, (q.shape[0], self.default.size)).copy()
        values[:, hand.actuated_v] = q
        hand.mimic.apply(values)
        if not self.loops:
            return values, np.ones(q.shape[0], dtype=bool)
        values[:, hand.passive_v] = hand.reference_values[hand.passive_v]
        return hand.loop_solver.close(values, seeded=True)

    def forward(self, values: np.ndarray):
        """(fk, stacked, T_j): the chain kinematics, the stacked rotations/origins/axes and the world poses
        (N, n_c, 4, 4) of the contacts' joints."""
        ck = self.ck
        fk = ck.forward(values[:, ck.v_index])
        st = ck.stacked(fk)
        N, n_c = values.shape[0], len(self.layout.joint_ids)
        cols = [ck.column[j] for j in self.layout.joint_ids]
        T_j = np.zeros((N, n_c, 4, 4))
        T_j[:, :, :3, :3], T_j[:, :, :3, 3], T_j[:, :, 3, 3] = st[0][:, cols], st[1][:, cols], 1.0
        return fk, st, T_j

    # ---- Jacobians ------------------------------------------------------------------------

    def jacobians(self, st, points: np.ndarray, R_OP: np.ndarray, wrenches: np.ndarray | None = None):
        """J_θ (N, n_c, 6, k) of the contact frames at ``points`` (N, n_c, 3) with axes ``R_OP`` (N, n_c, 3, 3) over
        each contact's chain, and with ``wrenches`` (N, n_c, 6) (contact axes) the contraction ⟨w_i, ∂J_θ,i/∂θ⟩
        (N, n_c, k, k) that the stiffness needs (else None), without forming ∂J_θ/∂θ (module docstring)."""
        Jq = self.local_jacobians(st, points, R_OP)
        g = None if wrenches is None else self.ck.contracted_local_hessians(Jq, wrenches, self.precedes)
        if self.identity:
            return Jq, g
        if not self.loops:
            S = self.S0_contacts                                                        # (n_c, s, k)
            return Jq @ S, None if g is None else S.swapaxes(-1, -2) @ g @ S
        S, dS = self._loop_maps(st)
        Si, dSi = self._contact_maps(S, dS)
        if g is None:
            return Jq @ Si, None
        N, n_c, s, k = Si.shape
        wJ = (wrenches[:, :, None, :] @ Jq)[:, :, 0]                                   # (N, n_c, s): wᵀ J_q
        g = Si.swapaxes(-1, -2) @ g @ Si + (wJ[:, :, None, :] @ dSi.reshape(N, n_c, s, k * k)).reshape(N, n_c, k, k)
        return Jq @ Si, g

    def local_jacobians(self, st, points: np.ndarray, R_OP: np.ndarray) -> np.ndarray:
        """J_q (N, n_c, 6, s): the LOCAL Jacobians of the contact frames over the joints on their paths."""
        Jw = self.ck.point_jacobians(st, points, self.support, self.support_mask)     # world axes
        N, n_c, _, s = Jw.shape
        return (R_OP.swapaxes(-1, -2)[:, :, None] @ Jw.reshape(N, n_c, 2, 3, s)).reshape(N, n_c, 6, s)

    def derivatives(self, st, points: np.ndarray, R_OP: np.ndarray) -> np.ndarray:
        """∂J_θ/∂θ (N, n_c, 6, k, k) in F_i axes (formed; for tests and small batches): Sᵀ T S + J_q ∂S/∂θ."""
        Jq = self.local_jacobians(st, points, R_OP)
        T = self.ck.local_hessians(Jq, self.precedes)
        if self.identity:
            return T
        if not self.loops:
            S = self.S0_contacts[:, None]
            return S.swapaxes(-1, -2) @ T @ S
        Si, dSi = self._contact_maps(*self._loop_maps(st))
        N, n_c, s, k = Si.shape
        dJ = Si.swapaxes(-1, -2)[:, :, None] @ T @ Si[:, :, None]
        return dJ + (Jq @ dSi.reshape(N, n_c, s, k * k)).reshape(N, n_c, 6, k, k)

    def _contact_maps(self, S: np.ndarray, dS: np.ndarray):
        """Each contact's rows (its path) and columns (its chain) of S and ∂S/∂θ: (N, n_c, s, k), (N, n_c, s, k, k)."""
        cc, mask = self.chain_columns, self.chain_mask
        Si = S[:, self.support] * self.support_mask[:, :, None]                         # (N, n_c, s, m)
        Si = np.take_along_axis(Si, np.broadcast_to(cc[:, None, :], Si.shape[:3] + (cc.shape[1],)), axis=3) * mask[:, None, :]
        dSi = dS[:, self.support] * self.support_mask[:, :, None, None]                # (N, n_c, s, m, m)
        dSi = _chain_block(dSi, cc) * (mask[:, :, None] * mask[:, None, :])[:, None]
        return Si, dSi

    def _loop_maps(self, st):
        """S (N, n_col, m) and ∂S/∂θ (N, n_col, m, m) over the grasp's joints through the loops (eq. 9.1):
        ψ̇ = −R_ψ⁻¹ R S₀ θ̇ and ∂²ψ/∂θ_j∂θ_k = −R_ψ⁻¹ S_jᵀ ∇²r S_k, with r = P (p_a − p_b)."""
        ck = self.ck
        n_col = len(ck.joints)
        all_cols = np.arange(n_col)[None]
        R, H = [], []
        for ja, ta, ma, jb, tb, mb, P in self.loop_frames:
            oR, op = st[0], st[1]
            pa = op[:, ck.column[ja]] + (oR[:, ck.column[ja]] @ ta)
            pb = op[:, ck.column[jb]] + (oR[:, ck.column[jb]] @ tb)
            Ja = ck.point_jacobians(st, pa[:, None], all_cols, ma[None])[:, 0]
            Jb = ck.point_jacobians(st, pb[:, None], all_cols, mb[None])[:, 0]
            Ha, Hb = ck.point_hessians(Ja, ck.precedes), ck.point_hessians(Jb, ck.precedes)
            R.append(P @ (Ja - Jb)[:, :3])
            H.append(np.einsum("ca,najk->ncjk", P, Ha - Hb))
        R, H = np.concatenate(R, axis=1), np.concatenate(H, axis=1)     # (N, k_l, n_col), (N, k_l, n_col, n_col)
        pc = self.passive_cols
        Rp = R[:, :, pc]
        S = np.broadcast_to(self.S0, (R.shape[0],) + self.S0.shape).copy()
        S[:, pc] = -small_solve(Rp, R @ self.S0)
        m = S.shape[2]
        StHS = S.swapaxes(-1, -2)[:, None] @ H @ S[:, None]                      # (N, k_l, m, m)
        dS = np.zeros(S.shape + (m,))
        dS[:, pc] = -small_solve(Rp, StHS.reshape(StHS.shape[0], StHS.shape[1], m * m)).reshape(StHS.shape)
        return S, dS


def _chain_block(dS: np.ndarray, cc: np.ndarray) -> np.ndarray:
    """dS[..., i, :, cc[i, j], cc[i, l]] for each contact i: (N, n_c, s, m, m) -> (N, n_c, s, k, k)."""
    n_c, k = cc.shape
    i = np.arange(n_c)[:, None, None]
    return dS.transpose(1, 3, 4, 0, 2)[i, cc[:, :, None], cc[:, None, :]].transpose(3, 0, 4, 1, 2)
