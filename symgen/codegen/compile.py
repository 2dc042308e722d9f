"""Compile generated C: the verification's build and the library `symgen.load` caches.

Every C compile of symgen runs here, with the firmware warning flags (`compile_flags`):
`compile_split` builds verification's library in its temporary folder (large functions in their
own translation units at a lower -O, gcc's -fstack-usage read back by `read_stack_usage`), and
`compile_library` builds the committed C of an output folder for the per-user cache (cache.py).
Compilers run through `interrupt.run`, so Ctrl-C stops them.

May import: errors, interrupt; nothing else of symgen.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from .. import interrupt
from ..errors import GenerationError, HostEnvironmentError, printable

WARNING_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")  # the firmware's
FLOAT_FLAGS = ("-Wdouble-promotion", "-Wfloat-conversion")


class CompilerNotFoundError(HostEnvironmentError):
    """No C compiler on PATH (set CC)."""


class BuildError(GenerationError):
    """The generated C does not compile cleanly with the firmware warning flags."""


def find_compiler() -> str:
    for candidate in (os.environ.get("CC"), "gcc", "clang", "cc"):
        if candidate and shutil.which(candidate):
            return candidate
    raise CompilerNotFoundError("no C compiler found (install gcc or clang, or set CC)")


def compile_flags(real: str, optimisation: str = "-O2") -> list[str]:
    """The firmware warning flags (plus the float ones for a float build), then a shared library."""
    return [*WARNING_FLAGS, *(FLOAT_FLAGS if real == "float" else ()), optimisation, "-fPIC", "-shared"]


@dataclass(frozen=True)
class Build:
    library: Path
    compiler: str  # the executable's name, as the metadata records it
    stack_bytes: dict[str, int]  # per function, from -fstack-usage (empty unless asked, or with clang)
    reduced: dict[str, str] = field(default_factory=dict)  # function -> the -O it was compiled at, below -O2


def refuse_full_disk(compiler: str, stderr: str) -> None:
    """A compiler that failed because the disk or quota is full (its temporary files go to TMPDIR)
    is the machine's failure, not the C's: one `HostEnvironmentError` line (exit 3), not a BuildError."""
    if interrupt.out_of_space(stderr):
        line = next(x for x in stderr.splitlines() if interrupt.out_of_space(x))
        raise HostEnvironmentError(printable(f"{Path(compiler).name}: {line.strip()} (TMPDIR or the build "
                                             "folder is full: free space or set TMPDIR to another folder)"))


def compile_split(source: Path, library: Path, real: str, functions: Mapping[str, str], *,
                  stack_usage: bool = False) -> Build:
    """``source`` compiled as several translation units in parallel, linked into one ``library``.

    ``functions`` maps a function of the file (its C name) to the -O flag of its translation unit
    (its text as written, after the header and <math.h>); the rest of the file is one unit at
    -O2.  Functions of one -O below SMALL_UNIT_BYTES of text share units of up to UNIT_BYTES
    (`pack_units`): each gcc process costs ~25 ms before it compiles anything, and panda's nine
    small kernels were most of its 15 processes.  No kernel calls another (they call only the rest's
    `<name>_joint_sincos`), so sharing a unit inlines nothing and -fstack-usage reports the same frames.
    Every unit gets the firmware warning flags, and the whole file is also checked by the front
    end as one unit (-fsyntax-only), so the file as written is what passes.  For huge
    straight-line functions, whose -O2 compile time grows as instructions x live values (register
    allocation: see docs/performance.md, "Large arms")."""
    compiler, workdir = find_compiler(), library.parent
    text, bodies = split_functions(source.read_text(encoding="utf-8"), list(functions))
    # packed by each function's size with the static functions it calls, as if it were compiled alone;
    # a unit then gets each static function once, however many of its functions call it
    _, alone = share_static_functions(text, bodies)
    packed = pack_units({name: len(unit) for name, unit in alone.items()}, functions)
    grouped = {names[0] if len(names) == 1 else f"{source.stem}.unit{index}": names
               for index, names in enumerate(packed)}
    rest, units = share_static_functions(text, {unit: "\n".join(bodies[n] for n in names)
                                                for unit, names in grouped.items()})
    header = f'#include "{source.stem}.h"\n\n#include <math.h>\n\n'
    (workdir / f"{source.stem}.rest.c").write_text(rest, encoding="utf-8")
    jobs = [(source.name, "-O2", ["-fsyntax-only"]),
            (f"{source.stem}.rest.c", "-O2", ["-c", "-o", f"{source.stem}.rest.o"])]
    objects = [f"{source.stem}.rest.o"]
    for name, names in grouped.items():
        (workdir / f"{name}.c").write_text(header + units[name], encoding="utf-8")
        jobs.append((f"{name}.c", functions[names[0]], ["-c", "-o", f"{name}.o"]))
        objects.append(f"{name}.o")
    usage = ["-fstack-usage"] if stack_usage else []
    # the longest units first, so that the last one to finish is a short one (gcc's time grows with the
    # function's size; panda's Ybar and Y take 0.5 s each, most units under 0.1 s)
    jobs.sort(key=lambda job: -(workdir / job[0]).stat().st_size)

    def run(job: tuple[str, str, list[str]]) -> str:
        file, level, extra = job
        flags = [f for f in compile_flags(real, level) if f != "-shared"]
        result = interrupt.run([compiler, *flags, *(usage if "-c" in extra else []), *extra, file], cwd=workdir)
        return result.stderr.strip() if result.returncode != 0 else ""

    with ThreadPoolExecutor(max(1, min(len(jobs), os.cpu_count() or 1))) as pool:
        errors = [e for e in pool.map(run, jobs) if e]
    if errors:
        refuse_full_disk(compiler, "\n".join(errors))
        raise BuildError("the generated C does not compile cleanly:\n" + "\n".join(errors))
    result = interrupt.run([compiler, "-shared", "-o", str(library), *objects, "-lm"], cwd=workdir)
    if result.returncode != 0:
        refuse_full_disk(compiler, result.stderr)
        raise BuildError(f"the generated C does not link:\n{result.stderr.strip()}")
    reduced = {name: level for name, level in functions.items() if level != "-O2"}
    stack = {f: b for f, b in read_stack_usage(workdir).items() if f not in reduced} if stack_usage else {}
    return Build(library, Path(compiler).name, stack, reduced)


SMALL_UNIT_BYTES = 20_000  # a function's text below this shares a unit with others of its -O
UNIT_BYTES = 40_000  # ... up to this much text per shared unit


def pack_units(sizes: Mapping[str, int], levels: Mapping[str, str]) -> list[list[str]]:
    """The functions (text sizes in ``sizes``) grouped into translation units, largest first: one of
    SMALL_UNIT_BYTES or more alone, smaller ones of one -O level first-fit into units of at most
    UNIT_BYTES.  Deterministic (by size, then name)."""
    units: list[list[str]] = []
    room: list[int] = []
    for name in sorted(sizes, key=lambda n: (-sizes[n], n)):
        size = sizes[name]
        fit = next((k for k, names in enumerate(units) if size < SMALL_UNIT_BYTES and size <= room[k]
                    and levels[names[0]] == levels[name] and sizes[names[0]] < SMALL_UNIT_BYTES), None)
        if fit is None:
            units.append([name])
            room.append(UNIT_BYTES - size)
        else:
            units[fit].append(name)
            room[fit] -= size
    return units


def split_functions(text: str, names: list[str]) -> tuple[str, dict[str, str]]:
    """(the text without the named function definitions, {name: its definition as written}).

    A definition starts at `<type> <name>(` in column 0 and ends at the first `}` alone in column
    0 after it: the form the C template prints (bodies are indented)."""
    units = {}
    for name in names:
        start = re.search(rf"^\w[\w ]* {re.escape(name)}\(", text, re.M)
        end = text.find("\n}\n", start.end()) if start else -1
        if start is None or end < 0:
            raise BuildError(f"no definition of {name} in the generated C")
        units[name] = text[start.start():end + 3]
        text = text[:start.start()] + text[end + 3:]
    return text, units


def share_static_functions(rest: str, units: dict[str, str]) -> tuple[str, dict[str, str]]:
    """Each `static` function of ``rest`` (`<name>_atan2`) copied once before every unit (a translation
    unit's text, one function or several) that calls it, and removed from ``rest`` when nothing left
    there calls it (-Werror=unused-function)."""
    for match in list(re.finditer(r"^static [\w ]*?(\w+)\(", rest, re.M)):
        name = match.group(1)
        start = rest.find(match.group(0))
        definition = rest[start:rest.find("\n}\n", start) + 3]
        called = re.compile(rf"\b{re.escape(name)}\(")
        units = {unit: definition + "\n" + text if called.search(text) else text for unit, text in units.items()}
        if not called.search(rest.replace(definition, "")):
            rest = rest.replace(definition, "")
    return rest, units


def read_stack_usage(workdir: Path) -> dict[str, int]:
    """Bytes of stack per function from gcc's .su files (clang writes none: empty)."""
    usage = {}
    for su in sorted(workdir.glob("*.su")):
        for line in su.read_text().splitlines():
            location, size, _kind = line.rsplit("\t", 2)
            usage[location.rsplit(":", 1)[-1]] = int(size)
    return usage


def compile_library(compiler: str, flags: list[str], source: Path, library: Path) -> None:
    """``source`` (its header beside it) compiled by ``compiler`` with ``flags`` into ``library``, in
    the source's folder (`symgen.load`'s recipe: ``flags`` are part of its cache key)."""
    command = [compiler, *flags, "-o", str(library), source.name, "-lm"]
    result = interrupt.run(command, cwd=source.parent)
    if result.returncode != 0:
        refuse_full_disk(compiler, result.stderr)
        raise BuildError(f"{source.name} does not compile cleanly with {compiler}:\n{result.stderr.strip()}")
