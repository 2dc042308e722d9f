"""The choice of J̄'s graph: x̄, J̄ and J̄̇ as CasADi graphs, J̄̇ as J̄'s forward-mode derivative along q̇,
from the differentiated or the geometric J̄, whichever prints the fewest operations; and the step's
J̄̇ q̇_r without J̄̇ (`step_rates`: the frame data step_kinematics writes, the closed form in it).

May import: derivation, kinematics, the modules of its own package.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import symengine as se

from ..derivation import Derivation
from ..kinematics import (
    TASK_POINT,
    PoseGeometry,
    pose_geometry,
    pose_name_rate_derivatives,
    pose_name_rates,
    pose_name_values,
    task_partials,
    time_derivative,
)
from .casadi_graph import to_casadi
from .kernel import SYMENGINE_CSE_MAX_JOINTS, Kernel, casadi_function, substitute_matrices, trig_symbols
from .program import read_program

# the kernels that contain J̄: printed from the one graph `TaskDerivatives.form` chooses
TASK_KERNELS = ("Jbar", "Jbar_dot", "kinematics", "step_kinematics")
FRAME_PARTS = ("axis", "column", "rotation", "rate_map")


def frame_entry(g: PoseGeometry, rates: dict[str, list], part: str, index: int) -> Any:
    """One scalar of the step's frame data: a joint axis a_i, a point column c_i = ∂p/∂q_i (3 per joint,
    index 3i + k), an entry of the tool rotation R or of the Euler rate map E⁻¹ (row-major)."""
    if part == "axis":
        return g.axes[index // 3][index % 3]
    if part == "column":
        return rates[TASK_POINT[index % 3]][index // 3]
    return (g.rotation if part == "rotation" else g.rate_map)[index]


@dataclass(frozen=True)
class StepRates:
    """J̄̇ q̇_r for the step's second solve (the derivative of Eq. 16), without the n × n J̄̇.

    ``entries`` name the frame data `<name>_step_kinematics` writes (`frame_entry`: the geometry J̄ is
    built from) and ``symbols`` stand for them in ``value``, the n-vector J̄̇ q̇_r: a pose-name row by
    `kinematics.pose_name_rate_derivatives` (one cross product per joint on J̄'s columns), a row in q alone
    (a subtask) by its second derivatives.  That closed form needs ∂f/∂name to be exact numbers (a row is a
    pose name, or a sum of them); otherwise ``entries`` is empty and ``value`` is J̄̇ q̇_r itself."""

    entries: tuple[tuple[str, int], ...]
    symbols: tuple[se.Symbol, ...]
    values: se.DenseMatrix  # the entries in q (what step_kinematics writes), trig symbols not substituted
    value: se.DenseMatrix
    # what ``value`` is built from, for `step_rates_function`: per frame part its entries (an exact
    # number or a frame symbol), the rows in q alone and the exact ∂f/∂name per row
    parts: dict[str, list] = field(default_factory=dict)
    second: se.DenseMatrix | None = None
    coefficients: dict[str, list] = field(default_factory=dict)


def step_rates(derivation: Derivation) -> StepRates:
    """The frame data and J̄̇ q̇_r in it (`StepRates`), in q, q̇, q̇_r and the trig symbols."""
    d = derivation
    q, qd, qr_d, n = d.q, d.qd, d.regressor_symbols["qr_d"], d.robot.n
    exprs = d.robot.task + d.robot.subtasks
    explicit, by_name = task_partials(exprs, q)
    names = {se.Symbol(name) for name in by_name}
    mapping = trig_symbols(d)[2]
    if not all(e.is_Number for c in by_name.values() for e in c) or any(e.free_symbols & names for e in explicit):
        value = substitute_matrices([d.task.Jbar_dot * se.DenseMatrix(qr_d)], mapping)[0]
        return StepRates((), (), se.zeros(0, 1), value)
    g = pose_geometry(d.robot, d.frames, exprs)
    rates = pose_name_rates(g, se.Integer(0))
    sizes = {"axis": 3 * n, "column": 3 * n, "rotation": 9 if g.rotation else 0, "rate_map": 9 if g.rate_map else 0}
    exact, symbolic = {}, {}
    for part in FRAME_PARTS:
        for index in range(sizes[part]):
            entry = frame_entry(g, rates, part, index)
            exact[part, index] = entry if entry.is_Number else se.Symbol(f"frame_{part}{index}")
            if not entry.is_Number:
                symbolic[exact[part, index]] = (part, index)

    def listed(part: str, size: int) -> list:
        return [exact[part, k] for k in range(size)]

    parts = {part: listed(part, sizes[part]) for part in FRAME_PARTS}
    revolute = [j.type == "revolute" for j in d.robot.joints]
    derivatives = rate_derivatives(parts, revolute, list(qd), list(qr_d), se.Integer(0))
    second = time_derivative(explicit, q, qd) * se.DenseMatrix(qr_d)  # rows in q: Σ ∂²f/∂q_i∂q_j q̇_i q̇_r,j
    coefficients = {name: list(c) for name, c in by_name.items()}
    rows = [second[r] + sum((c[r] * derivatives[name] for name, c in coefficients.items() if c[r] != 0),
                            se.Integer(0)) for r in range(n)]
    value = substitute_matrices([se.DenseMatrix(rows)], mapping)[0]
    used = set().union(*(e.free_symbols for e in value))
    kept = [s for s in symbolic if s in used]
    entries = tuple(symbolic[s] for s in kept)
    values = se.DenseMatrix([frame_entry(g, rates, part, index) for part, index in entries])
    return StepRates(entries, tuple(kept), values, value, parts, substitute_matrices([second], mapping)[0],
                     coefficients)


def rate_derivatives(parts: dict[str, list], revolute: list[bool], qd: list, v: list, zero: Any) -> dict[str, Any]:
    """`kinematics.pose_name_rate_derivatives` on the frame parts (`FRAME_PARTS`, flat lists)."""
    n = len(revolute)
    axes, columns = parts["axis"], parts["column"]
    return pose_name_rate_derivatives(
        [axes[3 * i:3 * i + 3] for i in range(n)], [columns[3 * i:3 * i + 3] for i in range(n)], revolute,
        parts["rotation"] or None, parts["rate_map"] or None, qd, v, zero)


def step_rates_function(derivation: Derivation, kernel: Kernel, rates: StepRates,
                        signs: tuple[int, ...]) -> ca.Function:
    """`<name>_step_rates` (J̄̇ q̇_r from the frame data) built on CasADi's graph, in the order
    `kinematics.pose_name_rate_derivatives` runs: its sums over the joints accumulate from the base, as
    written, where SymEngine's would be reordered (its Add is a set), so the printed kernel can run as
    one loop over the joints (`schedule.schedule_by_joint`; panda_pose at -O2: 519 instructions per
    call, against 616 for SymEngine's graph in CasADi's order, callgrind).  ``signs``: the entries
    step_kinematics writes negated (`TaskDerivatives.frame_signs`).  The kernel's SymEngine form
    (``rates.value``) when the graph would read a frame entry that SymEngine's simplification dropped."""
    inputs = [ca.SX.sym(a.name, a.size) for a in kernel.inputs]
    mapping = {s: inputs[k][i] for k, group in enumerate(kernel.symbols) for i, s in enumerate(group)}
    frame = inputs[[a.name for a in kernel.inputs].index("frame")]
    mapping |= {s: sign * frame[i] for i, (s, sign) in enumerate(zip(rates.symbols, signs, strict=True))}

    dropped = ca.SX.sym("dropped")  # stands for every entry step_kinematics does not write

    def converted(entry: se.Basic) -> Any:
        return ca.SX(float(entry)) if entry.is_Number else mapping.get(entry, dropped)

    parts = {part: [converted(e) for e in entries] for part, entries in rates.parts.items()}
    named = {a.name: inputs[k] for k, a in enumerate(kernel.inputs)}
    qd, qr_d = (named[name] for name in ("qd", "qr_d"))
    n = derivation.robot.n
    derivatives = rate_derivatives(parts, [j.type == "revolute" for j in derivation.robot.joints],
                                   [qd[i] for i in range(n)], [qr_d[i] for i in range(n)], ca.SX(0))
    second = to_casadi(list(rates.second), mapping, symengine_cse=n <= SYMENGINE_CSE_MAX_JOINTS)
    rows = []
    for r in range(n):
        row = second[r]
        for name, c in rates.coefficients.items():
            if c[r] != 0:
                row = row + float(c[r]) * derivatives[name]
        rows.append(row)
    output = ca.vertcat(*rows)
    if ca.depends_on(output, dropped):
        return casadi_function(kernel)
    return ca.Function(kernel.name, inputs, [ca.densify(output)], [a.name for a in kernel.inputs],
                       [f"out_{a.name}" for a in kernel.outputs], {"cse": True})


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
    J̄, J̄̇; the verification compares the choice with the symbolic J̄̇), except `<name>_step_kinematics`,
    which has no J̄̇ and takes the form smallest for itself (`function`); above it, the geometric
    tangent form (20 random joints: 4430 operations, against 19188 differentiated)."""

    FORMS = ("differentiated", "geometric")

    def __init__(self, derivation: Derivation, reference: Kernel, frame: tuple[tuple[str, int], ...] = ()) -> None:
        self.derivation = derivation
        self.reference = reference  # the kernel the form is chosen on: x̄, J̄ and J̄̇ (`kinematics`)
        self.frame = frame  # the frame data step_kinematics writes (`StepRates.entries`)
        self.n = derivation.robot.n
        self._graphs: dict[str, dict[str, ca.SX]] = {}
        self._signs: dict[str, tuple[int, ...]] = {}
        self._form: str | None = None
        self._step_form: str | None = None  # the form step_kinematics is printed from (`function`)

    def graphs(self, form: str) -> dict[str, ca.SX]:
        if form not in self._graphs:
            self._graphs[form] = self._build(form)
        return self._graphs[form]

    def _convert(self, expressions: list[se.Basic], symbols: dict) -> list[ca.SX]:
        """SymEngine expressions in q to CasADi, with sin(q_i), cos(q_i) read from the inputs S."""
        mapping = trig_symbols(self.derivation)[2]
        substituted = substitute_matrices([se.DenseMatrix(len(expressions), 1, expressions)], mapping)[0]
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

        geometry = pose_geometry(d.robot, d.frames, exprs).map(convert)
        rates = pose_name_rates(geometry, ca.SX(0))
        converted["frame"] = [frame_entry(geometry, rates, part, index) for part, index in self.frame]
        at_names = symbols | dict(zip(used, converted["names"], strict=True))
        partial = iter(self._convert(list(explicit) + [e for c in by_name.values() for e in c], at_names))
        chain = [next(partial) for _ in range(explicit.rows * n)]
        for name in by_name:
            column = [next(partial) for _ in range(explicit.rows)]
            chain = [chain[r * n + i] + column[r] * rates[name][i] for r in range(explicit.rows) for i in range(n)]
        jbar = [ca.SX(float(ref)) if ref.is_Number else entry for ref, entry in zip(d.task.Jbar, chain, strict=True)]
        return converted["xbar"] + jbar + converted["frame"]

    def _frame(self, symbols: dict) -> list[ca.SX]:
        """The frame data on the differentiated form's inputs: the pose geometry converted on its own."""
        d = self.derivation
        geometry = pose_geometry(d.robot, d.frames, d.robot.task + d.robot.subtasks).map(
            lambda flat: self._convert(flat, symbols))
        rates = pose_name_rates(geometry, ca.SX(0))
        return [frame_entry(geometry, rates, part, index) for part, index in self.frame]

    def _build(self, form: str) -> dict[str, ca.SX]:
        derivation, n = self.derivation, self.n
        joints, trig, _ = trig_symbols(derivation)
        s, q, qd = ca.SX.sym("S", len(trig)), ca.SX.sym("q", n), ca.SX.sym("qd", n)
        symbols = {t: s[k] for k, t in enumerate(trig)} | {v: q[i] for i, v in enumerate(derivation.q)}
        if form == "differentiated":
            values = self._convert(list(derivation.task.xbar) + list(derivation.task.Jbar), symbols)
            values += self._frame(symbols) if self.frame else []
        else:
            values = self._geometric(symbols)
        # J̄ row-major, flattened; then the frame data
        xbar, jbar, frame = ca.vertcat(*values[:n]), ca.vertcat(*values[n:n + n * n]), ca.vertcat(*values[n + n * n:])
        tangent = []
        for k, i in enumerate(joints):  # d/dt sin q_i = cos q_i q̇_i, d/dt cos q_i = −sin q_i q̇_i
            tangent += [s[2 * k + 1] * qd[i], -s[2 * k] * qd[i]]
        jbar_dot = ca.jtimes(jbar, ca.vertcat(s, q), ca.vertcat(*tangent, qd))
        trig_values = ca.vertcat(*[f(q[i]) for i in joints for f in (ca.sin, ca.cos)])
        xbar, jbar, jbar_dot, frame = ca.substitute([xbar, jbar, jbar_dot, frame], [s], [trig_values])
        entries = [frame[i] for i in range(frame.numel())]
        written = {e.element_hash() for v in (xbar, jbar) for e in (v[i] for i in range(v.numel()))}
        signs = tuple(-1 if e.is_op(ca.OP_NEG) and e.element_hash() not in written else 1 for e in entries)
        if entries:  # such an entry is written as its operand, and step_rates reads it negated
            frame = ca.vertcat(*(e.dep(0) if sign < 0 else e for e, sign in zip(entries, signs, strict=True)))
        self._signs[form] = signs
        return {"q": q, "qd": qd, "xbar": xbar, "Jbar": jbar, "Jbar_dot": jbar_dot, "sincos": trig_values,
                "frame": frame}

    def frame_signs(self) -> tuple[int, ...]:
        """Per frame entry, +1, or −1 where step_kinematics writes it negated: the operand of a negation in
        the printed graph that x̄ and J̄ do not write themselves (panda_pose: 8 negations fewer; CasADi folds
        the sign into step_rates' sums)."""
        form = self._step_form
        if form is None:
            raise RuntimeError("frame_signs needs step_kinematics' function first")
        if form == "symbolic":
            return (1,) * len(self.frame)
        self.graphs(form)
        return self._signs[form]

    def function(self, kernel: Kernel) -> ca.Function:
        """The kernel printed from `form`'s graph; step_kinematics (no J̄̇) from whichever graph gives it
        the fewest operations itself (puma560: 136 geometric, against 227 in the symbolic form that is
        smallest with J̄̇)."""
        if kernel.name != "step_kinematics":
            return self._function(kernel, self.form())
        candidates = {form: self._function(kernel, form) for form in self._forms()}
        self._step_form = min(candidates, key=lambda form: read_program(candidates[form]).operation_counts()["total"])
        return candidates[self._step_form]

    def _function(self, kernel: Kernel, form: str) -> ca.Function:
        return casadi_function(kernel) if form == "symbolic" else self._tangent_function(kernel, form)

    def _forms(self) -> tuple[str, ...]:
        """The forms `_choose` compares (only the geometric one above SYMENGINE_CSE_MAX_JOINTS)."""
        return ("geometric",) if self.n > SYMENGINE_CSE_MAX_JOINTS else (*self.FORMS, "symbolic")

    def form(self) -> str:
        """"symbolic", "differentiated" or "geometric": the graph the task kernels are printed from,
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
