"""``pingrasp show FILE --html OUT [--png OUT]``: a 3-D view of a grasp file (the hand at q, the contact frames
and forces, the ellipsoid of K_e's translational block) or of a hand (a name or a URDF path).

Needs the optional dependency trimesh (``pip install "pingrasp[view]"``); without it the command exits with 2 and
says so.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import PingraspError
from .format import print_json

__all__ = ["setup", "run", "HELP"]

HELP = "3-D view of a grasp file or a hand: --html OUT (self-contained page) and/or --png OUT"


def setup(p) -> None:
    p.add_argument("file", help="grasp file (YAML or JSON), or a hand: a name (see 'pingrasp hands') or a URDF file")
    p.add_argument("--html", metavar="OUT", help="write a self-contained HTML page (three.js, no network access)")
    p.add_argument("--png", metavar="OUT", help="write a PNG (matplotlib, headless)")
    p.add_argument("--no-meshes", action="store_true", help="draw links as simple shapes, not their URDF meshes")
    p.add_argument("--mid", action="store_true", help="a hand: draw it at mid-range joints, not its default")
    p.add_argument("--json", action="store_true", help="print what was drawn as one JSON object")


def _is_hand(file: str) -> bool:
    from ..hand.registry import locate_hand

    if file.lower().endswith((".urdf", ".xacro")):
        return True
    try:
        return not Path(file).exists() and locate_hand(file) is not None
    except PingraspError:
        return True      # known but not installed: Hand.load says so


def run(args) -> int:
    """Run ``pingrasp show``.

    Examples
    --------
    >>> import argparse
    >>> try:
    ...     run(argparse.Namespace(file="jpl", html=None, png=None, no_meshes=False, mid=False, json=False))
    ... except PingraspError as exc:
    ...     print(exc)
    nothing to write: give --html OUT and/or --png OUT
    """
    if not args.html and not args.png:
        raise PingraspError("nothing to write: give --html OUT and/or --png OUT")
    from ..viz import render_grasp, render_hand, require_trimesh

    require_trimesh()
    from ..io.arguments import check_output_path
    for option, out in (("--html", args.html), ("--png", args.png)):
        if out:
            check_output_path(out, option)      # before the work, not after it
    if args.png and Path(args.png).suffix.lower() != ".png":
        raise PingraspError(f"--png must name a .png file, got {args.png!r}")
    if _is_hand(args.file):
        from ..hand import Hand
        from ..placement import mid_configuration

        hand = Hand.from_urdf(args.file) if args.file.lower().endswith((".urdf", ".xacro")) else Hand.load(args.file)
        view = render_hand(hand, mid_configuration(hand) if args.mid else None, args.html, args.png,
                           meshes=not args.no_meshes)
    else:
        from ..io import read_grasp_file

        gf = read_grasp_file(args.file)
        view = render_grasp(gf.grasp, args.html, args.png, meshes=not args.no_meshes)
    if args.json:
        print_json(view.as_dict())
    else:
        print("\n".join(view.legend))
        for kind, path in (("html", view.html), ("png", view.png)):
            if path:
                print(f"wrote {path}")
    return 0
