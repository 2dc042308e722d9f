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
replaced by the exact multiple, and every snap is listed.  The placeholder task keeps the (up to) 3
joints that move the tip point best (:func:`_position_joints`).

May import: NumPy, the standard library and the modules of its own package (:mod:`.reader`, :mod:`.snap`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .reader import MOVING, UrdfError, _Inertial, _Joint, _Reader, rpy_matrix
from .snap import Snap, _value, snap_angle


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
