"""`symgen excite` (the excitation trajectory: CSV, JSON, plot) and `symgen identify` (the base
parameters from logs: an identified robot file and its report).

May import: api, description, errors, identification, jsontext, outfile, progress and its own package (common).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .. import jsontext
from ..errors import printable
from ..outfile import refuse_output, write_atomically
from ..progress import Stages
from .common import EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_OK, show_progress

if TYPE_CHECKING:  # the heavy modules are imported by the commands, not at symgen.cli's start
    import numpy as np

    from ..description import Robot
    from ..identification.excitation import Excitation
    from ..identification.model import IdentificationModel


def _side_files(output: Path, suffixes: tuple[str, ...]) -> list[Path]:
    """The files written beside ``output`` (same stem): TRAJ.json and TRAJ.png beside TRAJ.csv."""
    return [output.with_suffix(suffix) for suffix in suffixes]


class _InputError(ValueError):
    """The one line (after 'error: ') of an excite run refused before anything is written (exit 2)."""


@dataclass(frozen=True)
class _Timing:
    period: float  # s, of the Fourier series
    duration: float  # s, a whole number of periods
    dt: float  # s, the controller's period: the trajectory's sample interval


def cmd_excite(args: argparse.Namespace) -> int:
    """Design the Fourier excitation trajectory (`identification.excitation`); write CSV, JSON, plot."""
    try:
        return _excite(args)
    except _InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _excite(args: argparse.Namespace) -> int:
    """`cmd_excite`'s steps in order: options, robot file, timing and outputs checked before the work."""
    from ..description import load_robot
    from ..identification.excitation import design, samples
    from ..identification.model import identification_model

    _check_design_options(args)
    robot = load_robot(args.robot)
    timing = _timing(args, robot)
    output, side = _checked_outputs(args, robot)
    stages = Stages(enabled=show_progress(args))
    if stages.enabled:
        print(f"symgen excite {printable(robot.path)}: {robot.name}, n = {robot.n}", file=sys.stderr)
    with stages("regressor (generated C, cached)"):
        model = identification_model(robot)
    with stages(f"optimise {args.harmonics} harmonics per joint"):
        excitation = design(model, robot, period=timing.period, harmonics=args.harmonics, seed=args.seed,
                            iterations=args.iterations)
    sampled = samples(excitation.trajectory, timing.duration, timing.dt)
    _check_torques(model, robot, sampled)
    data = _excitation_data(args, robot, model, excitation, timing)
    with stages("write"):
        written = _write_excitation(args, output, side, data, sampled)
    _print_excitation(args, robot, model, excitation, timing, written)
    return EXIT_OK


def _check_design_options(args: argparse.Namespace) -> None:
    """--duration, --period, --iterations and --harmonics within their ranges (before the robot file)."""
    for option, value in (("--duration", args.duration), ("--period", args.period)):
        if value is not None and not (0 < value < float("inf")):
            raise _InputError(f"{option}: expected a positive number of seconds, got {value}")
    if not 0 <= args.iterations <= 10_000:
        raise _InputError(f"--iterations: expected a whole number from 0 to 10000, got {args.iterations}")
    if not 2 <= args.harmonics <= 20:
        raise _InputError(f"--harmonics: expected a whole number from 2 to 20, got {args.harmonics}")


def _timing(args: argparse.Namespace, robot: Robot) -> _Timing:
    """The period (default 10 s), the duration (default one period) and dt (the controller's, else 1 ms):
    a whole number of periods, so that the trajectory ends at rest, of at most MAX_SAMPLES samples."""
    from ..identification.excitation import MAX_SAMPLES

    period = args.period or 10.0
    duration = args.duration or period
    if abs(duration / period - round(duration / period)) > 1e-9 or round(duration / period) < 1:
        raise _InputError(f"--duration {duration:g}: expected a whole number of periods ({period:g} s), so that the "
                          "trajectory ends at rest")
    dt = robot.controller.dt if robot.controller is not None else 0.001
    if duration / dt > MAX_SAMPLES:  # before the work: np.arange of 1e300 samples is a traceback
        raise _InputError(f"--duration {duration:g}: {duration / dt + 1:.3g} samples at dt = {dt:g} s, more than "
                          f"{MAX_SAMPLES:g} (a shorter log, or several)")
    return _Timing(period, duration, dt)


