"""`symgen simulate`: the generated controller in closed loop with the Pinocchio plant.

Oracles: the paper's Theorem 1 (e → 0, subtasks → 0) and Eq. (29) (V of Eq. 25 does not
increase along an unsaturated run); energy conservation of the unforced, frictionless
plant; finite differences for the symbolic time derivatives of x̄_d(t); the generated M
against the plant's crba; and the C and Python controllers against each other.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import symgen
from symgen.errors import RobotFileError
from symgen.simulation import DesiredTrajectory, generated_folder, simulate, simulation_spec, summarize

pytest.importorskip("pinocchio")
REPO_ROOT = Path(__file__).resolve().parents[1]
PLANAR4 = REPO_ROOT / "robots" / "planar4.yaml"


@pytest.fixture(scope="module")
def planar4() -> symgen.Robot:
    return symgen.load_robot(PLANAR4)


@pytest.fixture(scope="module")
def run8(planar4: symgen.Robot) -> tuple:
    """8 simulated seconds of the paper's Sec. 7 case (unsaturated), generated C controller."""
    result = simulate(planar4, duration=8.0)
    summary, series = summarize(result)
    return result, summary, series


def test_task_and_subtask_errors_converge(run8: tuple):
    """Theorem 1: ||e(t)|| → 0.  From ||e(0)|| ≈ 0.4 (task 0.13 m, subtasks 0.21 m and 0.31 rad)
    the task error must have dropped more than 10x after 8 s (observed 25x), the subtask
    errors more than 30x."""
    result, summary, series = run8
    e = series["error"]
    m = result.robot.m
    start, end = np.abs(e[0]), np.abs(e[-1])
    assert np.linalg.norm(e[0]) > 0.1
    assert np.linalg.norm(e[-1, :m]) < np.linalg.norm(e[0, :m]) / 10
    assert np.linalg.norm(e[-1, m:]) < np.linalg.norm(e[0, m:]) / 30
    assert (end < start).all()
    assert summary["status_counts"] == {"0": len(result.tau)}
    assert summary["torque"]["time_any_saturated"] == 0.0


def test_lyapunov_function_does_not_increase(run8: tuple):
    """Eq. (29): V̇ = −eᵀαe − rᵀK_r r ≤ 0.  With ZOH at 1 kHz and RK4 at 0.1 ms the sampled V
    may rise only by discretisation error; bound: 1e-9·V(0) per sample (observed: 0)."""
    _, summary, series = run8
    V = series["V"]
    assert V[0] > 1.0  # φ̂(0) = 0 for the estimated parameters: the φ̃ term dominates
    assert np.diff(V).max() <= 1e-9 * V[0]
    assert summary["lyapunov"]["max_increase"] <= 1e-9 * V[0]
    assert V[-1] < V[0]


def test_plant_task_values_agree_with_the_controller_kinematics(run8: tuple):
    """x̄ from Pinocchio's end-effector point equals the generated kinematics along the run."""
    _, summary, _ = run8
    assert summary["kinematics_agreement"] < 1e-9


def test_torque_limit_is_respected(planar4: symgen.Robot):
    limit = 0.5
    result = simulate(planar4, duration=1.0, torque_limit=limit)
    summary, _ = summarize(result)
    assert np.abs(result.tau).max() <= limit + 1e-12
    assert summary["torque"]["time_any_saturated"] > 0
    # the saturated bits name exactly the joints at the limit
    at_limit = np.isclose(np.abs(result.tau), limit, rtol=0, atol=1e-12)
    bits = (result.saturated[:, None] >> np.arange(planar4.n)) & 1
    assert ((bits == 1) <= at_limit).all()
    assert np.isfinite(result.q).all()


def test_c_and_python_controllers_give_the_same_trajectory(planar4: symgen.Robot):
    c = simulate(planar4, duration=0.4, controller="c")
    py = simulate(planar4, duration=0.4, controller="python")
    assert np.abs(c.q - py.q).max() < 1e-9
    assert np.abs(c.tau - py.tau).max() < 1e-9 * max(1.0, np.abs(c.tau).max())
    assert np.abs(c.phi - py.phi).max() < 1e-9


def test_unforced_plant_conserves_energy(planar4: symgen.Robot):
    """No gravity, no friction, τ = 0: the kinetic energy ½q̇ᵀMq̇ is constant (RK4 at 0.1 ms)."""
    from symgen.plant import Plant

    plant = Plant(planar4)
    q, qd = np.array([0.3, 1.2, -0.4, 0.8]), np.array([0.5, -1.0, 0.7, 1.5])
    energy0 = 0.5 * qd @ plant.mass_matrix(q) @ qd
    q1, qd1 = plant.advance(q, qd, np.zeros(4), 1e-4, 10000)
    assert abs(0.5 * qd1 @ plant.mass_matrix(q1) @ qd1 - energy0) < 1e-9 * energy0
    assert np.abs(q1 - q).max() > 0.1  # it did move


