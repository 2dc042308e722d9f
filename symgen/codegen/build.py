"""Build and load generated C: a shared library per C file, called with NumPy arrays.

One module for every user of the compiled C: verification (a fresh build in its temporary
folder, with gcc's -fstack-usage read back), `symgen.load` (the committed C of an output
folder, compiled once per user and cached by content hash), and the simulation.  The ctypes
views come from the C API as <name>.json records it (`layout`: each function's arrays,
`state`: the fields of `<name>_state`, see backends/c/config.py), not from a second,
hand-written copy of the header.

The cache (issue 16, item 5): `$XDG_CACHE_HOME/symgen` or `~/.cache/symgen`, created mode
0700.  The folder and every entry must be owned by the current user and not writable by
group or others; nothing is followed through a symbolic link (O_NOFOLLOW, checks on the
open descriptor); an entry is written to a temporary name and renamed into place, so a
concurrent or interrupted build never leaves half a library under the final name.

May import: errors, controller (status codes); nothing else of symgen.
"""

from __future__ import annotations

import ctypes
import errno
import hashlib
import importlib.util
import json
import os
import re
import secrets
import shutil
import stat
import sys
import tempfile
import threading
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from .. import interrupt
from ..controller import STATUS_CODES
from ..errors import GenerationError, HostEnvironmentError

WARNING_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")  # the firmware's
FLOAT_FLAGS = ("-Wdouble-promotion", "-Wfloat-conversion")
C_TYPES: dict[str, type] = {"double": ctypes.c_double, "float": ctypes.c_float, "int": ctypes.c_int,
                            "unsigned long": ctypes.c_ulong}
DTYPES = {"double": np.float64, "float": np.float32}
CACHE_VERSION = "1"  # bump when the build recipe changes: old entries are then never matched


class CompilerNotFoundError(HostEnvironmentError):
    """No C compiler on PATH (set CC)."""


class BuildError(GenerationError):
    """The generated C does not compile cleanly with the firmware warning flags."""


class GeneratedFolderError(GenerationError):
    """A folder of generated code is missing, incomplete, or not what its <name>.json describes."""


class CacheError(HostEnvironmentError):
    """The per-user build cache is not safe to use (owner, permissions, symbolic link)."""


# -- compiling -----------------------------------------------------------------------------------
def find_compiler() -> str:
    for candidate in (os.environ.get("CC"), "gcc", "clang", "cc"):
        if candidate and shutil.which(candidate):
            return candidate
    raise CompilerNotFoundError("no C compiler found (install gcc or clang, or set CC)")


def compile_flags(real: str, optimisation: str = "-O2") -> list[str]:
    """The firmware warning flags (plus the float ones for a float build), then a shared library."""
    return [*WARNING_FLAGS, *(FLOAT_FLAGS if real == "float" else ()), optimisation, "-fPIC", "-shared"]


@dataclass(frozen=True)
class Build:
    library: Path
    compiler: str  # the executable's name, as the metadata records it
    stack_bytes: dict[str, int]  # per function, from -fstack-usage (empty unless asked, or with clang)
    reduced: dict[str, str] = field(default_factory=dict)  # function -> the -O it was compiled at, below -O2


def compile_split(source: Path, library: Path, real: str, functions: Mapping[str, str], *,
                  stack_usage: bool = False) -> Build:
    """``source`` compiled as several translation units in parallel, linked into one ``library``.

    ``functions`` maps a function of the file (its C name) to the -O flag of its own translation
    unit (its text as written, after the header and <math.h>); the rest of the file is one unit at
    -O2.  Every unit gets the firmware warning flags, and the whole file is also checked by the
    front end as one unit (-fsyntax-only), so the file as written is what passes.  For huge
    straight-line functions, whose -O2 compile time grows as instructions x live values (register
    allocation: see docs/performance.md, "Large arms")."""
    compiler, workdir = find_compiler(), library.parent
    rest, units = split_functions(source.read_text(encoding="utf-8"), list(functions))
    header = f'#include "{source.stem}.h"\n\n#include <math.h>\n\n'
    jobs = [(source.name, "-O2", ["-fsyntax-only"])]
    for name, text in [(f"{source.stem}.rest", rest), *units.items()]:
        unit = workdir / f"{name}.c"
        unit.write_text(text if name.endswith(".rest") else header + text, encoding="utf-8")
        jobs.append((unit.name, functions.get(name, "-O2"), ["-c", "-o", f"{name}.o"]))
    usage = ["-fstack-usage"] if stack_usage else []

    def run(job: tuple[str, str, list[str]]) -> str:
        file, level, extra = job
        flags = [f for f in compile_flags(real, level) if f != "-shared"]
        result = interrupt.run([compiler, *flags, *(usage if "-c" in extra else []), *extra, file], cwd=workdir)
        return result.stderr.strip() if result.returncode != 0 else ""

    with ThreadPoolExecutor(max(1, min(len(jobs), os.cpu_count() or 1))) as pool:
        errors = [e for e in pool.map(run, jobs) if e]
    if errors:
        raise BuildError("the generated C does not compile cleanly:\n" + "\n".join(errors))
    objects = [f"{source.stem}.rest.o", *(f"{name}.o" for name in units)]
    result = interrupt.run([compiler, "-shared", "-o", str(library), *objects, "-lm"], cwd=workdir)
    if result.returncode != 0:
        raise BuildError(f"the generated C does not link:\n{result.stderr.strip()}")
    reduced = {name: level for name, level in functions.items() if level != "-O2"}
    stack = {f: b for f, b in read_stack_usage(workdir).items() if f not in reduced} if stack_usage else {}
    return Build(library, Path(compiler).name, stack, reduced)


