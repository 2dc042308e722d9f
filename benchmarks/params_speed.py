"""Wall time of the parameterization (regressors, base parameters, Ȳ) on top of the derivation.

    python benchmarks/params_speed.py [ROBOT.yaml ...]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import symgen
from symgen.parameters import parameterize

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    paths = [Path(p) for p in sys.argv[1:]] or sorted((ROOT / "robots").glob("*.yaml"))
    print(f"{'robot':<16} {'n':>2} {'std':>4} {'base':>4}  regressors  base-params   total")
    for path in paths:
        robot = symgen.load_robot(path)
        if robot.links is None:
            continue
        start = time.perf_counter()
        result = parameterize(robot)
        total = time.perf_counter() - start
        s = result.seconds
        print(f"{path.stem:<16} {robot.n:>2} {len(result.standard_names):>4} {result.p:>4}  "
              f"{s['regressor']:9.2f} s {s['base_parameters']:9.2f} s {total:7.2f} s")


if __name__ == "__main__":
    main()
