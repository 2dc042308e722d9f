"""An MJCF model through MuJoCo's own compiler, as the kinematic tree the URDF import builds chains from.

Part of the description stage's MJCF import (:mod:`symgen.description.mjcf`).  MuJoCo compiles the
files :mod:`.files` read (defaults classes, `<include>`, `<compiler angle>`, euler sequences and
quaternions, inertia from geoms all mean what MuJoCo says), and symgen reads only the compiled
`mjModel`, in float64:

* each body is a link; its inertial data is MuJoCo's (`body_mass`, `body_ipos`, the principal
  `body_inertia` turned by `body_iquat`);
* a body with one hinge or slide joint hangs from its parent by that joint: its link frame is the
  body frame moved to the joint's `pos` (the axis passes through the frame's origin, as symgen's
  joint frames need), the origin is `body_pos`, `body_quat` (as rpy, Rz·Ry·Rx) and the joint's `pos`,
  the axis `jnt_axis`; MuJoCo turns the body by q − qpos0 (qpos0 = the joint's `ref`), hence the
  offset −ref; `range` (when `limited`) gives the limits, `dof_armature`, `dof_damping`,
  `dof_frictionloss` the armature, viscous and Coulomb friction;
* a body without joints hangs by a fixed joint; one with a ball or free joint, or several joints, too
  when it is off the chain (held at qpos0, MuJoCo's reference pose), and is refused on it;
* the joint-side torque limit of a chain joint is what its actuators can give: per actuator |gear| times
  its force bound, the `forcerange` (`forcelimited`) and, for a motor-like actuator (fixed gain, no bias,
  no activation), gain x `ctrlrange` (`ctrllimited`), summed over the joint's actuators and bounded by the
  joint's `actuatorfrcrange`; a symmetric bound (the smaller side of an asymmetric range).

Every number is bounded like a URDF's (|x| ≤ 1e6 in SI units) and written as the shortest text that
reads back to its float64 value.

May import: NumPy, MuJoCo (lazily), the standard library, :mod:`symgen.errors`, the URDF import's tree
(:mod:`symgen.description.urdf.reader`) and the modules of its own package.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ...errors import HostEnvironmentError
from ..urdf.reader import MAX_MAGNITUDE, Tree, _Inertial, _Joint
from .files import MjcfError, ModelFiles, read_model_files

FREE, BALL, SLIDE, HINGE = 0, 1, 2, 3  # mjtJoint
JOINT_TRANSMISSION = (0, 1)  # mjTRN_JOINT, mjTRN_JOINTINPARENT
MOTOR_LIKE = (0, 0, 0)  # (dyntype none, gaintype fixed, biastype none)


def _mujoco():  # noqa: ANN202 - module object
    try:
        import mujoco
    except ImportError:
        raise HostEnvironmentError("reading MJCF needs MuJoCo (pip install 'symgen[mjcf]' or pip install mujoco)") \
            from None
    return mujoco


def compile_model(files: ModelFiles, warnings: list[str] | None = None):  # noqa: ANN201 - mujoco.MjModel
    """MuJoCo's compiled model of ``files``; a compiler error is one :class:`MjcfError` line.  The
    compiler's warnings go to ``warnings`` (MuJoCo's default handler appends them to MUJOCO_LOG.TXT in the
    current folder: a file symgen was not asked to write)."""
    mujoco = _mujoco()
    with collected_warnings(mujoco, [] if warnings is None else warnings):
        try:
            return mujoco.MjModel.from_xml_string(files.xml, files.assets)
        except (ValueError, RuntimeError) as exc:  # RuntimeError: "Caught an unknown exception!" (a builtin mesh's)
            message = " ".join(str(exc).split())
            note = " (in the model with its includes expanded)" if files.read else ""
            raise MjcfError(f"{files.path}: MuJoCo{note}: {message}") from None


@contextmanager
def collected_warnings(mujoco, sink: list[str]) -> Iterator[list[str]]:  # noqa: ANN001 - the mujoco module
    """MuJoCo's warnings (each on one line) appended to ``sink`` while the block runs, instead of its default
    handler's: a line on stdout and an entry in MUJOCO_LOG.TXT in the current folder, a file symgen was not
    asked to write."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda text: sink.append(" ".join(str(text).split())))
    try:
        yield sink
    finally:
        mujoco.set_mju_user_warning(previous)


def text(value: float) -> str:
    """A float as the shortest text that reads back to it."""
    value = float(value)
    return "0" if value == 0 else repr(value)