def _checked_outputs(args: argparse.Namespace, robot: Robot) -> tuple[Path, list[Path]]:
    """-o TRAJ.csv and the TRAJ.json, TRAJ.png beside it (`_side_files`), each checked by `refuse_output`."""
    output = Path(args.output)
    side = _side_files(output, (".json", ".png"))
    for target in (output, *side):  # refused before the work: never the robot file, nothing over a file
        refuse_output(target, [Path(robot.path)], args.force)
    if output.suffix.lower() != ".csv":
        raise _InputError(f"-o {printable(args.output)}: expected a .csv file (the JSON and the plot go beside it)")
    return output, side


def _check_torques(model: IdentificationModel, robot: Robot, sampled: tuple[np.ndarray, ...]) -> None:
    """The trajectory's torques under the prior within the file's torque limits, else refused."""
    from ..identification.excitation import torque_excess

    excess = torque_excess(model, robot, *sampled[1:])
    if excess is not None:  # the trajectory the rig would run breaks the file's torque limit: written, it was exit 0
        joint, peak, limit = excess
        raise _InputError(f"{printable(robot.path)}: joint {joint + 1}: the prior needs {peak:.3g} N m along every "
                          f"trajectory tried, above its torque limit {limit:.3g} N m (controller.torque_limit, "
                          "motor_torque_limit)")


def _excitation_data(args: argparse.Namespace, robot: Robot, model: IdentificationModel, excitation: Excitation,
                     timing: _Timing) -> dict:
    """TRAJ.json's content: the trajectory's coefficients, its condition number and the random ones'."""
    return {"generator": "symgen excite", "robot": robot.name, "duration": timing.duration, "dt": timing.dt,
            "harmonics": args.harmonics, "trajectory": excitation.trajectory.as_data(),
            "condition_number": excitation.condition,
            "random_condition_numbers": excitation.random_conditions, "base_parameters": model.names}


def _write_excitation(args: argparse.Namespace, output: Path, side: list[Path], data: dict,
                      sampled: tuple[np.ndarray, ...]) -> list[Path]:
    """TRAJ.csv (t, q, q̇, q̈), TRAJ.json and, unless --no-plots, TRAJ.png; the files written."""
    from ..identification.excitation import csv_text
    from ..identification.report import save_figure, trajectory_plot

    write_atomically(output, csv_text(*sampled))
    write_atomically(side[0], jsontext.dumps(data, indent=2) + "\n")
    plotted = not args.no_plots and save_figure(side[1], trajectory_plot(*sampled[:3]))
    return [output, side[0]] + ([side[1]] if plotted else [])


def _print_excitation(args: argparse.Namespace, robot: Robot, model: IdentificationModel, excitation: Excitation,
                      timing: _Timing, written: list[Path]) -> None:
    """The summary on stdout: the trajectory, its condition number beside the random ones', the files."""
    print(f"symgen excite {printable(robot.path)}  ({robot.name}: {timing.duration:g} s, period {timing.period:g} s, "
          f"{args.harmonics} harmonics, p = {model.p})")
    print(f"  condition number of the base regressor: {excitation.condition:.4g} "
          f"(random trajectories of the same class: median {excitation.random_condition:.4g}, "
          f"best {min(excitation.random_conditions):.4g} of {len(excitation.random_conditions)})")
    print(f"  wrote {', '.join(printable(str(p)) for p in written)}")


def cmd_identify(args: argparse.Namespace) -> int:
    """Base parameters from logs (OLS, WLS, physically consistent); a new robot file and a report."""
    import time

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
