"""`derive`: the symbolic model of a robot, assembled from the kinematics and dynamics stages.

May import: description, kinematics, numeric, symbolic, the modules of its own package.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import symengine as se
import sympy

from ..description import Robot, joint_symbols
from ..kinematics import Frames, TaskKinematics, link_frames, local_transforms, task_kinematics
from ..numeric import lambdify
from ..symbolic import readable
from .lagrange import christoffel_coriolis, energy_mass_matrix, friction_vector, gravity_vector, link_parameters

SIMPLIFY_MAX_N = 4  # symbolic forms of arms up to this size are simplified for reading


@dataclass
class Model:
    """Symbolic model in q1..qn, qd1..qdn; matrices are SymEngine, `sympy()` converts.

    With ``symbolic_inertia`` the standard parameters M1, MX1, ... ZZ1, FV1 ... stay symbols.
    """

    robot: Robot
    q: list[se.Symbol]
    qd: list[se.Symbol]
    x: se.DenseMatrix
    ys: se.DenseMatrix
    xbar: se.DenseMatrix
    J: se.DenseMatrix
    Js: se.DenseMatrix
    Jbar: se.DenseMatrix
    Jbar_dot: se.DenseMatrix
    M: se.DenseMatrix
    Vm: se.DenseMatrix
    G: se.DenseMatrix
    F: se.DenseMatrix
    symbolic_inertia: bool = False
    seconds: float = 0.0
    _sympy_cache: dict = field(default_factory=dict, repr=False)

    @property
    def n(self) -> int:
        return len(self.q)

    def sympy(self, name: str) -> sympy.Matrix:
        """Quantity ``name`` as a SymPy matrix (simplified where cheap: n ≤ 4)."""
        if name not in self._sympy_cache:
            rows = getattr(self, name).tolist()
            if self.n <= SIMPLIFY_MAX_N:
                q = [sympy.Symbol(s.name) for s in self.q]
                matrix = sympy.Matrix([[readable(entry, q) for entry in row] for row in rows])
            else:
                matrix = sympy.Matrix([[entry._sympy_() for entry in row] for row in rows])
            self._sympy_cache[name] = matrix
        return self._sympy_cache[name]

    def function(self, name: str, *extra: list[se.Symbol]) -> Callable[..., np.ndarray]:
        """Fast numeric evaluation of one quantity: f(q, qd, *extra) -> ndarray."""
        args = list(self.q) + list(self.qd) + [s for group in extra for s in group]
        return lambdify(args, getattr(self, name))


def derive(robot: Robot, symbolic_inertia: bool = False) -> Model:
    """Derive x̄, J̄, J̄̇, M, Vm, G and F of ``robot`` (links required).

    A one-off entry point for users and tests; a run of the tool derives through
    `symgen.derivation.Derivation`, which computes each stage once and shares it.
    """
    q, qd = joint_symbols(robot.n)
    local = local_transforms(robot, q)
    frames = link_frames(robot, q, local)
    return assemble_model(robot, q, qd, local, frames, task_kinematics(robot, frames, q, qd), symbolic_inertia)


def assemble_model(robot: Robot, q: list[se.Symbol], qd: list[se.Symbol], local: list, frames: Frames,
                   kin: TaskKinematics, symbolic_inertia: bool = False) -> Model:
    """The Lagrangian dynamics (Eq. 1) on kinematics computed by the caller."""
    start = time.perf_counter()
    params = link_parameters(robot, symbolic_inertia)
    mass = energy_mass_matrix(robot, local, params)
    return Model(
        robot=robot, q=q, qd=qd, x=kin.x, ys=kin.ys, xbar=kin.xbar, J=kin.J, Js=kin.Js,
        Jbar=kin.Jbar, Jbar_dot=kin.Jbar_dot, M=mass, Vm=christoffel_coriolis(mass, q, qd),
        G=gravity_vector(robot, frames, params, q), F=friction_vector(params, qd),
        symbolic_inertia=symbolic_inertia, seconds=time.perf_counter() - start,
    )
