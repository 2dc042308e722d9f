"""`symgen excite` (the excitation trajectory: CSV, JSON, plot) and `symgen identify` (the base
parameters from logs: an identified robot file and its report).

May import: api, description, errors, identification, jsontext, outfile, progress and its own package (common).
"""

from __future__ import annotations

import argparse
import sys

from .. import jsontext
from ..errors import printable
from ..outfile import refuse_output, write_atomically
from ..progress import Stages
from .common import EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_OK, show_progress


def _side_files(output, suffixes: tuple[str, ...]) -> list:  # noqa: ANN001 - Path
    """The files written beside ``output`` (same stem): TRAJ.json and TRAJ.png beside TRAJ.csv."""
    return [output.with_suffix(suffix) for suffix in suffixes]


def cmd_excite(args: argparse.Namespace) -> int:
    """Design the Fourier excitation trajectory (`identification.excitation`); write CSV, JSON, plot."""
    from pathlib import Path

    from ..description import load_robot
    from ..identification.excitation import MAX_SAMPLES, csv_text, design, samples, torque_excess
    from ..identification.model import identification_model
    from ..identification.report import save_figure, trajectory_plot
    from ..outfile import refuse_output, write_atomically

    for option, value in (("--duration", args.duration), ("--period", args.period)):
        if value is not None and not (0 < value < float("inf")):
            print(f"error: {option}: expected a positive number of seconds, got {value}", file=sys.stderr)
            return EXIT_BAD_INPUT
    if not 0 <= args.iterations <= 10_000:
        print(f"error: --iterations: expected a whole number from 0 to 10000, got {args.iterations}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not 2 <= args.harmonics <= 20:
        print(f"error: --harmonics: expected a whole number from 2 to 20, got {args.harmonics}", file=sys.stderr)
        return EXIT_BAD_INPUT
    robot = load_robot(args.robot)
    period = args.period or 10.0
    duration = args.duration or period
    if abs(duration / period - round(duration / period)) > 1e-9 or round(duration / period) < 1:
        print(f"error: --duration {duration:g}: expected a whole number of periods ({period:g} s), so that the "
              "trajectory ends at rest", file=sys.stderr)
        return EXIT_BAD_INPUT
    dt = robot.controller.dt if robot.controller is not None else 0.001
    if duration / dt > MAX_SAMPLES:  # before the work: np.arange of 1e300 samples is a traceback
        print(f"error: --duration {duration:g}: {duration / dt + 1:.3g} samples at dt = {dt:g} s, more than "
              f"{MAX_SAMPLES:g} (a shorter log, or several)", file=sys.stderr)
        return EXIT_BAD_INPUT
    output = Path(args.output)
    side = _side_files(output, (".json", ".png"))
    for target in (output, *side):  # refused before the work: never the robot file, nothing over a file
        refuse_output(target, [Path(robot.path)], args.force)
    if output.suffix.lower() != ".csv":
        print(f"error: -o {printable(args.output)}: expected a .csv file (the JSON and the plot go beside it)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    stages = Stages(enabled=show_progress(args))
    if stages.enabled:
        print(f"symgen excite {printable(robot.path)}: {robot.name}, n = {robot.n}", file=sys.stderr)
    with stages("regressor (generated C, cached)"):
        model = identification_model(robot)
    with stages(f"optimise {args.harmonics} harmonics per joint"):
        excitation = design(model, robot, period=period, harmonics=args.harmonics, seed=args.seed,
                            iterations=args.iterations)
    t, q, qd, qdd = samples(excitation.trajectory, duration, dt)
    excess = torque_excess(model, robot, q, qd, qdd)
    if excess is not None:  # the trajectory the rig would run breaks the file's torque limit: written, it was exit 0
        joint, peak, limit = excess
        print(f"error: {printable(robot.path)}: joint {joint + 1}: the prior needs {peak:.3g} N m along every "
              f"trajectory tried, above its torque limit {limit:.3g} N m (controller.torque_limit, "
              "motor_torque_limit)", file=sys.stderr)
        return EXIT_BAD_INPUT
    data = {"generator": "symgen excite", "robot": robot.name, "duration": duration, "dt": dt,
            "harmonics": args.harmonics, "trajectory": excitation.trajectory.as_data(),
            "condition_number": excitation.condition,
            "random_condition_numbers": excitation.random_conditions, "base_parameters": model.names}
    with stages("write"):
        write_atomically(output, csv_text(t, q, qd, qdd))
        write_atomically(side[0], jsontext.dumps(data, indent=2) + "\n")
        plotted = not args.no_plots and save_figure(side[1], trajectory_plot(t, q, qd))
    print(f"symgen excite {printable(robot.path)}  ({robot.name}: {duration:g} s, period {period:g} s, "
          f"{args.harmonics} harmonics, p = {model.p})")
    print(f"  condition number of the base regressor: {excitation.condition:.4g} "
          f"(random trajectories of the same class: median {excitation.random_condition:.4g}, "
          f"best {min(excitation.random_conditions):.4g} of {len(excitation.random_conditions)})")
    written = [output, side[0]] + ([side[1]] if plotted else [])
    print(f"  wrote {', '.join(printable(str(p)) for p in written)}")
    return EXIT_OK


def cmd_identify(args: argparse.Namespace) -> int:
    """Base parameters from logs (OLS, WLS, physically consistent); a new robot file and a report."""
    import time
    from pathlib import Path

    from ..api import robot_from_text
    from ..description import load_robot
    from ..identification import run

    output = Path(args.output)
    report_path = output.with_name(output.stem + ".report.json")
    inputs = [Path(args.robot), *map(Path, args.logs), *map(Path, args.validate or [])]
    for target in (output, report_path):  # refused before the work
        refuse_output(target, inputs, args.force)
    robot = load_robot(args.robot)
    stages = Stages(enabled=show_progress(args))
    start = time.perf_counter()
    try:
        result = run.identify(robot, args.logs, args.validate or [], args.method, stages)
    except run.BadLogError as exc:
        print(f"error: {printable(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    text = result.robot_text
    with stages("write"):
        write_atomically(output, text, lambda written: robot_from_text(written.read_text(encoding="utf-8"),
                                                                       args.output))
        result.report["seconds"]["total"] = time.perf_counter() - start
        write_atomically(report_path, jsontext.dumps(result.report, indent=2, ensure_ascii=False) + "\n")
        plots = [] if args.no_plots else run.write_plots(result, output)
    run.print_summary(result, args, sys.stdout)
    print(f"  wrote {', '.join(printable(str(p)) for p in [output, report_path, *plots])}")
    return EXIT_OK if result.valid else EXIT_CHECK_FAILED
