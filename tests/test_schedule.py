"""codegen.schedule: the register-pressure and the depth-first orders compute what CasADi's order computes,
bit for bit.

Oracle: CasADi's own numeric evaluation of the function; both programs are run by a small
interpreter over their instructions (written here, independent of the printers), so a wrong
operand, a register reused while still live or a lost output shows as a differing number.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from oracles import run_program

from symgen.codegen.program import Instruction, read_program
from symgen.codegen.schedule import (
    loads_per_use,
    register_need,
    schedule_by_joint,
    schedule_depth_first,
    schedule_for_registers,
    schedule_outputs_depth_first,
    step_dynamics_rank,
    step_kinematics_rank,
    sweep_rank,
)


def random_function(rng: np.random.Generator, size: int) -> ca.Function:
    """A DAG with shared subexpressions, trig of inputs and several outputs (like a kernel)."""
    x, y = ca.SX.sym("x", 4), ca.SX.sym("y", 3)
    pool = [x[i] for i in range(4)] + [y[i] for i in range(3)]
    pool += [ca.sin(x[i]) for i in range(4)] + [ca.cos(x[i]) for i in range(4)]
    for _ in range(size):
        a, b = (pool[int(k)] for k in rng.integers(len(pool), size=2))
        pool.append([a + b, a - b, a * b, a * 0.5 + b * 1.25][int(rng.integers(4))])
    picks = rng.choice(len(pool) - 20, size=6, replace=False) + 20
    return ca.Function("f", [x, y], [ca.vertcat(*(pool[int(k)] for k in picks[:4])), ca.vertcat(*pool[-2:])])


SCHEDULES = {"registers": schedule_for_registers,
             "depth first, outputs reversed": lambda program: schedule_depth_first(program, lambda i: -i),
             "depth first, sweep of a 2 x 2": lambda program: schedule_depth_first(program, sweep_rank(2)),
             "depth first, second array first": lambda program: schedule_outputs_depth_first(program,
                                                                                             step_dynamics_rank),
             "depth first, second array eager": lambda program: schedule_outputs_depth_first(
                 program, lambda output: output.index, lambda output: output.array == 1),
             "joint by joint on y": lambda program: schedule_by_joint(program, frozenset({1})),
             "loads per use, needier operands first": lambda program: schedule_outputs_depth_first(
                 loads_per_use(program), step_dynamics_rank, needier_first=True)}


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("schedule", SCHEDULES)
def test_scheduled_program_matches_casadi_bit_for_bit(seed: int, schedule: str):
    rng = np.random.default_rng(seed)
    function = random_function(rng, 60 + 40 * seed)
    original = read_program(function)
    scheduled = SCHEDULES[schedule](original)
    def operations(program):  # the loads may be copied (`loads_per_use`), nothing else
        return sorted(i.op for i in program.instructions if i.op != "input")

    assert operations(scheduled) == operations(original)
    for _ in range(5):
        inputs = [rng.uniform(-2, 2, 4), rng.uniform(-2, 2, 3)]
        expected = [np.asarray(v, dtype=float).ravel() for v in function(*inputs)]
        for program in (original, scheduled):
            got = run_program(program, inputs, [4, 2])
            for g, e in zip(got, expected, strict=True):
                np.testing.assert_array_equal(g, e)


def test_schedule_is_deterministic_and_not_the_identity():
    function = random_function(np.random.default_rng(11), 300)
    first, second = (schedule_for_registers(read_program(function)) for _ in range(2))
    assert first == second
    assert first.instructions != read_program(function).instructions


def test_sweep_rank_orders_vm_link_by_link_from_the_tip():
    """3 × 3: link 2's row (2,2), (2,1), (2,0), then its column (1,2), (0,2); then link 1's, then (0,0)."""
    order = sorted(range(9), key=sweep_rank(3))
    assert [divmod(i, 3) for i in order] == [(2, 2), (2, 1), (2, 0), (1, 2), (0, 2), (1, 1), (1, 0), (0, 1), (0, 0)]


def test_step_ranks_order_the_outputs_as_their_recursions_run():
    """step_dynamics: Ȳᵀr (array 1) in index order, then Ȳφ (array 0) from the tip; step_kinematics (n = 2):
    sin/cos (array 2), x̄ (array 0), then J̄ (1) column by column from the last joint, then the frame (3)."""
    outputs = [Instruction("output", -1, (0,), array=a, index=i) for a, size in ((0, 3), (1, 4)) for i in range(size)]
    assert [(o.array, o.index) for o in sorted(outputs, key=step_dynamics_rank)] == [
        (1, 0), (1, 1), (1, 2), (1, 3), (0, 2), (0, 1), (0, 0)]
    outputs = [Instruction("output", -1, (0,), array=a, index=i) for a, size in ((0, 2), (1, 4), (2, 2), (3, 3))
               for i in range(size)]
    assert [(o.array, o.index) for o in sorted(outputs, key=step_kinematics_rank(2))] == [
        (2, 0), (2, 1), (0, 0), (0, 1), (1, 1), (1, 3), (1, 0), (1, 2), (3, 0), (3, 1), (3, 2)]


def test_an_eager_output_is_written_once_what_it_reads_is_computed():
    """The eager outputs (array 1) come right after what they read: x0 x1 just after the product, before
    the first ranked output's add; −x2 just after x2's load, before the second ranked output's square."""
    x = ca.SX.sym("x", 3)
    shared = x[0] * x[1]
    function = ca.Function("f", [x], [ca.vertcat(shared + 1, x[2] * x[2] - x[1]), ca.vertcat(shared, -x[2])])
    scheduled = schedule_outputs_depth_first(read_program(function), lambda output: output.index,
                                             lambda output: output.array == 1)
    written = [(i.array, i.index) for i in scheduled.instructions if i.op == "output"]
    assert written == [(1, 0), (0, 0), (1, 1), (0, 1)]
    assert [i.op for i in scheduled.instructions] == ["input", "input", "mul", "output", "const", "add", "output",
                                                      "input", "neg", "output", "sq", "sub", "output"]
    np.testing.assert_array_equal(run_program(scheduled, [np.array([0.5, -2.0, 3.0])], [2, 2])[1], [-1.0, -3.0])


