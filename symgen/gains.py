"""Sampled-data stability of the generated step: the linear map about a held pose, the gain margins, tune.

The step of Eqs. (14)–(21) runs every ``controller.dt`` with a zero-order hold on τ.  Linearised about
a held pose q* (x̄_d = x̄(q*) constant, q̇ = 0), one controller period is a linear map of the state
(δq, v = q̇, w = Y_G(q*)·δφ̂) of dimension 3n; the loop holds where its spectral radius is below 1.
The derivation is docs/gains.md; in brief, with A = J̄⁻¹ α J̄ (Eq. 16), e ≈ −J̄ δq (Eq. 14):

* controller (Eq. 20, Ȳφ̂ of Eq. 19 to first order; Vm and J̄̇ terms are second order):
  δτ = K_q δq + K_v v + w,  K_q = ∂Ĝ/∂q − K_r A − J̄ᵀJ̄,  K_v = −M̂ A + F̂_d − K_r;
* adaptation (Eq. 21 as the step does it, φ̂ += dt·Γ·Ȳᵀr, Ȳ → Y_G at the pose):
  w_{k+1} = w_k + dt·H·r_k with H = Y_G Γ Y_Gᵀ and r_k = −A δq_k − v_k (Eq. 16);
* plant (Eq. 1 linearised, M with the armature, F_d viscous): M δq̈ = δτ − ∂G/∂q δq − F_d v, held τ
  over dt: the exact zero-order-hold discretisation (matrix exponential).

Coulomb friction (sgn q̇) has no linearisation at q̇ = 0 and is left out (both sides).  The plant's M, G,
F_d are the robot file's nominal values through the regressor (M(q, φ) equals Pinocchio's crba with
armature to 1e-12, tests/test_simulation.py); the controller's M̂, Ĝ, F̂_d are taken at two estimates,
φ̂(0) and φ̂ = φ (where the adaptation heads), and the worse of the two counts.

May import: description, controller, derivation, numeric, parameters.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import symengine as se

from .controller import ControllerSettings
from .derivation import Derivation
from .description import Robot
from .numeric import BACKEND, WELL_CONDITIONED, random_configurations, skeel_condition

GAINS = ("alpha", "Kr", "Gamma")
MAX_POSES = 2000  # `check` evaluates at most this many configurations of its sample (about 7 s for n = 7)
LABEL = {"alpha": "α", "Kr": "K_r", "Gamma": "Γ"}
WARN_FACTOR = 2.0  # a gain that holds only up to less than 2× its value (gain margin < 6 dB) is warned about
TUNE_FACTOR = 4.0  # what `tune` leaves: every gain holds up to at least 4× (12 dB)
UNBOUNDED = 1e6  # a gain that still holds at this factor counts as unbounded by the sampling
HOPELESS = 1e-6  # ... and one that fails even at this factor as failing for every positive value
BISECTIONS = 12  # log-bisection steps after the bracket [10^k, 10^(k+1)]: the factor to within 0.06 %
FD_STEP = 1e-6  # rad (m): central differences of the gravity regressor
DEFAULT_BANDWIDTH_HZ = 1.0
BANDWIDTH_PER_RATE = 1.0 / 200  # the bandwidth never exceeds 1/200 of the controller's rate
STEP_ERROR = 0.02  # m (rad on angle rows): the task step `tune` sizes the torques for
VELOCITY_POLE = 0.1  # K_r·dt/M_ii at the lightest pose: the velocity loop's decay per controller period
TORQUE_SHARE = 0.5  # ... whose feedback torque stays below this share of the torque limit


@dataclass(frozen=True)
class PoseModels:
    """The linearisation data at N held poses (batched arrays, first axis the pose)."""

    q: np.ndarray  # N × n
    M: np.ndarray  # N × n × n, the plant's M (nominal φ, armature included)
    KG: np.ndarray  # N × n × n, the plant's ∂G/∂q
    Fd: np.ndarray  # N × n × n, the plant's viscous friction
    Mhat: np.ndarray  # N × n × n, the controller's M̂ (at φ̂)
    KGhat: np.ndarray  # ∂Ĝ/∂q at φ̂
    Fdhat: np.ndarray  # F̂_d at φ̂
    YG: np.ndarray  # N × n × p, the gravity regressor Ȳ(q*, 0, 0, 0)
    Jbar: np.ndarray  # N × n × n
    estimate: tuple[str, ...] = ()  # per pose: which φ̂ ("phi0" or "nominal")

    @property
    def count(self) -> int:
        return len(self.q)

    def take(self, index: np.ndarray) -> PoseModels:
        return PoseModels(**{k: (getattr(self, k)[index] if k != "estimate"
                                 else tuple(self.estimate[i] for i in index))
                             for k in self.__dataclass_fields__})

    @staticmethod
    def stack(parts: list[PoseModels]) -> PoseModels:
        keys = [k for k in PoseModels.__dataclass_fields__ if k != "estimate"]
        merged = {k: np.concatenate([getattr(p, k) for p in parts]) for k in keys}
        return PoseModels(**merged, estimate=tuple(e for p in parts for e in p.estimate))


class RegressorEvaluator:
    """Ȳ(q, q̇, q̇_r, q̈_r) of Eq. (19), compiled once, evaluated over a batch of states."""

    def __init__(self, derivation: Derivation) -> None:
        params = derivation.parameterization
        symbols = derivation.regressor_symbols
        self.n, self.p = derivation.robot.n, params.p
        args = list(derivation.q) + list(derivation.qd) + list(symbols["qr_d"]) + list(symbols["qr_dd"])
        ybar = params.Ybar
        entries = [ybar[i, j] for i in range(ybar.rows) for j in range(ybar.cols)]
        self._lam = se.Lambdify(args, entries, cse=True, **BACKEND)
        self.names = params.names
        self.nominal = params.nominal.astype(float)
        for i, name in enumerate(self.names):
            if name in params.known:
                self.nominal[i] = float(params.known[name])

    def __call__(self, q: np.ndarray, qd: np.ndarray, qr_d: np.ndarray, qr_dd: np.ndarray) -> np.ndarray:
        """N × n × p for N × n inputs."""
        batch = np.concatenate([q, qd, qr_d, qr_dd], axis=1)
        return np.asarray(self._lam(batch), dtype=float).reshape(len(q), self.n, self.p)

    def coulomb_free(self, phi: np.ndarray) -> np.ndarray:
        """φ with the Coulomb parameters (FC…) zeroed: sgn(q̇) has no linearisation at q̇ = 0."""
        out = np.array(phi, dtype=float)
        out[[i for i, name in enumerate(self.names) if name.startswith("FC")]] = 0.0
        return out


def pose_models(derivation: Derivation, configurations: np.ndarray,
                estimates: dict[str, np.ndarray] | None = None,
                evaluator: RegressorEvaluator | None = None) -> PoseModels:
    """The linearisation data at each configuration, once per controller estimate in ``estimates``
    (default: φ̂(0) of the `controller:` section and the nominal φ; equal ones once)."""
    ev = evaluator or RegressorEvaluator(derivation)
    n, q = derivation.robot.n, np.atleast_2d(np.asarray(configurations, dtype=float))
    count, zeros = len(q), np.zeros((len(q), n))
    if estimates is None:
        estimates = {"phi0": derivation.controller.phi0, "nominal": ev.nominal}
        if np.allclose(estimates["phi0"], ev.nominal, rtol=0, atol=0):
            estimates = {"nominal": ev.nominal}
    y_g = ev(q, zeros, zeros, zeros)  # Eq. (19) at the pose: G only
    inertial = np.empty((n, count, n, ev.p))  # column j of M: Ȳ(q, 0, 0, e_j) − Y_G (Ȳ is linear in q̈_r)
    friction = np.empty((n, count, n, ev.p))  # F_d e_j (+ F_c sgn): Ȳ(q, e_j, 0, 0) − Y_G (q̇_r = 0: no Vm)
    gravity_rate = np.empty((n, count, n, ev.p))
    for j in range(n):
        unit = np.zeros((count, n))
        unit[:, j] = 1.0
        inertial[j] = ev(q, zeros, zeros, unit) - y_g
        friction[j] = ev(q, unit, zeros, zeros) - y_g
        step = FD_STEP * unit
        gravity_rate[j] = (ev(q + step, zeros, zeros, zeros) - ev(q - step, zeros, zeros, zeros)) / (2 * FD_STEP)

    def columns(regressor: np.ndarray, phi: np.ndarray) -> np.ndarray:
        return np.moveaxis(regressor @ phi, 0, -1)  # (n_j, N, n) -> N × n × n with column j

    jbar = derivation.function("Jbar")
    jbars = np.array([jbar(qk, np.zeros(n)) for qk in q])
    nominal = ev.coulomb_free(ev.nominal)
    plant = (columns(inertial, nominal), columns(gravity_rate, nominal), columns(friction, nominal))
    parts = []
    for label, phi in estimates.items():
        phi = ev.coulomb_free(phi)
        parts.append(PoseModels(q=q, M=plant[0], KG=plant[1], Fd=plant[2], Mhat=columns(inertial, phi),
                                KGhat=columns(gravity_rate, phi), Fdhat=columns(friction, phi), YG=y_g,
                                Jbar=jbars, estimate=(label,) * count))
    return PoseModels.stack(parts)


def expm(a: np.ndarray) -> np.ndarray:
    """exp of a batch of square matrices: scaling and squaring with an 18-term Taylor series."""
    norm = float(np.abs(a).sum(axis=-1).max()) if a.size else 0.0
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    scaled = a / 2.0 ** squarings
    result = term = np.broadcast_to(np.eye(a.shape[-1]), a.shape).copy()
    for k in range(1, 19):
        term = term @ scaled / k
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def plant_discretisation(models: PoseModels, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Φ, Γ_d): x_{k+1} = Φ x_k + Γ_d τ_k of the linearised plant with τ held over dt (zero-order hold),
    x = (δq, v), from exp([[F, B], [0, 0]]·dt), F = [[0, I], [−M⁻¹K_G, −M⁻¹F_d]], B = [[0], [M⁻¹]]."""
    count, n = models.q.shape
    inverse = np.linalg.inv(models.M)
    big = np.zeros((count, 3 * n, 3 * n))
    big[:, :n, n:2 * n] = np.eye(n)
    big[:, n:2 * n, :n] = -inverse @ models.KG
    big[:, n:2 * n, n:2 * n] = -inverse @ models.Fd
    big[:, n:2 * n, 2 * n:] = inverse
    exponential = expm(big * dt)
    return exponential[:, :2 * n, :2 * n], exponential[:, :2 * n, 2 * n:]


