"""symgen's generated C against the CasADi-based code-generator peers: M, Coriolis matrix, G, τ, h.

    python benchmarks/peers.py [--arms panda,puma560] [--flags "-O2" --flags "-O3 -march=native"]
                               [--reps 21] [--batch-ms 4] [--json benchmarks/results/peers.json]
    python benchmarks/peers.py --table [--json PATH]   # the docs' table from the results, no run

Entrants, per arm (a robot file of robots/; its Pinocchio model from symgen.plant, the same numbers
written as a URDF for the peers that read one):

* ``symgen``: the committed generated/<arm>/<arm>.c, φ (base parameters) an input.
* ``symgen, φ baked``: the same C with every ``phi[k]`` of M, Vm, G and τ replaced by its number
  (the compiler folds them), as the peers bake the model's numbers in.
* ``Pinocchio CasADi``: crba, computeCoriolisMatrix, computeGeneralizedGravity, rnea and
  nonLinearEffects on casadi::SX, written with ``Function.generate``.  The pip wheel has no
  ``pinocchio.casadi`` module, so ``benchmarks/cpp/pin_casadi_gen.cpp`` is built against the
  wheel's C++ headers and the casadi wheel's libcasadi (minutes and a few GB the first time; cached
  under benchmarks/build/).  ``Pinocchio CasADi, φ input``: the same with the standard parameters
  (10 per body) as an SX input, for the fairness the other way round.
* ``ADAM`` (``adam-robotics``, its CasADi backend, fixed base: the joint block of its floating-base
  quantities with the base at rest at the identity): mass_matrix, gravity_term, bias_force;
  τ = M q̈ + h composed in SX (ADAM has no inverse dynamics with q̈); no Coriolis matrix.
* ``urdf2casadi``: get_inertia_matrix_crba, get_gravity_rnea, get_inverse_dynamics_rnea, and h as
  that τ at q̈ = 0; no Coriolis matrix.

Every program is compiled with the same flags (``-std=c99`` for C, plus each flag set); the driver
(``benchmarks/cpp/peers_bench.c.template``) checks every entrant against symgen's kernels (C against
Vm through C q̇ = Vm q̇; the peers' τ and h against symgen's without the viscous friction the peers do
not model), then times, per function, all entrants interleaved: per repetition one batch of each over
64 pre-drawn random inputs; the figure is the median over repetitions of ns per call.  Instructions
per call from callgrind (inclusive, `count` mode), operations from the CasADi instruction lists
(symgen.codegen.program's count: +, −, ×, /, sin, cos, ...; loads, stores, constants excluded).

symgen's h: the ``<name>_bias`` kernel where generated/<arm>/<arm>.h has it; until then the row says
so (no stand-in is timed under its name).  A measurement, never a test.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CPP = ROOT / "benchmarks" / "cpp"
BUILD = ROOT / "benchmarks" / "build" / "peers"
RESULTS = ROOT / "benchmarks" / "results"
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT))

FLAG_SETS = ("-O2", "-O3 -march=native")
ROWS = ("M", "C", "G", "tau", "h")
ROW_LABELS = {"M": "M", "C": "Coriolis matrix", "G": "G", "tau": "τ", "h": "h = C q̇ + G (symgen: + F_d q̇)"}
ENTRANTS = ("symgen", "symgen_baked", "pin", "pin_phi", "adam", "u2c")
ENTRANT_LABELS = {"symgen": "symgen", "symgen_baked": "symgen, φ baked", "pin": "Pinocchio CasADi",
                  "pin_phi": "Pinocchio CasADi, φ input", "adam": "ADAM", "u2c": "urdf2casadi"}
PINOCCHIO_DEFINES = ["-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
                     "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
# the arguments of each row's functions, in the order the peers take them
ROW_INPUTS = {"M": ("q",), "C": ("q", "qd"), "G": ("q",), "tau": ("q", "qd", "qdd"), "h": ("q", "qd")}
CHECK_TOLERANCE = 1e-8


def run(command: list[str], **kwargs) -> subprocess.CompletedProcess:  # noqa: ANN003
    result = subprocess.run(command, capture_output=True, text=True, **kwargs)
    if result.returncode:
        raise SystemExit(f"{' '.join(map(str, command))} failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result


# -- the model, for each peer -------------------------------------------------------------------
def pinocchio_model(arm: str):  # noqa: ANN201 - pinocchio.Model
    import symgen
    from symgen.plant import armature_vector, pinocchio_model

    robot = symgen.load_robot(ROOT / "robots" / f"{arm}.yaml")
    if armature_vector(robot).any():
        raise SystemExit(f"{arm}: drive data (armature) is not modelled by the peers")
    model = pinocchio_model(robot)
    kinds = [model.joints[i].shortname() for i in range(1, model.njoints)]
    if any(kind not in ("JointModelRZ", "JointModelPZ") for kind in kinds):
        raise SystemExit(f"{arm}: joints {kinds}: only joints about their frame's z axis are written out here")
    return model


def model_text(model) -> str:  # noqa: ANN001
    """The input of pin_casadi_gen: the joint placements and the link inertias in the joint frames."""
    gravity = model.gravity.linear
    lines = [f"{model.nv} " + " ".join(repr(float(g)) for g in gravity)]
    for i in range(1, model.njoints):
        placement, inertia = model.jointPlacements[i], model.inertias[i]
        about_com = inertia.inertia
        prismatic = int(model.joints[i].shortname() == "JointModelPZ")  # read as an int: written as one
        numbers = [*placement.rotation.ravel(),
                   *placement.translation, inertia.mass, *inertia.lever, about_com[0, 0], about_com[1, 1],
                   about_com[2, 2], about_com[0, 1], about_com[0, 2], about_com[1, 2], *np.eye(3).ravel(), 0, 0, 0]
        lines.append(f"{prismatic} " + " ".join(repr(float(v)) for v in numbers))
    return "\n".join(lines) + "\n"


def urdf_text(model, arm: str) -> str:  # noqa: ANN001
    """The same model as a URDF: link i is joint i's frame, its inertia about the COM in that frame."""
    import pinocchio as pin

    def numbers(values) -> str:  # noqa: ANN001
        return " ".join(repr(float(v)) for v in values)

    parts = [f'<?xml version="1.0"?>\n<robot name="{arm}">', '  <link name="link0"/>']
    for i in range(1, model.njoints):
        placement, inertia = model.jointPlacements[i], model.inertias[i]
        kind = "prismatic" if model.joints[i].shortname() == "JointModelPZ" else "revolute"
        inertia_about_com = " ".join(f'{key}="{float(inertia.inertia[r, c])!r}"' for key, (r, c) in (
            ("ixx", (0, 0)), ("ixy", (0, 1)), ("ixz", (0, 2)), ("iyy", (1, 1)), ("iyz", (1, 2)), ("izz", (2, 2))))
        rpy = numbers(pin.rpy.matrixToRpy(placement.rotation))
        parts += [
            f'  <link name="link{i}">\n    <inertial>\n      <origin xyz="{numbers(inertia.lever)}" rpy="0 0 0"/>\n'
            f'      <mass value="{float(inertia.mass)!r}"/>\n'
            f'      <inertia {inertia_about_com}/>\n    </inertial>\n  </link>',
            f'  <joint name="joint{i}" type="{kind}">\n    <parent link="link{i - 1}"/>\n    <child link="link{i}"/>\n'
            f'    <origin xyz="{numbers(placement.translation)}" rpy="{rpy}"/>\n'
            f'    <axis xyz="0 0 1"/>\n    <limit effort="1000" velocity="10" lower="-10" upper="10"/>\n  </joint>',
        ]
    return "\n".join(parts) + "\n</robot>\n"


