"""`<name>_atan2(y, x)`: atan2 without libm for ordinary arguments, within an ulp (double or float).

The generated C calls it where CasADi's graph has OP_ATAN2 (a pose task's Euler angles in x̄); it is
printed only into files that call it (`CPrinter` with the arm's prefix).  On panda_pose's step
(callgrind, x86-64, -O2) it takes 122 instructions per call against glibc's 133
(`__ieee754_atan2_fma`, 110, and its `atan2` wrapper, 23), and stays inside the step's code.

The method, for a = min(|y|, |x|) and b = max(|y|, |x|):
* Reduction: atan(a/b) with a ≤ b/2, or π/4 + atan((a − b)/(a + b)) with a > b/2 (a − b is then
  exact, Sterbenz; a + b is kept as a sum of two numbers, its rounding error restored).  The reduced
  argument r = num/den lies in [−1/3, 1/2].
* Division: one, 1/den; r = num · (1/den) (within about an ulp), then the exact quotient's remainder
  without FMA (`-std=c99` contracts nothing): r = r_hi + r_lo and den = d_hi + d_lo by Veltkamp's
  split (26 + 27 bits), num − r_hi·d_hi exact (an exact product within a factor 2 of num, Sterbenz),
  minus r_hi·d_lo and r_hi·den_low, times 1/den, minus r_lo: ρ, with r + ρ the quotient
  num/(den + den_low) to about 2^-75 relative.
* Polynomial: atan(r + ρ) ≈ r + r z P(z) + ρ (1 − z) with z = r², P of degree 11 in z in double and
  5 in float (`COEFFICIENTS`: a Chebyshev fit of (atan(√z)/√z − 1)/z on [0, 1/4], `mpmath.chebyfit`
  at 200 bits, coefficients rounded to the real type; relative error of the approximation below
  0.15 · 2^-53 in double and 0.08 · 2^-24 in float), its even and odd coefficients in two chains
  (`_two_chains`).
* Octant: the angle is k + σ·atan(r + ρ), k a multiple of π/4 and σ = ±1, from the reduction, the
  swap (|y| > |x|: π/2 − angle), the sign of x (π − angle) and of y (−angle): a constant table of 16
  rows (k, k_low, σ) indexed by these four tests, no branch and no int-to-real conversion (on
  panda_pose the integer arithmetic it replaced cost 13 instructions per call more), read through
  one pointer to the row (an index for each of its three loads cost 3 instructions per call).  The multiples
  of π/4 are ±m·high + ±m·low, high with three trailing zero bits, so each k is exact; k + σ r keeps
  its rounding error (Fast2Sum), and only the last addition rounds.
* Guard: one test, |x| + b < 2^450 and a > 2^-450 (2^40, 2^-40 in float), false for NaN, ±Inf, zeros,
  subnormals, huge arguments and quotients below the range where the remainder is exact; there the
  function returns libm's atan2 (signed zeros, ±π/2 at x = 0, ±π at y = ±0, x < 0 exactly as libm).

Measured against mpmath and glibc in `tests/test_atan2.py`.

May import: nothing of symgen.
"""

from __future__ import annotations

from collections.abc import Callable
from math import pi

# c_0 … c_k of P(z) ≈ (atan(√z)/√z − 1)/z on [0, 1/4] (|r| ≤ 1/2): mpmath.chebyfit(f, [0, 1/4], k + 1)
# at 200 bits, each coefficient rounded to the real type
COEFFICIENTS = {
    "double": (-0.33333333333333326, 0.199999999999916, -0.14285714284106285, 0.11111110990139533,
               -0.09090904370311348, 0.07692198451257941, -0.06665052856794013, 0.058664967492257074,
               -0.05157516225552972, 0.04283578705573422, -0.02895352123252625, 0.011152908092096216),
    "float": (-0.3333333432674408, 0.19999875128269196, -0.14279800653457642, 0.11006880551576614,
              -0.0823550596833229, 0.042256858199834824),
}
# π/4 = high + low: high has three trailing zero bits (m·high exact for m ≤ 4); in double it is the
# double nearest π/4 itself (0x3FE921FB54442D18)
QUARTER_PI = {"double": (pi / 4, 3.061616997868383e-17), "float": (0.7853982448577881, -8.146034247147327e-08)}
# Veltkamp's split constant 2^s + 1 (s = 27 in double, 12 in float), and the guard's range of a and b
SPLIT = {"double": 134217729.0, "float": 4097.0}
RANGE = {"double": (2.0 ** -450, 2.0 ** 450), "float": (2.0 ** -40, 2.0 ** 40)}