def quat_matrix(quat: np.ndarray) -> np.ndarray:
    """The rotation of a unit quaternion (w, x, y, z), MuJoCo's convention."""
    w, x, y, z = (float(v) for v in quat)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def matrix_rpy(rotation: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) with rotation = Rz(yaw)·Ry(pitch)·Rx(roll) (the robot file's rpy).  The pitch
    by atan2 (well conditioned at ±π/2, where asin is not); near ±π/2 the roll is poorly determined (its
    entries scale with cos(pitch)), so the yaw is fitted to the roll found, from Rz(yaw) = R·(Ry·Rx)ᵀ:
    the rotation is reproduced to round-off at and near gimbal lock too."""
    cosine = math.hypot(rotation[0, 0], rotation[1, 0])
    pitch = math.atan2(-rotation[2, 0], cosine)
    roll = math.atan2(rotation[2, 1], rotation[2, 2]) if cosine > 0 else math.atan2(-rotation[1, 2], rotation[1, 1])
    cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    turn = np.array([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])  # Ry(pitch)·Rx(roll)
    yaw_matrix = rotation @ turn.T
    return roll, pitch, math.atan2(yaw_matrix[1, 0], yaw_matrix[0, 0])


class MjcfTree(Tree):
    """The bodies and joints of one compiled MJCF model (module docstring)."""

    error = MjcfError
    kind_of_link, kinds_of_link = "body", "bodies"

    def __init__(self, path: Path, asset_dirs: tuple[Path, ...] = ()) -> None:
        files = read_model_files(path, asset_dirs)
        self.path, self.sha256, self.files = path, files.sha256, files
        mujoco = self.mujoco = _mujoco()
        self.warnings: list[str] = []  # MuJoCo's compiler warnings (not_modelled lists them)
        model = self.model = compile_model(files, self.warnings)
        self.name = files.name
        self.body_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
                           for b in range(model.nbody)]
        self.joint_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
                            for j in range(model.njnt)]
        if len(set(self.body_names)) != model.nbody:
            duplicate = next(n for n in self.body_names if self.body_names.count(n) > 1)
            raise MjcfError(f"{path}: body '{duplicate}': two bodies of that name")
        self.links, self.joints, self.parent_joint = {}, {}, {}
        self.body_joint: dict[str, int | None] = {}  # the MuJoCo joint id of each body's moving joint
        self.shift = np.zeros((model.nbody, 3))  # each link frame's origin in its body frame (the joint's pos)
        self.refused: dict[str, str] = {}  # bodies that cannot be on the chain, and why
        for body in range(model.nbody):
            self._add_body(body)

    def _checked(self, values: np.ndarray, where: str) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        if not np.isfinite(values).all() or np.abs(values).max(initial=0.0) > MAX_MAGNITUDE:
            raise MjcfError(f"{self.path}: {where}: {values.tolist()} is outside the accepted range "
                            f"(|x| <= {MAX_MAGNITUDE:g} in SI units)")
        return values

    def _add_body(self, body: int) -> None:
        model, name = self.model, self.body_names[body]
        where = f"body '{name}'"
        mass = float(self._checked(model.body_mass[body], f"{where} mass"))
        moments = self._checked(model.body_inertia[body], f"{where} inertia")
        rotation = quat_matrix(model.body_iquat[body])
        joint_ids = list(range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body]))
        moving = [j for j in joint_ids if model.jnt_type[j] in (HINGE, SLIDE)]
        if len(joint_ids) == 1 and moving:
            self.shift[body] = self._checked(model.jnt_pos[moving[0]], f"joint '{self.joint_names[moving[0]]}' pos")
        elif joint_ids:
            kinds = {FREE: "free", BALL: "ball", SLIDE: "slide", HINGE: "hinge"}
            found = ", ".join(kinds[int(model.jnt_type[j])] for j in joint_ids)
            self.refused[name] = (f"{where}: {len(joint_ids)} joint(s) ({found}); a chain body needs exactly one "
                                  "hinge or slide joint")
        com = self._checked(model.body_ipos[body], f"{where} inertial pos") - self.shift[body]
        self.links[name] = _Inertial(mass, com, rotation @ np.diag(moments) @ rotation.T) if body else None
        if body == 0:
            return
        parent = int(model.body_parentid[body])
        turn = quat_matrix(model.body_quat[body])
        origin = (self._checked(model.body_pos[body], f"{where} pos") - self.shift[parent]
                  + turn @ self.shift[body])
        rpy = [text(v) for v in matrix_rpy(turn)]
        xyz = [text(v) for v in origin]
        joint = self._joint(body, moving[0], xyz, rpy) if len(joint_ids) == 1 and moving else \
            _Joint(f"({name})", "fixed", self.body_names[parent], name, xyz, rpy, ["1", "0", "0"], None, None, False)
        self.body_joint[name] = moving[0] if len(joint_ids) == 1 and moving else None
        self.joints[joint.name] = joint
        self.parent_joint[name] = joint

    def _joint(self, body: int, j: int, xyz: list[str], rpy: list[str]) -> _Joint:
        model, name = self.model, self.joint_names[j]
        where = f"joint '{name}'"
        dof = int(model.jnt_dofadr[j])
        axis = [text(v) for v in self._checked(model.jnt_axis[j], f"{where} axis")]
        limits = None
        if model.jnt_limited[j]:
            low, high = (float(v) for v in self._checked(model.jnt_range[j], f"{where} range"))
            if low < high:
                limits = (text(low), text(high))
        ref = float(self._checked(model.qpos0[model.jnt_qposadr[j]], f"{where} ref"))

        def positive(value: float, key: str) -> str | None:
            # the drive train matters only on the chain: a value out of range refuses the body as a chain
            # body (check_chain), not the model (Fetch's torso lift, above the arm, has damping 1e7)
            try:
                value = float(self._checked(value, f"{where} {key}"))
            except MjcfError as exc:
                self.refused.setdefault(self.body_names[body], str(exc).removeprefix(f"{self.path}: "))
                return None
            return text(value) if value > 0 else None

        return _Joint(name, "revolute" if model.jnt_type[j] == HINGE else "prismatic",
                      self.body_names[int(model.body_parentid[body])], self.body_names[body], xyz, rpy, axis, limits,
                      None if self.disabled("DAMPER") else positive(model.dof_damping[dof], "damping"), False,
                      friction=None if self.disabled("FRICTIONLOSS") else
                      positive(model.dof_frictionloss[dof], "frictionloss"),
                      effort=self.torque_limit(j), armature=positive(model.dof_armature[dof], "armature"),
                      offset=text(-ref) if ref != 0 else None)

    def torque_limit(self, j: int) -> str | None:
        """The joint-side torque (force) bound of joint ``j``'s actuators (module docstring), or None."""
        model = self.model
        total, found = 0.0, False
        for a in range(model.nu):
            if int(model.actuator_trntype[a]) not in JOINT_TRANSMISSION or int(model.actuator_trnid[a, 0]) != j:
                continue
            found = True
            bounds = []
            if model.actuator_forcelimited[a]:
                bounds.append(_symmetric(model.actuator_forcerange[a]))
            kind = (int(model.actuator_dyntype[a]), int(model.actuator_gaintype[a]), int(model.actuator_biastype[a]))
            if kind == MOTOR_LIKE and model.actuator_ctrllimited[a]:
                bounds.append(abs(float(model.actuator_gainprm[a, 0])) * _symmetric(model.actuator_ctrlrange[a]))
            if not bounds:
                return None  # an actuator without a bound: the joint has none
            total += abs(float(model.actuator_gear[a, 0])) * min(bounds)
        if model.jnt_actfrclimited[j]:
            bound = _symmetric(model.jnt_actfrcrange[j])
            total, found = (min(total, bound) if found else bound), True
        if not found or not total > 0 or not math.isfinite(total):
            return None
        return text(float(self._checked(total, f"joint '{self.joint_names[j]}' actuator bound")))

    def disabled(self, flag: str) -> bool:
        """Whether `<option><flag name="disable"/>` turns off what mjDSBL_<flag> names (GRAVITY, DAMPER,
        FRICTIONLOSS): MuJoCo then leaves it out of its dynamics (qfrc_bias has no gravity), and so does
        the import."""
        return bool(int(self.model.opt.disableflags) & int(getattr(self.mujoco.mjtDisableBit, f"mjDSBL_{flag}")))

    def gravity_in(self, base: str) -> tuple[str, str, str]:
        """MuJoCo's gravity in the base body's frame at qpos0 (symgen's world is the base body); zero where
        the model disables gravity."""
        mujoco, model = self.mujoco, self.model
        if self.disabled("GRAVITY"):
            return ("0", "0", "0")
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        body = self.body_names.index(base)
        rotation = data.xmat[body].reshape(3, 3)
        gravity = rotation.T @ self._checked(model.opt.gravity, "option gravity")
        return tuple(text(0.0 if abs(g) < 1e-15 * max(abs(gravity).max(), 1e-300) else g) for g in gravity)

    def check_chain(self, base: str, tip: str) -> None:
        """The bodies of the chain base → tip each hang by one hinge or slide joint, or none."""
        for joint in self.chain_path(base, tip):
            if joint.child in self.refused:
                raise MjcfError(f"{self.path}: {self.refused[joint.child]}")

    def check_below(self, base: str) -> None:
        """A body below ``base`` that cannot be a chain body is the reason no chain is found."""
        stack = [base]
        while stack:
            body = stack.pop()
            if body in self.refused:
                raise MjcfError(f"{self.path}: {self.refused[body]}")
            stack += [j.child for j in self.children(body)]

    def not_modelled(self, joint_names: list[str]) -> list[str]:
        """What MuJoCo models on the chain's joints and symgen does not (comments of the imported file)."""
        model, notes = self.model, []
        ids = [self.joint_names.index(name) for name in joint_names]
        springs = [self.joint_names[j] for j in ids if model.jnt_stiffness[j] > 0]
        if springs:
            notes.append(f"joint stiffness (springs) of {', '.join(springs)}")
        if model.neq:
            notes.append(f"{model.neq} equality constraint(s) of the model")
        if model.ntendon:
            notes.append(f"{model.ntendon} tendon(s) of the model")
        if np.any(model.body_gravcomp != 0):
            notes.append("gravity compensation (gravcomp) of some bodies")
        return notes + self.files.unread + [f"MuJoCo's compiler warned: {text}" for text in self.warnings]


def _symmetric(bounds: np.ndarray) -> float:
    """The symmetric bound a range [low, high] allows both ways: min(−low, high) (0 if it does not hold 0)."""
    low, high = (float(v) for v in bounds)
    return max(0.0, min(-low, high))
