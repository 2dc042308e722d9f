"""Options and paths validated before any work: `check --samples`, a singular start, simulation
durations, and `simulate --out` folders (foreign, unwritable, reused).

Oracles: the exit status, the one stderr line, the files on disk before and after.
"""

from __future__ import annotations

import json
import math
import os
import stat
from pathlib import Path

import pytest
from ccode import PLANAR3, PLANAR4, one_line, robot_variant

import symgen
from symgen.cli import main

MAX_SAMPLES = 100_000  # symgen.cli.check.MAX_SAMPLES, checked in test_check_samples_out_of_range


# -- options and names validated at load; a singular start ----------------------------
@pytest.mark.parametrize("samples", ["0", "-5", str(MAX_SAMPLES + 1)])
def test_check_samples_out_of_range(samples: str, capsys: pytest.CaptureFixture[str]):
    """Class: an option value that crashes (traceback) instead of exit 2."""
    import symgen.cli.check

    assert symgen.cli.check.MAX_SAMPLES == MAX_SAMPLES
    assert main(["check", str(PLANAR3), "--samples", samples]) == 2
    err = capsys.readouterr().err
    assert one_line(err) and err.startswith("error: --samples:")


@pytest.mark.parametrize(("argv", "option"), [
    (["check", str(PLANAR3), "--samples", "1_0"], "--samples"),
    (["check", str(PLANAR3), "--samples", "\uff11\uff12"], "--samples"),
    (["tune", str(PLANAR3), "--bandwidth", "\u0661"], "--bandwidth"),
    (["simulate", str(PLANAR3), "--duration", "1_0"], "--duration"),
    (["simulate", str(PLANAR3), "--torque-limit", "1_0"], "--torque-limit"),
])
def test_option_numbers_are_plain_ascii(argv: list[str], option: str, capsys: pytest.CaptureFixture[str]):
    """Class: a value Python's int and float read and nobody means (int("１２") is 12, float("1_0") 10):
    the option is refused, exit 2, nothing run; the same value in ASCII digits is a number."""
    assert int("\uff11\uff12") == 12 and float("1_0") == 10.0  # what the refusal protects against
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse's refusal of the option's type
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    assert option in err and "Traceback" not in err


