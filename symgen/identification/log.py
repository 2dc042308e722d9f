"""A rig's log: a CSV file with a header, SI units, joint-side torque, read and checked.

Part of the identification stage.  Required columns: `t`, `q1..qn`, `tau1..taun`; optional `qd1..qdn`
and `qdd1..qddn` (all of a kind or none); other columns are ignored.  Every problem is one
:class:`LogError` line naming the file and the column (and the row where there is one): a missing
column, a column given twice, a cell that is not a number, NaN or infinity, a q, q̇, q̈ or τ beyond
`MAX_VALUE` (the robot file's bound on every number: larger ones overflow the regressor's products), a
torque below `MIN_TORQUE` in every row and column (nothing logged: no residual to weigh by), a time
that does not increase, a sampling that is not uniform (within `UNIFORM_TOLERANCE`: zero-phase
filtering needs a fixed rate) or faster than `MIN_STEP`, fewer than `MIN_SAMPLES` rows.  The file is
read as text (a UTF-8 byte-order mark, as spreadsheets write, is skipped) and parsed by `float` only
(nothing evaluated), ASCII cells without `_` only (`float` alone reads １２ as 12 and 1_0 as 10).

May import: errors, the modules of its own package.
"""

from __future__ import annotations

import csv
import math
import os
from array import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import number, printable

MIN_SAMPLES = 200
UNIFORM_TOLERANCE = 0.01  # largest |Δt − median Δt| / median Δt
MAX_LOG_BYTES = 2 << 30
MAX_VALUE = 1e6  # |q|, |q̇|, |q̈|, |τ| in SI units: the bound of every number of a robot file (docs/robot-file.md)
MIN_TORQUE = 1e-9  # N m: a log whose every torque is below it carries no information
MIN_STEP = 1e-9  # s: a log sampled faster than 1 GHz is not in seconds (and 1/Δt must stay finite)


class LogError(ValueError):
    """A log `symgen identify` refuses (exit 2, nothing written): ``str`` is the one line."""

    def __init__(self, path: str | os.PathLike, column: str | None, message: str) -> None:
        where = f"{printable(str(path))}: " + (f"column {printable(column)}: " if column else "")
        super().__init__(where + message)


@dataclass
class Log:
    path: str
    t: np.ndarray  # (K,)
    q: np.ndarray  # (K, n)
    tau: np.ndarray  # (K, n)
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None

    @property
    def dt(self) -> float:
        return float(np.median(np.diff(self.t)))


def read_log(path: str | os.PathLike, n: int) -> Log:
    """The log at ``path`` for an arm of ``n`` joints, checked (see the module docstring)."""
    table = _read_table(Path(path), n)
    if table.rows < MIN_SAMPLES:
        raise LogError(path, None, f"{table.rows} samples; identification needs at least {MIN_SAMPLES}")

    def column(name: str) -> np.ndarray:
        values = table.checked(name)
        if name != "t":
            large = np.flatnonzero(np.abs(values) > MAX_VALUE)
            if large.size:
                r = int(large[0])
                raise LogError(path, name, f"row {r + 2}: {values[r]:g} is outside the accepted range "
                                           f"(|x| <= {MAX_VALUE:g} in SI units)")
        return values

    t = column("t")
    steps = np.diff(t)
    if (steps <= 0).any():
        r = int(np.argmax(steps <= 0))
        raise LogError(path, "t", f"row {r + 3}: t = {t[r + 1]:g} does not increase (after {t[r]:g})")
    median = float(np.median(steps))
    if median < MIN_STEP:
        raise LogError(path, "t", f"Δt = {median:g} s: sampled faster than {1 / MIN_STEP:g} Hz (t in seconds?)")
    if np.abs(steps - median).max() > UNIFORM_TOLERANCE * median:
        r = int(np.argmax(np.abs(steps - median)))
        raise LogError(path, "t", f"row {r + 3}: not uniformly sampled (Δt = {steps[r]:g} s, median {median:g} s; "
                                  "resample the log to a fixed rate)")

    def block(kind: str) -> np.ndarray:
        return np.column_stack([column(f"{kind}{i}") for i in range(1, n + 1)])

    tau = block("tau")
    if not (np.abs(tau) >= MIN_TORQUE).any():  # no residual to weigh by, no scale for the physical estimate
        raise LogError(path, None, f"tau1..tau{n} below {MIN_TORQUE:g} N m in every row (no torque logged, or not "
                                   "in N m)")
    return Log(str(path), t, block("q"), tau, block("qd") if "qd" in table.kinds else None,
               block("qdd") if "qdd" in table.kinds else None)


