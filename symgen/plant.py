"""The simulated arm: Pinocchio's forward dynamics of a model built from the robot file.

Written independently of symgen's symbolic derivation: imports only NumPy, Pinocchio (lazily,
an optional dependency), :mod:`symgen.errors` and the description; only the validated
:class:`~symgen.description.Robot` (DH table, link data, gravity, tool) is read, and Pinocchio
does all the dynamics.  The builder :func:`pinocchio_model` is also the test suite's Pinocchio
oracle (tests/oracles.py), so the plant and the reference dynamics are one model.

Each joint (DH row or joint frame) is split as ``T_i(q_i) = H_i · J(q_i) · L_i``
with a constant head ``H_i`` before the joint motion ``J`` (a turn about or a slide along the
joint's axis: Pinocchio's RZ/PZ for z, its unaligned joints otherwise) and a constant tail
``L_i``; Pinocchio's joint i sits at ``L_{i-1} · H_i`` in joint i−1's frame (the base placement
before joint 1) and the body of link i (given in link frame i) at ``L_i`` in joint i's frame.
:mod:`symgen.urdf_reference` holds Pinocchio's own URDF parser reduced to a chain (the reference for
`symgen import`).

Plant equation (paper, Eq. 1, with F_d the diagonal viscous friction of the file, F_c its Coulomb
friction and I_a the joints' reflected rotor inertias, Pinocchio's ``model.armature``):
``(M(q) + diag(I_a)) q̈ + Vm(q, q̇) q̇ + G(q) + F_d q̇ + F_c sgn(q̇) = τ``, i.e.
``q̈ = aba(q, q̇, τ − F_d q̇ − F_c sgn(q̇))``, τ held constant over a controller period.

* **No Coulomb friction** in the file: the classical fixed-step Runge–Kutta method (RK4), the friction
  term F_d q̇ re-evaluated at every stage.
* **Coulomb friction** on some joint: dry friction is the set-valued force −F_c Sgn(q̇) (any value in
  [−F_c, F_c] at q̇ = 0: stick-slip), which RK4 cannot integrate (sgn(q̇) explicitly integrated
  chatters at q̇ = 0 by F_c·h/M_ii per step).  Each step is a time-stepping (Moreau-type) step: the
  joint friction (viscous and Coulomb) is implicit in the end velocity v⁺ of the step, found by the
  box-constrained problem :func:`friction_velocity`,
  ``(M + h F_d) v⁺ = M ṽ − h F_c s``, ``s_i = sgn(v⁺_i)`` where v⁺_i ≠ 0, ``s_i ∈ [−1, 1]`` where it is 0,
  with ṽ = q̇ + h·aba(q, q̇, τ) the frictionless prediction; the friction force f = −F_d v⁺ − F_c s is
  then held over the step and the rest of the dynamics integrated by RK4 (q̈ = aba(q, q̇, τ + f)); a
  joint that sticks (v⁺_i = 0, |s_i| ≤ 1) keeps its q_i and ends at q̇_i = 0.  docs/simulation.md,
  "The plant's friction".

May import: description, errors.
"""

from __future__ import annotations

import numpy as np

from .description import Joint, Robot
from .errors import HostEnvironmentError, RobotFileError


def load_pinocchio():  # noqa: ANN202 - module object
    try:
        import pinocchio
    except ImportError:
        raise HostEnvironmentError(
            "symgen simulate needs Pinocchio (pip install 'symgen[sim]' or pip install pin)") from None
    return pinocchio


