"""Whitelist parser for the expressions of a robot file.

A robot file is untrusted input, so its expressions are never evaluated by Python.
The text is tokenised by :func:`ast.parse` (which only builds a syntax tree) and the
tree is walked here: any node type outside the whitelist is refused by name.  The
result is built directly as a SymEngine expression, with every number exact
(``0.127`` becomes 127/1000) so that ``cos(pi/2)`` is exactly 0.

May import: nothing of symgen.
"""

from __future__ import annotations

import ast
import math
import re
import warnings
from collections.abc import Callable, Container, Iterable, Iterator, Mapping
from fractions import Fraction

import symengine as se

MAX_LENGTH = 2000  # characters in one expression
MAX_DEPTH = 60  # nesting depth of the syntax tree
MAX_EXPONENT = 64  # |n| for a numeric power, so 9**9**9 cannot hang the parser
MAX_MAGNITUDE = 1e300  # numeric results beyond this are refused ((2**64)**64 ...)
# Terms of the fully expanded expression (an upper bound, `expanded_terms`): the exact proofs of `check`
# expand model entries, and (7 trig terms)**16 (74 613 terms) already took minutes, **64 aborted in GMP.
MAX_EXPANDED_TERMS = 10_000
# A number in an expression is spelled as YAML 1.2's core schema spells a decimal (the form an unquoted
# value must have, description/yaml_reader.py): Python's 0x1F, 0o17, 0b1, 1_0 and 00 are refused.
DECIMAL_LITERAL = re.compile(r"(0|[1-9][0-9]*)\Z|([0-9]+\.[0-9]*|\.[0-9]+|[0-9]+(?=[eE]))([eE][-+]?[0-9]+)?\Z")

FUNCTIONS = {
    "sin": se.sin,
    "cos": se.cos,
    "tan": se.tan,
    "asin": se.asin,
    "acos": se.acos,
    "atan": se.atan,
    "atan2": se.atan2,
    "exp": se.exp,
    "log": se.log,
    "sqrt": se.sqrt,
    "abs": se.Abs,
}
ARITY = {name: 1 for name in FUNCTIONS} | {"atan2": 2}
BUILTIN_NAMES = {"pi": se.pi}


class ExpressionError(ValueError):
    """The text is not an expression of the robot-file language (``name``: the unknown name, if that is why)."""

    def __init__(self, message: str, name: str | None = None) -> None:
        super().__init__(message)
        self.name = name


def exact_number(value: float | int) -> se.Basic:
    """An exact SymEngine number from a YAML number: 0.127 -> 127/1000."""
    if isinstance(value, bool):
        raise ExpressionError("expected a number, got a boolean")
    if isinstance(value, int):
        return se.Integer(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise ExpressionError(f"expected a finite number, got {value}")
    frac = Fraction(repr(value))
    return se.Integer(frac.numerator) / se.Integer(frac.denominator)


def parse(text: str, names: Mapping[str, se.Basic]) -> se.Basic:
    """Parse ``text`` into a SymEngine expression; ``names`` maps allowed names to values."""
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    if not text.strip():
        raise ExpressionError("empty expression")
    try:
        with warnings.catch_warnings():  # "1e6q1" only warns in Python; here it is an error, on one line
            warnings.simplefilter("error", SyntaxWarning)
            tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, SyntaxWarning, ValueError, MemoryError, RecursionError):
        raise ExpressionError(f"not a valid expression: {text!r}") from None
    value = _Builder(names, text.strip()).build(tree.body)
    terms = expanded_terms(value, MAX_EXPANDED_TERMS)
    if terms > MAX_EXPANDED_TERMS:
        raise ExpressionError(f"expression too large: more than {MAX_EXPANDED_TERMS} terms when expanded "
                              "(a power of a long sum?); write it as a product of smaller factors or a constant")
    return value


def post_order(roots: Iterable[se.Basic], done: Container[se.Basic],
               descend: Callable[[se.Basic], bool] | None = None) -> Iterator[se.Basic]:
    """Every distinct node reachable from ``roots`` and not in ``done``, its arguments before it (for the
    nodes ``descend`` accepts, default: every node with arguments; the others are yielded as leaves).
    The caller records each yielded node in ``done`` before taking the next, so a shared subtree is
    visited once: linear in the distinct nodes, and iterative, so a deep expression does not reach
    Python's recursion limit.  (``node.args`` builds a new tuple of wrappers, ~1 µs: read once a node.)"""
    for root in roots:
        stack = [(root, False)]
        while stack:
            node, children_done = stack.pop()
            if node in done:
                continue
            if not children_done:
                args = node.args if descend is None or descend(node) else ()
                if args:
                    stack.append((node, True))
                    stack.extend((arg, False) for arg in args if arg not in done)
                    continue
            yield node


def expanded_terms(expr: se.Basic, limit: int = MAX_EXPANDED_TERMS) -> int:
    """An upper bound on the terms of ``expr`` with every product and positive integer power of a sum
    multiplied out (function calls, symbols and numbers count as one term each); values above ``limit``
    are reported as ``limit + 1``.  One pass over the expression's shared subtrees (linear in its
    distinct nodes), so it is cheap where expanding is not."""
    memo: dict[se.Basic, int] = {}
    for node in post_order([expr], memo, descend=_compound):
        memo[node] = min(_terms_of(node, memo, limit) if _compound(node) else 1, limit + 1)
    return memo[expr]


