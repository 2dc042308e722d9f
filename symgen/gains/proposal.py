"""`propose`: α, K_r, Γ from dt, the range of M over the sample, the torque limits and a target
bandwidth, each then scaled until it holds with a 12 dB margin.  docs/gains.md, "symgen tune".

May import: controller, derivation, the modules of its own package (:mod:`.poses`, :mod:`.linear_map`,
:mod:`.margins`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..controller import ControllerSettings
from ..derivation import Derivation
from .linear_map import LinearMap
from .margins import GAINS, LABEL, MarginReport, largest_factor, margins, settings_gains
from .poses import PoseModels, RegressorEvaluator, pose_models, sample_configurations, usable_poses

TUNE_FACTOR = 4.0  # what `tune` leaves: every gain holds up to at least 4× (12 dB)
DEFAULT_BANDWIDTH_HZ = 1.0
BANDWIDTH_PER_RATE = 1.0 / 200  # the bandwidth never exceeds 1/200 of the controller's rate
STEP_ERROR = 0.02  # m (rad on angle rows): the task step `tune` sizes the torques for
VELOCITY_POLE = 0.1  # K_r·dt/M_ii at the lightest pose: the velocity loop's decay per controller period
TORQUE_SHARE = 0.5  # ... whose feedback torque stays below this share of the torque limit


class ProposalError(ValueError):
    """No gains can be proposed: no well-conditioned configuration in the sample (``key`` None: the arm
    fails, as `check` fails it), or a value of the robot file at which the proposal's own numbers
    overflow (``key``: its key path, bad input)."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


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
    settings = derivation.controller
    f_b, bandwidth_notes = _task_bandwidth(bandwidth_hz, 1.0 / settings.dt)
    configurations = _well_conditioned_sample(derivation, samples, seed)
    ev = RegressorEvaluator(derivation)
    models = pose_models(derivation, configurations, None, ev)  # φ̂(0) and φ̂ = φ, as `check` reads them
    alpha = 2 * math.pi * f_b  # step 1
    kr = _velocity_gains(models, alpha, settings.dt)  # step 2
    alpha, kr, torque_notes = _within_torque_limits(models, alpha, kr, settings.torque_limit)  # step 3
    gamma = _finite_adaptation_gain(ev, models, alpha, kr, settings)  # step 4
    first = replace(settings, alpha=np.full(derivation.robot.n, alpha), Kr=kr, Gamma=_gamma_vector(settings, gamma),
                    adapt=True)
    proposal_settings, margin_notes = _scaled_to_margin(first, LinearMap.build(models, settings.dt))  # step 5
    report = margins(derivation, proposal_settings, samples=samples, seed=seed, configurations=configurations)
    return _proposal(derivation, ev, proposal_settings, report, bandwidth_notes + torque_notes + margin_notes)


def _task_bandwidth(bandwidth_hz: float | None, rate: float) -> tuple[float, list[str]]:
    """The bandwidth f_b asked for (DEFAULT_BANDWIDTH_HZ when None), at most BANDWIDTH_PER_RATE of the
    controller's ``rate``; a note when it was lowered."""
    requested = DEFAULT_BANDWIDTH_HZ if bandwidth_hz is None else float(bandwidth_hz)
    if not (math.isfinite(requested) and requested > 0):
        raise ValueError(f"--bandwidth: expected a positive frequency in Hz, got {bandwidth_hz!r}")
    f_b = min(requested, BANDWIDTH_PER_RATE * rate)
    if f_b < requested:
        return f_b, [f"bandwidth {requested:g} Hz lowered to {f_b:g} Hz (1/200 of the {rate:g} Hz rate)"]
    return f_b, []


def _well_conditioned_sample(derivation: Derivation, samples: int, seed: int) -> np.ndarray:
    """The sample's configurations with a well-conditioned J̄, the poses every step reads."""
    configurations = usable_poses(derivation, sample_configurations(derivation.robot, samples, seed))
    if not len(configurations):
        raise ProposalError("no configuration of the sample has a well-conditioned J̄ (Skeel's cond ≤ 1e3): "
                            "a subtask may repeat the task, or the task be degenerate (`symgen check` fails it too)")
    return configurations


def _velocity_gains(models: PoseModels, alpha: float, dt: float) -> np.ndarray:
    """Step 2 of `propose`: K_r,i = max(2α·max M_ii, VELOCITY_POLE·min M_ii/dt) over the sample."""
    heaviest = np.max(np.diagonal(models.M, axis1=1, axis2=2), axis=0)
    lightest = np.min(np.diagonal(models.M, axis1=1, axis2=2), axis=0)
    with np.errstate(all="ignore"):  # an absurd dt (5e-324 s) overflows K_r: refused after step 4
        return np.maximum(2 * alpha * heaviest, VELOCITY_POLE * lightest / dt)


