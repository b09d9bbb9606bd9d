"""`cagepipe <verb>`: the command line that Snakemake rules, users and checks call.

Every verb reports bad input as one line `cagepipe <verb>: error: <input>: <problem>` on
stderr and exits with status 2; no traceback. SIGINT and SIGTERM end a verb with one line and
status 130 or 143. A verb's outputs are committed together (`cagepipe.files.output_set`).
Each verb lives in its own module, imported only when that verb runs, so a job pays for the
libraries of its own stage alone.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
import typing

from cagepipe.errors import CagepipeError, one_line
from cagepipe.files import output_set

EXIT_BAD_INPUT = 2
EXIT_SIGNAL_BASE = 128


class Terminated(BaseException):
    """Raised in the main thread when the process receives SIGTERM."""


class UsageError(CagepipeError):
    """A command line argparse refuses (unknown flag, missing or unparsable value)."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is the one error line (`UsageError`), not usage + exit."""

    def error(self, message: str) -> typing.NoReturn:
        raise UsageError(message)


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated


# verb -> (module under cagepipe.cli, function adding its subparser, one-line help)
VERBS = {
    "cage": ("cage", "_add_cage", "caging test of a polygon by a four-finger formation"),
    "shapes": ("shapes", "_add_shapes", "shape sets: Alg. 1 random shapes, MPEG-7 silhouettes"),
    "study": ("study", "_add_study", "the formation study: shards, tables, figures, claims"),
    "capture": ("capture", "_add_capture", "SR4000 captures (MCAP)"),
    "perceive": ("perceive", "_add_perceive", "target polygon of an SR4000 capture"),
    "cspace": ("cspace", "_add_cspace", "C-space maps of the one-actuator hand around an object"),
    "plan": ("plan", "_add_plan", "grasp plan by caging with the one-actuator hand"),
    "replay": ("replay", "_add_replay", "replay a grasp plan on the Katana (sim or ros2 MCAP)"),
    "robustness": ("robustness", "_add_robustness", "grasp robustness under SR4000 noise"),
    "report": ("report", "_add_report", "result pages of docs/results/ from results/"),
}


def build_parser(verbs: list[str] | None = None) -> argparse.ArgumentParser:
    """The `cagepipe` parser with the given verbs fully defined (default: all of them)."""
    parser = _Parser(prog="cagepipe", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    for verb, (module, adder, text) in VERBS.items():
        if verbs is None or verb in verbs:
            getattr(importlib.import_module(f"cagepipe.cli.{module}"), adder)(sub)
        else:
            sub.add_parser(verb, help=text)
    return parser


def _deliver_again(unraisable: typing.Any) -> None:
    """`sys.unraisablehook` of a verb: a signal's exception raised where Python can only
    print it (a weakref callback of the import machinery, a finaliser) would be printed as a
    traceback and swallowed; its signal is raised again instead, 50 ms later from another
    thread (raised here, it would land in this hook and be swallowed again), so that the main
    thread ends the verb as for any signal. Other unraisable exceptions go to the default
    hook."""
    exc = unraisable.exc_value
    if isinstance(exc, KeyboardInterrupt | Terminated):
        signum = signal.SIGINT if isinstance(exc, KeyboardInterrupt) else signal.SIGTERM
        threading.Timer(0.05, signal.raise_signal, (signum,)).start()
        return
    sys.__unraisablehook__(unraisable)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit status. The SIGTERM handler and the unraisable
    hook it installs are restored on return, so an in-process call leaves the caller's
    signal handling alone."""
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    hook, sys.unraisablehook = sys.unraisablehook, _deliver_again
    try:
        return _run(sys.argv[1:] if argv is None else argv)
    finally:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = hook


def _run(argv: list[str]) -> int:
    verb = argv[0] if argv and argv[0] in VERBS else "?"
    try:
        try:
            args = build_parser([verb] if verb in VERBS else None).parse_args(argv)
            with output_set():
                return args.handler(args)
        except (ImportError, SystemError) as exc:
            # a signal inside a C extension's init, or inside a compiled kernel (numba,
            # MuJoCo, OpenCV) that returned with the handler's exception set, arrives as these
            raise _signal_in(exc) or exc from None
    except (CagepipeError, UnicodeDecodeError, OverflowError) as exc:
        return _fail(verb, str(exc))
    except OSError as exc:
        where = next((f for f in (exc.filename2, exc.filename) if f is not None), "output")
        return _fail(verb, f"{where}: {exc.strerror or exc}")
    except MemoryError:
        return _fail(verb, "out of memory: reduce the grid, the sweep or the batch")
    except KeyboardInterrupt:
        print(f"cagepipe {verb}: interrupted (SIGINT)", file=sys.stderr)
        return EXIT_SIGNAL_BASE + signal.SIGINT
    except Terminated:
        print(f"cagepipe {verb}: terminated (SIGTERM)", file=sys.stderr)
        return EXIT_SIGNAL_BASE + signal.SIGTERM


def _signal_in(exc: BaseException) -> BaseException | None:
    """The KeyboardInterrupt or Terminated an exception was raised from, if any."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt | Terminated):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _fail(verb: str, message: str) -> int:
    prog = "cagepipe" if verb == "?" else f"cagepipe {verb}"
    print(f"{prog}: error: {one_line(message)}", file=sys.stderr)
    return EXIT_BAD_INPUT
