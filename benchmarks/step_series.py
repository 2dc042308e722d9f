"""Back-to-back runs of pinocchio_compare.py at -O2, and issue 27's targets read on each of them.

    python benchmarks/step_series.py --label NAME [--runs 5]            # run a series (about 1 min a run)
    python benchmarks/step_series.py --label NAME --from R1.json ...    # digest runs already made
    python benchmarks/step_series.py --table                            # the docs' table, no run

Issue 27 asks its -O2 targets to hold in five back-to-back runs of ``pinocchio_compare.py``. A series
is that: ``--runs`` runs of ``pinocchio_compare.py --flags=-O2 --callgrind panda_pose`` over every arm,
one after the other, with nothing else running. ``--from`` digests the results files of runs made
with that command by hand. Each run is kept in ``benchmarks/results/step_series.json`` as a digest
(earlier series stay; a label already there is replaced): when it started and the load, the SHA-256 of
panda_pose's generated C, the two 7-DOF steps against `rnea` (fastest batches and medians), and the
misses of the run by ``pinocchio_compare``'s own tests: issue 27's targets (the functions on their
medians, the steps against `rnea` on the fastest batches) and, apart, the step's 850 ns of an
earlier issue. How the step's target is read, and why: docs/performance.md. A measurement, never a test.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import pinocchio_compare as compare  # beside this script

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "step_series.json"
FLAGS = "-O2"
SEVEN_DOF = ("panda_pose", "panda")


def run_once(json_path: Path) -> dict:
    """One run of pinocchio_compare.py at -O2 over every arm; its results."""
    command = [sys.executable, str(Path(__file__).with_name("pinocchio_compare.py")), f"--flags={FLAGS}",
               "--callgrind", "panda_pose", "--json", str(json_path)]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return json.loads(json_path.read_text(encoding="utf-8"))


def digest(result: dict) -> dict:
    """What the docs' table keeps of one run."""
    arms = result["runs"][FLAGS]
    steps = {}
    for arm in SEVEN_DOF:
        row = arms[arm]["ns_per_call"]["step_rnea"]
        steps[arm] = {key: row[key] for key in ("ratio", "min_ratio", "generated_ns", "pinocchio_ns")}
    counts = arms["panda_pose"].get("callgrind_per_call", {})
    if {"gen_step", "pin_rnea"} <= counts.keys():
        steps["panda_pose"]["instruction_ratio"] = counts["gen_step"]["Ir"] / counts["pin_rnea"]["Ir"]
    return {"started": result["uptime_before"], "panda_pose_c_sha256": arms["panda_pose"]["generated_c_sha256"],
            "steps": steps,
            "misses": compare.function_misses(FLAGS, arms) + compare.step_rnea_misses(FLAGS, arms),
            "step_time_misses": compare.step_time_misses(FLAGS, arms)}


def save(label: str, runs: list[dict], path: Path) -> None:
    series = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
    series[label] = runs
    path.write_text(json.dumps(series, indent=1) + "\n", encoding="utf-8")


def _clock(started: str) -> str:
    """'14:06:38 up 20 min, 0 user, load average: 0.65, ...' -> '14:06:38, load 0.65'."""
    time, _, rest = started.strip().partition(" ")
    load = rest.split("load average:")[-1].split(",")[0].strip()
    return f"{time}, load {load}"


def series_table(series: dict) -> str:
    lines = ["| series | run | started (UTC) | panda_pose step ÷ `rnea`: fastest (medians) | `rnea` ns, median "
             "| panda: fastest (medians) | the -O2 speed targets | the 850 ns step |",
             "| --- | ---: | --- | ---: | ---: | ---: | --- | --- |"]
    for label, runs in series.items():
        for number, run in enumerate(runs, start=1):
            pose, panda = run["steps"]["panda_pose"], run["steps"]["panda"]
            missed = "; ".join(miss.rsplit(" (", 1)[0] for miss in run["misses"]) or "all hold"
            slow = ", ".join(m.split(" step:")[0] for m in run["step_time_misses"]) or "holds"
            lines.append(f"| {label} | {number} | {_clock(run['started'])} | {pose['min_ratio']:.3f} "
                         f"({pose['ratio']:.3f}) | {pose['pinocchio_ns']:.0f} | {panda['min_ratio']:.2f} "
                         f"({panda['ratio']:.2f}) | {missed} | {slow if slow == 'holds' else 'missed: ' + slow} |")
    return "\n".join(lines)


def markdown_tables(series: dict) -> dict[str, str]:
    """The tables of docs/performance.md, by marker name."""
    return {"step_series": series_table(series)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--label", help="the series' name in the results (required unless --table)")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--from", dest="sources", nargs="+", type=Path, default=[],
                        help="results files of pinocchio_compare.py --flags=-O2 runs, in the order they ran")
    parser.add_argument("--json", type=Path, default=RESULTS)
    parser.add_argument("--table", action="store_true", help="print the docs' table from --json; no run")
    args = parser.parse_args()
    if args.table:
        from tables import print_tables  # beside this script

        return print_tables(markdown_tables, args.json)
    if not args.label:
        parser.error("--label is required to run or digest a series")
    if args.sources:
        runs = [digest(json.loads(path.read_text(encoding="utf-8"))) for path in args.sources]
    else:
        runs = []
        with tempfile.TemporaryDirectory() as tmp:
            for number in range(1, args.runs + 1):
                runs.append(digest(run_once(Path(tmp) / f"run{number}.json")))
                print(f"run {number}: panda_pose step / rnea {runs[-1]['steps']['panda_pose']['min_ratio']:.3f} "
                      f"by the fastest batches; misses: {runs[-1]['misses'] or 'none'}", flush=True)
    save(args.label, runs, args.json)
    print(series_table({args.label: runs}))
    return 0 if not any(run["misses"] for run in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