@dataclass
class LinearMap:
    """The closed loop of one controller period at each pose: z_{k+1} = T z_k, z = (δq, v, w)."""

    models: PoseModels
    dt: float
    phi_matrix: np.ndarray  # Φ
    hold: np.ndarray  # Γ_d
    range_projector: np.ndarray = field(repr=False, default=None)  # onto the range of Y_G Γ Y_Gᵀ

    @classmethod
    def build(cls, models: PoseModels, dt: float) -> LinearMap:
        phi_matrix, hold = plant_discretisation(models, dt)
        return cls(models, dt, phi_matrix, hold)

    def take(self, index: np.ndarray) -> LinearMap:
        return LinearMap(self.models.take(index), self.dt, self.phi_matrix[index], self.hold[index])

    def matrices(self, alpha: np.ndarray, Kr: np.ndarray, Gamma: np.ndarray) -> np.ndarray:
        """T at every pose, N × 3n × 3n, for diagonal gains given as vectors (n, n, p)."""
        m = self.models
        count, n = m.q.shape
        jbar = m.Jbar
        a = np.linalg.solve(jbar, alpha[:, None] * jbar)  # A = J̄⁻¹ α J̄ (Eq. 16 with e = −J̄ δq)
        k_q = m.KGhat - Kr[:, None] * a - np.swapaxes(jbar, 1, 2) @ jbar  # Eq. (20): ∂Ĝ/∂q, K_r r, J̄ᵀe
        k_v = -m.Mhat @ a + m.Fdhat - np.diag(Kr)  # Eq. (20): M̂ q̈_r (q̈_r = −A v), F̂_d q̇, −K_r v
        h = (m.YG * Gamma) @ np.swapaxes(m.YG, 1, 2)  # Y_G Γ Y_Gᵀ (Eq. 21 at the pose)
        projector = range_projector(h)
        out = np.zeros((count, 3 * n, 3 * n))
        out[:, :2 * n, :2 * n] = self.phi_matrix + self.hold @ np.concatenate([k_q, k_v], axis=2)
        out[:, :2 * n, 2 * n:] = self.hold  # w enters τ like the gravity estimate
        out[:, 2 * n:, :n] = -self.dt * h @ a  # w += dt·H·r, r = −A δq − v (Eq. 16)
        out[:, 2 * n:, n:2 * n] = -self.dt * h
        out[:, 2 * n:, 2 * n:] = projector  # the part of w outside the range of H is not a state (docs)
        return out

    def radius(self, alpha: np.ndarray, Kr: np.ndarray, Gamma: np.ndarray) -> np.ndarray:
        """Spectral radius of T at every pose."""
        return np.abs(np.linalg.eigvals(self.matrices(alpha, Kr, Gamma))).max(axis=1)