def standard_parameters(model) -> list[float]:  # noqa: ANN001
    return [float(v) for i in range(1, model.njoints) for v in model.inertias[i].toDynamicParameters()]


# -- the peers' code ---------------------------------------------------------------------------------
def casadi_paths() -> tuple[Path, Path, Path]:
    import casadi
    import pinocchio

    package = Path(casadi.__file__).parent
    prefix = next(p for p in Path(pinocchio.__file__).resolve().parents if p.name == "cmeel.prefix")
    return package, package / "include", prefix / "include"


def pinocchio_generator() -> Path:
    """pin_casadi_gen, built once (cached by the hash of its source and the versions)."""
    import casadi
    import pinocchio

    package, include, pin_include = casadi_paths()
    key = hashlib.sha256((CPP / "pin_casadi_gen.cpp").read_bytes())
    key.update(f"{casadi.__version__} {pinocchio.__version__}".encode())
    exe = BUILD / f"pin_casadi_gen-{key.hexdigest()[:12]}"
    if exe.exists():
        return exe
    BUILD.mkdir(parents=True, exist_ok=True)
    print("building Pinocchio on casadi::SX (minutes, a few GB of memory) ...", flush=True)
    started = time.perf_counter()
    # -O0: the generator runs once per arm, its speed does not matter, its build time does
    run(["g++", "-std=c++17", "-O0", *PINOCCHIO_DEFINES, f"-I{include / 'eigen3'}", "-isystem", str(pin_include),
         f"-I{include}", str(CPP / "pin_casadi_gen.cpp"), "-o", str(exe), f"-L{package}", "-lcasadi",
         f"-Wl,-rpath,{package}"])
    print(f"  {exe.name}: {time.perf_counter() - started:.0f} s", flush=True)
    return exe


