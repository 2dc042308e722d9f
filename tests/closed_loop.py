"""A short closed loop for the gain tests: the generated step (generated/<name>/) against the Pinocchio
plant (`symgen.plant.Plant`), holding a constant x̄_d, the judge being the plant's own task values."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from ccode import REPO_ROOT

from symgen.description import Robot
from symgen.plant import Plant
from symgen.simulation.analysis import task_values, wrapped
from symgen.simulation.controllers import load_controller
from symgen.simulation.loop import set_field


@dataclass
class Run:
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    error: np.ndarray  # x̄_d − x̄(q) from the plant, every sample (Euler-angle rows wrapped)
    finite: bool

    def deviation(self, q_star: np.ndarray) -> np.ndarray:
        """‖(q − q*, q̇·dt)‖ per sample: the linearised state's size."""
        dt = self.t[1] - self.t[0]
        return np.hypot(np.linalg.norm(self.q - q_star, axis=1), np.linalg.norm(self.qd, axis=1) * dt)


def closed_loop(robot: Robot, steps: int, q0: np.ndarray, gains: dict, *, qd0: np.ndarray | None = None,
                offset: np.ndarray | None = None, phi: np.ndarray | None = None, controller: str = "c",
                substeps: int = 10, hold: np.ndarray | None = None) -> Run:
    """``steps`` controller periods from (q0, qd0) toward the constant x̄_d = x̄(hold) + ``offset``
    (``hold`` defaults to q0)."""
    module = load_controller(controller, REPO_ROOT / "generated" / robot.name, robot.name)
    plant = Plant(robot)
    state = module.init()
    for name, value in gains.items():
        set_field(state, name, value)
    if phi is not None:
        set_field(state, "phi", phi)
    n = robot.n
    q, qd = np.array(q0, dtype=float), np.zeros(n) if qd0 is None else np.array(qd0, dtype=float)
    held = q if hold is None else np.asarray(hold, dtype=float)
    xd = task_values(robot, plant, held[None])[0] + (0 if offset is None else offset)
    zeros = np.zeros(len(xd))
    dt = float(state.dt)
    qs, qds = [q], [qd]
    finite = True
    for _ in range(steps):
        status, tau = module.step(state, q, qd, xd, zeros, zeros)
        q, qd = plant.advance(q, qd, np.asarray(tau, dtype=float), dt / substeps, substeps)
        if not (np.isfinite(q).all() and np.isfinite(qd).all()) or np.abs(q).max() > 1e3:
            finite = False
            break
        qs.append(q)
        qds.append(qd)
    qs, qds = np.array(qs), np.array(qds)
    error = wrapped(robot, xd - task_values(robot, plant, qs))  # Euler-angle rows to (−π, π], as the step
    return Run(np.arange(len(qs)) * dt, qs, qds, error, finite)


def generated(name: str) -> Path:
    return REPO_ROOT / "generated" / name
