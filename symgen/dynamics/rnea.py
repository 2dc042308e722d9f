"""Regressors by the recursive Newton–Euler equations, for the generated code.

The dynamics stage, beside `lagrange` (the Lagrangian derivation that defines the
model): the same Y_std(q, q̇, q̈) and Ȳ_std(q, q̇, q̇_r, q̈_r) (Eq. 19) columns, in the
standard parameters of `lagrange.standard_parameter_names`, built the way a numerical
library computes inverse dynamics.  The expression graph is several times smaller than
the differentiated Lagrangian (no ∂/∂q of M), which is what the printed C executes.

Ȳ with the Christoffel Vm.  Vm(q, q̇)·q̇_r is the unique symmetric bilinear form B(q̇, q̇_r)
with B(v, v) = the velocity terms of the inverse dynamics at velocity v (Christoffel
symbols are symmetric in their two velocity indices).  The recursion below is quadratic in
the velocities only through products of two angular-velocity-like factors; replacing
every such product x(v)·y(v) by ½[x(v)·y(v_r) + x(v_r)·y(v)] makes the result symmetric
bilinear in (q̇, q̇_r) and leaves its diagonal unchanged, hence equal to M q̈_r + Vm q̇_r + G.
(A one-sided product, as in the Slotine–Li recursion, would give another, non-Christoffel C.)

May import: description, kinematics, the modules of its own package.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import symengine as se

from ..description import Robot
from ..kinematics import base_pose, joint_parts, local_transforms
from .lagrange import joint_parameter_count, joint_parameter_values, link_jacobians

Vector = se.DenseMatrix
# (kind, link index, force, moment) -> the wrench to use in their place (`joint_torques`)
WrenchNamer = Callable[[str, int, Vector, Vector], tuple[Vector, Vector]]


def _cross(a: Vector, b: Vector) -> Vector:
    return se.DenseMatrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class Pair:
    """A velocity-like vector from q̇ and its twin from q̇_r; one object when they coincide (Y)."""

    def __init__(self, v: Vector, v_r: Vector | None = None) -> None:
        self.v = v
        self.v_r = v if v_r is None else v_r

    @property
    def same(self) -> bool:
        return self.v is self.v_r

    def map(self, f: Callable[[Vector], Vector]) -> Pair:
        """f applied to both (a linear map: rotation, cross product with a constant)."""
        return Pair(f(self.v)) if self.same else Pair(f(self.v), f(self.v_r))

    def plus(self, dv: Vector, dv_r: Vector) -> Pair:
        return Pair(self.v + dv) if self.same and dv is dv_r else Pair(self.v + dv, self.v_r + dv_r)


def product(x: Pair, y: Pair, op: Callable[[Vector, Vector], Vector]) -> Vector:
    """The symmetrised bilinear term ½[op(x, y_r) + op(x_r, y)]; op(x, y) when both pairs coincide."""
    if x.same and y.same:
        return op(x.v, y.v)
    return (op(x.v, y.v_r) + op(x.v_r, y.v)) / 2


@dataclass(frozen=True)
class LinkMotion:
    """Of link frame i, in frame i: ω (pair), ω̇ and the origin's acceleration (gravity as −g)."""

    w: Pair
    w_dot: Vector
    a: Vector


@dataclass(frozen=True)
class Geometry:
    """What depends on q only, shared by every recursion at the same q: the DH transforms and,
    per link k, the Jacobians of its origin velocity and angular velocity in frame k."""

    local: list
    jacobians: list[tuple[se.DenseMatrix, se.DenseMatrix]]


def link_geometry(robot: Robot, q: list, local: list | None = None) -> Geometry:
    """The geometry at q; ``local`` (the joint transforms) when the caller has them already."""
    local = local if local is not None else local_transforms(robot, q)
    return Geometry(local, [link_jacobians(robot, local, k) for k in range(robot.n)])


