"""Command line: ``pingrasp demo | stiffness FILE | synthesize FILE | hands | map | slip FILE | slide FILE | show FILE``.

Bad input exits with code 2 and one line on stderr (``pingrasp: error: <message>``); an unexpected failure
exits with 1 and one line suggesting ``--debug`` (which shows the traceback); Ctrl-C exits with 130. Grasp
warnings (:class:`pingrasp.GraspWarning`) print as one ``pingrasp: warning: ...`` line each. Every command
takes ``--json`` (one strict JSON object on stdout, API field names, NaN/inf as null).

Adding a command: ``add_command(name, help, setup, run)`` where ``setup(parser)`` adds the arguments to the
sub-parser and ``run(args) -> int`` executes it (raise a PingraspError for bad input). Commands are kept in
:data:`COMMANDS`, in display order.
"""

from __future__ import annotations

import sys

TYPE_CHECKING = False
if TYPE_CHECKING:  # for the annotations only
    import argparse

# Only ``sys`` at module level: everything else is imported inside main()'s error handling, so that Ctrl-C while
# the command line starts up exits with one line (the import of this module is the only unguarded window).

__all__ = ["main", "add_command", "COMMANDS", "Command", "UsageError", "build_parser"]

PROG = "pingrasp"


class Command:
    """A registered sub-command: its help line, ``setup(parser)`` and ``run(args) -> int``."""

    __slots__ = ("help", "setup", "run")

    def __init__(self, help: str, setup, run):
        self.help, self.setup, self.run = help, setup, run

    def __repr__(self) -> str:
        return f"Command({self.help!r})"


#: name -> Command, in the order ``pingrasp --help`` lists them.
COMMANDS: dict[str, Command] = {}


def add_command(name: str, help: str, setup, run) -> None:
    """Register a sub-command (``setup(parser)`` adds its arguments, ``run(args)`` returns the exit code)."""
    COMMANDS[name] = Command(help, setup, run)


class UsageError(Exception):
    """Bad command-line input (exit code 2)."""


def _register_commands() -> None:
    from . import commands, map as map_command, show

    add_command("demo", "run the bundled rivet grasp: stiffness, analysis and a synthesis", commands.setup_demo,
                commands.run_demo)
    add_command("stiffness", "forward stiffness K_b, K_J, K_e of a grasp file, with its analysis",
                commands.setup_stiffness, commands.run_stiffness)
    add_command("synthesize", "joint stiffness K_θ for a desired K_e (thesis eqs. 3.42-3.56)",
                commands.setup_synthesize, commands.run_synthesize)
    add_command("hands", "list the bundled and example-robot-data hands", commands.setup_hands, commands.run_hands)
    add_command("map", map_command.MAP_HELP, map_command.setup_map, map_command.run_map)
    from ..friction import cli_slip
    add_command("slip", "slip measures under a load: alpha, deltaV, first contact to slip (thesis ch. 4)",
                cli_slip.setup, cli_slip.run)
    from ..sliding import cli_slide
    add_command("slide", "quasistatic sliding of one contact under a frame motion (thesis ch. 5)",
                cli_slide.setup, cli_slide.run)
    add_command("show", show.HELP, show.setup, show.run)


def _parser_class():
    import argparse

    class _Parser(argparse.ArgumentParser):
        def error(self, message):  # one line, exit 2 (argparse's default also prints the usage)
            raise UsageError(f"{message} (see '{self.prog} --help')")

    return _Parser


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of every registered command."""
    import argparse

    from .. import __version__
    if not COMMANDS:
        _register_commands()
    _Parser = _parser_class()
    p = _Parser(prog=PROG, description="Grasp stiffness with compliance and friction (Kao 1990) on URDF hands.")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, cmd in COMMANDS.items():
        sp = sub.add_parser(name, help=cmd.help, description=cmd.help)
        sp.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
        cmd.setup(sp)
        sp.set_defaults(run_command=cmd.run)
    return p


def _error(msg: str) -> None:
    msg = " ".join(str(msg).split())  # one line
    try:
        print(f"{PROG}: error: {msg}", file=sys.stderr)
    except (OSError, ValueError):  # stderr closed too: nothing left to tell
        pass


def _one_line_warnings(debug: bool = False):
    from contextlib import contextmanager

    return contextmanager(_warnings_block)(debug)


def _warnings_block(debug: bool):
    import warnings

    from ..errors import GraspWarning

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


def _stdout_usable() -> bool:
    """False when the standard output is closed (``pingrasp hands >&-``: Python sets sys.stdout to None, or its
    file descriptor is gone)."""
    out = sys.stdout
    if out is None:
        return False
    try:
        fd = out.fileno()
    except Exception:  # noqa: BLE001 - an in-memory stream (tests, notebooks): usable
        return True
    import os
    try:
        os.fstat(fd)
    except OSError:
        return False
    return True


def _run(argv: list, debug: bool) -> int:
    if not _stdout_usable():
        raise UsageError("the standard output is closed: nothing could be printed (redirect it instead, e.g. "
                         ">/dev/null)")
    parser = build_parser()
    with _one_line_warnings(debug):
        args = parser.parse_args(argv)
        if args.command is None:
            raise UsageError(f"no command given; commands: {', '.join(COMMANDS)} (see '{PROG} --help')")
        code = int(args.run_command(args) or 0)
    sys.stdout.flush()  # a closed stdout must fail here, inside the error handling, not at exit
    return code


def main(argv=None) -> int:
    """Entry point of the ``pingrasp`` console script; returns the exit code.

    Examples
    --------
    >>> import contextlib, io
    >>> err = io.StringIO()
    >>> with contextlib.redirect_stderr(err):
    ...     code = main(["stiffness", "/no/such/grasp.yaml"])
    >>> code, err.getvalue().strip()
    (2, 'pingrasp: error: grasp file not found: /no/such/grasp.yaml')
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        import traceback

        from ..errors import PingraspError
        try:
            return _run(argv, debug)
        except SystemExit as exc:  # --help / --version
            return exc.code if isinstance(exc.code, int) else 0
        except BrokenPipeError:
            _silence_stdout()
            _error("the output was closed before everything was written")
            return 1
        except (UsageError, PingraspError, OSError) as exc:
            if debug:
                traceback.print_exc()
            _error(exc)
            return 2
        except Exception as exc:  # noqa: BLE001
            if debug:
                traceback.print_exc()
            _error(f"unexpected {type(exc).__name__}: {exc} (run with --debug for the traceback)")
            return 1
    except KeyboardInterrupt:  # also during start-up (imports)
        _error("interrupted")
        return 130


def _silence_stdout() -> None:
    """After a broken pipe: point stdout at /dev/null, so that the interpreter's final flush does not print
    'Exception ignored ... BrokenPipeError' (the Python documentation's recipe)."""
    try:
        import os
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
