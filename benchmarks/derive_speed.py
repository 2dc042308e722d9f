"""Wall time of loading plus deriving x̄, J̄, J̄̇, M, Vm, G for every shipped arm.

    python benchmarks/derive_speed.py [ROBOT.yaml ...]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import symgen

ROOT = Path(__file__).resolve().parents[1]


def measure(path: Path, repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        robot = symgen.load_robot(path)
        if robot.links is not None:
            symgen.derive(robot)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    paths = [Path(p) for p in sys.argv[1:]] or sorted((ROOT / "robots").glob("*.yaml"))
    print(f"{'robot':<16} {'n':>2}  load+derive (best of 5)")
    for path in paths:
        robot = symgen.load_robot(path)
        print(f"{path.stem:<16} {robot.n:>2}  {1000 * measure(path):8.1f} ms")


if __name__ == "__main__":
    main()
