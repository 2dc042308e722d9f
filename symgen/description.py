"""Robot description: a YAML file, validated into an immutable :class:`Robot`.

This is the first stage of the flow and knows nothing of the later ones.  Every
number becomes an exact SymEngine value; every expression goes through the
whitelist parser of :mod:`symgen.expr`.  Each problem is reported as one
:class:`~symgen.errors.RobotFileError` naming the file and the key path.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import symengine as se
import yaml

from .errors import RobotFileError
from .expr import FUNCTIONS, ExpressionError, exact_number, parse

MAX_FILE_BYTES = 1 << 20
NAME_RE = re.compile(r"[a-z][a-z0-9_]*\Z")
IDENT_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
TOP_KEYS = {
    "name", "convention", "gravity", "constants", "joints", "links", "tool",
    "task", "subtasks", "model", "controller", "simulation", "description",
}
REQUIRED_TOP = ("name", "convention", "joints", "task")
GRAVITY_RANGE = (1e-3, 1e3)  # m/s²: from a tilted bench to a centrifuge
JOINT_KEYS = {"type", "a", "alpha", "d", "theta"}
LINK_KEYS = {"mass", "com", "inertia", "viscous"}
INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
TASK_POINT = ("ee_x", "ee_y", "ee_z")
MODEL_KEYS = {"parameters", "M", "Vm", "G"}


@dataclass(frozen=True)
class Joint:
    """One DH row.  For revolute joints theta is the offset added to q_i; for prismatic, d."""

    type: str
    a: se.Basic
    alpha: se.Basic
    d: se.Basic
    theta: se.Basic


@dataclass(frozen=True)
class Link:
    """Inertial data of one link, in link frame i: mass, COM, inertia about the COM."""

    mass: se.Basic
    com: tuple[se.Basic, se.Basic, se.Basic]
    inertia: tuple[se.Basic, ...]  # xx, yy, zz, xy, xz, yz
    viscous: se.Basic | None  # None: friction of this joint is not modelled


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
    tool: tuple[se.Basic, se.Basic, se.Basic]
    task: tuple[se.Basic, ...]  # in q1..qn and ee_x, ee_y, ee_z
    subtask_names: tuple[str, ...]
    subtasks: tuple[se.Basic, ...]
    model: HandModel | None
    controller: dict[str, Any] = field(default_factory=dict)
    simulation: dict[str, Any] = field(default_factory=dict)
    simulation_q0: tuple[se.Basic, ...] | None = None  # initial joint positions, if given

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def m(self) -> int:
        return len(self.task)


def joint_symbols(n: int) -> tuple[list[se.Symbol], list[se.Symbol]]:
    """The joint positions q1..qn and velocities qd1..qdn, as used everywhere."""
    q = [se.Symbol(f"q{i + 1}") for i in range(n)]
    qd = [se.Symbol(f"qd{i + 1}") for i in range(n)]
    return q, qd


class _NoAliasLoader(yaml.SafeLoader):
    """Safe loader that refuses anchors and aliases (no billion-laughs expansion)."""

    def compose_node(self, parent, index):  # noqa: ANN001, ANN201 - PyYAML signature
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.YAMLError(f"YAML aliases are not allowed (line {event.start_mark.line + 1})")
        return super().compose_node(parent, index)


def load_robot(path: str | Path) -> Robot:
    """Read and validate a robot file; raise :class:`RobotFileError` on any problem."""
    path = str(path)
    try:
        raw_bytes = Path(path).read_bytes()
    except OSError as exc:
        raise RobotFileError(path, "", f"cannot read file ({exc.strerror})") from None
    if len(raw_bytes) > MAX_FILE_BYTES:
        raise RobotFileError(path, "", f"file larger than {MAX_FILE_BYTES} bytes")
    try:
        data = yaml.load(raw_bytes.decode("utf-8"), Loader=_NoAliasLoader)  # noqa: S506 - safe subclass
    except UnicodeDecodeError:
        raise RobotFileError(path, "", "file is not UTF-8 text") from None
    except yaml.YAMLError as exc:
        reason = str(exc).replace("\n", " ")
        raise RobotFileError(path, "", f"malformed YAML: {reason}") from None
    except RecursionError:
        raise RobotFileError(path, "", "malformed YAML: nested too deeply") from None
    return _Parser(path).robot(data)


class _Parser:
    """Walks the loaded YAML; every method takes the value and its key path."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.constants: dict[str, se.Basic] = {}

    def fail(self, key: str, message: str) -> RobotFileError:
        return RobotFileError(self.path, key, message)

    # -- generic shapes -------------------------------------------------------------
    def mapping(self, value: Any, key: str, allowed: set[str] | None = None) -> dict:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping, got {_kind(value)}")
        for k in value:
            if not isinstance(k, str):
                raise self.fail(key, f"keys must be strings, got {k!r}")
            if allowed is not None and k not in allowed:
                raise self.fail(_join(key, k), f"unknown key (expected one of {', '.join(sorted(allowed))})")
        return value

    def sequence(self, value: Any, key: str, length: int | None = None) -> list:
        if not isinstance(value, list):
            raise self.fail(key, f"expected a list, got {_kind(value)}")
        if length is not None and len(value) != length:
            raise self.fail(key, f"expected {length} entries, got {len(value)}")
        return value

    def required(self, data: dict, name: str, key: str) -> Any:
        if name not in data:
            raise self.fail(_join(key, name), "missing required key")
        return data[name]

    def value(self, value: Any, key: str, names: dict[str, se.Basic] | None = None) -> se.Basic:
        """A number, or an expression string in the constants (and ``names``)."""
        try:
            if isinstance(value, int | float) and not isinstance(value, bool):
                return exact_number(value)
            if isinstance(value, str):
                return parse(value, {**self.constants, **(names or {})})
            raise ExpressionError(f"expected a number or an expression, got {_kind(value)}")
        except ExpressionError as exc:
            raise self.fail(key, str(exc)) from None

    def constant_value(self, value: Any, key: str) -> se.Basic:
        result = self.value(value, key)
        if result.free_symbols:
            raise self.fail(key, "expected a constant, found a variable")
        try:
            number = float(result)
        except (TypeError, ValueError, RuntimeError):
            raise self.fail(key, "value is not a real number") from None
        if not np.isfinite(number):
            raise self.fail(key, "value is not finite")
        return result

    def vector3(self, value: Any, key: str) -> tuple[se.Basic, se.Basic, se.Basic]:
        items = self.sequence(value, key, 3)
        return tuple(self.constant_value(v, f"{key}[{i}]") for i, v in enumerate(items))

    # -- sections -------------------------------------------------------------------
    def robot(self, data: Any) -> Robot:
        data = self.mapping(data, "", TOP_KEYS)
        for name in REQUIRED_TOP:
            self.required(data, name, "")
        name = data["name"]
        if not isinstance(name, str) or not NAME_RE.match(name):
            raise self.fail("name", "expected an identifier matching [a-z][a-z0-9_]* (it prefixes C symbols)")
        convention = data["convention"]
        if convention not in ("standard", "modified"):
            raise self.fail("convention", "expected 'standard' or 'modified'")
        self.parse_constants(data.get("constants", {}))
        joints = self.parse_joints(data["joints"])
        n = len(joints)
        links = self.parse_links(data["links"], n) if "links" in data else None
        model = self.parse_model(data["model"], n) if "model" in data else None
        if links is None and model is None:
            raise self.fail("links", "missing required key (needed unless a hand-written model is given)")
        q, _ = joint_symbols(n)
        kin_names = {s.name: s for s in q} | {p: se.Symbol(p) for p in TASK_POINT}
        task = self.parse_task(data["task"], n, kin_names)
        sub_names, subtasks = self.parse_subtasks(data.get("subtasks", []), n - len(task), kin_names)
        gravity = self.gravity(data.get("gravity", [0, 0, 0]))
        tool = self.vector3(data.get("tool", [0, 0, 0]), "tool")
        simulation = self.mapping(data.get("simulation", {}), "simulation")
        q0 = None
        if "q0" in simulation:
            items = self.sequence(simulation["q0"], "simulation.q0", n)
            q0 = tuple(self.constant_value(v, f"simulation.q0[{i}]") for i, v in enumerate(items))
        return Robot(
            path=self.path, name=name, convention=convention, gravity=gravity,
            constants=dict(self.constants), joints=joints, links=links, tool=tool,
            task=task, subtask_names=sub_names, subtasks=subtasks, model=model,
            controller=self.mapping(data.get("controller", {}), "controller"),
            simulation=simulation,
            simulation_q0=q0,
        )

    def parse_constants(self, value: Any) -> None:
        for cname, cvalue in self.mapping(value, "constants").items():
            key = f"constants.{cname}"
            if not IDENT_RE.match(cname) or cname in FORBIDDEN_NAMES or _is_joint_name(cname):
                raise self.fail(key, "expected an identifier that is not a reserved name")
            self.constants[cname] = self.constant_value(cvalue, key)

    def parse_joints(self, value: Any) -> tuple[Joint, ...]:
        items = self.sequence(value, "joints")
        if not items:
            raise self.fail("joints", "expected at least one joint")
        joints = []
        for i, item in enumerate(items):
            key = f"joints[{i}]"
            item = self.mapping(item, key, JOINT_KEYS)
            jtype = self.required(item, "type", key)
            if jtype not in ("revolute", "prismatic"):
                raise self.fail(f"{key}.type", "expected 'revolute' or 'prismatic'")
            row = {k: self.constant_value(item.get(k, 0), f"{key}.{k}") for k in ("a", "alpha", "d", "theta")}
            joints.append(Joint(type=jtype, **row))
        return tuple(joints)

    def parse_links(self, value: Any, n: int) -> tuple[Link, ...]:
        items = self.sequence(value, "links", n)
        return tuple(self.parse_link(item, f"links[{i}]") for i, item in enumerate(items))

    def parse_link(self, item: Any, key: str) -> Link:
        item = self.mapping(item, key, LINK_KEYS)
        mass = self.constant_value(self.required(item, "mass", key), f"{key}.mass")
        if float(mass) <= 0:
            raise self.fail(f"{key}.mass", "mass must be positive")
        com = self.vector3(self.required(item, "com", key), f"{key}.com")
        inertia_raw = self.mapping(self.required(item, "inertia", key), f"{key}.inertia", set(INERTIA_KEYS))
        for k in INERTIA_KEYS:
            self.required(inertia_raw, k, f"{key}.inertia")
        inertia = tuple(self.constant_value(inertia_raw[k], f"{key}.inertia.{k}") for k in INERTIA_KEYS)
        self.check_inertia(inertia, f"{key}.inertia")
        viscous = None
        if "viscous" in item:
            viscous = self.constant_value(item["viscous"], f"{key}.viscous")
            if float(viscous) < 0:
                raise self.fail(f"{key}.viscous", "viscous friction must be non-negative")
        return Link(mass=mass, com=com, inertia=inertia, viscous=viscous)

    def check_inertia(self, inertia: tuple[se.Basic, ...], key: str) -> None:
        xx, yy, zz, xy, xz, yz = (float(v) for v in inertia)
        matrix = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        moments = np.linalg.eigvalsh(matrix)
        scale = max(abs(moments).max(), 1e-300)
        if moments[0] <= 1e-12 * scale:
            raise self.fail(key, "inertia about the COM must be positive definite")
        slack = 1e-9 * scale
        if moments[0] + moments[1] < moments[2] - slack:
            raise self.fail(key, "principal moments violate the triangle inequality")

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

    def smooth(self, expr: se.Basic, key: str) -> se.Basic:
        """A task or subtask must have a first and second derivative symgen can print (J̄, J̄̇):
        abs(), or atan2 with two equal arguments (SymEngine turns it into sign()), has none."""
        for symbol in sorted(expr.free_symbols, key=str):
            first = se.diff(expr, symbol)
            if _has_derivative(first) or any(_has_derivative(se.diff(first, s)) for s in first.free_symbols):
                raise self.fail(key, f"not differentiable in {symbol} (abs() or sign() inside); "
                                     "use a smooth expression")
        return expr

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
            if not IDENT_RE.match(pname) or pname in self.constants or _is_joint_name(pname):
                raise self.fail(key, "expected an identifier that is not a constant or joint name")
            params[pname] = self.constant_value(pvalue, key)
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


FORBIDDEN_NAMES = set(TASK_POINT) | {"pi", "t"} | set(FUNCTIONS)


def _is_joint_name(name: str) -> bool:
    return re.fullmatch(r"qd?\d+", name) is not None


def _join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name


def _kind(value: Any) -> str:
    return {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean",
            type(None): "nothing"}.get(type(value), type(value).__name__)


def _has_derivative(expr: se.Basic) -> bool:
    """Whether SymEngine left an unevaluated Derivative node in ``expr`` (iterative walk)."""
    stack, seen = [expr], set()
    while stack:
        node = stack.pop()
        if type(node).__name__ in ("Derivative", "Subs"):
            return True
        for arg in node.args:
            if arg not in seen:
                seen.add(arg)
                stack.append(arg)
    return False
