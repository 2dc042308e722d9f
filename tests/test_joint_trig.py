"""`<name>_joint_sincos` (the generated sin/cos of the joint angles) against libm, compiled and called.

Oracle: glibc's sin and cos (correctly rounded in double for nearly every argument), called from a
driver written here; for float, glibc's double sin/cos rounded to float.  The generated routine is
taken from a real generated file, in double and in float, and checked:
* within 2 ulp of the oracle on random angles up to the end of its reduction range, on angles next
  to multiples of pi/2 (where the reduced argument is tiny), and on subnormals;
* equal to libm's own value (bit for bit, sign of zero included) for 0, -0, NaN, +-Inf and huge angles.
The kernels that read its table are checked against the symbolic model by `symgen generate`'s
verification and by the golden and step tests.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from oracles import run_program

from symgen.codegen.backends.c.printer import CPrinter
from symgen.codegen.backends.c.trig import REDUCTION, joint_sincos_lines
from symgen.codegen.joint_trig import read_joint_trig
from symgen.codegen.program import read_program

GENERATED = Path(__file__).resolve().parents[1] / "generated"

DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
typedef {real} arm_real;
{helper}
/* reads angles (one per line) from stdin, prints ulp errors of sin and cos, or "same" for the
   exact-libm cases; the angles come 7 at a time through the routine, as from a kernel */
static double ulps({real} got, double want) {{
    {real} w = ({real})want;
    {real} up = nextafter{suffix}(fabs{suffix}(w), INFINITY) - fabs{suffix}(w);
    if (w == 0) return got == 0 ? 0.0 : 1e9;
    return fabs((double)got - want) / up;
}}
int main(void) {{
    {real} q[7], table[14];
    double x[7];
    int i, count = 0;
    while (scanf("%lf", &x[count]) == 1) {{
        if (++count < 7) continue;
        for (i = 0; i < 7; ++i) q[i] = ({real})x[i];
        arm_joint_sincos(q, table);
        for (i = 0; i < 7; ++i) {{
            double s = sin((double)q[i]), c = cos((double)q[i]);
            int same = memcmp_sign(table[i], sin{suffix}(q[i])) && memcmp_sign(table[7 + i], cos{suffix}(q[i]));
            printf("%.17g %.6f %.6f %d\n", (double)q[i], ulps(table[i], s), ulps(table[7 + i], c), same);
        }}
        count = 0;
    }}
    return 0;
}}
"""

SAME_BITS = r"""
#include <string.h>
static int memcmp_sign({real} a, {real} b) {{
    return (a != a && b != b) || memcmp(&a, &b, sizeof a) == 0;
}}
"""


def run_driver(real: str, angles: np.ndarray, tmp_path) -> np.ndarray:
    printer = CPrinter(real)
    helper = "\n".join(joint_sincos_lines("arm", real, 7, printer.literal, printer.suffix))
    source = tmp_path / f"trig_{real}.c"
    source.write_text(DRIVER.format(real=real, suffix=printer.suffix, helper=SAME_BITS.format(real=real) + helper))
    exe = tmp_path / f"trig_{real}"
    subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o", str(exe), str(source),
                    "-lm"], check=True)
    padded = np.concatenate([angles, np.zeros(-len(angles) % 7)])
    text = "\n".join(repr(float(a)) for a in padded)
    out = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True).stdout
    rows = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    return rows[:len(angles)]


def hostile_angles(real: str, rng: np.random.Generator) -> np.ndarray:
    bound = REDUCTION[real][3]
    k = rng.integers(-int(bound / 1.6), int(bound / 1.6), 3000)
    near = k * (np.pi / 2)
    if real == "float":
        near = near.astype(np.float32).astype(float)
    step = np.spacing(np.abs(near).astype(np.float32 if real == "float" else float)).astype(float)
    near = np.concatenate([near + d * step for d in (-2, -1, 0, 1, 2)])
    return np.concatenate([rng.uniform(-4, 4, 20000), rng.uniform(-bound, bound, 20000), near,
                           [5e-324, -5e-324, 1e-310, 1e-30, -1e-8, np.pi / 4, -np.pi / 4, 3 * np.pi / 4]])


