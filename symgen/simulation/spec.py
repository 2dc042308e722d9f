"""The run a `simulation:` section asks for: x̄_d(t) = [x_d(t); y_d(t)], its time derivatives, q(0), q̇(0).

Part of the simulation stage (the last of the flow); imports only NumPy, SymEngine, SymPy's printer and
the description.  Every key and type of the section was checked by `load_robot`; what is left here is
what `symgen simulate` needs and `generate` does not (q0 and the task trajectory), and the derivatives
ẋ̄_d, ẍ̄_d, taken symbolically from the parsed expression tree (no finite differences, no eval).

Defaults, so that any robot file can be simulated: without `simulation.q0` the arm starts in the
middle of its joint limits (every joint needs limits then); without `simulation.task` the
reference holds x̄(q0) (the task rows, and the subtask rows unless `simulation.subtasks` is given),
evaluated on the plant's tool frame by :func:`task_values`.  A reference that is not finite at a
sample time (or whose first or second derivative is not) is refused by :func:`desired_samples`,
naming its key.

May import: description, errors, the modules of its own package.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import symengine as se

from ..description import TASK_EULER, TASK_NAMES, TASK_POINT, TASK_ROTATION, Robot
from ..description.sections import DEFAULT_DURATION, DEFAULT_SUBSTEPS, TIME, PassCriteria
from ..errors import RobotFileError, listing


@dataclass(frozen=True)
class SimulationSpec:
    """The `simulation:` section as the loop reads it; trajectories are SymEngine expressions in t."""

    q0: np.ndarray
    qd0: np.ndarray
    duration: float
    task: tuple[se.Basic, ...] | None  # x_d(t), m entries; None: hold x(q0) (`hold`)
    subtasks: tuple[se.Basic, ...] | None  # y_d(t), n − m entries; None: hold y(q0)
    settle_time: float
    substeps: int
    criteria: PassCriteria = dataclasses.field(default_factory=PassCriteria)
    q0_default: bool = False  # q0 is the middle of the joint limits (no `simulation.q0`)

    @property
    def held(self) -> bool:
        """Whether some rows of the reference hold their value at q0 (not yet resolved by `hold`)."""
        return self.task is None or self.subtasks is None

    def hold(self, values: np.ndarray, m: int) -> SimulationSpec:
        """The spec with the held rows set to ``values`` = x̄(q0) (n entries: the m task rows, then the subtasks)."""
        constant = tuple(se.RealDouble(float(v)) for v in values)
        task = self.task if self.task is not None else constant[:m]
        subtasks = self.subtasks if self.subtasks is not None else constant[m:]
        return dataclasses.replace(self, task=task, subtasks=subtasks)


def simulation_spec(robot: Robot) -> SimulationSpec:
    """The typed `robot.simulation`, with its defaults: q0 the middle of the joint limits, x̄_d = x̄(q0)."""
    section = robot.simulation
    limits = [j.limits for j in robot.joints]
    q0_given = section is not None and section.q0 is not None
    if not q0_given and None in limits:
        unlimited = [str(i + 1) for i, lim in enumerate(limits) if lim is None]
        which = f"joint {unlimited[0]} has" if len(unlimited) == 1 else f"joints {listing(unlimited)} have"
        raise RobotFileError(robot.path, "simulation.q0", f"missing required key (symgen simulate starts there; "
                             f"without it the start is the middle of the joint limits, but {which} no limits)")
    # without q0, the arm starts in the middle of its joint limits
    q0 = [float(v) for v in section.q0] if q0_given else [(lo + hi) / 2 for lo, hi in limits]
    if section is None:  # no section at all: hold x̄(q0) from rest, with the default criteria
        return SimulationSpec(q0=np.array(q0), qd0=np.zeros(robot.n), duration=DEFAULT_DURATION, task=None,
                              subtasks=None, settle_time=DEFAULT_DURATION / 2, substeps=DEFAULT_SUBSTEPS,
                              q0_default=True)
    # no task: hold x(q0); the subtasks then hold y(q0) too, unless given (with a task given they default to 0)
    subtasks = section.subtasks if section.task is not None or section.subtasks_given else None
    return SimulationSpec(
        q0=np.array(q0), qd0=np.array(section.qd0, dtype=float),
        duration=section.duration, task=section.task, subtasks=subtasks,
        settle_time=section.settle_time, substeps=section.substeps, criteria=section.criteria,
        q0_default=not q0_given,
    )


def row_kinds(robot: Robot) -> list[str]:
    """The kind of every row of x̄ (task, then subtasks): "angle" (rad: an Euler angle, or a sum of
    revolute joint angles with constant coefficients), "dimensionless" (tool-frame rotation entries
    and no point), else "position" (m)."""
    revolute = {se.Symbol(f"q{i + 1}") for i, j in enumerate(robot.joints) if j.type == "revolute"}
    euler = {se.Symbol(s) for s in TASK_EULER}
    point = {se.Symbol(s) for s in TASK_POINT}
    rotation = {se.Symbol(s) for s in TASK_ROTATION}
    kinds = []
    for i, expr in enumerate((*robot.task, *robot.subtasks)):
        free = expr.free_symbols
        linear = free and free <= revolute and all(se.diff(expr, s).free_symbols == set() for s in free)
        if i in robot.angle_components or linear or (free and free <= euler):
            kinds.append("angle")
        elif free and free & rotation and not free & point:
            kinds.append("dimensionless")
        else:
            kinds.append("position")
    return kinds


UNITS = {"position": "m", "angle": "rad", "dimensionless": "1"}


def row_labels(robot: Robot) -> list[str]:
    """Each row of x̄ labelled by its expression (task rows) or its name (subtasks)."""
    return [str(e) for e in robot.task] + list(robot.subtask_names)


def task_values(robot: Robot, plant: Any, q: np.ndarray) -> np.ndarray:
    """x̄(q) = [task; subtasks] from the plant's tool frame (Pinocchio), expressions via SymPy."""
    import sympy

    names = [sympy.Symbol(f"q{i + 1}") for i in range(robot.n)] + [sympy.Symbol(s) for s in TASK_NAMES]
    rows = [sympy.lambdify(names, e._sympy_(), modules="numpy") for e in (*robot.task, *robot.subtasks)]
    frames = [plant.tool_frame(qk) for qk in q]
    ee = np.array([p for p, _ in frames])
    rot = np.array([r for _, r in frames])
    # R = Rz(yaw) Ry(pitch) Rx(roll)
    euler = [np.arctan2(rot[:, 2, 1], rot[:, 2, 2]), np.arctan2(-rot[:, 2, 0], np.hypot(rot[:, 0, 0], rot[:, 1, 0])),
             np.arctan2(rot[:, 1, 0], rot[:, 0, 0])]
    columns = [*q.T, *ee.T, *(rot[:, r, c] for r in range(3) for c in range(3)), *euler]
    return np.stack([np.broadcast_to(np.asarray(f(*columns), dtype=float), (len(q),)) for f in rows], axis=1)


