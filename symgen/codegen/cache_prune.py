"""The per-user cache kept bounded: the least recently used entries go first.

The cache (`cache.cache_folder`) grows by an entry whenever new code is compiled (`symgen.load`: a
library, ``<name>-<32 hex>.so`` with its ``.sha256`` record) or a controller is generated for a
simulation (``generated/<name>-<16 hex>-<12 hex>/``, one per controller and per symgen source, so
every upgrade adds one per arm).  Nothing ever reads an old entry again, so after each new entry
`prune` deletes the least recently used ones until the cache holds at most `max_bytes` (the
environment's ``SYMGEN_CACHE_MAX_MB``, default `DEFAULT_MAX_MB`; 0 keeps only recent entries).
A use is the entry's modification time: a cache hit marks it (`mark_used`).

What it may delete, and nothing else: a regular file or a folder of the user's whose name has the
shape of an entry, not a symbolic link, last used more than `RECENT_SECONDS` ago (an entry in
use by another process, or being written, is newer than that), and the partial files of an
interrupted write (``.<entry>.<pid>-<hex>.tmp``) older than that, and what a delete cut short left
(`TRASH`).  A user's own files in the cache
folder are never touched.  A file that cannot be deleted is left as it is (the next prune tries
again): pruning never fails the job that triggered it.

May import: errors, the modules of its own package (cache).
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
import stat
import time
from dataclasses import dataclass

from ..errors import HostEnvironmentError

DEFAULT_MAX_MB = 512
RECENT_SECONDS = 3600.0
MAX_MB_VARIABLE = "SYMGEN_CACHE_MAX_MB"
# what `cache.cached_library` and `simulation.controllers.cache_entry` name their entries
LIBRARY = re.compile(r"[a-z][a-z0-9_]{0,63}-[0-9a-f]{32}\.so")
RECORD_SUFFIX = ".sha256"
GENERATED = re.compile(r"[a-z][a-z0-9_]{0,63}-[0-9a-f]{16}(-[0-9a-f]{12})?")
PARTIAL = re.compile(r"\..+\.[0-9]+-[0-9a-f]{8}\.tmp")
# a generated folder is renamed to this before its files go, so that a delete cut short (Ctrl-C, a
# kill) leaves no half entry under the entry's name: only this, which the next prune removes
TRASH = re.compile(r"\.pruned-" + GENERATED.pattern + r"\.[0-9]+-[0-9a-f]{8}")


@dataclass(frozen=True)
class Entry:
    """One cache entry: its name in its folder, the folder's path, bytes on disk and last use."""

    folder: str
    name: str
    size: int
    used: float
    is_folder: bool


def max_bytes() -> int:
    """The bound from ``SYMGEN_CACHE_MAX_MB`` (a whole number of MiB), else `DEFAULT_MAX_MB`."""
    text = os.environ.get(MAX_MB_VARIABLE, "").strip()
    if not text:
        return DEFAULT_MAX_MB << 20
    if not text.isascii() or not text.isdigit() or len(text) > 9:
        raise HostEnvironmentError(f"{MAX_MB_VARIABLE}: expected a whole number of MiB (0 or more), "
                                   f"got {text[:40]!r}")
    return int(text) << 20


def mark_used(entry: int | str) -> None:
    """Mark the entry (a descriptor of a library, or a generated folder's path) used now: its
    modification time; its content is not changed."""
    try:
        os.utime(entry)
    except OSError:
        pass  # a cache the user made read-only still serves; its entries then age from their build


def prune(root: str, keep: str = "") -> list[str]:
    """Delete the least recently used entries of the cache folder ``root`` (libraries at its top,
    generated controllers in ``generated/``) until it holds at most `max_bytes`; never ``keep`` (an
    entry's path relative to ``root``) nor an entry used in the last `RECENT_SECONDS`.  Returns the
    relative paths it deleted, oldest first."""
    limit, now = max_bytes(), time.time()
    entries = _entries(root, now) + _entries(os.path.join(root, "generated"), now)
    total = sum(e.size for e in entries)
    deleted = []
    for entry in sorted(entries, key=lambda e: (e.used, e.folder, e.name)):
        relative = os.path.relpath(os.path.join(entry.folder, entry.name), root)
        if total <= limit:
            break
        if relative == keep or now - entry.used < RECENT_SECONDS or not _delete(entry):
            continue
        total -= entry.size
        deleted.append(relative)
    return deleted


def _entries(folder: str, now: float) -> list[Entry]:
    """The entries in ``folder`` (none when it is absent); stale partial files are deleted here."""
    try:
        listing = list(os.scandir(folder))
    except OSError:
        return []
    entries = []
    for item in listing:
        try:
            info = item.stat(follow_symlinks=False)
        except OSError:
            continue
        if info.st_uid != os.getuid():
            continue
        if stat.S_ISREG(info.st_mode) and PARTIAL.fullmatch(item.name) and now - info.st_mtime > RECENT_SECONDS:
            _unlink(folder, item.name)
        elif stat.S_ISREG(info.st_mode) and LIBRARY.fullmatch(item.name):
            record = _regular_size(folder, item.name + RECORD_SUFFIX)
            entries.append(Entry(folder, item.name, info.st_size + record, info.st_mtime, False))
        elif stat.S_ISDIR(info.st_mode) and TRASH.fullmatch(item.name):
            shutil.rmtree(item.path, ignore_errors=True)
        elif stat.S_ISDIR(info.st_mode) and GENERATED.fullmatch(item.name):
            entries.append(Entry(folder, item.name, _folder_size(item.path), info.st_mtime, True))
    return entries


def _regular_size(folder: str, name: str) -> int:
    try:
        info = os.lstat(os.path.join(folder, name))
    except OSError:
        return 0
    return info.st_size if stat.S_ISREG(info.st_mode) else 0


def _folder_size(path: str) -> int:
    """Bytes of the regular files below ``path``, symbolic links not followed."""
    size, stack = 0, [path]
    while stack:
        try:
            listing = list(os.scandir(stack.pop()))
        except OSError:
            continue
        for item in listing:
            try:
                info = item.stat(follow_symlinks=False)
            except OSError:
                continue
            if stat.S_ISDIR(info.st_mode):
                stack.append(item.path)
            elif stat.S_ISREG(info.st_mode):
                size += info.st_size
    return size


def _delete(entry: Entry) -> bool:
    """Delete one entry: a library and its record (either alone is rebuilt, never loaded), or a
    generated folder, renamed to `TRASH` first and then removed by `shutil.rmtree`, which on this
    platform works through descriptors and never follows a symbolic link."""
    if not entry.is_folder:
        removed = _unlink(entry.folder, entry.name)
        _unlink(entry.folder, entry.name + RECORD_SUFFIX)
        return removed
    trash = os.path.join(entry.folder, f".pruned-{entry.name}.{os.getpid()}-{secrets.token_hex(4)}")
    try:
        os.rename(os.path.join(entry.folder, entry.name), trash)
    except OSError:
        return False
    shutil.rmtree(trash, ignore_errors=True)  # what is left of it, the next prune removes
    return True


def _unlink(folder: str, name: str) -> bool:
    try:
        os.unlink(os.path.join(folder, name))
    except FileNotFoundError:
        return True
    except OSError:
        return False
    return True
