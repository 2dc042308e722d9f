"""The YAML writer: an imported :class:`~.chain.Chain` as a complete, commented robot file.

Part of the description stage's URDF import (:mod:`symgen.description.urdf`).  Written by hand in
YAML flow style, so that numbers keep their literal text and snapped angles are quoted ('pi/2').  The URDF's
own strings (its file name, link and joint names, the robot name) reach the file only in comments, and every
line is escaped as a whole (:func:`symgen.errors.printable`: line breaks, including YAML 1.1's NEL, LS and PS,
and control characters as ``\n``, ``\x85``): a name can add no line, hence no key.  The `name:` is derived
(lower case, [a-z0-9_], at most the parser's 64 characters).

May import: the standard library, errors, :mod:`symgen.description.parser` (the name length) and :mod:`.chain`,
:mod:`.start`, :mod:`.snap` (its own package).
"""

from __future__ import annotations

import re
from pathlib import Path

from ...errors import printable
from ..parser import MAX_NAME_LENGTH
from .chain import Chain
from .snap import snap_rule
from .start import DEFAULT_SUBSTEPS, HOLD_SHARE


def _token(text: str) -> str:
    return f"'{text}'" if "pi" in text else text


def _flow(value: object) -> str:
    """YAML flow style of the chain data (numbers as their literal text, snapped angles quoted)."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    return _token(str(value))


def chain_yaml(chain: Chain, source: str, base: str, tip: str, tolerance: float | None,
               gains: dict[str, str] | None = None, gains_note: str = "") -> str:
    """A complete, commented robot file for ``chain``; ``gains``: the `controller:` values of alpha, Kr
    and Gamma as YAML flow text (`symgen.gains.Proposal.yaml_values`), with ``gains_note`` as a comment."""
    lines = [*_header_lines(chain, source, base, tip, tolerance), "", *_chain_lines(chain, tip), "",
             *_task_lines(chain), *_controller_lines(chain, gains, gains_note), *_simulation_lines(chain)]
    return "\n".join(printable(line) for line in lines) + "\n"  # no text can break a line


def _robot_name(chain: Chain) -> str:
    """The robot file's `name`: the file's own, reduced to a C identifier's letters."""
    name = re.sub(r"[^a-z0-9_]", "_", chain.name.lower()).strip("_") or "arm"
    if not name[0].isalpha():
        name = "arm_" + name
    return name[:MAX_NAME_LENGTH].rstrip("_")


def _header_lines(chain: Chain, source: str, base: str, tip: str, tolerance: float | None) -> list[str]:
    """The comments that say where the file came from and what the import did to it."""
    mjcf = chain.kind == "MJCF"
    lines = [
        f"# Imported by `symgen import` from {Path(source).name} (SHA-256 {chain.sha256}),",
        f"# chain {base} -> {tip}: {len(chain.joints)} moving joints ({', '.join(chain.joint_names)}).",
    ]
    if mjcf:
        lines += ["# Read through MuJoCo's compiler: joint i's frame is its body's frame moved to the joint's pos",
                  "# (origin, then the motion about axis); inertial data in that frame, about the COM; bodies",
                  "# without joints merged into their parent (parallel-axis rule); armature, damping, frictionloss",
                  "# -> armature, viscous, coulomb (MuJoCo's frictionloss is a dry-friction constraint, symgen's",
                  "# coulomb the force F_c sgn(qd))."]
    else:
        lines += ["# Joint frames as in URDF: joint i's frame is its child link's frame (origin, then the motion "
                  "about axis);",
                  "# inertial data in that frame, about the COM; fixed links merged into their parent "
                  "(parallel-axis rule)."]
    lines += [f"# not modelled: {note}" for note in chain.notes]
    if chain.merged:
        lines.append(f"# merged into chain links: {', '.join(chain.merged)}")
    if chain.locked:
        lines.append(f"# moving joints off the chain, locked at q = 0 and merged: {', '.join(chain.locked)}")
    if chain.accepted:
        lines.append("# degenerate inertias accepted (positive semidefinite; moments within 1e-9 of the largest taken "
                     "as 0):")
        lines += [f"#   {what}" for what in chain.accepted]
    return lines + _snap_lines(chain, tolerance)


