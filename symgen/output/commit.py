"""The write itself, the protocol's steps in the package's docstring in order (step 1 through
`journal`): every new file staged, the journal staged, the commit; `replace_output`, and
`check_output` that refuses a folder early.

A utility. May import: errors, interrupt, jsontext and its own package (folder, ownership, journal);
nothing else of symgen.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from .. import interrupt, jsontext
from ..errors import HostEnvironmentError, printable
from .folder import _describe, _fsync_folder, _lock, _open_folder, _sigint_deferred
from .journal import _commit_order, _read_journal, _recover, _refuse_unfit, _remove_litter
from .ownership import JOURNAL, LANGUAGE_SUFFIXES, STAGING, _plain_name, _Plan, _plan


class OutputInterrupted(KeyboardInterrupt):
    """SIGINT during the write; the message says which output the folder now holds."""


@dataclass
class WriteResult:
    written: list[str]
    removed: list[str] = field(default_factory=list)
    kept: list[str] = field(default_factory=list)  # listed by the old metadata, edited since: left alone


def _fault(step: str) -> None:
    """Called after every step of the protocol; tests replace it to interrupt there."""


def _stage(folder: Path, token: str, name: str, data: bytes, staged: list[Path]) -> None:
    path = folder / f".symgen-{token}-{name}"
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o666)
    staged.append(path)
    try:
        with contextlib.suppress(FileNotFoundError):
            old = (folder / name).lstat()
            if stat.S_ISREG(old.st_mode):
                os.fchmod(fd, stat.S_IMODE(old.st_mode))  # a replaced file keeps its mode
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    finally:
        os.close(fd)


def _commit(plan: _Plan, fd: int, token: str, journal_tmp: Path) -> None:
    folder = plan.folder
    os.replace(journal_tmp, folder / JOURNAL)
    _fsync_folder(fd)
    _fault("commit")
    for name in plan.remove:  # first, while the old metadata lists them (see `_roll_forward`)
        with contextlib.suppress(FileNotFoundError):
            (folder / name).unlink()
        _fault(f"remove {name}")
    for name in _commit_order(plan.renames, plan.robot):
        os.replace(folder / f".symgen-{token}-{name}", folder / name)
        _fault(f"rename {name}")
    _fsync_folder(fd)
    (folder / JOURNAL).unlink()
    _fsync_folder(fd)
    _fault("journal removed")


def _cannot(where: str, exc: OSError, state: str) -> HostEnvironmentError:
    return HostEnvironmentError(printable(f"{where}: cannot write the output folder ({exc.strerror}); {state}"))


def _write_locked(folder: Path, fd: int, locked: bool, files: Mapping[str, str | bytes], robot: str) -> WriteResult:
    where = _describe(folder)
    token = secrets.token_hex(8)
    staged: list[Path] = []
    try:
        _fault("lock")
        # an earlier run's commit is completed, not cut again (`interrupt.critical`: when the command
        # runs in the CLI's worker thread, Ctrl-C in the main thread waits for the section)
        with interrupt.critical(f"{where}: the old output is unchanged"), _sigint_deferred() as pending:
            _recover(folder, fd, locked)
        if pending:
            raise KeyboardInterrupt
        _fault("recover")
        plan = _plan(folder, robot, files)
        if locked:
            _remove_litter(folder, accepted=True)
        for name in plan.renames:
            text = files[name]
            _stage(folder, token, name, text.encode("utf-8") if isinstance(text, str) else text, staged)
            _fault(f"stage {name}")
        journal = {"token": token, "robot": robot, "rename": plan.renames, "remove": plan.remove}
        _stage(folder, token, JOURNAL, (jsontext.dumps(journal, indent=1) + "\n").encode(), staged)
        _fsync_folder(fd)
        _fault("journal staged")
    except (Exception, KeyboardInterrupt) as exc:  # not a (simulated) kill: nothing can clean up then
        for path in staged:
            with contextlib.suppress(OSError):
                path.unlink()
        if isinstance(exc, KeyboardInterrupt):
            raise OutputInterrupted(f"{where}: the old output is unchanged") from None
        if isinstance(exc, OSError):
            raise _cannot(where, exc, "the old output is unchanged") from None
        raise
    with interrupt.critical(f"{where}: the new output is complete"), _sigint_deferred() as pending:
        try:
            _commit(plan, fd, token, staged[-1])
        except OSError as exc:
            raise _cannot(where, exc, f"the commit was cut short: the next symgen generate into it completes "
                                      f"it ({JOURNAL})") from None
    if pending:
        raise OutputInterrupted(f"{where}: the new output is complete")
    return WriteResult(plan.renames, list(plan.remove), plan.kept)


def replace_output(directory: str | Path, files: Mapping[str, str | bytes], robot: str) -> WriteResult:
    """Replace ``robot``'s earlier symgen output in ``directory`` by ``files`` (name -> content),
    leaving every file symgen did not write as it is. Raises `OutputFolderError` (nothing touched),
    `HostEnvironmentError` (an OS error), `OutputInterrupted` (SIGINT; the message says whether
    the folder holds the old or the new output)."""
    folder = Path(directory)
    bad = [name for name in files if not _plain_name(name) or name == JOURNAL or STAGING.fullmatch(name)]
    if bad:
        raise ValueError(f"not a plain output file name: {bad[0]!r}")
    fd = _open_folder(folder, create=True)
    assert fd is not None
    try:
        try:
            locked = _lock(fd)  # waits for a concurrent run into the same folder
        except KeyboardInterrupt:
            raise OutputInterrupted(f"{_describe(folder)}: the old output is unchanged") from None
        return _write_locked(folder, fd, locked, files, robot)
    finally:
        os.close(fd)


def check_output(directory: str | Path, robot: str, languages: Iterable[str]) -> None:
    """Refuse early (`OutputFolderError`) an output folder that `replace_output` would refuse; writes
    nothing (the folder is checked again, locked, when the files are written)."""
    folder = Path(directory)
    fd = _open_folder(folder, create=False)
    if fd is None:
        return
    os.close(fd)
    names = [f"{robot}.json"] + [robot + s for lang in languages for s in LANGUAGE_SUFFIXES.get(lang, ())]
    try:
        journal = _read_journal(folder)
        if journal is not None:
            _refuse_unfit(folder, journal)
        _plan(folder, robot, names, journal_pending=journal is not None)
    except OSError as exc:
        raise HostEnvironmentError(printable(f"{_describe(folder)}: cannot read the output folder "
                                             f"({exc.strerror})")) from None
