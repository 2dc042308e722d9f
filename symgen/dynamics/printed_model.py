"""The dynamics the generated code prints, assembled from the recursions: which algorithm computes
each printed quantity, with the per-joint terms (viscous and Coulomb friction, armature) added once.

M by the composite-rigid-body algorithm (`crba`), and Vm from the same composite inertias with
their rates and momenta (`crba.christoffel_coriolis_matrix`); G, τ and the bias forces h by
Newton–Euler with φ folded into the link wrenches (`rnea`); Y and Ȳ as the kept columns of the
Newton–Euler regressor; and the step's Ȳφ and Ȳᵀr without forming Ȳ.  Every function takes the
parameters as φ_std, the standard parameters as expressions of the base parameters
(`parameters.standard_in_base`), and works on one set of joint transforms and link Jacobians
(``geometry``), so the kernels share them.

May import: description, and the modules of its own package.
"""

from __future__ import annotations

import symengine as se

from ..description import Robot
from .crba import christoffel_coriolis_matrix, crba_mass_matrix
from .lagrange import PARAMETER_KINDS, joint_parameter_values
from .rnea import (
    Geometry,
    link_motions,
    link_velocities,
    link_wrench_columns,
    rnea_regressor,
    rnea_torques,
)


def base_regressors(robot: Robot, geometry: Geometry, q: list, qd: list, qdd: list, qr_d: list, qr_dd: list,
                    kept_columns: list[int]) -> tuple[se.DenseMatrix, se.DenseMatrix]:
    """Y(q, q̇, q̈) and Ȳ(q, q̇, q̇_r, q̈_r) (Eq. 19) in the base parameters, by Newton–Euler.

    The base parameters keep one standard parameter each and fold the others into it, so
    their regressor columns are the kept standard columns (as in `parameterize`).  These
    equal `params.Y`, `params.Ybar` (verification checks it) with a far smaller graph."""
    def columns(matrix: se.DenseMatrix) -> se.DenseMatrix:
        return se.DenseMatrix(robot.n, len(kept_columns), [matrix[r, c] for r in range(robot.n) for c in kept_columns])

    return (columns(rnea_regressor(robot, q, qd, qd, qdd, geometry)),
            columns(rnea_regressor(robot, q, qd, qr_d, qr_dd, geometry)))


def per_joint_parameters(robot: Robot, phi_std: list[se.Basic]) -> dict[str, dict[int, se.Basic]]:
    """kind (FV, FC, IA) -> {joint index (0-based): its entry of φ_std}, for the modelled joints
    (φ_std in the order of `lagrange.standard_parameter_names`: a link's ten, then its joint's)."""
    joint: dict[str, dict[int, se.Basic]] = {"FV": {}, "FC": {}, "IA": {}}
    index = 0
    for i, link in enumerate(robot.links):
        index += len(PARAMETER_KINDS)
        for kind, value in joint_parameter_values(link):
            if value is not None:
                joint[kind][i] = phi_std[index]
                index += 1
    return joint


def joint_torques(robot: Robot, geometry: Geometry, q: list, qd: list, qr_d: list, qr_dd: list,
                  phi_std: list[se.Basic]) -> se.DenseMatrix:
    """Ȳ_std(q, q̇, q̇_r, q̈_r)·φ_std with gravity and the per-joint terms F_V,i q̇_r,i + F_C,i sgn(q̇_r,i) +
    I_a,i q̈_r,i (the inverse dynamics τ when q̇_r = q̇ and q̈_r = q̈)."""
    joint = per_joint_parameters(robot, phi_std)
    torque = rnea_torques(robot, q, qd, qr_d, qr_dd, phi_std, gravity=True, geometry=geometry)
    return se.DenseMatrix([torque[i] + joint["FV"].get(i, 0) * qr_d[i] + joint["FC"].get(i, 0) * se.sign(qr_d[i])
                           + joint["IA"].get(i, 0) * qr_dd[i] for i in range(robot.n)])


def bias_forces(robot: Robot, geometry: Geometry, q: list, qd: list, phi_std: list[se.Basic]) -> se.DenseMatrix:
    """h(q, q̇, φ) = Vm(q, q̇) q̇ + G(q) + F_d q̇ + F_c sgn(q̇): the inverse dynamics at q̈ = 0, one
    Newton–Euler pass (Pinocchio's nonLinearEffects plus friction).  Vm q̇ is the same vector for every
    factorisation of the Coriolis terms (Eq. 1), so no symmetrised product is needed; the armature
    term I_a q̈ vanishes at q̈ = 0."""
    zero = [se.Integer(0)] * robot.n
    return joint_torques(robot, geometry, q, qd, qd, zero, phi_std)


