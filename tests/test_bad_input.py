"""Every class of bad robot file: exit status 2, one line naming the file and key path."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from symgen.cli import main

BAD = sorted((Path(__file__).parent / "bad_robots").glob("*.yaml"))


def expected_message(path: Path) -> str:
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: "), f"{path.name} must start with '# expect: <message>'"
    return first.removeprefix("# expect: ")


def test_corpus_is_large():
    assert len(BAD) >= 40


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_robot_is_rejected(path: Path, capsys: pytest.CaptureFixture[str]):
    status = main(["check", str(path)])
    out, err = capsys.readouterr()
    assert status == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: {path}: ")
    assert expected_message(path) in lines[0]
    assert "Traceback" not in err


def test_injection_is_never_executed(tmp_path: Path):
    marker = tmp_path / "pwned"
    robot = (Path(__file__).parent / "bad_robots" / "inject_import.yaml").read_text()
    robot = robot.replace("/tmp/symgen_pwned", str(marker))
    path = tmp_path / "robot.yaml"
    path.write_text(robot)
    result = subprocess.run([sys.executable, "-m", "symgen.cli", "check", str(path)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert not marker.exists()
