"""`symgen import` writes a well-conditioned placeholder task, a start the arm can hold, and the proposed gains.

Issue 23, items 2 and 5: the imported file passes `symgen check` (the sampled_data check included) and
a 2 cm step converges in `symgen simulate` (the Pinocchio plant is the judge).  Fixtures: tests/urdf/
(roll_arm.urdf: the third joint turns about the upper arm's own axis, the tip on it, so the old choice
[ee_x, ee_y, ee_z] made J̄ singular everywhere; pendulum2.urdf: 2 joints in the x-z plane).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from oracles import example_robot_data_folder

pin = pytest.importorskip("pinocchio")

from symgen.derivation import Derivation  # noqa: E402
from symgen.description import load_robot  # noqa: E402
from symgen.description.parser import RobotParser  # noqa: E402
from symgen.description.urdf import chain_yaml, read_chain  # noqa: E402
from symgen.description.urdf.placeholder import position_jacobian  # noqa: E402
from symgen.description.urdf.start import gravity_and_mass  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).parent / "urdf"


ROBOTS = example_robot_data_folder()
ARMS = {  # name: (file, base, tip)
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand"),
    "g1_left_arm": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", "torso_link", "left_wrist_yaw_link"),
    "talos_left_arm": ("talos_data/robots/talos_reduced.urdf", "torso_2_link", "arm_left_7_link"),
    "tiago_arm": ("tiago_description/robots/tiago_no_hand.urdf", "torso_lift_link", "arm_7_link"),
    # the left arm with the three torso joints (n = 10): point-mass links, a head of ±2.4e-35 moments
    "icub_left_arm_torso": ("icub_description/robots/icub.urdf", "root_link", "l_hand"),
}
needs_robots = pytest.mark.skipif(ROBOTS is None, reason="example-robot-data is not installed")


def symgen(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "symgen.cli", *args], capture_output=True, text=True, cwd=REPO)


def import_arm(urdf: Path, base: str, out: Path, tip: str | None = None) -> subprocess.CompletedProcess:
    done = symgen("import", str(urdf), "--base", base, *(["--tip", tip] if tip else []), "-o", str(out))
    assert done.returncode == 0, done.stderr
    return done


def import_real(name: str, tmp_path: Path) -> tuple[Path, subprocess.CompletedProcess]:
    file, base, tip = ARMS[name]
    out = tmp_path / f"{name}.yaml"
    return out, import_arm(ROBOTS / file, base, out, tip)


def with_step(path: Path, out: Path, step: float = 0.02, duration: float = 3.0) -> Path:
    """The imported file with a step of ``step`` m on ee_x from its simulation.q0 (the rest held)."""
    robot = load_robot(path)
    q0 = np.array(robot.simulation_q0, dtype=float)
    xbar = np.asarray(Derivation(robot).function("xbar")(q0, np.zeros(robot.n)), dtype=float).ravel()
    task = list(xbar[:robot.m])
    task[0] += step
    text = path.read_text() + f"  duration: {duration}\n  task: [{', '.join(repr(float(v)) for v in task)}]\n"
    if robot.n > robot.m:
        text += f"  subtasks: [{', '.join(repr(float(v)) for v in xbar[robot.m:])}]\n"
    out.write_text(text)
    return out


# --- item 5: the placeholder task ------------------------------------------------------------------
def test_upper_arm_roll_gets_a_well_conditioned_task(tmp_path: Path):
    """roll_arm: the third joint turns about the upper arm's own axis and the tip lies on it, so no
    three position rows can be controlled (the old [ee_x, ee_y, ee_z]: J̄ singular everywhere); the
    importer takes two rows and holds q3, and `check` passes."""
    chain = read_chain(FIXTURES / "roll_arm.urdf", "base", None)
    assert chain.placeholder.held == (2,) and len(chain.placeholder.rows) == 2
    assert chain.placeholder.score <= 1e3
    out = tmp_path / "roll_arm.yaml"
    import_arm(FIXTURES / "roll_arm.urdf", "base", out)
    done = symgen("check", str(out), "--json")
    report = json.loads(done.stdout)
    assert done.returncode == 0, done.stdout
    jbar = next(f for f in report["checks"] if f["check"] == "jbar_rank")
    assert jbar["status"] in ("pass", "warn") and jbar["data"]["fraction_singular"] < 0.05


def test_a_two_joint_chain_is_not_redundant_and_passes_check(tmp_path: Path):
    """pendulum2 moves its tip in the x-z plane: the task is [ee_x, ee_z] (n = m = 2, no subtasks),
    said in one line, and `check` accepts it."""
    out = tmp_path / "pendulum2.yaml"
    done = import_arm(FIXTURES / "pendulum2.urdf", "base", out)
    assert "n = m = 2: the chain is not redundant; the task is [ee_x, ee_z] with no subtasks" in done.stderr
    robot = load_robot(out)
    assert robot.n == robot.m == 2
    assert symgen("check", str(out)).returncode == 0


@needs_robots
def test_the_numpy_kinematics_and_dynamics_of_the_importer_are_the_derivation_s():
    """placeholder.position_jacobian and start.gravity_and_mass (NumPy, no derivation) against J̄'s task
    rows, G and M of the derivation, on Panda and TIAGo."""
    for name in ("panda", "tiago_arm"):
        file, base, tip = ARMS[name]
        chain = read_chain(ROBOTS / file, base, tip)
        robot = RobotParser(f"{name}.yaml").robot(yaml.safe_load(chain_yaml(chain, file, base, tip, 1e-4)))
        derivation = Derivation(robot)
        q = np.random.default_rng(3).uniform(-1.5, 1.5, (5, robot.n))
        jac = position_jacobian(chain.joints, chain.tool, q)
        g_torque, mass = gravity_and_mass(chain.joints, chain.links, q)
        zeros = np.zeros(robot.n)
        for k in range(len(q)):
            jbar = derivation.function("Jbar")(q[k], zeros)
            assert np.allclose(jac[k][list(chain.placeholder.rows)], jbar[:robot.m], rtol=0, atol=1e-12)
            assert np.allclose(g_torque[k], np.ravel(derivation.function("G")(q[k], zeros)), rtol=0, atol=1e-10)
            assert np.allclose(mass[k], derivation.function("M")(q[k], zeros), rtol=0, atol=1e-12)


# --- item 2: the gains ------------------------------------------------------------------------------
@needs_robots
def test_import_writes_the_proposed_gains_and_check_passes(tmp_path: Path):
    """A real 7-DOF arm (G1's left arm): the file carries alpha, Kr, Gamma and passes `check`."""
    out, done = import_real("g1_left_arm", tmp_path)
    assert "no gains written" not in done.stderr
    robot = load_robot(out)
    assert robot.controller is not None and robot.n == 7
    assert len(set(robot.controller.Kr)) > 1  # proposed per joint, not the default 1
    text = out.read_text()
    assert re.search(r"^  alpha: ", text, re.M) and re.search(r"^  Kr: \[", text, re.M)
    checked = symgen("check", str(out))
    assert checked.returncode == 0, checked.stdout
    assert re.search(r"(PASS|WARN)\s+sampled_data", checked.stdout)


def test_a_failed_proposal_writes_no_gains_and_says_so(tmp_path: Path, monkeypatch, capsys):
    """propose raising (no well-conditioned configuration, say): the file is written without gains, one
    line on stderr, exit 0."""
    import symgen.gains
    from symgen.cli import main

    def refuse(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise ValueError("no configuration of the sample has a well-conditioned J̄")

    monkeypatch.setattr(symgen.gains, "propose", refuse)
    out = tmp_path / "pendulum2.yaml"
    assert main(["import", str(FIXTURES / "pendulum2.urdf"), "--base", "base", "-o", str(out)]) == 0
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "no gains written" in line]
    assert len(lines) == 1 and "the gain proposal failed: no configuration" in lines[0]
    assert "Kr:" not in out.read_text() and load_robot(out).n == 2


@needs_robots
def test_check_names_kr_1e5_at_1khz_on_an_imported_7dof_arm(tmp_path: Path):
    """Issue 23, "Done when": K_r = 1e5 at 1 kHz on a real 7-DOF arm fails `check`, naming the gain."""
    out, _ = import_real("g1_left_arm", tmp_path)
    text = re.sub(r"^  Kr: .*$", "  Kr: [1.0e5, 1.0e5, 1.0e5, 1.0e5, 1.0e5, 1.0e5, 1.0e5]", out.read_text(), flags=re.M)
    bad = tmp_path / "g1_kr.yaml"
    bad.write_text(text)
    done = symgen("check", str(bad), "--samples", "300")
    assert done.returncode == 1
    line = next(line for line in done.stdout.splitlines() if "sampled_data" in line)
    assert "FAIL" in line and "K_r = 1e+05 is unstable at dt = 0.001 s" in line


# --- item 2 / Done when: the 2 cm step converges in simulate (Pinocchio plant) ------------------------
@needs_robots
@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda", "g1_left_arm", "talos_left_arm", "tiago_arm", "icub_left_arm_torso"])
def test_imported_arm_converges_from_a_2cm_step(name: str, tmp_path: Path):
    """import -> check passes -> simulate a 2 cm step on ee_x: verdict converged, exit 0, final task error
    below 1 mm after 3 s.  TALOS's and TIAGo's URDFs give every joint Coulomb friction 1 N·m and
    damping 1 N·m·s: the plant's dry friction sticks (docs/simulation.md), and the controller's Ȳ
    takes its friction columns at q̇_r, which breaks that stiction (docs/gains.md)."""
    out, _ = import_real(name, tmp_path)
    stepped = with_step(out, tmp_path / f"{name}_step.yaml")
    assert symgen("check", str(stepped)).returncode == 0
    folder = tmp_path / "sim"
    done = symgen("simulate", str(stepped), "--out", str(folder), "--no-plots")
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["verdict"] == "converged", done.stderr
    assert done.returncode == 0 and summary["final_task_error"] < 1e-3