def coriolis_matrix(robot: Robot, geometry: Geometry, qd: list, phi_std: list[se.Basic]) -> se.DenseMatrix:
    """The Christoffel Vm(q, q̇, φ) by one composite sweep on the link velocities at q̇: panda 1736
    operations after CSE against 2986 for one symmetrised Newton–Euler pass per column, which at -O2
    was 38 KiB of machine code, more than the 32 KiB L1 instruction cache (23 KiB now)."""
    return christoffel_coriolis_matrix(robot, phi_std, geometry.local, link_velocities(robot, geometry.local, qd))


def printed_dynamics(robot: Robot, geometry: Geometry, q: list, qd: list, qdd: list,
                     phi_std: list[se.Basic]) -> tuple[se.DenseMatrix, ...]:
    """M(q, φ) by the composite-rigid-body algorithm, Vm(q, q̇, φ) by its composite sweep (`coriolis_matrix`);
    G(q, φ) and the inverse dynamics τ(q, q̇, q̈, φ) by Newton–Euler with φ folded into the link wrenches."""
    n = robot.n
    zero = [se.Integer(0)] * n
    gravity = rnea_torques(robot, q, zero, zero, zero, phi_std, gravity=True, geometry=geometry)
    torque = joint_torques(robot, geometry, q, qd, qd, qdd, phi_std)
    mass = crba_mass_matrix(robot, phi_std, geometry.local)  # 4x fewer operations than n RNEA passes
    for i, value in per_joint_parameters(robot, phi_std)["IA"].items():  # M + diag(I_a)
        mass[i, i] = mass[i, i] + value
    return mass, coriolis_matrix(robot, geometry, list(qd), phi_std), gravity, torque


def step_terms(robot: Robot, geometry: Geometry, q: list, qd: list, qr_d: list, qr_dd: list,
               phi_std: list[se.Basic], kept_columns: list[int]) -> tuple[se.DenseMatrix, se.DenseMatrix]:
    """What the step needs of Ȳ (Eq. 19): Ȳφ for τ (Eq. 20) and Ȳᵀr, r = q̇_r − q̇, for the update (Eq. 21),
    without forming Ȳ.

    Ȳφ is the inverse dynamics with φ folded into the link wrenches (as `tau`, with q̇_r, q̈_r in
    the symmetrised recursion).  Ȳᵀr by virtual work: Ȳ_std[i, c] = J_v,k[:, i]·f_c + J_ω,k[:, i]·n_c
    for column c of link k, so (Ȳ_stdᵀ r)_c = (J_v,k r)·f_c + (J_ω,k r)·n_c: one 6-vector per link
    instead of a sum over the rows of Ȳ (most of whose entries are structural zeros), and that
    6-vector is link k's velocity at joint rates r (`link_velocities`), not a Jacobian product."""
    torque = joint_torques(robot, geometry, q, qd, qr_d, qr_dd, phi_std)
    r = se.DenseMatrix([qr_d[i] - qd[i] for i in range(robot.n)])
    gradient: list[se.Basic] = []
    motions = link_motions(robot, q, qd, qr_d, qr_dd, local=geometry.local)
    # ω_k at r = q̇_r − q̇ from the pass above (the recursion is linear in the rates): ω_r − ω, no rotations
    velocities = link_velocities(robot, geometry.local, list(r), [m.w.v_r - m.w.v for m in motions])
    for k, (motion, link, (v, w)) in enumerate(zip(motions, robot.links, velocities, strict=True)):
        for force, moment in link_wrench_columns(motion):
            gradient.append(sum((v[a] * force[a] + w[a] * moment[a] for a in range(3)), se.Integer(0)))
        per_joint = {"FV": qr_d[k], "FC": se.sign(qr_d[k]), "IA": qr_dd[k]}  # the columns of `rnea_regressor`
        gradient += [per_joint[kind] * r[k] for kind, value in joint_parameter_values(link) if value is not None]
    return torque, se.DenseMatrix([gradient[c] for c in kept_columns])
