"""The robot file's own sections (name, DH table, links, task, subtasks, hand model) and `load_robot`.

Part of the description stage, the first of the flow, which knows nothing of the later ones: imports
only NumPy, SymEngine, :mod:`symgen.errors` and its siblings (:mod:`.yaml_reader` for the bytes,
:mod:`.walker` for the generic shapes, :mod:`.sections` for `controller:` and `simulation:`,
:mod:`.robot` for the result).  Every number becomes an exact SymEngine value; every expression goes
through the whitelist parser of :mod:`symgen.expr`.  Each problem is reported as one
:class:`~symgen.errors.RobotFileError` naming the file and the key path.

May import: errors, expr, the modules of its own package.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import symengine as se

from ..expr import exact_number, tree_size
from .robot import (
    MAX_JOINTS,
    HandModel,
    Joint,
    Link,
    Placement,
    Robot,
    compose_placements,
    joint_symbols,
    too_many_joints,
)
from .sections import controller_section, simulation_section
from .walker import FORBIDDEN_NAMES, IDENT_RE, NAME_RE, TASK_EULER, TASK_NAMES, Walker, is_joint_name
from .yaml_reader import read_text, read_yaml_text

# A constant whose exact value has more nodes than this (written out as a tree) is kept as its double
# value, an exact rational: a chain of constants each using the one before twice doubles the tree with
# every definition, and every later stage (differentiation, printing, evaluation) walks it written out.
MAX_CONSTANT_NODES = 200

# The name prefixes every C symbol (up to 45 more characters: <name>_double_constants_keep_double_precision)
# and names files (lib<name>-<32 hex>.so, <name>-<16 hex>/ in the cache): 64 keeps every file name far
# below the 255 bytes of Linux file systems. gcc and clang treat all characters of an identifier as
# significant (C99 guarantees only 63 internal, 31 external: arms linked together should differ early).
MAX_NAME_LENGTH = 64

TOP_KEYS = {
    "name", "convention", "gravity", "constants", "joints", "links", "tool", "base", "urdf", "mjcf",
    "task", "subtasks", "model", "controller", "simulation", "description",
}
REQUIRED_TOP = ("name", "task")
GRAVITY_RANGE = (1e-3, 1e3)  # m/s²: from a tilted bench to a centrifuge
DH_KEYS = {"a", "alpha", "d", "theta"}
FRAME_KEYS = {"origin", "axis", "offset"}
JOINT_KEYS = {"type", "sign", "limits", "velocity_limit", "acceleration_limit"} | DH_KEYS | FRAME_KEYS
PLACEMENT_KEYS = {"xyz", "rpy"}
URDF_KEYS = {"file", "base", "tip", "snap_tolerance"}
MJCF_KEYS = {"file", "base", "tip", "asset_dir"}
LINK_KEYS = {"mass", "com", "inertia", "viscous", "coulomb", "armature", "rotor_inertia", "gear_ratio",
             "motor_torque_limit", "efficiency"}
INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
MODEL_KEYS = {"parameters", "M", "Vm", "G"}


def angle_components(exprs: tuple[se.Basic, ...]) -> tuple[int, ...]:
    """Rows of x̄ that are an Euler angle (± ee_roll/ee_pitch/ee_yaw plus a constant): their error
    is wrapped to (−π, π] (2π-periodic), every other row is used as it is."""
    euler = {se.Symbol(name) for name in TASK_EULER}
    rows = []
    for k, expr in enumerate(exprs):
        symbols = expr.free_symbols
        if len(symbols) == 1 and symbols <= euler:
            (symbol,) = symbols
            if se.diff(expr, symbol) in (1, -1):
                rows.append(k)
    return tuple(rows)


def inertia_matrix(inertia: tuple[se.Basic, ...]) -> np.ndarray:
    """The 3x3 float matrix of (xx, yy, zz, xy, xz, yz)."""
    xx, yy, zz, xy, xz, yz = (float(v) for v in inertia)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def load_robot(path: str | Path, strict: bool = False) -> Robot:
    """Read and validate a robot file; raise :class:`RobotFileError` on any problem.  The file is read
    once: the Robot keeps the text it was parsed from (``source_text``, hashed as ``source_sha256``).
    Radian values that look like degrees are :attr:`Robot.warnings` (``strict``: errors)."""
    path = str(path)
    text = read_text(path)
    return dataclasses.replace(RobotParser(path, strict).robot(read_yaml_text(text, path)), source_text=text)


class RobotParser(Walker):
    """Walks the loaded YAML of one robot file into a :class:`Robot`."""

    def __init__(self, path: str, strict: bool = False) -> None:
        super().__init__(path)
        self.sources: list[tuple[str, str]] = []  # files read besides the robot file (the URDF)
        self.strict = strict  # a value that looks like degrees is an error (--strict), else a warning
        self.warnings: list[str] = []
        self.urdf_chain = False  # joints read from `urdf:` (their degree warnings name the URDF's joints)

    def radians(self, value: float | se.Basic, key: str, what: str = "angle") -> None:
        """An angle above 2π in magnitude, or a revolute limit beyond ±2π, is most likely degrees
        (`alpha: -90`, limits ±170): a warning, or with --strict an error (exit 2)."""
        from .urdf.reader import degrees_suspect  # not at the top: the urdf package imports this module

        if self.urdf_chain and key.startswith("joints"):
            return  # `urdf:`: the chain's values were judged in the URDF, named by its joints
        if text := degrees_suspect(float(value), what):
            if self.strict:
                raise self.fail(key, text + " (--strict)")
            self.warnings.append(f"{self.path}: {key}: {text}")

    # -- sections -------------------------------------------------------------------
    def robot(self, data: Any) -> Robot:
        data = self.mapping(data, "", TOP_KEYS)
        for name in REQUIRED_TOP:
            self.required(data, name, "")
        name = data["name"]
        if not isinstance(name, str) or not NAME_RE.match(name):
            raise self.fail("name", "expected an identifier matching [a-z][a-z0-9_]* (it prefixes C symbols)")
        if len(name) > MAX_NAME_LENGTH:
            raise self.fail("name", f"expected at most {MAX_NAME_LENGTH} characters (it prefixes C symbols such as "
                                    f"<name>_kinematics and names files such as lib<name>-<hash>.so), got {len(name)}")
        if "urdf" in data and "mjcf" in data:
            raise self.fail("mjcf", "give urdf: or mjcf:, not both")
        if "urdf" in data:
            data = self.from_urdf(data)
        if "mjcf" in data:
            data = self.from_mjcf(data)
        self.required(data, "joints", "")
        self.parse_constants(data.get("constants", {}))
        convention = self.convention(data)
        joints = self.parse_joints(data["joints"], convention)
        n = len(joints)
        links = self.parse_links(data["links"], n) if "links" in data else None
        model = self.parse_model(data["model"], n) if "model" in data else None
        if links is None and model is None:
            raise self.fail("links", "missing required key (needed unless a hand-written model is given)")
        q, _ = joint_symbols(n)
        kin_names = {s.name: s for s in q} | {p: se.Symbol(p) for p in TASK_NAMES}
        task = self.parse_task(data["task"], n, kin_names)
        sub_names, subtasks = self.parse_subtasks(data.get("subtasks", []), n - len(task), kin_names)
        gravity = self.gravity(data.get("gravity", [0, 0, 0]))
        tool, tool_rotation = self.tool(data.get("tool", [0, 0, 0]))
        base = self.placement(data["base"], "base") if "base" in data else None
        return Robot(
            path=self.path, name=name, convention=convention, gravity=gravity,
            constants=dict(self.constants), joints=joints, links=links, tool=tool,
            task=task, subtask_names=sub_names, subtasks=subtasks, model=model,
            controller=controller_section(self, data.get("controller", {}), n),
            simulation=simulation_section(self, data.get("simulation", {}), n, len(task)),
            base=base, tool_rotation=tool_rotation, angle_components=angle_components(task + subtasks),
            warnings=tuple(self.warnings),
            sources=tuple(self.sources),
        )

    def from_urdf(self, data: dict) -> dict:
        """`urdf: {file, base, tip}`: the chain's joints, links and tool read from the URDF (the file
        stays the source of truth), merged under the YAML's own keys."""
        from .urdf import UrdfError, read_chain

        spec = self.mapping(data["urdf"], "urdf", URDF_KEYS)
        for k in ("file", "base", "tip"):
            if not isinstance(self.required(spec, k, "urdf"), str):
                raise self.fail(f"urdf.{k}", "expected a string")
        for k in ("joints", "links", "tool", "convention"):
            if k in data:
                raise self.fail(k, "not allowed beside urdf: (the URDF gives the chain)")
        tolerance = None if "snap_tolerance" not in spec else self.real(spec["snap_tolerance"], "urdf.snap_tolerance")
        file = Path(self.path).parent / spec["file"]
        try:
            chain = read_chain(file, spec["base"], spec["tip"], tolerance, strict=self.strict, choose=False)
        except UrdfError as exc:
            raise self.fail("urdf", str(exc)) from None
        self.warnings += chain.degree_warnings
        self.urdf_chain = True
        self.sources.append((str(file), chain.sha256))
        return {**data, **chain.description()}

    def from_mjcf(self, data: dict) -> dict:
        """`mjcf: {file, base, tip, asset_dir}`: the chain read through MuJoCo's compiler (the file stays the
        source of truth), merged under the YAML's own keys as for `urdf:`.  Gravity is the robot file's.
        `asset_dir` (optional): a folder outside the model's from which its meshes may be read."""
        from .mjcf import MjcfError, read_mjcf_chain

        spec = self.mapping(data["mjcf"], "mjcf", MJCF_KEYS)
        for k in ("file", "base", "tip"):
            if not isinstance(self.required(spec, k, "mjcf"), str):
                raise self.fail(f"mjcf.{k}", "expected a string")
        for k in ("joints", "links", "tool", "convention"):
            if k in data:
                raise self.fail(k, "not allowed beside mjcf: (the MJCF model gives the chain)")
        if "asset_dir" in spec and not isinstance(spec["asset_dir"], str):
            raise self.fail("mjcf.asset_dir", "expected a string (a folder, relative to this file)")
        file = Path(self.path).parent / spec["file"]
        assets = (Path(self.path).parent / spec["asset_dir"],) if "asset_dir" in spec else ()
        try:
            chain, _ = read_mjcf_chain(file, spec["base"], spec["tip"], assets)
        except MjcfError as exc:
            raise self.fail("mjcf", str(exc)) from None
        self.sources.append((str(file), chain.sha256))
        return {**data, **chain.description()}

    def convention(self, data: dict) -> str:
        """`convention` is needed where a joint is a DH row; `frames` when every joint has an origin."""
        rows = data["joints"] if isinstance(data["joints"], list) else []
        needs_dh = any(not (isinstance(j, dict) and FRAME_KEYS & set(j)) for j in rows)
        if "convention" not in data:
            if needs_dh:
                raise self.fail("convention", "missing required key (the joints are DH rows)")
            return "frames"
        convention = data["convention"]
        if convention not in ("standard", "modified"):
            raise self.fail("convention", "expected 'standard' or 'modified'")
        return convention

    def placement(self, value: Any, key: str) -> Placement:
        """{xyz, rpy} (each optional, default 0): translation, then Rz(yaw)·Ry(pitch)·Rx(roll)."""
        item = self.mapping(value, key, PLACEMENT_KEYS)
        rpy = self.vector3(item.get("rpy", [0, 0, 0]), f"{key}.rpy")
        for k, angle in enumerate(rpy):
            self.radians(angle, f"{key}.rpy[{k}]")
        return Placement(xyz=self.vector3(item.get("xyz", [0, 0, 0]), f"{key}.xyz"), rpy=rpy)

    def tool(self, value: Any) -> tuple[tuple, se.DenseMatrix | None]:
        """The tool point [x, y, z], or a full tool frame {xyz, rpy} (or a list of them, applied in
        order) in the last link frame: (point, rotation or None)."""
        frames = isinstance(value, list) and value and all(isinstance(v, dict) for v in value)
        if isinstance(value, dict) or frames:
            items = value if isinstance(value, list) else [value]
            keys = [f"tool[{k}]" if isinstance(value, list) else "tool" for k in range(len(items))]
            rotation, point = compose_placements(tuple(self.placement(v, k) for v, k in zip(items, keys, strict=True)))
            return tuple(point), rotation
        return self.vector3(value, "tool"), None

    def parse_constants(self, value: Any) -> None:
        for cname, cvalue in self.mapping(value, "constants").items():
            key = f"constants.{cname}"
            if not IDENT_RE.match(cname) or cname in FORBIDDEN_NAMES or is_joint_name(cname):
                raise self.fail(key, "expected an identifier that is not a reserved name")
            value = self.constant_value(cvalue, key)
            if tree_size(value, MAX_CONSTANT_NODES) > MAX_CONSTANT_NODES:
                value = exact_number(float(value))  # evaluated once; later constants build on the number
            self.constants[cname] = value

    def parse_joints(self, value: Any, convention: str) -> tuple[Joint, ...]:
        items = self.sequence(value, "joints")
        if not items:
            raise self.fail("joints", "expected at least one joint")
        if len(items) > MAX_JOINTS:
            raise self.fail("joints", too_many_joints(len(items)))
        return tuple(self.parse_joint(item, f"joints[{i}]", convention) for i, item in enumerate(items))

    def parse_joint(self, item: Any, key: str, convention: str) -> Joint:
        """A DH row {type, a, alpha, d, theta} or a joint frame {type, origin, axis, offset}; both may
        have `sign` (±1: the direction q counts in), `limits` [lower, upper], `velocity_limit` and
        `acceleration_limit` (> 0, finite)."""
        item = self.mapping(item, key, JOINT_KEYS)
        jtype = self.required(item, "type", key)
        if jtype not in ("revolute", "prismatic"):
            raise self.fail(f"{key}.type", "expected 'revolute' or 'prismatic'")
        sign = item.get("sign", 1)
        if sign not in (1, -1) or isinstance(sign, bool):
            raise self.fail(f"{key}.sign", "expected 1 or -1")
        limits = self.limits(item["limits"], f"{key}.limits") if "limits" in item else None
        rates = {name: self.real(item[name], f"{key}.{name}", positive=True) if name in item else None
                 for name in ("velocity_limit", "acceleration_limit")}
        if limits is not None and jtype == "revolute":
            for k, bound in enumerate(limits):
                self.radians(bound, f"{key}.limits[{k}]", "limit")
        frame = FRAME_KEYS & set(item)
        if frame:
            mixed = sorted(DH_KEYS & set(item))
            if mixed:
                raise self.fail(f"{key}.{mixed[0]}", "a DH key beside origin/axis (give one form per joint)")
            origin = item.get("origin", {})
            origins = self.sequence(origin, f"{key}.origin") if isinstance(origin, list) else [origin]
            placements = tuple(self.placement(o, f"{key}.origin" + (f"[{k}]" if isinstance(origin, list) else ""))
                               for k, o in enumerate(origins))
            axis = self.unit_axis(self.required(item, "axis", key), f"{key}.axis")
            offset = self.quantity(item.get("offset", 0), f"{key}.offset")
            theta, d = (offset, se.Integer(0)) if jtype == "revolute" else (se.Integer(0), offset)
            return Joint(type=jtype, a=se.Integer(0), alpha=se.Integer(0), d=d * sign, theta=theta * sign,
                         form="frame", axis=tuple(c * sign for c in axis), origin=placements, limits=limits,
                         **rates)
        row = {k: self.quantity(item.get(k, 0), f"{key}.{k}") for k in ("a", "alpha", "d", "theta")}
        for k in ("alpha", "theta") if jtype == "revolute" else ("alpha",):  # a prismatic θ is an angle too,
            self.radians(row[k], f"{key}.{k}")  # but the spec names the revolute row; alpha always is
        if sign == -1:  # Rz(θ − q) = Rot(−z, q − θ): the axis turns round, the offset changes sign
            row["theta" if jtype == "revolute" else "d"] = -row["theta" if jtype == "revolute" else "d"]
        return Joint(type=jtype, form=convention, axis=(se.Integer(0), se.Integer(0), se.Integer(sign)),
                     limits=limits, **rates, **row)

    def unit_axis(self, value: Any, key: str) -> tuple[se.Basic, se.Basic, se.Basic]:
        """The axis scaled to unit length, exactly (sqrt of a rational stays symbolic)."""
        axis = self.vector3(value, key)
        norm2 = sum((c * c for c in axis), se.Integer(0))
        if float(norm2) < 1e-12:
            raise self.fail(key, "axis must not be zero")
        if norm2 == 1:
            return axis
        norm = se.sqrt(norm2)
        return tuple(se.expand(c / norm) for c in axis)

    def limits(self, value: Any, key: str) -> tuple[float, float]:
        lower, upper = self.reals(value, key, 2)
        if not lower < upper:
            raise self.fail(key, "expected [lower, upper] with lower < upper")
        return lower, upper

    def parse_links(self, value: Any, n: int) -> tuple[Link, ...]:
        items = self.sequence(value, "links", n)
        links = tuple(self.parse_link(item, f"links[{i}]") for i, item in enumerate(items))
        self.check_inertias(links)
        return links

    def parse_link(self, item: Any, key: str) -> Link:
        item = self.mapping(item, key, LINK_KEYS)
        mass = self.quantity(self.required(item, "mass", key), f"{key}.mass")
        if float(mass) <= 0:
            raise self.fail(f"{key}.mass", "mass must be positive")
        com = self.vector3(self.required(item, "com", key), f"{key}.com")
        inertia_raw = self.mapping(self.required(item, "inertia", key), f"{key}.inertia", set(INERTIA_KEYS))
        for k in INERTIA_KEYS:
            self.required(inertia_raw, k, f"{key}.inertia")
        inertia = tuple(self.quantity(inertia_raw[k], f"{key}.inertia.{k}") for k in INERTIA_KEYS)
        viscous = self.optional_nonnegative(item, "viscous", key, "viscous friction")
        coulomb = self.optional_nonnegative(item, "coulomb", key, "Coulomb friction")
        return Link(mass=mass, com=com, inertia=inertia, viscous=viscous, coulomb=coulomb, **self.drive(item, key))

    def optional_nonnegative(self, item: dict, name: str, key: str, what: str) -> se.Basic | None:
        """An optional coefficient: absent = not modelled (None), present (even 0) = modelled."""
        if name not in item:
            return None
        value = self.quantity(item[name], f"{key}.{name}")
        if float(value) < 0:
            raise self.fail(f"{key}.{name}", f"{what} must be non-negative")
        return value

    def drive(self, item: dict, key: str) -> dict[str, Any]:
        """The drive train of joint i: reflected rotor inertia (`armature`, or `rotor_inertia`·`gear_ratio`²)
        and the motor-side torque limit, turned into the joint-side one η·N·τ_m,max."""
        armature = self.optional_nonnegative(item, "armature", key, "armature")
        rotor = self.optional_nonnegative(item, "rotor_inertia", key, "rotor inertia")
        ratio = None
        if "gear_ratio" in item:
            ratio = self.quantity(item["gear_ratio"], f"{key}.gear_ratio")
            if float(ratio) <= 0:
                raise self.fail(f"{key}.gear_ratio", "gear ratio must be positive (motor turns per joint unit)")
        efficiency = self.real(item.get("efficiency", 1), f"{key}.efficiency", positive=True)
        if efficiency > 1:
            raise self.fail(f"{key}.efficiency", f"expected an efficiency in (0, 1], got {efficiency:g}")
        if rotor is not None:
            if armature is not None:
                raise self.fail(f"{key}.rotor_inertia", "give armature or rotor_inertia (with gear_ratio), not both")
            if ratio is None:
                raise self.fail(f"{key}.rotor_inertia", "rotor_inertia needs gear_ratio (armature = I_m·N²)")
            armature = rotor * ratio**2
        motor_limit = None
        if "motor_torque_limit" in item:
            motor_limit = float(self.quantity(item["motor_torque_limit"], f"{key}.motor_torque_limit"))
            if motor_limit <= 0:
                raise self.fail(f"{key}.motor_torque_limit", f"expected a positive number, got {motor_limit:g}")
            if ratio is None:
                raise self.fail(f"{key}.motor_torque_limit", "motor_torque_limit needs gear_ratio "
                                                             "(joint-side limit = efficiency·gear_ratio·limit)")
        elif "efficiency" in item:
            raise self.fail(f"{key}.efficiency", "efficiency only scales motor_torque_limit; give that too")
        joint_limit = None if motor_limit is None else efficiency * float(ratio) * motor_limit
        return {"armature": armature, "gear_ratio": ratio, "joint_torque_limit": joint_limit}

    def check_inertias(self, links: tuple[Link, ...]) -> None:
        """Each inertia about its COM is a rigid body's: positive semidefinite (a point mass, a rod, as
        `symgen import` writes them from published URDFs and Pinocchio accepts), a moment within
        ZERO_MOMENT of the robot's largest taken as 0, and the triangle inequality."""
        from .urdf.reader import inertia_verdict

        moments = [np.linalg.eigvalsh(inertia_matrix(link.inertia)) for link in links]
        scale = max((abs(m).max() for m in moments), default=0.0)
        for i, values in enumerate(moments):
            physical, verdict = inertia_verdict(values, scale)
            if not physical:
                raise self.fail(f"links[{i}].inertia", verdict)

    def gravity(self, value: Any) -> tuple[se.Basic, se.Basic, se.Basic]:
        """Zero, or a physical magnitude: the base-parameter analysis tells gravity columns from
        round-off by their size, so 1e-259 m/s² would be neither zero nor usable."""
        g = self.vector3(value, "gravity")
        magnitude = math.hypot(*(float(v) for v in g))  # no underflow for tiny components
        if magnitude != 0 and not GRAVITY_RANGE[0] <= magnitude <= GRAVITY_RANGE[1]:
            raise self.fail("gravity", f"|g| = {magnitude:.3g} m/s²: expected 0 or between "
                                       f"{GRAVITY_RANGE[0]:g} and {GRAVITY_RANGE[1]:g}")
        return g

    def parse_task(self, value: Any, n: int, names: dict[str, se.Basic]) -> tuple[se.Basic, ...]:
        items = self.sequence(value, "task")
        if not 1 <= len(items) <= n:
            raise self.fail("task", f"expected between 1 and n = {n} expressions, got {len(items)}")
        return tuple(self.smooth(self.value(v, f"task[{i}]", names), f"task[{i}]") for i, v in enumerate(items))

    def parse_subtasks(self, value: Any, count: int, names: dict[str, se.Basic]) -> tuple[tuple, tuple]:
        items = self.sequence(value, "subtasks")
        if len(items) != count:
            raise self.fail("subtasks", f"expected n - m = {count} subtasks, got {len(items)}")
        sub_names, exprs = [], []
        for i, item in enumerate(items):
            key = f"subtasks[{i}]"
            item = self.mapping(item, key, {"name", "expr"})
            sname = self.required(item, "name", key)
            if not isinstance(sname, str) or not IDENT_RE.match(sname):
                raise self.fail(f"{key}.name", "expected an identifier")
            if sname in sub_names:
                raise self.fail(f"{key}.name", f"duplicate subtask name {sname!r}")
            sub_names.append(sname)
            expr = self.value(self.required(item, "expr", key), f"{key}.expr", names)
            exprs.append(self.smooth(expr, f"{key}.expr"))
        return tuple(sub_names), tuple(exprs)

    def parse_model(self, value: Any, n: int) -> HandModel:
        data = self.mapping(value, "model", MODEL_KEYS)
        params = {}
        for pname, pvalue in self.mapping(self.required(data, "parameters", "model"), "model.parameters").items():
            key = f"model.parameters.{pname}"
            if not IDENT_RE.match(pname) or pname in self.constants or is_joint_name(pname):
                raise self.fail(key, "expected an identifier that is not a constant or joint name")
            params[pname] = self.quantity(pvalue, key)
        q, qd = joint_symbols(n)
        names = {s.name: s for s in q + qd} | {p: se.Symbol(p) for p in params}

        def matrix(name: str) -> tuple:
            rows = self.sequence(self.required(data, name, "model"), f"model.{name}", n)
            return tuple(
                tuple(self.value(v, f"model.{name}[{i}][{j}]", names)
                      for j, v in enumerate(self.sequence(row, f"model.{name}[{i}]", n)))
                for i, row in enumerate(rows)
            )

        gravity = None
        if "G" in data:
            items = self.sequence(data["G"], "model.G", n)
            gravity = tuple(self.value(v, f"model.G[{i}]", names) for i, v in enumerate(items))
        return HandModel(parameters=params, M=matrix("M"), Vm=matrix("Vm"), G=gravity)
