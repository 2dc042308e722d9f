"""The imported file's placeholder task: the position rows and the held joints that keep J̄ well conditioned.

Part of the description stage's URDF import (:mod:`symgen.description.urdf`).  The placeholder task
is k of the tool point's coordinates (ee_x, ee_y, ee_z) and n − k subtasks that hold single joints
(q_j), so J̄ = [the k rows of the position Jacobian; the unit rows e_j of the held joints].  A choice
of k rows and n − k held joints is scored by Skeel's condition of that J̄ (the measure `symgen check`
and `generate` use, :func:`symgen.numeric.skeel_condition`) over a sample of configurations drawn as
`check` draws them (:func:`symgen.numeric.random_configurations`: within the joint limits, [−π, π]
without): the score is the sample's 95th percentile.  The best choice with k = min(3, n) rows is kept
when its score is at most ``WELL_CONDITIONED`` (1e3, the region `generate` verifies the step in);
otherwise k − 1 rows, and so on (a tip on the last joint's axis of a 3-joint chain: two rows and one
held joint).  n ≤ 3 with k = n rows is not redundant (n = m, no subtasks, J̄ = J).

The k free joints (the rest are held) are not found by trying all C(n, k) sets (cubic in n, and an
n × n inverse per configuration each): at each configuration of the sample, a column-pivoted
Gram–Schmidt on the k task rows picks the k joints that move the tool most independently; the
sets picked most often are scored, then the best one is improved by swapping one free joint for one
held joint while that lowers the score (k(n − k) candidates a round, at most ``SWAP_ROUNDS``).  Skeel's
condition of this J̄ needs only the k × k block of the free joints (:func:`conditions`), so a round is
linear in n.

May import: NumPy, the standard library, numeric, and the modules of its own package
(:mod:`.reader`, :mod:`.snap`).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ...numeric import WELL_CONDITIONED, random_configurations
from .reader import rpy_matrix
from .snap import _value

POSITION = ("ee_x", "ee_y", "ee_z")
SAMPLES = 200  # configurations scored per candidate (35 candidates for n = 7: about 0.3 s)
PIVOT_CANDIDATES = 8  # the free-joint sets picked most often by the pivoting, scored
SWAP_ROUNDS = 4  # rounds of single swaps (free <-> held) from the best of them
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
    """Skeel's cond(J̄) = ‖ |J̄⁻¹| |J̄| ‖∞ at each configuration for J̄ = [those rows A of the position
    Jacobian; e_j of the held joints H], from the k × k block A_F of the free joints F alone: J̄⁻¹ maps
    (b_A, b_H) to x_F = A_F⁻¹ (b_A − A_H b_H), x_H = b_H, so the rows of |J̄⁻¹| |J̄| sum to
    |A_F⁻¹| r + |A_F⁻¹ A_H| 1 for x_F (r: the row sums of |A|) and to 1 for x_H.  The same value as
    `numeric.skeel_condition` of the n × n J̄ (inf where A_F is singular or not finite), in O(k² n)."""
    n = jacobian.shape[2]
    rows = jacobian[:, list(task_rows)]
    free = [j for j in range(n) if j not in set(held)]
    out = np.full(len(rows), np.inf)
    usable = np.flatnonzero(np.isfinite(rows).all(axis=(1, 2)))
    with np.errstate(all="ignore"):
        try:
            inverse = np.linalg.inv(rows[usable][:, :, free])
        except np.linalg.LinAlgError:  # some block exactly singular: those configurations one by one
            return _conditions_one_by_one(rows, free, list(held), out, usable)
        values = _skeel_rows(inverse, rows[usable], list(held))
    out[usable] = np.where(np.isfinite(values), values, np.inf)
    return out


def _skeel_rows(inverse: np.ndarray, rows: np.ndarray, held: list[int]) -> np.ndarray:
    """max(1, max_i (|A_F⁻¹| r + |A_F⁻¹ A_H| 1)_i) per configuration (see `conditions`)."""
    coupling = np.abs(inverse @ rows[:, :, held]).sum(axis=2)
    spread = (np.abs(inverse) @ np.abs(rows).sum(axis=2)[:, :, None])[:, :, 0]
    return np.maximum(1.0, (spread + coupling).max(axis=1))


def _conditions_one_by_one(rows: np.ndarray, free: list[int], held: list[int], out: np.ndarray,
                           usable: np.ndarray) -> np.ndarray:
    for index in usable:
        try:
            inverse = np.linalg.inv(rows[index][:, free])
        except np.linalg.LinAlgError:
            continue
        value = float(_skeel_rows(inverse[None], rows[index][None], held)[0])
        out[index] = value if np.isfinite(value) else np.inf
    return out


def pivot_sets(jacobian: np.ndarray, task_rows: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Per configuration, the k columns a column-pivoted Gram–Schmidt of the task rows (each row scaled
    to unit largest entry, as Skeel's measure ignores row scales) takes first; the sets, most frequent
    first (ties: the smaller indices)."""
    rows = jacobian[:, list(task_rows)]
    k = len(task_rows)
    with np.errstate(all="ignore"):
        scale = np.abs(rows).max(axis=2, keepdims=True)
        work = np.where(scale > 0, rows / np.where(scale > 0, scale, 1.0), 0.0)
        work = np.nan_to_num(work, nan=0.0, posinf=0.0, neginf=0.0)
        picked = np.zeros((len(rows), k), dtype=int)
        for step in range(k):
            norms = np.einsum("nij,nij->nj", work, work)
            norms[np.arange(len(rows))[:, None], picked[:, :step]] = -1.0  # a column once
            column = np.argmax(norms, axis=1)
            picked[:, step] = column
            pivot = work[np.arange(len(rows)), :, column]  # N × k
            length = np.sqrt(np.einsum("ni,ni->n", pivot, pivot))
            unit = np.where(length[:, None] > 0, pivot / np.where(length > 0, length, 1.0)[:, None], 0.0)
            work = work - unit[:, :, None] * np.einsum("ni,nij->nj", unit, work)[:, None, :]
    counts = Counter(tuple(sorted(int(c) for c in row)) for row in picked)
    return [free for free, _ in sorted(counts.items(), key=lambda item: (-item[1], item[0]))]


