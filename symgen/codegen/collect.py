"""Collection step: the symbolic model turned into CasADi functions, one per generated function.

Kept apart from rendering (as acados does): everything a backend prints comes from the
`Kernel` list built here, so the C and Python backends cannot disagree about what a
function computes, its arguments or their layout (row-major, flattened).

May import: controller, crba, derivation, dynamics, kinematics, newton_euler, parameters, the modules of its own
package.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import symengine as se

from ..controller import SolvePlan, solve_plan
from ..crba import crba_mass_matrix
from ..derivation import Derivation
from ..dynamics import joint_parameter_values
from ..kinematics import pose_geometry, pose_name_rates, pose_name_values, task_partials
from ..newton_euler import (
    link_motions,
    link_velocities,
    link_wrench_columns,
    rnea_coriolis_matrix,
    rnea_regressor,
    rnea_torques,
)
from ..parameters import Parameterization
from .casadi_graph import substitute, to_casadi
from .program import read_program


@dataclass(frozen=True)
class Array:
    """A function argument or result: a name, its shape and what it holds."""

    name: str
    rows: int
    cols: int
    doc: str

    @property
    def size(self) -> int:
        return self.rows * self.cols


@dataclass
class Kernel:
    """One generated function: its arrays, the symbolic outputs and their CasADi graph."""

    name: str
    doc: str
    inputs: list[Array]
    outputs: list[Array]
    symbols: list[list[se.Symbol]]  # per input, its scalar symbols in order
    expressions: list[se.DenseMatrix]  # per output, the symbolic value
    function: ca.Function | None = None

    @property
    def python_name(self) -> str:
        """The Python module's name for it: the C name without prefix, in snake_case."""
        return self.name.lower()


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


def base_regressors(derivation: Derivation) -> tuple[se.DenseMatrix, se.DenseMatrix]:
    """Y(q, q̇, q̈) and Ȳ(q, q̇, q̇_r, q̈_r) in the base parameters, by Newton–Euler.

    The base parameters keep one standard parameter each and fold the others into it, so
    their regressor columns are the kept standard columns (as in `parameterize`).  These
    equal `params.Y`, `params.Ybar` (verification checks it) with a far smaller graph.
    """
    robot, params, sym = derivation.robot, derivation.parameterization, derivation.regressor_symbols
    q, qd, geometry = derivation.q, derivation.qd, derivation.geometry
    kept = params.kept_columns

    def columns(matrix: se.DenseMatrix) -> se.DenseMatrix:
        return se.DenseMatrix(robot.n, len(kept), [matrix[r, c] for r in range(robot.n) for c in kept])

    y = columns(rnea_regressor(robot, q, qd, qd, sym["qdd"], geometry))
    ybar = columns(rnea_regressor(robot, q, qd, sym["qr_d"], sym["qr_dd"], geometry))
    return y, ybar


def standard_in_base(params: Parameterization, phi: list[se.Symbol]) -> list[se.Basic]:
    """φ_std with each kept standard parameter set to its base parameter and the others 0:
    then Ȳ_std φ_std = Ȳ φ, since Ȳ's columns are the kept columns of Ȳ_std."""
    by_kept = {b.kept: symbol for b, symbol in zip(params.base, phi, strict=True)}
    return [by_kept.get(name, se.Integer(0)) for name in params.standard_names]


