"""The validated robot description as immutable data: :class:`Robot` and its parts.

Part of the description stage (the first of the flow); imports only SymEngine and the sibling
:mod:`.sections` (the typed `controller:` and `simulation:` sections).  Expressions are SymEngine,
numbers exact; nothing here reads a file (see :mod:`.parser`).

May import: the modules of its own package.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import symengine as se

from .sections import ControllerSection, SimulationSection


@dataclass(frozen=True)
class Placement:
    """A constant rigid transform given as URDF does: translation ``xyz``, then the rotation
    Rz(yaw)·Ry(pitch)·Rx(roll) of ``rpy`` (fixed axes x, y, z), exact numbers."""

    xyz: tuple[se.Basic, se.Basic, se.Basic]
    rpy: tuple[se.Basic, se.Basic, se.Basic]

    def rotation(self) -> se.DenseMatrix:
        """Rz(yaw)·Ry(pitch)·Rx(roll), exact: an rpy of pi/2 gives entries 0 and ±1."""
        return rpy_rotation(self.rpy)


def _elementary(angle: se.Basic, axis: int) -> se.DenseMatrix:
    c, s = se.cos(angle), se.sin(angle)
    if axis == 0:
        return se.DenseMatrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 1:
        return se.DenseMatrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return se.DenseMatrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rpy_rotation(rpy: tuple[se.Basic, se.Basic, se.Basic]) -> se.DenseMatrix:
    """URDF's rpy: Rz(yaw)·Ry(pitch)·Rx(roll) (rotations about the fixed x, then y, then z)."""
    rotation = se.eye(3)
    for axis in (2, 1, 0):
        if rpy[axis] != 0:
            rotation = rotation * _elementary(rpy[axis], axis)
    return rotation


def compose_placements(placements: tuple[Placement, ...]) -> tuple[se.DenseMatrix, se.DenseMatrix]:
    """(R, p) of the placements applied in order: (R1 R2, p1 + R1 p2), exact."""
    rotation, position = se.eye(3), se.zeros(3, 1)
    for placement in placements:
        position = position + rotation * se.DenseMatrix(list(placement.xyz))
        rotation = rotation * placement.rotation()
    return rotation, position


@dataclass(frozen=True)
class Joint:
    """One joint: T_i(q_i) = A · M(q_i) · B, A and B constant, M the motion about (along) ``axis``.

    ``form`` says where the data came from: a DH row (``standard``: A = I, M = Rz(q + θ)·Tz(d),
    B = Tx(a)·Rx(α); ``modified``: A = Rx(α)·Tx(a), M = Rz(θ + q)·Tz(d), B = I), or a general joint
    frame (``frame``: A = the ``origin`` placements in order, M about ``axis``, B = I), as in URDF.
    The motion turns by q + ``theta`` about ``axis`` and slides by ``d`` along it (revolute), or turns by
    ``theta`` and slides by q + ``d`` (prismatic).  ``axis`` is an exact unit vector with the joint's
    ``sign`` folded in (a sign of −1 turns the axis round and negates the offset), so q counts the
    vendor's way.  ``limits``: [lower, upper] of q (rad or m), None where not given.
    """

    type: str
    a: se.Basic
    alpha: se.Basic
    d: se.Basic
    theta: se.Basic
    form: str = "standard"
    axis: tuple[se.Basic, se.Basic, se.Basic] = (se.Integer(0), se.Integer(0), se.Integer(1))
    origin: tuple[Placement, ...] = ()
    limits: tuple[float, float] | None = None

    @property
    def constant_angles(self) -> tuple[se.Basic, ...]:
        """Every constant angle of the joint's transform (for the rational-trigonometry test)."""
        angles = (self.alpha, self.theta) + tuple(a for p in self.origin for a in p.rpy)
        return angles


@dataclass(frozen=True)
class Link:
    """Inertial data of one link, in link frame i: mass, COM, inertia about the COM; and the friction and
    drive train of joint i (which moves link i)."""

    mass: se.Basic
    com: tuple[se.Basic, se.Basic, se.Basic]
    inertia: tuple[se.Basic, ...]  # xx, yy, zz, xy, xz, yz
    viscous: se.Basic | None  # None: viscous friction of this joint is not modelled
    coulomb: se.Basic | None = None  # F_c of joint i (τ_f = F_c sgn(q̇_i)); None: not modelled
    armature: se.Basic | None = None  # reflected rotor inertia I_m·N² of joint i; None: not modelled
    gear_ratio: se.Basic | None = None  # N (motor turns per joint turn, or rad per m for a prismatic joint)
    joint_torque_limit: float | None = None  # η·N·τ_m,max from `motor_torque_limit`; None: not given


@dataclass(frozen=True)
class HandModel:
    """A hand-written model (e.g. transcribed from a paper), in q, qd and its parameters."""

    parameters: dict[str, se.Basic]  # name -> value
    M: tuple[tuple[se.Basic, ...], ...]
    Vm: tuple[tuple[se.Basic, ...], ...]
    G: tuple[se.Basic, ...] | None


@dataclass(frozen=True)
class Robot:
    """A validated robot description.  Expressions are SymEngine, numbers exact."""

    path: str
    name: str
    convention: str  # "standard" or "modified"
    gravity: tuple[se.Basic, se.Basic, se.Basic]
    constants: dict[str, se.Basic]
    joints: tuple[Joint, ...]
    links: tuple[Link, ...] | None
    tool: tuple[se.Basic, se.Basic, se.Basic]  # the tool point in the last link frame
    task: tuple[se.Basic, ...]  # in q1..qn, ee_x, ee_y, ee_z and the tool frame's rotation names
    subtask_names: tuple[str, ...]
    subtasks: tuple[se.Basic, ...]
    model: HandModel | None
    controller: ControllerSection | None = None  # None: no (or an empty) `controller:` section
    simulation: SimulationSection | None = None  # None: no (or an empty) `simulation:` section
    base: Placement | None = None  # the base frame in the world (gravity is in the world frame)
    tool_rotation: se.DenseMatrix | None = None  # tool frame in the last link frame, None: the identity
    angle_components: tuple[int, ...] = ()  # rows of x̄ that are Euler angles (their error is wrapped)
    sources: tuple[tuple[str, str], ...] = ()  # (path, SHA-256) of the files read besides the robot file
    source_text: str | None = field(default=None, repr=False)  # the text parsed (None: not from a file)

    @property
    def source_sha256(self) -> str | None:
        """SHA-256 of the robot file's bytes as they were parsed (not as the file is now)."""
        return None if self.source_text is None else hashlib.sha256(self.source_text.encode("utf-8")).hexdigest()

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def m(self) -> int:
        return len(self.task)

    @property
    def simulation_q0(self) -> tuple[se.Basic, ...] | None:
        """`simulation.q0`, the initial joint positions, if the file gives them."""
        return self.simulation.q0 if self.simulation is not None else None


def joint_symbols(n: int) -> tuple[list[se.Symbol], list[se.Symbol]]:
    """The joint positions q1..qn and velocities qd1..qdn, as used everywhere."""
    q = [se.Symbol(f"q{i + 1}") for i in range(n)]
    qd = [se.Symbol(f"qd{i + 1}") for i in range(n)]
    return q, qd
