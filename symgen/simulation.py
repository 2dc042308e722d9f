"""`symgen simulate`: the generated controller in closed loop with an independent plant.

The controller is the generated `<name>_step` (C through ctypes, or the generated
Python module), called once per controller period dt with zero-order hold on τ, exactly
as on a rig.  The plant (:mod:`symgen.plant`) is Pinocchio's forward dynamics of a model
built from the robot file by code that shares nothing with symgen's derivation,
integrated with a fixed-step RK4 at dt/`substeps`.  The desired trajectory x̄_d(t) =
[x_d(t); y_d(t)] comes from the file's `simulation:` section; its first and second time
derivatives are taken symbolically from the parsed expression tree.

Along the run the Lyapunov function of the paper, Eq. (25),
V = ½eᵀe + ½rᵀM r + ½φ̃ᵀΓ⁻¹φ̃ with φ̃ = φ − φ̂ (Eq. 22), is evaluated with the true M
(Pinocchio) and the true base parameters φ (the nominal values of the generated
metadata); by Eq. (29) it is non-increasing for the continuous-time loop.
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import symengine as se

from .codegen.verify import find_compiler, load_module, state_structure
from .description import Robot, _Parser
from .errors import HostEnvironmentError, RobotFileError

SIMULATION_KEYS = {"q0", "qd0", "duration", "task", "subtasks", "settle_time", "substeps"}
DEFAULT_DURATION = 10.0
DEFAULT_SUBSTEPS = 10  # plant steps per controller period (RK4 at dt/10)
TIME = se.Symbol("t")
C_FLAGS = ("-std=c99", "-fPIC", "-shared")


# -- the `simulation:` section -----------------------------------------------------------------
@dataclass(frozen=True)
class SimulationSpec:
    """The parsed `simulation:` section; trajectories are SymEngine expressions in t."""

    q0: np.ndarray
    qd0: np.ndarray
    duration: float
    task: tuple[se.Basic, ...]  # x_d(t), m entries
    subtasks: tuple[se.Basic, ...]  # y_d(t), n − m entries
    settle_time: float
    substeps: int


def simulation_spec(robot: Robot) -> SimulationSpec:
    """Read `simulation:` (q0 is already validated by the loader; the rest is read here)."""
    reader = _Parser(robot.path)
    reader.constants = dict(robot.constants)
    section = reader.mapping(robot.simulation, "simulation", SIMULATION_KEYS)
    n, m = robot.n, robot.m
    if robot.simulation_q0 is None:
        raise RobotFileError(robot.path, "simulation.q0", "missing required key (symgen simulate starts there)")
    q0 = np.array([float(v) for v in robot.simulation_q0])
    qd0 = np.zeros(n)
    if "qd0" in section:
        items = reader.sequence(section["qd0"], "simulation.qd0", n)
        qd0 = np.array([float(reader.constant_value(v, f"simulation.qd0[{i}]")) for i, v in enumerate(items)])

    def positive(key: str, default: float) -> float:
        if key not in section:
            return default
        value = float(reader.constant_value(section[key], f"simulation.{key}"))
        if value <= 0:
            raise RobotFileError(robot.path, f"simulation.{key}", f"expected a positive number, got {value:g}")
        return value

    def trajectory(key: str, count: int) -> tuple[se.Basic, ...]:
        if key not in section:
            if key == "task":
                raise RobotFileError(robot.path, "simulation.task", "missing required key (x_d(t), one per task row)")
            return tuple(se.Integer(0) for _ in range(count))  # y_d = 0 by default
        items = reader.sequence(section[key], f"simulation.{key}", count)
        # expressions in t and the constants, through the whitelist parser (never eval)
        return tuple(reader.value(v, f"simulation.{key}[{i}]", {"t": TIME}) for i, v in enumerate(items))

    duration = positive("duration", DEFAULT_DURATION)
    substeps = section.get("substeps", DEFAULT_SUBSTEPS)
    if isinstance(substeps, bool) or not isinstance(substeps, int) or not 1 <= substeps <= 1000:
        raise RobotFileError(robot.path, "simulation.substeps", "expected an integer between 1 and 1000")
    return SimulationSpec(
        q0=q0, qd0=qd0, duration=duration, task=trajectory("task", m), subtasks=trajectory("subtasks", n - m),
        settle_time=positive("settle_time", duration / 2), substeps=substeps,
    )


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
        for i, row in enumerate(self._functions):
            for order, function in enumerate(row):
                out[order, :, i] = np.broadcast_to(np.asarray(function(times), dtype=float), times.shape)
        return out[0], out[1], out[2]


# -- the generated controller --------------------------------------------------------------------
def _sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def cache_root() -> Path:
    return Path(os.environ.get("SYMGEN_CACHE", Path(tempfile.gettempdir()) / f"symgen-cache-{os.getuid()}"))


def generated_folder(robot: Robot, folder: str | Path | None = None, log: Any = None) -> Path:
    """The generated code of ``robot``: ``folder`` (default generated/<name>/) when it was
    generated from this very file (same SHA-256), else a fresh `generate` into a cache folder."""
    from .codegen import GenerateOptions, generate, write_output

    sha = _sha256(robot.path)
    folder = Path(folder) if folder is not None else Path("generated") / robot.name
    candidates = [folder, cache_root() / f"{robot.name}-{sha[:16]}"]
    for candidate in candidates:
        meta_path = candidate / f"{robot.name}.json"
        if meta_path.is_file():
            meta = json.loads(meta_path.read_text())
            if meta.get("source_sha256") == sha and meta.get("options", {}).get("real") == "double" and all(
                    (candidate / f"{robot.name}{ext}").is_file() for ext in (".c", ".h", ".py")):
                return candidate
    target = candidates[-1]
    if log is not None:
        why = "missing" if not (folder / f"{robot.name}.json").is_file() else "stale (the robot file changed)"
        print(f"  {folder}/ is {why}: generating a fresh controller into {target}/", file=log, flush=True)
    write_output(generate(robot, GenerateOptions(real="double", languages=("c", "python"))), target)
    return target


def compile_library(folder: Path, name: str, optimisation: str = "-O2") -> Path:
    """Compile <name>.c into a shared library (cached by the source's hash and the flags)."""
    source = folder / f"{name}.c"
    compiler = find_compiler()
    key = hashlib.sha256((source.read_text() + compiler + optimisation).encode()).hexdigest()[:16]
    library = cache_root() / "lib" / f"lib{name}-{key}.so"
    if library.is_file():
        return library
    library.parent.mkdir(parents=True, exist_ok=True)
    partial = library.with_suffix(f".{os.getpid()}.tmp")
    command = [compiler, *C_FLAGS, optimisation, "-o", str(partial), str(source), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise HostEnvironmentError(f"{source}: the C compiler failed: {result.stderr.strip()[:500]}")
    partial.replace(library)
    return library


class Controller:
    """Common face of the C and Python controllers: one `<name>_step` per call."""

    n: int
    p: int

    def step(self, q: np.ndarray, qd: np.ndarray, xd: np.ndarray, xd_dot: np.ndarray,
             xd_ddot: np.ndarray) -> tuple[int, np.ndarray, int]:
        """(status, τ, saturated bits) of one controller period."""
        raise NotImplementedError

    def kinematics(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def get(self, field_name: str) -> Any:
        """A state field: an array for the vectors, a number for the scalars."""
        raise NotImplementedError

    def set(self, field_name: str, value: Any) -> None:
        raise NotImplementedError


class CController(Controller):
    """The generated C, compiled and loaded with ctypes; preallocated buffers, no per-step allocation."""

    def __init__(self, folder: Path, name: str, n: int, p: int, optimisation: str = "-O2") -> None:
        self.n, self.p, self.name = n, p, name
        self.lib = ctypes.CDLL(str(compile_library(folder, name, optimisation)))
        self.state = state_structure(ctypes.c_double, n, p)()
        getattr(self.lib, f"{name}_init")(ctypes.byref(self.state))
        pointer = ctypes.POINTER(ctypes.c_double)
        self._buffers = [np.zeros(n) for _ in range(6)]  # q, qd, xd, xd_dot, xd_ddot, tau
        self._pointers = [b.ctypes.data_as(pointer) for b in self._buffers]
        self._step = getattr(self.lib, f"{name}_step")
        self._step.restype = ctypes.c_int
        self._step.argtypes = [ctypes.c_void_p] + [pointer] * 6
        self._state_pointer = ctypes.cast(ctypes.byref(self.state), ctypes.c_void_p)
        self._kin = getattr(self.lib, f"{name}_kinematics")
        self._kin.argtypes = [pointer] * 5
        self._kin_out = [np.zeros(n), np.zeros(n * n), np.zeros(n * n)]
        self._kin_pointers = [b.ctypes.data_as(pointer) for b in self._kin_out]

    def step(self, q: np.ndarray, qd: np.ndarray, xd: np.ndarray, xd_dot: np.ndarray,
             xd_ddot: np.ndarray) -> tuple[int, np.ndarray, int]:
        b = self._buffers
        b[0][:], b[1][:], b[2][:], b[3][:], b[4][:] = q, qd, xd, xd_dot, xd_ddot
        status = self._step(self._state_pointer, *self._pointers)
        return status, b[5].copy(), int(self.state.saturated)

    def kinematics(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        b = self._buffers
        b[0][:], b[1][:] = q, qd
        self._kin(self._pointers[0], self._pointers[1], *self._kin_pointers)
        x, jbar, jdot = self._kin_out
        return x.copy(), jbar.reshape(self.n, self.n).copy(), jdot.reshape(self.n, self.n).copy()

    def get(self, field_name: str) -> Any:
        value = getattr(self.state, field_name)
        return np.array(value[:], dtype=float) if isinstance(value, ctypes.Array) else value

    def set(self, field_name: str, value: Any) -> None:
        target = getattr(self.state, field_name)
        if isinstance(target, ctypes.Array):
            target[:] = [float(v) for v in value]
        else:
            setattr(self.state, field_name, value)


class PythonController(Controller):
    """The generated NumPy module (same functions, snake_case)."""

    def __init__(self, folder: Path, name: str, n: int, p: int) -> None:
        self.n, self.p = n, p
        module = load_module(folder / f"{name}.py", f"_symgen_sim_{name}")
        self.module, self.state = module, module.init()

    def step(self, q: np.ndarray, qd: np.ndarray, xd: np.ndarray, xd_dot: np.ndarray,
             xd_ddot: np.ndarray) -> tuple[int, np.ndarray, int]:
        status, tau = self.module.step(self.state, q, qd, xd, xd_dot, xd_ddot)
        return int(status), np.asarray(tau, dtype=float), int(self.state.saturated)

    def kinematics(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, jbar, jdot = self.module.kinematics(q, qd)
        return np.ravel(x), np.asarray(jbar), np.asarray(jdot)

    def get(self, field_name: str) -> Any:
        value = getattr(self.state, field_name)
        return np.array(value, dtype=float) if isinstance(value, np.ndarray) else value

    def set(self, field_name: str, value: Any) -> None:
        current = getattr(self.state, field_name)
        setattr(self.state, field_name, np.array(value, dtype=float) if isinstance(current, np.ndarray) else value)


# -- the closed loop -----------------------------------------------------------------------------
class Progress:
    """A plain-text progress bar on stderr, shown once a run has taken more than a second."""

    def __init__(self, total: float, stream: Any = None, width: int = 30, delay: float = 1.0) -> None:
        self.total, self.stream, self.width, self.delay = total, stream, width, delay
        self.start = time.perf_counter()
        self.last = 0.0
        self.shown = False

    def update(self, done: float) -> None:
        if self.stream is None:
            return
        now = time.perf_counter()
        elapsed = now - self.start
        if elapsed < self.delay or now - self.last < 0.1:
            return
        self.last, self.shown = now, True
        fraction = min(done / self.total, 1.0)
        bar = "#" * int(round(fraction * self.width))
        rate = done / elapsed if elapsed > 0 else 0.0
        self.stream.write(f"\r  [{bar:<{self.width}}] {100 * fraction:5.1f} %  t = {done:7.2f} / {self.total:g} s"
                          f"  ({rate:.2f}x real time) ")
        self.stream.flush()

    def close(self) -> None:
        if self.stream is not None and self.shown:
            self.update(self.total)
            self.stream.write("\n")
            self.stream.flush()


@dataclass
class SimulationResult:
    """Samples at the controller instants t_k = k·dt, k = 0..N (τ and status: k < N)."""

    robot: Robot
    controller: str
    spec: SimulationSpec
    meta: dict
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
    extra: dict = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        return [p["name"] for p in self.meta["parameters"]]

    @property
    def phi_true(self) -> np.ndarray:
        """The true base parameters: the nominal values of the robot file (generated metadata)."""
        return np.array([p["nominal"] for p in self.meta["parameters"]], dtype=float)


def simulate(robot: Robot, duration: float | None = None, controller: str = "c", torque_limit: Any = None,
             phi0: np.ndarray | None = None, folder: str | Path | None = None, progress: Any = None,
             log: Any = None, optimisation: str = "-O2", dt: float | None = None,
             gains: dict[str, Any] | None = None) -> SimulationResult:
    """Run the closed loop for ``duration`` s (default: the file's `simulation.duration`).

    ``torque_limit`` overrides `controller.torque_limit` (a number or n numbers; ``math.inf``
    for none); ``phi0`` overrides φ̂(0); ``dt`` the controller period; ``gains`` maps state
    fields (``alpha``, ``Kr``, ``Gamma``) to new values.  ``progress``/``log``: a stream (e.g. sys.stderr) or None.
    """
    from .plant import Plant

    spec = simulation_spec(robot)
    duration = spec.duration if duration is None else float(duration)
    if not duration > 0:
        raise ValueError("duration must be positive")
    plant = Plant(robot)
    source = generated_folder(robot, folder, log)
    meta = json.loads((source / f"{robot.name}.json").read_text())
    n, p = robot.n, int(meta["p"])
    if controller == "c":
        ctrl: Controller = CController(source, robot.name, n, p, optimisation)
    elif controller == "python":
        ctrl = PythonController(source, robot.name, n, p)
    else:
        raise ValueError(f"unknown controller {controller!r} (expected c or python)")
    if phi0 is not None:
        ctrl.set("phi", np.asarray(phi0, dtype=float))
    if dt is not None:
        ctrl.set("dt", float(dt))
    for name, value in (gains or {}).items():
        ctrl.set(name, np.broadcast_to(np.asarray(value, dtype=float), ctrl.get(name).shape))
    if torque_limit is not None:
        limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (n,)).copy()
        ctrl.set("tau_max", limit)
        ctrl.set("limit_torque", int(np.isfinite(limit).any()))
    limit = ctrl.get("tau_max") if int(ctrl.get("limit_torque")) else np.full(n, np.inf)
    dt = float(ctrl.get("dt"))
    steps = int(round(duration / dt))
    h = dt / spec.substeps
    t = np.arange(steps + 1) * dt
    xd, xd_dot, xd_ddot = DesiredTrajectory(spec.task + spec.subtasks)(t)

    q_log, qd_log, phi_log = np.empty((steps + 1, n)), np.empty((steps + 1, n)), np.empty((steps + 1, p))
    tau_log = np.empty((steps, n))
    status_log = np.empty(steps, dtype=np.int8)
    sat_log = np.empty(steps, dtype=np.int64)
    q, qd = spec.q0.copy(), spec.qd0.copy()
    bar = Progress(duration, progress)
    start = time.perf_counter()
    diverged_at = None
    for k in range(steps):
        q_log[k], qd_log[k], phi_log[k] = q, qd, ctrl.get("phi")
        status, tau, saturated = ctrl.step(q, qd, xd[k], xd_dot[k], xd_ddot[k])
        tau = np.clip(tau, -limit, limit)  # the motors cannot exceed their limit either
        tau_log[k], status_log[k], sat_log[k] = tau, status, saturated
        q, qd = plant.advance(q, qd, tau, h, spec.substeps)  # zero-order hold over [t_k, t_k + dt)
        if not (np.isfinite(q).all() and np.isfinite(qd).all()):
            diverged_at = float(t[k + 1])  # keep the finite samples 0..k: a result, not a crash
            break
        if k % 200 == 0:
            bar.update(t[k])
    else:
        q_log[steps], qd_log[steps], phi_log[steps] = q, qd, ctrl.get("phi")
        k = steps
    wall = time.perf_counter() - start
    bar.close()
    if diverged_at is not None and k == 0:
        raise DivergenceError(diverged_at)
    return SimulationResult(
        robot=robot, controller=controller, spec=spec, meta=meta, t=t[:k + 1], q=q_log[:k + 1],
        qd=qd_log[:k + 1], phi=phi_log[:k + 1], tau=tau_log[:k], status=status_log[:k], saturated=sat_log[:k],
        xbar_d=xd[:k + 1], xbar_d_dot=xd_dot[:k + 1],
        alpha=ctrl.get("alpha"), Gamma=ctrl.get("Gamma"), adapt=bool(int(ctrl.get("adapt"))),
        torque_limit=limit, wall_time=wall, dt=dt,
        extra={"controller_object": ctrl, "plant": plant, "source": str(source), "diverged_at": diverged_at},
    )


class DivergenceError(Exception):
    """The closed loop blew up in its first controller period: nothing to report but the time."""

    def __init__(self, time_s: float) -> None:
        super().__init__(f"the closed loop diverged at t = {time_s:.4f} s, in the first controller period")


# -- analysis ------------------------------------------------------------------------------------
def task_values(robot: Robot, plant: Any, q: np.ndarray) -> np.ndarray:
    """x̄(q) = [task; subtasks] from the plant's end-effector point (Pinocchio), expressions via SymPy."""
    import sympy

    names = [sympy.Symbol(f"q{i + 1}") for i in range(robot.n)] + [sympy.Symbol(s) for s in ("ee_x", "ee_y", "ee_z")]
    rows = [sympy.lambdify(names, e._sympy_(), modules="numpy") for e in (*robot.task, *robot.subtasks)]
    ee = np.array([plant.end_effector(qk) for qk in q])
    columns = [*q.T, *ee.T]
    return np.stack([np.broadcast_to(np.asarray(f(*columns), dtype=float), (len(q),)) for f in rows], axis=1)


def lyapunov(result: SimulationResult) -> dict[str, np.ndarray]:
    """e (Eq. 14), r = q̇_r − q̇ with q̇_r of Eq. (16), and V of Eq. (25) at every sample."""
    ctrl, plant = result.extra["controller_object"], result.extra["plant"]
    n = result.robot.n
    adapted = (result.Gamma > 0) if result.adapt else np.zeros_like(result.Gamma, dtype=bool)
    gamma_inv = np.where(adapted, 1.0 / np.where(adapted, result.Gamma, 1.0), 0.0)
    samples = len(result.t)
    e, r, V = np.empty((samples, n)), np.empty((samples, n)), np.empty(samples)
    phi_true = result.phi_true
    for k in range(samples):
        x, jbar, _ = ctrl.kinematics(result.q[k], result.qd[k])
        e[k] = result.xbar_d[k] - x
        r[k] = np.linalg.solve(jbar, result.xbar_d_dot[k] + result.alpha * e[k]) - result.qd[k]
        tilde = phi_true - result.phi[k]  # Eq. (22)
        M = plant.mass_matrix(result.q[k])
        V[k] = 0.5 * e[k] @ e[k] + 0.5 * r[k] @ M @ r[k] + 0.5 * tilde @ (gamma_inv * tilde)
    return {"e": e, "r": r, "V": V}


def _stats(values: np.ndarray, mask: np.ndarray) -> dict[str, list[float]]:
    window = values[mask]
    return {"max_abs_after_settle": np.abs(window).max(axis=0).tolist(),
            "rms_after_settle": np.sqrt((window ** 2).mean(axis=0)).tolist(),
            "final": values[-1].tolist()}


def summarize(result: SimulationResult) -> tuple[dict, dict[str, np.ndarray]]:
    """summary.json content and the derived time series (x̄, e, r, V)."""
    robot, m = result.robot, result.robot.m
    plant = result.extra["plant"]
    xbar = task_values(robot, plant, result.q)  # independent of the generated kinematics
    ly = lyapunov(result)
    error = result.xbar_d - xbar
    settle = min(result.spec.settle_time, result.t[-1])
    mask = result.t >= settle
    dV = np.diff(ly["V"])
    worst = int(np.argmax(dV)) if len(dV) else 0
    sat_time = [float(((result.saturated >> i) & 1).sum() * result.dt) for i in range(robot.n)]
    names = result.names
    statuses = {str(s): int((result.status == s).sum()) for s in np.unique(result.status)}
    summary = {
        "robot": robot.name, "source": robot.path, "controller": result.controller,
        "generated_from": result.extra["source"],
        "duration": float(result.t[-1]), "dt": result.dt, "plant_step": result.dt / result.spec.substeps,
        "integrator": "RK4 (fixed step), zero-order hold on tau", "steps": len(result.tau),
        "settle_time": float(settle),
        "task_error": {"names": [f"x{i + 1}" for i in range(m)], **_stats(error[:, :m], mask),
                       "max_norm_after_settle": float(np.linalg.norm(error[mask, :m], axis=1).max())},
        "subtask_error": {"names": list(robot.subtask_names), **_stats(error[:, m:], mask)},
        "torque": {"peak_abs": np.abs(result.tau).max(axis=0).tolist(),
                   "limit": [None if not np.isfinite(v) else float(v) for v in result.torque_limit],
                   "time_saturated": sat_time,
                   "time_any_saturated": float((result.saturated != 0).sum() * result.dt)},
        "phi_hat_final": dict(zip(names, result.phi[-1].tolist(), strict=True)),
        "phi_hat_initial": dict(zip(names, result.phi[0].tolist(), strict=True)),
        "phi_true": dict(zip(names, result.phi_true.tolist(), strict=True)),
        "adapted": [name for name, g in zip(names, result.Gamma, strict=True) if g > 0 and result.adapt],
        "lyapunov": {
            "V0": float(ly["V"][0]), "V_final": float(ly["V"][-1]),
            "max_increase": float(max(dV.max(), 0.0)) if len(dV) else 0.0,
            "max_increase_relative_to_V0": float(max(dV.max(), 0.0) / ly["V"][0]) if len(dV) and ly["V"][0] else 0.0,
            "max_increase_at": float(result.t[worst + 1]) if len(dV) and dV.max() > 0 else None,
            "increasing_samples": int((dV > 0).sum()),
        },
        "kinematics_agreement": float(np.abs(xbar - (result.xbar_d - ly["e"])).max()),
        "status_counts": statuses,
        "wall_time": result.wall_time, "real_time_factor": float(result.t[-1] / result.wall_time),
        "diverged_at": result.extra.get("diverged_at"),
    }
    return summary, {"xbar": xbar, "error": error, **ly}


# -- output --------------------------------------------------------------------------------------
def write_outputs(result: SimulationResult, summary: dict, series: dict[str, np.ndarray], out: str | Path,
                  plots: bool = True) -> list[Path]:
    """summary.json, timeseries.npz and (optionally) the PNG plots into ``out``."""
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise HostEnvironmentError(f"{out}: cannot create the output folder ({exc.strerror})") from None
    written = [out / "summary.json", out / "timeseries.npz"]
    written[0].write_text(json.dumps(summary, indent=2) + "\n")
    np.savez_compressed(
        written[1], t=result.t, q=result.q, qd=result.qd, phi_hat=result.phi, tau=result.tau,
        status=result.status, saturated=result.saturated, xbar_d=result.xbar_d, xbar_d_dot=result.xbar_d_dot,
        xbar=series["xbar"], e=series["e"], r=series["r"], V=series["V"], parameter_names=np.array(result.names),
    )
    if plots:
        written += plot(result, summary, series, out)
    return written


def plot(result: SimulationResult, summary: dict, series: dict[str, np.ndarray], out: Path) -> list[Path]:
    """The figures of the paper (Figs. 3–7, 9–14) plus the Lyapunov function, one PNG each."""
    try:
        import matplotlib
    except ImportError:
        raise HostEnvironmentError("plots need matplotlib (pip install 'symgen[sim]'), or use --no-plots") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robot, m, n = result.robot, result.robot.m, result.robot.n
    t, tk = result.t, result.t[:-1]
    title = f"{robot.name}: {result.controller} controller"
    files = []

    def figure(rows: int, height: float = 1.8):  # noqa: ANN202
        fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(6.4, 0.6 + height * rows), squeeze=False)
        for ax in axes[:, 0]:
            ax.grid(True, alpha=0.4)
        axes[-1, 0].set_xlabel("time [s]")
        return fig, axes[:, 0]

    def save(fig: Any, name: str, heading: str) -> None:
        fig.suptitle(f"{title}: {heading}", fontsize=10)
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=90)
        plt.close(fig)
        files.append(path)

    task_names = [f"x{i + 1}" for i in range(m)] if m != 2 else ["X", "Y"]
    fig, axes = figure(m)  # Figs. 3, 9
    for i, ax in enumerate(axes):
        ax.plot(t, 1e3 * series["error"][:, i], lw=1)
        ax.set_ylabel(f"e_{task_names[i]} [mm]")
    save(fig, "task_errors.png", "operational space tracking errors e(t)")

    fig, axes = figure(m)  # Figs. 4, 10
    for i, ax in enumerate(axes):
        ax.plot(t, result.xbar_d[:, i], "--", lw=1.2, label="desired")
        ax.plot(t, series["xbar"][:, i], lw=1, label="actual")
        ax.set_ylabel(f"{task_names[i]} [m]")
    axes[0].legend(loc="best", fontsize=8)
    save(fig, "task_path.png", "desired and actual task trajectories")
    if m == 2:  # the path in the plane
        fig, ax = plt.subplots(figsize=(5, 5))
        ax.plot(result.xbar_d[:, 0], result.xbar_d[:, 1], "--", label="desired")
        ax.plot(series["xbar"][:, 0], series["xbar"][:, 1], lw=1, label="actual")
        ax.plot(*series["xbar"][0, :2], "o", label="start")
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize=8)
        save(fig, "task_plane.png", "path in the plane")

    fig, axes = figure(n)  # Figs. 5, 11
    for i, ax in enumerate(axes):
        ax.plot(tk, result.tau[:, i], lw=1)
        if np.isfinite(result.torque_limit[i]):
            for sign in (1, -1):
                ax.axhline(sign * result.torque_limit[i], color="r", lw=0.8, ls=":")
        ax.set_ylabel(f"tau_{i + 1} [N m]")
    save(fig, "torques.png", "control input torques")

    if n > m:  # Figs. 6, 12
        fig, axes = figure(n - m)
        for j, ax in enumerate(axes):
            ax.plot(t, result.xbar_d[:, m + j], "--", lw=1.2, label="desired")
            ax.plot(t, series["xbar"][:, m + j], lw=1, label="actual")
            ax.set_ylabel(robot.subtask_names[j])
        axes[0].legend(loc="best", fontsize=8)
        save(fig, "subtasks.png", "subtask functions")

    fig, axes = figure(n)  # Fig. 13
    for i, ax in enumerate(axes):
        ax.plot(t, result.q[:, i], lw=1)
        ax.set_ylabel(f"q{i + 1} [rad]")
    save(fig, "joints.png", "joint positions")

    fig, axes = figure(1, 3.6)  # Figs. 7, 14
    for j, name in enumerate(result.names):
        if name in summary["adapted"]:
            axes[0].plot(t, result.phi[:, j], lw=1, label=name)
    axes[0].set_ylabel("phi-hat")
    axes[0].legend(loc="best", fontsize=7, ncol=2)
    save(fig, "parameters.png", "parameter estimates")

    fig, axes = figure(1, 3.0)  # Eq. (25)
    axes[0].semilogy(t, np.maximum(series["V"], 1e-300), lw=1)
    axes[0].set_ylabel("V (Eq. 25)")
    save(fig, "lyapunov.png", "Lyapunov function V")
    return files


def print_summary(summary: dict, stream: Any = None) -> None:
    stream = stream or sys.stdout

    def mm(values: list[float]) -> str:
        return ", ".join(f"{1e3 * v:.4g}" for v in values)

    te, se_, tq, ly = summary["task_error"], summary["subtask_error"], summary["torque"], summary["lyapunov"]
    print(f"  task error after {summary['settle_time']:g} s [mm]: max {mm(te['max_abs_after_settle'])};  "
          f"rms {mm(te['rms_after_settle'])};  final {mm(te['final'])}", file=stream)
    if se_["names"]:
        print(f"  subtask error after settling ({', '.join(se_['names'])}): max "
              f"{', '.join(f'{v:.3g}' for v in se_['max_abs_after_settle'])};  final "
              f"{', '.join(f'{v:.3g}' for v in se_['final'])}", file=stream)
    print(f"  peak |tau| [N m]: {', '.join(f'{v:.4g}' for v in tq['peak_abs'])};  saturated "
          f"{tq['time_any_saturated']:g} s", file=stream)
    print(f"  Lyapunov V: {ly['V0']:.4g} -> {ly['V_final']:.4g}, largest increase between samples "
          f"{ly['max_increase']:.3g} ({ly['max_increase_relative_to_V0']:.2g} of V(0))", file=stream)
    print(f"  wall time {summary['wall_time']:.1f} s ({summary['real_time_factor']:.2f}x real time)", file=stream)


# -- command line --------------------------------------------------------------------------------
def _torque_limit_argument(text: str | None, n: int) -> list[float] | None:
    """`--torque-limit`: one value or n comma-separated values in N m (none/inf: unlimited)."""
    if text is None:
        return None
    try:
        values = [math.inf if v.strip().lower() in ("none", "inf") else float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError("expected a number, or comma-separated numbers (none: unlimited)") from None
    if any(not v > 0 for v in values):
        raise ValueError("torque limits must be positive")
    if len(values) not in (1, n):
        raise ValueError(f"expected 1 or n = {n} values")
    return values * n if len(values) == 1 else values


def cmd_simulate(args: argparse.Namespace) -> int:
    from .description import load_robot

    robot = load_robot(args.robot)
    spec = simulation_spec(robot)  # bad input fails here, before anything is generated
    try:
        torque_limit = _torque_limit_argument(args.torque_limit, robot.n)
    except ValueError as exc:
        print(f"error: --torque-limit: {exc}", file=sys.stderr)
        return 2
    duration = args.duration if args.duration is not None else spec.duration
    if not duration > 0:
        print("error: --duration: expected a positive number of seconds", file=sys.stderr)
        return 2
    print(f"symgen simulate {robot.path}  ({robot.name}: {duration:g} s, {args.controller} controller)")
    tty = sys.stderr if sys.stderr.isatty() else None
    try:
        result = simulate(robot, duration=duration, controller=args.controller, torque_limit=torque_limit,
                          progress=tty, log=sys.stdout)
    except DivergenceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    summary, series = summarize(result)
    out = Path(args.out) if args.out else Path("simulation") / robot.name
    written = write_outputs(result, summary, series, out, plots=not args.no_plots)
    print_summary(summary)
    print(f"  wrote {', '.join(p.name for p in written)} to {out}/")
    if summary["diverged_at"] is not None:
        print(f"error: the closed loop diverged at t = {summary['diverged_at']:.4f} s (unstable at these gains and "
              f"this controller period); the samples up to then are in {out}/", file=sys.stderr)
        return 1
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add `symgen simulate` to the command line (hooked in through cli.EXTRA_COMMANDS)."""
    sim = sub.add_parser("simulate", help="run the generated controller in closed loop against a Pinocchio plant")
    sim.add_argument("robot", help="robot description (YAML) with a simulation: section")
    sim.add_argument("--duration", type=float, help="simulated seconds (default: simulation.duration)")
    sim.add_argument("--out", help="output folder (default: simulation/<name>/)")
    sim.add_argument("--controller", choices=("c", "python"), default="c",
                     help="generated C through ctypes (default) or the generated Python module")
    sim.add_argument("--torque-limit",
                     help="override controller.torque_limit: one value or n comma-separated values [N m]")
    sim.add_argument("--no-plots", action="store_true", help="write summary.json and timeseries.npz only")
    sim.set_defaults(func=cmd_simulate)
