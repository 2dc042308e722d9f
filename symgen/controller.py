"""The adaptive extended-Jacobian controller of Eqs. (14)–(21): settings and a NumPy reference.

Fifth stage of the flow.  `controller_settings` reads the robot file's `controller:`
section (gains, period, φ̂(0), limits) against the base parameters found by the
parameterization; `reference_step` is a plain NumPy transcription of the control law
that the generated C and Python are checked against.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .description import Robot, _Parser
from .errors import RobotFileError
from .parameters import Parameterization

CONTROLLER_KEYS = {
    "dt", "alpha", "Kr", "Gamma", "phi0", "torque_limit", "parameter_bounds", "adapt",
    "known_parameters",
}
DEFAULTS = {"dt": 0.001, "alpha": 1.0, "Kr": 1.0, "Gamma": 1.0, "adapt": True}
# LU pivot below PIVOT_TOLERANCE · max|J̄_ij| counts as singular (per real type)
PIVOT_TOLERANCE = {"double": 1e-10, "float": 1e-5}

# Status codes of `step` (the same numbers in C and Python)
STATUS_OK = 0
STATUS_SINGULAR = 1  # J̄ numerically singular: τ = G(q, φ̂) − K_r q̇, φ̂ unchanged
STATUS_NONFINITE_INPUT = 2  # an input is NaN or ±Inf: τ = 0, φ̂ unchanged
STATUS_NONFINITE_RESULT = 3  # τ or φ̂ overflowed: τ = 0, φ̂ unchanged
STATUS_CODES = {
    "OK": STATUS_OK, "SINGULAR": STATUS_SINGULAR, "NONFINITE_INPUT": STATUS_NONFINITE_INPUT,
    "NONFINITE_RESULT": STATUS_NONFINITE_RESULT,
}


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


def controller_settings(robot: Robot, params: Parameterization) -> ControllerSettings:
    """Read `controller:`; scalars broadcast to diagonals, φ̂(0) defaults to the nominal φ."""
    reader = _Parser(robot.path)
    reader.constants = dict(robot.constants)
    section = reader.mapping(robot.controller, "controller", CONTROLLER_KEYS)
    n, names = robot.n, params.names

    def number(value: object, key: str, positive: bool = True) -> float:
        result = float(reader.constant_value(value, key))
        if positive and result <= 0:
            raise RobotFileError(robot.path, key, f"expected a positive number, got {result:g}")
        return result

    def diagonal(key: str, size: int) -> np.ndarray:
        value = section.get(key, DEFAULTS[key])
        path = f"controller.{key}"
        if isinstance(value, list):
            items = reader.sequence(value, path, size)
            return np.array([number(v, f"{path}[{i}]") for i, v in enumerate(items)])
        return np.full(size, number(value, path))

    adapt = section.get("adapt", DEFAULTS["adapt"])
    if not isinstance(adapt, bool):
        raise RobotFileError(robot.path, "controller.adapt", "expected true or false")
    gamma = diagonal("Gamma", params.p)
    gamma[[i for i, name in enumerate(names) if name in params.known]] = 0.0
    phi_min, phi_max = _bounds(reader, section, names, number)
    return ControllerSettings(
        dt=number(section.get("dt", DEFAULTS["dt"]), "controller.dt"),
        alpha=diagonal("alpha", n), Kr=diagonal("Kr", n), Gamma=gamma,
        phi0=_initial_estimate(reader, section, params, number), torque_limit=_torque_limit(reader, section, n, number),
        phi_min=phi_min, phi_max=phi_max, adapt=adapt,
    )


def _initial_estimate(reader: _Parser, section: dict, params: Parameterization, number: Callable) -> np.ndarray:
    """`phi0`: a list of p values, or a mapping base-name: value (the rest nominal)."""
    phi0 = params.nominal.copy()
    for i, name in enumerate(params.names):
        if name in params.known:
            phi0[i] = float(params.known[name])
    raw = section.get("phi0", {})
    key = "controller.phi0"
    if isinstance(raw, list):
        items = reader.sequence(raw, key, params.p)
        return np.array([number(v, f"{key}[{i}]", positive=False) for i, v in enumerate(items)])
    for name, value in reader.mapping(raw, key, set(params.names)).items():
        phi0[params.names.index(name)] = number(value, f"{key}.{name}", positive=False)
    return phi0


def _torque_limit(reader: _Parser, section: dict, n: int, number: Callable) -> np.ndarray:
    raw = section.get("torque_limit")
    key = "controller.torque_limit"
    if raw is None:
        return np.full(n, np.inf)
    if isinstance(raw, list):
        items = reader.sequence(raw, key, n)
        return np.array([np.inf if v is None else number(v, f"{key}[{i}]") for i, v in enumerate(items)])
    return np.full(n, number(raw, key))


def _bounds(reader: _Parser, section: dict, names: list[str], number: Callable) -> tuple[np.ndarray, np.ndarray]:
    """`parameter_bounds`: base-name: [min, max] for the projection of φ̂ (null: unbounded side)."""
    lower, upper = np.full(len(names), -np.inf), np.full(len(names), np.inf)
    key = "controller.parameter_bounds"
    for name, pair in reader.mapping(section.get("parameter_bounds", {}), key, set(names)).items():
        low, high = reader.sequence(pair, f"{key}.{name}", 2)
        i = names.index(name)
        if low is not None:
            lower[i] = number(low, f"{key}.{name}[0]", positive=False)
        if high is not None:
            upper[i] = number(high, f"{key}.{name}[1]", positive=False)
        if lower[i] > upper[i]:
            raise RobotFileError(reader.path, f"{key}.{name}", "lower bound above upper bound")
    return lower, upper


@dataclass(frozen=True)
class KinematicsFunctions:
    """Numeric x̄(q), J̄(q), J̄̇(q, q̇), Ȳ(q, q̇, q̇_r, q̈_r) used by `reference_step`."""

    xbar: Callable[[np.ndarray], np.ndarray]
    Jbar: Callable[[np.ndarray], np.ndarray]
    Jbar_dot: Callable[[np.ndarray, np.ndarray], np.ndarray]
    Ybar: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def reference_step(f: KinematicsFunctions, settings: ControllerSettings, phi: np.ndarray, q: np.ndarray,
                   qd: np.ndarray, xbar_d: np.ndarray, xbar_d_dot: np.ndarray,
                   xbar_d_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One controller period: (τ, φ̂ after the update), on the regular path (J̄ invertible)."""
    jbar = f.Jbar(q)
    e = xbar_d - f.xbar(q).ravel()  # Eq. (14)
    e_dot = xbar_d_dot - jbar @ qd  # Eq. (15)
    qr_d = np.linalg.solve(jbar, xbar_d_dot + settings.alpha * e)  # Eq. (16): r = q̇_r − q̇
    qr_dd = np.linalg.solve(jbar, xbar_d_ddot + settings.alpha * e_dot - f.Jbar_dot(q, qd) @ qr_d)
    r = qr_d - qd
    ybar = f.Ybar(q, qd, qr_d, qr_dd)  # Eq. (19)
    tau = ybar @ phi + settings.Kr * r + jbar.T @ e  # Eq. (20)
    tau = np.clip(tau, -settings.torque_limit, settings.torque_limit)
    if not settings.adapt:
        return tau, phi.copy()
    phi_next = phi + settings.dt * settings.Gamma * (ybar.T @ r)  # Eq. (21), explicit Euler
    return tau, np.clip(phi_next, settings.phi_min, settings.phi_max)
