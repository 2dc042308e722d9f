"""URDF in: the serial chain from a base link to a tip link as symgen joint frames and link data.

Part of the description stage; imports only NumPy, `defusedxml` and the standard library.  The URDF is
untrusted input like the robot file.  It is parsed with `defusedxml.ElementTree` (a maintained wrapper of
the standard library's parser that refuses DTDs, hence entity expansion and external entities) and walked
here rather than through a URDF library (yourdfpy, urdfdom-py): those turn every number into a float on
load, and symgen needs the literal text (0.333 stays 333/1000, an angle snaps to pi/2 exactly), and an
error that names the element.

The chain: every moving joint (revolute, continuous = revolute without limits, prismatic) on the path
from `base` to `tip` is a symgen joint whose frame is URDF's child link frame (A = the joint origin,
preceded by the origins of the fixed joints since the last moving one, B = I, the URDF axis).  Links
that hang off a chain link through fixed joints, or through moving joints off the chain (locked at
q = 0, as Pinocchio's reduced model does), are merged into it with the parallel-axis rule; the fixed
joints after the last moving joint give the tool frame.  `<dynamics damping>` is the viscous friction,
`<dynamics friction>` the Coulomb friction (`coulomb`), `<limit effort>` the joint-side torque limit
(`controller.torque_limit` of the imported file),
`<limit lower upper>` the joint limits.  Angles within the snap tolerance of a multiple of π/12 are
replaced by the exact multiple, and every snap is listed.

May import: the modules of its own package.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MAX_URDF_BYTES = 16 << 20
MOVING = ("revolute", "continuous", "prismatic")
KNOWN_TYPES = (*MOVING, "fixed")
NUMBER_RE = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z")
SNAP_STEP = math.pi / 12


class UrdfError(ValueError):
    """A URDF problem, one line, naming the element."""


@dataclass(frozen=True)
class Snap:
    where: str  # e.g. joint 'joint3' origin rpy[0]
    literal: str
    exact: str  # e.g. pi/2

    def line(self) -> str:
        off = abs(float(self.literal) - _value(self.exact))
        return f"{self.where}: {self.literal} -> {self.exact} (off by {off:.2g} rad)"


@dataclass
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    xyz: list[str]
    rpy: list[str]
    axis: list[str]
    limits: tuple[str, str] | None
    damping: str | None
    mimic: bool
    friction: str | None = None  # <dynamics friction>: Coulomb friction, N·m (N)
    effort: str | None = None  # <limit effort>: the joint-side torque (force) limit


@dataclass
class _Inertial:
    mass: float
    com: np.ndarray  # in the link frame
    inertia: np.ndarray  # about the COM, in the link frame
    problem: str | None = None  # why the data is not physical (an error once the link is used)


@dataclass
class Chain:
    """The chain as robot-file data (strings for exact numbers), with what the import did."""

    name: str
    sha256: str
    base: str
    tip: str
    joints: list[dict]
    links: list[dict]
    tool: list[dict]
    joint_names: list[str]  # URDF names of the moving joints, base to tip
    continuous: list[bool]
    task_joints: list[int] = field(default_factory=list)  # 0-based: the joints the placeholder subtasks leave
    efforts: list[str | None] = field(default_factory=list)  # <limit effort> per moving joint (None: not given)
    snaps: list[Snap] = field(default_factory=list)
    locked: list[str] = field(default_factory=list)  # moving joints off the chain, merged at q = 0
    merged: list[str] = field(default_factory=list)  # links merged into a chain link

    def description(self) -> dict:
        """The robot file's `joints`, `links` and `tool` for this chain."""
        return {"joints": self.joints, "links": self.links, "tool": self.tool}


def _value(text: str) -> float:
    """The float of a number literal or of a snapped multiple of π ('pi/2', '-5*pi/12')."""
    if "pi" not in text:
        return float(text)
    sign = -1.0 if text.startswith("-") else 1.0
    body = text.lstrip("-")
    numerator, _, denominator = body.partition("/")
    factor = float(numerator.replace("*pi", "")) if numerator != "pi" else 1.0
    return sign * factor * math.pi / (float(denominator) if denominator else 1.0)


