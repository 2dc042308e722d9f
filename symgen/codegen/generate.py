"""`symgen generate`: derive, parameterize, collect, render, verify, and write the output folder atomically.

May import: every earlier stage (through `derivation`), output, jsontext, and the codegen modules beside it.
"""

from __future__ import annotations

import hashlib
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__, interrupt, jsontext
from ..controller import ControllerSettings
from ..derivation import Derivation
from ..description import Robot
from ..errors import RobotFileError
from ..output import WriteResult, replace_output
from ..parameters import Parameterization, report
from ..progress import Stages
from .backends import RenderInput, render
from .backends.c import function_layout, state_layout, symbol_clash
from .backends.escape import display_text
from .collect import collect_kernels, jbar_solve_plan
from .digest import controller_sha256
from .kernel import Kernel
from .program import Program, read_program
from .schedule import schedule_program
from .targets import TARGETS, footprint
from .verify import (
    SAMPLES,
    TOLERANCE,
    Verification,
    build_generated,
    import_generated,
    references,
    verify,
    well_conditioned_states,
)

LANGUAGES = ("c", "python")
# who calls whom inside <name>_step (for the worst-case stack, callees included)
STEP_CALLS = {
    # step writes τ through step_into (which gcc may inline or not): both call the same functions; the rare
    # paths (refuse, hold, wrap_far_angle) are out of line (templates/c/source.c.jinja: <NAME>_COLD)
    "step": ("step_into", "check", "step_kinematics", "lu_factor", "solve", "step_rates", "step_dynamics",
             "saturate", "hold", "refuse", "phi_finite", "wrap_far_angle"),
    "step_into": ("check", "step_kinematics", "lu_factor", "solve", "step_rates", "step_dynamics", "saturate",
                  "hold", "refuse", "phi_finite", "wrap_far_angle"),
    "step_kinematics": ("atan2",),  # a pose task's Euler angles (backends/c/atan2.py; absent otherwise: 0 bytes)
    "hold": ("G", "saturate", "phi_finite", "refuse"),
}


@dataclass(frozen=True)
class GenerateOptions:
    real: str = "double"
    languages: tuple[str, ...] = LANGUAGES
    target: str | None = None  # a key of targets.TARGETS; `real` must be one of its reals, else its default

    def __post_init__(self) -> None:
        if self.target is not None and self.real not in TARGETS[self.target].reals:
            object.__setattr__(self, "real", TARGETS[self.target].real)

    def command_line(self) -> str:
        if self.target is not None:
            default = TARGETS[self.target].real
            text = f" --target {self.target}" + ("" if self.real == default else f" --real {self.real}")
        else:
            text = "" if self.real == "double" else f" --real {self.real}"
        return text + ("" if self.languages == LANGUAGES else " --lang " + ",".join(self.languages))


@dataclass
class GeneratedCode:
    files: dict[str, str]  # file name -> text, all in one output folder
    metadata: dict  # <name>.json: only what the robot file and the pinned generator determine
    verification: Verification
    seconds: dict[str, float] = field(default_factory=dict)
    report: dict = field(default_factory=dict)  # what this machine measured (`measurement_report`)
    alongside: object = None  # what `generate`'s ``while_compiling`` returned


def default_output(robot: Robot, options: GenerateOptions) -> Path:
    """generated/<name>/, generated/<name>_float/, generated/<name>_<target>/ or, with a real that is not
    the target's default, generated/<name>_<target>_<real>/."""
    if options.target is not None:
        real = "" if options.real == TARGETS[options.target].real else f"_{options.real}"
        return Path("generated") / f"{robot.name}_{options.target.replace('-', '_')}{real}"
    return Path("generated") / (robot.name if options.real == "double" else f"{robot.name}_{options.real}")


def source_label(path: str) -> str:
    """The robot file as the preamble names it: relative to the working folder when inside it."""
    relative = os.path.relpath(path)
    return Path(relative).as_posix() if not relative.startswith("..") else Path(path).name


