"""Logs of a rig made with the independent plant (Pinocchio, `symgen.plant`), for identification tests.

The true arm follows a trajectory under computed torque (Pinocchio's rnea of the true model, with its
friction and armature) plus a PD correction, integrated by the plant's RK4 at a zero-order hold; the
log holds the applied joint torque with 1 % Gaussian noise (of each joint's RMS), the positions
quantised to an encoder's counts, and no velocities.  Also: the prior with wrong inertias, as text.
"""

from __future__ import annotations

import numpy as np
import yaml

from symgen.description import Robot
from symgen.plant import Plant, pinocchio_model

ENCODER_COUNTS = 2**14  # per turn; a prismatic joint gets the same step in metres (2π/16384 m, 0.38 mm)


def true_torque(robot: Robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """The true arm's inverse dynamics with its friction, by Pinocchio (armature included)."""
    import pinocchio as pin

    plant = Plant(robot)
    model = pinocchio_model(robot)
    data = model.createData()
    return np.array([pin.rnea(model, data, a, b, c) + plant.friction(b) for a, b, c in zip(q, qd, qdd, strict=True)])


def record(robot: Robot, t: np.ndarray, q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray, seed: int = 0,
           noise: float = 0.01, counts: int = ENCODER_COUNTS) -> dict[str, np.ndarray]:
    """The log of a run along (q_d, q̇_d, q̈_d) at the times t: t, q (quantised), tau (noisy)."""
    plant = Plant(robot)
    feedforward = true_torque(robot, q_d, qd_d, qdd_d)
    inertia = np.diag(plant.mass_matrix(q_d[0])) + np.array([float(link.armature or 0) for link in robot.links])
    kp, kd = 400.0 * inertia, 40.0 * inertia
    dt = float(t[1] - t[0])
    q, qd = q_d[0].copy(), qd_d[0].copy()
    applied = np.empty_like(q_d)
    positions = np.empty_like(q_d)
    for k in range(len(t)):
        positions[k] = q
        tau = feedforward[k] + kp * (q_d[k] - q) + kd * (qd_d[k] - qd)
        applied[k] = tau
        q, qd = plant.advance(q, qd, tau, dt / 2, 2)
    rng = np.random.default_rng(seed)
    scale = np.sqrt(np.mean(applied**2, axis=0))
    resolution = 2 * np.pi / counts
    return {"t": t, "q": np.round(positions / resolution) * resolution,
            "tau": applied + noise * scale * rng.standard_normal(applied.shape)}


def csv_text(log: dict[str, np.ndarray]) -> str:
    n = log["q"].shape[1]
    header = ["t"] + [f"q{i + 1}" for i in range(n)] + [f"tau{i + 1}" for i in range(n)]
    rows = np.column_stack([log["t"], log["q"], log["tau"]])
    return ",".join(header) + "\n" + "\n".join(",".join(f"{v:.10g}" for v in row) for row in rows) + "\n"


def wrong_prior(text: str, mass_factors: tuple[float, ...] = (1.3, 0.75, 1.25, 0.8, 1.2, 0.85, 1.15),
                inertia_factors: tuple[float, ...] = (0.6, 1.5, 0.7, 1.4, 0.65, 1.35, 0.75)) -> str:
    """A robot file's text with every link's mass and inertia scaled (wrong by 15-50 %), the friction
    unknown (removed) and the rotor inertias halved: the prior a CAD model would give."""
    data = yaml.safe_load(text)
    for i, link in enumerate(data["links"]):
        f, g = mass_factors[i % len(mass_factors)], inertia_factors[i % len(inertia_factors)]
        link["mass"] = f"({link['mass']})*{f}"
        link["inertia"] = {k: f"({v})*{g}" for k, v in link["inertia"].items()}
        for key in ("viscous", "coulomb"):
            link.pop(key, None)
        for key in ("rotor_inertia", "armature"):
            if key in link:
                link[key] = f"({link[key]})*0.5"
    data["name"] = data["name"]
    return yaml.safe_dump(data, sort_keys=False)
