"""The C backend: which templates it renders, their context, and the C API it defines.

`function_layout` and `state_layout` describe that API as data (written to <name>.json):
every loader (verification, `symgen.load`, the simulation) builds its ctypes view from
them instead of repeating the header by hand.

May import: codegen.collect, codegen.program, the shared backend code, the modules of its own package.
"""

from __future__ import annotations

import math

from ...collect import jbar_structure
from ...joint_trig import read_joint_trig
from ...kernel import Kernel
from ...program import Program
from ..common import Backend, RenderInput, common_context
from .atan2 import atan2_lines
from .checks import FINITE_TERM, GAIN_TERM, end_line, entry_lines, start_line, sum_lines, update_lines
from .printer import CPrinter, c_declarations
from .products import rate_lines, torque_lines
from .solve import Spelling, unrolled_solve, workspace_size
from .trig import joint_sincos_lines

TEMPLATES = ((".h", "c/header.h.jinja"), (".c", "c/source.c.jinja"))

# Every <name>_<rest> and <NAME>_<REST> of the generated files whose <rest> has an underscore: a robot named
# <name>_<start> of such a rest (arm_step, with arm_step_kinematics) would define a symbol of <name>'s (issue 26,
# item 28). tests/test_c_contract.py derives the set again from the generated files.
CLASHING_WORDS = frozenset({"angle", "bad", "double", "gather", "init", "jbar", "joint", "lu", "nonfinite", "phi",
                            "step", "task"})


def symbol_clash(name: str) -> str | None:
    """Why the C symbols of a robot named ``name`` can be those of another robot's, or None."""
    parts = name.split("_")
    for k in range(1, len(parts)):
        base, tail = "_".join(parts[:-k]), "_".join(parts[-k:])
        if tail in CLASHING_WORDS and base:
            return (f"{name!r} ends in _{tail}: its C symbols can be those of a robot named {base!r} (such as "
                    f"{base}_{tail}_...); choose a name that does not end in _{'/_'.join(sorted(CLASHING_WORDS))}")
    return None

# `<name>_state`, in order: (field, C type, length, comment).  "real" is the arm's real type; the
# lengths "n" and "p" are the joint and base-parameter counts, None a scalar.  The header's struct
# (`state_lines`), the json's `state` (`state_layout`) and so every loader's ctypes view come from
# this one list; tests/ccode.py keeps an independent hand-written copy.  {PREFIX} in a comment is
# the arm's macro prefix, {prefix} its function prefix.
STATE_FIELDS = (
    ("phi", "real", "p", "phi-hat: estimate of the base parameters, updated by step"),
    ("alpha", "real", "n", "diag(alpha), Eq. (16)"),
    ("Kr", "real", "n", "diag(K_r), Eq. (20)"),
    ("Gamma", "real", "p", "diag(Gamma), Eq. (21); 0 freezes that parameter"),
    ("dt", "real", None, "controller period [s] (explicit Euler step of Eq. 21)"),
    ("tau_max", "real", "n", "|tau_i| <= tau_max[i] when limit_torque (INFINITY: no limit)"),
    ("phi_min", "real", "p", "phi-hat is projected onto [phi_min, phi_max]"),
    ("phi_max", "real", "p", "  when project_parameters"),
    ("pivot_tolerance", "real", None, "J-bar singular when an LU pivot of its block < pivot_tolerance * max|block_ij|"),
    ("limit_torque", "int", None, "1: saturate tau at tau_max"),
    ("project_parameters", "int", None, "1: clamp phi-hat to [phi_min, phi_max] after each update"),
    ("adapt", "int", None, "0: phi-hat frozen (fixed-parameter controller)"),
    ("saturated", "unsigned long", None, "out: bit i set when tau_i was clipped in the last step (i < 32)"),
    ("init_marker", "unsigned long", None, "{PREFIX}_INIT_MARKER once {prefix}_init has run; do not write it"),
)


def state_layout(prefix: str, real: str, n: int, p: int) -> dict:
    """`<prefix>_state` as data: the struct's name and its fields (name, C type, array length or None)."""
    lengths = {"n": n, "p": p, None: None}
    return {"struct": f"{prefix}_state",
            "fields": [{"name": name, "type": real if kind == "real" else kind, "length": lengths[length]}
                       for name, kind, length, _ in STATE_FIELDS]}