def test_singular_start_fails_check_and_simulate(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Class: a start where the controller cannot take a regular step passes as a warning."""
    path = robot_variant(tmp_path, "planar3.yaml", {'q0: [0, "pi/2", "pi/3"]': "q0: [0, 0, 0]"})
    assert main(["check", str(path), "--samples", "50"]) == 1
    assert "singular at simulation.q0" in capsys.readouterr().out
    pytest.importorskip("pinocchio")
    assert main(["simulate", str(path), "--duration", "0.01", "--out", str(tmp_path / "sim")]) == 2
    err = capsys.readouterr().err
    assert one_line(err) and "simulation.q0: J̄ is singular there" in err
    assert not (tmp_path / "sim").exists()


# -- durations ----------------------------------------------------------------------------
@pytest.mark.parametrize("duration, message", [("inf", "expected a finite number"), ("nan", "expected a finite"),
                                               ("1e-4", "at least one controller period"),
                                               ("-1", "at least one controller period"),
                                               ("1e7", "GiB of time series"), ("3e5", "GiB of time series"),
                                               ("1e308", "more than a float counts")])
def test_simulate_duration_validated_before_anything(duration: str, message: str, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]):
    """Class: a duration that crashes (OverflowError, zero-size array) or exhausts memory."""
    assert main(["simulate", str(PLANAR3), "--duration", duration, "--out", str(tmp_path / "sim")]) == 2
    captured = capsys.readouterr()
    assert one_line(captured.err) and captured.err.startswith("error: --duration:") and message in captured.err
    assert captured.out == "" and not (tmp_path / "sim").exists()


def test_yaml_duration_validated(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    path = robot_variant(tmp_path, "planar3.yaml", {"duration: 60": "duration: 1e7"})
    assert main(["simulate", str(path), "--out", str(tmp_path / "sim")]) == 2
    err = capsys.readouterr().err
    assert one_line(err) and "simulation.duration: 1e+07 s at dt" in err


def test_simulate_api_refuses_infinite_duration():
    pytest.importorskip("pinocchio")
    from symgen.simulation import simulate

    with pytest.raises(ValueError, match="duration"):
        simulate(symgen.load_robot(PLANAR4), duration=math.inf)


# -- simulate --out --------------------------------------------------------------------------
def test_simulate_out_foreign_folder_refused_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Class: symgen writing into (or deleting from) a folder it did not make."""
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    (folder / "summary.json").write_text("{}")
    before = sorted((p.name, p.read_bytes()) for p in folder.iterdir())
    assert main(["simulate", str(PLANAR4), "--duration", "0.01", "--out", str(folder)]) == 2
    captured = capsys.readouterr()
    assert one_line(captured.err) and "no symgen-simulation.json" in captured.err and captured.out == ""
    assert sorted((p.name, p.read_bytes()) for p in folder.iterdir()) == before


def test_simulate_out_unwritable_refused_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Class: an unwritable folder failing with a traceback after the whole run."""
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["simulate", str(PLANAR4), "--duration", "0.01", "--out", str(blocker / "sim")]) == 3
    captured = capsys.readouterr()
    assert one_line(captured.err) and "cannot write the simulation there" in captured.err and captured.out == ""
    assert main(["simulate", str(PLANAR4), "--duration", "0.01", "--out", str(blocker)]) == 2
    assert "is not a folder" in capsys.readouterr().err


def test_simulate_out_reused_replaces_only_its_own_files(tmp_path: Path):
    """Class: an earlier run's plots left beside a new summary (another arm), or a user's
    file removed with them."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("matplotlib")
    folder = tmp_path / "sim"
    assert main(["simulate", str(PLANAR3), "--duration", "0.005", "--out", str(folder)]) in (0, 1)
    first = {p.name for p in folder.iterdir()}
    assert {"subtasks.png", "task_plane.png", "symgen-simulation.json", "summary.json"} <= first
    (folder / "my_notes.txt").write_text("mine")
    # 5 ms of planar4: written, then verdict not_converged, exit 1 (exit 0 only when converged)
    assert main(["simulate", str(PLANAR4), "--duration", "0.005", "--out", str(folder), "--no-plots"]) == 1
    assert {p.name for p in folder.iterdir()} == {"summary.json", "timeseries.npz", "symgen-simulation.json",
                                                  "my_notes.txt"}
    manifest = json.loads((folder / "symgen-simulation.json").read_text())
    assert manifest["arm"] == "planar4" and set(manifest["files"]) == {"summary.json", "timeseries.npz"}


# -- import -o: never the input, never over a file without --force, atomic ---------------------------
@pytest.fixture(scope="module")
def two_link_urdf() -> Path:
    return Path(__file__).parent / "urdf" / "pendulum2.urdf"


def test_import_never_overwrites_its_input_or_a_file(tmp_path: Path, two_link_urdf: Path,
                                                     capsys: pytest.CaptureFixture[str]):
    urdf = tmp_path / "arm.urdf"
    urdf.write_bytes(two_link_urdf.read_bytes())
    base = ["import", str(urdf), "--base", "base"]
    assert main([*base, "-o", str(urdf)]) == 2 and one_line(capsys.readouterr().err)  # the input itself
    assert main([*base, "-o", str(tmp_path / "." / "arm.urdf"), "--force"]) == 2  # even with --force
    assert one_line(capsys.readouterr().err) and urdf.read_bytes() == two_link_urdf.read_bytes()
    mine = tmp_path / "notes.yaml"
    mine.write_text("mine\n")
    assert main([*base, "-o", str(mine)]) == 2 and mine.read_text() == "mine\n"
    assert "exists; not replaced (--force replaces it)" in capsys.readouterr().err
    assert main([*base, "-o", str(tmp_path)]) == 2 and "is a folder" in capsys.readouterr().err
    assert main([*base, "-o", str(mine), "--force"]) == 0
    assert symgen.load_robot(mine).n == 2
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".symgen-")]  # no temporary file left


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_written_files_get_the_mode_open_would_give(tmp_path: Path, two_link_urdf: Path, umask: int):
    """`import -o` and `tune -o` write through a temporary file, which mkstemp makes 0600: the robot files
    were unreadable to the group and others whatever the umask; now 0666 less the umask, as `open` and
    `generate`'s files (compared with a file Python's open creates under the same umask)."""
    old = os.umask(umask)
    try:
        (tmp_path / "plain.txt").write_text("x")
        expected = stat.S_IMODE((tmp_path / "plain.txt").stat().st_mode)
        assert main(["import", str(two_link_urdf), "--base", "base", "-o", str(tmp_path / "arm.yaml")]) == 0
        assert main(["tune", str(PLANAR3), "-o", str(tmp_path / "tuned.yaml")]) == 0
    finally:
        os.umask(old)
    assert expected == 0o666 & ~umask
    for name in ("arm.yaml", "tuned.yaml"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == expected, name


def test_import_into_a_missing_folder_is_an_environment_error(tmp_path: Path, two_link_urdf: Path,
                                                               capsys: pytest.CaptureFixture[str]):
    target = tmp_path / "no" / "a.yaml"
    assert main(["import", str(two_link_urdf), "--base", "base", "-o", str(target)]) == 3
    assert one_line(capsys.readouterr().err) and not target.parent.exists()
