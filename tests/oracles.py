"""Independent numerical oracles for the kinematics and dynamics that symgen derives.

Nothing here uses symgen's kinematics or dynamics code: only the validated
:class:`symgen.Robot` (the input) is read.

* :func:`dh_fk` multiplies plain NumPy DH matrices, in either convention.
* :func:`pinocchio_model` is the Pinocchio model of :func:`symgen.plant.pinocchio_model`, built
  joint by joint from the DH table, so that ``pin.crba``, ``pin.rnea`` and friends give reference
  dynamics.  One builder serves both the simulated plant and these tests: it reads only the
  validated description and shares nothing with symgen's symbolic derivation, so it is as
  independent an oracle here as a copy, and a fault in it cannot hide in one copy only.
* :func:`task_oracle` evaluates the task and subtask expressions of the robot file
  (through SymPy, not SymEngine) at the end-effector point of :func:`end_effector`.
* :func:`random_arm` writes a random robot file and loads it with ``symgen.load_robot``.

Every DH row is split as ``T_i(q_i) = H_i · J(q_i) · L_i`` with constant ``H_i`` (the
*head*, before the joint motion), the joint motion ``J`` (``Rz(q)`` or ``Tz(q)``) and a
constant *tail* ``L_i``:

============  ==========  ==========================  =======================
convention    joint type  head H_i                    tail L_i
============  ==========  ==========================  =======================
standard      revolute    Rz(θ₀)                      Tz(d) Tx(a) Rx(α)
standard      prismatic   Rz(θ) Tz(d₀)                Tx(a) Rx(α)
modified      revolute    Rx(α) Tx(a) Rz(θ₀) Tz(d)    I
modified      prismatic   Rx(α) Tx(a) Rz(θ) Tz(d₀)    I
============  ==========  ==========================  =======================

(``Rz(q)`` commutes with ``Rz(θ₀)`` and ``Tz(d)``; ``Tz(q)`` commutes with ``Tz(d₀)``.)
Pinocchio's joint i then sits at ``L_{i-1} H_i`` in joint i−1's frame and the body of
link i (expressed in link frame i) at ``L_i`` in joint i's frame.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import symengine as se
import sympy
import yaml

import symgen
from symgen import plant

EE_NAMES = ("ee_x", "ee_y", "ee_z")
POSE_NAMES = EE_NAMES + tuple(f"ee_r{r}{c}" for r in (1, 2, 3) for c in (1, 2, 3)) + ("ee_roll", "ee_pitch", "ee_yaw")


# -- homogeneous transforms ------------------------------------------------------------
def rot_z(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    out = np.eye(4)
    out[:2, :2] = [[c, -s], [s, c]]
    return out


def rot_x(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    out = np.eye(4)
    out[1:3, 1:3] = [[c, -s], [s, c]]
    return out


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = [x, y, z]
    return out


def dh_row(joint: symgen.description.Joint) -> tuple[float, float, float, float]:
    """(a, alpha, d, theta) of one DH row as floats."""
    return float(joint.a), float(joint.alpha), float(joint.d), float(joint.theta)


def rpy_matrix(xyz, rpy) -> np.ndarray:  # noqa: ANN001
    """4x4 of a URDF placement: Trans(xyz)·Rz(yaw)·Ry(pitch)·Rx(roll)."""
    roll, pitch, yaw = (float(v) for v in rpy)
    cp, sp = np.cos(pitch), np.sin(pitch)
    ry = np.eye(4)
    ry[0, 0], ry[0, 2], ry[2, 0], ry[2, 2] = cp, sp, -sp, cp
    return trans(*(float(v) for v in xyz)) @ rot_z(yaw) @ ry @ rot_x(roll)


def axis_motion(axis: np.ndarray, angle: float, slide: float) -> np.ndarray:
    """Turn by ``angle`` about the unit ``axis`` and slide by ``slide`` along it (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    out = np.eye(4)
    out[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
    out[:3, 3] = slide * axis
    return out


def dh_matrix(joint: symgen.description.Joint, qi: float, convention: str) -> np.ndarray:
    """The 4x4 transform of one joint at joint value ``qi``, straight from the definition (a joint
    frame: its origin placements, then the motion about its axis; a DH row: the DH product)."""
    if joint.form == "frame" or list(joint.axis) != [0, 0, 1]:
        head = np.eye(4)
        for placement in joint.origin:
            head = head @ rpy_matrix(placement.xyz, placement.rpy)
        axis = np.array([float(c) for c in joint.axis])
        theta, d = float(joint.theta), float(joint.d)
        revolute = joint.type == "revolute"
        motion = axis_motion(axis, theta + qi if revolute else theta, d if revolute else d + qi)
        if joint.form == "standard":
            return motion @ trans(x=float(joint.a)) @ rot_x(float(joint.alpha))
        if joint.form == "modified":
            return rot_x(float(joint.alpha)) @ trans(x=float(joint.a)) @ motion
        return head @ motion
    convention = joint.form
    a, alpha, d, theta = dh_row(joint)
    if joint.type == "revolute":
        theta = theta + qi
    else:
        d = d + qi
    if convention == "standard":
        return rot_z(theta) @ trans(z=d) @ trans(x=a) @ rot_x(alpha)
    if convention == "modified":
        return rot_x(alpha) @ trans(x=a) @ rot_z(theta) @ trans(z=d)
    raise ValueError(convention)


def dh_fk(robot: symgen.Robot, q: np.ndarray) -> list[np.ndarray]:
    """Base-frame poses of link frames 1..n (4x4 each)."""
    pose = np.eye(4) if robot.base is None else rpy_matrix(robot.base.xyz, robot.base.rpy)
    poses = []
    for joint, qi in zip(robot.joints, np.asarray(q, dtype=float), strict=True):
        pose = pose @ dh_matrix(joint, qi, robot.convention)
        poses.append(pose)
    return poses


def tool_vector(robot: symgen.Robot) -> np.ndarray:
    return np.array([float(v) for v in robot.tool])


def end_effector(robot: symgen.Robot, q: np.ndarray) -> np.ndarray:
    """End-effector point: origin of the last frame plus R_n · tool."""
    last = dh_fk(robot, q)[-1]
    return last[:3, 3] + last[:3, :3] @ tool_vector(robot)


def tool_rotation(robot: symgen.Robot, q: np.ndarray) -> np.ndarray:
    """R_n · R_tool in the world frame."""
    rotation = dh_fk(robot, q)[-1][:3, :3]
    if robot.tool_rotation is not None:
        rotation = rotation @ np.array([[float(robot.tool_rotation[r, c]) for c in range(3)] for r in range(3)])
    return rotation


def pose_names(robot: symgen.Robot, q: np.ndarray) -> list[float]:
    """Values of ee_x .. ee_z, ee_r11 .. ee_r33, ee_roll, ee_pitch, ee_yaw (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    r = tool_rotation(robot, q)
    pitch = -np.arcsin(np.clip(r[2, 0], -1, 1))
    euler = [np.arctan2(r[2, 1], r[2, 2]), pitch, np.arctan2(r[1, 0], r[0, 0])]
    return [*end_effector(robot, q), *r.ravel(), *euler]


# -- task expressions ------------------------------------------------------------------
class TaskOracle:
    """x̄(q) = [task; subtasks] evaluated with SymPy/NumPy at the oracle's end-effector point."""

    def __init__(self, robot: symgen.Robot) -> None:
        self.robot = robot
        names = [sympy.Symbol(f"q{i + 1}") for i in range(robot.n)] + [sympy.Symbol(s) for s in POSE_NAMES]
        exprs = [sympy.sympify(e._sympy_()) for e in (*robot.task, *robot.subtasks)]
        self.rows = len(exprs)
        self._f = sympy.lambdify(names, exprs, modules="numpy")

    def __call__(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        values = self._f(*q, *pose_names(self.robot, q))
        return np.array([float(v) for v in values])


def central_difference(f, x: np.ndarray, direction: np.ndarray, h: float = 1e-3) -> np.ndarray:  # noqa: ANN001
    """d/dε f(x + ε·direction) at ε = 0, fourth-order central stencil (error O(h⁴))."""
    return (-f(x + 2 * h * direction) + 8 * f(x + h * direction)
            - 8 * f(x - h * direction) + f(x - 2 * h * direction)) / (12 * h)


def numeric_jacobian(f, x: np.ndarray, h: float = 1e-3) -> np.ndarray:  # noqa: ANN001
    """∂f/∂x column by column with :func:`central_difference`."""
    x = np.asarray(x, dtype=float)
    cols = [central_difference(f, x, np.eye(len(x))[k], h) for k in range(len(x))]
    return np.stack(cols, axis=-1)


# -- Pinocchio -------------------------------------------------------------------------
head_tail = plant.split_row  # constant parts of a DH row: T(q) = head · motion(q) · tail
viscous_vector = plant.viscous_vector  # diagonal of F_d (0 where the friction is not modelled)


def friction_torque(robot: symgen.Robot, qd: np.ndarray) -> np.ndarray:
    """F_d q̇ + F_c sgn(q̇), from the file's `viscous` and `coulomb` (0 where not modelled)."""
    coulomb = np.array([0.0 if link.coulomb is None else float(link.coulomb) for link in robot.links])
    return viscous_vector(robot) * qd + coulomb * np.sign(qd)


def inertia_matrix(link: symgen.description.Link) -> np.ndarray:
    xx, yy, zz, xy, xz, yz = (float(v) for v in link.inertia)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def pinocchio_model(robot: symgen.Robot) -> tuple[pin.Model, pin.Data]:
    """A Pinocchio model of ``robot``, with frames ``link<i>`` (link frame i) and ``ee``."""
    model = plant.pinocchio_model(robot, link_frames=True)
    return model, model.createData()


def inverse_dynamics(model: pin.Model, data: pin.Data, robot: symgen.Robot,
                     q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """τ = rnea(q, q̇, q̈) + F_d q̇ + F_c sgn(q̇) (Pinocchio's rnea ignores model.damping; it adds
    model.armature·q̈, set from the file's drive data)."""
    return pin.rnea(model, data, q, qd, qdd) + friction_torque(robot, qd)


def mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """pin.crba fills only the upper triangle: mirror it."""
    upper = np.triu(pin.crba(model, data, q))
    return upper + np.triu(upper, 1).T


# -- random robot files ----------------------------------------------------------------
def random_rotation(rng: np.random.Generator) -> np.ndarray:
    qmat, rmat = np.linalg.qr(rng.normal(size=(3, 3)))
    qmat = qmat * np.sign(np.diag(rmat))
    return qmat if np.linalg.det(qmat) > 0 else -qmat


def random_inertia(rng: np.random.Generator, mass: float) -> dict[str, float]:
    """Inertia about the COM of a solid box with random sides, randomly rotated.

    A box's principal moments are positive and satisfy the triangle inequality strictly.
    """
    x, y, z = rng.uniform(0.05, 0.5, size=3)
    principal = mass / 12 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])
    rot = random_rotation(rng)
    inertia = rot @ np.diag(principal) @ rot.T
    return {"xx": float(inertia[0, 0]), "yy": float(inertia[1, 1]), "zz": float(inertia[2, 2]),
            "xy": float(inertia[0, 1]), "xz": float(inertia[0, 2]), "yz": float(inertia[1, 2])}


def _angle(rng: np.random.Generator) -> float | str | int:
    """A DH angle: a multiple of pi/2 written as an expression, or a random number."""
    if rng.random() < 0.6:
        return str(rng.choice(["pi/2", "-pi/2", "pi", "0", "-pi"])) if rng.random() < 0.8 else 0
    return float(rng.uniform(-np.pi, np.pi))


def _joint_types(rng: np.random.Generator, n: int) -> list[str]:
    """Mostly revolute; for n ≥ 3 one to n // 3 prismatic joints at random places."""
    types = ["revolute"] * n
    if n >= 3:
        count = int(rng.integers(1, n // 3 + 1))
        for k in rng.choice(n, size=count, replace=False):
            types[int(k)] = "prismatic"
    elif rng.random() < 0.5:
        types[1] = "prismatic"
    return types


SUBTASK_FORMS = (
    "q{i}",
    "{c1:.3f}*q{i} + {c2:.3f}*q{j}",
    "sin(q{i})*cos(q{j}) + 0.5*ee_z",
    "ee_x*ee_y + q{i}**2/4",
    "atan2(ee_y + 20, ee_x + 20) - q{j}",  # both arguments stay positive: no branch cut
)


def _subtasks(rng: np.random.Generator, n: int, count: int) -> list[str]:
    offset = int(rng.integers(len(SUBTASK_FORMS)))
    out = []
    for k in range(count):
        i, j = (int(v) for v in rng.integers(1, n + 1, size=2))
        c1, c2 = rng.uniform(-1, 1, size=2)
        out.append(SUBTASK_FORMS[(k + offset) % len(SUBTASK_FORMS)].format(i=i, j=j, c1=c1, c2=c2))
    return out


def random_arm_data(rng: np.random.Generator, n: int, convention: str,
                    zero_gravity: bool = False) -> dict:
    """The YAML mapping of a random serial arm (see :func:`random_arm`)."""
    types = _joint_types(rng, n)
    joints = []
    for jtype in types:
        row: dict = {"type": jtype,
                     "a": float(rng.uniform(-0.5, 0.5)) if rng.random() < 0.8 else "L0",
                     "alpha": _angle(rng),
                     "d": float(rng.uniform(-0.5, 0.5))}
        if rng.random() < 0.7:
            row["theta"] = _angle(rng)
        joints.append(row)
    viscous = rng.random(n) < 0.5
    viscous[0], viscous[-1] = True, n == 1
    links = []
    for i in range(n):
        mass = float(rng.uniform(0.5, 5.0))
        link = {"mass": mass, "com": [float(c) for c in rng.uniform(-0.3, 0.3, size=3)],
                "inertia": random_inertia(rng, mass)}
        if viscous[i]:
            link["viscous"] = float(rng.uniform(0.05, 2.0))
        links.append(link)
    if zero_gravity:
        gravity = [0, 0, 0]
    else:
        direction = rng.normal(size=3)
        gravity = [float(g) for g in 9.81 * direction / np.linalg.norm(direction)]
    if n < 3:
        task = ["ee_x", "ee_z + 0.2*sin(q1)"]
    elif rng.random() < 0.7:
        task = list(EE_NAMES)
    else:
        task = ["ee_x", "ee_y", "ee_z + 0.1*ee_x*ee_y"]
    return {
        "name": f"random_{convention}_{n}",
        "convention": convention,
        "constants": {"L0": float(rng.uniform(-0.5, 0.5))},
        "gravity": gravity,
        "joints": joints,
        "links": links,
        "tool": [float(t) for t in rng.uniform(-0.2, 0.2, size=3)],
        "task": task,
        "subtasks": [{"name": f"s{k + 1}", "expr": e} for k, e in enumerate(_subtasks(rng, n, n - len(task)))],
    }


def random_arm(rng: np.random.Generator, n: int, convention: str, directory: str | Path | None = None,
               zero_gravity: bool = False) -> symgen.Robot:
    """Write a random robot file into ``directory`` (a fresh temporary one by default) and load it.

    Random DH a, d in [-0.5, 0.5], alpha and theta offsets among multiples of pi/2 (as
    expressions) and random values, some prismatic joints, random masses, COMs, inertias
    (positive definite, triangle inequality), viscous friction on some joints, random gravity.
    """
    if directory is None:
        directory = tempfile.mkdtemp(prefix="symgen_arm_")
    path = Path(directory) / f"random_{convention}_{n}.yaml"
    path.write_text(yaml.safe_dump(random_arm_data(rng, n, convention, zero_gravity), sort_keys=False))
    return symgen.load_robot(path)


def random_state(rng: np.random.Generator, robot: symgen.Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, q̇, q̈): revolute angles in [-π, π], prismatic strokes in [-0.5, 0.5], normal rates."""
    revolute = np.array([j.type == "revolute" for j in robot.joints])
    while True:
        q = np.where(revolute, rng.uniform(-np.pi, np.pi, robot.n), rng.uniform(-0.5, 0.5, robot.n))
        # roll-pitch-yaw rows: away from pitch = ±π/2, where their derivatives blow up (and
        # finite differences lose their digits); every other arm takes the first draw
        if not robot.angle_components or abs(tool_rotation(robot, q)[2, 0]) < 0.9:
            return q, rng.normal(size=robot.n), rng.normal(size=robot.n)


def rnea_mass_matrix(robot, q: list, phi_std: list, geometry=None) -> se.DenseMatrix:
    """M(q) column by column by symgen's Newton–Euler: M e_j = the torques at rest for q̈ = e_j, without
    gravity.  Not independent of symgen (its recursion), but of the CRBA it cross-checks."""
    from symgen.dynamics.rnea import link_geometry, rnea_torques

    n, geometry = robot.n, geometry or link_geometry(robot, q)
    zero = [se.Integer(0)] * n
    columns = [rnea_torques(robot, q, zero, zero, [se.Integer(int(i == j)) for i in range(n)], phi_std, False,
                            geometry) for j in range(n)]
    return se.DenseMatrix(n, n, [columns[c][r] for r in range(n) for c in range(n)])


def rnea_coriolis_matrix(robot, q: list, qd: list, phi_std: list, geometry=None) -> se.DenseMatrix:
    """Vm(q, q̇) column by column by symgen's symmetrised Newton–Euler: Vm e_j = B(q̇, e_j), the velocity
    terms alone (what the generated Vm computed before the composite sweep).  Not independent of symgen
    (its recursion), but of the composite sweep it cross-checks."""
    from symgen.dynamics.rnea import link_geometry, rnea_torques

    n, geometry = robot.n, geometry or link_geometry(robot, q)
    zero = [se.Integer(0)] * n
    columns = [rnea_torques(robot, q, qd, [se.Integer(int(i == j)) for i in range(n)], zero, phi_std, False,
                            geometry) for j in range(n)]
    return se.DenseMatrix(n, n, [columns[c][r] for r in range(n) for c in range(n)])


def geometric_extended_jacobian(robot, frames, q: list) -> se.DenseMatrix:
    """J̄ by the geometric chain rule (`kinematics.pose_name_rates`) in SymEngine: the sum the code
    generator builds on CasADi's graph (`codegen.task_graph`), here on symgen's kinematics to compare
    the two graphs with the differentiated J̄."""
    from symgen.kinematics import pose_geometry, pose_name_rates, pose_name_values, task_partials

    exprs = robot.task + robot.subtasks
    explicit, by_name = task_partials(exprs, q)
    rates = pose_name_rates(pose_geometry(robot, frames, exprs), se.Integer(0))
    chain = explicit
    for name, column in by_name.items():
        chain = chain + column * se.DenseMatrix(1, len(q), rates[name])
    return chain.subs(pose_name_values(robot, frames, exprs))


def example_robot_data_folder() -> Path | None:
    """The URDF folder of example-robot-data (PyPI, the test extra), installed as data under site-packages."""
    import sys

    for entry in map(Path, sys.path):
        folder = entry / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if folder.is_dir():
            return folder
    return None


UNARY = {"assign": lambda a: a, "neg": lambda a: -a, "sq": lambda a: a * a, "twice": lambda a: a + a,
         "inv": lambda a: 1.0 / a, "sin": math.sin, "cos": math.cos, "sqrt": math.sqrt}
BINARY = {"add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
          "div": lambda a, b: a / b, "atan2": math.atan2}


def run_program(program, inputs: list[np.ndarray], sizes: list[int]) -> list[np.ndarray]:
    """A printable program (`codegen.program`) interpreted instruction by instruction in Python floats:
    what the printers print, evaluated without printing."""
    work = [math.nan] * max(program.registers, 1)
    outputs = [np.full(size, np.nan) for size in sizes]
    for ins in program.instructions:
        if ins.op == "input":
            work[ins.out] = float(inputs[ins.array][ins.index])
        elif ins.op == "const":
            work[ins.out] = ins.value
        elif ins.op == "output":
            outputs[ins.array][ins.index] = work[ins.args[0]]
        elif ins.op in UNARY:
            work[ins.out] = UNARY[ins.op](work[ins.args[0]])
        else:
            work[ins.out] = BINARY[ins.op](work[ins.args[0]], work[ins.args[1]])
    return outputs
