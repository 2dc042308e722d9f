"""Ctrl-C that works everywhere: the command runs in a worker thread, the main thread waits.

A utility beside `errors` and `progress` (any stage may import it; it imports only `errors` of
symgen).  Python handles SIGINT only in the main thread and only between bytecodes, so a
long SymEngine call (a Lambdify compile, a differentiation) or a wait on gcc would delay
Ctrl-C for as long as it runs.  `run_interruptible` runs the command in a daemon thread and
waits in short, interruptible joins: on Ctrl-C it waits for a `critical` section in progress
(the output commit, microseconds), stops the child processes started through `run`, removes
the registered temporary folders and raises `CommandInterrupted`; the CLI then prints one line and
ends the process at once (`os._exit`), wherever the worker is.

SIGTERM and SIGHUP (a `kill`, a closed terminal or ssh session) are handled the same way while a
command runs, unless they were ignored (``nohup`` ignores SIGHUP: it stays ignored); the exit
status is then 128 + the signal's number, as a shell reports it.  `scratch_folder` is the one way
a command makes a temporary folder: removed after the block and on any of these signals, and an
OS error inside it (a full or unwritable TMPDIR) is one `HostEnvironmentError` line (exit 3).

May import: errors (a utility: nothing of the stages).
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import signal
import subprocess
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from .errors import HostEnvironmentError, printable

T = TypeVar("T")
POLL_SECONDS = 0.05

_critical = threading.RLock()
_children: set[subprocess.Popen] = set()
_folders: set[Path] = set()
_registry_lock = threading.Lock()
_state = {"note": ""}  # what an interruption leaves behind, said in the one line


TERMINATING = (signal.SIGTERM, signal.SIGHUP)  # handled as SIGINT while a command runs


class CommandInterrupted(KeyboardInterrupt):
    """Ctrl-C (or ``signum``) in `run_interruptible`; ``note`` tells what the interruption left behind."""

    def __init__(self, note: str = "", signum: int = signal.SIGINT) -> None:
        super().__init__(note)
        self.note, self.signum = note, signum


class _Terminated(KeyboardInterrupt):
    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _terminate(signum: int, frame: object) -> None:
    raise _Terminated(signum)


@contextlib.contextmanager
def terminating_signals_interrupt() -> Iterator[None]:
    """SIGTERM and SIGHUP raise in the main thread as SIGINT does, for the block; an ignored or
    custom handler is left as it is (only the default action, death without cleanup, is replaced)."""
    previous = {}
    try:
        for signum in TERMINATING:
            if signal.getsignal(signum) == signal.SIG_DFL:
                previous[signum] = signal.signal(signum, _terminate)
    except ValueError:  # not the main thread: signals are not handled here
        pass
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


@contextlib.contextmanager
def critical(note_after: str | None) -> Iterator[None]:
    """A section that Ctrl-C lets finish (keep it to microseconds); after it, an interruption
    reports ``note_after`` (e.g. "the new output is complete"; None: what it reported before)."""
    with _critical:
        yield
        if note_after is not None:
            _state["note"] = note_after


def run_interruptible(function: Callable[..., T], *args: Any) -> T:
    """``function(*args)`` in a worker thread; Ctrl-C raises `CommandInterrupted` within POLL_SECONDS."""
    outcome: dict[str, Any] = {}

    def work() -> None:
        try:
            outcome["value"] = function(*args)
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread as it is
            outcome["error"] = exc

    _state["note"] = ""
    worker = threading.Thread(target=work, name="symgen-command", daemon=True)
    try:
        with terminating_signals_interrupt():
            worker.start()
            while worker.is_alive():
                worker.join(POLL_SECONDS)
    except KeyboardInterrupt as exc:
        with _critical:  # a commit in progress finishes first
            _stop_children()
            _remove_folders()
            raise CommandInterrupted(_state["note"], getattr(exc, "signum", signal.SIGINT)) from None
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]


def run(command: list[str], **kwargs: Any) -> subprocess.CompletedProcess:
    """`subprocess.run` for a child that an interruption must stop too (a compiler)."""
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs) as process:
        with _registry_lock:
            _children.add(process)
        try:
            out, err = process.communicate()
        finally:
            with _registry_lock:
                _children.discard(process)
        return subprocess.CompletedProcess(command, process.returncode, out, err)


@contextlib.contextmanager
def temporary_folder(folder: Path) -> Iterator[Path]:
    """Register ``folder`` (a temporary folder of this run) for removal on interruption."""
    with _registry_lock:
        _folders.add(folder)
    try:
        yield folder
    finally:
        with _registry_lock:
            _folders.discard(folder)


def _stop_children() -> None:
    with _registry_lock:
        children = list(_children)
    for process in children:
        with contextlib.suppress(OSError):
            process.kill()


def _remove_folders() -> None:
    with _registry_lock:
        folders = list(_folders)
    for folder in folders:
        shutil.rmtree(folder, ignore_errors=True)


@contextlib.contextmanager
def scratch_folder(prefix: str) -> Iterator[Path]:
    """A new private folder in TMPDIR for the block, removed after it and on interruption.  An
    OSError in making it or inside the block (a full TMPDIR: ENOSPC) is one `HostEnvironmentError`."""
    try:
        folder = Path(tempfile.mkdtemp(prefix=prefix))
    except OSError as exc:
        raise HostEnvironmentError(_scratch_problem(exc, Path(tempfile.gettempdir()))) from None
    try:
        with temporary_folder(folder):
            yield folder
    except OSError as exc:
        raise HostEnvironmentError(_scratch_problem(exc, folder)) from None
    finally:
        shutil.rmtree(folder, ignore_errors=True)


SPACE_ERRORS = (errno.ENOSPC, errno.EDQUOT)


def _scratch_problem(exc: OSError, folder: Path) -> str:
    where = exc.filename if isinstance(exc.filename, str) else str(folder)
    hint = f"; the temporary folder {tempfile.gettempdir()} (TMPDIR) is full: free space there or set TMPDIR " \
        "to another folder" if exc.errno in SPACE_ERRORS else ""
    return printable(f"{where}: {exc.strerror or exc}{hint}")


def out_of_space(text: str) -> bool:
    """Whether a child's error output says the disk or quota is full (a compiler writing its files)."""
    return any(os.strerror(code) in text for code in SPACE_ERRORS)
