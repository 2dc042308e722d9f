"""Embedded targets of `symgen generate --target`: the real type, the cross-compiler flags,
and the footprint of the generated object measured with that cross compiler.

A target fixes what the firmware build needs (`--target cortex-m4f` is `--real float` plus
the flags below; `--target cortex-m7` is `--real double`, or `--real float` when asked for); the
footprint (.text/.rodata/.data/.bss of the generated object alone and the worst-case stack of
`<name>_step`, callees included) goes into the metadata when the cross toolchain is installed,
and says why not otherwise.

May import: interrupt, the modules of its own package.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .. import interrupt
from .compile import read_stack_usage


@dataclass(frozen=True)
class Target:
    name: str
    real: str  # the default real type: the widest the FPU computes in hardware
    reals: tuple[str, ...]  # the real types the target accepts (`--real`)
    prefix: str  # cross toolchain prefix
    flags: tuple[str, ...]
    description: str


# -std=c99 also means -ffp-contract=off: no fused multiply-adds, so the target computes the same
# IEEE single-precision arithmetic as the host verification.  -fno-tree-loop-distribute-patterns:
# gcc would otherwise turn the step's copy and clear loops into memcpy/memset calls, which a
# freestanding image may not have; with it the object needs libm only.
COMMON_FLAGS = ("-std=c99", "-Os", "-ffunction-sections", "-fdata-sections", "-fno-tree-loop-distribute-patterns",
                "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wdouble-promotion", "-Wfloat-conversion")
# The real type per target (docs/firmware.md): the M4F's FPv4-SP computes only single precision, so
# double there is libgcc's soft float (about 30 times the instructions); the M7's FPv5-D16 computes
# both in hardware, so double is the default and float stays available as the faster choice.
TARGETS = {
    "cortex-m4f": Target(
        name="cortex-m4f", real="float", reals=("float",), prefix="arm-none-eabi-",
        flags=("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", *COMMON_FLAGS),
        description="Cortex-M4F, hardware single-precision float (e.g. STM32F4 at 168 MHz)",
    ),
    "cortex-m7": Target(
        name="cortex-m7", real="double", reals=("double", "float"), prefix="arm-none-eabi-",
        flags=("-mcpu=cortex-m7", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv5-d16", *COMMON_FLAGS),
        description="Cortex-M7 with FPv5-D16, hardware single- and double-precision float "
                    "(e.g. STM32F7/H7 at 216-480 MHz)",
    ),
}
SECTIONS = (".text", ".rodata", ".data", ".bss")


def footprint(target: Target, source: Path, worst_stack) -> dict:  # noqa: ANN001 - worst_stack(usage) -> dict
    """Section sizes and stack of the generated object, from the target's cross compiler."""
    compiler, size = f"{target.prefix}gcc", f"{target.prefix}size"
    if not (shutil.which(compiler) and shutil.which(size)):
        return {"measured": False, "reason": f"{compiler} not installed (Debian: gcc-arm-none-eabi)"}
    with interrupt.scratch_folder("symgen-target-") as tmp:
        obj = Path(tmp) / (source.stem + ".o")
        command = [compiler, *target.flags, "-fstack-usage", "-c", str(source), "-o", str(obj)]
        result = interrupt.run(command, cwd=tmp)
        if result.returncode != 0:
            return {"measured": False, "reason": f"{compiler} failed: {result.stderr.strip()[:300]}"}
        listing = subprocess.run([size, "-A", str(obj)], capture_output=True, text=True, check=True).stdout
        version = subprocess.run([compiler, "-dumpversion"], capture_output=True, text=True, check=True).stdout
        stack = worst_stack(read_stack_usage(Path(tmp)))
    sizes = dict.fromkeys(SECTIONS, 0)
    for line in listing.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[1].isdigit():
            for section in SECTIONS:  # -ffunction-sections: .text.<function> and so on
                if parts[0] == section or parts[0].startswith(section + "."):
                    sizes[section] += int(parts[1])
    return {"measured": True, "compiler": f"{compiler} {version.strip()}", "bytes": sizes,
            "stack_step_worst_case": stack["step_worst_case"]}
