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
from ccode import PLANAR3, REPO_ROOT, one_line, robot_variant
from closed_loop import closed_loop

import symgen
from symgen.cli import main
from symgen.derivation import Derivation
from symgen.gains import propose, tune


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    status = main(args)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


# -- tune -------------------------------------------------------------------------------------
def test_tune_exits_1_and_writes_nothing_when_no_gains_hold(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Class: an unstable proposal printed as FAIL and still exit 0, with -o writing it. At dt = 1 s the
    J̄ᵀe stiffness of Eq. (20) outruns the zero-order hold for every gain; the proposed gains, run in
    closed loop (generated C, Pinocchio plant, 1 s periods), blow a 1 mm step up."""
    path = robot_variant(tmp_path, "slow.yaml", {"  dt: 0.001": "  dt: 1"})
    out = tmp_path / "tuned.yaml"
    status, stdout, err = run_cli(["tune", str(path), "-o", str(out)], capsys)
    assert status == 1 and one_line(err) and err.startswith("error: no gains found that hold at dt = 1 s:")
    assert "nothing written" in err and not out.exists()
    assert "FAIL" in stdout and "wrote" not in stdout
    from symgen.gains import ProposalError

    with pytest.raises(ProposalError, match="nothing written"):
        tune(path, output=tmp_path / "api.yaml")
    assert not (tmp_path / "api.yaml").exists()
    # the judge: those gains at dt = 1 s, from rest at planar3's q0, toward a 1 mm step of ee_x
    robot = symgen.load_robot(path)
    gains = {**propose(Derivation(robot)).state_fields(), "dt": 1.0}
    run = closed_loop(robot, 12, np.array([0.0, np.pi / 2, np.pi / 3]), gains, offset=np.array([1e-3, 0, 0]))
    assert not run.finite or np.abs(run.error[-1]).max() > 100 * 1e-3


@pytest.mark.parametrize("dt", ["5e-324", "1e-300", "1e300"])
def test_tune_refuses_a_period_it_cannot_compute_with(dt: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Class: a LinAlgError traceback (K_r M⁻¹ K_r overflowing to inf, or underflowing to a singular 0)."""
    path = robot_variant(tmp_path, "period.yaml", {"  dt: 0.001": f"  dt: {dt}"})
    out = tmp_path / "tuned.yaml"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning line either
        status, _, err = run_cli(["tune", str(path), "-o", str(out)], capsys)
    assert status == 2 and one_line(err)
    assert f"period.yaml: controller.dt: {float(dt):g} s is a controller period" in err
    assert not out.exists()


def test_tune_with_an_overflowing_initial_estimate_fails_with_one_line(tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]):
    """Class: a LinAlgError traceback (`tune`), and `check` passing with sampled_data "not evaluated".
    φ̂(0) with ZZ1R = 1e308 makes the linear map at φ̂(0) overflow (its K_v = −M̂A − K_r). Oracle: the
    committed generated planar4 C step at that estimate, against the Pinocchio plant, from its q0 with
    q̇ = 1 mrad/s: the state is not finite within a few periods."""
    planar4 = PLANAR3.parent / "planar4.yaml"
    path = robot_variant(tmp_path, "planar4.yaml", {"phi0: {ZZ1R: 0,": "phi0: {ZZ1R: 1e308,"}, source=planar4)
    out = tmp_path / "tuned.yaml"
    status, _, err = run_cli(["tune", str(path), "-o", str(out)], capsys)
    assert status == 1 and one_line(err) and "spectral radius inf > 1" in err and "(φ̂(0))" in err
    assert not out.exists()
    status, stdout, _ = run_cli(["check", str(path), "--samples", "100"], capsys)
    assert status == 1 and "FAIL  sampled_data" in stdout
    robot = symgen.load_robot(planar4)
    names = [p["name"] for p in json.loads((planar4.parent.parent / "generated" / "planar4" / "planar4.json")
                                            .read_text())["parameters"]]
    phi = np.array([1e308 if name == "ZZ1R" else 0.0 for name in names])
    q0 = np.array([np.pi / 10, 2 * np.pi / 5, np.pi / 10, np.pi / 4])
    with np.errstate(all="ignore"):
        run = closed_loop(robot, 5, q0, {}, qd0=np.full(4, 1e-3), phi=phi)
    assert not run.finite


