"""The closed loop of one controller period about a held pose: the plant's zero-order-hold
discretisation and the 3n × 3n map z_{k+1} = T z_k, z = (δq, v = q̇, w = Y_G(q*)·δφ̂).

The derivation is docs/gains.md; in brief, with A = J̄⁻¹ α J̄ (Eq. 16), e ≈ −J̄ δq (Eq. 14):

* controller (Eq. 20, Ȳφ̂ of Eq. 19 to first order; Vm and J̄̇ terms are second order):
  δτ = K_q δq + K_v v + w,  K_q = ∂Ĝ/∂q − K_r A − J̄ᵀJ̄,  K_v = −M̂ A + F̂_d − K_r;
* adaptation (Eq. 21 as the step does it, φ̂ += dt·Γ·Ȳᵀr, Ȳ → Y_G at the pose):
  w_{k+1} = w_k + dt·H·r_k with H = Y_G Γ Y_Gᵀ and r_k = −A δq_k − v_k (Eq. 16);
* plant (Eq. 1 linearised, M with the armature, F_d viscous): M δq̈ = δτ − ∂G/∂q δq − F_d v, held τ
  over dt: the exact zero-order-hold discretisation (matrix exponential).

The loop holds at the pose where the spectral radius of T is below 1.

May import: the modules of its own package (:mod:`.poses`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .poses import PoseModels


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
        # Eq. (20): ∂Ĝ/∂q, F̂_d q̇_r (q̇_r = −A δq; Ȳ's friction columns are at q̇_r), K_r r, J̄ᵀe
        k_q = m.KGhat - m.Fdhat @ a - Kr[:, None] * a - np.swapaxes(jbar, 1, 2) @ jbar
        k_v = -m.Mhat @ a - np.diag(Kr)  # Eq. (20): M̂ q̈_r (q̈_r = −A v), −K_r v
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
        """Spectral radius of T at every pose; inf where T is not finite (an estimate such as φ̂(0) = 1e308
        overflows M̂ q̈_r: the step itself would return NONFINITE_RESULT there, so the pose does not hold)."""
        with np.errstate(all="ignore"):
            matrices = self.matrices(alpha, Kr, Gamma)
        finite = np.isfinite(matrices).all(axis=(1, 2))
        radius = np.full(len(matrices), np.inf)
        if finite.any():
            radius[finite] = np.abs(np.linalg.eigvals(matrices[finite])).max(axis=1)
        return radius


def range_projector(h: np.ndarray) -> np.ndarray:
    """Orthogonal projector onto the range of each symmetric positive semidefinite H (batched)."""
    values, vectors = np.linalg.eigh(h)
    scale = np.maximum(np.abs(values).max(axis=1, keepdims=True), 1e-300)
    keep = (values > 1e-9 * scale) & (values > 0)
    return (vectors * keep[:, None, :]) @ np.swapaxes(vectors, 1, 2)

