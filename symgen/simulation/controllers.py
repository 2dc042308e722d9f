"""The generated controller the loop calls, behind one module-like face, and where its code comes from.

Part of the simulation stage (the last of the flow); may import any earlier stage (it generates the
code of a controller it has not seen through :mod:`symgen.codegen`).  The face is the one of the
generated NumPy module: ``init() -> state``, ``step(state, q, qd, xd, xd_dot, xd_ddot) -> (status, tau)``,
``kinematics(q, qd) -> (xbar, Jbar, Jbar_dot)``, and a state whose fields (``phi``, ``Kr``, ``dt``, ...)
are attributes.  The Python controller *is* that module, executed from the bytes :mod:`.reuse` checked;
the C one is `symgen.load`'s `CModule` (compiled once per content hash into the per-user cache).

Where the code comes from: a folder the caller names (``folder``, or `simulate --generated DIR`), else
the per-user cache entry ``<cache>/generated/<name>-<controller_sha256[:16]>-<generator_sha256[:12]>/``,
generated there when absent.  Never a folder relative to the current one.  Reuse is decided by the
controller digest, and for the cache by the generator's as well.

May import: codegen, description, errors, the modules of its own package (reuse).
"""

from __future__ import annotations

import sys
from pathlib import Path
from types import ModuleType
from typing import Any

from ..codegen.cache import GeneratedFolderError, cache_folder, private_cache_folder
from ..codegen.cache_prune import mark_used, max_bytes, prune
from ..codegen.cmodule import load
from ..codegen.digest import controller_sha256, generator_sha256
from ..description import Robot
from ..errors import printable
from .reuse import LANGUAGE_FILES, CheckedFolder, checked_folder, make_private, reuse_problem


def cache_entry(robot: Robot) -> Path:
    """The per-user cache folder of this arm's controller: named by its controller digest and by the
    generator's (`generator_sha256`: another symgen, even of the same version, writes other code)."""
    return (private_cache_folder("generated")
            / f"{robot.name}-{controller_sha256(robot)[:16]}-{generator_sha256()[:12]}")


def generated_folder(robot: Robot, folder: str | Path | None = None, log: Any = None) -> Path:
    """The generated code of ``robot``'s controller: ``folder`` (named by the caller; checked, see
    :mod:`.reuse`) when it holds this controller (same ``controller_sha256``, same symgen), else the
    per-user cache entry of that digest (owner-only; see `codegen.cache`), generated when absent.

    A folder that fails the trust checks (another owner, writable by group or others, a file that
    does not match its <name>.json) is a `GeneratedFolderError`, never silently replaced."""
    return checked_generated_folder(robot, folder, log).path


def checked_generated_folder(robot: Robot, folder: str | Path | None = None, log: Any = None) -> CheckedFolder:
    """`generated_folder`, with what was checked: `open_controller` then runs exactly that code."""
    from ..codegen import GenerateOptions, generate, write_output

    digest = controller_sha256(robot)
    max_bytes()  # a malformed SYMGEN_CACHE_MAX_MB is refused before anything is generated
    cached = cache_entry(robot)
    why = None
    if folder is not None:
        checked = checked_folder(folder, robot.name)
        why = reuse_problem(checked, digest)
        if why is None:
            return checked
        why = f"{printable(str(folder))}/ {why}"
    if cached.exists():
        try:
            entry = checked_folder(cached, robot.name)
        except GeneratedFolderError as exc:
            raise GeneratedFolderError(f"{exc} (a cache entry: delete {cached}/ to regenerate it)") from None
        problem = reuse_problem(entry, digest)
        if problem is None:
            mark_used(str(cached))
            return entry
        why = why or f"the cache entry {cached}/ {problem}"
    if log is not None:
        print(f"  {why or 'no generated code for this controller yet'}: generating it into {cached}/", file=log,
              flush=True)
    code = generate(robot, GenerateOptions(real="double", languages=("c", "python")))
    write_output(code, cached)
    make_private(cached, code.metadata)
    prune(str(cache_folder()), keep=f"{cached.parent.name}/{cached.name}")
    return checked_folder(cached, robot.name)


def open_controller(kind: str, folder: str | Path, name: str, optimisation: str = "-O2",
                    expected: CheckedFolder | None = None) -> tuple[Any, dict]:
    """The generated controller in ``folder`` as a module-like object (``kind`` "c" or "python") and its
    <name>.json; every file is checked first (:func:`.reuse.checked_folder`).  ``expected``: the folder
    as an earlier check (the reuse decision) read it; the code run must be that code."""
    if kind not in LANGUAGE_FILES:
        raise ValueError(f"unknown controller {kind!r} (expected c or python)")
    checked = checked_folder(folder, name)
    if expected is not None and checked.meta != expected.meta:
        raise _changed(folder)
    missing = [f"{name}{suffix}" for suffix in LANGUAGE_FILES[kind] if f"{name}{suffix}" not in checked.files]
    if missing:
        raise GeneratedFolderError(f"{printable(str(folder))}: {name}.json lists no {', '.join(missing)} "
                                   f"(generated without --lang {kind}?)")
    if kind == "c":  # symgen.load hashes the C it compiles against the metadata it reads: this one's?
        module = load(folder, optimisation=optimisation)
        if module.metadata.get("files") != checked.meta["files"]:
            raise _changed(folder)
    else:
        module = _import_checked(checked, name)
    meta = checked.meta
    sizes = (getattr(module, "N", None), getattr(module, "TASK_DIM", None), getattr(module, "P", None),
             tuple(getattr(module, "PARAMETERS", ())))
    if sizes != (meta["n"], meta["m"], meta["p"], tuple(row["name"] for row in meta["parameters"])):
        raise GeneratedFolderError(f"{printable(str(folder))}/{name}.json: n, m, p or the parameter names differ "
                                   f"from the code's (edited after generation?); regenerate it")
    return module, meta


def _changed(folder: str | Path) -> GeneratedFolderError:
    """Each read of a folder is whole (`output.settled`), but two reads can see two outputs."""
    return GeneratedFolderError(f"{printable(str(folder))}: its output changed while symgen read it (a concurrent "
                                "symgen generate into it?); run again")


def load_controller(kind: str, folder: Path, name: str, optimisation: str = "-O2") -> Any:
    """The generated controller in ``folder`` as a module-like object: ``kind`` "c" or "python"."""
    return open_controller(kind, folder, name, optimisation)[0]


def _import_checked(checked: CheckedFolder, name: str) -> ModuleType:
    """The generated NumPy module executed from the bytes that were checked (the file on disk is not
    opened again, so it cannot be swapped between the check and the import)."""
    path = checked.path / f"{name}.py"
    module_name = f"_symgen_sim_{name}"
    code = compile(checked.files[f"{name}.py"], str(path), "exec", dont_inherit=True)
    module = ModuleType(module_name)
    module.__file__ = str(path)
    sys.modules[module_name] = module  # as importlib does while a module runs (dataclasses look it up)
    try:
        exec(code, module.__dict__)  # noqa: S102 - symgen's own output, checked against its SHA-256
    except BaseException:
        sys.modules.pop(module_name, None)
        raise
    return module
