"""The simulated arm in MuJoCo: a second plant, built from the robot file as the Pinocchio one is.

Part of stage 7 (`symgen simulate --plant mujoco`).  Written independently of symgen's derivation:
the model is built with MuJoCo's model editor (`mujoco.MjSpec`) from the validated
:class:`~symgen.description.Robot` alone, whatever described the arm (DH rows, joint frames, a URDF
or an MJCF chain): one body per joint, placed with :func:`symgen.plant.split_row` (the same
head/tail split the Pinocchio plant uses), the link's mass, COM and inertia, a hinge or slide joint
with the file's `armature`, `viscous` (MuJoCo's `damping`) and `coulomb` (MuJoCo's `frictionloss`).
No geoms (no contacts) and no joint limits: the plant is the rigid-body dynamics of Eq. (1), as the
Pinocchio plant's.  A site ``ee`` marks the tool frame.

What differs from the Pinocchio plant is the friction: MuJoCo's frictionloss is not the force
F_c sgn(q̇) but a dry-friction constraint solved with the other constraints at each step (soft, with
MuJoCo's default `solreffriction`): a joint at rest whose torque stays below F_c stays at rest
(stiction), and there is no chattering of sgn(q̇) about q̇ = 0.  Damping is integrated as MuJoCo
does (in RK4, as a force of the state).

Integration: MuJoCo's own RK4 (`mjINT_RK4`) at h = dt/substeps, the torque τ held for the period
(zero-order hold, `qfrc_applied`), exactly as the Pinocchio plant.

May import: description, errors, plant.
"""

from __future__ import annotations

import numpy as np

from .description import Robot
from .description.mjcf.reader import collected_warnings
from .errors import HostEnvironmentError, RobotFileError
from .plant import _placement_matrix, _shift, armature_vector, coulomb_vector, split_row, viscous_vector


def _mujoco():  # noqa: ANN202 - module object
    try:
        import mujoco
    except ImportError:
        raise HostEnvironmentError("--plant mujoco needs MuJoCo (pip install 'symgen[mjcf]' or pip install mujoco)") \
            from None
    return mujoco


def _quat(rotation: np.ndarray) -> np.ndarray:
    mujoco = _mujoco()
    out = np.zeros(4)
    mujoco.mju_mat2Quat(out, np.ascontiguousarray(rotation, dtype=float).ravel())
    return out


def mujoco_model(robot: Robot, timestep: float = 1e-4, friction: bool = True):  # noqa: ANN201 - mujoco.MjModel
    """The MuJoCo model of ``robot`` (module docstring); ``friction`` False: no frictionloss (the same arm
    without its dry friction, to see what it does)."""
    mujoco = _mujoco()
    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    spec.option.gravity = [float(g) for g in robot.gravity]
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    # no contacts, no joint limits, and no silent reset to q = 0 when q̈ is not finite (`MujocoPlant.advance`)
    spec.option.disableflags |= (int(mujoco.mjtDisableBit.mjDSBL_CONTACT) | int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
                                 | int(mujoco.mjtDisableBit.mjDSBL_AUTORESET))
    viscous, coulomb, armature = viscous_vector(robot), coulomb_vector(robot), armature_vector(robot)
    base = robot.base
    parent = spec.worldbody
    previous_tail = np.eye(4) if base is None else _placement_matrix(base.xyz, base.rpy)
    for i, (joint, link) in enumerate(zip(robot.joints, robot.links, strict=True)):
        head, tail = split_row(joint)
        placement = previous_tail @ head
        body = parent.add_body(name=f"link{i + 1}", pos=placement[:3, 3], quat=_quat(placement[:3, :3]))
        # the link's data is given in link frame i = joint frame · tail
        xx, yy, zz, xy, xz, yz = (float(v) for v in link.inertia)
        about_com = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        rotation = tail[:3, :3]
        body.mass = float(link.mass)
        body.ipos = rotation @ np.array([float(c) for c in link.com]) + tail[:3, 3]
        turned = rotation @ about_com @ rotation.T
        body.fullinertia = [turned[0, 0], turned[1, 1], turned[2, 2], turned[0, 1], turned[0, 2], turned[1, 2]]
        body.explicitinertial = True
        kind = mujoco.mjtJoint.mjJNT_HINGE if joint.type == "revolute" else mujoco.mjtJoint.mjJNT_SLIDE
        body.add_joint(name=f"joint{i + 1}", type=kind, axis=[float(v) for v in joint.axis],
                       armature=float(armature[i]), damping=float(viscous[i]),
                       frictionloss=float(coulomb[i]) if friction else 0.0)
        parent, previous_tail = body, tail
    tool = _shift(*(float(v) for v in robot.tool))
    if robot.tool_rotation is not None:
        tool[:3, :3] = np.array([[float(robot.tool_rotation[r, c]) for c in range(3)] for r in range(3)])
    ee = previous_tail @ tool
    parent.add_site(name="ee", pos=ee[:3, 3], quat=_quat(ee[:3, :3]))
    try:
        return spec.compile()
    except ValueError as exc:
        raise RobotFileError(robot.path, "links", f"MuJoCo refuses the plant: {' '.join(str(exc).split())}") from None


