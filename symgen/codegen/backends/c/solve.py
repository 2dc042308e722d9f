"""The step's J̄ solve as straight-line C (README "The J̄ solve"): the statement lists of
`<name>_gather_block`, `_lu_factor`, `_lu_solve` and `_solve` for the known plan, with literal
indices and no loop counters.

The statements are those of the generic loops of templates/c/source.c.jinja, unrolled: the same
floating-point operations in the same order for every output, the same pivot rule (the first row
with the largest |A_ik|, strict `>`; SINGULAR when `!(big > tol * scale)`), one division per
column, and a branch-free row swap through the data-dependent pivot index. So the step computes
bit for bit what the loops compute (tests/test_jbar_solve.py compares the two builds). Two
changes that cannot alter a result: max|A_ij| is kept in four partial maxima (a maximum is exact,
and each one ignores NaN as the single running maximum does), and the last column, whose pivot row
is always its own, has no search and no swap. A selection with c = 1 is read off without a
multiply (b·1.0 is b).

Above `UNROLL_MAX_BLOCK` the block keeps the loops: a k×k LU unrolled is about k³/3 statements
(a 20×20 block, a 20-joint arm without selections, about 3400), where the loop overhead the
unrolling saves is a small share of the work.

May import: nothing of symgen (it gets the solve context of backends/common.py as plain data).
"""

from __future__ import annotations

from typing import NamedTuple

UNROLL_MAX_BLOCK = 8  # largest block size k printed straight-line; larger blocks keep the loops


class Spelling(NamedTuple):
    """How the C of one arm spells its names: the function prefix, the real type, its fabs, 1 and 0."""

    prefix: str
    real: str
    fabs: str
    one: str
    zero: str


def unrolled_solve(solve: dict, n: int, c: Spelling) -> dict[str, list[str]] | None:
    """The bodies (C statements, one line each) of the four solve routines for the plan ``solve``
    (`common.solve_context`: selections as (row, joint, 1/c literal), free_rows, free_joints, k),
    or None when k > UNROLL_MAX_BLOCK (the template then prints its loops)."""
    k = solve["k"]
    if k > UNROLL_MAX_BLOCK:
        return None
    return {"gather": _gather(solve, n), "factor": _factor(k, c), "lu_solve": _lu_solve(k, c.real),
            "solve": _solve(solve, n, c)}


def _gather(solve: dict, n: int) -> list[str]:
    """A = the block of Jbar, one block row per line."""
    k, rows, joints = solve["k"], solve["free_rows"], solve["free_joints"]
    return [" ".join(f"A[{i * k + j}] = Jbar[{r * n + c}];" for j, c in enumerate(joints))
            for i, r in enumerate(rows)]


def _factor(k: int, c: Spelling) -> list[str]:
    """In-place LU with partial pivoting of the k×k block; returns 0 on a pivot below tol·scale."""
    partial = [f"s{p}" for p in range(min(4, k * k))]
    names = ", ".join(f"{s} = {c.zero}" for s in partial)
    lines = [f"{c.real} {names}, scale, big, inv{', a, l, t' if k > 1 else ''};", "int best;"]
    for index in range(k * k):  # the loop's running maximum, spread over up to four maxima
        s = partial[index % len(partial)]
        lines.append(f"{s} = {c.fabs}(A[{index}]) > {s} ? {c.fabs}(A[{index}]) : {s};")
    lines += _combine(partial)
    for col in range(k):
        lines += _column(k, col, c)
    lines.append("return 1;")
    return lines


def _combine(partial: list[str]) -> list[str]:
    """scale = the largest partial maximum, pairwise (in a tie both are the same value)."""
    lines = []
    while len(partial) > 1:
        pairs = [(partial[i], partial[i + 1]) for i in range(0, len(partial) - 1, 2)]
        lines += [f"{a} = {b} > {a} ? {b} : {a};" for a, b in pairs]
        partial = [a for a, _ in pairs] + partial[len(pairs) * 2:]
    return [*lines, f"scale = {partial[0]};"]


def _column(k: int, col: int, c: Spelling) -> list[str]:
    """Column ``col``: pivot search, the test, the swap, 1/U_kk and the elimination below it."""
    diagonal = col * k + col
    lines = [f"/* column {col} */", f"best = {col};", f"big = {c.fabs}(A[{diagonal}]);"]
    for i in range(col + 1, k):
        lines.append(f"a = {c.fabs}(A[{i * k + col}]); best = a > big ? {i} : best; big = a > big ? a : big;")
    lines += ["if (!(big > tol * scale)) {", "    return 0;", "}", f"pivot[{col}] = best;"]
    if col < k - 1:  # the last column's pivot row is its own: a swap with itself changes nothing
        for j in range(k):
            other = f"best * {k}" + (f" + {j}" if j else "")
            lines.append(f"t = A[{col * k + j}]; A[{col * k + j}] = A[{other}]; A[{other}] = t;")
    lines += [f"inv = {c.one} / A[{diagonal}];", f"inv_diag[{col}] = inv;"]
    for i in range(col + 1, k):
        lines.append(f"l = A[{i * k + col}] * inv;")
        lines.append(f"A[{i * k + col}] = l;")
        lines += [f"A[{i * k + j}] -= l * A[{col * k + j}];" for j in range(col + 1, k)]
    return lines


def _lu_solve(k: int, real: str) -> list[str]:
    """b = (LU)^-1 P b in place: the row swaps, then each row's sum as one left-to-right expression,
    the unknown solved last at its end (forward: b[i − 1], back: b[i + 1])."""
    if k == 1:
        return ["(void)LU;", "(void)pivot;                                     /* 1 x 1: nothing to swap */",
                "b[0] = b[0] * inv_diag[0];"]
    lines = [f"{real} t;"]
    lines += [f"t = b[{i}]; b[{i}] = b[pivot[{i}]]; b[pivot[{i}]] = t;" for i in range(k - 1)]
    for i in range(1, k):
        lines.append(f"b[{i}] = b[{i}]" + "".join(f" - LU[{i * k + j}] * b[{j}]" for j in range(i)) + ";")
    for i in range(k - 1, -1, -1):  # b[i + 1], solved just before, subtracted last: the critical path is short
        terms = "".join(f" - LU[{i * k + j}] * b[{j}]" for j in range(k - 1, i, -1))
        lines.append(f"b[{i}] = (b[{i}]{terms}) * inv_diag[{i}];" if terms else f"b[{i}] = b[{i}] * inv_diag[{i}];")
    return lines


def _solve(solve: dict, n: int, c: Spelling) -> list[str]:
    """x = J̄^-1 b: the selections read off, the block rows less the selected joints, the block solve."""
    selections = solve["selections"]
    if not selections:
        return ["(void)Jbar;                                      /* no joint selection reads it */",
                *[f"x[{i}] = b[{i}];" for i in range(n)], f"{c.prefix}_lu_solve(LU, pivot, inv_diag, x);"]
    lines = [f"{c.real} y[{solve['k']}];"]
    lines += [f"x[{joint}] = b[{row}];" if inverse == c.one else f"x[{joint}] = b[{row}] * {inverse};"
             for row, joint, inverse in selections]
    for i, r in enumerate(solve["free_rows"]):
        lines.append(f"y[{i}] = b[{r}]" + "".join(f" - Jbar[{r * n + joint}] * x[{joint}]"
                                                    for _, joint, _ in selections) + ";")
    lines.append(f"{c.prefix}_lu_solve(LU, pivot, inv_diag, y);")
    lines += [f"x[{joint}] = y[{i}];" for i, joint in enumerate(solve["free_joints"])]
    return lines
