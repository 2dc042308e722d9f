"""The serial chain from a base link to a tip link of a URDF as symgen joint frames and link data.

Part of the description stage's URDF import (:mod:`symgen.description.urdf`): reads the file with
:mod:`.reader` and snaps its angles with :mod:`.snap`.

The chain: every moving joint (revolute, continuous = revolute without limits, prismatic) on the path
from `base` to `tip` is a symgen joint whose frame is URDF's child link frame (A = the joint origin,
preceded by the origins of the fixed joints since the last moving one, B = I, the URDF axis).  Links
that hang off a chain link through fixed joints, or through moving joints off the chain (locked at
q = 0, as Pinocchio's reduced model does), are merged into it with the parallel-axis rule; the fixed
joints after the last moving joint give the tool frame.  `<dynamics damping>` is the viscous friction,
`<dynamics friction>` the Coulomb friction (`coulomb`), `<limit effort>` the joint-side torque limit
(`controller.torque_limit` of the imported file),
`<limit lower upper>` the joint limits.  Angles within the snap tolerance of a multiple of π/12 are
replaced by the exact multiple, and every snap is listed.  The placeholder task (the tip's position
rows and the joints its subtasks hold) is the one that keeps J̄ best conditioned over the sample
(:func:`.placeholder.choose_task`); the simulation start and substeps are :func:`.start.choose_start`'s.

May import: NumPy, the standard library and the modules of its own package (:mod:`.reader`, :mod:`.snap`,
:mod:`.placeholder`, :mod:`.start`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .placeholder import Placeholder, choose_task
from .reader import MOVING, Tree, UrdfError, _Inertial, _Joint, _Reader, rpy_matrix
from .snap import SNAP_STEP, Snap, snap_angle
from .start import Start, choose_start

MAX_SNAP_TOLERANCE = SNAP_STEP / 2  # half the grid: every angle is within it of some multiple of pi/12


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
    placeholder: Placeholder | None = None  # the placeholder task: position rows and held joints
    start: Start | None = None  # simulation.q0 and substeps
    efforts: list[str | None] = field(default_factory=list)  # <limit effort> per moving joint (None: not given)
    snaps: list[Snap] = field(default_factory=list)
    locked: list[str] = field(default_factory=list)  # moving joints off the chain, merged at q = 0
    merged: list[str] = field(default_factory=list)  # links merged into a chain link
    kind: str = "URDF"  # the source format (URDF, MJCF): the file's comments name what each value came from
    gravity: tuple[str, str, str] = ("0", "0", "-9.81")  # in the base link's frame
    notes: list[str] = field(default_factory=list)  # what the import did not model (comments of the file)

    def description(self) -> dict:
        """The robot file's `joints`, `links` and `tool` for this chain."""
        return {"joints": self.joints, "links": self.links, "tool": self.tool}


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
    if not 0 <= snap_tolerance < MAX_SNAP_TOLERANCE:  # NaN fails too; at pi/24 every angle would snap
        raise UrdfError(f"snap tolerance: expected a finite angle from 0 to below pi/24 rad, got {snap_tolerance!r}")
    return chain_from_tree(_Reader(Path(path)), base, tip, snap_tolerance, only_snap)


def chain_from_tree(reader: Tree, base: str, tip: str | None, snap_tolerance: float,
                    only_snap: int | None = None, **extra: object) -> Chain:
    """The chain base → tip of a kinematic tree (a URDF's, or an MJCF model's as :mod:`symgen.description.mjcf`
    builds it); ``extra``: further :class:`Chain` fields (kind, gravity, notes)."""
    where = str(reader.path)
    kind = reader.kind_of_link
    if tip is None:
        if base not in reader.links:
            raise reader.fail(f"{where}: no {kind} '{base}' (--base); {kind}s: {', '.join(reader.links)}")
        tips = reader.candidate_tips(base)
        if not tips:
            raise reader.fail(f"{where}: no moving joint below '{base}'")
        if len(tips) != 1:
            raise reader.fail(f"{where}: several tips below '{base}'; candidate tips: {', '.join(tips)} "
                              "(choose one with --tip)")
        tip = tips[0]
    joints = reader.chain_path(base, tip)
    moving = [j for j in joints if j.type in MOVING]
    if not moving:
        raise reader.fail(f"{where}: no moving joint between '{base}' and '{tip}'")
    for joint in moving:
        if joint.mimic:
            raise reader.fail(f"{where}: joint '{joint.name}': mimic joints are not supported")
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
        if joint.offset is not None:  # MJCF's ref: q = ref is the pose of the file
            row["offset"] = joint.offset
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
                raise reader.fail(inertial.problem)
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
            raise reader.fail(f"{where}: {kind} '{link}': no inertial data (mass) on a moving {kind}")
        data = body.link_data()
        _check_body(data, f"{where}: {kind} '{link}'", reader.error)
        if moving[k].damping is not None:
            data["viscous"] = moving[k].damping
        if moving[k].friction is not None:  # Coulomb friction F_c sgn(q̇) (the drive train's `coulomb`)
            data["coulomb"] = moving[k].friction
        if moving[k].armature is not None:
            data["armature"] = moving[k].armature
        links.append(data)
    tool = pending or [{"xyz": ["0", "0", "0"], "rpy": ["0", "0", "0"]}]
    placeholder = choose_task(rows, tool)
    efforts = [joint.effort for joint in moving]
    gravity = np.array([float(g) for g in extra.get("gravity", ("0", "0", "-9.81"))])
    return Chain(placeholder=placeholder, start=choose_start(rows, links, tool, placeholder, efforts, gravity=gravity),
                 efforts=efforts,
                 name=reader.name, sha256=reader.sha256, base=base, tip=tip,
                 joints=rows, links=links, tool=tool,
                 joint_names=names, continuous=continuous, snaps=snaps, locked=sorted(locked),
                 merged=sorted(set(merged)), **extra)


def _check_body(data: dict, where: str, error: type[ValueError] = UrdfError) -> None:
    """The merged link must be a rigid body symgen accepts (positive definite about its COM)."""
    i = data["inertia"]
    xx, yy, zz, xy, xz, yz = (float(i[k]) for k in ("xx", "yy", "zz", "xy", "xz", "yz"))
    moments = np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
    if moments[0] <= 1e-12 * max(abs(moments).max(), 1e-300):
        raise error(f"{where}: zero or non-physical inertia (principal moments "
                        f"{', '.join(f'{m:.3g}' for m in moments)})")
