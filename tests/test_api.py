"""The Python API (`symgen.api`): one function per command-line verb, giving what the command gives.

Oracle: the command line itself, run on the same robot file (its exit status, its --json output,
the files it writes).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from ccode import PLANAR3

import symgen
from symgen.cli import main


def test_check_is_the_commands_report(capsys: pytest.CaptureFixture[str]):
    report = symgen.check(PLANAR3, samples=50)
    status = main(["check", str(PLANAR3), "--samples", "50", "--json"])
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(report))
    assert status == (0 if report["passed"] else 1)


def test_params_is_params_json(capsys: pytest.CaptureFixture[str]):
    assert main(["params", str(PLANAR3), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(symgen.params(PLANAR3)))


def test_generate_writes_what_the_command_writes(tmp_path: Path):
    code = symgen.generate(PLANAR3, output=tmp_path / "api")
    assert main(["generate", str(PLANAR3), "-o", str(tmp_path / "cli"), "-q"]) == 0
    written = {p.name: p.read_bytes() for p in (tmp_path / "api").iterdir()}
    assert written == {p.name: p.read_bytes() for p in (tmp_path / "cli").iterdir()}
    assert written == {name: text.encode() for name, text in code.files.items()}
    assert code.report["verification"]["max_relative_error"]["step_tau"]["c"] <= 1e-10


def test_simulate_gives_the_commands_verdict(tmp_path: Path):
    summary = symgen.simulate(PLANAR3, duration=0.05)
    status = main(["simulate", str(PLANAR3), "--duration", "0.05", "--out", str(tmp_path / "run"), "--no-plots"])
    written = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert written["verdict"] == summary["verdict"] and status == (0 if summary["verdict"] == "converged" else 1)


def test_import_urdf_is_the_commands_file(tmp_path: Path):
    from oracles import example_robot_data_folder

    folder = example_robot_data_folder()
    if folder is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")
    path = folder / "panda_description" / "urdf" / "panda.urdf"
    imported = symgen.import_urdf(path, base="panda_link0", tip="panda_link8", output=str(tmp_path / "panda.yaml"))
    out = tmp_path / "panda.yaml"
    assert main(["import", str(path), "--base", "panda_link0", "--tip", "panda_link8", "-o", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == imported.text  # the command writes what the function returns
    assert imported.robot.n == symgen.load_robot(out).n == 7


def test_every_verb_has_its_function():
    from symgen.cli import build_parser

    parser_verbs = set(build_parser()._subparsers._group_actions[0].choices)
    functions = {"check": symgen.check, "params": symgen.params, "generate": symgen.generate,
                 "simulate": symgen.simulate, "import": symgen.import_urdf, "tune": symgen.tune,
                 "excite": symgen.excite, "identify": symgen.identify}
    assert set(functions) == parser_verbs and all(callable(f) and f.__doc__ for f in functions.values())
    assert symgen.load_generated is symgen.load


def test_every_verb_that_writes_a_file_or_folder_takes_dash_o():
    """-o/--output names what a command writes, for every command that writes (simulate's first
    spelling, --out, still works)."""
    from symgen.cli import build_parser

    parser = build_parser()
    for verb, extra in {"generate": [], "import": ["--base", "b"], "tune": [], "simulate": [], "excite": [],
                        "identify": ["log.csv"]}.items():
        for flag in ("-o", "--output") + (("--out",) if verb == "simulate" else ()):
            args = parser.parse_args([verb, "arm.yaml", *extra, flag, "DIR"])
            assert (args.out if verb == "simulate" else args.output) == "DIR", (verb, flag)
