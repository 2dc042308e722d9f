"""The step's J̄ solve as straight-line C (README "The J̄ solve"): the statement lists of
`<name>_lu_factor` and `<name>_solve` for the known plan, with literal indices and no loop counters.

The statements are those of the generic loops of templates/c/source.c.jinja, unrolled: the same
floating-point operations in the same order for every output, the same pivot rule (the first row
with the largest |A_ik|, strict `>`; SINGULAR when `!(big > tol * scale)`), one division per
column, and no data-dependent branch in the source.  So the step computes bit for bit what the
loops compute (tests/test_jbar_solve.py compares the two builds, and both with the textbook
right-looking loops of tests/c/jbar_solve_loops.c).

The factorisation is left-looking (Doolittle by columns, as Crout orders it): each entry of L and U
is its whole chain a − l0·u0 − l1·u1 − … in one expression, stored once, the same operations in the
same order as the right-looking elimination that updates the trailing block after every column, so
the factors are bit for bit those.  The block is not copied: `lu_factor` gets one array JA, J̄ and
then the factors A in J̄'s layout (block row r, joint j at r·n + j), so an entry's own value, the
first term of its chain, is read in J̄ n² before its place in A, at a constant displacement from
the row pointer (no address arithmetic; a copy cost its stores and, inlined, no fewer instructions
elsewhere), and row 0 of U, the pivot row as it is, is read in J̄ by `solve` too.  The rows are not
moved: the k row pointers `r0` … are swapped by a compare and a select (a row's L entries stay in
its own storage), and `pivot[i]` is the pointer to the block row that became row i, which `solve`
reads the row's t, L and U through, without swaps or offsets (int offsets cost panda_pose 41
instructions per step more): t in a selected joint's column of the row, unused in A, or with no
selection in a region after A (`t_offset`).  max|A_ij| is one pass over the block's entries in J̄;
an exact zero of the block (`zeros` of the plan, `jbar_structure`) is left out of it, and in
column 0, where the candidates are J̄'s own entries, its row is neither searched nor swapped
(|0| > big is never true); the last column, whose pivot row is always its own, has no search and
no swap; a selection with c = 1 is read off without a multiply (b·1.0 is b).  In the block rows'
selected columns (the plan's ``outside``, when given: offset in J̄ -> 0, 1 or −1 for its exact
entries) an exact zero is left out of t and ±1 not multiplied, the same numbers up to the sign of
an exactly zero t (as the step's products skip them).

A NaN or ±Inf anywhere in the block ends the factorisation with 0 (SINGULAR), with no test of its
own: an Inf makes scale infinite, so no pivot is above tol·scale; a NaN is never chosen as a pivot
(`a > big` is false), and what it touches stays NaN (its row when it is in the pivot column, its
column when it is in the pivot row), so it is the diagonal candidate of a later column at the
latest in the last one, where `big` is NaN and the test fails.  The step tests only J̄'s other live
entries, the selected joints' columns that `solve` reads.

Above `UNROLL_MAX_BLOCK` the block keeps the loops: a k×k LU unrolled is about k³/3 statements
(a 20×20 block, a 20-joint arm without selections, about 3400), where the loop overhead the
unrolling saves is a small share of the work.

May import: nothing of symgen (it gets the solve context of backends/common.py as plain data).
"""

from __future__ import annotations

from typing import NamedTuple

UNROLL_MAX_BLOCK = 8  # largest block size k printed straight-line; larger blocks keep the loops
# smallest block whose max|A_ij| is taken as max(largest, -smallest) entry (callgrind, gcc 12 -O2: the
# 6 x 6 block of panda_pose 23 instructions fewer per step, the 3 x 3 blocks 5 to 20 more; 4 and 5 unmeasured)
EXTREMES_MIN_BLOCK = 6


class Spelling(NamedTuple):
    """How the C of one arm spells its names: the function prefix, the real type, its fabs, 1 and 0."""

    prefix: str
    real: str
    fabs: str
    one: str
    zero: str


def unrolled_solve(solve: dict, n: int, c: Spelling) -> dict[str, list[str]] | None:
    """The bodies (C statements, one line each) of the solve routines for the plan ``solve``
    (`common.solve_context`: selections as (row, joint, 1/c literal), free_rows, free_joints, k),
    or None when k > UNROLL_MAX_BLOCK (the template then prints its loops).  `lu_factor` gets one
    array JA (`workspace_size`): J̄, the factors A in J̄'s layout and t's place, and sets `pivot` (row
    pointers into A); `solve` gets LU = JA + n² (A and t, t written), the row pointers and J̄."""
    k = solve["k"]
    if k > UNROLL_MAX_BLOCK:
        return None
    return {"factor": _factor(solve, n, c), "solve": _solve(solve, n, c)}


