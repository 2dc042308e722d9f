"""Ctrl-C that works everywhere: the command runs in a worker thread, the main thread waits.

A utility beside `errors` and `progress` (any stage may import it; it imports nothing of
symgen).  Python handles SIGINT only in the main thread and only between bytecodes, so a
long SymEngine call (a Lambdify compile, a differentiation) or a wait on gcc would delay
Ctrl-C for as long as it runs.  `run_interruptible` runs the command in a daemon thread and
waits in short, interruptible joins: on Ctrl-C it waits for a `critical` section in progress
(the output commit, microseconds), stops the child processes started through `run`, removes
the registered temporary folders and raises `CommandInterrupted`; the CLI then prints one line and
ends the process at once (`os._exit`), wherever the worker is.
"""

from __future__ import annotations

import contextlib
import shutil
import subprocess
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")
POLL_SECONDS = 0.05

_critical = threading.RLock()
_children: set[subprocess.Popen] = set()
_folders: set[Path] = set()
_registry_lock = threading.Lock()
_state = {"note": ""}  # what an interruption leaves behind, said in the one line


class CommandInterrupted(KeyboardInterrupt):
    """Ctrl-C in `run_interruptible`; ``note`` tells what the interruption left behind."""

    def __init__(self, note: str = "") -> None:
        super().__init__(note)
        self.note = note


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
    worker.start()
    try:
        while worker.is_alive():
            worker.join(POLL_SECONDS)
    except KeyboardInterrupt:
        with _critical:  # a commit in progress finishes first
            _stop_children()
            _remove_folders()
            raise CommandInterrupted(_state["note"]) from None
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
