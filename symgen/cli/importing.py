"""`symgen import`: a URDF or MJCF chain as a commented robot file; the angles snapped and what each
costs on stderr.

May import: api, description, errors, outfile, urdf_reference and its own package (common).
"""

from __future__ import annotations

import argparse
import sys

from ..errors import HostEnvironmentError, printable
from .common import EXIT_BAD_INPUT, EXIT_OK


def cmd_import(args: argparse.Namespace) -> int:
    """URDF chain -> a commented robot file with proposed gains; the snaps and the model error each
    one costs on stderr."""
    from pathlib import Path

    from ..api import import_mjcf, import_urdf, robot_from_text
    from ..description.mjcf import MjcfError, is_mjcf
    from ..description.urdf import UrdfError
    from ..description.urdf.chain import MAX_SNAP_TOLERANCE
    from ..outfile import refuse_output, write_atomically

    mjcf = is_mjcf(args.urdf)
    if mjcf and args.snap_tolerance is not None:
        print("error: --snap-tolerance: MJCF numbers are MuJoCo's float64; only angles within 1e-9 rad of a "
              "multiple of pi/12 are made exact", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.asset_dir and not mjcf:
        print("error: --asset-dir: only for an MJCF model (a URDF's meshes are not read)", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.snap_tolerance is not None and not 0 <= args.snap_tolerance < MAX_SNAP_TOLERANCE:  # NaN, inf too
        print(f"error: --snap-tolerance: expected a finite angle from 0 to below pi/24 rad, got {args.snap_tolerance}",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.output is not None:  # refused before the work (-o "" too): never the URDF, nothing existing w/o --force
        refuse_output(Path(args.output), [Path(args.urdf)], args.force)
    try:
        imported = (import_mjcf(args.urdf, args.base, args.tip, args.output, args.asset_dir) if mjcf else
                    import_urdf(args.urdf, args.base, args.tip, args.snap_tolerance, args.output, args.strict))
    except (UrdfError, MjcfError) as exc:
        print(f"error: {printable(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for warning in imported.chain.degree_warnings:
        print(f"warning: {printable(warning)} (--strict: an error)", file=sys.stderr)
    for note in imported.notes:  # notes name URDF links and joints: escaped, one line each
        print(f"note: {printable(note)}", file=sys.stderr)
    if args.output is not None:  # loaded with the strict loader before it replaces anything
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
            print(f"  not modelled: {printable(note)}", file=sys.stderr)  # notes name MJCF joints
    else:
        _report_snaps(args, imported.chain, imported.chain.tip)
    return EXIT_OK


def _report_snaps(args: argparse.Namespace, chain, tip: str) -> None:  # noqa: ANN001
    """Every snap and its model error against Pinocchio on the unsnapped URDF (when Pinocchio is there)."""
    import numpy as np

    from ..api import robot_from_text
    from ..description.urdf import chain_yaml, read_chain, snap_rule

    if not chain.snaps:
        print("  no angle snapped", file=sys.stderr)
        return
    try:
        from ..urdf_reference import UrdfReference, model_error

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