@pytest.mark.parametrize("real", ["double", "float"])
def test_joint_sincos_within_two_ulp_of_libm(real: str, tmp_path, rng: np.random.Generator):
    angles = hostile_angles(real, rng)
    rows = run_driver(real, angles, tmp_path)
    worst = rows[:, 1:3].max()
    assert worst <= 2.0, (worst, rows[rows[:, 1:3].max(axis=1).argmax()])


@pytest.mark.parametrize("real", ["double", "float"])
def test_joint_sincos_hands_special_angles_to_libm(real: str, tmp_path):
    bound = REDUCTION[real][3]
    special = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, bound, -bound, 1e300 if real == "double" else 1e30,
                        -3e38, 12345678.9])
    rows = run_driver(real, special, tmp_path)
    assert rows[:, 3].all(), rows


@pytest.mark.parametrize("real", ["double", "float"])
def test_joint_sincos_hands_one_special_angle_among_ordinary_ones_to_libm(real: str, tmp_path):
    """One special angle in a batch of ordinary ones (the routine tests the batch's sum of |q_i| first):
    it is libm's value bit for bit, -0 included, and its neighbours stay within 2 ulp."""
    bound = REDUCTION[real][3]
    specials = [-0.0, 0.0, np.nan, np.inf, -np.inf, bound, -bound, 12345678.9]
    ordinary = [0.5, -1.25, 2.0, 0.3, -0.7, 1.1]
    batches = np.concatenate([ordinary[:k % 7] + [v] + ordinary[k % 7:] for k, v in enumerate(specials)])
    rows = run_driver(real, batches, tmp_path)
    special_rows = np.arange(len(specials)) * 7 + np.arange(len(specials)) % 7
    assert rows[special_rows, 3].all(), rows[special_rows]
    assert rows[np.setdiff1d(np.arange(len(rows)), special_rows), 1:3].max() <= 2.0


def test_read_joint_trig_replaces_exactly_the_joint_angle_trig():
    """sin/cos of a joint angle become table reads, sin/cos of anything else stay; the values are the
    same (the interpreter of test_schedule runs both programs, the table filled from math.sin/cos)."""
    q = ca.SX.sym("q", 3)
    f = ca.Function("f", [q], [ca.vertcat(ca.sin(q[0]) * ca.cos(q[1]) + ca.cos(q[0]), ca.sin(q[0] + q[1]),
                                          ca.cos(2 * q[2]) + ca.sin(q[2]))])
    original = read_program(f)
    table_program = read_joint_trig(original, 0, 1, 3)
    ops = [i.op for i in table_program.instructions]
    assert ops.count("sin") == 1 and ops.count("cos") == 1  # sin(q0 + q1), cos(2 q2)
    assert [i.index for i in table_program.instructions if i.op == "input" and i.array == 1] != []
    rng = np.random.default_rng(4)
    for _ in range(20):
        angles = rng.uniform(-4, 4, 3)
        table = np.concatenate([np.sin(angles), np.cos(angles)])
        np.testing.assert_array_equal(run_program(table_program, [angles, table], [3])[0],
                                      run_program(original, [angles], [3])[0])
    assert read_joint_trig(read_program(ca.Function("g", [q], [q[0] * q[1]])), 0, 1, 3).instructions == \
        read_program(ca.Function("g", [q], [q[0] * q[1]])).instructions


@pytest.mark.parametrize("arm", sorted(p.name for p in GENERATED.iterdir() if p.is_dir()))
def test_every_kernel_with_joint_trig_fills_the_table(arm: str):
    """Each shipped arm's kernels call `<name>_joint_sincos` once before reading it (the golden test
    ties these files to the generator)."""
    text = (GENERATED / arm / f"{arm}.c").read_text()
    for body in re.split(r"\n(?=void )", text)[1:]:
        if "joint_trig[" in body:
            assert body.count(f"{arm}_joint_sincos(q, joint_trig);") == 1, body[:200]
    assert text.count(f"{arm}_joint_sincos(q, joint_trig);") >= 8