def generate(robot: Robot, options: GenerateOptions, derivation: Derivation | None = None,
             stages: Stages | None = None, while_compiling: Callable[[], object] | None = None) -> GeneratedCode:
    """All files of one arm, verified; nothing is written (see `write_output`).

    Every stage reads the one ``derivation`` of the run; ``stages`` reports each stage's
    progress and time (silent by default).  ``while_compiling`` is work of the caller's that does not
    depend on the code (the CLI's gain-margin test), run while gcc compiles; its result is
    `GeneratedCode.alongside`."""
    if robot.links is None:
        raise RobotFileError(robot.path, "links", "missing required key (code generation needs link data)")
    if "c" in options.languages and symbol_clash(robot.name):
        raise RobotFileError(robot.path, "name", symbol_clash(robot.name))
    derivation = derivation or Derivation(robot)
    stages = stages or Stages(enabled=False)
    start = time.perf_counter()
    params, settings, kernels, programs = derive_and_collect(derivation, stages)
    with interrupt.scratch_folder("symgen-verify-") as tmp, \
            ThreadPoolExecutor(1, thread_name_prefix="symgen-compile") as pool:
        c_source = Path(tmp) / f"{robot.name}.c" if "c" in options.languages else None
        python_path = Path(tmp) / f"{robot.name}.py" if "python" in options.languages else None
        meta = run_metadata(robot, options, params.p)
        with stages("render"):
            job = RenderInput(params, settings, kernels, programs, options.real, meta)
            files: dict[str, str] = {}
            build = None
            for language in (name for name in LANGUAGES if name in options.languages):
                files.update(render_into(language, job, Path(tmp)))
                if language == "c":  # gcc starts on the C while the other backends render
                    build = pool.submit(build_generated, kernels, params, c_source, options.real, Path(tmp))
        with stages("compile"):
            # gcc runs in its own processes while this one computes everything that does not need the code:
            # verification's samples and reference values (SymEngine's graph, the Lagrangian, the NumPy
            # step), the caller's ``while_compiling``, the NumPy module's import (Python compiles it);
            # on two cores the Python and gcc overlap
            build = build or pool.submit(build_generated, kernels, params, None, options.real, Path(tmp))
            expected = references(derivation, kernels)
            alongside = while_compiling() if while_compiling is not None else None
            python = import_generated(python_path, robot.name) if python_path is not None else None
            code = build.result()
            code.python = python
        with stages("verify"):
            verification = verify(derivation, kernels, code, options.real, expected)
        target = target_metadata(options, c_source, robot.name)
    metadata = build_metadata(meta, params, settings, kernels, programs, options, files)
    if target is not None:
        metadata["target"] = {key: value for key, value in target.items() if key != "footprint"}
    files[f"{robot.name}.json"] = jsontext.dumps(metadata, indent=2, ensure_ascii=False) + "\n"
    seconds = {**stages.seconds, "total": time.perf_counter() - start}
    report = measurement_report(metadata, verification, target, seconds)
    return GeneratedCode(files, metadata, verification, seconds, report, alongside)


def derive_and_collect(derivation: Derivation, stages: Stages) -> tuple[Parameterization, ControllerSettings,
                                                                        list[Kernel], list[Program]]:
    """The stages before rendering: the model, its base parameters and the controller's settings, then the
    kernels and their instruction lists in the order the printers print them."""
    with stages("derive"):
        derivation.geometry  # noqa: B018 - forces the joint transforms, frames and link Jacobians
        derivation.energy  # noqa: B018 - and the compiled Lagrangian (verification's reference)
        refuse_unusable_jbar(derivation)
    with stages("parameterize"):
        params, settings = derivation.parameterization, derivation.controller
    with stages("collect"):
        kernels = collect_kernels(derivation)
        programs = [read_program(k.function) for k in kernels]
        programs = [schedule_program(p, [a.name for a in k.inputs]) for k, p in zip(kernels, programs, strict=True)]
    return params, settings, kernels, programs


def run_metadata(robot: Robot, options: GenerateOptions, p: int) -> dict:
    """What the preambles and `<name>.json` say of the run: symgen's version, the robot file and its digests,
    the sizes, the options."""
    return {
        "version": __version__, "source": source_label(robot.path),
        "source_sha256": robot.source_sha256,  # of the bytes parsed, not of the file as it is now
        "controller_sha256": controller_sha256(robot), "robot": robot.name,
        "n": robot.n, "m": len(robot.task), "p": p, "real": options.real,
        "options_text": options.command_line(),
    }


def render_into(language: str, job: RenderInput, folder: Path) -> dict[str, str]:
    """One backend's files for ``job``, also written into ``folder``, where the verification's build reads them."""
    rendered = render(language, job)
    for name, text in rendered.items():
        (folder / name).write_text(text, encoding="utf-8")
    return rendered


def refuse_unusable_jbar(derivation: Derivation) -> None:
    """Fail at once (not after minutes of parameterization) where the verification could not find
    well-conditioned states for the step; `symgen check` fails the same arms."""
    jbar, zeros = derivation.function("Jbar"), np.zeros(derivation.robot.n)
    joints = derivation.robot.joints
    well_conditioned_states(lambda q: jbar(q, zeros), [j.type for j in joints], np.random.default_rng(0),
                            derivation.robot.path, [j.limits for j in joints])


def target_metadata(options: GenerateOptions, c_source: Path | None, prefix: str) -> dict | None:
    """The target's flags and the footprint its cross compiler measures (None: no target)."""
    if options.target is None:
        return None
    target = TARGETS[options.target]
    measured = footprint(target, c_source, lambda usage: worst_stack(usage, prefix)) if c_source else {
        "measured": False, "reason": "no C generated (--lang)"}
    return {"name": target.name, "description": target.description, "compiler_flags": list(target.flags),
            "footprint": measured}


