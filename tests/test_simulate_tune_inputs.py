"""Hostile inputs to `symgen simulate` and `symgen tune` found by fuzzing them (mutated planar3 files
and options): each one's exit status, its one stderr line, the files on disk, and where it matters
the closed loop itself (the generated C against the Pinocchio plant) as the judge of the verdict.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from ccode import one_line, robot_variant

from symgen.cli import main


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    status = main(args)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


# -- simulate ---------------------------------------------------------------------------------
def test_simulate_does_not_pass_a_run_whose_lyapunov_function_is_not_finite(tmp_path: Path,
                                                                           capsys: pytest.CaptureFixture[str]):
    """Class: a NaN/Inf silently accepted. A subtask reference of 1e308 (finite, so not refused) makes
    e, hence V of Eq. (25), overflow at every sample; with the error and step criteria switched off, every
    other bound compared false against NaN and the run was "converged", exit 0."""
    path = robot_variant(tmp_path, "huge.yaml", {"  duration: 60": "  duration: 0.05",
                                                  "  subtasks: [0]\n": "  subtasks: [1e308]\n  pass: "
                                                  "{final_task_error: null, steps_ok: false}\n"})
    out = tmp_path / "sim"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning may reach the user either
        status, _, err = run_cli(["simulate", str(path), "--out", str(out), "--no-plots"], capsys)
    assert status == 1 and one_line(err) and "verdict diverged" in err and "V (Eq. 25) is not finite" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"] == "diverged" and not summary["criteria"]["diverged"]["passed"]
    # the oracle: ½ e² of the tracer row alone, e = 1e308 − y(q) from the plant's own numbers, is not finite
    series = np.load(out / "timeseries.npz")
    tracer = series["xbar_d"][:, 2] - series["xbar"][:, 2]
    with np.errstate(over="ignore"):
        assert not np.isfinite(0.5 * tracer ** 2).any()


def test_simulate_overflowing_run_prints_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Class: NumPy's RuntimeWarning lines (overflow in the Lyapunov function and the statistics) on
    stderr beside the verdict's one line; default criteria."""
    path = robot_variant(tmp_path, "huge.yaml", {"  duration: 60": "  duration: 0.05",
                                                  "  subtasks: [0]\n": "  subtasks: [1e308]\n"})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning is an exception, hence a failure, here
        status, _, err = run_cli(["simulate", str(path), "--out", str(tmp_path / "sim"), "--no-plots",
                                  "--torque-limit", "1e308"], capsys)
    assert status == 1 and one_line(err) and "Warning" not in err
