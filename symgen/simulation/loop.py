"""The closed loop: the generated controller against the independent plant, sampled at t_k = k·dt.

Part of the simulation stage (the last of the flow); imports the description, :mod:`symgen.plant` and
its siblings :mod:`.spec` and :mod:`.controllers`.  The controller is the generated `<name>_step`
(any module-like object, see :mod:`.controllers`), called once per controller period dt with
zero-order hold on τ, exactly as on a rig.  The plant (:mod:`symgen.plant`) is Pinocchio's forward
dynamics of a model built from the robot file by code that shares nothing with symgen's derivation,
integrated with a fixed-step RK4 at dt/`substeps`; or, with ``plant="mujoco"``, MuJoCo's
(:mod:`symgen.mujoco_plant`: the same arm, its RK4 at the same step, frictionloss as MuJoCo's
dry-friction constraint).

May import: description, errors, plant, mujoco_plant, the modules of its own package.
"""

from __future__ import annotations

import copy
import ctypes
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from ..description import Robot
from ..description.sections import DEFAULT_DT
from ..errors import RobotFileError, printable
from ..mujoco_plant import make_plant
from ..plant import Plant, kinematic_difference, sample_configuration
from .controllers import checked_generated_folder, open_controller
from .reuse import GeneratedFolderError
from .spec import SimulationSpec, desired_samples, simulation_spec, task_values

PROGRESS_EVERY = 200  # controller periods between progress updates (the bar is not free)
# The whole time series is kept in memory (the analysis and the plots need all of it): a run whose
# estimate (`series_bytes`) exceeds this, or half the memory available, is refused before it starts.
MAX_SERIES_BYTES = 4 << 30
P_BOUND_PER_JOINT = 16  # base parameters per joint, at most (10 inertial + friction and drive terms): for
                        # the memory estimate before the parameterization is known


@dataclass
class SimulationResult:
    """Samples at the controller instants t_k = k·dt, k = 0..N (τ and status: k < N), and what made them."""

    robot: Robot
    controller: str  # "c" or "python"
    spec: SimulationSpec
    meta: dict  # the generated <name>.json
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    phi: np.ndarray  # φ̂(t_k), the estimate the step at t_k starts from
    tau: np.ndarray  # τ applied on [t_k, t_k+1)
    status: np.ndarray
    saturated: np.ndarray  # bit i: τ_i clipped at t_k
    xbar_d: np.ndarray
    xbar_d_dot: np.ndarray
    alpha: np.ndarray
    Gamma: np.ndarray
    adapt: bool
    torque_limit: np.ndarray
    wall_time: float
    dt: float
    module: Any  # the module-like controller that ran (its kinematics serve the analysis)
    plant: Plant  # or a MujocoPlant (the same interface)
    source: Path  # the folder of the generated code
    diverged_at: float | None = None  # when the loop stopped: a non-finite plant state or a joint too fast
    diverged_reason: str | None = None  # why it stopped, one phrase
    plant_robot: Robot | None = None  # the file the plant was built from, when not ``robot`` (--plant-file)
    plant_phi: np.ndarray | None = None  # that plant's base parameters in the controller's (`plant_parameters`)
    plant_phi_residual: float | None = None  # the relative residual of their fit (0: the plant is in the model class)

    @property
    def names(self) -> list[str]:
        return [p["name"] for p in self.meta["parameters"]]

    @property
    def phi_true(self) -> np.ndarray:
        """The true base parameters: the plant file's (`plant_parameters`) when the plant was built from
        another file, else the nominal values of the robot file (generated metadata)."""
        if self.plant_phi is not None:
            return self.plant_phi
        return np.array([p["nominal"] for p in self.meta["parameters"]], dtype=float)


@dataclass
class _Samples:
    """What one run of the loop recorded; the first ``k`` + 1 states are finite."""

    q: np.ndarray
    qd: np.ndarray
    phi: np.ndarray
    tau: np.ndarray
    status: np.ndarray
    saturated: np.ndarray
    k: int
    diverged_at: float | None
    diverged_reason: str | None
    wall: float


class DurationError(ValueError):
    """A duration that cannot be simulated at the controller's period (`duration_problem`): bad input.
    The message (without the "duration: " prefix) is in ``problem``."""

    def __init__(self, problem: str) -> None:
        super().__init__(f"duration: {problem}")
        self.problem = problem


class DivergenceError(Exception):
    """The closed loop blew up in its first controller period: nothing to report but the time."""

    def __init__(self, time_s: float) -> None:
        super().__init__(f"the closed loop diverged at t = {time_s:.4f} s, in the first controller period")


