"""The hand-written walker over loaded YAML: generic shapes (mapping, list, number, expression) with key paths.

Part of the description stage; imports only NumPy, SymEngine, :mod:`symgen.expr` and :mod:`symgen.errors`.
Every method takes the value and its key path (`links[1].inertia.xx`) and either returns it typed (exact
SymEngine numbers, whitelisted expressions, floats) or raises one :class:`~symgen.errors.RobotFileError`.

May import: errors, expr, the modules of its own package.
"""

from __future__ import annotations

import difflib
import re
from typing import Any

import numpy as np
import symengine as se

from ..errors import RobotFileError, listing
from ..expr import FUNCTIONS, ExpressionError, exact_number, parse

NAME_RE = re.compile(r"[a-z][a-z0-9_]*\Z")
IDENT_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
TASK_POINT = ("ee_x", "ee_y", "ee_z")
TASK_ROTATION = tuple(f"ee_r{r}{c}" for r in (1, 2, 3) for c in (1, 2, 3))  # tool frame R, world frame
TASK_EULER = ("ee_roll", "ee_pitch", "ee_yaw")  # R = Rz(yaw)·Ry(pitch)·Rx(roll), URDF's rpy
TASK_NAMES = TASK_POINT + TASK_ROTATION + TASK_EULER
FORBIDDEN_NAMES = set(TASK_NAMES) | {"pi", "t"} | set(FUNCTIONS)
# The range of every physical quantity of an arm, in SI units: lengths, angles, masses, first moments,
# inertias, friction, drive-train data (robot files and URDFs alike).  Beyond it a value is a typo or an
# attack: inertias or damping of 1e308 passed `check` and overflowed `generate`'s products to inf.
MAX_PHYSICAL = 1e6


class Walker:
    """Typed reads of loaded YAML values for the file at ``path``, with its ``constants`` in scope."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.constants: dict[str, se.Basic] = {}

    def fail(self, key: str, message: str) -> RobotFileError:
        return RobotFileError(self.path, key, message)

    # -- containers ------------------------------------------------------------------------------
    def mapping(self, value: Any, key: str, allowed: set[str] | None = None) -> dict:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping, got {kind(value)}")
        for k in value:
            if not isinstance(k, str):
                raise self.fail(key, f"keys must be strings, got {k!r}")
            if allowed is not None and k not in allowed:
                raise self.fail(join(key, k), f"unknown key (expected one of {listing(sorted(allowed))})")
        return value

    def sequence(self, value: Any, key: str, length: int | None = None) -> list:
        if not isinstance(value, list):
            raise self.fail(key, f"expected a list, got {kind(value)}")
        if length is not None and len(value) != length:
            raise self.fail(key, f"expected {length} entries, got {len(value)}")
        return value

    def required(self, data: dict, name: str, key: str) -> Any:
        if name not in data:
            raise self.fail(join(key, name), "missing required key")
        return data[name]

    # -- scalars ---------------------------------------------------------------------------------
    def value(self, value: Any, key: str, names: dict[str, se.Basic] | None = None) -> se.Basic:
        """A number, or an expression string in the constants (and ``names``)."""
        try:
            if isinstance(value, int | float) and not isinstance(value, bool):
                return exact_number(value)
            if isinstance(value, str):
                return parse(value, {**self.constants, **(names or {})})
            raise ExpressionError(f"expected a number or an expression, got {kind(value)}")
        except ExpressionError as exc:
            message = str(exc)
            if message.startswith("unknown name"):  # say what is allowed here
                allowed = [*sorted({*self.constants, *(names or {})}, key=_natural), "pi"]
                # the names nearest the typo first: the listing stops after a few (errors.listing)
                near = difflib.get_close_matches(exc.name or "", allowed, n=len(allowed), cutoff=0.6)
                ordered = near + [name for name in allowed if name not in near]
                message += f" (allowed: {listing(ordered) if len(allowed) > 1 else 'numbers only, pi'})"
            raise self.fail(key, message) from None

    def constant_value(self, value: Any, key: str) -> se.Basic:
        result = self.value(value, key)
        if result.free_symbols:
            raise self.fail(key, "expected a constant, found a variable")
        try:
            number = float(result)
        except (TypeError, ValueError, RuntimeError):
            raise self.fail(key, "value is not a real number") from None
        if not np.isfinite(number):
            raise self.fail(key, "value is not finite")
        return result

    def quantity(self, value: Any, key: str) -> se.Basic:
        """A physical constant (a length, mass, inertia, friction, ...): exact, |x| <= MAX_PHYSICAL."""
        result = self.constant_value(value, key)
        if abs(float(result)) > MAX_PHYSICAL:
            raise self.fail(key, f"{float(result):.3g} is outside the range of a physical quantity "
                                 f"(|x| <= {MAX_PHYSICAL:g} in SI units: m, rad, kg, kg m², N m s, ...)")
        return result

    def real(self, value: Any, key: str, positive: bool = False) -> float:
        """A finite constant as a float (gains, periods, bounds); ``positive``: strictly above 0."""
        result = float(self.constant_value(value, key))
        if positive and result <= 0:
            raise self.fail(key, f"expected a positive number, got {result:g}")
        return result

    def reals(self, value: Any, key: str, length: int | None = None, positive: bool = False) -> tuple[float, ...]:
        items = self.sequence(value, key, length)
        return tuple(self.real(v, f"{key}[{i}]", positive) for i, v in enumerate(items))

    def flag(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, "expected true or false")
        return value

    def vector3(self, value: Any, key: str) -> tuple[se.Basic, se.Basic, se.Basic]:
        items = self.sequence(value, key, 3)
        return tuple(self.quantity(v, f"{key}[{i}]") for i, v in enumerate(items))

    def smooth(self, expr: se.Basic, key: str) -> se.Basic:
        """An expression symgen differentiates twice (J̄ and J̄̇, or ẋ̄_d and ẍ̄_d) must have derivatives
        it can print: abs(), or atan2 with two equal arguments (SymEngine turns it into sign()), has none."""
        for symbol in sorted(expr.free_symbols, key=str):
            first = se.diff(expr, symbol)
            if has_derivative(first) or any(has_derivative(se.diff(first, s)) for s in first.free_symbols):
                raise self.fail(key, f"not differentiable in {symbol} (abs() or sign() inside); "
                                     "use a smooth expression")
        return expr


def _natural(name: str) -> tuple:
    """Sort key: q2 before q10."""
    return tuple(int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name))


def is_joint_name(name: str) -> bool:
    return re.fullmatch(r"qd?\d+", name) is not None


def join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def kind(value: Any) -> str:
    return {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean",
            type(None): "nothing"}.get(type(value), type(value).__name__)


def has_derivative(expr: se.Basic) -> bool:
    """Whether SymEngine left an unevaluated Derivative node in ``expr`` (iterative walk)."""
    stack, seen = [expr], set()
    while stack:
        node = stack.pop()
        if type(node).__name__ in ("Derivative", "Subs"):
            return True
        for arg in node.args:
            if arg not in seen:
                seen.add(arg)
                stack.append(arg)
    return False