def write_function(function, folder: Path) -> None:  # noqa: ANN001 - casadi.Function
    """<name>.c (CasADi's C) and <name>.casadi (for the operation count) in folder."""
    name = function.name()
    function.generate(f"{name}.c", {"with_header": True})
    for suffix in (".c", ".h"):
        os.replace(f"{name}{suffix}", folder / f"{name}{suffix}")
    function.save(str(folder / f"{name}.casadi"))


def adam_functions(urdf: Path, model) -> dict:  # noqa: ANN001
    import casadi as ca
    from adam.casadi import KinDynComputations

    n = model.nv
    gravity = np.concatenate([model.gravity.linear, np.zeros(3)])
    kd = KinDynComputations(str(urdf), [f"joint{i}" for i in range(1, n + 1)], gravity=gravity)
    q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    base, rest = np.eye(4), np.zeros(6)  # fixed base: at the identity, at rest
    M = kd.mass_matrix(base, q)[6:, 6:]
    h = kd.bias_force(base, q, rest, qd)[6:]
    return {
        "M": ca.Function("adam_M", [q], [M]), "G": ca.Function("adam_G", [q], [kd.gravity_term(base, q)[6:]]),
        "tau": ca.Function("adam_tau", [q, qd, qdd], [ca.mtimes(M, qdd) + h]), "h": ca.Function("adam_h", [q, qd], [h]),
    }


def urdf2casadi_functions(urdf: Path, model) -> dict:  # noqa: ANN001
    import casadi as ca
    from urdf2casadi import urdfparser

    n, gravity = model.nv, [float(g) for g in model.gravity.linear]
    parser = urdfparser.URDFparser()
    parser.from_file(str(urdf))
    root, tip = "link0", f"link{n}"
    q, qd, qdd = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("qdd", n)
    tau = parser.get_inverse_dynamics_rnea(root, tip, gravity=gravity)
    return {
        "M": ca.Function("u2c_M", [q], [parser.get_inertia_matrix_crba(root, tip)(q)]),
        "G": ca.Function("u2c_G", [q], [parser.get_gravity_rnea(root, tip, gravity)(q)]),
        "tau": ca.Function("u2c_tau", [q, qd, qdd], [tau(q, qd, qdd)]),
        "h": ca.Function("u2c_h", [q, qd], [tau(q, qd, ca.SX.zeros(n))]),
    }


def operation_count(path: Path) -> int:
    """Arithmetic instructions of a saved CasADi function, counted as symgen.codegen.program counts
    (loads, stores, constants and copies excluded), any op code included (Pinocchio's φ-input code has fmax)."""
    import casadi as ca

    function = ca.Function.load(str(path))
    if not function.is_a("SXFunction"):
        function = function.expand()
    skipped = {ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_ASSIGN}
    return sum(function.instruction_id(k) not in skipped for k in range(function.n_instructions()))


# -- symgen's code, φ baked -----------------------------------------------------------------------------
SYMGEN_FUNCTIONS = {"M": "M", "C": "Vm", "G": "G", "tau": "tau", "h": "bias"}


def baked_source(source: str, arm: str, phi: list[float], functions: list[str]) -> str:
    """The generated C with phi[k] replaced by its number inside the given functions."""
    for name in functions:
        start = source.index("{", source.index(f"\nvoid {arm}_{name}("))  # the body, not the signature
        end = source.index("\n}\n", start) + 3
        body = re.sub(r"(?<![\w.>])phi\[(\d+)\]", lambda m: f"({phi[int(m[1])]!r})", source[start:end])
        source = source[:start] + body + source[end:]
    return source


