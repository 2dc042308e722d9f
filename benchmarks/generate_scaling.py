"""Generator scaling: wall time per stage and peak memory of `symgen generate`, against n.

    python benchmarks/generate_scaling.py [--sizes 2-7,10,12,16,20] [--json benchmarks/results/scaling.json]
                                          [--plot docs/img/generate_scaling.png] [--no-peer]
    python benchmarks/generate_scaling.py --baseline DIR   # per stage, before (DIR) and after, shipped arms
    python benchmarks/generate_scaling.py --table [--json benchmarks/results/scaling.json]   # no run

Each case runs in a fresh process (so the peak resident memory is its own): random spatial
arms in both DH conventions (random DH rows, prismatic joints, friction, gravity;
`tests/oracles.py` writes them; above n = 7 the subtasks are the joints q4 … qn, so that J̄ is
regular for a generic arm: hyper-redundant arms) and every shipped arm.  Stages, as
`symgen generate` reports them: derive (joint transforms, link geometry, the energy model),
parameterize (Newton–Euler Ȳ_std, base parameters), collect (kernels → CasADi), render
(templates), compile (gcc -O2 with the firmware warnings), verify (compare).  The growth
exponent is the least-squares slope of log(total time) over log(n) for n ≥ 3.

Peer, in the same run: SymPy's KanesMethod deriving the PUMA 560's M and forcing vector
(C q̇ + G) from the same DH table and inertias (numbers substituted, no simplification),
against symgen's `derive` of the same arm.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
STAGES = ("derive", "parameterize", "collect", "render", "compile", "verify")

CASE = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[2])  # the checkout under test (this one, or --baseline)
import symgen
from symgen.codegen import GenerateOptions, generate
robot = symgen.load_robot(sys.argv[1])
t = time.perf_counter()
code = generate(robot, GenerateOptions())
seconds = dict(code.seconds, total=time.perf_counter() - t)
ops = sum(v["total"] for v in code.metadata["operation_counts"].values())
print(json.dumps({"n": robot.n, "p": code.metadata["p"], "seconds": seconds, "operations": ops,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""

PEER = r"""
import sys, time
import sympy as sp
from sympy.physics.mechanics import KanesMethod, Point, ReferenceFrame, RigidBody, dynamicsymbols, inertia
import symgen
robot = symgen.load_robot(sys.argv[1])
t0 = time.perf_counter()
n = robot.n
q, u = dynamicsymbols(f"q1:{n + 1}"), dynamicsymbols(f"u1:{n + 1}")
frame, origin = ReferenceFrame("N"), Point("O")
origin.set_vel(frame, 0)
parent, point, bodies, loads = frame, origin, [], []
g = [float(v) for v in robot.gravity]
for i, (joint, link) in enumerate(zip(robot.joints, robot.links, strict=True)):
    a, alpha, d, theta = (se_value._sympy_() for se_value in (joint.a, joint.alpha, joint.d, joint.theta))
    # standard DH: Rz(theta + q) Tz(d) Tx(a) Rx(alpha)
    turned = parent.orientnew(f"Z{i}", "Axis", (q[i] + theta, parent.z))
    body_frame = turned.orientnew(f"B{i}", "Axis", (alpha, turned.x))
    body_frame.set_ang_vel(parent, u[i] * parent.z)
    point = point.locatenew(f"P{i}", d * parent.z + a * turned.x)
    to_u = {qq.diff(): uu for qq, uu in zip(q, u)}
    point.set_vel(frame, point.pos_from(origin).dt(frame).subs(to_u))
    com = point.locatenew(f"C{i}", sum((float(c) * e for c, e in zip(link.com, (body_frame.x, body_frame.y,
                                                                                 body_frame.z))), 0 * body_frame.x))
    com.set_vel(frame, com.pos_from(origin).dt(frame).subs(to_u))
    xx, yy, zz, xy, xz, yz = (float(v) for v in link.inertia)
    body = RigidBody(f"L{i}", com, body_frame, float(link.mass), (inertia(body_frame, xx, yy, zz, xy, yz, xz), com))
    bodies.append(body)
    loads.append((com, float(link.mass) * (g[0] * frame.x + g[1] * frame.y + g[2] * frame.z)))
    parent = body_frame
