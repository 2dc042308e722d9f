"""Lagrangian dynamics: M (Eq. 1), Vm from Christoffel symbols (Property 2), G and the friction.

The dynamics stage's definition of the model.  Every link is described by its *standard parameters* in its
own frame: mass m, first moment h = m·c and inertia I_o about the frame origin.  The
kinetic and potential energies are linear in them, so the same code derives the model
with numbers (the robot file's values) or with symbols (for the regressor of the
parameterization stage): :func:`link_parameters` chooses which.

The drive train of joint i adds its reflected rotor inertia I_a,i = I_m·N² to M_ii (the rotor's
kinetic energy ½ I_a q̇_i², its gyroscopic coupling neglected, as in Pinocchio's `armature`) and
Coulomb friction F_c,i sgn(q̇_i) to the friction vector (sgn(0) = 0).  M + diag(I_a) is constant
on the diagonal, so Vm from the Christoffel symbols of M and Property 2 are unchanged; Coulomb
friction is not a velocity-product term and stays out of Vm.

May import: description, kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass

import symengine as se

from ..description import Link, Robot
from ..kinematics import Frames, along, axes_seen_from_link, joint_parts

PARAMETER_KINDS = ("M", "MX", "MY", "MZ", "XX", "XY", "XZ", "YY", "YZ", "ZZ")


@dataclass(frozen=True)
class LinkParameters:
    """Standard parameters of one link in its frame (numbers or symbols)."""

    mass: se.Basic
    first_moment: se.DenseMatrix  # h = m c, 3x1
    inertia: se.DenseMatrix  # about the frame origin, 3x3
    viscous: se.Basic | None
    armature: se.Basic | None = None
    coulomb: se.Basic | None = None


def standard_parameter_names(robot: Robot) -> list[str]:
    """Names of the standard parameters, link by link: M1, MX1, ..., ZZ1, then those of joint 1's
    friction and drive where modelled (FV1 viscous, FC1 Coulomb, IA1 armature), M2, ..."""
    names = []
    for i, link in enumerate(robot.links, start=1):
        names += [f"{kind}{i}" for kind in PARAMETER_KINDS]
        names += [f"{kind}{i}" for kind, value in joint_parameter_values(link) if value is not None]
    return names


def joint_parameter_values(link: Link | LinkParameters) -> tuple[tuple[str, se.Basic | None], ...]:
    """The per-joint standard parameters after a link's ten, in their one order: (kind, value or None)."""
    return (("FV", link.viscous), ("FC", link.coulomb), ("IA", link.armature))


def joint_parameter_count(link: Link) -> int:
    """How many per-joint standard parameters (FV, FC, IA) follow link ``link``'s ten."""
    return sum(value is not None for _, value in joint_parameter_values(link))


def nominal_parameters(link: Link) -> LinkParameters:
    """Standard parameters from the robot file: inertia moved from the COM to the origin."""
    c = se.DenseMatrix(list(link.com))
    xx, yy, zz, xy, xz, yz = link.inertia
    inertia_com = se.DenseMatrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    # parallel-axis theorem: I_o = I_c + m (cᵀc E − c cᵀ)
    shift = (c.T * c)[0, 0] * se.eye(3) - c * c.T
    return LinkParameters(link.mass, link.mass * c, inertia_com + link.mass * shift, link.viscous,
                          link.armature, link.coulomb)


def symbolic_parameters(link: Link, index: int) -> LinkParameters:
    """Standard parameters of link ``index`` (1-based) as SymEngine symbols."""
    m, mx, my, mz, xx, xy, xz, yy, yz, zz = (se.Symbol(f"{kind}{index}") for kind in PARAMETER_KINDS)
    inertia = se.DenseMatrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    symbols = {kind: se.Symbol(f"{kind}{index}") if value is not None else None
               for kind, value in joint_parameter_values(link)}
    return LinkParameters(m, se.DenseMatrix([mx, my, mz]), inertia, symbols["FV"], symbols["IA"], symbols["FC"])


def link_parameters(robot: Robot, symbolic: bool) -> list[LinkParameters]:
    if symbolic:
        return [symbolic_parameters(link, i) for i, link in enumerate(robot.links, start=1)]
    return [nominal_parameters(link) for link in robot.links]


def _skew(v: se.DenseMatrix) -> se.DenseMatrix:
    return se.DenseMatrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _axis_cross(u: se.DenseMatrix, p: se.DenseMatrix) -> se.DenseMatrix:
    """u × p; for u = z the DH form (−p_y, p_x, 0)."""
    if list(u) == [0, 0, 1]:
        return se.DenseMatrix([-p[1], p[0], 0])
    return _skew(u) * p


