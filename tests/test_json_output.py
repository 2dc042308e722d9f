"""Issue 26, item 11: every JSON symgen writes is JSON (no NaN, Infinity): non-finite numbers are null."""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from ccode import PLANAR3

from symgen import jsontext

SYMGEN = Path(__file__).parent.parent / "symgen"


def strict_loads(text: str):
    def refuse(token: str):
        raise ValueError(f"not JSON: {token}")

    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_are_null_at_any_depth():
    data = {"a": math.nan, "b": [math.inf, -math.inf, 1.5], "c": (np.float64("nan"), np.float32(2.0)),
            "d": {"e": np.array([1.0, np.inf])}, "f": "NaN", "g": 3}
    assert strict_loads(jsontext.dumps(data)) == {"a": None, "b": [None, None, 1.5], "c": [None, 2.0],
                                                  "d": {"e": [1.0, None]}, "f": "NaN", "g": 3}


def test_every_json_writer_goes_through_jsontext():
    """Class: a JSON writer that keeps Python's NaN/Infinity extension (summary.json, check --json)."""
    offenders = []
    for path in sorted(SYMGEN.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr in ("dump", "dumps") and isinstance(node.func.value, ast.Name)
                    and node.func.value.id == "json"):
                strict = any(k.arg == "allow_nan" and isinstance(k.value, ast.Constant) and k.value.value is False
                             for k in node.keywords)
                if not strict:
                    offenders.append(f"{path.relative_to(SYMGEN)}:{node.lineno}")
    assert offenders == []


def test_check_json_writes_null(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture):
    import symgen.checks
    from symgen.cli import main

    monkeypatch.setattr(symgen.checks, "findings_as_data",
                        lambda robot, findings: {"passed": True, "condition": math.inf, "margin": [math.nan, 1.0]})
    assert main(["check", str(PLANAR3), "--json", "--samples", "5"]) == 0
    assert strict_loads(capsys.readouterr().out) == {"passed": True, "condition": None, "margin": [None, 1.0]}


def test_summary_json_writes_null(tmp_path: Path):
    """The regression: an all-NaN run wrote NaN into summary.json."""
    from symgen.simulation.plots import write_outputs

    n, steps = 3, 4
    nan = np.full((steps, n), np.nan)
    result = SimpleNamespace(t=np.arange(steps) * 0.01, q=nan, qd=nan, phi=nan, tau=nan, status=np.zeros(steps, int),
                             saturated=np.zeros(steps, int), xbar_d=nan, xbar_d_dot=nan, names=["a", "b", "c"],
                             robot=SimpleNamespace(name="planar3"), controller="numpy")
    series = {"xbar": nan, "e": nan, "r": nan, "V": np.full(steps, np.nan)}
    summary = {"final_error": math.nan, "max_tau": [math.inf, -math.inf, np.float64("nan")]}
    write_outputs(result, summary, series, tmp_path / "run", plots=False)
    assert strict_loads((tmp_path / "run" / "summary.json").read_text()) == {"final_error": None,
                                                                           "max_tau": [None, None, None]}
