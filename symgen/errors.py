"""Errors that reach the user as one clear line (exit status 2 for bad input)."""

from __future__ import annotations


class RobotFileError(Exception):
    """A robot description is invalid: names the file, the key path and what was expected."""

    def __init__(self, path: str, key: str, message: str) -> None:
        self.path = str(path)
        self.key = key
        self.message = message
        where = f"{self.path}: {key}: " if key else f"{self.path}: "
        super().__init__(where + message)


class GenerationError(Exception):
    """Generated code failed its verification against the symbolic model (exit status 1)."""


class HostEnvironmentError(Exception):
    """The machine lacks something symgen needs: a C compiler, a writable folder (exit status 3)."""
