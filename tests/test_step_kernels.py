"""The step's generated parts against the public functions they replace inside `<name>_step`:
step_kinematics = kinematics' x̄, J̄ plus NumPy's sin, cos of the revolute joints; step_rates =
kinematics' J̄̇ times q̇_r (from step_kinematics' frame data, without J̄̇); step_dynamics =
Ybar·φ and Ybarᵀ(q̇_r − q̇) with Ybar from the C (a regressor formed entry by entry, while
step_dynamics folds φ into the wrenches and forms Ȳᵀr by virtual work)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from ccode import GENERATED, committed_library
from conftest import shipped_robot_paths

import symgen

SHIPPED = [p.stem for p in shipped_robot_paths()]


@pytest.mark.parametrize("name", SHIPPED)
def test_step_kernels_match_the_public_functions(name: str, tmp_path: Path):
    c = committed_library(name, tmp_path)
    robot = symgen.load_robot(GENERATED.parent / "robots" / f"{name}.yaml")
    revolute = [i for i, j in enumerate(robot.joints) if j.type == "revolute"] or [0]
    rng = np.random.default_rng(5)
    phi0 = np.array([b["nominal"] for b in c.meta["parameters"]])
    for _ in range(20):
        q, qd, qr_d, qr_dd = rng.uniform(-3, 3, c.n), rng.normal(size=c.n), rng.normal(size=c.n), rng.normal(size=c.n)
        phi = phi0 * rng.uniform(0.5, 1.5, c.p)
        xbar, jbar, sincos, *frame = c("step_kinematics", q)
        kin_xbar, kin_jbar, kin_jbar_dot = c("kinematics", q, qd)
        for got, expected in ((xbar, kin_xbar), (jbar, kin_jbar)):
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13 * max(1.0, np.abs(expected).max()))
        np.testing.assert_allclose(sincos, np.ravel([(np.sin(q[i]), np.cos(q[i])) for i in revolute]), atol=1e-15)
        (rates,) = c("step_rates", sincos, q, *frame, qd, qr_d)
        expected = kin_jbar_dot.reshape(c.n, c.n) @ qr_d
        np.testing.assert_allclose(rates, expected, rtol=0, atol=1e-12 * max(1.0, np.abs(expected).max()))
        ybar_phi, ybar_t_r = c("step_dynamics", sincos, q, qd, qr_d, qr_dd, phi)
        (ybar,) = c("Ybar", q, qd, qr_d, qr_dd)
        ybar = ybar.reshape(c.n, c.p)
        for got, expected in ((ybar_phi, ybar @ phi), (ybar_t_r, ybar.T @ (qr_d - qd))):
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-11 * max(1.0, np.abs(expected).max()))


def _random_arm(tmp_path: Path, n: int) -> Path:
    import yaml
    from oracles import random_arm_data

    data = random_arm_data(np.random.default_rng([3, n]), n, "standard")
    data["subtasks"] = [{"name": f"s{k}", "expr": f"q{k}"} for k in range(4, n + 1)]
    path = tmp_path / f"random{n}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize(("arm", "form"), [("panda_pose", "differentiated"), ("panda_pose", "geometric"),
                                           ("panda", "geometric"), ("random12", "differentiated"),
                                           ("random12", "geometric")])
def test_forward_mode_jbar_dot_is_the_time_derivative_of_jbar(arm: str, form: str, tmp_path: Path):
    """The tangent-pass graphs (`task_graph.TaskDerivatives`, on either form of J̄; the geometric one is
    the only form above 10 joints): J̄ equals the symbolic ∂x̄/∂q (itself checked against finite
    differences in test_kinematics.py) and J̄̇ equals central differences of J̄ along q̇,
    J̄̇(q, q̇) ≈ (J̄(q + h q̇) − J̄(q − h q̇)) / 2h."""
    import casadi as ca

    from symgen.codegen.task_graph import TaskDerivatives
    from symgen.derivation import Derivation

    path = _random_arm(tmp_path, 12) if arm == "random12" else GENERATED.parent / "robots" / f"{arm}.yaml"
    derivation = Derivation(symgen.load_robot(path))
    graphs = TaskDerivatives(derivation, reference=None).graphs(form)
    symbolic = derivation.function("Jbar")
    jbar = ca.Function("jbar", [graphs["q"]], [graphs["Jbar"]])
    jbar_dot = ca.Function("jbar_dot", [graphs["q"], graphs["qd"]], [graphs["Jbar_dot"]])
    n, rng, h = graphs["q"].numel(), np.random.default_rng(9), 1e-5
    for _ in range(5):
        q, qd = rng.uniform(-2, 2, n), rng.normal(size=n)
        np.testing.assert_allclose(np.array(jbar(q)).reshape(n, n), symbolic(q, qd), rtol=0, atol=1e-12)
        central = (np.array(jbar(q + h * qd)) - np.array(jbar(q - h * qd))) / (2 * h)
        got = np.array(jbar_dot(q, qd))
        np.testing.assert_allclose(got, central, rtol=0, atol=1e-7 * max(1.0, np.abs(central).max()))