def state_lines(prefix: str, n: int, p: int) -> list[str]:
    """The members of the header's `<prefix>_state`, one per field of STATE_FIELDS, comments aligned."""
    lengths = {"n": f"[{n}]", "p": f"[{p}]", None: ""}
    members = [(f"{prefix}_real" if kind == "real" else kind) + f" {name}{lengths[length]};"
               for name, kind, length, _ in STATE_FIELDS]
    width = max(len(member) for member in members)
    return [f"{member:<{width}} /* {comment.format(PREFIX=prefix.upper(), prefix=prefix)} */"
            for member, (*_, comment) in zip(members, STATE_FIELDS, strict=True)]


def function_layout(kernels: list[Kernel]) -> dict:
    """Per generated function, its arrays in argument order: inputs by size, outputs by shape."""
    return {k.name: {"inputs": {a.name: [a.size] for a in k.inputs},
                     "outputs": {a.name: [a.rows, a.cols] if a.cols > 1 else [a.rows] for a in k.outputs},
                     "order": "row-major"}
            for k in kernels}


# |e| <= WRAP_BOUND: the wrap of an Euler-angle error leaves it as it is (e + 0), in float as in double
# (the quotient (e - pi) / (2 pi) stays 4e-7 inside (-1, 0), far more than a float rounding of it)
WRAP_BOUND = 3.14159

TRIG_TABLE = "joint_trig"  # a kernel's local table: sin q_i at index i, cos q_i at n + i


def kernel_context(kernel: Kernel, program: Program, printer: CPrinter, prefix: str) -> dict:
    """Everything the C template needs to print one kernel.  sin/cos of the joint angles are read from
    the table `<prefix>_joint_sincos` fills (`codegen.joint_trig`); "trig" says whether it is used."""
    inputs = [a.name for a in kernel.inputs]
    outputs = [a.name for a in kernel.outputs]
    declarations, first = [], []
    if "q" in inputs:
        n = kernel.inputs[inputs.index("q")].size
        table = read_joint_trig(program, inputs.index("q"), len(inputs), n)
        if table is not program:
            program = table
            declarations = [f"{prefix}_real {TRIG_TABLE}[{2 * n}];"]
            first = [f"{prefix}_joint_sincos(q, {TRIG_TABLE});"]
    return {
        "name": kernel.name,
        "doc": kernel.doc,
        "inputs": kernel.inputs,
        "outputs": kernel.outputs,
        "trig": bool(first),
        "unused": [a.name for k, a in enumerate(kernel.inputs) if k not in program.used_inputs],
        "declarations": declarations + c_declarations(program, f"{prefix}_real"),
        "body": first + printer.lines(program, inputs + [TRIG_TABLE], outputs),
    }


def context(job: RenderInput) -> dict:
    prefix = job.params.robot.name
    printer = CPrinter(job.real, prefix)
    infinity = "HUGE_VALF" if job.real == "float" else "HUGE_VAL"
    kernels = [kernel_context(k, prog, printer, prefix) for k, prog in zip(job.kernels, job.programs, strict=True)]
    shared = common_context(job, printer.literal, infinity)
    spelling = Spelling(prefix, f"{prefix}_real", "fabs" + printer.suffix, printer.literal(1.0), printer.literal(0.0))
    n = job.params.robot.n
    jbar_rows, jbar_dot_rows = jbar_structure(job.kernels)
    units = jbar_units(job.kernels)
    products = {"rates": rate_lines(jbar_rows, jbar_dot_rows, n, units), "torque": torque_lines(jbar_rows, n, units)}
    checks = step_checks(n, job.params.p, printer.literal(0.0), "fabs" + printer.suffix, jbar_dot_rows,
                         shared["solve"])
    trig = any(k["trig"] for k in kernels)
    joint_sincos = joint_sincos_lines(prefix, job.real, n, printer.literal, printer.suffix) if trig else []
    # printed only where a kernel calls it: an unused static function fails -Werror=unused-function
    uses_atan2 = any(i.op == "atan2" for program in job.programs for i in program.instructions)
    atan2 = atan2_lines(prefix, job.real, printer.literal, printer.suffix) if uses_atan2 else []
    outside = {r * n + j: units.get(r * n + j, 0) for r in shared["solve"]["free_rows"]
               for _, j, _ in shared["solve"]["selections"] if j not in jbar_rows[r] or r * n + j in units}
    unrolled = unrolled_solve({**shared["solve"], "outside": outside}, n, spelling)
    return {**shared, "unrolled": unrolled, "workspace": workspace_size(shared["solve"], n),
            "products": products, "checks": checks,
            "joint_sincos": joint_sincos, "atan2": atan2, "state_lines": state_lines(prefix, n, job.params.p),
            "kernels": kernels, "zero": printer.literal(0.0), "fabs": "fabs" + printer.suffix,
            "infinity": infinity, "sincos_size": sincos_size(job.kernels), "frame_size": frame_size(job.kernels),
            "ceil": "ceil" + printer.suffix, "pi": printer.literal(math.pi), "two_pi": printer.literal(2 * math.pi),
            "wrap_bound": printer.literal(WRAP_BOUND)}


