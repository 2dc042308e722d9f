"""The Newton–Euler regressors that the generated code prints, against Pinocchio and the Lagrangian.

Y_std(q, q̇, q̈)·φ_std must be Pinocchio's rnea + F_d q̇.  For Ȳ_std(q, q̇, q̇_r, q̈_r) the
oracle uses polarization: the Christoffel Vm(q, q̇)·q̇_r is the symmetric bilinear form of
h(v) = rnea(q, v, 0) − G, so Vm(q, q̇)q̇_r = ¼[h(q̇ + q̇_r) − h(q̇ − q̇_r)] from Pinocchio alone.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import symengine as se
from conftest import ROBOTS_DIR, Arm
from oracles import friction_torque, random_state
from oracles import mass_matrix as mass_matrix_oracle

from symgen.description import joint_symbols
from symgen.dynamics.lagrange import standard_parameter_names
from symgen.dynamics.rnea import rnea_regressor
from symgen.numeric import lambdify
from symgen.parameters import regressor_symbols, standard_nominal_values
from symgen.symbolic import trig_normal_form


def _functions(arm: Arm):  # noqa: ANN202
    n = arm.n
    q, qd = joint_symbols(n)
    sym = regressor_symbols(n)
    ybar = rnea_regressor(arm.robot, q, qd, sym["qr_d"], sym["qr_dd"])
    y = rnea_regressor(arm.robot, q, qd, qd, sym["qdd"])
    phi = np.array([float(v) for v in standard_nominal_values(arm.robot)])
    return (lambdify(list(q) + list(qd) + sym["qdd"], y), lambdify(list(q) + list(qd) + sym["qr_d"] + sym["qr_dd"],
                                                                    ybar), phi)


def test_regressors_match_pinocchio(arm: Arm, rng: np.random.Generator, check):  # noqa: ANN001
    y_fn, ybar_fn, phi = _functions(arm)
    model, data = arm.pin
    for _ in range(10):
        q, qd, qdd = random_state(rng, arm.robot)
        qr_d, qr_dd = rng.normal(size=arm.n), rng.normal(size=arm.n)
        check("NE Y phi", y_fn(q, qd, qdd) @ phi, pin.rnea(model, data, q, qd, qdd) + friction_torque(arm.robot, qd),
              1e-10, 1e-12)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        plus, minus = (pin.rnea(model, data, q, v, np.zeros(arm.n)) for v in (qd + qr_d, qd - qr_d))
        coriolis = (plus - minus) / 4  # polarization of h(v) = rnea(q, v, 0) − G
        # Ȳ's friction columns are at the reference velocity (docs/gains.md, "Friction in Ȳ")
        expected = mass_matrix_oracle(model, data, q) @ qr_dd + coriolis + gravity + friction_torque(arm.robot, qr_d)
        check("NE Ybar phi", ybar_fn(q, qd, qr_d, qr_dd) @ phi, expected, 1e-10, 1e-12)


@pytest.mark.parametrize("name", ["planar3", "scara"])
def test_newton_euler_equals_lagrangian_exactly(name: str):
    """Ȳ_std by Newton–Euler minus Ȳ_std by differentiating the Lagrangian is identically zero."""
    import symgen

    robot = symgen.load_robot(ROBOTS_DIR / f"{name}.yaml")
    n = robot.n
    q, qd = joint_symbols(n)
    sym = regressor_symbols(n)
    model = symgen.derive(robot, symbolic_inertia=True)
    # Eq. (19) differentiated w.r.t. every standard parameter: the Lagrangian Ȳ_std
    # Eq. (19) with its friction at q̇_r (docs/gains.md, "Friction in Ȳ"): F(q̇) with q̇ → q̇_r
    friction = model.F.subs(dict(zip(qd, sym["qr_d"], strict=True)))
    torque = model.M * se.DenseMatrix(sym["qr_dd"]) + model.Vm * se.DenseMatrix(sym["qr_d"]) + model.G + friction
    params = [se.Symbol(name) for name in standard_parameter_names(robot)]
    lagrangian = se.DenseMatrix(n, len(params), [se.diff(torque[i], p) for i in range(n) for p in params])
    newton_euler = rnea_regressor(robot, q, qd, sym["qr_d"], sym["qr_dd"])
    q_sympy = [s._sympy_() for s in q]
    for r in range(n):
        for c in range(lagrangian.cols):
            difference = se.expand(lagrangian[r, c] - newton_euler[r, c])
            assert trig_normal_form(difference._sympy_(), q_sympy) == 0, (r, c)


def test_folded_parameters_match_pinocchio_and_christoffel(arm: Arm, rng: np.random.Generator, check):  # noqa: ANN001
    """M, Vm, G of `dynamics.rnea` (φ folded into the wrenches) with the nominal standard
    parameters: M = crba, Vm q̇ = rnea(q, q̇, 0) − G, G = computeGeneralizedGravity, and Vm equal
    to the Christoffel Vm of the Lagrangian derivation (so Property 2 holds for it)."""
    from oracles import rnea_coriolis_matrix, rnea_mass_matrix

    from symgen.dynamics.rnea import rnea_torques

    n = arm.n
    q, qd = joint_symbols(n)
    phi = [se.sympify(v) for v in standard_nominal_values(arm.robot)]
    zero = [se.Integer(0)] * n
    args = list(q) + list(qd)
    m_fn = lambdify(args, rnea_mass_matrix(arm.robot, q, phi))
    vm_fn = lambdify(args, rnea_coriolis_matrix(arm.robot, q, qd, phi))
    g_fn = lambdify(args, rnea_torques(arm.robot, q, zero, zero, zero, phi))
    model, data = arm.pin
    for _ in range(5):
        qv, qdv, _ = random_state(rng, arm.robot)
        gravity = pin.computeGeneralizedGravity(model, data, qv)
        vm = vm_fn(qv, qdv)
        # the folded wrenches are the links' part: diag(armature) is added per joint by the collector
        # (checked against crba through the generated C, test_generated_code.test_c_matches_pinocchio)
        check("NE M", m_fn(qv, qdv) + np.diag(model.armature), mass_matrix_oracle(model, data, qv), 1e-10, 1e-12)
        check("NE G", g_fn(qv, qdv).ravel(), gravity, 1e-10, 1e-12)
        check("NE Vm qd", vm @ qdv, pin.rnea(model, data, qv, qdv, np.zeros(n)) - gravity, 1e-10, 1e-12)
        check("NE Vm", vm, arm.fn("Vm")(qv, qdv), 1e-10, 1e-12)


def test_link_velocities_are_the_frame_velocities(arm: Arm, rng: np.random.Generator):
    """`link_velocities` (what Ȳᵀr in the step is built on) against finite differences of the NumPy
    link frames: v_k = R_kᵀ d/dε o_k(q + ε r), [ω_k]× = R_kᵀ d/dε R_k(q + ε r)."""
    from oracles import central_difference, dh_fk

    from symgen.dynamics.rnea import link_motions, link_velocities
    from symgen.kinematics import local_transforms

    n = arm.n
    q, qd = joint_symbols(n)
    rates = [se.Symbol(f"r{i}") for i in range(n)]
    local = local_transforms(arm.robot, q)
    velocities = link_velocities(arm.robot, local, rates)
    # the step's form: ω_k handed over as ω(q̇ + r) − ω(q̇) of the symmetrised Newton–Euler pass
    motions = link_motions(arm.robot, q, qd, [a + b for a, b in zip(qd, rates, strict=True)], [0] * n, local=local)
    handed = link_velocities(arm.robot, local, rates, [m.w.v_r - m.w.v for m in motions])
    flat = se.DenseMatrix([e for pair in (velocities, handed) for v, w in pair for e in (*v, *w)])
    fn = lambdify(list(q) + list(qd) + rates, flat)
    for _ in range(5):
        qv, r = rng.uniform(-2, 2, n), rng.normal(size=n)
        both = np.asarray(fn(*qv, *rng.normal(size=n), *r), dtype=float).reshape(2, n, 6)
        got = both[0]
        np.testing.assert_allclose(both[1], got, atol=1e-12)
        poses = dh_fk(arm.robot, qv)
        derivative = central_difference(lambda x: np.stack(dh_fk(arm.robot, x)), qv, r)
        for k, pose in enumerate(poses):
            rot, spin = pose[:3, :3], pose[:3, :3].T @ derivative[k][:3, :3]
            np.testing.assert_allclose(got[k, :3], rot.T @ derivative[k][:3, 3], atol=1e-8)
            np.testing.assert_allclose(got[k, 3:], [spin[2, 1], spin[0, 2], spin[1, 0]], atol=1e-8)


@pytest.mark.parametrize("name", ["planar3", "scara"])
def test_printed_forms_equal_their_values_exactly(name: str):
    """Y, Ȳ and the step's Ȳφ, Ȳᵀr as the code generator converts them (built from `Atoms`, the symbols
    standing for the links' ω, ω̇, a, velocities and Jacobian entries) minus the same built from the
    expressions: with each symbol replaced by what it stands for, identically zero when expanded."""
    import symgen
    from symgen.dynamics.printed_model import base_regressors, step_terms
    from symgen.dynamics.rnea import link_geometry

    robot = symgen.load_robot(ROBOTS_DIR / f"{name}.yaml")
    q, qd = joint_symbols(robot.n)
    sym = regressor_symbols(robot.n)
    geometry = link_geometry(robot, q)
    phi = [se.Symbol(p) for p in standard_parameter_names(robot)]
    columns = list(range(len(phi)))
    staged = [*base_regressors(robot, geometry, q, qd, sym["qdd"], sym["qr_d"], sym["qr_dd"], columns),
              step_terms(robot, geometry, q, qd, sym["qr_d"], sym["qr_dd"], phi, columns)]
    assert all(s.atoms for s in staged)  # the printed forms do use symbols
    for s in staged:
        written = {}  # a symbol's definition may use earlier symbols (the step's wrenches use the motions')
        for symbol, definition in s.atoms.items():
            written[symbol] = definition.subs(written)
        for value, printed in zip(s.values, s.printed, strict=True):
            written_out = printed.subs(written)
            assert all(se.expand(a - b) == 0 for a, b in zip(value, written_out, strict=True))
