"""What every backend shares: the Jinja2 environment, the render job, the common context.

The templates are the package data `symgen.templates` (the top-level templates/ folder of
the source tree, one subfolder per backend plus common/), found through importlib.resources
only, so a checkout, an editable install and a wheel read them the same way.

May import: controller, parameters, codegen.collect, codegen.kernel, codegen.program, codegen.backends.escape
(nothing later).
"""

from __future__ import annotations

import importlib.resources
from collections.abc import Callable
from dataclasses import dataclass
from functools import reduce

import jinja2
import numpy as np

from ...controller import INIT_MARKER, PIVOT_TOLERANCE, STATUS_CODES, ControllerSettings
from ...parameters import Parameterization
from ..collect import jbar_solve_plan, jbar_structure
from ..kernel import Kernel
from ..program import Program
from .escape import FILTERS

TEMPLATE_PACKAGE = "symgen.templates"
STATUS_DOC = {
    "OK": "",
    "SINGULAR": "  /* Jbar singular: tau = G(q, phi-hat) - K_r qd, phi-hat unchanged */",
    "NONFINITE_INPUT": "  /* an input (or phi-hat) is NaN/Inf: tau = 0, phi-hat unchanged */",
    "NONFINITE_RESULT": "  /* tau or phi-hat overflowed: tau = 0, phi-hat unchanged */",
    "BAD_CONFIG": "  /* the state fails <name>_check (or skipped _init): tau = 0, phi-hat unchanged */",
}


def _template_source(name: str) -> str:
    """The text of templates/<name> (``name`` uses "/" as the template loader does)."""
    root = importlib.resources.files(TEMPLATE_PACKAGE)
    path = reduce(lambda folder, part: folder.joinpath(part), name.split("/"), root)
    if not path.is_file():
        raise jinja2.TemplateNotFound(name)
    return path.read_text(encoding="utf-8")


def environment() -> jinja2.Environment:
    """Jinja2 without HTML autoescaping (the targets are C and Python); text is escaped for its
    syntax by the filters of escape.py (``c_comment``, ``c_string``, ``py_comment``, ``py_string``,
    ``py_docstring``), which every template applies to every string it did not make itself."""
    env = jinja2.Environment(
        loader=jinja2.FunctionLoader(_template_source), undefined=jinja2.StrictUndefined,
        trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True, autoescape=False,  # noqa: S701 (C, not HTML)
    )
    env.filters.update(FILTERS)
    return env


@dataclass(frozen=True)
class RenderInput:
    params: Parameterization
    settings: ControllerSettings
    kernels: list[Kernel]
    programs: list[Program]
    real: str
    meta: dict  # preamble fields: version, source, source_sha256, robot, n, m, p, real, options_text


def common_context(job: RenderInput, literal: Callable[[float], str], infinity: str) -> dict:
    """The names every template may use; a backend adds its own (kernels, printer details)."""
    robot, s = job.params.robot, job.settings

    def values(v: np.ndarray) -> list[str]:
        return [literal(float(x)) if np.isfinite(x) else ("-" if x < 0 else "") + infinity for x in v]

    return {
        "prefix": robot.name, "PREFIX": robot.name.upper(), "n": robot.n, "m": len(robot.task),
        "num_params": job.params.p,
        "real": job.real, "status": STATUS_CODES, "status_doc": STATUS_DOC, "parameters": job.params.base,
        "init": {"phi": values(s.phi0), "alpha": values(s.alpha), "Kr": values(s.Kr), "Gamma": values(s.Gamma),
                 "tau_max": values(s.torque_limit), "phi_min": values(s.phi_min), "phi_max": values(s.phi_max)},
        "dt": literal(s.dt), "pivot_tolerance": literal(PIVOT_TOLERANCE[job.real]),
        "limit_torque": int(s.limit_torque), "project": int(s.project), "adapt": int(s.adapt),
        "init_marker": f"0x{INIT_MARKER:08X}", "one": literal(1.0),
        "angle_rows": list(robot.angle_components),  # Euler-angle rows of x̄: e wrapped to (−π, π]
        "solve": solve_context(job, literal),
    }


def solve_context(job: RenderInput, literal: Callable[[float], str]) -> dict:
    """The step's J̄ solve (`collect.jbar_solve_plan`): the joint selections as (row, joint, 1/c literal),
    the rows and joints of the factorised block, its size k, and the block's exact zeros as (i, j)
    within it (`collect.jbar_structure`: every printed form evaluates them to exactly 0)."""
    plan = jbar_solve_plan(job.kernels)
    nonzero = jbar_structure(job.kernels)[0]
    zeros = [(i, j) for i, r in enumerate(plan.free_rows)
             for j, c in enumerate(plan.free_joints) if c not in nonzero[r]]
    return {"selections": [(s.row, s.joint, literal(float(1 / s.coefficient))) for s in plan.selections],
            "free_rows": list(plan.free_rows), "free_joints": list(plan.free_joints), "k": len(plan.free_rows),
            "zeros": zeros}


@dataclass(frozen=True)
class Backend:
    """One target language: the templates it renders and the context they get.

    ``templates`` pairs the suffix of each output file (appended to the robot's name) with
    its template under templates/; ``context`` builds the names those templates use.
    """

    name: str
    templates: tuple[tuple[str, str], ...]
    context: Callable[[RenderInput], dict]

    def render(self, job: RenderInput) -> dict[str, str]:
        """File name -> text, one file per template."""
        env, name = environment(), job.params.robot.name
        context = self.context(job)
        return {name + suffix: env.get_template(template).render(
                    {**context, "meta": {**job.meta, "file": name + suffix}}) for suffix, template in self.templates}
