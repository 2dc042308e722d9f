"""`symgen check` (the model's properties, PASS/FAIL lines or JSON) and `symgen params` (the base
parameters' table).

May import: checks, derivation, description, errors, jsontext, parameters, progress and its own package (common).
"""

from __future__ import annotations

import argparse
import sys

from .. import jsontext
from ..errors import RobotFileError, printable
from ..progress import Stages
from .common import EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_OK, STATUS_MARK, load_warned, show_progress

MAX_SAMPLES = 100_000  # `check --samples`: one J̄ and its SVD each (time measured in docs/hardening.md)


def cmd_check(args: argparse.Namespace) -> int:
    if not 1 <= args.samples <= MAX_SAMPLES:
        print(f"error: --samples: expected a whole number from 1 to {MAX_SAMPLES}, got {args.samples}", file=sys.stderr)
        return EXIT_BAD_INPUT
    robot = load_warned(args)  # a bad file fails here, before SymPy and CasADi are imported (~1 s)
    from ..checks import check_robot, findings_as_data

    stages = Stages(enabled=show_progress(args))
    if stages.enabled:
        print(f"symgen check {printable(robot.path)}: {robot.name}, n = {robot.n}", file=sys.stderr)
    findings = check_robot(robot, samples=args.samples, stages=stages)
    report = findings_as_data(robot, findings)
    if args.json:
        print(jsontext.dumps(report, indent=2, ensure_ascii=False))
    else:
        form = "joint frames" if robot.convention == "frames" else f"{robot.convention} DH"
        print(f"symgen check {printable(robot.path)}  ({robot.name}, {form})")
        for finding in findings:
            print(f"  {STATUS_MARK[finding.status]}  {finding.check:<18} {finding.message}")
        print("all checks passed" if report["passed"] else "some checks FAILED")
    return EXIT_OK if report["passed"] else EXIT_CHECK_FAILED


def cmd_params(args: argparse.Namespace) -> int:
    from ..derivation import Derivation
    from ..description import load_robot
    from ..parameters import report

    robot = load_robot(args.robot)
    if robot.links is None:
        raise RobotFileError(robot.path, "links", "missing required key (the parameterization needs link data)")
    data = report(Derivation(robot).parameterization)
    if args.json:
        print(jsontext.dumps(data, indent=2, ensure_ascii=False))
        return EXIT_OK
    print(f"symgen params {printable(robot.path)}  ({robot.name}): {data['standard_count']} standard parameters, "
          f"{data['base_count']} base parameters ({'exact' if data['exact'] else 'floating-point'} groupings)")
    print(f"  {'#':>3}  {'name':<8} {'nominal':>14}  {'est.':<4} expression in the standard parameters")
    for row in data["base"]:
        mark = "yes" if row["estimated"] else "no"
        print(f"  {row['index']:>3}  {row['name']:<8} {row['nominal']:>14.8g}  {mark:<4} {row['expression']}")
    print(f"  no effect on the dynamics: {', '.join(data['no_effect']) or 'none'}")
    return EXIT_OK
