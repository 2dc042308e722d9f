"""The step's J̄ solve (README, "The J̄ solve"): joint-selection rows read off, the block factorised.

Checked against what symgen did not write: the generated J̄ evaluated by the compiled C at random
configurations (the listed rows are exactly c·e_j, and |det J̄| = |Π c|·|det block| by NumPy), and
`solve_plan` on hand-made symbolic matrices."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import symengine as se
from ccode import GENERATED, GeneratedLibrary, compile_shared, metadata
from conftest import shipped_robot_paths

from symgen.controller import solve_plan

SHIPPED = [p.stem for p in shipped_robot_paths()]


@pytest.mark.parametrize("name", SHIPPED)
def test_listed_rows_are_joint_selections_of_the_generated_jbar(name: str, tmp_path: Path):
    folder = GENERATED / name
    compile_shared(folder / f"{name}.c", tmp_path / f"lib{name}.so", "-O2")
    c = GeneratedLibrary(tmp_path / f"lib{name}.so", metadata(name, folder))
    plan = c.meta["jbar_solve"]
    rows, joints = plan["block_rows"], plan["block_joints"]
    selections = plan["selections"]
    assert len(rows) == len(joints) == c.n - len(selections) >= 1
    assert sorted(rows + [s["row"] for s in selections]) == list(range(c.n))
    assert sorted(joints + [s["joint"] for s in selections]) == list(range(c.n))
    rng = np.random.default_rng(11)
    for _ in range(30):
        (jbar,) = c("Jbar", rng.uniform(-3, 3, c.n))
        jbar = jbar.reshape(c.n, c.n)
        product = 1.0
        for s in selections:
            expected = np.zeros(c.n)
            expected[s["joint"]] = float(Fraction(s["coefficient"]))
            np.testing.assert_array_equal(jbar[s["row"]], expected)
            product *= expected[s["joint"]]
        block = jbar[np.ix_(rows, joints)]
        full, reduced = abs(np.linalg.det(jbar)), abs(product * np.linalg.det(block))
        assert full == pytest.approx(reduced, rel=1e-9, abs=1e-14)


def _matrix(rows: list[list[int]]) -> se.DenseMatrix:
    return se.DenseMatrix([[se.Integer(v) for v in row] for row in rows])


def test_only_exact_unit_rows_are_selections():
    q1, q2 = se.symbols("q1 q2")
    jbar = se.DenseMatrix([[se.cos(q1), se.sin(q2), 1], [0, 0, -2], [0, q1, 0]])
    plan = solve_plan(jbar)
    # row 1 is -2 e_3; row 2's one nonzero entry is not a number, so it stays in the block
    assert [(s.row, s.joint, s.coefficient) for s in plan.selections] == [(1, 2, -2)]
    assert plan.free_rows == (0, 2) and plan.free_joints == (0, 1)


def test_a_joint_is_selected_once_and_a_block_always_remains():
    twice = solve_plan(_matrix([[1, 0], [3, 0]]))  # both rows select joint 1: J̄ is singular
    assert [(s.row, s.joint) for s in twice.selections] == [(0, 0)]
    assert twice.free_rows == (1,) and twice.free_joints == (1,)
    identity = solve_plan(_matrix([[0, 1, 0], [1, 0, 0], [0, 0, 1]]))
    assert len(identity.selections) == 2 and len(identity.free_rows) == 1
    assert {s.joint for s in identity.selections} | set(identity.free_joints) == {0, 1, 2}
