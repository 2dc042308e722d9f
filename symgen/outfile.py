"""The `-o FILE` rule of every command that writes one file (import, tune): never an input, never a
folder, never over an existing file unless ``--force``; written atomically (a temporary file beside
it, checked, then renamed), so that an interruption or a failed check leaves the old file or none.
`generate --report FILE` writes the same way.

May import: errors (a utility: nothing of the stages).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import HostEnvironmentError, printable


class OutputFileError(ValueError):
    """An -o target the command refuses (exit 2; nothing written)."""


def refuse_output(output: Path, inputs: list[Path], force: bool) -> None:
    """Raise `OutputFileError` for an -o target that is one of ``inputs``, a folder, or an existing file
    (unless ``force``); `HostEnvironmentError` (exit 3) when its folder does not exist."""
    shown = printable(str(output))
    for source in inputs:
        same = output.resolve() == source.resolve()
        with contextlib.suppress(OSError):
            same = same or (output.exists() and source.exists() and output.samefile(source))
        if same:
            raise OutputFileError(f"-o {shown}: is the input file {printable(str(source))}; "
                                  "it is never overwritten (choose another name)")
    try:  # a name the OS refuses to look up (too long, a loop of links) is an OS error, not a traceback
        folder, parent, present = output.is_dir(), output.parent.is_dir(), output.exists() or output.is_symlink()
    except OSError as exc:
        raise HostEnvironmentError(f"-o {shown}: {exc.strerror or exc}") from None
    if folder:
        raise OutputFileError(f"-o {shown}: is a folder; give the file to write")
    if not parent:  # before the work, not after it
        raise HostEnvironmentError(f"-o {shown}: the folder {printable(str(output.parent))} does not exist")
    if present and not force:
        raise OutputFileError(f"-o {shown}: exists; not replaced (--force replaces it)")


def new_file_mode() -> int:
    """The mode a file the user asked for gets: what `open` would give it (0666 less the umask), not the
    0600 of the temporary file it is written through (`tempfile.mkstemp`)."""
    umask = os.umask(0)  # read by setting it: the one portable way; put back at once
    os.umask(umask)
    return 0o666 & ~umask


def write_atomically(output: Path, text: str, check: Callable[[Path], None] | None = None,
                     option: str = "-o") -> None:
    """``text`` to ``output`` by a temporary file beside it, ``check(temporary)`` (which may raise), then
    a rename; an OSError is one `HostEnvironmentError` line (exit 3) naming ``option`` and the file."""
    try:
        handle, temporary = tempfile.mkstemp(prefix=".symgen-", suffix=output.suffix, dir=output.parent)
    except OSError as exc:
        raise HostEnvironmentError(f"{option} {printable(str(output))}: {exc.strerror or exc}") from None
    try:
        os.fchmod(handle, new_file_mode())
        with os.fdopen(handle, "w", encoding="utf-8", newline="") as file:
            file.write(text)
        if check is not None:
            check(Path(temporary))
        os.replace(temporary, output)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        if isinstance(exc, OSError):
            raise HostEnvironmentError(f"{option} {printable(str(output))}: {exc.strerror or exc}") from None
        raise
