"""The one way symgen reads a file the user names: a regular file only, never more than a limit.

Part of the description stage (the robot file, the URDF it names, `symgen import`'s URDF).  A path
may name a device (`/dev/zero` never ends), a FIFO (an open blocks until a writer comes) or a file
that grows while it is read.  So the file is opened with O_NONBLOCK (a FIFO opens at once), checked
with fstat on the open descriptor (no race with a rename), refused unless it is a regular file, and
read up to the limit plus one byte (a file that grew past the limit is refused, not read to its end).

May import: the standard library.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


class FileRefusedError(ValueError):
    """Why a file was not read, one line without the path (the caller names the file)."""


def read_regular(path: str | os.PathLike, limit: int) -> bytes:
    """The bytes of the regular file at ``path`` (at most ``limit``), else :class:`FileRefusedError`."""
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(Path(path), flags)
    except OSError as exc:
        raise FileRefusedError(f"cannot read file ({exc.strerror})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = next((name for test, name in _KINDS if test(mode)), "not a regular file")
            raise FileRefusedError(f"not a regular file ({kind})")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise FileRefusedError(f"cannot read file ({exc.strerror})") from None
    finally:
        os.close(fd)
    if size > limit:
        raise FileRefusedError(f"file larger than {limit} bytes")
    return b"".join(chunks)
