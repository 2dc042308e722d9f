"""The prior as identification sees it: friction on every joint, the base map P, the regressor through C.

Part of the identification stage (after simulation).  Friction is never in the CAD, so every joint
gets viscous and Coulomb friction (`viscous: 0`, `coulomb: 0` where the prior has none): then FV_i and
FC_i are base parameters the logs can estimate.  The armature is identified where the prior models
it (a drive train).  The base parameters are symgen's exact ones (`symgen.parameters`): φ_b = P φ_std
with P read from their exact expressions, and Y(q, q̇, q̈) φ_b = τ is evaluated through the generated C
(`CModule.batch`), the controller's own regressor, from the per-user cache of generated code that
`symgen simulate` keeps.

May import: codegen (cmodule), derivation, description, dynamics (lagrange), errors, parameters,
simulation (controllers).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import symengine as se
import sympy

from ..derivation import Derivation
from ..description import Robot
from ..dynamics.lagrange import PARAMETER_KINDS
from ..errors import RobotFileError


def with_friction(robot: Robot) -> Robot:
    """``robot`` with viscous and Coulomb friction modelled (0 where absent) on every joint, and no
    controller section (the regressor does not depend on it; φ̂(0) and the bounds are what is identified)."""
    if robot.links is None:
        raise RobotFileError(robot.path, "links", "missing required key (identification starts from a prior's links)")
    zero = se.Integer(0)
    links = tuple(dataclasses.replace(link, viscous=zero if link.viscous is None else link.viscous,
                                      coulomb=zero if link.coulomb is None else link.coulomb)
                  for link in robot.links)
    return dataclasses.replace(robot, links=links, controller=None)


@dataclass
class IdentificationModel:
    """The base parameters of the prior (with friction) and their regressor."""

    robot: Robot  # the prior with friction on every joint (`with_friction`)
    names: list[str]  # base parameters
    standard_names: list[str]
    P: np.ndarray  # p × N_std: φ_b = P φ_std
    prior_standard: np.ndarray  # φ_std of the prior (inertia about the link origin)
    module: Any  # the generated C (symgen.load)

    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def p(self) -> int:
        return len(self.names)

    @property
    def prior_base(self) -> np.ndarray:
        return self.P @ self.prior_standard

    def regressor(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Y at K samples (rows of q, q̇, q̈): shape (K, n, p)."""
        return self.module.batch("Y", q, qd, qdd)

    def torque(self, phi: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Y φ at K samples: shape (K, n)."""
        return self.regressor(q, qd, qdd) @ phi

    def link_count(self) -> int:
        return self.robot.n


def base_map(derivation: Derivation) -> tuple[list[str], np.ndarray]:
    """The standard parameters' names and P (p × N_std) with φ_b = P φ_std, from the exact base
    expressions (each a linear combination of standard parameters, `parameters.BaseParameter`)."""
    params = derivation.parameterization
    names = list(params.standard_names)
    symbols = [sympy.Symbol(name) for name in names]
    P = np.zeros((params.p, len(names)))
    for row, base in enumerate(params.base):
        expression = sympy.expand(base.expression)
        for column, symbol in enumerate(symbols):
            coefficient = expression.coeff(symbol)
            if coefficient != 0:
                P[row, column] = float(coefficient)
    return names, P


def standard_values(derivation: Derivation) -> np.ndarray:
    return np.array([float(v) for v in derivation.parameterization.standard_nominal])


def identification_model(prior: Robot, log: Any = None) -> IdentificationModel:
    """Derive the prior's base parameters (with friction) and load its generated C (generated into
    the per-user cache when absent: a few seconds for a small arm, a minute for a 7-DOF one)."""
    from ..simulation.controllers import generated_folder, open_controller

    robot = with_friction(prior)
    derivation = Derivation(robot)
    standard, P = base_map(derivation)
    folder = generated_folder(robot, log=log)
    module, _ = open_controller("c", folder, robot.name)
    return IdentificationModel(robot=robot, names=derivation.parameterization.names, standard_names=standard,
                               P=P, prior_standard=standard_values(derivation), module=module)


def link_slices(model: IdentificationModel) -> list[tuple[int, dict[str, int]]]:
    """Per link: the index of its M in φ_std and the positions of its joint parameters (FV, FC, IA)."""
    out = []
    for i in range(1, model.n + 1):
        start = model.standard_names.index(f"M{i}")
        joint = {kind: model.standard_names.index(f"{kind}{i}") for kind in ("FV", "FC", "IA")
                 if f"{kind}{i}" in model.standard_names}
        out.append((start, joint))
    return out


LINK_KINDS = PARAMETER_KINDS  # M, MX, MY, MZ, XX, XY, XZ, YY, YZ, ZZ: the ten of a link, in φ_std's order
