"""Ordinary and weighted least squares on the base parameters; σ, relative σ; identifiability.

Part of the identification stage.  W φ = b with W the stacked regressor (K·n × p, rows ordered sample
by sample) and b the stacked torques.

* OLS: φ = argmin ‖Wφ − b‖, σ_ρ² = ‖b − Wφ‖² / (K·n − p), cov(φ) = σ_ρ² (WᵀW)⁻¹.
* WLS (Gautier and Poignet 2001): each joint's rows weighted by 1/σ_j, σ_j² the OLS residual variance
  of joint j; cov(φ) = (Wᵀ Σ⁻¹ W)⁻¹.
* relative σ: 100 σ_i / |φ_i| %.  Filtered, oversampled residuals are correlated, so these σ are
  optimistic; `confidence_bounds` widens the 3σ interval to at least `MIN_RELATIVE_HALF_WIDTH` of |φ_i|.

A base parameter the data cannot tell apart is named (`IdentifiabilityError`): with W's columns scaled to
unit norm, a singular value below `IDENTIFIABLE` times the largest marks a direction the excitation does
not see, and the parameters with the largest components of its singular vector are listed.

May import: the modules of its own package.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

IDENTIFIABLE = 2e-3  # smallest singular value of the column-scaled W, relative to the largest (cond 500)
MIN_RELATIVE_HALF_WIDTH = 0.1
CONFIDENCE_SIGMAS = 3.0


class IdentifiabilityError(ValueError):
    """The excitation does not identify the named base parameters (exit 2)."""

    def __init__(self, names: list[str], ratio: float) -> None:
        self.names = names
        super().__init__(f"excitation too poor to identify {', '.join(names)} (relative singular value "
                         f"of the column-scaled regressor {ratio:.1e} < {IDENTIFIABLE:g}): excite those joints more "
                         "(symgen excite)")


@dataclass
class Estimate:
    method: str
    phi: np.ndarray
    sigma: np.ndarray
    joint_sigma: np.ndarray  # per joint residual standard deviation (N m)
    condition: float  # cond(W)

    @property
    def relative_sigma(self) -> np.ndarray:
        return 100 * self.sigma / np.maximum(np.abs(self.phi), 1e-300)


def check_identifiable(W: np.ndarray, names: list[str]) -> None:
    norms = np.linalg.norm(W, axis=0)
    dead = [names[i] for i in np.flatnonzero(norms == 0)]
    if dead:
        raise IdentifiabilityError(dead, 0.0)
    singular, vt = scaled_singular(W / norms)
    ratios = singular / singular[0]
    weak = np.flatnonzero(ratios < IDENTIFIABLE)
    if weak.size:
        involved = sorted({i for k in weak for i in np.flatnonzero(np.abs(vt[k]) > 0.3)} or
                          {int(np.argmax(np.abs(vt[weak[0]])))})
        raise IdentifiabilityError([names[i] for i in involved], float(ratios[-1]))


def gram_factor(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, d): the upper triangular R with RᵀR = D WᵀW D, D = diag(d) the inverse column norms of W.
    The normal equations of the column-scaled W: its condition number is at most 1/`IDENTIFIABLE`
    (500, or the data is refused), so the squared one loses no digit that matters, and forming WᵀW is
    one pass over W (a QR of the tall W costs 10-100 times more on a busy machine)."""
    d = 1 / np.linalg.norm(W, axis=0)
    gram = (W.T @ W) * np.outer(d, d)
    return np.linalg.cholesky(gram).T, d


def scaled_singular(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Singular values (descending) and right singular vectors (rows) of W, from WᵀW's eigenpairs."""
    eigenvalues, vectors = np.linalg.eigh(W.T @ W)
    order = np.argsort(eigenvalues)[::-1]
    return np.sqrt(np.maximum(eigenvalues[order], 0)), vectors[:, order].T


def _least_squares(W: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ = argmin ‖Wφ − b‖ and the factor F with (WᵀW)⁻¹ = F Fᵀ (F = D R⁻¹)."""
    R, d = gram_factor(W)
    F = d[:, None] * np.linalg.inv(R)
    return F @ (F.T @ (W.T @ b)), F


def ordinary(W: np.ndarray, b: np.ndarray, n: int) -> Estimate:
    phi, F = _least_squares(W, b)
    residual = b - W @ phi
    dof = max(len(b) - W.shape[1], 1)
    variance = residual @ residual / dof
    sigma = np.sqrt(variance * np.sum(F**2, axis=1))  # diag(σ² (WᵀW)⁻¹)
    joint = np.sqrt(np.mean(residual.reshape(-1, n) ** 2, axis=0))
    return Estimate("ols", phi, sigma, joint, _condition(W))


def weighted(W: np.ndarray, b: np.ndarray, n: int) -> Estimate:
    first = ordinary(W, b, n)
    weights = row_weights(first, len(b))
    phi, F = _least_squares(W * weights[:, None], b * weights)
    residual = b - W @ phi
    joint = np.sqrt(np.mean(residual.reshape(-1, n) ** 2, axis=0))
    return Estimate("wls", phi, np.sqrt(np.sum(F**2, axis=1)), joint, first.condition)


def row_weights(estimate: Estimate, rows: int) -> np.ndarray:
    """The WLS weights 1/σ_j of ``rows`` stacked rows (joint j = row mod n)."""
    sigma = estimate.joint_sigma
    n = len(sigma)
    if not sigma.max() > 0:  # an exact fit on every joint: nothing to weigh by (1/0 would make W infinite)
        return np.ones(rows)
    return np.tile(1 / np.maximum(sigma, 1e-12 * sigma.max()), rows // n)


def confidence_bounds(phi: np.ndarray, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    half = np.maximum(CONFIDENCE_SIGMAS * sigma, MIN_RELATIVE_HALF_WIDTH * np.abs(phi))
    half = np.maximum(half, 1e-9 * np.abs(phi).max())
    return phi - half, phi + half


def _condition(W: np.ndarray) -> float:
    singular, _ = scaled_singular(W)
    return float(singular[0] / singular[-1]) if singular[-1] > 0 else float("inf")
