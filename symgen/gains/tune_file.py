"""`symgen tune`'s robot file: the input's text with only the gain lines of `controller:` replaced,
written beside the output and read back before it is renamed; `tune`, the verb as a function.

May import: description, derivation, errors, outfile, the modules of its own package (:mod:`.proposal`).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from ..derivation import Derivation
from ..description import Robot
from ..errors import RobotFileError
from .proposal import Proposal, ProposalError, propose

_TOP_KEY = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*:(.*)$")
_CONTROLLER = re.compile(r"^controller\s*:\s*(#.*)?$")
_DOCUMENT_END = re.compile(r"^\.\.\.(\s+#.*|\s*)$")


class TuneFileError(ValueError):
    """The input cannot be rewritten textually (a flow-style `controller:` mapping, say)."""


def tuned_text(text: str, values: dict[str, str]) -> str:
    """``text`` with the `controller:` keys of ``values`` (alpha, Kr, Gamma) set to the given YAML
    values, every other line (comments included) unchanged: an existing key's line (and the block
    list lines below it) is replaced, a missing key is added at the top of the section, a missing
    section is appended.  ``values`` are plain YAML numbers or flow lists of them (`Proposal`)."""
    for value in values.values():
        if not re.fullmatch(r"[0-9eE.+\-\[\], inf]+", value):
            raise TuneFileError(f"refusing to write the value {value!r}")
    lines = text.splitlines(keepends=True)
    newline = "\r\n" if lines and lines[0].endswith("\r\n") else "\n"
    start = next((i for i, line in enumerate(lines) if _CONTROLLER.match(line.rstrip("\r\n"))), None)
    if start is None:
        if any(line.startswith("controller") and _TOP_KEY.match(line) for line in lines):
            raise TuneFileError("controller: is written in flow style on one line; rewrite it as a block mapping")
        block = f"controller:{newline}" + "".join(f"  {key}: {value}{newline}" for key, value in values.items())
        # before a document end marker `...`: after it YAML allows no more content (only comments)
        end = next((i for i, line in enumerate(lines) if _DOCUMENT_END.match(line.rstrip("\r\n"))), None)
        if end is not None:
            return "".join(lines[:end]) + block + "".join(lines[end:])
        tail = "" if not lines or lines[-1].endswith(("\n", "\r")) else newline
        return text + tail + block
    end = start + 1
    while end < len(lines) and (not lines[end].strip() or lines[end][0] in " \t#"):
        end += 1
    body = lines[start + 1:end]
    indents = [len(line) - len(line.lstrip(" ")) for line in body if line.strip() and not line.lstrip().startswith("#")]
    indent = min(indents) if indents else 2
    out, done, skip_deeper = [], set(), None
    for line in body:
        stripped = line.strip()
        depth = len(line) - len(line.lstrip(" "))
        if skip_deeper is not None:
            if stripped and not stripped.startswith("#") and (depth > skip_deeper or (
                    depth == skip_deeper and stripped.startswith("- "))):
                continue  # the old value's block-list lines
            skip_deeper = None
        match = re.match(r"^( *)(alpha|Kr|Gamma)\s*:(.*)$", line.rstrip("\r\n"))
        if match and len(match.group(1)) == indent:
            key = match.group(2)
            out.append(f"{' ' * indent}{key}: {values[key]}{newline}")
            done.add(key)
            skip_deeper = indent
            continue
        out.append(line)
    missing = [f"{' ' * indent}{key}: {value}{newline}" for key, value in values.items() if key not in done]
    return "".join(lines[:start + 1] + missing + out + lines[end:])


def write_tuned(source: Path, output: Path, proposal: Proposal, force: bool = False,
                source_text: str | None = None) -> Robot:
    """Write the robot file ``source`` with ``proposal``'s gains to ``output`` (never ``source`` itself,
    never over an existing file unless ``force``), atomically (a temporary file beside it, renamed),
    after loading the new text with the strict loader; returns the loaded robot.  OSError propagates.
    ``source_text``: the text the proposal was computed from (`Robot.source_text`), so that an edit
    saved meanwhile is not mixed with gains computed for the old text; None: read ``source`` now."""
    from ..description import load_robot
    from ..description.yaml_reader import read_text
    from ..outfile import refuse_output, write_atomically

    refuse_output(output, [source], force)
    text = tuned_text(source_text if source_text is not None else read_text(str(source)), proposal.yaml_values())
    loaded: list[Robot] = []

    def reads_back(written: Path) -> None:  # what it writes must load, with the gains it claims
        try:
            robot = load_robot(written)
        except RobotFileError as exc:  # named after OUT, not after the temporary file that is removed
            message = str(exc).removeprefix(f"{written}: ")
            raise TuneFileError(f"-o {output}: the rewritten text does not load ({message})") from None
        section = robot.controller
        if section is None or not (np.allclose(section.alpha, proposal.alpha, rtol=1e-15, atol=0)
                                   and np.allclose(section.Kr, proposal.Kr, rtol=1e-15, atol=0)):
            raise TuneFileError(f"-o {output}: the written file does not read back with the proposed gains")
        loaded.append(robot)

    write_atomically(output, text, reads_back)
    robot = loaded[0]
    return robot


def tune(robot: Robot | str | os.PathLike, bandwidth_hz: float | None = None,
         output: str | os.PathLike | None = None, force: bool = False, samples: int = 300) -> Proposal:
    """`symgen tune` as a function: the proposed gains of ``robot`` (a Robot or a robot file), and with
    ``output`` a new robot file carrying them (see `write_tuned`); a proposal whose margins fail is
    never written (`ProposalError`)."""
    from ..description import load_robot

    loaded = robot if isinstance(robot, Robot) else load_robot(robot)
    if loaded.links is None:
        raise TuneFileError("links: missing (the gains depend on the inertia)")
    proposal = propose(Derivation(loaded), bandwidth_hz, samples=samples)
    if output is not None:
        if proposal.report.status == "fail":
            raise ProposalError(f"no gains found that hold at dt = {proposal.report.dt:g} s: "
                                f"{proposal.report.worst().line(proposal.report.dt)}; nothing written")
        write_tuned(Path(loaded.path), Path(output), proposal, force, loaded.source_text)
    return proposal