def dynamics_newton_euler(derivation: Derivation, phi: list[se.Symbol]) -> tuple[se.DenseMatrix, ...]:
    """M(q, φ) by the composite-rigid-body algorithm; Vm(q, q̇, φ), G(q, φ) and the inverse dynamics
    τ(q, q̇, q̈, φ) by Newton–Euler with φ folded into the link wrenches; all on the derivation's one
    set of joint transforms and link geometry."""
    robot, params, geometry = derivation.robot, derivation.parameterization, derivation.geometry
    q, qd, qdd, n = derivation.q, derivation.qd, derivation.regressor_symbols["qdd"], robot.n
    phi_std = standard_in_base(params, phi)
    zero = [se.Integer(0)] * n
    gravity = rnea_torques(robot, q, zero, zero, zero, phi_std, gravity=True, geometry=geometry)
    # the per-joint terms, with the coefficients kept in φ: F_V,i q̇_i, F_C,i sgn(q̇_i), I_a,i q̈_i
    joint = per_joint_parameters(params.standard_names, phi_std)
    torque = rnea_torques(robot, q, qd, qd, qdd, phi_std, gravity=True, geometry=geometry)
    torque = se.DenseMatrix([torque[i] + joint["FV"].get(i, 0) * qd[i] + joint["FC"].get(i, 0) * se.sign(qd[i])
                             + joint["IA"].get(i, 0) * qdd[i] for i in range(n)])
    mass = crba_mass_matrix(robot, phi_std, derivation.local)  # 4x fewer operations than n RNEA passes
    for i, value in joint["IA"].items():  # M + diag(I_a)
        mass[i, i] = mass[i, i] + value
    return mass, rnea_coriolis_matrix(robot, q, qd, phi_std, geometry), gravity, torque


def per_joint_parameters(names: list[str], phi_std: list[se.Basic]) -> dict[str, dict[int, se.Basic]]:
    """kind (FV, FC, IA) -> {joint index (0-based): its entry of φ_std}, for the modelled joints."""
    joint: dict[str, dict[int, se.Basic]] = {"FV": {}, "FC": {}, "IA": {}}
    for name, value in zip(names, phi_std, strict=True):
        if name[:2] in joint and name[2:].isdigit():
            joint[name[:2]][int(name[2:]) - 1] = value
    return joint


def step_terms(derivation: Derivation, phi: list[se.Symbol]) -> tuple[se.DenseMatrix, se.DenseMatrix]:
    """What the step needs of Ȳ (Eq. 19): Ȳφ for τ (Eq. 20) and Ȳᵀr, r = q̇_r − q̇, for the update (Eq. 21),
    without forming Ȳ.

    Ȳφ is the inverse dynamics with φ folded into the link wrenches (as `tau`, with q̇_r, q̈_r in
    the symmetrised recursion).  Ȳᵀr by virtual work: Ȳ_std[i, c] = J_v,k[:, i]·f_c + J_ω,k[:, i]·n_c
    for column c of link k, so (Ȳ_stdᵀ r)_c = (J_v,k r)·f_c + (J_ω,k r)·n_c: one 6-vector per link
    instead of a sum over the rows of Ȳ (most of whose entries are structural zeros), and that
    6-vector is link k's velocity at joint rates r (`link_velocities`), not a Jacobian product."""
    robot, params, geometry = derivation.robot, derivation.parameterization, derivation.geometry
    q, qd, sym, n = derivation.q, derivation.qd, derivation.regressor_symbols, robot.n
    qr_d, qr_dd = sym["qr_d"], sym["qr_dd"]
    phi_std = standard_in_base(params, phi)
    joint = per_joint_parameters(params.standard_names, phi_std)
    torque = rnea_torques(robot, q, qd, qr_d, qr_dd, phi_std, gravity=True, geometry=geometry)
    torque = se.DenseMatrix([torque[i] + joint["FV"].get(i, 0) * qd[i] + joint["FC"].get(i, 0) * se.sign(qd[i])
                             + joint["IA"].get(i, 0) * qr_dd[i] for i in range(n)])
    r = se.DenseMatrix([qr_d[i] - qd[i] for i in range(n)])
    gradient: list[se.Basic] = []
    motions = link_motions(robot, q, qd, qr_d, qr_dd, local=geometry.local)
    velocities = link_velocities(robot, geometry.local, list(r))
    for k, (motion, link, (v, w)) in enumerate(zip(motions, robot.links, velocities, strict=True)):
        for force, moment in link_wrench_columns(motion):
            gradient.append(sum((v[a] * force[a] + w[a] * moment[a] for a in range(3)), se.Integer(0)))
        per_joint = {"FV": qd[k], "FC": se.sign(qd[k]), "IA": qr_dd[k]}  # the columns of `rnea_regressor`
        gradient += [per_joint[kind] * r[k] for kind, value in joint_parameter_values(link) if value is not None]
    return torque, se.DenseMatrix([gradient[c] for c in params.kept_columns])


