"""The mass matrix by the composite-rigid-body algorithm, symbolic, for the generated code.

The dynamics stage, beside `rnea`: M(q, φ) = Σ_k J_kᵀ I_k J_k computed the
way a numerical library does it (Featherstone's CRBA, in the link frames): the composite inertia
of links i…n is accumulated tip to base, one frame change per joint; then column j of M is the
spatial force F_j = I^c_j S_j carried back to every ancestor i and projected on its motion
subspace, M_ij = S_iᵀ F_j.  `tests/oracles.rnea_mass_matrix` (one Newton–Euler pass per column) computes the
same matrix with several times more operations.

On the base parameters many standard parameters are exact zeros (on panda every link's mass, MZ
and YY): SymEngine drops the terms they multiply, so the composite inertia needs no mass shift
where the mass is zero, and the exact 0/±1 of the DH α rotations stay exact.  Only the upper
triangle of each symmetric 3×3 is formed; the lower one mirrors it.

The Christoffel Vm comes from the same composites (`christoffel_coriolis_matrix`): with the composite
inertia's rate and momentum, one tip-to-base sweep and three spatial forces per column carried back,
instead of one Newton–Euler pass per column.

The joint's motion enters only through `joint_axis` (the unit axis in the frame it is fixed in)
and `motion_subspace` (that axis seen from the link frame's origin).

May import: description, kinematics, the modules of its own package.
"""

from __future__ import annotations

from dataclasses import dataclass

import symengine as se

from ..description import Robot
from ..kinematics import joint_parts
from .lagrange import PARAMETER_KINDS, joint_parameter_count

Vector = se.DenseMatrix


def _cross(a: Vector, b: Vector) -> Vector:
    return se.DenseMatrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _dot(a: Vector, b: Vector) -> se.Basic:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _symmetric(entries: dict[tuple[int, int], se.Basic]) -> se.DenseMatrix:
    """The 3×3 symmetric matrix from its upper triangle {(r, c): value, r ≤ c}."""
    return se.DenseMatrix(3, 3, [entries[(min(r, c), max(r, c))] for r in range(3) for c in range(3)])


@dataclass(frozen=True)
class SpatialInertia:
    """Of a body about the origin of the frame it is expressed in: mass m, first moment h = m c,
    rotational inertia I_o about the origin (symmetric)."""

    m: se.Basic
    h: Vector
    inertia: se.DenseMatrix

    def __add__(self, other: SpatialInertia) -> SpatialInertia:
        return SpatialInertia(self.m + other.m, self.h + other.h, _symmetric(
            {(r, c): self.inertia[r, c] + other.inertia[r, c] for r in range(3) for c in range(r, 3)}))

    def times(self, angular: Vector, linear: Vector) -> tuple[Vector, Vector]:
        """The momentum (moment about the origin, force) of the motion (ω, v of the origin):
        n = I_o ω + h × v,  f = m v + ω × h."""
        return self.inertia * angular + _cross(self.h, linear), linear * self.m + _cross(angular, self.h)

    def to_parent(self, rot: se.DenseMatrix, pos: Vector) -> SpatialInertia:
        """The same body in the parent frame, where this frame has axes ``rot`` and origin ``pos``:
        h' = R h + m p,  I' = R I Rᵀ − m [p]×² − [p]×[Rh]× − [Rh]×[p]×."""
        h_rot = rot * self.h
        rotated = rot * self.inertia
        entries = {}
        for r in range(3):
            for c in range(r, 3):
                value = sum((rotated[r, k] * rot[c, k] for k in range(3)), se.Integer(0))
                # −[a]×[b]× − [b]×[a]× = 2(a·b) 1 − a bᵀ − b aᵀ (symmetric), and −[p]×² = |p|² 1 − p pᵀ
                shift = -(pos[r] * h_rot[c] + h_rot[r] * pos[c]) - self.m * pos[r] * pos[c]
                if r == c:
                    shift += 2 * _dot(pos, h_rot) + self.m * _dot(pos, pos)
                entries[(r, c)] = value + shift
        return SpatialInertia(self.m, h_rot + pos * self.m, _symmetric(entries))