def range_projector(h: np.ndarray) -> np.ndarray:
    """Orthogonal projector onto the range of each symmetric positive semidefinite H (batched)."""
    values, vectors = np.linalg.eigh(h)
    scale = np.maximum(np.abs(values).max(axis=1, keepdims=True), 1e-300)
    keep = (values > 1e-9 * scale) & (values > 0)
    return (vectors * keep[:, None, :]) @ np.swapaxes(vectors, 1, 2)


@dataclass(frozen=True)
class Margin:
    """How far one gain can be scaled, alone, before the linearised loop fails somewhere."""

    gain: str  # "alpha", "Kr" or "Gamma"
    factor: float  # the largest factor that holds at every pose (inf: unbounded, 0: none)
    radius: float  # the largest spectral radius at the given gains
    worst_q: tuple[float, ...]  # where the factor is smallest
    worst_estimate: str
    value: tuple[float, ...]  # the gain as given
    applies: bool = True  # False: the gain has no effect to first order (Γ with no gravity, adapt off)

    @property
    def status(self) -> str:
        if not self.applies:
            return "info"
        if self.factor < 1.0:
            return "fail"
        return "warn" if self.factor < WARN_FACTOR else "pass"

    @property
    def largest(self) -> tuple[float, ...]:
        return tuple(v * self.factor for v in self.value)

    def as_data(self) -> dict:
        finite = math.isfinite(self.factor)
        return {"gain": self.gain, "factor": self.factor if finite else None, "unbounded": not finite,
                "spectral_radius": self.radius, "worst_q": list(self.worst_q),
                "worst_estimate": self.worst_estimate, "value": list(self.value),
                "largest": list(self.largest) if finite else None, "applies": self.applies,
                "status": self.status}

    def line(self, dt: float) -> str:
        """One line: the gain, the margin, the worst configuration, the largest value that holds."""
        name, given = LABEL[self.gain], _short(self.value)
        if not self.applies:
            return f"{name}: no effect on the linearised loop (no gravity regressor at the sample, or adapt off)"
        if not math.isfinite(self.factor):
            return f"{name} = {given}: holds at every factor up to {UNBOUNDED:g}×"
        estimate = "φ̂(0)" if self.worst_estimate == "phi0" else "φ̂ = φ"
        where = "q = [" + ", ".join(f"{v:.3g}" for v in self.worst_q) + f"] ({estimate})"
        if self.factor == 0:
            return (f"{name} = {given} is unstable at dt = {dt:g} s: spectral radius {self.radius:.4g} > 1 at {where}, "
                    f"and no factor down to {HOPELESS:g}× holds with the other gains as they are")
        if self.factor < 1:
            return (f"{name} = {given} is unstable at dt = {dt:g} s: spectral radius {self.radius:.4g} > 1 at {where}; "
                    f"it holds up to {self.factor:.3g}× its value, {name} ≤ {_short(self.largest)}")
        return (f"{name} = {given} holds up to {self.factor:.3g}× its value ({20 * math.log10(self.factor):.1f} dB "
                f"gain margin), {name} ≤ {_short(self.largest)}; worst at {where}, spectral radius {self.radius:.4g}")


