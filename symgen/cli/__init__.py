"""The symgen command line: `main` runs one command (`parser.py` has them all) and turns each error
into its one line on stderr and its exit status.

Exit status: 0 all good, 1 a check or the verification of generated code failed,
2 invalid input (one line on stderr, nothing written), 3 an environment problem
(no C compiler, output folder not writable).

May import: errors, interrupt, outfile, progress and its own package (common, parser).
"""

from __future__ import annotations

import os
import signal
import sys

# Only light modules at the top: the heavy ones (SymPy, SymEngine, CasADi) are imported inside
# `main`, where a Ctrl-C during start-up is one line too.
from ..errors import GenerationError, HostEnvironmentError, RobotFileError, printable
from ..interrupt import run_interruptible, terminating_signals_interrupt
from ..outfile import OutputFileError
from ..progress import close_open_line
from .common import EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_ENVIRONMENT, EXIT_OK
from .parser import build_parser


def main(argv: list[str] | None = None, exit_on_interrupt: bool = False) -> int:
    """Run one command; the exit status.  Ctrl-C stops it within a fraction of a second, with one
    line and status 130, wherever it is (see `symgen.interrupt`); ``exit_on_interrupt`` (the
    console script) then ends the process at once instead of returning while the worker thread
    is still inside a long SymEngine or compiler call.  SIGTERM and SIGHUP act as Ctrl-C (status
    128 + the signal's number), from the start."""
    with terminating_signals_interrupt():
        return _main(argv, exit_on_interrupt)


def _main(argv: list[str] | None, exit_on_interrupt: bool) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return run_interruptible(args.func, args)
    except (RobotFileError, OutputFileError) as exc:
        print(f"error: {printable(str(exc))}" if isinstance(exc, OutputFileError) else f"error: {exc}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # output piped into `head`
        return EXIT_OK
    except GenerationError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_CHECK_FAILED
    except HostEnvironmentError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ENVIRONMENT
    except KeyboardInterrupt as exc:
        note, signum = getattr(exc, "note", ""), getattr(exc, "signum", signal.SIGINT)
        close_open_line()
        by = "" if signum == signal.SIGINT else f" by {signal.Signals(signum).name}"
        print(f"error: interrupted{by}" + (f"; {note}" if note else ""), file=sys.stderr, flush=True)
        if exit_on_interrupt:
            sys.stdout.flush()
            os._exit(128 + signum)
        return 128 + signum


def entry() -> None:
    """The `symgen` console script.  The process ends as soon as the command has returned and its
    output is flushed: every file the command writes is closed by then, and the interpreter's
    teardown would only free the symbolic and CasADi graphs object by object (0.35-0.4 s after a
    7-DOF `symgen generate`, docs/performance.md)."""
    status = main(exit_on_interrupt=True)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (`| head`) or stream: nothing more can be said
            pass
    os._exit(status)
