"""The tree stays ruff-clean (part of the suite so CI enforces it)."""

import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    ruff = shutil.which("ruff")
    assert ruff is not None, "ruff is a test dependency (pip install '.[test]')"
    result = subprocess.run([ruff, "check", "symgen", "tests", "benchmarks"], cwd=ROOT,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
