"""Test-side tools for generated C: build with a chosen compiler, call through ctypes.

Written independently of `symgen.codegen.verify`: the state structure below mirrors the
documented header layout by hand, so a change of the C API shows up as a failing test.
"""

from __future__ import annotations

import ctypes
import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]
GENERATED = REPO_ROOT / "generated"
PLANAR3 = REPO_ROOT / "robots" / "planar3.yaml"
PAPER = REPO_ROOT / "robots" / "planar3_paper.yaml"  # the paper's printed model and Sec. 6 gains
PLANAR4 = REPO_ROOT / "robots" / "planar4.yaml"


def one_line(err: str) -> bool:
    """A command's error: exactly one line on stderr, no traceback."""
    return err.count("\n") == 1 and "Traceback" not in err


def robot_variant(tmp_path: Path, name: str, replace: dict[str, str], source: Path = PLANAR3) -> Path:
    """A copy of a shipped robot file with some of its text replaced (each old text must occur)."""
    text = source.read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
FLOAT_STRICT = ["-Wdouble-promotion", "-Wfloat-conversion"]
# what the generated code may leave undefined: C99 <math.h> functions only
LIBM = {
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "exp", "log", "sqrt", "fabs", "pow", "fmin", "fmax",
    "sinf", "cosf", "tanf", "asinf", "acosf", "atanf", "atan2f", "expf", "logf", "sqrtf", "fabsf", "powf",
    "fminf", "fmaxf", "sincos", "sincosf", "ceil", "ceilf",
}


def metadata(name: str, folder: Path | None = None) -> dict:
    folder = folder or GENERATED / name
    return json.loads((folder / f"{name}.json").read_text())


def run(command: list[str], cwd: Path | None = None) -> subprocess.CompletedProcess:
    result = subprocess.run(command, cwd=cwd, capture_output=True, text=True, check=False)
    assert result.returncode == 0, f"{' '.join(command)} failed:\n{result.stdout}\n{result.stderr}"
    return result


def compile_shared(source: Path, output: Path, optimisation: str = "-O2", compiler: str = "gcc",
                   extra: tuple[str, ...] = ()) -> Path:
    run([compiler, *STRICT, *extra, optimisation, "-fPIC", "-shared", "-o", str(output), str(source), "-lm"])
    return output


def have(tool: str) -> bool:
    return shutil.which(tool) is not None


def state_type(real: type, n: int, p: int) -> type[ctypes.Structure]:
    fields = [
        ("phi", real * p), ("alpha", real * n), ("Kr", real * n), ("Gamma", real * p), ("dt", real),
        ("tau_max", real * n), ("phi_min", real * p), ("phi_max", real * p), ("pivot_tolerance", real),
        ("limit_torque", ctypes.c_int), ("project_parameters", ctypes.c_int), ("adapt", ctypes.c_int),
        ("saturated", ctypes.c_ulong), ("init_marker", ctypes.c_ulong),
    ]
    return type("State", (ctypes.Structure,), {"_fields_": fields})


class GeneratedLibrary:
    """One arm's compiled C, called with NumPy arrays; shapes from the metadata's layout."""

    def __init__(self, library: Path, meta: dict) -> None:
        self.lib = ctypes.CDLL(str(library))
        self.meta = meta
        self.name, self.n, self.p = meta["robot"], meta["n"], meta["p"]
        self.real = ctypes.c_float if meta["options"]["real"] == "float" else ctypes.c_double
        self.dtype = np.float32 if meta["options"]["real"] == "float" else np.float64
        self.State = state_type(self.real, self.n, self.p)

    def _in(self, values: np.ndarray) -> ctypes.Array:
        flat = np.ravel(np.asarray(values, dtype=float))
        return (self.real * flat.size)(*flat.tolist())

    def __call__(self, function: str, *arrays: np.ndarray) -> list[np.ndarray]:
        layout = self.meta["layout"][function]
        assert len(arrays) == len(layout["inputs"]), function
        outputs = {name: (self.real * int(np.prod(shape)))() for name, shape in layout["outputs"].items()}
        getattr(self.lib, f"{self.name}_{function}")(*(self._in(a) for a in arrays), *outputs.values())
        return [np.array(buf[:], dtype=float).reshape(layout["outputs"][name]) for name, buf in outputs.items()]

    def init(self) -> ctypes.Structure:
        state = self.State()
        getattr(self.lib, f"{self.name}_init")(ctypes.byref(state))
        return state

    def step(self, state: ctypes.Structure, q, qd, xd, xd_dot, xd_ddot) -> tuple[int, np.ndarray]:  # noqa: ANN001
        tau = (self.real * self.n)()
        args = (self._in(v) for v in (q, qd, xd, xd_dot, xd_ddot))
        status = getattr(self.lib, f"{self.name}_step")(ctypes.byref(state), *args, tau)
        return status, np.array(tau[:], dtype=float)


def python_module(name: str, folder: Path | None = None):  # noqa: ANN201
    path = (folder or GENERATED / name) / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"generated_{name}_{abs(hash(str(path)))}", path)
    module = importlib.util.module_from_spec(spec)
    writes_bytecode, sys.dont_write_bytecode = sys.dont_write_bytecode, True  # no __pycache__ in generated/
    try:
        spec.loader.exec_module(module)
    finally:
        sys.dont_write_bytecode = writes_bytecode
    return module


def nominal_phi(meta: dict) -> np.ndarray:
    return np.array([b["nominal"] for b in meta["parameters"]])


def committed_library(name: str, workdir: Path) -> GeneratedLibrary:
    """The committed generated/<name>/<name>.c compiled at -O2 into ``workdir`` and loaded."""
    folder = GENERATED / name
    compile_shared(folder / f"{name}.c", workdir / f"lib{name}.so", "-O2")
    return GeneratedLibrary(workdir / f"lib{name}.so", metadata(name, folder))
