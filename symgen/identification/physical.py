"""Physically consistent estimation: standard parameters with valid inertias whose base map fits the data.

Part of the identification stage.  Unknowns: φ_std, ten per link (m, m·c, the inertia I_o about the link
frame's origin) and each joint's FV, FC, IA.  Constraints (Wensing, Kim and Slotine 2017): each link's
pseudo-inertia

    J = [[½ tr(I_o) E − I_o, m c], [(m c)ᵀ, m]]  ⪰  ε J_prior    (4 × 4)

(J ⪰ 0 is exactly "some mass density on the space has these moments"; the margin ε · J_prior, with
J_prior ≻ 0 the prior's own, keeps the result strictly valid: a positive mass and an inertia about the
COM that is positive definite and satisfies the triangle inequality), and FV, FC, IA ≥ 0.

Objective: the weighted residual ‖Σ^(-1/2)(W P φ_std − b)‖² through the QR factor of the weighted W
(p × p, so 10⁵ samples cost nothing here), counted as its excess over the least-squares residual in
units of that residual, plus `REGULARISATION` times the squared distance to the prior in each
parameter's own scale (`_scales`): among the standard parameters with the same base combination it
picks the one nearest the prior (the data cannot see the rest), at a cost far below the noise.
Solved with cvxpy (Clarabel, or SCS where Clarabel is missing).

May import: errors, the modules of its own package (model, estimation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import HostEnvironmentError
from .estimation import gram_factor
from .model import IdentificationModel, link_slices

MARGIN = 1e-3
REGULARISATION = 1e-4


@dataclass
class PhysicalEstimate:
    phi_std: np.ndarray
    phi: np.ndarray  # P φ_std, the base parameters
    solver: str
    status: str


def pseudo_inertia(values: np.ndarray) -> np.ndarray:
    """J of one link from its ten (M, MX, MY, MZ, XX, XY, XZ, YY, YZ, ZZ) as numbers."""
    m, mx, my, mz, xx, xy, xz, yy, yz, zz = values
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    J[:3, 3] = J[3, :3] = mx, my, mz
    J[3, 3] = m
    return J


def link_is_valid(values: np.ndarray) -> bool:
    """A positive mass, and an inertia about the COM positive definite with the triangle inequality."""
    m = values[0]
    if not m > 0:
        return False
    c = values[1:4] / m
    xx, xy, xz, yy, yz, zz = values[4:]
    about_origin = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    about_com = about_origin - m * (c @ c * np.eye(3) - np.outer(c, c))
    moments = np.linalg.eigvalsh(about_com)
    return bool(moments[0] > 0 and moments[0] + moments[1] >= moments[2] * (1 - 1e-9))


def solve(model: IdentificationModel, W: np.ndarray, b: np.ndarray, weights: np.ndarray) -> PhysicalEstimate:
    """The physically consistent estimate (see the module docstring)."""
    try:
        import cvxpy as cp
    except ImportError:
        raise HostEnvironmentError("symgen identify --method physical needs cvxpy (pip install 'symgen[ident]')") \
            from None
    Ww, bw = W * weights[:, None], b * weights
    scaled, d = gram_factor(Ww)  # Ww = Q R with R = scaled · diag(1/d); Qᵀbw = R⁻ᵀ Wwᵀ bw
    R = scaled / d[None, :]
    target = np.linalg.solve(R.T, Ww.T @ bw)
    noise = max(float(bw @ bw - target @ target), 1e-30 * float(bw @ bw))  # ‖least-squares residual‖²
    prior = model.prior_standard
    spread = _scales(model, Ww, bw)
    u = cp.Variable(len(prior))  # x = prior + spread·u: unknowns of order 1 for the solver
    x = prior + cp.multiply(spread, u)
    residual = (R @ model.P @ np.diag(spread)) @ u - (target - R @ model.P @ prior)
    # the excess over the least-squares residual in units of it, and a regulariser far below it
    objective = cp.sum_squares(residual) / noise + REGULARISATION * cp.sum_squares(u)
    constraints = []
    for start, joint in link_slices(model):
        values = x[start:start + 10]
        J_prior = pseudo_inertia(prior[start:start + 10])
        constraints.append(_pseudo_inertia_expression(cp, values) >> MARGIN * J_prior)
        constraints += [x[k] >= 0 for k in joint.values()]
    problem = cp.Problem(cp.Minimize(objective), constraints)
    solver = cp.CLARABEL if cp.CLARABEL in cp.installed_solvers() else cp.SCS
    problem.solve(solver=solver)
    if x.value is None:
        raise HostEnvironmentError(f"the physically consistent estimate failed ({solver}: {problem.status})")
    phi_std = np.array(x.value, dtype=float)
    return PhysicalEstimate(phi_std, model.P @ phi_std, solver, problem.status)


def _pseudo_inertia_expression(cp, v):  # noqa: ANN001, ANN202 - cvxpy objects
    m, mx, my, mz, xx, xy, xz, yy, yz, zz = (v[k] for k in range(10))
    half_trace = 0.5 * (xx + yy + zz)
    return cp.bmat([[half_trace - xx, -xy, -xz, mx],
                    [-xy, half_trace - yy, -yz, my],
                    [-xz, -yz, half_trace - zz, mz],
                    [mx, my, mz, m]])


def _scales(model: IdentificationModel, W: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per standard parameter the size the regularisation measures it in: the prior's mass m, m·r and
    m·r² of its link (r = its radius of gyration about the link origin, at least 1 cm); for a joint's
    FV, FC, IA the larger of the prior's value and the one that would carry that joint's whole RMS
    torque in the logs, ‖b_j‖ / ‖(W P)_j,k‖ (W P: the standard parameters' regressor, Y_std = Y_b P).

    Why the data: the prior has no friction (CAD gives none), so a scale from the prior alone (1e-2)
    made a large friction, 20 N s/m on a quill, cost 10⁻⁴ (20/10⁻²)² = 400 noise units and pulled it
    1.6 % low (the Coulomb and gravity columns of that joint absorbing the rest): not "far below the noise"."""
    prior = model.prior_standard
    n = model.n
    spread = np.ones(len(prior))
    for i, (start, joint) in enumerate(link_slices(model)):
        m = prior[start]
        inertia = prior[start + 4] + prior[start + 7] + prior[start + 9]
        r = max(np.sqrt(max(inertia, 0) / (2 * m)), 0.01)
        spread[start] = m
        spread[start + 1:start + 4] = m * r
        spread[start + 4:start + 10] = m * r * r
        torque = np.linalg.norm(b[i::n])
        for k in joint.values():
            column = np.linalg.norm(W[i::n] @ model.P[:, k])
            carried = torque / column if column > 0 else 0.0
            spread[k] = max(abs(prior[k]), carried, 1e-2)
    return spread
