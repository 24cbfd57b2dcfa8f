"""Hands on arms and humanoids: the model with every joint above the hand's root locked (a fixed base).

Examples
--------
>>> from pingrasp.hand.registry import locate_hand
>>> from pingrasp.hand.urdf import build_model, read_urdf
>>> src = locate_hand("panda_hand")
>>> desc = read_urdf(src.path)
>>> model, defaults = lock_above(build_model(desc.path), desc, src.root, {})
>>> model.nv, sorted(defaults)
(2, [])
"""

from __future__ import annotations

import difflib
import warnings

import numpy as np
import pinocchio as pin

from ..errors import URDFError, URDFWarning
from .mimic import compose_mimic

__all__ = ["lock_above"]


def lock_above(model: pin.Model, desc, root: str, defaults: dict):
    """The model with every joint not below link ``root`` locked at its default (a fixed base), and the defaults
    of the joints that remain."""
    links = {c for _, c in desc.joint_links.values()} | {p for p, _ in desc.joint_links.values()}
    if root not in links:
        close = difflib.get_close_matches(str(root), sorted(links), n=3, cutoff=0.6)
        raise URDFError(f"{desc.path.name}: root={root!r} is not a link of the URDF"
                        + (f" (did you mean {', '.join(close)}?)" if close else ""))
    keep = desc.joints_below(root)
    with warnings.catch_warnings():   # the Hand built from this model warns about dangling tags, once
        warnings.simplefilter("ignore", URDFWarning)
        relations = compose_mimic(desc.mimic, set(model.names[1:]), desc.path.name)
    keep -= {f for f, (leader, _, _) in relations.items() if leader not in keep}  # its leader is locked
    lock = [model.getJointId(n) for n in model.names[1:] if n not in keep]
    if not lock:
        return model, defaults
    if len(lock) == model.njoints - 1:
        raise URDFError(f"{desc.path.name}: no movable joint lies below root={root!r}")
    values = np.zeros(model.nv)
    for jid in lock:
        jm, name = model.joints[jid], model.names[jid]
        lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
        val = defaults.get(name, 0.0)
        if jm.nq == 1 and np.isfinite(lo) and np.isfinite(hi) and lo < hi:
            val = float(np.clip(val, lo, hi)) if name not in defaults else val
        values[jm.idx_v] = val
    if relations:  # locked followers of locked leaders
        for f, (leader, m, b) in relations.items():
            if f not in keep:
                values[model.joints[model.getJointId(f)].idx_v] = m * values[model.joints[model.getJointId(leader)].idx_v] + b
    q_ref = pin.integrate(model, pin.neutral(model), values)
    reduced = pin.buildReducedModel(model, lock, q_ref)
    return reduced, {j: v for j, v in defaults.items() if j in keep}
