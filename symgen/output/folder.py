"""The output folder itself: its descriptor (the folder created when absent), its exclusive flock,
fsync of its entries, and SIGINT deferred while the folder changes.

A utility. May import: errors; nothing else of symgen.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import signal
import stat
from collections.abc import Iterator
from pathlib import Path

from ..errors import HostEnvironmentError, printable


class OutputFolderError(HostEnvironmentError):
    """The output folder holds what symgen did not write; nothing was touched.
    `symgen generate` reports it as bad input (exit 2); other callers see an environment error."""


def _describe(folder: Path) -> str:
    return "the current folder" if str(folder) in ("", ".") else str(folder)


def _open_folder(folder: Path, create: bool) -> int | None:
    """A descriptor of the output folder (created when absent and ``create``); None when absent."""
    where = _describe(folder)
    try:
        info = os.lstat(folder)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise HostEnvironmentError(printable(f"{where}: cannot write the output folder ({exc.strerror})")) from None
    if info is not None and stat.S_ISLNK(info.st_mode) and not os.path.exists(folder):
        raise OutputFolderError(printable(f"{where}: is a symbolic link to a missing folder; create its target first"))
    if info is not None and not os.path.isdir(folder):
        raise OutputFolderError(printable(f"{where}: exists and is not a folder; symgen writes a folder of files "
                                      f"(choose another -o)"))
    if info is None:
        if not create:
            return None
        try:
            folder.mkdir(parents=True)  # mode from the umask, as any new folder
        except FileExistsError:
            return _open_folder(folder, create)  # made meanwhile by someone else: check it like any other
        except OSError as exc:
            raise HostEnvironmentError(printable(f"{where}: cannot write the output folder ({exc.strerror})")) \
                from None
    try:
        return os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as exc:
        raise HostEnvironmentError(printable(f"{where}: cannot write the output folder ({exc.strerror})")) from None


def _lock(fd: int) -> bool:
    """Exclusive lock on the folder itself (no lock file to leave behind); False where the
    file system has no flock (some network file systems): then runs are not serialised."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
    except OSError as exc:
        if exc.errno in (errno.EBADF, errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL):
            return False
        raise
    return True


def _fsync_folder(fd: int) -> None:
    with contextlib.suppress(OSError):  # some file systems refuse fsync on a folder; the renames still hold
        os.fsync(fd)


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[list[int]]:
    """SIGINT is recorded, not raised, inside the block (the commit takes microseconds). After
    it, ``pending`` is non-empty when the caller should act as on KeyboardInterrupt; a custom
    SIGINT handler is called instead, an ignored SIGINT stays ignored."""
    pending: list[int] = []
    try:
        previous = signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    except ValueError:  # not the main thread: SIGINT is never raised here anyway
        yield pending
        return
    try:
        yield pending
    finally:
        signal.signal(signal.SIGINT, previous)
        if pending and previous is not signal.default_int_handler and previous != signal.SIG_DFL:
            pending.clear()
            if callable(previous):
                previous(signal.SIGINT, None)
