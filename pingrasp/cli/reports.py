"""The command line's reports: a grasp, its stiffness and analysis, a synthesis (text lines and JSON dicts)."""

from __future__ import annotations

import numpy as np

from .format import axis_labels, format_direction, format_matrix, format_number, format_vector, side_by_side

__all__ = ["scale_stiffness", "hand_line", "contact_lines", "units_note", "analysis_lines", "stiffness_report",
           "stiffness_json", "run_synthesis", "synthesis_lines", "synthesis_json"]


def scale_stiffness(K, r_c):
    from ..analysis import scaled
    return scaled(K, r_c) if r_c else np.asarray(K)


def hand_line(grasp) -> str:
    h = grasp.hand
    return (f"hand: {h.name} ({len(h.finger_names)} fingers {', '.join(h.finger_names)}; "
            f"{len(h.actuated_joint_names)} actuated joints{'; planar' if h.planar else ''})")


def contact_lines(grasp) -> list[str]:
    axes = "(l, n)" if grasp.planar else "(l, m, n)"
    out = [f"contacts ({len(grasp.contacts)}; normal into the object, force by the finger in {axes}):"]
    for s in grasp.contacts:
        p = s.X_OP.translation[:2] if grasp.planar else s.X_OP.translation
        n = s.X_OP.rotation[:2, 2] if grasp.planar else s.X_OP.rotation[:, 2]
        rigid = "rigid" if not np.any(s.compliance) else "compliant"
        out.append(f"  {s.contact.label:<18} {s.kind:<12} at {format_vector(p)}  n {format_vector(n, '{:.3g}')}  "
                   f"f {format_vector(s.force, '{:.3g}')}  {rigid}")
    return out


def units_note(r_c, planar) -> str:
    """How a report's stiffness matrices are scaled.

    Examples
    --------
    >>> units_note(0.1, False)
    'scaled by r_c = 0.1 m (K† = S K Sᵀ: θ rows/cols divided by r_c, all N/m)'
    """
    if r_c:
        rot = "θz" if planar else "θ"
        return f"scaled by r_c = {r_c:g} m (K† = S K Sᵀ: {rot} rows/cols divided by r_c, all N/m)"
    return "unscaled (N/m, N/rad, N·m/rad)"


def analysis_lines(K_e, r_c, planar) -> list[str]:
    from ..analysis import analyze
    a = analyze(K_e)
    labels = axis_labels(K_e.shape[0])
    Ks = scale_stiffness(K_e, r_c)
    ev, V = np.linalg.eigh(Ks)
    unit = "N/m, scaled" if r_c else "unscaled"
    out = [f"eigenvalues ({unit}): " + "  ".join(format_number(e, np.abs(ev).max()) for e in ev),
           f"  stiffest {format_number(ev[-1], 1)} along {format_direction(V[:, -1], labels)}",
           f"  softest  {format_number(ev[0], 1)} along {format_direction(V[:, 0], labels)}",
           f"stable: {'yes' if a.is_stable else 'NO'}   force closure: {'yes' if a.force_closure else 'no'}"
           f" (rank {a.rank}/{K_e.shape[0]})"]
    if a.singular_directions.size:
        dirs = "; ".join(format_direction(d, labels) for d in a.singular_directions)
        out.append(f"singular directions (K d = 0): {dirs}")
    else:
        out.append("singular directions: none")
    res = "exact" if a.coupling_residual < 1e-9 else f"residual coupling {a.coupling_residual:.3g}"
    out.append(f"center of compliance (B coordinates, m): {format_vector(a.center_of_compliance)} ({res})")
    return out


def stiffness_report(gf, geometric=True, title=None) -> list[str]:
    from ..stiffness import grasp_stiffness
    g, r_c = gf.grasp, gf.characteristic_length
    s = grasp_stiffness(g, geometric=geometric)
    labels = axis_labels(s.K_e.shape[0])
    out = [title] if title else []
    out += [hand_line(g), f"grasp joints: {' '.join(g.joint_names)}"]
    out += contact_lines(g)
    out.append(f"object stiffness in B, {units_note(r_c, g.planar)}:")
    blocks = [("K_b (servo + structural)", s.K_b), ("K_J (geometry under load)", s.K_J), ("K_e = K_b + K_J", s.K_e)]
    if not geometric:
        blocks = [("K_e = K_b (--no-geometric: K_J omitted)", s.K_e)]
    for name, K in blocks:
        out.append(f" {name}:")
        out += format_matrix(scale_stiffness(K, r_c), labels, labels)
    if not s.well_posed:
        out.append("note: the hand buckles under this preload (K_e is a saddle's Hessian)")
    out += analysis_lines(s.K_e, r_c, g.planar)
    return out


