"""Kinematics: link frames, the extended task x̄ (Eq. 10), J̄ (Eq. 12) and its time derivative.

Second stage of the flow: takes a :class:`~symgen.description.Robot`, returns SymEngine
matrices in the joint symbols; imports only SymEngine and the description.  Every joint, DH row
or general joint frame (URDF), goes through one path: T_i = A_i · M(q_i) · B_i with constant
A_i, B_i and the motion M about (along) an exact unit axis (:func:`joint_parts`); DH is the
case axis = z with A = I (standard) or B = I (modified).  Trigonometric functions of a joint
angle appear only as sin(q_i) and cos(q_i): a constant offset is expanded with exact cos/sin
of the offset (cos(q + pi/2) -> -sin(q)), which keeps every later stage free of spurious terms.

May import: description.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import symengine as se

from .description import TASK_EULER, TASK_POINT, TASK_ROTATION, Joint, Placement, Robot, compose_placements


@dataclass(frozen=True)
class Frames:
    """Link frames in the world frame: link i is rigidly attached to frame i."""

    rotations: list[se.DenseMatrix]  # R_i, 3x3
    origins: list[se.DenseMatrix]  # o_i, 3x1
    axes: list[se.DenseMatrix]  # the axis of joint i in the world frame, 3x1
    axis_points: list[se.DenseMatrix]  # a point on joint i's axis, world frame, 3x1


Pose = tuple[se.DenseMatrix, se.DenseMatrix]  # (rotation, translation)


@dataclass(frozen=True)
class JointParts:
    """T(q) = A · M(q) · B of one joint (see :class:`~symgen.description.Joint`); A or B is None
    for the identity.  The axis frame (the joint's axis ``axis`` through its origin) is the frame
    before the motion when A is the identity (standard DH: frame i−1), else the frame after it."""

    head: Pose | None
    axis: se.DenseMatrix  # exact unit vector, 3x1
    tail: Pose | None

    @property
    def axis_in_parent(self) -> bool:
        return self.head is None


def _rot_trans(c: se.Basic, s: se.Basic, axis: str) -> se.DenseMatrix:
    if axis == "z":
        return se.DenseMatrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    if axis == "y":
        return se.DenseMatrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return se.DenseMatrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def _offset_trig(q: se.Basic, offset: se.Basic) -> tuple[se.Basic, se.Basic]:
    """cos and sin of q + offset, expanded so only sin(q), cos(q) appear."""
    co, so = se.cos(offset), se.sin(offset)
    return se.cos(q) * co - se.sin(q) * so, se.sin(q) * co + se.cos(q) * so


def compose(first: Pose, second: Pose) -> Pose:
    """The pose ``second`` expressed after ``first``: (R1 R2, p1 + R1 p2)."""
    return first[0] * second[0], first[1] + first[0] * second[1]


def _basis_index(axis: se.DenseMatrix) -> tuple[int, int] | None:
    """(k, ±1) when ``axis`` is ±e_k, else None."""
    entries = list(axis)
    nonzero = [k for k, v in enumerate(entries) if v != 0]
    if len(nonzero) == 1 and entries[nonzero[0]] in (1, -1):
        return nonzero[0], int(entries[nonzero[0]])
    return None


def along(rotation: se.DenseMatrix, axis: se.DenseMatrix) -> se.DenseMatrix:
    """rotation · axis, read off a column when the axis is a basis vector (z: column 2, as in DH)."""
    basis = _basis_index(axis)
    if basis is None:
        return rotation * axis
    k, sign = basis
    return rotation[:, k] if sign == 1 else -rotation[:, k]


def axis_rotation(axis: se.DenseMatrix, c: se.Basic, s: se.Basic) -> se.DenseMatrix:
    """Rotation by the angle with cosine c and sine s about the unit ``axis`` (Rodrigues:
    c·E + s·[u]× + (1 − c)·u uᵀ); exactly Rz for axis e_z."""
    if list(axis) == [0, 0, 1]:
        return _rot_trans(c, s, "z")
    ux, uy, uz = axis
    skew = se.DenseMatrix([[0, -uz, uy], [uz, 0, -ux], [-uy, ux, 0]])
    return c * se.eye(3) + s * skew + (1 - c) * (axis * axis.T)


def joint_parts(joint: Joint) -> JointParts:
    """A, axis and B of one joint from its description."""
    axis = se.DenseMatrix(list(joint.axis))
    if joint.form == "standard":
        ca, sa = se.cos(joint.alpha), se.sin(joint.alpha)
        return JointParts(None, axis, (_rot_trans(ca, sa, "x"), se.DenseMatrix([joint.a, 0, 0])))
    if joint.form == "modified":
        ca, sa = se.cos(joint.alpha), se.sin(joint.alpha)
        return JointParts((_rot_trans(ca, sa, "x"), se.DenseMatrix([joint.a, 0, 0])), axis, None)
    return JointParts(compose_placements(joint.origin), axis, None)


def placement_pose(placement: Placement) -> Pose:
    return placement.rotation(), se.DenseMatrix(list(placement.xyz))


def motion(joint: Joint, axis: se.DenseMatrix, q: se.Basic) -> Pose:
    """M(q): the turn by θ (+ q) about the axis and the slide by d (+ q) along it."""
    if joint.type == "revolute":
        ct, st = _offset_trig(q, joint.theta)
        d = joint.d
    else:
        ct, st = se.cos(joint.theta), se.sin(joint.theta)
        d = joint.d + q
    return axis_rotation(axis, ct, st), axis * d


def joint_transform(joint: Joint, q: se.Basic) -> Pose:
    """Rotation and translation of T(q) = A · M(q) · B."""
    parts = joint_parts(joint)
    pose = motion(joint, parts.axis, q)
    if parts.tail is not None:
        pose = compose(pose, parts.tail)
    if parts.head is not None:
        pose = compose(parts.head, pose)
    return pose


def base_pose(robot: Robot) -> Pose:
    """The base frame in the world frame (identity when the file gives no `base`)."""
    if robot.base is None:
        return se.eye(3), se.zeros(3, 1)
    return placement_pose(robot.base)


def link_frames(robot: Robot, q: list[se.Symbol], local: list | None = None) -> Frames:
    """Forward kinematics of every link frame, base to tip (``local``: the joint transforms, when
    the caller has them already)."""
    local = local if local is not None else local_transforms(robot, q)
    rot, pos = base_pose(robot)
    rotations, origins, axes, points = [], [], [], []
    for joint, (local_rot, local_pos) in zip(robot.joints, local, strict=True):
        parts = joint_parts(joint)
        if parts.axis_in_parent:  # the axis is fixed in frame i-1 (standard DH)
            axes.append(along(rot, parts.axis))
            points.append(pos)
        pos = pos + rot * local_pos
        rot = rot * local_rot
        if not parts.axis_in_parent:  # the axis is fixed in frame i
            axes.append(along(rot, parts.axis))
            points.append(pos)
        rotations.append(rot)
        origins.append(pos)
    return Frames(rotations, origins, axes, points)


def local_transforms(robot: Robot, q: list[se.Symbol]) -> list[Pose]:
    """The transform of every joint (rotation, translation), base to tip."""
    return [joint_transform(joint, qi) for joint, qi in zip(robot.joints, q, strict=True)]


def axes_seen_from_link(robot: Robot, local: list, i: int) -> list[Pose]:
    """For link i, the pose (R, p) of link frame i in each joint j ≤ i's axis frame.

    The axis frame of joint j has joint j's axis through its origin: frame j−1 for standard DH,
    frame j otherwise (:class:`JointParts`).  Working in these relative poses keeps link-frame
    quantities free of the joints below j (no R_iᵀ R_i products to cancel).
    """
    rot, pos = se.eye(3), se.zeros(3, 1)
    poses = [None] * (i + 1)
    for j in range(i, -1, -1):
        in_parent = joint_parts(robot.joints[j]).axis_in_parent
        if in_parent:  # frame j−1 ← frame i is A_j ⋯ A_i
            rot, pos = local[j][0] * rot, local[j][1] + local[j][0] * pos
        poses[j] = (rot, pos)
        if not in_parent:  # frame j ← frame i is A_{j+1} ⋯ A_i
            rot, pos = local[j][0] * rot, local[j][1] + local[j][0] * pos
    return poses


def end_effector(robot: Robot, frames: Frames) -> se.DenseMatrix:
    """End-effector point in the world frame: last frame origin plus the tool offset."""
    return frames.origins[-1] + frames.rotations[-1] * se.DenseMatrix(list(robot.tool))


def tool_rotation(robot: Robot, frames: Frames) -> se.DenseMatrix:
    """Rotation of the tool frame in the world frame, R_n · R_tool."""
    if robot.tool_rotation is None:
        return frames.rotations[-1]
    return frames.rotations[-1] * robot.tool_rotation


def euler_angles(rotation: se.DenseMatrix) -> tuple[se.Basic, se.Basic, se.Basic]:
    """(roll, pitch, yaw) with R = Rz(yaw)·Ry(pitch)·Rx(roll) (URDF's rpy; fixed axes x, y, z):
    roll = atan2(r32, r33), pitch = atan2(−r31, √(r11² + r21²)) ∈ [−π/2, π/2], yaw = atan2(r21, r11).
    Singular (roll and yaw not separable) where cos(pitch) = 0."""
    r = rotation
    return (se.atan2(r[2, 1], r[2, 2]), se.atan2(-r[2, 0], se.sqrt(r[0, 0] ** 2 + r[1, 0] ** 2)),
            se.atan2(r[1, 0], r[0, 0]))


EULER_NEAR_SINGULAR = 0.05  # |cos(pitch)| below this: near the roll-pitch-yaw singularity (check warns; no margins)


def uses_euler_angles(robot: Robot) -> bool:
    """Whether a task or subtask row reads ee_roll, ee_pitch or ee_yaw."""
    return _uses((*robot.task, *robot.subtasks), TASK_EULER)


def euler_rate_map(rotation: se.DenseMatrix) -> se.DenseMatrix:
    """E⁻¹ of the roll-pitch-yaw convention, in the entries of R: the rates (roll, pitch, yaw)˙ = E⁻¹ ω
    of the world-frame angular velocity ω (Ṙ = [ω]× R).

    ω = ẏ e_z + ṗ Rz(y) e_y + ṙ Rz(y) Ry(p) e_x = E (ṙ, ṗ, ẏ); with cos(pitch) = √D, D = r11² + r21²,
    r11 = cos(yaw)√D, r21 = sin(yaw)√D and r31 = −sin(pitch), solving E gives
    ṙ = (r11 ωx + r21 ωy)/D, ṗ = (r11 ωy − r21 ωx)/√D, ẏ = ωz − r31 ṙ (singular where D = 0,
    as the angles are)."""
    r11, r21, r31 = rotation[0, 0], rotation[1, 0], rotation[2, 0]
    d = r11 ** 2 + r21 ** 2
    cos_pitch = se.sqrt(d)
    return se.DenseMatrix([[r11 / d, r21 / d, 0],
                           [-r21 / cos_pitch, r11 / cos_pitch, 0],
                           [-r31 * r11 / d, -r31 * r21 / d, 1]])


def _pose_names(robot: Robot, frames: Frames, point: se.DenseMatrix, exprs: tuple[se.Basic, ...]) -> dict:
    """The task names the expressions use, each mapped to its expression in q."""
    names = {se.Symbol(name): point[i] for i, name in enumerate(TASK_POINT)}
    if _uses(exprs, (*TASK_ROTATION, *TASK_EULER)):
        rotation = tool_rotation(robot, frames)
        names |= {se.Symbol(name): rotation[k // 3, k % 3] for k, name in enumerate(TASK_ROTATION)}
        names |= dict(zip((se.Symbol(n) for n in TASK_EULER), euler_angles(rotation), strict=True))
    return names


def pose_name_values(robot: Robot, frames: Frames, exprs: tuple[se.Basic, ...]) -> dict[se.Symbol, se.Basic]:
    """Each pose name ``exprs`` may use (ee_x, ee_r11, ee_roll, ...) mapped to its expression in q."""
    return _pose_names(robot, frames, end_effector(robot, frames), exprs)


def _uses(exprs: tuple[se.Basic, ...], names: tuple[str, ...]) -> bool:
    used = set().union(*(e.free_symbols for e in exprs)) if exprs else set()
    return bool(used & {se.Symbol(n) for n in names})


def _substitute_point(exprs: tuple[se.Basic, ...], names: dict) -> list[se.Basic]:
    return [e.subs(names) for e in exprs]


def euler_angle_jacobian(robot: Robot, frames: Frames) -> se.DenseMatrix:
    """∂(roll, pitch, yaw)/∂q, 3 x n: E⁻¹ a_i for a revolute joint with world axis a_i (its angular
    velocity column), zero for a prismatic one.  Differentiating the atan2 of the angles instead gives
    74 divisions in J̄ and J̄̇ on panda_pose; this has one reciprocal and one square root."""
    angles = tuple(se.Symbol(name) for name in TASK_EULER)
    rates = pose_name_rates(pose_geometry(robot, frames, angles), se.Integer(0))
    return se.DenseMatrix([rates[name] for name in TASK_EULER])


def task_jacobian(robot: Robot, frames: Frames, exprs: tuple[se.Basic, ...], names: dict,
                  q: list[se.Symbol]) -> se.DenseMatrix:
    """∂f/∂q of the task expressions f.  The Euler-angle names go through the chain rule,
    ∂f/∂q = ∂f/∂q|angles fixed + ∂f/∂(angles) · ∂(angles)/∂q with :func:`euler_angle_jacobian`;
    every other name is substituted first and differentiated as it is."""
    euler = [se.Symbol(n) for n in TASK_EULER]
    if not _uses(exprs, TASK_EULER):
        return jacobian(se.DenseMatrix(_substitute_point(exprs, names)), q)
    angles = {s: names[s] for s in euler}
    others = {s: v for s, v in names.items() if s not in angles}
    partial = se.DenseMatrix(_substitute_point(exprs, others))  # still in the angle symbols
    chain = jacobian(partial, euler) * euler_angle_jacobian(robot, frames) + jacobian(partial, q)
    return chain.subs(angles)


@dataclass(frozen=True)
class PoseGeometry:
    """What the geometric J̄ is built from, as flat lists of scalars (SymEngine expressions in q, or
    the same converted to CasADi): the tool point p, the tool rotation R and the rate map E⁻¹ (row-major,
    None when no task uses them), and per joint its world axis a_i, a point o_i on it, and its type."""

    point: list
    rotation: list | None
    rate_map: list | None
    axes: list[list]
    axis_points: list[list]
    revolute: list[bool]

    def map(self, convert: Callable[[list], list]) -> PoseGeometry:
        """The same geometry with every list of scalars converted (one call, so shared parts stay shared)."""
        parts = [self.point, self.rotation or [], self.rate_map or [], *self.axes, *self.axis_points]
        values = iter(convert([e for part in parts for e in part]))
        take = [[next(values) for _ in part] for part in parts]
        n = len(self.axes)
        return PoseGeometry(take[0], take[1] or None, take[2] or None, take[3:3 + n], take[3 + n:], self.revolute)


def pose_geometry(robot: Robot, frames: Frames, exprs: tuple[se.Basic, ...]) -> PoseGeometry:
    """The geometry of the pose names ``exprs`` use (rotation and rate map only when needed)."""
    rotation = tool_rotation(robot, frames) if _uses(exprs, (*TASK_ROTATION, *TASK_EULER)) else None
    return PoseGeometry(list(end_effector(robot, frames)), list(rotation) if rotation is not None else None,
                        list(euler_rate_map(rotation)) if rotation is not None else None,
                        [list(a) for a in frames.axes], [list(o) for o in frames.axis_points],
                        [j.type == "revolute" for j in robot.joints])


def pose_name_rates(g: PoseGeometry, zero: Any) -> dict[str, list]:
    """∂(name)/∂q_i, i = 1…n, of every pose name, for any scalar type with + − × (SymEngine, CasADi):
    the point a_i × (p − o_i) (a_i for a prismatic joint), a rotation entry (a_i × R)_jk (Ṙ = [ω]× R,
    ω = a_i q̇_i), an angle E⁻¹ a_i (:func:`euler_rate_map`); a prismatic joint turns nothing."""
    point_columns = [_cross(a, [p - o for p, o in zip(g.point, on, strict=True)]) if rev else a
                     for a, on, rev in zip(g.axes, g.axis_points, g.revolute, strict=True)]
    rates = {name: [c[k] for c in point_columns] for k, name in enumerate(TASK_POINT)}
    if g.rotation is not None:
        columns = [[g.rotation[r * 3 + c] for r in range(3)] for c in range(3)]
        turned = [[_cross(a, col) for col in columns] if rev else [[zero] * 3] * 3
                  for a, rev in zip(g.axes, g.revolute, strict=True)]
        rates |= {name: [t[k % 3][k // 3] for t in turned] for k, name in enumerate(TASK_ROTATION)}
        angle_columns = [_euler_rates(g.rate_map, g.rotation[6], a) if rev else [zero] * 3
                         for a, rev in zip(g.axes, g.revolute, strict=True)]
        rates |= {name: [c[k] for c in angle_columns] for k, name in enumerate(TASK_EULER)}
    return rates


def _euler_rates(m: list, r31: Any, w: list) -> list:
    """E⁻¹ w with `euler_rate_map`'s structure (row-major ``m``; m02 = m12 = 0, m22 = 1 and
    (m20, m21) = −r31 (m00, m01)): the yaw rate is w_z − r31 ṙ, on the roll rate, as in
    `pose_name_rate_derivatives` (panda_pose: 16 operations fewer than the full product)."""
    roll = m[0] * w[0] + m[1] * w[1]
    return [roll, m[3] * w[0] + m[4] * w[1], w[2] - r31 * roll]


def pose_name_rate_derivatives(axes: list[list], columns: list[list], revolute: list[bool], rotation: list | None,
                                rate_map: list | None, qd: list, v: list, zero: Any) -> dict[str, Any]:
    """d/dt (Σ_i ∂(name)/∂q_i v_i) along q̇ at fixed v, of every pose name: the rows of J̄̇ v for a task
    row that is a pose name, without J̄̇ (for any scalar type with + − ×; no division, no square root).

    ``axes`` a_i and ``columns`` c_i = ∂p/∂q_i (a_i × (p − o_i), or a_i for a prismatic joint) are the
    geometry of `pose_name_rates`; ``rotation`` R and ``rate_map`` E⁻¹ row-major (None without a
    rotation name).  Axis i is fixed in link i−1, so ȧ_i = ω_{i−1} × a_i with ω_{i−1} = Σ_{j<i} q̇_j a_j
    (revolute j), and ċ_i = ω_{i−1} × c_i + a_i × Σ_{j≥i} q̇_j c_j (Jacobi's identity on
    ȧ_i × (p − o_i) + a_i × (ṗ − ȯ_i)); summed with v_i and regrouped,
    J̇_p v = Σ_i (v_i ω_{i−1} + q̇_i W_i) × c_i, W_i = Σ_{j≤i} v_j a_j (link i's ω at the rates v): one
    cross product per joint on J̄'s own columns.  The angular part: Ω = d/dt (J_ω v) = Σ_i ω_{i−1} × v_i a_i;
    a rotation entry (W × R)_jk has the rate (Ω × R + W × (ω × R))_jk (Ṙ = [ω]× R, ω the tool's); the
    Euler angles E⁻¹ W (`euler_rate_map`) add Ė⁻¹ W, written with E⁻¹'s entries, so that no division
    is repeated: 1/D = m00² + m01², 1/√D = m00 m11 − m01 m10, Ḋ/2D = m00 ṙ11 + m01 ṙ21."""
    w, big_w, point, omega = [zero] * 3, [zero] * 3, [zero] * 3, [zero] * 3
    for a, c, rev, rate, rate_v in zip(axes, columns, revolute, qd, v, strict=True):
        turned = [rate_v * x for x in a] if rev else [zero] * 3
        big_w = [x + y for x, y in zip(big_w, turned, strict=True)]
        u = [rate_v * x + rate * y for x, y in zip(w, big_w, strict=True)]  # v_i ω_{i−1} + q̇_i W_i
        point = [x + y for x, y in zip(point, _cross(u, c), strict=True)]
        omega = [x + y for x, y in zip(omega, _cross(w, turned), strict=True)]
        if rev:
            w = [x + rate * y for x, y in zip(w, a, strict=True)]
    rates = dict(zip(TASK_POINT, point, strict=True))
    if rotation is None:
        return rates
    columns_r = [[rotation[r * 3 + k] for r in range(3)] for k in range(3)]
    turned_r = [_cross(omega, col) for col in columns_r]
    twice = [_cross(big_w, _cross(w, col)) for col in columns_r]
    rates |= {name: turned_r[k % 3][k // 3] + twice[k % 3][k // 3] for k, name in enumerate(TASK_ROTATION)}
    m, r31 = rate_map, columns_r[0][2]
    dr11, dr21, dr31 = _cross(w, columns_r[0])
    roll, pitch = m[0] * big_w[0] + m[1] * big_w[1], m[3] * big_w[0] + m[4] * big_w[1]
    half_d = m[0] * dr11 + m[1] * dr21  # Ḋ / 2D
    roll_dot = ((m[0] * m[0] + m[1] * m[1]) * (dr11 * big_w[0] + dr21 * big_w[1]) + m[0] * omega[0] + m[1] * omega[1]
                - 2 * roll * half_d)
    pitch_dot = ((m[0] * m[4] - m[1] * m[3]) * (dr11 * big_w[1] - dr21 * big_w[0]) + m[3] * omega[0]
                 + m[4] * omega[1] - pitch * half_d)
    yaw_dot = omega[2] - dr31 * roll - r31 * roll_dot
    return rates | dict(zip(TASK_EULER, (roll_dot, pitch_dot, yaw_dot), strict=True))


def sum_of(terms: list) -> Any:
    total = terms[0]
    for t in terms[1:]:
        total = total + t
    return total


def _cross(a: list, b: list) -> list:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def task_partials(exprs: tuple[se.Basic, ...], q: list[se.Symbol]) -> tuple[se.DenseMatrix, dict[str, se.DenseMatrix]]:
    """∂f/∂q with the pose names held fixed (m x n), and ∂f/∂name (m x 1) for each name used: the two
    factors of the chain rule ∂f/∂q = ∂f/∂q|names + Σ ∂f/∂name · ∂name/∂q, in the names and q."""
    f = se.DenseMatrix(list(exprs))
    names = [n for n in (*TASK_POINT, *TASK_ROTATION, *TASK_EULER) if _uses(exprs, (n,))]
    return jacobian(f, q), {n: jacobian(f, [se.Symbol(n)]) for n in names}


def jacobian(f: se.DenseMatrix, q: list[se.Symbol]) -> se.DenseMatrix:
    """∂f/∂q for a column vector f."""
    return se.DenseMatrix(f.rows, len(q), [se.diff(f[i], qj) for i in range(f.rows) for qj in q])


def time_derivative(a: se.DenseMatrix, q: list[se.Symbol], qd: list[se.Symbol]) -> se.DenseMatrix:
    """d/dt A(q) = Σ_i ∂A/∂q_i q̇_i."""
    entries = [sum((se.diff(a[r, c], qi) * qdi for qi, qdi in zip(q, qd, strict=True)), se.Integer(0))
               for r in range(a.rows) for c in range(a.cols)]
    return se.DenseMatrix(a.rows, a.cols, entries)


@dataclass(frozen=True)
class TaskKinematics:
    x: se.DenseMatrix  # task, m x 1 (Eq. 5)
    ys: se.DenseMatrix  # subtasks, (n-m) x 1 (Eq. 7)
    xbar: se.DenseMatrix  # Eq. (10)
    J: se.DenseMatrix  # Eq. (6)
    Js: se.DenseMatrix  # Eq. (9)
    Jbar: se.DenseMatrix  # Eq. (12)
    Jbar_dot: se.DenseMatrix
    ee: se.DenseMatrix  # end-effector point, base frame


def task_kinematics(robot: Robot, frames: Frames, q: list[se.Symbol], qd: list[se.Symbol]) -> TaskKinematics:
    """x̄, J̄ and dJ̄/dt from the task and subtask expressions of the robot file."""
    ee = end_effector(robot, frames)
    names = _pose_names(robot, frames, ee, robot.task + robot.subtasks)
    x = se.DenseMatrix(_substitute_point(robot.task, names))
    ys = se.DenseMatrix(_substitute_point(robot.subtasks, names)) if robot.subtasks else se.zeros(0, 1)
    xbar = se.DenseMatrix(list(x) + list(ys))
    Jbar = task_jacobian(robot, frames, robot.task + robot.subtasks, names, q)
    m = len(robot.task)
    J = Jbar[:m, :]
    Js = Jbar[m:, :] if robot.subtasks else se.zeros(0, len(q))
    return TaskKinematics(x=x, ys=ys, xbar=xbar, J=J, Js=Js, Jbar=Jbar,
                          Jbar_dot=time_derivative(Jbar, q, qd), ee=ee)
