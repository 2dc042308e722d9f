"""Operations per generated function after common-subexpression elimination, per arm, double and float.

    python benchmarks/operation_counts.py [--no-float]

Double: the `operation_counts` of each committed generated/<name>/<name>.json.  Float: the same
arms generated now with `--real float` (symgen verifies them, nothing is written); the
float program is printed from the same CasADi instruction list, so the counts must agree,
and the script says so per arm.  Counts are CasADi instructions: +, −, ×, /, sin, cos, …
(an integer power x² counts as one `sq`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def counts(meta: dict) -> dict[str, int]:
    return {name: row["total"] for name, row in meta["operation_counts"].items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-float", action="store_true")
    args = parser.parse_args()
    import symgen
    from symgen.codegen import GenerateOptions, generate

    folders = sorted(p for p in (ROOT / "generated").iterdir() if (p / f"{p.name}.json").is_file())
    header = None
    for folder in folders:
        meta = json.loads((folder / f"{folder.name}.json").read_text())
        double = counts(meta)
        if header is None:
            header = list(double)
            print(f"{'arm':<14} {'real':<6} " + " ".join(f"{h:>10}" for h in header))
        print(f"{folder.name:<14} {'double':<6} " + " ".join(f"{double[h]:>10}" for h in header))
        if args.no_float:
            continue
        robot = symgen.load_robot(ROOT / "robots" / f"{folder.name}.yaml")
        single = counts(generate(robot, GenerateOptions(real="float", languages=("c",))).metadata)
        same = "same as double" if single == double else "DIFFERENT"
        print(f"{folder.name:<14} {'float':<6} " + " ".join(f"{single[h]:>10}" for h in header) + f"  ({same})",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