def _two_chains(literal: Callable[[float], str], coefficients: tuple[float, ...]) -> list[str]:
    """p = c0 + c1 z + c2 z^2 + … as E(z^2) + z O(z^2), the even and odd coefficients by Horner's rule in
    z2 = z^2: two independent chains of half the length (the polynomial is most of the routine's
    latency, and three calls of it end a pose task's x̄); on panda_pose 3 instructions per call more than
    one chain, 11.6-11.9 ns per call instead of 13.5 in a loop of independent calls."""
    even, odd = coefficients[0::2], coefficients[1::2]
    lines = ["z2 = z * z;", f"p = {literal(even[-1])};", f"q = {literal(odd[-1])};"]
    for k in range(max(len(even), len(odd)) - 2, -1, -1):
        lines += [f"p = {literal(even[k])} + z2 * p;"] if k < len(even) - 1 else []
        lines += [f"q = {literal(odd[k])} + z2 * q;"] if k < len(odd) - 1 else []
    return [*lines, "p = p + z * q;"]


def _octant_table(real: str, literal: Callable[[float], str]) -> list[str]:
    """Rows of (k, k_low, sigma) for the octant index half + 2 swap + 4 (x < 0) + 8 (y < 0): the angle
    is sign(y) (m π/4 ± atan(r)) with m = half, or 2 − half after the swap (π/2 − angle), or 4 − m for
    x < 0 (π − angle); k = ±m·high is exact, k_low = ±m·low."""
    high, low = QUARTER_PI[real]
    rows = []
    for index in range(16):
        half, swap, negative_x, negative_y = (index >> bit & 1 for bit in range(4))
        m = 2 - half if swap else half
        m = 4 - m if negative_x else m
        sign = -1 if negative_y else 1
        sigma = -sign if swap != negative_x else sign
        rows.append(f"    {literal(sign * m * high)}, {literal(sign * m * low)}, {literal(float(sigma))},")
    return rows


def _body(t: str, real: str, literal: Callable[[float], str], suffix: str) -> list[str]:
    """The statements of `<prefix>_atan2`, ending in its return."""
    tiny, huge = (literal(v) for v in RANGE[real])
    one, zero = literal(1.0), literal(0.0)
    return [
        f"{t} ax = fabs{suffix}(x), ay = fabs{suffix}(y);",
        f"{t} a = ax < ay ? ax : ay, b = ay < ax ? ax : ay;   /* min, max; |y| if either is NaN */",
        f"{t} c, num, den, den_low, inv, r, hi, lo, r_hi, r_lo, d_hi, d_lo, p, rho, z, k, sigma, u, s;",
        f"{t} z2, q;",
        f"const {t} *row;",
        "int half, swap;",
        f"static const {t} octants[48] = {{   /* k, k_low, sigma per (half, swap, x < 0, y < 0) */",
        *_octant_table(real, literal),
        "};",
        f"if (!(ax + b < {huge} && a > {tiny})) {{   /* NaN (ax + b: of x too), Inf, zero, subnormal, huge: libm */",
        f"    return atan2{suffix}(y, x);",
        "}",
        f"half = a > {literal(0.5)} * b;       /* atan(a/b) = pi/4 + atan((a - b)/(a + b)) */",
        f"c = half ? a : {zero};",
        f"num = a - (half ? b : {zero});       /* exact: b/2 < a <= b */",
        "den = b + c;",
        "den_low = c - (den - b);              /* den + den_low = b + c exactly */",
        f"inv = {one} / den;",
        "r = num * inv;",
        f"hi = {literal(SPLIT[real])} * r; r_hi = hi - (hi - r); r_lo = r - r_hi;",
        f"hi = {literal(SPLIT[real])} * den; d_hi = hi - (hi - den); d_lo = den - d_hi;",
        "lo = ((num - r_hi * d_hi) - r_hi * d_lo) - r_hi * den_low;   /* num - r_hi (den + den_low), 1st - exact */",
        "rho = lo * inv - r_lo;               /* num/(den + den_low) = r + rho */",
        "z = r * r;",
        *_two_chains(literal, COEFFICIENTS[real]),
        "p = r * z * p + (rho - rho * z);     /* atan(r + rho) - r */",
        "swap = ax < ay;                       /* pi/2 - angle */",
        f"row = octants + 3 * (half + 2 * swap + 4 * (x < {zero}) + 8 * (y < {zero}));   /* pi - angle, -angle */",
        "k = row[0];                           /* the angle is k + k_low + sigma atan(r + rho) */",
        "sigma = row[2];                       /* (one address for the row's three loads) */",
        "u = sigma * r;",
        "s = k + u;                           /* s + lo = k + u exactly (|u| <= 1/2 < |k| or k = 0) */",
        "lo = (k - s) + u;",
        "return s + (lo + (row[1] + sigma * p));",
    ]


def atan2_lines(prefix: str, real: str, literal: Callable[[float], str], suffix: str) -> list[str]:
    """The C text of `static <prefix>_real <prefix>_atan2(<prefix>_real y, <prefix>_real x)`."""
    t = f"{prefix}_real"
    return [f"static {t} {prefix}_atan2({t} y, {t} x) {{", *(f"    {line}" for line in _body(t, real, literal, suffix)),
            "}"]
