"""What `symgen.load` trusts in <name>.json, checked against the header it compiles (issue 26, item 15).

<name>.json is a text file a user can edit, and ctypes builds its views from it: a longer
state field, a larger array, `real: float` over a double build or `"robot": "../x"` made a load
segfault, return garbage or write outside its temporary folder.  The header is checked against
its recorded SHA-256 before this runs, and it is what the library is compiled from, so the
layout is compared with the header's own text: the name is a C identifier, `real` is the
header's `<name>_real`, n, m, p are its `#define`s, every state field (name, C type, length, in
order) is a member of its `<name>_state`, and every function of `layout` is declared there with
the same arrays (names, order, inputs const, sizes; a matrix is n rows).  Any difference is one
line naming the json and the first field that differs.

May import: the modules of its own package (cache's error class is passed in); nothing else of symgen.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

NAME_RE = re.compile(r"[a-z][a-z0-9_]{0,199}\Z")  # the robot file's rule (it prefixes C symbols)
_PARAMETER = re.compile(r"\s*(const\s+)?(\w+)\s+(\w+)\[(\d+)\]\s*\Z")


def layout_problem(meta: Mapping[str, Any], header: str) -> str | None:
    """None when ``meta``'s name, real, sizes, state and layout agree with ``header``; else what differs."""
    name = meta.get("robot")
    if name_problem(name):
        return name_problem(name)
    real = meta["options"].get("real") if isinstance(meta["options"], Mapping) else None
    typedef = re.search(rf"^typedef (double|float) {name}_real;$", header, re.M)
    if typedef is None or real != typedef.group(1):
        return f"options.real: {real!r} is not the header's {name}_real"
    sizes = {}
    for key, define in (("n", "N"), ("m", "TASK_DIM"), ("p", "P")):
        found = re.search(rf"^#define {name.upper()}_{define} (\d+)\b", header, re.M)
        if found is None or type(meta[key]) is not int or meta[key] != int(found.group(1)):
            return f"{key}: {meta[key]!r} is not the header's {name.upper()}_{define}"
        sizes[key] = meta[key]
    return (_state_problem(meta["state"], header, name, real)
            or _layout_problem(meta["layout"], header, name, sizes["n"]))


def name_problem(name: Any) -> str | None:
    """None when ``name`` can prefix C symbols and name files in a folder."""
    if not isinstance(name, str) or not NAME_RE.match(name):
        return f"robot: expected a C identifier matching [a-z][a-z0-9_]*, got {name!r}"
    return None


def _state_problem(state: Any, header: str, name: str, real: str) -> str | None:
    body = re.search(rf"^typedef struct \{{\n(.*?)^\}} {name}_state;$", header, re.M | re.S)
    if body is None:
        return f"state: the header declares no {name}_state"
    members = []
    for line in body.group(1).splitlines():
        found = re.match(r"\s*(\w+(?: long)?)\s+(\w+)(?:\[(\d+)\])?;", line)
        if found:
            kind = real if found.group(1) == f"{name}_real" else found.group(1)
            members.append({"name": found.group(2), "type": kind,
                            "length": int(found.group(3)) if found.group(3) else None})
    if not isinstance(state, Mapping) or state.get("struct") != f"{name}_state":
        return f"state.struct: expected {name}_state"
    fields = state.get("fields")
    if not isinstance(fields, list) or len(fields) != len(members):
        return f"state.fields: expected the {len(members)} members of the header's {name}_state"
    for k, (field, member) in enumerate(zip(fields, members, strict=True)):
        if not isinstance(field, Mapping) or dict(field) != member:
            return f"state.fields[{k}]: {field!r} is not the header's member {member!r}"
    return None


def _layout_problem(layout: Any, header: str, name: str, n: int) -> str | None:
    if not isinstance(layout, Mapping) or not layout:
        return "layout: expected the functions of the header"
    for function, spec in layout.items():
        found = re.search(rf"^void {name}_{re.escape(str(function))}\(([^)]*)\);$", header, re.M)
        if found is None:
            return f"layout.{function}: the header declares no {name}_{function}"
        declared = [_PARAMETER.match(p) for p in found.group(1).split(",")]
        if not isinstance(spec, Mapping) or not all(isinstance(spec.get(k), Mapping) for k in ("inputs", "outputs")):
            return f"layout.{function}: expected inputs and outputs"
        wanted = [(True, k, v) for k, v in spec["inputs"].items()] + [(False, k, v) for k, v in spec["outputs"].items()]
        if len(wanted) != len(declared) or None in declared:
            return f"layout.{function}: not the {len(declared)} arrays of the header's {name}_{function}"
        for (is_input, array, shape), match in zip(wanted, declared, strict=True):
            if not (isinstance(shape, list) and 1 <= len(shape) <= 2
                    and all(type(d) is int and d > 0 for d in shape) and (len(shape) == 1 or shape[0] == n)):
                return f"layout.{function}.{array}: expected a shape [size] or [{n}, cols], got {shape!r}"
            if (is_input, array, math.prod(shape)) != (bool(match.group(1)), match.group(3), int(match.group(4))):
                return f"layout.{function}.{array}: {shape!r} is not the header's {match.group(0).strip()}"
    step = re.search(rf"^int {name}_step\({name}_state \*s,(.*?)\);$", header, re.M | re.S)
    if step is None or re.findall(r"\[(\d+)\]", step.group(1)) != [str(n)] * 6:
        return f"n: the header's {name}_step does not take 6 arrays of {n}"
    return None
