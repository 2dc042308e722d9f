"""Flash, RAM, stack and instructions per step of the generated controller on Cortex-M.

    python benchmarks/firmware_footprint.py [--arms planar3,panda] [--count planar3,panda] [--json out.json]
    python benchmarks/firmware_footprint.py --table [--json benchmarks/results/firmware.json]   # no measuring

For every arm in generated/ and every variant (float: Cortex-M4F, -mfloat-abi=hard
-mfpu=fpv4-sp-d16, the C of `symgen generate --target cortex-m4f`; double: Cortex-M3, soft float, the
committed generated/<arm>/<arm>.c; m7double and m7float: the same two C files on a Cortex-M7,
-mfloat-abi=hard -mfpu=fpv5-d16, the double-precision FPU of `--target cortex-m7`) the object is
built by examples/firmware/config.mk with the firmware flags (-Os, -ffunction-sections) and measured:

* .text / .rodata / .data / .bss of the generated code alone (arm-none-eabi-size -A on its
  object, all functions; the sections of each kind summed);
* the worst-case stack of `<name>_step` from gcc's -fstack-usage, callees included along
  symgen's call graph (`STEP_CALLS`; inlined helpers are part of their caller's frame; gcc's
  clones such as `saturate.part.0` count as the function).  libm and libgcc (soft-float
  double) are not in that number; for the arms of --count the stack the steps really used
  under QEMU (stack painting in examples/firmware/main.c) is given as well;
* for the arms of --count: the demo image's sections and how much of the generated code the
  linker kept (--gc-sections: only step and its callees); and the image (examples/firmware)
  run under QEMU with one guest instruction per translation block (-singlestep) and
  `-d exec,nochain`, streamed through a FIFO: the instructions executed between
  fw_probe_begin and fw_probe_end (one step in steady state, ~10 instructions of call
  overhead included) are the count, and the cycle proxy at 1 kHz is that count against the
  cycles of one period: 168 000 on a 168 MHz M3/M4 part, 216 000 on a 216 MHz M7 (STM32F7).

Measurements only (run by hand; `--json benchmarks/results/firmware.json` keeps them, and the tables of
docs/firmware.md are printed from that file: `--table`, or `python benchmarks/tables.py`).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE = ROOT / "examples" / "firmware"
VARIANTS = ("float", "double", "m7double", "m7float")
MACHINE = {"float": "mps2-an386", "double": "mps2-an385", "m7double": "mps2-an500", "m7float": "mps2-an500"}
CPU_HZ, LOOP_HZ = 168_000_000, 1000
CPU_HZ_BY_VARIANT = {"float": CPU_HZ, "double": CPU_HZ, "m7double": 216_000_000, "m7float": 216_000_000}
CLONE = re.compile(r"\.(part|constprop|isra|cold|lto_priv)(\.\d+)?")


def make(config: str, goal: str, build: Path) -> None:
    command = ["make", "--no-print-directory", "-s", "-C", str(FIRMWARE), "-f", "config.mk", f"CONFIG={config}",
               f"BUILD={build}", f"PYTHON={sys.executable}", goal]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{result.stdout}\n{result.stderr}")


def section_sizes(obj: Path) -> dict[str, int]:
    out = subprocess.run(["arm-none-eabi-size", "-A", str(obj)], capture_output=True, text=True, check=True).stdout
    sizes = dict.fromkeys((".text", ".rodata", ".data", ".bss"), 0)
    for line in out.splitlines():
        words = line.split()
        if len(words) >= 2 and words[1].isdigit():
            for kind in sizes:
                if words[0] == kind or words[0].startswith(kind + "."):
                    sizes[kind] += int(words[1])
    return sizes


def linked_sizes(map_file: Path, obj: Path) -> int:
    """Bytes of ``obj`` that the linker kept in the image (--gc-sections drops what step does not call)."""
    text = map_file.read_text().split("Linker script and memory map", 1)[1]
    entry = re.compile(r"^ (\.[\w.]+)\s+0x[0-9a-f]+\s+0x([0-9a-f]+)\s+(\S+\.o)$", re.M)
    return sum(int(size, 16) for _, size, name in entry.findall(text) if Path(name).resolve() == obj.resolve())


def stack_usage(su: Path, prefix: str) -> tuple[dict[str, int], bool]:
    """Bytes per function (clones folded into their function); whether every frame is static."""
    usage: dict[str, int] = {}
    bounded = True
    for line in su.read_text().splitlines():
        location, size, kind = line.rsplit("\t", 2)
        name = CLONE.sub("", location.rsplit(":", 1)[1])
        if name.startswith(prefix + "_"):
            usage[name[len(prefix) + 1:]] = max(usage.get(name[len(prefix) + 1:], 0), int(size))
            bounded &= kind.strip() == "static"
    return usage, bounded


def worst_case(usage: dict[str, int], calls: dict[str, tuple[str, ...]], name: str = "step") -> int:
    return usage.get(name, 0) + max((worst_case(usage, calls, c) for c in calls.get(name, ())), default=0)


def count_step(elf: Path, machine: str, workdir: Path) -> tuple[int, Counter, str]:
    """Instructions between fw_probe_begin and fw_probe_end, per function; and the demo's output."""
    fifo = workdir / f"exec-{os.getpid()}.fifo"
    output = workdir / "semihosting.out"
    os.mkfifo(fifo)
    command = ["qemu-system-arm", "-M", machine, "-display", "none", "-monitor", "none", "-serial", "none",
               "-chardev", f"file,id=semihosting,path={output}",
               "-semihosting-config", "enable=on,target=native,chardev=semihosting",
               "-singlestep", "-d", "exec,nochain", "-D", str(fifo), "-kernel", str(elf)]
    qemu = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    timer = threading.Timer(900, qemu.kill)
    timer.start()
    functions: Counter = Counter()
    inside = False
    try:
        with open(fifo, encoding="ascii", errors="replace") as log:
            for line in log:
                if not line.startswith("Trace"):
                    continue
                symbol = line.rsplit("] ", 1)[-1].strip()
                if symbol == "fw_probe_end":
                    inside = False
                    # keep reading: QEMU must not block on a full FIFO
                elif inside:
                    functions[symbol] += 1
                elif symbol == "fw_probe_begin" and not functions:
                    inside = True
        _, err = qemu.communicate()
    finally:
        timer.cancel()
        fifo.unlink()
    if qemu.returncode != 0:
        raise SystemExit(f"{' '.join(command)} exited with {qemu.returncode}: {err}")
    functions["fw_probe_begin"] -= 1  # its own return
    return sum(functions.values()), functions, output.read_text()


