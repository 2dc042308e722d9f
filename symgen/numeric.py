"""Numeric evaluation of SymEngine matrices (common subexpressions shared): compiled by SymEngine's
LLVM `Lambdify` for many calls one state at a time, or interpreted over the shared nodes in NumPy
(`GraphEvaluator`) for a batch of states without compiling.

May import: expr.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import symengine as se

from .expr import post_order


def _has_llvm() -> bool:
    try:
        se.Lambdify([se.Symbol("x")], [se.Symbol("x")], backend="llvm", opt_level=0)
    except (RuntimeError, ValueError, TypeError):  # a SymEngine built without LLVM
        return False
    return True


# LLVM at opt_level 0 compiles about as fast as the interpreted "lambda" backend and evaluates
# ~50x faster (panda's Lagrangian Ȳ_std: 1.1 s to compile, 38 µs against 1.8 ms per call);
# higher levels pay 4-18 s of compilation for a further 3x, which a run of a few thousand calls
# does not recover.
BACKEND = {"backend": "llvm", "opt_level": 0} if _has_llvm() else {"backend": "lambda"}


def lambdify(args: Sequence[se.Symbol], matrix: se.DenseMatrix) -> Callable[..., np.ndarray]:
    """f(*arrays) -> ndarray of the matrix's shape; the arrays are concatenated into ``args``."""
    evaluate = lambdify_many(args, [matrix])

    def single(*arrays: np.ndarray) -> np.ndarray:
        return evaluate(*arrays)[0]

    single.batch = evaluate.batch  # type: ignore[attr-defined]  # N × len(args) -> N × (entries)
    single.broadcast = evaluate.broadcast  # type: ignore[attr-defined]
    return single


def lambdify_many(args: Sequence[se.Symbol], matrices: Sequence[se.DenseMatrix]) -> Callable[..., tuple]:
    """Several matrices in one compiled function (their common subexpressions shared):
    f(*arrays) -> a tuple of ndarrays, one per matrix."""
    shapes = [(m.rows, m.cols) for m in matrices]
    flat = [entry for m in matrices for entry in (m[r, c] for r in range(m.rows) for c in range(m.cols))]
    lam = se.Lambdify(list(args), flat, cse=True, **BACKEND)
    bounds = np.cumsum([0] + [rows * cols for rows, cols in shapes])

    def evaluate(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
        values = np.asarray(lam(np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in arrays])), dtype=float)
        return tuple(values[start:stop].reshape(shape)
                     for start, stop, shape in zip(bounds[:-1], bounds[1:], shapes, strict=True))

    # N states at once: an N × len(args) array -> N × (all entries, row-major, the matrices in order)
    evaluate.batch = lambda stacked: np.asarray(lam(np.asarray(stacked, dtype=float)), dtype=float)  # type: ignore
    evaluate.broadcast = lambda arguments, entries=None: _broadcast_batch(evaluate.batch, arguments, entries)  # type: ignore
    return evaluate


def _broadcast_batch(batch: Callable[[np.ndarray], np.ndarray], arguments: Sequence[np.ndarray | float],
                     entries: Sequence[int] | None = None) -> np.ndarray:
    """`GraphEvaluator.broadcast`'s interface by a function of N stacked states (every argument
    broadcast to the full shape first)."""
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arguments))
    shape = arrays[0].shape
    result = batch(np.stack([a.ravel() for a in arrays], axis=1))
    result = result if entries is None else result[:, list(entries)]
    return result.reshape(*shape, result.shape[-1])


# The SymEngine node types `GraphEvaluator` evaluates, by type name, as NumPy functions.
_GRAPH_FUNCTIONS: dict[str, Callable[..., np.ndarray]] = {
    "sin": np.sin, "cos": np.cos, "tan": np.tan, "asin": np.arcsin, "acos": np.arccos, "atan": np.arctan,
    "atan2": np.arctan2, "log": np.log, "Abs": np.abs, "sign": np.sign,
}
_CONSTANT = type(se.pi).__mro__[1]  # SymEngine's Constant (π, e)


class _UnsupportedNodeError(Exception):
    """A node type the graph evaluator does not know: the caller falls back to `lambdify_many`."""


def _holds(total: np.ndarray | float, operand: np.ndarray | float) -> bool:
    """Whether ``total`` is an array the result of an elementwise operation with ``operand`` fits in
    (of the same shape, or ``operand`` broadcasting into it: `GraphEvaluator.broadcast`)."""
    if not isinstance(total, np.ndarray):
        return False
    shape = np.shape(operand)
    return shape == total.shape or (len(shape) <= total.ndim and all(
        size in (1, into) for size, into in zip(reversed(shape), reversed(total.shape), strict=False)))