class MujocoPlant:
    """The Pinocchio plant's interface (:class:`symgen.plant.Plant`) on MuJoCo's dynamics."""

    name = "mujoco"

    def __init__(self, robot: Robot, friction: bool = True) -> None:
        if robot.links is None:
            raise RobotFileError(robot.path, "links", "missing required key (the simulated plant needs link data)")
        self.mujoco = _mujoco()
        self.model = mujoco_model(robot, friction=friction)
        self.data = self.mujoco.MjData(self.model)
        self.n = robot.n
        self.ee_site = self.model.site("ee").id

    def _set(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0 if qd is None else qd

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) + diag(I_a), MuJoCo's (mj_fullM)."""
        self._set(q)
        self.mujoco.mj_forward(self.model, self.data)
        out = np.zeros((self.n, self.n))
        self.mujoco.mj_fullM(self.model, self.data, out)
        return out

    def tool_frame(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool point and tool frame rotation in the world frame."""
        self._set(q)
        self.mujoco.mj_kinematics(self.model, self.data)
        return np.array(self.data.site_xpos[self.ee_site]), np.array(self.data.site_xmat[self.ee_site]).reshape(3, 3)

    def end_effector(self, q: np.ndarray) -> np.ndarray:
        return self.tool_frame(q)[0]

    def advance(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, h: float,
                steps: int) -> tuple[np.ndarray, np.ndarray]:
        """``steps`` MuJoCo RK4 steps of size h with τ held constant (zero-order hold)."""
        model, data, mujoco = self.model, self.data, self.mujoco
        model.opt.timestep = h
        self._set(q, qd)
        data.qfrc_applied[:] = tau
        data.time = 0.0
        bad = data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)]
        before = bad.number
        with collected_warnings(mujoco, []):  # not MUJOCO_LOG.TXT: the loop reports the divergence
            for _ in range(steps):
                mujoco.mj_step(model, data)
                if bad.number > before:  # q̈ NaN, Inf or huge: the state is no longer a number (NaN), as
                    return np.full(self.n, np.nan), np.full(self.n, np.nan)  # the Pinocchio plant's would be
        return np.array(data.qpos), np.array(data.qvel)


def make_plant(robot: Robot, kind: str = "pinocchio"):  # noqa: ANN201 - Plant or MujocoPlant
    """The plant `symgen simulate --plant` names: Pinocchio (the default) or MuJoCo."""
    if kind == "mujoco":
        return MujocoPlant(robot)
    if kind != "pinocchio":
        raise ValueError(f"plant: expected 'pinocchio' or 'mujoco', got {kind!r}")
    from .plant import Plant

    return Plant(robot)
