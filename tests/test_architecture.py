"""The module map holds: data flows one way through the stages, and every module says what it may import.

Read from the source with `ast` (imports inside functions count too): a module may import only
the utilities and the stages before its own, never one after it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from ccode import REPO_ROOT

PACKAGE = REPO_ROOT / "symgen"
UTILITIES = {"errors", "expr", "progress", "interrupt", "numeric", "symbolic", "__version__"}
# The flow (README "The flow, one module per stage"), earliest first; equal ranks may not import each other.
RANK = {"description": 1, "kinematics": 2, "dynamics": 3, "energy": 4, "newton_euler": 4, "crba": 4, "model": 4,
        "parameters": 5, "controller": 6, "derivation": 7, "gains": 8, "check": 9, "codegen": 8,
        "plant": 8, "simulation": 9, "cli": 10}


def stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "symgen"


def modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def imported_stages(path: Path) -> tuple[str, set[str]]:
    name = ".".join(("symgen", *path.relative_to(PACKAGE).with_suffix("").parts)).removesuffix(".__init__")
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package.split(".")[: len(package.split(".")) - node.level + 1]
            if node.module:
                found.add(".".join([*base, node.module]))
            else:
                found.update(".".join([*base, alias.name]) for alias in node.names)
    return name, {stage(f) for f in found} - {stage(name), "symgen"}


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_follow_the_flow(path: Path):
    name, stages = imported_stages(path)
    own = stage(name)
    if own == "symgen":  # the package's lazy names: anything
        return
    if own in UTILITIES:
        assert not stages, f"{name}: a utility imports stages {sorted(stages)}"
        return
    assert own in RANK, f"{name}: stage {own!r} is not in the flow (add it to RANK and the README map)"
    later = sorted(s for s in stages if s not in UTILITIES and RANK.get(s, 99) >= RANK[own])
    assert not later, f"{name} (rank {RANK[own]}) reaches forward or sideways to {later}"


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_every_module_says_what_it_does_and_may_import(path: Path):
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")))
    assert doc and len(doc.splitlines()[0]) > 10, f"{path}: no opening docstring"
    assert "may import" in doc.lower(), f"{path}: the docstring does not say what it may import"


def test_the_readme_map_names_every_module():
    readme = (REPO_ROOT / "README.md").read_text(encoding="utf-8")
    block = readme[readme.index("## The flow, one module per stage"):]
    block = block[: block.index("```", block.index("```") + 3)]
    missing = [p.name for p in modules() if p.name != "__init__.py" and p.stem not in block
               and p.parent.name not in ("c", "python")]
    assert not missing, f"README module map misses {missing}"