def _short(values: tuple[float, ...]) -> str:
    distinct = {float(f"{v:.4g}") for v in values}
    if len(distinct) == 1:
        return f"{values[0]:.4g}"
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def largest_factor(linear: LinearMap, gains: dict[str, np.ndarray], gain: str) -> tuple[float, int]:
    """(s, pose): the largest factor s with ρ < 1 at every pose when ``gain`` alone is scaled by s, and
    the pose that limits it.  Bracketed by decades from 1, then bisected in log s; a pose stable at a
    failed trial factor is dropped (the minimum over poses is among the ones that failed)."""
    def unstable(candidates: np.ndarray, factor: float) -> np.ndarray:
        scaled = dict(gains)
        scaled[gain] = gains[gain] * factor
        radius = linear.take(candidates).radius(scaled["alpha"], scaled["Kr"], scaled["Gamma"])
        return candidates[radius >= 1.0]

    candidates = np.arange(linear.models.count)
    failing = unstable(candidates, 1.0)
    if len(failing):
        candidates, high, low = failing, 1.0, None
        factor = 0.1
        while factor >= HOPELESS:
            failing = unstable(candidates, factor)
            if not len(failing):
                low = factor
                break
            candidates, high, factor = failing, factor, factor / 10
        if low is None:
            return 0.0, int(candidates[0])
    else:
        low, high, factor = 1.0, None, 10.0
        while factor <= UNBOUNDED:
            failing = unstable(candidates, factor)
            if len(failing):
                candidates, high = failing, factor
                break
            low, factor = factor, factor * 10
        if high is None:
            return math.inf, -1
    for _ in range(BISECTIONS):
        middle = math.sqrt(low * high)
        failing = unstable(candidates, middle)
        if len(failing):
            candidates, high = failing, middle
        else:
            low = middle
    return low, int(candidates[0])