def stiffness_json(gf, geometric=True) -> dict:
    from ..analysis import analyze
    from ..stiffness import grasp_stiffness
    s = grasp_stiffness(gf.grasp, geometric=geometric)
    out = {k: getattr(s, k) for k in ("K_p", "K_b", "K_J", "K_e", "joint_motion", "well_posed")}
    a = analyze(s.K_e)
    out["analysis"] = {k: getattr(a, k) for k in ("eigenvalues", "eigenvectors", "is_stable", "force_closure",
                                                  "singular_directions", "center_of_compliance",
                                                  "coupling_residual", "rank")}
    out["joint_names"] = list(gf.grasp.joint_names)
    out["planar"] = bool(gf.grasp.planar)
    out["characteristic_length"] = gf.characteristic_length
    return out


def run_synthesis(gf, target, coupling):
    """:func:`pingrasp.synthesize` on a grasp file's grasp and a target (looked up on the package, so that tests
    can substitute it)."""
    import pingrasp
    return pingrasp.synthesize(gf.grasp, target.K_desired, coupling=coupling, r_c=gf.characteristic_length)


def synthesis_lines(gf, target, coupling, r) -> list[str]:
    g, r_c = gf.grasp, gf.characteristic_length
    n = target.K_e.shape[0]
    labels = axis_labels(n)
    status = r.status
    out = [f"synthesis (coupling {coupling}): status {status}"
           + (f", {r.iterations} iterations" if r.iterations is not None else "")]
    msg = r.message
    if msg:
        out.append(f"  {msg}")
    K_theta = r.K_theta
    if K_theta is not None:
        lam = r.min_eigenvalue
        lam_s = f", λ_min = {lam:.4g}" if lam is not None else ""
        out.append(f" K_θ (N·m/rad, over {' '.join(g.joint_names)}{lam_s}):")
        short = [j if len(j) <= 12 else "…" + j[-11:] for j in g.joint_names]
        out += format_matrix(K_theta, short, short)
    K_e = r.K_e
    K_d = target.K_desired
    if K_e is not None:
        out.append(f" achieved K_e | desired K_e, {units_note(r_c, g.planar)}:")
        left = format_matrix(scale_stiffness(K_e, r_c), labels, labels)
        right = format_matrix(scale_stiffness(K_d, r_c), None, labels, indent="")
        out += side_by_side(left, right)
    rel = r.relative_residual
    if rel is None and K_e is not None:
        rel = np.linalg.norm(scale_stiffness(np.asarray(K_e) - K_d, r_c)) / max(np.linalg.norm(scale_stiffness(K_d, r_c)), 1e-300)
    res = r.residual
    if res is None and K_e is not None:
        res = np.asarray(K_e) - K_d
    line = f" relative residual {float(rel):.3g}" + (" (scaled)" if r_c else "") if rel is not None else ""
    miss = ""
    if res is not None:
        res = np.asarray(res, dtype=float)
        if res.ndim == 2 and res.shape == K_d.shape:
            worst = unmet(scale_stiffness(res, r_c), labels)
            if worst and status != "exact":
                miss = f"  not met (achieved − desired{', scaled' if r_c else ''}): {worst}"
        elif res.ndim == 0:
            line += f"; residual {float(res):.4g}"
    out += [x for x in (line, miss) if x]
    dirs = r.uncontrollable_directions
    if dirs is not None and np.size(dirs):
        frac = r.uncontrollable_fraction
        frac_s = f" ({100 * frac:.3g}% of the target lies there)" if frac is not None else ""
        k = len(dirs)
        out.append(f" {k} stiffness direction{'s' if k != 1 else ''} cannot be controlled by K_θ{frac_s}")
    fixed = r.fixed_motions
    if fixed is not None and np.size(fixed):
        fixed = np.asarray(fixed, dtype=float)
        out.append(" object motions the joints cannot follow (set by the contacts alone): "
                   + "; ".join(format_direction(fixed[:, k], labels) for k in range(fixed.shape[1])))
    return out


def unmet(res: np.ndarray, labels) -> str:
    """The largest residual entries of a symmetric residual matrix, labelled."""
    if res.ndim != 2 or res.shape[0] != res.shape[1]:
        return ""
    scale = np.abs(res).max()
    if scale <= 0:
        return ""
    iu = np.triu_indices(res.shape[0])
    vals = np.abs(res[iu])
    order = np.argsort(-vals)[:4]
    items = [f"[{labels[iu[0][k]]},{labels[iu[1][k]]}] {res[iu[0][k], iu[1][k]]:+.4g}" for k in order
             if vals[k] > 1e-3 * scale and vals[k] > 0]
    return ", ".join(items)


def synthesis_json(gf, target, coupling, r) -> dict:
    out = dict(r.as_dict())
    out["K_desired"] = target.K_desired
    out["coupling"] = coupling
    out["joint_names"] = list(gf.grasp.joint_names)
    out["characteristic_length"] = gf.characteristic_length
    out["planar"] = bool(gf.grasp.planar)
    return out
