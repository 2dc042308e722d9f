"""The drive train (issue 14): armature, Coulomb friction and motor-side torque limits.

Oracles: Pinocchio with ``model.armature`` set here from the raw YAML values (not from symgen's
parsed `Link`) and the friction F_v q̇ + F_c sgn(q̇) added on the oracle side; the rank of Pinocchio's
joint-torque regressor extended by armature and friction columns; the generated C called through
ctypes at q̇ = 0 exactly and at ±tiny q̇; the fault harness of tests/test_fault_injection.py.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from ccode import GENERATED, REPO_ROOT, have
from oracles import random_arm_data, random_state

import symgen
from symgen import plant
from symgen.checks import check_robot
from symgen.codegen.cmodule import load_module
from symgen.derivation import Derivation
from symgen.dynamics.rnea import rnea_regressor
from symgen.numeric import lambdify
from symgen.parameters import parameterize, regressor_symbols

DRIVE = REPO_ROOT / "robots" / "planar3_drive.yaml"


def with_drive(data: dict, rng: np.random.Generator) -> dict:
    """Random drive data on every link: armature or rotor_inertia·gear_ratio², Coulomb on most."""
    for i, link in enumerate(data["links"]):
        if i % 2 == 0:
            link["armature"] = float(rng.uniform(0.01, 0.5))
        else:
            link["rotor_inertia"], link["gear_ratio"] = float(rng.uniform(1e-6, 1e-4)), float(rng.uniform(5, 150))
        if rng.random() < 0.8:
            link["coulomb"] = float(rng.uniform(0.05, 1.0))
    return data


def drive_arm(rng: np.random.Generator, n: int, convention: str) -> tuple[symgen.Robot, dict]:
    data = with_drive(random_arm_data(rng, n, convention), rng)
    path = Path(tempfile.mkdtemp(prefix="symgen_drive_")) / f"drive_{convention}_{n}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return symgen.load_robot(path), data


def raw_vectors(data: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(armature, viscous, Coulomb) straight from the YAML mapping, with I_a = I_m·N²."""
    armature = [link.get("armature", link.get("rotor_inertia", 0.0) * link.get("gear_ratio", 0.0) ** 2)
                for link in data["links"]]
    viscous = [link.get("viscous", 0.0) for link in data["links"]]
    coulomb = [link.get("coulomb", 0.0) for link in data["links"]]
    return np.array(armature, dtype=float), np.array(viscous, dtype=float), np.array(coulomb, dtype=float)


def oracle(robot: symgen.Robot, data: dict) -> tuple[pin.Model, pin.Data, np.ndarray, np.ndarray]:
    """Pinocchio with the armature set here; returns (model, data, F_v, F_c)."""
    model = plant.pinocchio_model(robot)
    armature, viscous, coulomb = raw_vectors(data)
    np.testing.assert_allclose(model.armature, armature, rtol=1e-15)  # the plant's builder agrees
    model.armature = armature
    return model, model.createData(), viscous, coulomb


