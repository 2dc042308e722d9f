"""The step's products with J̄ as straight-line C over their structural non-zeros.

ė = ẋ̄_d − J̄ q̇ and the right-hand side ẍ̄_d + α ė − J̄̇ q̇_r of the second solve (Eq. 15 and the
derivative of Eq. 16; J̄̇ q̇_r from `<name>_step_rates`), and J̄ᵀe in τ (Eq. 20), were n×n loops.
Most entries of J̄ are exact zeros on a redundant arm (panda: 22 of 49; a joint-selection row has
one), and J̄̇ is exactly zero wherever J̄ is an exact number (`collect.jbar_structure`): those terms
are skipped.  The remaining terms are subtracted (added) in the loops' order, so each result is the
loops' up to the sign of a zero.  An entry that is exactly ±1 (a joint-selection row's c = 1) is
not loaded or multiplied: 1·v is v and a − (−1)·v is a + v in IEEE arithmetic, bit for bit.

May import: nothing of symgen (it gets the structure as plain lists).
"""

from __future__ import annotations

TERMS_PER_LINE = 4


def _terms(start: str, op: str, products: list[tuple[int, str]], units: dict[int, int]) -> str:
    """``start op J̄[k]·v ...`` over (k, v), an exact ±1 entry of J̄ (``units``: offset -> sign) printed as
    v itself, its operation flipped for −1; each term stays where the loops put it."""
    flip = {"-": "+", "+": "-"}
    pieces = [start]
    for k, v in products:
        sign = units.get(k)
        pieces.append(f"{op} Jbar[{k}] * {v}" if sign is None else f"{op if sign > 0 else flip[op]} {v}")
    return _lines(pieces)


def _lines(pieces: list[str]) -> str:
    """The pieces left to right (as the loops sum), a few terms per source line."""
    lines = [" ".join(pieces[i:i + TERMS_PER_LINE + 1]) for i in range(0, len(pieces), TERMS_PER_LINE + 1)]
    return "\n            ".join(lines)


def rate_lines(jbar_rows: list[list[int]], jbar_dot_rows: list[list[int]], n: int,
               units: dict[int, int] | None = None) -> list[str]:
    """b_i = (ẍ̄_d,i − (J̄̇ q̇_r)_i) + α_i (ẋ̄_d,i − Σ J̄_ij q̇_j), row by row; (J̄̇ q̇_r)_i from
    `<name>_step_rates`, left out where J̄̇'s row is exactly zero (J̄'s row is constant).  ``units``:
    the offsets in J̄ of its exact ±1 entries, with their signs."""
    units = units or {}
    lines = []
    for i in range(n):
        e_dot = _terms(f"xbar_d_dot[{i}]", "-", [(i * n + j, f"qd[{j}]") for j in jbar_rows[i]], units)
        acc = f"xbar_d_ddot[{i}] - Jbar_dot_qr_d[{i}]" if jbar_dot_rows[i] else f"xbar_d_ddot[{i}]"
        lines += [f"e_dot = {e_dot};", f"acc = {acc};", f"b[{i}] = acc + s->alpha[{i}] * e_dot;"]
    return lines


def torque_lines(jbar_rows: list[list[int]], n: int, units: dict[int, int] | None = None) -> list[str]:
    """τ_i = Ȳφ_i + K_r,i (q̇_r,i − q̇_i) + Σ_j J̄_ji e_j (J̄ᵀe), joint by joint (``units`` as in `rate_lines`)."""
    columns = [[i for i in range(n) if j in jbar_rows[i]] for j in range(n)]
    return [f"tau[{j}] = " + _terms(f"Ybar_phi[{j}] + s->Kr[{j}] * (qr_d[{j}] - qd[{j}])", "+",
                                    [(i * n + j, f"e[{i}]") for i in columns[j]], units or {}) + ";"
            for j in range(n)]
