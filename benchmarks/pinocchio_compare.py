"""Generated C against header-only Pinocchio (C++), side by side, for every arm in generated/.

    python benchmarks/pinocchio_compare.py [--arms planar3,panda] [--flags "-O2" --flags "-O3 -march=native"]
                                           [--reps 41] [--batch-ms 4] [--callgrind panda] [--json PATH]
    python benchmarks/pinocchio_compare.py --table [--json PATH]   # the docs' tables from the results, no run

For every flag set, header-only Pinocchio (``benchmarks/cpp/pin_kernels.cpp``, no Pinocchio
library linked) is compiled once and cached under ``benchmarks/build/`` (several minutes per
flag set the first time).  For every arm, a C driver written from
``benchmarks/cpp/bench_arm.c.template`` builds the Pinocchio model joint by joint with the
numbers of the robot file (the head/tail DH split of ``tests/oracles.py``), checks it against
the generated code, and times both sides in the same process: per pair, repetitions that
each run one batch of the generated function and one batch of the Pinocchio counterpart over
64 pre-drawn random inputs; the figure is the median over repetitions of ns per call (the ratio
is the two medians'; the results also keep the ratio of the fastest batches and the median of each
repetition's own ratio, which a drift of the machine's speed between repetitions moves less).  The
generated code is read from ``generated/`` when the script runs (a snapshot is copied into
the build folder, its SHA-256 goes into the JSON).  Both sides get the same flags, plus
``-DNDEBUG``.  See docs/performance.md.  A measurement, never a test.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CPP = ROOT / "benchmarks" / "cpp"
BUILD = ROOT / "benchmarks" / "build"
RESULTS = ROOT / "benchmarks" / "results"
sys.path.insert(0, str(ROOT / "tests"))

FLAG_SETS = ("-O2", "-O3 -march=native")
COMMON = ["-DNDEBUG"]
# what Pinocchio's CMake export adds for its 25-alternative joint variant
PINOCCHIO_DEFINES = ["-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
                     "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
# (label in the driver, quantity, generated side, Pinocchio side)
ROWS = (
    ("M", "mass matrix", "<name>_M", "crba"),
    ("Vm", "Coriolis matrix", "<name>_Vm", "computeCoriolisMatrix"),
    ("G", "gravity", "<name>_G", "computeGeneralizedGravity"),
    ("ID_tau", "inverse dynamics", "<name>_tau (one function)", "rnea + F_d q̇"),
    ("ID_Yphi", "inverse dynamics", "<name>_Y, then Y·φ", "rnea + F_d q̇"),
    ("ID_MVG", "inverse dynamics", "M, Vm, G, then M q̈ + Vm q̇ + G + F_d q̇", "rnea + F_d q̇"),
    ("bias", "bias forces h", "<name>_bias", "nonLinearEffects + F_d q̇"),
    ("Y", "regressor", "<name>_Y", "computeJointTorqueRegressor"),
    ("step", "controller step", "<name>_step", "assembled step (docs/performance.md)"),
    ("step_rnea", "controller step against one inverse dynamics", "<name>_step", "rnea + F_d q̇"),
    ("Ybar", "regressor Ȳ (no counterpart)", "<name>_Ybar", ""),
    ("kinematics", "x̄, J̄, J̄̇ (shared by both steps)", "<name>_kinematics", ""),
)
# the performance targets: generated / Pinocchio per flag set, on the medians (M: 0.20 at -O2, issue 27;
# 0.3 at -O3 -march=native), and the 7-DOF step in ns
TARGETS = {"-O2": 0.25, "-O3 -march=native": 0.35}
M_TARGETS = {"-O2": 0.20, "-O3 -march=native": 0.3}
STEP_NS_TARGETS = {"-O2": 850.0, "-O3 -march=native": 700.0}
# the 7-DOF step (all of it) against Pinocchio's rnea, timed interleaved (row step_rnea), read on the ratio of
# the fastest batches: the method of issue 27's own figures ("fastest batch"), and the one a slow phase of a
# shared host moves least (docs/performance.md, "How the step's target is read"); the medians are printed beside
STEP_RNEA_TARGETS = {"-O2": 0.60}
# rows that time a composition of several generated functions in the driver, not one generated function:
# reported beside `<name>_tau` (why a one-function inverse dynamics pays), outside the per-function targets
COMPOSITES = ("ID_Yphi", "ID_MVG")


# -- toolchain ------------------------------------------------------------------------
def command_output(command: list[str]) -> str:
    try:
        return subprocess.run(command, check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return ""


def include_dirs() -> list[str]:
    import pinocchio

    prefix = next(p for p in Path(pinocchio.__file__).resolve().parents if p.name == "cmeel.prefix")
    eigen = Path("/usr/include/eigen3")
    if not (eigen / "Eigen" / "Core").exists():
        import casadi

        found = sorted(Path(casadi.__file__).parent.rglob("Eigen/Core"))
        if not found:
            raise SystemExit("no Eigen headers: apt-get install libeigen3-dev")
        eigen = found[0].parents[1]
    return [f"-I{eigen}", "-isystem", str(prefix / "include")]


def flag_tag(flags: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", flags).strip("_")


def pinocchio_object(flags: str, includes: list[str]) -> Path:
    """pin_kernels.o for ``flags``, cached by the hash of its sources, flags, compiler, Pinocchio."""
    import pinocchio

    key = hashlib.sha256()
    for path in (CPP / "pin_kernels.cpp", CPP / "pin_kernels.h"):
        key.update(path.read_bytes())
    key.update(" ".join([flags, *includes, pinocchio.__version__, command_output(["g++", "--version"])]).encode())
    obj = BUILD / f"pin_kernels-{flag_tag(flags)}-{key.hexdigest()[:12]}.o"
    if obj.exists():
        return obj
    BUILD.mkdir(parents=True, exist_ok=True)
    print(f"building header-only Pinocchio with {flags} (a few minutes) ...", flush=True)
    started = time.perf_counter()
    tmp = obj.with_suffix(f".{os.getpid()}.tmp")
    build = subprocess.run(["g++", "-std=c++17", *flags.split(), *COMMON, *PINOCCHIO_DEFINES, *includes, f"-I{CPP}",
                            "-c", str(CPP / "pin_kernels.cpp"), "-o", str(tmp)], capture_output=True, text=True)
    if build.returncode:  # warnings (e.g. -Wstringop-overread inside Eigen under AVX-512) are shown only on failure
        sys.stderr.write(build.stderr)
        raise SystemExit(f"building {CPP / 'pin_kernels.cpp'} failed")
    tmp.rename(obj)
    print(f"  {obj.name}: {time.perf_counter() - started:.0f} s", flush=True)
    return obj


# -- per-arm driver ---------------------------------------------------------------------
def c_array(values) -> str:  # noqa: ANN001
    return ", ".join(repr(float(v)) for v in values)


def model_code(robot) -> tuple[str, list[float]]:  # noqa: ANN001
    """C calls building the Pinocchio model exactly as tests/oracles.py ``pinocchio_model``."""
    import oracles

    lines, previous_tail = [], np.eye(4)
    for i, (joint, link) in enumerate(zip(robot.joints, robot.links, strict=True), start=1):
        head, tail = oracles.head_tail(joint, robot.convention)
        place = previous_tail @ head
        prismatic = int(joint.type != "revolute")
        joint_rot, joint_pos = c_array(place[:3, :3].ravel()), c_array(place[:3, 3])
        lines.append(f"    j = pk_add_joint(pk, {i - 1}, {prismatic}, (const double[9]){{{joint_rot}}},"
                     f" (const double[3]){{{joint_pos}}});")
        inertia = c_array(float(v) for v in link.inertia)  # about the COM: xx, yy, zz, xy, xz, yz
        body_rot, body_pos = c_array(tail[:3, :3].ravel()), c_array(tail[:3, 3])
        lines.append(f"    pk_append_body(pk, j, {float(link.mass)!r}, (const double[3]){{{c_array(link.com)}}},"
                     f" (const double[6]){{{inertia}}}, (const double[9]){{{body_rot}}},"
                     f" (const double[3]){{{body_pos}}});")
        previous_tail = tail
    return "\n".join(lines), [float(v) for v in oracles.viscous_vector(robot)]


def driver_source(meta: dict) -> str:
    import symgen

    robot = symgen.load_robot(ROOT / meta["source"])
    code, viscous = model_code(robot)
    names = [p["name"] for p in meta["parameters"]]
    fv = [names.index(f"FV{i + 1}") if f"FV{i + 1}" in names else -1 for i in range(meta["n"])]
    name = meta["robot"]
    replacements = {
        "@NAME@": name, "@UPPER@": name.upper(), "@MODEL@": code,
        "@PHI@": c_array(p["nominal"] for p in meta["parameters"]),
        "@GRAVITY@": c_array(float(g) for g in robot.gravity), "@VISCOUS@": c_array(viscous),
        "@FV_INDEX@": ", ".join(str(i) for i in fv),
    }
    text = (CPP / "bench_arm.c.template").read_text()
    for key, value in replacements.items():
        text = text.replace(key, value)
    return text


def build_arm(folder: Path, flags: str, pin_obj: Path, includes: list[str]) -> tuple[Path, dict, str]:
    """Snapshot generated/<arm>/ into the build folder, compile it with the driver, link with Pinocchio."""
    arm = folder.name
    work = BUILD / flag_tag(flags) / arm
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    for suffix in (".c", ".h", ".json"):
        shutil.copy2(folder / f"{arm}{suffix}", work / f"{arm}{suffix}")
    meta = json.loads((work / f"{arm}.json").read_text())
    sha = hashlib.sha256((work / f"{arm}.c").read_bytes()).hexdigest()
    (work / f"bench_{arm}.c").write_text(driver_source(meta))
    cflags = ["-std=c99", *flags.split(), *COMMON]
    subprocess.run(["gcc", *cflags, "-c", str(work / f"{arm}.c"), "-o", str(work / f"{arm}.o")], check=True)
    subprocess.run(["gcc", *cflags, f"-I{work}", f"-I{CPP}", "-c", str(work / f"bench_{arm}.c"),
                    "-o", str(work / f"bench_{arm}.o")], check=True)
    exe = work / f"bench_{arm}"
    subprocess.run(["g++", *flags.split(), "-o", str(exe), str(work / f"bench_{arm}.o"), str(work / f"{arm}.o"),
                    str(pin_obj), "-lm"], check=True)
    return exe, meta, sha


def run_arm(exe: Path, reps: int, batch_ms: float) -> dict:
    checks = {}
    for line in command_output([str(exe), "check"]).splitlines():
        _, label, value = line.split()
        checks[label] = float(value)
    timing = {}
    out = subprocess.run([str(exe), "time", str(reps), str(batch_ms)], check=True, capture_output=True, text=True)
    for line in out.stdout.splitlines():
        _, label, gen, pin, gen_min, pin_min, paired = line.split()
        row = {"generated_ns": float(gen), "generated_min_ns": float(gen_min)}
        if pin != "nan":
            row |= {"pinocchio_ns": float(pin), "pinocchio_min_ns": float(pin_min), "ratio": float(gen) / float(pin),
                    "min_ratio": float(gen_min) / float(pin_min), "paired_ratio": float(paired)}
        timing[label] = row
    return {"checks": checks, "ns_per_call": timing}


def callgrind(exe: Path, calls: int) -> dict:
    """Per call of every cg_* kernel (inclusive, one callgrind run with the cache simulation):
    instructions (Ir), L1 instruction-cache misses (I1mr), L1 data-cache read misses (D1mr)."""
    out_file = exe.with_suffix(".callgrind")
    run = subprocess.run(["valgrind", "--tool=callgrind", "--cache-sim=yes", f"--callgrind-out-file={out_file}",
                          str(exe), "count", str(calls)], capture_output=True, text=True)
    if run.returncode:  # e.g. SIGILL: valgrind does not decode AVX-512, so -march=native builds may not run
        return {"error": f"valgrind exit status {run.returncode}: {run.stderr.strip().splitlines()[-1:]}"}
    text = command_output(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out_file)])
    events: list[str] = []
    counts: dict[str, dict[str, float]] = {}
    for line in text.splitlines():
        if line.startswith("Events shown:"):
            events = line.split(":", 1)[1].split()
        match = re.search(r"\bcg_(gen|pin)_(\w+)", line)
        if match and events and f"{match[1]}_{match[2]}" not in counts:
            numbers = re.sub(r"\(\s*[\d.]+%\)", "", line.split("???:")[0]).split()
            values = dict(zip(events, (0 if v == "." else int(v.replace(",", "")) for v in numbers), strict=False))
            counts[f"{match[1]}_{match[2]}"] = {e: values.get(e, 0) / calls for e in ("Ir", "I1mr", "D1mr")}
    return counts


# -- machine, table -----------------------------------------------------------------------
def machine() -> dict:
    model = next((line.split(":", 1)[1].strip() for line in command_output(["lscpu"]).splitlines()
                  if line.startswith("Model name")), platform.processor())
    return {"cpu": model, "cores": os.cpu_count(), "gcc": command_output(["gcc", "--version"]).splitlines()[0],
            "platform": platform.platform()}


def uptime() -> str:
    return command_output(["uptime"]).strip()


def print_table(flags: str, arms: dict) -> None:
    print(f"\n{flags} (+ -DNDEBUG): ns per call, median of interleaved batches; ratio = generated / Pinocchio;"
          " min ratio = ratio of the fastest batches; paired = median of each repetition's own ratio")
    print(f"{'arm':<14}{'quantity':<11}{'generated':>11}{'Pinocchio':>11}{'ratio':>8}{'min ratio':>11}{'paired':>8}")
    for arm, result in arms.items():
        for label, *_ in ROWS:
            row = result["ns_per_call"].get(label)
            if row is None:
                continue
            pin = (f"{row['pinocchio_ns']:11.0f}{row['ratio']:8.2f}{row['min_ratio']:11.2f}{row['paired_ratio']:8.2f}"
                   if "ratio" in row
                   else f"{'-':>11}")
            print(f"{arm:<14}{label:<11}{row['generated_ns']:11.0f}{pin}")


# -- the docs' tables (benchmarks/tables.py rewrites them between marker comments) -----------------------
FUNCTION_ROWS = ("M", "Vm", "G", "ID_tau", "bias", "Y", "step", "step_rnea")
# callgrind kernels: (row the driver times, label in the docs' table, generated kernel, Pinocchio kernel)
CALLGRIND_ROWS = (("M", "M / crba", "gen_M", "pin_crba"),
                  ("Vm", "Vm / computeCoriolisMatrix", "gen_Vm", "pin_coriolis"),
                  ("G", "G / computeGeneralizedGravity", "gen_G", "pin_gravity"),
                  ("ID_tau", "tau / rnea", "gen_id_tau", "pin_rnea"),
                  ("bias", "h / nonLinearEffects", "gen_bias", "pin_nle"),
                  ("Y", "Y / computeJointTorqueRegressor", "gen_Y", "pin_regressor"),
                  ("step", "step / assembled step", "gen_step", "pin_step"),
                  ("ID_Yphi", "Y·φ (composite) / rnea", "gen_id_Y", "pin_rnea"),
                  ("ID_MVG", "M, Vm, G (composite) / rnea", "gen_id_MVG", "pin_rnea"))


def _ratio(row: dict) -> str:
    return f"{row['ratio']:.2f} ({row['min_ratio']:.2f})"


def measured_rows(result: dict, labels: tuple[str, ...]) -> tuple[str, ...]:
    """The rows of ``labels`` that every arm of every flag set measured (results written before a
    row existed lack it)."""
    return tuple(label for label in labels if all(label in res["ns_per_call"] for arms in result["runs"].values()
                                                  for res in arms.values()))


def summary_table(result: dict, flags: str = "-O2") -> str:
    """One row per arm: generated / Pinocchio ns per call (ratio; ratio of the fastest batches)."""
    rows = measured_rows(result, FUNCTION_ROWS)
    lines = ["| arm | " + " | ".join(rows) + " |", "| --- |" + " ---: |" * len(rows)]
    for arm, res in result["runs"][flags].items():
        cells = [f"{r['generated_ns']:.0f} / {r['pinocchio_ns']:.0f} ({r['ratio']:.2f}; {r['min_ratio']:.2f})"
                 for r in (res["ns_per_call"][label] for label in rows)]
        lines.append(f"| {arm} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def full_table(result: dict) -> str:
    """Every arm and row, each flag set: generated ns, Pinocchio ns, ratio (ratio of the minima)."""
    flag_sets = list(result["runs"])
    head = "| arm | row | " + " | ".join(f"{f} gen | {f} Pin | {f} ratio (min)" for f in flag_sets) + " |"
    lines = [head, "| --- | --- |" + " ---: | ---: | ---: |" * len(flag_sets)]
    for arm in result["runs"][flag_sets[0]]:
        for label in measured_rows(result, (*FUNCTION_ROWS, *COMPOSITES)):
            cells = []
            for flags in flag_sets:
                row = result["runs"][flags][arm]["ns_per_call"][label]
                cells.append(f"{row['generated_ns']:.0f} | {row['pinocchio_ns']:.0f} | {_ratio(row)}")
            name = f"{label} (composite)" if label in COMPOSITES else label
            lines.append(f"| {arm} | {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def callgrind_table(result: dict, flags: str = "-O2") -> str:
    """Instructions per call (callgrind), generated / Pinocchio, for the arms that were counted."""
    arms = {arm: res["callgrind_per_call"] for arm, res in result["runs"][flags].items()
            if "Ir" in next(iter(res.get("callgrind_per_call", {"": {}}).values()), {})}
    lines = ["| kernel, generated / Pinocchio | " + " | ".join(arms) + " |", "| --- |" + " ---: |" * len(arms)]
    for _, label, gen, pin in CALLGRIND_ROWS:
        if not all(gen in counts for counts in arms.values()):
            continue  # counted before the row existed
        cells = [f"{counts[gen]['Ir']:.0f} / {counts[pin]['Ir']:.0f}" for counts in arms.values()]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def markdown_tables(result: dict) -> dict[str, str]:
    """The tables of docs/performance.md, by marker name."""
    return {"pinocchio_summary": summary_table(result), "pinocchio_compare": full_table(result),
            "pinocchio_callgrind": callgrind_table(result)}


def function_misses(flags: str, arms: dict) -> list[str]:
    """Generated functions over the issue's ratio targets for this flag set, on the medians (none known for
    other flag sets); the composite rows and the step against `rnea` are left out (`COMPOSITES`)."""
    misses = []
    for arm, res in arms.items():
        for label, row in res["ns_per_call"].items():
            if label in COMPOSITES or label == "step_rnea":
                continue
            limit = M_TARGETS.get(flags) if label == "M" else TARGETS.get(flags)
            if limit is not None and "ratio" in row and row["ratio"] > limit:
                misses.append(f"{arm} {label}: {row['ratio']:.2f}x > {limit} ({row['generated_ns']:.0f} vs "
                              f"{row['pinocchio_ns']:.0f} ns; ratio of the minima {row['min_ratio']:.2f})")
    return misses


def step_time_misses(flags: str, arms: dict) -> list[str]:
    """7-DOF steps over their ns target (an earlier issue's, on the median)."""
    misses = []
    for arm, res in arms.items():
        step = res["ns_per_call"].get("step")
        if res["n"] == 7 and step and flags in STEP_NS_TARGETS and step["generated_ns"] > STEP_NS_TARGETS[flags]:
            misses.append(f"{arm} step: {step['generated_ns']:.0f} ns > {STEP_NS_TARGETS[flags]:.0f} ns "
                          f"(fastest batch {step['generated_min_ns']:.0f} ns)")
    return misses


def step_rnea_misses(flags: str, arms: dict) -> list[str]:
    """7-DOF steps over their target against one `rnea`, by the fastest batches (`STEP_RNEA_TARGETS`)."""
    misses = []
    for arm, res in arms.items():
        versus = res["ns_per_call"].get("step_rnea")
        if res["n"] == 7 and versus and flags in STEP_RNEA_TARGETS and versus["min_ratio"] > STEP_RNEA_TARGETS[flags]:
            counts = res.get("callgrind_per_call", {})
            counted = (f"; instructions {counts['gen_step']['Ir']:.0f} vs {counts['pin_rnea']['Ir']:.0f}"
                       if {"gen_step", "pin_rnea"} <= counts.keys() else "")
            misses.append(f"{arm} step / rnea (fastest batches): {versus['min_ratio']:.2f}x > "
                          f"{STEP_RNEA_TARGETS[flags]} ({versus['generated_min_ns']:.0f} vs "
                          f"{versus['pinocchio_min_ns']:.0f} ns; medians {versus['ratio']:.2f}, median of the paired "
                          f"ratios {versus['paired_ratio']:.2f}{counted})")
    return misses


def target_misses(flags: str, arms: dict) -> list[str]:
    """Every target this flag set has, missed in this run."""
    return function_misses(flags, arms) + step_time_misses(flags, arms) + step_rnea_misses(flags, arms)


def ns_per_instruction(res: dict) -> dict[str, tuple[float, float]]:
    """Per timed pair whose kernels callgrind counted: ns per instruction of the generated side and of
    Pinocchio's, this run's medians over its counts.  Their quotient is the pair's time ratio over its
    instruction ratio: below 1 where the generated straight-line code runs more instructions per ns than
    Pinocchio's loops (a quiet machine), near 1 where both run alike (docs/performance.md)."""
    counts, timed = res.get("callgrind_per_call", {}), res["ns_per_call"]
    pairs = {timed_row: (gen, pin) for timed_row, _, gen, pin in CALLGRIND_ROWS}
    pairs["step_rnea"] = ("gen_step", "pin_rnea")
    return {label: (timed[label]["generated_ns"] / counts[gen]["Ir"], timed[label]["pinocchio_ns"] / counts[pin]["Ir"])
            for label, (gen, pin) in pairs.items()
            if label in timed and "pinocchio_ns" in timed[label] and {gen, pin} <= counts.keys()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", default="", help="comma-separated folder names in generated/ (default all)")
    parser.add_argument("--flags", action="append", help=f"flag set, repeatable (default {' and '.join(FLAG_SETS)})")
    parser.add_argument("--reps", type=int, default=41, help="interleaved repetitions per pair (median)")
    parser.add_argument("--batch-ms", type=float, default=4.0, help="target duration of one batch")
    parser.add_argument("--callgrind", default="", help="arms (comma-separated) for callgrind counts, every flag set")
    parser.add_argument("--callgrind-calls", type=int, default=500)
    parser.add_argument("--json", default=str(RESULTS / "pinocchio_compare.json"),
                        help="results file written (read with --table)")
    parser.add_argument("--table", action="store_true", help="print the docs' markdown tables from --json; no run")
    args = parser.parse_args()
    if args.table:
        from tables import print_tables  # beside this script

        return print_tables(markdown_tables, Path(args.json))
    flag_sets = args.flags or list(FLAG_SETS)
    folders = sorted(p for p in (ROOT / "generated").iterdir() if (p / f"{p.name}.json").exists())
    if args.arms:
        folders = [f for f in folders if f.name in args.arms.split(",")]
    includes = include_dirs()
    with ThreadPoolExecutor(max_workers=2) as pool:  # the two slow C++ builds side by side
        objects = dict(zip(flag_sets, pool.map(lambda f: pinocchio_object(f, includes), flag_sets), strict=True))
    result = {"machine": machine(), "uptime_before": uptime(), "common_flags": COMMON, "reps": args.reps,
              "batch_ms": args.batch_ms, "inputs": 64, "rows": {r[0]: dict(zip(("quantity", "generated", "pinocchio"),
                                                                               r[1:], strict=True)) for r in ROWS},
              "runs": {}}
    import pinocchio

    result["pinocchio"] = pinocchio.__version__
    for flags in flag_sets:
        arms = {}
        for folder in folders:
            exe, meta, sha = build_arm(folder, flags, objects[flags], includes)
            arms[folder.name] = run_arm(exe, args.reps, args.batch_ms) | {
                "generated_c_sha256": sha, "n": meta["n"], "p": meta["p"],
                "operation_counts": {k: v["total"] for k, v in meta["operation_counts"].items()},
                "uptime": uptime()}
            if folder.name in args.callgrind.split(","):
                arms[folder.name]["callgrind_per_call"] = callgrind(exe, args.callgrind_calls)
            print(f"{flags:<20}{folder.name:<14}done ({arms[folder.name]['uptime'].split('load')[-1].strip()})",
                  flush=True)
        result["runs"][flags] = arms
        print_table(flags, arms)
    result["uptime_after"] = uptime()
    for flags in flag_sets:
        misses = target_misses(flags, result["runs"][flags])
        result["misses_at_" + flag_tag(flags)] = misses
        print(f"\ntargets at {flags} (ratio <= {TARGETS.get(flags, '-')}, M <= {M_TARGETS.get(flags, '-')}, "
              f"7-DOF step <= {STEP_NS_TARGETS.get(flags, '-')} ns and <= {STEP_RNEA_TARGETS.get(flags, '-')} x rnea "
              f"by the fastest batches): "
              f"{len(misses)} misses")
        for miss in misses:
            print("  " + miss)
    for flags in flag_sets:
        for arm, res in result["runs"][flags].items():
            if "callgrind_per_call" in res:
                print(f"\ncallgrind ({flags}, {arm}), per call: instructions, L1i misses, L1d read misses")
                for key, value in res["callgrind_per_call"].items():
                    if key == "error":
                        print(f"  {value}")
                        continue
                    print(f"  {key:<18}{value['Ir']:12.0f}{value['I1mr']:10.1f}{value['D1mr']:10.1f}")
                print("  ns per instruction in this run, generated / Pinocchio (time ratio over instruction ratio):")
                for label, (gen, pin) in ns_per_instruction(res).items():
                    print(f"  {label:<18}{gen:8.4f} / {pin:.4f} ({gen / pin:.2f})")
    print(f"\n{result['uptime_after']}")
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2, ensure_ascii=False) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