def t_offset(solve: dict, n: int) -> int:
    """Where `solve` keeps a block row's t, from the row's pointer into A: in a selected joint's column,
    which A leaves unused in every row, or with no selection n² after A (a region of its own)."""
    return solve["selections"][0][1] if solve["selections"] else n * n


def workspace_size(solve: dict, n: int) -> int:
    """Entries of JA: J̄, A (J̄'s layout) and, with no selection, t's region after A (rows' first entries)."""
    return 2 * n * n + (0 if solve["selections"] else max(solve["free_rows"]) * n + 1)


def _factor(solve: dict, n: int, c: Spelling) -> list[str]:
    """PA = LU with partial pivoting of the block, read in J̄ where it is; 0 on a pivot not above tol·scale."""
    k, rows = solve["k"], solve["free_rows"]
    values = ", ".join(f"v{i}" for i in range(k))
    pointers = ", ".join(f"*r{i} = A + {rows[i] * n}" if rows[i] else f"*r{i} = A" for i in range(k))
    search = ", big, inv, pivot_value" if k > 1 else ""  # a 1 x 1 block has no search and no column of L
    maxima = ("hi0", "hi1", "lo0", "lo1") if k >= EXTREMES_MIN_BLOCK else ("s0", "s1")
    lines = [f"{c.real} {', '.join(f'{m} = {c.zero}' for m in maxima)}, limit{search}, a, {values};",
             f"{c.real} *A = JA + {n * n}, {pointers}{', *best' if k > 1 else ''};   /* JA: J-bar, then A */"]
    lines += _scale(solve, n, c)
    zeros = {i for i, col in solve.get("zeros", []) if col == 0}
    for col in range(k):
        lines += _column(solve, n, col, c, zeros if col == 0 else set())
    lines += [f"pivot[{i}] = r{i};" for i in range(k)]
    lines.append("return 1;")
    return lines


def _scale(solve: dict, n: int, c: Spelling) -> list[str]:
    """limit = tol·max|A_ij| over the block's entries in Jbar (its exact zeros left out: |0| adds nothing
    to a maximum from 0), each maximum in two partial results (a maximum is exact in any order, so this
    is max|A_ij| bit for bit on a finite block).  From `EXTREMES_MIN_BLOCK` on, max|A_ij| is the larger
    of the largest entry and minus the smallest: no |a| per entry, which costs SSE2 a copy and a mask
    (an Inf stays in its extreme, so the limit is infinite as with |a|; a NaN is the factorisation's to
    catch, as there)."""
    k, lines, zeros = solve["k"], [], set(solve.get("zeros", []))
    extremes = k >= EXTREMES_MIN_BLOCK
    for i, r in enumerate(solve["free_rows"]):
        for j, joint in enumerate(solve["free_joints"]):
            lane = (i * k + j) % 2
            if (i, j) in zeros:
                continue
            if extremes:
                lines.append(f"a = JA[{r * n + joint}]; hi{lane} = hi{lane} > a ? hi{lane} : a; "
                             f"lo{lane} = lo{lane} < a ? lo{lane} : a;")
            else:
                lines.append(f"a = {c.fabs}(JA[{r * n + joint}]); s{lane} = s{lane} > a ? s{lane} : a;")
    if extremes:
        return [*lines, "hi0 = hi0 > hi1 ? hi0 : hi1;", "lo0 = lo0 < lo1 ? lo0 : lo1;",
                "limit = tol * (hi0 > -lo0 ? hi0 : -lo0);"]
    return [*lines, "limit = tol * (s0 > s1 ? s0 : s1);"]


def _entry(solve: dict, n: int, i: int, col: int) -> str:
    """The block's own entry in the row r{i} points at and column ``col``: in Jbar, whose layout A has
    (column 0 before any swap: the row's plan offset)."""
    joint = solve["free_joints"][col]
    return f"JA[{solve['free_rows'][i] * n + joint}]" if col == 0 else f"r{i}[{joint} - {n * n}]"


def _chain(solve: dict, n: int, i: int, col: int) -> str:
    """a − l0·u0 − l1·u1 − … of the entry (r{i}, ``col``): L from A, U of row 0 from Jbar (the block's row as it is)."""
    joints = solve["free_joints"]
    terms = "".join(f" - r{i}[{joints[m]}] * " + (_entry(solve, n, 0, col) if m == 0 else f"r{m}[{joints[col]}]")
                    for m in range(min(i, col)))
    return _entry(solve, n, i, col) + terms


