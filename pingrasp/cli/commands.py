"""The core sub-commands: ``demo``, ``stiffness``, ``synthesize``, ``hands``."""

from __future__ import annotations

import warnings
from pathlib import Path

from ..errors import GraspFileError
from .format import print_json
from .reports import (hand_line, run_synthesis, stiffness_json, stiffness_report, synthesis_json,
                      synthesis_lines)

__all__ = ["setup_demo", "run_demo", "setup_stiffness", "run_stiffness", "setup_synthesize", "run_synthesize",
           "setup_hands", "run_hands"]


def _demo_file():
    """The bundled demo grasp (pingrasp/data/jpl_rivet.yaml) as a GraspFile."""
    from importlib import resources

    from ..io import parse_grasp_dict, parse_yaml
    text = resources.files("pingrasp.data").joinpath("jpl_rivet.yaml").read_text(encoding="utf-8")
    return parse_grasp_dict(parse_yaml(text, "jpl_rivet.yaml"), ".", "jpl_rivet.yaml")


def _json_flag(p) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object (API field names)")


def setup_demo(p) -> None:
    _json_flag(p)


def run_demo(args) -> int:
    gf = _demo_file()
    t = gf.target
    coupling = (t.coupling or "full") if t is not None else None
    r = run_synthesis(gf, t, coupling) if t is not None else None
    if args.json:
        out = {"stiffness": stiffness_json(gf)}
        if r is not None:
            out["synthesis"] = synthesis_json(gf, t, coupling, r)
        print_json(out)
        return 0
    lines = stiffness_report(gf, title="pingrasp demo: the JPL-like hand pinching a rivet "
                                       "(thesis Example 3.1 style; B = the rivet tip)")
    if r is not None:
        lines += synthesis_lines(gf, t, coupling, r)
    print("\n".join(lines))
    return 0


def _read(path):
    from ..io import read_grasp_file
    return read_grasp_file(path)


def setup_stiffness(p) -> None:
    p.add_argument("file", help="grasp file (YAML or JSON)")
    _json_flag(p)
    p.add_argument("--no-geometric", action="store_true", help="omit K_J (K_e = K_b)")


def run_stiffness(args) -> int:
    gf = _read(args.file)
    if args.json:
        print_json(stiffness_json(gf, geometric=not args.no_geometric))
    else:
        print("\n".join(stiffness_report(gf, geometric=not args.no_geometric)))
    return 0


def setup_synthesize(p) -> None:
    p.add_argument("file", help="grasp file (YAML or JSON)")
    p.add_argument("--target", metavar="FILE", help="YAML with a target: {K_e, scaled, coupling} block "
                                                    "(default: the grasp file's target)")
    p.add_argument("--coupling", choices=("none", "intra", "full"),
                   help="joint stiffness coupling pattern (default: the target's, else full)")
    _json_flag(p)


def run_synthesize(args) -> int:
    from ..io import parse_target
    gf = _read(args.file)
    n = 3 if gf.grasp.planar else 6
    if args.target:
        target = parse_target(args.target, n, gf.characteristic_length)
    elif gf.target is not None:
        target = gf.target
    else:
        raise GraspFileError(f"{Path(args.file).name}: no target: block; add one or pass --target FILE")
    coupling = args.coupling or target.coupling or "full"
    r = run_synthesis(gf, target, coupling)
    if args.json:
        print_json(synthesis_json(gf, target, coupling, r))
    else:
        lines = [hand_line(gf.grasp), f"grasp joints: {' '.join(gf.grasp.joint_names)}"]
        lines += synthesis_lines(gf, target, coupling, r)
        print("\n".join(lines))
    return 0


def setup_hands(p) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _hand_row(name: str, source: str) -> dict:
    from ..errors import PingraspError
    from ..hand import Hand
    from ..hand.registry import ERD_HANDS
    entry = ERD_HANDS.get(name) if source == "example-robot-data" else None
    row = {"name": name, "source": source}
    if entry is not None:
        row.update(description=entry.description, urdf=entry.urdf, root=entry.root)
    try:
        with warnings.catch_warnings():   # the files' own defects are reported by `pingrasp stiffness`, not here
            warnings.simplefilter("ignore")
            h = Hand.load(name)
    except PingraspError as exc:  # a broken install of one hand should not hide the others
        row["error"] = str(exc).splitlines()[0]
        return row
    row.update(planar=bool(h.planar), actuated_joints=len(h.actuated_joint_names),
               mimic_joints=len(h.follower_joint_names), loops=len(h.loops),
               fingers={f: len(h.joint_names(f)) for f in h.finger_names},
               fingertips=dict(h.fingers))
    return row


def run_hands(args) -> int:
    """``pingrasp hands``: the bundled and example-robot-data hands and grippers, with their fingers.

    Examples
    --------
    >>> import argparse, contextlib, io
    >>> out = io.StringIO()
    >>> with contextlib.redirect_stdout(out):
    ...     code = run_hands(argparse.Namespace(json=False))
    >>> out.getvalue().splitlines()[0].split()[:2]
    ['five_bar', 'bundled']
    """
    from ..hand import bundled_hands, example_robot_data_hands
    rows = [_hand_row(name, source) for source, names in (("bundled", bundled_hands()),
                                                          ("example-robot-data", example_robot_data_hands()))
            for name in names]
    if args.json:
        print_json({"hands": rows})
        return 0
    for r in rows:
        if "error" in r:
            print(f"{r['name']:<24} {r['source']:<19} unavailable: {r['error']}")
            continue
        fingers = ", ".join(f"{f} ({m})" for f, m in r["fingers"].items())
        extra = (", planar" if r["planar"] else "") + (f", {r['loops']} closed loops" if r["loops"] else "") + \
            (f", {r['mimic_joints']} mimic" if r["mimic_joints"] else "")
        print(f"{r['name']:<24} {r['source']:<19} {r['actuated_joints']:>2} actuated joints{extra}; "
              f"fingers (joints): {fingers}")
        if r.get("description"):
            root = f"; root={r['root']}" if r.get("root") else ""
            print(f"{'':<24} {r['description']} [{r['urdf'].split('/')[-1]}{root}]")
    if not rows:
        print("no hands found")
    return 0
