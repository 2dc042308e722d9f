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

from dataclasses import dataclass, field

import symengine as se

from ..description import Robot
from .crba import christoffel_coriolis_matrix, crba_mass_matrix
from .lagrange import PARAMETER_KINDS, joint_parameter_values
from .rnea import (
    Geometry,
    LinkMotion,
    Pair,
    WrenchNamer,
    link_motions,
    link_velocities,
    link_wrench_columns,
    rnea_regressor,
    rnea_torques,
)

# Entries this small (tree nodes) stay inline in `Atoms`: the first links' quantities, so SymEngine
# still merges signs and powers there.  With 150 no kernel of a shipped arm prints more than one
# operation more than without atoms (planar3's step_dynamics 171 -> 172; panda's 1194 -> 1193), iCub's
# under 1 % more.  The count moves by a few operations with the value (the order of the CSE's terms):
# 100 gave planar3_drive's step_dynamics +2.1 %, 15 panda's +1.3 %, none inline panda's +4.8 %.
INLINE_NODES = 150


def _tree_size_at_most(expr: se.Basic, limit: int) -> bool:
    """Whether ``expr`` written out as a tree has at most ``limit`` nodes (stops after ``limit``)."""
    stack, count = [expr], 0
    while stack:
        count += 1
        if count > limit:
            return False
        stack.extend(stack.pop().args)
    return True


@dataclass
class Atoms:
    """Symbols standing for shared inner quantities (a link's ω, ω̇, a and velocity; a Jacobian entry)
    while a printed quantity is built from them, and what each stands for.

    Built from the expressions themselves, Ȳ's wrench columns are products of two different deep sums
    (Eq. 19's ½[ω × I ω_r + ω_r × I ω]), and SymEngine's CSE over them grows about 2.5 times per link
    (a 10-joint arm with float frames: Ȳ 48 s, the step's Ȳφ and Ȳᵀr 17 s; Y, whose products are
    squares of one sum, 0.1 s).  Built from the symbols, the same entries are short sums of products of
    symbols, and the code generator converts the symbols' definitions with them in one CSE
    (`casadi_graph.to_casadi`): well under a second, for the same printed code within 1.5 %."""

    definitions: dict[se.Symbol, se.Basic] = field(default_factory=dict)

    def entry(self, value: se.Basic, name: str) -> se.Basic:
        """A symbol for ``value`` times its numeric factor (-x: -symbol, so that signs and numbers still
        meet); a small ``value`` (at most `INLINE_NODES` as a tree, such as qd1 + qd2 or sin(q2)·qd1)
        stays as it is, so that SymEngine still merges it with its neighbours (sin(q2)·qd1 ·
        sin(q2)·qr_d1 = sin²(q2)·qd1·qr_d1)."""
        factor = value.args[0] if isinstance(value, se.Mul) and value.args[0].is_Number else se.Integer(1)
        rest = value / factor
        if _tree_size_at_most(rest, INLINE_NODES):
            return value
        symbol = se.Symbol(f"@{name}")  # no input or parameter name starts with @
        self.definitions[symbol] = rest
        return factor * symbol

    def matrix(self, value: se.DenseMatrix, name: str) -> se.DenseMatrix:
        return se.DenseMatrix(value.rows, value.cols, [self.entry(value[r, c], f"{name}_{r}_{c}")
                                                       for r in range(value.rows) for c in range(value.cols)])

    def motion(self, motion: LinkMotion, k: int) -> LinkMotion:
        w = motion.w
        pair = (Pair(self.matrix(w.v, f"w{k}")) if w.same
                else Pair(self.matrix(w.v, f"w{k}"), self.matrix(w.v_r, f"wr{k}")))
        return LinkMotion(pair, self.matrix(motion.w_dot, f"wd{k}"), self.matrix(motion.a, f"a{k}"))


@dataclass(frozen=True)
class Staged:
    """Printed quantities: their values, and the same built from `Atoms` (``printed``, with ``atoms``'s
    definitions), which is what the code generator converts."""

    values: list[se.DenseMatrix]
    printed: list[se.DenseMatrix]
    atoms: dict[se.Symbol, se.Basic]


