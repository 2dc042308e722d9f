"""The generated code as Python objects: `symgen.load`, the `CModule` it returns, generated NumPy modules.

`CModule` calls the C of one arm through ctypes with NumPy arrays, with the functions of the
generated NumPy module; verification uses it on its fresh build, `symgen.load` on the committed C
of an output folder (compiled once per user and cached by content hash, cache.py), and so does
the simulation.  The ctypes views come from the C API as <name>.json records it (`layout`: each
function's arrays, `state`: the fields of `<name>_state`, see backends/c/config.py), not from a
second, hand-written copy of the header.  `load_module` imports a generated NumPy module.

Model functions refuse what the NumPy module refuses (cstate.py); each CModule has its own
ctypes function objects, so several loads of one library (or threads that each load) never share
argument types.

May import: controller (status codes), the modules of its own package (cache, cstate); nothing else of symgen.
"""

from __future__ import annotations

import ctypes
import importlib.util
import os
import sys
import threading
from collections.abc import Callable, Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from ..controller import STATUS_CODES
from .cache import GeneratedFolderError, cached_library
from .cstate import fill, plain_state_structure, state_structure

__all__ = ["CModule", "load", "load_module", "plain_state_structure", "state_structure"]

DTYPES = {"double": np.float64, "float": np.float32}

STEP_INPUTS = ("q", "qd", "xbar_d", "xbar_d_dot", "xbar_d_ddot")


