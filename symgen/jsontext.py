"""JSON text as the standard defines it, for every JSON file and stream symgen writes (issue 26, item 11).

Python's `json.dumps` writes ``NaN``, ``Infinity`` and ``-Infinity`` for non-finite floats, which
no strict JSON reader accepts (`summary.json` of an all-NaN run, `symgen check --json`).  `dumps`
writes them as ``null`` instead (a NaN or infinite number in a report means "no value"), turns
NumPy scalars and arrays into plain numbers and lists, and passes ``allow_nan=False`` so that no
non-finite number can slip through another path.

May import: the standard library only (NumPy values are recognised without importing NumPy).
"""

from __future__ import annotations

import json
import math
from typing import Any


def finite_or_null(value: Any) -> Any:
    """``value`` with every non-finite float (at any depth) replaced by None; tuples become lists,
    NumPy scalars and arrays plain numbers and lists."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: finite_or_null(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(item) for item in value]
    if hasattr(value, "tolist") and type(value).__module__ == "numpy":  # a NumPy scalar or array
        return finite_or_null(value.tolist())
    return value


def dumps(data: Any, **options: Any) -> str:
    """`json.dumps` of ``data`` with non-finite numbers as null (``options`` as json.dumps's)."""
    return json.dumps(finite_or_null(data), allow_nan=False, **options)