def rename_defined(obj: Path, prefix: str, work: Path) -> None:
    """Every global symbol that ``obj`` defines gets ``prefix`` (the baked copy beside the original)."""
    names = run(["nm", "--defined-only", "-g", str(obj)]).stdout.split("\n")
    pairs = [f"{line.split()[-1]} {prefix}{line.split()[-1]}" for line in names if line.strip()]
    mapping = work / "rename.txt"
    mapping.write_text("\n".join(pairs) + "\n")
    run(["objcopy", f"--redefine-syms={mapping}", str(obj)])


# -- the driver ---------------------------------------------------------------------------------------
def c_array(values) -> str:  # noqa: ANN001
    return ", ".join(repr(float(v)) for v in values)


def peer_code(peers: dict[str, dict[str, str]]) -> tuple[str, str, str, list[tuple[str, str, str]]]:
    """Declarations, entrant functions, initialisation, (row, entrant, C function) for the CasADi peers."""
    declarations, entrants, init, entries = [], [], [], []
    for entrant, functions in peers.items():
        for row, name in functions.items():
            declarations.append(f"int {name}(const double **arg, double **res, casadi_int *iw, double *w, int mem);\n"
                                f"int {name}_work(casadi_int *, casadi_int *, casadi_int *, casadi_int *);\n"
                                f"static peer p_{name} = {{{name}, {name}_work, NULL, NULL}};")
            args = [f"{a}[k]" for a in ROW_INPUTS[row]] + (["phi_std"] if entrant == "pin_phi" else [])
            args += ["NULL"] * (4 - len(args))
            target = "out" if row in ("M", "C") else "vec"
            first = "out[N - 1]" if row == "M" else "out[N * N - N]" if row == "C" else "vec[N - 1]"
            entrants.append(f"static double e_{name}(int k) {{ peer_call(&p_{name}, {', '.join(args)}, {target}); "
                            f"return {first}; }}")
            init.append(f"    peer_init(&p_{name});")
            entries.append((row, entrant, f"e_{name}"))
    return "\n".join(declarations), "\n".join(entrants), "\n".join(init), entries


def driver_source(arm: str, meta: dict, phi_std: list[float], peers: dict, has_bias: bool) -> str:
    names = [p["name"] for p in meta["parameters"]]
    declarations, peer_entrants, init, peer_entries = peer_code(peers)
    entries = []
    for row in ROWS:
        if row != "h" or has_bias:
            entries += [(row, "symgen", f"symgen_{row}"), (row, "symgen_baked", f"baked_{row}")]
        entries += [e for e in peer_entries if e[0] == row]
    bias_declarations = bias_entrants = ""
    if has_bias:
        bias_declarations = (f"void baked_{arm}_bias(const double q[N], const double qd[N], const double phi[P], "
                             "double h[N]);")
        bias_entrants = (f"static double symgen_h(int k) {{ {arm}_bias(q[k], qd[k], phi, vec); return vec[N - 1]; }}\n"
                         f"static double baked_h(int k) {{ baked_{arm}_bias(q[k], qd[k], phi, vec); "
                         "return vec[N - 1]; }")
    cg = [f"NOINLINE static void cg_{row}_{entrant}(long calls) {{ long c; double acc = 0.0; "
          f"for (c = 0; c < calls; ++c) {{ acc += {fn}((int)(c % K)); }} sink = acc; }}"
          for row, entrant, fn in entries]
    replacements = {
        "@NAME@": arm, "@UPPER@": arm.upper(), "@PHI@": c_array(p["nominal"] for p in meta["parameters"]),
        "@PHI_STD@": c_array(phi_std),
        "@FV_INDEX@": ", ".join(str(names.index(f"FV{i + 1}") if f"FV{i + 1}" in names else -1)
                                for i in range(meta["n"])),
        "@BIAS_DECLARATIONS@": bias_declarations, "@BIAS_ENTRANTS@": bias_entrants,
        "@PEER_DECLARATIONS@": declarations, "@PEER_ENTRANTS@": peer_entrants + "\n" + "\n".join(cg),
        "@PEER_INIT@": init,
        "@ENTRIES@": "\n".join(f'    {{"{row}", "{entrant}", {fn}}},' for row, entrant, fn in entries),
        "@COUNT_CALLS@": "\n".join(f"    cg_{row}_{entrant}(calls);" for row, entrant, _ in entries),
    }
    text = (CPP / "peers_bench.c.template").read_text()
    for key, value in replacements.items():
        text = text.replace(key, value)
    return text