def test_loads_per_use_loads_an_input_next_to_each_reader():
    """x0 is read by a product and by the add: two loads of it, the add's right before the add's constant
    and the add; the Sethi–Ullman need of (x0 x1)(x0 + x1) as a tree: leaves 1, each pair of leaves 2, the
    product of the two pairs 3."""
    x = ca.SX.sym("x", 2)
    function = ca.Function("f", [x], [ca.vertcat(x[0] * x[1] * x[1], x[0] + 1)])
    program = loads_per_use(read_program(function))
    assert sum(1 for i in program.instructions if i.op == "input" and i.index == 0) == 2
    scheduled = schedule_outputs_depth_first(program, lambda output: output.index, needier_first=True)
    ops = [i.op for i in scheduled.instructions]
    assert ops.index("input") < ops.index("mul") and ops[ops.index("add") - 2] == "input"
    np.testing.assert_array_equal(run_program(scheduled, [np.array([3.0, -2.0])], [2])[0], [12.0, 4.0])
    assert register_need([(), (), (0, 1), (), (), (3, 4), (2, 5)]) == [1, 1, 2, 1, 1, 2, 3]


def test_joint_by_joint_runs_each_stage_after_the_joints_before_it():
    """Stages by the last joint input read (y_i is joint i): y0's product, then y1's, the libm call on x
    alone first of all and x's own product loaded just before its use."""
    x, y = ca.SX.sym("x", 2), ca.SX.sym("y", 2)
    total = (y[1] * x[0] + y[0] * x[1]) + ca.sin(x[0])
    scheduled = schedule_by_joint(read_program(ca.Function("f", [x, y], [total])), frozenset({1}))
    ops = [(i.op, i.array, i.index) if i.op == "input" else i.op for i in scheduled.instructions]
    assert ops[:2] == [("input", 0, 0), "sin"]
    assert ops.index(("input", 1, 0)) < ops.index(("input", 1, 1))
    assert ops.index(("input", 0, 1)) == ops.index(("input", 1, 0)) + 1
    np.testing.assert_array_equal(run_program(scheduled, [np.array([0.5, -2.0]), np.array([3.0, 0.25])], [1])[0],
                                  [float(ca.evalf(ca.substitute(total, ca.vertcat(x, y), ca.DM([0.5, -2.0, 3.0,
                                                                                               0.25]))))])
