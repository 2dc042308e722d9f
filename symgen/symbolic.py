"""Exact normal form of trigonometric polynomials in the joint angles.

Expressions of a serial arm are polynomials in sin(q_i), cos(q_i) (revolute) and q_i
(prismatic).  Reducing modulo sin² + cos² − 1 gives a canonical form: an expression is
identically zero exactly when its normal form is 0.  Used for the cheap symbolic proofs
(small arms) and for readable output; never applied to large arms.
"""

from __future__ import annotations

import sympy
from sympy.simplify.fu import TR10i


def _trig_atoms(q: list[sympy.Symbol]) -> tuple[dict, dict, list, list]:
    sines = sympy.symbols(f"_s1:{len(q) + 1}")
    cosines = sympy.symbols(f"_c1:{len(q) + 1}")
    forward = {sympy.sin(qi): s for qi, s in zip(q, sines, strict=True)}
    forward |= {sympy.cos(qi): c for qi, c in zip(q, cosines, strict=True)}
    back = {v: k for k, v in forward.items()}
    return forward, back, list(sines), list(cosines)


def trig_normal_form(expr: sympy.Expr, q: list[sympy.Symbol]) -> sympy.Expr:
    """Expanded remainder modulo sin²(q_i) + cos²(q_i) − 1, back in sin/cos."""
    forward, back, sines, cosines = _trig_atoms(q)
    poly = sympy.expand(expr.xreplace(forward))
    if poly.is_number:
        return poly
    ideal = [s**2 + c**2 - 1 for s, c in zip(sines, cosines, strict=True)]
    _, remainder = sympy.reduced(poly, ideal, *sines, *cosines)
    return sympy.expand(remainder.xreplace(back))


def is_identically_zero(expr: sympy.Expr, q: list[sympy.Symbol]) -> bool:
    """Exact test: the trigonometric polynomial vanishes for every q."""
    return trig_normal_form(expr, q) == 0


def readable(expr: sympy.Expr, q: list[sympy.Symbol]) -> sympy.Expr:
    """Normal form with products of sines and cosines folded into angle sums."""
    return TR10i(trig_normal_form(expr, q))