def split_functions(text: str, names: list[str]) -> tuple[str, dict[str, str]]:
    """(the text without the named function definitions, {name: its definition as written}).

    A definition starts at `<type> <name>(` in column 0 and ends at the first `}` alone in column
    0 after it: the form the C template prints (bodies are indented)."""
    units = {}
    for name in names:
        start = re.search(rf"^\w[\w ]* {re.escape(name)}\(", text, re.M)
        end = text.find("\n}\n", start.end()) if start else -1
        if start is None or end < 0:
            raise BuildError(f"no definition of {name} in the generated C")
        units[name] = text[start.start():end + 3]
        text = text[:start.start()] + text[end + 3:]
    return text, units


def read_stack_usage(workdir: Path) -> dict[str, int]:
    """Bytes of stack per function from gcc's .su files (clang writes none: empty)."""
    usage = {}
    for su in sorted(workdir.glob("*.su")):
        for line in su.read_text().splitlines():
            location, size, _kind = line.rsplit("\t", 2)
            usage[location.rsplit(":", 1)[-1]] = int(size)
    return usage


def load_module(path: Path, name: str) -> ModuleType:
    """Import a generated Python module from its file (replacing any module of that name)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules.pop(name, None)
    spec.loader.exec_module(module)
    return module


# -- the ctypes view -----------------------------------------------------------------------------
def plain_state_structure(state: Mapping[str, Any]) -> type[ctypes.Structure]:
    """`<name>_state` from its recorded layout, as a plain ctypes structure.

    ``state`` is <name>.json's "state": {"struct": name, "fields": [{"name", "type", "length"}]}.
    """
    fields = []
    for f in state["fields"]:
        base = C_TYPES[f["type"]]
        fields.append((f["name"], base * int(f["length"]) if f["length"] is not None else base))
    return type(f"{state['struct']}_fields", (ctypes.Structure,), {"_fields_": fields})


def state_structure(state: Mapping[str, Any]) -> type[ctypes.Structure]:
    """`<name>_state` whose array fields read as NumPy arrays, as in the generated NumPy module.

    Reading ``s.phi`` gives a read-only copy (a history of ``s.phi`` values keeps each step's
    values; ``s.phi[0] = x`` raises instead of silently changing a copy); ``s.phi = values``
    writes the C memory (size checked).  Scalars read as Python numbers.
    """
    raw = plain_state_structure(state)
    arrays = {name: _array_field(name, raw.__dict__[name]) for name, ctype in raw._fields_
              if issubclass(ctype, ctypes.Array)}
    return type(state["struct"], (raw,), {**arrays, "__repr__": _state_repr})


def _array_field(name: str, field: Any) -> property:
    def view(self: ctypes.Structure) -> np.ndarray:
        return np.ctypeslib.as_array(field.__get__(self, type(self)))

    def get(self: ctypes.Structure) -> np.ndarray:
        values = view(self).copy()
        values.flags.writeable = False
        return values

    def put(self: ctypes.Structure, value: Any) -> None:
        target = view(self)
        values = np.asarray(value, dtype=target.dtype).ravel()
        if values.size != target.size:
            raise ValueError(f"{name}: expected {target.size} entries, got {values.size}")
        target[:] = values

    return property(get, put, doc=f"{name}: a read-only copy; assign an array to change the C state")


def _state_repr(self: ctypes.Structure) -> str:
    return f"{type(self).__name__}(" + ", ".join(f"{name}={getattr(self, name)!r}" for name, _ in self._fields_) + ")"


STEP_INPUTS = ("q", "qd", "xbar_d", "xbar_d_dot", "xbar_d_ddot")


def _fill(buffer: np.ndarray, value: Any, label: str) -> None:
    """Copy ``value`` (any shape with the right number of entries) into a flat buffer."""
    if type(value) is np.ndarray and value.shape == buffer.shape:  # the usual case, kept cheap
        buffer[:] = value
        return
    flat = np.asarray(value).ravel()
    if flat.size != buffer.size:
        raise ValueError(f"{label}: expected {buffer.size} entries, got {flat.size}")
    buffer[:] = flat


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
                       if hasattr(self.lib, f"{self.prefix}_check") else None)  # None: C older than BAD_CONFIG
        self._step_buffers = threading.local()

    def _symbol(self, name: str, restype: Any, argtypes: list) -> Any:
        function = getattr(self.lib, f"{self.prefix}_{name}")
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
                _fill(buffer, value, label)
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
            _fill(buffer, value, label)
        status = self._step(s, *pointers)
        return status, outs[0].copy()

    def __repr__(self) -> str:
        return f"<symgen.load {self.prefix} ({self.real}) from {self.library}>"


# -- symgen.load ---------------------------------------------------------------------------------
def cache_folder() -> Path:
    """`$XDG_CACHE_HOME/symgen` (an absolute XDG_CACHE_HOME only, as the XDG spec says), else ~/.cache/symgen."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    return (Path(base) if os.path.isabs(base) else Path.home() / ".cache") / "symgen"


