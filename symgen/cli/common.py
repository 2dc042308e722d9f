"""What every command shares: the exit statuses, the status marks, --strict's help, the progress
options, and the robot file loaded with its warnings on stderr.

May import: description, errors; nothing else of symgen.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import printable

EXIT_OK, EXIT_CHECK_FAILED, EXIT_BAD_INPUT, EXIT_ENVIRONMENT = 0, 1, 2, 3
STATUS_MARK = {"pass": "PASS", "fail": "FAIL", "warn": "WARN", "info": "    "}
STRICT_HELP = "an angle above 2*pi or a revolute limit beyond +-2*pi (degrees?) is an error (exit 2), not a warning"


def load_warned(args: argparse.Namespace):  # noqa: ANN201 - a Robot
    """The robot file through the loader, with --strict; each warning (a radian value that looks like
    degrees) one line on stderr."""
    from ..description import load_robot

    robot = load_robot(args.robot, strict=args.strict)
    for warning in robot.warnings:
        print(f"warning: {printable(warning)} (--strict: an error)", file=sys.stderr)
    return robot


def add_progress_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
    group.add_argument("--progress", action="store_true",
                       help="progress lines on stderr even when it is not a terminal (default: only on a terminal)")


def show_progress(args: argparse.Namespace) -> bool:
    """Progress goes to an interactive stderr by default, so that a script reading stderr sees
    only the one-line error of a failure; --progress forces it, --quiet silences it."""
    if args.quiet:
        return False
    return args.progress or sys.stderr.isatty()
