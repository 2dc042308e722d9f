"""The step's NaN/Inf and sign tests: sums over arrays whose lengths are known when printing.

A product started at 0 stays ±0 while every factor is finite and turns NaN at the first NaN or
Inf (0 · Inf is NaN, and NaN times anything is NaN), so ``acc *= v`` over many arrays tests them
all at one multiplication per entry (`FINITE_TERM`; the sum of 0 · v it replaced took two).
The gains test of `<name>_check` is a sum of v − |v|: 0 exactly when every gain is finite and
>= 0, with no comparison per entry (`GAIN_TERM`).

Each test is printed inline in the step with literal bounds and four partial results (no call per
array, no chain of dependent operations): arrays of the joint count are tested side by side in one
loop (two entries of each per pass when two or more arrays share it, so that gcc pairs them in SSE2
lanes: the five step inputs of panda_pose so cost 10 instructions fewer than one entry of each),
a longer array by a loop over four entries at a time plus its literal remainder.  gcc vectorises
these loops (SSE2 pairs at -O2, AVX at -O3 -march=native); a fully straight-line version was 3 %
faster at -O2 but 5 % slower at -O3 -march=native on panda_pose, where these loops turn into a
few wide operations.

May import: nothing of symgen (it gets the arrays as names and lengths).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

ACCUMULATORS = 4
FINITE_TERM = "{acc} *= {v}"  # the partial results start at 0 (`start_line`)
GAIN_TERM = "{acc} += {v} - {fabs}({v})"


def sum_lines(target: str, groups: Sequence[tuple[Sequence[str], int]], term: str,
              spelling: dict[str, str]) -> list[str]:
    """``target`` from term(v) over every entry of every array; ``groups`` lists arrays of one
    length each, ``(names, length)``, or ``(names, length, condition)`` for arrays tested only
    when the C ``condition`` holds.  Uses the caller's ``i`` and ``target_0`` … ``target_3``."""
    add = _adder(target, term, spelling)
    lines = [start_line(target, spelling)]
    for names, length, *condition in groups:
        group = _group_lines(names, length, add)
        lines += [f"if ({condition[0]}) {{", *(f"    {line}" for line in group), "}"] if condition else group
    return lines + [end_line(target)]


def start_line(target: str, spelling: dict[str, str]) -> str:
    """The four partial sums of ``target`` set to 0."""
    return " = ".join(f"{target}_{k}" for k in range(ACCUMULATORS)) + f" = {spelling['zero']};"


def end_line(target: str) -> str:
    """``target`` from its four partial results, pairwise (a sum: ±0 when they all are)."""
    return f"{target} = ({target}_0 + {target}_1) + ({target}_2 + {target}_3);"


def entry_lines(target: str, entries: Sequence[str], term: str, spelling: dict[str, str]) -> list[str]:
    """Straight-line term(v) for the listed entries (such as J̄'s non-constant ones: an exact
    number is finite, so its test is left out), the partial results taken in turn."""
    add = _adder(target, term, spelling)
    return [add(k, entry) for k, entry in enumerate(entries)]


def update_lines(target: str, name: str, length: int, update: str, term: str,
                 spelling: dict[str, str], save: str | None = None) -> list[str]:
    """``name``[i] = ``update`` (with ``{i}`` for the index) and its term in ``target``'s
    partial results in the same pass: one loop over the array instead of one to write it and one
    to test it.  With ``save``, ``save``[i] keeps ``name``[i] first (the update then reads it there)."""
    add = _adder(target, term, spelling)

    def both(k: int, entry: str) -> str:
        index = entry[len(name) + 1:-1]
        first = f"{save}[{index}] = {entry}; " if save else ""
        return f"{first}{entry} = {update.format(i=index)}; {add(k, entry)}"

    return _group_lines([name], length, both)


def _adder(target: str, term: str, spelling: dict[str, str]) -> Callable[[int, str], str]:
    def add(k: int, entry: str) -> str:
        return term.format(acc=f"{target}_{k % ACCUMULATORS}", v=entry, **spelling) + ";"

    return add


def _group_lines(names: Sequence[str], length: int, add: Callable[[int, str], str]) -> list[str]:
    if length == 0:
        return []
    if len(names) >= ACCUMULATORS // 2 and length >= 4:  # arrays side by side, two entries of each per pass
        whole = length - length % 2  # (the arrays in turn on accumulators 0, 1 and 2, 3: SSE2 pairs)
        body = [add(2 * (a % 2) + k, f"{name}[i + {k}]" if k else f"{name}[i]") for a, name in enumerate(names)
                for k in range(2)]
        lines = [f"for (i = 0; i < {whole}; i += 2) {{", *(f"    {line}" for line in body), "}"]
        return lines + [add(a, f"{name}[{whole}]") for a, name in enumerate(names) if whole < length]
    if len(names) > 1:  # side by side: one accumulator per array
        body = [add(k, f"{name}[i]") for k, name in enumerate(names)]
        return [f"for (i = 0; i < {length}; ++i) {{", *(f"    {line}" for line in body), "}"]
    name, whole = names[0], length - length % ACCUMULATORS
    if whole <= ACCUMULATORS:  # no loop for a single pass
        return [add(k, f"{name}[{k}]") for k in range(length)]
    body = [add(k, f"{name}[i + {k}]" if k else f"{name}[i]") for k in range(ACCUMULATORS)]
    lines = [f"for (i = 0; i < {whole}; i += {ACCUMULATORS}) {{", *(f"    {line}" for line in body), "}"]
    return lines + [add(k, f"{name}[{whole + k}]") for k in range(length - whole)]
