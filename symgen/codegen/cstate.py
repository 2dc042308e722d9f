"""The ctypes face of `<name>_state` and the input checks of `symgen.load`'s functions.

The same boundary as the generated NumPy module (issue 26, item 10): an array argument or
an array state field must hold real numbers (integers or floats; booleans, complex numbers,
text, None, dates and objects are a TypeError naming the argument), exactly the right number
of them (ValueError), and for the model functions finite ones (ValueError; `step` reports
NaN/Inf as NONFINITE_INPUT, as the C does).  An integer state field is range-checked on
assignment against its C type, so 2**40 is a ValueError instead of wrapping to 0 (which
switched adaptation off); a flag may be a bool.

May import: nothing of symgen (NumPy and ctypes only).
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from typing import Any

import numpy as np

C_TYPES: dict[str, type] = {"double": ctypes.c_double, "float": ctypes.c_float, "int": ctypes.c_int,
                            "unsigned long": ctypes.c_ulong}
INTEGER_TYPES = ("int", "unsigned long")
_KINDS = {"b": "booleans", "c": "complex numbers", "O": "objects (None, or mixed types)", "U": "text", "S": "bytes",
          "M": "dates", "m": "time spans", "V": "raw records"}


def real_array(value: Any, label: str) -> np.ndarray:
    """``value`` as a flat array; TypeError unless every entry is a real number (the NumPy module's rule)."""
    try:
        array = np.asarray(value)
    except ValueError as exc:  # a ragged list
        raise ValueError(f"{label}: {exc}") from None
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{label}: expected real numbers, got {_KINDS.get(array.dtype.kind, array.dtype)}")
    return array.ravel()


def fill(buffer: np.ndarray, value: Any, label: str, finite: bool) -> None:
    """Copy ``value`` (any shape with the right number of real entries) into a flat buffer;
    with ``finite``, NaN and Inf are a ValueError."""
    if type(value) is np.ndarray and value.shape == buffer.shape and value.dtype.kind in "iuf":
        buffer[:] = value  # the usual case, kept cheap
    else:
        flat = real_array(value, label)
        if flat.size != buffer.size:
            raise ValueError(f"{label}: expected {buffer.size} entries, got {flat.size}")
        buffer[:] = flat
    if finite and not np.isfinite(buffer).all():
        raise ValueError(f"{label}: expected finite numbers, got {float(buffer[~np.isfinite(buffer)][0])!r}")


def plain_state_structure(state: Mapping[str, Any]) -> type[ctypes.Structure]:
    """`<name>_state` from its recorded layout, as a plain ctypes structure.

    ``state`` is <name>.json's "state": {"struct": name, "fields": [{"name", "type", "length"}]}.
    """
    fields = []
    for f in state["fields"]:
        base = C_TYPES[f["type"]]
        fields.append((f["name"], base * int(f["length"]) if f["length"] is not None else base))
    return type(f"{state['struct']}_fields", (ctypes.Structure,), {"_fields_": fields})


def state_structure(state: Mapping[str, Any]) -> type[ctypes.Structure]:
    """`<name>_state` whose array fields read as NumPy arrays, as in the generated NumPy module.

    Reading ``s.phi`` gives a read-only copy (a history of ``s.phi`` values keeps each step's
    values; ``s.phi[0] = x`` raises instead of silently changing a copy); ``s.phi = values``
    writes the C memory (real numbers, size checked).  Scalars read as Python numbers; an
    integer field refuses a value its C type cannot hold.
    """
    raw = plain_state_structure(state)
    kinds = {f["name"]: f["type"] for f in state["fields"]}
    properties = {}
    for name, ctype in raw._fields_:
        if issubclass(ctype, ctypes.Array):
            properties[name] = _array_field(name, raw.__dict__[name])
        elif kinds[name] in INTEGER_TYPES:
            properties[name] = _integer_field(name, raw.__dict__[name], ctype)
    return type(state["struct"], (raw,), {**properties, "__repr__": _state_repr})


def _array_field(name: str, field: Any) -> property:
    def view(self: ctypes.Structure) -> np.ndarray:
        return np.ctypeslib.as_array(field.__get__(self, type(self)))

    def get(self: ctypes.Structure) -> np.ndarray:
        values = view(self).copy()
        values.flags.writeable = False
        return values

    def put(self: ctypes.Structure, value: Any) -> None:
        target = view(self)
        values = real_array(value, f"state.{name}")
        if values.size != target.size:
            raise ValueError(f"state.{name}: expected {target.size} entries, got {values.size}")
        target[:] = values

    return property(get, put, doc=f"{name}: a read-only copy; assign an array to change the C state")


def _integer_field(name: str, field: Any, ctype: type) -> property:
    bits = 8 * ctypes.sizeof(ctype)
    low, high = (0, 2**bits - 1) if ctype(-1).value > 0 else (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1)

    def get(self: ctypes.Structure) -> int:
        return field.__get__(self, type(self))

    def put(self: ctypes.Structure, value: Any) -> None:
        if isinstance(value, (int, np.integer, np.bool_)):  # bool is an int
            number = int(value)
        else:
            array = np.asarray(value)
            if array.dtype.kind not in "biu" or array.size != 1:
                raise TypeError(f"state.{name}: expected an integer or a boolean, got {value!r}")
            number = int(array.ravel()[0])
        if not low <= number <= high:
            raise ValueError(f"state.{name}: {number} does not fit the C field ({low} to {high})")
        field.__set__(self, number)

    return property(get, put, doc=f"{name}: an integer ({low} to {high})")


def _state_repr(self: ctypes.Structure) -> str:
    return f"{type(self).__name__}(" + ", ".join(f"{name}={getattr(self, name)!r}" for name, _ in self._fields_) + ")"