def link_motions(robot: Robot, q: list, qd: list, qr_d: list, qr_dd: list,
                 gravity: bool = True, local: list | None = None) -> list[LinkMotion]:
    """Forward recursion, base to tip (pass qr_d is qd for the plain regressor Y)."""
    same = qr_d is qd
    motions = []
    w, w_dot, a = Pair(se.zeros(3, 1)), se.zeros(3, 1), _base_acceleration(robot, gravity)
    local = local if local is not None else local_transforms(robot, q)
    for joint, (rot, pos), qdi, qdri, qddi in zip(robot.joints, local, qd, qr_d, qr_dd, strict=True):
        parts = joint_parts(joint)
        # joint i's axis is fixed in frame i−1 (A = I, standard DH) or in frame i (B = I): one
        # recursion, with the joint's motion added on the side where its axis is constant
        step = _standard_step if parts.axis_in_parent else _modified_step
        u = parts.axis
        z = Pair(u * qdi) if same else Pair(u * qdi, u * qdri)
        w, w_dot, a = step(joint.type == "revolute", rot, pos, w, w_dot, a, z, u * qddi)
        motions.append(LinkMotion(w, w_dot, a))
    return motions


def link_velocities(robot: Robot, local: list, rates: list,
                    angular: list[Vector] | None = None) -> list[tuple[Vector, Vector]]:
    """(v_k, ω_k) of every link for the joint rates ``rates``: the velocity of o_k and the angular
    velocity, in frame k; J_v,k·rates and J_ω,k·rates by the forward recursion (O(n) vector steps).
    ``angular``: the ω_k when the caller has them already (the recursion is linear in the rates, so the
    step's ω at q̇_r − q̇ is ω(q̇_r) − ω(q̇) of its Newton–Euler pass): then only v_k is recursed."""
    v, w, velocities = se.zeros(3, 1), se.zeros(3, 1), []
    for k, (joint, (rot, pos), rate) in enumerate(zip(robot.joints, local, rates, strict=True)):
        parts, revolute = joint_parts(joint), joint.type == "revolute"
        motion = parts.axis * rate
        if parts.axis_in_parent and revolute:  # turns about its axis through o_{k−1}, fixed in frame k−1
            w = w + motion
        v = v + _cross(w, pos)
        if parts.axis_in_parent and not revolute:
            v = v + motion
        rt = rot.T
        v = rt * v
        if angular is not None:
            w = angular[k]
        else:
            w = rt * w
            if not parts.axis_in_parent and revolute:  # axis fixed in frame k, through o_k
                w = w + motion
        if not parts.axis_in_parent and not revolute:
            v = v + motion
        velocities.append((v, w))
    return velocities


def _base_acceleration(robot: Robot, gravity: bool) -> Vector:
    """−g in the base frame (gravity is given in the world frame; the base may be placed in it)."""
    if not gravity:
        return se.zeros(3, 1)
    g = se.DenseMatrix(list(robot.gravity))
    if robot.base is not None:
        g = base_pose(robot)[0].T * g
    return -g


def _standard_step(revolute: bool, rot: se.DenseMatrix, pos: Vector, w: Pair, w_dot: Vector, a: Vector,
                   z: Pair, z_dd: Vector) -> tuple[Pair, Vector, Vector]:
    """Axis in the parent frame (standard DH): joint i turns about (slides along) its axis through
    o_{i−1}, fixed in frame i−1; o_i moves with link i.  Everything in frame i−1 first, then rotated
    into frame i (z = axis · q̇_i)."""
    if revolute:
        w_body = w.plus(z.v, z.v_r)
        w_dot_body = w_dot + z_dd + product(w, z, _cross)
        a_new = a + _cross(w_dot_body, pos) + product(w_body, w_body.map(lambda v: _cross(v, pos)), _cross)
    else:
        w_body, w_dot_body = w, w_dot
        a_new = (a + _cross(w_dot, pos) + product(w, w.map(lambda v: _cross(v, pos)), _cross)
                 + 2 * product(w, z, _cross) + z_dd)
    rt = rot.T
    return w_body.map(lambda v: rt * v), rt * w_dot_body, rt * a_new