# -- per arm ------------------------------------------------------------------------------------------
def generate_peers(arm: str, work: Path) -> tuple[dict, dict, list[float]]:
    """Every peer's C in work/; (entrant -> row -> C function name), (function name -> operations), φ_std."""
    model = pinocchio_model(arm)
    urdf = work / f"{arm}.urdf"
    urdf.write_text(urdf_text(model, arm))
    (work / f"{arm}.model").write_text(model_text(model))
    started = time.perf_counter()
    run([str(pinocchio_generator()), str(work / f"{arm}.model"), str(work)], cwd=work)
    print(f"  {arm}: Pinocchio CasADi code {time.perf_counter() - started:.1f} s", flush=True)
    peers = {"pin": {row: f"pin_{row}" for row in ROWS}, "pin_phi": {row: f"pin_{row}_phi" for row in ROWS}}
    cwd = os.getcwd()
    os.chdir(work)  # CasADi writes generated C into the working folder
    try:
        for entrant, make in (("adam", adam_functions), ("u2c", urdf2casadi_functions)):
            started = time.perf_counter()
            try:
                functions = make(urdf, model)
            except ImportError as error:
                print(f"  {arm}: {ENTRANT_LABELS[entrant]} skipped: {error}", flush=True)
                continue
            for function in functions.values():
                write_function(function, work)
            peers[entrant] = {row: f.name() for row, f in functions.items()}
            print(f"  {arm}: {ENTRANT_LABELS[entrant]} code {time.perf_counter() - started:.1f} s", flush=True)
    finally:
        os.chdir(cwd)
    operations = {name: operation_count(work / f"{name}.casadi") for fns in peers.values() for name in fns.values()}
    return peers, operations, standard_parameters(model)


def build(arm: str, flags: str, work: Path, peers: dict, meta: dict, phi_std: list[float]) -> Path:
    has_bias = f"{arm}_bias(" in (ROOT / "generated" / arm / f"{arm}.h").read_text()
    out = work / flag_tag(flags)
    out.mkdir(exist_ok=True)
    cflags = ["gcc", "-std=c99", *flags.split(), "-DNDEBUG", f"-I{ROOT / 'generated' / arm}"]
    source = (ROOT / "generated" / arm / f"{arm}.c").read_text()
    baked = [SYMGEN_FUNCTIONS[row] for row in ROWS if row != "h" or has_bias]
    (out / "baked.c").write_text(baked_source(source, arm, [p["nominal"] for p in meta["parameters"]], baked))
    run([*cflags, "-c", str(ROOT / "generated" / arm / f"{arm}.c"), "-o", str(out / f"{arm}.o")])
    run([*cflags, "-c", str(out / "baked.c"), "-o", str(out / "baked.o")])
    rename_defined(out / "baked.o", "baked_", out)
    objects = [out / f"{arm}.o", out / "baked.o"]
    for functions in peers.values():
        for name in functions.values():
            run([*cflags, "-c", str(work / f"{name}.c"), "-o", str(out / f"{name}.o")])
            objects.append(out / f"{name}.o")
    (out / "driver.c").write_text(driver_source(arm, meta, phi_std, peers, has_bias))
    run([*cflags, "-c", str(out / "driver.c"), "-o", str(out / "driver.o")])
    exe = out / f"peers_{arm}"
    run(["gcc", *flags.split(), "-o", str(exe), str(out / "driver.o"), *map(str, objects), "-lm"])
    return exe


def flag_tag(flags: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", flags).strip("_")


def callgrind(exe: Path, calls: int) -> dict[str, float]:
    """Instructions per call of every cg_<row>_<entrant> (inclusive)."""
    out_file = exe.with_suffix(".callgrind")
    result = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out_file}", str(exe), "count",
                             str(calls)], capture_output=True, text=True)
    if result.returncode:  # valgrind may not decode every -march=native instruction
        reason = next((line for line in result.stderr.splitlines() if "unhandled instruction" in line
                       or "Illegal" in line), result.stderr.strip().splitlines()[-1:] or "")
        return {"error": f"valgrind exit status {result.returncode}: {reason}"}
    text = run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(out_file)]).stdout
    counts = {}
    for line in text.splitlines():
        match = re.search(r"\bcg_(\w+?)_(symgen_baked|symgen|pin_phi|pin|adam|u2c)\b", line)
        if match and f"{match[1]} {match[2]}" not in counts:
            counts[f"{match[1]} {match[2]}"] = int(line.split()[0].replace(",", "")) / calls
    return counts


