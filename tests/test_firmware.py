"""The generated controller on an emulated Cortex-M, equal to the host (examples/firmware, issue 8).

For each arm, examples/firmware/Makefile builds (once per session, in a temporary folder) the
bare-metal demo four times: the float variant (`symgen generate --target cortex-m4f`) for a Cortex-M4F with
hardware single precision, run on QEMU's mps2-an386; the committed double variant for a
Cortex-M3 with soft float, run on mps2-an385; and both for a Cortex-M7 with the double-precision FPU
FPv5-D16 (`--target cortex-m7`), run on mps2-an500; plus a host build of the same program with gcc.
Every torque of every step, every status and the final φ̂ printed by the target (as exact bit
patterns, through semihosting) are compared with the host build: float within 1e-4, double
within 1e-12 (vector-relative, see examples/firmware/compare.py).  The double runs are also
compared with the generated NumPy module on the same inputs.

Skipped, with the reason, only where make, the cross toolchain (gcc-arm-none-eabi and
libnewlib-arm-none-eabi) or qemu-system-arm is missing; .ci/run installs them.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.toolchain  # the ARM cross toolchain with newlib, and QEMU

REPO_ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = REPO_ROOT / "examples" / "firmware"
VARIANTS = ("float", "double", "m7double", "m7float")
TOLERANCE = {"float": 1e-4, "double": 1e-12, "m7double": 1e-12, "m7float": 1e-4}
ARMS = ["planar3", pytest.param("panda", marks=pytest.mark.slow)]


def _load(name: str):  # noqa: ANN202 - a module of examples/firmware
    spec = importlib.util.spec_from_file_location(f"_firmware_{name}", FIRMWARE / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


compare = _load("compare")


def _missing_tools() -> str:
    missing = [tool for tool in ("make", "gcc", "arm-none-eabi-gcc", "qemu-system-arm") if shutil.which(tool) is None]
    if "arm-none-eabi-gcc" not in missing:
        probe = subprocess.run(["arm-none-eabi-gcc", "--specs=nano.specs", "-print-file-name=libc_nano.a"],
                               capture_output=True, text=True, check=False)
        if not Path(probe.stdout.strip()).is_absolute():
            missing.append("newlib for arm-none-eabi")
    if not missing:
        return ""
    return (f"firmware test needs {', '.join(missing)} (Debian: apt-get install gcc-arm-none-eabi "
            "libnewlib-arm-none-eabi qemu-system-arm; .ci/run installs them)")


MISSING = _missing_tools()
pytestmark = pytest.mark.skipif(bool(MISSING), reason=MISSING or "-")

_BUILT: dict[str, Path] = {}


# a path make takes as one target: make splits at spaces and reads ':', '#', '%', '$', '=' and wildcards
MAKE_SAFE_PATH = re.compile(r"[A-Za-z0-9_./+-]+")


@pytest.fixture(scope="session")
def firmware_root(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The builds' folder: a temporary one, or where its path is not one make can take (a TMPDIR with a
    space), a fresh folder under the example's build/ (given to make relative to it), removed afterwards."""
    root = tmp_path_factory.mktemp("firmware")
    if MAKE_SAFE_PATH.fullmatch(str(root)):
        yield root
        return
    made = not (FIRMWARE / "build").exists()
    (FIRMWARE / "build").mkdir(exist_ok=True)
    root = Path(tempfile.mkdtemp(prefix="pytest-", dir=FIRMWARE / "build"))
    try:
        yield root
    finally:
        shutil.rmtree(FIRMWARE / "build" if made else root, ignore_errors=True)


def built(arm: str, root: Path) -> Path:
    """Both variants of one arm built and run under QEMU (once per session); the build folder."""
    if arm not in _BUILT:
        where = os.path.relpath(root, FIRMWARE) if root.is_relative_to(FIRMWARE) else str(root)
        goals = [f"{where}/{arm}-{variant}/out" for variant in VARIANTS]
        command = ["make", "--no-print-directory", "-j2", "-C", str(FIRMWARE), f"BUILD={where}",
                   f"PYTHON={sys.executable}", *goals]
        result = subprocess.run(command, capture_output=True, text=True, check=False, timeout=900)
        assert result.returncode == 0, f"{' '.join(command)} failed:\n{result.stdout[-4000:]}\n{result.stderr[-4000:]}"
        _BUILT[arm] = root
    return _BUILT[arm]


