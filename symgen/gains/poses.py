"""The held poses of the linearisation: `check`'s configuration sample, the well-conditioned part of it,
and the linearisation data at each pose (plant M, ∂G/∂q, F_d; controller M̂, ∂Ĝ/∂q, F̂_d at φ̂; Y_G; J̄).

The plant's M, G, F_d are the robot file's nominal values through the regressor Ȳ of Eq. (19) (M(q, φ)
equals Pinocchio's crba with armature to 1e-12, tests/test_simulation.py); the controller's M̂, Ĝ, F̂_d
are taken at two estimates, φ̂(0) and φ̂ = φ (where the adaptation heads).  Coulomb friction (sgn q̇)
has no linearisation at q̇ = 0 and is left out (both sides).  docs/gains.md.

May import: description, kinematics, derivation, numeric.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import symengine as se

from ..derivation import Derivation
from ..description import Robot
from ..kinematics import EULER_NEAR_SINGULAR, tool_rotation, uses_euler_angles
from ..numeric import WELL_CONDITIONED, random_configurations, skeel_condition, skeel_conditions

FD_STEP = 1e-6  # rad (m): central differences of the gravity regressor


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
        self.n, self.p = derivation.robot.n, params.p
        # Ȳ = Ȳ_std[:, kept_columns]: the parameterization's compiled Ȳ_std (same arguments q, q̇, q̇_r,
        # q̈_r), not a second compile of the symbolic Ȳ (on iCub's unsnapped 10-joint chain that
        # compile was most of `import`, `check` and `generate`)
        self._batch = params.regressors.evaluate_ybar.batch
        self._broadcast = params.regressors.evaluate_ybar.broadcast
        self._standard = params.regressors.ybar.cols
        self._kept = np.asarray(params.kept_columns)
        # Ȳ's entries among Ȳ_std's (row-major), for `along_units`: the result is then in C order, and the
        # products with φ in `pose_models` sum in the order of the per-j arrays they replaced (another
        # memory order moves BLAS's sums in the last digit)
        self._entries = [row * self._standard + column for row in range(self.n) for column in params.kept_columns]
        self.names = params.names
        self.nominal = params.nominal.astype(float)
        for i, name in enumerate(self.names):
            if name in params.known:
                self.nominal[i] = float(params.known[name])

    def __call__(self, q: np.ndarray, qd: np.ndarray, qr_d: np.ndarray, qr_dd: np.ndarray) -> np.ndarray:
        """N × n × p for N × n inputs."""
        batch = np.concatenate([q, qd, qr_d, qr_dd], axis=1)
        return self._batch(batch).reshape(len(q), self.n, self._standard)[:, :, self._kept]

    def along_units(self, q: np.ndarray, argument: str) -> np.ndarray:
        """Ȳ(q, 0, e_j, 0) (``argument`` "qr_d") or Ȳ(q, 0, 0, e_j) ("qr_dd") for every j, n × N × n × p,
        in one evaluation: the nodes of q alone run once for all j (`GraphEvaluator.broadcast`)."""
        n, count = self.n, len(q)
        units = [np.eye(n)[:, k][:, None] for k in range(n)]  # argument k, at j: δ_jk
        zeros = [0.0] * n
        rates = units if argument == "qr_d" else zeros
        accelerations = units if argument == "qr_dd" else zeros
        return self._broadcast([*q.T, *zeros, *rates, *accelerations], self._entries).reshape(n, count, n, self.p)

    def at_shifted(self, q: np.ndarray, step: float) -> np.ndarray:
        """Ȳ(q + step·e_j, 0, 0, 0) for every j, n × N × n × p, in one evaluation."""
        n, count = self.n, len(q)
        shifted = [q[:, i][None, :] + step * np.eye(n)[:, i][:, None] for i in range(n)]  # [j] = q_i + step δ_ij
        return self._broadcast([*shifted, *[0.0] * (3 * n)], self._entries).reshape(n, count, n, self.p)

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
    q = np.atleast_2d(np.asarray(configurations, dtype=float))
    count = len(q)
    if estimates is None:
        estimates = {"phi0": derivation.controller.phi0, "nominal": ev.nominal}
        if np.allclose(estimates["phi0"], ev.nominal, rtol=0, atol=0):
            estimates = {"nominal": ev.nominal}
    zeros = np.zeros_like(q)
    y_g = ev(q, zeros, zeros, zeros)  # Eq. (19) at the pose: G only
    # column j of M: Ȳ(q, 0, 0, e_j) − Y_G (Ȳ is linear in q̈_r); F_d e_j (+ F_c sgn): Ȳ(q, 0, e_j, 0) − Y_G
    # (q̇ = 0: no Vm; Ȳ's friction columns are at q̇_r, Eq. 19); ∂Y_G/∂q_j by central differences
    # (in place: each array n × N × n × p, as large as all of Ȳ's evaluations at the poses)
    inertial = ev.along_units(q, "qr_dd")
    inertial -= y_g
    friction = ev.along_units(q, "qr_d")
    friction -= y_g
    gravity_rate = ev.at_shifted(q, FD_STEP)
    gravity_rate -= ev.at_shifted(q, -FD_STEP)
    gravity_rate /= 2 * FD_STEP

    def columns(regressor: np.ndarray, phi: np.ndarray) -> np.ndarray:
        return np.moveaxis(regressor @ phi, 0, -1)  # (n_j, N, n) -> N × n × n with column j

    jbars = jbar_stack(derivation, q)
    nominal = ev.coulomb_free(ev.nominal)
    plant = (columns(inertial, nominal), columns(gravity_rate, nominal), columns(friction, nominal))
    parts = []
    for label, phi in estimates.items():
        phi = ev.coulomb_free(phi)
        parts.append(PoseModels(q=q, M=plant[0], KG=plant[1], Fd=plant[2], Mhat=columns(inertial, phi),
                                KGhat=columns(gravity_rate, phi), Fdhat=columns(friction, phi), YG=y_g,
                                Jbar=jbars, estimate=(label,) * count))
    return PoseModels.stack(parts)



def sample_configurations(robot: Robot, samples: int, seed: int) -> np.ndarray:
    """The configurations `check` draws for the J̄ rank check (same generator, same seed, same order)."""
    return random_configurations([j.type for j in robot.joints], samples, np.random.default_rng(seed),
                                 [j.limits for j in robot.joints])


def usable_poses(derivation: Derivation, configurations: np.ndarray) -> np.ndarray:
    """The configurations where J̄ is well conditioned (Skeel's condition ≤ WELL_CONDITIONED), the
    region the step is verified in, and, for a roll-pitch-yaw task, not within the band of its
    singularity that `check`'s euler_singularity finding reports (|cos(pitch)| < EULER_NEAR_SINGULAR).
    Near either singularity the linearisation is not the question: there the J̄ᵀe stiffness of
    Eq. (20), which no gain scales, grows like 1/cos²(pitch) and no gains hold at a given dt."""
    if not len(configurations):
        return configurations
    with np.errstate(all="ignore"):
        keep = skeel_conditions(jbar_stack(derivation, configurations)) <= WELL_CONDITIONED
    if len(configurations) and uses_euler_angles(derivation.robot):
        keep &= cos_pitch(derivation, configurations) >= EULER_NEAR_SINGULAR
    return configurations[keep]


def cos_pitch(derivation: Derivation, configurations: np.ndarray) -> np.ndarray:
    """|cos(pitch)| = √(1 − r31²) of the tool frame (R = Rz(yaw)·Ry(pitch)·Rx(roll)) at each configuration."""
    robot = derivation.robot
    r31 = derivation.compiled(list(derivation.q), se.DenseMatrix([tool_rotation(robot, derivation.frames)[2, 0]]))
    values = r31.batch(np.atleast_2d(np.asarray(configurations, dtype=float)))[:, 0]  # all at once
    return np.sqrt(np.fmax(0.0, 1.0 - values**2))  # fmax: a NaN gives 0, as max(0.0, NaN) did


def jbar_stack(derivation: Derivation, configurations: np.ndarray) -> np.ndarray:
    """J̄ at each configuration (N × n × n), q̇ = 0, in one call of the compiled function."""
    q = np.atleast_2d(np.asarray(configurations, dtype=float))
    n = derivation.robot.n
    return derivation.function("Jbar").batch(np.concatenate([q, np.zeros_like(q)], axis=1)).reshape(len(q), n, n)


def best_conditioned(derivation: Derivation, configurations: np.ndarray) -> np.ndarray:
    """The configuration of ``configurations`` with the smallest Skeel condition of J̄: a start from
    which a task step of a few cm stays far from a singularity (the first usable pose of a sample can
    have J̄'s smallest singular value at 2 mm/rad, where a 2 cm step asks for 10 rad of joint motion)."""
    jbar = derivation.function("Jbar")
    zeros = np.zeros(derivation.robot.n)
    with np.errstate(all="ignore"):
        conditions = [skeel_condition(jbar(q, zeros)) for q in configurations]
    return np.asarray(configurations[int(np.nanargmin(conditions))], dtype=float)