def base_regressors(robot: Robot, geometry: Geometry, q: list, qd: list, qdd: list, qr_d: list, qr_dd: list,
                    kept_columns: list[int]) -> tuple[Staged, Staged]:
    """Y(q, q̇, q̈) and Ȳ(q, q̇, q̇_r, q̈_r) (Eq. 19) in the base parameters, by Newton–Euler.

    The base parameters keep one standard parameter each and fold the others into it, so
    their regressor columns are the kept standard columns (as in `parameterize`).  These
    equal `params.Y`, `params.Ybar` (verification checks it) with a far smaller graph."""
    def columns(matrix: se.DenseMatrix) -> se.DenseMatrix:
        return se.DenseMatrix(robot.n, len(kept_columns), [matrix[r, c] for r in range(robot.n) for c in kept_columns])

    def regressor(rates: list, accelerations: list) -> Staged:
        motions = link_motions(robot, q, qd, rates, accelerations, local=geometry.local)
        atoms = Atoms()
        atom_geometry = Geometry(geometry.local, [(atoms.matrix(jv, f"jv{k}"), atoms.matrix(jw, f"jw{k}"))
                                                  for k, (jv, jw) in enumerate(geometry.jacobians)])
        printed = rnea_regressor(robot, q, qd, rates, accelerations, atom_geometry,
                                 [atoms.motion(m, k) for k, m in enumerate(motions)])
        value = rnea_regressor(robot, q, qd, rates, accelerations, geometry, motions)
        return Staged([columns(value)], [columns(printed)], atoms.definitions)

    return regressor(qd, qdd), regressor(qr_d, qr_dd)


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
                  phi_std: list[se.Basic], motions: list[LinkMotion] | None = None,
                  name: WrenchNamer | None = None) -> se.DenseMatrix:
    """Ȳ_std(q, q̇, q̇_r, q̈_r)·φ_std with gravity and the per-joint terms F_V,i q̇_r,i + F_C,i sgn(q̇_r,i) +
    I_a,i q̈_r,i (the inverse dynamics τ when q̇_r = q̇ and q̈_r = q̈); ``motions``, ``name`` as in `rnea_torques`."""
    joint = per_joint_parameters(robot, phi_std)
    torque = rnea_torques(robot, q, qd, qr_d, qr_dd, phi_std, gravity=True, geometry=geometry, motions=motions,
                          name=name)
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
               phi_std: list[se.Basic], kept_columns: list[int]) -> Staged:
    """What the step needs of Ȳ (Eq. 19): Ȳφ for τ (Eq. 20) and Ȳᵀr, r = q̇_r − q̇, for the update (Eq. 21),
    without forming Ȳ.

    Ȳφ is the inverse dynamics with φ folded into the link wrenches (as `tau`, with q̇_r, q̈_r in
    the symmetrised recursion).  Ȳᵀr by virtual work: Ȳ_std[i, c] = J_v,k[:, i]·f_c + J_ω,k[:, i]·n_c
    for column c of link k, so (Ȳ_stdᵀ r)_c = (J_v,k r)·f_c + (J_ω,k r)·n_c: one 6-vector per link
    instead of a sum over the rows of Ȳ (most of whose entries are structural zeros), and that
    6-vector is link k's velocity at joint rates r (`link_velocities`), not a Jacobian product.
    Both also built from `Atoms` for the links' motions and velocities (``printed``), and for each link's
    wrench and the wrench carried back from it: SymEngine flattens f_k + R F_{k+1} into one sum over the
    links' terms, whose CSE then keeps every link's motion live until the backward recursion reads it;
    with symbols for the wrenches it is the recursion (at -O2 in `codegen.schedule`'s order, callgrind:
    panda 2245 instructions per call instead of 2302, puma560 2064 instead of 2077, planar3 312 instead
    of 308; symbols for the sums before they are carried back measured worse)."""
    r = se.DenseMatrix([qr_d[i] - qd[i] for i in range(robot.n)])
    motions = link_motions(robot, q, qd, qr_d, qr_dd, local=geometry.local)
    # ω_k at r = q̇_r − q̇ from the pass above (the recursion is linear in the rates): ω_r − ω, no rotations
    velocities = link_velocities(robot, geometry.local, list(r), [m.w.v_r - m.w.v for m in motions])
    atoms = Atoms()
    atom_motions = [atoms.motion(m, k) for k, m in enumerate(motions)]
    atom_velocities = [(atoms.matrix(v, f"v{k}"), atoms.matrix(w, f"wv{k}")) for k, (v, w) in enumerate(velocities)]

    def wrench_atoms(kind: str, k: int, force: se.DenseMatrix, moment: se.DenseMatrix) -> tuple[se.DenseMatrix, ...]:
        prefix = {"f": "fw", "F": "fc"}[kind]  # link k's own wrench, the one carried back from link k
        return atoms.matrix(force, f"{prefix}f{k}"), atoms.matrix(moment, f"{prefix}m{k}")

    def terms(motions: list[LinkMotion], velocities: list,
              name: WrenchNamer | None = None) -> list[se.DenseMatrix]:
        torque = joint_torques(robot, geometry, q, qd, qr_d, qr_dd, phi_std, motions, name)
        gradient: list[se.Basic] = []
        for k, (motion, link, (v, w)) in enumerate(zip(motions, robot.links, velocities, strict=True)):
            for force, moment in link_wrench_columns(motion):
                gradient.append(sum((v[a] * force[a] + w[a] * moment[a] for a in range(3)), se.Integer(0)))
            per_joint = {"FV": qr_d[k], "FC": se.sign(qr_d[k]), "IA": qr_dd[k]}  # the columns of `rnea_regressor`
            gradient += [per_joint[kind] * r[k] for kind, value in joint_parameter_values(link) if value is not None]
        return [torque, se.DenseMatrix([gradient[c] for c in kept_columns])]

    return Staged(terms(motions, velocities), terms(atom_motions, atom_velocities, wrench_atoms), atoms.definitions)
