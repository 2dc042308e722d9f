"""`symgen import` then `symgen generate` for every serial arm chain of example-robot-data: time, peak memory.

    python benchmarks/urdf_generate.py [--json benchmarks/results/urdf_generate.json]
    python benchmarks/urdf_generate.py --table [--json ...]   # the docs' table from the results, no run

Each arm is imported with the default snapping and the placeholder task and subtasks the import
writes, then generated in a fresh process (`/usr/bin/time -v` gives the peak resident memory).
The arms and chains are the ones `tests/test_urdf.py` verifies against Pinocchio.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def markdown_tables(result: dict) -> dict[str, str]:
    """The table of docs/performance.md, by marker name (benchmarks/tables.py rewrites it)."""
    lines = ["| imported arm | n | p | total | peak RSS |", "| --- | - | - | ---: | ---: |"]
    lines += [f"| {r['arm']} | {r['n']} | {r['p']} | {r['seconds']:.1f} s | {r['peak_rss_mb']:.0f} MB |"
              for r in result["rows"]]
    lines.append(f"\nMachine load average at the end of the run: {', '.join(result['machine_load'])}.")
    return {"urdf_generate": "\n".join(lines)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "urdf_generate.json"),
                        help="results file written (read with --table)")
    parser.add_argument("--table", action="store_true", help="print the docs' markdown table from --json; no run")
    args = parser.parse_args()
    if args.table:
        from tables import print_tables  # beside this script

        return print_tables(markdown_tables, Path(args.json))
    from test_urdf import ARMS, ROBOTS  # the arms the tests verify (needs example-robot-data)

    symgen = str(Path(sys.executable).with_name("symgen"))
    rows = []
    print(f"{'imported arm':<16} {'n':>2} {'p':>3} {'total [s]':>10} {'peak MB':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, (file, base, tip) in ARMS.items():
            robot = Path(tmp) / f"{name}.yaml"
            subprocess.run([symgen, "import", str(ROBOTS / file), "--base", base, "--tip", tip, "-o", str(robot)],
                           check=True, capture_output=True)
            start = time.perf_counter()
            result = subprocess.run(["/usr/bin/time", "-v", symgen, "generate", str(robot), "-o",
                                     str(Path(tmp) / name), "--quiet"], capture_output=True, text=True, check=True)
            seconds = time.perf_counter() - start
            peak = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", result.stderr).group(1)) / 1024
            n, p = re.search(r"n = (\d+), p = (\d+)", result.stdout).groups()
            rows.append({"arm": name, "n": int(n), "p": int(p), "seconds": seconds, "peak_rss_mb": peak})
            print(f"{name:<16} {n:>2} {p:>3} {seconds:10.1f} {peak:8.0f}", flush=True)
    load = Path("/proc/loadavg").read_text().split()[:3]
    Path(args.json).write_text(json.dumps({"machine_load": load, "rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