def drive_data(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


ARMS = [(3, "standard", 1), (4, "modified", 2), (5, "standard", 3), (3, "modified", 4)]


@pytest.mark.parametrize(("n", "convention", "seed"), ARMS)
def test_model_matches_pinocchio_with_armature_and_friction(n: int, convention: str, seed: int):
    """M, G and τ = M q̈ + Vm q̇ + G + F_v q̇ + F_c sgn(q̇) of the Lagrangian derivation and of the
    Newton–Euler regressor (Y_std·φ_std, what the C prints) against Pinocchio, ≤ 1e-10 relative."""
    rng = np.random.default_rng(seed)
    robot, data = drive_arm(rng, n, convention)
    model, pdata, fv, fc = oracle(robot, data)
    derived = symgen.derive(robot)
    mass, gravity, coriolis, friction = (derived.function(k) for k in ("M", "G", "Vm", "F"))
    qdd_s = regressor_symbols(n)["qdd"]
    y_std = lambdify(list(derived.q) + list(derived.qd) + qdd_s,
                     rnea_regressor(robot, derived.q, derived.qd, derived.qd, qdd_s))
    phi_std = np.array([float(v) for v in parameterize(robot).standard_nominal])
    for _ in range(20):
        q, qd, qdd = random_state(rng, robot)
        m_ref = pin.crba(model, pdata, q)
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        tau_ref = pin.rnea(model, pdata, q, qd, qdd) + fv * qd + fc * np.sign(qd)
        g_ref = pin.computeGeneralizedGravity(model, pdata, q)
        m = mass(q, qd)
        tau = m @ qdd + coriolis(q, qd) @ qd + gravity(q, qd).ravel() + friction(q, qd).ravel()
        scale = max(np.abs(tau_ref).max(), 1.0)
        assert np.abs(m - m_ref).max() <= 1e-10 * np.abs(m_ref).max()
        assert np.abs(gravity(q, qd).ravel() - g_ref).max() <= 1e-10 * max(np.abs(g_ref).max(), 1.0)
        assert np.abs(tau - tau_ref).max() <= 1e-10 * scale
        assert np.abs(y_std(q, qd, qdd) @ phi_std - tau_ref).max() <= 1e-10 * scale


def test_lagrangian_over_stacked_states_matches_pinocchio_and_the_per_state_calls():
    """The energy model's batched M, G, Ṁ, Vm and Ȳ_std (verification's references: N states in one
    call) against Pinocchio at each state, and equal to the one-state calls: crba (with armature),
    computeGeneralizedGravity, Ṁ = C + Cᵀ of computeCoriolisMatrix, τ = M q̈ + Vm q̇ + G + friction
    = rnea + friction, and Ȳ_std φ_std = τ."""
    rng = np.random.default_rng(7)
    robot, data = drive_arm(rng, 4, "modified")
    model, pdata, fv, fc = oracle(robot, data)
    derivation = Derivation(robot)
    phi_std = np.array([float(v) for v in parameterize(robot).standard_nominal])
    states = [random_state(rng, robot) for _ in range(12)]
    q, qd, qdd = (np.array(column) for column in zip(*states, strict=True))
    stacked = {name: derivation.lagrangian_dynamics(name, q, qd, phi_std) for name in ("M", "G", "Mdot", "Vm")}
    regressor = derivation.lagrangian_standard(q, qd, qd, qdd)
    assert regressor.shape == (len(q), robot.n, len(phi_std))
    for k in range(len(q)):
        m_ref = pin.crba(model, pdata, q[k])
        m_ref = np.triu(m_ref) + np.triu(m_ref, 1).T
        g_ref = pin.computeGeneralizedGravity(model, pdata, q[k])
        c_ref = pin.computeCoriolisMatrix(model, pdata, q[k], qd[k])
        tau_ref = pin.rnea(model, pdata, q[k], qd[k], qdd[k]) + fv * qd[k] + fc * np.sign(qd[k])
        tau = stacked["M"][k] @ qdd[k] + stacked["Vm"][k] @ qd[k] + stacked["G"][k] + fv * qd[k] + fc * np.sign(qd[k])
        scale = max(np.abs(tau_ref).max(), 1.0)
        assert np.abs(stacked["M"][k] - m_ref).max() <= 1e-10 * np.abs(m_ref).max()
        assert np.abs(stacked["G"][k] - g_ref).max() <= 1e-10 * max(np.abs(g_ref).max(), 1.0)
        assert np.abs(stacked["Mdot"][k] - c_ref - c_ref.T).max() <= 1e-10 * max(np.abs(c_ref).max(), 1.0)
        assert np.abs(tau - tau_ref).max() <= 1e-10 * scale
        assert np.abs(regressor[k] @ phi_std - tau_ref).max() <= 1e-10 * scale
        for name, values in stacked.items():  # one state alone: the same numbers to rounding
            single = derivation.lagrangian_dynamics(name, q[k], qd[k], phi_std)
            assert np.allclose(single, values[k], rtol=0, atol=1e-14 * max(np.abs(values).max(), 1.0))
        single = derivation.lagrangian_standard(q[k], qd[k], qd[k], qdd[k])
        assert np.allclose(single, regressor[k], rtol=0, atol=1e-14 * np.abs(regressor).max())


def pinocchio_regressor_rank(robot: symgen.Robot, data: dict, rng: np.random.Generator) -> int:
    """Rank of Pinocchio's joint-torque regressor stacked over random states, extended per modelled
    joint by the columns q̈_i (armature), q̇_i (viscous) and sgn(q̇_i) (Coulomb)."""
    model = plant.pinocchio_model(robot)
    model.armature = np.zeros(robot.n)  # armature enters through its own column here
    pdata = model.createData()
    links, blocks = data["links"], []
    for _ in range(6 * robot.n + 10):
        q, qd, qdd = random_state(rng, robot)
        extra = []
        for i, link in enumerate(links):
            unit = np.eye(robot.n)[:, i]
            if "armature" in link or "rotor_inertia" in link:
                extra.append(unit * qdd[i])
            if "viscous" in link:
                extra.append(unit * qd[i])
            if "coulomb" in link:
                extra.append(unit * np.sign(qd[i]))
        rows = pin.computeJointTorqueRegressor(model, pdata, q, qd, qdd)
        blocks.append(np.column_stack([rows, *extra]) if extra else rows)
    stacked = np.vstack(blocks)
    singular = np.linalg.svd(stacked, compute_uv=False)
    return int((singular > 1e-9 * singular[0]).sum())


@pytest.mark.parametrize(("n", "convention", "seed"), ARMS)
def test_base_parameter_count_is_the_extended_pinocchio_rank(n: int, convention: str, seed: int):
    rng = np.random.default_rng(100 + seed)
    robot, data = drive_arm(rng, n, convention)
    assert parameterize(robot).p == pinocchio_regressor_rank(robot, data, rng)


def test_shipped_drive_arm_matches_pinocchio_and_its_rank():
    robot, data = symgen.load_robot(DRIVE), drive_data(DRIVE)
    assert all(link.armature is not None for link in robot.links)
    rng = np.random.default_rng(5)
    assert parameterize(robot).p == pinocchio_regressor_rank(robot, data, rng)
    model, pdata, fv, fc = oracle(robot, data)
    derived = symgen.derive(robot)
    mass, friction = derived.function("M"), derived.function("F")
    for _ in range(10):
        q, qd, _ = random_state(rng, robot)
        m_ref = pin.crba(model, pdata, q)
        np.testing.assert_allclose(mass(q, qd), np.triu(m_ref) + np.triu(m_ref, 1).T, rtol=0, atol=1e-12)
        np.testing.assert_allclose(friction(q, qd).ravel(), fv * qd + fc * np.sign(qd), rtol=0, atol=1e-15)


def test_armature_groups_with_zz_exactly():
    """Joint 1 turns about z0 ∥ z1: its armature column is ZZ1's, so ZZ1R = ZZ1 + IA1 + ... exactly;
    the armatures of joints 2 and 3 are identifiable on their own."""
    params = parameterize(symgen.load_robot(DRIVE))
    by_name = {b.name: str(b.expression) for b in params.base}
    assert "IA1" in by_name["ZZ1R"].split(" + ")
    assert "IA2" in by_name and "IA3" in by_name
    assert by_name["IA2"] == "IA2"


def test_property2_still_proved():
    findings = {f.check: f for f in check_robot(symgen.load_robot(DRIVE), samples=50)}
    assert findings["property2"].status == "pass"
    assert "holds exactly" in findings["property2"].message


# -- the generated C at q̇ = 0 and around it -----------------------------------------------------
@pytest.fixture(scope="module")
def drive_c():  # noqa: ANN201 - symgen.load's module
    return symgen.load(GENERATED / "planar3_drive")


def test_joint_side_limits_from_motor_side(drive_c):  # noqa: ANN001
    data = drive_data(DRIVE)
    expected = [link["efficiency"] * link["gear_ratio"] * link["motor_torque_limit"] for link in data["links"]]
    state = drive_c.init()
    assert int(state.limit_torque) == 1
    np.testing.assert_allclose(np.array(state.tau_max[:]), expected, rtol=1e-15)
    settings = Derivation(symgen.load_robot(DRIVE)).controller
    np.testing.assert_allclose(settings.torque_limit, expected, rtol=1e-15)


def test_stricter_controller_limit_wins(tmp_path: Path):
    text = DRIVE.read_text().replace("controller:\n", "controller:\n  torque_limit: [null, 0.5, 100]\n", 1)
    path = tmp_path / "drive.yaml"
    path.write_text(text)
    data = drive_data(DRIVE)
    motor = [link["efficiency"] * link["gear_ratio"] * link["motor_torque_limit"] for link in data["links"]]
    settings = Derivation(symgen.load_robot(path)).controller
    np.testing.assert_allclose(settings.torque_limit, [motor[0], min(0.5, motor[1]), min(100, motor[2])])


def test_motor_limit_without_gear_is_refused(tmp_path: Path):
    path = tmp_path / "x.yaml"
    data = drive_data(DRIVE)
    del data["links"][1]["gear_ratio"]
    data["links"][1].pop("rotor_inertia")
    data["links"][1]["armature"] = 0.01
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(symgen.errors.RobotFileError, match=r"links\[1\]\.motor_torque_limit: .*needs gear_ratio"):
        symgen.load_robot(path)


TINY = (0.0, -0.0, 5e-324, -5e-324, 1e-300, -1e-300, 1e-12, -1e-12)


@pytest.mark.parametrize("tiny", TINY)
def test_coulomb_column_at_rest_and_tiny_velocity(drive_c, tiny: float):  # noqa: ANN001
    """Ȳ's Coulomb columns are sgn(q̇_r) of the reference velocity (docs/gains.md): exactly 0 at q̇_r = ±0,
    ±1 for any nonzero q̇_r (the smallest subnormal included), in the C, the generated Python and the
    NumPy reference alike, whatever the measured q̇ (here 1)."""
    robot = symgen.load_robot(DRIVE)
    derivation = Derivation(robot)
    params = derivation.parameterization
    python = load_module(GENERATED / "planar3_drive" / "planar3_drive.py", "_drive_py")
    columns = {name: k for k, name in enumerate(params.names) if name.startswith("FC")}
    assert len(columns) == 3
    q = np.array([0.1, 1.2, 0.9])
    qr_d = np.full(3, tiny)
    args = (q, np.ones(3), qr_d, np.ones(3))
    ybar_c = np.asarray(drive_c.call("Ybar", *args)[0]).reshape(3, params.p)
    ybar_py = np.asarray(python.ybar(*args)).reshape(3, params.p)
    ybar_ref = derivation.lagrangian_standard(*args)[:, params.kept_columns]
    expected = 0.0 if tiny == 0 else math.copysign(1.0, tiny)
    for joint, k in enumerate(columns.values()):
        for ybar in (ybar_c, ybar_py, ybar_ref):
            assert np.isfinite(ybar).all()
            assert ybar[joint, k] == expected


@pytest.mark.parametrize("tiny", TINY)
def test_step_at_rest_and_tiny_velocity(drive_c, tiny: float):  # noqa: ANN001
    """The step at q̇ = 0 and ±tiny: status OK, τ finite and equal to the NumPy reference step."""
    from symgen.controller import KinematicsFunctions, reference_step

    robot = symgen.load_robot(DRIVE)
    derivation = Derivation(robot)
    settings, n, p = derivation.controller, robot.n, derivation.parameterization.p
    xbar, jbar = derivation.function("xbar"), derivation.function("Jbar")
    kept = derivation.parameterization.kept_columns
    f = KinematicsFunctions(  # the Lagrangian side: no CasADi, no generated code
        xbar=lambda q: xbar(q, np.zeros(n)).ravel(), Jbar=lambda q: jbar(q, np.zeros(n)),
        Jbar_dot=derivation.function("Jbar_dot"),
        Ybar=lambda q, qd, a, b: derivation.lagrangian_standard(q, qd, a, b)[:, kept])
    q, qd = np.array([0.0, math.pi / 2, math.pi / 3]), np.full(n, tiny)
    xd = f.xbar(q) + 1e-3
    zero = np.zeros(n)
    tau_ref, phi_ref = reference_step(f, settings, settings.phi0, q, qd, xd, zero, zero)
    state = drive_c.init()
    status, tau = drive_c.step(state, q, qd, xd, zero, zero)
    assert status == 0
    assert np.isfinite(tau).all() and np.isfinite(np.array(state.phi[:])).all()
    np.testing.assert_allclose(tau, tau_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(np.array(state.phi[:p]), phi_ref, rtol=1e-10, atol=1e-15)


def test_plant_uses_armature_and_coulomb():
    """The plant's q̈ satisfies symgen's (M + diag(I_a)) q̈ + Vm q̇ + F_v q̇ + F_c sgn(q̇) = τ."""
    robot = symgen.load_robot(DRIVE)
    simulated, derived = plant.Plant(robot), symgen.derive(robot)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd, _ = random_state(rng, robot)
        tau = rng.normal(size=3)
        qdd = simulated.acceleration(q, qd, tau)
        lhs = (derived.function("M")(q, qd) @ qdd + derived.function("Vm")(q, qd) @ qd
               + derived.function("F")(q, qd).ravel())
        np.testing.assert_allclose(lhs, tau, rtol=0, atol=1e-10)


@pytest.mark.skipif(not have("gcc"), reason="gcc is needed for the fault harness")
@pytest.mark.toolchain
def test_fault_harness_on_drive_arm(tmp_path: Path):
    """The sanitized fault harness (NaN, ±Inf, tiny, huge, singular inputs, q̇ among them) on the
    drive arm: no sanitizer report, no rule violated, every status code seen."""
    from harness import SANITIZE, build, check_counts, run_harness

    binary = build(GENERATED / "planar3_drive", "planar3_drive", tmp_path / "harness_drive", SANITIZE)
    check_counts(run_harness(binary, "planar3_drive double asan+ubsan"), "planar3_drive")