kane = KanesMethod(frame, q_ind=q, u_ind=u, kd_eqs=[qq.diff() - uu for qq, uu in zip(q, u)])
kane.kanes_equations(bodies, loads)
mass, forcing = kane.mass_matrix, kane.forcing
print(time.perf_counter() - t0)
"""


def run_case(path: Path, root: Path = ROOT) -> dict:
    output = subprocess.run([sys.executable, "-c", CASE, str(path), str(root)], capture_output=True, text=True,
                            check=True, cwd=root)
    return json.loads(output.stdout.strip().splitlines()[-1])


def stage_cells(seconds: dict) -> str:
    return " ".join(f"{seconds.get(k, 0.0):12.2f}" for k in STAGES)


def parse_sizes(text: str) -> list[int]:
    """'2-7,10,12' -> [2, 3, 4, 5, 6, 7, 10, 12]."""
    sizes = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        sizes += list(range(int(low), int(high or low) + 1))
    return sizes


def subtask_joints(data: dict, folder: Path) -> list[int]:
    """The joints (1-based) left to subtasks: all but the three that move the tip most independently
    at a random configuration (greedy Gram–Schmidt on the position Jacobian's columns)."""
    import symgen
    from symgen.derivation import Derivation

    n = len(data["joints"])
    probe = folder / "probe.yaml"
    probe.write_text(yaml.safe_dump({**data, "subtasks": [{"name": f"s{k}", "expr": f"q{k}"} for k in range(4, n + 1)]},
                                    sort_keys=False))
    derivation = Derivation(symgen.load_robot(probe))
    jacobian = derivation.function("J")(np.random.default_rng(1).uniform(-1, 1, n), np.zeros(n))
    chosen: list[int] = []
    basis: list[np.ndarray] = []
    for _ in range(3):
        residual = jacobian - sum((np.outer(b, b @ jacobian) for b in basis), np.zeros_like(jacobian))
        residual[:, chosen] = 0
        k = int(np.argmax(np.linalg.norm(residual, axis=0)))
        chosen.append(k)
        basis.append(residual[:, k] / np.linalg.norm(residual[:, k]))
    return [k + 1 for k in range(n) if k not in chosen]


def random_cases(sizes: list[int], folder: Path) -> list[tuple[str, Path]]:
    sys.path.insert(0, str(ROOT / "tests"))
    from oracles import random_arm_data

    cases = []
    for convention in ("standard", "modified"):
        for n in sizes:
            data = random_arm_data(np.random.default_rng([7, n, len(convention)]), n, convention)
            if n > 7:  # hyper-redundant: position task, joint subtasks (J̄ regular where the task's joints are)
                data["task"] = ["ee_x", "ee_y", "ee_z"]
                data["subtasks"] = [{"name": f"s{k}", "expr": f"q{k}"} for k in subtask_joints(data, folder)]
            path = folder / f"random_{convention}_{n}.yaml"
            path.write_text(yaml.safe_dump(data, sort_keys=False))
            cases.append((f"random {convention} {n}", path))
    return cases


def peer_seconds(path: Path) -> float:
    result = subprocess.run([sys.executable, "-c", PEER, str(path)], capture_output=True, text=True, check=True)
    return float(result.stdout.strip().splitlines()[-1])


def symgen_derive_seconds(path: Path, repeats: int = 5) -> float:
    import symgen

    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        symgen.derive(symgen.load_robot(path))
        best = min(best, time.perf_counter() - start)
    return best


def growth_exponent(rows: list[dict]) -> float:
    points = [(math.log(r["n"]), math.log(r["seconds"]["total"])) for r in rows if r["n"] >= 3]
    x, y = np.array(points).T
    return float(np.polyfit(x, y, 1)[0])


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for convention, marker in (("standard", "o"), ("modified", "s")):
        sel = sorted((r for r in rows if r["case"].startswith(f"random {convention}")), key=lambda r: r["n"])
        ax.plot([r["n"] for r in sel], [r["seconds"]["total"] for r in sel], marker=marker,
                label=f"random arms, {convention} DH")
    for r in rows:
        if not r["case"].startswith("random"):
            ax.plot(r["n"], r["seconds"]["total"], "k^")
            ax.annotate(r["case"], (r["n"], r["seconds"]["total"]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
    ax.set_xlabel("n (joints)")
    ax.set_ylabel("symgen generate, all stages [s]")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def compare_with_baseline(baseline: Path, json_path: Path) -> int:
    """Per stage, before (``baseline``) and after (this checkout), every shipped arm, same run.
    Stages a version does not report separately count as 0 there (the old pipeline derived
    inside parameterize and verify, and compiled inside verify)."""
    print(f"{'arm':<14} {'version':<8} " + " ".join(f"{s:>12}" for s in STAGES) + "  total [s]  peak MB")
    rows = []
    for path in sorted((ROOT / "robots").glob("*.yaml")):
        if "links:" not in path.read_text():
            continue
        pair = {}
        for version, root in (("before", baseline), ("after", ROOT)):
            try:
                pair[version] = run_case(path, root)
            except subprocess.CalledProcessError:  # an arm the earlier version cannot read (new keys)
                print(f"{path.stem:<14} {version:<8} (not readable by this version)", flush=True)
                break
            s = pair[version]["seconds"]
            print(f"{path.stem:<14} {version:<8} " + stage_cells(s)
                  + f"  {s['total']:9.2f}  {pair[version]['peak_rss_mb']:7.0f}", flush=True)
        if len(pair) == 2:
            rows.append({"arm": path.stem, **pair})
    result = {"machine_load": Path("/proc/loadavg").read_text().split()[:3], "baseline": str(baseline), "rows": rows}
    out = json_path.with_name("generate_before_after.json")
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


# -- the docs' tables (benchmarks/tables.py rewrites them between marker comments) -----------------------
def duration(seconds: float) -> str:
    return f"{seconds * 1000:.0f} ms" if seconds < 0.1 else f"{seconds:.2f} s"


def stage_table(rows: list[dict], label: str) -> str:
    lines = [f"| {label} | n | p | " + " | ".join(STAGES) + " | total | peak RSS |",
             "| --- | - | - |" + " ---: |" * (len(STAGES) + 2)]
    for r in rows:
        s = r["seconds"]
        lines.append(f"| {r['case']} | {r['n']} | {r['p']} | " + " | ".join(duration(s.get(k, 0.0)) for k in STAGES)
                     + f" | **{s['total']:.1f} s** | {r['peak_rss_mb']:.0f} MB |")
    return "\n".join(lines)


def summary_table(result: dict) -> str:
    head = "| growth of the total time with n (random arms, n ≥ 3) | machine load (1, 5, 15 min) |"
    rule = "| --- | --- |"
    row = f"| n^{result['growth_exponent']:.1f} | {', '.join(result['machine_load'])} |"
    peer = result.get("peer")
    if peer:
        head += f" SymPy KanesMethod, {peer['robot']} M and forcing | symgen derive, {peer['robot']} |"
        rule += " ---: | ---: |"
        row += f" {peer['sympy_kanes_seconds']:.1f} s | {peer['symgen_derive_seconds'] * 1000:.0f} ms |"
    return "\n".join([head, rule, row])


def markdown_tables(result: dict) -> dict[str, str]:
    """The tables of docs/performance.md, by marker name: the shipped arms, the hyper-redundant random
    arms (n ≥ 10), and the growth exponent with the SymPy peer."""
    shipped = [r for r in result["rows"] if not r["case"].startswith("random")]
    large = [r for r in result["rows"] if r["case"].startswith("random") and r["n"] >= 10]
    return {"scaling_shipped": stage_table(shipped, "arm"), "scaling_large": stage_table(large, "arm"),
            "scaling_summary": summary_table(result)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="2-7,10,12,16,20")
    parser.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "scaling.json"),
                        help="results file written (read with --table)")
    parser.add_argument("--table", action="store_true", help="print the docs' markdown tables from --json; no run")
    parser.add_argument("--plot", default=str(ROOT / "docs" / "img" / "generate_scaling.png"))
    parser.add_argument("--no-peer", action="store_true")
    parser.add_argument("--baseline", help="another checkout of symgen (e.g. a git worktree of an earlier "
                        "commit): only the shipped arms, each generated by both in alternation, in this run")
    args = parser.parse_args()
    if args.table:
        from tables import print_tables  # beside this script

        return print_tables(markdown_tables, Path(args.json))
    if args.baseline:
        return compare_with_baseline(Path(args.baseline).resolve(), Path(args.json))
    rows = []
    print(f"{'case':<22} {'n':>2} {'p':>3} " + " ".join(f"{s:>12}" for s in STAGES) + "  total [s]  peak MB  ops")
    with tempfile.TemporaryDirectory() as tmp:
        cases = random_cases(parse_sizes(args.sizes), Path(tmp))
        cases += [(p.stem, p) for p in sorted((ROOT / "robots").glob("*.yaml")) if "links:" in p.read_text()]
        for label, path in cases:
            row = {"case": label, **run_case(path)}
            rows.append(row)
            s = row["seconds"]
            print(f"{label:<22} {row['n']:>2} {row['p']:>3} " + stage_cells(s)
                  + f"  {s['total']:9.2f}  {row['peak_rss_mb']:7.0f}  {row['operations']}", flush=True)
    exponent = growth_exponent([r for r in rows if r["case"].startswith("random")])
    print(f"growth of the total time with n (random arms, n >= 3): ~ n^{exponent:.2f}")
    result = {"machine_load": Path("/proc/loadavg").read_text().split()[:3], "rows": rows,
              "growth_exponent": exponent}
    if not args.no_peer:
        puma = ROOT / "robots" / "puma560.yaml"
        peer, ours = peer_seconds(puma), symgen_derive_seconds(puma)
        print(f"PUMA 560, M + C q̇ + G: SymPy KanesMethod {peer:.2f} s, symgen derive {ours * 1000:.1f} ms "
              f"(M, Christoffel Vm, G, x̄, J̄, J̄̇)")
        result["peer"] = {"robot": "puma560", "sympy_kanes_seconds": peer, "symgen_derive_seconds": ours}
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    plot(rows, Path(args.plot))
    return 0


if __name__ == "__main__":
    sys.exit(main())
