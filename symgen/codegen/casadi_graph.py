"""SymEngine expressions → CasADi SX graphs, sharing every repeated subexpression.

The walk is iterative (a 7-DOF regressor is deep enough to overflow Python's
recursion limit) and memoised on the SymEngine node, so a subexpression that occurs
many times becomes one SX node: sin(q2) is computed once however often it appears.
Only the node types listed in ``_BUILDERS`` are known; anything else is refused by
name rather than guessed at.  (`lambdify` into CasADi would rebuild every occurrence
separately and multiply the operation count by about 100 on a 6-DOF arm.)  The operations are recorded
first and made level by level, the sums and products of a level in one vector call each (`_Graph`).

May import: expr and the modules of its own package.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction

import casadi as ca
import symengine as se

from ..expr import post_order

_CONSTANT = type(se.pi).__mro__[1]  # SymEngine's Constant (π, e), not exported by name


class UnsupportedExpressionError(TypeError):
    """A SymEngine node type that has no CasADi counterpart here."""


def _power(base: ca.SX, exponent: se.Basic, converted_exponent: ca.SX) -> ca.SX:
    if isinstance(exponent, se.Integer):
        k = int(exponent)
        if k == 2:
            return base**2  # OP_SQ
        if k == -1:
            return 1 / base
        if k == -2:
            return 1 / base**2
        return base**k
    if isinstance(exponent, se.Rational) and Fraction(str(exponent)) == Fraction(1, 2):
        return ca.sqrt(base)
    return ca.power(base, converted_exponent)


def _number(node: se.Basic) -> float:
    return float(node)


_FUNCTIONS: dict[str, Callable[..., ca.SX]] = {
    "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "asin": ca.asin, "acos": ca.acos, "atan": ca.atan,
    "atan2": ca.atan2, "log": ca.log, "Abs": ca.fabs,
    "sign": ca.sign,  # Coulomb friction's sgn(q̇); each printer writes it NaN-free with sgn(0) = 0
}


def to_casadi(expressions: Sequence[se.Basic], symbols: Mapping[se.Symbol, ca.SX],
              symengine_cse: bool = True, definitions: Mapping[se.Symbol, se.Basic] | None = None) -> list[ca.SX]:
    """Convert ``expressions``; ``symbols`` maps each free SymEngine symbol to an SX scalar.

    SymEngine's common-subexpression elimination runs first: it finds sums and products
    shared between entries that the node-by-node memo alone would not (≈15 % fewer
    operations on a 7-DOF regressor).  Its cost grows faster than the expressions (the fused step
    kernel of a 12-DOF arm: 7.8 s of 9.3 s), so ``symengine_cse=False`` leaves the sharing to the
    memo and CasADi's own CSE for hyper-redundant arms.

    ``definitions``: symbols of ``expressions`` that stand for expressions of the inputs
    (`dynamics.printed_model.Atoms`).  They go through the one CSE with the expressions, so that
    what both contain (a cos(q_i) times a link length) is computed once.
    """
    graph = _Graph(symbols)
    defined = dict(definitions or {})
    roots = [*defined.values(), *expressions]
    replacements, reduced = se.cse(roots) if symengine_cse else ([], roots)
    # the definitions come first, so their common subexpressions are numbered (and converted) before
    # any that contains one of their symbols: a definition is converted where it is first used
    pending = dict(zip(defined, reduced[:len(defined)], strict=True))
    for symbol, expression in replacements:
        _convert(expression, graph, pending)
        graph.memo[symbol] = graph.memo[expression]
    outputs = reduced[len(defined):]
    for expression in outputs:
        _convert(expression, graph, pending)
    values = graph.evaluate()
    return [values[graph.memo[expression]] for expression in outputs]


def substitute(expressions: Sequence[se.Basic], mapping: Mapping[se.Basic, se.Basic]) -> list[se.Basic]:
    """``expressions`` with every subexpression that is a key of ``mapping`` replaced, keeping the sharing.

    SymEngine's `subs` (and `xreplace`, `msubs`) rebuilds equal subexpressions as distinct objects:
    the result compares equal to this one, but then every lookup of a repeated node in the memo of
    `to_casadi` is a deep comparison instead of a pointer test (the step_dynamics kernel of a 20-DOF
    arm: 198 s of conversion instead of a few).  Here each distinct node is rebuilt once (memo on the
    original, whose repeated nodes are shared objects) and nodes without a replaced descendant are
    kept as they are, so the result shares what the input shared."""
    memo: dict[se.Basic, se.Basic] = dict(mapping)
    changed = set(mapping)  # the nodes whose value is not the node itself
    for root in expressions:
        stack = [(root, False)]
        while stack:
            node, children_done = stack.pop()
            if node in memo:
                continue
            args = node.args
            if not args:
                memo[node] = node
            elif not children_done:
                stack.append((node, True))
                stack.extend((arg, False) for arg in args if arg not in memo)
            else:
                if any(arg in changed for arg in args):
                    memo[node] = node.func(*(memo[arg] for arg in args))
                    changed.add(node)
                else:
                    memo[node] = node
    return [memo[root] for root in expressions]


class _Graph:
    """The CasADi operations of a conversion, recorded first and then made level by level: each SX
    operation called from Python costs ~20 µs of overload resolution, and one call on a vector of
    operands makes the same scalar nodes (the same graph, the same generated code) for ~5 µs each."""

    def __init__(self, symbols: Mapping[se.Symbol, ca.SX]) -> None:
        self.values: list[ca.SX | None] = []  # per value id: its SX (leaves at once, operations later)
        self.operations: list[tuple[str, tuple[int, ...], object]] = []  # per value id: (kind, operands, extra)
        self.memo: dict[se.Basic, int] = {}  # SymEngine node -> value id
        for symbol, value in symbols.items():
            self.memo[symbol] = self.leaf(value)

    def leaf(self, value: ca.SX) -> int:
        self.values.append(value)
        self.operations.append(("leaf", (), None))
        return len(self.values) - 1

    def operation(self, kind: str, operands: tuple[int, ...], extra: object = None) -> int:
        self.values.append(None)
        self.operations.append((kind, operands, extra))
        return len(self.values) - 1

    def evaluate(self) -> list[ca.SX]:
        """Every value: the operations grouped by their depth in the graph and by kind, each group of
        `+` or `*` in one vector operation, the others one by one."""
        depth = [0] * len(self.values)
        groups: dict[tuple[int, str], list[int]] = {}
        for k, (kind, operands, _extra) in enumerate(self.operations):
            if kind != "leaf":
                depth[k] = 1 + max(depth[a] for a in operands)
                groups.setdefault((depth[k], kind), []).append(k)
        values = self.values
        for (_depth, kind), members in sorted(groups.items()):
            if kind in _VECTOR and len(members) > 1:
                columns = [ca.vertcat(*[values[self.operations[k][1][i]] for k in members]) for i in range(2)]
                for k, value in zip(members, ca.vertsplit(_VECTOR[kind](*columns)), strict=True):
                    values[k] = value
            else:
                for k in members:
                    _kind, operands, extra = self.operations[k]
                    values[k] = _SCALAR[kind](*[values[a] for a in operands], extra)
        return values


_VECTOR: dict[str, Callable[[ca.SX, ca.SX], ca.SX]] = {"plus": ca.plus, "times": ca.times}
_SCALAR: dict[str, Callable[..., ca.SX]] = {
    "plus": lambda a, b, _extra: a + b,
    "times": lambda a, b, _extra: a * b,
    "neg": lambda a, _extra: -a,
    "exp": lambda a, _extra: ca.exp(a),
    "power": lambda base, converted_exponent, exponent: _power(base, exponent, converted_exponent),
    **{name: (lambda *args, f=f: f(*args[:-1])) for name, f in _FUNCTIONS.items()},
}


def _convert(root: se.Basic, graph: _Graph, pending: Mapping[se.Symbol, se.Basic]) -> None:
    memo = graph.memo
    for node in post_order([root], memo):
        if node.is_Number or isinstance(node, _CONSTANT):
            memo[node] = graph.leaf(ca.SX(_number(node)))
        elif isinstance(node, se.Symbol):
            if node not in pending:
                raise UnsupportedExpressionError(f"free symbol {node} is not an input of the function")
            _convert(pending[node], graph, pending)
            memo[node] = memo[pending[node]]
        else:
            args = node.args
            memo[node] = _build(node, [memo[arg] for arg in args], args, graph)


def _balanced_ids(items: Sequence[int], kind: str, graph: _Graph) -> int:
    """Pairwise reduction: a sum of k terms has depth log2(k), not k.  Long sums (Σ_j Ȳ_ij φ_j
    in Vm, M) are otherwise one chain of dependent additions, bound by the adder's latency."""
    level = list(items)
    while len(level) > 1:
        paired = [graph.operation(kind, (level[i], level[i + 1])) for i in range(0, len(level) - 1, 2)]
        level = paired + ([level[-1]] if len(level) % 2 else [])
    return level[0]


def _build(node: se.Basic, converted: list[int], args: tuple, graph: _Graph) -> int:
    kind = type(node).__name__
    if kind == "Add":
        return _balanced_ids(converted, "plus", graph)
    if kind == "Mul":
        if len(args) == 2 and args[0] == -1:
            return graph.operation("neg", (converted[1],))
        return _balanced_ids(converted, "times", graph)
    if kind == "Pow":
        if args[0] == se.E:
            return graph.operation("exp", (converted[1],))
        return graph.operation("power", (converted[0], converted[1]), args[1])
    if kind in _FUNCTIONS:
        return graph.operation(kind, tuple(converted))
    raise UnsupportedExpressionError(f"SymEngine node type {kind!r} has no CasADi counterpart")
