"""ns per call of every generated C function, for every arm in generated/.

    python benchmarks/c_speed.py [--flags "-O2"] [--arms planar3,panda] [--json out.json] [--generated DIR]
    python benchmarks/c_speed.py --table --json out.json   # the markdown table of an earlier run, no run

A small C driver (written here, compiled with the generated code) calls each function on
64 pre-drawn random inputs in a loop and reports the median over batches of the time per
call, from clock_gettime(CLOCK_MONOTONIC).  Results feed the closing notes and the README;
they are measurements, never assertions.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FUNCTIONS = ("M", "Vm", "G", "tau", "Y", "Ybar", "xbar", "Jbar", "Jbar_dot", "kinematics", "step")

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{name}.h"
#define R {name}_real
#define N {upper}_N
#define P {upper}_P
#define K 64
static double now(void) {{ struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }}
static R q[K][N], qd[K][N], a[K][N], b[K][N], phi[P];
static R out[N * P], out2[N * N], out3[N * N];
static volatile R sink;
static int cmp(const void *x, const void *y) {{
    double u = *(const double *)x, v = *(const double *)y;
    return (u > v) - (u < v);
}}
#define BENCH(label, call) do {{ \
    double t[15]; int rep, it, k; \
    for (rep = 0; rep < 15; rep++) {{ double t0 = now(); \
        for (it = 0; it < iters; it++) for (k = 0; k < K; k++) {{ call; sink += out[0] + out2[0]; }} \
        t[rep] = (now() - t0) / (iters * (double)K) * 1e9; }} \
    qsort(t, 15, sizeof t[0], cmp); printf("%s %.1f\n", label, t[7]); }} while (0)
int main(int argc, char **argv) {{
    int i, k, iters = argc > 1 ? atoi(argv[1]) : 20;
    {name}_state s;
    srand(1);
    for (k = 0; k < K; k++) for (i = 0; i < N; i++) {{
        q[k][i] = (R)(6.0 * rand() / RAND_MAX - 3.0); qd[k][i] = (R)(2.0 * rand() / RAND_MAX - 1.0);
        a[k][i] = (R)(2.0 * rand() / RAND_MAX - 1.0); b[k][i] = (R)(2.0 * rand() / RAND_MAX - 1.0); }}
    {name}_init(&s);
    for (i = 0; i < P; i++) phi[i] = s.phi[i];
    BENCH("M", {name}_M(q[k], phi, out));
    BENCH("Vm", {name}_Vm(q[k], qd[k], phi, out));
    BENCH("G", {name}_G(q[k], phi, out));
    BENCH("tau", {name}_tau(q[k], qd[k], a[k], phi, out));
    BENCH("Y", {name}_Y(q[k], qd[k], a[k], out));
    BENCH("Ybar", {name}_Ybar(q[k], qd[k], a[k], b[k], out));
    BENCH("xbar", {name}_xbar(q[k], out));
    BENCH("Jbar", {name}_Jbar(q[k], out));
    BENCH("Jbar_dot", {name}_Jbar_dot(q[k], qd[k], out));
    BENCH("kinematics", {name}_kinematics(q[k], qd[k], out, out2, out3));
    {name}_xbar(q[0], out3);
    {name}_init(&s);  /* once, outside the timing: the state persists from call to call, as on a rig */
    BENCH("step", {name}_step(&s, q[0], qd[k], out3, a[k], b[k], out));
    return 0;
}}
"""


def measure(name: str, folder: Path, flags: list[str], workdir: Path) -> dict[str, float]:
    driver = workdir / f"bench_{name}.c"
    driver.write_text(DRIVER.format(name=name, upper=name.upper()))
    exe = workdir / f"bench_{name}"
    command = ["gcc", "-std=c99", *flags, f"-I{folder}", "-o", str(exe), str(driver), str(folder / f"{name}.c"), "-lm"]
    subprocess.run(command, check=True)
    output = subprocess.run([str(exe), "20"], check=True, capture_output=True, text=True).stdout
    return {line.split()[0]: float(line.split()[1]) for line in output.splitlines()}


def markdown_tables(result: dict) -> dict[str, str]:
    """ns per call of every function and arm, as a markdown table (benchmarks/tables.py; no results file of
    this script is committed, so no docs table is marked with it yet)."""
    lines = [f"| arm ({result['flags']}) | " + " | ".join(FUNCTIONS) + " |", "| --- |" + " ---: |" * len(FUNCTIONS)]
    lines += [f"| {arm} | " + " | ".join(f"{row[f]:.0f}" for f in FUNCTIONS) + " |"
              for arm, row in result["ns_per_call"].items()]
    return {"c_speed": "\n".join(lines)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flags", default="-O2")
    parser.add_argument("--arms", default="")
    parser.add_argument("--json", help="write the results here (read with --table)")
    parser.add_argument("--table", action="store_true", help="print the markdown table from --json; no run")
    parser.add_argument("--generated", default=str(ROOT / "generated"),
                        help="folder of output folders (e.g. one with `symgen generate --real float` output)")
    args = parser.parse_args()
    if args.table:
        if not args.json:
            parser.error("--table reads the results of an earlier run: give --json FILE")
        print(markdown_tables(json.loads(Path(args.json).read_text(encoding="utf-8")))["c_speed"])
        return 0
    folders = sorted(p for p in Path(args.generated).iterdir() if p.is_dir())
    if args.arms:
        folders = [f for f in folders if f.name in args.arms.split(",")]
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for folder in folders:
            name = json.loads((folder / f"{folder.name}.json").read_text())["robot"]
            results[folder.name] = measure(name, folder, args.flags.split(), Path(tmp))
            row = "  ".join(f"{f} {results[folder.name][f]:.0f}" for f in FUNCTIONS)
            print(f"{folder.name:<14} {row}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps({"flags": args.flags, "ns_per_call": results}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