def load(folder: str | os.PathLike, *, optimisation: str = "-O2") -> CModule:
    """The generated C of ``folder`` (a `symgen generate` output), compiled, cached and loaded.

    ``optimisation`` is the compiler's -O flag (part of the cache key)."""
    folder = Path(folder)
    if optimisation not in ("-O0", "-O1", "-O2", "-O3", "-Os"):
        raise ValueError(f"optimisation: expected one of -O0, -O1, -O2, -O3, -Os, got {optimisation!r}")
    meta, sources = _read_output_folder(folder)
    compiler = find_compiler()
    flags = compile_flags(meta["options"]["real"], optimisation)
    key = _cache_key(sources, shutil.which(compiler) or compiler, flags)
    entry = f"{meta['robot'][:64]}-{key[:32]}.so"
    directory = _open_cache()
    try:
        compiled = False
        fd = _open_entry(directory, entry)
        if fd is None:
            _build_entry(directory, entry, sources, meta["robot"], compiler, flags)
            compiled = True
            fd = _open_entry(directory, entry)
        handle = _dlopen(fd, cache_folder() / entry)
    finally:
        os.close(directory)
    return CModule(cache_folder() / entry, meta, handle, compiled)


def private_cache_folder(name: str) -> Path:
    """``cache_folder()/name``, created 0700; the cache folder and it must be owned by the user,
    not writable by others and not symbolic links (for generated code that will be imported)."""
    directory = _open_cache()
    try:
        try:
            os.mkdir(name, 0o700, dir_fd=directory)
        except FileExistsError:
            pass
        try:
            fd = os.open(name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW, dir_fd=directory)
        except OSError as exc:
            raise CacheError(f"{cache_folder() / name}: not a private folder ({exc.strerror}); refusing it") from None
        try:
            _check_owned(os.fstat(fd), cache_folder() / name, "the cache folder")
        finally:
            os.close(fd)
    finally:
        os.close(directory)
    return cache_folder() / name


def _read_output_folder(folder: Path) -> tuple[dict, dict[str, bytes]]:
    """<name>.json and the C files it lists, each checked against its recorded SHA-256."""
    if not folder.is_dir():
        raise GeneratedFolderError(f"{folder}: no such folder of generated code")
    candidates = [folder / f"{folder.name}.json"] if (folder / f"{folder.name}.json").is_file() else sorted(
        folder.glob("*.json"))
    if len(candidates) != 1:
        what = "no <name>.json" if not candidates else "several .json files"
        raise GeneratedFolderError(f"{folder}: {what}; not a symgen output folder")
    meta_path = candidates[0]
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise GeneratedFolderError(f"{meta_path}: not readable JSON ({exc})") from None
    missing = [key for key in ("robot", "n", "m", "p", "options", "layout", "state", "files")
               if not isinstance(meta, dict) or key not in meta]
    if missing:
        raise GeneratedFolderError(f"{meta_path}: no {', '.join(missing)} (not symgen metadata, or written by an "
                                "older symgen: regenerate with `symgen generate`)")
    name, files = meta["robot"], meta["files"]
    sources = {}
    for file in (f"{name}.c", f"{name}.h"):
        path = folder / file
        if file not in files:
            raise GeneratedFolderError(f"{meta_path}: lists no {file} (generated with --lang python?)")
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise GeneratedFolderError(f"{path}: cannot read it ({exc.strerror})") from None
        if hashlib.sha256(data).hexdigest() != files[file]:
            raise GeneratedFolderError(f"{path}: does not match {meta_path.name} (SHA-256 differs): "
                                    "edited after generation; regenerate or restore it")
        sources[file] = data
    return meta, sources


