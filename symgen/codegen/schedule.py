"""Reorder a `Program` for register pressure, then give its values work registers again.

Three orders: a greedy list schedule (M), depth first from the outputs taken in the order of the
algorithm that built them (Vm's composite sweep, `SWEEP_SCHEDULED`; the step's two kernels, `STEP_RANKS`),
and joint by joint (the step's J̄̇ q̇_r, `JOINT_SCHEDULED`).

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
import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from .program import Instruction, Program

REGISTER_SCHEDULED = frozenset({"M"})
# Vm (n × n, row-major) of `crba.christoffel_coriolis_matrix` is built link by link from the tip: for link a
# the entries (a, b), b ≤ a, then (b, a), b < a, each b descending, from three spatial forces carried back.
# Depth first from the entries in that order keeps one link's forces live instead of CasADi's row-major
# walk over all of them: panda 106-117 work registers instead of 247, -O2 machine code 21.3 KiB instead of
# 22.6 KiB (xarm7 21.5 instead of 23.3, puma560 17.3 instead of 19.0).
SWEEP_SCHEDULED = frozenset({"Vm"})


def step_dynamics_rank(output: Instruction) -> tuple[int, int]:
    """Ȳᵀr (array 1) first, its entries in index order, which is link order from the base (the kept
    columns are in standard order, ten per link and then the joint's): each link's gradient is written
    once the forward recursion reaches the link, so its motion need not stay live for the torques.  Then
    Ȳφ (array 0) from the tip, in the order of the backward recursion.  Panda at -O2: 14.5 KiB of
    machine code instead of 15.5 KiB, 2545 instructions per call instead of 2608 (callgrind; CasADi's
    order and the Ȳφ-first orders measured 2608-2670)."""
    return (0, output.index) if output.array == 1 else (1, -output.index)


def step_kinematics_rank(n: int, calls: frozenset[int] = frozenset()) -> Callable[[Instruction], tuple[int, int, int]]:
    """The sines and cosines (array 2) and x̄ (array 0) first, then J̄ (array 1) column by column from the
    last joint, then the frame data (array 3, the axes and J̄'s point columns: values J̄'s columns computed;
    `schedule_program` writes them, and the sines and cosines, eagerly instead, `STEP_EAGER`: panda_pose at
    -O2 666 instructions per call instead of 720, panda 460 instead of 491, puma560 518 instead of 564).
    With J̄̇ (before `step_rates`) each column of J̄ just before the same column of J̄̇ gave panda at -O2
    6.5 KiB of machine code instead of 7.0 KiB, 1608 instructions per call instead of 1658 (callgrind).
    The entries of x̄ that ``calls`` names (a pose task's Euler angles: atan2, `<name>_atan2`) come last: a call
    clobbers every xmm register, so gcc spills each value live across it, and after J̄ and the frame data
    only the calls' own arguments are (panda_pose at -O2: 733 instructions per call instead of 757); the
    last of them first (yaw, pitch, roll: 622 instead of 631 in x̄'s order, 630-633 in the other orders)."""
    def rank(output: Instruction) -> tuple[int, int, int]:
        if output.array == 0 and output.index in calls:
            return (2, 0, -output.index)
        if output.array in (0, 2):
            return (-2 * n, 2 - output.array, output.index)
        if output.array == 3:
            return (1, 0, output.index)
        row, col = divmod(output.index, n)
        return (-col, 0, row)
    return rank


# kernel -> the rank of its outputs for the depth-first order, from the kernel's output sizes (n from x̄'s)
# and the indices of the first output array's entries that are library calls (`library_call_outputs`)
STEP_RANKS: dict[str, Callable[[int, frozenset[int]], Callable[[Instruction], Any]]] = {
    "step_dynamics": lambda n, calls: step_dynamics_rank,
    "step_kinematics": step_kinematics_rank,
}
# kernel -> the outputs written as soon as what they read is computed (`schedule_outputs_depth_first`):
# step_kinematics' frame data (array 3), mostly J̄'s own point columns and the axes J̄'s columns read, and
# its sines and cosines (array 2), each copied from the table where it is first read (panda_pose at -O2:
# 646 instructions per call instead of 666 with the sines and cosines first; puma560 527 instead of 518)
STEP_EAGER: dict[str, Callable[[Instruction], bool]] = {"step_kinematics": lambda output: output.array in (2, 3)}
# kernel -> its inputs indexed by joint, for `schedule_by_joint`: J̄̇ q̇_r accumulated joint by joint from the
# base (`task_graph.step_rates_function`), panda_pose at -O2 519 instructions per call instead of 588 in
# CasADi's order, panda 289 instead of 356, puma560 234 instead of 290 (callgrind)
JOINT_SCHEDULED: dict[str, frozenset[str]] = {"step_rates": frozenset({"qd", "qr_d"})}
# kernels whose input loads are printed once per reading instruction (`loads_per_use`), next to it: an input
# element re-read from memory (often a memory operand of the arithmetic) costs less than a register kept
# live across the kernel, which gcc spills and reloads; step_dynamics stores its outputs in between, so the
# loads stay separate (panda and panda_pose at -O2: 2302 instructions per call instead of 2392, puma560 2077
# instead of 2185, planar3 308 instead of 315, callgrind; copies of the constants as well measured mixed)
LOADS_PER_USE = frozenset({"step_dynamics"})
# kernels whose depth-first walk computes an instruction's operands in decreasing `register_need`
# (Sethi–Ullman; CasADi's order otherwise): step_dynamics, with `LOADS_PER_USE` and the wrench symbols of
# `dynamics.printed_model.step_terms`, panda at -O2 2230 instructions per call instead of 2245, puma560 2044
# instead of 2064, planar3 308 instead of 312 (callgrind)
NEEDIER_FIRST = frozenset({"step_dynamics"})
# Measured for step_dynamics and not used (panda at -O2, instructions per call, 2230 in the order above; a
# straight-line kernel, so objdump's count is callgrind's): a list schedule taking first the ready instruction
# that frees as many registers as it defines, else the order above, 2354 (2253 if it must free one more,
# 2260-2269 if it picks only among the next 2-16 of that order); each of Ȳφ's values that reads only computed
# values computed as soon as that ends a live value (a link's own wrench after its Ȳᵀr columns), at most 68-87
# values live instead of 125, yet 2286-2373 (and 180-203 spill stores instead of 148 with a variable per value,
# below); operands of equal need by fewer or more readers first 2276, 2279; Ȳφ from the base 2260-2304; add and
# mul with their operands swapped (every one, or the dying one first) 2230: gcc puts them in its own order.  The
# C variables matter more than the order: every value in its own variable 2223 (puma560 1997 instead of 2044,
# planar3 298 instead of 308), the dying operand's variable for the result 2260, the earliest or the latest
# freed variable 2235, 2267; ten random orders of operands of equal need measured 2224-2305 with the variables
# of `allocate_registers`, 2192-2241 with one per value, so differences of ±20 are gcc's register allocator, not
# a better order. Ȳφ's 118 values read after the last Ȳᵀr entry stored to a scratch array and read back (gcc
# then spills within Ȳᵀr only) 2214 with a variable per value; Ȳᵀr and Ȳφ computed apart, the 505 operations
# they share twice, 1522 + 1604.
# the operations C prints as a function call: libm's, or atan2's `<name>_atan2` (sqrt and fabs are instructions at -O2)
LIBRARY_CALLS = frozenset({"atan2", "atan", "asin", "acos", "sin", "cos", "tan", "exp", "log", "pow", "constpow"})


def library_call_outputs(program: Program) -> frozenset[int]:
    """The indices of output array 0's entries whose value is a libm call (`LIBRARY_CALLS`)."""
    operands, _ = value_graph(program.instructions)
    return frozenset(ins.index for k, ins in enumerate(program.instructions) if ins.op == "output" and ins.array == 0
                     and program.instructions[operands[k][0]].op in LIBRARY_CALLS)


def sweep_rank(n: int) -> Callable[[int], tuple[int, bool, int]]:
    """The rank of row-major entry index i of an n × n Vm in the composite sweep: link a = max(row, col)
    from the tip, its row before its column, the other joint from a down."""
    def rank(i: int) -> tuple[int, bool, int]:
        row, col = divmod(i, n)
        return -max(row, col), row < col, -min(row, col)
    return rank


def schedule_by_joint(program: Program, joint_inputs: frozenset[int]) -> Program:
    """The same computation in the order of a loop over the joints: each instruction at the stage of
    the last joint whose ``joint_inputs`` element (q̇_i, q̇_r,i: element i is joint i) it reads, directly
    or through its operands, stages in joint order and CasADi's order within one; every other input is
    loaded just before its first use.  A sum over the joints accumulated from the base then keeps its
    partial sums and the recursion's current values live, not every joint's terms."""
    operands, users = value_graph(program.instructions)
    instructions = program.instructions
    stage: list[int] = []
    for k, ins in enumerate(instructions):
        if ins.op == "input":
            stage.append(ins.index if ins.array in joint_inputs else -1)
        else:
            stage.append(max((stage[a] for a in operands[k]), default=-1))
    lazy = {k for k, ins in enumerate(instructions) if stage[k] < 0 and ins.op != "output"}
    order: list[int] = []
    placed = [False] * len(instructions)

    def place(k: int) -> None:  # k after its operands not yet placed (the lazy ones), depth first
        append_post_order(k, operands, placed, order)

    for k in sorted(lazy):  # a libm call clobbers every register: first, while nothing is live
        if instructions[k].op in LIBRARY_CALLS:
            place(k)
    for k in sorted((k for k in range(len(instructions)) if k not in lazy), key=lambda k: (stage[k], k)):
        place(k)
    for k in sorted(lazy):
        place(k)
    return allocate_registers(program, order, operands)


def schedule_program(program: Program, input_names: Sequence[str] = ()) -> Program:
    """The order each printed kernel is emitted in: `REGISTER_SCHEDULED`, `SWEEP_SCHEDULED`, `STEP_RANKS`,
    `JOINT_SCHEDULED` (``input_names``: the kernel's inputs, in order), else CasADi's."""
    if program.name in JOINT_SCHEDULED:
        joint_inputs = frozenset(k for k, name in enumerate(input_names) if name in JOINT_SCHEDULED[program.name])
        return schedule_by_joint(program, joint_inputs) if joint_inputs else program
    if program.name in REGISTER_SCHEDULED:
        return schedule_for_registers(program)
    if program.name in SWEEP_SCHEDULED:
        entries = sum(1 for ins in program.instructions if ins.op == "output")
        return schedule_depth_first(program, sweep_rank(math.isqrt(entries)))
    if program.name in STEP_RANKS:
        if program.name in LOADS_PER_USE:
            program = loads_per_use(program)
        n = sum(1 for ins in program.instructions if ins.op == "output" and ins.array == 0)
        return schedule_outputs_depth_first(program, STEP_RANKS[program.name](n, library_call_outputs(program)),
                                            STEP_EAGER.get(program.name, lambda output: False),
                                            program.name in NEEDIER_FIRST)
    return program


def loads_per_use(program: Program) -> Program:
    """The same computation with each input load copied once per instruction that reads it, every value
    in its own register (SSA, for `allocate_registers`), so a depth-first order loads an input next to
    each of its uses instead of keeping one load live across the whole kernel."""
    operands, _ = value_graph(program.instructions)
    old = program.instructions
    new: list[Instruction] = []
    renamed: dict[int, int] = {}  # an instruction that is not a load -> its position in ``new``
    copies: dict[tuple[int, int], int] = {}  # (load, its reader) -> the copy's position in ``new``

    def operand(a: int, reader: int) -> int:
        if old[a].op != "input":
            return renamed[a]
        if (a, reader) not in copies:
            copies[(a, reader)] = len(new)
            new.append(old[a].moved(len(new), old[a].args))
        return copies[(a, reader)]

    for k, ins in enumerate(old):
        if ins.op == "input":
            continue
        args = tuple(operand(a, k) for a in operands[k])
        renamed[k] = len(new)
        new.append(ins.moved(ins.out if ins.op == "output" else len(new), args))
    return replace(program, registers=len(new), instructions=tuple(new))


def schedule_depth_first(program: Program, rank: Callable[[int], Any]) -> Program:
    """The same computation, each output's operands computed depth first just before it, the outputs
    (by their element index) in the order ``rank`` gives, registers reallocated."""
    return schedule_outputs_depth_first(program, lambda output: rank(output.index))


def schedule_outputs_depth_first(program: Program, rank: Callable[[Instruction], Any],
                                 eager: Callable[[Instruction], bool] = lambda output: False,
                                 needier_first: bool = False) -> Program:
    """`schedule_depth_first` with the outputs ranked by their instruction (array and index), for
    kernels with several output arrays.  The ``eager`` outputs are not ranked: each is written as soon as
    the others' order has computed what it reads (its own operations then), so that a value two outputs
    share is stored twice at once instead of kept live (or spilled) until a later write.  With
    ``needier_first`` an instruction's operands are computed in decreasing `register_need`, else in order."""
    operands, _ = value_graph(program.instructions)
    instructions = program.instructions
    need = register_need(operands) if needier_first else None
    outputs = [k for k, ins in enumerate(instructions) if ins.op == "output"]
    ranked = sorted((k for k in outputs if not eager(instructions[k])), key=lambda k: (rank(instructions[k]), k))
    done = [False] * len(operands)
    order: list[int] = []

    def visit(root: int) -> None:
        append_post_order(root, operands, done, order, need)

    for root in ranked:
        visit(root)
    late = [k for k in outputs if eager(instructions[k])]
    if late:
        order = _with_eager_outputs(order, late, operands, done, visit)
    if len(order) != len(operands):  # an instruction no output reads: keep it, after the rest
        order += [k for k in range(len(operands)) if not done[k]]
    return allocate_registers(program, order, operands)


def register_need(operands: list[tuple[int, ...]]) -> list[int]:
    """Sethi–Ullman numbers on the value graph, shared values counted as trees: the registers an
    instruction's value needs, max(n₁, n₂ + 1) for operands needing n₁ ≥ n₂, 1 for a leaf."""
    need: list[int] = []
    for reads in operands:
        ns = sorted((need[a] for a in dict.fromkeys(reads)), reverse=True)
        need.append(max(ns[0], ns[1] + 1) if len(ns) > 1 else ns[0] if ns else 1)
    return need


def _with_eager_outputs(order: list[int], eager: list[int], operands: list[tuple[int, ...]], done: list[bool],
                        visit: Callable[[int], None]) -> list[int]:
    """``order`` with each of the ``eager`` outputs (and what only it reads) inserted right after the
    last instruction of ``order`` it depends on; ``visit`` appends an output's missing operands depth
    first to the list it was made with (then emptied and reused here)."""
    position = {k: step for step, k in enumerate(order)}
    ready: dict[int, int] = {}

    def ready_at(k: int) -> int:  # the position in ``order`` after which k can be computed
        if k not in ready:
            ready[k] = position.get(k, max((ready_at(a) for a in operands[k]), default=-1))
        return ready[k]

    after: dict[int, list[int]] = {}
    for k in eager:
        after.setdefault(ready_at(k), []).append(k)
    primary = list(order)
    order.clear()
    for k in after.get(-1, []):
        visit(k)
    for step, k in enumerate(primary):
        order.append(k)
        for output in after.get(step, []):
            visit(output)
    return order


def schedule_for_registers(program: Program) -> Program:
    """The same computation, ordered by the greedy register-pressure rule, registers reallocated."""
    operands, users = value_graph(program.instructions)
    order = _greedy_order(operands, users)
    return allocate_registers(program, order, operands)


def append_post_order(root: int, operands: list[tuple[int, ...]], done: list[bool], order: list[int],
                      need: list[int] | None = None) -> None:
    """Append ``root`` and the operands it needs that are not ``done`` to ``order``, each instruction
    after all of its operands (iterative post-order, marking ``done``).  Operands are walked in their
    order, or with ``need`` (`register_need`) in decreasing need, ties in their order."""
    stack = [(root, False)]
    while stack:
        k, expanded = stack.pop()
        if expanded:
            order.append(k)
        elif not done[k]:
            done[k] = True
            stack.append((k, True))
            todo = [a for a in operands[k] if not done[a]]
            if need is not None:
                todo.sort(key=lambda a: -need[a])  # stable
            stack.extend((a, False) for a in reversed(todo))


def value_graph(instructions: tuple[Instruction, ...]) -> tuple[list[tuple[int, ...]], list[list[int]]]:
    """Per instruction, the instructions whose values it reads (SSA: a register's current writer)."""
    writer: dict[int, int] = {}
    operands: list[tuple[int, ...]] = []
    users: list[list[int]] = [[] for _ in instructions]
    for k, ins in enumerate(instructions):
        reads = tuple([writer[r] for r in ins.args])
        operands.append(reads)
        for a in (reads if len(reads) < 2 else dict.fromkeys(reads)):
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
    push, pop = heapq.heappush, heapq.heappop
    for step, k in enumerate(order):
        ins = program.instructions[k]
        reads = operands[k]
        args = tuple([register[a] for a in reads])
        for a in (reads if len(reads) < 2 else dict.fromkeys(reads)):
            if last_read[a] == step:
                push(free, register[a])
        out = ins.out
        if ins.op != "output":
            if free:
                out = pop(free)
            else:
                out, registers = registers, registers + 1
            register[k] = out
            if k not in last_read:  # never read: its register is free at once
                push(free, out)
        instructions.append(ins.moved(out, args))
    return replace(program, registers=registers, instructions=tuple(instructions))
