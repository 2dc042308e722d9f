"""The adaptive extended-Jacobian controller of Eqs. (14)–(21): settings and a NumPy reference.

Fifth stage of the flow; imports the description (for the typed `controller:` section, already
checked at load) and the parameterization, nothing later.  `resolve_controller` is the one step
that needs the base parameters: it checks the names in `phi0` and `parameter_bounds` and the lengths
of `Gamma` and `phi0` against them, and turns the section into the controller's default state;
`reference_step` is a plain NumPy transcription of the control law that the generated C and Python
are checked against.

May import: description, errors, parameters.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import symengine as se

from .description import ControllerSection, Robot
from .errors import RobotFileError, listing
from .parameters import Parameterization

# LU pivot below PIVOT_TOLERANCE · max|B_ij| counts as singular (per real type), B the block of J̄
# that `solve_plan` leaves to factorise (J̄ itself when no row is a joint selection)
PIVOT_TOLERANCE = {"double": 1e-10, "float": 1e-5}



@dataclass(frozen=True)
class JointSelection:
    """A row of J̄ that is a constant times a unit row (a subtask y = c q_j + const): in J̄ x = b the
    unknown x_j is b_row / c, read off without elimination."""

    row: int
    joint: int
    coefficient: se.Basic  # exact, nonzero


@dataclass(frozen=True)
class SolvePlan:
    """How the step solves J̄ x = b (Eq. 16 and its derivative): the joint selections are read off,
    and only the square block of the other rows and joints is factorised (LU with partial pivoting;
    its pivot test is the SINGULAR rule).  det J̄ = ±(Π c) det(block), so J̄ is singular exactly when
    the block is.  Without selections the block is J̄ itself."""

    selections: tuple[JointSelection, ...]
    free_rows: tuple[int, ...]
    free_joints: tuple[int, ...]


def solve_plan(jbar: se.DenseMatrix) -> SolvePlan:
    """The plan for the symbolic J̄: a row qualifies when its one nonzero entry is an exact number
    and no earlier row took that joint.  At least one row stays in the block (a J̄ that is all
    selections still gets a 1 x 1 pivot test), so the block is never empty."""
    n, selections, taken = jbar.rows, [], set()
    for row in range(n):
        nonzero = [(j, jbar[row, j]) for j in range(n) if jbar[row, j] != 0]
        if len(nonzero) == 1 and nonzero[0][1].is_Number and nonzero[0][0] not in taken:
            selections.append(JointSelection(row, nonzero[0][0], nonzero[0][1]))
            taken.add(nonzero[0][0])
    if len(selections) == n:
        selections.pop()
    rows = {s.row for s in selections}
    joints = {s.joint for s in selections}
    return SolvePlan(tuple(selections), tuple(r for r in range(n) if r not in rows),
                     tuple(j for j in range(n) if j not in joints))


# Status codes of `step` (the same numbers in C and Python)
STATUS_OK = 0
STATUS_SINGULAR = 1  # J̄ numerically singular: τ = G(q, φ̂) − K_r q̇, φ̂ unchanged
STATUS_NONFINITE_INPUT = 2  # an input is NaN or ±Inf: τ = 0, φ̂ unchanged
STATUS_NONFINITE_RESULT = 3  # τ or φ̂ overflowed: τ = 0, φ̂ unchanged
STATUS_BAD_CONFIG = 4  # the state fails `configuration_problem` (or never went through init): τ = 0, φ̂ unchanged
STATUS_CODES = {
    "OK": STATUS_OK, "SINGULAR": STATUS_SINGULAR, "NONFINITE_INPUT": STATUS_NONFINITE_INPUT,
    "NONFINITE_RESULT": STATUS_NONFINITE_RESULT, "BAD_CONFIG": STATUS_BAD_CONFIG,
}
# written by `<name>_init` into the last field of the state ("symg"); a state that never went
# through init (zeroed, or stack garbage) lacks it and every step returns BAD_CONFIG
INIT_MARKER = 0x73796D67


@dataclass(frozen=True)
class ControllerSettings:
    """Default state of the generated controller; diagonal gains stored as vectors."""

    dt: float
    alpha: np.ndarray  # n, Eq. (16)
    Kr: np.ndarray  # n, Eq. (20)
    Gamma: np.ndarray  # p, Eq. (21); zero for known parameters (not adapted)
    phi0: np.ndarray  # p, φ̂(0)
    torque_limit: np.ndarray  # n; +inf where unlimited
    phi_min: np.ndarray  # p; −inf where unbounded
    phi_max: np.ndarray  # p; +inf where unbounded
    adapt: bool

    @property
    def limit_torque(self) -> bool:
        return bool(np.isfinite(self.torque_limit).any())

    @property
    def project(self) -> bool:
        return bool(np.isfinite(self.phi_min).any() or np.isfinite(self.phi_max).any())

    def as_data(self, names: list[str]) -> dict:
        def listed(v: np.ndarray) -> list:
            return [float(x) if np.isfinite(x) else None for x in v]
        return {
            "dt": self.dt, "alpha": listed(self.alpha), "Kr": listed(self.Kr),
            "Gamma": dict(zip(names, listed(self.Gamma), strict=True)),
            "phi0": dict(zip(names, listed(self.phi0), strict=True)),
            "torque_limit": listed(self.torque_limit), "adapt": self.adapt,
            "phi_min": dict(zip(names, listed(self.phi_min), strict=True)),
            "phi_max": dict(zip(names, listed(self.phi_max), strict=True)),
        }


def resolve_controller(robot: Robot, params: Parameterization) -> ControllerSettings:
    """The typed `controller:` section against the p base parameters; φ̂(0) defaults to the nominal φ
    (the declared value for a known parameter), and a known parameter is not adapted (Γ_i = 0)."""
    section = robot.controller or ControllerSection.defaults(robot.n)
    names = params.names
    gamma = _per_parameter(robot, section.Gamma, "controller.Gamma", params.p)
    gamma[[i for i, name in enumerate(names) if name in params.known]] = 0.0
    lower, upper = np.full(params.p, -np.inf), np.full(params.p, np.inf)
    for name, (low, high) in _named(robot, section.parameter_bounds, "controller.parameter_bounds", names).items():
        lower[names.index(name)], upper[names.index(name)] = low, high
    return ControllerSettings(
        dt=section.dt, alpha=np.array(section.alpha), Kr=np.array(section.Kr), Gamma=gamma,
        phi0=_initial_estimate(robot, section, params), torque_limit=joint_torque_limits(robot, section),
        phi_min=lower, phi_max=upper, adapt=section.adapt,
    )


def joint_torque_limits(robot: Robot, section: ControllerSection) -> np.ndarray:
    """The joint-side limits the step saturates τ at: `controller.torque_limit`, and where a link gives
    `motor_torque_limit` the joint-side η·N·τ_m,max; both given, the smaller one holds."""
    limit = np.array(section.torque_limit, dtype=float)
    for i, link in enumerate(robot.links or ()):
        if link.joint_torque_limit is not None:
            limit[i] = min(limit[i], link.joint_torque_limit)
    return limit


def _per_parameter(robot: Robot, value: float | tuple[float, ...], key: str, p: int) -> np.ndarray:
    """One value for all p base parameters, or a list that must have p entries."""
    if isinstance(value, tuple):
        if len(value) != p:
            raise RobotFileError(robot.path, key, f"expected {p} entries, got {len(value)}")
        return np.array(value, dtype=float)
    return np.full(p, float(value))


def _named(robot: Robot, mapping: dict, key: str, names: list[str]) -> dict:
    """``mapping`` whose keys must all be base-parameter names."""
    for name in mapping:
        if name not in names:
            expected = listing(sorted(names))
            raise RobotFileError(robot.path, f"{key}.{name}", f"unknown key (expected one of {expected})")
    return mapping


def _initial_estimate(robot: Robot, section: ControllerSection, params: Parameterization) -> np.ndarray:
    """`phi0`: a list of p values, or a mapping base-name: value (the rest nominal, or known)."""
    if isinstance(section.phi0, tuple):
        return _per_parameter(robot, section.phi0, "controller.phi0", params.p)
    phi0 = params.nominal.copy()
    for i, name in enumerate(params.names):
        if name in params.known:
            phi0[i] = float(params.known[name])
    for name, value in _named(robot, section.phi0, "controller.phi0", params.names).items():
        phi0[params.names.index(name)] = value
    return phi0


@dataclass(frozen=True)
class KinematicsFunctions:
    """Numeric x̄(q), J̄(q), J̄̇(q, q̇), Ȳ(q, q̇, q̇_r, q̈_r) used by `reference_step`."""

    xbar: Callable[[np.ndarray], np.ndarray]
    Jbar: Callable[[np.ndarray], np.ndarray]
    Jbar_dot: Callable[[np.ndarray, np.ndarray], np.ndarray]
    Ybar: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    angles: tuple[int, ...] = ()  # rows of x̄ that are Euler angles


def wrap_angle(e: np.ndarray) -> np.ndarray:
    """An angle error wrapped to (−π, π]: e − 2π·ceil((e − π)/(2π))."""
    return e - 2 * np.pi * np.ceil((e - np.pi) / (2 * np.pi))


def configuration_problem(dt: float, alpha: np.ndarray, Kr: np.ndarray, Gamma: np.ndarray, tau_max: np.ndarray,
                          phi_min: np.ndarray, phi_max: np.ndarray, pivot_tolerance: float, limit_torque: int,
                          project_parameters: int, adapt: int) -> str | None:
    """What is wrong with a controller configuration (None: nothing): the rule `<name>_check` and the
    NumPy module's `check` apply, field by field, so that all three accept the same states.

    dt > 0 and finite (Eq. 21 steps forward in time); α, K_r ≥ 0 and finite (negative α makes the
    error dynamics ė = −αe of Eq. 16 diverge, negative K_r turns the damping of Eq. 20 into positive
    feedback; 0 switches a term off, which Eq. 29 still allows: V̇ ≤ 0); Γ ≥ 0 and finite (a negative
    entry adapts φ̂ against the gradient of Eq. 21; 0 freezes it); τ_max ≥ 0 and not NaN where
    torque limiting is on (+∞: that joint unlimited; a negative bound would flip the sign of τ);
    φ_min ≤ φ_max with a finite point in between where projecting; 0 < pivot_tolerance < 1 (at or
    above 1 every J̄ is singular); the three flags 0 or 1."""
    def bad(values: np.ndarray) -> bool:
        values = np.asarray(values, dtype=float)
        return not bool((np.isfinite(values) & (values >= 0)).all())

    for name, flag in (("limit_torque", limit_torque), ("project_parameters", project_parameters),
                       ("adapt", adapt)):
        if flag not in (0, 1):
            return f"{name}: expected 0 or 1, got {flag!r}"
    if not (math.isfinite(dt) and dt > 0):
        return f"dt: expected a positive finite period, got {dt!r}"
    if not 0 < pivot_tolerance < 1:
        return f"pivot_tolerance: expected a number in (0, 1), got {pivot_tolerance!r}"
    for name, values in (("alpha", alpha), ("Kr", Kr), ("Gamma", Gamma)):
        if bad(values):
            return f"{name}: expected finite numbers >= 0"
    if limit_torque and not bool((np.asarray(tau_max, dtype=float) >= 0).all()):
        return "tau_max: expected numbers >= 0 (or inf) where limit_torque is 1"
    low, high = np.asarray(phi_min, dtype=float), np.asarray(phi_max, dtype=float)
    if project_parameters and not bool(((low <= high) & (low < math.inf) & (high > -math.inf)).all()):
        return "phi_min, phi_max: expected phi_min <= phi_max around a finite value where project_parameters is 1"
    return None


def settings_problem(settings: ControllerSettings, real: str = "double") -> str | None:
    """`configuration_problem` of the state `<name>_init` fills from ``settings``."""
    return configuration_problem(settings.dt, settings.alpha, settings.Kr, settings.Gamma, settings.torque_limit,
                                 settings.phi_min, settings.phi_max, PIVOT_TOLERANCE[real],
                                 int(settings.limit_torque), int(settings.project), int(settings.adapt))


def reference_outcome(f: KinematicsFunctions, settings: ControllerSettings, phi: np.ndarray, q: np.ndarray,
                      qd: np.ndarray, xbar_d: np.ndarray, xbar_d_dot: np.ndarray,
                      xbar_d_ddot: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """(status, τ, φ̂ after the step) with the step's documented outcomes: BAD_CONFIG, NONFINITE_INPUT
    and NONFINITE_RESULT give τ = 0 and φ̂ unchanged; overflow is judged before saturation and
    projection, which would clip an Inf.  J̄ must be invertible (no SINGULAR path here)."""
    zero = np.zeros(len(q))
    if settings_problem(settings) is not None:
        return STATUS_BAD_CONFIG, zero, phi.copy()
    if not all(np.isfinite(v).all() for v in (q, qd, xbar_d, xbar_d_dot, xbar_d_ddot, phi)):
        return STATUS_NONFINITE_INPUT, zero, phi.copy()
    with np.errstate(all="ignore"):  # an overflow is a status here, not a warning
        tau, phi_next = _control_law(f, settings, phi, q, qd, xbar_d, xbar_d_dot, xbar_d_ddot)
    if not (np.isfinite(tau).all() and np.isfinite(phi_next).all()):
        return STATUS_NONFINITE_RESULT, zero, phi.copy()
    tau = np.clip(tau, -settings.torque_limit, settings.torque_limit)
    if settings.adapt:
        phi_next = np.clip(phi_next, settings.phi_min, settings.phi_max)
    return STATUS_OK, tau, phi_next


def reference_step(f: KinematicsFunctions, settings: ControllerSettings, phi: np.ndarray, q: np.ndarray,
                   qd: np.ndarray, xbar_d: np.ndarray, xbar_d_dot: np.ndarray,
                   xbar_d_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One controller period: (τ, φ̂ after the update), on the regular path (J̄ invertible).
    A configuration that `configuration_problem` refuses raises ValueError."""
    problem = settings_problem(settings)
    if problem is not None:
        raise ValueError(f"controller configuration: {problem}")
    tau, phi_next = _control_law(f, settings, phi, q, qd, xbar_d, xbar_d_dot, xbar_d_ddot)
    tau = np.clip(tau, -settings.torque_limit, settings.torque_limit)
    if not settings.adapt:
        return tau, phi.copy()
    return tau, np.clip(phi_next, settings.phi_min, settings.phi_max)


