"""One run's derivation: every stage computed once, on demand, and shared.

`Derivation(robot)` owns the joint symbols and the cached results of the kinematics,
dynamics and parameterization stages, and the compiled numeric functions of all of them.
`check`, `codegen` and `simulation` read what they need from it, so one `symgen generate`
builds the joint transforms, the link geometry, the task kinematics and the Lagrangian
once, and evaluates the Lagrangian regressor through one compiled function.

Stages are properties computed on first use (`functools.cached_property`), so a caller
that reports progress forces them in order (`stage("derive"): derivation.model`) and a
caller that needs only the kinematics never derives the dynamics.

May import: description, kinematics, dynamics, parameters, controller, numeric.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import numpy as np
import symengine as se

from .controller import ControllerSettings, resolve_controller
from .description import Robot, joint_symbols
from .dynamics.energy import EnergyModel
from .dynamics.model import Model, assemble_model
from .dynamics.rnea import Geometry, link_geometry
from .kinematics import Frames, TaskKinematics, link_frames, local_transforms, task_kinematics
from .numeric import evaluate_many, lambdify
from .parameters import Parameterization, StandardRegressors, parameterize, regressor_symbols, standard_regressors

KINEMATIC_QUANTITIES = ("x", "ys", "xbar", "J", "Js", "Jbar", "Jbar_dot")


class Derivation:
    """The symbolic and numeric model of one robot, each stage computed at most once."""

    def __init__(self, robot: Robot, seed: int = 0) -> None:
        self.robot = robot
        self.seed = seed
        self.q, self.qd = joint_symbols(robot.n)
        self.regressor_symbols = regressor_symbols(robot.n)  # qdd, qr_d, qr_dd
        self._compiled: dict[tuple, Callable[..., np.ndarray]] = {}

    @property
    def has_links(self) -> bool:
        return self.robot.links is not None

    # --- kinematics (stage 2) ---------------------------------------------------------------
    @cached_property
    def local(self) -> list[tuple[se.DenseMatrix, se.DenseMatrix]]:
        """The joint transforms (rotation, translation), base to tip."""
        return local_transforms(self.robot, self.q)

    @cached_property
    def frames(self) -> Frames:
        return link_frames(self.robot, self.q, self.local)

    @cached_property
    def task(self) -> TaskKinematics:
        """x, y_s, x̄ (Eq. 10), J, J_s, J̄ (Eq. 12), J̄̇."""
        return task_kinematics(self.robot, self.frames, self.q, self.qd)

    @cached_property
    def geometry(self) -> Geometry:
        """Per link, the Jacobians in its own frame: shared by every Newton–Euler recursion."""
        return link_geometry(self.robot, self.q, self.local)

    # --- dynamics (stage 3) -----------------------------------------------------------------
    @cached_property
    def model(self) -> Model:
        """The Lagrangian model with the robot file's numbers (needs `links`)."""
        return assemble_model(self.robot, self.q, self.qd, self.local, self.frames, self.task)

    @cached_property
    def energy(self) -> EnergyModel:
        """The Lagrangian dynamics as numbers (compiled link Jacobians): verification's reference."""
        return EnergyModel(self.robot, self.q, self.local, self.frames)

    # --- parameterization (stage 4) ---------------------------------------------------------
    @cached_property
    def standard_regressors(self) -> StandardRegressors:
        return standard_regressors(self.robot, self.q, self.qd, self.geometry)

    @cached_property
    def parameterization(self) -> Parameterization:
        return parameterize(self.robot, self.seed, self.standard_regressors)

    # --- controller (stage 5) ---------------------------------------------------------------
    @cached_property
    def controller(self) -> ControllerSettings:
        """The `controller:` section resolved against the base-parameter names."""
        return resolve_controller(self.robot, self.parameterization)

    # --- numeric evaluation -----------------------------------------------------------------
    def compiled(self, args: list[se.Symbol], matrix: se.DenseMatrix) -> Callable[..., np.ndarray]:
        """`numeric.lambdify(args, matrix)`, compiled once per (args, matrix) in this run."""
        key = (tuple(args), id(matrix))
        if key not in self._compiled:
            self._compiled[key] = lambdify(args, matrix)
        return self._compiled[key]

    def evaluator(self, args: list[se.Symbol], matrices: list[se.DenseMatrix]) -> Callable[..., tuple]:
        """`numeric.evaluate_many(args, matrices)` (interpreted, not compiled: for a few dozen states),
        built once per (args, matrices) in this run."""
        key = ("evaluate", tuple(args), tuple(id(m) for m in matrices))
        if key not in self._compiled:
            self._compiled[key] = evaluate_many(args, matrices)
        return self._compiled[key]

    def function(self, name: str) -> Callable[..., np.ndarray]:
        """A model quantity (`Jbar`, `M`, ...) as f(q, qd) -> ndarray, compiled once.

        Kinematic quantities come from `task` and need no link data."""
        source = self.task if name in KINEMATIC_QUANTITIES else self.model
        return self.compiled(list(self.q) + list(self.qd), getattr(source, name))

    # --- the Lagrangian, numerically (energy formulation, independent of Newton–Euler) -------
    def lagrangian_standard(self, q: np.ndarray, qd: np.ndarray, qr_d: np.ndarray, qr_dd: np.ndarray) -> np.ndarray:
        """Ȳ_std(q, q̇, q̇_r, q̈_r) of the Lagrangian (Eq. 19), n × (standard parameters); for N states
        stacked (N × n arrays), N × n × (standard parameters) from one batched evaluation."""
        parts = self.energy.regressor(q, qd, qr_d, qr_dd)
        return parts["inertial"] + parts["coriolis"] + parts["static"]

    def lagrangian_dynamics(self, name: str, q: np.ndarray, qd: np.ndarray, phi_std: np.ndarray) -> np.ndarray:
        """M, Vm (Christoffel), G or Ṁ of the Lagrangian at standard parameters ``phi_std`` (at one state,
        or a leading axis for N stacked ones)."""
        return self.energy.dynamics(name, q, qd, phi_std)
