"""C99 printer: `<math.h>`-only straight-line code, in double or float.

May import: codegen.program.
"""

from __future__ import annotations

import math

from ...program import Printer, Program

MATH_FUNCTIONS = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp", "log", "sqrt", "pow", "fabs")


class CPrinter(Printer):
    """C for one real type: float gets sinf/cosf and `f` literals, so nothing is promoted to double.

    With ``prefix``, atan2 is the generated `<prefix>_atan2` (`backends/c/atan2.py`), else libm's."""

    def __init__(self, real: str, prefix: str | None = None) -> None:
        self.real = real
        self.suffix = "f" if real == "float" else ""
        fn = {name: name + self.suffix for name in MATH_FUNCTIONS}
        if prefix is not None:
            fn["atan2"] = f"{prefix}_atan2"
        self.templates = {
            "assign": "{0}", "add": "{0} + {1}", "sub": "{0} - {1}", "mul": "{0}*{1}", "div": "{0}/{1}",
            "neg": "-{0}", "sq": "{0}*{0}", "twice": "{0} + {0}", "inv": self.literal(1.0) + "/{0}",
            # sgn without a branch or a library call: 0 at 0 (and for NaN), the same in double and float
            "sign": f"({real})(({{0}} > 0) - ({{0}} < 0))",
            "pow": fn["pow"] + "({0}, {1})", "constpow": fn["pow"] + "({0}, {1})", "atan2": fn["atan2"] + "({0}, {1})",
            **{name: fn[name] + "({0})" for name in ("sin", "cos", "tan", "asin", "acos", "atan", "exp", "log",
                                                     "sqrt", "fabs")},
        }

    def literal(self, value: float) -> str:
        if not math.isfinite(value) or (self.real == "float" and abs(value) > 3.4e38):
            raise ValueError(f"constant {value!r} is not representable as a finite {self.real}")
        text = repr(float(value))
        return text + self.suffix

    def store(self, array: str, index: int, value: str) -> str:
        return f"{array}[{index}] = {value};"

    def assign(self, target: str, value: str) -> str:
        return f"{target} = {value};"


def c_declarations(program: Program, real: str, per_line: int = 12) -> list[str]:
    """`real a0, a1, ...;` for the work registers, a dozen per line."""
    names = [f"a{k}" for k in range(program.registers)]
    return [f"{real} " + ", ".join(names[i:i + per_line]) + ";" for i in range(0, len(names), per_line)]
