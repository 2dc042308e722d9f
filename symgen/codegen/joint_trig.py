"""Read sin q_i and cos q_i from a table instead of calling libm in every kernel.

Every kernel of a revolute arm takes sin and cos of its joint angles: one libm `sincos` call per joint,
8 ns each here, about half of M's time on a 6-DOF arm.  `read_joint_trig` rewrites a program so that
those values come from a table (sin q_i at index i, cos q_i at n + i).  The C backend fills the table
with `<name>_joint_sincos`, one loop over the joints that gcc vectorises (`backends/c/trig.py`).

Only sin and cos whose argument is the joint angle itself (an input load of q) are replaced.  Loads
that then feed nothing are dropped and the work registers reallocated, so no variable is left unused.

May import: the modules of its own package.
"""

from __future__ import annotations

from dataclasses import replace

from .program import Instruction, Program
from .schedule import allocate_registers, value_graph


def read_joint_trig(program: Program, q_input: int, table_input: int, joints: int) -> Program:
    """``program`` with each sin/cos of an element of input ``q_input`` read from input ``table_input``
    (sin q_i at i, cos q_i at ``joints`` + i); the same object when it has none."""
    operands, _ = value_graph(program.instructions)
    rewritten, changed = [], False
    for k, ins in enumerate(program.instructions):
        source = program.instructions[operands[k][0]] if ins.op in ("sin", "cos") else None
        if source is not None and source.op == "input" and source.array == q_input:
            index = source.index + (joints if ins.op == "cos" else 0)
            rewritten.append(Instruction("input", ins.out, (), array=table_input, index=index))
            changed = True
        else:
            rewritten.append(ins)
    if not changed:
        return program
    return _without_dead_values(replace(program, instructions=tuple(rewritten),
                                        used_inputs=program.used_inputs | {table_input}))


def _without_dead_values(program: Program) -> Program:
    """Drop instructions whose value nothing reads (the loads of q that only fed sin/cos)."""
    operands, users = value_graph(program.instructions)
    live = [False] * len(program.instructions)
    for k in range(len(program.instructions) - 1, -1, -1):
        live[k] = program.instructions[k].op == "output" or any(live[u] for u in users[k])
    order = [k for k in range(len(program.instructions)) if live[k]]
    return allocate_registers(program, order, operands)
