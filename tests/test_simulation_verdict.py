"""Issue 23, items 3 and 4: an honest `symgen simulate` verdict, and starting a simulation made easy.

The judge is the independent plant (Pinocchio, :mod:`symgen.plant`): x̄ and the task error come
from its tool frame, V of Eq. (25) from its mass matrix and the nominal parameters, never from
the controller's model.  Every assertion on a verdict is also checked against the summary's own
numbers (and the time series), so the verdict cannot say "converged" over a run whose numbers
say otherwise.  The arm is the paper's planar3 with the gains that hold at 1 kHz
(docs/simulation.md, item 4: K_r = 0.9·diag(1.2, 1.1, 1) and a smooth tracer reference), 2 s, made
from planar3_paper.yaml (the paper's printed gains, which planar3.yaml no longer carries).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import symgen
from symgen.cli import main
from symgen.description.sections import PassCriteria
from symgen.errors import RobotFileError
from symgen.simulation import VERDICTS, simulate, simulation_spec, summarize, task_values
from symgen.simulation.spec import row_kinds, row_labels

pytest.importorskip("pinocchio")
REPO_ROOT = Path(__file__).resolve().parents[1]
PAPER = REPO_ROOT / "robots" / "planar3_paper.yaml"  # the paper's Sec. 6 gains and experiment
PLANAR4 = REPO_ROOT / "robots" / "planar4.yaml"
SMOOTH_TRACER = '  subtasks: ["(l1/2 + l3*cos(5*pi/6))*(1 + 0.5*t)*exp(-0.5*t)"]\n'


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err


def tuned_text(**replace: str) -> str:
    """planar3_paper.yaml renamed planar3, with the gains of docs/simulation.md item 4, 2 s, settle 1 s;
    then ``replace``."""
    text = PAPER.read_text().replace("name: planar3_paper\n", "name: planar3\n")
    text = text.replace("  subtasks: [0]\n", SMOOTH_TRACER)
    for old, new in {"  Kr: [54, 49.5, 45]": "  Kr: [1.08, 0.99, 0.9]", "  duration: 60": "  duration: 2",
                     "  settle_time: 10": "  settle_time: 1", **replace}.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


@pytest.fixture(scope="module")
def tuned(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("tuned") / "planar3.yaml"
    path.write_text(tuned_text())
    return path


@pytest.fixture(scope="module")
def good_run(tuned: Path) -> tuple:
    result = simulate(symgen.load_robot(tuned))
    summary, series = summarize(result)
    return result, summary, series


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    status = main(args)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def assert_numbers_agree(summary: dict, series: dict) -> None:
    """The verdict against the summary's numbers and the written series (defaults of simulation.pass;
    position tasks only: the error is x̄_d − x̄ unwrapped)."""
    c = PassCriteria()
    m = len(summary["task_error"]["names"])
    verdict, ly = summary["verdict"], summary["lyapunov"]
    error = series["xbar_d"] - series["xbar"]
    assert summary["final_task_error"] == pytest.approx(float(np.linalg.norm(error[-1, :m])), rel=1e-12)
    assert ly["V_max"] == pytest.approx(float(series["V"].max()), rel=1e-12)
    assert summary["final_task_error"] == pytest.approx(float(np.linalg.norm(summary["task_error"]["final"])))
    grew = ly["V_max"] > (1 + c.V_growth) * ly["V0"] * (1 + 1e-9)
    fraction = summary["torque"]["time_any_saturated"] / (summary["steps"] * summary["dt"])
    if verdict == "converged":
        assert summary["diverged_at"] is None and summary["failed"] == []
        assert not grew and ly["V_max_after_settle"] <= (1 + c.V_growth) * ly["V_at_settle"] * (1 + 1e-9)
        assert fraction <= c.saturated_fraction
        assert max(abs(v) for v in summary["task_error"]["final"]) <= 1e-3
        assert set(summary["status_counts"]) == {"0"}
        assert np.isfinite(series["q"]).all() and np.abs(series["qd"]).max() <= c.max_joint_speed
    elif verdict == "diverged":
        # the loop stops at the last sample kept (a joint too fast) or one period after it (not finite)
        end, dt = summary["duration"], summary["dt"]
        assert summary["diverged_at"] is not None and 0 <= summary["diverged_at"] <= end + dt * (1 + 1e-9)
        stopped = end - 1e-12 <= summary["diverged_at"]
        assert stopped or ly["V_max"] > c.V_bound * ly["V0"]
    elif verdict == "unstable":
        assert summary["diverged_at"] is None and grew or ly["V_max_after_settle"] > ly["V_at_settle"]
    elif verdict == "saturated":
        assert fraction > c.saturated_fraction
    elif verdict == "not_converged":
        assert max(abs(v) for v in summary["task_error"]["final"]) > 1e-3
    assert summary["failed"][:1] == ([] if verdict == "converged" else [verdict])
    assert summary["failed"] == [v for v in VERDICTS if v in summary["failed"]]  # the documented order


# -- the verdicts, end to end (CLI: exit status, one line, the summary) ----------------------------
def test_good_run_converges_exit_0(tuned: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    out = tmp_path / "sim"
    status, stdout, err = run_cli(["simulate", str(tuned), "--out", str(out), "--no-plots"], capsys)
    assert status == 0, err
    assert err == ""
    summary = json.loads((out / "summary.json").read_text())
    series = dict(np.load(out / "timeseries.npz"))
    assert summary["verdict"] == "converged" and "verdict: converged" in stdout
    assert all(check["passed"] for check in summary["criteria"].values())
    assert summary["final_task_error"] < 1e-3
    # the plant's own end-effector point (Pinocchio) at the last sample against x_d
    from symgen.plant import Plant

    robot = symgen.load_robot(tuned)
    point, _ = Plant(robot).tool_frame(series["q"][-1])
    assert np.hypot(*(series["xbar_d"][-1, :2] - point[:2])) == pytest.approx(summary["final_task_error"], abs=1e-12)
    assert_numbers_agree(summary, series)


def test_huge_Kr_at_1kHz_diverges_exit_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """K_r = 1e4 at 1 kHz: K_r·dt/λ_min(M) ≈ 7700 ≫ 2 (docs/simulation.md), the sampled loop blows up."""
    path = tmp_path / "planar3.yaml"
    path.write_text(tuned_text(**{"  Kr: [1.08, 0.99, 0.9]": "  Kr: 1.0e4"}))
    out = tmp_path / "sim"
    status, _, err = run_cli(["simulate", str(path), "--out", str(out), "--no-plots"], capsys)
    assert status == 1
    assert one_line(err) and err.startswith("error: the closed loop diverged at t = ")
    assert "verdict diverged" in err and str(out) in err
    summary = json.loads((out / "summary.json").read_text())
    series = dict(np.load(out / "timeseries.npz"))
    assert summary["verdict"] in ("diverged", "unstable")
    assert summary["diverged_at"] is not None and summary["diverged_at"] < 0.1
    # the samples kept are finite, and the plant's energy-like V grew by orders of magnitude before it
    assert all(np.isfinite(series[k]).all() for k in series if series[k].dtype.kind == "f")
    assert series["V"].max() > 10 * series["V"][0]
    assert_numbers_agree(summary, series)


def test_paper_gains_on_planar3_exit_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """The shipped planar3_paper (the paper's Sec. 6 gains, unstable at 1 kHz without a drive train)."""
    out = tmp_path / "sim"
    status, _, err = run_cli(["simulate", str(PAPER), "--duration", "0.05", "--out", str(out), "--no-plots"],
                             capsys)
    assert status == 1 and one_line(err)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"] == "diverged" and summary["diverged_at"] < 0.05
    assert summary["criteria"]["diverged"]["value"]["max_abs_qd"] > 1e3 or summary["diverged_reason"].startswith(
        "the plant state")


def test_saturated_verdict(tuned: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """A 1 mN·m limit clips τ during a quarter of the run: V stays within 1 % and the task converges,
    so "saturated" is the first (and only) failure."""
    out = tmp_path / "sim"
    status, _, err = run_cli(["simulate", str(tuned), "--out", str(out), "--no-plots", "--torque-limit", "0.001"],
                             capsys)
    assert status == 1 and one_line(err)
    assert err.startswith("error: verdict saturated: ") and "saturated_fraction" in err and "summary.json" in err
    summary = json.loads((out / "summary.json").read_text())
    series = dict(np.load(out / "timeseries.npz"))
    assert summary["verdict"] == "saturated" and summary["failed"] == ["saturated"]
    clipped = (series["saturated"] != 0).mean()
    assert clipped > 0.1 and clipped == pytest.approx(summary["criteria"]["saturated"]["value"])
    assert np.abs(series["tau"]).max() <= 0.001 + 1e-15
    assert_numbers_agree(summary, series)


def test_joint_limits_verdict(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """q3 starts at π/3 inside [0.9, 1.15] and the (converging) motion takes it beyond 1.15."""
    path = tmp_path / "planar3.yaml"
    joint3 = "  - {type: revolute, a: l3, alpha: 0, d: 0, theta: 0}"
    path.write_text(tuned_text(**{joint3: joint3[:-1] + ", limits: [0.9, 1.15]}"}))
    out = tmp_path / "sim"
    status, _, err = run_cli(["simulate", str(path), "--out", str(out), "--no-plots"], capsys)
    assert status == 1 and one_line(err)
    assert err.startswith("error: verdict joint_limits: q3 = ")
    summary = json.loads((out / "summary.json").read_text())
    q3 = np.load(out / "timeseries.npz")["q"][:, 2]
    assert summary["verdict"] == "joint_limits" and summary["failed"] == ["joint_limits"]
    first = int(np.flatnonzero(q3 > 1.15)[0])
    assert summary["criteria"]["joint_limits"]["at"] == pytest.approx(first * summary["dt"])
    assert summary["criteria"]["joint_limits"]["value"] == pytest.approx(q3.max() - 1.15)


def test_not_converged_verdict_and_units(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """planar4 after 0.3 s is still centimetres away; the elbow subtask (q2 − π/2) is an angle: mrad."""
    out = tmp_path / "sim"
    status, stdout, err = run_cli(["simulate", str(PLANAR4), "--duration", "0.3", "--out", str(out), "--no-plots"],
                                  capsys)
    assert status == 1 and one_line(err)
    assert err.startswith("error: verdict not_converged: final task error |e(ee_x)| = ") and "t = 0.3 s" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"] == "not_converged" and summary["failed"] == ["not_converged"]
    assert summary["task_error"]["names"] == ["ee_x", "ee_y"] and summary["task_error"]["units"] == ["m", "m"]
    assert summary["subtask_error"]["names"] == ["tracer", "elbow"]
    assert summary["subtask_error"]["units"] == ["m", "rad"]
    assert "elbow [mrad]" in stdout and "ee_x [mm]" in stdout
    series = np.load(out / "timeseries.npz")
    e = series["xbar_d"][-1, :2] - series["xbar"][-1, :2]
    assert summary["final_task_error"] == pytest.approx(np.linalg.norm(e)) and np.abs(e).max() > 1e-3


# -- the order and the overrides, on one run (the criteria are re-read from the spec) ------------------
def rejudge(result: object, **criteria: object) -> dict:
    spec = dataclasses.replace(result.spec, criteria=dataclasses.replace(PassCriteria(), **criteria))
    summary, _ = summarize(dataclasses.replace(result, spec=spec))
    return summary


def test_step_error_is_last_in_the_order(good_run: tuple):
    result, summary, _ = good_run
    assert summary["verdict"] == "converged"
    status = result.status.copy()
    status[123] = 1  # SINGULAR, as the generated step reports it
    bad = dataclasses.replace(result, status=status)
    judged, _ = summarize(bad)
    assert judged["verdict"] == "step_error" and judged["criteria"]["step_error"]["at"] == pytest.approx(0.123)
    assert "SINGULAR at t = 0.123 s" in judged["verdict_detail"]
    # with a tight final-error tolerance, not_converged comes first, step_error is still listed
    spec = dataclasses.replace(bad.spec, criteria=PassCriteria(final_task_error=(1e-12, 1e-12)))
    judged, _ = summarize(dataclasses.replace(bad, spec=spec))
    assert judged["verdict"] == "not_converged" and judged["failed"] == ["not_converged", "step_error"]
    judged, _ = summarize(dataclasses.replace(bad, spec=dataclasses.replace(bad.spec, criteria=PassCriteria(
        steps_ok=False))))
    assert judged["verdict"] == "converged"


def test_a_singular_jbar_mid_run_is_named(good_run: tuple):
    """V needs q̇_r = J̄⁻¹(...) (Eq. 16): at a sample where J̄ is exactly singular (planar3 stretched out,
    q = 0: the ee_x row of J̄ is zero, and NumPy's solve refuses it) V is not defined; the run is diverged
    with the singularity named, not with "a reference far beyond the arm, or an overflow"."""
    result, summary, _ = good_run
    assert summary["verdict"] == "converged"
    q = result.q.copy()
    q[200] = 0.0
    judged, _ = summarize(dataclasses.replace(result, q=q))
    assert judged["verdict"] == "diverged" and judged["criteria"]["diverged"]["at"] == pytest.approx(result.t[200])
    assert judged["verdict_detail"].startswith(f"J̄ is singular at t = {result.t[200]:.4g} s")


def test_pass_overrides_change_the_verdict(good_run: tuple):
    result, summary, series = good_run
    final = np.abs(series["error"][-1, :2])
    assert rejudge(result, final_task_error={"position": 0.5 * final.max(), "angle": 1})["verdict"] == "not_converged"
    per_row = rejudge(result, final_task_error=(0.5 * final[0], None))
    assert per_row["verdict"] == "not_converged" and "e(ee_x)" in per_row["verdict_detail"]
    assert rejudge(result, final_task_error=(None, None))["verdict"] == "converged"
    assert rejudge(result, final_task_error=None)["verdict"] == "converged"
    # V of the good run decreases: any growth tolerance passes, a V bound below its V(0) ratio of 1 diverges
    V = series["V"]
    assert V.max() == V[0] and rejudge(result, V_growth=0.0)["verdict"] == "converged"
    tight = rejudge(result, V_bound=0.5)
    assert tight["verdict"] == "diverged" and tight["diverged_at"] == pytest.approx(
        result.t[int(np.flatnonzero(V > 0.5 * V[0])[0])])
    assert rejudge(result, max_task_error=0.5 * np.abs(series["error"][:, :2]).max())["verdict"] == "diverged"


def test_unstable_verdict_from_V_growth(good_run: tuple):
    """V after the settle time grows: judged on the plant's V with the run's φ̂ perturbed upwards."""
    result, _, _ = good_run
    phi = result.phi.copy()
    late = result.t >= 1.5
    phi[late] = phi[late] + np.linspace(0, 1, late.sum())[:, None] * 0.05  # φ̃ grows, so V (Eq. 25) grows
    summary, series = summarize(dataclasses.replace(result, phi=phi))
    V = series["V"]
    assert summary["verdict"] == "unstable", summary["verdict_detail"]
    assert summary["lyapunov"]["V_max_after_settle"] > 1.01 * summary["lyapunov"]["V_at_settle"]
    assert V[-1] > 1.01 * V[result.t >= 1.0][0]
    assert rejudge(dataclasses.replace(result, phi=phi), V_growth=None)["verdict"] == "converged"


def test_pass_section_from_the_file(tuned: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """`simulation.pass` in the robot file: a saturation allowance that lets the 1 mN·m run pass."""
    path = tmp_path / "planar3.yaml"
    path.write_text(tuned.read_text() + "  pass:\n    saturated_fraction: 0.5\n    final_task_error: "
                                        "{position: 1.0e-4}\n")
    robot = symgen.load_robot(path)
    assert robot.simulation.criteria.saturated_fraction == 0.5
    assert robot.simulation.criteria.final_task_error == {"position": 1e-4, "angle": 1e-3}
    out = tmp_path / "sim"
    status, stdout, err = run_cli(["simulate", str(path), "--out", str(out), "--no-plots", "--torque-limit", "0.001"],
                                  capsys)
    assert status == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"] == "converged" and summary["pass"]["saturated_fraction"] == 0.5
    assert 0.1 < summary["criteria"]["saturated"]["value"] <= 0.5


BASE_SIM = PLANAR4.read_text().split("\nsimulation:")[0] + "\nsimulation:\n  q0: [0, 1, 0, 1]\n  task: [0.5, 0.5]\n"


@pytest.mark.parametrize(("section", "key", "message"), [
    ("  pass: 3\n", "simulation.pass", "expected a mapping"),
    ("  pass: {final_error: 1}\n", "simulation.pass.final_error", "unknown key"),
    ("  pass: {V_growth: -1}\n", "simulation.pass.V_growth", "at least 0"),
    ("  pass: {saturated_fraction: 2}\n", "simulation.pass.saturated_fraction", "between 0 and 1"),
    ("  pass: {max_joint_speed: 0}\n", "simulation.pass.max_joint_speed", "positive"),
    ("  pass: {V_bound: abc}\n", "simulation.pass.V_bound", "unknown name 'abc'"),
    ("  pass: {joint_limits: 1}\n", "simulation.pass.joint_limits", "expected true or false"),
    ("  pass: {steps_ok: null}\n", "simulation.pass.steps_ok", "expected true or false"),
    ("  pass: {final_task_error: 0.001}\n", "simulation.pass.final_task_error", "position: m, angle: rad"),
    ("  pass: {final_task_error: [0.001]}\n", "simulation.pass.final_task_error", "expected 2 entries"),
    ("  pass: {final_task_error: [0.001, 0]}\n", "simulation.pass.final_task_error[1]", "positive tolerance"),
    ("  pass: {final_task_error: {metres: 1}}\n", "simulation.pass.final_task_error.metres", "unknown key"),
    ("  pass: {final_task_error: {angle: .inf}}\n", "simulation.pass.final_task_error.angle", "expected a finite"),
])
def test_bad_pass_section(tmp_path: Path, section: str, key: str, message: str, capsys: pytest.CaptureFixture[str]):
    path = tmp_path / "robot.yaml"
    path.write_text(BASE_SIM + section)
    with pytest.raises(RobotFileError) as info:
        symgen.load_robot(path)
    assert info.value.key == key and message in info.value.message
    status, out, err = run_cli(["simulate", str(path), "--out", str(tmp_path / "sim")], capsys)
    assert status == 2 and out == "" and one_line(err) and err.startswith(f"error: {path}: {key}: ")
    assert not (tmp_path / "sim").exists()


def test_good_pass_section_forms(tmp_path: Path):
    path = tmp_path / "robot.yaml"
    path.write_text(BASE_SIM + "  pass: {V_growth: null, saturated_fraction: 0, joint_limits: false, "
                               "final_task_error: [0.002, null], max_joint_speed: 50, steps_ok: false}\n")
    c = symgen.load_robot(path).simulation.criteria
    assert (c.V_growth, c.saturated_fraction, c.joint_limits, c.final_task_error, c.max_joint_speed, c.steps_ok) == (
        None, 0.0, False, (0.002, None), 50.0, False)
    assert c.V_bound == PassCriteria().V_bound


# -- a desired trajectory that is not finite at a sample time: exit 2 before the run -------------------
@pytest.mark.parametrize(("task", "key", "what"), [
    ('["log(t)", 0.5]', "simulation.task[0]", "is not finite at t = 0 s"),
    ('[0.5, "1/(t - 0.01)"]', "simulation.task[1]", "is not finite at t = 0.01 s"),
    ('["sqrt(t)", 0.5]', "simulation.task[0]", "its first time derivative is not finite at t = 0 s"),
    ('["sqrt(t - 1)", 0.5]', "simulation.task[0]", "is not finite at t = 0 s"),  # NaN before t = 1
    ('["0.5 + 0.01*sin(1e300*t)", 0.5]', "simulation.task[0]",  # d²/dt² overflows a float: no traceback
     "its second time derivative is not finite at t = 0 s"),
])
def test_non_finite_trajectory_refused(tmp_path: Path, task: str, key: str, what: str,
                                       capsys: pytest.CaptureFixture[str]):
    path = tmp_path / "robot.yaml"
    path.write_text(BASE_SIM.replace("  task: [0.5, 0.5]\n", f"  task: {task}\n  duration: 0.05\n"))
    out = tmp_path / "sim"
    status, stdout, err = run_cli(["simulate", str(path), "--out", str(out)], capsys)
    assert status == 2 and one_line(err)
    assert err.startswith(f"error: {path}: {key}: {what}")
    assert "generating" not in stdout and not out.exists()  # refused before anything was generated or run


def test_subtask_trajectory_not_finite_named(tmp_path: Path):
    path = tmp_path / "robot.yaml"
    path.write_text(BASE_SIM + '  subtasks: [0, "1/(t - 0.002)"]\n  duration: 0.01\n')
    with pytest.raises(RobotFileError) as info:
        simulate(symgen.load_robot(path))
    assert info.value.key == "simulation.subtasks[1]" and "t = 0.002 s" in info.value.message


# -- starting made easy: defaults for q0 and the task --------------------------------------------------
def test_no_task_holds_xbar_at_q0(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """No `simulation.task`: x̄_d(t) = x̄(q0), the task and the subtask, as the plant computes them."""
    text = tuned_text()
    start, end = text.index("  task:\n"), text.index("  settle_time:")
    path = tmp_path / "planar3.yaml"
    path.write_text(text[:start] + text[end:])  # neither task nor subtasks
    robot = symgen.load_robot(path)
    assert robot.simulation.task is None and simulation_spec(robot).held
    out = tmp_path / "sim"
    status, _, err = run_cli(["simulate", str(path), "--out", str(out), "--no-plots", "--duration", "0.5"], capsys)
    summary = json.loads((out / "summary.json").read_text())
    series = np.load(out / "timeseries.npz")
    from symgen.plant import Plant

    point, _ = Plant(robot).tool_frame(np.array([0, math.pi / 2, math.pi / 3]))
    assert np.allclose(series["xbar_d"][:, :2], point[:2], rtol=0, atol=1e-15)  # held, x(q0)
    tracer = robot.constants["l1"] / 2 + robot.constants["l2"] * 0 + robot.constants["l3"] * math.cos(5 * math.pi / 6)
    assert np.allclose(series["xbar_d"][:, 2], float(tracer), rtol=0, atol=1e-15)  # y(q0) held too
    assert summary["reference"].startswith("x̄(q0) held")
    assert status == 0 and summary["verdict"] == "converged", err
    assert summary["final_task_error"] < 1e-9  # from rest, on the reference: nothing moves


def test_no_simulation_section_all_joints_limited(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Every joint has limits and there is no `simulation:`: q0 is the middle of the limits, x̄(q0) held."""
    text = tuned_text()
    text = text[:text.index("\nsimulation:")] + "\n"
    for i in (1, 2, 3):
        row = f"  - {{type: revolute, a: l{i}, alpha: 0, d: 0, theta: 0}}"
        text = text.replace(row, row[:-1] + f", limits: [0.2, {0.4 + i}]}}")
    path = tmp_path / "planar3.yaml"
    path.write_text(text)
    robot = symgen.load_robot(path)
    spec = simulation_spec(robot)
    assert spec.q0_default and np.allclose(spec.q0, [0.8, 1.3, 1.8]) and spec.held
    out = tmp_path / "sim"
    status, _, err = run_cli(["simulate", str(path), "--out", str(out), "--no-plots", "--duration", "0.2"], capsys)
    assert status == 0, err
    series = np.load(out / "timeseries.npz")
    from symgen.plant import Plant

    assert np.allclose(series["q"][0], [0.8, 1.3, 1.8])
    assert np.allclose(series["xbar_d"][0], task_values(robot, Plant(robot), spec.q0[None])[0], atol=1e-15)


def test_missing_q0_message_names_the_joints_without_limits(tmp_path: Path):
    text = PAPER.read_text()
    text = text.replace('  q0: [0, "pi/2", "pi/3"]\n', "")
    row = "  - {type: revolute, a: l2, alpha: 0, d: 0, theta: 0}"
    text = text.replace(row, row[:-1] + ", limits: [-2, 2]}")
    path = tmp_path / "planar3.yaml"
    path.write_text(text)
    with pytest.raises(RobotFileError) as info:
        simulation_spec(symgen.load_robot(path))
    assert info.value.key == "simulation.q0"
    assert info.value.message.endswith("but joints 1, 3 have no limits)")


def test_row_kinds_and_labels():
    pose = symgen.load_robot(REPO_ROOT / "robots" / "panda_pose.yaml")
    assert row_kinds(pose) == ["position"] * 3 + ["angle"] * 4  # roll, pitch, yaw; the arm angle q3
    assert row_labels(pose) == ["ee_x", "ee_y", "ee_z", "ee_roll", "ee_pitch", "ee_yaw", "arm_angle"]
    scara = symgen.load_robot(REPO_ROOT / "robots" / "scara.yaml")
    assert row_kinds(scara)[-1] == "angle"  # the tool yaw q1 + q2 - q4


# -- --generated DIR: the output of `symgen generate -o DIR`, as it is ------------------------------
def test_simulate_generated_folder(tuned: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    generated = tmp_path / "gen"
    assert main(["generate", str(tuned), "-o", str(generated)]) == 0
    capsys.readouterr()
    out = tmp_path / "sim"
    status, stdout, err = run_cli(["simulate", str(tuned), "--generated", str(generated), "--out", str(out),
                                   "--no-plots", "--duration", "0.5"], capsys)
    assert status == 0, err
    assert "generating" not in stdout and "note:" not in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["generated_from"] == str(generated) and summary["verdict"] == "converged"
    # the Python controller from the same folder gives the same run
    status, _, err = run_cli(["simulate", str(tuned), "--generated", str(generated), "--controller", "python",
                              "--out", str(tmp_path / "py"), "--no-plots", "--duration", "0.5"], capsys)
    assert status == 0, err
    c, py = np.load(out / "timeseries.npz"), np.load(tmp_path / "py" / "timeseries.npz")
    assert np.abs(c["q"] - py["q"]).max() < 1e-9
    # only the simulation: section edited: the same controller (controller_sha256), no note, no regeneration
    edited = tmp_path / "planar3.yaml"
    edited.write_text(tuned.read_text().replace("  duration: 2", "  duration: 0.3"))
    status, stdout, err = run_cli(["simulate", str(edited), "--generated", str(generated), "--out",
                                   str(tmp_path / "edited"), "--no-plots"], capsys)
    assert "note:" not in stdout and "generating" not in stdout
    assert json.loads((tmp_path / "edited" / "summary.json").read_text())["duration"] == pytest.approx(0.3)


@pytest.mark.parametrize(("make", "message"), [
    (lambda d: d / "absent", "no such folder"),
    (lambda d: (d / "empty").mkdir() or d / "empty", "no planar3.json"),
    (lambda d: REPO_ROOT / "generated" / "planar4", "no planar3.json"),
])
def test_simulate_generated_bad_folder(tuned: Path, tmp_path: Path, make: object, message: str,
                                       capsys: pytest.CaptureFixture[str]):
    folder = make(tmp_path)
    status, stdout, err = run_cli(["simulate", str(tuned), "--generated", str(folder), "--out",
                                   str(tmp_path / "sim")], capsys)
    assert status == 2 and one_line(err) and err.startswith("error: --generated: ") and message in err
    assert not (tmp_path / "sim").exists()


def test_paper_gains_saturated_relay_is_unstable(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """The paper's gains clipped at its 78.2 mN·m (docs/simulation.md, item 3): bounded, but a relay
    chattering at the limit all the time while V (Eq. 25) rises: unstable first, saturated too."""
    out = tmp_path / "sim"
    status, _, err = run_cli(["simulate", str(PAPER), "--duration", "2", "--torque-limit", "0.0782", "--out",
                              str(out), "--no-plots"], capsys)
    assert status == 1 and one_line(err) and err.startswith("error: verdict unstable: V (Eq. 25) rose from ")
    assert "also failed: saturated" in err
    summary = json.loads((out / "summary.json").read_text())
    series = dict(np.load(out / "timeseries.npz"))
    assert summary["verdict"] == "unstable" and summary["failed"][:2] == ["unstable", "saturated"]
    assert np.isfinite(series["q"]).all() and summary["diverged_at"] is None
    assert series["V"].max() > 1.01 * series["V"][0]
    assert (series["saturated"] != 0).mean() > 0.9
    assert_numbers_agree(summary, series)
