"""Recovery: an earlier run's commit journal read, checked against the folder and rolled forward;
dead runs' staging files removed; `settle` and `settled` for readers of an output folder.

A utility. May import: errors, interrupt and its own package (folder, ownership); nothing else of symgen.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import stat
from collections.abc import Iterable, Iterator
from pathlib import Path

from .. import interrupt
from ..errors import HostEnvironmentError, printable
from .folder import OutputFolderError, _fsync_folder, _lock, _open_folder, _sigint_deferred
from .ownership import IGNORED_WHEN_EMPTY, JOURNAL, STAGING, _metadata, _owned, _plain_name, _sha256, outputs_in


class JournalRefusedError(OutputFolderError):
    """A ``.symgen-journal`` that applying could touch what symgen did not write; nothing was applied."""


def _read_journal(folder: Path) -> dict | None:
    path = folder / JOURNAL
    try:
        info = path.lstat()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise HostEnvironmentError(printable(f"{path}: cannot read the commit journal ({exc.strerror})")) from None
    try:
        data = json.loads(path.read_bytes()) if stat.S_ISREG(info.st_mode) else None
        token, renames, remove = data["token"], data["rename"], data["remove"]
        valid = (isinstance(token, str) and re.fullmatch(r"[0-9a-f]{16}", token) and isinstance(renames, list)
                 and all(_plain_name(n) for n in renames) and isinstance(remove, dict)
                 and all(_plain_name(n) for n in remove) and _plain_name(data.get("robot")))
    except (OSError, ValueError, KeyError, TypeError):
        valid = False
    if not valid:
        raise JournalRefusedError(printable(f"{path}: not a commit journal symgen writes; not applied: inspect the "
                                       f"folder and remove it"))
    return data


def _staged(folder: Path, token: str, name: str) -> bool:
    """Whether the staging file of ``name`` exists: a regular file of this user's (a run of another
    user, or a symbolic link, is never renamed onto an output name)."""
    try:
        info = (folder / f".symgen-{token}-{name}").lstat()
    except FileNotFoundError:
        return False
    return stat.S_ISREG(info.st_mode) and info.st_uid == os.getuid()


def _journal_problem(folder: Path, journal: dict) -> str | None:
    """Why applying ``journal`` could touch what symgen did not write (None: it cannot).  It must be
    this user's, in a folder that passes the test a run for the journal's robot passes (symgen
    output, or nothing but what the journal itself renamed), and each rename whose staging file
    exists must land on an absent name or on a file the robot's metadata lists."""
    robot, token = journal["robot"], journal["token"]
    if (folder / JOURNAL).lstat().st_uid != os.getuid():
        return "it is another user's"
    present = set(os.listdir(folder))
    outputs = outputs_in(folder, present)
    owned = {name for meta_name, data in outputs.items() for name in _owned(meta_name, data, present)}
    pending = {name for name in journal["rename"] if _staged(folder, token, name)}
    renamed = set(journal["rename"]) - pending  # renamed before the interruption
    others = present - {n for n in present if n == JOURNAL or STAGING.fullmatch(n)} - IGNORED_WHEN_EMPTY \
        - owned - renamed
    if not outputs and others:
        return ("the folder is a git checkout (it holds .git)" if ".git" in present else
                f"the folder holds {len(others)} file{'s' if len(others) > 1 else ''} and no symgen output")
    mine = f"{robot}.json"
    listed = set(_owned(mine, outputs[mine], present)) if mine in outputs else set()
    for name in sorted(pending & present):
        if name not in listed or not stat.S_ISREG((folder / name).lstat().st_mode):
            return f"it would replace {name}, which {mine} does not list"
    return None


def _refuse_unfit(folder: Path, journal: dict) -> None:
    problem = _journal_problem(folder, journal)
    if problem:
        raise JournalRefusedError(printable(f"{folder / JOURNAL}: a commit journal that does not fit the folder "
                                       f"({problem}); not applied: remove it if no symgen run was cut short "
                                       f"here"))


