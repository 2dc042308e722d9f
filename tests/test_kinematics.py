"""symgen's kinematics (link frames, x̄, J̄, J̄̇) against NumPy DH products, finite differences and Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import symengine as se
from oracles import central_difference, dh_fk, end_effector, geometric_extended_jacobian, numeric_jacobian, random_state

import symgen
import symgen.numeric
from symgen.description import joint_symbols
from symgen.kinematics import link_frames

STATES = 20


def test_oracle_fk_agrees_with_pinocchio(arm, check, rng):
    """Cross-check of the two oracles: DH product vs. Pinocchio's placements of the same frames."""
    model, data = arm.pin
    for _ in range(STATES):
        q, _, _ = random_state(rng, arm.robot)
        pin.framesForwardKinematics(model, data, q)
        for i, pose in enumerate(dh_fk(arm.robot, q), start=1):
            check("or.frame", data.oMf[model.getFrameId(f"link{i}")].homogeneous, pose, 1e-13, 1e-13)
        check("or.ee", data.oMf[model.getFrameId("ee")].translation, end_effector(arm.robot, q), 1e-13, 1e-13)


def test_link_frames(arm, check, rng):
    """Every link frame (rotation and origin) of symgen.kinematics.link_frames vs. the DH product."""
    q_sym, _ = joint_symbols(arm.n)
    frames = link_frames(arm.robot, q_sym)
    entries = [e for rot, org in zip(frames.rotations, frames.origins, strict=True) for e in (*rot, *org)]
    f = se.Lambdify(q_sym, entries, backend="lambda")
    for _ in range(STATES):
        q, _, _ = random_state(rng, arm.robot)
        values = np.asarray(f(q), dtype=float).reshape(arm.n, 12)
        for i, pose in enumerate(dh_fk(arm.robot, q)):
            check("R_i", values[i, :9].reshape(3, 3), pose[:3, :3], 1e-12, 1e-13, f"frame {i + 1}, q={q}")
            check("o_i", values[i, 9:], pose[:3, 3], 1e-12, 1e-13, f"frame {i + 1}, q={q}")


def test_end_effector_point(arm, check, rng):
    """With the task replaced by the bare point (ee_x, ee_y, ee_z), x is the end-effector position."""
    x = arm.point_fn("x")
    for _ in range(STATES):
        q, qd, _ = random_state(rng, arm.robot)
        check("ee", x(q, qd).ravel(), end_effector(arm.robot, q), 1e-12, 1e-13, f"q={q}")


def test_xbar(arm, check, rng):
    """x̄ = [task; subtasks] vs. the file's expressions evaluated (SymPy) at the oracle's end-effector point."""
    assert arm.model.xbar.rows == arm.n == arm.task.rows
    xbar = arm.fn("xbar")
    for _ in range(STATES):
        q, qd, _ = random_state(rng, arm.robot)
        check("xbar", xbar(q, qd).ravel(), arm.task(q), 1e-12, 1e-13, f"q={q}")


def test_jbar_finite_differences(arm, check, rng):
    """J̄ vs. central finite differences (4th order) of the oracle x̄."""
    jbar = arm.fn("Jbar")
    assert jbar(np.zeros(arm.n), np.zeros(arm.n)).shape == (arm.n, arm.n)
    for _ in range(STATES):
        q, qd, _ = random_state(rng, arm.robot)
        check("Jbar", jbar(q, qd), numeric_jacobian(arm.task, q), 1e-8, 1e-10, f"q={q}")


def test_geometric_jbar_finite_differences(arm, check, rng):
    """The geometric J̄ (a_i × (p − o_i), (a_i × R)_jk, E⁻¹ a_i: the graph the generated code may
    print instead of ∂x̄/∂q) vs. central finite differences of the oracle x̄."""
    q, qd = joint_symbols(arm.n)
    frames = link_frames(arm.robot, list(q))
    jbar = symgen.numeric.lambdify(list(q), geometric_extended_jacobian(arm.robot, frames, list(q)))
    for _ in range(STATES):
        qv, _, _ = random_state(rng, arm.robot)
        got = np.asarray(jbar(*qv), dtype=float).reshape(arm.n, arm.n)
        check("Jbar_geometric", got, numeric_jacobian(arm.task, qv), 1e-8, 1e-10, f"q={qv}")


def test_jbar_dot_finite_differences(arm, check, rng):
    """J̄̇(q, q̇) vs. d/dh J̄(q + h q̇) at h = 0 (central differences)."""
    jbar, jbar_dot = arm.fn("Jbar"), arm.fn("Jbar_dot")
    for _ in range(STATES):
        q, qd, _ = random_state(rng, arm.robot)
        reference = central_difference(lambda x, qd=qd: jbar(x, qd), q, qd)
        check("Jbardot", jbar_dot(q, qd), reference, 1e-8, 1e-10, f"q={q}, qd={qd}")


def test_point_jacobian_against_pinocchio(arm, check, rng):
    """Task = end-effector point: J̄ = Pinocchio's frame Jacobian, J̄̇ q̇ = the point's classical acceleration."""
    model, data = arm.pin
    ee = model.getFrameId("ee")
    jbar, jbar_dot = arm.point_fn("Jbar"), arm.point_fn("Jbar_dot")
    for _ in range(STATES):
        q, qd, _ = random_state(rng, arm.robot)
        jacobian = pin.computeFrameJacobian(model, data, q, ee, pin.LOCAL_WORLD_ALIGNED)[:3]
        check("J pin", jbar(q, qd), jacobian, 1e-12, 1e-13, f"q={q}")
        pin.forwardKinematics(model, data, q, qd, np.zeros(arm.n))
        pin.updateFramePlacements(model, data)
        accel = pin.getFrameClassicalAcceleration(model, data, ee, pin.LOCAL_WORLD_ALIGNED).linear
        check("Jdqd pin", jbar_dot(q, qd) @ qd, accel, 1e-12, 1e-13, f"q={q}, qd={qd}")