def _used_columns(path: Path, header: list[str], n: int) -> tuple[dict[str, int], list[str]]:
    """The header's index of every column the identification reads, and which of the optional kinds (qd,
    qdd) the log has; a column missing, or given twice, is an error."""
    columns: dict[str, int] = {}
    twice: dict[str, tuple[int, int]] = {}  # a column the log names twice: which one is meant is unknown
    for k, name in enumerate(header):
        if name.strip() in columns:
            twice.setdefault(name.strip(), (columns[name.strip()] + 1, k + 1))
        columns.setdefault(name.strip(), k)
    required = ["t"] + [f"q{i}" for i in range(1, n + 1)] + [f"tau{i}" for i in range(1, n + 1)]
    for name in required:
        if name not in columns:
            raise LogError(path, name, f"missing (a log needs t, q1..q{n}, tau1..tau{n})")
    kinds = []
    for kind in ("qd", "qdd"):
        names = [f"{kind}{i}" for i in range(1, n + 1)]
        present = [name for name in names if name in columns]
        if present and len(present) != n:
            missing = next(name for name in names if name not in columns)
            raise LogError(path, missing, f"missing ({', '.join(present)} given: all of {kind}1..{kind}{n} or none)")
        if present:
            kinds.append(kind)
            required += names
    for name in required:
        if name in twice:
            raise LogError(path, name, "given twice (columns {} and {})".format(*twice[name]))
    return {name: columns[name] for name in required}, kinds


@dataclass
class _Table:
    """The used columns as numbers, parsed while the file is read (a float per cell, not the text of every
    row: a log of 200,000 rows took 129 MB as text), with the first cell of each that is not a number or
    not finite, kept to name it."""

    path: Path
    values: dict[str, array]
    kinds: list[str]
    rows: int = 0
    text: dict[str, tuple[int, str]] = field(default_factory=dict)  # column -> (row, cell) not a number
    nonfinite: dict[str, tuple[int, str]] = field(default_factory=dict)  # column -> (row, cell) NaN or ±Inf

    def add(self, row: list[str], columns: dict[str, int]) -> None:
        for name, k in columns.items():
            cell = row[k] if k < len(row) else ""
            try:
                value = number(cell)
            except ValueError:
                value = math.nan
                self.text.setdefault(name, (self.rows, cell.strip()))
            if not math.isfinite(value):
                self.nonfinite.setdefault(name, (self.rows, cell.strip()))
            self.values[name].append(value)
        self.rows += 1

    def checked(self, name: str) -> np.ndarray:
        """The column ``name``, or the error naming its first cell that is not a number, or else not finite."""
        if name in self.text:
            r, cell = self.text[name]
            raise LogError(self.path, name, f"row {r + 2}: {printable(cell[:40])!r} is not a number")
        if name in self.nonfinite:
            r, cell = self.nonfinite[name]
            raise LogError(self.path, name, f"row {r + 2}: {printable(cell)} (NaN or infinite)")
        return np.frombuffer(self.values[name], dtype=float).copy()


def _read_table(path: Path, n: int) -> _Table:
    try:
        if not path.is_file():
            raise LogError(path, None, "not a regular file")
        if path.stat().st_size > MAX_LOG_BYTES:
            raise LogError(path, None, f"larger than {MAX_LOG_BYTES >> 30} GiB")
        with open(path, encoding="utf-8-sig", newline="") as file:
            reader = csv.reader(file)
            header = next(reader, None)
            if header is None:
                raise LogError(path, None, "empty (expected a header line: t, q1.., tau1..)")
            columns, kinds = _used_columns(path, header, n)
            table = _Table(path, {name: array("d") for name in columns}, kinds)
            for row in reader:
                if row:
                    table.add(row, columns)
    except UnicodeDecodeError:
        raise LogError(path, None, "not UTF-8 text (expected a CSV file)") from None
    except csv.Error as exc:
        raise LogError(path, None, f"not a CSV file ({exc})") from None
    except FileNotFoundError:
        raise LogError(path, None, "no such file") from None
    except OSError as exc:
        raise LogError(path, None, exc.strerror or str(exc)) from None
    return table
