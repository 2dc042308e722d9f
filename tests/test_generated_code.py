"""The committed generated C and Python, compiled and called, against independent oracles.

* Pinocchio (M, Vm·q̇, G, Y·φ) for every shipped arm at φ = nominal;
* the generated Python module against the C, and the float C against the double C;
* `step`: singular J̄, NaN and ±Inf inputs, saturation, frozen adaptation, projection;
* embeddability: gcc and clang with the firmware flags and -ffreestanding, `nm` of the
  object (only libm undefined, no writable data), two arms linked into one program.

The golden test (test_golden.py) guarantees that generated/ is what symgen writes today.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from ccode import (
    FLOAT_STRICT,
    GENERATED,
    LIBM,
    STRICT,
    GeneratedLibrary,
    compile_shared,
    have,
    metadata,
    nominal_phi,
    python_module,
    run,
)
from conftest import shipped_robot_paths
from oracles import friction_torque, inverse_dynamics, mass_matrix, pinocchio_model, random_state

import symgen
from symgen.codegen import GenerateOptions, generate, write_output

SHIPPED = [p.stem for p in shipped_robot_paths()]


@pytest.fixture(scope="module")
def libraries(tmp_path_factory: pytest.TempPathFactory) -> dict:
    return {"dir": tmp_path_factory.mktemp("libs")}


def library(cache: dict, name: str, folder: Path | None = None, tag: str = "double") -> GeneratedLibrary:
    key = (name, tag)
    if key not in cache:
        folder = folder or GENERATED / name
        output = cache["dir"] / f"lib{name}_{tag}.so"
        compile_shared(folder / f"{name}.c", output, "-O2")
        cache[key] = GeneratedLibrary(output, metadata(name, folder))
    return cache[key]


def relative(actual: np.ndarray, reference: np.ndarray) -> float:
    scale = max(float(np.abs(reference).max()), 1e-12)
    return float(np.abs(np.asarray(actual) - reference).max()) / scale


# -- against Pinocchio ------------------------------------------------------------------------
@pytest.mark.parametrize("name", SHIPPED)
def test_c_matches_pinocchio(name: str, libraries: dict, rng: np.random.Generator):
    """M = crba, Vm·q̇ = rnea(q, q̇, 0) − G and Vm = computeCoriolisMatrix, G = computeGeneralizedGravity,
    Y·φ = τ = rnea + F_d q̇, h = nonLinearEffects + F_d q̇ + F_c sgn(q̇)."""
    robot = symgen.load_robot(GENERATED.parent / "robots" / f"{name}.yaml")
    model, data = pinocchio_model(robot)
    c = library(libraries, name)
    phi = nominal_phi(c.meta)
    for _ in range(20):
        q, qd, qdd = random_state(rng, robot)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        (m,) = c("M", q, phi)
        (vm,) = c("Vm", q, qd, phi)
        (g,) = c("G", q, phi)
        (y,) = c("Y", q, qd, qdd)
        (tau,) = c("tau", q, qd, qdd, phi)
        (h,) = c("bias", q, qd, phi)
        assert relative(m, mass_matrix(model, data, q)) < 1e-10
        assert relative(vm @ qd, pin.rnea(model, data, q, qd, np.zeros(robot.n)) - gravity) < 1e-10
        assert relative(vm, pin.computeCoriolisMatrix(model, data, q, qd)) < 1e-10  # both Christoffel's
        assert np.abs(g - gravity).max() <= 1e-10 * max(1.0, np.abs(gravity).max())
        assert relative(y @ phi, inverse_dynamics(model, data, robot, q, qd, qdd)) < 1e-10
        assert relative(tau, inverse_dynamics(model, data, robot, q, qd, qdd)) < 1e-10
        assert relative(h, pin.nonLinearEffects(model, data, q, qd) + friction_torque(robot, qd)) < 1e-10
        assert relative(y @ phi - friction_torque(robot, qd), pin.rnea(model, data, q, qd, qdd)) < 1e-10


@pytest.mark.parametrize("name", SHIPPED)
def test_python_matches_c(name: str, libraries: dict, rng: np.random.Generator):
    c = library(libraries, name)
    py = python_module(name)
    n, p = c.n, c.p
    python_names = {"M": py.m, "Vm": py.vm, "G": py.g, "tau": py.tau, "bias": py.bias, "Y": py.y, "Ybar": py.ybar,
                    "xbar": py.xbar, "Jbar": py.jbar, "Jbar_dot": py.jbar_dot}
    for _ in range(10):
        q, qd, qdd, extra = rng.uniform(-3, 3, n), rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
        phi = nominal_phi(c.meta) * rng.uniform(0.5, 1.5, p)
        arguments = {"M": (q, phi), "Vm": (q, qd, phi), "G": (q, phi), "tau": (q, qd, qdd, phi), "bias": (q, qd, phi),
                     "Y": (q, qd, qdd), "Ybar": (q, qd, extra, qdd), "xbar": (q,), "Jbar": (q,), "Jbar_dot": (q, qd)}
        for function, args in arguments.items():
            (expected,) = c(function, *args)
            got = np.asarray(python_names[function](*args)).reshape(expected.shape)
            assert relative(got, expected) < 1e-13, function


def test_float_matches_double(tmp_path: Path, libraries: dict, rng: np.random.Generator):
    """The float variant (generated here, it is not committed) agrees with the double C to 1e-4."""
    for name in ("planar3", "scara"):
        robot = symgen.load_robot(GENERATED.parent / "robots" / f"{name}.yaml")
        folder = tmp_path / name
        write_output(generate(robot, GenerateOptions(real="float", languages=("c",))), folder)
        text = (folder / f"{name}.c").read_text()
        assert "sinf(" in text and "cosf(" in text and "sin(" not in text.replace("sinf(", "")
        single = library(libraries, name, folder, tag="float")
        double = library(libraries, name)
        phi = nominal_phi(double.meta)
        for _ in range(50):
            q, qd, qdd = rng.uniform(-3, 3, robot.n), rng.normal(size=robot.n), rng.normal(size=robot.n)
            for function, args in {"M": (q, phi), "Vm": (q, qd, phi), "Y": (q, qd, qdd), "Jbar": (q,)}.items():
                assert relative(single(function, *args)[0], double(function, *args)[0]) < 1e-4, (name, function)


# -- the controller step ------------------------------------------------------------------------
def _phi(state) -> np.ndarray:  # noqa: ANN001
    return np.array(state.phi[:])


def test_step_singular_and_nonfinite_inputs(libraries: dict):
    """planar3 stretched out (q = 0) has a zero row in J̄: status SINGULAR, τ = G − K_r q̇ = −K_r q̇;
    NaN or ±Inf anywhere: NONFINITE_INPUT, τ = 0; φ̂ unchanged in every case."""
    c = library(libraries, "planar3")
    py = python_module("planar3")
    q, qd, zero = np.zeros(3), np.array([0.1, -0.2, 0.3]), np.zeros(3)
    cases = [((q, qd, zero, zero, zero), 1)]
    for bad in (np.nan, np.inf, -np.inf):
        for slot in range(5):
            args = [np.array([0.3, 1.2, -0.7]), qd.copy(), np.array([0.2, 0.1, 0.0]), zero.copy(), zero.copy()]
            args[slot][1] = bad
            cases.append((tuple(args), 2))
    for args, expected in cases:
        state = c.init()
        before = _phi(state)
        status, tau = c.step(state, *args)
        assert status == expected and np.isfinite(tau).all()
        assert np.array_equal(_phi(state), before)
        py_state = py.init()
        py_status, py_tau = py.step(py_state, *args)
        assert py_status == expected and np.array_equal(py_state.phi, before)
        if expected == 1:
            np.testing.assert_allclose(tau, -np.array(state.Kr[:]) * qd, rtol=1e-15)
            np.testing.assert_allclose(py_tau, tau, rtol=1e-15)
        else:
            assert not tau.any() and not py_tau.any()


def test_step_nonfinite_phi_hat(libraries: dict):
    """A NaN or ±Inf in φ̂ is NONFINITE_INPUT (τ = 0, nothing saturated, φ̂ bitwise unchanged) on the
    regular path and on the singular one (q = 0), adapting or not (when adapting the C tests φ̂ through
    its update); a bad configuration is still BAD_CONFIG first; the Python module agrees."""
    c = library(libraries, "planar3")
    py = python_module("planar3")
    qd, xd, zero = np.array([1.0, -2.0, 3.0]), np.array([0.25, 0.1, 0.05]), np.zeros(3)
    for q, adapt, bad, gamma, expected in [
            (np.array([0.3, 1.2, -0.7]), 1, np.nan, None, 2), (np.array([0.3, 1.2, -0.7]), 1, -np.inf, None, 2),
            (np.array([0.3, 1.2, -0.7]), 0, np.inf, None, 2), (np.zeros(3), 1, np.nan, None, 2),
            (np.zeros(3), 0, np.nan, None, 2), (np.array([0.3, 1.2, -0.7]), 1, np.nan, -1.0, 4),
            (np.zeros(3), 1, np.inf, np.nan, 4)]:
        state, py_state = c.init(), py.init()
        for s in (state, py_state):
            s.adapt, s.limit_torque, s.saturated = adapt, 1, 5
            s.phi[2] = bad
            if gamma is not None:
                s.Gamma[1] = gamma
        before = _phi(state)
        status, tau = c.step(state, q, qd, xd, zero, zero)
        py_status, py_tau = py.step(py_state, q, qd, xd, zero, zero)
        assert (status, py_status) == (expected, expected), (q, adapt, bad, gamma)
        assert not tau.any() and not np.asarray(py_tau).any() and state.saturated == 0
        assert np.array_equal(_phi(state), before, equal_nan=True)
        assert np.array_equal(py_state.phi, before, equal_nan=True)


def test_step_saturation_freeze_and_projection(libraries: dict):
    c = library(libraries, "planar3")
    args = (np.array([0.3, 1.2, -0.7]), np.array([1.0, -2.0, 3.0]), np.array([0.25, 0.1, 0.05]),
            np.zeros(3), np.zeros(3))
    free = c.init()
    status, tau_free = c.step(free, *args)
    assert status == 0 and not np.array_equal(_phi(free), _phi(c.init()))
    limited = c.init()
    limited.limit_torque = 1
    for i in range(3):
        limited.tau_max[i] = 0.5 * abs(tau_free[i])
    status, tau = c.step(limited, *args)
    assert status == 0 and limited.saturated == 0b111
    np.testing.assert_allclose(np.abs(tau), 0.5 * np.abs(tau_free), rtol=1e-15)
    frozen = c.init()
    frozen.adapt = 0
    before = _phi(frozen)
    status, tau = c.step(frozen, *args)
    assert status == 0 and np.array_equal(tau, tau_free)  # the same torque, no update
    assert np.array_equal(_phi(frozen), before)
    boxed = c.init()
    boxed.project_parameters = 1
    for j in range(c.p):
        boxed.phi_min[j] = boxed.phi_max[j] = boxed.phi[j]
    c.step(boxed, *args)
    assert np.array_equal(_phi(boxed), before)


# -- embeddability ------------------------------------------------------------------------------
# gcc's run builds the float C of every shipped arm (~50 s): in the slow tier, clang's in the toolchain tier
COMPILERS = [pytest.param("gcc", marks=pytest.mark.slow), pytest.param("clang", marks=pytest.mark.toolchain)]


@pytest.fixture(scope="module")
def float_sources(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("float")
    out = {}
    for name in SHIPPED:
        robot = symgen.load_robot(GENERATED.parent / "robots" / f"{name}.yaml")
        write_output(generate(robot, GenerateOptions(real="float", languages=("c",))), folder / name)
        out[name] = folder / name / f"{name}.c"
    return out


@pytest.mark.parametrize("compiler", COMPILERS)
def test_firmware_flags_and_symbols(compiler: str, tmp_path: Path, float_sources: dict):
    """-std=c99 -Wall -Wextra -Werror -pedantic -ffreestanding (float: -Wdouble-promotion
    -Wfloat-conversion) at -O2; the object leaves only libm undefined and has no writable data."""
    if not have(compiler):
        pytest.skip(f"{compiler} is not installed (.ci/run installs it with apt-get)")
    sources = [GENERATED / n / f"{n}.c" for n in SHIPPED] + list(float_sources.values())
    for source in sources:
        is_float = source.parent.parent != GENERATED
        obj = tmp_path / f"{source.stem}_{'f' if is_float else 'd'}.o"
        flags = STRICT + (FLOAT_STRICT if is_float else []) + ["-ffreestanding", "-O2", "-c"]
        run([compiler, *flags, "-o", str(obj), str(source)])
        undefined = set(run(["nm", "-u", str(obj)]).stdout.split()) - {"U"}
        assert undefined <= LIBM, f"{source}: undefined {undefined - LIBM}"
        if is_float:
            assert undefined <= {name for name in LIBM if name.endswith("f")}, undefined
        kinds = {line.split()[-2] for line in run(["nm", str(obj)]).stdout.splitlines() if len(line.split()) == 3}
        assert not kinds & set("BbDdGgSs"), f"{source}: writable static data ({kinds})"
        text = source.read_text()
        for forbidden in ("malloc", "free(", "printf", "#include <stdio", "#include <stdlib"):
            assert forbidden not in text, (source, forbidden)
        includes = {line for line in text.splitlines() if line.startswith("#include")}
        assert includes == {"#include <math.h>", f'#include "{source.stem}.h"'}, includes


def test_two_arms_in_one_program(tmp_path: Path):
    """planar3 and scara linked into one binary (prefixed symbols do not collide); its torques
    equal the generated Python modules' on the same inputs."""
    main = tmp_path / "main.c"
    main.write_text(
        '#include <stdio.h>\n#include "planar3.h"\n#include "scara.h"\n'
        "int main(void) {\n"
        "    planar3_state a; scara_state b;\n"
        "    const double qa[3] = {0.3, 1.2, -0.7}, va[3] = {0.1, 0.2, 0.3}, xa[3] = {0.25, 0.1, 0.05};\n"
        "    const double qb[4] = {0.2, -0.4, 0.05, 0.3}, vb[4] = {0.1, 0.0, -0.1, 0.2};\n"
        "    double xb[4], ta[3], tb[4], z[4] = {0, 0, 0, 0};\n"
        "    int i, sa, sb;\n"
        "    scara_xbar(qb, xb);\n    xb[0] += 0.01;\n"
        "    planar3_init(&a); scara_init(&b);\n"
        "    sa = planar3_step(&a, qa, va, xa, z, z, ta);\n"
        "    sb = scara_step(&b, qb, vb, xb, z, z, tb);\n"
        '    printf("%d %d\\n", sa, sb);\n'
        '    for (i = 0; i < 3; i++) printf("%.17g\\n", ta[i]);\n'
        '    for (i = 0; i < 4; i++) printf("%.17g\\n", tb[i]);\n'
        "    return 0;\n}\n")
    exe = tmp_path / "two_arms"
    sources = [str(GENERATED / n / f"{n}.c") for n in ("planar3", "scara")]
    includes = [f"-I{GENERATED / n}" for n in ("planar3", "scara")]
    run(["gcc", *STRICT, "-O2", *includes, "-o", str(exe), str(main), *sources, "-lm"])
    lines = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    assert lines[:2] == ["0", "0"]
    tau = np.array([float(v) for v in lines[2:]])
    pa, pb = python_module("planar3"), python_module("scara")
    qb = np.array([0.2, -0.4, 0.05, 0.3])
    xb = np.asarray(pb.xbar(qb)).ravel() + np.array([0.01, 0, 0, 0])
    _, ta = pa.step(pa.init(), [0.3, 1.2, -0.7], [0.1, 0.2, 0.3], [0.25, 0.1, 0.05], [0] * 3, [0] * 3)
    _, tb = pb.step(pb.init(), qb, [0.1, 0.0, -0.1, 0.2], xb, [0] * 4, [0] * 4)
    np.testing.assert_allclose(tau, np.concatenate([ta, tb]), rtol=1e-12, atol=1e-15)


def test_generated_python_is_numpy_only():
    for name in SHIPPED:
        imports = {line.split()[1] for line in (GENERATED / name / f"{name}.py").read_text().splitlines()
                   if line.startswith(("import ", "from "))}
        assert imports <= {"math", "numpy"}, (name, imports)


@pytest.mark.parametrize("module", ["symgen.cli", "symgen"])
def test_cli_python_entry_point(module):
    """`python -m symgen.cli` is what the golden test runs; `python -m symgen` is the same command line."""
    result = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True)
    assert result.returncode == 0 and "generate" in result.stdout