def settings_gains(settings: ControllerSettings) -> dict[str, np.ndarray]:
    gamma = settings.Gamma if settings.adapt else np.zeros_like(settings.Gamma)
    return {"alpha": np.asarray(settings.alpha, float), "Kr": np.asarray(settings.Kr, float),
            "Gamma": np.asarray(gamma, float)}


def sample_configurations(robot: Robot, samples: int, seed: int) -> np.ndarray:
    """The configurations `check` draws for the J̄ rank check (same generator, same seed, same order)."""
    return random_configurations([j.type for j in robot.joints], samples, np.random.default_rng(seed),
                                 [j.limits for j in robot.joints])


def usable_poses(derivation: Derivation, configurations: np.ndarray) -> np.ndarray:
    """The configurations where J̄ is well conditioned (Skeel's condition ≤ WELL_CONDITIONED), the
    region the step is verified in; near a singularity the linearisation is not the question."""
    jbar = derivation.function("Jbar")
    zeros = np.zeros(derivation.robot.n)
    with np.errstate(all="ignore"):
        keep = [skeel_condition(jbar(q, zeros)) <= WELL_CONDITIONED for q in configurations]
    return configurations[np.array(keep, dtype=bool)]


@dataclass
class MarginReport:
    margins: dict[str, Margin]
    dt: float
    poses: int  # poses evaluated (configurations × estimates)
    configurations: int  # well-conditioned configurations of the sample

    @property
    def status(self) -> str:
        statuses = [m.status for m in self.margins.values()]
        for status in ("fail", "warn"):
            if status in statuses:
                return status
        return "pass"

    def worst(self) -> Margin:
        """The gain to name: the smallest factor among those that apply, a gain that can be fixed alone
        (factor > 0) before one that cannot; on a tie K_r, then α, then Γ."""
        applying = [self.margins[g] for g in ("Kr", "alpha", "Gamma") if self.margins[g].applies]
        return min(applying or list(self.margins.values()), key=lambda m: (m.factor == 0, m.factor))


def margins(derivation: Derivation, settings: ControllerSettings | None = None, samples: int = 1000,
            seed: int = 0, configurations: np.ndarray | None = None,
            estimates: dict[str, np.ndarray] | None = None) -> MarginReport:
    """The gain margins of ``settings`` (default: the robot file's) over the configurations (default:
    `check`'s sample, the well-conditioned ones)."""
    settings = settings or derivation.controller
    if configurations is None:
        configurations = usable_poses(derivation, sample_configurations(derivation.robot, samples, seed))
    if not len(configurations):
        raise ValueError("no configuration of the sample has a well-conditioned J̄")
    linear = LinearMap.build(pose_models(derivation, configurations, estimates), settings.dt)
    gains = settings_gains(settings)
    radius = linear.radius(gains["alpha"], gains["Kr"], gains["Gamma"])
    found = {}
    for gain in GAINS:
        factor, pose = largest_factor(linear, gains, gain)
        applies = True
        if gain == "Gamma":
            h_any = np.abs((linear.models.YG * gains["Gamma"]) @ np.swapaxes(linear.models.YG, 1, 2)).max()
            applies = bool(gains["Gamma"].any() and h_any > 0)
        if pose < 0:
            pose = int(np.argmax(radius))
        found[gain] = Margin(gain, factor if applies else math.inf, float(radius[pose]),
                             tuple(float(v) for v in linear.models.q[pose]), linear.models.estimate[pose],
                             tuple(float(v) for v in gains[gain] if gain != "Gamma" or v > 0) or (0.0,),
                             applies)
    return MarginReport(found, settings.dt, linear.models.count, len(configurations))


# --- symgen tune ---------------------------------------------------------------------------------
@dataclass
class Proposal:
    """Gains proposed by `tune`, why, and their margins."""

    alpha: float
    Kr: tuple[float, ...]
    Gamma: float | tuple[float, ...]  # one value, or p values where the file does not adapt some parameters
    bandwidth_hz: float
    report: MarginReport
    notes: list[str]
    gamma_vector: np.ndarray = field(default=None, repr=False)  # p entries, as the state's Gamma field

    def state_fields(self) -> dict[str, np.ndarray]:
        """The gains as the controller state's fields (`simulate(..., gains=...)`)."""
        return {"alpha": np.full(len(self.Kr), self.alpha), "Kr": np.array(self.Kr), "Gamma": self.gamma_vector}

    def yaml_values(self) -> dict[str, str]:
        """The three keys' values as YAML flow text (plain floats only: nothing to escape)."""
        gamma = (_number(self.Gamma) if isinstance(self.Gamma, float)
                 else "[" + ", ".join(_number(v) for v in self.Gamma) + "]")
        return {"alpha": _number(self.alpha), "Kr": "[" + ", ".join(_number(v) for v in self.Kr) + "]",
                "Gamma": gamma}


