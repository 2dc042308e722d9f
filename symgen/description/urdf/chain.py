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
(`controller.torque_limit` of the imported file), `<limit lower upper>` the joint limits, `<limit
velocity>` (where positive) the joint's `velocity_limit`.  Angles within the snap tolerance of a multiple
of π/12 are replaced by the exact multiple, and every snap is listed.  The placeholder task (the tip's position
rows and the joints its subtasks hold) is the one that keeps J̄ best conditioned over the sample
(:func:`.placeholder.choose_task`); the simulation start and substeps are :func:`.start.choose_start`'s.

May import: NumPy, the standard library, :mod:`symgen.errors`, :mod:`symgen.numeric`, the modules of its own
package (:mod:`.reader`, :mod:`.snap`, :mod:`.placeholder`, :mod:`.start`) and :mod:`..robot` (the joint limit).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import listing
from ...numeric import random_configurations
from ..robot import MAX_JOINTS, too_many_joints
from .placeholder import Placeholder, choose_task, limits
from .reader import MOVING, ZERO_MOMENT, Tree, UrdfError, _Inertial, _Joint, _Reader, inertia_verdict, rpy_matrix
from .snap import SNAP_STEP, Snap, snap_angle
from .start import Start, choose_start, gravity_and_mass

SINGULAR_M = 1e-12  # M(q) relative to its largest entry: an eigenvalue or diagonal entry below is zero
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
    accepted: list[str] = field(default_factory=list)  # degenerate inertias accepted (point masses, round-off)
    degree_warnings: list[str] = field(default_factory=list)  # radian values on the path that look like degrees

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

    def link_data(self, scale: float) -> dict:
        """The robot file's link data; an inertia about the COM that is all round-off (a point mass
        moved by the parallel-axis rule: moments ~1e-18) is written as exact zeros."""
        com = self.h / self.mass
        about_com = self.inertia - self.mass * (com @ com * np.eye(3) - np.outer(com, com))
        if np.all(abs(np.linalg.eigvalsh(about_com)) <= ZERO_MOMENT * scale):
            about_com = np.zeros((3, 3))
        return {"mass": _real(self.mass), "com": [_real(c) for c in com],
                "inertia": {"xx": _real(about_com[0, 0]), "yy": _real(about_com[1, 1]), "zz": _real(about_com[2, 2]),
                            "xy": _real(about_com[0, 1]), "xz": _real(about_com[0, 2]),
                            "yz": _real(about_com[1, 2])}}


def _real(value: float) -> str:
    """A float as the shortest text that reads back to it (exact in symgen: its binary value)."""
    value = float(value)
    return "0" if value == 0 else repr(value)


def read_chain(path: str | Path, base: str, tip: str | None, snap_tolerance: float | None = None,
               only_snap: int | None = None, strict: bool = False, choose: bool = True) -> Chain:
    """The chain base → tip of the URDF at ``path`` (``tip`` None: the only candidate tip).
    ``snap_tolerance``: None snaps the angles printed as multiples of π/12 (:mod:`.snap`), a number
    every angle within it of one (0: none).
    ``only_snap``: apply only that snap (by index in the full list), to measure its effect.
    ``strict``: an angle or revolute limit that looks like degrees (above 2π) is an error, not a warning.
    ``choose`` False: no placeholder task and start (what `urdf:` in a robot file and the snap costs
    need: the chain alone; choosing them is most of an import's time on a 10-joint arm)."""
    if snap_tolerance is not None and not 0 <= snap_tolerance < MAX_SNAP_TOLERANCE:  # NaN fails; pi/24 snaps all
        raise UrdfError(f"snap tolerance: expected a finite angle from 0 to below pi/24 rad, got {snap_tolerance!r}")
    return chain_from_tree(_Reader(Path(path)), base, tip, snap_tolerance, only_snap, strict=strict, choose=choose)


