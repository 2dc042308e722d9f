"""Per-call cost of `symgen.load(...)` functions against the raw C and the NumPy module.

    python benchmarks/load_overhead.py [--arms planar3,panda] [--json out.json]

Raw C: c_speed.py's driver (a C loop, -O2, clock_gettime).  `symgen.load`: each function
called from Python with NumPy arrays already of the right type (float64, contiguous), as a
loop calling it would, median of 7 timeit batches.  The NumPy module: the generated .py,
same inputs.  The difference load − C is the wrapper's cost (argument checks, output
allocation, the ctypes call); it is independent of the arm, and the C time is not.
Measurements, never assertions.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from c_speed import FUNCTIONS, measure  # noqa: E402 (a sibling script)

import symgen  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def per_call_ns(function, args: tuple, number: int) -> float:  # noqa: ANN001
    batches = timeit.repeat(lambda: function(*args), number=number, repeat=7)
    return statistics.median(batches) / number * 1e9


def python_module(path: Path):  # noqa: ANN201 - the generated module
    spec = importlib.util.spec_from_file_location(f"bench_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def arguments(c: symgen.codegen.cmodule.CModule, rng: np.random.Generator) -> dict[str, tuple]:
    n = c.N
    q, qd, a, b = (rng.uniform(-1, 1, n) for _ in range(4))
    phi = c.init().phi.copy()
    xd = c.xbar(q) + 0.01
    return {"M": (q, phi), "Vm": (q, qd, phi), "G": (q, phi), "tau": (q, qd, a, phi), "Y": (q, qd, a),
            "Ybar": (q, qd, a, b), "xbar": (q,), "Jbar": (q,), "Jbar_dot": (q, qd), "kinematics": (q, qd),
            "step": (q, qd, xd, a, b)}


def measure_arm(folder: Path, workdir: Path, rng: np.random.Generator) -> dict[str, dict[str, float]]:
    name = json.loads((folder / f"{folder.name}.json").read_text())["robot"]
    raw = measure(name, folder, ["-O2"], workdir)
    c, py = symgen.load(folder), python_module(folder / f"{name}.py")
    rows = {}
    for function, args in arguments(c, rng).items():
        if function == "step":
            state, py_state = c.init(), py.init()
            loaded = per_call_ns(c.step, (state, *args), 20000)
            numpy = per_call_ns(py.step, (py_state, *args), 200)
        else:
            loaded = per_call_ns(getattr(c, function.lower()), args, 20000)
            numpy = per_call_ns(getattr(py, function.lower()), args, 200)
        rows[function] = {"c_ns": raw[function], "load_ns": loaded, "overhead_ns": loaded - raw[function],
                          "numpy_module_ns": numpy}
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arms", default="planar3,panda")
    parser.add_argument("--json")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for arm in args.arms.split(","):
            results[arm] = measure_arm(ROOT / "generated" / arm, Path(tmp), rng)
            print(f"{arm}: ns per call (raw C | symgen.load | overhead | NumPy module)")
            for function in FUNCTIONS:
                r = results[arm][function]
                print(f"  {function:<11} {r['c_ns']:>9.0f} {r['load_ns']:>9.0f} {r['overhead_ns']:>9.0f} "
                      f"{r['numpy_module_ns']:>11.0f}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
