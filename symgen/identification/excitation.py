"""`symgen excite`: an excitation trajectory for the base parameters, a finite Fourier series per joint.

Part of the identification stage.  Joint i follows (Swevers et al. 1997)

    q_i(t) = c_i + Σ_k a_ik sin(k ω_f t) + b_ik cos(k ω_f t),  k = 1..K,  ω_f = 2π / period,

with Σ_k k a_ik = 0 and Σ_k k² b_ik = 0, so q̇_i = q̈_i = 0 at every multiple of the period: the
trajectory starts and ends at rest (the duration is a whole number of periods).  The criterion is the
condition number of the stacked base regressor W = [Y(q(t_j), q̇(t_j), q̈(t_j))]_j at `SAMPLES_PER_PERIOD`
times per period, minimised over the coefficients by L-BFGS (scipy), starting from the best of a few
random draws, then by a (1+1) evolution strategy (`refine`) where the objective's kinks stop L-BFGS.
Each candidate is made feasible by scaling joint i's oscillation about c_i into the
position range, `velocity_limit` and `acceleration_limit` (scaling by s scales q − c, q̇, q̈ alike), and the
whole trajectory down until the prior's torque Y φ stays within `controller.torque_limit`, so the
optimiser sees no constraint.  The same class drawn at random (and made feasible the same way) is the
baseline reported beside it.

Bounds where the file gives none (docs/identification.md): q within `limits` (less a 5 % margin), else
c_i ± π/2 (revolute) or ± 0.2 m (prismatic); |q̇| ≤ 2 rad/s (0.5 m/s); |q̈| ≤ 10 rad/s² (2 m/s²).
c_i is the middle of the limits, else `simulation.q0`, else 0.

May import: description, the modules of its own package (model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..description import Robot
from .model import IdentificationModel

SAMPLES_PER_PERIOD = 100
DEFAULT_RANGE = {"revolute": math.pi / 2, "prismatic": 0.2}
DEFAULT_VELOCITY = {"revolute": 2.0, "prismatic": 0.5}
DEFAULT_ACCELERATION = {"revolute": 10.0, "prismatic": 2.0}
LIMIT_MARGIN = 0.05  # of the joint range, kept free at each end
RANDOM_DRAWS = 10
BOUND_MARGIN = 0.005  # kept free below each kinematic bound
TORQUE_SLACK = 0.01  # of the torque limit, for the peaks between the 100 samples per period
MAX_SAMPLES = 1_000_000  # rows of TRAJ.csv (1000 s at 1 kHz; ~500 MB of text for 7 joints)


@dataclass(frozen=True)
class Bounds:
    center: np.ndarray
    half_range: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    torque: np.ndarray  # inf: no limit


def joint_bounds(robot: Robot) -> Bounds:
    """The box each joint stays in (the file's limits, else the defaults of the module docstring)."""
    center, half, velocity, acceleration = [], [], [], []
    q0 = robot.simulation_q0
    for i, joint in enumerate(robot.joints):
        if joint.limits is not None:
            low, high = joint.limits
            center.append(0.5 * (low + high))
            half.append(0.5 * (high - low) * (1 - 2 * LIMIT_MARGIN))
        else:
            center.append(float(q0[i]) if q0 is not None else 0.0)
            half.append(DEFAULT_RANGE[joint.type])
        velocity.append(joint.velocity_limit or DEFAULT_VELOCITY[joint.type])
        acceleration.append(joint.acceleration_limit or DEFAULT_ACCELERATION[joint.type])
    torque = np.full(robot.n, np.inf)
    if robot.controller is not None:
        torque = np.array(robot.controller.torque_limit, dtype=float)
    for i, link in enumerate(robot.links or ()):
        if link.joint_torque_limit is not None:
            torque[i] = min(torque[i], link.joint_torque_limit)
    return Bounds(*(np.array(v, dtype=float) for v in (center, half, velocity, acceleration)), torque)


@dataclass
class FourierTrajectory:
    """q_i(t) = c_i + Σ_k a_ik sin(kωt) + b_ik cos(kωt); a, b: n × K."""

    period: float
    center: np.ndarray
    a: np.ndarray
    b: np.ndarray

    @property
    def omega(self) -> float:
        return 2 * math.pi / self.period

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q̇, q̈ at the times t: each (len(t), n)."""
        k = np.arange(1, self.a.shape[1] + 1)
        w = self.omega * k  # K
        phase = np.outer(np.asarray(t, dtype=float), w)  # T × K
        s, c = np.sin(phase), np.cos(phase)
        q = self.center + s @ self.a.T + c @ self.b.T
        qd = (c * w) @ self.a.T - (s * w) @ self.b.T
        qdd = -(s * w**2) @ self.a.T - (c * w**2) @ self.b.T
        return q, qd, qdd

    def scaled(self, factors: np.ndarray) -> FourierTrajectory:
        return FourierTrajectory(self.period, self.center, self.a * factors[:, None], self.b * factors[:, None])

    def as_data(self) -> dict:
        return {"period": self.period, "omega": self.omega, "center": self.center.tolist(),
                "a": self.a.tolist(), "b": self.b.tolist(),
                "form": "q_i(t) = center_i + sum_k a_ik sin(k omega t) + b_ik cos(k omega t), k = 1..K"}


def rest_basis(harmonics: int, omega: float) -> np.ndarray:
    """A basis (2K × (2K − 2)) of the coefficients [a; b] with Σ k a_k = 0 and Σ k² b_k = 0
    (q̇(0) = q̈(0) = 0): the null space of the two constraints, by SVD."""
    k = np.arange(1, harmonics + 1, dtype=float)
    constraints = np.zeros((2, 2 * harmonics))
    constraints[0, :harmonics] = k * omega
    constraints[1, harmonics:] = k**2 * omega**2
    _, _, vt = np.linalg.svd(constraints)
    return vt[2:].T


@dataclass
class Excitation:
    trajectory: FourierTrajectory
    condition: float
    random_conditions: list[float]
    evaluations: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def random_condition(self) -> float:
        """The median over the random draws: the baseline the report prints."""
        return float(np.median(self.random_conditions))


class Designer:
    """Coefficients -> a feasible trajectory -> cond(W), for one arm and one (period, K)."""

    def __init__(self, model: IdentificationModel, robot: Robot, period: float, harmonics: int) -> None:
        self.model, self.period, self.harmonics = model, period, harmonics
        self.bounds = joint_bounds(robot)
        self.basis = rest_basis(harmonics, 2 * math.pi / period)
        self.times = np.arange(SAMPLES_PER_PERIOD) * period / SAMPLES_PER_PERIOD
        # the kinematic bounds are enforced on a finer grid (≥ 50 points per period of the highest
        # harmonic, so a peak between points exceeds the grid's by < 0.2 %), less `BOUND_MARGIN`
        fine = max(50 * harmonics, 1000)
        self.fine_times = np.arange(fine) * period / fine
        self.phi = model.prior_base
        self.evaluations = 0

    def trajectory(self, z: np.ndarray) -> FourierTrajectory:
        """The coefficients z (n × (2K − 2)) as a trajectory within every bound."""
        n, K = self.model.n, self.harmonics
        coefficients = z.reshape(n, -1) @ self.basis.T  # n × 2K
        raw = FourierTrajectory(self.period, self.bounds.center, coefficients[:, :K], coefficients[:, K:])
        q, qd, qdd = raw.evaluate(self.fine_times)
        peaks = [np.abs(q - self.bounds.center).max(0) / self.bounds.half_range,
                 np.abs(qd).max(0) / self.bounds.velocity, np.abs(qdd).max(0) / self.bounds.acceleration]
        factors = (1 - BOUND_MARGIN) / np.maximum(np.max(peaks, axis=0), 1e-12)
        trajectory = raw.scaled(factors)
        if np.isfinite(self.bounds.torque).any():
            trajectory = self._within_torque(trajectory)
        return trajectory

    def _within_torque(self, trajectory: FourierTrajectory) -> FourierTrajectory:
        """Shrink the whole oscillation until |Y φ_prior| ≤ the torque limit (at most 30 tries of 0.85)."""
        for _ in range(30):
            tau = self.model.torque(self.phi, *trajectory.evaluate(self.times))
            if (np.abs(tau) <= self.bounds.torque).all():
                return trajectory
            trajectory = trajectory.scaled(np.full(self.model.n, 0.85))
        return trajectory

    def condition(self, trajectory: FourierTrajectory) -> float:
        self.evaluations += 1
        W = self.model.regressor(*trajectory.evaluate(self.times)).reshape(-1, self.model.p)
        return condition_number(W)

    def objective(self, z: np.ndarray) -> float:
        value = self.condition(self.trajectory(z))
        return math.log(value) if math.isfinite(value) else 1e3

    def random(self, rng: np.random.Generator) -> np.ndarray:
        return rng.normal(size=self.model.n * self.basis.shape[1])


def design(model: IdentificationModel, robot: Robot, period: float = 10.0, harmonics: int = 5, seed: int = 0,
           iterations: int = 40, evaluations: int | None = None) -> Excitation:
    """The optimised trajectory and the random baseline's condition numbers (``RANDOM_DRAWS`` draws)."""
    from scipy.optimize import minimize

    designer = Designer(model, robot, period, harmonics)
    rng = np.random.default_rng(seed)
    starts = [designer.random(rng) for _ in range(RANDOM_DRAWS)]
    baseline = [designer.condition(designer.trajectory(z)) for z in starts]
    best = starts[int(np.argmin(baseline))]
    # a finite-difference gradient costs dim + 1 evaluations, and the line search of this non-smooth
    # objective about three gradients per iteration
    evaluations = evaluations or 4 * (len(best) + 1) * max(iterations, 1)
    options = {"maxiter": iterations, "maxfun": evaluations, "eps": 1e-4}
    result = minimize(designer.objective, best, method="L-BFGS-B", options=options)
    z = result.x if result.fun <= designer.objective(best) else best
    z = refine(designer, z, 20 * (len(z) + 1), rng)
    trajectory = designer.trajectory(z)
    return Excitation(trajectory, designer.condition(trajectory), baseline, designer.evaluations)


def refine(designer: Designer, z: np.ndarray, budget: int, rng: np.random.Generator) -> np.ndarray:
    """A (1+1) evolution strategy with the 1/5 success rule (Rechenberg) after L-BFGS: the objective
    has kinks (the peaks that scale a joint, singular values that cross), where a finite-difference
    line search can stop at once (panda's did); random steps that are kept only when better do not."""
    value, step = designer.objective(z), 0.3
    for _ in range(budget):
        candidate = z + step * rng.normal(size=z.shape)
        trial = designer.objective(candidate)
        if trial < value:
            z, value, step = candidate, trial, min(step * 1.5, 3.0)
        else:
            step *= 0.9
    return z


def torque_excess(model: IdentificationModel, robot: Robot, q: np.ndarray, qd: np.ndarray,
                  qdd: np.ndarray) -> tuple[int, float, float] | None:
    """(joint, peak |Y φ_prior|, limit) of the first joint whose torque limit the samples exceed, or None.
    `Designer._within_torque` shrinks a trajectory at most 30 times by 0.85; a limit below the torque the
    prior needs that close to rest (gravity, or a limit of µN m) is still exceeded after it.  The shrinking
    tests 100 samples per period, the samples here are the controller's: `TORQUE_SLACK` allows the peaks
    between the former."""
    limit = joint_bounds(robot).torque
    peak = np.abs(model.torque(model.prior_base, q, qd, qdd)).max(axis=0)
    over = np.flatnonzero(peak > (1 + TORQUE_SLACK) * limit)
    return None if not over.size else (int(over[0]), float(peak[over[0]]), float(limit[over[0]]))


def condition_number(W: np.ndarray) -> float:
    """cond(W) = sqrt(cond(WᵀW)): the p × p Gram matrix's eigenvalues cost far less than the SVD of
    the tall W, and the criterion needs no more than its leading digits."""
    eigenvalues = np.linalg.eigvalsh(W.T @ W)
    return float(math.sqrt(eigenvalues[-1] / eigenvalues[0])) if eigenvalues[0] > 0 else math.inf


def samples(trajectory: FourierTrajectory, duration: float, dt: float) -> tuple[np.ndarray, ...]:
    """t, q, q̇, q̈ at the controller rate over ``duration``."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    return (t, *trajectory.evaluate(t))


def csv_text(t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> str:
    """The trajectory as CSV: t, q1..qn, qd1..qdn, qdd1..qddn (SI units, 17 significant digits)."""
    n = q.shape[1]
    header = ["t"] + [f"{name}{i + 1}" for name in ("q", "qd", "qdd") for i in range(n)]
    rows = np.column_stack([t, q, qd, qdd])
    lines = [",".join(header)] + [",".join(f"{v:.17g}" for v in row) for row in rows]
    return "\n".join(lines) + "\n"