def worst_stack(usage: dict[str, int], prefix: str, complete: bool = True) -> dict[str, int]:
    """Stack bytes per public function; `step` with its callees (inlined callees count in the caller).

    ``complete=False``: some functions were not measured (compiled below -O2 for a large arm), so
    the step's worst case is not claimed."""
    def frame(name: str) -> int:
        own = usage.get(f"{prefix}_{name}", 0)
        return own + max((frame(callee) for callee in STEP_CALLS.get(name, ())), default=0)
    public = {name[len(prefix) + 1:]: size for name, size in usage.items() if name.startswith(prefix + "_")}
    return {**dict(sorted(public.items())), **({"step_worst_case": frame("step")} if complete else {})}


def file_hashes(files: dict[str, str]) -> dict[str, str]:
    """SHA-256 of each file as written (UTF-8), by name: how symgen recognises its own output
    and how `symgen.load` refuses C that is not the C this metadata describes."""
    return {name: hashlib.sha256(text.encode("utf-8")).hexdigest() for name, text in sorted(files.items())}


def measurement_report(metadata: dict, verification: Verification, target: dict | None,
                       seconds: dict[str, float]) -> dict:
    """What this machine measured while generating: the verification errors, the host compiler and
    its stack figures, the target's footprint, the stage times.  They depend on the compiler, the
    libm and the load, so they stay out of the output folder (`symgen generate --report FILE`)."""
    robot = metadata["robot"]
    return {
        "generator": metadata["generator"],
        "robot": robot,
        "source_sha256": metadata["source_sha256"],
        "controller_sha256": metadata["controller_sha256"],
        "files": metadata["files"],
        "verification": {
            "samples_per_function": SAMPLES,
            "tolerance": metadata["verification"]["tolerance"],
            "max_relative_error": verification.errors,
            "compiler": verification.compiler,
            # large arms only: functions the verification build compiled below -O2 (see compile.compile_split)
            **({"reduced_optimisation": {name[len(robot) + 1:]: level
                                         for name, level in sorted(verification.reduced.items())}}
               if verification.reduced else {}),
        },
        "stack_bytes_gcc_O2": worst_stack(verification.stack_bytes, robot, complete=not verification.reduced),
        **({"target_footprint": target["footprint"]} if target is not None else {}),
        "seconds": {name: round(value, 3) for name, value in seconds.items()},
    }


def build_metadata(meta: dict, params: Parameterization, settings: ControllerSettings, kernels, programs,
                   options: GenerateOptions, files: dict[str, str]) -> dict:
    """<name>.json; ``files`` are the other files of the folder (the json cannot list its own hash)."""
    robot = params.robot
    parameters = report(params)
    return {
        "generator": f"symgen {meta['version']}",
        "source": display_text(meta["source"]),  # printable, valid UTF-8 (a file name may be neither)
        "source_sha256": meta["source_sha256"],
        # what `symgen simulate` reuses code by: the parsed content the code depends on (codegen/digest.py)
        "controller_sha256": meta["controller_sha256"],
        "robot": robot.name,
        "n": robot.n,
        "m": meta["m"],
        "p": params.p,
        "task": [str(t) for t in robot.task],
        "subtasks": list(robot.subtask_names),
        **({"angle_components": list(robot.angle_components),  # rows of x̄ whose error is wrapped to (−π, π]
            "euler_convention": "R = Rz(ee_yaw) Ry(ee_pitch) Rx(ee_roll)"} if robot.angle_components else {}),
        **({"sources": [{"file": source_label(path), "sha256": digest} for path, digest in robot.sources]}
           if robot.sources else {}),
        "options": {"real": options.real, "languages": list(options.languages), "target": options.target},
        "parameters": parameters["base"],
        "parameters_exact": parameters["exact"],
        "controller_defaults": settings.as_data(params.names),
        "jbar_solve": jbar_solve_data(kernels),
        "layout": function_layout(kernels),
        "state": state_layout(robot.name, options.real, robot.n, params.p),
        "operation_counts": {prog.name: prog.operation_counts() for prog in programs},
        # what the code was verified to (the errors measured are in the report: they depend on the host)
        "verification": {"samples_per_function": SAMPLES, "tolerance": TOLERANCE[options.real]},
        "files": file_hashes(files),
    }


def jbar_solve_data(kernels) -> dict:
    """The step's J̄ solve as data (`collect.jbar_solve_plan`): the joint-selection rows it reads off
    (coefficient exact, as text) and the rows and joints of the block whose pivot test is SINGULAR."""
    plan = jbar_solve_plan(kernels)
    selections = [{"row": s.row, "joint": s.joint, "coefficient": str(s.coefficient)} for s in plan.selections]
    return {"selections": selections, "block_rows": list(plan.free_rows), "block_joints": list(plan.free_joints)}


def write_output(code: GeneratedCode, directory: Path) -> WriteResult:
    """Replace symgen's earlier output of this arm in ``directory``, nothing else (see symgen/output/)."""
    return replace_output(directory, code.files, code.metadata["robot"])
