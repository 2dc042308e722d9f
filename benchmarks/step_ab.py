"""Two builds of one arm's controller step timed against each other in one process.

    python benchmarks/step_ab.py A_FOLDER B_FOLDER [--pairs 400] [--batch 2048] [--flags "-O2"]

A_FOLDER and B_FOLDER each hold the generated C of the same arm (``<name>.c``, ``<name>.h``), for
example generated/panda_pose and the same folder of an older commit (``git worktree add``).  Both
are compiled with gcc ``-std=c99 --flags -DNDEBUG``; their headers must be the same (both steps get
A's state struct).  B's global symbols are renamed with objcopy
(``B_`` prefix) so that both link into one driver.  The driver draws 64 states as
benchmarks/pinocchio_compare.py does (q in [-3, 3], q̇ in [-1, 1], x̄_d next to x̄(q)), resets φ̂
before every call, and times ``--pairs`` pairs of batches of ``--batch`` steps, A then B and B then A
in turn.  Printed: the median and quartiles of B ÷ A over the pairs, and each side's median and
fastest batch in ns per step.  On a machine whose speed drifts, the ratio of two batches run a
millisecond apart moves far less than either time (docs/performance.md).  A measurement, never a test.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "{name}.h"
#define N {upper}_N
#define K 64
typedef int (*step_fn)({name}_state *, const {name}_real *, const {name}_real *, const {name}_real *,
                       const {name}_real *, const {name}_real *, {name}_real *);
int B_{name}_step({name}_state *, const {name}_real *, const {name}_real *, const {name}_real *,
                  const {name}_real *, const {name}_real *, {name}_real *);
static {name}_real q[K][N], qd[K][N], xd[K][N], xd_dot[K][N], xd_ddot[K][N], tau[N];
static {name}_state state;
static {name}_real phi0[sizeof state.phi / sizeof state.phi[0]];
static double sink;
static double uniform(double lo, double hi) {{ return lo + (hi - lo) * (rand() / (double)RAND_MAX); }}
static double now(void) {{ struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec * 1e9 + t.tv_nsec; }}
static int by_value(const void *a, const void *b) {{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}}
static double batch(step_fn step, int calls) {{
    double start = now();
    int c;
    for (c = 0; c < calls; ++c) {{
        int k = c % K;
        memcpy(state.phi, phi0, sizeof phi0);
        step(&state, q[k], qd[k], xd[k], xd_dot[k], xd_ddot[k], tau);
        sink += tau[N - 1];
    }}
    return (now() - start) / calls;
}}
int main(int argc, char **argv) {{
    int pairs = atoi(argv[1]), calls = atoi(argv[2]), p, k, i;
    double *ratio = malloc(pairs * sizeof *ratio), *a = malloc(pairs * sizeof *a), *b = malloc(pairs * sizeof *b);
    {name}_init(&state);
    state.limit_torque = 0;
    memcpy(phi0, state.phi, sizeof phi0);
    srand(12345);
    for (k = 0; k < K; ++k) {{
        for (i = 0; i < N; ++i) {{
            q[k][i] = uniform(-3.0, 3.0); qd[k][i] = uniform(-1.0, 1.0);
            xd_dot[k][i] = uniform(-0.1, 0.1); xd_ddot[k][i] = uniform(-0.1, 0.1);
        }}
        {name}_xbar(q[k], xd[k]);
        for (i = 0; i < N; ++i) {{
            xd[k][i] += uniform(-0.01, 0.01);
        }}
    }}
    for (p = 0; p < pairs; ++p) {{
        if (p % 2) {{ b[p] = batch(B_{name}_step, calls); a[p] = batch({name}_step, calls); }}
        else {{ a[p] = batch({name}_step, calls); b[p] = batch(B_{name}_step, calls); }}
        ratio[p] = b[p] / a[p];
    }}
    qsort(ratio, pairs, sizeof *ratio, by_value);
    qsort(a, pairs, sizeof *a, by_value);
    qsort(b, pairs, sizeof *b, by_value);
    printf("B / A: median %.4f, quartiles %.4f %.4f (%d pairs of %d steps)\n", ratio[pairs / 2], ratio[pairs / 4],
           ratio[3 * pairs / 4], pairs, calls);
    printf("A: median %.1f ns, fastest batch %.1f ns per step\nB: median %.1f ns, fastest batch %.1f ns per step\n",
           a[pairs / 2], a[0], b[pairs / 2], b[0]);
    return sink == 0.5;   /* keeps the results alive */
}}
"""


def compile_side(folder: Path, name: str, work: Path, flags: list[str], prefix: str) -> Path:
    """The arm's object, its global symbols prefixed with ``prefix`` (none for A)."""
    obj = work / f"{prefix or 'A_'}{name}.o"
    subprocess.run(["gcc", "-std=c99", *flags, "-DNDEBUG", "-c", str(folder / f"{name}.c"), "-o", str(obj)], check=True)
    if prefix:
        symbols = subprocess.run(["nm", "--defined-only", "--extern-only", str(obj)], capture_output=True, text=True,
                                 check=True).stdout.split()[2::3]
        (work / "rename").write_text("".join(f"{s} {prefix}{s}\n" for s in symbols))
        subprocess.run(["objcopy", f"--redefine-syms={work / 'rename'}", str(obj)], check=True)
    return obj


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=Path, help="folder of build A: <name>.c and <name>.h")
    parser.add_argument("b", type=Path, help="folder of build B, the same arm")
    parser.add_argument("--pairs", type=int, default=400)
    parser.add_argument("--batch", type=int, default=2048, help="steps per batch")
    parser.add_argument("--flags", default="-O2", help='compiler flags (default "-O2")')
    args = parser.parse_args()
    a, b = args.a.resolve(), args.b.resolve()
    name = a.name
    for folder in (a, b):
        if not (folder / f"{name}.c").is_file() or not (folder / f"{name}.h").is_file():
            print(f"{folder}: no {name}.c and {name}.h in it", file=sys.stderr)
            return 2
    if (a / f"{name}.h").read_bytes() != (b / f"{name}.h").read_bytes():
        print(f"{b / f'{name}.h'}: differs from {a / f'{name}.h'} (both steps get A's state struct)", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        flags = args.flags.split()
        objects = [compile_side(a, name, work, flags, ""), compile_side(b, name, work, flags, "B_")]
        (work / "ab.c").write_text(DRIVER.format(name=name, upper=name.upper()))
        exe = work / "ab"
        subprocess.run(["gcc", "-std=c99", *flags, f"-I{a}", str(work / "ab.c"), *map(str, objects), "-lm",
                        "-o", str(exe)], check=True)
        print(subprocess.run([str(exe), str(args.pairs), str(args.batch)], capture_output=True, text=True,
                             check=True).stdout.strip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