class DesiredTrajectory:
    """x̄_d(t), its first and second derivatives (symbolic d/dt), evaluated on arrays of t."""

    def __init__(self, exprs: tuple[se.Basic, ...]) -> None:
        import sympy

        self.exprs = exprs
        self.derivatives = [[e, se.diff(e, TIME), se.diff(se.diff(e, TIME), TIME)] for e in exprs]
        t = sympy.Symbol("t")
        # SymPy's NumPy printer over the parsed (already whitelisted) tree; no text is evaluated
        self._functions = [[sympy.lambdify(t, d._sympy_(), modules="numpy") for d in row]
                           for row in self.derivatives]

    def __call__(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x̄_d, ẋ̄_d, ẍ̄_d), each of shape (len(times), n)."""
        times = np.asarray(times, dtype=float)
        out = np.empty((3, times.size, len(self.exprs)))
        with np.errstate(all="ignore"):  # a pole or a log(0) gives ±inf/NaN, refused by `desired_samples`
            for i, row in enumerate(self._functions):
                for order, function in enumerate(row):
                    try:
                        values = np.asarray(function(times), dtype=float)
                    except (ArithmeticError, ValueError, TypeError):  # e.g. d²/dt² sin(1e300 t) beyond a float
                        values = np.full(times.shape, np.inf)
                    out[order, :, i] = np.broadcast_to(values, times.shape)
        return out[0], out[1], out[2]


def desired_samples(robot: Robot, spec: SimulationSpec, times: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                                     np.ndarray]:
    """(x̄_d, ẋ̄_d, ẍ̄_d) at ``times``; a `RobotFileError` naming the row's key (bad input, before the run)
    where one of them is not finite at a sample time (the step of Eqs. 14–21 would get NaN)."""
    if spec.held:
        raise ValueError("desired_samples: resolve the held rows first (SimulationSpec.hold)")
    desired = DesiredTrajectory(spec.task + spec.subtasks)(times)
    m = len(spec.task)
    for order, values in enumerate(desired):
        bad = ~np.isfinite(values)
        if bad.any():
            k, row = (int(i) for i in np.argwhere(bad)[0])
            key = f"simulation.task[{row}]" if row < m else f"simulation.subtasks[{row - m}]"
            what = ("", "its first time derivative ", "its second time derivative ")[order]
            raise RobotFileError(robot.path, key, f"{what}is not finite at t = {times[k]:.6g} s "
                                 f"({values[k, row]}); the desired trajectory must be finite at every "
                                 f"controller sample t = k·dt")
    return desired