def link_inertias(robot: Robot, phi_std: list) -> list[SpatialInertia]:
    """Every link's spatial inertia in its own frame, from φ_std (the order of
    `lagrange.standard_parameter_names`: ten per link, then that joint's FV/FC/IA)."""
    inertias, offset = [], 0
    for link in robot.links:
        values = dict(zip(PARAMETER_KINDS, phi_std[offset:offset + 10], strict=True))
        inertias.append(SpatialInertia(values["M"], se.DenseMatrix([values["MX"], values["MY"], values["MZ"]]),
                                       _symmetric({(0, 0): values["XX"], (0, 1): values["XY"], (0, 2): values["XZ"],
                                                   (1, 1): values["YY"], (1, 2): values["YZ"], (2, 2): values["ZZ"]})))
        offset += 10 + joint_parameter_count(link)
    return inertias


def joint_axis(robot: Robot, i: int) -> Vector:
    """Joint i's exact unit axis in the frame it moves in (the joint's own sign folded in; DH: z)."""
    return se.DenseMatrix(list(robot.joints[i].axis))


def motion_subspace(robot: Robot, i: int, local: list) -> tuple[Vector, Vector]:
    """S_i: (ω, velocity of the origin of frame i) per unit q̇_i, in frame i.

    A joint is T = A·M(q)·B (`kinematics.joint_transform`).  Without B (modified DH, URDF frames)
    link frame i is the moving frame itself: the axis passes through its origin.  With B
    (standard DH: Tx(a)Rx(α)) the axis passes through the origin of frame i−1, at −Rᵀp in frame i."""
    axis = joint_axis(robot, i)
    revolute = robot.joints[i].type == "revolute"
    zero = se.zeros(3, 1)
    parts = joint_parts(robot.joints[i])
    if parts.tail is None:
        return (axis, zero) if revolute else (zero, axis)
    rot, _ = local[i]
    axis_i = rot.T * axis
    if not revolute:
        return zero, axis_i
    # Rᵀp = B_rotᵀ B_trans: constant (T = M(q)·B, a rotation M moves no point of its axis).  Formed
    # as rot.T * pos it would be (a cos²q + a sin²q, ...), which SymEngine does not reduce.
    tail_rot, tail_pos = parts.tail
    return axis_i, _cross(axis_i, tail_rot.T * tail_pos)


def crba_mass_matrix(robot: Robot, phi_std: list, local: list) -> se.DenseMatrix:
    """M(q) (without the armature) of the links' inertias φ_std, on the joint transforms ``local``."""
    n = robot.n
    composite = link_inertias(robot, phi_std)
    for j in range(n - 2, -1, -1):  # I^c_j = I_j + (I^c_{j+1} in frame j)
        composite[j] = composite[j] + composite[j + 1].to_parent(*local[j + 1])
    subspaces = [motion_subspace(robot, i, local) for i in range(n)]
    mass = se.zeros(n, n)
    for j in range(n):
        moment, force = composite[j].times(*subspaces[j])
        for i in range(j, -1, -1):
            if i < j:  # carry F from frame i+1 to frame i
                moment, force = _carry(moment, force, *local[i + 1])
            angular, linear = subspaces[i]
            mass[i, j] = _dot(angular, moment) + _dot(linear, force)
            mass[j, i] = mass[i, j]
    return mass


# -- the Christoffel Coriolis matrix from composite quantities -------------------------------------
def _carry(moment: Vector, force: Vector, rot: se.DenseMatrix, pos: Vector) -> tuple[Vector, Vector]:
    """A spatial force (moment about the origin, force) from frame i+1 to frame i: f' = R f, n' = R n + p × f'."""
    force = rot * force
    return rot * moment + _cross(pos, force), force


def _motion_cross(w: Vector, u: Vector, s: tuple[Vector, Vector]) -> tuple[Vector, Vector]:
    """The spatial motion cross product (ω, u) × (s_ω, s_u) = (ω × s_ω, u × s_ω + ω × s_u)."""
    return _cross(w, s[0]), _cross(u, s[0]) + _cross(w, s[1])


def _force_cross(s: tuple[Vector, Vector], moment: Vector, force: Vector) -> tuple[Vector, Vector]:
    """The spatial cross product of a motion with a force, s ×* (n, f) = (s_ω × n + s_u × f, s_ω × f)."""
    return _cross(s[0], moment) + _cross(s[1], force), _cross(s[0], force)


def _pair(s: tuple[Vector, Vector], moment: Vector, force: Vector) -> se.Basic:
    """A motion paired with a force: s_ω·n + s_u·f."""
    return _dot(s[0], moment) + _dot(s[1], force)


