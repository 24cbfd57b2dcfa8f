"""The construction checks of :mod:`pingrasp.grasp_checks`, vectorised over a batch of grasps: each returns a mask
over the grasps, and :func:`batch_checks` words one line per kind of doubt ("12 of 1000 grasps: ...") for the
single :class:`~pingrasp.errors.GraspWarning` of :func:`pingrasp.batch_stiffness`. Same tests and thresholds
as for one grasp: friction cone, pulling contacts and soft-finger torsion; unbalanced contact forces
(:data:`~pingrasp.grasp_checks.BALANCE_RTOL`); contact points far from their frame
(:data:`~pingrasp.grasp_checks.FAR_CONTACT`); near-singular fingers at rigid contacts (cond(B_i) above
:data:`~pingrasp.grasp_checks.CONDITION_WARN`); joint values outside the URDF limits.
"""

from __future__ import annotations

import numpy as np

from .grasp_checks import BALANCE_RTOL, CONDITION_WARN, FAR_CONTACT
from .hand_tables import hand_tables, kinds_layout
from .kernel import kernel_condition_numbers

__all__ = ["batch_checks", "friction_flags", "balance_flags", "condition_numbers"]


def friction_flags(contacts, W: np.ndarray) -> np.ndarray:
    """Per grasp (N,): a contact pulls (f_n < 0), leaves its friction cone (|f_t| > μ f_n) or exceeds its torsion
    limit m_max (soft fingers), for wrenches W (N, n_c, 6).

    Examples
    --------
    >>> from pingrasp import Contact
    >>> W = np.array([[[0.1, 0, 1.0, 0, 0, 0]], [[0.9, 0, 1.0, 0, 0, 0]], [[0, 0, -1.0, 0, 0, 0]]])
    >>> friction_flags([Contact(finger="f1", mu=0.5)], W).tolist()
    [False, True, True]
    """
    fn, ft = W[..., 2], np.sqrt(W[..., 0] ** 2 + W[..., 1] ** 2)
    mu = np.array([np.inf if c.mu is None or c.kind == "complete" else c.mu for c in contacts])
    mmax = np.array([c.m_max if c.kind == "soft" and c.m_max is not None else np.inf for c in contacts])
    with np.errstate(invalid="ignore"):   # inf × 0
        cone = ft > np.where(np.isinf(mu), np.inf, mu * fn * (1 + 1e-9))
    return ((fn < 0) | cone | (np.abs(W[..., 5]) > mmax * (1 + 1e-9))).any(axis=1)


def balance_flags(W: np.ndarray, J_B: np.ndarray, P: np.ndarray, p_B: np.ndarray) -> np.ndarray:
    """Per grasp: the resultant Σ_i ^P_BJ_iᵀ w_i is above ``BALANCE_RTOL`` × the sum of the force magnitudes
    (moments over the largest contact distance from B, at least 1 mm); grasps with one contact pass."""
    if W.shape[1] < 2:
        return np.zeros(W.shape[0], dtype=bool)
    r = (W[:, :, None, :] @ J_B)[:, :, 0].sum(axis=1)                     # (N, 6)
    d = P - p_B[:, None, :]
    lever = np.maximum(np.sqrt((d * d).sum(axis=2)).max(axis=1), 1e-3)
    a = np.abs(W)
    scale = a[..., :3].sum(axis=(1, 2)) + a[..., 3:].sum(axis=(1, 2)) / lever
    size = np.abs(r[:, :3]).sum(axis=1) + np.abs(r[:, 3:]).sum(axis=1) / lever
    return (scale > 0) & (size > BALANCE_RTOL * scale)