def trig_symbols(derivation: Derivation) -> tuple[list[int], list[se.Symbol], dict]:
    """The revolute joints whose sin, cos the step computes once (joint 0 when there is none, so the
    array is never empty), their symbols [s, c, s, c, ...] and the map sin(q_i) -> s_i, cos(q_i) -> c_i."""
    joints = [i for i, j in enumerate(derivation.robot.joints) if j.type == "revolute"] or [0]
    symbols, mapping = [], {}
    for i in joints:
        s, c = se.Symbol(f"sin_q{i + 1}"), se.Symbol(f"cos_q{i + 1}")
        symbols += [s, c]
        mapping[se.sin(derivation.q[i])], mapping[se.cos(derivation.q[i])] = s, c
    return joints, symbols, mapping


def collect_kernels(derivation: Derivation) -> list[Kernel]:
    """The generated functions of the C API, in the order they are printed."""
    robot, params = derivation.robot, derivation.parameterization
    n, p = robot.n, params.p
    q, qd, sym = derivation.q, derivation.qd, derivation.regressor_symbols
    phi = phi_symbols(p)
    kin = derivation.task
    y, ybar = base_regressors(derivation)
    mass, coriolis, gravity, torque = dynamics_newton_euler(derivation, phi)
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
        Kernel("tau", f"inverse dynamics τ = M q̈ + Vm q̇ + G + {friction} (recursive Newton–Euler)",
               [a_q, a_qd, a_qdd, a_phi], [Array("tau", n, 1, "tau")], [q, qd, sym["qdd"], phi], [torque]),
        Kernel("Y", f"regressor: Y φ = M q̈ + Vm q̇ + G + {friction}", [a_q, a_qd, a_qdd],
               [Array("Y", n, p, "Y")], [q, qd, sym["qdd"]], [y]),
        Kernel("Ybar", f"regressor of Eq. (19): Ȳ φ = M q̈_r + Vm q̇_r + G + {friction}",
               [a_q, a_qd, a_qr_d, a_qr_dd],
               [Array("Ybar", n, p, "Ybar")], [q, qd, sym["qr_d"], sym["qr_dd"]], [ybar]),
        Kernel("xbar", "extended task coordinates x̄ = [x; y_s]", [a_q], [Array("xbar", n, 1, "xbar")], [q],
               [kin.xbar]),
        Kernel("Jbar", "extended Jacobian J̄ = ∂x̄/∂q", [a_q], [Array("Jbar", n, n, "Jbar")], [q], [kin.Jbar]),
        Kernel("Jbar_dot", "time derivative of J̄", [a_q, a_qd], [Array("Jbar_dot", n, n, "Jbar_dot")], [q, qd],
               [kin.Jbar_dot]),
        Kernel("kinematics", "x̄, J̄ and J̄̇ in one pass (sines and cosines shared)", [a_q, a_qd],
               [Array("xbar", n, 1, "xbar"), Array("Jbar", n, n, "Jbar"), Array("Jbar_dot", n, n, "Jbar_dot")],
               [q, qd], [kin.xbar, kin.Jbar, kin.Jbar_dot]),
        *step_kernels(derivation, phi),
    ]
    derivatives = TaskDerivatives(derivation, next(k for k in kernels if k.name == "kinematics"))
    for kernel in kernels:
        kernel.function = derivatives.function(kernel) if kernel.name in TASK_KERNELS else casadi_function(kernel)
    return kernels


