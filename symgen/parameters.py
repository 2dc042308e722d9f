"""Linear parameterization (Property 3, Eq. 4): standard and base parameters, Y and Ȳ (Eq. 19).

Fourth stage of the flow.  The dynamics derived with symbolic standard parameters are
linear in them, so each column of the regressor is a derivative.  The base (minimal)
parameters are found numerically and made exact:

1. columns of Y_std are sampled at random states and kept greedily in a preference order
   (inertia before first moments before masses, base link first), so a kept parameter
   absorbs the ones it cannot be told apart from, as in ZZ2R = ZZ2 + m3·l2²;
2. the dependency K with Y_D = Y_B·K is solved *exactly* from rational samples: each q_i
   is chosen with rational sin/cos (2t/(1+t²), (1−t²)/(1+t²)), so every entry evaluates
   to an exact number, and the solution is checked exactly on further rows;
3. φ_b = φ_B + K·φ_D, Y = Y_std[:, B], and the same K serves Ȳ (it is linear in M, Vm, G).

May import: description, dynamics, errors, expr, numeric.
"""

from __future__ import annotations

import functools
import operator
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import symengine as se
import sympy
from sympy.polys.domains import QQ
from sympy.polys.matrices import DomainMatrix

from .description import Robot, joint_symbols
from .dynamics.lagrange import joint_parameter_values, link_parameters, standard_parameter_names
from .dynamics.rnea import Geometry, rnea_regressor
from .errors import GenerationError, RobotFileError, listing
from .expr import post_order
from .numeric import evaluate_matrix

# Preference within a link: a parameter earlier in this list is kept, later ones are grouped into it.
# The armature IA comes last: where its column is a link's (ZZ1 of a first joint about z, I_a,1 q̈_1 and
# ZZ1 q̈_1 alike), the link parameter is kept and absorbs it, ZZ1R = ZZ1 + IA1 (+ ...), as in the literature.
PREFERENCE = ("ZZ", "XX", "XY", "XZ", "YZ", "MX", "MY", "FV", "FC", "YY", "MZ", "M", "IA")
INDEPENDENCE_TOLERANCE = 1e-8  # residual norm of a normalised column that still counts as new


def regressor_symbols(n: int) -> dict[str, list[se.Symbol]]:
    """Symbols of the regressors' arguments: q̈ for Y; q̇_r, q̈_r for Ȳ."""
    return {name: [se.Symbol(f"{name}{i + 1}") for i in range(n)] for name in ("qdd", "qr_d", "qr_dd")}


@dataclass
class BaseParameter:
    name: str
    expression: sympy.Expr  # exact, in the standard parameters
    nominal: sympy.Expr  # exact value from the robot file
    kept: str  # the standard parameter that carries it


@dataclass
class Parameterization:
    """Standard and base parameters with their regressors (n × p, row-major)."""

    robot: Robot
    standard_names: list[str]
    standard_nominal: list[sympy.Expr]
    no_effect: list[str]  # standard parameters that do not affect the dynamics at all
    base: list[BaseParameter]
    Y_std: se.DenseMatrix  # (q, qd, qdd)
    Y: se.DenseMatrix  # (q, qd, qdd)
    Ybar: se.DenseMatrix  # (q, qd, qr_d, qr_dd), Eq. (19)
    regressors: StandardRegressors  # Ȳ_std, symbolic and compiled
    kept_columns: list[int]  # Y = Y_std[:, kept_columns]
    known: dict[str, sympy.Expr] = field(default_factory=dict)  # base name -> value
    exact: bool = True  # False: dependency coefficients are floating point (irrational DH trig)
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def p(self) -> int:
        return len(self.base)

    @property
    def names(self) -> list[str]:
        return [b.name for b in self.base]

    @property
    def nominal(self) -> np.ndarray:
        return np.array([float(b.nominal) for b in self.base])

    @property
    def estimated(self) -> list[int]:
        """Indices of the base parameters the adaptive law estimates."""
        return [i for i, b in enumerate(self.base) if b.name not in self.known]

    def standard_in_base(self, phi: list[se.Basic]) -> list[se.Basic]:
        """φ_std with each kept standard parameter set to its base parameter in ``phi`` and the others 0:
        then Ȳ_std φ_std = Ȳ φ, since Ȳ's columns are the kept columns of Ȳ_std."""
        by_kept = {b.kept: value for b, value in zip(self.base, phi, strict=True)}
        return [by_kept.get(name, se.Integer(0)) for name in self.standard_names]


