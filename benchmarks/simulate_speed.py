"""Wall time of `symgen simulate` for the paper's Sec. 7 case (planar4, 60 s at 1 kHz).

    python benchmarks/simulate_speed.py [--duration 60] [--controller c|python] [--json out.json]

Reports the closed-loop time (controller steps + RK4 plant at dt/10, zero-order hold)
and, separately, the analysis (task values, Lyapunov function) and plot times.  Target:
60 s simulated in at most 60 s wall on the 2-core machine.  A measurement, not a test.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import symgen
from symgen.simulation import generated_folder, simulate, summarize, write_outputs

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--controller", choices=("c", "python"), default="c")
    parser.add_argument("--json", help="write the figures to this file")
    args = parser.parse_args()
    robot = symgen.load_robot(ROOT / "robots" / "planar4.yaml")
    generated_folder(robot)  # generate/compile outside the timed part
    result = simulate(robot, duration=args.duration, controller=args.controller)
    start = time.perf_counter()
    summary, series = summarize(result)
    analysis = time.perf_counter() - start
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        write_outputs(result, summary, series, out)
    output = time.perf_counter() - start
    figures = {"simulated_s": args.duration, "controller": args.controller, "closed_loop_wall_s": result.wall_time,
               "real_time_factor": args.duration / result.wall_time, "analysis_wall_s": analysis,
               "plots_and_files_wall_s": output}
    print(json.dumps(figures, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