def _number(value: float) -> str:
    """A YAML float that reads back as the same double (repr, with a leading digit)."""
    text = repr(float(value))
    return text if math.isfinite(value) else "0"


def propose(derivation: Derivation, bandwidth_hz: float | None = None, samples: int = 300,
            seed: int = 0) -> Proposal:
    """α, K_r, Γ from dt, the range of M over the sample, the torque limits and a target bandwidth
    (default DEFAULT_BANDWIDTH_HZ, at most BANDWIDTH_PER_RATE of 1/dt); docs/gains.md, "symgen tune".

    1. α = 2π f_b, one value for every row (A = J̄⁻¹αJ̄ = αI then, whatever J̄'s conditioning).
    2. K_r,i = max(2α·max M_ii, VELOCITY_POLE·min M_ii/dt) over the sample: the velocity loop
       Mṙ = −K_r r (Eq. 23) at least twice as fast as the task loop ė = −αe (Eq. 17) on every joint and
       pose, and damped enough per sample to hold the J̄ᵀe stiffness and a held friction estimate
       F̂_d q̇ on light joints (the PUMA's wrist: M_66 = 4e-5 kg·m², F_d = 0.22 N·m·s).
    3. Torques: the feedback torque K_r J̄⁻¹ α e + J̄ᵀe (Eq. 20) of a STEP_ERROR step along each task row
       stays below TORQUE_SHARE of the joint's torque limit at the sample's median pose (K_r and α
       scaled down together).
    4. Γ = γ I on the estimated parameters, γ such that the adaptation, an integral action
       M s² + K_r s + Y Γ Yᵀ on the velocity loop, stays overdamped: Y Γ Yᵀ ≤ ¼ K_r M⁻¹ K_r, i.e.
       γ ≤ 1/(4 λ_max((K_r M⁻¹ K_r)⁻¹ Y Yᵀ)) at every pose, with Y = Ȳ(q, 0, 0, α·1) (gravity and
       inertia at an acceleration of α per joint).
    5. The sampling: each gain is scaled down until it holds up to TUNE_FACTOR× (gain margin ≥ 12 dB)."""
    robot, settings = derivation.robot, derivation.controller
    rate = 1.0 / settings.dt
    notes = []
    requested = DEFAULT_BANDWIDTH_HZ if bandwidth_hz is None else float(bandwidth_hz)
    if not (math.isfinite(requested) and requested > 0):
        raise ValueError(f"--bandwidth: expected a positive frequency in Hz, got {bandwidth_hz!r}")
    f_b = min(requested, BANDWIDTH_PER_RATE * rate)
    if f_b < requested:
        notes.append(f"bandwidth {requested:g} Hz lowered to {f_b:g} Hz (1/200 of the {rate:g} Hz rate)")
    configurations = usable_poses(derivation, sample_configurations(robot, samples, seed))
    if not len(configurations):
        raise ValueError("no configuration of the sample has a well-conditioned J̄")
    ev = RegressorEvaluator(derivation)
    models = pose_models(derivation, configurations, None, ev)  # φ̂(0) and φ̂ = φ, as `check` reads them
    alpha = 2 * math.pi * f_b
    heaviest = np.max(np.diagonal(models.M, axis1=1, axis2=2), axis=0)
    lightest = np.min(np.diagonal(models.M, axis1=1, axis2=2), axis=0)
    kr = np.maximum(2 * alpha * heaviest, VELOCITY_POLE * lightest / settings.dt)  # step 2
    # step 3: the feedback torque of a unit-size task step, per joint, worst over the sample and rows
    limit = np.asarray(settings.torque_limit, float)
    if np.isfinite(limit).any():
        inverse = np.linalg.inv(models.Jbar)
        # |J̄⁻¹ e| and |J̄ᵀ e| per joint for a step along the worst task row, at the median pose of the
        # sample (the largest would be set by the few poses near a singularity)
        per_alpha_kr = np.median(np.abs(inverse).max(axis=2), axis=0) * STEP_ERROR
        transpose = np.median(np.abs(models.Jbar).max(axis=1), axis=0) * STEP_ERROR
        budget = TORQUE_SHARE * limit
        scale = 1.0
        for i in np.flatnonzero(np.isfinite(limit)):
            room = budget[i] - transpose[i]
            if room <= 0:
                notes.append(f"joint {i + 1}: J̄ᵀe alone of a {STEP_ERROR:g} step exceeds half its torque limit")
                continue
            need = kr[i] * alpha * per_alpha_kr[i]
            if need > room:
                scale = min(scale, math.sqrt(room / need))
        if scale < 1:
            alpha, kr = alpha * scale, kr * scale
            notes.append(f"α and K_r scaled by {scale:.3g} for the torque limits")
    gamma = _adaptation_gain(ev, models, alpha, kr, derivation.controller)
    proposal_settings = replace(settings, alpha=np.full(robot.n, alpha), Kr=kr, Gamma=_gamma_vector(settings, gamma),
                                adapt=True)
    linear = LinearMap.build(models, settings.dt)
    for _ in range(6):  # step 5; the gains interact a little, so a few rounds
        gains = settings_gains(proposal_settings)
        changed = False
        for gain in GAINS:
            factor, _ = largest_factor(linear, gains, gain)
            if factor == 0:
                notes.append(f"{LABEL[gain]}: no scaling of it alone holds; the proposal fails (see the margins)")
            elif factor < TUNE_FACTOR and math.isfinite(factor):
                gains[gain] = gains[gain] * factor / TUNE_FACTOR
                changed = True
        proposal_settings = replace(proposal_settings, alpha=gains["alpha"], Kr=gains["Kr"], Gamma=gains["Gamma"])
        if not changed:
            break
    report = margins(derivation, proposal_settings, samples=samples, seed=seed, configurations=configurations)
    estimated = [i for i, name in enumerate(ev.names) if name not in derivation.parameterization.known]
    chosen = proposal_settings.Gamma[estimated]
    gamma_value: float | tuple[float, ...] = (float(chosen.max()) if len(set(chosen.tolist())) <= 1 and chosen.any()
                                              else tuple(float(v) for v in proposal_settings.Gamma))
    achieved = float(proposal_settings.alpha[0]) / (2 * math.pi)
    return Proposal(alpha=float(proposal_settings.alpha[0]), Kr=tuple(float(v) for v in proposal_settings.Kr),
                    Gamma=gamma_value, bandwidth_hz=achieved, report=report, notes=notes,
                    gamma_vector=np.array(proposal_settings.Gamma))