def chain_from_tree(reader: Tree, base: str, tip: str | None, snap_tolerance: float | None,
                    only_snap: int | None = None, strict: bool = False, choose: bool = True,
                    **extra: object) -> Chain:
    """The chain base → tip of a kinematic tree (a URDF's, or an MJCF model's as :mod:`symgen.description.mjcf`
    builds it); ``extra``: further :class:`Chain` fields (kind, gravity, notes)."""
    where = str(reader.path)
    tip = tip if tip is not None else _only_tip(reader, base)
    joints = reader.chain_path(base, tip)
    moving = [j for j in joints if j.type in MOVING]
    degree_warnings = [line for j in joints for line in reader.degree_warnings.get(j.name, [])]
    if strict and degree_warnings:
        raise reader.fail(degree_warnings[0] + " (--strict)")
    _check_moving(reader, moving, base, tip)
    snapper = _Snapper(snap_tolerance, only_snap)
    rows, tool = _joint_rows(joints, snapper)
    merge = _Merge(reader, {j.name for j in joints})
    links = [merge.chain_link(joint) for joint in moving]
    _check_mass_matrix(rows, links, [j.name for j in moving], where)
    placeholder = choose_task(rows, tool) if choose else None
    efforts = [joint.effort for joint in moving]
    gravity = np.array([float(g) for g in extra.get("gravity", ("0", "0", "-9.81"))])
    start = choose_start(rows, links, tool, placeholder, efforts, gravity=gravity) if choose else None
    return Chain(placeholder=placeholder, start=start, efforts=efforts,
                 name=reader.name, sha256=reader.sha256, base=base, tip=tip,
                 joints=rows, links=links, tool=tool,
                 joint_names=[j.name for j in moving], continuous=[j.type == "continuous" for j in moving],
                 snaps=snapper.snaps, locked=sorted(merge.locked), merged=sorted(set(merge.merged)),
                 accepted=list(dict.fromkeys(merge.accepted)), degree_warnings=degree_warnings, **extra)


def _only_tip(reader: Tree, base: str) -> str:
    """The tip when none is given: the only link (body) below ``base`` that ends a chain of moving joints."""
    where = str(reader.path)
    reader.require_link(base, "base")
    tips = reader.candidate_tips(base)
    if not tips:
        raise reader.fail(f"{where}: no moving joint below '{base}'")
    if len(tips) != 1:
        raise reader.fail(f"{where}: several tips below '{base}'; candidate tips: {listing(tips)} "
                          "(choose one with --tip)")
    return tips[0]


def _check_moving(reader: Tree, moving: list[_Joint], base: str, tip: str) -> None:
    """The chain's moving joints: at least one, at most `MAX_JOINTS`, none a mimic joint."""
    where = str(reader.path)
    if not moving:
        raise reader.fail(f"{where}: no moving joint between '{base}' and '{tip}'")
    if len(moving) > MAX_JOINTS:  # refused before the placeholder task and the start (n³ in the mass matrix)
        raise reader.fail(f"{where}: chain '{base}' -> '{tip}' has {too_many_joints(len(moving))}")
    for joint in moving:
        if joint.mimic:
            raise reader.fail(f"{where}: joint '{joint.name}': mimic joints are not supported")


@dataclass
class _Snapper:
    """Snaps the origins' angles (:func:`.snap.snap_angle`) and lists every snap; with ``only`` set, applies
    only the snap of that index."""

    tolerance: float | None
    only: int | None
    snaps: list[Snap] = field(default_factory=list)

    def angle(self, literal: str, place: str) -> str:
        exact = snap_angle(literal, self.tolerance)
        if exact is None:
            return literal
        self.snaps.append(Snap(place, literal, exact))
        return exact if self.only is None or self.only == len(self.snaps) - 1 else literal

    def placement(self, joint: _Joint) -> dict:
        rpy = [self.angle(v, f"joint '{joint.name}' origin rpy[{k}]") for k, v in enumerate(joint.rpy)]
        return {"xyz": list(joint.xyz), "rpy": rpy}


def _joint_rows(joints: list[_Joint], snapper: _Snapper) -> tuple[list[dict], list[dict]]:
    """The robot file's joint rows of the path's moving joints (each origin preceded by those of the fixed
    joints since the last moving one), and the tool frame: the fixed joints after the last moving one."""
    rows, pending = [], []
    for joint in joints:
        pending.append(snapper.placement(joint))
        if joint.type not in MOVING:
            continue
        row = {"type": "prismatic" if joint.type == "prismatic" else "revolute",
               "origin": pending if len(pending) > 1 else pending[0], "axis": list(joint.axis)}
        if joint.offset is not None:  # MJCF's ref: q = ref is the pose of the file
            row["offset"] = joint.offset
        if joint.limits is not None:
            row["limits"] = list(joint.limits)
        if joint.velocity is not None:
            row["velocity_limit"] = joint.velocity
        rows.append(row)
        pending = []
    return rows, pending or [{"xyz": ["0", "0", "0"], "rpy": ["0", "0", "0"]}]