# -- the docs' tables (benchmarks/tables.py rewrites them between marker comments) -----------------------
VARIANT_LABELS = {"float": "float (M4F)", "double": "double (M3)", "m7double": "double (M7)", "m7float": "float (M7)"}


def footprint_row(config: str, row: dict) -> str:
    arm, variant = config.rsplit("-", 1)
    measured = f"{row['stack_measured']:,} B" if "stack_measured" in row else "-"
    count_text = f"{row['instructions_step']:,}" if "instructions_step" in row else "-"
    return (f"| {arm} | {VARIANT_LABELS[variant]} | {row['.text']:,} | {row['.rodata']:,} | {row['.data']:,} "
            f"| {row['.bss']:,} | {row['stack_step']:,} B{'' if row['stack_bounded'] else ' (dynamic!)'} "
            f"| {measured} | {count_text} |")


FOOTPRINT_HEAD = ("| arm | variant | .text | .rodata | .data | .bss | stack of step (static, callees) "
                  "| stack used under QEMU | instructions per step |\n"
                  "| --- | --- | --: | --: | --: | --: | --: | --: | --: |")


def footprint_table(result: dict) -> str:
    return "\n".join([FOOTPRINT_HEAD] + [footprint_row(c, r) for c, r in result["results"].items()])


def budget_table(result: dict) -> str:
    """Instructions per step against the cycles of one period (one cycle per instruction as the proxy)."""
    clocks = result.get("cpu_hz_by_variant", {})
    lines = [f"| arm, variant | instructions per step | clock | share of a {result['loop_hz'] // 1000} kHz period "
             "| left |", "| --- | --: | --: | --: | --: |"]
    for config, row in result["results"].items():
        if "instructions_step" in row:
            arm, variant = config.rsplit("-", 1)
            hz = clocks.get(variant, result["cpu_hz"])
            budget = hz // result["loop_hz"]
            count = row["instructions_step"]
            left = f"{budget - count:,} cycles" if count <= budget else "none: over the period"
            lines.append(f"| {arm} {VARIANT_LABELS[variant]} | {count:,} | {hz // 1_000_000} MHz "
                         f"| {100 * count / budget:.1f} % | {left} |")
    return "\n".join(lines)