def _gamma_vector(settings: ControllerSettings, gamma: float) -> np.ndarray:
    """γ on the estimated parameters (known ones keep Γ = 0)."""
    return np.where(settings.Gamma > 0, gamma, 0.0) if settings.Gamma.any() else np.full_like(settings.Gamma, gamma)


def _adaptation_gain(ev: RegressorEvaluator, models: PoseModels, alpha: float, kr: np.ndarray,
                     settings: ControllerSettings) -> float:
    """Step 4 of `propose`: γ with γ·Y Yᵀ ≤ ¼ K_r M⁻¹ K_r at every pose."""
    count, n = models.q.shape
    zeros = np.zeros((count, n))
    regressor = ev(models.q, zeros, zeros, np.full((count, n), alpha))
    estimated = settings.Gamma > 0 if settings.Gamma.any() else np.ones(ev.p, dtype=bool)
    regressor = regressor[:, :, estimated]
    spread = regressor @ np.swapaxes(regressor, 1, 2)
    damping = kr[:, None] * np.linalg.inv(models.M) * kr[None, :]  # K_r M⁻¹ K_r
    worst = np.abs(np.linalg.eigvals(np.linalg.solve(damping, spread))).max(axis=1)
    with np.errstate(divide="ignore"):
        allowed = np.where(worst > 0, 1.0 / (4 * worst), np.inf)
    value = float(allowed.min())
    return value if math.isfinite(value) else 1.0


# --- the tuned robot file ------------------------------------------------------------------------
_TOP_KEY = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*:(.*)$")
_CONTROLLER = re.compile(r"^controller\s*:\s*(#.*)?$")


class TuneFileError(ValueError):
    """The input cannot be rewritten textually (a flow-style `controller:` mapping, say)."""


