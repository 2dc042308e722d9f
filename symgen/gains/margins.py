"""The gain margins `symgen check` reports (finding `sampled_data`): for each of α, K_r, Γ the largest
factor by which that gain alone can be scaled while the linearised loop holds (ρ(T) < 1) at every pose
of the sample and both estimates; the gain to name and its one line.  docs/gains.md, "The margins".

May import: controller, derivation, the modules of its own package (:mod:`.poses`, :mod:`.linear_map`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..controller import ControllerSettings
from ..derivation import Derivation
from .linear_map import LinearMap
from .poses import pose_models, sample_configurations, usable_poses

GAINS = ("alpha", "Kr", "Gamma")
MAX_POSES = 2000  # `check` evaluates at most this many configurations of its sample (about 7 s for n = 7)
LABEL = {"alpha": "α", "Kr": "K_r", "Gamma": "Γ"}
WARN_FACTOR = 2.0  # a gain that holds only up to less than 2× its value (gain margin < 6 dB) is warned about
UNBOUNDED = 1e6  # a gain that still holds at this factor counts as unbounded by the sampling
HOPELESS = 1e-6  # ... and one that fails even at this factor as failing for every positive value
BISECTIONS = 12  # log-bisection steps after the bracket [10^k, 10^(k+1)]: the factor to within 0.06 %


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
        unstable = f"{name} = {given} is unstable at dt = {dt:g} s: spectral radius {radius_text(self.radius)}"
        if self.factor == 0:
            return (f"{unstable} at {where}, "
                    f"and no factor down to {HOPELESS:g}× holds with the other gains as they are")
        if self.factor < 1:
            return (f"{unstable} at {where}; "
                    f"it holds up to {self.factor:.3g}× its value, {name} ≤ {_short(self.largest)}")
        return (f"{name} = {given} holds up to {self.factor:.3g}× its value ({20 * math.log10(self.factor):.1f} dB "
                f"gain margin), {name} ≤ {_short(self.largest)}; worst at {where}, spectral radius "
                f"{radius_text(self.radius)}")


def radius_text(radius: float) -> str:
    """ρ for a line, with its side of 1: "24.92 > 1", "1 ≥ 1" (the loop holds only below 1, and an eigenvalue
    1 − ε rounds to 1), "0.9731", or "1 − 3e-06" where four digits would print a stable ρ as 1."""
    if radius >= 1.0:
        return f"{radius:.4g} {'>' if radius > 1.0 else '≥'} 1"
    shown = f"{radius:.4g}"
    return shown if float(shown) < 1.0 else f"1 − {1.0 - radius:.2g}"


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
    return _report(linear, settings, configurations)


def failing_margins(derivation: Derivation) -> MarginReport | None:
    """`margins` of the robot file's gains where they fail at some pose of `check`'s sample, else None.

    A gain fails (factor < 1) only where the gains as given are unstable somewhere (ρ ≥ 1 at factor 1,
    the same for every gain), so one spectral radius per pose decides it; the bisections of every
    gain, most of the time of `margins`, run only then.  What `generate`'s warning asks."""
    settings = derivation.controller
    configurations = usable_poses(derivation, sample_configurations(derivation.robot, 1000, 0))
    if not len(configurations):
        return None
    linear = LinearMap.build(pose_models(derivation, configurations), settings.dt)
    gains = settings_gains(settings)
    if (linear.radius(gains["alpha"], gains["Kr"], gains["Gamma"]) < 1.0).all():
        return None
    return _report(linear, settings, configurations)


def _report(linear: LinearMap, settings: ControllerSettings, configurations: np.ndarray) -> MarginReport:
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

