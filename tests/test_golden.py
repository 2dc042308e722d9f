"""generated/ is exactly what `symgen generate` writes today, byte for byte, whatever the hash seed.

Each shipped arm is regenerated in a fresh process (from the repository root, as the
README's command runs it) with a different PYTHONHASHSEED; any difference fails and names
the file.  The output holds only what the robot file and the generator determine, so the
comparison holds on any machine, provided the generator's own packages are the pinned ones of
tests/constraints.txt: with other versions (CasADi's CSE, SymPy's groupings may differ) the
comparison is skipped and says which package differs.  `pytest tests/test_golden.py --update`
rewrites generated/ instead, for a change of the generator or of a robot file.
"""

from __future__ import annotations

import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest
from ccode import GENERATED, REPO_ROOT
from conftest import shipped_robot_paths

pytestmark = pytest.mark.golden

# what decides the bytes of generated/ besides symgen itself
GENERATOR_PACKAGES = ("casadi", "symengine", "sympy", "mpmath", "gmpy2", "numpy", "jinja2", "markupsafe", "pyyaml")
CONSTRAINTS = REPO_ROOT / "tests" / "constraints.txt"


def pinned_versions() -> dict[str, str]:
    """name (lower case) -> version, from the `name==version` lines of tests/constraints.txt."""
    pins = {}
    for line in CONSTRAINTS.read_text(encoding="utf-8").splitlines():
        name, sep, version = line.split("#")[0].strip().partition("==")
        if sep:
            pins[name.strip().lower()] = version.strip()
    return pins


def version_mismatches() -> list[str]:
    pins, found = pinned_versions(), []
    for name in GENERATOR_PACKAGES:
        try:
            installed = metadata.version(name)
        except metadata.PackageNotFoundError:
            installed = "not installed"
        if installed != pins.get(name):
            found.append(f"{name} {installed} (pinned {pins.get(name, 'nowhere')})")
    return found


@pytest.fixture(scope="module")
def pinned_generator(request: pytest.FixtureRequest) -> None:
    """Skip (never fail) the byte comparison under other generator versions than the pinned ones."""
    mismatches = version_mismatches()
    if mismatches and not request.config.getoption("--update"):
        pytest.skip("generated/ was written with the versions of tests/constraints.txt; installed: "
                    + ", ".join(mismatches) + " (install with `pip install -e '.[test]' -c tests/constraints.txt`)")


def test_the_generator_packages_are_pinned():
    pins = pinned_versions()
    assert all(name in pins for name in GENERATOR_PACKAGES), sorted(set(GENERATOR_PACKAGES) - set(pins))


ARMS = [pytest.param(p.stem, marks=pytest.mark.slow) if p.stem in ("panda", "panda_pose", "puma560") else p.stem
        for p in shipped_robot_paths()]


def regenerate(name: str, output: Path, hash_seed: str) -> None:
    env = {**os.environ, "PYTHONHASHSEED": hash_seed, "CC": "gcc"}  # the metadata names the compiler
    command = [sys.executable, "-m", "symgen.cli", "generate", f"robots/{name}.yaml", "-o", str(output)]
    result = subprocess.run(command, cwd=REPO_ROOT, env=env, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("name", ARMS)
def test_generated_output_is_current(name: str, tmp_path: Path, request: pytest.FixtureRequest,
                                     pinned_generator: None):
    committed = GENERATED / name
    if request.config.getoption("--update"):
        regenerate(name, committed, "0")
        return
    fresh = tmp_path / name
    regenerate(name, fresh, str(1 + len(name)))  # a different hash seed per arm, none the default
    # what git tracks: __pycache__ (from importing the module elsewhere) is ignored
    expected = sorted(p.name for p in committed.iterdir() if p.name != "__pycache__") if committed.is_dir() else []
    assert sorted(p.name for p in fresh.iterdir()) == expected, f"generated/{name}/ is missing or has other files"
    for path in sorted(fresh.iterdir()):
        assert path.read_bytes() == (committed / path.name).read_bytes(), (
            f"generated/{name}/{path.name} differs from what this tree generates with the pinned generator: "
            f"if you changed the generator or robots/{name}.yaml, rewrite generated/ with "
            "`pytest tests/test_golden.py --update` and commit it; otherwise this is a bug")


def test_generation_is_deterministic_across_hash_seeds(tmp_path: Path):
    """Two processes with different hash seeds write identical files (planar4: two subtasks)."""
    regenerate("planar4", tmp_path / "a", "1")
    regenerate("planar4", tmp_path / "b", "4242")
    for path in sorted((tmp_path / "a").iterdir()):
        assert path.read_bytes() == (tmp_path / "b" / path.name).read_bytes(), path.name