def image_table(result: dict) -> str:
    """What a firmware links: the generated code the linker keeps (step and callees) and the demo image."""
    lines = ["| arm, variant | generated code kept (--gc-sections) | demo image .text | demo image .bss |",
             "| --- | --: | --: | --: |"]
    for config, row in result["results"].items():
        if "image" in row:
            arm, variant = config.rsplit("-", 1)
            lines.append(f"| {arm} {VARIANT_LABELS[variant]} | {row['linked_generated_bytes']:,} B "
                         f"| {row['image']['.text']:,} B | {row['image']['.bss']:,} B |")
    return "\n".join(lines)


def markdown_tables(result: dict) -> dict[str, str]:
    """The tables of docs/firmware.md, by marker name."""
    return {"firmware_footprint": footprint_table(result), "firmware_budget": budget_table(result),
            "firmware_image": image_table(result)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", default="", help="comma-separated (default: every arm in generated/)")
    parser.add_argument("--count", default="planar3,panda", help="arms whose step is counted under QEMU")
    parser.add_argument("--build", type=Path, default=FIRMWARE / "build")
    parser.add_argument("--json", help="write the results here (with --table: read them, default "
                        "benchmarks/results/firmware.json)")
    parser.add_argument("--table", action="store_true", help="print the docs' markdown tables from --json; no build")
    args = parser.parse_args()
    if args.table:
        source = Path(args.json or ROOT / "benchmarks" / "results" / "firmware.json")
        from tables import print_tables  # beside this script

        return print_tables(markdown_tables, source)
    sys.path.insert(0, str(ROOT))
    from symgen.codegen.generate import STEP_CALLS

    arms = sorted(p.name for p in (ROOT / "generated").iterdir() if (p / f"{p.name}.c").exists())
    if args.arms:
        arms = [a for a in arms if a in args.arms.split(",")]
    counted = [a for a in args.count.split(",") if a]
    build = args.build.resolve()
    results: dict[str, dict] = {}
    print(FOOTPRINT_HEAD)
    for arm in arms:
        for variant in VARIANTS:
            config = f"{arm}-{variant}"
            make(config, f"{build}/{config}/{arm}.o", build)
            row = section_sizes(build / config / f"{arm}.o")
            usage, bounded = stack_usage(build / config / f"{arm}.su", arm)
            row["stack_step"] = worst_case(usage, STEP_CALLS)
            row["stack_bounded"] = bounded
            if arm in counted:
                make(config, "image", build)
                with tempfile.TemporaryDirectory() as tmp:
                    count, functions, text = count_step(build / config / "fw.elf", MACHINE[variant], Path(tmp))
                row["instructions_step"] = count
                row["instructions_by_function"] = dict(functions.most_common(8))
                row["stack_measured"] = int(re.search(r"^stack (\d+) bytes", text, re.M).group(1))
                row["image"] = section_sizes(build / config / "fw.elf")
                row["linked_generated_bytes"] = linked_sizes(build / config / "fw.map", build / config / f"{arm}.o")
            results[config] = row
            print(footprint_row(config, row), flush=True)
    for config, row in results.items():
        if "instructions_step" in row:
            hz = CPU_HZ_BY_VARIANT[config.rsplit("-", 1)[1]]
            budget = hz // LOOP_HZ
            count = row["instructions_step"]
            top = ", ".join(f"{name} {n:,}" for name, n in row["instructions_by_function"].items())
            print(f"\n{config}: {count:,} instructions per step = {100 * count / budget:.1f} % of the {budget:,} "
                  f"cycles of a 1 kHz period at {hz // 1_000_000} MHz (if 1 cycle per instruction), "
                  f"{budget - count:,} left\n"
                  f"  by function: {top}\n  demo image: {row['image']} (stack not included), of which "
                  f"{row['linked_generated_bytes']:,} bytes are generated code (step and its callees)")
    if args.json:
        Path(args.json).write_text(json.dumps({"cpu_hz": CPU_HZ, "cpu_hz_by_variant": CPU_HZ_BY_VARIANT,
                                               "loop_hz": LOOP_HZ, "results": results},
                                              indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
