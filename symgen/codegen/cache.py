"""The per-user cache of compiled libraries behind `symgen.load`, and the output folder it reads.

`cached_library` reads an output folder (<name>.json and the C files it lists, each checked
against its recorded SHA-256), keys the cache by content hash, compiler and flags, compiles
a missing entry (compile.py) and loads it.

The cache (issue 16, item 5): `$XDG_CACHE_HOME/symgen` or `~/.cache/symgen`, created mode
0700.  The folder and every entry must be owned by the current user and not writable by
group or others; nothing is followed through a symbolic link (O_NOFOLLOW, checks on the
open descriptor); an entry is written to a temporary name and renamed into place, so a
concurrent or interrupted build never leaves half a library under the final name.  A hit marks
the entry used, a build prunes the least recently used entries (cache_prune.py).

May import: errors, interrupt, output (the folder lock and metadata test), the modules of its own package (compile,
layout_check, cache_prune); nothing else of symgen.
"""

from __future__ import annotations

import ctypes
import errno
import hashlib
import json
import os
import secrets
import shutil
import stat
import threading
from pathlib import Path

from .. import interrupt
from ..errors import GenerationError, HostEnvironmentError, printable
from ..output import outputs_in, settled
from .cache_prune import mark_used, max_bytes, prune
from .compile import compile_flags, compile_library, find_compiler
from .layout_check import layout_problem, name_problem

CACHE_VERSION = "2"  # bump when the build recipe changes: old entries are then never matched


class GeneratedFolderError(GenerationError):
    """A folder of generated code is missing, incomplete, or not what its <name>.json describes.
    The message is one printable line (a folder name may hold a line break or an escape sequence)."""

    def __init__(self, message: str) -> None:
        super().__init__(printable(message))


class CacheError(HostEnvironmentError):
    """The per-user build cache is not safe to use (owner, permissions, symbolic link); one printable line."""

    def __init__(self, message: str) -> None:
        super().__init__(printable(message))


def cache_folder() -> Path:
    """`$XDG_CACHE_HOME/symgen` (an absolute XDG_CACHE_HOME only, as the XDG spec says), else ~/.cache/symgen."""
    base = os.environ.get("XDG_CACHE_HOME", "")
    return (Path(base) if os.path.isabs(base) else Path.home() / ".cache") / "symgen"


def cached_library(folder: Path, optimisation: str) -> tuple[dict, Path, ctypes.CDLL, bool]:
    """The C of ``folder`` compiled at ``optimisation``, loaded from the cache (built into it first
    when absent): (<name>.json, the cache entry, the loaded library, whether this call compiled it)."""
    meta, sources = _read_output_folder(folder)
    max_bytes()  # a malformed SYMGEN_CACHE_MAX_MB is refused before anything is built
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
            if fd is None:
                raise CacheError(f"{cache_folder() / entry}: the cache entry changed while it was built "
                                 "(another symgen.load?); try again")
            prune(str(cache_folder()), keep=entry)
        else:
            mark_used(fd)
        handle = _dlopen(fd, cache_folder() / entry)
    finally:
        os.close(directory)
    return meta, cache_folder() / entry, handle, compiled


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
            check_owned(os.fstat(fd), cache_folder() / name, "the cache folder")
        finally:
            os.close(fd)
    finally:
        os.close(directory)
    return cache_folder() / name


def _read_output_folder(folder: Path) -> tuple[dict, dict[str, bytes]]:
    """<name>.json and the C files it lists, each checked against its recorded SHA-256.  Read
    with the folder locked against a concurrent `symgen generate`'s commit, after completing one
    that a kill cut short (`output.settled`, under its rules for a journal found on disk)."""
    if not folder.is_dir():
        raise GeneratedFolderError(f"{folder}: no such folder of generated code")
    try:
        with settled(folder):
            meta_path, meta, sources = _read_settled(folder)
    except HostEnvironmentError as exc:  # a journal that does not fit the folder, or cannot be completed
        raise GeneratedFolderError(str(exc)) from None
    except OSError as exc:  # the folder itself cannot be listed
        raise GeneratedFolderError(f"{folder}: cannot read it ({exc.strerror})") from None
    problem = layout_problem(meta, sources[f"{meta['robot']}.h"].decode("utf-8", "replace"))
    if problem:
        raise GeneratedFolderError(f"{meta_path}: {problem}; edited after generation? Regenerate it")
    return meta, sources


def _metadata_path(folder: Path) -> Path:
    """The folder's metadata: ``<folder name>.json``, else the only symgen metadata there, else the
    only JSON file there (read for a precise message).  Dotfiles (such as a run's staging files) are
    never metadata, and neither is the user's other JSON beside an output."""
    if (folder / f"{folder.name}.json").is_file():
        return folder / f"{folder.name}.json"
    outputs = outputs_in(folder)
    if len(outputs) > 1:
        raise GeneratedFolderError(f"{folder}: holds the output of {len(outputs)} robots "
                                   f"({', '.join(n[:-5] for n in list(outputs)[:3])}); symgen.load needs a folder "
                                   "named after one of them, or one output per folder")
    if outputs:
        return folder / next(iter(outputs))
    others = sorted(n for n in os.listdir(folder) if n.endswith(".json") and not n.startswith("."))
    if len(others) == 1:
        return folder / others[0]
    if not others:
        raise GeneratedFolderError(f"{folder}: no <name>.json; not a symgen output folder")
    raise GeneratedFolderError(f"{folder}: no <name>.json written by symgen ({', '.join(others[:3])}"
                               f"{', ...' if len(others) > 3 else ''} are not symgen metadata); not a symgen "
                               "output folder")