def step_checks(n: int, p: int, zero: str, fabs: str, variable_rows: list[list[int]],
                solve: dict) -> dict[str, list[str]]:
    """The step's finiteness tests (a NaN sum when some entry is NaN or Inf) and `<name>_check`'s
    gains test (`checks.sum_lines`).  ``variable_rows`` lists, per row of J̄, the joints whose entry
    is not an exact number (`collect.jbar_structure`): only those can be NaN or Inf.  Of J̄ only the
    entries outside the block of ``solve`` (`common.solve_context`) are tested: the selected joints'
    columns in the block rows; the LU factorisation fails on a NaN or Inf in the block itself
    (`solve.py`), and the selection rows are exact numbers."""
    spelling = {"zero": zero, "fabs": fabs}
    # phi-hat unless adapting: then the test of its update (NaN or Inf where phi-hat is) covers it
    inputs = [(("q", "qd", "xbar_d", "xbar_d_dot", "xbar_d_ddot"), n), (("s->phi",), p, "!s->adapt")]
    selected = {joint for _, joint, _ in solve["selections"]}
    outside = [f"Jbar[{r * n + j}]" for r in solve["free_rows"] for j in variable_rows[r] if j in selected]
    jbar = ([start_line("nonfinite", spelling), *entry_lines("nonfinite", outside, FINITE_TERM, spelling),
             end_line("nonfinite")] if outside else [])
    # Eq. (21), explicit Euler over dt, in place (phi_before keeps phi-hat for a refusal) and the test of
    # the new estimate in the same pass; without adaptation phi-hat stays as it is, and it was tested on input
    update = update_lines("nonfinite", "s->phi", p, "phi_before[{i}] + s->dt * s->Gamma[{i}] * Ybar_T_r[{i}]",
                          FINITE_TERM, spelling, save="phi_before")
    result = [start_line("nonfinite", spelling), *entry_lines("nonfinite", [f"tau[{i}]" for i in range(n)],
                                                              FINITE_TERM, spelling),
              "if (s->adapt) {", *(f"    {line}" for line in update), "}", end_line("nonfinite")]
    return {"inputs": sum_lines("nonfinite", inputs, FINITE_TERM, spelling), "jbar": jbar,
            "torque": sum_lines("nonfinite", [(("tau",), n)], FINITE_TERM, spelling), "result": result,
            "phi": sum_lines("nonfinite", [(("s->phi",), p)], FINITE_TERM, spelling),
            "gains": sum_lines("negative", [(("s->alpha", "s->Kr"), n), (("s->Gamma",), p)], GAIN_TERM, spelling)}


def jbar_units(kernels: list[Kernel]) -> dict[int, int]:
    """The offsets in J̄ (row-major) of its entries that are exactly 1 or −1, with their signs (a
    joint-selection row's c = 1): the step's products print them without a load or a multiply."""
    jbar = next(k.expressions[0] for k in kernels if k.name == "Jbar")
    return {i * jbar.cols + j: int(jbar[i, j]) for i in range(jbar.rows) for j in range(jbar.cols)
            if jbar[i, j] == 1 or jbar[i, j] == -1}


def sincos_size(kernels: list[Kernel]) -> int:
    """Entries of the sin/cos array that step_kinematics writes and step_dynamics reads."""
    return next(a.size for k in kernels if k.name == "step_kinematics" for a in k.outputs if a.name == "sincos")


def frame_size(kernels: list[Kernel]) -> int:
    """Entries of the frame data that step_kinematics writes and step_rates reads (0: none)."""
    return next((a.size for k in kernels if k.name == "step_kinematics" for a in k.outputs if a.name == "frame"), 0)


BACKEND = Backend("c", TEMPLATES, context)
