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


# The schema is checked by the description stage alone: each of these files is refused by `load_robot`,
# before any derivation can start.  (Until the schema moved into the description, the controller cases
# loaded and failed only after the parameterization, the simulation cases only in `symgen simulate`,
# and the duplicate keys not at all.)
AT_LOAD = ["controller_typo", "controller_length", "controller_wrong_type", "controller_bounds_order",
           "duplicate_controller_key", "duplicate_top_key", "duplicate_inertia_key", "duplicate_flow_key",
           "simulation_typo", "simulation_wrong_type", "simulation_not_smooth", "q0_length", "simulation_pass_bad"]


@pytest.mark.parametrize("stem", AT_LOAD)
def test_section_errors_are_reported_by_load_robot_alone(stem: str):
    from symgen.description import load_robot
    from symgen.errors import RobotFileError

    path = Path(__file__).parent / "bad_robots" / f"{stem}.yaml"
    with pytest.raises(RobotFileError) as info:
        load_robot(path)
    assert expected_message(path) in str(info.value)


def test_duplicate_key_names_both_lines(tmp_path: Path):
    """PyYAML keeps the last of two equal keys silently; the loader names both, at any depth."""
    from symgen.description import load_robot
    from symgen.errors import RobotFileError

    good = (Path(__file__).resolve().parents[1] / "robots" / "planar4.yaml").read_text().splitlines()
    at = next(i for i, line in enumerate(good) if line.startswith("  settle_time:"))
    path = tmp_path / "twice.yaml"
    path.write_text("\n".join([*good[:at + 1], "  settle_time: 5", *good[at + 1:]]) + "\n")
    with pytest.raises(RobotFileError) as info:
        load_robot(path)
    assert info.value.key == "simulation.settle_time"
    assert info.value.message == f"duplicate key (lines {at + 1} and {at + 2})"
    load_robot(Path(__file__).resolve().parents[1] / "robots" / "planar4.yaml")  # the original loads
