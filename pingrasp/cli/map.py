"""``pingrasp map``: a stiffness map of a finger's workspace (PNG + NPZ/CSV)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from ..contacts import CONTACT_KINDS
from ..errors import InvalidGraspError
from ..hand import Hand
from ..maps import MAP_MEASURES, MAX_MAP_POINTS, stiffness_map, write_map
from .format import print_json

__all__ = ["setup_map", "run_map", "MAP_HELP"]


def _range(text: str) -> tuple[float, float, int]:
    """``START:STOP[:COUNT]`` in degrees (COUNT 0: the --grid default).

    Examples
    --------
    >>> _range("35:125:10"), _range("0:90")
    ((35.0, 125.0, 10), (0.0, 90.0, 0))
    """
    try:
        parts = [float(x) for x in text.split(":")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START:STOP[:COUNT] in degrees, got {text!r}") from None
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f"expected START:STOP[:COUNT] in degrees, got {text!r}")
    if not all(np.isfinite(parts)):
        raise argparse.ArgumentTypeError(f"the numbers of --range must be finite, got {text!r}")
    if len(parts) == 3 and (not 2 <= parts[2] <= MAX_MAP_POINTS or parts[2] != int(parts[2])):
        raise argparse.ArgumentTypeError(f"the COUNT of --range {text!r} must be a whole number from 2 to "
                                         f"{MAX_MAP_POINTS:,}")
    return parts[0], parts[1], int(parts[2]) if len(parts) == 3 else 0


MAP_HELP = "stiffness map of a finger's workspace (PNG + NPZ/CSV)"


def setup_map(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``pingrasp map`` to a parser; the handler is :func:`run_map`."""
    p.description = ("K_p over a grid of the finger's joints (default: the joint limits; the five-bar's are the "
                     "A.8 work space), coloured by a measure.")
    p.add_argument("--hand", default="five_bar", help="bundled / example-robot-data hand name or URDF path")
    p.add_argument("--finger", default=None, help="finger name (default: the hand's first finger)")
    p.add_argument("--range", dest="ranges", action="append", type=_range, default=None, metavar="START:STOP[:N]",
                   help="joint range in degrees, once per finger joint in order (default: the joint limits)")
    p.add_argument("--grid", type=int, default=100, help="points per joint (default 100)")
    p.add_argument("--stiffness", default=None,
                   help="comma-separated diagonal K_θ in N·m/rad (default: 1 per joint)")
    p.add_argument("--kind", default="point", choices=list(CONTACT_KINDS))
    p.add_argument("--measure", default="log_condition", choices=list(MAP_MEASURES))
    p.add_argument("--png", default="stiffness_map.png", help="output PNG (default stiffness_map.png)")
    p.add_argument("--npz", default=None, help="output values, .npz or .csv (default: next to the PNG, .npz)")
    p.add_argument("--json", action="store_true", help="print a JSON summary")


def run_map(args) -> int:
    """Run ``pingrasp map``: compute the map, write the PNG and the values, print a summary. Returns 0.

    Raises PingraspError (one-line messages) on bad input; the CLI turns them into exit code 2."""
    name = args.hand
    hand = Hand.from_urdf(name) if str(name).endswith(".urdf") else Hand.load(name)
    finger = args.finger or hand.finger_names[0]
    joints = hand.joint_names(finger)
    m = len(joints)
    model = hand.model
    if args.ranges is not None and len(args.ranges) != m:
        raise InvalidGraspError(f"give --range once per joint of finger {finger!r} ({', '.join(joints)}); "
                                f"got {len(args.ranges)}")
    if args.grid < 2:
        raise InvalidGraspError(f"--grid must be at least 2, got {args.grid}")
    axes = []
    for k, j in enumerate(joints):
        if args.ranges is not None:
            a, b, cnt = args.ranges[k]
            axes.append(np.radians(np.linspace(a, b, cnt or args.grid)))
        else:
            iq = model.joints[model.getJointId(j)].idx_q
            lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
            if not (np.isfinite(lo) and np.isfinite(hi)) or lo >= hi:
                raise InvalidGraspError(f"joint {j!r} has no finite limits; give --range for it")
            axes.append(np.linspace(lo, hi, args.grid))
    if args.stiffness is None:
        K = np.ones(m)
    else:
        try:
            K = np.array([float(x) for x in args.stiffness.split(",")])
        except ValueError:
            raise InvalidGraspError(f"--stiffness must be comma-separated numbers, got {args.stiffness!r}") from None
    npz = args.npz or str(Path(args.png).with_suffix(".npz"))
    if Path(npz).suffix.lower() not in (".npz", ".csv"):
        raise InvalidGraspError(f"--npz must name a .npz or .csv file, got {npz!r}")
    from matplotlib.figure import Figure
    formats = Figure().canvas.get_supported_filetypes()
    if Path(args.png).suffix.lower().lstrip(".") not in formats:
        raise InvalidGraspError(f"--png must name an image file ({', '.join(sorted(formats))}), got {args.png!r}")
    for out in (args.png, npz):  # fail before the computation, not after it
        parent = Path(out).resolve().parent
        if not parent.is_dir() or not os.access(parent, os.W_OK):
            raise InvalidGraspError(f"cannot write {out}: {parent} is not a writable folder")
    n_points = int(np.prod([a.size for a in axes]))
    if n_points > MAX_MAP_POINTS:
        raise InvalidGraspError(f"the grid has {n_points:,} configurations ({' x '.join(str(a.size) for a in axes)}); "
                                f"the limit is {MAX_MAP_POINTS:,}: lower --grid or give --range START:STOP:N")
    thetas = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    result = stiffness_map(hand, finger, thetas, K, kind=args.kind)
    write_map(result, args.png, npz, args.measure)
    vals = result.measure(args.measure)
    ok = result.assembled & np.isfinite(vals)
    summary = {"hand": hand.name, "finger": finger, "joint_names": list(joints), "points": int(vals.size),
               "assembled": int(result.assembled.sum()), "singular": int(result.singular.sum()),
               "measure": args.measure, "min": float(np.min(vals[ok])) if ok.any() else None,
               "max": float(np.max(vals[ok])) if ok.any() else None, "png": str(args.png), "values": npz}
    if args.json:
        print_json(summary)
    else:
        print(f"{hand.name} finger {finger}: {summary['points']} configurations, {summary['assembled']} assembled, "
              f"{summary['singular']} singular; {args.measure} in [{summary['min']:.4g}, {summary['max']:.4g}]"
              if ok.any() else
              f"{hand.name} finger {finger}: {summary['points']} configurations, {summary['assembled']} assembled; "
              f"{args.measure} is not finite anywhere" + (
                  f" (a {args.kind} contact transmits more components than the finger's {m} joints can move)"
                  if result.assembled.any() else ""))
        print(f"wrote {args.png} and {npz}")
    return 0