def tuned_text(text: str, values: dict[str, str]) -> str:
    """``text`` with the `controller:` keys of ``values`` (alpha, Kr, Gamma) set to the given YAML
    values, every other line (comments included) unchanged: an existing key's line (and the block
    list lines below it) is replaced, a missing key is added at the top of the section, a missing
    section is appended.  ``values`` are plain YAML numbers or flow lists of them (`Proposal`)."""
    for value in values.values():
        if not re.fullmatch(r"[0-9eE.+\-\[\], inf]+", value):
            raise TuneFileError(f"refusing to write the value {value!r}")
    lines = text.splitlines(keepends=True)
    newline = "\r\n" if lines and lines[0].endswith("\r\n") else "\n"
    start = next((i for i, line in enumerate(lines) if _CONTROLLER.match(line.rstrip("\r\n"))), None)
    if start is None:
        if any(line.startswith("controller") and _TOP_KEY.match(line) for line in lines):
            raise TuneFileError("controller: is written in flow style on one line; rewrite it as a block mapping")
        tail = "" if not lines or lines[-1].endswith(("\n", "\r")) else newline
        block = "".join(f"  {key}: {value}{newline}" for key, value in values.items())
        return text + tail + f"controller:{newline}" + block
    end = start + 1
    while end < len(lines) and (not lines[end].strip() or lines[end][0] in " \t#"):
        end += 1
    body = lines[start + 1:end]
    indents = [len(line) - len(line.lstrip(" ")) for line in body if line.strip() and not line.lstrip().startswith("#")]
    indent = min(indents) if indents else 2
    out, done, skip_deeper = [], set(), None
    for line in body:
        stripped = line.strip()
        depth = len(line) - len(line.lstrip(" "))
        if skip_deeper is not None:
            if stripped and not stripped.startswith("#") and (depth > skip_deeper or (
                    depth == skip_deeper and stripped.startswith("- "))):
                continue  # the old value's block-list lines
            skip_deeper = None
        match = re.match(r"^( *)(alpha|Kr|Gamma)\s*:(.*)$", line.rstrip("\r\n"))
        if match and len(match.group(1)) == indent:
            key = match.group(2)
            out.append(f"{' ' * indent}{key}: {values[key]}{newline}")
            done.add(key)
            skip_deeper = indent
            continue
        out.append(line)
    missing = [f"{' ' * indent}{key}: {value}{newline}" for key, value in values.items() if key not in done]
    return "".join(lines[:start + 1] + missing + out + lines[end:])


def write_tuned(source: Path, output: Path, proposal: Proposal, force: bool = False) -> Robot:
    """Write the robot file ``source`` with ``proposal``'s gains to ``output`` (never ``source`` itself,
    never over an existing file unless ``force``), atomically (a temporary file beside it, renamed),
    after loading the new text with the strict loader; returns the loaded robot.  OSError propagates."""
    from .description import load_robot

    if output.resolve() == source.resolve() or (output.exists() and source.exists() and output.samefile(source)):
        raise TuneFileError(f"-o {output}: is the input file; tune never edits its input (choose another name)")
    if (output.exists() or output.is_symlink()) and not force:
        raise TuneFileError(f"-o {output}: exists; not replaced (--force replaces it)")
    text = tuned_text(source.read_text(encoding="utf-8"), proposal.yaml_values())
    handle, temporary = tempfile.mkstemp(prefix=".symgen-tune-", suffix=".yaml", dir=output.parent or Path("."))
    try:
        with os.fdopen(handle, "w", encoding="utf-8", newline="") as file:
            file.write(text)
        robot = load_robot(temporary)  # what it writes must load, with the gains it claims
        section = robot.controller
        if section is None or not (np.allclose(section.alpha, proposal.alpha, rtol=1e-15, atol=0)
                                   and np.allclose(section.Kr, proposal.Kr, rtol=1e-15, atol=0)):
            raise TuneFileError(f"-o {output}: the written file does not read back with the proposed gains")
        os.replace(temporary, output)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        raise
    return robot


def tune(robot: Robot | str | os.PathLike, bandwidth_hz: float | None = None,
         output: str | os.PathLike | None = None, force: bool = False, samples: int = 300) -> Proposal:
    """`symgen tune` as a function: the proposed gains of ``robot`` (a Robot or a robot file), and with
    ``output`` a new robot file carrying them (see `write_tuned`)."""
    from .description import load_robot

    loaded = robot if isinstance(robot, Robot) else load_robot(robot)
    if loaded.links is None:
        raise TuneFileError("links: missing (the gains depend on the inertia)")
    proposal = propose(Derivation(loaded), bandwidth_hz, samples=samples)
    if output is not None:
        write_tuned(Path(loaded.path), Path(output), proposal, force)
    return proposal