@dataclass
class _Merge:
    """Each chain link's body: the link and everything that hangs off it (through fixed joints, or moving
    joints off the chain, locked at q = 0), with what was merged, locked and accepted on the way."""

    reader: Tree
    on_path: set[str]  # the names of the path's joints
    locked: list[str] = field(default_factory=list)
    merged: list[str] = field(default_factory=list)
    accepted: list[str] = field(default_factory=list)

    def chain_link(self, joint: _Joint) -> dict:
        """The robot file's link data of the link ``joint`` (a moving joint of the chain) moves."""
        reader, link, kind = self.reader, joint.child, self.reader.kind_of_link
        where = str(reader.path)
        body, bodies = self._body(link)
        if body.mass <= 0:
            raise reader.fail(f"{where}: {kind} '{link}': no inertial data (mass) on a moving {kind}")
        data = body.link_data(reader.inertia_scale)
        verdict = _check_body(data, f"{where}: {kind} '{link}'", reader.inertia_scale, reader.error)
        own = reader.links[link]
        if verdict and (bodies > 1 or own is None or own.accepted is None):  # else said above
            self.accepted.append(f"chain {kind} '{link}' (with the {reader.kinds_of_link} merged into it): {verdict}")
        if joint.damping is not None:
            data["viscous"] = joint.damping
        if joint.friction is not None:  # Coulomb friction F_c sgn(q̇) (the drive train's `coulomb`)
            data["coulomb"] = joint.friction
        if joint.armature is not None:
            data["armature"] = joint.armature
        return data

    def _body(self, link: str) -> tuple[_Body, int]:
        """The inertial data of ``link`` and of everything below it that is not the next chain joint, in
        ``link``'s frame, and how many of them have mass."""
        reader, body, bodies = self.reader, _Body(), 0
        stack = [(link, np.eye(4))]
        while stack:
            name, pose = stack.pop()
            inertial = reader.links[name]
            if inertial is not None and inertial.problem is not None:
                raise reader.fail(inertial.problem)
            if inertial is not None and inertial.accepted is not None:
                self.accepted.append(inertial.accepted)
            if inertial is not None and inertial.mass > 0:
                body.add(inertial, pose)
                bodies += 1
            if name != link:
                self.merged.append(name)
            for child in reader.children(name):
                if child.name in self.on_path and child.type in MOVING:
                    continue  # the next moving joint of the chain starts the next link
                if child.type in MOVING:
                    self.locked.append(child.name)
                stack.append((child.child, pose @ _pose(child)))
        return body, bodies


def _check_body(data: dict, where: str, scale: float, error: type[ValueError] = UrdfError) -> str:
    """The merged link must be a rigid body (positive semidefinite about its COM, the triangle inequality,
    moments within the tolerance of zero taken as 0: what the robot-file loader accepts); what was
    accepted beyond positive definite, or ''."""
    i = data["inertia"]
    xx, yy, zz, xy, xz, yz = (float(i[k]) for k in ("xx", "yy", "zz", "xy", "xz", "yz"))
    physical, verdict = inertia_verdict(np.linalg.eigvalsh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])),
                                        scale)
    if not physical:
        raise error(f"{where}: non-physical inertia: {verdict}")
    return verdict


def _check_mass_matrix(rows: list[dict], links: list[dict], names: list[str], where: str) -> None:
    """M(q) must be positive definite: point masses and degenerate inertias are accepted link by link,
    but a joint that moves none of them (a point mass on its own axis, nothing beyond) leaves M
    singular everywhere, and no controller inverts it (Pinocchio loads such a file all the same)."""
    sample = random_configurations([row["type"] for row in rows], 20, np.random.default_rng(0), limits(rows))
    matrices = gravity_and_mass(rows, links, sample)[1]
    scale = np.abs(matrices).max(axis=(1, 2), keepdims=True)
    # Cholesky-free test per joint: the diagonal entry M_jj = 0 means joint j moves no mass (M PSD)
    diagonal = np.diagonal(matrices / np.maximum(scale, 1e-300), axis1=1, axis2=2)
    for j, name in enumerate(names):
        if np.all(diagonal[:, j] <= SINGULAR_M):
            raise UrdfError(f"{where}: joint '{name}': moves no mass or inertia (the links beyond it are point "
                            "masses on its axis): M(q) is singular; give the link an inertia or a mass off the axis")
    smallest = np.linalg.eigvalsh(matrices / np.maximum(scale, 1e-300))[:, 0]
    if np.all(smallest <= SINGULAR_M):
        raise UrdfError(f"{where}: M(q) is singular at every sampled configuration (the links' masses and "
                        "inertias leave some joint combination without inertia)")
