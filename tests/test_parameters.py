"""Linear parameterization: Y·φ_b and Y_std·φ_std against Pinocchio, base count against
the rank of Pinocchio's stacked regressor, Ȳ against M q̈_r + Vm q̇_r + G + F q̇."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import sympy
from conftest import shipped_robot_paths
from oracles import inverse_dynamics, mass_matrix, pinocchio_model, random_arm, random_state

import symgen
from symgen.numeric import lambdify
from symgen.parameters import parameterize, regressor_symbols
from symgen.symbolic import trig_normal_form

SHIPPED = shipped_robot_paths()
STATES = 50


@cache
def parameterization(path: str):
    return parameterize(symgen.load_robot(path))


def regressor_functions(result):
    model = symgen.derive(result.robot)
    sym = regressor_symbols(result.robot.n)
    y = lambdify(list(model.q) + list(model.qd) + sym["qdd"], result.Y)
    y_std = lambdify(list(model.q) + list(model.qd) + sym["qdd"], result.Y_std)
    return y, y_std


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-9))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_regressors_match_pinocchio_rnea(path: Path):
    result = parameterization(str(path))
    robot = result.robot
    y, y_std = regressor_functions(result)
    phi_std = np.array([float(v) for v in result.standard_nominal])
    pmodel, pdata = pinocchio_model(robot)
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(STATES):
        q, qd, qdd = random_state(rng, robot)
        reference = inverse_dynamics(pmodel, pdata, robot, q, qd, qdd)
        worst = max(worst, relative(y(q, qd, qdd) @ result.nominal, reference),
                    relative(y_std(q, qd, qdd) @ phi_std, reference))
    assert worst <= 1e-10


def pinocchio_rank(robot, samples: int = 40) -> int:
    """Numerical rank of Pinocchio's joint-torque regressor stacked over random states."""
    pmodel, pdata = pinocchio_model(robot)
    rng = np.random.default_rng(3)
    armature = [i for i, link in enumerate(robot.links) if link.armature is not None]
    blocks = []
    for _ in range(samples):  # Pinocchio's regressor has no armature: its columns q̈_i are added here
        q, qd, qdd = random_state(rng, robot)
        extra = np.eye(robot.n)[:, armature] * qdd[armature]
        blocks.append(np.column_stack([pin.computeJointTorqueRegressor(pmodel, pdata, q, qd, qdd), extra]))
    stacked = np.vstack(blocks)
    norms = np.linalg.norm(stacked, axis=0)
    active = norms > 1e-12 * norms.max()  # columns of pure rounding noise are no parameters
    sigma = np.linalg.svd(stacked[:, active] / norms[active], compute_uv=False)
    return int(np.sum(sigma > 1e-9 * sigma[0]))


def friction_count(robot) -> int:
    """Viscous and Coulomb columns: one per modelled joint each, each independent of all others."""
    return sum((link.viscous is not None) + (link.coulomb is not None) for link in robot.links)


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_base_count_is_pinocchio_rank_shipped(path: Path):
    result = parameterization(str(path))
    assert result.p == pinocchio_rank(result.robot) + friction_count(result.robot)


@pytest.mark.parametrize("seed", range(8))
def test_base_count_is_pinocchio_rank_random(seed: int, tmp_path: Path):
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(2, 7))
    robot = random_arm(rng, n, ("standard", "modified")[seed % 2], tmp_path)
    result = parameterize(robot)
    assert result.p == pinocchio_rank(robot) + friction_count(robot)
    # and the regressor reproduces the dynamics on this arm too
    y, _ = regressor_functions(result)
    pmodel, pdata = pinocchio_model(robot)
    q, qd, qdd = random_state(rng, robot)
    assert relative(y(q, qd, qdd) @ result.nominal, inverse_dynamics(pmodel, pdata, robot, q, qd, qdd)) <= 1e-9


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_ybar_is_slotine_li_torque(path: Path):
    """Ȳ·φ_b = M q̈_r + Vm(q, q̇) q̇_r + G + F_d q̇ (Eq. 19), M from Pinocchio's crba."""
    result = parameterization(str(path))
    robot = result.robot
    model = symgen.derive(robot)
    sym = regressor_symbols(robot.n)
    ybar = lambdify(list(model.q) + list(model.qd) + sym["qr_d"] + sym["qr_dd"], result.Ybar)
    vm, f = model.function("Vm"), model.function("F")
    pmodel, pdata = pinocchio_model(robot)
    rng = np.random.default_rng(11)
    for _ in range(STATES):
        q, qd, qr_d = random_state(rng, robot)
        qr_dd = rng.normal(size=robot.n)
        # Ȳ's friction columns at q̇_r (docs/gains.md)
        reference = (mass_matrix(pmodel, pdata, q) @ qr_dd + vm(q, qd) @ qr_d
                     + pin.computeGeneralizedGravity(pmodel, pdata, q) + f(q, qr_d).ravel())
        assert relative(ybar(q, qd, qr_d, qr_dd) @ result.nominal, reference) <= 1e-10


