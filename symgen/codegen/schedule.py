"""Reorder a `Program` for register pressure, then give its values work registers again.

CasADi prints a function in its depth-first order.  For the composite-rigid-body M that order
keeps many partial sums alive at once, and gcc spills them: a list schedule that always runs the
ready instruction which frees the most registers (then the one that continues the latest chain,
then CasADi's order) cut puma560's M from 87 to 81 ns at -O3 -march=native and panda's from 94 to
92 ns.  On Vm and the step kernels it measured slower (panda Vm +3 % at -O2, +10 % at -O3
-march=native), so `REGISTER_SCHEDULED` names the kernels it is used for.

The same instructions run on the same operands, only in another order, so every result is
bit for bit what CasADi's order computes; verification and the golden files check it.

May import: the modules of its own package.
"""

from __future__ import annotations

import heapq
from dataclasses import replace

from .program import Instruction, Program

REGISTER_SCHEDULED = frozenset({"M"})


def schedule_for_registers(program: Program) -> Program:
    """The same computation, ordered by the greedy register-pressure rule, registers reallocated."""
    operands, users = value_graph(program.instructions)
    order = _greedy_order(operands, users)
    return allocate_registers(program, order, operands)


def value_graph(instructions: tuple[Instruction, ...]) -> tuple[list[tuple[int, ...]], list[list[int]]]:
    """Per instruction, the instructions whose values it reads (SSA: a register's current writer)."""
    writer: dict[int, int] = {}
    operands: list[tuple[int, ...]] = []
    users: list[list[int]] = [[] for _ in instructions]
    for k, ins in enumerate(instructions):
        reads = tuple(writer[r] for r in ins.args)
        operands.append(reads)
        for a in dict.fromkeys(reads):
            users[a].append(k)
        if ins.op != "output":
            writer[ins.out] = k
    return operands, users


def _greedy_order(operands: list[tuple[int, ...]], users: list[list[int]]) -> list[int]:
    """List scheduling: among ready instructions take the largest (registers freed − defined,
    latest operand's position, −original index).  A key only grows while an instruction waits
    (an operand's other users get scheduled), so stale heap entries are skipped when popped."""
    count = len(operands)
    distinct = [tuple(dict.fromkeys(ops)) for ops in operands]
    defines = [1 if users[k] else 0 for k in range(count)]
    waiting = [len(d) for d in distinct]  # operands not yet scheduled
    unscheduled_users = [set(u) for u in users]
    position = [-1] * count
    heap: list[tuple[int, int, int]] = []

    def key(k: int) -> tuple[int, int, int]:
        kills = sum(1 for a in distinct[k] if len(unscheduled_users[a]) == 1)
        latest = max((position[a] for a in distinct[k]), default=-1)
        return (-(kills - defines[k]), -latest, k)

    for k in range(count):
        if waiting[k] == 0:
            heapq.heappush(heap, key(k))
    order: list[int] = []
    while heap:
        entry = heapq.heappop(heap)
        k = entry[2]
        if position[k] >= 0 or entry != key(k):
            continue  # scheduled already, or a newer entry with a better key is in the heap
        position[k] = len(order)
        order.append(k)
        for a in distinct[k]:
            unscheduled_users[a].discard(k)
            if len(unscheduled_users[a]) == 1:
                (last,) = unscheduled_users[a]
                if waiting[last] == 0:
                    heapq.heappush(heap, key(last))
        for u in users[k]:
            waiting[u] -= 1
            if waiting[u] == 0:
                heapq.heappush(heap, key(u))
    if len(order) != count:
        raise AssertionError(f"{count - len(order)} instructions of a straight-line program were never ready")
    return order


def allocate_registers(program: Program, order: list[int], operands: list[tuple[int, ...]]) -> Program:
    """Work registers for the instructions ``order`` lists (all, or all that are live), in that order:
    an operand's register is free after its last read
    (so `a1 = sin(a1)` is reused as CasADi does), the lowest free register takes the next value."""
    last_read: dict[int, int] = {}
    for step, k in enumerate(order):
        for a in operands[k]:
            last_read[a] = step
    register: dict[int, int] = {}
    free: list[int] = []
    registers = 0
    instructions = []
    for step, k in enumerate(order):
        ins = program.instructions[k]
        args = tuple(register[a] for a in operands[k])
        for a in dict.fromkeys(operands[k]):
            if last_read[a] == step:
                heapq.heappush(free, register[a])
        out = ins.out
        if ins.op != "output":
            if free:
                out = heapq.heappop(free)
            else:
                out, registers = registers, registers + 1
            register[k] = out
            if k not in last_read:  # never read: its register is free at once
                heapq.heappush(free, out)
        instructions.append(replace(ins, out=out, args=args))
    return replace(program, registers=registers, instructions=tuple(instructions))