def _snap_lines(chain: Chain, tolerance: float | None) -> list[str]:
    """The comments that list the angles the import made exact."""
    if chain.snaps and chain.kind == "MJCF":
        head = f"# angles within {tolerance:g} rad of a multiple of pi/12 (MuJoCo's float64 of it) made exact:"
    elif chain.snaps:
        head = (f"# angles snapped to exact multiples of pi/12 ({snap_rule(tolerance)}; "
                "--snap-tolerance 0 keeps the literal values):")
    else:
        return [f"# no angle snapped ({snap_rule(tolerance)})"]
    return [head, *(f"#   {snap.line()}" for snap in chain.snaps)]


def _chain_lines(chain: Chain, tip: str) -> list[str]:
    """`name`, `gravity`, `joints`, `links` and `tool`."""
    gravity = ("gravity: [" + ", ".join(chain.gravity) + "]  # MuJoCo's option gravity, in the base body's frame"
               if chain.kind == "MJCF" else "gravity: [0, 0, -9.81]  # world frame (the base link's frame): z up")
    lines = [f"name: {_robot_name(chain)}", gravity, "joints:"]
    for urdf_name, row, cont in zip(chain.joint_names, chain.joints, chain.continuous, strict=True):
        note = f"  # {urdf_name}" + (" (continuous)" if cont else "")
        lines.append(f"  - {_flow(row)}{note}")
    lines.append("links:")
    lines += [f"  - {_flow(link)}" for link in chain.links]
    tool = chain.tool if len(chain.tool) > 1 else chain.tool[0]
    return [*lines, f"tool: {_flow(tool)}  # the tip link's frame ({tip}) in the last joint's frame"]


def _task_lines(chain: Chain) -> list[str]:
    """The placeholder `task` and `subtasks`, with how they were chosen."""
    n, place = len(chain.joints), chain.placeholder
    lines = [
        "# The task and the subtasks are placeholders: replace them with the ones your application needs.",
        "# Names: ee_x ee_y ee_z (tool point), ee_r11 .. ee_r33 (tool rotation), ee_roll ee_pitch ee_yaw",
        "# (R = Rz(yaw) Ry(pitch) Rx(roll)), q1 .. qn; n - m subtasks complete the task to n rows.",
        f"# Chosen so that J̄ is well conditioned: Skeel's condition {place.score:.3g} (95th percentile over "
        f"{place.samples} configurations within the limits), median {place.median:.3g}.",
    ]
    if not place.redundant:
        lines.append(f"# n = m = {n}: not redundant (J̄ is the position Jacobian of the rows below, no subtasks).")
    lines.append(f"task: [{', '.join(place.task)}]")
    if not place.redundant:
        return [*lines, "subtasks: []"]
    lines.append("subtasks:  # PLACEHOLDERS: fill in (joint angles keep the file valid until then)")
    return lines + [f"  - {{name: s{k + 1}, expr: q{k + 1}}}" for k in place.held]


def _controller_lines(chain: Chain, gains: dict[str, str] | None, gains_note: str) -> list[str]:
    """`controller:` with the effort limits and the proposed gains, when there are any."""
    controller = []
    if any(effort is not None for effort in chain.efforts):
        limits = ", ".join(effort if effort is not None else "null" for effort in chain.efforts)
        origin = "MJCF actuators: |gear| x force bound (ctrlrange or forcerange)" if chain.kind == "MJCF" \
            else "URDF <limit effort>"
        controller.append(f"  torque_limit: [{limits}]  # {origin}, joint side (null: none given)")
    if gains:
        if gains_note:
            controller.append(f"  # {gains_note}")
        controller += [f"  {key}: {value}" for key, value in gains.items()]
    return ["controller:", *controller] if controller else []


def _simulation_lines(chain: Chain) -> list[str]:
    """`simulation:` with the start the import chose (q0, and the plant's substeps where the damping needs more)."""
    start = chain.start
    if start is None:
        return []
    where = "the middle of the joint limits" if start.middle else "the pose nearest the middle of the limits"
    lines = ["simulation:",
             f"  # q0: {where} where gravity needs at most {HOLD_SHARE:g} of each effort limit "
             f"({start.hold_share:.2f}) and J̄'s equilibrated condition is {start.condition:.3g}",
             f"  q0: [{', '.join(repr(round(v, 6)) for v in start.q0)}]"]
    if start.substeps > DEFAULT_SUBSTEPS:
        lines.append(f"  substeps: {start.substeps}  # plant RK4 at dt/{start.substeps}: the damping's "
                     f"fastest mode F_d/M is {start.stiffness:.3g} /s")
    return lines
