"""The symbolic composite-rigid-body M (symgen/dynamics/crba.py) against Pinocchio's crba and against the
Newton–Euler M it replaced, and the composite Christoffel Vm against Pinocchio's computeCoriolisMatrix, the
Lagrangian's Christoffel Vm and the Newton–Euler Vm it replaced, on every shipped and random arm (both DH
conventions, prismatic joints)."""

from __future__ import annotations

import numpy as np
import pytest
import symengine as se
from conftest import Arm
from oracles import mass_matrix as mass_matrix_oracle
from oracles import random_state, rnea_coriolis_matrix, rnea_mass_matrix

from symgen.codegen.collect import phi_symbols
from symgen.derivation import Derivation
from symgen.description import joint_symbols
from symgen.dynamics.crba import christoffel_coriolis_matrix, crba_mass_matrix
from symgen.dynamics.lagrange import standard_parameter_names
from symgen.dynamics.rnea import link_velocities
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


def composite_vm(robot, q: list, qd: list, phi: list) -> se.DenseMatrix:  # noqa: ANN001
    local = local_transforms(robot, q)
    return christoffel_coriolis_matrix(robot, phi, local, link_velocities(robot, local, list(qd)))


def test_composite_vm_matches_pinocchio(arm: Arm, rng: np.random.Generator, check):  # noqa: ANN001
    """Standard parameters as numbers: the composite Vm is Pinocchio's computeCoriolisMatrix, the
    Christoffel-consistent factorisation, matrix against matrix (not only Vm q̇).  (Against the
    Lagrangian's Christoffel Vm: `generate`'s verification, Vm_vs_derived.)"""
    import pinocchio as pin

    q, qd = joint_symbols(arm.n)
    phi = [se.sympify(v) for v in standard_nominal_values(arm.robot)]
    vm_fn = lambdify(list(q) + list(qd), composite_vm(arm.robot, q, qd, phi))
    model, data = arm.pin
    for _ in range(5):
        qv, qdv, _ = random_state(rng, arm.robot)
        vm = vm_fn(qv, qdv)
        check("composite Vm", vm, pin.computeCoriolisMatrix(model, data, qv, qdv), 1e-10, 1e-12)


@pytest.mark.parametrize("arm", ["shipped-puma560", "random-standard-4", "random-modified-5"], indirect=True)
def test_composite_vm_equals_newton_euler_on_symbolic_parameters(arm: Arm, rng: np.random.Generator,
                                                                 check):  # noqa: ANN001
    """With every standard parameter a symbol, the composite sweep and the symmetrised Newton–Euler
    pass per column give the same Vm(q, q̇, φ_std) at random states and random (not physical) φ_std."""
    robot, (q, qd) = arm.robot, joint_symbols(arm.n)
    phi = [se.Symbol(name) for name in standard_parameter_names(robot)]
    args = list(q) + list(qd) + phi
    composite = lambdify(args, composite_vm(robot, q, qd, phi))
    rnea = lambdify(args, rnea_coriolis_matrix(robot, q, qd, phi))
    for _ in range(3):
        qv, qdv, _ = random_state(rng, robot)
        values = rng.normal(size=len(phi))
        check("composite Vm symbolic", composite(qv, qdv, values), rnea(qv, qdv, values), 1e-10, 1e-12)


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


@pytest.mark.parametrize("name", ["planar3", "scara"])
def test_composite_vm_equals_christoffel_exactly(name: str):
    """With every standard parameter a symbol, the composite Vm minus the Lagrangian's Christoffel Vm
    (Model.Vm, from the symbols of the first kind) is identically zero: the same matrix, not only the same Vm q̇."""
    from conftest import ROBOTS_DIR

    import symgen
    from symgen.symbolic import trig_normal_form

    robot = symgen.load_robot(ROBOTS_DIR / f"{name}.yaml")
    q, qd = joint_symbols(robot.n)
    model = symgen.derive(robot, symbolic_inertia=True)
    phi = [se.Symbol(name) for name in standard_parameter_names(robot)]
    composite = composite_vm(robot, q, qd, phi)
    q_sympy = [s._sympy_() for s in q]
    for r in range(robot.n):
        for c in range(robot.n):
            difference = se.expand(composite[r, c] - model.Vm[r, c])
            assert trig_normal_form(difference._sympy_(), q_sympy) == 0, (r, c)
