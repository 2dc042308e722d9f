"""Published arms as they come (example-robot-data, unmodified): `symgen import`, `check`, `generate`,
snapped (the default) and unsnapped (`--snap-tolerance 0`): time, CPU, gcc's share, peak memory, and
the worst error of the generated code against Pinocchio's own parse of the URDF.

    python benchmarks/published_arms.py [--arms icub,g1] [--json benchmarks/results/published_arms.json]
    python benchmarks/published_arms.py --table [--json ...]   # the docs' table from the results, no run

Each command runs in a fresh process under a small wrapper that reads `resource.getrusage`: the
command's own CPU (user + system) and its children's (gcc: every child `generate` starts is the
compiler), and the peak resident memory.  The error: the generated C's M(q) and G(q) (nominal φ) at
50 random states within the limits against `pin.crba` / `pin.computeGeneralizedGravity` of
`pin.buildModelFromUrdf` on the unmodified file, reduced to the chain, relative to the largest entry.
The iCub runs take minutes: a benchmark, never in the default test tier.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
# name: (file under example-robot-data/robots, base, tip)
ARMS = {
    "icub": ("icub_description/robots/icub.urdf", "root_link", "l_hand"),  # left arm with the 3 torso joints
    "g1": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", "torso_link", "left_wrist_yaw_link"),
    "talos_torso": ("talos_data/robots/talos_reduced.urdf", "base_link", "arm_left_7_link"),  # 2 torso + 7 arm
}
WRAPPER = """
import resource, sys, time
from symgen.cli import main
start = time.perf_counter()
code = main(sys.argv[1:])
wall = time.perf_counter() - start
me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
print(f"@@ {code} {wall} {me.ru_utime + me.ru_stime} {kids.ru_utime + kids.ru_stime} "
      f"{max(me.ru_maxrss, kids.ru_maxrss)}", file=sys.stderr)
"""


def run(args: list[str]) -> dict:
    """One symgen command in a fresh process: exit code, wall s, own CPU s, children's CPU s, peak MB."""
    done = subprocess.run([sys.executable, "-c", WRAPPER, *args], capture_output=True, text=True, cwd=ROOT)
    line = next(line for line in done.stderr.splitlines() if line.startswith("@@ "))
    code, wall, own, children, peak = line.split()[1:]
    return {"exit": int(code), "wall": float(wall), "cpu": float(own), "children_cpu": float(children),
            "peak_mb": int(peak) / 1024, "stderr_tail": done.stderr.splitlines()[-3:-1]}


def worst_error(folder: Path, robot_file: Path, urdf: Path, base: str, tip: str, states: int = 50) -> float:
    """max over M and G of the generated C against Pinocchio on the URDF (relative to the largest entry)."""
    import symgen
    from symgen.description import load_robot
    from symgen.plant import sample_configuration
    from symgen.urdf_reference import UrdfReference

    robot = load_robot(robot_file)
    names = [line.split("#")[1].split()[0] for line in robot_file.read_text().splitlines()
             if line.startswith("  - {type:")]
    reference = UrdfReference(str(urdf), base, tip, names, np.array([float(g) for g in robot.gravity]))
    module = symgen.load(folder)
    meta = json.loads(next(folder.glob("*.json")).read_text())
    phi = np.array([row["nominal"] for row in meta["parameters"]])
    rng, worst = np.random.default_rng(0), 0.0
    for _ in range(states):
        q = sample_configuration(robot, rng)
        theirs = reference.dynamics(q, np.zeros(robot.n), np.zeros(robot.n))
        for key in ("M", "G"):
            ours = module.call(key, q, phi)[0].reshape(theirs[key].shape)
            worst = max(worst, float(np.abs(ours - theirs[key]).max() / np.abs(theirs[key]).max()))
    return worst