def _within_torque_limits(models: PoseModels, alpha: float, kr: np.ndarray,
                          torque_limit: np.ndarray) -> tuple[float, np.ndarray, list[str]]:
    """Step 3 of `propose`: α and K_r scaled down together until the feedback torque of a STEP_ERROR
    step stays below TORQUE_SHARE of each finite torque limit; what was done, as notes."""
    # step 3: the feedback torque of a unit-size task step, per joint, worst over the sample and rows
    limit = np.asarray(torque_limit, float)
    if not np.isfinite(limit).any():
        return alpha, kr, []
    inverse = np.linalg.inv(models.Jbar)
    # |J̄⁻¹ e| and |J̄ᵀ e| per joint for a step along the worst task row, at the median pose of the
    # sample (the largest would be set by the few poses near a singularity)
    per_alpha_kr = np.median(np.abs(inverse).max(axis=2), axis=0) * STEP_ERROR
    transpose = np.median(np.abs(models.Jbar).max(axis=1), axis=0) * STEP_ERROR
    budget = TORQUE_SHARE * limit
    scale, notes = 1.0, []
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
    return alpha, kr, notes


def _finite_adaptation_gain(ev: RegressorEvaluator, models: PoseModels, alpha: float, kr: np.ndarray,
                            settings: ControllerSettings) -> float:
    """Step 4 of `propose`, γ; a dt at which α, K_r or γ leaves the range of a float is refused
    (a ProposalError naming controller.dt)."""
    with np.errstate(all="ignore"):  # an absurd dt overflows K_r M⁻¹ K_r: refused below, not a traceback
        gamma = _adaptation_gain(ev, models, alpha, kr, settings)
    if not all(math.isfinite(v) for v in (alpha, gamma, *kr)):
        raise ProposalError(f"{settings.dt:g} s is a controller period the proposal cannot compute with: "
                            f"α = {alpha:.3g}, K_r from {float(np.min(kr)):.3g} to {float(np.max(kr)):.3g}, "
                            "and K_r M⁻¹ K_r (step 4) leaves the range of a float", key="controller.dt")
    return gamma


def _scaled_to_margin(settings: ControllerSettings, linear: LinearMap) -> tuple[ControllerSettings, list[str]]:
    """Step 5 of `propose`: each gain scaled down until it holds up to TUNE_FACTOR× on the linear map;
    a note per gain no scaling of it alone holds."""
    notes = []
    for _ in range(6):  # step 5; the gains interact a little, so a few rounds
        gains = settings_gains(settings)
        changed = False
        for gain in GAINS:
            factor, _ = largest_factor(linear, gains, gain)
            if factor == 0:
                notes.append(f"{LABEL[gain]}: no scaling of it alone holds; the proposal fails (see the margins)")
            elif factor < TUNE_FACTOR and math.isfinite(factor):
                gains[gain] = gains[gain] * factor / TUNE_FACTOR
                changed = True
        settings = replace(settings, alpha=gains["alpha"], Kr=gains["Kr"], Gamma=gains["Gamma"])
        if not changed:
            break
    return settings, notes


def _proposal(derivation: Derivation, ev: RegressorEvaluator, settings: ControllerSettings, report: MarginReport,
              notes: list[str]) -> Proposal:
    """The proposed ``settings`` as a Proposal: Γ one value when every estimated parameter has the same
    (non-zero) one, else all p values."""
    estimated = [i for i, name in enumerate(ev.names) if name not in derivation.parameterization.known]
    chosen = settings.Gamma[estimated]
    gamma_value: float | tuple[float, ...] = (float(chosen.max()) if len(set(chosen.tolist())) <= 1 and chosen.any()
                                              else tuple(float(v) for v in settings.Gamma))
    achieved = float(settings.alpha[0]) / (2 * math.pi)
    return Proposal(alpha=float(settings.alpha[0]), Kr=tuple(float(v) for v in settings.Kr),
                    Gamma=gamma_value, bandwidth_hz=achieved, report=report, notes=notes,
                    gamma_vector=np.array(settings.Gamma))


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
    if not (np.isfinite(damping).all() and np.isfinite(spread).all()):
        return math.nan  # beyond a float (an absurd dt): `propose` refuses it
    try:
        worst = np.abs(np.linalg.eigvals(np.linalg.solve(damping, spread))).max(axis=1)
    except np.linalg.LinAlgError:  # K_r M⁻¹ K_r underflowed to a singular matrix (an absurdly long dt)
        return math.nan
    with np.errstate(divide="ignore"):
        allowed = np.where(worst > 0, 1.0 / (4 * worst), np.inf)
    value = float(allowed.min())
    return value if math.isfinite(value) else 1.0