def _column(solve: dict, n: int, col: int, c: Spelling, zeros: set[int]) -> list[str]:
    """Column ``col``: the candidates' chains, the pivot search, the test, 1/U_kk, the column of L,
    the swap of the row pointers and the pivot row's U entries right of the diagonal.  ``zeros``: the
    rows whose candidate is an exact 0 (column 0 only, where the candidates are J̄'s own entries):
    |0| > big is never true, so such a row is never the pivot and is neither searched nor swapped."""
    k, joint = solve["k"], solve["free_joints"][col]
    lines = [f"/* column {col} */"]
    lines += [f"v{i} = {c.zero};" if i in zeros else f"v{i} = {_chain(solve, n, i, col)};" for i in range(col, k)]
    if col == k - 1:  # its pivot row is its own: no search, no swap, no L
        return [*lines, f"if (!({c.fabs}(v{col}) > limit)) {{", "    return 0;", "}",
                f"inv_diag[{col}] = {c.one} / v{col};"]
    lines.append(f"best = r{col}; pivot_value = v{col}; big = {c.fabs}(v{col});")
    lines += [f"a = {c.fabs}(v{i}); best = a > big ? r{i} : best; pivot_value = a > big ? v{i} : pivot_value; "
              "big = a > big ? a : big;" for i in range(col + 1, k) if i not in zeros]
    lines += ["if (!(big > limit)) {", "    return 0;", "}"]
    lines += [f"inv = {c.one} / pivot_value;", f"inv_diag[{col}] = inv;"]
    lines += [f"r{i}[{joint}] = v{i} * inv;" for i in range(col, k)]  # the pivot row's own is not read
    lines += [f"r{i} = r{i} == best ? r{col} : r{i};" for i in range(col + 1, k) if i not in zeros]
    lines.append(f"r{col} = best;")
    if col:  # row 0 of U is the block's row in Jbar as it is
        lines += [f"r{col}[{solve['free_joints'][j]}] = {_chain(solve, n, col, j)};" for j in range(col + 1, k)]
    return lines


def _solve(solve: dict, n: int, c: Spelling) -> list[str]:
    """x = J̄^-1 b: the selections read off, the block rows less the selected joints (t, `t_offset` after
    the row's pointer into A), then y = U^-1 L^-1 P t, each row's sum
    one left-to-right expression, the unknown solved last at its end (forward: y[i − 1], back:
    y[i + 1]); row 0 of U is read in J̄ (n² before its row pointer)."""
    k, selections, joints, nn, t = solve["k"], solve["selections"], solve["free_joints"], n * n, t_offset(solve, n)
    lines = [f"{c.real} {', '.join(f'y{i}' for i in range(k))};",
             f"const {c.real} {', '.join(f'*r{i}' for i in range(k))};"]
    lines += [f"x[{joint}] = b[{row}];" if inverse == c.one else f"x[{joint}] = b[{row}] * {inverse};"
              for row, joint, inverse in selections]
    signs = solve.get("outside", {})  # J̄'s exact entries in the selected columns: 0 or ±1 (absent: variable)
    for r in solve["free_rows"]:
        terms = [(r * n + joint, f"x[{joint}]") for _, joint, _ in selections]
        lines.append(f"LU[{r * n + t}] = b[{r}]" + "".join(_minus(offset, x, signs.get(offset)) for offset, x in terms
                                                           if signs.get(offset) != 0) + ";")
    if not any("Jbar" in line for line in lines):  # (row 0 of U is read through its row pointer)
        lines.insert(2, "(void)Jbar;                                      /* no joint selection reads it */")
    for i in range(k):
        lines.append(f"r{i} = pivot[{i}];")
        lines.append(f"y{i} = r{i}[{t}]" + "".join(f" - r{i}[{joints[m]}] * y{m}" for m in range(i)) + ";")
    for i, joint in reversed(list(enumerate(joints))):
        terms = "".join(f" - r{i}[{joints[j]}{f' - {nn}' if i == 0 else ''}] * y{j}" for j in range(k - 1, i, -1))
        lines.append(f"y{i} = (y{i}{terms}) * inv_diag[{i}];" if terms else f"y{i} = y{i} * inv_diag[{i}];")
        lines.append(f"x[{joint}] = y{i};")
    return lines


def _minus(offset: int, x: str, sign: int | None) -> str:
    """`` - J̄[offset]·x``, or for an exact ±1 entry `` - x`` or `` + x`` (the same number)."""
    if sign is None:
        return f" - Jbar[{offset}] * {x}"
    return f" - {x}" if sign > 0 else f" + {x}"