def link_jacobians(robot: Robot, local: list, i: int) -> tuple[se.DenseMatrix, se.DenseMatrix]:
    """Jacobians of frame i's origin velocity and angular velocity, both in frame i."""
    n = robot.n
    jv, jw = se.zeros(3, n), se.zeros(3, n)
    for j, (rot, pos) in enumerate(axes_seen_from_link(robot, local, i)):
        u = joint_parts(robot.joints[j]).axis  # joint j's axis in its axis frame (z for DH)
        axis = along(rot.T, u)  # ... in frame i
        if robot.joints[j].type == "revolute":
            # v = u × (o_i − o_axis), rotated into frame i
            jv[:, j] = rot.T * _axis_cross(u, pos)
            jw[:, j] = axis
        else:
            jv[:, j] = axis
    return jv, jw


def energy_mass_matrix(robot: Robot, local: list, params: list[LinkParameters]) -> se.DenseMatrix:
    """M(q) from the kinetic energy T = ½ q̇ᵀ M q̇, link by link."""
    n = robot.n
    mass = se.zeros(n, n)
    for i, p in enumerate(params):
        jv, jw = link_jacobians(robot, local, i)
        # T_i = ½ (m|v_o|² + 2 ω·(h × v_o) + ωᵀ I_o ω), all in link frame i
        cross = jw.T * _skew(p.first_moment) * jv
        mass = mass + p.mass * (jv.T * jv) + cross + cross.T + jw.T * p.inertia * jw
    return mass + armature_matrix(params)


def armature_matrix(params: list[LinkParameters]) -> se.DenseMatrix:
    """diag(I_a): the rotors' kinetic energy ½ Σ I_a,i q̇_i² (joints without `armature`: 0)."""
    n = len(params)
    return se.DenseMatrix(n, n, [params[r].armature if r == c and params[r].armature is not None else se.Integer(0)
                                 for r in range(n) for c in range(n)])


def potential_energy(robot: Robot, frames: Frames, params: list[LinkParameters]) -> se.Basic:
    """U(q) = −Σ gᵀ (m o_i + R_i h_i)."""
    g = se.DenseMatrix(list(robot.gravity))
    energy = se.Integer(0)
    for rot, origin, p in zip(frames.rotations, frames.origins, params, strict=True):
        energy = energy - (g.T * (p.mass * origin + rot * p.first_moment))[0, 0]
    return energy


def gravity_vector(robot: Robot, frames: Frames, params: list[LinkParameters],
                   q: list[se.Symbol]) -> se.DenseMatrix:
    """G(q) = ∂U/∂q."""
    energy = potential_energy(robot, frames, params)
    return se.DenseMatrix([se.diff(energy, qi) for qi in q])


def christoffel_coriolis(mass: se.DenseMatrix, q: list[se.Symbol], qd: list[se.Symbol]) -> se.DenseMatrix:
    """Vm from the Christoffel symbols of the first kind of M, so Ṁ − 2Vm is skew (Property 2).

    Vm_kj = Σ_i ½ (∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i
    """
    n = len(q)
    # ∂M/∂q_i, computed once per upper-triangle entry (M is symmetric)
    dm = [[[None] * n for _ in range(n)] for _ in range(n)]
    for i in range(n):
        for r in range(n):
            for c in range(r, n):
                dm[i][r][c] = dm[i][c][r] = se.diff(mass[r, c], q[i])
    half = se.Rational(1, 2)
    entries = []
    for k in range(n):
        for j in range(n):
            entries.append(half * sum(((dm[i][k][j] + dm[j][k][i] - dm[k][i][j]) * qd[i] for i in range(n)),
                                      se.Integer(0)))
    return se.DenseMatrix(n, n, entries)


def friction_vector(params: list[LinkParameters], qd: list[se.Symbol]) -> se.DenseMatrix:
    """F_d q̇ + F_c sgn(q̇) for the joints whose friction is modelled (Eq. 1 plus Coulomb friction);
    sgn(0) = 0, so a joint at rest feels no Coulomb term (static friction is not modelled)."""
    def joint(p: LinkParameters, qdi: se.Symbol) -> se.Basic:
        viscous = p.viscous * qdi if p.viscous is not None else se.Integer(0)
        return viscous + (p.coulomb * se.sign(qdi) if p.coulomb is not None else se.Integer(0))
    return se.DenseMatrix([joint(p, qdi) for p, qdi in zip(params, qd, strict=True)])
