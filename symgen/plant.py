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
:class:`UrdfReference` is Pinocchio's own URDF parser reduced to a chain (the reference for
`symgen import`).

Plant equation (paper, Eq. 1, with F_d the diagonal viscous friction of the file, F_c its Coulomb
friction and I_a the joints' reflected rotor inertias, Pinocchio's ``model.armature``):
``(M(q) + diag(I_a)) q̈ + Vm(q, q̇) q̇ + G(q) + F_d q̇ + F_c sgn(q̇) = τ``, i.e.
``q̈ = aba(q, q̇, τ − F_d q̇ − F_c sgn(q̇))``, integrated with the classical fixed-step Runge–Kutta
method (τ held constant).  Coulomb friction is the plain sgn (NumPy's, sgn(0) = 0), re-evaluated at
every stage: no stiction model, so a joint at rest with |τ| below F_c is not held.

May import: description, errors.
"""

from __future__ import annotations

import numpy as np

from .description import Joint, Robot
from .errors import HostEnvironmentError, RobotFileError


def _pinocchio():  # noqa: ANN202 - module object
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
    pin = _pinocchio()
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
        self.pin = _pinocchio()
        self.model = pinocchio_model(robot)
        self.data = self.model.createData()
        self.ee_frame = self.model.getFrameId("ee")
        self.n = robot.n
        self.viscous = viscous_vector(robot)
        self.coulomb = coulomb_vector(robot)
        self.has_friction = bool(self.viscous.any() or self.coulomb.any())

    def friction(self, qd: np.ndarray) -> np.ndarray:
        return friction_torque(self.viscous, self.coulomb, qd)

    def acceleration(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ = (M + diag(I_a))⁻¹(τ − F_d q̇ − F_c sgn(q̇) − Vm q̇ − G) by the articulated-body algorithm."""
        return self.pin.aba(self.model, self.data, q, qd, tau - self.friction(qd))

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
        """``steps`` classical RK4 steps of size h with τ held constant (zero-order hold)."""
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


class UrdfReference:
    """Pinocchio's own URDF parser on the file, reduced to the chain base → tip (every other joint
    locked at its neutral position, q = 0): the reference an imported chain is compared with.
    ``pin_q`` maps symgen's q to Pinocchio's (a continuous joint is (cos q, sin q) there).

    `pin.buildReducedModel` is used where it works; on a file where a joint and a link share a name
    (SO-100's `gripper`) it cannot find its frames, and the full model with the other joints held at
    q = 0, q̇ = q̈ = 0 is used instead: the same dynamics on the chain's rows and columns."""

    def __init__(self, urdf: str, base: str, tip: str, joint_names: list[str], gravity: np.ndarray) -> None:
        pin = self.pin = _pinocchio()
        full = pin.buildModelFromUrdf(str(urdf))
        keep = set(joint_names)
        locked = [j for j in range(1, full.njoints) if full.names[j] not in keep]
        try:
            model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
        except ValueError:
            model = full
        self.model, self.data = model, model.createData()
        self.ids = [model.getJointId(name) for name in joint_names]
        body = pin.FrameType.BODY  # a joint may share its child link's name
        self.base_frame, self.tip_frame = model.getFrameId(base, body), model.getFrameId(tip, body)
        pin.framesForwardKinematics(model, self.data, pin.neutral(model))
        self.base_in_world = self.data.oMf[self.base_frame].copy()
        # symgen's world is the base link's frame; Pinocchio's is the URDF root's
        model.gravity = pin.Motion(self.base_in_world.rotation @ np.asarray(gravity, dtype=float), np.zeros(3))

    def pin_q(self, q: np.ndarray) -> np.ndarray:
        out = self.pin.neutral(self.model)
        for value, joint_id in zip(q, self.ids, strict=True):
            joint = self.model.joints[joint_id]
            if joint.nq == 2:
                out[joint.idx_q:joint.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                out[joint.idx_q] = value
        return out

    def v_index(self) -> list[int]:
        return [self.model.joints[j].idx_v for j in self.ids]

    def dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict[str, np.ndarray]:
        """M, G, Vm·q̇ (= rnea at q̈ = 0 minus G) and τ = rnea, in symgen's joint order (no friction)."""
        pin, model, data, index = self.pin, self.model, self.data, self.v_index()
        pq, v, a = self.pin_q(q), np.zeros(model.nv), np.zeros(model.nv)
        v[index], a[index] = qd, qdd
        mass = pin.crba(model, data, pq)
        mass = np.triu(mass) + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(model, data, pq)
        coriolis = pin.rnea(model, data, pq, v, np.zeros(model.nv)) - gravity
        tau = pin.rnea(model, data, pq, v, a)
        return {"M": mass[np.ix_(index, index)], "G": gravity[index], "Vm_qd": coriolis[index], "tau": tau[index]}

    def tip_pose(self, q: np.ndarray) -> np.ndarray:
        """The tip link's frame in the base link's frame, 4x4."""
        self.pin.framesForwardKinematics(self.model, self.data, self.pin_q(q))
        return (self.base_in_world.inverse() * self.data.oMf[self.tip_frame]).homogeneous


def model_error(robot: Robot, reference: UrdfReference, samples: int = 50, seed: int = 0) -> dict[str, float]:
    """Largest relative difference of M, G and the tool frame between the plant of ``robot`` and
    ``reference`` over random states (what a snap of the URDF's angles costs)."""
    pin = _pinocchio()
    model = pinocchio_model(robot)
    data = model.createData()
    ee = model.getFrameId("ee")
    rng = np.random.default_rng(seed)
    errors = {"M": 0.0, "G": 0.0, "pose": 0.0}
    for _ in range(samples):
        q = sample_configuration(robot, rng)
        ref = reference.dynamics(q, np.zeros(robot.n), np.zeros(robot.n))
        mass = np.triu(pin.crba(model, data, q))
        mass = mass + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        pose = data.oMf[ee].homogeneous
        for key, ours, theirs in (("M", mass, ref["M"]), ("G", gravity, ref["G"]),
                                  ("pose", pose, reference.tip_pose(q))):
            scale = max(np.abs(theirs).max(), 1e-12)
            errors[key] = max(errors[key], float(np.abs(ours - theirs).max() / scale))
    return errors


def sample_configuration(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    """Random joint positions: within the joint limits where given, else [−π, π] (revolute) or
    [−0.5, 0.5] m (prismatic)."""
    q = np.empty(robot.n)
    for i, joint in enumerate(robot.joints):
        low, high = joint.limits or ((-np.pi, np.pi) if joint.type == "revolute" else (-0.5, 0.5))
        q[i] = rng.uniform(low, high)
    return q
