"""Where one controller step's instructions go: callgrind counts of `<name>_step` per function.

    python benchmarks/step_instructions.py generated/panda_pose [--calls 1000] [--flags "-O2"]

A small C driver (written here) calls `<name>_step` on ``--calls`` pseudo-random states (the same
states on every run: the C library's rand() seeded with 1; torque limits off, adaptation on as
`<name>_init` sets it); the generated C and the driver are compiled with gcc ``-std=c99 --flags
-DNDEBUG`` and run once under `valgrind --tool=callgrind`.  Printed: the step's instructions per
call with its callees (inclusive) and each function's own (exclusive) share, libm's included.
Instruction counts do not depend on the machine's load, so they compare builds where timings
cannot (docs/performance.md).  A measurement, never a test.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "{name}.h"
#define N {upper}_N
static double uniform(void) {{ return rand() / (double)RAND_MAX; }}
int main(int argc, char **argv) {{
    int calls = argc > 1 ? atoi(argv[1]) : 1000, k, i, refused = 0;
    {name}_state s;
    {name}_real q[N], qd[N], xd[N], xd_dot[N], xd_ddot[N], tau[N];
    double sum = 0.0;
    {name}_init(&s);
    s.limit_torque = 0;
    srand(1);
    for (k = 0; k < calls; ++k) {{
        for (i = 0; i < N; ++i) {{
            q[i] = 2.0 * uniform() - 1.0; qd[i] = uniform() - 0.5;
            xd[i] = 0.3 + 0.1 * uniform(); xd_dot[i] = 0.1 * uniform(); xd_ddot[i] = 0.1;
        }}
        refused += {name}_step(&s, q, qd, xd, xd_dot, xd_ddot, tau) != 0;
        sum += tau[0];
    }}
    printf("%d of %d steps not OK; sum of tau[0] %g\n", refused, calls, sum);
    return 0;
}}
"""


def compile_driver(folder: Path, work: Path, flags: list[str]) -> Path:
    name = folder.name
    (work / "driver.c").write_text(DRIVER.format(name=name, upper=name.upper()))
    cflags = ["gcc", "-std=c99", *flags, "-DNDEBUG"]
    subprocess.run([*cflags, "-c", str(folder / f"{name}.c"), "-o", str(work / "arm.o")], check=True)
    subprocess.run([*cflags, f"-I{folder}", str(work / "driver.c"), str(work / "arm.o"), "-lm",
                    "-o", str(work / "driver")], check=True)
    return work / "driver"


def per_function(profile: Path, name: str, calls: int, inclusive: bool) -> dict[str, float]:
    """Instructions per step of each function of the arm and of libm (callgrind_annotate's table)."""
    command = ["callgrind_annotate", "--threshold=100", f"--inclusive={'yes' if inclusive else 'no'}", str(profile)]
    counts = {}
    for line in subprocess.run(command, capture_output=True, text=True, check=True).stdout.splitlines():
        match = re.match(r"^\s*([\d,]+)\s.*?:(\S+)\s\[", line)
        if match and (name in match[2] or "libm" in line):
            counts[match[2]] = int(match[1].replace(",", "")) / calls
    return counts


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a generated folder: <name>.c and <name>.h")
    parser.add_argument("--calls", type=int, default=1000)
    parser.add_argument("--flags", default="-O2", help='compiler flags (default "-O2")')
    args = parser.parse_args()
    folder = args.folder.resolve()
    name = folder.name
    if not (folder / f"{name}.c").is_file():
        print(f"{args.folder}: no {name}.c in it", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        driver = compile_driver(folder, work, args.flags.split())
        print(subprocess.run([str(driver), "10"], capture_output=True, text=True, check=True).stdout.strip())
        profile = work / "callgrind.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={profile}", str(driver),
                        str(args.calls)], capture_output=True, check=True)
        total = per_function(profile, name, args.calls, inclusive=True).get(f"{name}_step", 0.0)
        print(f"{name}_step ({args.flags}): {total:.0f} instructions per call with its callees; own share:")
        for function, count in sorted(per_function(profile, name, args.calls, inclusive=False).items(),
                                      key=lambda item: -item[1]):
            if count >= 1:
                print(f"  {count:8.0f}  {function}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
