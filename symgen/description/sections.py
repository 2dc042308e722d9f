"""The `controller:` and `simulation:` sections of a robot file, typed and checked at load.

Part of the description stage; imports only NumPy, SymEngine, :mod:`symgen.expr` and the sibling
:mod:`.walker`.  Every key and type is checked here, so a typo in either section is reported by
`load_robot` before any derivation starts.  What needs the base parameters (the names in `phi0`,
`parameter_bounds` and `known_parameters`, the lengths of `Gamma` and `phi0`, which are p) is left to
the one resolve step after parameterization (:func:`symgen.controller.resolve_controller`, and
:func:`symgen.parameters.known_parameters` for `known_parameters`).

May import: the modules of its own package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import symengine as se

from .walker import Walker

CONTROLLER_KEYS = {
    "dt", "alpha", "Kr", "Gamma", "phi0", "torque_limit", "parameter_bounds", "adapt", "known_parameters",
}
SIMULATION_KEYS = {"q0", "qd0", "duration", "task", "subtasks", "settle_time", "substeps", "pass"}
# `simulation.pass`: the criteria of `symgen simulate`'s verdict (docs/simulation.md, "The verdict")
PASS_KEYS = {"max_joint_speed", "V_bound", "max_task_error", "V_growth", "saturated_fraction", "joint_limits",
             "final_task_error", "steps_ok"}
FINAL_ERROR_KINDS = ("position", "angle")  # the per-kind form of `final_task_error` (m, rad)
DEFAULT_DT = 0.001  # s, the controller period
DEFAULT_GAIN = 1.0  # alpha, Kr and Gamma when not given
DEFAULT_DURATION = 10.0  # s
DEFAULT_SUBSTEPS = 10  # plant steps per controller period (RK4 at dt/10)
SUBSTEPS_RANGE = (1, 1000)
TIME = se.Symbol("t")  # the one free name of a desired trajectory


@dataclass(frozen=True)
class ControllerSection:
    """`controller:` as written, defaults filled in; p-sized entries are resolved later."""

    dt: float  # s, controller period
    alpha: tuple[float, ...]  # n, Eq. (16), positive
    Kr: tuple[float, ...]  # n, Eq. (20), positive
    Gamma: float | tuple[float, ...]  # one value for all p, or a list (its length p is checked at resolve)
    phi0: tuple[float, ...] | dict[str, float]  # φ̂(0): a list of p values, or base-name: value (rest nominal)
    torque_limit: tuple[float, ...]  # n, positive; math.inf where unlimited
    parameter_bounds: dict[str, tuple[float, float]]  # base-name: (min, max); ±math.inf for a null side
    adapt: bool
    known_parameters: dict[str, se.Basic | None]  # base-name: exact value, or None for the nominal value

    @classmethod
    def defaults(cls, n: int) -> ControllerSection:
        """The section of a file that has none."""
        return cls(dt=DEFAULT_DT, alpha=(DEFAULT_GAIN,) * n, Kr=(DEFAULT_GAIN,) * n, Gamma=DEFAULT_GAIN, phi0={},
                   torque_limit=(math.inf,) * n, parameter_bounds={}, adapt=True, known_parameters={})


@dataclass(frozen=True)
class PassCriteria:
    """`simulation.pass`: when a run of `symgen simulate` counts as converged (exit 0).

    The verdict checks them in a fixed order (docs/simulation.md): diverged (max_joint_speed,
    V_bound, max_task_error; a non-finite plant state always), unstable (V_growth), saturated
    (saturated_fraction), joint_limits, not_converged (final_task_error), step_error (steps_ok).
    None switches a threshold off."""

    max_joint_speed: float | None = 1.0e3  # rad/s (m/s): |q̇_i| beyond it is divergence; the loop stops there
    V_bound: float | None = 1.0e6  # V(t) > V_bound·V(0) (Eq. 25) is divergence
    max_task_error: float | None = 10.0  # m: a position row's |e_i| beyond it is divergence
    V_growth: float | None = 0.01  # V may exceed V(0), and V(t_s) after the settle time, by this fraction only
    saturated_fraction: float | None = 0.1  # of the controller periods with any joint clipped
    joint_limits: bool = True  # every joint within its `limits` at every sample
    # |e_i| at the last sample: per kind (position rows in m, angle rows in rad) or per row (m entries)
    final_task_error: dict[str, float] | tuple[float | None, ...] | None = \
        field(default_factory=lambda: {"position": 1.0e-3, "angle": 1.0e-3})
    steps_ok: bool = True  # every step returned OK


@dataclass(frozen=True)
class SimulationSection:
    """`simulation:` as written, defaults filled in; q0 and task are required by `symgen simulate` only."""

    q0: tuple[se.Basic, ...] | None  # n exact constants
    qd0: tuple[float, ...]  # n, zero by default
    duration: float  # s, positive
    task: tuple[se.Basic, ...] | None  # x_d(t): m expressions in t and the constants
    subtasks: tuple[se.Basic, ...]  # y_d(t): n − m expressions, zero by default
    settle_time: float  # s, positive; duration / 2 by default
    substeps: int  # plant steps per controller period
    criteria: PassCriteria = field(default_factory=PassCriteria)  # `simulation.pass`
    subtasks_given: bool = True  # False: `subtasks` absent (y_d = 0 with a task, y(q0) held without one)


def controller_section(walker: Walker, value: Any, n: int) -> ControllerSection | None:
    """Read `controller:` (None when absent or empty); scalar gains broadcast over the n joints."""
    key = "controller"
    data = walker.mapping(value, key, CONTROLLER_KEYS)
    if not data:
        return None

    def gains(name: str, size: int | None) -> float | tuple[float, ...]:
        raw = data.get(name, DEFAULT_GAIN)
        if isinstance(raw, list):
            return walker.reals(raw, f"{key}.{name}", size, positive=True)
        gain = walker.real(raw, f"{key}.{name}", positive=True)
        return gain if size is None else (gain,) * size

    return ControllerSection(
        dt=walker.real(data.get("dt", DEFAULT_DT), f"{key}.dt", positive=True),
        alpha=gains("alpha", n), Kr=gains("Kr", n), Gamma=gains("Gamma", None),
        phi0=_initial_estimate(walker, data.get("phi0", {}), f"{key}.phi0"),
        torque_limit=_torque_limit(walker, data.get("torque_limit"), f"{key}.torque_limit", n),
        parameter_bounds=_bounds(walker, data.get("parameter_bounds", {}), f"{key}.parameter_bounds"),
        adapt=walker.flag(data.get("adapt", True), f"{key}.adapt"),
        known_parameters=_known(walker, data.get("known_parameters", {}), f"{key}.known_parameters"),
    )


def _initial_estimate(walker: Walker, raw: Any, key: str) -> tuple[float, ...] | dict[str, float]:
    if isinstance(raw, list):
        return walker.reals(raw, key)
    return {name: walker.real(v, f"{key}.{name}") for name, v in walker.mapping(raw, key).items()}


def _torque_limit(walker: Walker, raw: Any, key: str, n: int) -> tuple[float, ...]:
    if raw is None:
        return (math.inf,) * n
    if isinstance(raw, list):
        items = walker.sequence(raw, key, n)
        return tuple(math.inf if v is None else walker.real(v, f"{key}[{i}]", positive=True)
                     for i, v in enumerate(items))
    return (walker.real(raw, key, positive=True),) * n


def _bounds(walker: Walker, raw: Any, key: str) -> dict[str, tuple[float, float]]:
    """base-name: [min, max] for the projection of φ̂ (null: that side unbounded)."""
    bounds = {}
    for name, pair in walker.mapping(raw, key).items():
        low, high = walker.sequence(pair, f"{key}.{name}", 2)
        lower = -math.inf if low is None else walker.real(low, f"{key}.{name}[0]")
        upper = math.inf if high is None else walker.real(high, f"{key}.{name}[1]")
        if lower > upper:
            raise walker.fail(f"{key}.{name}", "lower bound above upper bound")
        bounds[name] = (lower, upper)
    return bounds


def _known(walker: Walker, raw: Any, key: str) -> dict[str, se.Basic | None]:
    """A list of base-parameter names (their nominal values), or a mapping name: value."""
    if isinstance(raw, list):
        for i, name in enumerate(raw):
            if not isinstance(name, str):
                raise walker.fail(f"{key}[{i}]", "expected a base-parameter name")
        return dict.fromkeys(raw)
    if not isinstance(raw, dict):
        raise walker.fail(key, "expected a list of base-parameter names or a mapping name: value")
    return {name: None if value is None else walker.constant_value(value, f"{key}.{name}")
            for name, value in walker.mapping(raw, key).items()}


def simulation_section(walker: Walker, value: Any, n: int, m: int) -> SimulationSection | None:
    """Read `simulation:` (None when absent or empty)."""
    key = "simulation"
    data = walker.mapping(value, key, SIMULATION_KEYS)
    if not data:
        return None
    q0 = None
    if "q0" in data:
        items = walker.sequence(data["q0"], f"{key}.q0", n)
        q0 = tuple(walker.constant_value(v, f"{key}.q0[{i}]") for i, v in enumerate(items))
    qd0 = walker.reals(data["qd0"], f"{key}.qd0", n) if "qd0" in data else (0.0,) * n
    duration = walker.real(data.get("duration", DEFAULT_DURATION), f"{key}.duration", positive=True)
    settle = walker.real(data["settle_time"], f"{key}.settle_time", positive=True) if "settle_time" in data \
        else duration / 2
    substeps = data.get("substeps", DEFAULT_SUBSTEPS)
    if isinstance(substeps, bool) or not isinstance(substeps, int) \
            or not SUBSTEPS_RANGE[0] <= substeps <= SUBSTEPS_RANGE[1]:
        raise walker.fail(f"{key}.substeps", "expected an integer between {} and {}".format(*SUBSTEPS_RANGE))
    task = _trajectory(walker, data["task"], f"{key}.task", m) if "task" in data else None
    subtasks = _trajectory(walker, data["subtasks"], f"{key}.subtasks", n - m) if "subtasks" in data \
        else (se.Integer(0),) * (n - m)  # y_d = 0 by default
    criteria = _criteria(walker, data["pass"], f"{key}.pass", m) if "pass" in data else PassCriteria()
    return SimulationSection(q0=q0, qd0=qd0, duration=duration, task=task, subtasks=subtasks,
                             settle_time=settle, substeps=substeps, criteria=criteria,
                             subtasks_given="subtasks" in data)


def _criteria(walker: Walker, value: Any, key: str, m: int) -> PassCriteria:
    """`simulation.pass`: thresholds (null: off), two switches, and the final task error per kind or per row."""
    data = walker.mapping(value, key, PASS_KEYS)
    defaults = PassCriteria()

    def threshold(name: str, upper: float | None = None, zero: bool = False) -> float | None:
        if name not in data:
            return getattr(defaults, name)
        if data[name] is None:
            return None
        number = walker.real(data[name], f"{key}.{name}")
        if number < 0 or (number == 0 and not zero) or (upper is not None and number > upper):
            where = f"between 0 and {upper:g}" if upper is not None else "at least 0" if zero else "positive"
            raise walker.fail(f"{key}.{name}", f"expected a number {where} (or null: not checked), got {number:g}")
        return number

    def switch(name: str) -> bool:
        return walker.flag(data[name], f"{key}.{name}") if name in data else getattr(defaults, name)

    final: dict[str, float] | tuple[float | None, ...] | None = defaults.final_task_error
    if "final_task_error" in data:
        raw, where = data["final_task_error"], f"{key}.final_task_error"
        if raw is None:
            final = None
        elif isinstance(raw, list):
            items = walker.sequence(raw, where, m)
            final = tuple(None if v is None else _tolerance(walker, v, f"{where}[{i}]") for i, v in enumerate(items))
        elif isinstance(raw, dict):
            given = walker.mapping(raw, where, set(FINAL_ERROR_KINDS))
            final = {kind: _tolerance(walker, given[kind], f"{where}.{kind}") if kind in given
                     else defaults.final_task_error[kind] for kind in FINAL_ERROR_KINDS}
        else:
            raise walker.fail(where, "expected a mapping {position: m, angle: rad}, a list of m tolerances "
                                     "(one per task row, in its units) or null")
    return PassCriteria(
        max_joint_speed=threshold("max_joint_speed"), V_bound=threshold("V_bound"),
        max_task_error=threshold("max_task_error"), V_growth=threshold("V_growth", zero=True),
        saturated_fraction=threshold("saturated_fraction", upper=1.0, zero=True),
        joint_limits=switch("joint_limits"), final_task_error=final, steps_ok=switch("steps_ok"),
    )


def _tolerance(walker: Walker, value: Any, key: str) -> float:
    number = walker.real(value, key)
    if not number > 0:
        raise walker.fail(key, f"expected a positive tolerance, got {number:g}")
    return number


def _trajectory(walker: Walker, value: Any, key: str, count: int) -> tuple[se.Basic, ...]:
    """Expressions in t and the constants, through the whitelist parser (never eval), twice
    differentiable in t (the loop needs ẋ̄_d and ẍ̄_d)."""
    items = walker.sequence(value, key, count)
    return tuple(walker.smooth(walker.value(v, f"{key}[{i}]", {"t": TIME}), f"{key}[{i}]")
                 for i, v in enumerate(items))
