"""`<name>_joint_sincos`: sin q_i and cos q_i of every joint in one branch-free loop (double or float).

The kernels read these values from a table (`codegen.joint_trig`) instead of calling libm per joint.
The loop has no branch, no int conversion and `restrict` arguments, so gcc vectorises it: SSE2 pairs
at -O2, AVX at -O3 -march=native.

The method:
* Argument reduction: k is the nearest integer to x/(π/2), found by adding and subtracting 1.5·2^52
  (1.5·2^23 in float).  r = x − k·π/2, with π/2 in three parts in double, four in float
  (Cody–Waite).  Every part but the last has 33 significant bits in double (12 in float), so k times
  it is exact for |k| < 2^20 (2^12).
* Polynomials of sin and cos on |r| ≤ π/4: in double minimax ones, sin to r^13 and cos to r^14, error
  below 2^-58 (fdlibm's coefficients, `MINIMAX`; Taylor's needed r^17 and r^16 for the same accuracy:
  23 instructions per panda_pose call more); in float Taylor polynomials, coefficients 1/m!, sin to r^9
  and cos to r^10.  Each truncation error is below a tenth of an ulp.
  cos adds 1 − r²/2 with its rounding error restored, so the large leading term loses nothing.
* Quadrant: the quadrant j = −(k mod 4) (as −2 … 2) selects ±sin r or ±cos r.  The selection is made
  by products with factors that are exactly 0 or ±1 (a = 1 − |j| for the even quadrants, 1 − a² for
  the odd ones), so nothing is rounded.
* Signed zero: sin(−0) = −0.  r + r z s is written r − (0 − r z s), the same sum for every nonzero
  term (a − (0 − t) = a + t exactly) but −0 at r = −0, and the quadrant's zero term is subtracted as
  +0 (j is computed as −(k mod 4), which is +0, not −0, at k = 0), so −0 reaches the table.
* Outside the range (|x| ≥ 1e5 in double, 4000 in float), for NaN and ±Inf, libm's value: one test of
  Σ|q_i| (at least the largest |q_i|, NaN with any NaN) guards a loop that checks each angle, so the
  ordinary case pays one add per joint and a branch (panda_pose, -O2: 436 instructions per call
  instead of 519 with a test of every angle, callgrind).

Measured against glibc in `tests/test_joint_trig.py`.

May import: nothing of symgen.
"""

from __future__ import annotations

from collections.abc import Callable
from math import factorial, pi

# (2/π, π/2 in parts, the rounding shift, the largest |x| reduced here), per real type.  Every part
# but the last has 33 (double) or 12 (float) significant bits; float needs a fourth part, or an angle
# next to a multiple of π/2 (|x| ≈ 500) loses hundreds of ulp of its tiny sine.
REDUCTION = {
    "double": (2 / pi, (1.5707963267341256, 6.077100506303966e-11, 2.0222662487959506e-21),
               6755399441055744.0, 1.0e5),
    "float": (0.6366197466850281, (1.5703125, 0.0004837512969970703, 7.549533620476723e-08, 2.5633440682570896e-12),
              12582912.0, 4000.0),
}
SIN_DEGREE = {"double": 13, "float": 9}
COS_DEGREE = {"double": 14, "float": 10}
# double: minimax coefficients on [-pi/4, pi/4] instead of 1/m!, two degrees fewer for sin and one for cos
# at an error below 2^-58 (fdlibm's __kernel_sin S1-S6 and __kernel_cos C1-C6, Sun Microsystems, 1993);
# float keeps Taylor's (`_coefficients`)
MINIMAX = {
    "double": ((-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
                2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10),
               (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
                -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)),
}