def _removable(folder: Path, name: str, digest: object, metadata: dict | None) -> bool:
    """A journal's removal is applied only to a file that ``metadata`` (the robot's, before the
    renames) lists with the journal's SHA-256, and that still has it: never by name alone."""
    path = folder / name
    listed = metadata.get("files") if metadata else None
    if not (isinstance(digest, str) and isinstance(listed, dict) and listed.get(name) == digest):
        return False
    try:
        return stat.S_ISREG(path.lstat().st_mode) and _sha256(path) == digest
    except FileNotFoundError:
        return False


def _roll_forward(folder: Path, fd: int, journal: dict) -> None:
    """Finish a committed run in its order (the removals, then each staged file onto its name,
    the metadata last), under the rules of `_journal_problem` and `_removable`; unlink the journal."""
    _refuse_unfit(folder, journal)
    robot, token = journal["robot"], journal["token"]
    metadata = _metadata(folder, f"{robot}.json")
    for name, digest in journal["remove"].items():
        if name not in journal["rename"] and _removable(folder, name, digest, metadata):
            with contextlib.suppress(FileNotFoundError):
                (folder / name).unlink()
    for name in _commit_order(journal["rename"], robot):
        if _staged(folder, token, name):
            os.replace(folder / f".symgen-{token}-{name}", folder / name)
    _fsync_folder(fd)
    (folder / JOURNAL).unlink()
    _fsync_folder(fd)


def _commit_order(names: Iterable[str], robot: str) -> list[str]:
    """The renames with the metadata last: until it is renamed, the old metadata still lists the
    old files (what a roll forward checks its removals against)."""
    return sorted(names, key=lambda name: (name == f"{robot}.json", name))


def _remove_litter(folder: Path, accepted: bool = False) -> None:
    """Staging files of runs that are gone: with the folder locked no live run can own one (a PID
    would not say so: containers reuse PIDs).  Only in a folder that holds symgen output, or that
    a run has just ``accepted`` (`_plan` passed: absent, empty but for symgen's names, or symgen's)."""
    present = os.listdir(folder)
    if not accepted and not outputs_in(folder, present):
        return
    for name in present:
        if STAGING.fullmatch(name) and stat.S_ISREG((folder / name).lstat().st_mode):
            with contextlib.suppress(FileNotFoundError):
                (folder / name).unlink()


def _recover(folder: Path, fd: int, locked: bool) -> bool:
    """Complete an interrupted commit (True if there was one), then remove dead runs' staging files."""
    journal = _read_journal(folder)
    if journal is not None:
        _roll_forward(folder, fd, journal)
    if locked:  # else another run may be staging right now
        _remove_litter(folder)
    return journal is not None


def settle(directory: str | Path) -> bool:
    """Complete an interrupted commit in ``directory`` (for readers that find ``.symgen-journal``);
    True if there was one.  `JournalRefusedError` when the journal does not fit the folder."""
    folder = Path(directory)
    fd = _open_folder(folder, create=False)
    if fd is None:
        return False
    try:
        return _recover(folder, fd, _lock(fd))
    finally:
        os.close(fd)


@contextlib.contextmanager
def settled(directory: str | Path) -> Iterator[bool]:
    """``directory`` locked against commits for the block (a reader sees one whole output, never a
    commit half done), with an interrupted commit completed first; yields whether there was one.
    Raises `JournalRefusedError`, or `HostEnvironmentError` when the commit cannot be completed (an OS
    error, e.g. a read-only folder).  A missing folder yields False (the reader reports it)."""
    folder = Path(directory)
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        yield False
        return
    try:
        locked = _lock(fd)
        try:
            with interrupt.critical(None), _sigint_deferred() as pending:
                recovered = _recover(folder, fd, locked)
        except OSError as exc:
            raise HostEnvironmentError(printable(
                f"{folder}: a symgen generate into it was cut short while committing, and completing its "
                f"commit failed ({exc.strerror}); run symgen generate -o {folder} again")) from None
        if pending:
            raise KeyboardInterrupt
        yield recovered
    finally:
        os.close(fd)  # releases the lock
