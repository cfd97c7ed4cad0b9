"""The ``pathopt`` command line (also ``python -m pathopt``): parse, dispatch, and the one-line errors
and exit codes. Each command is a module of :mod:`pathopt.commands` that registers its own parser;
the options they share are :mod:`pathopt.options`.

Subcommands::

    pathopt length TARGETS [--robot irb140|ROBOT.yaml|ROBOT.urdf] [--interp cubic] [--density 320] [--json]
                           [--allow-out-of-limits] [--tool X,Y,Z[,RX,RY,RZ]] [--base LINK] [--tip LINK]
    pathopt bench fk [--samples N] [--repeats R] [--robot NAME] [--tool ...] [--json]
    pathopt demo
    pathopt reproduce [--out DIR]
    pathopt optimize TARGETS --out DIR [--time-budget movej|none|SECONDS|PCT%] [--vel-scale X] [--acc-scale Y] ...
    pathopt pareto TARGETS --out DIR [--points N] [--maxtime S | --maxeval N] ...
    pathopt run EXPERIMENT.yaml [--workers N] [--resume] [--out DIR] [--scheduler tcp://HOST:PORT]
    pathopt view RESULT_DIR [--out FILE.html]
    pathopt export RESULT_DIR [--format rapid|krl|fanuc|urscript|csv|json] [--out FILE] [--force] [--prefix P] ...

Files and options are in degrees and the tables in metres (lengths), seconds (cycle times) and degrees
(joints).
Bad input prints one line ``pathopt: error: FILE:LINE: field: message`` on stderr and exits 2;
Ctrl-C exits 130.
"""
from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from typing import Optional, Sequence

from pathopt._core import Error, __version__
from pathopt._io import InputError
from pathopt.commands import COMMANDS
from pathopt.options import PROG, check_integers, one_line, tool_from_text, warn

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors as one line ``pathopt: error: ...`` and exit code 2."""

    def error(self, message: str):  # noqa: D401 (argparse's hook)
        self.exit(2, f"{PROG}: error: {one_line(self.prog)}: {one_line(message)} (see {self.prog} --help)\n")



def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``pathopt`` command: each command of :data:`pathopt.commands.COMMANDS`
    registers its own."""
    parser = _Parser(
        prog=PROG, description="Shorter Cartesian tool paths for industrial arms.",
        epilog="Files are degrees (targets) and mm or m / deg or rad (robot YAML, as declared); "
               "lengths print in metres.")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"pathopt.commands.{name}").add_parser(sub)
    parser.set_defaults(func=None, subparser=parser)
    return parser


def _error_text(exc: BaseException) -> str:
    if isinstance(exc, OSError) and not isinstance(exc, InputError) and exc.strerror:
        where = exc.filename if exc.filename is not None else None
        return f"{where}: {exc.strerror}" if where else exc.strerror
    return str(exc) or type(exc).__name__


def _terminate_like_ctrl_c() -> None:
    """SIGTERM (a scheduler or `kill`) stops like Ctrl-C: the search keeps its best, finished files
    stay, nothing is left half-written. Only in the main thread of the main process."""
    from pathopt._io import record_signal

    def handler(signum, frame):
        record_signal(signum)  # so that a phase that turns the interrupt into another error still knows
        raise KeyboardInterrupt
    try:
        signal.signal(signal.SIGTERM, handler)
        if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:  # an ignored Ctrl-C (nohup, cmd &) stays so
            signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread
        pass


def _warnings_as_lines() -> None:
    """pathopt's own warnings (e.g. a degrees file that looks like radians) as ``pathopt: warning: ...``."""
    import warnings
    from pathopt.targets import RadiansWarning
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, RadiansWarning):
            warn(str(message))
        else:
            shown(message, category, filename, lineno, file, line)
    warnings.showwarning = show


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit code:
    0 success, 2 bad input (one line on stderr), 130 interrupted (Ctrl-C or SIGTERM)."""
    _terminate_like_ctrl_c()
    _warnings_as_lines()
    try:
        parser = build_parser()
        args = parser.parse_args(None if argv is None else list(argv))
        if args.func is None:
            args.subparser.print_help(sys.stderr)
            return 2
        tool_from_text(getattr(args, "robot_tool", None))  # --tool X,Y,Z[,RX,RY,RZ] refused before any work
        check_integers(args)
        from pathopt.result_folder import manifest_optional
        with manifest_optional(bool(getattr(args, "no_manifest", False))):
            return args.func(args)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted: nothing was written (a result folder is replaced only whole)", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # stdout closed early (e.g. piped into head): quiet, and no second error at exit.
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return 1
    except (Error, ValueError, OSError) as e:
        print(f"{PROG}: error: {one_line(_error_text(e))}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
