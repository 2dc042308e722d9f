"""A generated function as data: its arrays, its symbolic outputs and their CasADi graph.

The `Kernel` record is what the collection step (`collect`) builds and every backend prints; the
helpers here turn its SymEngine expressions into one CasADi SX function (`casadi_function`), with
the joint sines and cosines as inputs where a kernel reads them (`trig_symbols`, `substitute_matrices`).

May import: derivation, the modules of its own package.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import symengine as se

from ..derivation import Derivation
from .casadi_graph import substitute, to_casadi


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
    # the outputs as converted, when they are built from symbols standing for shared inner quantities
    # (`dynamics.printed_model.Atoms`), and what each symbol stands for; None: the expressions
    printed: list[se.DenseMatrix] | None = None
    atoms: dict[se.Symbol, se.Basic] = field(default_factory=dict)

    @property
    def python_name(self) -> str:
        """The Python module's name for it: the C name without prefix, in snake_case."""
        return self.name.lower()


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


def substitute_matrices(matrices: list[se.DenseMatrix], mapping: dict) -> list[se.DenseMatrix]:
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
    printed = kernel.printed if kernel.printed is not None else kernel.expressions
    flat = [m[r, c] for m in printed for r in range(m.rows) for c in range(m.cols)]
    joints = next(a.size for a in kernel.inputs if a.name == "q")
    values = to_casadi(flat, mapping, symengine_cse=joints <= SYMENGINE_CSE_MAX_JOINTS, definitions=kernel.atoms)
    outputs, start = [], 0
    for a in kernel.outputs:
        outputs.append(ca.densify(ca.vertcat(*values[start:start + a.size])))
        start += a.size
    names_in = [a.name for a in kernel.inputs]
    names_out = [f"out_{a.name}" for a in kernel.outputs]
    return ca.Function(kernel.name, inputs, outputs, names_in, names_out, {"cse": True})
