"""Full-pose tasks and general joint frames: exact numbers, the pose names, the angle wrap, the
singularity warning, and the 7-DOF pose example in closed loop.

Oracles: tests/oracles.py (plain NumPy transforms of the description, independent of symgen's
kinematics), Pinocchio (the plant), and the definition of the wrap, (−π, π].
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import symengine as se
from oracles import (
    TaskOracle,
    central_difference,
    end_effector,
    geometric_extended_jacobian,
    numeric_jacobian,
    tool_rotation,
)

import symgen
from symgen.checks import check_robot
from symgen.codegen.cmodule import load_module
from symgen.controller import wrap_angle
from symgen.derivation import Derivation
from symgen.errors import MAX_LISTED, RobotFileError
from symgen.kinematics import local_transforms

REPO = Path(__file__).resolve().parents[1]
PANDA_POSE = REPO / "robots" / "panda_pose.yaml"
GENERATED = REPO / "generated" / "panda_pose"

FRAMES_ARM = """
name: frames
convention: modified  # for the one DH row (joint 4); the others are joint frames
gravity: [0, 0, -9.81]
base: {xyz: [0.1, -0.2, 0.3], rpy: [0, 0, "pi/2"]}
joints:
  - {type: revolute, origin: {xyz: [0, 0, 0.3], rpy: ["pi/2", 0, 0]}, axis: [0, 0, 1], limits: [-2, 2]}
  - {type: revolute, origin: {xyz: [0.4, 0, 0]}, axis: [1, 1, 0], sign: -1, offset: 0.3}
  - {type: prismatic, origin: [{xyz: [0.2, 0, 0]}, {rpy: [0, "-pi/2", 0]}], axis: [0, -1, 0], offset: 0.05}
  - {type: revolute, a: 0.1, alpha: "pi/2", theta: 0.2, sign: -1}
links:
  - {mass: 1.0, com: [0.0, 0.01, 0.1], inertia: {xx: 0.02, yy: 0.02, zz: 0.01, xy: 0, xz: 0, yz: 0}}
  - {mass: 0.8, com: [0.2, 0.0, 0.0], inertia: {xx: 0.01, yy: 0.03, zz: 0.03, xy: 0.001, xz: 0, yz: 0}}
  - {mass: 0.5, com: [0.0, 0.0, 0.05], inertia: {xx: 0.004, yy: 0.004, zz: 0.002, xy: 0, xz: 0, yz: 0}}
  - {mass: 0.3, com: [0.02, 0.0, 0.0], inertia: {xx: 0.001, yy: 0.002, zz: 0.002, xy: 0, xz: 0, yz: 0}}
