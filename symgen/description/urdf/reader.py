"""The safe read of one URDF file: its links and joints, checked as they are read.

Part of the description stage's URDF import (:mod:`symgen.description.urdf`).  The URDF is untrusted
input like the robot file.  It is parsed with `defusedxml.ElementTree` (a maintained wrapper of the
standard library's parser that refuses DTDs, hence entity expansion and external entities) and walked
here rather than through a URDF library (yourdfpy, urdfdom-py): those turn every number into a float on
load, and symgen needs the literal text (0.333 stays 333/1000, an angle snaps to pi/2 exactly), and an
error that names the element.  Every problem is one :class:`UrdfError` line.

May import: NumPy, defusedxml, the standard library, :mod:`symgen.errors`, :mod:`symgen.description.files` (the
bounded read) and :mod:`symgen.description.walker` (the range of a physical quantity).
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import listing
from ..files import FileRefusedError, read_regular
from ..walker import MAX_PHYSICAL

MAX_URDF_BYTES = 16 << 20
MOVING = ("revolute", "continuous", "prismatic")
KNOWN_TYPES = (*MOVING, "fixed")
NUMBER_RE = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z", re.ASCII)  # ASCII: \d is any Unicode digit
# every URDF number is a length (m), angle (rad), mass (kg), inertia (kg m^2), damping, friction or effort in
# SI units: beyond this it is a typo or an attack (1e200 overflows the parallel-axis rule to inf); the range
# robot files have too
MAX_MAGNITUDE = MAX_PHYSICAL
# a principal moment within this of the robot's largest one is round-off, taken as 0 (relative)
ZERO_MOMENT = 1e-9
TRIANGLE_SLACK = 1e-6  # relative slack of I1 + I2 >= I3 (vendors print 6 digits)
MIN_AXIS_NORM = 1e-6  # an axis is a direction: scaled to unit length, exactly, by the robot-file parser


class UrdfError(ValueError):
    """A URDF problem, one line, naming the element."""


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
    armature: str | None = None  # reflected rotor inertia (MJCF's armature; URDF has none)
    offset: str | None = None  # the motion at q = 0 (MJCF: −ref, the reference position; URDF: none)
    velocity: str | None = None  # <limit velocity>: the joint speed limit, rad/s (m/s)


@dataclass
class _Inertial:
    mass: float
    com: np.ndarray  # in the link frame
    inertia: np.ndarray  # about the COM, in the link frame
    problem: str | None = None  # why the data is not physical (an error once the link is used)
    moments: np.ndarray = field(default_factory=lambda: np.zeros(3))  # principal moments, ascending
    where: str = ""  # "link 'name' inertial"
    accepted: str | None = None  # a degenerate inertia accepted (reported once the link is used)


class Tree:
    """A kinematic tree as URDF describes one: links (their inertial data in the link frame) and the
    joints between them (origin in the parent link's frame, axis in the child's).  The URDF reader
    fills it from the file, :mod:`symgen.description.mjcf` from MuJoCo's compiled model."""

    path: Path
    name: str
    sha256: str
    links: dict[str, _Inertial | None]
    joints: dict[str, _Joint]
    parent_joint: dict[str, _Joint]
    error: type[ValueError] = ValueError
    inertia_scale: float = 0.0  # the largest principal moment (what round-off is relative to); 0: exact zeros only
    degree_warnings: dict[str, list[str]] = {}  # joint name -> radian values that look like degrees (read only)

    def fail(self, message: str) -> ValueError:
        return self.error(message)

    def _check_acyclic(self) -> None:
        """Every link reaches a root through its parents.  Each link is walked once: a walk stops at a
        link an earlier walk proved rooted (the tree of a long chain took quadratic time before)."""
        rooted: set[str] = set()
        for start in self.parent_joint:
            path, on_path, link = [], set(), start
            while link in self.parent_joint and link not in rooted:
                if link in on_path:
                    raise self.fail(f"{self.path}: joint '{self.parent_joint[link].name}': closed loop")
                path.append(link)
                on_path.add(link)
                link = self.parent_joint[link].parent
            rooted.update(path)

    # -- the tree -----------------------------------------------------------------------------
    def children(self, link: str) -> list[_Joint]:
        """The joints below ``link``, in file order (an index built once: a scan per link was quadratic)."""
        if getattr(self, "_child_joints", None) is None:
            self._child_joints: dict[str, list[_Joint]] = {}
            for joint in self.joints.values():
                self._child_joints.setdefault(joint.parent, []).append(joint)
        return self._child_joints.get(link, [])

    def require_link(self, name: str, option: str) -> None:
        """``name`` (given as --``option``) is a link (body) of the file; else the error lists some of them."""
        if name not in self.links:
            raise self.fail(f"{self.path}: no {self.kind_of_link} '{name}' (--{option}); "
                            f"{self.kinds_of_link}: {listing(self.links)}")

    def chain_path(self, base: str, tip: str) -> list[_Joint]:
        """Joints from base down to tip."""
        self.require_link(base, "base")
        self.require_link(tip, "tip")
        joints, link = [], tip
        while link != base:
            if link not in self.parent_joint:
                raise self.fail(f"{self.path}: {self.kind_of_link} '{tip}' is not below {self.kind_of_link} "
                                f"'{base}'; candidate tips: {listing(self.candidate_tips(base)) or 'none'}")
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

    kind_of_link, kinds_of_link = "link", "links"  # the file's word for a link, and its plural


