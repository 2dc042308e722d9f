"""`symgen simulate`: the command line of the simulation (`cmd_simulate`, and `register` for symgen.cli).

Part of the simulation stage (the last of the flow); imports the description, the write protocol's
errors and its siblings. Bad input (the robot file, `--torque-limit`, `--duration` or
`simulation.duration`: finite, at least dt, and a time series that fits in memory; an `--out`
folder holding files symgen did not write, a `--plant-file` that is not a robot file of the same chain)
is one line on stderr and exit 2 before anything is generated or simulated; an `--out` that cannot
be written is exit 3, also before the run; a start where J̄ is singular (`simulation.q0`), a desired
trajectory that is not finite at a sample time (`simulation.task[i]`), or a `--generated` folder that
is not this arm's or fails the trust checks of :mod:`.reuse` (owner, mode, every file's SHA-256), is
exit 2 before the loop.
After the run the results are written and the verdict (:func:`.analysis.judge`, the criteria of
`simulation.pass`) decides: exit 0 only for "converged", else one line naming the criterion that
failed and when, and exit 1.

May import: codegen (for `--generated DIR`), description, errors, output, plant (for `--plant-file`), the modules of
its own package.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import RobotFileError, number, printable

if TYPE_CHECKING:
    from ..description import Robot
    from .loop import SimulationResult

# The closed loop's modules (and the description's, SymPy's) are imported by `cmd_simulate` and its steps, not here:
# symgen.cli registers this command at every start, `symgen --help` included.

def _torque_limit_argument(text: str | None, n: int) -> list[float] | None:
    """`--torque-limit`: one value or n comma-separated values in N m (none/inf: unlimited)."""
    if text is None:
        return None
    try:
        values = [math.inf if v.strip().lower() in ("none", "inf") else number(v) for v in text.split(",")]
    except ValueError:
        raise ValueError("expected a number, or comma-separated numbers (none: unlimited)") from None
    if any(not v > 0 for v in values):
        raise ValueError("torque limits must be positive")
    if len(values) not in (1, n):
        raise ValueError(f"expected 1 or n = {n} values")
    return values * n if len(values) == 1 else values


@dataclass(frozen=True)
class _Request:
    """What the checked options ask for: the robot file, the duration, the plant file and the folders."""

    robot: Robot
    duration: float
    torque_limit: list[float] | None
    plant_robot: Robot | None
    out: Path
    generated: Path | None


class _RefusedError(Exception):
    """An option or the run refused: ``error: <message>`` on stderr, and exit ``status``."""

    def __init__(self, message: str, status: int = 2) -> None:
        super().__init__(message)
        self.status = status


def cmd_simulate(args: argparse.Namespace) -> int:
    """`symgen simulate`: the options checked before anything runs, the closed loop, its files, then the
    verdict's exit status (0 only for "converged")."""
    from .analysis import summarize

    try:
        request = _checked_request(args)  # every option refused here, before anything is generated
        _print_heading(args, request)
        result = _closed_loop(args, request)
        summary, series = summarize(result)
        written = _written(result, summary, series, request.out, args.no_plots)
    except _RefusedError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.status
    _print_results(summary, written, request.out)
    return _verdict_status(summary, request.out)


def _checked_request(args: argparse.Namespace) -> _Request:
    """The robot file and every option checked, in this order; a bad one refused before the run."""
    from ..description import load_robot
    from .spec import simulation_spec

    robot = load_robot(args.robot)
    spec = simulation_spec(robot)  # bad input fails here, before anything is generated
    try:
        torque_limit = _torque_limit_argument(args.torque_limit, robot.n)
    except ValueError as exc:
        raise _RefusedError(f"--torque-limit: {exc}") from None
    duration = _checked_duration(args, robot, spec.duration)
    plant_robot = _checked_plant_file(args, robot)
    out = _checked_out(args, robot)
    generated = _checked_generated(args, robot)
    return _Request(robot=robot, duration=duration, torque_limit=torque_limit, plant_robot=plant_robot, out=out,
                    generated=generated)


def _checked_duration(args: argparse.Namespace, robot: Robot, default: float) -> float:
    """--duration (else ``default``, the file's simulation.duration), checked at the robot file's dt."""
    from ..description.sections import DEFAULT_DT
    from .loop import P_BOUND_PER_JOINT, duration_problem

    duration = args.duration if args.duration is not None else default
    dt = robot.controller.dt if robot.controller is not None else DEFAULT_DT
    problem = duration_problem(duration, dt, robot.n, P_BOUND_PER_JOINT * robot.n)
    if problem is not None:
        raise _duration_refused(args, robot, problem)
    return duration


def _duration_refused(args: argparse.Namespace, robot: Robot, problem: str) -> Exception:
    """The error of a duration that cannot be simulated: the robot file's key, or the option that set it."""
    if args.duration is None:
        return RobotFileError(robot.path, "simulation.duration", problem)
    return _RefusedError(f"--duration: {problem}")


