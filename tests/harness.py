"""The fault harness of the generated C (tests/c/fault_harness.c): building it against one arm's
generated code with the sanitizers, running it, and the rules its counts must meet.  Shared by
tests/test_fault_injection.py and tests/test_drive_train.py.
"""

from __future__ import annotations

import os
import re
import subprocess
import time
from fractions import Fraction
from pathlib import Path

from ccode import metadata

HARNESS = Path(__file__).parent / "c" / "fault_harness.c"
CALLS = 100_000
SEED = 20240611
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]
SANITIZER_ENV = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0:halt_on_error=1",
                 "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
SANITIZER_MARKS = ("runtime error", "AddressSanitizer", "LeakSanitizer", "UndefinedBehaviorSanitizer")


def build(folder: Path, name: str, output: Path, flags: list[str]) -> Path:
    """The harness linked with one arm's generated C; -O1 for n <= 4, -O0 for the big kernels."""
    meta = metadata(name, folder)
    level = "-O1" if meta["n"] <= 4 else "-O0"
    command = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-g", level, *flags, *selection_defines(meta),
               f"-DARM={name}", f"-DARM_UPPER={name.upper()}", f'-DARM_HEADER="{name}.h"', f"-I{folder}",
               str(HARNESS), str(folder / f"{name}.c"), "-lm", "-o", str(output)]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    assert result.returncode == 0, f"{' '.join(command)}\n{result.stderr}"
    return output


def selection_defines(meta: dict) -> list[str]:
    """The documented J̄ solve of the arm (its json) for the harness: rows, joints, coefficients."""
    selections = meta["jbar_solve"]["selections"]
    if not selections:
        return []
    coefficients = [str(float(Fraction(s["coefficient"]))) for s in selections]
    return [f"-DNSEL={len(selections)}", "-DSEL_ROWS=" + ",".join(str(s["row"]) for s in selections),
            "-DSEL_JOINTS=" + ",".join(str(s["joint"]) for s in selections), "-DSEL_COEFFS=" + ",".join(coefficients)]


def parse_summary(stdout: str) -> dict[str, int]:
    line = stdout.strip().splitlines()[-1]
    return {key: int(value) for key, value in re.findall(r"(\w+)=(\d+)", line)}


def run_harness(binary: Path, label: str, calls: int = CALLS, wrapper: tuple[str, ...] = ()) -> dict[str, int]:
    start = time.perf_counter()
    result = subprocess.run([*wrapper, str(binary), str(calls), str(SEED)], capture_output=True, text=True,
                            check=False, timeout=900, env={**os.environ, **SANITIZER_ENV})
    seconds = time.perf_counter() - start
    for mark in SANITIZER_MARKS:
        assert mark not in result.stderr, f"{label}: sanitizer report\n{result.stderr[-4000:]}"
    assert result.returncode == 0, f"{label}: exit {result.returncode}\n{result.stdout}\n{result.stderr[-4000:]}"
    counts = parse_summary(result.stdout)
    print(f"{label}: {seconds:.1f} s  {result.stdout.strip()}")
    return counts


def check_counts(counts: dict[str, int], name: str) -> None:
    assert counts["calls"] == CALLS
    assert counts["violations"] == 0
    functions = ("M", "Vm", "G", "tau", "bias", "Y", "Ybar", "xbar", "Jbar", "Jbar_dot", "kinematics")
    assert counts["step"] + sum(counts[f] for f in functions) == CALLS
    assert all(counts[f] > 0 for f in functions)
    # every branch of step was exercised
    for status in ("ok", "singular", "nonfinite_input", "nonfinite_result", "bad_config"):
        assert counts[status] > 0, f"{name}: status {status} never seen"
