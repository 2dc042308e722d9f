"""Collection step: the functions of the C API as `Kernel`s, each with its CasADi graph.

Kept apart from rendering (as acados does): everything a backend prints comes from the
`Kernel` list built here, so the C and Python backends cannot disagree about what a
function computes, its arguments or their layout (row-major, flattened).  What each kernel
computes comes from the dynamics stage (`dynamics.printed_model`) and the task kinematics; the
graph of the kernels that contain J̄ from `task_graph`.

May import: controller, derivation, dynamics, the modules of its own package.
"""

from __future__ import annotations

import symengine as se

from ..controller import SolvePlan, solve_plan
from ..derivation import Derivation
from ..dynamics.printed_model import base_regressors, bias_forces, printed_dynamics, step_terms
from .kernel import Array, Kernel, casadi_function, substitute_matrices, trig_symbols
from .task_graph import TASK_KERNELS, StepRates, TaskDerivatives, step_rates, step_rates_function


def jbar_solve_plan(kernels: list[Kernel]) -> SolvePlan:
    """`controller.solve_plan` of the symbolic J̄ these kernels print: what the step's solve, its
    printers and the metadata all describe."""
    return solve_plan(next(k.expressions[0] for k in kernels if k.name == "Jbar"))


def jbar_structure(kernels: list[Kernel]) -> tuple[list[list[int]], list[list[int]]]:
    """Per row of J̄, the joints whose entry is not an exact zero, and those whose J̄̇ entry can be
    nonzero (J̄'s entry is not an exact number): every printed form evaluates the others to exactly 0
    (`TaskDerivatives._geometric_jbar`), so the step's products with J̄ and J̄̇ skip them."""
    jbar = next(k.expressions[0] for k in kernels if k.name == "Jbar")
    rows = range(jbar.rows)
    return ([[j for j in range(jbar.cols) if jbar[i, j] != 0] for i in rows],
            [[j for j in range(jbar.cols) if not jbar[i, j].is_Number] for i in rows])


def phi_symbols(p: int) -> list[se.Symbol]:
    return [se.Symbol(f"phi{i + 1}") for i in range(p)]


def collect_kernels(derivation: Derivation) -> list[Kernel]:
    """The generated functions of the C API, in the order they are printed."""
    robot, params = derivation.robot, derivation.parameterization
    n, p = robot.n, params.p
    q, qd, sym = derivation.q, derivation.qd, derivation.regressor_symbols
    phi = phi_symbols(p)
    kin, geometry = derivation.task, derivation.geometry
    y, ybar = base_regressors(robot, geometry, q, qd, sym["qdd"], sym["qr_d"], sym["qr_dd"], params.kept_columns)
    phi_std = params.standard_in_base(phi)
    mass, coriolis, gravity, torque = printed_dynamics(robot, geometry, q, qd, sym["qdd"], phi_std)
    bias = bias_forces(robot, geometry, q, qd, phi_std)
    # Coulomb friction (sgn(q̇), sgn(0) = 0) named where the robot has it; otherwise the docs stay as they were
    friction = "F_d q̇ + F_c sgn(q̇)" if any(link.coulomb is not None for link in robot.links) else "F_d q̇"

    a_q = Array("q", n, 1, "joint positions")
    a_qd = Array("qd", n, 1, "joint velocities")
    a_phi = Array("phi", p, 1, "base parameters")
    a_qdd = Array("qdd", n, 1, "joint accelerations")
    a_qr_d = Array("qr_d", n, 1, "reference velocity q̇_r, Eq. (16)")
    a_qr_dd = Array("qr_dd", n, 1, "reference acceleration q̈_r")

    kernels = [
        Kernel("M", "mass matrix M(q, φ)", [a_q, a_phi], [Array("M", n, n, "M")], [q, phi], [mass]),
        Kernel("Vm", "Coriolis/centripetal matrix from Christoffel symbols (Ṁ − 2Vm skew)",
               [a_q, a_qd, a_phi], [Array("Vm", n, n, "Vm")], [q, qd, phi], [coriolis]),
        Kernel("G", "gravity vector G(q, φ)", [a_q, a_phi], [Array("G", n, 1, "G")], [q, phi], [gravity]),
        Kernel("bias", f"bias forces h = Vm q̇ + G + {friction}: τ at q̈ = 0 (one Newton–Euler pass)",
               [a_q, a_qd, a_phi], [Array("h", n, 1, "h")], [q, qd, phi], [bias]),
        Kernel("tau", f"inverse dynamics τ = M q̈ + Vm q̇ + G + {friction} (recursive Newton–Euler)",
               [a_q, a_qd, a_qdd, a_phi], [Array("tau", n, 1, "tau")], [q, qd, sym["qdd"], phi], [torque]),
        Kernel("Y", f"regressor: Y φ = M q̈ + Vm q̇ + G + {friction}", [a_q, a_qd, a_qdd],
               [Array("Y", n, p, "Y")], [q, qd, sym["qdd"]], y.values, printed=y.printed, atoms=y.atoms),
        Kernel("Ybar", f"regressor of Eq. (19): Ȳ φ = M q̈_r + Vm q̇_r + G + {friction}",
               [a_q, a_qd, a_qr_d, a_qr_dd],
               [Array("Ybar", n, p, "Ybar")], [q, qd, sym["qr_d"], sym["qr_dd"]], ybar.values,
               printed=ybar.printed, atoms=ybar.atoms),
        Kernel("xbar", "extended task coordinates x̄ = [x; y_s]", [a_q], [Array("xbar", n, 1, "xbar")], [q],
               [kin.xbar]),
        Kernel("Jbar", "extended Jacobian J̄ = ∂x̄/∂q", [a_q], [Array("Jbar", n, n, "Jbar")], [q], [kin.Jbar]),
        Kernel("Jbar_dot", "time derivative of J̄", [a_q, a_qd], [Array("Jbar_dot", n, n, "Jbar_dot")], [q, qd],
               [kin.Jbar_dot]),
        Kernel("kinematics", "x̄, J̄ and J̄̇ in one pass (sines and cosines shared)", [a_q, a_qd],
               [Array("xbar", n, 1, "xbar"), Array("Jbar", n, n, "Jbar"), Array("Jbar_dot", n, n, "Jbar_dot")],
               [q, qd], [kin.xbar, kin.Jbar, kin.Jbar_dot]),
    ]
    rates = step_rates(derivation)
    kernels += step_kernels(derivation, phi, rates)
    derivatives = TaskDerivatives(derivation, next(k for k in kernels if k.name == "kinematics"), rates.entries)
    for kernel in kernels:
        if kernel.name in TASK_KERNELS:
            kernel.function = derivatives.function(kernel)
        elif kernel.name == "step_rates" and rates.entries:
            signs = signs_of_frame(kernels, derivatives, rates)
            kernel.function = step_rates_function(derivation, kernel, rates, signs)
        else:
            kernel.function = casadi_function(kernel)
    return kernels