def _checked_plant_file(args: argparse.Namespace, robot: Robot) -> Robot | None:
    """--plant-file's robot file (None: the plant is built from ``robot``), the same chain as ``robot``."""
    from ..description import load_robot

    if args.plant_file is None:
        return None
    plant_robot = load_robot(args.plant_file)  # a bad file: one line naming it, exit 2
    problem = _plant_file_problem(robot, plant_robot)
    if problem is not None:
        raise _RefusedError(f"--plant-file: {problem}")
    return plant_robot


def _checked_out(args: argparse.Namespace, robot: Robot) -> Path:
    """The output folder, checked before the run: a folder symgen must not touch, or cannot write."""
    from ..output import OutputFolderError
    from .plots import check_out_folder

    # --out "" (an unset variable, say) is the current folder, checked as any other, never the default
    out = Path(args.out) if args.out is not None else Path("simulation") / robot.name
    try:
        check_out_folder(out)
    except OutputFolderError as exc:
        raise _RefusedError(f"--out: {exc}") from None
    return out


def _checked_generated(args: argparse.Namespace, robot: Robot) -> Path | None:
    """--generated's folder (None: the per-user cache), this arm's and passing the trust checks."""
    from ..codegen.cache import GeneratedFolderError
    from .reuse import checked_folder

    if args.generated is None:
        return None
    generated = Path(args.generated)
    problem = _generated_problem(robot, generated, args.controller)
    if problem is not None:
        raise _RefusedError(f"--generated: {printable(str(generated))}: {problem}")
    try:
        checked_folder(generated, robot.name)  # owner, mode, every file's SHA-256 (the .py included)
    except GeneratedFolderError as exc:
        raise _RefusedError(f"--generated: {exc}") from None
    return generated


def _print_heading(args: argparse.Namespace, request: _Request) -> None:
    """The run's first line on stdout, and a note when --generated holds another controller than the file's."""
    robot, generated, plant_robot = request.robot, request.generated, request.plant_robot
    plant_from = "" if plant_robot is None else f" from {printable(plant_robot.path)}"
    print(f"symgen simulate {printable(robot.path)}  ({robot.name}: {request.duration:g} s, {args.controller} "
          f"controller, {args.plant} plant{plant_from})")
    if generated is not None and _stale(robot, generated):
        print(f"  note: {printable(str(generated))}/ was generated from other controller content than "
              f"{printable(robot.path)} (controller_sha256 differs); simulating the code in it as it is", flush=True)


def _closed_loop(args: argparse.Namespace, request: _Request) -> SimulationResult:
    """The closed loop run (progress on stderr when it is a terminal, notes on stdout)."""
    from ..codegen.cache import GeneratedFolderError
    from .loop import DivergenceError, DurationError, simulate

    tty = sys.stderr if sys.stderr.isatty() else None
    try:
        return simulate(request.robot, duration=request.duration, controller=args.controller,
                        torque_limit=request.torque_limit, progress=tty, log=sys.stdout, generated=request.generated,
                        plant=args.plant, plant_robot=request.plant_robot)
    except DurationError as exc:  # at the period of a --generated folder made with another controller.dt
        raise _duration_refused(args, request.robot, exc.problem) from None
    except DivergenceError as exc:
        raise _RefusedError(f"{exc}; verdict diverged (nothing written)", status=1) from None
    except GeneratedFolderError as exc:  # a folder that fails the trust checks (changed since the check above)
        raise _RefusedError(f"{'--generated: ' if request.generated is not None else ''}{exc}") from None


def _written(result: SimulationResult, summary: dict, series: dict, out: Path, no_plots: bool) -> list[Path]:
    """The run's files written into ``out``: their paths."""
    from ..output import OutputFolderError
    from .plots import write_outputs

    try:
        return write_outputs(result, summary, series, out, plots=not no_plots)
    except OutputFolderError as exc:  # changed during the run
        raise _RefusedError(f"--out: {exc}") from None


def _print_results(summary: dict, written: list[Path], out: Path) -> None:
    """The summary and the files written, on stdout."""
    from .analysis import print_summary

    print_summary(summary)
    print(f"  wrote {', '.join(p.name for p in written)} to {printable(str(out))}/")  # one line (issue 26, item 29)


def _verdict_status(summary: dict, out: Path) -> int:
    """The exit status of the verdict: 0 for "converged", else 1 after one line on stderr saying what failed."""
    from .analysis import CONVERGED

    if summary["verdict"] == CONVERGED:
        return 0
    where = printable(str(out))
    if summary["verdict"] == "diverged":
        print(f"error: the closed loop diverged at t = {summary['diverged_at']:.4f} s ({summary['diverged_reason']}; "
              f"unstable at these gains and this controller period?); verdict diverged; the samples up to then are "
              f"in {where}/", file=sys.stderr)
    else:
        also = summary["failed"][1:]
        print(f"error: verdict {summary['verdict']}: {summary['verdict_detail']}"
              + (f" (also failed: {', '.join(also)})" if also else "")
              + f"; the results are in {where}/ (summary.json)", file=sys.stderr)
    return 1