class _Reader(Tree):
    """One URDF file's links and joints, checked as they are read."""

    error = UrdfError

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            raw = read_regular(path, MAX_URDF_BYTES)
        except FileRefusedError as exc:
            raise UrdfError(f"{path}: {exc}") from None
        self.sha256 = hashlib.sha256(raw).hexdigest()
        self.degree_warnings: dict[str, list[str]] = {}  # joint name -> radian values that look like degrees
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
        self._judge_inertias()
        self.joints: dict[str, _Joint] = {}
        self.parent_joint: dict[str, _Joint] = {}
        for element in root.findall("joint"):
            joint = self._joint(element)
            if joint.name in self.joints:  # a dict would keep the last one and drop the first one's subtree
                raise UrdfError(f"{path}: joint '{joint.name}': defined twice (joint names must be unique)")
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
        if any(abs(float(t)) > MAX_MAGNITUDE for t in tokens):
            raise UrdfError(f"{self.path}: {where}: {text!r} is outside the accepted range "
                            f"(|x| <= {MAX_MAGNITUDE:g} in SI units)")
        return [canonical(t) for t in tokens]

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
        if mass < 0 or (mass == 0 and np.any(matrix != 0)):
            problem = f"{self.path}: {where}: non-physical mass {mass:g}"
        rotation = rpy_matrix([float(v) for v in rpy])
        return _Inertial(mass, np.array([float(v) for v in xyz]), rotation @ matrix @ rotation.T, problem,
                         np.linalg.eigvalsh(matrix), where)

    def _judge_inertias(self) -> None:
        """Degenerate but physical inertias are accepted, as Pinocchio accepts them (a point mass, a rod);
        a principal moment within ZERO_MOMENT of the file's largest moment is round-off, taken as 0
        (iCub's head: ixz = 2.4e-35 alone, principal moments ±2.4e-35).  Non-physical data stays refused."""
        scale = max((abs(i.moments).max() for i in self.links.values() if i is not None), default=0.0)
        self.inertia_scale = scale  # the largest principal moment of the file: what "round-off" is relative to
        for inertial in self.links.values():
            if inertial is None or inertial.problem is not None:
                continue
            physical, verdict = inertia_verdict(inertial.moments, scale)
            if not physical:
                inertial.problem = f"{self.path}: {inertial.where}: non-physical inertia: {verdict}"
            elif verdict and inertial.mass > 0:
                inertial.accepted = f"{inertial.where}: {verdict}"

    def _joint(self, element) -> _Joint:  # noqa: ANN001
        """One <joint>, each of its parts checked as read; its degree warnings recorded once it is read."""
        name = self._name(element, "joint")
        where = f"joint '{name}'"
        jtype = self._joint_type(element, where)
        parent, child = (self._joint_link(element, tag, where) for tag in ("parent", "child"))
        xyz, rpy = self._origin(element, where)
        axis = self._axis(element, where, jtype)
        limit, dynamics = element.find("limit"), element.find("dynamics")
        limits, limit_suspects = self._limits(limit, where, jtype)
        damping = self._non_negative(dynamics, "damping", where)
        friction = self._non_negative(dynamics, "friction", where)
        effort = self._given_bound(limit, "effort", where)
        velocity = self._given_bound(limit, "velocity", where)
        suspects = [f"{self.path}: {where} origin rpy[{k}]: {text}" for k, v in enumerate(rpy)
                    if (text := degrees_suspect(float(v), "angle"))] + limit_suspects
        if suspects:
            self.degree_warnings[name] = suspects
        return _Joint(name, jtype, parent, child, xyz, rpy, axis, limits, damping,
                      element.find("mimic") is not None, friction, effort, velocity=velocity)

    def _joint_type(self, element, where: str) -> str:  # noqa: ANN001
        jtype = element.get("type")
        if jtype not in KNOWN_TYPES:
            raise UrdfError(f"{self.path}: {where}: joint type {jtype!r} is not supported "
                            f"(expected one of {', '.join(KNOWN_TYPES)})")
        return jtype

    def _joint_link(self, element, tag: str, where: str) -> str:  # noqa: ANN001
        """The link the joint's <parent> or <child> (``tag``) names, one of the file's."""
        item = element.find(tag)
        link = item.get("link") if item is not None else None
        if link is None or link not in self.links:
            raise UrdfError(f"{self.path}: {where}: <{tag}> names no link of the file ({link!r})")
        return link

    def _axis(self, element, where: str, jtype: str) -> list[str]:  # noqa: ANN001
        """<axis xyz> (default 1 0 0); a moving joint's a direction, not (almost) zero."""
        axis_element = element.find("axis")
        axis = self._numbers(axis_element.get("xyz") if axis_element is not None else None, f"{where} axis", 3,
                             "1 0 0")
        if jtype != "fixed" and math.hypot(*(float(v) for v in axis)) < MIN_AXIS_NORM:
            raise UrdfError(f"{self.path}: {where} axis: {' '.join(axis)} is no direction (length below "
                            f"{MIN_AXIS_NORM:g})")
        return axis

    def _limits(self, limit, where: str, jtype: str) -> tuple[tuple[str, str] | None, list[str]]:  # noqa: ANN001
        """A revolute or prismatic joint's <limit lower upper> (None: not given); a revolute range that
        looks like degrees, as warnings."""
        if limit is None or jtype not in ("revolute", "prismatic") or limit.get("lower") is None \
                or limit.get("upper") is None:
            return None, []
        lower = self._numbers(limit.get("lower"), f"{where} limit lower", 1, "")[0]
        upper = self._numbers(limit.get("upper"), f"{where} limit upper", 1, "")[0]
        if float(lower) > float(upper):
            raise UrdfError(f"{self.path}: {where}: limit lower {lower} above upper {upper}")
        # lower = upper (often both 0): no limits given, as urdfdom reads it
        limits = (lower, upper) if float(lower) < float(upper) else None
        if jtype != "revolute":
            return limits, []
        return limits, [f"{self.path}: {where} limit {side}: {text}" for side, v in (("lower", lower),
                        ("upper", upper)) if (text := degrees_suspect(float(v), "limit"))]

    def _non_negative(self, dynamics, key: str, where: str) -> str | None:  # noqa: ANN001
        """<dynamics damping> or <dynamics friction> (``key``), at least 0; None when not given."""
        if dynamics is None or dynamics.get(key) is None:
            return None
        value = self._numbers(dynamics.get(key), f"{where} dynamics {key}", 1, "")[0]
        if float(value) < 0:
            raise UrdfError(f"{self.path}: {where}: negative {key} {value}")
        return value

    def _given_bound(self, limit, key: str, where: str) -> str | None:  # noqa: ANN001
        """<limit effort> or <limit velocity> (``key``); None when not given."""
        if limit is None or limit.get(key) is None:
            return None
        value = self._numbers(limit.get(key), f"{where} limit {key}", 1, "")[0]
        return value if float(value) > 0 else None  # effort 0 (common), as velocity 0, means "not given"


