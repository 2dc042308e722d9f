"""`symgen simulate`: the command line of the simulation (`cmd_simulate`, and `register` for symgen.cli).

Part of the simulation stage (the last of the flow); imports the description, the write protocol's
errors and its siblings. Bad input (the robot file, `--torque-limit`, `--duration` or
`simulation.duration`: finite, at least dt, and a time series that fits in memory; an `--out`
folder holding files symgen did not write) is one line on stderr and exit 2 before anything is
generated or simulated; an `--out` that cannot be written is exit 3, also before the run; a start
where J̄ is singular (`simulation.q0`) is exit 2 before the loop; a diverging loop writes its finite
samples, one error line, exit 1.

May import: description, errors, output, the modules of its own package.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..description import load_robot
from ..description.sections import DEFAULT_DT
from ..errors import RobotFileError, printable
from ..output import OutputFolderError
from .analysis import print_summary, summarize
from .loop import DivergenceError, duration_problem, simulate
from .plots import check_out_folder, write_outputs
from .spec import simulation_spec

P_BOUND_PER_JOINT = 16  # base parameters per joint, at most (10 inertial + friction and drive terms): for
                        # the memory estimate before the parameterization is known


def _torque_limit_argument(text: str | None, n: int) -> list[float] | None:
    """`--torque-limit`: one value or n comma-separated values in N m (none/inf: unlimited)."""
    if text is None:
        return None
    try:
        values = [math.inf if v.strip().lower() in ("none", "inf") else float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError("expected a number, or comma-separated numbers (none: unlimited)") from None
    if any(not v > 0 for v in values):
        raise ValueError("torque limits must be positive")
    if len(values) not in (1, n):
        raise ValueError(f"expected 1 or n = {n} values")
    return values * n if len(values) == 1 else values


def cmd_simulate(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    spec = simulation_spec(robot)  # bad input fails here, before anything is generated
    try:
        torque_limit = _torque_limit_argument(args.torque_limit, robot.n)
    except ValueError as exc:
        print(f"error: --torque-limit: {exc}", file=sys.stderr)
        return 2
    duration = args.duration if args.duration is not None else spec.duration
    dt = robot.controller.dt if robot.controller is not None else DEFAULT_DT
    problem = duration_problem(duration, dt, robot.n, P_BOUND_PER_JOINT * robot.n)
    if problem is not None:
        if args.duration is None:
            raise RobotFileError(robot.path, "simulation.duration", problem)
        print(f"error: --duration: {problem}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path("simulation") / robot.name
    try:
        check_out_folder(out)  # before the run: a folder symgen must not touch, or cannot write
    except OutputFolderError as exc:
        print(f"error: --out: {exc}", file=sys.stderr)
        return 2
    print(f"symgen simulate {printable(robot.path)}  ({robot.name}: {duration:g} s, {args.controller} controller)")
    tty = sys.stderr if sys.stderr.isatty() else None
    try:
        result = simulate(robot, duration=duration, controller=args.controller, torque_limit=torque_limit,
                          progress=tty, log=sys.stdout)
    except DivergenceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    summary, series = summarize(result)
    try:
        written = write_outputs(result, summary, series, out, plots=not args.no_plots)
    except OutputFolderError as exc:  # changed during the run
        print(f"error: --out: {exc}", file=sys.stderr)
        return 2
    print_summary(summary)
    print(f"  wrote {', '.join(p.name for p in written)} to {out}/")
    if summary["diverged_at"] is not None:
        print(f"error: the closed loop diverged at t = {summary['diverged_at']:.4f} s (unstable at these gains and "
              f"this controller period); the samples up to then are in {out}/", file=sys.stderr)
        return 1
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add `symgen simulate` to the command line (hooked in through cli.EXTRA_COMMANDS)."""
    sim = sub.add_parser("simulate", help="run the generated controller in closed loop against a Pinocchio plant")
    sim.add_argument("robot", help="robot description (YAML) with a simulation: section")
    sim.add_argument("--duration", type=float,
                     help="simulated seconds (default: simulation.duration); at least dt, and the whole time "
                          "series must fit in memory (refused before the run otherwise)")
    sim.add_argument("--out", help="output folder (default: simulation/<name>/): absent, empty, or an earlier "
                                   "symgen simulation (only the files its symgen-simulation.json lists are replaced)")
    sim.add_argument("--controller", choices=("c", "python"), default="c",
                     help="generated C through ctypes (default) or the generated Python module")
    sim.add_argument("--torque-limit",
                     help="override controller.torque_limit: one value or n comma-separated values [N m]")
    sim.add_argument("--no-plots", action="store_true", help="write summary.json and timeseries.npz only")
    sim.set_defaults(func=cmd_simulate)
