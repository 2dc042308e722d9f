"""Builds that would break the generated C's guarantees fail at compile time: -ffast-math,
-ffinite-math-only, single-precision constants (gcc and clang).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from ccode import GENERATED, STRICT, have

MAX_SAMPLES = 100_000  # symgen.cli.check.MAX_SAMPLES, checked in test_check_samples_out_of_range


# -- builds that would break the guarantees fail at compile time ---------------------------
@pytest.mark.parametrize("compiler", ["gcc", pytest.param("clang", marks=pytest.mark.toolchain)])
@pytest.mark.parametrize("flag", ["-ffast-math", "-Ofast", "-ffinite-math-only"])
def test_fast_math_build_is_refused(compiler: str, flag: str):
    """Class: a build flag that silently removes the NaN/Inf tests (τ NaN, status OK)."""
    if not have(compiler):
        pytest.skip(f"{compiler} is not installed")
    for name in ("planar3", "panda"):
        result = subprocess.run([compiler, *STRICT, "-O2", flag, "-c", str(GENERATED / name / f"{name}.c"),
                                 "-o", os.devnull], capture_output=True, text=True, check=False)
        assert result.returncode != 0 and "NaN/Inf tests would be removed" in result.stderr, result.stderr


def test_single_precision_constants_are_refused_by_gcc():
    """Class: a double build silently computing with float constants (5e-8 relative error)."""
    if not have("gcc"):
        pytest.skip("gcc is not installed")
    source = str(GENERATED / "planar3" / "planar3.c")
    result = subprocess.run(["gcc", *STRICT, "-O2", "-fsingle-precision-constant", "-c", source, "-o", os.devnull],
                            capture_output=True, text=True, check=False)
    assert result.returncode != 0 and "keep_double_precision" in result.stderr, result.stderr


@pytest.mark.toolchain
def test_clang_keeps_double_constants(tmp_path: Path):
    """clang half: clang ignores -fsingle-precision-constant (a warning, an error under
    -Werror); without -Werror the build passes the same compile-time precision check."""
    if not have("clang"):
        pytest.skip("clang is not installed")
    source = str(GENERATED / "planar3" / "planar3.c")
    strict = subprocess.run(["clang", *STRICT, "-fsingle-precision-constant", "-c", source, "-o", os.devnull],
                            capture_output=True, text=True, check=False)
    assert strict.returncode != 0
    relaxed = subprocess.run(["clang", "-std=c99", "-fsingle-precision-constant", "-c", source, "-o", os.devnull],
                             capture_output=True, text=True, check=False)
    assert relaxed.returncode == 0 and "keep_double_precision" not in relaxed.stderr
