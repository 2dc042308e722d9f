"""Command line: `symgen check|params|generate|simulate|tune|excite ROBOT.yaml`, `symgen import ARM.urdf`,
`symgen identify ROBOT.yaml LOG.csv`: every command's options, each bound to its function (the first
line is `symgen --help`'s description).

May import: errors (the option values' number rule), simulation (simulate's options) and its own package (the commands).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from ..errors import number, whole_number
from .check import MAX_SAMPLES, cmd_check, cmd_params
from .common import STRICT_HELP, add_progress_options
from .generate import cmd_generate
from .identify import cmd_excite, cmd_identify
from .importing import cmd_import
from .tune import cmd_tune


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(prog="symgen", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"symgen {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    check = sub.add_parser("check", help="validate a robot file and check the model's properties")
    check.add_argument("robot", help="robot description (YAML)")
    check.add_argument("--json", action="store_true", help="print the report as JSON")
    check.add_argument("--strict", action="store_true", help=STRICT_HELP)
    check.add_argument("--samples", type=whole_number, default=1000,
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
    imp.add_argument("--snap-tolerance", type=number, default=None,
                     help="URDF only: snap angles within this many rad of a multiple of pi/12 (default: only "
                          "literals printed as one, 1.5708, or within 1e-9 of one; 0: none)")
    imp.add_argument("--strict", action="store_true", help=STRICT_HELP)
    imp.add_argument("--asset-dir", action="append", default=[], metavar="DIR",
                     help="MJCF only: also read meshes from DIR (outside the model's folder); repeatable")
    imp.set_defaults(func=cmd_import)
    tune = sub.add_parser("tune", help="propose alpha, Kr and Gamma for the controller's rate (docs/gains.md)")
    tune.add_argument("robot", help="robot description (YAML)")
    tune.add_argument("--bandwidth", type=number, metavar="HZ",
                      help="target task bandwidth alpha/(2 pi) in Hz (default 1, at most 1/200 of the rate)")
    tune.add_argument("-o", "--output", help="write a new robot file with the proposed gains (never the input)")
    tune.add_argument("--force", action="store_true", help="replace an existing -o file")
    tune.set_defaults(func=cmd_tune)
    excite = sub.add_parser("excite", help="design an excitation trajectory for identification "
                                           "(docs/identification.md)")
    excite.add_argument("robot", help="robot description (YAML)")
    excite.add_argument("-o", "--output", required=True, help="trajectory CSV to write (TRAJ.json and TRAJ.png beside)")
    excite.add_argument("--force", action="store_true", help="replace existing output files")
    excite.add_argument("--duration", type=number, help="seconds, a whole number of periods (default: one period)")
    excite.add_argument("--period", type=number, help="period of the Fourier series in s (default 10)")
    excite.add_argument("--harmonics", type=whole_number, default=5, help="harmonics per joint (2 to 20, default 5)")
    excite.add_argument("--seed", type=whole_number, default=0, help="seed of the random starts (default 0)")
    excite.add_argument("--iterations", type=whole_number, default=40,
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
    from ..simulation.cli import register

    register(sub)


EXTRA_COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [_register_simulate]