def _coefficients(real: str) -> tuple[list[float], list[float]]:
    """The sin polynomial's coefficients from r^3 on, the cos polynomial's from r^4 on (of z = r^2)."""
    if real in MINIMAX:
        sin_terms, cos_terms = MINIMAX[real]
        return list(sin_terms), list(cos_terms)
    return ([(-1) ** (m // 2) / factorial(m) for m in range(3, SIN_DEGREE[real] + 1, 2)],
            [(-1) ** (m // 2) / factorial(m) for m in range(4, COS_DEGREE[real] + 1, 2)])


def _horner(target: str, literal: Callable[[float], str], coefficients: list[float]) -> list[str]:
    """``target`` = c0 + z (c1 + z (c2 + …)), one statement per coefficient."""
    lines = [f"{target} = {literal(coefficients[-1])};"]
    return lines + [f"{target} = {literal(c)} + z * {target};" for c in reversed(coefficients[:-1])]


def _angle_body(t: str, real: str, literal: Callable[[float], str], suffix: str) -> list[str]:
    """sin x and cos x into *sin_x and *cos_x."""
    two_over_pi, parts, shift, _ = REDUCTION[real]
    sin_terms, cos_terms = _coefficients(real)
    one, four, half, shifted, zero = literal(1.0), literal(4.0), literal(0.5), literal(shift), literal(0.0)
    return [
        f"{t} k, r, z, s, c, h, w, j, a, odd;",
        f"k = (x * {literal(two_over_pi)} + {shifted}) - {shifted};       /* round(x / (pi/2)) */",
        "r = " + "(" * (len(parts) - 1) + "x" + ")".join(f" - k * {literal(c)}" for c in parts) + ";",
        "z = r * r;",
        *_horner("s", literal, sin_terms),
        f"s = r - ({zero} - r * z * s);   /* r + r z s, but -0 at r = -0 (sin keeps the sign of a zero) */",
        *_horner("c", literal, cos_terms),
        f"h = {half} * z;",
        f"w = {one} - h;",
        f"c = w + ((({one} - w) - h) + z * z * c);   /* 1 - z/2 with its rounding error kept */",
        f"j = {four} * ((k * {literal(0.25)} + {shifted}) - {shifted}) - k;   /* -(k mod 4), as -2 .. 2; +0 at 0 */",
        f"a = {one} - fabs{suffix}(j);                  /* +1 at j = 0, 0 at j = +-1, -1 at j = +-2 */",
        f"odd = {one} - a * a;                          /* 1 at j = +-1, else 0 */",
        "*sin_x = a * s - odd * j * c;       /* exact: one term is 0 (+0, so a -0 stays) */",
        "*cos_x = a * c + odd * j * s;",
    ]


def joint_sincos_lines(prefix: str, real: str, n: int, literal: Callable[[float], str], suffix: str) -> list[str]:
    """The C text of `void <prefix>_joint_sincos(const real q[restrict n], real table[restrict 2n])`.

    It is public so that kernels compiled in their own translation units can call it.  The angle loop
    runs over an even number of joints, so -O2's vectoriser (which never adds a remainder loop) takes
    it once `<prefix>_angle_sincos` is inlined; an odd last joint is one more call."""
    t, even_count = f"{prefix}_real", n - n % 2
    lines = [f"static inline void {prefix}_angle_sincos({t} x, {t} *sin_x, {t} *cos_x) {{",
             *(f"    {line}" for line in _angle_body(t, real, literal, suffix)), "}", "",
             f"void {prefix}_joint_sincos(const {t} q[restrict {n}], {t} table[restrict {2 * n}]) {{", "    int i;"]
    if even_count:
        lines += [f"    for (i = 0; i < {even_count}; ++i) {{",
                  f"        {prefix}_angle_sincos(q[i], &table[i], &table[{n} + i]);", "    }"]
    if n % 2:
        lines.append(f"    {prefix}_angle_sincos(q[{n - 1}], &table[{n - 1}], &table[{2 * n - 1}]);")
    bound = literal(REDUCTION[real][3])
    total = " + ".join(f"fabs{suffix}(q[{i}])" for i in range(n))
    return lines + [
        f"    if (!({total} < {bound})) {{   /* some angle may be beyond the reduction's range, NaN or Inf */",
        f"        for (i = 0; i < {n}; ++i) {{",
        f"            if (!(fabs{suffix}(q[i]) < {bound})) {{",
        f"                table[i] = sin{suffix}(q[i]);",
        f"                table[{n} + i] = cos{suffix}(q[i]);",
        "            }",
        "        }",
        "    }",
        "}",
    ]
