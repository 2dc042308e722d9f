"""Pinocchio's own URDF parser as the reference an imported chain is compared with (`symgen import`):
:class:`UrdfReference` is the file reduced to the chain base → tip, :func:`model_error` the largest
difference of M, G and the tool frame between the robot file's plant and it (what a snap costs).

May import: description, plant.
"""

from __future__ import annotations

import numpy as np

from .description import Robot
from .plant import load_pinocchio, pinocchio_model, sample_configuration


class UrdfReference:
    """Pinocchio's own URDF parser on the file, reduced to the chain base → tip (every other joint
    locked at its neutral position, q = 0): the reference an imported chain is compared with.
    ``pin_q`` maps symgen's q to Pinocchio's (a continuous joint is (cos q, sin q) there).

    `pin.buildReducedModel` is used where it works; on a file where a joint and a link share a name
    (SO-100's `gripper`) it cannot find its frames, and the full model with the other joints held at
    q = 0, q̇ = q̈ = 0 is used instead: the same dynamics on the chain's rows and columns."""

    def __init__(self, urdf: str, base: str, tip: str, joint_names: list[str], gravity: np.ndarray) -> None:
        pin = self.pin = load_pinocchio()
        full = pin.buildModelFromUrdf(str(urdf))
        keep = set(joint_names)
        locked = [j for j in range(1, full.njoints) if full.names[j] not in keep]
        try:
            model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
        except ValueError:
            model = full
        self.model, self.data = model, model.createData()
        self.ids = [model.getJointId(name) for name in joint_names]
        body = pin.FrameType.BODY  # a joint may share its child link's name
        self.base_frame, self.tip_frame = model.getFrameId(base, body), model.getFrameId(tip, body)
        pin.framesForwardKinematics(model, self.data, pin.neutral(model))
        self.base_in_world = self.data.oMf[self.base_frame].copy()
        # symgen's world is the base link's frame; Pinocchio's is the URDF root's
        model.gravity = pin.Motion(self.base_in_world.rotation @ np.asarray(gravity, dtype=float), np.zeros(3))

    def pin_q(self, q: np.ndarray) -> np.ndarray:
        out = self.pin.neutral(self.model)
        for value, joint_id in zip(q, self.ids, strict=True):
            joint = self.model.joints[joint_id]
            if joint.nq == 2:
                out[joint.idx_q:joint.idx_q + 2] = np.cos(value), np.sin(value)
            else:
                out[joint.idx_q] = value
        return out

    def v_index(self) -> list[int]:
        return [self.model.joints[j].idx_v for j in self.ids]

    def dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict[str, np.ndarray]:
        """M, G, Vm·q̇ (= rnea at q̈ = 0 minus G) and τ = rnea, in symgen's joint order (no friction)."""
        pin, model, data, index = self.pin, self.model, self.data, self.v_index()
        pq, v, a = self.pin_q(q), np.zeros(model.nv), np.zeros(model.nv)
        v[index], a[index] = qd, qdd
        mass = pin.crba(model, data, pq)
        mass = np.triu(mass) + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(model, data, pq)
        coriolis = pin.rnea(model, data, pq, v, np.zeros(model.nv)) - gravity
        tau = pin.rnea(model, data, pq, v, a)
        return {"M": mass[np.ix_(index, index)], "G": gravity[index], "Vm_qd": coriolis[index], "tau": tau[index]}

    def tip_pose(self, q: np.ndarray) -> np.ndarray:
        """The tip link's frame in the base link's frame, 4x4."""
        self.pin.framesForwardKinematics(self.model, self.data, self.pin_q(q))
        return (self.base_in_world.inverse() * self.data.oMf[self.tip_frame]).homogeneous


def model_error(robot: Robot, reference: UrdfReference, samples: int = 50, seed: int = 0) -> dict[str, float]:
    """Largest relative difference of M, G and the tool frame between the plant of ``robot`` and
    ``reference`` over random states (what a snap of the URDF's angles costs)."""
    pin = load_pinocchio()
    model = pinocchio_model(robot)
    data = model.createData()
    ee = model.getFrameId("ee")
    rng = np.random.default_rng(seed)
    errors = {"M": 0.0, "G": 0.0, "pose": 0.0}
    for _ in range(samples):
        q = sample_configuration(robot, rng)
        ref = reference.dynamics(q, np.zeros(robot.n), np.zeros(robot.n))
        mass = np.triu(pin.crba(model, data, q))
        mass = mass + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        pose = data.oMf[ee].homogeneous
        for key, ours, theirs in (("M", mass, ref["M"]), ("G", gravity, ref["G"]),
                                  ("pose", pose, reference.tip_pose(q))):
            scale = max(np.abs(theirs).max(), 1e-12)
            errors[key] = max(errors[key], float(np.abs(ours - theirs).max() / scale))
    return errors