# the kernels that contain J̄: printed from the one graph `TaskDerivatives.form` chooses
TASK_KERNELS = ("Jbar", "Jbar_dot", "kinematics", "step_kinematics")


class TaskDerivatives:
    """x̄, J̄ and J̄̇ as CasADi graphs in which J̄̇ is J̄'s forward-mode derivative along q̇.

    SymEngine's J̄̇ = Σ ∂J̄/∂q_i q̇_i differentiates each entry as a tree, so every product rule
    copies its factors (a pose task's atan2 rows: 3619 operations on panda_pose).  Here J̄ is
    converted once, with each sin(q_i), cos(q_i) an input S, and J̄̇ = ∂J̄/∂[S; q] · [Ṡ; q̇] with
    Ṡ = (cos q_i q̇_i, −sin q_i q̇_i): one tangent pass over the shared graph.  J̄ itself comes in
    two forms, ∂x̄/∂q differentiated, and by the geometric chain rule (`kinematics.pose_name_rates`:
    a_i × (p − o_i), ...) built on CasADi's graph.  Which graph is smallest depends on the arm
    (x̄, J̄, J̄̇ together: panda 1037 symbolic, 494 geometric; puma560 329 symbolic, the smallest), so
    up to SYMENGINE_CSE_MAX_JOINTS joints all three (symbolic J̄̇, tangent on either J̄) are built for
    `<name>_kinematics` and the smallest is printed for every task kernel (each evaluates the same
    J̄, J̄̇; the verification compares the choice with the symbolic J̄̇); above it, the geometric
    tangent form (20 random joints: 4430 operations, against 19188 differentiated)."""

    FORMS = ("differentiated", "geometric")

    def __init__(self, derivation: Derivation, reference: Kernel) -> None:
        self.derivation = derivation
        self.reference = reference  # the kernel the form is chosen on: x̄, J̄ and J̄̇ (`kinematics`)
        self.n = derivation.robot.n
        self._graphs: dict[str, dict[str, ca.SX]] = {}
        self._form: str | None = None

    def graphs(self, form: str) -> dict[str, ca.SX]:
        if form not in self._graphs:
            self._graphs[form] = self._build(form)
        return self._graphs[form]

    def _convert(self, expressions: list[se.Basic], symbols: dict) -> list[ca.SX]:
        """SymEngine expressions in q to CasADi, with sin(q_i), cos(q_i) read from the inputs S."""
        mapping = trig_symbols(self.derivation)[2]
        substituted = _substituted([se.DenseMatrix(len(expressions), 1, expressions)], mapping)[0]
        return to_casadi(list(substituted), symbols, symengine_cse=self.n <= SYMENGINE_CSE_MAX_JOINTS)

    def _geometric(self, symbols: dict) -> list[ca.SX]:
        """x̄ and J̄, J̄ by the geometric chain rule (`kinematics.pose_name_rates`) built on CasADi's
        graph: x̄, the pose names and the pose geometry are converted in one call (one CSE, shared
        parts shared) and the cross products formed on them, so nothing is substituted into SymEngine
        trees (whose substitution grows too fast on long chains).  Entries that are exact numbers in
        the differentiated J̄ are set to them: a zero the geometric form leaves as an unsimplified
        identity still prints as 0, so J̄'s structure (the solve plan's selection rows, the step's
        skipped zeros) is the same whichever graph is printed."""
        d, n = self.derivation, self.n
        exprs = d.robot.task + d.robot.subtasks
        explicit, by_name = task_partials(exprs, d.q)
        names = pose_name_values(d.robot, d.frames, exprs)
        used = [se.Symbol(name) for name in by_name]
        converted: dict[str, list[ca.SX]] = {}

        def convert(flat: list) -> list:  # x̄, the names the partials use, then the geometry
            values = self._convert(list(d.task.xbar) + [names[u] for u in used] + flat, symbols)
            converted["xbar"], converted["names"] = values[:n], values[n:n + len(used)]
            return values[n + len(used):]

        rates = pose_name_rates(pose_geometry(d.robot, d.frames, exprs).map(convert), ca.SX(0))
        at_names = symbols | dict(zip(used, converted["names"], strict=True))
        partial = iter(self._convert(list(explicit) + [e for c in by_name.values() for e in c], at_names))
        chain = [next(partial) for _ in range(explicit.rows * n)]
        for name in by_name:
            column = [next(partial) for _ in range(explicit.rows)]
            chain = [chain[r * n + i] + column[r] * rates[name][i] for r in range(explicit.rows) for i in range(n)]
        jbar = [ca.SX(float(ref)) if ref.is_Number else entry for ref, entry in zip(d.task.Jbar, chain, strict=True)]
        return converted["xbar"] + jbar

    def _build(self, form: str) -> dict[str, ca.SX]:
        derivation, n = self.derivation, self.n
        joints, trig, _ = trig_symbols(derivation)
        s, q, qd = ca.SX.sym("S", len(trig)), ca.SX.sym("q", n), ca.SX.sym("qd", n)
        symbols = {t: s[k] for k, t in enumerate(trig)} | {v: q[i] for i, v in enumerate(derivation.q)}
        if form == "differentiated":
            values = self._convert(list(derivation.task.xbar) + list(derivation.task.Jbar), symbols)
        else:
            values = self._geometric(symbols)
        xbar, jbar = ca.vertcat(*values[:n]), ca.vertcat(*values[n:])  # J̄ row-major, flattened
        tangent = []
        for k, i in enumerate(joints):  # d/dt sin q_i = cos q_i q̇_i, d/dt cos q_i = −sin q_i q̇_i
            tangent += [s[2 * k + 1] * qd[i], -s[2 * k] * qd[i]]
        jbar_dot = ca.jtimes(jbar, ca.vertcat(s, q), ca.vertcat(*tangent, qd))
        trig_values = ca.vertcat(*[f(q[i]) for i in joints for f in (ca.sin, ca.cos)])
        xbar, jbar, jbar_dot = ca.substitute([xbar, jbar, jbar_dot], [s], [trig_values])
        return {"q": q, "qd": qd, "xbar": xbar, "Jbar": jbar, "Jbar_dot": jbar_dot, "sincos": trig_values}

    def function(self, kernel: Kernel) -> ca.Function:
        form = self.form()
        return casadi_function(kernel) if form == "symbolic" else self._tangent_function(kernel, form)

    def form(self) -> str:
        """"symbolic", "differentiated" or "geometric": the graph every task kernel is printed from,
        the one with the fewest operations for x̄, J̄, J̄̇ together (`<name>_kinematics`)."""
        if self._form is None:
            self._form = self._choose()
        return self._form

    def _choose(self) -> str:
        if self.n > SYMENGINE_CSE_MAX_JOINTS:  # the geometric form: 20 joints, 4430 operations against 19188
            return "geometric"
        reference = self.reference
        candidates = {form: self._tangent_function(reference, form) for form in self.FORMS}
        candidates["symbolic"] = casadi_function(reference)
        return min(candidates, key=lambda form: read_program(candidates[form]).operation_counts()["total"])

    def _tangent_function(self, kernel: Kernel, form: str) -> ca.Function:
        g = self.graphs(form)
        outputs = [ca.densify(g[a.name]) for a in kernel.outputs]
        inputs = [g[a.name] for a in kernel.inputs]
        return ca.Function(kernel.name, inputs, outputs, [a.name for a in kernel.inputs],
                           [f"out_{a.name}" for a in kernel.outputs], {"cse": True})