def _control_law(f: KinematicsFunctions, settings: ControllerSettings, phi: np.ndarray, q: np.ndarray,
                 qd: np.ndarray, xbar_d: np.ndarray, xbar_d_dot: np.ndarray,
                 xbar_d_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """τ of Eq. (20) and φ̂ after Eq. (21), before saturation and projection."""
    jbar = f.Jbar(q)
    e = xbar_d - f.xbar(q).ravel()  # Eq. (14)
    if f.angles:  # an Euler angle is 2π-periodic: its error is wrapped to (−π, π]
        e[list(f.angles)] = wrap_angle(e[list(f.angles)])
    e_dot = xbar_d_dot - jbar @ qd  # Eq. (15)
    qr_d = np.linalg.solve(jbar, xbar_d_dot + settings.alpha * e)  # Eq. (16): r = q̇_r − q̇
    qr_dd = np.linalg.solve(jbar, xbar_d_ddot + settings.alpha * e_dot - f.Jbar_dot(q, qd) @ qr_d)
    r = qr_d - qd
    ybar = f.Ybar(q, qd, qr_d, qr_dd)  # Eq. (19), friction at q̇_r: F_d q̇_r, F_c sgn(q̇_r) (docs/gains.md)
    tau = ybar @ phi + settings.Kr * r + jbar.T @ e  # Eq. (20)
    if not settings.adapt:
        return tau, phi.copy()
    return tau, phi + settings.dt * settings.Gamma * (ybar.T @ r)  # Eq. (21), explicit Euler