def measure(name: str, snapped: bool, robots: Path, tmp: Path) -> dict:
    file, base, tip = ARMS[name]
    urdf = robots / file
    robot_file = tmp / f"{name}_{'s' if snapped else 'u'}.yaml"
    out = tmp / robot_file.stem
    snap = [] if snapped else ["--snap-tolerance", "0"]
    steps = {"import": run(["import", str(urdf), "--base", base, "--tip", tip, "-o", str(robot_file), *snap]),
             "check": run(["check", str(robot_file)])}
    report = tmp / f"{robot_file.stem}.report.json"
    steps["generate"] = run(["generate", str(robot_file), "-o", str(out), "--quiet", "--report", str(report)])
    row = {"arm": name, "snapped": snapped, "steps": steps}
    if steps["generate"]["exit"] == 0:
        measured = json.loads(report.read_text())
        row["stages"] = measured["seconds"]
        meta = json.loads(next(out.glob("*.json")).read_text())
        row["n"], row["p"] = meta["n"], meta["p"]
        row["worst_error"] = worst_error(out, robot_file, urdf, base, tip)
    return row


def markdown_tables(result: dict) -> dict[str, str]:
    """The table of docs/performance.md, by marker name (benchmarks/tables.py rewrites it)."""
    lines = ["| arm | angles | n | p | import | check | generate (gcc CPU) | generate wall | peak RSS "
             "| M, G vs Pinocchio |", "| --- | --- | - | - | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in result["rows"]:
        s = r["steps"]

        def cpu(step: str, s: dict = s) -> str:
            return f"{s[step]['cpu'] + s[step]['children_cpu']:.0f} s"

        gen = f"{cpu('generate')} ({s['generate']['children_cpu']:.0f} s)" if s["generate"]["exit"] == 0 else "failed"
        peak = max(step["peak_mb"] for step in s.values())
        error = f"{r['worst_error']:.1e}" if "worst_error" in r else "-"
        lines.append(f"| {r['arm']} | {'snapped' if r['snapped'] else 'unsnapped'} | {r.get('n', '-')} | "
                     f"{r.get('p', '-')} | {cpu('import')} | {cpu('check')} | {gen} | {s['generate']['wall']:.0f} s | "
                     f"{peak:.0f} MB | {error} |")
    lines.append(f"\nCPU seconds (user + system, the command and its children), and `generate`'s wall time on the 2 "
                 f"cores (load average at the end of the run: {', '.join(result['machine_load'])}).")
    return {"published_arms": "\n".join(lines), "published_arms_summary": summary_table(result)}


def summary_table(result: dict) -> str:
    """The README's short form: `symgen generate` per arm and angles, CPU seconds with gcc's, wall, peak."""
    lines = ["| imported arm | n | generate, CPU (gcc) | wall | peak RSS |", "| --- | - | ---: | ---: | ---: |"]
    for r in result["rows"]:
        g = r["steps"]["generate"]
        name = f"{r['arm']} ({'snapped' if r['snapped'] else 'unsnapped'})"
        cpu = f"{g['cpu'] + g['children_cpu']:.0f} s ({g['children_cpu']:.0f} s)" if g["exit"] == 0 else "failed"
        lines.append(f"| {name} | {r.get('n', '-')} | {cpu} | {g['wall']:.0f} s | {g['peak_mb']:.0f} MB |")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "published_arms.json"),
                        help="results file written (read with --table)")
    parser.add_argument("--arms", default=",".join(ARMS), help=f"comma-separated, of {', '.join(ARMS)}")
    parser.add_argument("--table", action="store_true", help="print the docs' markdown table from --json; no run")
    args = parser.parse_args()
    if args.table:
        from tables import print_tables  # beside this script

        return print_tables(markdown_tables, Path(args.json))
    from oracles import example_robot_data_folder

    robots = example_robot_data_folder()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.arms.split(","):
            for snapped in (True, False):
                start = time.perf_counter()
                rows.append(measure(name, snapped, robots, Path(tmp)))
                print(json.dumps(rows[-1]), f"# {time.perf_counter() - start:.0f} s wall", flush=True)
                load = Path("/proc/loadavg").read_text().split()[:3]
                Path(args.json).write_text(json.dumps({"machine_load": load, "rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