def test_plant_mass_matrix_matches_the_generated_model(planar4: symgen.Robot):
    """The plant (Pinocchio, from the DH table) and the generated M(q, φ_nominal) agree."""
    import importlib.util

    from symgen.plant import Plant

    folder = generated_folder(planar4)
    spec = importlib.util.spec_from_file_location("planar4_generated_sim", folder / "planar4.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    phi = np.array([p["nominal"] for p in json.loads((folder / "planar4.json").read_text())["parameters"]])
    plant = Plant(planar4)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 4)
        assert np.allclose(module.m(q, phi), plant.mass_matrix(q), rtol=1e-12, atol=1e-12)


def test_desired_trajectory_derivatives_match_finite_differences(planar4: symgen.Robot):
    spec = simulation_spec(planar4)
    trajectory = DesiredTrajectory(spec.task + spec.subtasks)
    t = np.linspace(0.0, 60.0, 7) + 0.3
    h = 1e-3
    x, xd, xdd = trajectory(t)
    xp, xdp, _ = trajectory(t + h)
    xm, xdm, _ = trajectory(t - h)
    assert np.allclose((xp - xm) / (2 * h), xd, atol=1e-8)
    assert np.allclose((xdp - xdm) / (2 * h), xdd, atol=1e-8)
    # Eq. (40) at t = 0: x_d = (0.1, 1.0), y_d = 0
    x0, _, _ = trajectory(np.array([0.0]))
    assert np.allclose(x0[0], [0.1, 1.0, 0.0, 0.0])


def _with_simulation(tmp_path: Path, section: str) -> Path:
    text = PLANAR4.read_text().split("\nsimulation:")[0]
    path = tmp_path / "planar4_bad.yaml"
    path.write_text(text + "\nsimulation:\n" + section)
    return path


@pytest.mark.parametrize(("section", "key", "message"), [
    ("  q0: [0, 1, 0, 1]\n  task: [\"__import__('os')\", 0]\n", "simulation.task[0]", "not allowed"),
    ("  q0: [0, 1, 0, 1]\n  task: [\"cos(s)\", 0]\n", "simulation.task[0]", "unknown name 's'"),
    ("  q0: [0, 1, 0, 1]\n  task: [0, 0]\n  duration: -1\n", "simulation.duration", "positive"),
    ("  q0: [0, 1, 0, 1]\n  task: [0]\n", "simulation.task", "expected 2 entries"),
    ("  q0: [0, 1, 0, 1]\n  task: [0, 0]\n  speed: 2\n", "simulation.speed", "unknown key"),
    ("  task: [0, 0]\n", "simulation.q0", "but joints 1, 2, 3, 4 have no limits"),
])
def test_bad_simulation_section(tmp_path: Path, section: str, key: str, message: str):
    path = _with_simulation(tmp_path, section)
    with pytest.raises(RobotFileError) as info:
        simulation_spec(symgen.load_robot(path))
    assert info.value.key == key and message in info.value.message
    # the command line: exit 2, one line naming file and key path
    result = subprocess.run([sys.executable, "-m", "symgen.cli", "simulate", str(path), "--out", str(tmp_path)],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: {key}: ")


def test_cli_writes_summary_series_and_plots(tmp_path: Path):
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "symgen.cli", "simulate", str(PLANAR4), "--duration", "0.3",
                             "--out", str(out), "--torque-limit", "1.5"],
                            capture_output=True, text=True, check=False, cwd=REPO_ROOT)
    # 0.3 s is far from converged: the files are written, the verdict says so, exit 1 (issue 23, item 3)
    assert result.returncode == 1, result.stderr
    assert result.stderr.count("\n") == 1 and result.stderr.startswith("error: verdict not_converged: ")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["verdict"] == "not_converged" and summary["final_task_error"] > 1e-3
    assert summary["torque"]["limit"] == [1.5] * 4
    assert set(summary["phi_hat_final"]) == {"ZZ1R", "MX2R", "MY2", "ZZ2R", "MX3R", "MY3", "ZZ3R", "MX4R", "MY4",
                                             "ZZ4R"}
    assert summary["adapted"] == ["ZZ1R", "MX2R", "ZZ2R", "MX3R", "ZZ3R", "MX4R", "ZZ4R"]
    series = np.load(out / "timeseries.npz")
    assert series["q"].shape == (301, 4) and series["tau"].shape == (300, 4)
    for name in ("task_errors", "task_path", "torques", "subtasks", "joints", "parameters", "lyapunov"):
        assert (out / f"{name}.png").stat().st_size > 1000
    bad = subprocess.run([sys.executable, "-m", "symgen.cli", "simulate", str(PLANAR4), "--torque-limit", "1,2"],
                         capture_output=True, text=True, check=False)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_diverging_loop_is_reported_not_a_crash(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """planar3_paper (the paper's gains at 1 kHz) is unstable on this model (docs/simulation.md): the
    CLI writes the finite samples, says when it diverged on one line and exits 1."""
    from symgen.cli import main

    robot = Path(__file__).resolve().parents[1] / "robots" / "planar3_paper.yaml"
    out = tmp_path / "sim"
    assert main(["simulate", str(robot), "--duration", "0.05", "--out", str(out), "--no-plots"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: the closed loop diverged at t = ")
    summary = json.loads((out / "summary.json").read_text())
    assert 0 < summary["diverged_at"] < 0.05 and summary["steps"] >= 1
    series = np.load(out / "timeseries.npz")
    assert all(np.isfinite(series[key]).all() for key in series.files if series[key].dtype.kind == "f")
