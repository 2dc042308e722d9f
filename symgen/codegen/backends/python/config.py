"""The Python backend: one NumPy module (templates/python/module.py.jinja) and its context.

May import: codegen.kernel, codegen.program, the shared backend code (codegen.backends.common), its
printer (codegen.backends.python.printer).
"""

from __future__ import annotations

from ...kernel import Kernel
from ...program import Program
from ..common import Backend, RenderInput, common_context
from .printer import PythonPrinter, math_functions_used

TEMPLATES = ((".py", "python/module.py.jinja"),)


def kernel_context(kernel: Kernel, program: Program, printer: PythonPrinter) -> dict:
    """Everything the Python template needs to print one kernel."""
    outputs = [f"out_{a.name}" for a in kernel.outputs]
    return {
        "name": kernel.python_name,
        "doc": kernel.doc,
        "inputs": kernel.inputs,
        "outputs": kernel.outputs,
        "body": printer.lines(program, [a.name for a in kernel.inputs], outputs),
    }


def context(job: RenderInput) -> dict:
    printer = PythonPrinter()
    kernels = [kernel_context(k, prog, printer) for k, prog in zip(job.kernels, job.programs, strict=True)]
    return {**common_context(job, printer.literal, "inf"),
            "kernels": kernels, "math_functions": math_functions_used([k["body"] for k in kernels])}


BACKEND = Backend("python", TEMPLATES, context)
