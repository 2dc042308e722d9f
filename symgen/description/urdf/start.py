"""The imported file's `simulation:` start: a q0 the arm can hold, and plant substeps its damping needs.

Part of the description stage's URDF import (:mod:`symgen.description.urdf`).  Two facts of an
imported arm that `symgen simulate`'s defaults miss, computed here in NumPy from the chain's own
data (no derivation):

* **q0.**  `simulate` starts at the middle of the joint limits, which on a humanoid arm can be a
  pose whose gravity torque exceeds the URDF's `<limit effort>` (TALOS's left shoulder at the
  middle of its limits needs 23 N·m, limit 22.3 N·m: the arm sags, the step does not converge).
  The start is the middle of the limits when there every joint's gravity torque G_i(q) is at most
  ``HOLD_SHARE`` of its effort and J̄ (the placeholder task's) has an equilibrated condition at most
  ``START_CONDITION`` (:func:`symgen.numeric.equilibrated_conditions` over the candidates: κ₂ of J̄
  with each row and column scaled by its median size over the candidates; not Skeel's condition,
  which is blind to a row that shrinks at one pose: the Jaco's stretched pose at the middle of its
  limits has position rows of 1e-7 m/rad and Skeel's condition 6.5, the equilibrated one 1e7);
  otherwise the configuration of the sample (drawn within the inner
  ``INNER`` share of each joint's range, so that a step has room) closest to the middle, in units of
  each joint's range, that meets both; if none does, the well-conditioned one with the smallest
  largest share G_i/effort_i.
* **substeps.**  The plant integrates RK4 at dt/substeps (default 10).  A light wrist with URDF
  damping (TIAGo's arm_7: F_d = 1 N·m·s, 4e-6 kg·m² about its axis, F_d/M = 2.5e5 /s) is a stiff
  mode beyond RK4's real-axis stability bound (|hλ| ≤ 2.78) at dt/10 = 1e-4 s: the plant itself
  blows up in its first period.  substeps = ⌈dt·λ_max(M⁻¹F_d)/2⌉ (at least the default), λ_max over
  the sample; M from the links' mass, COM and inertia, plus the armature where the file has one
  (MJCF's: a light wrist link with a heavy rotor is not stiff).  A chain with Coulomb friction on
  some joint (`<dynamics friction>`) keeps the default: there the Pinocchio plant's step is implicit
  in the joint friction (viscous included), which has no such bound (:mod:`symgen.plant`,
  docs/simulation.md).

May import: NumPy, the standard library, numeric, and the modules of its own package (:mod:`.placeholder`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...numeric import equilibrated_conditions, random_configurations
from .placeholder import Placeholder, frames, limits, middle, point_jacobian, position_jacobian

GRAVITY = np.array([0.0, 0.0, -9.81])  # the imported file's gravity (world = the base link's frame)
HOLD_SHARE = 0.5  # the gravity torque at q0 stays below this share of each joint's effort limit
START_CONDITION = 10.0  # the equilibrated κ₂(J̄) at q0 at most this (the arms' candidates: median 2.8-7.3)
INNER = 0.6  # candidate starts: within the middle 60 % of each joint's range
CANDIDATES = 400
DEFAULT_SUBSTEPS = 10  # simulate's default (simulation.substeps)
RK4_MARGIN = 2.0  # h·λ at most this (RK4's real-axis stability bound is 2.785)


@dataclass(frozen=True)
class Start:
    q0: tuple[float, ...]
    middle: bool  # q0 is the middle of the limits
    hold_share: float  # the largest |G_i(q0)| / effort_i (0 without effort limits)
    condition: float  # the equilibrated κ₂(J̄) at q0 (numeric.equilibrated_conditions over the candidates)
    substeps: int
    stiffness: float  # λ_max(M⁻¹F_d) over the sample, 1/s (0 with Coulomb friction: implicit in the plant)


def _armature(links: list[dict]) -> np.ndarray:
    return np.array([float(link.get("armature", 0)) for link in links])


def _links(links: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    mass = np.array([float(link["mass"]) for link in links])
    com = np.array([[float(c) for c in link["com"]] for link in links])
    inertia = np.array([[[float(link["inertia"][a + b] if a + b in link["inertia"] else link["inertia"][b + a])
                          for b in "xyz"] for a in "xyz"] for link in links])
    damping = np.array([float(link.get("viscous", 0)) for link in links])
    return mass, com, inertia, damping


def gravity_and_mass(rows: list[dict], links: list[dict], q: np.ndarray,
                     gravity: np.ndarray = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """(G, M) at the N × n configurations: the holding torque G (N × n) and the mass matrix with the
    armature (N × n × n)."""
    mass, com, inertia, _ = _links(links)
    poses, axes, points = frames(rows, q)
    count, n = poses.shape[:2]
    revolute = np.array([row["type"] == "revolute" for row in rows])
    g_torque, m_matrix = np.zeros((count, n)), np.zeros((count, n, n))
    for j in range(n):
        rotation = poses[:, j, :3, :3]
        center = rotation @ com[j] + poses[:, j, :3, 3]
        linear = point_jacobian(rows, axes, points, center, j)  # N × 3 × n
        angular = np.swapaxes(np.where(revolute[None, :, None], axes, 0.0), 1, 2).copy()
        angular[:, :, j + 1:] = 0.0
        world_inertia = rotation @ inertia[j] @ np.swapaxes(rotation, 1, 2)
        g_torque += -mass[j] * np.einsum("k,nki->ni", gravity, linear)
        m_matrix += mass[j] * np.swapaxes(linear, 1, 2) @ linear
        m_matrix += np.swapaxes(angular, 1, 2) @ world_inertia @ angular
    return g_torque, m_matrix + np.diag(_armature(links))


def placeholder_jbar(jacobian: np.ndarray, place: Placeholder) -> np.ndarray:
    """J̄ of the placeholder task, N × n × n: its rows of the position Jacobian (N × 3 × n), then the
    unit rows e_j of the held joints."""
    count, _, n = jacobian.shape
    out = np.zeros((count, n, n))
    out[:, :len(place.rows)] = jacobian[:, list(place.rows)]
    out[:, np.arange(len(place.rows), n), list(place.held)] = 1.0
    return out


def choose_start(rows: list[dict], links: list[dict], tool: list[dict], place: Placeholder,
                 efforts: list[str | None], dt: float = 1e-3, seed: int = 1,
                 gravity: np.ndarray = GRAVITY) -> Start:
    """The start and the substeps of the chain (module docstring)."""
    bounds = limits(rows)
    centre = middle(rows)
    inner = [None if b is None else (c - INNER * (b[1] - b[0]) / 2, c + INNER * (b[1] - b[0]) / 2)
             for b, c in zip(bounds, centre, strict=True)]
    sample = random_configurations([row["type"] for row in rows], CANDIDATES, np.random.default_rng(seed), inner)
    candidates = np.vstack([centre, sample])
    effort = np.array([float(e) if e is not None else math.inf for e in efforts])
    g_torque, m_matrix = gravity_and_mass(rows, links, candidates, gravity)
    share = np.max(np.abs(g_torque) / effort, axis=1)
    cond = equilibrated_conditions(placeholder_jbar(position_jacobian(rows, tool, candidates), place))
    span = np.array([b[1] - b[0] if b is not None and b[1] > b[0] else 2 * math.pi for b in bounds])
    distance = np.abs((candidates - centre) / span).max(axis=1)
    good = (share <= HOLD_SHARE) & (cond <= START_CONDITION)
    if good.any():
        index = int(np.flatnonzero(good)[np.argmin(distance[good])])
    else:
        conditioned = np.flatnonzero(cond <= START_CONDITION)
        pool = conditioned if len(conditioned) else np.arange(len(candidates))
        index = int(pool[np.argmin(share[pool])])
    damping = _links(links)[3]
    if any(float(link.get("coulomb", 0)) > 0 for link in links):
        damping = np.zeros_like(damping)  # the dry-friction step treats F_d implicitly: no RK4 bound
    with np.errstate(all="ignore"):
        rates = np.linalg.eigvals(np.linalg.solve(m_matrix, np.broadcast_to(np.diag(damping), m_matrix.shape)))
    stiffness = float(np.nanmax(np.abs(rates))) if damping.any() else 0.0
    substeps = max(DEFAULT_SUBSTEPS, math.ceil(dt * stiffness / RK4_MARGIN))
    q0 = tuple(float(v) for v in candidates[index])
    return Start(q0, index == 0, float(share[index]) if np.isfinite(effort).any() else 0.0, float(cond[index]),
                 substeps, stiffness)

