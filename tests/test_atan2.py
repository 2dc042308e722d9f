"""`<name>_atan2` (the generated atan2 of the task angles) against mpmath and libm, compiled and called.

Oracle: mpmath's atan2 at 120 bits (the exact value, to far below an ulp), and glibc's atan2/atan2f
for the arguments the routine hands to libm.  The routine is printed by `atan2_lines`, the text the
generated files carry (the golden test ties those to the generator), in double and float, and checked:
* within one ulp of the exact value (so within one ulp of the correctly rounded one) on random angles
  with magnitudes over decades, on points next to the octant boundaries (|y| = |x|, the reduction's
  |y| = |x|/2 and 2|x|), next to ±π (y tiny, x < 0) and next to ±π/2 (x tiny);
* bit for bit libm's value, sign of zero included, for zeros, NaN, ±Inf, subnormals, huge arguments
  and quotients below the guard's range.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import mpmath
import numpy as np
import pytest

from symgen.codegen.backends.c.atan2 import RANGE, atan2_lines
from symgen.codegen.backends.c.printer import CPrinter
from symgen.codegen.compile import share_static_functions

REPO_ROOT = Path(__file__).resolve().parents[1]
GENERATED = REPO_ROOT / "generated"

DRIVER = r"""
#include <math.h>
#include <stdio.h>
typedef {real} arm_real;
{helper}
/* reads "y x" pairs from stdin; prints the routine's value and libm's, exactly (%a) */
int main(void) {{
    double y, x;
    while (scanf("%lf %lf", &y, &x) == 2) {{
        printf("%a %a\n", (double)arm_atan2(({real})y, ({real})x), (double)atan2{suffix}(({real})y, ({real})x));
    }}
    return 0;
}}
"""


@pytest.fixture(scope="module")
def executables(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder, out = tmp_path_factory.mktemp("atan2"), {}
    for real in ("double", "float"):
        printer = CPrinter(real)
        helper = "\n".join(atan2_lines("arm", real, printer.literal, printer.suffix))
        source = folder / f"atan2_{real}.c"
        source.write_text(DRIVER.format(real=real, suffix=printer.suffix, helper=helper))
        out[real] = folder / f"atan2_{real}"
        flags = ["-Wdouble-promotion", "-Wfloat-conversion"] if real == "float" else []
        subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", *flags, "-o",
                        str(out[real]), str(source), "-lm"], check=True)
    return out


def run(executable: Path, y: np.ndarray, x: np.ndarray) -> np.ndarray:
    text = "\n".join(f"{float(a)!r} {float(b)!r}" for a, b in zip(y, x, strict=True))
    out = subprocess.run([str(executable)], input=text, capture_output=True, text=True, check=True).stdout
    return np.array([[float.fromhex(v) for v in line.split()] for line in out.splitlines()])


def ordinary_points(real: str, rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Random angles at magnitudes over the guard's range, and points next to the octant boundaries."""
    dtype = np.float32 if real == "float" else np.float64
    decades = 30 if real == "double" else 10
    angle = rng.uniform(-np.pi, np.pi, count)
    size = 10.0 ** rng.uniform(-decades, decades, count)
    t = rng.uniform(0.5, 2.0, count // 2)
    tiny = rng.uniform(-1e-3, 1e-3, count // 2)
    near = [(t * (1 + tiny), t), (t * (0.5 + tiny), t), (t * (2 + tiny), t),  # |y| = |x|, |x|/2, 2|x|
            (t * tiny * 1e-3, -t), (t, t * tiny * 1e-3)]  # next to +-pi and +-pi/2
    y = np.concatenate([size * np.sin(angle), *(a for a, _ in near)])
    x = np.concatenate([size * np.cos(angle), *(b for _, b in near)])
    flip = rng.choice([-1.0, 1.0], (2, len(y)))
    return (y * flip[0]).astype(dtype).astype(float), (x * flip[1]).astype(dtype).astype(float)


def ulp_errors(real: str, y: np.ndarray, x: np.ndarray, values: np.ndarray) -> np.ndarray:
    """|value - atan2(y, x)| in ulps of the real type at the exact value (mpmath, 120 bits)."""
    dtype = np.float32 if real == "float" else np.float64
    errors = np.empty(values.shape)
    with mpmath.workprec(120):
        for k, (a, b) in enumerate(zip(y, x, strict=True)):
            exact = mpmath.atan2(a, b)
            ulp = float(np.spacing(abs(dtype(float(exact)))))
            errors[k] = [abs(float(mpmath.mpf(v) - exact)) / ulp for v in values[k]]
    return errors


@pytest.mark.parametrize("real", ["double", "float"])
def test_atan2_within_one_ulp_of_the_exact_value(real: str, executables: dict, rng: np.random.Generator):
    y, x = ordinary_points(real, rng, 5000)
    values = run(executables[real], y, x)
    errors = ulp_errors(real, y, x, values)
    worst = errors[:, 0].argmax()
    assert errors[worst, 0] < 1.0, (y[worst], x[worst], errors[worst])
    # near glibc's double accuracy on average (210,000 points: mean 0.24 ulp, glibc 0.24; max 0.78, glibc 0.51)
    assert errors[:, 0].mean() < 0.3


@pytest.mark.parametrize("real", ["double", "float"])
def test_atan2_hands_special_arguments_to_libm(real: str, executables: dict):
    tiny, huge = RANGE[real]
    smallest = 1e-45 if real == "float" else 5e-324
    specials = [0.0, -0.0, 1.0, -1.0, np.nan, np.inf, -np.inf, smallest, -smallest, tiny, huge, 2 * huge, 3e38,
                tiny / 4, 0.5 * tiny]
    y, x = (np.array(v) for v in zip(*[(a, b) for a in specials for b in specials], strict=True))
    values = run(executables[real], y, x)
    same = [(np.isnan(a) and np.isnan(b)) or (a == b and np.signbit(a) == np.signbit(b)) for a, b in values]
    assert all(same), [(y[k], x[k], values[k]) for k in range(len(same)) if not same[k]]
    pi = float(np.float32(np.pi)) if real == "float" else np.pi  # IEEE 754: atan2(+-0, -0) = +-pi
    assert values[(y == 0) & (x == 0) & np.signbit(x), 0].tolist() == [pi, -pi]


def test_share_static_functions_copies_a_helper_to_the_units_that_call_it():
    helper = "static double arm_atan2(double y, double x) {\n    return y + x;\n}\n"
    rest = "#include <math.h>\n" + helper + "void arm_init(void) {\n}\n"
    units = {"arm_xbar": "void arm_xbar(double *o) {\n    o[0] = arm_atan2(1, 2);\n}\n",
             "arm_M": "void arm_M(double *o) {\n    o[0] = 1;\n}\n"}
    new_rest, new_units = share_static_functions(rest, units)
    assert helper not in new_rest and new_units["arm_xbar"].startswith(helper) and new_units["arm_M"] == units["arm_M"]
    used = rest + "double arm_g(void) {\n    return arm_atan2(1, 1);\n}\n"
    assert helper in share_static_functions(used, units)[0]


def test_small_kernels_that_share_a_unit_share_one_atan2(tmp_path: Path):
    """A small arm with atan2 in its task: x̄, kinematics and the step's kinematics all call
    `<name>_atan2` and are small enough to share one translation unit of the verification build.
    Each got its own copy of the helper, so the unit defined it three times and `symgen generate`
    failed ("does not compile cleanly": found by fuzzing).  The C must now build, verify and match
    the same task's x̄ computed with NumPy's arctan2."""
    import yaml

    import symgen
    from symgen.codegen import GenerateOptions, generate, write_output

    doc = yaml.safe_load((REPO_ROOT / "robots" / "planar3.yaml").read_text())
    doc["task"] = ["ee_x", "atan2(ee_y, ee_x)"]
    path = tmp_path / "planar3.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    robot = symgen.load_robot(path)
    write_output(generate(robot, GenerateOptions(real="double", languages=("c",))), tmp_path / "out")
    text = (tmp_path / "out" / "planar3.c").read_text()
    assert text.count("static planar3_real planar3_atan2(") == 1 and text.count("planar3_atan2(") > 3
    arm = symgen.load(tmp_path / "out")
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = rng.uniform(-3, 3, 3)
        xbar = arm.xbar(q)
        tip = np.array([0.0, 0.0])
        for angle, length in zip(np.cumsum(q), (doc["constants"][c] for c in ("l1", "l2", "l3")), strict=True):
            tip += length * np.array([np.cos(angle), np.sin(angle)])
        assert abs(xbar[0] - tip[0]) < 1e-14 and abs(xbar[1] - np.arctan2(tip[1], tip[0])) < 1e-14


@pytest.mark.parametrize("arm", sorted(p.name for p in GENERATED.iterdir() if p.is_dir()))
def test_only_files_that_call_atan2_define_it(arm: str):
    """A shipped file defines `<name>_atan2` exactly when a kernel calls it, and calls libm's atan2
    only in its fallback (the golden test ties these files to the generator)."""
    text = (GENERATED / arm / f"{arm}.c").read_text()
    defined = f"static {arm}_real {arm}_atan2(" in text
    assert defined == (text.count(f"{arm}_atan2(") > 1)
    assert len(re.findall(r"(?<!\w)atan2\(", text)) == int(defined)
