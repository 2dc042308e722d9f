"""Issue 16, second hardening round: items 3, 4, 5 (the simulation's cache), 8, 9, 10, 11, 12, 13.

Each test names the item and the class of failure it stands for (docs/hardening.md lists them).
Oracles: the command's exit status and its one stderr line; files on disk before and after; the
compiler itself (gcc, clang) for the escaping and the compile-time guards; the generated C, the
generated NumPy module and `controller.configuration_problem` against each other on a corpus of
random configurations; Python's own tokenizer (`ast`) for the escaped strings.
"""

from __future__ import annotations

import ast
import ctypes
import json
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from ccode import GENERATED, REPO_ROOT, STRICT, GeneratedLibrary, compile_shared, have, metadata

import symgen
from symgen.cli import main

# imported where used, so that each test also runs (and fails for its own reason) on a tree without them
MAX_SAMPLES = 100_000  # symgen.cli.MAX_SAMPLES, checked in test_check_samples_out_of_range
BAD_CONFIG, NONFINITE_INPUT = 4, 2

PLANAR3 = REPO_ROOT / "robots" / "planar3.yaml"
PLANAR4 = REPO_ROOT / "robots" / "planar4.yaml"
NASTY = ['x\nopen("PWNED","w")\n#', "a*/b/*c", 'q"""r', "back\\slash\\", "tri??/graph", "tab\there\r",
         "\x1b[31mred", "line\u2028sep", "nul\x00byte", "ünïcødé φ", os.fsdecode(b"bytes\xff\xfe")]


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err


def robot_variant(tmp_path: Path, name: str, replace: dict[str, str], source: Path = PLANAR3) -> Path:
    text = source.read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


# -- item 4: every string that reaches a generated file is escaped ---------------------------------
@pytest.mark.parametrize("text", NASTY)
def test_escaping_helpers_keep_text_inert(text: str, tmp_path: Path):
    """Class: text that ends a comment, opens a string or adds a line in generated code."""
    from symgen.codegen.backends.escape import c_comment, c_string, display_text, py_comment, py_string

    shown = display_text(text)
    assert shown.isprintable() and "\n" not in shown and "\r" not in shown
    shown.encode("utf-8")  # valid UTF-8: no lone surrogates left
    assert "*/" not in c_comment(text) and "/*" not in c_comment(text) and "??" not in c_comment(text)
    assert "\n" not in py_comment(text)
    assert ast.literal_eval(f'"{py_string(text)}"') == shown  # the string's value is the display text
    assert ast.literal_eval(f'"""{py_string(text)}"""') == shown
    if have("gcc"):
        source = tmp_path / "t.c"
        source.write_text(f'/* {c_comment(text)} */\nconst char *text = "{c_string(text)}";\n', encoding="utf-8")
        result = subprocess.run(["gcc", *STRICT, "-c", str(source), "-o", os.devnull], capture_output=True, text=True,
                                check=False)
        assert result.returncode == 0, result.stderr