def inertia_rate(inertia: SpatialInertia, w: Vector, u: Vector) -> SpatialInertia:
    """d/dt of a body's spatial inertia moving at (ω, u of the origin), in the body's frame:
    v×* I − I v×, again a spatial inertia (of mass 0): ḣ = ω × h + m u,
    İ_o = ω× I_o − I_o ω× + 2(u·h) 1 − u hᵀ − h uᵀ."""
    h, io = inertia.h, inertia.inertia
    skew = se.DenseMatrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    left = skew * io
    entries = {}
    for r in range(3):
        for c in range(r, 3):
            value = left[r, c] + left[c, r] - u[r] * h[c] - h[r] * u[c]  # I_o ω× = −(ω× I_o)ᵀ
            entries[(r, c)] = value + 2 * _dot(u, h) if r == c else value
    return SpatialInertia(se.Integer(0), _cross(w, h) + u * inertia.m, _symmetric(entries))


def christoffel_coriolis_matrix(robot: Robot, phi_std: list, local: list,
                                velocities: list[tuple[Vector, Vector]]) -> se.DenseMatrix:
    """Vm(q, q̇) from composite quantities, one CRBA-like sweep (the Christoffel-consistent factorisation
    C = Σ_k J_kᵀ(I_k J̇_k + B_k J_k), B = ½[v×*I − I v× + (I v)×̄*], of Echeandia and Wensing, 2021).

    With the composite inertia I^c_a, its rate İ^c_a and momentum h^c_a of links a…n (frame a), and
    Ṡ_b = v_b × S_b: Vm_ab = S_aᵀ(I^c_m Ṡ_b + ½ İ^c_m S_b + ½ S_b ×* h^c_m), m = max(a, b).  For a ≥ b
    that is F_a·Ṡ_b + S_b·K_a with F_a = I^c_a S_a, K_a = ½(İ^c_a S_a − S_a ×* h^c_a) carried to frame b;
    for a < b it is S_a·g_b, g_b = I^c_b Ṡ_b + ½ İ^c_b S_b + ½ S_b ×* h^c_b carried to frame a.
    ``velocities`` are (v_o, ω) of every link at q̇ (`rnea.link_velocities`)."""
    n = robot.n
    inertias = link_inertias(robot, phi_std)
    composite = list(inertias)
    rates = [inertia_rate(inertia, w, v) for inertia, (v, w) in zip(inertias, velocities, strict=True)]
    momenta = [inertia.times(w, v) for inertia, (v, w) in zip(inertias, velocities, strict=True)]
    for j in range(n - 2, -1, -1):  # composites of links j…n in frame j
        composite[j] = composite[j] + composite[j + 1].to_parent(*local[j + 1])
        rates[j] = rates[j] + rates[j + 1].to_parent(*local[j + 1])
        carried = _carry(*momenta[j + 1], *local[j + 1])
        momenta[j] = (momenta[j][0] + carried[0], momenta[j][1] + carried[1])
    subspaces = [motion_subspace(robot, i, local) for i in range(n)]
    rates_of_axes = [_motion_cross(w, v, s) for (v, w), s in zip(velocities, subspaces, strict=True)]
    half = se.Rational(1, 2)
    coriolis = se.zeros(n, n)
    for a in range(n):
        s = subspaces[a]
        f_moment, f_force = composite[a].times(*s)
        r_moment, r_force = rates[a].times(*s)
        x_moment, x_force = _force_cross(s, *momenta[a])
        k_moment, k_force = (r_moment - x_moment) * half, (r_force - x_force) * half
        s_dot = rates_of_axes[a]
        g_moment, g_force = composite[a].times(*s_dot)
        g_moment, g_force = g_moment + (r_moment + x_moment) * half, g_force + (r_force + x_force) * half
        for b in range(a, -1, -1):
            if b < a:
                f_moment, f_force = _carry(f_moment, f_force, *local[b + 1])
                k_moment, k_force = _carry(k_moment, k_force, *local[b + 1])
                g_moment, g_force = _carry(g_moment, g_force, *local[b + 1])
                coriolis[b, a] = _pair(subspaces[b], g_moment, g_force)
            coriolis[a, b] = _pair(rates_of_axes[b], f_moment, f_force) + _pair(subspaces[b], k_moment, k_force)
    return coriolis