def tree_size(expr: se.Basic, limit: int) -> int:
    """The nodes of ``expr`` written out as a tree (a shared subtree counted each time it is used), or
    ``limit + 1`` when above ``limit``; linear in the distinct nodes.  A constant defined from the one
    before it, used twice, doubles this size with every definition (`description`'s constants)."""
    memo: dict[se.Basic, int] = {}
    for node in post_order([expr], memo):
        memo[node] = min(1 + sum(memo[arg] for arg in node.args), limit + 1)
    return memo[expr]


def _compound(node: se.Basic) -> bool:
    return isinstance(node, se.Add | se.Mul | se.Pow)


def _terms_of(node: se.Basic, memo: dict[se.Basic, int], limit: int) -> int:
    args = node.args
    if isinstance(node, se.Add):
        return sum(memo[arg] for arg in args)
    if isinstance(node, se.Mul):
        product = 1
        for arg in args:
            product = min(product * memo[arg], limit + 1)
        return product
    base, exponent = args
    if not (exponent.is_Integer and int(exponent) > 1):
        return 1  # a root or a reciprocal is not multiplied out
    count, power = memo[base], int(exponent)
    return math.comb(count + power - 1, power) if count <= limit else limit + 1  # monomials of degree power


class _Builder:
    def __init__(self, names: Mapping[str, se.Basic], text: str) -> None:
        self.names = names
        self.text = text

    def build(self, node: ast.AST, depth: int = 0) -> se.Basic:
        if depth > MAX_DEPTH:
            raise ExpressionError("expression nested too deeply")
        method = getattr(self, "_" + type(node).__name__, None)
        if method is None:
            raise ExpressionError(f"{_describe(node)} is not allowed in an expression")
        return method(node, depth + 1)

    def _Constant(self, node: ast.Constant, depth: int) -> se.Basic:
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise ExpressionError(f"constant {node.value!r} is not a number")
        spelling = ast.get_source_segment(self.text, node) or ""
        if not DECIMAL_LITERAL.match(spelling):
            raise ExpressionError(f"number form {spelling!r} is not allowed: write a plain decimal such as 10 or 0.5 "
                                  "(Python's hex, octal, binary and underscore forms are not robot-file numbers)")
        return exact_number(node.value)

    def _Name(self, node: ast.Name, depth: int) -> se.Basic:
        if node.id.startswith("_"):
            raise ExpressionError(f"name {node.id!r} is not allowed")
        if node.id in self.names:
            return self.names[node.id]
        if node.id in BUILTIN_NAMES:
            return BUILTIN_NAMES[node.id]
        raise ExpressionError(f"unknown name {node.id!r}", name=node.id)

    def _UnaryOp(self, node: ast.UnaryOp, depth: int) -> se.Basic:
        operand = self.build(node.operand, depth)
        if isinstance(node.op, ast.USub):
            return -operand
        if isinstance(node.op, ast.UAdd):
            return operand
        raise ExpressionError(f"operator {type(node.op).__name__} is not allowed")

    def _BinOp(self, node: ast.BinOp, depth: int) -> se.Basic:
        left = self.build(node.left, depth)
        right = self.build(node.right, depth)
        op = type(node.op)
        if op is ast.Add:
            return left + right
        if op is ast.Sub:
            return left - right
        if op is ast.Mult:
            return left * right
        if op is ast.Div:
            if right == 0:
                raise ExpressionError("division by zero")
            return left / right
        if op is ast.Pow:
            if right.is_Number and abs(float(right)) > MAX_EXPONENT:
                raise ExpressionError(f"exponent larger than {MAX_EXPONENT}")
            if left == 0 and right.is_Number and float(right) < 0:
                raise ExpressionError("division by zero")
            value = left**right
            if value.is_Number and not _within_magnitude(value):
                raise ExpressionError(f"number larger than {MAX_MAGNITUDE:g}")
            return value
        raise ExpressionError(f"operator {op.__name__} is not allowed")

    def _Call(self, node: ast.Call, depth: int) -> se.Basic:
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            raise ExpressionError(f"call of {_describe(node.func)} is not allowed")
        if node.keywords:
            raise ExpressionError("keyword arguments are not allowed")
        name = node.func.id
        if len(node.args) != ARITY[name]:
            raise ExpressionError(f"{name} takes {ARITY[name]} argument(s)")
        args = [self.build(arg, depth) for arg in node.args]
        value = FUNCTIONS[name](*args)
        if value.has(se.zoo) or value.has(se.nan) or value.has(se.oo):
            raise ExpressionError(f"{name} of that argument is not finite")
        return value


def _within_magnitude(number: se.Basic) -> bool:
    try:
        return abs(float(number)) <= MAX_MAGNITUDE
    except (OverflowError, ValueError, TypeError):
        return False


def _describe(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return f"name {node.id!r}"
    if isinstance(node, ast.Attribute):
        return f"attribute access .{node.attr}"
    return f"syntax {type(node).__name__}"
