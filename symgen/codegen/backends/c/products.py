"""The step's products with J̄ as straight-line C over their structural non-zeros.

ė = ẋ̄_d − J̄ q̇ and the right-hand side ẍ̄_d + α ė − J̄̇ q̇_r of the second solve (Eq. 15 and the
derivative of Eq. 16; J̄̇ q̇_r from `<name>_step_rates`), and J̄ᵀe in τ (Eq. 20), were n×n loops.
Most entries of J̄ are exact zeros on a redundant arm (panda: 22 of 49; a joint-selection row has
one), and J̄̇ is exactly zero wherever J̄ is an exact number (`collect.jbar_structure`): those terms
are skipped.  The remaining terms are subtracted (added) in the loops' order, so each result is the
loops' up to the sign of a zero.

May import: nothing of symgen (it gets the structure as plain lists).
"""

from __future__ import annotations

TERMS_PER_LINE = 4


def _chain(start: str, op: str, terms: list[str]) -> str:
    """``start op t0 op t1 ...``, a few terms per source line (left to right, as the loops sum)."""
    pieces = [start] + [f"{op} {t}" for t in terms]
    lines = [" ".join(pieces[i:i + TERMS_PER_LINE + 1]) for i in range(0, len(pieces), TERMS_PER_LINE + 1)]
    return "\n            ".join(lines)


def rate_lines(jbar_rows: list[list[int]], jbar_dot_rows: list[list[int]], n: int) -> list[str]:
    """b_i = (ẍ̄_d,i − (J̄̇ q̇_r)_i) + α_i (ẋ̄_d,i − Σ J̄_ij q̇_j), row by row; (J̄̇ q̇_r)_i from
    `<name>_step_rates`, left out where J̄̇'s row is exactly zero (J̄'s row is constant)."""
    lines = []
    for i in range(n):
        e_dot = _chain(f"xbar_d_dot[{i}]", "-", [f"Jbar[{i * n + j}] * qd[{j}]" for j in jbar_rows[i]])
        acc = f"xbar_d_ddot[{i}] - Jbar_dot_qr_d[{i}]" if jbar_dot_rows[i] else f"xbar_d_ddot[{i}]"
        lines += [f"e_dot = {e_dot};", f"acc = {acc};", f"b[{i}] = acc + s->alpha[{i}] * e_dot;"]
    return lines


def torque_lines(jbar_rows: list[list[int]], n: int) -> list[str]:
    """τ_i = Ȳφ_i + K_r,i (q̇_r,i − q̇_i) + Σ_j J̄_ji e_j (J̄ᵀe), joint by joint."""
    columns = [[i for i in range(n) if j in jbar_rows[i]] for j in range(n)]
    return [f"tau[{j}] = " + _chain(f"Ybar_phi[{j}] + s->Kr[{j}] * (qr_d[{j}] - qd[{j}])", "+",
                                    [f"Jbar[{i * n + j}] * e[{i}]" for i in columns[j]]) + ";"
            for j in range(n)]