def _add(*terms: np.ndarray) -> np.ndarray:
    total = terms[0] + terms[1]
    for term in terms[2:]:  # into the new array the first sum made, where it is one
        total = np.add(total, term, out=total) if _holds(total, term) else total + term
    return total


def _multiply(*factors: np.ndarray) -> np.ndarray:
    product = factors[0] * factors[1]
    for factor in factors[2:]:
        product = np.multiply(product, factor, out=product) if _holds(product, factor) else product * factor
    return product


def _zero() -> float:
    return 0.0


def _same(value: np.ndarray) -> np.ndarray:
    return value


def _step(node: se.Basic, args: tuple) -> tuple[Callable[..., np.ndarray], tuple]:
    """The NumPy function of one node and the arguments it reads (the exponent of an integer or
    square-root power is part of the function, not an argument)."""
    kind = type(node).__name__
    if kind == "Add":
        return _add, args
    if kind == "Mul":
        return _multiply, args
    if kind == "Pow":
        base, exponent = args
        if base == se.E:
            return np.exp, (exponent,)
        if isinstance(exponent, se.Integer):
            power = int(exponent)
            return (lambda b: b**power), (base,)
        if exponent == se.Rational(1, 2):
            return np.sqrt, (base,)
        return np.power, args
    if kind in _GRAPH_FUNCTIONS:
        return _GRAPH_FUNCTIONS[kind], args
    raise _UnsupportedNodeError(kind)


class GraphEvaluator:
    """SymEngine expressions evaluated node by node in NumPy, each distinct subexpression once.

    No compilation and no common-subexpression search: the expressions of a derivation already share
    their repeated subtrees (one object each), so a walk memoised on the node is linear in the
    distinct nodes.  SymEngine's CSE, which `Lambdify(cse=True)` runs first, grows much faster on
    these graphs (iCub's 10-joint Ȳ_std, 6151 distinct nodes: 6.6 s of CSE, then the LLVM compile; the
    walk here 0.05 s), and each evaluation runs one NumPy operation per node over a whole batch of
    states, so evaluating at a few dozen states costs milliseconds."""

    def __init__(self, args: Sequence[se.Symbol], flat: Sequence[se.Basic]) -> None:
        slots: dict[se.Basic, int] = {a: i for i, a in enumerate(args)}
        self.width = len(args)
        self.steps: list[tuple[Callable[..., np.ndarray], tuple[int, ...]]] = []
        for node in post_order(flat, slots):
            if node.is_Number or isinstance(node, _CONSTANT):
                self._append(slots, node, (lambda value=float(node): value), ())
            elif isinstance(node, se.Symbol):
                raise ValueError(f"free symbol {node} is not an argument")
            else:
                function, operands = _step(node, node.args)
                self._append(slots, node, function, tuple(slots[a] for a in operands))
        self.outputs = [slots[entry] for entry in flat]
        self._specialised: dict[tuple[int, ...], list] = {}
        self._plans: dict[tuple, list[tuple[bool, tuple[int, ...], tuple[int, ...]]]] = {}

    def _append(self, slots: dict, node: se.Basic, function: Callable[..., np.ndarray],
                operands: tuple[int, ...]) -> None:
        slots[node] = self.width + len(self.steps)
        self.steps.append((function, operands))

    def _without(self, zero: tuple[int, ...]) -> list[tuple[Callable[..., np.ndarray], tuple[int, ...]]]:
        """The steps with the arguments ``zero`` exactly 0: a product with a zero factor is 0 (for finite
        factors) and a zero term leaves a sum, so the nodes that only carry a zero velocity or
        acceleration (Ȳ at q̇ = 0, the gains' poses) are not evaluated.  Cached per set of zero arguments."""
        if zero in self._specialised:
            return self._specialised[zero]
        is_zero = [False] * (self.width + len(self.steps))
        for i in zero:
            is_zero[i] = True
        steps = []
        for k, (function, operands) in enumerate(self.steps):
            slot = self.width + k
            if function is _multiply and any(is_zero[i] for i in operands):
                is_zero[slot] = True
                steps.append((_zero, ()))
            elif function is _add and any(is_zero[i] for i in operands):
                kept = tuple(i for i in operands if not is_zero[i])
                is_zero[slot] = not kept
                steps.append((_add, kept) if len(kept) > 1 else (_same, kept) if kept else (_zero, ()))
            else:
                steps.append((function, operands))
        self._specialised[zero] = steps
        return steps

    def batch(self, stacked: np.ndarray) -> np.ndarray:
        """An N × (arguments) array -> N × (entries)."""
        stacked = np.atleast_2d(np.asarray(stacked, dtype=float))
        zero = tuple(i for i in range(self.width) if not stacked[:, i].any())
        values: list = [np.ascontiguousarray(stacked[:, i]) for i in range(self.width)]
        append = values.append
        with np.errstate(all="ignore"):  # inf and NaN are values here, as in the compiled functions
            for function, operands in self._without(zero) if zero else self.steps:
                append(function(*[values[i] for i in operands]))
        result = np.empty((len(stacked), len(self.outputs)))
        for column, slot in enumerate(self.outputs):
            result[:, column] = values[slot]
        return result

    def broadcast(self, arguments: Sequence[np.ndarray | float], entries: Sequence[int] | None = None) -> np.ndarray:
        """The entries (all, or those of index ``entries``) at the arguments given as arrays that broadcast
        against each other (one per argument): shape (their broadcast shape) × (entries).  A node reading
        only arguments of a small shape is evaluated at that shape, once: Ȳ at q̇_r = e_j for every j and
        N configurations takes q as N values and q̇_r,k as the n values δ_jk, so the nodes of q alone (the
        trigonometry, the link Jacobians) run at N values, not n·N.  Per element the same operations as
        `batch`; only the nodes the entries need run, and each value is dropped after its last reader
        and written into the result when computed (n·N values per node would otherwise all stay)."""
        values: list = [np.asarray(a, dtype=float) for a in arguments]
        zero = tuple(i for i, value in enumerate(values) if not value.any())
        shape = np.broadcast_shapes(*(value.shape for value in values))
        outputs = self.outputs if entries is None else [self.outputs[i] for i in entries]
        steps = self._without(zero) if zero else self.steps
        result = np.empty((*shape, len(outputs)))
        for column, slot in enumerate(outputs):
            if slot < self.width:  # an entry that is an argument
                result[..., column] = values[slot]
        append = values.append
        with np.errstate(all="ignore"):
            for (function, operands), (needed, columns, dead) in zip(steps, self._plan(zero, outputs, steps),
                                                                     strict=True):
                append(function(*[values[i] for i in operands]) if needed else None)
                for column in columns:  # an entry is written when computed, not kept to the end
                    result[..., column] = values[-1]
                for slot in dead:
                    values[slot] = None
        return result

    def _plan(self, zero: tuple[int, ...], outputs: list[int],
              steps: list) -> list[tuple[bool, tuple[int, ...], tuple[int, ...]]]:
        """Per step of ``steps``: whether one of ``outputs`` needs it, the columns of ``outputs`` it is,
        and the slots to drop after it (their last reader, or itself where only an output reads it);
        cached per set of zero arguments and outputs."""
        key = (zero, tuple(outputs))
        if key not in self._plans:
            needed = set(outputs)
            for k in range(len(steps) - 1, -1, -1):
                if self.width + k in needed:
                    needed.update(steps[k][1])
            last: dict[int, int] = {}
            for k, (_function, operands) in enumerate(steps):
                if self.width + k in needed:
                    last[self.width + k] = k  # read by no later step: dropped once written
                    for slot in operands:
                        last[slot] = k
            columns: list[list[int]] = [[] for _ in steps]
            for column, slot in enumerate(outputs):
                if slot >= self.width:
                    columns[slot - self.width].append(column)
            dead: list[list[int]] = [[] for _ in steps]
            for slot, k in last.items():
                if slot >= self.width:  # the arguments stay (the caller's arrays)
                    dead[k].append(slot)
            self._plans[key] = [(self.width + k in needed, tuple(c), tuple(d))
                                for k, (c, d) in enumerate(zip(columns, dead, strict=True))]
        return self._plans[key]