@dataclass(frozen=True)
class StandardRegressors:
    """Ȳ_std(q, q̇, q̇_r, q̈_r) and Y_std(q, q̇, q̈) = Ȳ_std at q̇_r = q̇, q̈_r = q̈, by the recursive
    Newton–Euler equations (`dynamics.rnea.rnea_regressor`, O(n²) columns of O(n) operations;
    differentiating the Lagrangian instead grows like n⁵ and took 39 s at n = 8), with Ȳ_std
    compiled once for every numeric use in a run."""

    ybar: se.DenseMatrix
    y: se.DenseMatrix
    args: list  # of y: q, qd, qdd
    evaluate_ybar: Callable[..., np.ndarray]  # (q, qd, qr_d, qr_dd) -> n × N

    def evaluate_y(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        return self.evaluate_ybar(q, qd, qd, qdd)


def parameterize(robot: Robot, seed: int = 0, regressors: StandardRegressors | None = None) -> Parameterization:
    """Base parameters, Y and Ȳ of ``robot`` (which must have `links`); ``regressors`` when the
    caller has derived them already (`symgen.derivation.Derivation` does)."""
    start = time.perf_counter()
    names = standard_parameter_names(robot)
    regressors = regressors or standard_regressors(robot, *joint_symbols(robot.n))
    seconds = {"regressor": time.perf_counter() - start}
    t1 = time.perf_counter()
    rng = np.random.default_rng(seed)
    order = preference_order(names)
    float_rows = sample_float(regressors, robot, rng, rows_needed=2 * len(names))
    scale = np.linalg.norm(float_rows, axis=0)
    no_effect = [names[k] for k in range(len(names)) if scale[k] <= 1e-12 * max(scale.max(), 1e-300)]
    kept = independent_columns(float_rows, [k for k in order if names[k] not in no_effect])
    kept.sort()
    dependent = [k for k in range(len(names)) if k not in kept and names[k] not in no_effect]
    coefficients, exact = dependencies(regressors, robot, kept, dependent, rng)
    seconds["base_parameters"] = time.perf_counter() - t1
    nominal_std = standard_nominal_values(robot)
    base = build_base_parameters(names, kept, dependent, coefficients, nominal_std)
    columns = list(kept)
    result = Parameterization(
        robot=robot, standard_names=names, standard_nominal=nominal_std, no_effect=no_effect,
        base=base, Y_std=regressors.y, Y=_columns(regressors.y, columns), Ybar=_columns(regressors.ybar, columns),
        regressors=regressors, kept_columns=columns, seconds=seconds, exact=exact,
    )
    result.known = known_parameters(robot, result)
    result.seconds["total"] = time.perf_counter() - start
    return result


def standard_regressors(robot: Robot, q: list[se.Symbol], qd: list[se.Symbol],
                        geometry: Geometry | None = None) -> StandardRegressors:
    """Y_std and Ȳ_std (Eq. 19) of ``robot`` in the standard parameters, by Newton–Euler."""
    sym = regressor_symbols(robot.n)
    ybar = rnea_regressor(robot, q, qd, sym["qr_d"], sym["qr_dd"], geometry)
    y = rnea_regressor(robot, q, qd, qd, sym["qdd"], geometry)
    # evaluated at a few dozen states per run (the samples below, the gains' poses): interpreted over its
    # shared nodes, not compiled (iCub's 10 joints: 7 s of CSE and LLVM, unsnapped minutes, against 0.05 s)
    evaluate = evaluate_matrix(list(q) + list(qd) + sym["qr_d"] + sym["qr_dd"], ybar)
    return StandardRegressors(ybar, y, list(q) + list(qd) + sym["qdd"], evaluate)


def preference_order(names: list[str]) -> list[int]:
    """Column order for the greedy choice: link by link from the base, PREFERENCE within a link."""
    def key(k: int) -> tuple[int, int]:
        name = names[k]
        kind = name.rstrip("0123456789")
        return int(name[len(kind):]), PREFERENCE.index(kind)
    return sorted(range(len(names)), key=key)


def independent_columns(matrix: np.ndarray, order: list[int]) -> list[int]:
    """Greedy: walk ``order`` and keep each column not in the span of those kept before."""
    basis: list[np.ndarray] = []
    kept = []
    for k in order:
        v = matrix[:, k] / np.linalg.norm(matrix[:, k])
        for _ in range(2):  # Gram–Schmidt, twice for numerical orthogonality
            for b in basis:
                v = v - (b @ v) * b
        norm = np.linalg.norm(v)
        if norm > INDEPENDENCE_TOLERANCE:
            basis.append(v / norm)
            kept.append(k)
    return kept


def _state_count(robot: Robot, rows_needed: int) -> int:
    return -(-rows_needed // robot.n) + 4


def sample_float(regressors: StandardRegressors, robot: Robot, rng: np.random.Generator,
                 rows_needed: int) -> np.ndarray:
    """Y_std stacked over random states (floats)."""
    n, count = robot.n, _state_count(robot, rows_needed)
    states = [(rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)) for _ in range(count)]
    # Y_std = Ȳ_std at q̇_r = q̇, q̈_r = q̈; all states in one batch, each state's n rows in order
    stacked = np.array([np.concatenate([q, qd, qd, qdd]) for q, qd, qdd in states])
    return regressors.evaluate_ybar.batch(stacked).reshape(count * n, regressors.ybar.cols)


def exact_state(robot: Robot, q: list, rng: np.random.Generator) -> dict:
    """A random state with exact rational sin/cos of every revolute joint angle."""
    values = {}
    for joint, qi in zip(robot.joints, q, strict=True):
        t = Fraction(int(rng.integers(1, 12)), int(rng.integers(1, 12)))
        if joint.type == "revolute":
            values[se.sin(qi)] = _rational(2 * t / (1 + t * t))
            values[se.cos(qi)] = _rational((1 - t * t) / (1 + t * t))
        else:
            values[qi] = _rational(t - 1)
    return values


def _rational(value: Fraction) -> se.Basic:
    return se.Integer(value.numerator) / se.Integer(value.denominator)


def sample_exact(y_std: se.DenseMatrix, args: list, robot: Robot, rng: np.random.Generator,
                 states: int) -> list[list]:
    """Y_std stacked over exact states: rows of exact rationals (SymPy's QQ), each state's n rows in order.

    Y_std's graph is walked once, each distinct node evaluated over all states at once in exact
    rational arithmetic (the nodes are shared between the entries: 1508 for Panda's 539 entries;
    substituting each state into the matrix instead walked every entry's tree, 0.5 s of Panda's
    parameterization).  A node that is not rational at an exact state (sin of a sum, a bare
    revolute angle, an irrational constant) raises `IrrationalTrigError`, as a substitution would
    have left it unevaluated."""
    n = robot.n
    q, rest = args[:n], args[n:]
    draws = []
    for _ in range(states):  # the draws in their order: the joints' exact sin/cos, then the other arguments
        values = exact_state(robot, q, rng)
        values.update({s: se.Integer(int(rng.integers(-9, 10))) / int(rng.integers(1, 10)) for s in rest})
        draws.append(values)
    memo: dict[se.Basic, object] = {}
    for key in draws[0]:
        memo[key] = np.empty(states, dtype=object)
        memo[key][:] = [_exact_number(values[key]) for values in draws]
    flat = [y_std[r, c] for r in range(y_std.rows) for c in range(y_std.cols)]
    try:
        for node in post_order(flat, memo):
            memo[node] = _exact_node(node, memo)
    except ZeroDivisionError:  # a division by a quantity that is 0 at this state: not a rational value
        raise IrrationalTrigError from None
    columns = [np.broadcast_to(np.asarray(memo[entry], dtype=object), (states,)) for entry in flat]
    cols = y_std.cols
    return [[columns[r * cols + c][k] for c in range(cols)] for k in range(states) for r in range(y_std.rows)]


def _exact_number(value: se.Basic) -> object:
    if isinstance(value, se.Integer):
        return QQ(int(value))
    if isinstance(value, se.Rational):
        return QQ(int(value.p), int(value.q))
    raise IrrationalTrigError


def _exact_node(node: se.Basic, memo: dict) -> object:
    """One node of Y_std from its arguments' values (arrays over the states, or one number)."""
    if isinstance(node, se.Integer | se.Rational):
        return _exact_number(node)
    if not node.args or any(a not in memo for a in node.args):
        raise IrrationalTrigError  # a symbol without a value: a bare revolute angle, a constant such as pi
    values = [memo[a] for a in node.args]
    if isinstance(node, se.Add):
        return functools.reduce(operator.add, values)
    if isinstance(node, se.Mul):
        return functools.reduce(operator.mul, values)
    if isinstance(node, se.Pow) and isinstance(node.args[1], se.Integer):
        return values[0] ** int(node.args[1])
    # anything else (sgn q̇ of Coulomb friction, sin of a prismatic q): SymEngine's own value at each
    # state, which must be rational, as a substitution would have evaluated it
    count = max((len(v) for v in values if isinstance(v, np.ndarray)), default=1)
    columns = [np.broadcast_to(np.asarray(v, dtype=object), (count,)) for v in values]
    result = np.empty(count, dtype=object)
    result[:] = [_exact_number(node.func(*(se.Integer(int(x.numerator)) / se.Integer(int(x.denominator))
                                           for x in state)))
                 for state in zip(*columns, strict=True)]
    return result


def rational_dh_trig(robot: Robot) -> bool:
    """Whether every constant joint angle (α, θ offsets, origin rpy) has rational sine and cosine
    and every joint axis rational components."""
    for joint in robot.joints:
        if not all(_is_rational(c) for c in joint.axis):
            return False
        for angle in joint.constant_angles:
            if not all(_is_rational(f(angle)) for f in (se.sin, se.cos)):
                return False
    return True


def _is_rational(value: se.Basic) -> bool:
    return isinstance(value, se.Integer | se.Rational)


class ParameterizationError(GenerationError):
    """The numeric and exact analyses of the regressor disagree (badly scaled robot data)."""


class IrrationalTrigError(Exception):
    """A DH constant has irrational sine or cosine: exact rational sampling does not apply."""


def dependencies(regressors: StandardRegressors, robot: Robot, kept: list[int],
                 dependent: list[int], rng: np.random.Generator) -> tuple[sympy.Matrix, bool]:
    """K with Y_D = Y_B K, and whether it is exact.

    Exact (rational arithmetic) when every DH angle has rational sine and cosine (multiples
    of π/2 among them); otherwise a least-squares fit in floating point, checked to 1e-9.
    """
    if not dependent:
        return sympy.zeros(len(kept), 0), True
    if not rational_dh_trig(robot):  # known before sampling: skip the exact attempt
        return float_dependencies(regressors, robot, kept, dependent, rng), False
    try:
        return exact_dependencies(regressors, robot, kept, dependent, rng), True
    except IrrationalTrigError:
        return float_dependencies(regressors, robot, kept, dependent, rng), False


def float_dependencies(regressors: StandardRegressors, robot: Robot, kept: list[int],
                       dependent: list[int], rng: np.random.Generator) -> sympy.Matrix:
    samples = sample_float(regressors, robot, rng, rows_needed=4 * len(kept))
    solution, *_ = np.linalg.lstsq(samples[:, kept], samples[:, dependent], rcond=None)
    residual = np.abs(samples[:, kept] @ solution - samples[:, dependent]).max()
    if residual > 1e-9 * max(np.abs(samples).max(), 1.0):
        raise ParameterizationError(f"{robot.path}: base-parameter dependencies do not hold (residual {residual:.3g})")
    solution[np.abs(solution) < 1e-12 * max(np.abs(solution).max(), 1.0)] = 0.0
    return sympy.Matrix(solution.tolist()).applyfunc(sympy.Float)


def exact_dependencies(regressors: StandardRegressors, robot: Robot, kept: list[int],
                       dependent: list[int], rng: np.random.Generator) -> sympy.Matrix:
    """K (len(kept) × len(dependent)) with Y_D = Y_B K, solved and checked exactly."""
    exact = sample_exact(regressors.y, regressors.args, robot, rng, _state_count(robot, 2 * len(kept)))
    w_b = [[row[k] for k in kept] for row in exact]
    w_d = [[row[k] for k in dependent] for row in exact]
    rows = independent_columns(np.array([[float(x) for x in row] for row in w_b]).T, list(range(len(w_b))))
    if len(rows) < len(kept):
        raise ParameterizationError(f"{robot.path}: exact samples do not determine the base parameters")
    square = DomainMatrix([w_b[i] for i in rows], (len(rows), len(kept)), QQ)
    solution = square.lu_solve(DomainMatrix([w_d[i] for i in rows], (len(rows), len(dependent)), QQ))
    # every sampled row, the ones not solved for too, must hold exactly
    if DomainMatrix(w_b, (len(w_b), len(kept)), QQ) * solution != DomainMatrix(w_d, (len(w_d), len(dependent)), QQ):
        raise ParameterizationError(f"{robot.path}: base-parameter dependencies do not hold exactly on the check rows")
    return solution.to_Matrix()


def standard_nominal_exact(robot: Robot) -> list[se.Basic]:
    """The standard parameters' values from the robot file, exact SymEngine numbers, in the order
    of `dynamics.standard_parameter_names`."""
    values = []
    for p in link_parameters(robot, symbolic=False):
        h, inertia = p.first_moment, p.inertia
        values += [p.mass, h[0], h[1], h[2], inertia[0, 0], inertia[0, 1], inertia[0, 2],
                   inertia[1, 1], inertia[1, 2], inertia[2, 2]]
        values += [value for _, value in joint_parameter_values(p) if value is not None]
    return [v if isinstance(v, se.Basic) else se.Integer(v) for v in values]


def standard_nominal_values(robot: Robot) -> list[sympy.Expr]:
    """`standard_nominal_exact` as SymPy numbers (for the base-parameter expressions users read)."""
    return [v._sympy_() for v in standard_nominal_exact(robot)]


def build_base_parameters(names: list[str], kept: list[int], dependent: list[int],
                          coefficients: sympy.Matrix, nominal: list[sympy.Expr]) -> list[BaseParameter]:
    base = []
    for row, k in enumerate(kept):
        expression = sympy.Symbol(names[k])
        value = nominal[k]
        grouped = False
        for col, d in enumerate(dependent):
            coefficient = coefficients[row, col]
            if coefficient != 0:
                grouped = True
                expression += coefficient * sympy.Symbol(names[d])
                value += coefficient * nominal[d]
        base.append(BaseParameter(names[k] + ("R" if grouped else ""), expression, sympy.expand(value), names[k]))
    return base


def known_parameters(robot: Robot, result: Parameterization) -> dict[str, sympy.Expr]:
    """`controller.known_parameters` (typed at load): base parameters that are not estimated, at their
    declared value or the nominal one; here only the names are checked, against the base set."""
    given = robot.controller.known_parameters if robot.controller is not None else {}
    nominal = {b.name: b.nominal for b in result.base}
    known = {}
    for name, value in given.items():
        if name not in nominal:
            raise RobotFileError(robot.path, f"controller.known_parameters.{name}",
                                 f"not a base parameter (base parameters: {listing(nominal)})")
        known[name] = nominal[name] if value is None else value._sympy_()
    return known


def report(result: Parameterization) -> dict:
    """The base-parameter table as plain data (for `symgen params` and the metadata)."""
    return {
        "robot": result.robot.name,
        "standard_count": len(result.standard_names),
        "standard": [{"name": name, "nominal": float(value)}
                     for name, value in zip(result.standard_names, result.standard_nominal, strict=True)],
        "no_effect": result.no_effect,
        "base_count": result.p,
        "estimated_count": len(result.estimated),
        "exact": result.exact,
        "base": [{"index": i + 1, "name": b.name, "expression": str(b.expression), "nominal": float(b.nominal),
                  "nominal_exact": str(b.nominal), "estimated": b.name not in result.known}
                 for i, b in enumerate(result.base)],
    }


def _columns(matrix: se.DenseMatrix, columns: list[int]) -> se.DenseMatrix:
    return se.DenseMatrix(matrix.rows, len(columns), [matrix[r, c] for r in range(matrix.rows) for c in columns])


__all__ = ["BaseParameter", "Parameterization", "parameterize", "regressor_symbols"]
