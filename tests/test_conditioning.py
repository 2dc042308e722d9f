"""J̄'s conditioning: `check` and `generate` accept the same arms, and neither searches forever.

The condition number is Skeel's (`symgen.numeric.skeel_condition`), independent of the units of
the task coordinates; the oracle here is its definition with NumPy, and row scaling.  Each hostile
case of the hardening round gets a regression: a task in millimetres, links of 0.1 mm with a
joint subtask (both were accepted by `check` and hung `generate`), and a subtask that repeats
the task (singular everywhere: `check` and `generate` must both refuse it, quickly).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from ccode import REPO_ROOT

from symgen.cli import main
from symgen.numeric import skeel_condition, skeel_conditions

PLANAR3 = (REPO_ROOT / "robots" / "planar3.yaml").read_text()


def test_skeel_condition_is_independent_of_row_scaling():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(5, 5))
    expected = np.abs(np.abs(np.linalg.inv(a)) @ np.abs(a)).sum(axis=1).max()
    assert skeel_condition(a) == pytest.approx(expected, rel=1e-12)
    scaled = np.diag([1e3, 1e-4, 1.0, 7.0, 1e6]) @ a
    assert skeel_condition(scaled) == pytest.approx(expected, rel=1e-8)
    assert np.linalg.cond(scaled) > 1e3 * np.linalg.cond(a)  # what the plain 2-norm condition does
    assert skeel_condition(np.zeros((3, 3))) == np.inf
    assert skeel_condition(np.full((2, 2), np.nan)) == np.inf


def _variant(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / f"{name}.yaml"
    path.write_text(re.sub(r"^name: planar3$", f"name: {name}", text, flags=re.MULTILINE))
    return str(path)


def millimetres(text: str) -> str:
    return text.replace("task: [ee_x, ee_y]", 'task: ["1000*ee_x", "1000*ee_y"]')


def tiny_links_joint_subtask(text: str) -> str:
    text = re.sub(r"^  l(\d): 0\.127$", r"  l\1: 0.0001", text, flags=re.MULTILINE)
    return text.replace('expr: "l1/2 + l2*cos(q2) + l3*cos(q2 + q3)"', 'expr: "q3"')


def repeated_task(text: str) -> str:
    return text.replace('expr: "l1/2 + l2*cos(q2) + l3*cos(q2 + q3)"', 'expr: "ee_x"')


@pytest.mark.parametrize("edit", [millimetres, tiny_links_joint_subtask])
def test_badly_scaled_tasks_are_accepted_by_check_and_generate(tmp_path: Path, edit, capsys):  # noqa: ANN001
    """J̄'s rank and conditioning checks accept them (Skeel's condition ignores the rows' units).  The
    sampled-data gain check may not: J̄ᵀe of Eq. (20) does depend on the task's units (in mm it is
    1e6 times stiffer), so only the conditioning findings are asserted here."""
    text = edit(PLANAR3)
    assert text != PLANAR3
    path = _variant(tmp_path, edit.__name__, text)
    main(["check", path, "--json"])
    report = json.loads(capsys.readouterr().out)
    assert {c["check"]: c["status"] for c in report["checks"]}["jbar_rank"] in ("pass", "warn")
    assert main(["generate", path, "-o", str(tmp_path / "out"), "--lang", "python", "--quiet"]) == 0
    assert "step_tau" in capsys.readouterr().out


def test_a_subtask_repeating_the_task_is_refused_by_both(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    path = _variant(tmp_path, "repeated", repeated_task(PLANAR3))
    assert main(["check", path]) == 1
    assert "J̄ is singular everywhere" in capsys.readouterr().out
    assert main(["generate", path, "-o", str(tmp_path / "out"), "--lang", "python", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "J̄ is well conditioned" in err and "at only 0 of 1000" in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_batched_skeel_condition_equals_the_definition():
    """skeel_conditions (one batched inverse) = ‖ |A⁻¹| |A| ‖∞ with NumPy's inverse of each matrix;
    inf for a singular or non-finite one, in a stack that holds some (the per-matrix fallback)."""
    rng = np.random.default_rng(7)
    stack = rng.normal(size=(40, 5, 5))
    expected = [np.abs(np.abs(np.linalg.inv(a)) @ np.abs(a)).sum(axis=1).max() for a in stack]
    assert np.allclose(skeel_conditions(stack), expected, rtol=1e-12, atol=0)
    stack[3], stack[7, 1, 2] = 0.0, np.inf
    values = skeel_conditions(stack)
    assert np.isinf(values[[3, 7]]).all()
    keep = [k for k in range(40) if k not in (3, 7)]
    assert np.allclose(values[keep], np.array(expected)[keep], rtol=1e-12, atol=0)


def test_equilibrated_condition_is_blind_to_units_but_not_to_a_shrinking_row():
    """The import's start score (`numeric.equilibrated_conditions`): a fixed scaling of a row (a task
    coordinate in mm) changes no score, so no choice; a row that shrinks at one matrix of the stack (a
    coordinate the arm can barely move there) raises that matrix's score as its 2-norm condition does,
    while Skeel's condition of it does not move (its row-scaling invariance, per matrix)."""
    from symgen.numeric import equilibrated_conditions

    rng = np.random.default_rng(7)
    stack = rng.normal(size=(60, 5, 5))
    scores = equilibrated_conditions(stack)
    for row in range(5):
        scaled = stack.copy()
        scaled[:, row] *= 1000.0
        np.testing.assert_allclose(equilibrated_conditions(scaled), scores, rtol=1e-10)
        assert int(np.argmin(equilibrated_conditions(scaled))) == int(np.argmin(scores))
    best = int(np.argmin(scores))
    shrunk = stack.copy()
    shrunk[best, 2] *= 1e-6
    after = equilibrated_conditions(shrunk)
    assert skeel_condition(shrunk[best]) == pytest.approx(skeel_condition(stack[best]), rel=1e-9)
    assert after[best] >= 1e5 * scores[best] / 10  # κ₂ grows like 1/the shrink (oracle: np.linalg.cond)
    assert np.linalg.cond(shrunk[best]) >= 1e5 * np.linalg.cond(stack[best]) / 10
    assert int(np.argmin(after)) != best
    singular = stack.copy()
    singular[4, 1] = singular[4, 0]
    singular[5, 0, 0] = np.nan
    values = equilibrated_conditions(singular)
    assert values[5] == np.inf and values[4] > 1e12
