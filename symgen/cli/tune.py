"""`symgen tune`: the gains α, K_r, Γ proposed for the controller's rate, printed or written into a
new robot file.

May import: derivation, description, errors, gains, outfile and its own package (common).
"""

from __future__ import annotations

import argparse
import sys

from ..errors import RobotFileError, printable
from .common import EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_OK, STATUS_MARK


def cmd_tune(args: argparse.Namespace) -> int:
    """Propose α, K_r, Γ (`symgen.gains.propose`); print them; with -o write a new robot file."""
    from pathlib import Path

    from ..derivation import Derivation
    from ..description import load_robot
    from ..gains import DEFAULT_BANDWIDTH_HZ, ProposalError, TuneFileError, propose, write_tuned
    from ..outfile import refuse_output

    if args.bandwidth is not None and not (args.bandwidth > 0 and args.bandwidth < float("inf")):
        print(f"error: --bandwidth: expected a positive frequency in Hz, got {args.bandwidth}", file=sys.stderr)
        return EXIT_BAD_INPUT
    robot = load_robot(args.robot)
    if robot.links is None:
        raise RobotFileError(robot.path, "links", "missing required key (the gains depend on the inertia)")
    output = Path(args.output) if args.output is not None else None  # -o "": refused below, not ignored
    if output is not None:  # refused before the work
        refuse_output(output, [Path(robot.path)], args.force)
    try:
        proposal = propose(Derivation(robot), args.bandwidth)
    except ProposalError as exc:
        if exc.key is not None:
            raise RobotFileError(robot.path, exc.key, str(exc)) from None
        print(f"error: {printable(robot.path)}: {exc}", file=sys.stderr)
        return EXIT_CHECK_FAILED
    values = proposal.yaml_values()
    bandwidth = DEFAULT_BANDWIDTH_HZ if args.bandwidth is None else args.bandwidth
    print(f"symgen tune {printable(robot.path)}  ({robot.name}: dt = {proposal.report.dt:g} s, target bandwidth "
          f"{bandwidth:g} Hz, proposed {proposal.bandwidth_hz:.3g} Hz)")
    for key, value in values.items():
        print(f"  {key}: {value}")
    for note in proposal.notes:
        print(f"  note: {note}")
    for margin in proposal.report.margins.values():
        print(f"  {STATUS_MARK[margin.status]}  {margin.line(proposal.report.dt)}")
    if proposal.report.status == "fail":  # an unstable proposal is a failure, never written
        worst = proposal.report.worst()
        print(f"error: no gains found that hold at dt = {proposal.report.dt:g} s: {worst.line(proposal.report.dt)}"
              + ("; nothing written" if output is not None else ""), file=sys.stderr)
        return EXIT_CHECK_FAILED
    if output is not None:
        try:
            write_tuned(Path(robot.path), output, proposal, force=args.force, source_text=robot.source_text)
        except TuneFileError as exc:
            print(f"error: {printable(robot.path)}: {printable(str(exc))}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"  wrote {printable(str(output))} (the input with only controller.alpha, Kr and Gamma changed)")
    return EXIT_OK