def evaluate_many(args: Sequence[se.Symbol], matrices: Sequence[se.DenseMatrix]) -> Callable[..., tuple]:
    """`lambdify_many`'s interface (a call on one state and ``.batch``) by `GraphEvaluator`, without
    compiling: for expressions evaluated at a few dozen states.  Falls back to `lambdify_many` for a
    node type it does not know."""
    shapes = [(m.rows, m.cols) for m in matrices]
    flat = [entry for m in matrices for entry in (m[r, c] for r in range(m.rows) for c in range(m.cols))]
    try:
        graph = GraphEvaluator(args, flat)
    except _UnsupportedNodeError:
        return lambdify_many(args, matrices)
    bounds = np.cumsum([0] + [rows * cols for rows, cols in shapes])

    def evaluate(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
        values = graph.batch(np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in arrays])[None, :])[0]
        return tuple(values[start:stop].reshape(shape)
                     for start, stop, shape in zip(bounds[:-1], bounds[1:], shapes, strict=True))

    evaluate.batch = graph.batch  # type: ignore[attr-defined]
    evaluate.broadcast = graph.broadcast  # type: ignore[attr-defined]
    return evaluate


def evaluate_matrix(args: Sequence[se.Symbol], matrix: se.DenseMatrix) -> Callable[..., np.ndarray]:
    """`lambdify`'s interface by `evaluate_many`."""
    evaluate = evaluate_many(args, [matrix])

    def single(*arrays: np.ndarray) -> np.ndarray:
        return evaluate(*arrays)[0]

    single.batch = evaluate.batch  # type: ignore[attr-defined]
    single.broadcast = evaluate.broadcast  # type: ignore[attr-defined]
    return single