# 2π as a file prints it, rounded to 3 or more decimals, can lie above 2π: 6.2832 (+1.5e-5, the most),
# 6.28319 (UR's published limits, +4.7e-6); no angle in degrees is that close to 6.283
TWO_PI_AS_PRINTED = 2 * math.pi + 2e-5


def degrees_suspect(value: float, what: str) -> str | None:
    """A radian quantity that looks like degrees: an angle above 2π in magnitude (``what`` 'angle'),
    or a revolute range reaching beyond ±2π ('limit'), 2π rounded as printed counting as 2π; the message,
    or None."""
    if abs(value) <= TWO_PI_AS_PRINTED:
        return None
    kind = "wider than ±2π" if what == "limit" else "above 2π in magnitude"
    return f"{value:g} is {kind}: degrees? angles are radians (write pi/2 for 90°)"


def inertia_verdict(moments: np.ndarray, scale: float) -> tuple[bool, str]:
    """(True, '') for a positive definite inertia (principal moments ``moments``, ascending); (True, what
    is accepted) for a degenerate one ('point mass (zero inertia)', 'degenerate inertia ...'); (False,
    why) for what no rigid body has.  A moment within ZERO_MOMENT·``scale`` of zero (``scale``: the
    largest moment of the whole robot, so that a link's own round-off, 1e-35 beside a real 1e-2, counts
    as zero) is 0."""
    shown = ", ".join(f"{m:.3g}" for m in moments)
    floor = ZERO_MOMENT * max(scale, abs(moments).max())
    if moments[0] < -floor:
        return False, f"inertia about the COM must be positive semidefinite (principal moments {shown})"
    cleaned = np.where(abs(moments) <= floor, 0.0, moments)
    if cleaned[0] + cleaned[1] < cleaned[2] * (1 - TRIANGLE_SLACK):
        return False, f"principal moments {shown} violate the triangle inequality"
    if cleaned[0] > 0:
        return True, ""
    if not cleaned.any():
        return True, "point mass (zero inertia)" if not moments.any() else \
            f"point mass (principal moments {shown} taken as 0)"
    return True, (f"degenerate inertia (principal moments {shown}: {int((cleaned == 0).sum())} taken as 0; "
                  "positive semidefinite)")


def canonical(token: str) -> str:
    """A URDF number literal as the decimal text every reader agrees on: no '+', no leading zeros
    (YAML 1.1 reads `010` as 8, Pinocchio and YAML 1.2 as 10), a digit before the point."""
    sign = "-" if token.startswith("-") else ""
    body = token.lstrip("+-")
    mantissa, exponent = (body.split("e", 1) if "e" in body else body.split("E", 1) if "E" in body else (body, None))
    whole, point, fraction = mantissa.partition(".")
    whole = whole.lstrip("0") or "0"
    text = whole + (f".{fraction}" if point else "")
    if exponent is not None:
        exponent_sign = "-" if exponent.startswith("-") else ""
        text += "e" + exponent_sign + (exponent.lstrip("+-").lstrip("0") or "0")
    return sign + text


def rpy_matrix(rpy: list[float]) -> np.ndarray:
    """Rz(yaw)·Ry(pitch)·Rx(roll) in floating point."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx
