"""Errors that reach the user as one clear line (exit status 2 for bad input).

May import: nothing of symgen.
"""

from __future__ import annotations

from collections.abc import Iterable


def printable(text: str) -> str:
    """``text`` with line breaks and control characters escaped (``\\n``, ``\\x1b``): a key
    or value from an untrusted file can neither break the one-line message nor reach the
    terminal as an escape sequence."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def number(text: str) -> float:
    """A real number written in text from a file or the command line: ASCII, no ``_``, else `ValueError`
    (Python's float alone reads full-width digits, ``１２``, as 12 and ``1_0`` as 10, which no rig or
    engineer means).  NaN and infinity spellings are numbers here: the caller's range test decides."""
    if not text.isascii() or "_" in text:
        raise ValueError(f"not a number: {text!r}")
    return float(text)


def whole_number(text: str) -> int:
    """`number`'s rule for an integer (``int`` alone reads ``１２`` and ``1_0`` too)."""
    if not text.isascii() or "_" in text:
        raise ValueError(f"not a whole number: {text!r}")
    return int(text)


MAX_LISTED = 16  # alternatives named in one error line (the 15 top-level keys fit)


def listing(names: Iterable[str], limit: int = MAX_LISTED) -> str:
    """``a, b, c`` for an error line, at most ``limit`` names and then ``… (N more)``: the names may come
    from the file (constants, URDF links), and a line listing all of them ran to 309 KB."""
    names = list(names)
    shown = ", ".join(names[:limit])
    return shown + (f", … ({len(names) - limit} more)" if len(names) > limit else "")


class RobotFileError(Exception):
    """A robot description is invalid: names the file, the key path and what was expected."""

    def __init__(self, path: str, key: str, message: str) -> None:
        self.path = str(path)
        self.key = key
        self.message = message
        where = f"{self.path}: {key}: " if key else f"{self.path}: "
        super().__init__(printable(where + message))


class GenerationError(Exception):
    """Generated code failed its verification against the symbolic model (exit status 1)."""


class HostEnvironmentError(Exception):
    """The machine lacks something symgen needs: a C compiler, a writable folder (exit status 3)."""