def step_kernels(derivation: Derivation, phi: list[se.Symbol]) -> list[Kernel]:
    """The two halves of `step` around the J̄ solve, sharing one sin/cos per joint: x̄, J̄, J̄̇ and
    the sines and cosines; then Ȳφ and Ȳᵀ(q̇_r − q̇) from them (the expressions with sin(q_i),
    cos(q_i) replaced by the inputs; prismatic joints still read q)."""
    n, p = derivation.robot.n, derivation.parameterization.p
    q, qd, sym, kin = derivation.q, derivation.qd, derivation.regressor_symbols, derivation.task
    joints, trig, mapping = trig_symbols(derivation)
    a_trig = Array("sincos", len(trig), 1, "sin(q_i), cos(q_i) of the revolute joints, interleaved")
    a_q, a_qd = Array("q", n, 1, "joint positions"), Array("qd", n, 1, "joint velocities")
    torque, gradient = step_terms(derivation, phi)
    values = se.DenseMatrix([f(q[i]) for i in joints for f in (se.sin, se.cos)])
    return [
        Kernel("step_kinematics", "x̄, J̄, J̄̇ and the sines and cosines that step_dynamics reads", [a_q, a_qd],
               [Array("xbar", n, 1, "xbar"), Array("Jbar", n, n, "Jbar"), Array("Jbar_dot", n, n, "Jbar_dot"),
                a_trig], [q, qd], [kin.xbar, kin.Jbar, kin.Jbar_dot, values]),
        Kernel("step_dynamics", "Ȳ φ and Ȳᵀ (q̇_r − q̇) of Eqs. (19)-(21), Ȳ not formed; sincos from step_kinematics",
               [a_trig, a_q, a_qd, Array("qr_d", n, 1, "q̇_r"), Array("qr_dd", n, 1, "q̈_r"),
                Array("phi", p, 1, "base parameters")],
               [Array("Ybar_phi", n, 1, "Ȳ φ"), Array("Ybar_T_r", p, 1, "Ȳᵀ (q̇_r − q̇)")],
               [trig, q, qd, sym["qr_d"], sym["qr_dd"], phi],
               _substituted([torque, gradient], mapping)),
    ]