def measure(arm: str, flag_sets: list[str], reps: int, batch_ms: float) -> dict:
    work = BUILD / arm
    work.mkdir(parents=True, exist_ok=True)
    meta = json.loads((ROOT / "generated" / arm / f"{arm}.json").read_text())
    peers, operations, phi_std = generate_peers(arm, work)
    symgen_ops = {row: meta["operation_counts"][fn]["total"] for row, fn in SYMGEN_FUNCTIONS.items()
                  if fn in meta["operation_counts"]}
    result = {"n": meta["n"], "p": meta["p"], "generated_c_sha256": hashlib.sha256(
        (ROOT / "generated" / arm / f"{arm}.c").read_bytes()).hexdigest(), "operations": {}, "runs": {}}
    for row in ROWS:
        cells = {"symgen": symgen_ops.get(row)}
        for entrant, functions in peers.items():
            if row in functions:
                cells[entrant] = operations[functions[row]]
        result["operations"][row] = cells
    for flags in flag_sets:
        exe = build(arm, flags, work, peers, meta, phi_std)
        checks = {}
        for line in run([str(exe), "check"]).stdout.splitlines():
            _, row, entrant, error = line.split()
            checks[f"{row} {entrant}"] = float(error)
        wrong = {key: e for key, e in checks.items() if not e <= CHECK_TOLERANCE}
        if wrong:
            raise SystemExit(f"{arm} {flags}: entrants disagree with symgen's kernels: {wrong}")
        timing = {}
        for line in run([str(exe), "time", str(reps), str(batch_ms)]).stdout.splitlines():
            _, row, entrant, median, fastest = line.split()
            timing[f"{row} {entrant}"] = {"ns": float(median), "min_ns": float(fastest)}
        counts = callgrind(exe, 2000)
        result["runs"][flags] = {"checks": checks, "ns_per_call": timing, "instructions_per_call": counts}
        print_run(arm, flags, result, timing, counts)
    return result


def print_run(arm: str, flags: str, result: dict, timing: dict, counts: dict) -> None:
    print(f"\n{arm} {flags}: ns per call (median), instructions per call, operations")
    for key, row in timing.items():
        name, entrant = key.split()
        ops = result["operations"][name].get(entrant.replace("symgen_baked", "-"))
        print(f"  {ROW_LABELS[name]:<16}{ENTRANT_LABELS[entrant]:<28}{row['ns']:10.0f}"
              f"{counts.get(key, float('nan')):12.0f}{ops if ops is not None else '-':>8}", flush=True)


# -- the docs' table (benchmarks/tables.py rewrites it between marker comments) -----------------------------
def _cell(run_: dict, row: str, entrant: str) -> str:
    timing = run_["ns_per_call"].get(f"{row} {entrant}")
    if timing is None:
        return "-"
    instructions = run_["instructions_per_call"].get(f"{row} {entrant}")
    return f"{timing['min_ns']:,.0f}" + (f" / {instructions:,.0f}" if instructions is not None else "")


def peers_table(result: dict) -> str:
    """Per arm and function: ns per call (fastest batch) / instructions per call for each flag set, and
    operations."""
    flag_sets = result["flag_sets"]
    head = ("| arm | function | entrant | " + " | ".join(f"{f}: ns (fastest batch) / instructions" for f in flag_sets)
            + " | operations |")
    lines = [head, "| --- | --- | --- |" + " ---: |" * (len(flag_sets) + 1)]
    for arm, res in result["arms"].items():
        for row in ROWS:
            for entrant in ENTRANTS:
                cells = [_cell(res["runs"][f], row, entrant) for f in flag_sets]
                if row == "h" and entrant.startswith("symgen") and all(c == "-" for c in cells):
                    cells = ["TODO: `<name>_bias` not in generated/ yet"] * len(flag_sets)
                elif all(c == "-" for c in cells):
                    continue
                ops = res["operations"][row].get(entrant) if entrant != "symgen_baked" else None
                lines.append(f"| {arm} | {ROW_LABELS[row]} | {ENTRANT_LABELS[entrant]} | " + " | ".join(cells)
                             + f" | {f'{ops:,}' if ops is not None else '-'} |")
    return "\n".join(lines)


