"""`symgen simulate ROBOT.yaml --plant-file OTHER.yaml`: one file's controller on the other file's plant.

Oracles: Pinocchio's forward dynamics (`pin.aba`) of the plant file, integrated here by a classical RK4
under the τ the run applied (zero-order hold); the exact base parameters of the plant file
(`symgen.parameters`, from its link data, not from the fit through Y); the same chain written in modified
DH rows, whose dynamics must be planar3's to round-off; MuJoCo's plant of the same file.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import oracles
import pinocchio as pin
import pytest
from ccode import REPO_ROOT

from symgen.cli import main
from symgen.description import load_robot
from symgen.parameters import parameterize
from symgen.simulation import simulate

PLANAR3 = REPO_ROOT / "robots" / "planar3.yaml"
DURATION = 0.2


def heavier(tmp_path: Path) -> Path:
    """planar3 with other inertias only (masses of links 2 and 3 and their zz): the same chain."""
    text = PLANAR3.read_text()
    for old, new in (("mass: 0.9424", "mass: 1.25"), ("yy: 0.0092, zz: 0.0092", "yy: 0.0138, zz: 0.0138"),
                     ("mass: 0.186", "mass: 0.24"), ("yy: 0.00095, zz: 0.00095", "yy: 0.0013, zz: 0.0013")):
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "planar3_heavy.yaml"
    path.write_text(text)
    return path


def modified_dh(tmp_path: Path) -> Path:
    """planar3 written in modified (Craig) DH rows: frame i at joint i, so each COM is at +l_i/2 and the
    last link's length is the tool point. The same chain and the same dynamics."""
    text = PLANAR3.read_text().replace("convention: standard", "convention: modified")
    rows = ("  - {type: revolute, a: 0, alpha: 0, d: 0, theta: 0}\n  - {type: revolute, a: l1, alpha: 0, d: 0, "
            "theta: 0}\n  - {type: revolute, a: l2, alpha: 0, d: 0, theta: 0}\n")
    start, end = text.index("joints:\n") + len("joints:\n"), text.index("links:")
    text = text[:start] + rows + "tool: [l3, 0, 0]\n" + text[end:]
    for i in (1, 2, 3):
        text = text.replace(f'com: ["-l{i}/2", 0, 0]', f'com: ["l{i}/2", 0, 0]')
    path = tmp_path / "planar3_modified.yaml"
    path.write_text(text)
    return path


def replay(robot_path: Path, result) -> np.ndarray:  # noqa: ANN001
    """q(t_k) of Pinocchio's plant of ``robot_path`` under the run's τ, by RK4 at the run's substep."""
    model, data = oracles.pinocchio_model(load_robot(robot_path))
    h, substeps = result.dt / result.spec.substeps, result.spec.substeps
    q, qd = result.q[0].copy(), result.qd[0].copy()
    out = [q.copy()]
    for tau in result.tau:
        for _ in range(substeps):  # the state (q, q̇), its derivative (q̇, aba(q, q̇, τ))
            v1, a1 = qd, pin.aba(model, data, q, qd, tau)
            v2 = qd + h / 2 * a1
            a2 = pin.aba(model, data, q + h / 2 * v1, v2, tau)
            v3 = qd + h / 2 * a2
            a3 = pin.aba(model, data, q + h / 2 * v2, v3, tau)
            v4 = qd + h * a3
            a4 = pin.aba(model, data, q + h * v3, v4, tau)
            q, qd = q + h / 6 * (v1 + 2 * v2 + 2 * v3 + v4), qd + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        out.append(q.copy())
    return np.array(out)


@pytest.fixture(scope="module")
def heavy_run(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    folder = tmp_path_factory.mktemp("plant_file")
    path = heavier(folder)
    return path, simulate(load_robot(PLANAR3), duration=DURATION, plant_robot=load_robot(path))


def test_the_plant_is_the_plant_files_pinocchio_model(heavy_run):  # noqa: ANN001
    path, result = heavy_run
    assert np.abs(replay(path, result) - result.q).max() < 1e-10
    assert np.abs(replay(PLANAR3, result) - result.q).max() > 1e-5  # and not the controller file's own plant


def test_phi_true_is_the_plant_files_base_parameters(heavy_run):  # noqa: ANN001
    path, result = heavy_run
    exact = {b.name: float(b.nominal) for b in parameterize(load_robot(path)).base}
    assert list(exact) == result.names
    assert np.abs(result.phi_true - np.array(list(exact.values()))).max() < 1e-10
    assert result.plant_phi_residual < 1e-12
    own = np.array([p["nominal"] for p in result.meta["parameters"]])
    assert np.abs(own - result.phi_true).max() > 1e-3  # the controller file's φ is another one


def test_the_same_chain_in_modified_dh_rows_is_the_same_plant_and_runs_on_mujoco(heavy_run, tmp_path: Path):  # noqa: ANN001
    modified = load_robot(modified_dh(tmp_path))
    planar3 = load_robot(PLANAR3)
    own = simulate(planar3, duration=DURATION)
    other = simulate(planar3, duration=DURATION, plant_robot=modified)
    assert np.abs(other.q - own.q).max() < 1e-10
    assert np.abs(other.phi_true - own.phi_true).max() < 1e-10
    path, pinocchio_run = heavy_run
    mujoco_run = simulate(planar3, duration=DURATION, plant_robot=load_robot(path), plant="mujoco")
    assert np.abs(mujoco_run.q - pinocchio_run.q).max() < 1e-8  # no dry friction: the two plants agree


def test_cli_writes_the_plant_file_into_the_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    path = heavier(tmp_path)
    status = main(["simulate", str(PLANAR3), "--plant-file", str(path), "--duration", str(DURATION),
                   "--no-plots", "--out", str(tmp_path / "out")])
    out, _ = capsys.readouterr()
    assert status in (0, 1)  # 0.2 s: converged or not, the run is written
    assert f"pinocchio plant from {path}" in out.splitlines()[0]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["plant_file"] == str(path) and "least squares" in summary["phi_true_from"]


def _planar4_as_planar3(tmp_path: Path) -> Path:
    return REPO_ROOT / "robots" / "planar4.yaml"


def _longer_link(tmp_path: Path) -> Path:
    path = tmp_path / "longer.yaml"
    path.write_text(PLANAR3.read_text().replace("l2: 0.127", "l2: 0.13"))
    return path


def _other_tool(tmp_path: Path) -> Path:
    path = tmp_path / "tool.yaml"
    path.write_text(PLANAR3.read_text().replace("task: [ee_x, ee_y]", "tool: [0.01, 0, 0]\ntask: [ee_x, ee_y]"))
    return path


@pytest.mark.parametrize(("make", "says"), [
    (_planar4_as_planar3, "joints: 4 joints, not n = 3"),
    (_longer_link, "joints[2]: the joint's axis line differs"),
    (_other_tool, "tool: the tool frame differs"),
])
def test_another_chain_is_refused_with_one_line(make, says: str, tmp_path: Path,  # noqa: ANN001
                                                capsys: pytest.CaptureFixture[str]):
    plant_file = make(tmp_path)
    out = tmp_path / "out"
    status = main(["simulate", str(PLANAR3), "--plant-file", str(plant_file), "--duration", "0.1", "--out", str(out)])
    _, err = capsys.readouterr()
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: --plant-file: {plant_file}: {says}"), err
    assert not out.exists()
