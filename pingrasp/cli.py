"""Command line: ``pingrasp demo | stiffness FILE | synthesize FILE | hands`` (SPEC §5).

Bad input exits with code 2 and one line on stderr (``pingrasp: error: <message>``); an unexpected
failure exits with 1 and one line suggesting ``--debug`` (which shows the traceback). Grasp
warnings (:class:`pingrasp.GraspWarning`) print as one ``pingrasp: warning: ...`` line each.

Adding a command: ``add_command(name, help, setup, run)`` where ``setup(parser)`` adds the
arguments to the sub-parser and ``run(args) -> int`` executes it (raise a PingraspError for bad
input). Commands are kept in :data:`COMMANDS`, in display order.
"""

from __future__ import annotations

import argparse
import json
import sys
import traceback
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from .serialization import to_jsonable

__all__ = ["main", "add_command", "COMMANDS", "Command", "format_matrix", "axis_labels"]

PROG = "pingrasp"


@dataclass(frozen=True)
class Command:
    help: str
    setup: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


#: name -> Command, in the order ``pingrasp --help`` lists them.
COMMANDS: dict[str, Command] = {}


def add_command(name: str, help: str, setup: Callable, run: Callable) -> None:
    """Register a sub-command (``setup(parser)`` adds its arguments, ``run(args)`` returns the exit code)."""
    COMMANDS[name] = Command(help, setup, run)


class UsageError(Exception):
    """Bad command-line input (exit code 2)."""


# --------------------------------------------------------------------------------------------
# formatting
# --------------------------------------------------------------------------------------------

def axis_labels(n: int) -> list[str]:
    """Row/column labels of an object stiffness: x y z θx θy θz (planar: x y θz)."""
    return ["x", "y", "z", "θx", "θy", "θz"] if n == 6 else ["x", "y", "θz"] if n == 3 else [str(i) for i in range(n)]


def _num(x: float, scale: float) -> str:
    if not np.isfinite(x):
        return str(x)
    if abs(x) <= 1e-10 * scale or abs(x) < 1e-300:
        return "0"
    s = f"{x:.5g}"
    return s


