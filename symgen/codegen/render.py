"""Rendering: the collected kernels and settings through the Jinja2 templates of each backend."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import jinja2
import numpy as np

from ..controller import PIVOT_TOLERANCE, STATUS_CODES, ControllerSettings
from ..parameters import Parameterization
from .c_backend import CPrinter, c_kernel
from .collect import Kernel
from .program import Program
from .python_backend import PythonPrinter, math_functions_used, python_kernel

STATUS_DOC = {
    "OK": "",
    "SINGULAR": "  /* Jbar singular: tau = G(q, phi-hat) - K_r qd, phi-hat unchanged */",
    "NONFINITE_INPUT": "  /* an input (or phi-hat) is NaN/Inf: tau = 0, phi-hat unchanged */",
    "NONFINITE_RESULT": "  /* tau or phi-hat overflowed: tau = 0, phi-hat unchanged */",
}


def template_folder() -> Path:
    """`templates/` of the source tree, or the package data `symgen.templates` of an installed wheel."""
    package = Path(__file__).resolve().parents[1]
    source_tree = package.parent / "templates"
    return source_tree if source_tree.is_dir() else package / "templates"  # installed: symgen/templates


def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(template_folder())), undefined=jinja2.StrictUndefined,
        trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True, autoescape=False,  # noqa: S701 (C, not HTML)
    )


@dataclass(frozen=True)
class RenderInput:
    params: Parameterization
    settings: ControllerSettings
    kernels: list[Kernel]
    programs: list[Program]
    real: str
    meta: dict  # preamble fields: file, version, source, source_sha256, robot, n, m, p, real, options_text


def _context(job: RenderInput, literal, infinity: str, file: str) -> dict:
    robot, s = job.params.robot, job.settings

    def values(v: np.ndarray, sign: int = 1) -> list[str]:
        return [literal(float(x)) if np.isfinite(x) else ("-" if x < 0 else "") + infinity for x in v]

    return {
        "p": robot.name, "P": robot.name.upper(), "n": robot.n, "m": len(robot.task), "np": job.params.p,
        "real": job.real, "status": STATUS_CODES, "status_doc": STATUS_DOC, "parameters": job.params.base,
        "init": {"phi": values(s.phi0), "alpha": values(s.alpha), "Kr": values(s.Kr), "Gamma": values(s.Gamma),
                 "tau_max": values(s.torque_limit), "phi_min": values(s.phi_min), "phi_max": values(s.phi_max)},
        "dt": literal(s.dt), "pivot_tolerance": literal(PIVOT_TOLERANCE[job.real]),
        "limit_torque": int(s.limit_torque), "project": int(s.project), "adapt": int(s.adapt),
        "meta": {**job.meta, "file": file},
    }


def render_c(job: RenderInput) -> dict[str, str]:
    printer = CPrinter(job.real)
    name = job.params.robot.name
    infinity = "HUGE_VALF" if job.real == "float" else "HUGE_VAL"
    kernels = [c_kernel(k, prog, printer, name) for k, prog in zip(job.kernels, job.programs, strict=True)]
    env = environment()
    files = {}
    for suffix, template in ((".h", "c/header.h.jinja"), (".c", "c/source.c.jinja")):
        context = _context(job, printer.literal, infinity, name + suffix)
        context.update(kernels=kernels, zero=printer.literal(0.0), fabs="fabs" + printer.suffix)
        files[name + suffix] = env.get_template(template).render(context)
    return files


def render_python(job: RenderInput) -> dict[str, str]:
    printer = PythonPrinter()
    name = job.params.robot.name
    kernels = [python_kernel(k, prog, printer) for k, prog in zip(job.kernels, job.programs, strict=True)]
    context = _context(job, printer.literal, "inf", name + ".py")
    context.update(kernels=kernels, math_functions=math_functions_used([k["body"] for k in kernels]))
    return {name + ".py": environment().get_template("python/module.py.jinja").render(context)}