def snap_angle(literal: str, tolerance: float) -> str | None:
    """The exact multiple of π/12 within ``tolerance`` of ``literal`` (as text), or None."""
    value = float(literal)
    k = round(value / SNAP_STEP)
    if tolerance <= 0 or abs(value - k * SNAP_STEP) > tolerance or value == k * SNAP_STEP and k == 0:
        return None
    if k == 0:
        return "0"
    g = math.gcd(abs(k), 12)
    numerator, denominator = k // g, 12 // g
    head = "pi" if numerator == 1 else "-pi" if numerator == -1 else f"{numerator}*pi"
    text = head if denominator == 1 else f"{head}/{denominator}"
    return None if text == literal else text


class _Reader:
    """One URDF file's links and joints, checked as they are read."""

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            raw = path.read_bytes()
        except OSError as exc:
            raise UrdfError(f"{path}: cannot read file ({exc.strerror})") from None
        if len(raw) > MAX_URDF_BYTES:
            raise UrdfError(f"{path}: file larger than {MAX_URDF_BYTES} bytes")
        self.sha256 = hashlib.sha256(raw).hexdigest()
        root = self._parse(raw)
        if root.tag != "robot":
            raise UrdfError(f"{path}: <{root.tag}>: expected a <robot> root element")
        self.name = root.get("name", "robot")
        self.links: dict[str, _Inertial | None] = {}
        for element in root.findall("link"):
            name = self._name(element, "link")
            if name in self.links:
                raise UrdfError(f"{path}: link '{name}': defined twice")
            self.links[name] = self._inertial(element, name)
        self.joints: dict[str, _Joint] = {}
        self.parent_joint: dict[str, _Joint] = {}
        for element in root.findall("joint"):
            joint = self._joint(element)
            if joint.child in self.parent_joint:
                raise UrdfError(f"{path}: joint '{joint.name}': link '{joint.child}' already has parent joint "
                                f"'{self.parent_joint[joint.child].name}' (closed loop: not a tree)")
            self.joints[joint.name] = joint
            self.parent_joint[joint.child] = joint
        self._check_acyclic()

    def _parse(self, raw: bytes):  # noqa: ANN202 - an Element
        from defusedxml import DefusedXmlException
        from defusedxml import ElementTree as SafeXml

        try:
            return SafeXml.fromstring(raw, forbid_dtd=True, forbid_entities=True, forbid_external=True)
        except DefusedXmlException as exc:
            raise UrdfError(f"{self.path}: refused: {type(exc).__name__} (no DTDs or entities in a URDF)") from None
        except SafeXml.ParseError as exc:
            raise UrdfError(f"{self.path}: malformed XML: {exc}") from None

    def _name(self, element, kind: str) -> str:  # noqa: ANN001
        name = element.get("name")
        if not name:
            raise UrdfError(f"{self.path}: <{kind}> without a name")
        return name

    def _numbers(self, text: str | None, where: str, count: int, default: str) -> list[str]:
        tokens = (text if text is not None else default).split()
        if len(tokens) != count or not all(NUMBER_RE.match(t) for t in tokens):
            raise UrdfError(f"{self.path}: {where}: expected {count} numbers, got {text!r}")
        if not all(math.isfinite(float(t)) for t in tokens):
            raise UrdfError(f"{self.path}: {where}: not finite")
        return [t.lstrip("+") for t in tokens]

    def _origin(self, element, where: str) -> tuple[list[str], list[str]]:  # noqa: ANN001
        origin = element.find("origin")
        if origin is None:
            return ["0", "0", "0"], ["0", "0", "0"]
        return (self._numbers(origin.get("xyz"), f"{where} origin xyz", 3, "0 0 0"),
                self._numbers(origin.get("rpy"), f"{where} origin rpy", 3, "0 0 0"))

    def _inertial(self, element, name: str) -> _Inertial | None:  # noqa: ANN001
        inertial = element.find("inertial")
        if inertial is None:
            return None
        where = f"link '{name}' inertial"
        mass_element = inertial.find("mass")
        inertia_element = inertial.find("inertia")
        if mass_element is None or inertia_element is None:
            raise UrdfError(f"{self.path}: {where}: needs <mass> and <inertia>")
        mass = float(self._numbers(mass_element.get("value"), f"{where} mass", 1, "")[0])
        keys = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
        xx, yy, zz, xy, xz, yz = (float(self._numbers(inertia_element.get(k), f"{where} inertia {k}", 1, "0")[0])
                                  for k in keys)
        matrix = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        xyz, rpy = self._origin(inertial, where)
        problem = None  # reported only for the links a chain uses (a tree may hold broken unused ones)
        moments = np.linalg.eigvalsh(matrix)
        scale = max(abs(moments).max(), 1e-300)
        if mass < 0 or (mass == 0 and np.any(matrix != 0)):
            problem = f"{self.path}: {where}: non-physical mass {mass:g}"
        elif moments[0] < -1e-12 * scale or moments[0] + moments[1] < moments[2] - 1e-6 * scale:
            problem = (f"{self.path}: {where}: non-physical inertia (principal moments "
                       f"{', '.join(f'{m:.3g}' for m in moments)})")
        rotation = rpy_matrix([float(v) for v in rpy])
        return _Inertial(mass, np.array([float(v) for v in xyz]), rotation @ matrix @ rotation.T, problem)

    def _joint(self, element) -> _Joint:  # noqa: ANN001
        name = self._name(element, "joint")
        where = f"joint '{name}'"
        jtype = element.get("type")
        if jtype not in KNOWN_TYPES:
            raise UrdfError(f"{self.path}: {where}: joint type {jtype!r} is not supported "
                            f"(expected one of {', '.join(KNOWN_TYPES)})")
        links = []
        for tag in ("parent", "child"):
            item = element.find(tag)
            link = item.get("link") if item is not None else None
            if link is None or link not in self.links:
                raise UrdfError(f"{self.path}: {where}: <{tag}> names no link of the file ({link!r})")
            links.append(link)
        xyz, rpy = self._origin(element, where)
        axis_element = element.find("axis")
        axis = self._numbers(axis_element.get("xyz") if axis_element is not None else None, f"{where} axis", 3,
                             "1 0 0")
        limits, limit = None, element.find("limit")
        if limit is not None and jtype in ("revolute", "prismatic") and limit.get("lower") is not None \
                and limit.get("upper") is not None:
            lower = self._numbers(limit.get("lower"), f"{where} limit lower", 1, "")[0]
            upper = self._numbers(limit.get("upper"), f"{where} limit upper", 1, "")[0]
            if float(lower) < float(upper):
                limits = (lower, upper)
        dynamics = element.find("dynamics")
        damping = friction = effort = None
        if dynamics is not None and dynamics.get("damping") is not None:
            damping = self._numbers(dynamics.get("damping"), f"{where} dynamics damping", 1, "")[0]
            if float(damping) < 0:
                raise UrdfError(f"{self.path}: {where}: negative damping {damping}")
        if dynamics is not None and dynamics.get("friction") is not None:
            friction = self._numbers(dynamics.get("friction"), f"{where} dynamics friction", 1, "")[0]
            if float(friction) < 0:
                raise UrdfError(f"{self.path}: {where}: negative friction {friction}")
        if limit is not None and limit.get("effort") is not None:
            effort = self._numbers(limit.get("effort"), f"{where} limit effort", 1, "")[0]
            effort = effort if float(effort) > 0 else None  # effort 0 (common) means "not given"
        return _Joint(name, jtype, links[0], links[1], xyz, rpy, axis, limits, damping,
                      element.find("mimic") is not None, friction, effort)

    def _check_acyclic(self) -> None:
        for start in self.parent_joint:
            seen, link = set(), start
            while link in self.parent_joint:
                if link in seen:
                    raise UrdfError(f"{self.path}: joint '{self.parent_joint[link].name}': closed loop")
                seen.add(link)
                link = self.parent_joint[link].parent

    # -- the tree -----------------------------------------------------------------------------
    def children(self, link: str) -> list[_Joint]:
        return [j for j in self.joints.values() if j.parent == link]

    def chain_path(self, base: str, tip: str) -> list[_Joint]:
        """Joints from base down to tip."""
        for name, kind in ((base, "base"), (tip, "tip")):
            if name not in self.links:
                raise UrdfError(f"{self.path}: no link '{name}' (--{kind}); links: {', '.join(self.links)}")
        joints, link = [], tip
        while link != base:
            if link not in self.parent_joint:
                raise UrdfError(f"{self.path}: link '{tip}' is not below link '{base}'; candidate tips: "
                                f"{', '.join(self.candidate_tips(base)) or 'none'}")
            joints.append(self.parent_joint[link])
            link = joints[-1].parent
        return joints[::-1]

    def candidate_tips(self, base: str) -> list[str]:
        """Leaves below ``base`` reached through at least one moving joint."""
        tips, stack = [], [(base, False)]
        while stack:
            link, moved = stack.pop()
            below = self.children(link)
            if not below and moved:
                tips.append(link)
            stack += [(j.child, moved or j.type in MOVING) for j in below]
        return sorted(tips)


