"""The imported file's placeholder task: the position rows and the held joints that keep J̄ well conditioned.

Part of the description stage's URDF import (:mod:`symgen.description.urdf`).  The placeholder task
is k of the tool point's coordinates (ee_x, ee_y, ee_z) and n − k subtasks that hold single joints
(q_j), so J̄ = [the k rows of the position Jacobian; the unit rows e_j of the held joints].  Every
choice of k rows and n − k held joints is scored by Skeel's condition of that J̄
(:func:`symgen.numeric.skeel_condition`, the measure `symgen check` and `generate` use) over a sample
of configurations drawn as `check` draws them (:func:`symgen.numeric.random_configurations`: within
the joint limits, [−π, π] without): the score is the sample's 95th percentile.  The best
choice with k = min(3, n) rows is kept when its score is at most ``WELL_CONDITIONED`` (1e3, the
region `generate` verifies the step in); otherwise k − 1 rows, and so on (a tip on the last joint's
axis of a 3-joint chain: two rows and one held joint).  n ≤ 3 with k = n rows is not redundant
(n = m, no subtasks, J̄ = J).

May import: NumPy, the standard library, numeric, and the modules of its own package
(:mod:`.reader`, :mod:`.snap`).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ...numeric import WELL_CONDITIONED, random_configurations, skeel_conditions
from .reader import rpy_matrix
from .snap import _value

POSITION = ("ee_x", "ee_y", "ee_z")
SAMPLES = 200  # configurations scored per candidate (35 candidates for n = 7: about 0.3 s)
PERCENTILE = 95.0  # the score: this percentile of cond(J̄) over the sample (a few poses near a singularity
# are unavoidable for any choice; the worst case would only measure how close the sample came to one)


@dataclass(frozen=True)
class Placeholder:
    """The chosen task rows (0 = x, 1 = y, 2 = z), the held joints (0-based) and how J̄ fares."""

    rows: tuple[int, ...]
    held: tuple[int, ...]
    score: float  # the 95th percentile of cond(J̄) over the sample
    median: float  # the sample's median cond(J̄)
    samples: int

    @property
    def task(self) -> list[str]:
        return [POSITION[r] for r in self.rows]

    @property
    def redundant(self) -> bool:
        return bool(self.held)


def _placement(item: dict) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rpy_matrix([_value(str(v)) for v in item["rpy"]])
    out[:3, 3] = [_value(str(v)) for v in item["xyz"]]
    return out


def _origins(row: dict) -> list[dict]:
    return row["origin"] if isinstance(row["origin"], list) else [row["origin"]]


def frames(rows: list[dict], q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(poses, axes, points) at the N × n configurations ``q``: link frame i after its joint's motion
    (N × n × 4 × 4), joint i's axis and origin in the world frame (N × n × 3 each)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    count, n = q.shape
    pose = np.broadcast_to(np.eye(4), (count, 4, 4)).copy()
    poses, axes, points = np.empty((count, n, 4, 4)), np.empty((count, n, 3)), np.empty((count, n, 3))
    for i, row in enumerate(rows):
        for item in _origins(row):
            pose = pose @ _placement(item)
        axis = np.array([_value(str(v)) for v in row["axis"]])
        axis = axis / np.linalg.norm(axis)
        axes[:, i], points[:, i] = pose[:, :3, :3] @ axis, pose[:, :3, 3]
        motion = np.broadcast_to(np.eye(4), (count, 4, 4)).copy()
        if row["type"] == "revolute":
            k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
            motion[:, :3, :3] = (np.eye(3) + np.sin(q[:, i])[:, None, None] * k
                                 + (1 - np.cos(q[:, i]))[:, None, None] * (k @ k))
        else:
            motion[:, :3, 3] = q[:, i, None] * axis
        pose = pose @ motion
        poses[:, i] = pose
    return poses, axes, points


def point_jacobian(rows: list[dict], axes: np.ndarray, points: np.ndarray, point: np.ndarray,
                   upto: int) -> np.ndarray:
    """N × 3 × n: the Jacobian of a point (N × 3, world) fixed to link ``upto`` (0-based; columns of
    later joints 0): revolute a × (p − p_joint), prismatic a."""
    revolute = np.array([row["type"] == "revolute" for row in rows])[None, :, None]
    columns = np.where(revolute, np.cross(axes, point[:, None, :] - points), axes)
    columns[:, upto + 1:] = 0.0
    return np.swapaxes(columns, 1, 2)


def position_jacobian(rows: list[dict], tool: list[dict], q: np.ndarray) -> np.ndarray:
    """The tool point's position Jacobian, N × 3 × n at the N × n configurations ``q``."""
    poses, axes, points = frames(rows, q)
    tip = poses[:, -1]
    for item in tool:
        tip = tip @ _placement(item)
    return point_jacobian(rows, axes, points, tip[:, :3, 3], len(rows) - 1)


def limits(rows: list[dict]) -> list[tuple[float, float] | None]:
    return [tuple(float(v) for v in row["limits"]) if "limits" in row else None for row in rows]


def middle(rows: list[dict]) -> np.ndarray:
    """The middle of the joint limits (0 for a joint without), `simulate`'s default q0."""
    return np.array([0.5 * (b[0] + b[1]) if b is not None else 0.0 for b in limits(rows)])


def conditions(jacobian: np.ndarray, task_rows: tuple[int, ...], held: tuple[int, ...]) -> np.ndarray:
    """Skeel's cond(J̄) at each configuration for J̄ = [those rows of the position Jacobian; e_j of the held]."""
    count, _, n = jacobian.shape
    jbar = np.zeros((count, n, n))
    jbar[:, :len(task_rows)] = jacobian[:, list(task_rows)]
    for k, j in enumerate(held):
        jbar[:, len(task_rows) + k, j] = 1.0
    with np.errstate(all="ignore"):
        return skeel_conditions(jbar)


def choose_task(rows: list[dict], tool: list[dict], samples: int = SAMPLES, seed: int = 0) -> Placeholder:
    """The placeholder task of the chain (module docstring): the best-conditioned rows and held joints."""
    n = len(rows)
    sample = random_configurations([row["type"] for row in rows], samples, np.random.default_rng(seed),
                                   limits(rows))
    jacobian = position_jacobian(rows, tool, sample)
    best: Placeholder | None = None
    for k in range(min(3, n), 0, -1):
        found = []
        for task_rows in combinations(range(3), k):
            for held in combinations(range(n), n - k):
                values = conditions(jacobian, task_rows, held)
                score = float(np.percentile(values, PERCENTILE, method="higher"))
                found.append(Placeholder(task_rows, held, score, float(np.median(values)), samples))
        choice = min(found, key=lambda p: (p.score, p.median))  # the first of equals: x, y, z order
        if best is None or choice.score < best.score:
            best = choice
        if choice.score <= WELL_CONDITIONED:
            return choice
    return best