class CModule:
    """The generated C of one arm, with the functions of the generated NumPy module.

    `m`, `vm`, `g`, `tau`, `y`, `ybar`, `xbar`, `jbar`, `jbar_dot`, `kinematics` take arrays
    (any shape with the right number of entries) and return new arrays shaped as the NumPy
    module's (vectors (n,), matrices (rows, cols), a tuple for several outputs); `init()` gives
    the ctypes state with the robot file's defaults; `step(s, q, qd, xbar_d, xbar_d_dot,
    xbar_d_ddot)` returns (status, tau) and updates ``s`` like the C function.  `call(name,
    *arrays)` calls a C function by its C name and returns its outputs as a list.
    """

    def __init__(self, library: str | os.PathLike, metadata: Mapping[str, Any], handle: ctypes.CDLL | None = None,
                 compiled: bool = False) -> None:
        self.library = Path(library)
        self.compiled = compiled  # True when this load compiled the library (False: taken from the cache)
        self.metadata = metadata  # the <name>.json this library was checked against
        self.prefix, self.real = metadata["robot"], metadata["options"]["real"]
        self.N, self.TASK_DIM, self.P = metadata["n"], metadata["m"], metadata["p"]
        self.PARAMETERS = tuple(b["name"] for b in metadata.get("parameters", ()))
        for status, code in STATUS_CODES.items():
            setattr(self, status, code)
        self.dtype = DTYPES[self.real]
        self.lib = handle if handle is not None else ctypes.CDLL(str(library))
        self.State = state_structure(metadata["state"])
        self._calls = {name: self._function(name, spec) for name, spec in metadata["layout"].items()}
        for name, function in self._calls.items():
            setattr(self, name.lower(), function)  # the NumPy module's snake_case names
        self._init = self._symbol("init", None, [ctypes.POINTER(self.State)])
        self._step = self._symbol("step", ctypes.c_int, [ctypes.POINTER(self.State)] + [ctypes.c_void_p] * 6)
        self._check = (self._symbol("check", ctypes.c_int, [ctypes.POINTER(self.State)])
                       if _has_symbol(self.lib, f"{self.prefix}_check") else None)  # None: C older than BAD_CONFIG
        self._step_buffers = threading.local()

    def _symbol(self, name: str, restype: Any, argtypes: list) -> Any:
        """A function object of this CModule's own (issue 26, item 14: ``lib.name`` is one object per
        library, shared by every load of it, so a second load's State class broke the first)."""
        function = self.lib[f"{self.prefix}_{name}"]
        function.restype, function.argtypes = restype, argtypes
        return function

    def _buffers(self, sizes: list[int], shapes: list[tuple[int, ...]]) -> tuple[list, list, list]:
        """Input and output arrays of one function for one thread, with their C pointers."""
        ins = [np.zeros(size, self.dtype) for size in sizes]
        outs = [np.zeros(shape, self.dtype) for shape in shapes]
        return ins, outs, [ctypes.c_void_p(a.ctypes.data) for a in (*ins, *outs)]

    def _function(self, name: str, spec: Mapping[str, Any]) -> Callable[..., Any]:
        """The NumPy-module face of `<prefix>_<name>`.

        Inputs are copied into arrays allocated once per thread (whose C pointers are computed
        once: asking NumPy for a pointer costs more than copying a few numbers), the outputs
        are copied out, so a result is never overwritten by a later call or another thread."""
        labels = list(spec["inputs"])
        sizes = [int(np.prod(shape)) for shape in spec["inputs"].values()]
        shapes = [tuple(shape) for shape in spec["outputs"].values()]
        c_function = self._symbol(name, None, [ctypes.c_void_p] * (len(sizes) + len(shapes)))
        per_thread, single = threading.local(), len(shapes) == 1

        def call(*arrays: Any) -> Any:
            if len(arrays) != len(sizes):
                raise TypeError(f"{name.lower()}() takes {len(sizes)} arrays ({', '.join(labels)}), got {len(arrays)}")
            try:
                ins, outs, pointers = per_thread.buffers
            except AttributeError:
                ins, outs, pointers = per_thread.buffers = self._buffers(sizes, shapes)
            for buffer, value, label in zip(ins, arrays, labels):  # noqa: B905 (lengths checked above)
                fill(buffer, value, label, finite=True)
            c_function(*pointers)
            return outs[0].copy() if single else tuple(o.copy() for o in outs)

        call.__name__ = call.__qualname__ = name.lower()
        call.__doc__ = (f"{self.prefix}_{name}({', '.join(labels)}) -> "
                        + ", ".join(f"{o} {tuple(s)}" for o, s in spec["outputs"].items()))
        return call

    def call(self, name: str, *arrays: Any) -> list[np.ndarray]:
        """`<prefix>_<name>` (C name, e.g. "Jbar_dot"): its outputs as a list, shaped as the layout says."""
        result = self._calls[name](*arrays)
        return list(result) if isinstance(result, tuple) else [result]

    def init(self) -> ctypes.Structure:
        state = self.State()
        self._init(state)
        return state

    def check(self, s: ctypes.Structure) -> int:
        """`<prefix>_check`: OK, or BAD_CONFIG when ``s`` is not a valid configuration."""
        if self._check is None:
            raise GeneratedFolderError(f"{self.library}: no {self.prefix}_check (regenerate with `symgen generate`)")
        return int(self._check(s))

    def step(self, s: ctypes.Structure, q: Any, qd: Any, xbar_d: Any, xbar_d_dot: Any,
             xbar_d_ddot: Any) -> tuple[int, np.ndarray]:
        """One controller period, Eqs. (14)-(21): (status, tau); ``s`` is updated as by the C."""
        try:
            ins, outs, pointers = self._step_buffers.buffers
        except AttributeError:
            ins, outs, pointers = self._step_buffers.buffers = self._buffers([self.N] * 5, [(self.N,)])
        for buffer, value, label in zip(ins, (q, qd, xbar_d, xbar_d_dot, xbar_d_ddot), STEP_INPUTS):  # noqa: B905
            fill(buffer, value, label, finite=False)  # NaN/Inf: NONFINITE_INPUT, as the C says
        status = self._step(s, *pointers)
        return status, outs[0].copy()

    def __repr__(self) -> str:
        return f"<symgen.load {self.prefix} ({self.real}) from {self.library}>"


def _has_symbol(lib: ctypes.CDLL, name: str) -> bool:
    try:
        lib[name]
    except AttributeError:
        return False
    return True


# -- symgen.load ---------------------------------------------------------------------------------
def load(folder: str | os.PathLike, *, optimisation: str = "-O2") -> CModule:
    """The generated C of ``folder`` (a `symgen generate` output), compiled, cached and loaded.

    ``optimisation`` is the compiler's -O flag (part of the cache key)."""
    folder = Path(folder)
    if optimisation not in ("-O0", "-O1", "-O2", "-O3", "-Os"):
        raise ValueError(f"optimisation: expected one of -O0, -O1, -O2, -O3, -Os, got {optimisation!r}")
    meta, library, handle, compiled = cached_library(folder, optimisation)
    return CModule(library, meta, handle, compiled)


def load_module(path: Path, name: str) -> ModuleType:
    """Import a generated Python module from its file (replacing any module of that name)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules.pop(name, None)
    spec.loader.exec_module(module)
    return module