def rpy_matrix(rpy: list[float]) -> np.ndarray:
    """Rz(yaw)·Ry(pitch)·Rx(roll) in floating point."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def _pose(joint: _Joint) -> np.ndarray:
    """The joint origin at q = 0 as a 4x4 matrix."""
    out = np.eye(4)
    out[:3, :3] = rpy_matrix([float(v) for v in joint.rpy])
    out[:3, 3] = [float(v) for v in joint.xyz]
    return out


class _Body:
    """Mass, first moment and inertia about the frame origin, accumulated in one frame."""

    def __init__(self) -> None:
        self.mass, self.h, self.inertia = 0.0, np.zeros(3), np.zeros((3, 3))

    def add(self, inertial: _Inertial, pose: np.ndarray) -> None:
        rotation, origin = pose[:3, :3], pose[:3, 3]
        com = origin + rotation @ inertial.com
        about_com = rotation @ inertial.inertia @ rotation.T
        self.mass += inertial.mass
        self.h += inertial.mass * com
        # parallel-axis rule: I_o = I_c + m (cᵀc E − c cᵀ)
        self.inertia += about_com + inertial.mass * (com @ com * np.eye(3) - np.outer(com, com))

    def link_data(self) -> dict:
        com = self.h / self.mass
        about_com = self.inertia - self.mass * (com @ com * np.eye(3) - np.outer(com, com))
        return {"mass": _real(self.mass), "com": [_real(c) for c in com],
                "inertia": {"xx": _real(about_com[0, 0]), "yy": _real(about_com[1, 1]), "zz": _real(about_com[2, 2]),
                            "xy": _real(about_com[0, 1]), "xz": _real(about_com[0, 2]),
                            "yz": _real(about_com[1, 2])}}


def _real(value: float) -> str:
    """A float as the shortest text that reads back to it (exact in symgen: its binary value)."""
    value = float(value)
    return "0" if value == 0 else repr(value)


def read_chain(path: str | Path, base: str, tip: str | None, snap_tolerance: float = 1e-4,
               only_snap: int | None = None) -> Chain:
    """The chain base → tip of the URDF at ``path`` (``tip`` None: the only candidate tip).
    ``only_snap``: apply only that snap (by index in the full list), to measure its effect."""
    reader = _Reader(Path(path))
    where = str(path)
    if tip is None:
        if base not in reader.links:
            raise UrdfError(f"{where}: no link '{base}' (--base); links: {', '.join(reader.links)}")
        tips = reader.candidate_tips(base)
        if not tips:
            raise UrdfError(f"{where}: no moving joint below '{base}'")
        if len(tips) != 1:
            raise UrdfError(f"{where}: several tips below '{base}'; candidate tips: {', '.join(tips)} "
                            "(choose one with --tip)")
        tip = tips[0]
    joints = reader.chain_path(base, tip)
    moving = [j for j in joints if j.type in MOVING]
    if not moving:
        raise UrdfError(f"{where}: no moving joint between '{base}' and '{tip}'")
    for joint in moving:
        if joint.mimic:
            raise UrdfError(f"{where}: joint '{joint.name}': mimic joints are not supported")
    snaps: list[Snap] = []

    def angle(literal: str, place: str) -> str:
        exact = snap_angle(literal, snap_tolerance)
        if exact is None:
            return literal
        snaps.append(Snap(place, literal, exact))
        return exact if only_snap is None or only_snap == len(snaps) - 1 else literal

    def placement(joint: _Joint) -> dict:
        rpy = [angle(v, f"joint '{joint.name}' origin rpy[{k}]") for k, v in enumerate(joint.rpy)]
        return {"xyz": list(joint.xyz), "rpy": rpy}

    chain_links = [j.child for j in moving]
    on_path = {j.name for j in joints}
    rows, links, names, continuous, pending = [], [], [], [], []
    locked, merged = [], []
    for joint in joints:
        pending.append(placement(joint))
        if joint.type not in MOVING:
            continue
        row = {"type": "prismatic" if joint.type == "prismatic" else "revolute",
               "origin": pending if len(pending) > 1 else pending[0], "axis": list(joint.axis)}
        if joint.limits is not None:
            row["limits"] = list(joint.limits)
        rows.append(row)
        names.append(joint.name)
        continuous.append(joint.type == "continuous")
        pending = []
    # the bodies of each chain link: the link, and everything below it that is not the next chain joint
    for k, link in enumerate(chain_links):
        body = _Body()
        stack = [(link, np.eye(4))]
        while stack:
            name, pose = stack.pop()
            inertial = reader.links[name]
            if inertial is not None and inertial.problem is not None:
                raise UrdfError(inertial.problem)
            if inertial is not None and inertial.mass > 0:
                body.add(inertial, pose)
            if name != link:
                merged.append(name)
            for child in reader.children(name):
                if child.name in on_path and child.type in MOVING:
                    continue  # the next moving joint of the chain starts the next link
                if child.type in MOVING:
                    locked.append(child.name)
                stack.append((child.child, pose @ _pose(child)))
        if body.mass <= 0:
            raise UrdfError(f"{where}: link '{link}': no inertial data (mass) on a moving link")
        data = body.link_data()
        _check_body(data, f"{where}: link '{link}'")
        if moving[k].damping is not None:
            data["viscous"] = moving[k].damping
        if moving[k].friction is not None:  # Coulomb friction F_c sgn(q̇) (the drive train's `coulomb`)
            data["coulomb"] = moving[k].friction
        links.append(data)
    tool = pending or [{"xyz": ["0", "0", "0"], "rpy": ["0", "0", "0"]}]
    task_joints = _position_joints(rows, tool)
    return Chain(task_joints=task_joints, efforts=[joint.effort for joint in moving],
                 name=reader.name, sha256=reader.sha256, base=base, tip=tip,
                 joints=rows, links=links, tool=tool,
                 joint_names=names, continuous=continuous, snaps=snaps, locked=sorted(locked),
                 merged=sorted(set(merged)))


def _position_joints(rows: list[dict], tool: list[dict], seed: int = 0) -> list[int]:
    """The (up to) 3 joints that move the tip point best, by the smallest singular value of their
    columns of the position Jacobian at a few random configurations: the placeholder subtasks fix
    the others (q_k), so J̄ stays invertible (a spherical shoulder or a tip on the last axis would
    make other choices singular everywhere)."""
    from itertools import combinations

    def placement(item: dict) -> np.ndarray:
        out = np.eye(4)
        out[:3, :3] = rpy_matrix([_value(str(v)) for v in item["rpy"]])
        out[:3, 3] = [_value(str(v)) for v in item["xyz"]]
        return out

    def tip(q: np.ndarray) -> np.ndarray:
        pose = np.eye(4)
        for row, qi in zip(rows, q, strict=True):
            for item in row["origin"] if isinstance(row["origin"], list) else [row["origin"]]:
                pose = pose @ placement(item)
            axis = np.array([_value(str(v)) for v in row["axis"]])
            axis = axis / np.linalg.norm(axis)
            motion = np.eye(4)
            if row["type"] == "revolute":
                k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
                motion[:3, :3] = np.eye(3) + np.sin(qi) * k + (1 - np.cos(qi)) * k @ k
            else:
                motion[:3, 3] = qi * axis
            pose = pose @ motion
        for item in tool:
            pose = pose @ placement(item)
        return pose[:3, 3]

    n, m = len(rows), min(3, len(rows))
    rng = np.random.default_rng(seed)
    score = dict.fromkeys(combinations(range(n), m), np.inf)
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, n)
        jac = np.column_stack([(tip(q + 1e-6 * e) - tip(q - 1e-6 * e)) / 2e-6 for e in np.eye(n)])
        for cols in score:
            score[cols] = min(score[cols], np.linalg.svd(jac[:, cols], compute_uv=False)[-1])
    return list(max(score, key=score.get))


def _check_body(data: dict, where: str) -> None:
    """The merged link must be a rigid body symgen accepts (positive definite about its COM)."""
    i = data["inertia"]
    xx, yy, zz, xy, xz, yz = (float(i[k]) for k in ("xx", "yy", "zz", "xy", "xz", "yz"))
    moments = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
    if moments[0] <= 1e-12 * max(abs(moments).max(), 1e-300):
        raise UrdfError(f"{where}: zero or non-physical inertia (principal moments "
                        f"{', '.join(f'{m:.3g}' for m in moments)})")


def _token(text: str) -> str:
    return f"'{text}'" if "pi" in text else text


def _flow(value: object) -> str:
    """YAML flow style of the chain data (numbers as their literal text, snapped angles quoted)."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    return _token(str(value))