def _ratios(timing: dict, row: str) -> str:
    """symgen ÷ the best peer (φ baked); φ-baked symgen ÷ it; symgen ÷ Pinocchio CasADi with φ input."""
    peers = {e: timing[f"{row} {e}"] for e in ("pin", "adam", "u2c") if f"{row} {e}" in timing}
    mine = timing.get(f"{row} symgen")
    if mine is None or not peers:
        return "-"
    best = min(peers, key=peers.get)
    phi_input = f"{mine / timing[f'{row} pin_phi']:.2f}" if f"{row} pin_phi" in timing else "-"
    baked = timing[f"{row} symgen_baked"] / peers[best]
    return f"{mine / peers[best]:.2f} ({ENTRANT_LABELS[best]}); {baked:.2f}; {phi_input}"


def ratio_table(result: dict) -> str:
    """Per flag set, ns per call of the fastest batches and, where callgrind ran, instructions per call:
    symgen ÷ the best peer (these bake φ in); φ-baked symgen ÷ that peer; symgen ÷ Pinocchio CasADi with
    φ as input (both take the parameters at run time)."""
    columns = []
    for flags in result["flag_sets"]:
        columns.append((f"{flags}, ns", flags, "ns"))
        runs = [res["runs"][flags]["instructions_per_call"] for res in result["arms"].values()]
        if any("error" not in counts for counts in runs):
            columns.append((f"{flags}, instructions", flags, "instructions"))
    lines = ["| arm | function | " + " | ".join(label for label, _, _ in columns) + " |",
             "| --- | --- |" + " ---: |" * len(columns)]
    for arm, res in result["arms"].items():
        for row in ROWS:
            cells = []
            for _, flags, kind in columns:
                run_ = res["runs"][flags]
                if kind == "ns":
                    timing = {key: value["min_ns"] for key, value in run_["ns_per_call"].items()}
                else:
                    timing = {key: value for key, value in run_["instructions_per_call"].items() if key != "error"}
                cells.append(_ratios(timing, row))
            lines.append(f"| {arm} | {ROW_LABELS[row]} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def markdown_tables(result: dict) -> dict[str, str]:
    return {"peers": peers_table(result), "peers_ratio": ratio_table(result)}


def machine() -> dict:
    import platform

    cpu = next((line.split(":", 1)[1].strip() for line in run(["lscpu"]).stdout.splitlines()
                if line.startswith("Model name")), platform.processor())
    return {"cpu": cpu, "gcc": run(["gcc", "--version"]).stdout.splitlines()[0]}


def versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    found = {}
    for package in ("pin", "casadi", "adam-robotics", "urdf2casadi"):
        try:
            found[package] = version(package)
        except PackageNotFoundError:
            found[package] = "not installed"
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", default="panda,puma560")
    parser.add_argument("--flags", action="append", help=f"flag set (repeatable; default {' and '.join(FLAG_SETS)})")
    parser.add_argument("--reps", type=int, default=21)
    parser.add_argument("--batch-ms", type=float, default=4.0)
    parser.add_argument("--json", default=str(RESULTS / "peers.json"))
    parser.add_argument("--table", action="store_true", help="print the docs' tables from --json; no run")
    args = parser.parse_args()
    if args.table:
        from tables import print_tables  # beside this script

        return print_tables(markdown_tables, args.json)
    flag_sets = args.flags or list(FLAG_SETS)
    result = {"machine": machine(), "versions": versions(), "flag_sets": flag_sets, "reps": args.reps,
              "batch_ms": args.batch_ms, "uptime_before": run(["uptime"]).stdout.strip(), "arms": {}}
    for arm in args.arms.split(","):
        result["arms"][arm] = measure(arm, flag_sets, args.reps, args.batch_ms)
    result["uptime_after"] = run(["uptime"]).stdout.strip()
    Path(args.json).write_text(json.dumps(result, indent=2, ensure_ascii=False) + "\n")
    print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