def _substituted(matrices: list[se.DenseMatrix], mapping: dict) -> list[se.DenseMatrix]:
    """``[m.subs(mapping) for m in matrices]`` in one `substitute`, so the sharing of repeated
    subexpressions, also between the matrices, is kept: SymEngine's own `subs` rebuilds shared
    subtrees apart, and the CSE that follows then runs for seconds (a 10-DOF step_dynamics after the
    backward recursion: 11 s against 0.02 s; a 20-DOF one: 198 s against 0.4 s)."""
    values = iter(substitute([e for m in matrices for e in m], mapping))
    return [se.DenseMatrix(m.rows, m.cols, [next(values) for _ in range(m.rows * m.cols)]) for m in matrices]


# SymEngine's CSE before the conversion, up to this many joints (every shipped arm); above, CasADi's
# CSE alone (its cost grows faster than the graph: see `casadi_graph.to_casadi`).
SYMENGINE_CSE_MAX_JOINTS = 10


def casadi_function(kernel: Kernel) -> ca.Function:
    """The kernel as a CasADi SX function with dense, row-major flattened outputs."""
    inputs = [ca.SX.sym(a.name, a.size) for a in kernel.inputs]
    mapping = {s: inputs[k][i] for k, group in enumerate(kernel.symbols) for i, s in enumerate(group)}
    flat = [m[r, c] for m in kernel.expressions for r in range(m.rows) for c in range(m.cols)]
    joints = next(a.size for a in kernel.inputs if a.name == "q")
    values = to_casadi(flat, mapping, symengine_cse=joints <= SYMENGINE_CSE_MAX_JOINTS)
    outputs, start = [], 0
    for a in kernel.outputs:
        outputs.append(ca.densify(ca.vertcat(*values[start:start + a.size])))
        start += a.size
    names_in = [a.name for a in kernel.inputs]
    names_out = [f"out_{a.name}" for a in kernel.outputs]
    return ca.Function(kernel.name, inputs, outputs, names_in, names_out, {"cse": True})