def chain_yaml(chain: Chain, source: str, base: str, tip: str, tolerance: float) -> str:
    """A complete, commented robot file for ``chain``."""
    n = len(chain.joints)
    name = re.sub(r"[^a-z0-9_]", "_", chain.name.lower()).strip("_") or "arm"
    if not name[0].isalpha():
        name = "arm_" + name
    lines = [
        f"# Imported by `symgen import` from {Path(source).name} (SHA-256 {chain.sha256}),",
        f"# chain {base} -> {tip}: {n} moving joints ({', '.join(chain.joint_names)}).",
        "# Joint frames as in URDF: joint i's frame is its child link's frame (origin, then the motion about axis);",
        "# inertial data in that frame, about the COM; fixed links merged into their parent (parallel-axis rule).",
    ]
    if chain.merged:
        lines.append(f"# merged into chain links: {', '.join(chain.merged)}")
    if chain.locked:
        lines.append(f"# moving joints off the chain, locked at q = 0 and merged: {', '.join(chain.locked)}")
    if chain.snaps:
        lines.append(f"# angles snapped to exact multiples of pi/12 (tolerance {tolerance:g} rad; "
                     "--snap-tolerance 0 keeps the literal values):")
        lines += [f"#   {snap.line()}" for snap in chain.snaps]
    else:
        lines.append(f"# no angle snapped (tolerance {tolerance:g} rad)")
    lines += ["", f"name: {name}", "gravity: [0, 0, -9.81]  # world frame (the base link's frame): z up", "joints:"]
    for urdf_name, row, cont in zip(chain.joint_names, chain.joints, chain.continuous, strict=True):
        note = f"  # {urdf_name}" + (" (continuous)" if cont else "")
        lines.append(f"  - {_flow(row)}{note}")
    lines.append("links:")
    lines += [f"  - {_flow(link)}" for link in chain.links]
    tool = chain.tool if len(chain.tool) > 1 else chain.tool[0]
    lines += [f"tool: {_flow(tool)}  # the tip link's frame ({tip}) in the last joint's frame", ""]
    lines += [
        "# The task and the subtasks are placeholders: replace them with the ones your application needs.",
        "# Names: ee_x ee_y ee_z (tool point), ee_r11 .. ee_r33 (tool rotation), ee_roll ee_pitch ee_yaw",
        "# (R = Rz(yaw) Ry(pitch) Rx(roll)), q1 .. qn; n - m subtasks complete the task to n rows.",
    ]
    m = min(3, n)
    lines.append(f"task: [{', '.join(('ee_x', 'ee_y', 'ee_z')[:m])}]")
    if n > m:
        lines.append("subtasks:  # PLACEHOLDERS: fill in (joint angles keep the file valid until then)")
        lines += [f"  - {{name: s{k + 1}, expr: q{k + 1}}}" for k in range(n) if k not in chain.task_joints]
    else:
        lines.append("subtasks: []")
    if any(effort is not None for effort in chain.efforts):
        limits = ", ".join(effort if effort is not None else "null" for effort in chain.efforts)
        lines += ["controller:", f"  torque_limit: [{limits}]  # URDF <limit effort>, joint side (null: none given)"]
    return "\n".join(lines) + "\n"