def _read_settled(folder: Path) -> tuple[Path, dict, dict[str, bytes]]:
    meta_path = _metadata_path(folder)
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
    if name_problem(name) or not isinstance(files, dict):  # before the name makes a path (issue 26, item 15)
        raise GeneratedFolderError(f"{meta_path}: {name_problem(name) or 'files: expected a mapping'}; "
                                   "not what symgen writes")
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
    return meta_path, meta, sources


def _cache_key(sources: dict[str, bytes], compiler: str, flags: list[str]) -> str:
    digest = hashlib.sha256(f"symgen-load {CACHE_VERSION}\0{compiler}\0{' '.join(flags)}\0".encode())
    for name, data in sorted(sources.items()):
        digest.update(f"{name}\0{len(data)}\0".encode())
        digest.update(data)
    return digest.hexdigest()


def check_owned(info: os.stat_result, path: Path | str, kind: str, error: type[Exception] = CacheError) -> None:
    """Refuse (``error``) what ``info`` describes unless it is the user's and not writable by group or others."""
    if info.st_uid != os.getuid():
        raise error(f"{path}: {kind} is owned by uid {info.st_uid}, not by you (uid {os.getuid()}); refusing it")
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise error(f"{path}: {kind} is writable by group or others (mode {stat.S_IMODE(info.st_mode):o}); "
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
        check_owned(os.fstat(fd), root, "the cache folder")
    except BaseException:
        os.close(fd)
        raise
    return fd


def _open_entry(directory: int, entry: str) -> int | None:
    """A descriptor of a cached library, never through a symbolic link, whose size and SHA-256 are
    those its `.sha256` record says (issue 26, item 16: a truncated library gave SIGBUS in dlopen).
    None: not built yet, or not what was built (truncated, edited, no record): build it again."""
    fd = open_owned(directory, entry, cache_folder() / entry, "the cache entry")
    if fd is None:
        return None
    record = open_owned(directory, entry + RECORD, cache_folder() / (entry + RECORD), "the cache record")
    try:
        if record is not None and os.read(record, 200).decode("ascii", "replace") == _record(_read_all(fd)):
            return fd
    finally:
        if record is not None:
            os.close(record)
    os.close(fd)
    return None


RECORD = ".sha256"  # beside each entry: "<size> <sha256>\n" of the library as built


def _record(data: bytes) -> str:
    return f"{len(data)} {hashlib.sha256(data).hexdigest()}\n"


def _read_all(fd: int) -> bytes:
    """The whole file open as ``fd`` (from offset 0, without moving the descriptor's offset)."""
    chunks, offset = [], 0
    while chunk := os.pread(fd, 1 << 20, offset):
        chunks.append(chunk)
        offset += len(chunk)
    return b"".join(chunks)


def open_owned(directory: int, name: str, path: Path | str, kind: str, error: type[Exception] = CacheError,
               flags: int = 0) -> int | None:
    """A descriptor of the regular file ``name`` in the folder open as ``directory`` (None: absent),
    never through a symbolic link, owned by the user and not writable by others (else ``error``,
    the file named ``path`` and ``kind`` in the message); ``flags`` are added to the open's."""
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | flags, dir_fd=directory)
    except FileNotFoundError:
        return None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise error(f"{path}: {kind} is a symbolic link; refusing it") from None
        raise error(f"{path}: cannot open {kind} ({exc.strerror})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise error(f"{path}: {kind} is not a regular file; refusing it")
        check_owned(info, path, kind, error)
    except BaseException:
        os.close(fd)
        raise
    return fd


def _build_entry(directory: int, entry: str, sources: dict[str, bytes], name: str, compiler: str,
                 flags: list[str]) -> None:
    """Compile the checked sources in a private folder, then rename the library into the cache."""
    with interrupt.scratch_folder("symgen-load-") as tmp:
        for file, data in sources.items():
            (tmp / file).write_bytes(data)
        library = tmp / f"lib{name}.so"
        compile_library(compiler, flags, tmp / f"{name}.c", library)
        data = library.read_bytes()
    _write_atomically(directory, entry, data)  # the library first: a reader between the two renames rebuilds
    _write_atomically(directory, entry + RECORD, _record(data).encode("ascii"))


def _write_atomically(directory: int, name: str, data: bytes) -> None:
    partial = f".{name}.{os.getpid()}-{secrets.token_hex(4)}.tmp"
    try:
        fd = os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o700, dir_fd=directory)
        with os.fdopen(fd, "wb") as out:
            out.write(data)
            out.flush()
            os.fsync(out.fileno())
        os.replace(partial, name, src_dir_fd=directory, dst_dir_fd=directory)
    except OSError as exc:
        try:
            os.unlink(partial, dir_fd=directory)
        except OSError:
            pass
        raise CacheError(f"{cache_folder() / name}: cannot write the cache entry ({exc.strerror})") from None


_LOADED: dict[tuple[int, int], tuple[ctypes.CDLL, int]] = {}  # (device, inode) -> handle, its descriptor
_LOADED_LOCK = threading.Lock()  # threads that each load (issue 26, item 14)


def _dlopen(fd: int, path: Path) -> ctypes.CDLL:
    """Load the library the checked descriptor refers to (on Linux through /proc/self/fd, so the
    file cannot be swapped between the checks and the load).  The descriptor of each loaded
    library stays open, as the library stays loaded: its /proc name is never reused."""
    with _LOADED_LOCK:
        return _dlopen_locked(fd, path)


def _dlopen_locked(fd: int, path: Path) -> ctypes.CDLL:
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
