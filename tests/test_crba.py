"""The symbolic composite-rigid-body M (symgen/dynamics/crba.py) against Pinocchio's crba and against the
Newton–Euler M it replaced, on every shipped and random arm (both DH conventions, prismatic joints)."""

from __future__ import annotations

import numpy as np
import symengine as se
from conftest import Arm
from oracles import mass_matrix as mass_matrix_oracle
from oracles import random_state, rnea_mass_matrix

from symgen.codegen.collect import phi_symbols
from symgen.derivation import Derivation
from symgen.description import joint_symbols
from symgen.dynamics.crba import crba_mass_matrix
from symgen.dynamics.lagrange import standard_parameter_names
from symgen.kinematics import local_transforms
from symgen.numeric import lambdify
from symgen.parameters import standard_nominal_values


def test_crba_matches_pinocchio(arm: Arm, rng: np.random.Generator, check):  # noqa: ANN001
    """Standard parameters as numbers: M + diag(armature) = pin.crba (upper triangle mirrored)."""
    q, _ = joint_symbols(arm.n)
    phi = [se.sympify(v) for v in standard_nominal_values(arm.robot)]
    m_fn = lambdify(list(q), crba_mass_matrix(arm.robot, phi, local_transforms(arm.robot, q)))
    model, data = arm.pin
    for _ in range(10):
        qv, _, _ = random_state(rng, arm.robot)
        check("CRBA M", m_fn(qv) + np.diag(model.armature), mass_matrix_oracle(model, data, qv), 1e-10, 1e-12)


def test_crba_equals_newton_euler_on_symbolic_parameters(arm: Arm, rng: np.random.Generator, check):  # noqa: ANN001
    """With every standard parameter a symbol (no zero to drop), CRBA and one Newton–Euler pass per
    column give the same M(q, φ_std) at random q and random (not physical) φ_std."""
    robot, (q, _) = arm.robot, joint_symbols(arm.n)
    phi = [se.Symbol(name) for name in standard_parameter_names(robot)]
    local = local_transforms(robot, q)
    args = list(q) + phi
    crba = lambdify(args, crba_mass_matrix(robot, phi, local))
    rnea = lambdify(args, rnea_mass_matrix(robot, q, phi))
    for _ in range(5):
        qv, _, _ = random_state(rng, robot)
        values = rng.normal(size=len(phi))
        check("CRBA M symbolic", crba(qv, values), rnea(qv, values), 1e-10, 1e-12)


def test_crba_on_base_parameters_is_smaller_and_equal():
    """panda: the base-parameter M of the generated code by CRBA has under a third of the operations
    of the Newton–Euler M, and the same values at the nominal base parameters."""
    from conftest import ROBOTS_DIR

    import symgen
    from symgen.codegen.kernel import Array, Kernel, casadi_function
    from symgen.codegen.program import read_program

    robot = symgen.load_robot(ROBOTS_DIR / "panda.yaml")
    derivation = Derivation(robot)
    params = derivation.parameterization
    phi = phi_symbols(params.p)
    phi_std = params.standard_in_base(phi)
    matrices = {"crba": crba_mass_matrix(robot, phi_std, derivation.local),
                "rnea": rnea_mass_matrix(robot, derivation.q, phi_std, derivation.geometry)}
    counts = {}
    for label, matrix in matrices.items():
        kernel = Kernel("M", "", [Array("q", robot.n, 1, ""), Array("phi", params.p, 1, "")],
                        [Array("M", robot.n, robot.n, "")], [derivation.q, phi], [matrix])
        counts[label] = read_program(casadi_function(kernel)).operation_counts()["total"]
    assert counts["crba"] * 3 < counts["rnea"], counts
    args = list(derivation.q) + phi
    crba, rnea = (lambdify(args, m) for m in matrices.values())
    rng = np.random.default_rng(3)
    for _ in range(5):
        qv = rng.uniform(-3, 3, robot.n)
        np.testing.assert_allclose(crba(qv, params.nominal), rnea(qv, params.nominal), rtol=0, atol=1e-12)
