"""The module map holds: data flows one way through the stages, and every module says what it may import.

Read from the source with `ast` (imports inside functions count too): a module may import only
the utilities and the stages before its own, never one after it.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
from ccode import REPO_ROOT

PACKAGE = REPO_ROOT / "symgen"
UTILITIES = {"errors", "expr", "progress", "interrupt", "numeric", "symbolic", "output", "outfile", "jsontext",
             "__version__"}
# The flow (docs/architecture.md, "The map, one module per stage"), earliest first; equal ranks may not
# import each other.
RANK = {"description": 1, "kinematics": 2, "dynamics": 3,
        "parameters": 5, "controller": 6, "derivation": 7, "gains": 8, "checks": 9, "codegen": 8, "plant": 8,
        "mujoco_plant": 8.5, "urdf_reference": 8.5, "simulation": 9, "identification": 10, "api": 11, "cli": 12,
        "__main__": 13}


def stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "symgen"


def modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def imported_stages(path: Path) -> tuple[str, set[str]]:
    """The module's name and the stages (top-level parts of symgen) its relative imports reach."""
    name = module_name(path)
    return name, {stage(f) for f in imported_modules(path)} - {stage(name), "symgen"}


def module_name(path: Path) -> str:
    return ".".join(("symgen", *path.relative_to(PACKAGE).with_suffix("").parts)).removesuffix(".__init__")


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_follow_the_flow(path: Path):
    name, stages = imported_stages(path)
    own = stage(name)
    if own == "symgen":  # the package's lazy names: anything
        return
    if own in UTILITIES:
        assert stages <= UTILITIES, f"{name}: a utility imports stages {sorted(stages - UTILITIES)}"
        return
    assert own in RANK, f"{name}: stage {own!r} is not in the flow (add it to RANK and the README map)"
    later = sorted(s for s in stages if s not in UTILITIES and RANK.get(s, 99) >= RANK[own])
    assert not later, f"{name} (rank {RANK[own]}) reaches forward or sideways to {later}"


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_every_module_says_what_it_does_and_may_import(path: Path):
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")))
    assert doc and len(doc.splitlines()[0]) > 10, f"{path}: no opening docstring"
    assert "may import" in doc.lower(), f"{path}: the docstring does not say what it may import"


# Inside the dynamics package (its docstring's role table): the definition first, then the
# formulations built on it, then the assemblies of them.
DYNAMICS_RANK = {"lagrange": 1, "energy": 2, "rnea": 2, "crba": 2, "model": 3, "printed_model": 3}


def test_the_dynamics_package_flows_from_its_definition():
    package = PACKAGE / "dynamics"
    assert {p.stem for p in package.glob("*.py")} - {"__init__"} == set(DYNAMICS_RANK)
    for path in sorted(package.glob("*.py")):
        if path.stem == "__init__":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        siblings = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                    and node.level == 1 and node.module}
        later = sorted(s for s in siblings if DYNAMICS_RANK[s] >= DYNAMICS_RANK[path.stem])
        assert not later, f"dynamics/{path.name} reaches forward or sideways to {later}"


def test_every_package_is_installed():
    """`pip install .` (the README's first command) installs exactly the packages pyproject lists."""
    import tomllib

    listed = set(tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(("symgen", *p.parent.relative_to(PACKAGE).parts)) for p in PACKAGE.rglob("__init__.py")}
    assert found | {"symgen.templates"} == listed


def test_the_architecture_map_names_every_module():
    """Every module file by its exact name (``name.py``, not a substring of another word) in the
    map of docs/architecture.md."""
    text = (REPO_ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    block = text[text.index("## The map, one module per stage"):]
    block = block[: block.index("```", block.index("```") + 3)]
    missing = [str(p.relative_to(PACKAGE)) for p in modules() if p.name != "__init__.py"
               and not re.search(rf"(?<![\w.]){re.escape(p.name)}\b", block)]
    assert not missing, f"docs/architecture.md's map misses {missing}"


def declared_imports(path: Path) -> str:
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    text = doc[doc.lower().index("may import"):] if "may import" in doc.lower() else ""
    return " ".join(text.split("\n\n")[0].split())


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_the_declared_imports_are_the_real_ones(path: Path):
    """What a module's docstring says it may import covers what it imports: each symgen stage or
    utility it reaches by name (its own package's modules by name or as "its own package")."""
    name, _ = imported_stages(path)
    declared = declared_imports(path)
    if name == "symgen" or "earlier stage" in declared:  # any earlier stage: the flow test checks the rank
        return
    words = {w.strip(".") for w in re.findall(r"[\w.]+", declared.lower().replace("`", ""))}
    words |= {w.removeprefix("symgen.") for w in words}
    own = stage(name)
    missing = []
    for module in sorted(imported_modules(path)):
        parts = module.split(".")[1:]
        if parts[0] == own and "own package" in declared:
            continue
        if parts[0] == "__version__" or parts[0] in words or ".".join(parts) in words \
                or any(".".join(parts[:k]) in words for k in range(1, len(parts) + 1)):
            continue
        if own in UTILITIES and parts[0] == own:
            continue
        missing.append(".".join(parts))
    assert not missing, f"{name} imports {missing}, which its 'May import:' line ({declared!r}) does not name"


def imported_modules(path: Path) -> set[str]:
    """Every symgen module a module imports relatively (imports inside functions count too)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package.split(".")[: len(package.split(".")) - node.level + 1]
            if node.module:
                found.add(".".join([*base, node.module]))
            else:
                found.update(".".join([*base, alias.name]) for alias in node.names)
    return found - {name, "symgen"}
