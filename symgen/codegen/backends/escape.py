"""Escaping of text that reaches a generated file: one helper per target syntax (issue 16, item 4).

Every string a template prints that did not come from symgen itself (the robot file's path, and
for safety every label, name and doc line) goes through one of these filters, so that no text can
end a comment, open a string, or add a line: a robot file named ``x⏎open("PWNED","w")⏎#.yaml``
stays one inert comment line.

`display_text` is the common first step: bytes that are not UTF-8 (a Linux file name may hold
any byte; Python hands them over as surrogate escapes) become ``\\xHH``, and every character that
is not printable (line breaks, tabs, control and format characters, U+2028) is escaped as Python
would (``\\n``, ``\\x1b``, ``\\u2028``). The result is printable Unicode without line breaks.
Then each syntax removes what is special to it:

* C comment: ``*/`` and ``/*`` (would end the comment / trip -Wcomment), ``??`` (a trigraph such
  as ``??/`` is a backslash in C99 and could splice lines);
* C string: backslash, double quote and ``??`` escaped as C escapes;
* Python comment: ``coding:`` and ``coding=`` become ``coding\\:`` and ``coding\\=``, so that no
  comment can be read as a PEP 263 encoding declaration (issue 26, item 1: a file named
  ``x coding=unicode_escape\\nopen(...)`` turned the next escaped ``\\n`` into code); the
  generated Python files also open with an explicit utf-8 coding line;
* Python string and docstring: backslash and double quote escaped, so the string's value is the
  display text itself.

May import: the standard library and symgen.errors only.
"""

from __future__ import annotations

import os
import re

from ...errors import printable

CODING_RE = re.compile(r"coding([:=])")  # PEP 263: ^[ \t\f]*#.*?coding[:=][ \t]*([-\w.]+)


def display_text(text: str) -> str:
    """``text`` as printable Unicode on one line: undecodable bytes as ``\\xHH``, the rest of
    what is not printable escaped (``\\n``, ``\\x00``, ``\\u2028``)."""
    try:  # a file name's non-UTF-8 bytes arrive as surrogate escapes: show the bytes
        text = os.fsencode(text).decode("utf-8", "backslashreplace")
    except UnicodeError:  # a lone surrogate that is no byte escape: printable() escapes it
        pass
    return printable(text)


def c_comment(text: str) -> str:
    """Text inside a C block comment."""
    return display_text(text).replace("*/", "*\\/").replace("/*", "/\\*").replace("??", "?\\?")


def c_string(text: str) -> str:
    """The contents of a C string literal (without the quotes)."""
    return display_text(text).replace("\\", "\\\\").replace('"', '\\"').replace("??", "?\\?")


def py_comment(text: str) -> str:
    """Text after ``#`` in Python (never a PEP 263 encoding declaration)."""
    return CODING_RE.sub(r"coding\\\1", display_text(text))


def py_string(text: str) -> str:
    """The contents of a double-quoted Python string (or a docstring): its value is `display_text`."""
    return display_text(text).replace("\\", "\\\\").replace('"', '\\"')


def comment(text: str, language: str) -> str:
    """Comment text for ``language`` ("c" or "python")."""
    return {"c": c_comment, "python": py_comment}[language](text)


FILTERS = {"comment": comment, "c_comment": c_comment, "c_string": c_string, "py_comment": py_comment,
           "py_string": py_string, "py_docstring": py_string}
