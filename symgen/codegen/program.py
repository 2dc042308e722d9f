"""A CasADi SX function read back as straight-line code: the common input of every printer.

CasADi orders the operations, shares common subexpressions and reuses work registers;
this module turns its instruction list into plain `Instruction` records with op names,
so each backend only maps names to its own syntax.  Op codes outside ``OPS`` are
refused by name.

May import: the modules of its own package.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import casadi as ca

# CasADi op code -> (name, arity); the names are what the printers translate
OPS = {
    ca.OP_ASSIGN: ("assign", 1), ca.OP_ADD: ("add", 2), ca.OP_SUB: ("sub", 2), ca.OP_MUL: ("mul", 2),
    ca.OP_DIV: ("div", 2), ca.OP_NEG: ("neg", 1), ca.OP_EXP: ("exp", 1), ca.OP_LOG: ("log", 1),
    ca.OP_POW: ("pow", 2), ca.OP_CONSTPOW: ("constpow", 2), ca.OP_SQRT: ("sqrt", 1), ca.OP_SQ: ("sq", 1),
    ca.OP_TWICE: ("twice", 1), ca.OP_SIN: ("sin", 1), ca.OP_COS: ("cos", 1), ca.OP_TAN: ("tan", 1),
    ca.OP_ASIN: ("asin", 1), ca.OP_ACOS: ("acos", 1), ca.OP_ATAN: ("atan", 1), ca.OP_FABS: ("fabs", 1),
    ca.OP_ATAN2: ("atan2", 2), ca.OP_INV: ("inv", 1), ca.OP_SIGN: ("sign", 1),
    ca.OP_CONST: ("const", 0), ca.OP_INPUT: ("input", 0), ca.OP_OUTPUT: ("output", 1),
}
NOT_ARITHMETIC = {"const", "input", "output", "assign"}


class UnsupportedOperationError(TypeError):
    """CasADi produced an operation that no printer here knows."""


@dataclass(frozen=True)
class Instruction:
    """`out = op(args)` on work registers; `input` reads element `index` of input `array`,
    `output` writes register args[0] to element `index` of output `array`."""

    op: str
    out: int
    args: tuple[int, ...]
    value: float = 0.0  # for `const`
    array: int = 0  # for `input` / `output`
    index: int = 0

    def moved(self, out: int, args: tuple[int, ...]) -> Instruction:
        """The same operation on other registers (`dataclasses.replace` without its generic field walk:
        the schedulers call this once per instruction of every kernel)."""
        return Instruction(self.op, out, args, self.value, self.array, self.index)


@dataclass(frozen=True)
class Program:
    name: str
    registers: int
    instructions: tuple[Instruction, ...]
    used_inputs: frozenset[int]

    def operation_counts(self) -> dict[str, int]:
        """Arithmetic operations by kind, and their total (loads, stores, constants excluded)."""
        counts = Counter(i.op for i in self.instructions if i.op not in NOT_ARITHMETIC)
        return {"total": sum(counts.values()), **dict(sorted(counts.items()))}


def read_program(function: ca.Function) -> Program:
    instructions = []
    used = set()
    for k in range(function.n_instructions()):
        code = function.instruction_id(k)
        if code not in OPS:
            raise UnsupportedOperationError(f"CasADi operation code {code} in {function.name()} is not supported")
        op, arity = OPS[code]
        args = tuple(function.instruction_input(k))
        outs = tuple(function.instruction_output(k))
        if op == "input":
            used.add(args[0])
            instructions.append(Instruction(op, outs[0], (), array=args[0], index=args[1]))
        elif op == "output":
            instructions.append(Instruction(op, -1, args[:1], array=outs[0], index=outs[1]))
        elif op == "const":
            instructions.append(Instruction(op, outs[0], (), value=float(function.instruction_constant(k))))
        else:
            instructions.append(Instruction(op, outs[0], args[:arity]))
    return Program(function.name(), int(function.sz_w()), tuple(instructions), frozenset(used))


class Printer:
    """Straight-line code from a `Program`; subclasses give the syntax of one language.

    ``templates`` maps an op name to a format string over the operands' register names;
    constant integer powers are expanded to products, which is faster than pow().
    """

    templates: dict[str, str] = {}

    def register(self, k: int) -> str:
        return f"a{k}"

    def literal(self, value: float) -> str:
        raise NotImplementedError

    def load(self, array: str, index: int) -> str:
        return f"{array}[{index}]"

    def store(self, array: str, index: int, value: str) -> str:
        raise NotImplementedError

    def lines(self, program: Program, inputs: list[str], outputs: list[str]) -> list[str]:
        constants: dict[int, float] = {}
        text = []
        for ins in program.instructions:
            if ins.op == "output":
                text.append(self.store(outputs[ins.array], ins.index, self.register(ins.args[0])))
                continue
            if ins.op == "const":
                constants[ins.out] = ins.value
                value = self.literal(ins.value)
            elif ins.op == "input":
                value = self.load(inputs[ins.array], ins.index)
            elif ins.op == "constpow" and _small_integer(constants.get(ins.args[1])):
                base = self.register(ins.args[0])
                value = self.integer_power(base, int(constants[ins.args[1]]))
            else:
                value = self.templates[ins.op].format(*(self.register(a) for a in ins.args))
            if ins.op != "const":
                constants.pop(ins.out, None)  # the register now holds a computed value
            text.append(self.assign(self.register(ins.out), value))
        return text

    def integer_power(self, base: str, k: int) -> str:
        product = "*".join([base] * abs(k))
        return product if k > 0 else self.templates["inv"].format(f"({product})")

    def assign(self, target: str, value: str) -> str:
        raise NotImplementedError


def _small_integer(value: float | None) -> bool:
    return value is not None and value == int(value) and 1 <= abs(value) <= 8