@pytest.fixture(scope="module")
def nasty_output(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """planar3 generated from a file named x⏎open("PWNED","w")⏎#.yaml in a folder whose name holds
    `*/`, `/*`, `??`, three double quotes, a backslash and bytes that are not UTF-8."""
    root = tmp_path_factory.mktemp("nasty")
    folder = root / os.fsdecode(b'a??\xe9 """ \\') / "b*"
    folder.mkdir(parents=True)
    robot = folder / os.fsdecode(b'*x\nopen("PWNED","w")\n#\xff.yaml')
    robot.write_bytes(PLANAR3.read_bytes())
    env = {**os.environ, "PYTHONIOENCODING": "utf-8:strict"}  # a UTF-8 terminal: printing must not crash
    result = subprocess.run([sys.executable, "-m", "symgen.cli", "generate", os.fsencode(robot), "-o", "out"],
                            cwd=root, capture_output=True, env=env, check=False, timeout=600)
    assert result.returncode == 0, result.stderr.decode(errors="replace")
    return root, root / "out"


def test_file_name_never_runs_code(nasty_output: tuple[Path, Path]):
    """Item 4. Class: a file name executed as code at generate time and on every import."""
    root, out = nasty_output
    assert not (root / "PWNED").exists()
    subprocess.run([sys.executable, "-c", "import runpy; runpy.run_path('out/planar3.py')"], cwd=root, check=True)
    assert not (root / "PWNED").exists()
    text = (out / "planar3.py").read_text(encoding="utf-8")
    assert '\\nopen("PWNED","w")\\n#' in text.splitlines()[1]  # shown, escaped, on the comment line
    assert json.loads((out / "planar3.json").read_text(encoding="utf-8"))["source"].endswith("#\\xff.yaml")


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_nasty_names_compile_strictly(nasty_output: tuple[Path, Path], compiler: str, tmp_path: Path):
    """Item 4. Class: a folder name with `*/` (or `??/`) ends the C comment of the preamble."""
    if not have(compiler):
        pytest.skip(f"{compiler} is not installed")
    _, out = nasty_output
    assert " * Source: a?\\?" in (out / "planar3.h").read_text(encoding="utf-8")
    compile_shared(out / "planar3.c", tmp_path / "lib.so", compiler=compiler)


# -- item 9: builds that would break the guarantees fail at compile time ---------------------------
@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("flag", ["-ffast-math", "-Ofast", "-ffinite-math-only"])
def test_fast_math_build_is_refused(compiler: str, flag: str):
    """Item 9. Class: a build flag that silently removes the NaN/Inf tests (τ NaN, status OK)."""
    if not have(compiler):
        pytest.skip(f"{compiler} is not installed")
    for name in ("planar3", "panda"):
        result = subprocess.run([compiler, *STRICT, "-O2", flag, "-c", str(GENERATED / name / f"{name}.c"),
                                 "-o", os.devnull], capture_output=True, text=True, check=False)
        assert result.returncode != 0 and "NaN/Inf tests would be removed" in result.stderr, result.stderr


def test_single_precision_constants_are_refused_by_gcc():
    """Item 9. Class: a double build silently computing with float constants (5e-8 relative error)."""
    if not have("gcc"):
        pytest.skip("gcc is not installed")
    source = str(GENERATED / "planar3" / "planar3.c")
    result = subprocess.run(["gcc", *STRICT, "-O2", "-fsingle-precision-constant", "-c", source, "-o", os.devnull],
                            capture_output=True, text=True, check=False)
    assert result.returncode != 0 and "keep_double_precision" in result.stderr, result.stderr


def test_clang_keeps_double_constants(tmp_path: Path):
    """Item 9, clang half: clang ignores -fsingle-precision-constant (a warning, an error under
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


# -- item 10: the configuration is validated identically in C, NumPy and the reference ------------
@pytest.fixture(scope="module")
def planar3_c(tmp_path_factory: pytest.TempPathFactory) -> GeneratedLibrary:
    folder = tmp_path_factory.mktemp("cfg")
    return GeneratedLibrary(compile_shared(GENERATED / "planar3" / "planar3.c", folder / "lib.so"),
                            metadata("planar3"))


@pytest.fixture(scope="module")
def planar3_py():
    """The committed generated NumPy module, imported from its file."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("_hardening2_planar3", GENERATED / "planar3" / "planar3.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


FIELDS = ("dt", "alpha", "Kr", "Gamma", "tau_max", "phi_min", "phi_max", "pivot_tolerance", "limit_torque",
          "project_parameters", "adapt")


def random_configuration(rng: np.random.Generator, n: int, p: int) -> dict:
    """A valid configuration with, most of the time, one or two fields set wrongly."""
    special = [np.nan, np.inf, -np.inf, -1.0, 0.0, -0.0, 1e-300, 1e300, -5e-324, -1e-300, 1.7976931348623157e308]
    cfg = {"dt": 1e-3, "alpha": rng.uniform(0, 10, n), "Kr": rng.uniform(0, 10, n), "Gamma": rng.uniform(0, 1, p),
           "tau_max": rng.uniform(0, 5, n), "phi_min": -rng.uniform(0, 5, p), "phi_max": rng.uniform(0, 5, p),
           "pivot_tolerance": 1e-10, "limit_torque": int(rng.integers(2)), "project_parameters": int(rng.integers(2)),
           "adapt": int(rng.integers(2))}
    for _ in range(int(rng.integers(0, 3))):
        name = FIELDS[int(rng.integers(len(FIELDS)))]
        if name in ("limit_torque", "project_parameters", "adapt"):
            cfg[name] = int(rng.choice([0, 1, 2, -1]))
        elif name in ("dt", "pivot_tolerance"):
            cfg[name] = float(rng.choice([*special, 0.5, 1.0, 2.0]))
        else:
            values = np.array(cfg[name], dtype=float)
            values[int(rng.integers(values.size))] = rng.choice(special)
            cfg[name] = values
    return cfg


def test_configuration_rule_identical_in_c_python_and_reference(planar3_c, planar3_py, rng: np.random.Generator):
    """Item 10. Class: C, the NumPy module and the reference disagreeing on a state (a negative
    τ_max flipped τ in C and was clamped to −|τ_max| in Python)."""
    from symgen.controller import configuration_problem

    n, p = planar3_c.n, planar3_c.p
    q = np.array([0.3, 0.9, 0.7])
    xbar = planar3_py.xbar(q)
    seen = {True: 0, False: 0}
    for _ in range(3000):
        cfg = random_configuration(rng, n, p)
        bad = configuration_problem(**cfg) is not None
        seen[bad] += 1
        c_state, py_state = planar3_c.init(), planar3_py.init()
        for name, value in cfg.items():
            if np.ndim(value):
                getattr(c_state, name)[:] = list(value)
            else:
                setattr(c_state, name, value)
            setattr(py_state, name, value)
        c_check = planar3_c.lib.planar3_check(ctypes.byref(c_state))
        assert c_check == planar3_py.check(py_state) == (BAD_CONFIG if bad else 0), cfg
        status_c, tau_c = planar3_c.step(c_state, q, np.zeros(n), xbar + 0.01, np.zeros(n), np.zeros(n))
        status_py, tau_py = planar3_py.step(py_state, q, np.zeros(n), xbar + 0.01, np.zeros(n), np.zeros(n))
        assert status_c == status_py and (status_c == 4) == bad, cfg
        if bad:
            assert not tau_c.any() and not tau_py.any()
        else:
            assert np.allclose(tau_c, tau_py, rtol=1e-9, atol=1e-12)
    assert seen[True] > 500 and seen[False] > 500


def test_negative_tau_max_and_uninitialised_state_are_bad_config(planar3_c, planar3_py):
    """Item 10. Class: a wrong setup accepted with status 0 (positive feedback, a state never
    passed through init)."""
    from symgen.controller import INIT_MARKER

    q, zeros = np.array([0.3, 0.9, 0.7]), np.zeros(3)
    xbar = planar3_py.xbar(q)
    for lib in (planar3_c, planar3_py):
        state = lib.init()
        state.limit_torque = 1
        if lib is planar3_c:
            state.tau_max[:] = [-1.0] * 3
        else:
            state.tau_max = [-1.0] * 3
        status, tau = lib.step(state, q, zeros, xbar + 0.1, zeros, zeros)
        assert status == 4 and not tau.any()
    blank = planar3_c.State()  # zeroed by ctypes, as `static` or `= {0}` in C
    phi = list(blank.phi)
    status, tau = planar3_c.step(blank, q, zeros, xbar, zeros, zeros)
    assert status == 4 and not tau.any() and list(blank.phi) == phi
    assert planar3_c.init().init_marker == INIT_MARKER == planar3_py.init().init_marker


# -- item 11: verification compares statuses first -------------------------------------------------
def test_overflowing_gains_verify(tmp_path: Path):
    """Item 11. Class: verification failing ("differs … inf", NumPy warnings) where both the code
    and the reference correctly report NONFINITE_RESULT."""
    from symgen.codegen import GenerateOptions, generate

    robot = symgen.load_robot(robot_variant(tmp_path, "planar3.yaml", {"alpha: [108, 99, 90]": "alpha: 1e300"}))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = generate(robot, GenerateOptions())
    assert code.verification.errors["step_tau"] == {"c": 0.0, "python": 0.0}


# -- item 12: the NumPy module validates at its boundary -------------------------------------------
def test_python_module_state_fields(planar3_py):
    """Item 12. Class: lists and scalars in state fields crash; too-long arrays are truncated."""
    py = planar3_py
    q, zeros = np.array([0.3, 0.9, 0.7]), np.zeros(3)
    xbar = py.xbar(q)
    state = py.init()
    state.Kr = np.full(3, 2.0)
    reference = py.step(state, q, zeros, xbar + 0.01, zeros, zeros)
    state = py.init()
    state.phi, state.Kr, state.alpha = list(state.phi), 2.0, tuple(state.alpha)
    status, tau = py.step(state, q, zeros, xbar + 0.01, zeros, zeros)
    assert status == reference[0] == 0 and np.array_equal(tau, reference[1])
    state = py.init()
    state.tau_max, state.limit_torque = 0.5, True
    status, tau = py.step(state, q, zeros, xbar + 0.01, zeros, zeros)
    assert status == 0 and np.abs(tau).max() <= 0.5
    for name, value in (("Kr", np.ones(4)), ("Gamma", np.ones(8)), ("phi", np.ones(8)), ("phi", 1.0)):
        state = py.init()
        setattr(state, name, value)
        with pytest.raises(ValueError, match=f"state.{name}: expected"):
            py.step(state, q, zeros, xbar, zeros, zeros)
    state = py.init()
    state.Kr = [1j, 1, 1]
    with pytest.raises(TypeError, match="state.Kr: expected real numbers"):
        py.check(state)


@pytest.mark.parametrize("bad, error", [(math.inf, ValueError), (math.nan, ValueError), (None, TypeError),
                                        (1 + 2j, TypeError), ("1", TypeError)])
def test_python_model_functions_refuse_non_real_input(planar3_py, bad, error):
    """Item 12. Class: Inf → "math domain error", NaN/None → silent NaN, complex → silently real."""
    with pytest.raises(error, match="q: expected"):
        planar3_py.m([0.1, bad, 0.2], planar3_py.init().phi)
    with pytest.raises(ValueError, match="q: expected 3 entries, got 4"):
        planar3_py.g([0.1, 0.2, 0.3, 0.4], planar3_py.init().phi)


def test_python_step_nan_is_nonfinite_input(planar3_py):
    zeros = np.zeros(3)
    status, tau = planar3_py.step(planar3_py.init(), [0.1, math.nan, 0.2], zeros, zeros, zeros, zeros)
    assert status == NONFINITE_INPUT and not tau.any()


# -- item 13: options and names validated at load; a singular start ----------------------------
@pytest.mark.parametrize("samples", ["0", "-5", str(MAX_SAMPLES + 1)])
def test_check_samples_out_of_range(samples: str, capsys: pytest.CaptureFixture[str]):
    """Item 13. Class: an option value that crashes (traceback) instead of exit 2."""
    import symgen.cli

    assert symgen.cli.MAX_SAMPLES == MAX_SAMPLES
    assert main(["check", str(PLANAR3), "--samples", samples]) == 2
    err = capsys.readouterr().err
    assert one_line(err) and err.startswith("error: --samples:")


def test_singular_start_fails_check_and_simulate(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Item 13. Class: a start where the controller cannot take a regular step passes as a warning."""
    path = robot_variant(tmp_path, "planar3.yaml", {'q0: [0, "pi/2", "pi/3"]': "q0: [0, 0, 0]"})
    assert main(["check", str(path), "--samples", "50"]) == 1
    assert "singular at simulation.q0" in capsys.readouterr().out
    pytest.importorskip("pinocchio")
    assert main(["simulate", str(path), "--duration", "0.01", "--out", str(tmp_path / "sim")]) == 2
    err = capsys.readouterr().err
    assert one_line(err) and "simulation.q0: J̄ is singular there" in err
    assert not (tmp_path / "sim").exists()


# -- item 8: durations ----------------------------------------------------------------------------
@pytest.mark.parametrize("duration, message", [("inf", "expected a finite number"), ("nan", "expected a finite"),
                                               ("1e-4", "at least one controller period"),
                                               ("-1", "at least one controller period"),
                                               ("1e7", "GiB of time series"), ("3e5", "GiB of time series")])
def test_simulate_duration_validated_before_anything(duration: str, message: str, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]):
    """Item 8. Class: a duration that crashes (OverflowError, zero-size array) or exhausts memory."""
    assert main(["simulate", str(PLANAR3), "--duration", duration, "--out", str(tmp_path / "sim")]) == 2
    captured = capsys.readouterr()
    assert one_line(captured.err) and captured.err.startswith("error: --duration:") and message in captured.err
    assert captured.out == "" and not (tmp_path / "sim").exists()


def test_yaml_duration_validated(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    path = robot_variant(tmp_path, "planar3.yaml", {"duration: 60": "duration: 1e7"})
    assert main(["simulate", str(path), "--out", str(tmp_path / "sim")]) == 2
    err = capsys.readouterr().err
    assert one_line(err) and "simulation.duration: 1e+07 s at dt" in err


def test_simulate_api_refuses_infinite_duration():
    pytest.importorskip("pinocchio")
    from symgen.simulation import simulate

    with pytest.raises(ValueError, match="duration"):
        simulate(symgen.load_robot(PLANAR4), duration=math.inf)


# -- item 3: simulate --out --------------------------------------------------------------------------
def test_simulate_out_foreign_folder_refused_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Item 3. Class: symgen writing into (or deleting from) a folder it did not make."""
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "notes.txt").write_text("keep me")
    (folder / "summary.json").write_text("{}")
    before = sorted((p.name, p.read_bytes()) for p in folder.iterdir())
    assert main(["simulate", str(PLANAR4), "--duration", "0.01", "--out", str(folder)]) == 2
    captured = capsys.readouterr()
    assert one_line(captured.err) and "no symgen-simulation.json" in captured.err and captured.out == ""
    assert sorted((p.name, p.read_bytes()) for p in folder.iterdir()) == before


def test_simulate_out_unwritable_refused_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Item 3. Class: an unwritable folder failing with a traceback after the whole run."""
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["simulate", str(PLANAR4), "--duration", "0.01", "--out", str(blocker / "sim")]) == 3
    captured = capsys.readouterr()
    assert one_line(captured.err) and "cannot write the simulation there" in captured.err and captured.out == ""
    assert main(["simulate", str(PLANAR4), "--duration", "0.01", "--out", str(blocker)]) == 2
    assert "is not a folder" in capsys.readouterr().err


def test_simulate_out_reused_replaces_only_its_own_files(tmp_path: Path):
    """Item 3. Class: an earlier run's plots left beside a new summary (another arm), or a user's
    file removed with them."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("matplotlib")
    folder = tmp_path / "sim"
    assert main(["simulate", str(PLANAR3), "--duration", "0.005", "--out", str(folder)]) in (0, 1)
    first = {p.name for p in folder.iterdir()}
    assert {"subtasks.png", "task_plane.png", "symgen-simulation.json", "summary.json"} <= first
    (folder / "my_notes.txt").write_text("mine")
    # 5 ms of planar4: written, then verdict not_converged, exit 1 (issue 23: exit 0 only when converged)
    assert main(["simulate", str(PLANAR4), "--duration", "0.005", "--out", str(folder), "--no-plots"]) == 1
    assert {p.name for p in folder.iterdir()} == {"summary.json", "timeseries.npz", "symgen-simulation.json",
                                                  "my_notes.txt"}
    manifest = json.loads((folder / "symgen-simulation.json").read_text())
    assert manifest["arm"] == "planar4" and set(manifest["files"]) == {"summary.json", "timeseries.npz"}


# -- item 5: the simulation's generated code lives in the private per-user cache -----------------
def test_simulation_cache_is_private(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Item 5. Class: loading code from a predictable, world-writable place another user controls."""
    from symgen.codegen.cache import CacheError, private_cache_folder

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    generated = private_cache_folder("generated")
    assert generated == tmp_path / "xdg" / "symgen" / "generated"
    assert generated.stat().st_mode & 0o777 == 0o700
    generated.chmod(0o777)
    with pytest.raises(CacheError, match="writable by group or others"):
        private_cache_folder("generated")
    generated.rmdir()
    (tmp_path / "elsewhere").mkdir()
    generated.symlink_to(tmp_path / "elsewhere", target_is_directory=True)
    with pytest.raises(CacheError, match="not a private folder"):
        private_cache_folder("generated")


def test_no_tmp_cache_path_left():
    """Item 5: the old /tmp/symgen-cache-<uid> (and $SYMGEN_CACHE) is gone from code and docs."""
    texts = [p.read_text(encoding="utf-8") for pattern in ("symgen/**/*.py", "docs/*.md", "README.md")
             for p in REPO_ROOT.glob(pattern)]
    assert not [t for t in texts if "symgen-cache" in t or "SYMGEN_CACHE" in t]