def _rz(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.eye(4)
    out[:2, :2] = [[c, -s], [s, c]]
    return out


def _rx(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.eye(4)
    out[1:3, 1:3] = [[c, -s], [s, c]]
    return out


def _shift(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = [x, y, z]
    return out


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """4x4 rotation by ``angle`` about the unit ``axis`` (Rodrigues)."""
    ux, uy, uz = axis
    skew = np.array([[0, -uz, uy], [uz, 0, -ux], [-uy, ux, 0]])
    out = np.eye(4)
    out[:3, :3] = np.cos(angle) * np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * np.outer(axis, axis)
    return out


def _placement_matrix(xyz: tuple, rpy: tuple) -> np.ndarray:
    """4x4 of a URDF-style placement: translation, then Rz(yaw)·Ry(pitch)·Rx(roll)."""
    roll, pitch, yaw = (float(v) for v in rpy)
    out = _shift(*(float(v) for v in xyz)) @ _rz(yaw)
    out[:3, :3] = out[:3, :3] @ _ry(pitch)[:3, :3] @ _rx(roll)[:3, :3]
    return out


def _ry(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = np.eye(4)
    out[0, 0], out[0, 2], out[2, 0], out[2, 2] = c, s, -s, c
    return out


def joint_axis(joint: Joint) -> np.ndarray:
    return np.array([float(v) for v in joint.axis])


def split_row(joint: Joint, convention: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(head, tail) of one joint, T(q) = head · motion(q) · tail with the motion a pure turn about
    (slide along) the joint's axis: head = A·Rot(axis, θ)·Trans(d·axis), tail = B (see Joint)."""
    a, alpha = float(joint.a), float(joint.alpha)
    if joint.form == "standard":  # T = Rz(θ)Tz(d)Tx(a)Rx(α)
        first, tail = np.eye(4), _shift(x=a) @ _rx(alpha)
    elif joint.form == "modified":  # (Craig) T = Rx(α)Tx(a)Rz(θ)Tz(d)
        first, tail = _rx(alpha) @ _shift(x=a), np.eye(4)
    else:  # a joint frame: the origin placements, then the motion
        first, tail = np.eye(4), np.eye(4)
        for placement in joint.origin:
            first = first @ _placement_matrix(placement.xyz, placement.rpy)
    axis = joint_axis(joint)
    offset = _axis_rotation(axis, float(joint.theta))
    offset[:3, 3] = axis * float(joint.d)
    return first @ offset, tail


def _joint_model(pin, joint: Joint):  # noqa: ANN001, ANN202 - Pinocchio objects
    axis = joint_axis(joint)
    if np.array_equal(axis, [0, 0, 1]):
        return pin.JointModelRZ() if joint.type == "revolute" else pin.JointModelPZ()
    if joint.type == "revolute":
        return pin.JointModelRevoluteUnaligned(axis)
    return pin.JointModelPrismaticUnaligned(axis)


def viscous_vector(robot: Robot) -> np.ndarray:
    """Diagonal of F_d; a joint without `viscous` has no friction (0)."""
    return np.array([0.0 if link.viscous is None else float(link.viscous) for link in robot.links])


def coulomb_vector(robot: Robot) -> np.ndarray:
    """Diagonal of F_c; a joint without `coulomb` has none (0)."""
    return np.array([0.0 if link.coulomb is None else float(link.coulomb) for link in robot.links])


def armature_vector(robot: Robot) -> np.ndarray:
    """The reflected rotor inertias I_m·N²; a joint without drive data has none (0)."""
    return np.array([0.0 if link.armature is None else float(link.armature) for link in robot.links])


def friction_torque(viscous: np.ndarray, coulomb: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """F_d q̇ + F_c sgn(q̇), the plant's own friction term (not symgen's)."""
    return viscous * qd + coulomb * np.sign(qd)


def pinocchio_model(robot: Robot, link_frames: bool = False):  # noqa: ANN201 - pinocchio.Model
    """A Pinocchio model of ``robot`` (which must have `links`) with an operational frame ``ee`` at the
    end-effector point; ``link_frames``: also a frame ``link<i>`` at each DH link frame i."""
    pin = load_pinocchio()
    model = pin.Model()
    model.name = robot.name
    model.gravity = pin.Motion(np.array([float(g) for g in robot.gravity]), np.zeros(3))

    def placement(matrix: np.ndarray):  # noqa: ANN202 - pin.SE3
        return pin.SE3(np.array(matrix[:3, :3]), np.array(matrix[:3, 3]))

    base = robot.base
    parent, previous_tail = 0, np.eye(4) if base is None else _placement_matrix(base.xyz, base.rpy)
    for i, (joint, link) in enumerate(zip(robot.joints, robot.links, strict=True), start=1):
        head, tail = split_row(joint)
        motion = _joint_model(pin, joint)
        joint_id = model.addJoint(parent, motion, placement(previous_tail @ head), f"joint{i}")
        xx, yy, zz, xy, xz, yz = (float(v) for v in link.inertia)
        about_com = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        body = pin.Inertia(float(link.mass), np.array([float(c) for c in link.com]), about_com)
        model.appendBodyToJoint(joint_id, body, placement(tail))
        if link_frames:
            model.addFrame(pin.Frame(f"link{i}", joint_id, placement(tail), pin.FrameType.OP_FRAME))
        parent, previous_tail = joint_id, tail
    model.armature = armature_vector(robot)  # crba, rnea and aba add diag(armature) to M
    tool = _shift(*(float(v) for v in robot.tool))
    if robot.tool_rotation is not None:
        tool[:3, :3] = np.array([[float(robot.tool_rotation[r, c]) for c in range(3)] for r in range(3)])
    model.addFrame(pin.Frame("ee", parent, placement(previous_tail @ tool), pin.FrameType.OP_FRAME))
    return model


class Plant:
    """Forward dynamics, mass matrix and end-effector point of ``robot`` through Pinocchio."""

    name = "pinocchio"

    def __init__(self, robot: Robot) -> None:
        if robot.links is None:
            raise RobotFileError(robot.path, "links", "missing required key (the simulated plant needs link data)")
        self.pin = load_pinocchio()
        self.model = pinocchio_model(robot)
        self.data = self.model.createData()
        self.ee_frame = self.model.getFrameId("ee")
        self.n = robot.n
        self.viscous = viscous_vector(robot)
        self.coulomb = coulomb_vector(robot)
        self.has_friction = bool(self.viscous.any() or self.coulomb.any())
        self._lower = np.tril_indices(self.n, -1)
        self._pattern: tuple[np.ndarray, np.ndarray] | None = None  # stick/slip of the last dry-friction step

    def friction(self, qd: np.ndarray) -> np.ndarray:
        return friction_torque(self.viscous, self.coulomb, qd)

    def acceleration(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ = (M + diag(I_a))⁻¹(τ − F_d q̇ − F_c sgn(q̇) − Vm q̇ − G) by the articulated-body algorithm."""
        return self.pin.aba(self.model, self.data, q, qd, tau - self.friction(qd))

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """τ = (M + diag(I_a)) q̈ + Vm q̇ + G + F_d q̇ + F_c sgn(q̇), by Pinocchio's rnea (Eq. 1)."""
        return self.pin.rnea(self.model, self.data, q, qd, qdd) + self.friction(qd)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) from crba, which fills only the upper triangle: mirrored here."""
        upper = np.triu(self.pin.crba(self.model, self.data, q))
        return upper + np.triu(upper, 1).T

    def tool_frame(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool point and tool frame rotation in the world frame."""
        self.pin.framesForwardKinematics(self.model, self.data, q)
        placement = self.data.oMf[self.ee_frame]
        return np.array(placement.translation), np.array(placement.rotation)

    def end_effector(self, q: np.ndarray) -> np.ndarray:
        """End-effector point in the base frame (origin of the last frame plus R_n · tool)."""
        self.pin.framesForwardKinematics(self.model, self.data, q)
        return np.array(self.data.oMf[self.ee_frame].translation)

    def advance(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, h: float,
                steps: int) -> tuple[np.ndarray, np.ndarray]:
        """``steps`` steps of size h with τ held constant (zero-order hold): classical RK4, or, with
        Coulomb friction, the time-stepping step of :meth:`_dry_friction_step` (module docstring)."""
        if self.coulomb.any():
            for _ in range(steps):
                q, qd = self._dry_friction_step(q, qd, tau, h)
            return q, qd
        aba, model, data = self.pin.aba, self.model, self.data
        fv, fc, friction = self.viscous, self.coulomb, self.has_friction
        half, sixth = 0.5 * h, h / 6.0
        for _ in range(steps):
            # the friction term is re-evaluated at every stage (it depends on q̇)
            k1v = aba(model, data, q, qd, tau - friction_torque(fv, fc, qd) if friction else tau)
            v2 = qd + half * k1v
            k2v = aba(model, data, q + half * qd, v2, tau - friction_torque(fv, fc, v2) if friction else tau)
            v3 = qd + half * k2v
            k3v = aba(model, data, q + half * v2, v3, tau - friction_torque(fv, fc, v3) if friction else tau)
            v4 = qd + h * k3v
            k4v = aba(model, data, q + h * v3, v4, tau - friction_torque(fv, fc, v4) if friction else tau)
            q = q + sixth * (qd + 2.0 * (v2 + v3) + v4)
            qd = qd + sixth * (k1v + 2.0 * (k2v + k3v) + k4v)
        return q, qd

    def _dry_friction_step(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray,
                           h: float) -> tuple[np.ndarray, np.ndarray]:
        """One step with the joint friction implicit in the end velocity (module docstring)."""
        aba, model, data = self.pin.aba, self.model, self.data
        free = aba(model, data, q, qd, tau)  # q̈ without friction
        mass = self.pin.crba(model, data, q)  # upper triangle only: mirrored
        mass[self._lower] = mass.T[self._lower]
        v_end, sign, stuck = friction_velocity(mass + np.diag(h * self.viscous), mass @ (qd + h * free),
                                               h * self.coulomb, self._pattern)
        self._pattern = (stuck, np.where(stuck, 0.0, np.sign(v_end)) * (self.coulomb > 0))
        force = -self.viscous * v_end - self.coulomb * sign  # the friction, held over the step
        half, sixth = 0.5 * h, h / 6.0
        k1v = (v_end - qd) / h  # = free + M⁻¹ force, what the box problem solved for
        v2 = qd + half * k1v
        k2v = aba(model, data, q + half * qd, v2, tau + force)
        v3 = qd + half * k2v
        k3v = aba(model, data, q + half * v2, v3, tau + force)
        v4 = qd + h * k3v
        k4v = aba(model, data, q + h * v3, v4, tau + force)
        q_end = q + sixth * (qd + 2.0 * (v2 + v3) + v4)
        qd_end = qd + sixth * (k1v + 2.0 * (k2v + k3v) + k4v)
        if stuck.any():  # static friction holds these joints for the whole step
            q_end[stuck], qd_end[stuck] = q[stuck], 0.0
        return q_end, qd_end


MAX_PIVOTS = 50  # block pivoting first, then one joint at a time (finite for an SPD matrix)


def friction_velocity(matrix: np.ndarray, rhs: np.ndarray, coulomb: np.ndarray,
                      guess: tuple[np.ndarray, np.ndarray] | None = None
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The end velocity v of a time-stepping step with dry friction: A v = b − c∘s with s_i = sgn(v_i)
    where v_i ≠ 0 and s_i ∈ [−1, 1] where v_i = 0 (joints with c_i = 0: no constraint).

    ``matrix`` A = M + h F_d (symmetric positive definite), ``rhs`` b = M ṽ, ``coulomb`` c = h F_c;
    ``guess``: (stuck, sign) of the previous step, where the search starts.  The unique solution of
    the strictly convex problem min ½vᵀAv − bᵀv + Σ c_i|v_i|, by an active-set search over the
    sticking joints S and the signs σ of the sliding ones: for a pattern, u = A⁻¹(b − c∘σ) (σ_S = 0),
    and the stuck joints' friction y = c_S∘s_S solves (A⁻¹)_SS y = u_S so that v = u − (A⁻¹)_{:S} y
    has v_S = 0; the pattern holds when every sliding joint keeps its sign and every |s_S| ≤ 1, else
    the joints that violate it switch (block pivoting, then the least index: Murty's rule, finite for
    this P-matrix problem).  Exact to round-off.  Returns (v, s, stuck)."""
    n = len(rhs)
    dry = coulomb > 0
    inverse = np.linalg.inv(matrix)
    if guess is None:
        unconstrained = inverse @ rhs
        stuck, sign = dry & (unconstrained == 0.0), np.where(dry, np.sign(unconstrained), 0.0)
    else:
        stuck, sign = guess[0] & dry, np.where(dry, guess[1], 0.0)
    for pivot in range(MAX_PIVOTS * n):
        sign[stuck] = 0.0
        v = inverse @ (rhs - coulomb * sign)
        s = sign.copy()
        if stuck.any():
            cross = inverse[:, stuck]
            held = np.linalg.solve(cross[stuck], v[stuck])  # c_S∘s_S
            v = v - cross @ held
            v[stuck] = 0.0
            s[stuck] = held / coulomb[stuck]
        reversed_ = dry & ~stuck & (v * sign < 0)  # a sliding joint whose velocity crossed 0: it sticks
        unsigned = dry & ~stuck & (sign == 0)  # a new guess for a joint: its sign is its velocity's
        breaks = stuck & (np.abs(s) > 1.0)  # static friction cannot hold it: it slides that way
        if unsigned.any():
            sign = np.where(unsigned, np.sign(v), sign)
            stuck = stuck | (unsigned & (v == 0.0))
            continue
        violated = reversed_ | breaks
        if not violated.any():
            return v, s, stuck
        if pivot >= MAX_PIVOTS:  # one joint at a time, the least index (Murty's rule)
            violated = np.arange(n) == int(np.flatnonzero(violated)[0])
        sign = np.where(violated & breaks, np.sign(s), sign)
        stuck = (stuck | (violated & reversed_)) & ~(violated & breaks)
    raise ArithmeticError("the dry-friction step found no consistent stick/slip pattern")


def _chain_frames(robot: Robot, q: np.ndarray) -> tuple[list[tuple[str, np.ndarray, np.ndarray]], np.ndarray]:
    """Per joint at ``q``: its type, its axis and a point on the axis line in the world frame; and the
    tool frame (4x4) in the world frame.  What the kinematics are, whatever wrote them (DH rows, joint
    frames, a URDF or MJCF chain): the link frames themselves are a convention and are not compared."""
    frame = np.eye(4) if robot.base is None else _placement_matrix(robot.base.xyz, robot.base.rpy)
    joints = []
    for joint, angle in zip(robot.joints, q, strict=True):
        head, tail = split_row(joint)
        at = frame @ head
        axis = joint_axis(joint)
        joints.append((joint.type, at[:3, :3] @ axis, at[:3, 3]))
        motion = _axis_rotation(axis, angle) if joint.type == "revolute" else _shift(*(axis * angle))
        frame = at @ motion @ tail
    tool = _shift(*(float(v) for v in robot.tool))
    if robot.tool_rotation is not None:
        tool[:3, :3] = np.array([[float(robot.tool_rotation[r, c]) for c in range(3)] for r in range(3)])
    return joints, frame @ tool


def kinematic_difference(robot: Robot, other: Robot, samples: int = 5,
                         tolerance: float = 1e-9) -> tuple[str, str] | None:
    """Where ``other``'s kinematics differ from ``robot``'s: (key path in ``other``, what differs), or None
    when both files describe the same chain (n, each joint's type, axis line and sense, and the tool frame,
    in the world frame at ``samples`` random configurations; lengths to ``tolerance`` times the arm's size).
    `symgen simulate --plant-file` runs one file's controller on the other's plant only then."""
    if other.n != robot.n:
        return "joints", f"{other.n} joints, not n = {robot.n} as in {robot.path}"
    for i, (a, b) in enumerate(zip(robot.joints, other.joints, strict=True)):
        if a.type != b.type:
            return f"joints[{i}]", f"a {b.type} joint where {robot.path} has a {a.type} one"
    rng = np.random.default_rng(0)
    for k in range(samples):
        q = np.zeros(robot.n) if k == 0 else sample_configuration(robot, rng)
        ours, our_tool = _chain_frames(robot, q)
        theirs, their_tool = _chain_frames(other, q)
        size = 1.0 + max(np.abs(point).max() for _, _, point in ours) + np.abs(our_tool[:3, 3]).max()
        for i, ((kind, axis, point), (_, other_axis, other_point)) in enumerate(zip(ours, theirs, strict=True)):
            if np.abs(axis - other_axis).max() > tolerance:
                return f"joints[{i}]", f"the joint's axis differs from {robot.path}'s at q = {_listed(q)}"
            # a slide has a direction, not a line; a turn's line is any point on it plus the axis
            if kind == "revolute" and np.linalg.norm(np.cross(other_point - point, axis)) > tolerance * size:
                return f"joints[{i}]", f"the joint's axis line differs from {robot.path}'s at q = {_listed(q)}"
        if np.abs(our_tool - their_tool).max() > tolerance * size:
            return "tool", f"the tool frame differs from {robot.path}'s at q = {_listed(q)}"
    return None


def _listed(values: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def sample_configuration(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    """Random joint positions: within the joint limits where given, else [−π, π] (revolute) or
    [−0.5, 0.5] m (prismatic)."""
    q = np.empty(robot.n)
    for i, joint in enumerate(robot.joints):
        low, high = joint.limits or ((-np.pi, np.pi) if joint.type == "revolute" else (-0.5, 0.5))
        q[i] = rng.uniform(low, high)
    return q
