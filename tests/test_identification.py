"""symgen excite and identify on logs of the independent Pinocchio plant (tests/plant_logs.py).

Oracles: the true arm's inverse dynamics by Pinocchio (rnea with its friction and armature) on an
unseen trajectory, finite differences of the excitation's positions, NumPy's SVD for the condition
numbers, the eigenvalues of each identified link's inertia about its COM, and `symgen check`.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import plant_logs
import pytest
from ccode import REPO_ROOT

from symgen.cli import main
from symgen.derivation import Derivation
from symgen.description import load_robot

pytestmark = pytest.mark.skipif(not all(importlib.util.find_spec(m) for m in ("scipy", "cvxpy")),
                                reason="needs scipy and cvxpy (the ident extra, in test)")

BAD_LOGS = REPO_ROOT / "tests" / "bad_logs"
EXPECTED = {  # file -> what its one line says (after "error: <file>: ")
    "missing_column.csv": "column tau3: missing",
    "non_monotonic_t.csv": "column t: row 202: t = 0.198 does not increase",
    "nan_value.csv": "column tau2: row 236: nan (NaN or infinite)",
    "not_a_number.csv": "column q2: row 12: '0.5rad' is not a number",
    "not_utf8.csv": "not UTF-8 text",
    "nonuniform_t.csv": "column t: row 102: not uniformly sampled",
    "partial_velocities.csv": "column qd3: missing",
    "too_few_samples.csv": "150 samples; identification needs at least 200",
    "poor_excitation.csv": "excitation too poor to identify FV2, FC2, FV3, FC3",
    "short_log.csv": "excitation too poor to identify FV1, MX2R, ZZ2R",
    "duplicate_column.csv": "column q2: given twice (columns 3 and 8)",
    "huge_value.csv": "column q2: row 122: 1e+200 is outside the accepted range (|x| <= 1e+06 in SI units)",
    "zero_torque.csv": "tau1..tau3 below 1e-09 N m in every row (no torque logged, or not in N m)",
    "too_fast_sampling.csv": "column t: Δt = 1e-310 s: sampled faster than 1e+09 Hz",
}


def test_every_bad_log_has_its_expected_line():
    assert sorted(p.name for p in BAD_LOGS.iterdir()) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_log_is_refused_with_one_line(name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    path = BAD_LOGS / name
    status = main(["identify", str(REPO_ROOT / "robots" / "planar3.yaml"), str(path), "-o", str(tmp_path / "x.yaml")])
    out, err = capsys.readouterr()
    assert status == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: {path}: {EXPECTED[name]}"), lines[0]
    assert list(tmp_path.iterdir()) == []


def test_a_byte_order_mark_is_skipped(tmp_path: Path):
    """A spreadsheet's "CSV UTF-8" starts with U+FEFF: the header's first column is still `t` (it was
    refused as "column t: missing")."""
    from symgen.identification.log import read_log

    text = (BAD_LOGS / "nan_value.csv").read_text().replace("nan", "0.5")
    (tmp_path / "plain.csv").write_text(text)
    (tmp_path / "bom.csv").write_text("\ufeff" + text)
    plain, marked = read_log(tmp_path / "plain.csv", 3), read_log(tmp_path / "bom.csv", 3)
    assert np.array_equal(plain.t, marked.t) and np.array_equal(plain.tau, marked.tau)
    assert np.array_equal(plain.t, np.loadtxt(tmp_path / "plain.csv", delimiter=",", skiprows=1)[:, 0])


@pytest.mark.parametrize("cell", ["1_0", "\uff11\uff12", "\u0661"])
def test_a_cell_python_alone_would_read_is_not_a_number(tmp_path: Path, cell: str):
    """Underscores, full-width or Arabic-Indic digits: `float` reads them (1_0 as 10, \uff11\uff12 as 12),
    no rig writes them, and NumPy's own reader refuses them: the cell is named as not a number."""
    from symgen.identification.log import LogError, read_log

    rows = (BAD_LOGS / "nan_value.csv").read_text().replace("nan", "0.5").splitlines()
    cells = rows[20].split(",")
    cells[2] = cell
    rows[20] = ",".join(cells)
    (tmp_path / "odd.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    with pytest.raises(ValueError):
        np.loadtxt([rows[20]], delimiter=",")
    with pytest.raises(LogError, match=r"column q2: row 21: .* is not a number$"):
        read_log(tmp_path / "odd.csv", 3)


def test_weighted_least_squares_of_an_exact_fit_is_finite():
    """An exact fit leaves σ_j = 0 on every joint: the weights 1/σ_j were infinite and WLS NaN (the
    physical estimate then failed in cvxpy with a traceback); the least-squares solution of W φ = 0 is 0."""
    from symgen.identification import estimation

    W = np.random.default_rng(3).normal(size=(300, 5))
    estimate = estimation.weighted(W, np.zeros(300), 3)
    assert np.array_equal(estimate.phi, np.zeros(5)) and np.isfinite(estimate.sigma).all()


def test_excite_refuses_more_samples_than_the_bound(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """--duration 1e300 was a NumPy traceback after the whole optimisation (and 1e6 s asked for 7 GB):
    now one line before any work, nothing written."""
    for options in (["--period", "10", "--duration", "1e300"], ["--period", "1e6"]):
        status = main(["excite", str(REPO_ROOT / "robots" / "planar3.yaml"), "-o", str(tmp_path / "t.csv"), *options])
        lines = capsys.readouterr().err.strip().splitlines()
        assert status == 2 and len(lines) == 1 and "samples at dt = 0.001 s, more than 1e+06" in lines[0], lines
    assert list(tmp_path.iterdir()) == []


def test_excite_refuses_a_torque_limit_no_trajectory_meets(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """planar3 with a 1 µN m torque limit: the shrunk trajectory still needed 2-3 mN m, and excite wrote it
    with exit 0.  The oracle: the prior's torque Y φ along the trajectory the command would write."""
    prior = tmp_path / "arm.yaml"
    text = (REPO_ROOT / "robots" / "planar3.yaml").read_text()
    prior.write_text(text.replace("  dt: 0.001\n", "  dt: 0.001\n  torque_limit: 1.0e-6\n"))
    status = main(["excite", str(prior), "-o", str(tmp_path / "t.csv"), "--iterations", "0", "--harmonics", "2",
                   "--period", "4", "--no-plots"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(lines) == 1 and "joint 1: the prior needs" in lines[0], lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.yaml"]


def test_excite_writes_a_trajectory_at_rest_at_both_ends_within_the_limits(tmp_path: Path,
                                                                          capsys: pytest.CaptureFixture[str]):
    text = (REPO_ROOT / "robots" / "planar3.yaml").read_text()
    text = text.replace("- {type: revolute, a: l2, alpha: 0, d: 0, theta: 0}",
                        "- {type: revolute, a: l2, alpha: 0, d: 0, theta: 0, velocity_limit: 1.5, "
                        "acceleration_limit: 8, limits: [0.3, 2.5]}")
    robot = tmp_path / "planar3.yaml"
    robot.write_text(text)
    out = tmp_path / "traj.csv"
    args = ["excite", str(robot), "-o", str(out), "--period", "2", "--harmonics", "3", "--iterations", "3",
            "--no-plots", "-q"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "condition number of the base regressor" in printed
    assert main(args) == 2 and "exists" in capsys.readouterr().err  # not replaced without --force
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    t, q, qd, qdd = data[:, 0], data[:, 1:4], data[:, 4:7], data[:, 7:10]
    assert np.allclose(np.diff(t), 0.001) and t[-1] == pytest.approx(2.0)
    for rows in (qd[[0, -1]], qdd[[0, -1]]):
        assert np.abs(rows).max() < 1e-9
    assert np.allclose(q[0], q[-1], atol=1e-12)
    # the velocities and accelerations are the derivatives of the positions (central differences)
    assert np.abs(np.gradient(q, t, axis=0)[1:-1] - qd[1:-1]).max() < 1e-4 * np.abs(qd).max()
    assert np.abs(np.gradient(qd, t, axis=0)[1:-1] - qdd[1:-1]).max() < 1e-3 * np.abs(qdd).max()
    assert np.abs(qd[:, 1]).max() <= 1.5 + 1e-9 and np.abs(qdd[:, 1]).max() <= 8 + 1e-9
    assert 0.3 < q[:, 1].min() and q[:, 1].max() < 2.5
    assert (tmp_path / "traj.json").is_file()


def _excite_log_identify(true, prior_path: Path, tmp_path: Path, seed: int):  # noqa: ANN001, ANN202
    """Excite the prior (4 s, 4 harmonics), log ``true``'s plant along it for 8 s, identify: the prior,
    its identification model, the excitation and the identified file."""
    from symgen.identification.excitation import design
    from symgen.identification.model import identification_model

    prior = load_robot(prior_path)
    model = identification_model(prior)
    excitation = design(model, prior, period=4.0, harmonics=4, iterations=15, evaluations=400)
    t = np.arange(8001) * 0.001
    log = tmp_path / "log.csv"
    log.write_text(plant_logs.csv_text(plant_logs.record(true, t, *excitation.trajectory.evaluate(t), seed=seed)))
    out = tmp_path / "identified.yaml"
    assert main(["identify", str(prior_path), str(log), "-o", str(out), "--no-plots", "-q"]) == 0
    return prior, model, excitation, out


def _identified_arm(arm: str, tmp_path: Path) -> dict:
    """Excite the wrong prior, log the true plant along it, identify; what the checks need."""
    from symgen.identification.excitation import Designer

    true = load_robot(REPO_ROOT / "robots" / f"{arm}.yaml")
    prior_path = tmp_path / "prior.yaml"
    prior_path.write_text(plant_logs.wrong_prior((REPO_ROOT / "robots" / f"{arm}.yaml").read_text()))
    prior, model, excitation, out = _excite_log_identify(true, prior_path, tmp_path, seed=1)
    designer = Designer(model, prior, 4.0, 4)
    rng = np.random.default_rng(12345)
    unseen = designer.trajectory(designer.random(rng))
    randoms = [designer.trajectory(designer.random(rng)) for _ in range(5)]
    return {"true": true, "model": model, "excitation": excitation, "designer": designer, "out": out,
            "prior": prior_path, "unseen": unseen, "randoms": randoms}


def _check_identified(case: dict):
    from symgen import check

    true, model, out = case["true"], case["model"], case["out"]
    identified = load_robot(out)  # the strict loader: PD inertia about the COM, triangle inequality
    settings = Derivation(identified)
    assert settings.parameterization.names == model.names
    phi = settings.controller.phi0
    # the true torque (Pinocchio, with friction and armature) on an unseen trajectory
    t = np.arange(0, 4, 0.002)
    q, qd, qdd = case["unseen"].evaluate(t)
    measured = plant_logs.true_torque(true, q, qd, qdd)
    predicted = model.torque(phi, q, qd, qdd)
    error = np.sqrt(np.mean((predicted - measured) ** 2, axis=0) / np.mean(measured**2, axis=0))
    assert (error < 0.03).all(), error
    for link in identified.links:  # physically valid, recomputed here
        m = float(link.mass)
        xx, yy, zz, xy, xz, yz = (float(v) for v in link.inertia)
        moments = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
        assert m > 0 and moments[0] > 0 and moments[0] + moments[1] >= moments[2] * (1 - 1e-9)
        assert float(link.viscous) >= 0 and float(link.coulomb) >= 0
        assert link.armature is None or float(link.armature) >= 0
    assert check(identified, samples=100)["passed"]
    # Γ per base parameter from the bounds' half-widths, squared, the widest at the prior's Γ
    gamma, known = settings.controller.Gamma, set(settings.parameterization.known)
    low, high = settings.controller.phi_min, settings.controller.phi_max
    free = [j for j, name in enumerate(model.names) if name not in known]
    half = (high - low) / 2
    prior_gamma = Derivation(load_robot(case["prior"])).controller.Gamma.max()
    assert np.allclose(gamma[free], prior_gamma * (half[free] / half[free].max()) ** 2, rtol=1e-12, atol=0)
    assert all(gamma[j] == 0 for j, name in enumerate(model.names) if name in known)
    # the excitation beats random trajectories of its class (NumPy's SVD, fresh draws)
    designer = case["designer"]

    def condition(trajectory) -> float:  # noqa: ANN001
        return float(np.linalg.cond(model.regressor(*trajectory.evaluate(designer.times)).reshape(-1, model.p)))

    assert condition(case["excitation"].trajectory) < np.median([condition(r) for r in case["randoms"]])


def test_identify_a_drive_train_arm_from_plant_logs(tmp_path: Path):
    _check_identified(_identified_arm("planar3_drive", tmp_path))


@pytest.mark.slow
@pytest.mark.parametrize("arm", ["planar3", "planar4", "scara"])
def test_identify_from_plant_logs(arm: str, tmp_path: Path):
    _check_identified(_identified_arm(arm, tmp_path))


URDF = """<robot name="two">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><origin xyz="0.1 0 0"/>
    <inertia ixx="0.001" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="0.5"/><origin xyz="0.1 0 0"/>
    <inertia ixx="0.001" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="2.5"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.2 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="0"/></joint>
</robot>
"""


def test_import_reads_the_urdf_velocity_limit(tmp_path: Path):
    from symgen.api import import_urdf

    urdf = tmp_path / "two.urdf"
    urdf.write_text(URDF)
    robot = import_urdf(urdf, "base").robot
    assert [j.velocity_limit for j in robot.joints] == [2.5, None]  # velocity 0: not given, as effort 0
    assert robot.joints[0].acceleration_limit is None


def test_the_rate_limits_leave_the_controller_digest_unchanged(tmp_path: Path):
    from symgen.codegen.digest import controller_sha256

    text = (REPO_ROOT / "robots" / "planar3.yaml").read_text()
    limited = tmp_path / "planar3.yaml"
    limited.write_text(text.replace("- {type: revolute, a: l1, alpha: 0, d: 0, theta: 0}",
                                    "- {type: revolute, a: l1, alpha: 0, d: 0, theta: 0, velocity_limit: 3, "
                                    "acceleration_limit: 30}"))
    robot = load_robot(limited)
    assert (robot.joints[0].velocity_limit, robot.joints[0].acceleration_limit) == (3.0, 30.0)
    assert controller_sha256(robot) == controller_sha256(load_robot(REPO_ROOT / "robots" / "planar3.yaml"))


def test_a_urdf_prior_is_written_out_inline(tmp_path: Path):
    from symgen.api import robot_from_text
    from symgen.identification.robot_file import identified_text, prior_data

    (tmp_path / "two.urdf").write_text(URDF)
    prior = tmp_path / "two.yaml"
    prior.write_text("name: two\nurdf: {file: two.urdf, base: base, tip: b}\ngravity: [0, 0, 0]\ntask: [ee_x]\n"
                     "subtasks:\n  - {name: elbow, expr: \"q2\"}\n")
    data = prior_data(load_robot(prior))
    assert "urdf" not in data and len(data["joints"]) == 2 and data["links"][1]["mass"] == "0.5"
    inline = robot_from_text(identified_text(data, ["a header\nwith a line break"]), "inline.yaml")
    original = load_robot(prior)
    assert inline.joints == original.joints and inline.links == original.links


def test_ctrl_c_during_the_optimisation_is_one_line_and_writes_nothing(tmp_path: Path):
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "traj.csv"
    planar3 = str(REPO_ROOT / "robots" / "planar3.yaml")
    process = subprocess.Popen([sys.executable, "-m", "symgen.cli", "excite", planar3, "-o", str(out), "--progress",
                                "--iterations", "10000"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env=dict(os.environ))
    seen = ""
    deadline = time.monotonic() + 120
    while "optimise" not in seen:
        char = process.stderr.read(1)
        assert char and time.monotonic() < deadline, seen
        seen += char
    time.sleep(0.5)
    start = time.monotonic()
    process.send_signal(signal.SIGINT)
    _, rest = process.communicate(timeout=60)
    assert process.returncode == 130, seen + rest
    assert time.monotonic() - start < 10
    assert (seen + rest).strip().splitlines()[-1] == "error: interrupted"
    assert list(tmp_path.iterdir()) == []


def test_batch_is_the_per_call_function_row_by_row():
    import symgen

    arm = symgen.load(REPO_ROOT / "generated" / "planar3")
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.normal(size=(40, 3)) for _ in range(3))
    stacked = arm.batch("Y", q, qd, qdd)
    assert stacked.shape == (40, 3, arm.P)
    assert all(np.array_equal(stacked[k], arm.y(q[k], qd[k], qdd[k])) for k in range(40))
    with pytest.raises(ValueError, match="not finite"):
        arm.batch("Y", np.full((2, 3), np.nan), qd[:2], qdd[:2])


MJCF = """<mujoco model="two">
  <compiler angle="radian"/>
  <worldbody>
    <body name="a">
      <joint name="j1" type="hinge" axis="0 0 1" damping="0.05" range="-2 2"/>
      <inertial pos="0.1 0 0" mass="1" diaginertia="0.001 0.002 0.002"/>
      <body name="b" pos="0.2 0 0">
        <joint name="j2" type="hinge" axis="0 0 1" armature="0.01" range="-2 2"/>
        <inertial pos="0.1 0 0" mass="0.5" diaginertia="0.001 0.002 0.002"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="needs MuJoCo (the mjcf extra, in test)")
def test_an_mjcf_prior_is_identified_and_written_out_inline(tmp_path: Path):
    """The identify path for a prior written with `mjcf:`: its logs (of the MJCF arm itself, damping and
    armature included) identified into a file with the chain inline, the same joints, no `mjcf:` key."""
    import yaml

    (tmp_path / "two.xml").write_text(MJCF)
    prior_path = tmp_path / "two.yaml"
    prior_path.write_text("name: two\nmjcf: {file: two.xml, base: world, tip: b}\ngravity: [0, 0, 0]\n"
                          "task: [ee_x]\nsubtasks:\n  - {name: elbow, expr: \"q2\"}\n")
    true = load_robot(prior_path)
    prior, model, excitation, out = _excite_log_identify(true, prior_path, tmp_path, seed=2)
    data = yaml.safe_load(out.read_text())
    assert "mjcf" not in data and len(data["joints"]) == 2 and "armature" in data["links"][1]
    identified = load_robot(out)
    assert identified.joints == prior.joints and identified.tool == prior.tool
    q, qd, qdd = excitation.trajectory.evaluate(np.arange(0, 4, 0.01) + 0.005)
    measured = plant_logs.true_torque(prior, q, qd, qdd)  # Pinocchio, the MJCF's damping and armature included
    predicted = model.torque(Derivation(identified).controller.phi0, q, qd, qdd)
    error = np.sqrt(np.mean((predicted - measured) ** 2, axis=0) / np.mean(measured**2, axis=0))
    assert (error < 0.03).all(), error
    assert abs(float(identified.links[0].viscous) - 0.05) < 0.01  # the MJCF's damping
    assert abs(float(identified.links[1].armature) - 0.01) < 0.002  # and its armature


def test_the_physical_estimate_keeps_a_large_friction_the_prior_lacks(tmp_path: Path):
    """Joint friction far above 10⁻² (20 N m s/rad; the prior, as a CAD one, has none) is estimated as
    least squares estimates it: the regulariser toward the prior stays far below the noise (with the
    prior's 10⁻² as FV's scale it pulled FV1 200 σ low).  Oracle: the true torque by Pinocchio (rnea
    with the friction) at random states, 1 % noise; the true φ is strictly physical (every friction
    > 0), so the LMIs and FV, FC ≥ 0 are inactive and the estimate must be the least-squares one."""
    import yaml

    from symgen.identification import estimation, physical
    from symgen.identification.model import identification_model

    data = yaml.safe_load((REPO_ROOT / "robots" / "planar3.yaml").read_text())
    friction = {"FV": (20.0, 5.0, 1.0), "FC": (1.0, 0.5, 0.2)}
    for link, viscous, coulomb in zip(data["links"], *friction.values(), strict=True):
        link["viscous"], link["coulomb"] = viscous, coulomb
    (tmp_path / "true.yaml").write_text(yaml.safe_dump(data))
    (tmp_path / "prior.yaml").write_text(plant_logs.wrong_prior(yaml.safe_dump(data)))
    true, prior = load_robot(tmp_path / "true.yaml"), load_robot(tmp_path / "prior.yaml")
    model = identification_model(prior)
    rng = np.random.default_rng(5)
    q, qd, qdd = rng.uniform(-2, 2, (300, 3)), rng.normal(0, 1, (300, 3)), rng.normal(0, 3, (300, 3))
    tau = plant_logs.true_torque(true, q, qd, qdd)
    b = (tau + 0.01 * np.sqrt(np.mean(tau**2, axis=0)) * rng.standard_normal(tau.shape)).reshape(-1)
    W = model.regressor(q, qd, qdd).reshape(-1, model.p)
    wls = estimation.weighted(W, b, model.n)
    estimate = physical.solve(model, W, b, estimation.row_weights(wls, len(b)))
    for kind, values in friction.items():
        for i, value in enumerate(values):
            k = model.names.index(f"{kind}{i + 1}")
            assert abs(wls.phi[k] - value) < 4 * wls.sigma[k], (kind, i, wls.phi[k], wls.sigma[k])
    shift = np.abs(estimate.phi - wls.phi) / wls.sigma
    assert shift.max() < 0.2, dict(zip(model.names, shift, strict=True))
