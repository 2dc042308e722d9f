"""The generated controller the loop calls, behind one module-like face, and where its code comes from.

Part of the simulation stage (the last of the flow); may import any earlier stage (it regenerates
the code of a changed robot file through :mod:`symgen.codegen`).  The face is the one of the generated
NumPy module: ``init() -> state``, ``step(state, q, qd, xd, xd_dot, xd_ddot) -> (status, tau)``,
``kinematics(q, qd) -> (xbar, Jbar, Jbar_dot)``, and a state whose fields (``phi``, ``Kr``, ``dt``, ...)
are attributes.  The Python controller *is* that module; the C one is `symgen.load`'s `CModule`
(compiled once per content hash into the per-user cache).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from ..codegen.cache import private_cache_folder
from ..codegen.cmodule import load, load_module
from ..description import Robot


def _sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def generated_folder(robot: Robot, folder: str | Path | None = None, log: Any = None) -> Path:
    """The generated code of ``robot``: ``folder`` (default generated/<name>/) when it was
    generated from this very file (same SHA-256), else a fresh `generate` into the per-user
    cache (owner-only; see `codegen.cache`), where no other user can plant a module."""
    from ..codegen import GenerateOptions, generate, write_output

    sha = _sha256(robot.path)
    folder = Path(folder) if folder is not None else Path("generated") / robot.name
    cached = private_cache_folder("generated") / f"{robot.name}-{sha[:16]}"
    for candidate in (folder, cached):
        meta_path = candidate / f"{robot.name}.json"
        if meta_path.is_file():
            meta = json.loads(meta_path.read_text())
            if meta.get("source_sha256") == sha and meta.get("options", {}).get("real") == "double" and all(
                    (candidate / f"{robot.name}{ext}").is_file() for ext in (".c", ".h", ".py")):
                return candidate
    if log is not None:
        why = "missing" if not (folder / f"{robot.name}.json").is_file() else "stale (the robot file changed)"
        print(f"  {folder}/ is {why}: generating a fresh controller into {cached}/", file=log, flush=True)
    write_output(generate(robot, GenerateOptions(real="double", languages=("c", "python"))), cached)
    return cached


def load_controller(kind: str, folder: Path, name: str, optimisation: str = "-O2") -> Any:
    """The generated controller in ``folder`` as a module-like object: ``kind`` "c" or "python"."""
    if kind == "c":
        return load(folder, optimisation=optimisation)
    if kind == "python":
        return load_module(folder / f"{name}.py", f"_symgen_sim_{name}")
    raise ValueError(f"unknown controller {kind!r} (expected c or python)")