def _modified_step(revolute: bool, rot: se.DenseMatrix, pos: Vector, w: Pair, w_dot: Vector, a: Vector,
                   z: Pair, z_dd: Vector) -> tuple[Pair, Vector, Vector]:
    """Axis in the child frame (modified DH, URDF): o_i is fixed in link i−1 (moves with q_i along
    the axis for a prismatic joint); joint i turns about (slides along) its axis, fixed in frame i."""
    rt = rot.T
    a_origin = rt * (a + _cross(w_dot, pos) + product(w, w.map(lambda v: _cross(v, pos)), _cross))
    w_in, w_dot_in = w.map(lambda v: rt * v), rt * w_dot
    coriolis = product(w_in, z, _cross)
    if revolute:
        return w_in.plus(z.v, z.v_r), w_dot_in + z_dd + coriolis, a_origin
    return w_in, w_dot_in, a_origin + 2 * coriolis + z_dd


def _inertia_columns(w: Vector) -> se.DenseMatrix:
    """L(ω) with I_o ω = L(ω)·(XX, XY, XZ, YY, YZ, ZZ)."""
    return se.DenseMatrix([[w[0], w[1], w[2], 0, 0, 0], [0, w[0], 0, w[1], w[2], 0], [0, 0, w[0], 0, w[1], w[2]]])


def link_wrench_columns(motion: LinkMotion) -> list[tuple[Vector, Vector]]:
    """Force and moment about o_i (frame i) per unit standard parameter, in the order of lagrange.PARAMETER_KINDS.

    f = m a + ω̇ × h + ω × (ω × h),   n = I_o ω̇ + ω × (I_o ω) + h × a.
    """
    zero = se.zeros(3, 1)
    columns = [(motion.a, zero)]  # mass
    for k in range(3):  # first moments h = e_k
        e = se.zeros(3, 1)
        e[k] = 1
        force = _cross(motion.w_dot, e) + product(motion.w, motion.w.map(lambda v, e=e: _cross(v, e)), _cross)
        columns.append((force, _cross(e, motion.a)))
    inertia_dot = _inertia_columns(motion.w_dot)
    gyro = product(motion.w, motion.w.map(_inertia_columns), _cross_columns)
    for k in range(6):  # XX, XY, XZ, YY, YZ, ZZ
        columns.append((zero, inertia_dot[:, k] + gyro[:, k]))
    return columns


def _cross_columns(w: Vector, matrix: se.DenseMatrix) -> se.DenseMatrix:
    """ω × (each column of matrix)."""
    crossed = [_cross(w, matrix[:, k]) for k in range(matrix.cols)]
    return se.DenseMatrix(3, matrix.cols, [crossed[k][r] for r in range(3) for k in range(matrix.cols)])


def rnea_regressor(robot: Robot, q: list, qd: list, qr_d: list, qr_dd: list,
                   geometry: Geometry | None = None, motions: list[LinkMotion] | None = None) -> se.DenseMatrix:
    """Ȳ_std(q, q̇, q̇_r, q̈_r), n × (standard parameters); Y_std when qr_d is qd and qr_dd is q̈.

    τ_i = Σ_{k ≥ i} J_v,k[:, i]·f_k + J_ω,k[:, i]·n_k (virtual work; Jacobians in frame k),
    plus the per-joint columns where modelled: F_V,i q̇_r,i, F_C,i sgn(q̇_r,i) (sgn(0) = 0; at the
    reference velocity in Ȳ, so q̇ in Y; docs/gains.md) and the armature I_a,i q̈_r,i (q̈_i in Y).
    ``motions``: the forward recursion at these rates when the caller has it (or a form of it: the
    code generator passes symbols standing for its entries, `printed_model.Atoms`).
    """
    n = robot.n
    geometry = geometry or link_geometry(robot, q)
    columns: list[list[se.Basic]] = []
    motions = motions if motions is not None else link_motions(robot, q, qd, qr_d, qr_dd, local=geometry.local)
    for k, (motion, link, (jv, jw)) in enumerate(zip(motions, robot.links, geometry.jacobians, strict=True)):
        for force, moment in link_wrench_columns(motion):
            columns.append([(jv[:, i].T * force)[0, 0] + (jw[:, i].T * moment)[0, 0] if i <= k else se.Integer(0)
                            for i in range(n)])
        per_joint = {"FV": qr_d[k], "FC": se.sign(qr_d[k]), "IA": qr_dd[k]}
        for kind, value in joint_parameter_values(link):
            if value is not None:
                columns.append([per_joint[kind] if i == k else se.Integer(0) for i in range(n)])
    return _from_columns(columns, n)