def _plant_file_problem(robot: Robot, plant_robot: Robot) -> str | None:
    """Why ``plant_robot`` cannot be the plant of ``robot``'s controller (None: it can): no link data, or
    another chain (n, joint types, axes, tool frame: `symgen.plant.kinematic_difference`)."""
    from ..plant import kinematic_difference

    if plant_robot.links is None:
        return f"{printable(plant_robot.path)}: links: missing required key (the plant needs link data)"
    difference = kinematic_difference(robot, plant_robot)
    if difference is None:
        return None
    return str(RobotFileError(plant_robot.path, *difference))


def _generated_problem(robot: Robot, folder: Path, controller: str) -> str | None:
    """Why ``folder`` cannot serve as this arm's generated controller (None: it can): not a folder of
    `symgen generate -o` for this name, n and m, or without the files the chosen controller needs.
    (The trust checks, every file's SHA-256 included, follow in `_checked_generated`: `.reuse.checked_folder`.)"""
    import json

    meta_path = folder / f"{robot.name}.json"
    if not folder.is_dir():
        return "no such folder (expected the output folder of `symgen generate -o DIR`)"
    if not meta_path.is_file():
        return f"no {robot.name}.json: not the output of `symgen generate` for {robot.name}"
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return f"{meta_path.name} is not readable JSON ({exc})"
    if not isinstance(meta, dict) or meta.get("robot") != robot.name or "p" not in meta:
        return f"{meta_path.name} is not symgen metadata for {robot.name}"
    if (meta.get("n"), meta.get("m")) != (robot.n, robot.m):
        return (f"generated for n = {meta.get('n')}, m = {meta.get('m')}; {printable(robot.path)} has n = {robot.n}, "
                f"m = {robot.m}")
    needed = [f"{robot.name}.c", f"{robot.name}.h"] if controller == "c" else [f"{robot.name}.py"]
    missing = [f for f in needed if not (folder / f).is_file()]
    if missing:
        other = "python" if controller == "c" else "c"
        return f"no {', '.join(missing)} (generated without --lang {'c' if controller == 'c' else 'python'}?; " \
               f"try --controller {other})"
    return None


def _stale(robot: Robot, folder: Path) -> bool:
    """Whether ``folder`` holds another controller than the robot file's (another controller_sha256;
    a note, not an error: editing only `simulation:`, comments or formatting keeps the digest)."""
    import json

    from ..codegen.digest import controller_sha256

    try:
        meta = json.loads((folder / f"{robot.name}.json").read_text(encoding="utf-8"))
        return meta.get("controller_sha256") != controller_sha256(robot)
    except (OSError, UnicodeDecodeError, ValueError, AttributeError):
        return True


def register(sub: argparse._SubParsersAction) -> None:
    """Add `symgen simulate` to the command line (hooked in through cli.EXTRA_COMMANDS)."""
    sim = sub.add_parser("simulate",
                         help="run the generated controller in closed loop against a Pinocchio (or MuJoCo) plant")
    sim.add_argument("robot", help="robot description (YAML) with a simulation: section")
    sim.add_argument("--duration", type=number,
                     help="simulated seconds (default: simulation.duration); at least dt, and the whole time "
                          "series must fit in memory (refused before the run otherwise)")
    # -o/--output as every other command that writes; --out, its first name, still works
    sim.add_argument("-o", "--output", "--out", dest="out",
                     help="output folder (default: simulation/<name>/): absent, empty, or an earlier "
                          "symgen simulation (only the files its symgen-simulation.json lists are replaced)")
    sim.add_argument("--controller", choices=("c", "python"), default="c",
                     help="generated C through ctypes (default) or the generated Python module")
    sim.add_argument("--plant", choices=("pinocchio", "mujoco"), default="pinocchio",
                     help="the simulated arm: Pinocchio's dynamics (default) or MuJoCo's (frictionloss as MuJoCo's "
                          "dry-friction constraint); both built from the robot file, RK4 at dt/substeps")
    sim.add_argument("--plant-file", metavar="FILE",
                     help="build the plant from FILE, another robot file of the same chain (n, joints, axes and tool "
                          "frame; refused otherwise): e.g. the controller of an identified file against the arm it "
                          "was identified from; the controller, reference and verdict stay ROBOT's")
    sim.add_argument("--torque-limit",
                     help="override controller.torque_limit: one value or n comma-separated values [N m]")
    sim.add_argument("--no-plots", action="store_true", help="write summary.json and timeseries.npz only")
    sim.add_argument("--generated", metavar="DIR",
                     help="simulate the controller in DIR, a folder written by `symgen generate -o DIR` (as it is: "
                          "no regeneration; its files checked against its <name>.json), instead of the per-user "
                          "cache (reused by the controller digest, generated into when absent)")
    sim.set_defaults(func=cmd_simulate)