def _scored(jacobian: np.ndarray, task_rows: tuple[int, ...], free: tuple[int, ...], samples: int) -> Placeholder:
    held = tuple(j for j in range(jacobian.shape[2]) if j not in free)
    values = conditions(jacobian, task_rows, held)
    return Placeholder(task_rows, held, float(np.percentile(values, PERCENTILE, method="higher")),
                       float(np.median(values)), samples)


def _best_free_joints(jacobian: np.ndarray, task_rows: tuple[int, ...], samples: int) -> Placeholder:
    """The best-scored free-joint set for these task rows: the pivoting's frequent sets, then swaps."""
    n = jacobian.shape[2]
    seen: dict[tuple[int, ...], Placeholder] = {}

    def score(free: tuple[int, ...]) -> Placeholder:
        free = tuple(sorted(free))
        if free not in seen:
            seen[free] = _scored(jacobian, task_rows, free, samples)
        return seen[free]

    def rank(place: Placeholder) -> tuple:  # lower score, then lower median, then the first joints
        return (place.score, place.median, tuple(j for j in range(n) if j not in place.held))

    best = min((score(free) for free in pivot_sets(jacobian, task_rows)[:PIVOT_CANDIDATES]), key=rank)
    for _ in range(SWAP_ROUNDS):
        free = [j for j in range(n) if j not in best.held]
        swaps = [score((*free[:i], *free[i + 1:], h)) for i in range(len(free)) for h in best.held]
        better = min(swaps, key=rank, default=best)
        if rank(better) >= rank(best):
            break
        best = better
    return best


def choose_task(rows: list[dict], tool: list[dict], samples: int = SAMPLES, seed: int = 0) -> Placeholder:
    """The placeholder task of the chain (module docstring): the best-conditioned rows and held joints."""
    n = len(rows)
    sample = random_configurations([row["type"] for row in rows], samples, np.random.default_rng(seed),
                                   limits(rows))
    jacobian = position_jacobian(rows, tool, sample)
    best: Placeholder | None = None
    for k in range(min(3, n), 0, -1):
        found = [_best_free_joints(jacobian, task_rows, samples) for task_rows in combinations(range(3), k)]
        choice = min(found, key=lambda p: (p.score, p.median))  # the first of equals: x, y, z order
        if best is None or choice.score < best.score:
            best = choice
        if choice.score <= WELL_CONDITIONED:
            return choice
    return best
