"""`symgen generate`: the verified code written into the output folder, the lines that report it,
and the --report FILE of what the machine measured.

May import: codegen, derivation, errors, gains, jsontext, outfile, output, progress and its own package (common).
"""

from __future__ import annotations

import argparse
import json
import sys

from .. import jsontext
from ..errors import printable
from ..progress import Stages
from .common import EXIT_BAD_INPUT, EXIT_OK, load_warned, show_progress


def cmd_generate(args: argparse.Namespace) -> int:
    from pathlib import Path

    robot = load_warned(args)  # a bad file fails here, before SymPy and CasADi are imported (~1 s)
    from ..codegen import generate, write_output
    from ..codegen.generate import default_output
    from ..output import OutputFolderError, OutputInterrupted, check_output

    options = generate_options(args)
    if options is None:
        return EXIT_BAD_INPUT
    from ..derivation import Derivation

    derivation = Derivation(robot)
    directory = Path(args.output) if args.output is not None else default_output(robot, options)  # -o "": "."
    report_path = Path(args.report) if args.report else None
    stages = Stages(enabled=show_progress(args))
    try:
        check_output(directory, robot.name, options.languages)  # a folder that is not symgen's: refused before the work
        if report_path is not None:
            check_report_path(report_path, directory)
        if stages.enabled:
            print(f"symgen generate {printable(robot.path)}: {robot.name}, n = {robot.n}", file=sys.stderr)
        # the gain-margin test reads only the derivation: it runs while gcc compiles the verification build
        code = generate(robot, options, derivation=derivation, stages=stages,
                        while_compiling=lambda: failing_sampled_data(derivation))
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
    print_verification(robot, code, options.real)
    total = code.seconds["total"] + stages.seconds["write"]
    print(f"  wrote {', '.join(sorted(code.files))} to {directory}/  ({total:.1f} s)")
    if report_path is not None:
        print(f"  wrote the measurements (errors, compiler, stack, times) to {printable(str(report_path))}")
    if written.kept:
        print(f"  kept {', '.join(written.kept)}: no longer generated, but edited since symgen wrote it")
    warn_sampled_data(code.alongside)
    return EXIT_OK


def generate_options(args: argparse.Namespace):  # noqa: ANN201 - GenerateOptions | None
    """The options of --lang, --real and --target; None (the error said in one line) where they do not fit."""
    from ..codegen import GenerateOptions
    from ..codegen.generate import LANGUAGES
    from ..codegen.targets import TARGETS

    languages = tuple(lang.strip() for lang in args.lang.split(",") if lang.strip())
    unknown = [lang for lang in languages if lang not in LANGUAGES]
    if unknown or not languages:
        print(f"error: --lang: expected a comma-separated list of {', '.join(LANGUAGES)}", file=sys.stderr)
        return None
    target = TARGETS[args.target] if args.target is not None else None
    if target is not None and args.real not in (None, *target.reals):
        print(f"error: --real {args.real}: target {args.target} uses {' or '.join(target.reals)}", file=sys.stderr)
        return None
    return GenerateOptions(real=args.real or (target.real if target else "double"), languages=languages,
                           target=args.target)


def print_verification(robot, code, real: str) -> None:  # noqa: ANN001 - Robot, GeneratedCode
    """What the verification measured, function by function, and the target's footprint."""
    tolerance = code.metadata["verification"]["tolerance"]
    samples = code.metadata["verification"]["samples_per_function"]
    print(f"symgen generate {printable(robot.path)}  ({robot.name}: n = {robot.n}, p = {code.metadata['p']}, "
          f"{real})")
    print(f"  verified against the symbolic model at {samples} random states per function (tolerance {tolerance:g}):")
    for name, row in code.verification.errors.items():
        cells = "  ".join(f"{lang} {error:.1e}" for lang, error in row.items())
        print(f"    {name:<18} {cells}")
    if "target" in code.metadata:
        print_footprint(code.metadata["target"]["name"], code.report["target_footprint"])


def failing_sampled_data(derivation):  # noqa: ANN001, ANN201 - Derivation -> MarginReport | None
    """The gain margins where the robot file's gains fail at some pose of `check`'s sample, else None."""
    from ..gains.margins import failing_margins

    if not derivation.has_links:
        return None
    try:
        return failing_margins(derivation)  # None: the gains hold at every pose
    except ValueError:
        return None


def warn_sampled_data(report) -> None:  # noqa: ANN001 - MarginReport | None
    """`generate` writes a controller whose gains fail the sampled-data margin (the paper's own case
    must stay generable), with one warning line on stderr; `check` is what fails on it."""
    if report is not None and report.status == "fail":
        print(f"warning: {report.worst().line(report.dt)} (symgen check fails; symgen tune proposes gains)",
              file=sys.stderr)


def print_footprint(target: str, found: dict) -> None:
    if not found["measured"]:
        print(f"  {target}: footprint not measured: {found['reason']}")
        return
    sizes = ", ".join(f"{section} {size} B" for section, size in found["bytes"].items())
    print(f"  {target} ({found['compiler']}): {sizes}; stack of step {found['stack_step_worst_case']} B")


def check_report_path(path, directory) -> None:
    """`--report FILE`: outside the output folder (whose one .json is the metadata), and never over
    a file that is not an earlier report."""
    from ..output import OutputFolderError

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
    from ..outfile import write_atomically

    write_atomically(path, jsontext.dumps(report, indent=2, ensure_ascii=False) + "\n", option="--report")
