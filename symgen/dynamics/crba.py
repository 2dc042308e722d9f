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
            if i < j:  # carry F from frame i+1 to frame i: f' = R f, n' = R n + p × f'
                rot, pos = local[i + 1]
                force = rot * force
                moment = rot * moment + _cross(pos, force)
            angular, linear = subspaces[i]
            mass[i, j] = _dot(angular, moment) + _dot(linear, force)
            mass[j, i] = mass[i, j]
    return mass
