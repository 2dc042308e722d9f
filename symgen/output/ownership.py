"""Which files of a folder are symgen's: its metadata files recognised, the files each lists, and the
plan of replacing one robot's output (`OutputFolderError` when it would touch anything else).

A utility. May import: errors and its own package (folder); nothing else of symgen.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from ..errors import printable
from .folder import OutputFolderError, _describe

JOURNAL = ".symgen-journal"
STAGING = re.compile(r"\.symgen-([0-9a-f]{16})-(.+)")
LEGACY_SUFFIXES = (".h", ".c", ".py", ".json")  # the files of an output whose metadata has no "files"
LANGUAGE_SUFFIXES = {"c": (".h", ".c"), "python": (".py",)}
MAX_METADATA_BYTES = 64 << 20  # a larger *.json is not symgen's; do not read it
IGNORED_WHEN_EMPTY = {"lost+found"}  # the root of a freshly made file system counts as empty


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _plain_name(name: object) -> bool:
    return isinstance(name, str) and name not in ("", ".", "..") and "/" not in name and "\0" not in name


def _metadata(folder: Path, name: str) -> dict | None:
    """``folder/name`` as symgen metadata, or None when it is not symgen's."""
    path = folder / name
    try:
        info = path.lstat()
        if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_METADATA_BYTES:
            return None
        data = json.loads(path.read_bytes())
    except (OSError, ValueError):
        return None
    if (isinstance(data, dict) and isinstance(data.get("generator"), str) and data["generator"].startswith("symgen")
            and data.get("robot") == name[:-len(".json")]):
        return data
    return None


def outputs_in(folder: Path, present: Iterable[str] | None = None) -> dict[str, dict]:
    """The symgen metadata files of ``folder`` (``present``: its entries, when already listed), by
    name.  A dotfile (a staging file, the journal) is never one; nor is any other JSON."""
    names = os.listdir(folder) if present is None else present
    return {n: data for n in sorted(names) if n.endswith(".json") and not n.startswith(".")
            and (data := _metadata(folder, n))}


def _owned(name: str, data: dict, present: set[str]) -> dict[str, str | None]:
    """The files of one earlier output: name -> the SHA-256 its metadata records (None: not recorded)."""
    robot = name[:-len(".json")]
    listed = data.get("files")
    if isinstance(listed, dict):
        owned = {k: (v.lower() if isinstance(v, str) else None) for k, v in listed.items() if _plain_name(k)}
    else:  # before "files": the languages of its options say which of the four it wrote
        languages = (data.get("options") or {}).get("languages") if isinstance(data.get("options"), dict) else None
        suffixes = LEGACY_SUFFIXES if not isinstance(languages, list) else tuple(
            s for lang in languages if isinstance(lang, str) for s in LANGUAGE_SUFFIXES.get(lang, ()))
        owned = {robot + suffix: None for suffix in suffixes if robot + suffix in present}
    owned[name] = None
    return owned


@dataclass
class _Plan:
    folder: Path
    robot: str
    renames: list[str]  # new file names
    remove: dict[str, str | None]  # old symgen files the new output lacks -> recorded SHA-256
    kept: list[str]


def _kind(path: Path) -> str:
    mode = path.lstat().st_mode
    return "a symbolic link" if stat.S_ISLNK(mode) else "a folder" if stat.S_ISDIR(mode) else "not a regular file"


def _plan(folder: Path, robot: str, names: Iterable[str], journal_pending: bool = False) -> _Plan:
    """What replacing ``robot``'s output in ``folder`` by ``names`` does; `OutputFolderError` if it
    would touch anything symgen did not write."""
    where = _describe(folder)
    present = set(os.listdir(folder))
    ours = {n for n in present if n == JOURNAL or STAGING.fullmatch(n)}
    outputs = outputs_in(folder, present)
    owned_by: dict[str, str] = {}
    for meta_name, data in outputs.items():
        for owned in _owned(meta_name, data, present):
            owned_by.setdefault(owned, meta_name)
    others = present - ours - IGNORED_WHEN_EMPTY
    if not outputs and others and not journal_pending:
        why = "it is a git checkout (it holds .git)" if ".git" in present else (
            f"it holds {len(others)} file{'s' if len(others) > 1 else ''} and no symgen output "
            f"(no <robot>.json written by symgen)")
        raise OutputFolderError(printable(f"{where}: refusing to write the output there: {why}; "
                                      f"choose an empty or new folder"))
    mine = f"{robot}.json"
    previous = _owned(mine, outputs[mine], present) if mine in outputs else {}
    new = sorted(names)
    for name in new:
        if name not in present or journal_pending:
            continue
        if name not in previous:
            owner = f"{owned_by[name]} lists it" if name in owned_by else (
                f"{mine} does not list it" if mine in outputs else f"there is no {mine}")
            raise OutputFolderError(printable(f"{folder / name}: exists and is not symgen's output of {robot} "
                                          f"({owner}); move it away or choose another folder"))
        if not stat.S_ISREG((folder / name).lstat().st_mode):
            raise OutputFolderError(printable(f"{folder / name}: is {_kind(folder / name)}, not a file symgen "
                                          f"wrote; move it away or choose another folder"))
    remove, kept = {}, []
    for name, digest in sorted(previous.items()):
        path = folder / name
        if name in new or name not in present or not stat.S_ISREG(path.lstat().st_mode):
            continue
        if digest is not None and _sha256(path) != digest:
            kept.append(name)  # edited since symgen wrote it
        else:
            remove[name] = digest
    return _Plan(folder, robot, new, remove, kept)