def outputs(folder: Path) -> tuple:  # (target, host) outputs of the demo
    target = compare.parse((folder / "target.out").read_text())
    host_run = subprocess.run([str(folder / "host" / "fw")], capture_output=True, text=True, check=True, timeout=60)
    return target, compare.parse(host_run.stdout)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("arm", ARMS)
def test_target_equals_host(arm: str, variant: str, firmware_root: Path) -> None:
    folder = built(arm, firmware_root) / f"{arm}-{variant}"
    target, host = outputs(folder)
    result = compare.compare(target, host)
    print(f"\n{arm}-{variant}: max τ error {result.tau_error:.1e}, φ̂ error {result.phi_error:.1e}, "
          f"{result.identical}/{result.values} bit-equal, stack of the steps {target.stack} B")
    assert result.ok, f"{arm}-{variant}: " + "; ".join(result.problems)
    assert result.tau_error <= TOLERANCE[variant] and result.phi_error <= TOLERANCE[variant]
    steps = len(target.tau)
    # make_inputs.py: every sample regular but one NaN two steps before the end
    assert target.status == [0] * (steps - 2) + [2, 0]
    assert all(v == 0.0 for v in target.tau[steps - 2])
    assert all(np.isfinite(target.tau[k]).all() and max(map(abs, target.tau[k])) > 0 for k in range(steps - 2))
    assert target.stack is not None and target.stack > 0


@pytest.mark.parametrize("variant", ["double", "m7double"])
@pytest.mark.parametrize("arm", ARMS)
def test_double_target_equals_numpy_module(arm: str, variant: str, firmware_root: Path) -> None:
    """The M3 and M7 double runs against the generated NumPy module (an independent path) on the same inputs."""
    folder = built(arm, firmware_root) / f"{arm}-{variant}"
    target, _ = outputs(folder)
    inputs = _load("make_inputs")
    data = inputs.trajectory(arm, len(target.tau))
    module = inputs.load_module(arm)
    state = module.init()
    state.Gamma = state.Gamma * inputs.GAMMA_SCALE
    for k in range(len(target.tau)):
        status, tau = module.step(state, data["q"][k], data["qd"][k], data["xd"][k], data["xd_dot"][k],
                                  data["xd_ddot"][k])
        assert status == target.status[k], k
        np.testing.assert_allclose(target.tau[k], tau, rtol=0, atol=1e-9 * max(1.0, np.abs(tau).max()))
    np.testing.assert_allclose(target.phi, state.phi, rtol=0, atol=1e-9 * np.abs(state.phi).max())


@pytest.mark.parametrize("arm", ARMS)
def test_each_build_uses_its_fpu(arm: str, firmware_root: Path) -> None:
    root = built(arm, firmware_root)
    disassembly = {}
    for variant in VARIANTS:
        result = subprocess.run(["arm-none-eabi-objdump", "-dr", str(root / f"{arm}-{variant}" / f"{arm}.o")],
                                capture_output=True, text=True, check=True)
        disassembly[variant] = result.stdout
    assert "vmul.f32" in disassembly["float"] and "__aeabi_fmul" not in disassembly["float"]
    assert ".f64" not in disassembly["float"]  # no double arithmetic leaked into the float build
    assert "__aeabi_dmul" in disassembly["double"] and "vmul" not in disassembly["double"]
    # the M7: double on the FPU (no libgcc soft float), float in single precision as on the M4F
    assert "vmul.f64" in disassembly["m7double"] and "__aeabi_d" not in disassembly["m7double"]
    assert "vmul.f32" in disassembly["m7float"] and ".f64" not in disassembly["m7float"]


def test_a_build_folder_with_a_space_is_one_line_from_make(tmp_path: Path) -> None:
    """make splits BUILD='a b' into two targets (it said "mixed implicit and normal rules" and "No rule to
    make target"): the Makefile says what is wrong, in one line, and builds nothing."""
    build = tmp_path / "with space"
    result = subprocess.run(["make", "--no-print-directory", "-C", str(FIRMWARE), f"BUILD={build}", "all"],
                            capture_output=True, text=True, check=False, timeout=60)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0, result.stderr
    assert f"BUILD='{build}': make splits a path at its spaces" in result.stderr
    assert not build.exists()
