"""The Python API: one function per command-line verb, each taking a `Robot` or a robot file.

| verb              | function                    | returns                                               |
|-------------------|-----------------------------|-------------------------------------------------------|
| `symgen check`    | `symgen.check(robot)`       | the report: ``{"passed": bool, "checks": [...]}``     |
| `symgen params`   | `symgen.params(robot)`      | the base-parameter table (as `params --json`)         |
| `symgen generate` | `symgen.generate(robot)`    | the verified files (`GeneratedCode`); written with ``output`` |
| `symgen simulate` | `symgen.simulate(robot)`    | the run's summary, with its ``"verdict"``             |
| `symgen import`   | `symgen.import_urdf(urdf, base)` | the robot file's text and Robot (`ImportedRobot`) |
| (an MJCF model)   | `symgen.import_mjcf(xml, base)` | the same, read through MuJoCo's compiler           |
| `symgen tune`     | `symgen.tune(robot)`        | the proposed gains (`gains.Proposal`)                 |
| `symgen excite`   | `symgen.excite(robot)`      | the trajectory and its condition numbers (`Excitation`) |
| `symgen identify` | `symgen.identify(robot, logs)` | the estimates, the file's text, the report (`Identification`) |

`symgen.load(folder)` loads the generated C of an output folder; `symgen.load_robot(path)` reads a
robot file; `symgen.derive(robot)` the symbolic model.  Errors are the command line's: a bad file
raises `RobotFileError` (the CLI's exit 2), a failed verification `GenerationError` (exit 1).

May import: checks, codegen, derivation, description, errors, gains, identification, output, parameters, progress,
simulation.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .description import Robot, load_robot

RobotLike = Robot | str | os.PathLike


def _robot(robot: RobotLike) -> Robot:
    return robot if isinstance(robot, Robot) else load_robot(robot)


def check(robot: RobotLike, samples: int = 1000) -> dict:
    """`symgen check`: every check that applies, as data; ``report["passed"]`` is the exit status.

    >>> symgen.check("robots/planar4.yaml")["passed"]
    True
    """
    from .checks import check_robot, findings_as_data

    robot = _robot(robot)
    return findings_as_data(robot, check_robot(robot, samples=samples))


def params(robot: RobotLike) -> dict:
    """`symgen params --json`: the standard and base parameters, each base parameter's expression
    and nominal value.

    >>> [row["name"] for row in symgen.params("robots/planar3.yaml")["base"]][:2]
    ['ZZ1R', 'MX2R']
    """
    from .derivation import Derivation
    from .errors import RobotFileError
    from .parameters import report

    robot = _robot(robot)
    if robot.links is None:
        raise RobotFileError(robot.path, "links", "missing required key (the parameterization needs link data)")
    return report(Derivation(robot).parameterization)


def generate(robot: RobotLike, output: str | os.PathLike | None = None, real: str = "double",
             languages: tuple[str, ...] = ("c", "python"), target: str | None = None) -> Any:
    """`symgen generate`: the verified C and Python of ``robot`` (`codegen.GeneratedCode`: ``files``,
    ``metadata``, ``report``), written to ``output`` when given (only symgen's own files replaced).

    >>> code = symgen.generate("robots/planar3.yaml", output="/tmp/planar3")
    >>> sorted(code.files)
    ['planar3.c', 'planar3.h', 'planar3.json', 'planar3.py']
    """
    from .codegen import GenerateOptions, write_output
    from .codegen import generate as generate_code
    from .output import check_output

    robot = _robot(robot)
    options = GenerateOptions(real=real, languages=tuple(languages), target=target)
    if output is not None:
        check_output(Path(output), robot.name, options.languages)  # refused before the work
    code = generate_code(robot, options)
    if output is not None:
        write_output(code, Path(output))
    return code


def simulate(robot: RobotLike, duration: float | None = None, controller: str = "c",
             out: str | os.PathLike | None = None, plots: bool = False, **overrides: Any) -> dict:
    """`symgen simulate`: the closed loop against the Pinocchio plant; the summary (``verdict`` is
    "converged" only when every criterion of `simulation.pass` holds).  ``out``: also write the
    run's files there; ``overrides``: `simulation.loop.simulate`'s (``gains``, ``torque_limit``, ...).

    >>> symgen.simulate("robots/planar4.yaml", duration=1.0)["verdict"]
    'not_converged'
    """
    from .simulation.analysis import summarize
    from .simulation.loop import simulate as run_loop
    from .simulation.plots import write_outputs

    result = run_loop(_robot(robot), duration=duration, controller=controller, **overrides)
    summary, series = summarize(result)
    if out is not None:
        write_outputs(result, summary, series, out, plots=plots)
    return summary


@dataclass
class ImportedRobot:
    """What `symgen import` makes of a URDF chain: the robot file's text, the Robot it loads as, the
    chain read, and the notes the command prints (no gains written, a chain that is not redundant)."""

    text: str
    robot: Robot
    chain: Any
    notes: list[str] = field(default_factory=list)


def import_urdf(urdf: str | os.PathLike, base: str, tip: str | None = None, snap_tolerance: float | None = None,
                output: str | None = None, strict: bool = False) -> ImportedRobot:
    """`symgen import`: the chain base → tip of a URDF as a commented robot file, with the gains
    `symgen tune` proposes for it (none, and a note saying why, when the proposal fails).  ``output``
    only names the file in messages; nothing is written.

    >>> imported = symgen.import_urdf("panda.urdf", base="panda_link0", tip="panda_link8")
    >>> imported.robot.n, imported.text.startswith("#")
    (7, True)
    """
    from .description.urdf import read_chain

    chain = read_chain(urdf, base, tip, snap_tolerance, strict=strict)
    return _imported(chain, str(urdf), base, snap_tolerance, output)


def import_mjcf(mjcf: str | os.PathLike, base: str, tip: str | None = None,
                output: str | None = None, asset_dirs: tuple[str | os.PathLike, ...] = ()) -> ImportedRobot:
    """`symgen import ARM.xml`: the chain base → tip of an MJCF model (bodies), read through MuJoCo's
    compiler, as a commented robot file with proposed gains (as :func:`import_urdf`).  ``asset_dirs``:
    folders outside the model's own from which its meshes may be read (`--asset-dir`).

    >>> imported = symgen.import_mjcf("jaco_arm.xml", base="b_base", tip="b_6")
    >>> imported.robot.n
    6
    """
    from .description.mjcf import MJCF_SNAP, read_mjcf_chain

    chain, _ = read_mjcf_chain(mjcf, base, tip, tuple(asset_dirs))
    return _imported(chain, str(mjcf), base, MJCF_SNAP, output)


def _imported(chain: Any, source: str, base: str, snap_tolerance: float, output: str | None) -> ImportedRobot:
    """The imported chain as the robot file `symgen import` writes, with the proposed gains."""
    from .description.urdf import chain_yaml

    urdf = source
    text = chain_yaml(chain, str(urdf), base, chain.tip, snap_tolerance)
    robot = robot_from_text(text, output or "<import>")  # what it writes must load
    notes = [f"accepted (as Pinocchio loads it): {what}" for what in chain.accepted]
    gains, note = proposed_gains(robot)
    if gains is not None:
        text = chain_yaml(chain, str(urdf), base, chain.tip, snap_tolerance, gains, note)
        robot = robot_from_text(text, output or "<import>")
    else:
        notes.append(f"no gains written ({note}); K_r = α = Γ = 1 until you set them (`symgen tune`)")
    if not chain.placeholder.redundant:
        notes.append(f"n = m = {robot.n}: the chain is not redundant; the task is "
                     f"[{', '.join(chain.placeholder.task)}] with no subtasks")
    return ImportedRobot(text, robot, chain, notes)


def proposed_gains(robot: Robot) -> tuple[dict[str, str] | None, str]:
    """The gains `symgen tune` proposes for an imported robot (YAML values, a comment), or None and why."""
    import numpy as np

    from .derivation import Derivation
    from .errors import printable
    from .gains import propose

    derivation = Derivation(robot)
    dt = derivation.controller.dt
    try:
        proposal = propose(derivation)
    except (ValueError, np.linalg.LinAlgError) as exc:
        return None, f"the gain proposal failed: {printable(str(exc))}"
    if proposal.report.status == "fail":
        return None, f"the proposed gains fail the sampled-data check: {proposal.report.worst().line(dt)}"
    margin = min(m.factor for m in proposal.report.margins.values() if m.applies)
    return proposal.yaml_values(), (f"alpha, Kr, Gamma: proposed by `symgen tune` for dt = {dt:g} s (bandwidth "
                                    f"{proposal.bandwidth_hz:.3g} Hz; each gain holds up to {margin:.3g}x; "
                                    "docs/gains.md)")


def excite(robot: RobotLike, period: float = 10.0, harmonics: int = 5, seed: int = 0, iterations: int = 40) -> Any:
    """`symgen excite`: the Fourier excitation of ``robot``'s base parameters (``.trajectory``, whose
    ``evaluate(t)`` gives q, q̇, q̈; ``.condition`` and ``.random_conditions``).  Writes nothing."""
    from .identification.excitation import design
    from .identification.model import identification_model

    robot = _robot(robot)
    return design(identification_model(robot), robot, period=period, harmonics=harmonics, seed=seed,
                  iterations=iterations)


def identify(robot: RobotLike, logs: list[str | os.PathLike], validate: tuple = (), method: str = "physical") -> Any:
    """`symgen identify`: the estimates from the CSV ``logs`` (``.ols``, ``.wls``, ``.physical``, ``.phi``,
    ``.bounds``), the identified robot file's text (``.robot_text``) and the report (``.report``).  Writes
    nothing; a bad log raises `identification.run.BadLogError` (the command's exit 2).

    >>> result = symgen.identify("robots/planar3.yaml", ["log.csv"])
    >>> result.report["physical"]["valid_links"]
    True
    """
    from .identification.run import identify as run_identify
    from .progress import Stages

    return run_identify(_robot(robot), [str(p) for p in logs], [str(p) for p in validate], method,
                        Stages(enabled=False))


def robot_from_text(text: str, path: str) -> Robot:
    """A robot file's text through the project's strict loader and parser (``path`` names it in errors)."""
    from .description.parser import RobotParser
    from .description.yaml_reader import read_yaml_text

    return dataclasses.replace(RobotParser(path).robot(read_yaml_text(text, path)), source_text=text)
