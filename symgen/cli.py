"""Command line: `symgen check|params|generate|simulate|tune|excite ROBOT.yaml`, `symgen import ARM.urdf`,
`symgen identify ROBOT.yaml LOG.csv`.

Exit status: 0 all good, 1 a check or the verification of generated code failed,
2 invalid input (one line on stderr, nothing written), 3 an environment problem
(no C compiler, output folder not writable).

May import: api, checks, codegen, derivation, description, errors, gains, identification, interrupt, jsontext,
outfile, output, parameters, plant, progress, simulation.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from collections.abc import Callable

# Only light modules at the top: the heavy ones (SymPy, SymEngine, CasADi) are imported inside
# `main`, where a Ctrl-C during start-up is one line too.
from . import jsontext
from .errors import GenerationError, HostEnvironmentError, RobotFileError, printable
from .interrupt import run_interruptible, terminating_signals_interrupt
from .outfile import OutputFileError, refuse_output, write_atomically
from .progress import Stages, close_open_line

EXIT_OK, EXIT_CHECK_FAILED, EXIT_BAD_INPUT, EXIT_ENVIRONMENT = 0, 1, 2, 3
MAX_SAMPLES = 100_000  # `check --samples`: one J̄ and its SVD each (time measured in docs/hardening.md)
STATUS_MARK = {"pass": "PASS", "fail": "FAIL", "warn": "WARN", "info": "    "}


def load_warned(args: argparse.Namespace):  # noqa: ANN201 - a Robot
    """The robot file through the loader, with --strict; each warning (a radian value that looks like
    degrees) one line on stderr."""
    from .description import load_robot

    robot = load_robot(args.robot, strict=args.strict)
    for warning in robot.warnings:
        print(f"warning: {printable(warning)} (--strict: an error)", file=sys.stderr)
    return robot


def cmd_check(args: argparse.Namespace) -> int:
    from .checks import check_robot, findings_as_data

    if not 1 <= args.samples <= MAX_SAMPLES:
        print(f"error: --samples: expected a whole number from 1 to {MAX_SAMPLES}, got {args.samples}", file=sys.stderr)
        return EXIT_BAD_INPUT
    robot = load_warned(args)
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
    from .derivation import Derivation
    from .description import load_robot
    from .parameters import report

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


def cmd_generate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .codegen import GenerateOptions, generate, write_output
    from .codegen.generate import LANGUAGES, default_output
    from .codegen.targets import TARGETS
    from .output import OutputFolderError, OutputInterrupted, check_output

    languages = tuple(lang.strip() for lang in args.lang.split(",") if lang.strip())
    unknown = [lang for lang in languages if lang not in LANGUAGES]
    if unknown or not languages:
        print(f"error: --lang: expected a comma-separated list of {', '.join(LANGUAGES)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    target = TARGETS[args.target] if args.target is not None else None
    if target is not None and args.real not in (None, *target.reals):
        print(f"error: --real {args.real}: target {args.target} uses {' or '.join(target.reals)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from .derivation import Derivation

    robot = load_warned(args)
    derivation = Derivation(robot)
    options = GenerateOptions(real=args.real or (target.real if target else "double"), languages=languages,
                              target=args.target)
    directory = Path(args.output) if args.output else default_output(robot, options)
    report_path = Path(args.report) if args.report else None
    stages = Stages(enabled=show_progress(args))
    try:
        check_output(directory, robot.name, languages)  # a folder that is not symgen's: refused before the work
        if report_path is not None:
            check_report_path(report_path, directory)
        if stages.enabled:
            print(f"symgen generate {printable(robot.path)}: {robot.name}, n = {robot.n}", file=sys.stderr)
        code = generate(robot, options, derivation=derivation, stages=stages)
        with stages("write"):
            written = write_output(code, directory)
            if report_path is not None:
                write_report(report_path, code.report)
    except OutputFolderError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OutputInterrupted as exc:
        print(f"error: interrupted: {exc}", file=sys.stderr)
        return 130
    tolerance = code.metadata["verification"]["tolerance"]
    samples = code.metadata["verification"]["samples_per_function"]
    print(f"symgen generate {printable(robot.path)}  ({robot.name}: n = {robot.n}, p = {code.metadata['p']}, "
          f"{options.real})")
    print(f"  verified against the symbolic model at {samples} random states per function (tolerance {tolerance:g}):")
    for name, row in code.verification.errors.items():
        cells = "  ".join(f"{lang} {error:.1e}" for lang, error in row.items())
        print(f"    {name:<18} {cells}")
    if "target" in code.metadata:
        print_footprint(code.metadata["target"]["name"], code.report["target_footprint"])
    total = code.seconds["total"] + stages.seconds["write"]
    print(f"  wrote {', '.join(sorted(code.files))} to {directory}/  ({total:.1f} s)")
    if report_path is not None:
        print(f"  wrote the measurements (errors, compiler, stack, times) to {printable(str(report_path))}")
    if written.kept:
        print(f"  kept {', '.join(written.kept)}: no longer generated, but edited since symgen wrote it")
    warn_sampled_data(derivation)
    return EXIT_OK


def warn_sampled_data(derivation) -> None:  # noqa: ANN001 - Derivation
    """`generate` writes a controller whose gains fail the sampled-data margin (the paper's own case
    must stay generable), with one warning line on stderr; `check` is what fails on it."""
    from .gains.margins import failing_margins

    if not derivation.has_links:
        return
    report = failing_margins(derivation)  # None: the gains hold at every pose
    if report is not None and report.status == "fail":
        print(f"warning: {report.worst().line(report.dt)} (symgen check fails; symgen tune proposes gains)",
              file=sys.stderr)


def cmd_tune(args: argparse.Namespace) -> int:
    """Propose α, K_r, Γ (`symgen.gains.propose`); print them; with -o write a new robot file."""
    from pathlib import Path

    from .derivation import Derivation
    from .description import load_robot
    from .gains import DEFAULT_BANDWIDTH_HZ, TuneFileError, propose, write_tuned
    from .outfile import refuse_output

    if args.bandwidth is not None and not (args.bandwidth > 0 and args.bandwidth < float("inf")):
        print(f"error: --bandwidth: expected a positive frequency in Hz, got {args.bandwidth}", file=sys.stderr)
        return EXIT_BAD_INPUT
    robot = load_robot(args.robot)
    if robot.links is None:
        raise RobotFileError(robot.path, "links", "missing required key (the gains depend on the inertia)")
    output = Path(args.output) if args.output else None
    if output is not None:  # refused before the work
        refuse_output(output, [Path(robot.path)], args.force)
    proposal = propose(Derivation(robot), args.bandwidth)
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
    if output is not None:
        try:
            write_tuned(Path(robot.path), output, proposal, force=args.force, source_text=robot.source_text)
        except TuneFileError as exc:
            print(f"error: {printable(str(exc))}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"  wrote {printable(str(output))} (the input with only controller.alpha, Kr and Gamma changed)")
    return EXIT_OK


def cmd_import(args: argparse.Namespace) -> int:
    """URDF chain -> a commented robot file with proposed gains; the snaps and the model error each
    one costs on stderr."""
    from pathlib import Path

    from .api import import_mjcf, import_urdf, robot_from_text
    from .description.mjcf import MjcfError, is_mjcf
    from .description.urdf import UrdfError
    from .description.urdf.chain import MAX_SNAP_TOLERANCE
    from .outfile import refuse_output, write_atomically

    mjcf = is_mjcf(args.urdf)
    if mjcf and args.snap_tolerance is not None:
        print("error: --snap-tolerance: MJCF numbers are MuJoCo's float64; only angles within 1e-9 rad of a "
              "multiple of pi/12 are made exact", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.snap_tolerance is not None and not 0 <= args.snap_tolerance < MAX_SNAP_TOLERANCE:  # NaN, inf too
        print(f"error: --snap-tolerance: expected a finite angle from 0 to below pi/24 rad, got {args.snap_tolerance}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.output:  # refused before the work: never the URDF itself, nothing existing without --force
        refuse_output(Path(args.output), [Path(args.urdf)], args.force)
    try:
        imported = (import_mjcf(args.urdf, args.base, args.tip, args.output) if mjcf else
                    import_urdf(args.urdf, args.base, args.tip, args.snap_tolerance, args.output, args.strict))
    except (UrdfError, MjcfError) as exc:
        print(f"error: {printable(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for warning in imported.chain.degree_warnings:
        print(f"warning: {printable(warning)} (--strict: an error)", file=sys.stderr)
    for note in imported.notes:  # notes name URDF links and joints: escaped, one line each
        print(f"note: {printable(note)}", file=sys.stderr)
    if args.output:  # loaded with the strict loader before it replaces anything
        write_atomically(Path(args.output), imported.text,
                         lambda written: robot_from_text(written.read_text(encoding="utf-8"), args.output))
        print(printable(f"symgen import {args.urdf}: {args.base} -> {imported.chain.tip}, n = {imported.robot.n}; "
                        f"wrote {args.output}"))
    else:
        sys.stdout.write(imported.text)
    if mjcf:
        snaps = imported.chain.snaps
        print(f"  {len(snaps)} angle(s) within 1e-9 rad of a multiple of pi/12 made exact" if snaps
              else "  no angle snapped", file=sys.stderr)
        for note in imported.chain.notes:
            print(f"  not modelled: {note}", file=sys.stderr)
    else:
        _report_snaps(args, imported.chain, imported.chain.tip)
    return EXIT_OK


def _report_snaps(args: argparse.Namespace, chain, tip: str) -> None:  # noqa: ANN001
    """Every snap and its model error against Pinocchio on the unsnapped URDF (when Pinocchio is there)."""
    import numpy as np

    from .api import robot_from_text
    from .description.urdf import chain_yaml, read_chain, snap_rule

    if not chain.snaps:
        print("  no angle snapped", file=sys.stderr)
        return
    try:
        from .plant import UrdfReference, model_error

        robot = robot_from_text(chain_yaml(chain, args.urdf, args.base, tip, args.snap_tolerance), "<import>")
        reference = UrdfReference(args.urdf, args.base, tip, chain.joint_names,
                                  np.array([float(g) for g in robot.gravity]))
    except HostEnvironmentError:
        reference = None
    print(f"  {len(chain.snaps)} angle(s) snapped to multiples of pi/12 ({snap_rule(args.snap_tolerance)}; "
          "--snap-tolerance 0 keeps them):",
          file=sys.stderr)
    for k, snap in enumerate(chain.snaps):
        cost = ""
        if reference is not None:
            single = read_chain(args.urdf, args.base, tip, args.snap_tolerance, only_snap=k, choose=False)
            single.placeholder = chain.placeholder  # the file's task: the snap changes only the frames
            one = robot_from_text(chain_yaml(single, args.urdf, args.base, tip, args.snap_tolerance), "<import>")
            errors = model_error(one, reference)
            cost = f"; model error vs the unsnapped URDF: M {errors['M']:.1e}, G {errors['G']:.1e}, " \
                   f"tip pose {errors['pose']:.1e}"
        print(f"    {printable(snap.line())}{cost}", file=sys.stderr)
    if reference is not None:
        errors = model_error(robot, reference)
        print(f"  all snaps together: M {errors['M']:.1e}, G {errors['G']:.1e}, tip pose {errors['pose']:.1e} "
              "(relative, 50 random states)", file=sys.stderr)


def _side_files(output, suffixes: tuple[str, ...]) -> list:  # noqa: ANN001 - Path
    """The files written beside ``output`` (same stem): TRAJ.json and TRAJ.png beside TRAJ.csv."""
    return [output.with_suffix(suffix) for suffix in suffixes]


def cmd_excite(args: argparse.Namespace) -> int:
    """Design the Fourier excitation trajectory (`identification.excitation`); write CSV, JSON, plot."""
    from pathlib import Path

    from .description import load_robot
    from .identification.excitation import csv_text, design, samples
    from .identification.model import identification_model
    from .identification.report import save_figure, trajectory_plot
    from .outfile import refuse_output, write_atomically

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
    dt = robot.controller.dt if robot.controller is not None else 0.001
    t, q, qd, qdd = samples(excitation.trajectory, duration, dt)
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

    from .api import robot_from_text
    from .description import load_robot
    from .identification import run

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


def print_footprint(target: str, found: dict) -> None:
    if not found["measured"]:
        print(f"  {target}: footprint not measured: {found['reason']}")
        return
    sizes = ", ".join(f"{section} {size} B" for section, size in found["bytes"].items())
    print(f"  {target} ({found['compiler']}): {sizes}; stack of step {found['stack_step_worst_case']} B")


def check_report_path(path, directory) -> None:
    """`--report FILE`: outside the output folder (whose one .json is the metadata), and never over
    a file that is not an earlier report."""
    from .output import OutputFolderError

    if path.resolve().parent == directory.resolve():
        raise OutputFolderError(f"--report {printable(str(path))}: must be outside the output folder "
                                f"{printable(str(directory))} (its only .json is the metadata)")
    if path.exists() or path.is_symlink():
        try:
            earlier = json.loads(path.read_text(encoding="utf-8"))
            ours = isinstance(earlier, dict) and str(earlier.get("generator", "")).startswith("symgen ") \
                and "verification" in earlier
        except (OSError, ValueError):
            ours = False
        if not ours or path.is_symlink() or not path.is_file():
            raise OutputFolderError(f"--report {printable(str(path))}: exists and is not a symgen report; "
                                    "not replaced")


def write_report(path, report: dict) -> None:
    """The measurements as JSON, written atomically (`outfile.write_atomically`)."""
    from .outfile import write_atomically

    write_atomically(path, jsontext.dumps(report, indent=2, ensure_ascii=False) + "\n", option="--report")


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


STRICT_HELP = "an angle above 2*pi or a revolute limit beyond +-2*pi (degrees?) is an error (exit 2), not a warning"


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(prog="symgen", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"symgen {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="validate a robot file and check the model's properties")
    check.add_argument("robot", help="robot description (YAML)")
    check.add_argument("--json", action="store_true", help="print the report as JSON")
    check.add_argument("--strict", action="store_true", help=STRICT_HELP)
    check.add_argument("--samples", type=int, default=1000,
                       help=f"random configurations for the J̄ rank check (1 to {MAX_SAMPLES}, default 1000)")
    add_progress_options(check)
    check.set_defaults(func=cmd_check)
    params = sub.add_parser("params", help="base (minimal) parameters of the dynamics")
    params.add_argument("robot", help="robot description (YAML)")
    params.add_argument("--json", action="store_true", help="print the table as JSON")
    params.set_defaults(func=cmd_params)
    gen = sub.add_parser("generate", help="generate verified C and Python code for the controller")
    gen.add_argument("robot", help="robot description (YAML)")
    gen.add_argument("-o", "--output", help="output folder (default: generated/<name>/, generated/<name>_float/)")
    gen.add_argument("--real", choices=("double", "float"), help="C floating-point type (default double)")
    # the names of codegen.targets.TARGETS (not imported here: `symgen --help` stays quick)
    gen.add_argument("--target", choices=("cortex-m4f", "cortex-m7"),
                     help="embedded target: sets the real type (cortex-m4f: float; cortex-m7: double, or float "
                          "with --real float), records its flags in the metadata and prints the "
                          "footprint measured with its cross compiler")
    gen.add_argument("--lang", default="c,python", help="targets, comma-separated (default: c,python)")
    gen.add_argument("--report", metavar="FILE",
                     help="also write what this machine measured (verification errors, compiler, stack bytes, "
                          "target footprint, times) as JSON to FILE, outside the output folder")
    gen.add_argument("--strict", action="store_true", help=STRICT_HELP)
    add_progress_options(gen)
    gen.set_defaults(func=cmd_generate)
    imp = sub.add_parser("import", help="URDF or MJCF serial chain -> a symgen robot file")
    imp.add_argument("urdf", metavar="file", help="the URDF file, or the MJCF model (a <mujoco> root)")
    imp.add_argument("--base", required=True, help="the link (MJCF: body) the chain starts from (fixed)")
    imp.add_argument("--tip", help="the link (body) the chain ends at (default: the only leaf below --base)")
    imp.add_argument("-o", "--output", help="robot file to write (default: stdout); never the input itself")
    imp.add_argument("--force", action="store_true", help="replace an existing -o file")
    imp.add_argument("--snap-tolerance", type=float, default=None,
                     help="URDF only: snap angles within this many rad of a multiple of pi/12 (default: only "
                          "literals printed as one, 1.5708, or within 1e-9 of one; 0: none)")
    imp.add_argument("--strict", action="store_true", help=STRICT_HELP)
    imp.set_defaults(func=cmd_import)
    tune = sub.add_parser("tune", help="propose alpha, Kr and Gamma for the controller's rate (docs/gains.md)")
    tune.add_argument("robot", help="robot description (YAML)")
    tune.add_argument("--bandwidth", type=float, metavar="HZ",
                      help="target task bandwidth alpha/(2 pi) in Hz (default 1, at most 1/200 of the rate)")
    tune.add_argument("-o", "--output", help="write a new robot file with the proposed gains (never the input)")
    tune.add_argument("--force", action="store_true", help="replace an existing -o file")
    tune.set_defaults(func=cmd_tune)
    excite = sub.add_parser("excite", help="design an excitation trajectory for identification "
                                           "(docs/identification.md)")
    excite.add_argument("robot", help="robot description (YAML)")
    excite.add_argument("-o", "--output", required=True, help="trajectory CSV to write (TRAJ.json and TRAJ.png beside)")
    excite.add_argument("--force", action="store_true", help="replace existing output files")
    excite.add_argument("--duration", type=float, help="seconds, a whole number of periods (default: one period)")
    excite.add_argument("--period", type=float, help="period of the Fourier series in s (default 10)")
    excite.add_argument("--harmonics", type=int, default=5, help="harmonics per joint (2 to 20, default 5)")
    excite.add_argument("--seed", type=int, default=0, help="seed of the random starts (default 0)")
    excite.add_argument("--iterations", type=int, default=40,
                        help="optimiser (L-BFGS) iterations (default 40; 0: the best random start)")
    excite.add_argument("--no-plots", action="store_true", help="no TRAJ.png")
    add_progress_options(excite)
    excite.set_defaults(func=cmd_excite)
    ident = sub.add_parser("identify", help="identify the base parameters from logs; write an identified robot file "
                                            "(docs/identification.md)")
    ident.add_argument("robot", help="the prior robot description (YAML)")
    ident.add_argument("logs", nargs="+", help="CSV logs: t, q1..qn, tau1..taun (qd*, qdd* optional)")
    ident.add_argument("-o", "--output", required=True, help="identified robot file to write (never the prior)")
    ident.add_argument("--force", action="store_true", help="replace existing output files")
    ident.add_argument("--validate", action="append", metavar="LOG", help="a log to validate on (not fitted)")
    ident.add_argument("--method", choices=("ols", "wls", "physical"), default="physical",
                       help="estimator (default physical: valid inertias, friction and armature >= 0)")
    ident.add_argument("--no-plots", action="store_true", help="no torque plots")
    add_progress_options(ident)
    ident.set_defaults(func=cmd_identify)
    for register in EXTRA_COMMANDS:
        register(sub)
    return parser


def _register_simulate(sub: argparse._SubParsersAction) -> None:
    from .simulation import register

    register(sub)


EXTRA_COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [_register_simulate]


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
    """The `symgen` console script."""
    sys.exit(main(exit_on_interrupt=True))


if __name__ == "__main__":
    entry()