tool: {xyz: [0, 0, 0.1], rpy: [0.1, "pi/2", 0]}
task: [ee_x, ee_y, ee_r13, ee_yaw]
subtasks: []
"""


def write(tmp_path: Path, text: str, name: str = "arm.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def frames_arm(tmp_path_factory: pytest.TempPathFactory) -> symgen.Robot:
    return symgen.load_robot(write(tmp_path_factory.mktemp("frames"), FRAMES_ARM))


def test_exact_numbers(frames_arm: symgen.Robot):
    """rpy pi/2: exact 0/±1; axis [1, 1, 0]: exactly (√2/2, √2/2, 0), sign −1 folded in."""
    rotation = local_transforms(frames_arm, [se.Symbol(f"q{i}") for i in range(1, 5)])[0][0]
    assert rotation.subs({se.Symbol("q1"): 0}) == se.DenseMatrix([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    half = se.sqrt(2) / 2
    assert frames_arm.joints[1].axis == (-half, -half, 0)
    assert frames_arm.joints[1].theta == se.Rational(-3, 10)
    assert frames_arm.joints[0].limits == (-2.0, 2.0)
    assert frames_arm.angle_components == (3,)


def test_general_frames_against_numpy_and_pinocchio(frames_arm: symgen.Robot):
    """Base, joint frames (with sign, offset, a chain of origins), a DH row and a tool frame: the task
    rows equal the NumPy oracle, and the oracle's tool frame equals the Pinocchio plant's."""
    derivation = Derivation(frames_arm)
    xbar = derivation.function("xbar")
    oracle = TaskOracle(frames_arm)
    plant = symgen.plant.Plant(frames_arm)
    rng = np.random.default_rng(5)
    for _ in range(30):
        q = rng.uniform(-1.5, 1.5, 4)
        np.testing.assert_allclose(xbar(q, np.zeros(4)).ravel(), oracle(q), atol=1e-12)
        point, rotation = plant.tool_frame(q)
        np.testing.assert_allclose(point, end_effector(frames_arm, q), atol=1e-12)
        np.testing.assert_allclose(rotation, tool_rotation(frames_arm, q), atol=1e-12)


def test_euler_angle_rows_through_the_chain_rule(tmp_path: Path):
    """J̄ and J̄̇ of rows that use the angles and a rotation entry inside expressions (and a prismatic
    joint, whose angle columns are zero) against finite differences of the NumPy oracle: symgen forms
    ∂(angles)/∂q as E⁻¹ a_i, not by differentiating atan2, and the geometric J̄ every pose name by
    its geometric derivative, so this checks both chain rules row by row."""
    text = FRAMES_ARM.replace("task: [ee_x, ee_y, ee_r13, ee_yaw]",
                              'task: [ee_x, "ee_yaw + 0.5*sin(ee_roll)", "ee_pitch*q1", "ee_roll - ee_r13"]')
    derivation = Derivation(symgen.load_robot(write(tmp_path, text)))
    jbar, jbar_dot = derivation.function("Jbar"), derivation.function("Jbar_dot")
    geometric = derivation.compiled(list(derivation.q) + list(derivation.qd),
                                    geometric_extended_jacobian(derivation.robot, derivation.frames, derivation.q))
    oracle = TaskOracle(derivation.robot)
    rng = np.random.default_rng(8)
    for _ in range(20):
        q, qd = rng.uniform(-1.2, 1.2, 4), rng.uniform(-1, 1, 4)
        np.testing.assert_allclose(jbar(q, qd), numeric_jacobian(oracle, q), atol=1e-9)
        np.testing.assert_allclose(geometric(q, qd), numeric_jacobian(oracle, q), atol=1e-9)
        reference = central_difference(lambda x, qd=qd: jbar(x, qd), q, qd)
        np.testing.assert_allclose(jbar_dot(q, qd), reference, atol=1e-8)


def test_general_frames_dynamics_against_pinocchio(frames_arm: symgen.Robot):
    """M and G of a general-axis, placed-base arm against Pinocchio's crba / gravity on the plant."""
    derivation = Derivation(frames_arm)
    mass, gravity = derivation.function("M"), derivation.function("G")
    plant = symgen.plant.Plant(frames_arm)
    pin = plant.pin
    rng = np.random.default_rng(6)
    for _ in range(20):
        q = rng.uniform(-1.5, 1.5, 4)
        np.testing.assert_allclose(mass(q, np.zeros(4)), plant.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(gravity(q, np.zeros(4)).ravel(),
                                   pin.computeGeneralizedGravity(plant.model, plant.data, q), atol=1e-11)


def test_wrap_angle_range():
    values = np.array([np.pi, -np.pi, 3 * np.pi, 0.0, 2 * np.pi - 0.1, -7.0])
    wrapped = wrap_angle(values)
    assert (wrapped > -np.pi).all() and (wrapped <= np.pi).all()
    np.testing.assert_allclose(wrapped[[0, 1, 2]], np.pi)
    np.testing.assert_allclose(np.cos(wrapped), np.cos(values), atol=1e-15)


def test_unknown_name_lists_the_allowed_ones(tmp_path: Path):
    text = FRAMES_ARM.replace("task: [ee_x, ee_y, ee_r13, ee_yaw]", "task: [ee_x, ee_y, ee_r13, ee_rol]")
    with pytest.raises(RobotFileError) as info:
        symgen.load_robot(write(tmp_path, text))
    message = str(info.value)
    # the nearest names first (the listing stops after errors.MAX_LISTED), then the rest in order
    assert "task[3]: unknown name 'ee_rol' (allowed: ee_roll, " in message
    allowed = ["q1", "q2", "q3", "q4", "ee_x", "ee_y", "ee_z", "ee_roll", "ee_pitch", "ee_yaw",
               *(f"ee_r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)), "pi"]
    shown = message.split("(allowed: ")[1].split(", … (")[0].split(", ")
    assert set(shown) <= set(allowed) and len(shown) == MAX_LISTED
    assert f"… ({len(allowed) - MAX_LISTED} more)" in message


TWO_Z = """
name: two_z
joints:
  - {type: revolute, origin: {xyz: [0, 0, 0.1]}, axis: [0, 0, 1]}
  - {type: revolute, origin: {xyz: [0.3, 0, 0]}, axis: [0, 0, 1]}
links:
  - {mass: 1.0, com: [0.1, 0, 0], inertia: {xx: 0.01, yy: 0.01, zz: 0.01, xy: 0, xz: 0, yz: 0}}
  - {mass: 1.0, com: [0.1, 0, 0], inertia: {xx: 0.01, yy: 0.01, zz: 0.01, xy: 0, xz: 0, yz: 0}}
tool: {xyz: [0.2, 0, 0], rpy: [0, PITCH, 0]}
task: [ee_x, ee_yaw]
simulation: {q0: [0.1, 0.2]}
"""


@pytest.mark.parametrize(("pitch", "status"), [("pi/2", "warn"), ("0.3", "info")])
def test_check_warns_at_the_euler_singularity(tmp_path: Path, pitch: str, status: str):
    """Two joints about z: the tool's pitch is the tool frame's, everywhere.  At pitch = π/2
    roll-pitch-yaw is singular at every configuration (warn); at 0.3 rad nowhere (info)."""
    robot = symgen.load_robot(write(tmp_path, TWO_Z.replace("PITCH", f'"{pitch}"')))
    finding = next(f for f in check_robot(robot, samples=200) if f.check == "euler_singularity")
    assert finding.status == status
    expected = abs(np.cos(np.pi / 2 if pitch == "pi/2" else 0.3))
    assert finding.data["cos_pitch_at_q0"] == pytest.approx(expected, abs=1e-7)
    assert finding.data["fraction_near_singular"] == (1.0 if status == "warn" else 0.0)


@pytest.fixture(scope="module")
def panda_pose() -> symgen.Robot:
    return symgen.load_robot(PANDA_POSE)


def test_pose_example_metadata_marks_the_angles(panda_pose: symgen.Robot):
    meta = json.loads((GENERATED / "panda_pose.json").read_text())
    assert panda_pose.n == 7 and panda_pose.m == 6
    assert meta["angle_components"] == [3, 4, 5]
    assert "Rz(ee_yaw) Ry(ee_pitch) Rx(ee_roll)" in meta["euler_convention"]


def test_generated_step_wraps_the_angle_error(panda_pose: symgen.Robot):
    """A desired angle one turn away gives the same τ (C and Python), a non-angle row does not."""
    rng = np.random.default_rng(7)
    for module in (symgen.load(GENERATED), load_module(GENERATED / "panda_pose.py", "_test_panda_pose")):
        q = np.array([0.1, -0.7, 0.2, -2.2, 0.1, 1.6, 0.7]) + 0.05 * rng.normal(size=7)
        qd = 0.1 * rng.normal(size=7)
        xbar = module.xbar(q).ravel()
        xd = xbar + 0.01 * rng.normal(size=7)
        turned = xd.copy()
        turned[[3, 4, 5]] += 2 * np.pi * np.array([1, -1, 2])
        taus = [module.step(module.init(), q, qd, x, np.zeros(7), np.zeros(7))[1] for x in (xd, turned)]
        np.testing.assert_allclose(taus[0], taus[1], rtol=1e-9, atol=1e-9)
        shifted = xd.copy()
        shifted[6] += 2 * np.pi  # the arm-angle subtask q3 is not an Euler angle: no wrap
        assert np.abs(module.step(module.init(), q, qd, shifted, np.zeros(7), np.zeros(7))[1] - taus[0]).max() > 1e-3


def test_pose_example_in_closed_loop(panda_pose: symgen.Robot):
    """The generated C step on the Pinocchio plant for 2 s: the 6-D pose task (roll starting on the
    ±π wrap) and the arm-angle subtask converge, no singular step, V does not increase."""
    from symgen.simulation import simulate, summarize

    result = simulate(panda_pose, duration=2.0, folder=GENERATED)
    summary, series = summarize(result)
    e = series["error"]
    assert summary["status_counts"] == {"0": len(result.tau)}
    assert np.abs(e[:, 3:6]).max() < 0.5  # the wrapped angle errors never see the 2π jump of roll
    assert np.linalg.norm(e[-1]) < 2e-3
    assert summary["lyapunov"]["max_increase_relative_to_V0"] < 1e-6
    assert summary["kinematics_agreement"] < 1e-9