# J̄'s conditioning, shared by `check` and the verification of `generate` so that both accept the
# same arms.  Skeel's condition number cond(J) = ‖ |J⁻¹| |J| ‖_∞ is invariant under row scaling,
# i.e. under the units of each task coordinate (a task in millimetres, links of 0.1 mm), and
# bounds the error of an LU solve with partial pivoting, which is what the step does.
WELL_CONDITIONED = 1e3  # the step is verified at states with cond(J̄) at most this
SINGULAR = 1e9  # cond(J̄) above this (or no inverse): numerically singular
MIN_WELL_CONDITIONED_FRACTION = 0.05  # below this share of random configurations, J̄ is unusable


def skeel_conditions(matrices: np.ndarray) -> np.ndarray:
    """`skeel_condition` of each matrix of a stack (N × n × n), in one batched inverse: the URDF
    import scores ~150 candidate tasks at 200 configurations each (the per-matrix calls were 60 % of
    iCub's import).  A stack with a singular matrix falls back to one inverse per matrix."""
    finite = np.isfinite(matrices).all(axis=(1, 2))
    safe = np.where(finite[:, None, None], matrices, 0.0)
    try:
        inverse = np.linalg.inv(safe)
    except np.linalg.LinAlgError:
        return np.array([skeel_condition(matrix) for matrix in matrices])
    with np.errstate(all="ignore"):
        values = (np.abs(inverse) @ np.abs(safe)).sum(axis=2).max(axis=1)
    return np.where(finite & np.isfinite(values), values, np.inf)


def skeel_condition(matrix: np.ndarray) -> float:
    """‖ |A⁻¹| |A| ‖_∞ (inf for a singular or non-finite A)."""
    if not np.isfinite(matrix).all():
        return float("inf")
    try:
        inverse = np.linalg.inv(matrix)
    except np.linalg.LinAlgError:
        return float("inf")
    with np.errstate(all="ignore"):
        value = float(np.abs(np.abs(inverse) @ np.abs(matrix)).sum(axis=1).max())
    return value if np.isfinite(value) else float("inf")


def random_configurations(joint_types: Sequence[str], count: int, rng: np.random.Generator,
                          limits: Sequence[tuple[float, float] | None] | None = None) -> np.ndarray:
    """Random joint positions: revolute uniform in [−π, π], prismatic uniform in [−0.5, 0.5] m, or
    uniform within a joint's ``limits`` where given."""
    q = rng.uniform(-np.pi, np.pi, size=(count, len(joint_types)))
    for i, kind in enumerate(joint_types):
        if kind == "prismatic":
            q[:, i] = rng.uniform(-0.5, 0.5, size=count)
    for i, bounds in enumerate(limits or ()):
        if bounds is not None:
            q[:, i] = rng.uniform(bounds[0], bounds[1], size=count)
    return q



def equilibrated_conditions(matrices: np.ndarray) -> np.ndarray:
    """The 2-norm condition κ₂(R A_k C) of each matrix of a stack (N × n × n), with one pair of positive
    diagonal scalings for the whole stack: R makes the median over the stack of each row's 2-norm 1,
    then C the median of each column's (of R A_k).  A fixed scaling of a row (the units of a task
    coordinate: mm for m) is absorbed by R exactly, and the columns (rad of a revolute, m of a
    prismatic joint) are put on one footing by C; yet, unlike Skeel's condition, which is invariant
    to the row scaling of each matrix on its own, the score sees a row that shrinks at one
    configuration of the stack against the others: a task coordinate the arm can barely move there
    (the stretched arm).  inf for a non-finite or singular matrix."""
    matrices = np.asarray(matrices, dtype=float)
    finite = np.isfinite(matrices).all(axis=(1, 2))
    if not finite.any():
        return np.full(len(matrices), np.inf)
    safe = np.where(finite[:, None, None], matrices, 0.0)

    def unit(scales: np.ndarray) -> np.ndarray:  # 1 / the median norm; a row or column that is 0: 1
        return np.where(scales > 0, 1.0 / np.where(scales > 0, scales, 1.0), 1.0)

    rows = unit(np.median(np.linalg.norm(safe[finite], axis=2), axis=0))
    scaled = safe * rows[:, None]
    scaled = scaled * unit(np.median(np.linalg.norm(scaled[finite], axis=1), axis=0))
    with np.errstate(all="ignore"):
        values = np.linalg.cond(scaled)
    return np.where(finite & np.isfinite(values), values, np.inf)