def test_planar3_regressor_is_exact_symbolically():
    """For n ≤ 3 the identity Y·φ_b = M q̈ + Vm q̇ + G + F holds exactly (normal form 0)."""
    path = Path(__file__).resolve().parents[1] / "robots" / "planar3.yaml"
    result = parameterization(str(path))
    assert result.exact
    model = symgen.derive(result.robot)
    qdd = regressor_symbols(3)["qdd"]
    import symengine as se

    phi = se.DenseMatrix([se.Integer(0) + se.Rational(*_fraction(b.nominal)) for b in result.base])
    torque = model.M * se.DenseMatrix(qdd) + model.Vm * se.DenseMatrix(model.qd) + model.G + model.F
    phi_std = se.DenseMatrix([se.Rational(*_fraction(v)) for v in result.standard_nominal])
    q = [sympy.Symbol(s.name) for s in model.q]
    for i in range(3):
        assert trig_normal_form((result.Y * phi - torque)[i], q) == 0
        assert trig_normal_form((result.Y_std * phi_std - torque)[i], q) == 0
    # and the identity is not vacuous: a perturbed parameter breaks it
    wrong = se.DenseMatrix(phi)
    wrong[0] = wrong[0] + se.Rational(1, 1000)
    assert trig_normal_form((result.Y * wrong - torque)[0], q) != 0


def _fraction(value: sympy.Expr) -> tuple[int, int]:
    rational = sympy.Rational(value)
    return int(rational.p), int(rational.q)


def test_planar3_base_set_and_known_parameters():
    """Issue text: 7 base parameters (ZZ for link 1; ZZ, MX, MY for links 2 and 3); with the
    off-axis first moments known (zero), 5 remain to be estimated."""
    path = Path(__file__).resolve().parents[1] / "robots" / "planar3.yaml"
    result = parameterization(str(path))
    kinds = sorted(name.rstrip("R").rstrip("0123456789") + name.rstrip("R")[-1] for name in result.names)
    assert kinds == sorted(["ZZ1", "ZZ2", "MX2", "MY2", "ZZ3", "MX3", "MY3"])


def test_known_parameters_split_ybar(tmp_path: Path):
    """Declared known base parameters are left out of the estimate and keep their nominal value."""
    source = Path(__file__).resolve().parents[1] / "robots" / "planar3.yaml"
    text = source.read_text().split("\ncontroller:")[0]  # drop the shipped section, add ours
    path = tmp_path / "planar3_known.yaml"
    path.write_text(text + "\ncontroller:\n  known_parameters: [MY2, MY3]\n")
    result = parameterize(symgen.load_robot(path))
    assert len(result.estimated) == 5
    assert [result.names[i] for i in result.estimated] == ["ZZ1R", "MX2R", "ZZ2R", "MX3R", "ZZ3R"]
    assert {name: float(value) for name, value in result.known.items()} == {"MY2": 0.0, "MY3": 0.0}


def test_params_cli_json_and_paper_constants(capsys: pytest.CaptureFixture[str]):
    """`symgen params --json` for planar3, and the paper's p3..p7 (Sec. 6) recovered from
    symgen's nominal base parameters through the correspondence documented in the README."""
    from symgen.cli import main

    path = Path(__file__).resolve().parents[1] / "robots" / "planar3.yaml"
    assert main(["params", str(path), "--json"]) == 0
    import json

    data = json.loads(capsys.readouterr().out)
    assert data["standard_count"] == 30 and data["base_count"] == 7 and data["exact"]
    value = {row["name"]: row["nominal"] for row in data["base"]}
    length = 0.127
    p6, p7 = length * value["MX2R"], length * value["MX3R"]
    p5 = value["ZZ3R"] + 2 * length * value["MX3R"]
    p4 = value["ZZ2R"] + value["ZZ3R"] + 2 * length * (value["MX2R"] + value["MX3R"])
    p3 = value["ZZ1R"] + p4
    printed = {"p3": 0.0433, "p4": 0.0177, "p5": 0.0017, "p6": 0.0106, "p7": 0.0015}
    for name, got in {"p3": p3, "p4": p4, "p5": p5, "p6": p6, "p7": p7}.items():
        assert abs(got - printed[name]) <= 0.02 * printed[name], name
    assert value["MY2"] == 0 and value["MY3"] == 0


@pytest.mark.parametrize("name", ["planar3_drive", "scara"])
def test_exact_samples_equal_substitution(name: str):
    """The exact rational samples of Y_std (one walk of its graph over all states) equal SymEngine's own
    substitution of each state into the matrix: Coulomb sgn(q̇) (planar3_drive) and a prismatic joint
    (scara) included."""
    import symengine as se

    from symgen.parameters import exact_state, sample_exact

    robot = symgen.load_robot(f"robots/{name}.yaml")
    regressors = parameterization(f"robots/{name}.yaml").regressors
    n, states = robot.n, 4
    rows = sample_exact(regressors.y, regressors.args, robot, np.random.default_rng(3), states)
    rng = np.random.default_rng(3)  # the same draws, in the same order
    expected = []
    for _ in range(states):
        values = exact_state(robot, regressors.args[:n], rng)
        values.update({s: se.Integer(int(rng.integers(-9, 10))) / int(rng.integers(1, 10))
                       for s in regressors.args[n:]})
        block = regressors.y.xreplace(values)
        expected += [[sympy.Rational(str(block[r, c])) for c in range(block.cols)] for r in range(block.rows)]
    assert len(rows) == len(expected) == states * n
    assert [[sympy.Rational(int(x.numerator), int(x.denominator)) for x in row] for row in rows] == expected
    assert any(x != 0 for row in rows for x in row)