def format_matrix(M, rows=None, cols=None, indent: str = "  ", width: int | None = None) -> list[str]:
    """Fixed-width lines of a labelled matrix (entries below 1e-10 of the largest print as 0)."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    scale = float(np.abs(M[np.isfinite(M)]).max()) if np.isfinite(M).any() and M.size else 1.0
    cells = [[_num(v, scale) for v in row] for row in M]
    rows = list(rows) if rows is not None else [""] * M.shape[0]
    cols = list(cols) if cols is not None else None
    w = width or max([len(c) for r in cells for c in r] + [len(c) for c in (cols or [])] + [4]) + 1
    rw = max([len(r) for r in rows] + [0])
    out = []
    if cols is not None:
        out.append(indent + " " * rw + "".join(f"{c:>{w}}" for c in cols))
    for r, row in zip(rows, cells):
        out.append(indent + f"{r:<{rw}}" + "".join(f"{c:>{w}}" for c in row))
    return out


def _side_by_side(left: list[str], right: list[str], gap: str = "   |") -> list[str]:
    wl = max(len(s) for s in left) if left else 0
    n = max(len(left), len(right))
    left = left + [""] * (n - len(left))
    right = right + [""] * (n - len(right))
    return [f"{a:<{wl}}{gap}{b}" for a, b in zip(left, right)]


def _vec(v, fmt="{:.4g}") -> str:
    return "(" + ", ".join(fmt.format(float(x)) if abs(x) > 1e-12 else "0" for x in np.asarray(v).ravel()) + ")"


def _direction(v, labels) -> str:
    """A unit direction as its dominant components, e.g. '+0.94 y -0.34 θx'."""
    v = np.asarray(v, dtype=float)
    i = int(np.argmax(np.abs(v)))
    if v[i] < 0:
        v = -v
    parts = [(abs(x), f"{x:+.2f} {lab}") for x, lab in zip(v, labels) if abs(x) >= 0.1]
    parts.sort(key=lambda t: -t[0])
    return " ".join(p for _, p in parts) or "0"


def _print_json(obj) -> None:
    print(json.dumps(to_jsonable(obj), indent=None, allow_nan=True))


# --------------------------------------------------------------------------------------------
# shared reporting
# --------------------------------------------------------------------------------------------

def _scale(K, r_c):
    from .analysis import scaled
    return scaled(K, r_c) if r_c else np.asarray(K)


def _hand_line(grasp) -> str:
    h = grasp.hand
    return (f"hand: {h.name} ({len(h.finger_names)} fingers {', '.join(h.finger_names)}; "
            f"{len(h.actuated_joint_names)} actuated joints{'; planar' if h.planar else ''})")


def _contact_lines(grasp) -> list[str]:
    axes = "(l, n)" if grasp.planar else "(l, m, n)"
    out = [f"contacts ({len(grasp.contacts)}; normal into the object, force by the finger in {axes}):"]
    for s in grasp.contacts:
        p = s.X_OP.translation[:2] if grasp.planar else s.X_OP.translation
        n = s.X_OP.rotation[:2, 2] if grasp.planar else s.X_OP.rotation[:, 2]
        rigid = "rigid" if not np.any(s.compliance) else "compliant"
        out.append(f"  {s.contact.label:<18} {s.kind:<12} at {_vec(p)}  n {_vec(n, '{:.3g}')}  "
                   f"f {_vec(s.force, '{:.3g}')}  {rigid}")
    return out


def _units_note(r_c, planar) -> str:
    if r_c:
        rot = "θz" if planar else "θ"
        return f"scaled by r_c = {r_c:g} m (K† = S K Sᵀ: {rot} rows/cols divided by r_c, all N/m)"
    return "unscaled (N/m, N/rad, N·m/rad)"


def _analysis_lines(K_e, r_c, planar) -> list[str]:
    from .analysis import analyze
    a = analyze(K_e)
    labels = axis_labels(K_e.shape[0])
    Ks = _scale(K_e, r_c)
    ev, V = np.linalg.eigh(Ks)
    unit = "N/m, scaled" if r_c else "unscaled"
    out = [f"eigenvalues ({unit}): " + "  ".join(_num(e, np.abs(ev).max()) for e in ev),
           f"  stiffest {_num(ev[-1], 1)} along {_direction(V[:, -1], labels)}",
           f"  softest  {_num(ev[0], 1)} along {_direction(V[:, 0], labels)}",
           f"stable: {'yes' if a.is_stable else 'NO'}   force closure: {'yes' if a.force_closure else 'no'}"
           f" (rank {a.rank}/{K_e.shape[0]})"]
    if a.singular_directions.size:
        dirs = "; ".join(_direction(d, labels) for d in a.singular_directions)
        out.append(f"singular directions (K d = 0): {dirs}")
    else:
        out.append("singular directions: none")
    res = "exact" if a.coupling_residual < 1e-9 else f"residual coupling {a.coupling_residual:.3g}"
    out.append(f"center of compliance (B coordinates, m): {_vec(a.center_of_compliance)} ({res})")
    return out


def _stiffness_report(gf, geometric=True, title=None) -> list[str]:
    from .stiffness import grasp_stiffness
    g, r_c = gf.grasp, gf.characteristic_length
    s = grasp_stiffness(g, geometric=geometric)
    labels = axis_labels(s.K_e.shape[0])
    out = [title] if title else []
    out += [_hand_line(g), f"grasp joints: {' '.join(g.joint_names)}"]
    out += _contact_lines(g)
    out.append(f"object stiffness in B, {_units_note(r_c, g.planar)}:")
    blocks = [("K_b (servo + structural)", s.K_b), ("K_J (geometry under load)", s.K_J), ("K_e = K_b + K_J", s.K_e)]
    if not geometric:
        blocks = [("K_e = K_b (--no-geometric: K_J omitted)", s.K_e)]
    for name, K in blocks:
        out.append(f" {name}:")
        out += format_matrix(_scale(K, r_c), labels, labels)
    if not s.well_posed:
        out.append("note: the hand buckles under this preload (K_e is a saddle's Hessian)")
    out += _analysis_lines(s.K_e, r_c, g.planar)
    return out


def _stiffness_json(gf, geometric=True) -> dict:
    from .analysis import analyze
    from .stiffness import grasp_stiffness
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


def _synthesize_fn():
    import pingrasp
    return getattr(pingrasp, "synthesize", None)


def _run_synthesis(gf, target, coupling):
    synth = _synthesize_fn()
    if synth is None:
        raise UsageError("this pingrasp has no synthesize() (pingrasp.synthesize is missing)")
    return synth(gf.grasp, target.K_desired, coupling=coupling, r_c=gf.characteristic_length)


def _field(r, name, default=None):
    return getattr(r, name, default)


def _synthesis_lines(gf, target, coupling, r) -> list[str]:
    g, r_c = gf.grasp, gf.characteristic_length
    n = target.K_e.shape[0]
    labels = axis_labels(n)
    status = _field(r, "status", "?")
    out = [f"synthesis (coupling {coupling}): status {status}"
           + (f", {_field(r, 'iterations')} iterations" if _field(r, "iterations") is not None else "")]
    msg = _field(r, "message")
    if msg:
        out.append(f"  {msg}")
    K_theta = _field(r, "K_theta")
    if K_theta is not None:
        lam = _field(r, "min_eigenvalue")
        lam_s = f", λ_min = {lam:.4g}" if lam is not None else ""
        out.append(f" K_θ (N·m/rad, over {' '.join(g.joint_names)}{lam_s}):")
        short = [j if len(j) <= 12 else "…" + j[-11:] for j in g.joint_names]
        out += format_matrix(K_theta, short, short)
    K_e = _field(r, "K_e")
    K_d = target.K_desired
    if K_e is not None:
        out.append(f" achieved K_e | desired K_e, {_units_note(r_c, g.planar)}:")
        left = format_matrix(_scale(K_e, r_c), labels, labels)
        right = format_matrix(_scale(K_d, r_c), None, labels, indent="")
        out += _side_by_side(left, right)
    rel = _field(r, "relative_residual")
    if rel is None and K_e is not None:
        rel = np.linalg.norm(_scale(np.asarray(K_e) - K_d, r_c)) / max(np.linalg.norm(_scale(K_d, r_c)), 1e-300)
    res = _field(r, "residual")
    if res is None and K_e is not None:
        res = np.asarray(K_e) - K_d
    line = f" relative residual {float(rel):.3g}" + (" (scaled)" if r_c else "") if rel is not None else ""
    miss = ""
    if res is not None:
        res = np.asarray(res, dtype=float)
        if res.ndim == 2 and res.shape == K_d.shape:
            worst = _unmet(_scale(res, r_c), labels)
            if worst and status != "exact":
                miss = f"  not met (achieved − desired{', scaled' if r_c else ''}): {worst}"
        elif res.ndim == 0:
            line += f"; residual {float(res):.4g}"
    out += [x for x in (line, miss) if x]
    dirs = _field(r, "uncontrollable_directions")
    if dirs is not None and np.size(dirs):
        frac = _field(r, "uncontrollable_fraction")
        frac_s = f" ({100 * frac:.3g}% of the target lies there)" if frac is not None else ""
        k = len(dirs)
        out.append(f" {k} stiffness direction{'s' if k != 1 else ''} cannot be controlled by K_θ{frac_s}")
    fixed = _field(r, "fixed_motions")
    if fixed is not None and np.size(fixed):
        fixed = np.asarray(fixed, dtype=float)
        out.append(" object motions the joints cannot follow (set by the contacts alone): "
                   + "; ".join(_direction(fixed[:, k], labels) for k in range(fixed.shape[1])))
    unc = _field(r, "uncontrollable")
    if unc is not None and np.size(unc):
        out.append(f" cannot control: {unc}")
    return out


def _unmet(res: np.ndarray, labels) -> str:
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


def _synthesis_json(gf, target, coupling, r) -> dict:
    if hasattr(r, "as_dict"):
        out = dict(r.as_dict())
    elif hasattr(r, "__dataclass_fields__"):
        out = {k: getattr(r, k) for k in r.__dataclass_fields__}
    else:
        out = {k: v for k, v in vars(r).items() if not k.startswith("_")}
    out["K_desired"] = target.K_desired
    out["coupling"] = coupling
    out["joint_names"] = list(gf.grasp.joint_names)
    out["characteristic_length"] = gf.characteristic_length
    out["planar"] = bool(gf.grasp.planar)
    return out


# --------------------------------------------------------------------------------------------
# commands
# --------------------------------------------------------------------------------------------

def _demo_file():
    """The bundled demo grasp (pingrasp/data/jpl_rivet.yaml) as a GraspFile."""
    from importlib import resources
    from .gfile import parse_grasp_dict, _parse_yaml
    text = resources.files("pingrasp.data").joinpath("jpl_rivet.yaml").read_text(encoding="utf-8")
    return parse_grasp_dict(_parse_yaml(text, "jpl_rivet.yaml"), ".", "jpl_rivet.yaml")


def _setup_demo(p):
    pass


def _run_demo(args) -> int:
    gf = _demo_file()
    lines = _stiffness_report(gf, title="pingrasp demo: the JPL-like hand pinching a rivet "
                                        "(thesis Example 3.1 style; B = the rivet tip)")
    t = gf.target
    synth = _synthesize_fn()
    if t is None:
        pass
    elif synth is None:
        lines.append("synthesis: skipped (this pingrasp has no synthesize())")
    else:
        coupling = t.coupling or "full"
        r = _run_synthesis(gf, t, coupling)
        lines += _synthesis_lines(gf, t, coupling, r)
    print("\n".join(lines))
    return 0


def _read(path):
    from .gfile import read_grasp_file
    return read_grasp_file(path)


def _setup_stiffness(p):
    p.add_argument("file", help="grasp file (YAML or JSON)")
    p.add_argument("--json", action="store_true", help="print one JSON object (API field names)")
    p.add_argument("--no-geometric", action="store_true", help="omit K_J (K_e = K_b)")


def _run_stiffness(args) -> int:
    gf = _read(args.file)
    if args.json:
        _print_json(_stiffness_json(gf, geometric=not args.no_geometric))
    else:
        print("\n".join(_stiffness_report(gf, geometric=not args.no_geometric)))
    return 0


def _setup_synthesize(p):
    p.add_argument("file", help="grasp file (YAML or JSON)")
    p.add_argument("--target", metavar="FILE", help="YAML with a target: {K_e, scaled, coupling} block "
                                                    "(default: the grasp file's target)")
    p.add_argument("--coupling", choices=("none", "intra", "full"),
                   help="joint stiffness coupling pattern (default: the target's, else full)")
    p.add_argument("--json", action="store_true", help="print one JSON object (API field names)")


def _run_synthesize(args) -> int:
    from .errors import GraspFileError
    from .gfile import parse_target
    if _synthesize_fn() is None:
        raise UsageError("this pingrasp has no synthesize() (pingrasp.synthesize is missing)")
    gf = _read(args.file)
    n = 3 if gf.grasp.planar else 6
    if args.target:
        target = parse_target(args.target, n, gf.characteristic_length)
    elif gf.target is not None:
        target = gf.target
    else:
        raise GraspFileError(f"{Path(args.file).name}: no target: block; add one or pass --target FILE")
    coupling = args.coupling or target.coupling or "full"
    r = _run_synthesis(gf, target, coupling)
    if args.json:
        _print_json(_synthesis_json(gf, target, coupling, r))
    else:
        lines = [_hand_line(gf.grasp), f"grasp joints: {' '.join(gf.grasp.joint_names)}"]
        lines += _synthesis_lines(gf, target, coupling, r)
        print("\n".join(lines))
    return 0


def _setup_hands(p):
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _run_hands(args) -> int:
    from .hand import Hand, bundled_hands, example_robot_data_hands
    rows = []
    for source, names in (("bundled", bundled_hands()), ("example-robot-data", example_robot_data_hands())):
        for name in names:
            try:
                h = Hand.load(name)
            except Exception as exc:  # a broken install of one hand should not hide the others
                rows.append({"name": name, "source": source, "error": str(exc).splitlines()[0]})
                continue
            rows.append({"name": name, "source": source, "planar": bool(h.planar),
                         "actuated_joints": len(h.actuated_joint_names),
                         "loops": len(h.loops),
                         "fingers": {f: len(h.joint_names(f)) for f in h.finger_names}})
    if args.json:
        _print_json({"hands": rows})
        return 0
    for r in rows:
        if "error" in r:
            print(f"{r['name']:<20} {r['source']:<19} unavailable: {r['error']}")
            continue
        fingers = ", ".join(f"{f} ({m})" for f, m in r["fingers"].items())
        extra = (", planar" if r["planar"] else "") + (f", {r['loops']} closed loops" if r["loops"] else "")
        print(f"{r['name']:<20} {r['source']:<19} {r['actuated_joints']:>2} actuated joints{extra}; "
              f"fingers (joints): {fingers}")
    if not rows:
        print("no hands found")
    return 0


add_command("demo", "run the bundled rivet grasp: stiffness, analysis and a synthesis", _setup_demo, _run_demo)
add_command("stiffness", "forward stiffness K_b, K_J, K_e of a grasp file, with its analysis",
            _setup_stiffness, _run_stiffness)
add_command("synthesize", "joint stiffness K_θ for a desired K_e (thesis eqs. 3.42-3.56)",
            _setup_synthesize, _run_synthesize)
add_command("hands", "list the bundled and example-robot-data hands", _setup_hands, _run_hands)


def _setup_map(p):
    from .maps import map_arguments
    map_arguments(p)


def _run_map(args) -> int:
    from .maps import map_command
    return map_command(args)


add_command("map", "stiffness map of a finger's workspace (PNG + NPZ/CSV)", _setup_map, _run_map)
from .sliding import cli_slide as _cli_slide  # noqa: E402
add_command("slide", "quasistatic stick/slip of one contact driven through a stiffness (thesis ch. 5)", _cli_slide.setup, _cli_slide.run)


# --------------------------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's default also prints the usage)
        raise UsageError(f"{message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    p = _Parser(prog=PROG, description="Grasp stiffness with compliance and friction (Kao 1990) on URDF hands.")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, cmd in COMMANDS.items():
        sp = sub.add_parser(name, help=cmd.help, description=cmd.help)
        sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
        cmd.setup(sp)
        sp.set_defaults(_run=cmd.run)
    return p


def _error(msg: str) -> None:
    msg = " ".join(str(msg).split())  # one line
    print(f"{PROG}: error: {msg}", file=sys.stderr)


@contextmanager
def _one_line_warnings(debug: bool = False):
    from .grasp import GraspWarning

    def show(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        print(f"{PROG}: warning: {text}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.simplefilter("always", GraspWarning)
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        warnings.filterwarnings("ignore", category=PendingDeprecationWarning)
        if not debug:  # numerical noise from numpy (nan/inf arithmetic) is not the user's business
            warnings.filterwarnings("ignore", category=RuntimeWarning)
        warnings.showwarning = show
        yield


def main(argv=None) -> int:
    """Entry point of the ``pingrasp`` console script; returns the exit code."""
    from .errors import PingraspError
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        parser = build_parser()
        with _one_line_warnings(debug):
            args = parser.parse_args(argv)
            if args.command is None:
                parser.print_help(sys.stderr)
                return 2
            return int(args._run(args) or 0)
    except SystemExit as exc:  # --help / --version
        return exc.code if isinstance(exc.code, int) else 0
    except (UsageError, PingraspError, OSError) as exc:
        if debug:
            traceback.print_exc()
        _error(exc)
        return 2
    except KeyboardInterrupt:
        _error("interrupted")
        return 130
    except Exception as exc:  # noqa: BLE001
        if debug:
            traceback.print_exc()
        _error(f"unexpected {type(exc).__name__}: {exc} (run with --debug for the traceback)")
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