def test_tune_on_an_arm_without_a_well_conditioned_pose_is_one_line(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]):
    """Class: a ValueError traceback. The subtask repeats ee_x, so J̄ has two equal rows everywhere."""
    ee_x = "l1*cos(q1) + l2*cos(q1 + q2) + l3*cos(q1 + q2 + q3)"
    tracer = 'expr: "l1/2 + l2*cos(q2) + l3*cos(q2 + q3)"'
    path = robot_variant(tmp_path, "degenerate.yaml", {tracer: f'expr: "{ee_x}"'})
    robot = symgen.load_robot(path)
    jbar = Derivation(robot).function("Jbar")
    q = np.random.default_rng(0).uniform(-3, 3, size=3)
    assert np.allclose(jbar(q, np.zeros(3))[0], jbar(q, np.zeros(3))[2], atol=1e-12)  # ee_x twice
    out = tmp_path / "tuned.yaml"
    status, _, err = run_cli(["tune", str(path), "-o", str(out)], capsys)
    assert status == 1 and one_line(err) and "well-conditioned J̄" in err and "degenerate.yaml" in err
    assert not out.exists()


def test_tune_writes_the_section_before_a_document_end_marker(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Class: a valid file that `tune -o` cannot write. planar3 without `controller:` ending in YAML's
    document end marker `...`: the section was appended after it, the text did not load, and the error
    (exit 2) named the temporary file. Oracle: the written file loads, carries the proposed gains, and
    holds every line of the input in order."""
    text = PLANAR3.read_text()
    start, end = text.index("\ncontroller:\n") + 1, text.index("\n# Experiment of the paper") + 1
    source = tmp_path / "ended.yaml"
    source.write_text(text[:start] + text[end:] + "...\n# after the end\n")
    out = tmp_path / "tuned.yaml"
    status, _, err = run_cli(["tune", str(source), "-o", str(out)], capsys)
    assert status == 0, err
    written = out.read_text().splitlines()
    assert written[-2:] == ["...", "# after the end"]
    lines = iter(written)
    assert all(line in lines for line in source.read_text().splitlines())  # a subsequence: nothing dropped
    proposal = propose(Derivation(symgen.load_robot(source)))
    controller = symgen.load_robot(out).controller
    assert controller.alpha == (proposal.alpha,) * 3 and controller.Kr == proposal.Kr
    assert controller.Gamma == proposal.Gamma


def test_tune_refusal_of_a_flow_style_section_names_the_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Class: a bad-input line that does not name the file (`controller: {...}` on one line)."""
    text = PLANAR3.read_text()
    start, end = text.index("\ncontroller:\n") + 1, text.index("\n# Experiment of the paper") + 1
    source = tmp_path / "flow.yaml"
    source.write_text(text[:start] + "controller: {dt: 0.001}\n" + text[end:])
    out = tmp_path / "tuned.yaml"
    status, _, err = run_cli(["tune", str(source), "-o", str(out)], capsys)
    assert status == 2 and one_line(err) and err.startswith(f"error: {source}: controller: is written in flow style")
    assert not out.exists()


def test_tune_output_names_the_os_refuses_or_empty(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   monkeypatch: pytest.MonkeyPatch):
    """Class: an -o that is a traceback (OSError: File name too long) or silently ignored (-o "": exit 0,
    nothing written). Oracle: the exit status, one line, the folder's listing before and after."""
    monkeypatch.chdir(tmp_path)
    source = tmp_path / "planar3.yaml"
    source.write_text(PLANAR3.read_text())
    status, _, err = run_cli(["tune", str(source), "-o", "a" * 300 + ".yaml"], capsys)
    assert status == 3 and one_line(err) and "File name too long" in err
    status, stdout, err = run_cli(["tune", str(source), "-o", ""], capsys)
    assert status == 2 and one_line(err) and "is a folder" in err and "wrote" not in stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["planar3.yaml"]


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


def test_simulate_overflowing_run_prints_one_line_and_its_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Class: NumPy's RuntimeWarning lines (overflow in the Lyapunov function and the statistics) on
    stderr beside the verdict's one line, and matplotlib's OverflowError traceback on the plots of a
    1e308 reference (and a 1e308 torque limit line), with nothing written; default criteria."""
    path = robot_variant(tmp_path, "huge.yaml", {"  duration: 60": "  duration: 0.05",
                                                  "  subtasks: [0]\n": "  subtasks: [1e308]\n"})
    out = tmp_path / "sim"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning is an exception, hence a failure, here
        status, _, err = run_cli(["simulate", str(path), "--out", str(out), "--torque-limit", "1e308"], capsys)
    assert status == 1 and one_line(err) and "Warning" not in err
    listed = json.loads((out / "symgen-simulation.json").read_text())["files"]
    pngs = [name for name in listed if name.endswith(".png")]
    assert {"subtasks.png", "torques.png", "lyapunov.png"} <= set(pngs)
    assert all((out / name).read_bytes().startswith(b"\x89PNG\r\n\x1a\n") for name in pngs)


def test_simulate_empty_out_is_the_current_folder_not_the_default(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                                  monkeypatch: pytest.MonkeyPatch):
    """Class: an option silently ignored: `--out ""` (an unset variable) wrote into simulation/<name>/.
    It is the current folder, refused here because it holds a file symgen did not write."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("mine")
    status, stdout, err = run_cli(["simulate", str(PLANAR3), "--duration", "0.01", "--out", "", "--no-plots"], capsys)
    assert status == 2 and one_line(err) and err.startswith("error: --out: .:") and stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


@pytest.mark.parametrize("verb", ["generate", "import"])
def test_generate_and_import_empty_output_is_not_ignored(verb: str, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str],
                                                         monkeypatch: pytest.MonkeyPatch):
    """The same class in `generate -o ""` (it wrote into generated/<name>/) and `import -o ""` (it printed
    the robot file on stdout): "" is the current folder, refused here (a foreign folder; not a file)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("mine")
    source = [str(PLANAR3)] if verb == "generate" else [str(REPO_ROOT / "tests" / "urdf" / "roll_arm.urdf"), "--base",
                                                           "base"]
    status, stdout, err = run_cli([verb, *source, "-o", ""], capsys)
    assert status == 2 and one_line(err) and stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_duration_shorter_than_the_generated_codes_period_is_one_line(tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]):
    """Class: a ValueError traceback. `--generated DIR` made at dt = 0.1 s runs at its own period; a
    duration of 0.05 s (at least the robot file's 1 ms) is less than one of those periods."""
    slow = robot_variant(tmp_path, "slow.yaml", {"  dt: 0.001": "  dt: 0.1"})
    folder = tmp_path / "gen"
    assert main(["generate", str(slow), "-o", str(folder), "-q", "--lang", "c"]) == 0
    capsys.readouterr()
    out = tmp_path / "sim"
    status, _, err = run_cli(["simulate", str(PLANAR3), "--generated", str(folder), "--duration", "0.05",
                              "--out", str(out), "--no-plots"], capsys)
    assert status == 2 and one_line(err)
    assert err.startswith("error: --duration: expected at least one controller period (dt = 0.1 s), got 0.05 s")
    short = robot_variant(tmp_path, "planar3.yaml", {"  duration: 60": "  duration: 0.05"})
    status, _, err = run_cli(["simulate", str(short), "--generated", str(folder), "--out", str(out), "--no-plots"],
                             capsys)
    assert status == 2 and one_line(err) and f"{short}: simulation.duration: expected at least one" in err
    assert not out.exists()


def test_plots_of_a_run_without_adapted_parameters_warn_nothing(tmp_path: Path):
    """Class: a warning line on stderr beside the verdict (matplotlib's "No artists with labels found to
    put in legend" for parameters.png when no parameter is adapted, e.g. `adapt: false`)."""
    pytest.importorskip("matplotlib")
    from symgen.simulation import simulate, summarize
    from symgen.simulation.plots import write_outputs

    robot = symgen.load_robot(PLANAR3)
    p = len(json.loads((PLANAR3.parent.parent / "generated" / "planar3" / "planar3.json").read_text())["parameters"])
    result = simulate(robot, duration=0.01, gains={"Gamma": np.zeros(p)})
    summary, series = summarize(result)
    assert summary["adapted"] == []
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        written = write_outputs(result, summary, series, tmp_path / "sim")
    assert (tmp_path / "sim" / "parameters.png") in written