def field_value(state: Any, name: str) -> Any:
    """A state field: a float array (a copy) for the vectors, the number itself for the scalars."""
    value = getattr(state, name)
    return value if isinstance(value, int | float) else np.array(value, dtype=float)


def set_field(state: Any, name: str, value: Any) -> None:
    """Set a state field: vectors as a whole array of the field's length (a scalar is broadcast),
    scalars directly; both state kinds (`symgen.load`'s ctypes state, the NumPy module's) take it."""
    current = getattr(state, name)
    if isinstance(current, int | float):
        setattr(state, name, value)
    else:
        setattr(state, name, np.array(np.broadcast_to(np.asarray(value, dtype=float), (len(current),))))


def series_bytes(steps: int, n: int, p: int) -> int:
    """Estimated peak bytes of a run of ``steps`` periods: per sample, the logs (q, q̇, φ̂, τ, status,
    saturation, x̄_d and its two derivatives), the analysis (x̄, end-effector point, e, r, V, task
    error) and about as much again for the compressed file and the plots' copies of the curves."""
    per_sample = 8 * (2 * n + p + n + 2 + 3 * n) + 8 * (n + 3 + 3 * n + 1)
    return 2 * per_sample * (steps + 1)


def memory_limit() -> int:
    """MAX_SERIES_BYTES, or half of MemAvailable (/proc/meminfo) when that is smaller."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return min(MAX_SERIES_BYTES, int(line.split()[1]) * 1024 // 2)
    except (OSError, ValueError, IndexError):
        pass
    return MAX_SERIES_BYTES


def duration_problem(duration: float, dt: float, n: int, p: int) -> str | None:
    """Why ``duration`` s at period ``dt`` cannot be simulated (None: it can): not a finite number
    of at least one period, or a time series larger than `memory_limit`."""
    if not (isinstance(duration, int | float) and math.isfinite(duration)):
        return f"expected a finite number of seconds, got {duration!r}"
    if not duration >= dt:
        return f"expected at least one controller period (dt = {dt:g} s), got {duration:g} s"
    # duration / dt is inf beyond a float (1e308 s at 1 ms): no int of it, and far above any limit
    periods = duration / dt
    limit = memory_limit()
    need = series_bytes(int(round(periods)), n, p) if math.isfinite(periods) else math.inf
    if need > limit:
        longest = dt * (limit / series_bytes(0, n, p) - 1)  # the periods whose samples fit
        size = f"about {need / 2**30:.3g} GiB" if math.isfinite(need) else "more than a float counts"
        return (f"{duration:g} s at dt = {dt:g} s keeps {size} of time series in memory, "
                f"more than the {limit / 2**30:.1f} GiB allowed; at most about {longest:.4g} s")
    return None


def simulate(robot: Robot, duration: float | None = None, controller: str = "c", torque_limit: Any = None,
             phi0: np.ndarray | None = None, folder: str | Path | None = None, progress: Any = None,
             log: Any = None, optimisation: str = "-O2", dt: float | None = None,
             gains: dict[str, Any] | None = None, generated: str | Path | None = None,
             plant: str = "pinocchio", plant_robot: Robot | None = None) -> SimulationResult:
    """Run the closed loop for ``duration`` s (default: the file's `simulation.duration`).

    ``torque_limit`` overrides `controller.torque_limit` (a number or n numbers; ``math.inf``
    for none); ``phi0`` overrides φ̂(0); ``dt`` the controller period; ``gains`` maps state
    fields (``alpha``, ``Kr``, ``Gamma``) to new values.  ``progress``: a stream for the progress
    bar (e.g. sys.stderr; None: no bar); ``log``: a stream for notes (None: silent).
    ``folder``: a folder of generated code to reuse when it holds this controller (its
    ``controller_sha256``), else the per-user cache is used (generated into when absent); nothing is
    looked up relative to the current folder.  ``generated``: a folder written by `symgen generate -o`,
    used as it is (loaded by `symgen.load`, or imported for the Python controller), whatever its digest.
    Either folder is checked before any of its code is compiled or imported (owner, mode, every file's
    SHA-256: `GeneratedFolderError`, see :mod:`.reuse`).  ``plant``: "pinocchio" (default) or "mujoco".
    ``plant_robot``: build the plant from this file instead of ``robot`` (the controller, the reference and
    the verdict stay ``robot``'s): the same chain (`symgen.plant.kinematic_difference`, else a
    `RobotFileError` naming ``plant_robot``'s key) with other dynamics, e.g. the controller of an
    identified file against the arm it was identified from.

    The loop stops early when the plant state is not finite or a joint speed exceeds
    `simulation.pass.max_joint_speed` (``diverged_at``, ``diverged_reason``); a desired trajectory
    that is not finite at a sample time is a `RobotFileError` before anything is generated.
    """
    inputs = _checked_inputs(robot, duration, dt, plant, plant_robot)  # bad input first, before any code
    spec, duration = inputs.spec, inputs.duration
    source, module, meta = _opened_controller(robot, controller, folder, generated, optimisation, log)
    n, p = robot.n, int(meta["p"])
    plant_phi, residual = _plant_phi(module, robot, plant_robot, p, log)
    state = module.init()
    limit = _configure(state, n, phi0, dt, gains, torque_limit)
    _refuse_bad_configuration(robot, module, state)
    period, desired = _at_generated_period(robot, spec, duration, inputs.period, float(state.dt), p, inputs.desired)
    t = _sample_times(duration, period)
    xd, xd_dot, xd_ddot = desired
    _refuse_singular_start(robot, module, state, spec, (xd[0], xd_dot[0], xd_ddot[0]))
    run = _run(module, state, inputs.plant, spec, limit, (xd, xd_dot, xd_ddot), p, progress,
               tuple(j.type for j in robot.joints))
    k = run.k
    if run.diverged_at is not None and k == 0:
        raise DivergenceError(run.diverged_at)
    return SimulationResult(
        robot=robot, controller=controller, spec=spec, meta=meta, t=t[:k + 1], q=run.q[:k + 1],
        qd=run.qd[:k + 1], phi=run.phi[:k + 1], tau=run.tau[:k], status=run.status[:k],
        saturated=run.saturated[:k], xbar_d=xd[:k + 1], xbar_d_dot=xd_dot[:k + 1],
        alpha=field_value(state, "alpha"), Gamma=field_value(state, "Gamma"), adapt=bool(int(state.adapt)),
        torque_limit=limit, wall_time=run.wall, dt=period, module=module, plant=inputs.plant, source=source,
        diverged_at=run.diverged_at, diverged_reason=run.diverged_reason,
        plant_robot=plant_robot, plant_phi=plant_phi, plant_phi_residual=residual,
    )


@dataclass(frozen=True)
class _Inputs:
    """A run's inputs, checked before any code is generated: the spec (held rows resolved), the duration,
    the plant, the controller period asked for, and the reference sampled at it."""

    spec: SimulationSpec
    duration: float
    plant: Any  # a Plant or a MujocoPlant (the same interface)
    period: float
    desired: tuple[np.ndarray, np.ndarray, np.ndarray]


def _checked_inputs(robot: Robot, duration: float | None, dt: float | None, plant: str,
                    plant_robot: Robot | None) -> _Inputs:
    """The duration (`DurationError`), the plant file's chain and the reference (a `RobotFileError` where it
    is not finite), checked in this order at the period asked for (``dt``, else controller.dt)."""
    spec = simulation_spec(robot)
    duration = spec.duration if duration is None else float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise DurationError(f"expected a positive finite number of seconds, got {duration!r}")
    simulated = _plant(robot, plant_robot, plant)
    if spec.held:  # no simulation.task: hold x̄(q0), from the plant's tool frame
        spec = spec.hold(task_values(robot, simulated, spec.q0[None, :])[0], robot.m)
    period = float(dt) if dt is not None else robot.controller.dt if robot.controller is not None else DEFAULT_DT
    problem = duration_problem(duration, period, robot.n, P_BOUND_PER_JOINT * robot.n)
    if problem is not None:
        raise DurationError(problem)
    desired = desired_samples(robot, spec, _sample_times(duration, period))
    return _Inputs(spec=spec, duration=duration, plant=simulated, period=period, desired=desired)


def _sample_times(duration: float, period: float) -> np.ndarray:
    """The controller instants t_k = k·period, k = 0..N, N = round(duration / period)."""
    return np.arange(int(round(duration / period)) + 1) * period


def _plant(robot: Robot, plant_robot: Robot | None, kind: str) -> Any:
    """The simulated arm ("pinocchio" or "mujoco"), built from ``plant_robot`` when given (the same chain as
    ``robot``, else a `RobotFileError` naming its key), else from ``robot``."""
    if plant_robot is not None:
        difference = kinematic_difference(robot, plant_robot)
        if difference is not None:
            raise RobotFileError(plant_robot.path, *difference)
    return make_plant(robot if plant_robot is None else plant_robot, kind)


def _opened_controller(robot: Robot, controller: str, folder: str | Path | None, generated: str | Path | None,
                       optimisation: str, log: Any) -> tuple[Path, Any, dict]:
    """The folder of the generated code, the controller loaded from it (every file checked first, see
    :mod:`.reuse`) and its <name>.json, which must be this arm's n and m."""
    expected = None if generated is not None else checked_generated_folder(robot, folder, log)
    source = Path(generated) if generated is not None else expected.path
    module, meta = open_controller(controller, source, robot.name, optimisation, expected)  # every file checked
    if (meta.get("n"), meta.get("m")) != (robot.n, robot.m):  # checked before, on another read of the folder
        raise GeneratedFolderError(f"{printable(str(source))}: generated for n = {meta.get('n')}, m = "
                                   f"{meta.get('m')}, not for {robot.name} (n = {robot.n}, m = {robot.m})")
    return source, module, meta


def _plant_phi(module: Any, robot: Robot, plant_robot: Robot | None, p: int,
               log: Any) -> tuple[np.ndarray | None, float | None]:
    """The plant file's base parameters and the fit's residual (`plant_parameters`; None, None without a
    plant file), with a note on ``log`` when that plant is not in the controller's model class."""
    if plant_robot is None:
        return None, None
    plant_phi, residual = plant_parameters(module, plant_robot, p)
    if residual > 1e-9 and log is not None:
        print(f"  note: the plant of {printable(plant_robot.path)} is not in {printable(robot.path)}'s model class "
              f"(relative residual {residual:.2g} of its torque through Y); phi_true and V use its least-squares "
              "fit", file=log)
    return plant_phi, residual


def _refuse_bad_configuration(robot: Robot, module: Any, state: Any) -> None:
    """A configured state the generated <name>_check refuses (BAD_CONFIG) is a ValueError before the run."""
    if module.check(state) != module.OK:
        raise ValueError(f"the controller configuration is refused by {robot.name}_check (BAD_CONFIG): "
                         "dt > 0, gains >= 0 and finite, tau_max >= 0 (see the README's state table)")


def _at_generated_period(robot: Robot, spec: SimulationSpec, duration: float, period: float, state_dt: float,
                         p: int, desired: tuple[np.ndarray, np.ndarray, np.ndarray]
                         ) -> tuple[float, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The period the loop runs at, the generated code's (``state_dt``), and the reference at it: resampled
    when a generated folder was made with another controller.dt; the duration checked there with its p."""
    if state_dt != period:  # a generated folder made with another controller.dt
        period = state_dt
        problem = duration_problem(duration, period, robot.n, p)  # before sampling the reference at that period
        if problem is not None:
            raise DurationError(f"{problem} (the period of the generated code)")
        desired = desired_samples(robot, spec, _sample_times(duration, period))
    problem = duration_problem(duration, period, robot.n, p)
    if problem is not None:
        raise DurationError(problem)
    return period, desired


def plant_parameters(module: Any, plant_robot: Robot, p: int, seed: int = 0) -> tuple[np.ndarray, float]:
    """The plant file's base parameters in the controller's parameterization, and the fit's relative residual.

    The least-squares φ of Y(q, q̇, q̈) φ = τ (Eq. 4, Y the controller's generated regressor) over random
    states, τ the plant file's inverse dynamics by Pinocchio (friction and armature included): exact
    (residual at round-off) when the plant is in the controller's model class, since Y has full column
    rank in the base parameters; otherwise its projection, and the residual says how far it is.  Read
    from the dynamics, not from the files' parameter names, so link frames written differently (a DH
    row, a URDF joint frame) give the same φ."""
    n = plant_robot.n
    truth = Plant(plant_robot)
    rng = np.random.default_rng(seed)
    rows, torques = [], []
    for _ in range(max(20, 4 * p // n + 1)):
        q, qd, qdd = sample_configuration(plant_robot, rng), rng.normal(size=n), rng.normal(size=n)
        rows.append(np.asarray(module.y(q, qd, qdd), dtype=float).reshape(n, p))
        torques.append(truth.inverse_dynamics(q, qd, qdd))
    Y, tau = np.concatenate(rows), np.concatenate(torques)
    phi = np.linalg.lstsq(Y, tau, rcond=None)[0]
    return phi, float(np.linalg.norm(Y @ phi - tau) / max(np.linalg.norm(tau), 1e-300))


def _refuse_singular_start(robot: Robot, module: Any, state: Any, spec: SimulationSpec,
                           desired: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
    """A start where the generated step itself reports SINGULAR is bad input: the controller can
    only hold there (τ = G − K_r q̇), never track (issue 16, item 13). Tried on a copy of the state."""
    trial = copy.deepcopy(state) if not isinstance(state, ctypes.Structure) else type(state).from_buffer_copy(state)
    status, _ = module.step(trial, spec.q0, spec.qd0, *desired)
    if status == module.SINGULAR:
        where = (f"there (no simulation.q0: the middle of the joint limits, "
                 f"[{', '.join(f'{v:.4g}' for v in spec.q0)}])" if spec.q0_default else "there")
        raise RobotFileError(robot.path, "simulation.q0", f"J̄ is singular {where} (the generated step returns "
                             "SINGULAR at t = 0 and could only hold); start away from the singularity")


def _configure(state: Any, n: int, phi0: Any, dt: float | None, gains: dict[str, Any] | None,
               torque_limit: Any) -> np.ndarray:
    """Apply the overrides to the controller state; the torque limit in force (inf: none)."""
    if phi0 is not None:
        set_field(state, "phi", phi0)
    if dt is not None:
        set_field(state, "dt", float(dt))
    for name, value in (gains or {}).items():
        set_field(state, name, value)
    if torque_limit is not None:
        limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n,)).copy()
        set_field(state, "tau_max", limit)
        set_field(state, "limit_torque", int(np.isfinite(limit).any()))
    return field_value(state, "tau_max") if int(state.limit_torque) else np.full(n, np.inf)


def _run(module: Any, state: Any, plant: Plant, spec: SimulationSpec, limit: np.ndarray,
         desired: tuple[np.ndarray, np.ndarray, np.ndarray], p: int, progress: Any,
         units: tuple[str, ...] = ()) -> _Samples:
    """The loop itself; stops at the first non-finite plant state (keeping the samples before it) or
    at the first joint speed beyond `simulation.pass.max_joint_speed` (keeping that sample too)."""
    xd, xd_dot, xd_ddot = desired
    steps, n = len(xd) - 1, len(spec.q0)
    dt = float(state.dt)
    h = dt / spec.substeps
    q_log, qd_log, phi_log = np.empty((steps + 1, n)), np.empty((steps + 1, n)), np.empty((steps + 1, p))
    tau_log = np.empty((steps, n))
    status_log = np.empty(steps, dtype=np.int8)
    sat_log = np.empty(steps, dtype=np.int64)
    q, qd = spec.q0.copy(), spec.qd0.copy()
    # counted in controller periods, shown in simulated seconds (unit_scale = dt), so the rate is the
    # real-time factor; after 1 s, and only when given a stream (a terminal)
    bar = tqdm(total=steps, unit="s", unit_scale=dt, file=progress, disable=progress is None, delay=1.0,
               bar_format="  {percentage:5.1f} % |{bar:30}| t = {n:.2f} / {total:g} s  ({rate_fmt})")
    start = time.perf_counter()
    diverged_at, reason, k = None, None, steps
    speed = spec.criteria.max_joint_speed if spec.criteria.max_joint_speed is not None else math.inf
    for j in range(steps):
        q_log[j], qd_log[j], phi_log[j] = q, qd, state.phi
        status, tau = module.step(state, q, qd, xd[j], xd_dot[j], xd_ddot[j])
        tau = np.clip(tau, -limit, limit)  # the motors cannot exceed their limit either
        tau_log[j], status_log[j], sat_log[j] = tau, status, int(state.saturated)
        q, qd = plant.advance(q, qd, tau, h, spec.substeps)  # zero-order hold over [t_j, t_j + dt)
        if not (np.isfinite(q).all() and np.isfinite(qd).all()):
            diverged_at, k = float((j + 1) * dt), j  # keep the finite samples 0..j: a result, not a crash
            reason = "the plant state is no longer finite"
            break
        if np.abs(qd).max() > speed:  # divergence, not only overflow: stop while the numbers still mean something
            diverged_at, k = float((j + 1) * dt), j + 1
            i = int(np.argmax(np.abs(qd)))
            q_log[k], qd_log[k], phi_log[k] = q, qd, state.phi
            unit = "m/s" if i < len(units) and units[i] == "prismatic" else "rad/s"
            reason = f"|qd{i + 1}| = {abs(qd[i]):.3g} {unit} exceeds simulation.pass.max_joint_speed = {speed:g}"
            break
        if (j + 1) % PROGRESS_EVERY == 0:
            bar.update(PROGRESS_EVERY)
    else:
        q_log[steps], qd_log[steps], phi_log[steps] = q, qd, state.phi
    wall = time.perf_counter() - start
    bar.update(k - bar.n)  # the last partial stretch
    bar.close()
    return _Samples(q=q_log, qd=qd_log, phi=phi_log, tau=tau_log, status=status_log, saturated=sat_log, k=k,
                    diverged_at=diverged_at, diverged_reason=reason, wall=wall)