def signs_of_frame(kernels: list[Kernel], derivatives: TaskDerivatives, rates: StepRates) -> tuple[int, ...]:
    """`TaskDerivatives.frame_signs`, written into the symbolic values the verification evaluates: the
    frame data step_kinematics writes, and step_rates reading each flipped entry negated."""
    signs = derivatives.frame_signs()
    if all(sign > 0 for sign in signs):
        return signs
    writer = next(k for k in kernels if k.name == "step_kinematics")
    writer.expressions[3] = se.DenseMatrix([sign * v for sign, v in zip(signs, rates.values, strict=True)])
    reader = next(k for k in kernels if k.name == "step_rates")
    flipped = {s: -s for s, sign in zip(rates.symbols, signs, strict=True) if sign < 0}
    reader.expressions[0] = substitute_matrices([reader.expressions[0]], flipped)[0]
    return signs


def step_kernels(derivation: Derivation, phi: list[se.Symbol], rates: StepRates) -> list[Kernel]:
    """The parts of `step` around the J̄ solves, sharing one sin/cos per joint: x̄, J̄, the sines and
    cosines and the frame data (`task_graph.StepRates`); after the first solve J̄̇ q̇_r from them (no
    n × n J̄̇); then Ȳφ and Ȳᵀ(q̇_r − q̇) (the expressions with sin(q_i), cos(q_i) replaced by the
    inputs; prismatic joints still read q)."""
    n, p = derivation.robot.n, derivation.parameterization.p
    q, qd, sym, kin = derivation.q, derivation.qd, derivation.regressor_symbols, derivation.task
    joints, trig, mapping = trig_symbols(derivation)
    a_trig = Array("sincos", len(trig), 1, "sin(q_i), cos(q_i) of the revolute joints, interleaved")
    a_q, a_qd = Array("q", n, 1, "joint positions"), Array("qd", n, 1, "joint velocities")
    # none where J̄̇ q̇_r is J̄̇ itself times q̇_r (`StepRates`)
    frame = [Array("frame", len(rates.entries), 1, "joint axes, J̄'s point columns, R, E⁻¹")] if rates.entries else []
    params = derivation.parameterization
    terms = step_terms(derivation.robot, derivation.geometry, q, qd, sym["qr_d"], sym["qr_dd"],
                       params.standard_in_base(phi), params.kept_columns)
    # the values, the printed form and the atoms' definitions in one substitution, so that they share
    definitions = se.DenseMatrix(list(terms.atoms.values()))
    values_and_printed = substitute_matrices([*terms.values, *terms.printed, definitions], mapping)
    atoms = dict(zip(terms.atoms, values_and_printed[4], strict=True))
    values = se.DenseMatrix([f(q[i]) for i in joints for f in (se.sin, se.cos)])
    return [
        Kernel("step_kinematics", "x̄, J̄, the sines and cosines and the frame data the later parts read", [a_q],
               [Array("xbar", n, 1, "xbar"), Array("Jbar", n, n, "Jbar"), a_trig, *frame], [q],
               [kin.xbar, kin.Jbar, values, *([rates.values] if frame else [])]),
        Kernel("step_rates", "J̄̇ q̇_r of the second solve (the derivative of Eq. 16), J̄̇ not formed",
               [a_trig, a_q, *frame, a_qd, Array("qr_d", n, 1, "q̇_r")], [Array("Jbar_dot_qr_d", n, 1, "J̄̇ q̇_r")],
               [trig, q, *([list(rates.symbols)] if frame else []), qd, sym["qr_d"]], [rates.value]),
        Kernel("step_dynamics", "Ȳ φ and Ȳᵀ (q̇_r − q̇) of Eqs. (19)-(21), Ȳ not formed; sincos from step_kinematics",
               [a_trig, a_q, a_qd, Array("qr_d", n, 1, "q̇_r"), Array("qr_dd", n, 1, "q̈_r"),
                Array("phi", p, 1, "base parameters")],
               [Array("Ybar_phi", n, 1, "Ȳ φ"), Array("Ybar_T_r", p, 1, "Ȳᵀ (q̇_r − q̇)")],
               [trig, q, qd, sym["qr_d"], sym["qr_dd"], phi], values_and_printed[:2],
               printed=values_and_printed[2:4], atoms=atoms),
    ]