def _cache_key(sources: dict[str, bytes], compiler: str, flags: list[str]) -> str:
    digest = hashlib.sha256(f"symgen-load {CACHE_VERSION}\0{compiler}\0{' '.join(flags)}\0".encode())
    for name, data in sorted(sources.items()):
        digest.update(f"{name}\0{len(data)}\0".encode())
        digest.update(data)
    return digest.hexdigest()


def _check_owned(info: os.stat_result, path: Path, kind: str) -> None:
    if info.st_uid != os.getuid():
        raise CacheError(f"{path}: {kind} is owned by uid {info.st_uid}, not by you (uid {os.getuid()}); refusing it")
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise CacheError(f"{path}: {kind} is writable by group or others (mode {stat.S_IMODE(info.st_mode):o}); "
                         "refusing it")


def _open_cache() -> int:
    """A descriptor of the cache folder, created 0700 if absent, checked on the open descriptor."""
    root = cache_folder()
    try:
        root.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        try:
            os.mkdir(root, 0o700)
        except FileExistsError:
            pass
        fd = os.open(root, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
    except OSError as exc:
        if exc.errno in (errno.ELOOP, errno.ENOTDIR):
            raise CacheError(f"{root}: the cache folder is a symbolic link or not a folder; refusing it") from None
        raise CacheError(f"{root}: cannot use the cache folder ({exc.strerror})") from None
    try:
        _check_owned(os.fstat(fd), root, "the cache folder")
    except BaseException:
        os.close(fd)
        raise
    return fd


def _open_entry(directory: int, entry: str) -> int | None:
    """A descriptor of a cached library (None: not built yet), never through a symbolic link."""
    path = cache_folder() / entry
    try:
        fd = os.open(entry, os.O_RDONLY | os.O_NOFOLLOW, dir_fd=directory)
    except FileNotFoundError:
        return None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise CacheError(f"{path}: the cache entry is a symbolic link; refusing it") from None
        raise CacheError(f"{path}: cannot open the cache entry ({exc.strerror})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise CacheError(f"{path}: the cache entry is not a regular file; refusing it")
        _check_owned(info, path, "the cache entry")
    except BaseException:
        os.close(fd)
        raise
    return fd


def _build_entry(directory: int, entry: str, sources: dict[str, bytes], name: str, compiler: str,
                 flags: list[str]) -> None:
    """Compile the checked sources in a private folder, then rename the library into the cache."""
    with tempfile.TemporaryDirectory(prefix="symgen-load-") as tmp:
        for file, data in sources.items():
            Path(tmp, file).write_bytes(data)
        library = Path(tmp) / f"lib{name}.so"
        command = [compiler, *flags, "-o", str(library), f"{name}.c", "-lm"]
        result = interrupt.run(command, cwd=tmp)
        if result.returncode != 0:
            raise BuildError(f"{name}.c does not compile cleanly with {compiler}:\n{result.stderr.strip()}")
        data = library.read_bytes()
    partial = f".{entry}.{os.getpid()}-{secrets.token_hex(4)}.tmp"
    try:
        fd = os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o700, dir_fd=directory)
        with os.fdopen(fd, "wb") as out:
            out.write(data)
            out.flush()
            os.fsync(out.fileno())
        os.replace(partial, entry, src_dir_fd=directory, dst_dir_fd=directory)
    except OSError as exc:
        try:
            os.unlink(partial, dir_fd=directory)
        except OSError:
            pass
        raise CacheError(f"{cache_folder() / entry}: cannot write the cache entry ({exc.strerror})") from None


_LOADED: dict[tuple[int, int], tuple[ctypes.CDLL, int]] = {}  # (device, inode) -> handle, its descriptor


def _dlopen(fd: int, path: Path) -> ctypes.CDLL:
    """Load the library the checked descriptor refers to (on Linux through /proc/self/fd, so the
    file cannot be swapped between the checks and the load).  The descriptor of each loaded
    library stays open, as the library stays loaded: its /proc name is never reused."""
    info = os.fstat(fd)
    key = (info.st_dev, info.st_ino)
    if key in _LOADED:
        os.close(fd)
        return _LOADED[key][0]
    proc = f"/proc/self/fd/{fd}"
    try:
        handle = ctypes.CDLL(proc if os.path.exists(proc) else str(path))
    except OSError as exc:
        os.close(fd)
        raise CacheError(f"{path}: cannot load the cached library ({exc}); delete it to rebuild") from None
    _LOADED[key] = (handle, fd)
    return handle
