"""Embedded targets of `symgen generate --target`: the real type, the cross-compiler flags,
and the footprint of the generated object measured with that cross compiler.

A target fixes what the firmware build needs (`--target cortex-m4f` is `--real float` plus
the flags below); the footprint (.text/.rodata/.data/.bss of the generated object alone and
the worst-case stack of `<name>_step`, callees included) goes into the metadata when the
cross toolchain is installed, and says why not otherwise.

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
    real: str
    prefix: str  # cross toolchain prefix
    flags: tuple[str, ...]
    description: str


# -std=c99 also means -ffp-contract=off: no fused multiply-adds, so the target computes the same
# IEEE single-precision arithmetic as the host verification.  -fno-tree-loop-distribute-patterns:
# gcc would otherwise turn the step's copy and clear loops into memcpy/memset calls, which a
# freestanding image may not have; with it the object needs libm only.
TARGETS = {
    "cortex-m4f": Target(
        name="cortex-m4f", real="float", prefix="arm-none-eabi-",
        flags=("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-std=c99", "-Os",
               "-ffunction-sections", "-fdata-sections", "-fno-tree-loop-distribute-patterns",
               "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wdouble-promotion", "-Wfloat-conversion"),
        description="Cortex-M4F, hardware single-precision float (e.g. STM32F4 at 168 MHz)",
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
