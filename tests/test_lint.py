"""The tree stays ruff-clean (part of the suite so CI enforces it)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    # `python -m ruff` finds the ruff installed with the test extras even when the venv is not on PATH
    result = subprocess.run([sys.executable, "-m", "ruff", "check", "symgen", "tests", "benchmarks"], cwd=ROOT,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