def condition_numbers(J: np.ndarray, kinds, chain_lengths) -> np.ndarray:
    """cond(B_i) (N, n_c) of B_i = H_i J_θ,i on each contact's transmitted rows and own joints, for J (N, n_c, 6, k)
    (contacts of one shape share one call: the compiled Jacobi filter, LAPACK within 2× of CONDITION_WARN; all
    LAPACK when the kernel is off)."""
    N, n_c = J.shape[:2]
    b, rows = kinds.bounds_list, (kinds.rows % 6).tolist()
    groups: dict = {}
    for i in range(n_c):
        groups.setdefault((tuple(rows[b[i]:b[i + 1]]), chain_lengths[i]), []).append(i)
    out = np.empty((N, n_c))
    for (r, k), idx in groups.items():
        Bs = J[:, idx][:, :, list(r), :k]
        cond = kernel_condition_numbers(Bs.reshape(-1, len(r), k))   # the compiled Jacobi filter (None: off)
        if cond is None:
            out[:, idx] = _lapack_conditions(Bs)
            continue
        cond = cond.reshape(N, len(idx))
        near = cond > 0.5 * CONDITION_WARN   # LAPACK decides whatever comes within 2× of the bound
        if near.any():
            cond[near] = _lapack_conditions(Bs[near])
        out[:, idx] = cond
    return out


def _lapack_conditions(B: np.ndarray) -> np.ndarray:
    """cond of a stack of matrices (..., r, c) from LAPACK's singular values (``inf`` where σ_min = 0)."""
    sv = np.linalg.svd(B, compute_uv=False)
    with np.errstate(all="ignore"):
        cond = sv[..., 0] / sv[..., -1]
    return np.where(np.isnan(cond), np.inf, cond)


def _rigid_kinds(kinds, rigid: np.ndarray):
    """The layout of the rigid contacts only (as :func:`pingrasp.hand_tables.kinds_layout`)."""
    return kinds_layout([k for k, r in zip(kinds.kinds, rigid) if r], kinds.planar)


def _line(mask: np.ndarray, what: str) -> str | None:
    if not mask.any():
        return None
    idx = np.flatnonzero(mask)
    first = ", ".join(map(str, idx[:8].tolist()))
    return f"{idx.size} of {mask.size} grasps {what} (grasps {first}{', ...' if idx.size > 8 else ''})"


def batch_checks(inp, kin, values: np.ndarray, st, P: np.ndarray, T_f: np.ndarray, J_B: np.ndarray, W: np.ndarray,
                 J: np.ndarray) -> str:
    """The checks of the module docstring on a batch; '' if nothing is doubtful, else one line per kind of doubt."""
    lay = inp.layout
    lines = [_line(friction_flags(inp.contacts, W), "have a contact force outside its friction cone, a pulling "
                                                      "contact or a torsion beyond m_max (the stiffness assumes "
                                                      "sticking contacts)"),
             _line(balance_flags(W, J_B, P, inp.p_B), "have contact forces that do not balance (an external load "
                                                     "is assumed to balance their resultant)")]
    if inp.points is not None:   # the reach: from the frame's origin to the first joint of its chain
        origin = T_f[..., :3, 3]
        off = np.sqrt(((P - origin) ** 2).sum(axis=2))
        reach = np.sqrt(((origin - st[1][:, kin.support[:, 0]]) ** 2).sum(axis=2))
        lines.append(_line((off > np.maximum(FAR_CONTACT[0], FAR_CONTACT[1] * reach)).any(axis=1),
                           "have a contact point far from its frame's origin (check the points and frames)"))
    b = lay.kinds.bounds_list
    rigid = np.array([not inp.C[b[i]:b[i + 1], b[i]:b[i + 1]].any() for i in range(len(lay.chains))])
    if rigid.any():   # with structural compliance the stiffness stays bounded: no warning (grasp_checks)
        cond = condition_numbers(J[:, rigid], _rigid_kinds(lay.kinds, rigid), [len(c) for c, r in zip(lay.chains, rigid)
                                                                             if r])
        lines.append(_line((cond > CONDITION_WARN).any(axis=1), f"have a finger near a singular configuration at a "
                                                                f"rigid contact (cond(B) > {CONDITION_WARN:g})"))
    lo, hi = hand_tables(inp.hand).actuated_limits
    lines.append(_line(((values < lo) | (values > hi)).any(axis=1), "have joint values outside the URDF limits"))
    return "; ".join(x for x in lines if x)
