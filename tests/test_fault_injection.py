"""Fault injection into the generated C: sanitizers, valgrind, gcc -fanalyzer.

`tests/c/fault_harness.c` calls `<name>_step` and every model function 10^5 times in total
per arm on random, extreme (±1e6), huge, tiny, NaN, ±Inf and singular inputs and checks the
documented rules (status codes, τ finite, φ̂ unchanged on failure, ...); see its header.
Each shipped arm is run in double and the small arms plus puma560 in float, built with
`-fsanitize=address,undefined -fno-sanitize-recover=all`; one arm runs under valgrind; the
small arms' sources must be clean under `gcc -fanalyzer`.  Figures: docs/hardening.md
(`python -m pytest -q -rP tests/test_fault_injection.py` prints the counts).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from ccode import GENERATED, REPO_ROOT, have, metadata
from harness import SANITIZE, SANITIZER_ENV, build, check_counts, run_harness

DOUBLE_ARMS = ["planar3", "planar3_paper", "planar4", "scara", "puma560", "panda"]
SMALL = ["planar3", "planar3_paper", "planar4", "scara"]
FLOAT_ARMS = [*SMALL, "puma560", "panda"]

pytestmark = [pytest.mark.toolchain,
              pytest.mark.skipif(not have("gcc"), reason="gcc is needed for the fault harness")]


@pytest.fixture(scope="session")
def float_sources(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Float C of FLOAT_ARMS, generated (and verified by symgen) here: it is not committed."""
    from symgen import load_robot
    from symgen.codegen import GenerateOptions, generate, write_output

    folder = tmp_path_factory.mktemp("fault_float")
    for name in FLOAT_ARMS:
        robot = load_robot(REPO_ROOT / "robots" / f"{name}.yaml")
        write_output(generate(robot, GenerateOptions(real="float", languages=("c",))), folder / name)
    return folder


def _arm_params(names: list[str], slow: set[str]) -> list:
    return [pytest.param(n, marks=pytest.mark.slow) if n in slow else n for n in names]


@pytest.mark.parametrize("name", _arm_params(DOUBLE_ARMS, {"puma560", "panda"}))
def test_fault_harness_double(name: str, tmp_path: Path):
    binary = build(GENERATED / name, name, tmp_path / f"harness_{name}", SANITIZE)
    check_counts(run_harness(binary, f"{name} double asan+ubsan"), name)


@pytest.mark.slow
@pytest.mark.parametrize("name", FLOAT_ARMS)
def test_fault_harness_float(name: str, tmp_path: Path, float_sources: Path):
    folder = float_sources / name
    assert metadata(name, folder)["options"]["real"] == "float"
    binary = build(folder, name, tmp_path / f"harness_{name}_float", SANITIZE)
    check_counts(run_harness(binary, f"{name} float asan+ubsan"), name)


@pytest.mark.skipif(not have("valgrind"), reason="valgrind is not installed")
def test_fault_harness_under_valgrind(tmp_path: Path):
    """planar3 (double) without sanitizers, memcheck: no invalid access, no uninitialised use, no leak."""
    binary = build(GENERATED / "planar3", "planar3", tmp_path / "harness_planar3_plain", ["-O0"])
    wrapper = ("valgrind", "--tool=memcheck", "--error-exitcode=99", "--leak-check=full",
               "--errors-for-leak-kinds=all", "--track-origins=yes", "-q")
    counts = run_harness(binary, "planar3 double valgrind", wrapper=wrapper)
    check_counts(counts, "planar3")


def test_saturation_does_not_hide_overflow(tmp_path: Path):
    """Regression (found by this harness, fixed): with limit_torque = 1 an overflowed τ
    (K_r r = −Inf) was clipped to −τ_max and reported OK; it must be NONFINITE_RESULT."""
    binary = build(GENERATED / "planar3", "planar3", tmp_path / "probe_planar3", SANITIZE)
    result = subprocess.run([str(binary), "probe-overflow"], capture_output=True, text=True, check=False,
                            timeout=60, env={**os.environ, **SANITIZER_ENV})
    print(result.stdout)
    assert "limit_torque=0 status=3" in result.stdout  # the part that works
    assert result.returncode == 0, result.stdout


@pytest.mark.parametrize("name", DOUBLE_ARMS)
def test_gcc_analyzer_clean(name: str):
    """gcc -fanalyzer on the generated C (double) reports nothing."""
    source = GENERATED / name / f"{name}.c"
    command = ["gcc", "-std=c99", "-fanalyzer", "-Wall", "-Wextra", "-O0", "-c", str(source), "-o", os.devnull]
    result = subprocess.run(command, capture_output=True, text=True, check=False, timeout=600)
    assert result.returncode == 0, result.stderr
    assert result.stderr.strip() == "", result.stderr


@pytest.mark.slow
@pytest.mark.parametrize("name", ["planar3", "scara"])
def test_gcc_analyzer_clean_float(name: str, float_sources: Path):
    source = float_sources / name / f"{name}.c"
    command = ["gcc", "-std=c99", "-fanalyzer", "-Wall", "-Wextra", "-Wdouble-promotion", "-Wfloat-conversion",
               "-O0", "-c", str(source), "-o", os.devnull]
    result = subprocess.run(command, capture_output=True, text=True, check=False, timeout=600)
    assert result.returncode == 0, result.stderr
    assert result.stderr.strip() == "", result.stderr