def rnea_torques(robot: Robot, q: list, qd: list, qr_d: list, qr_dd: list, phi_std: list,
                 gravity: bool = True, geometry: Geometry | None = None,
                 motions: list[LinkMotion] | None = None, name: WrenchNamer | None = None) -> se.DenseMatrix:
    """Ȳ_std(q, q̇, q̇_r, q̈_r)·φ_std without friction, with the parameters folded into each link's
    wrench before it is projected (what an inverse-dynamics routine does): far fewer operations
    than the regressor times φ when several such evaluations are needed.  ``motions`` as in
    `rnea_regressor` (the forward recursion with this ``gravity``); ``name`` as in `joint_torques`,
    also given each link's own wrench ("f", k)."""
    geometry = geometry or link_geometry(robot, q)
    wrenches, offset = [], 0
    motions = motions if motions is not None else link_motions(robot, q, qd, qr_d, qr_dd, gravity, geometry.local)
    for motion, link in zip(motions, robot.links, strict=True):
        force, moment = se.zeros(3, 1), se.zeros(3, 1)
        for value, (f, m) in zip(phi_std[offset:offset + 10], link_wrench_columns(motion), strict=True):
            if value != 0:
                force, moment = force + f * value, moment + m * value
        offset += 10 + joint_parameter_count(link)
        wrenches.append(name("f", len(wrenches), force, moment) if name else (force, moment))
    return joint_torques(robot, geometry.local, wrenches, name)


def joint_torques(robot: Robot, local: list, wrenches: list[tuple[Vector, Vector]],
                  name: WrenchNamer | None = None) -> se.DenseMatrix:
    """τ from the link wrenches (force, moment about o_k, frame k) by the backward recursion: the
    wrench of links k…n is carried into frame k−1 (F' = R F, N' = R N + p × F') and projected on
    joint k's axis in its axis frame.  The same τ_i = Σ_k J_v,k[:, i]·f_k + J_ω,k[:, i]·n_k as the
    Jacobians give, in O(n) vector steps instead of O(n²) dot products (each R is an exact
    rotation about one axis, each p mostly one number: a step is about 25 operations).  ``name``, if
    given, replaces each carried wrench ("F", k) by what it returns (symbols standing for it)."""
    n = robot.n
    torque: list[se.Basic] = [se.Integer(0)] * n
    force, moment = se.zeros(3, 1), se.zeros(3, 1)
    for k in range(n - 1, -1, -1):
        force, moment = force + wrenches[k][0], moment + wrenches[k][1]
        parts = joint_parts(robot.joints[k])
        if not parts.axis_in_parent:  # axis frame k
            torque[k] = _along_axis(robot.joints[k].type, parts.axis, force, moment)
        rot, pos = local[k]
        force = rot * force
        moment = rot * moment + _cross(pos, force)
        if name:
            force, moment = name("F", k, force, moment)
        if parts.axis_in_parent:  # axis frame k − 1
            torque[k] = _along_axis(robot.joints[k].type, parts.axis, force, moment)
    return se.DenseMatrix(torque)


def _along_axis(kind: str, axis: Vector, force: Vector, moment: Vector) -> se.Basic:
    """The generalised force of a revolute (moment) or prismatic (force) joint along its unit axis."""
    carried = moment if kind == "revolute" else force
    return sum((axis[a] * carried[a] for a in range(3) if axis[a] != 0), se.Integer(0))


def _from_columns(columns: list, rows: int) -> se.DenseMatrix:
    return se.DenseMatrix(rows, len(columns), [columns[c][r] for r in range(rows) for c in range(len(columns))])
