"""``pingrasp slip FILE --load fx fy fz mx my mz``: slip measures of a grasp file under a load (thesis §4.4, SPEC §6).

Prints each contact's normal force before and after, α (worst-case-finger measure, eqs. 4.9/4.12), δV and its
first-order form (eqs. 4.14/4.22, 4.15/4.23), and the first contact to slip or separate as the load grows
along its own direction (:func:`pingrasp.max_load`). ``--polar PNG`` draws the safe region in a load plane
(``--plane fx fy`` by default; Fig. 4.9 style) with its critical angles (eq. 4.26). ``--json`` prints one strict
JSON object (API field names; inf/NaN as null).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ..errors import InvalidGraspError
from ..results import to_json_safe
from .norms import MODELS

__all__ = ["setup", "run"]

_AXES = {6: ("fx", "fy", "fz", "mx", "my", "mz"), 3: ("fx", "fy", "mz")}


def setup(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``pingrasp slip``.

    Examples
    --------
    >>> p = argparse.ArgumentParser(prog="pingrasp slip")
    >>> setup(p)
    >>> a = p.parse_args(["grasp.yaml", "--load", "0", "0", "1", "0", "0", "0", "--model", "ellipse"])
    >>> a.load, a.model, a.plane
    ([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], 'ellipse', ('fx', 'fy'))
    """
    parser.add_argument("file", help="grasp file (YAML or JSON); contacts need mu (and m_max for soft contacts)")
    parser.add_argument("--load", nargs="+", type=float, required=True, metavar="F",
                        help="external wrench on the object, B coordinates about B's origin: fx fy fz mx my mz "
                             "(planar grasps: fx fy mz)")
    parser.add_argument("--model", choices=MODELS, default="linearized",
                        help="limit surface of soft contacts (default linearized, eq. 4.4; point contacts: cone)")
    parser.add_argument("--mu", type=float, help="friction coefficient for every contact (overrides the file)")
    parser.add_argument("--m-max", dest="m_max", type=float,
                        help="torsion limit m_max (N m) for every soft contact (overrides the file)")
    parser.add_argument("--polar", metavar="PNG", help="write a polar plot of the safe region in --plane")
    parser.add_argument("--plane", nargs=2, default=("fx", "fy"), metavar=("A", "B"),
                        help="load plane of --polar: two axes among fx fy fz mx my mz (default fx fy)")
    parser.add_argument("--json", action="store_true", help="print one JSON object (API field names)")


def _fmt(x: float) -> str:
    if not np.isfinite(x):
        return "inf" if x > 0 else ("-inf" if x < 0 else "nan")
    return f"{x:.4g}"


def run(args) -> int:
    """Execute ``pingrasp slip``; bad input raises a :class:`~pingrasp.errors.PingraspError`."""
    from .. import read_grasp_file
    from .limits import critical_configurations, max_load
    from .slip import slip_analysis

    if args.polar:   # a bad output path fails before the computation, not after it
        _check_image_path(args.polar, "--polar")

    gf = read_grasp_file(args.file)
    g = gf.grasp
    d = 3 if g.planar else 6
    if len(args.load) != d:
        raise InvalidGraspError(f"--load needs {d} numbers ({' '.join(_AXES[d])}) for a "
                                f"{'planar' if g.planar else 'spatial'} grasp, got {len(args.load)}")
    load = np.array(args.load, dtype=float)
    kw = dict(mu=args.mu, m_max=args.m_max)
    for name in ("mu", "m_max"):
        v = kw[name]
        if v is not None and (not np.isfinite(v) or v <= 0):
            raise InvalidGraspError(f"--{name.replace('_', '-')} must be a positive number, got {v}")
    if args.m_max is not None:
        kw["m_max"] = [args.m_max if s.kind in ("soft", "complete") else None for s in g.contacts]
    s = slip_analysis(g, load, model=args.model, **kw)
    lim = max_load(g, load, model=args.model, **kw) if np.any(load != 0) else None
    crit = None
    if args.polar:
        crit = critical_configurations(g, tuple(args.plane), model=args.model, **kw)
        from .plots import plot_safe_region
        plot_safe_region(crit, args.polar, load=load, axis_names=tuple(args.plane))
    if args.json:
        out = {"file": str(args.file), "model": args.model, "load": load, "contacts": list(s.contacts),
               "kinds": [c.kind for c in g.contacts], **{k: v for k, v in s.as_dict().items()
                                                          if k not in ("model", "contacts", "load")}}
        out["max_load"] = None if lim is None else lim.as_dict()
        if crit is not None:
            out["polar"] = {"png": args.polar, "plane": list(args.plane), "critical_angles_deg": np.degrees(crit.angles),
                            "critical_magnitudes": crit.magnitudes, "critical_contacts": [list(c) for c in crit.contacts]}
        print(json.dumps(to_json_safe(out), allow_nan=False))
        return 0
    print("\n".join(_report(gf, g, load, args, s, lim, crit)))
    return 0


def _check_image_path(path, option: str) -> None:
    from matplotlib.figure import Figure

    from ..io.arguments import check_output_path
    p = check_output_path(path, option)
    formats = Figure().canvas.get_supported_filetypes()
    if p.suffix.lower().lstrip(".") not in formats:
        raise InvalidGraspError(f"{option} must name an image file ({', '.join(sorted(formats))}), got {str(path)!r}")


def _report(gf, g, load, args, s, lim, crit) -> list[str]:
    axes = _AXES[3 if g.planar else 6]
    lines = [f"grasp: {gf.name or args.file} ({len(g.contacts)} contacts)",
             "load f_b (B, about its origin): " + "  ".join(f"{a}={_fmt(v)}" for a, v in zip(axes, load)),
             f"model: {args.model} (point contacts: Coulomb cone; λ = m_max/(μ f_n) fixed as f_n changes)", "",
             f"  {'contact':<20}{'kind':<13}{'f_n':>9}{'f_n new':>10}{'alpha':>10}{'dV':>12}{'dV lin':>12}  state"]
    for i, c in enumerate(g.contacts):
        fn0 = c.wrench[2]
        a = float(s.alpha[i])
        state = "separating" if s.separating[i] else ("SLIPS" if a > 1 else ("at limit" if a == 1 else "holds"))
        if i == s.worst_contact and not s.separating[i] and a <= 1:
            state += " (worst)"
        lines.append(f"  {c.contact.label:<20}{c.kind:<13}{_fmt(fn0):>9}{_fmt(float(s.normal_force[i])):>10}"
                     f"{_fmt(a):>10}{_fmt(float(s.delta_V[i])):>12}{_fmt(float(s.delta_V_linear[i])):>12}  {state}")
    lines.append("")
    if lim is None:
        lines.append("zero load: nothing to scale")
    elif lim.mode == "none":
        lines.append("no contact slips or separates however far this load is scaled")
    else:
        who = g.contacts[lim.contact].contact.label
        verb = "slips" if lim.mode == "slip" else "separates"
        lines.append(f"first to fail along this load: {who} {verb} at {_fmt(lim.magnitude)} x the load")
    if crit is not None:
        angs = ", ".join(f"{np.degrees(a):.1f}° ({'+'.join(g.contacts[k].contact.label for k in grp)})"
                         for a, grp in zip(crit.angles, crit.contacts)) or "none"
        lines.append(f"safe region in the {args.plane[0]}-{args.plane[1]} plane written to {args.polar}; "
                     f"critical angles: {angs}")
    return lines
