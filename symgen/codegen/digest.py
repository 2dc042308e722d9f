"""The controller digest: one SHA-256 of everything in a parsed Robot that the generated code depends on.

`controller_sha256(robot)` is what <name>.json records as ``controller_sha256`` and what `symgen
simulate` reuses generated code by (docs/cli.md).  It is computed from the parsed content, not the
file's bytes (that is ``source_sha256``), so comments and formatting do not change it, and it leaves
out what the generator does not read: the `simulation:` section, the file's path and text, the
paths and hashes of files read besides it (a URDF's content is already in the joints and links), and the joints'
`velocity_limit` and `acceleration_limit` (read by `symgen excite` only).

The canonical serialisation (version ``CONTENT_VERSION``), over the Robot's dataclass tree:

- a dataclass: a JSON object of its fields with sorted keys, plus ``"__class__"``: its class name;
- a tuple or list: a JSON array; a dict: an array of [key, value] pairs in the file's order (some
  mappings are ordered, e.g. the hand-written model's parameters);
- None: ``null``; a bool ``"b:true"``/``"b:false"``; an int ``"i:<decimal>"``; a float
  ``"f:<repr>"`` (Python's shortest exact round trip, ``inf`` included); a str ``"s:<text>"``;
- a SymEngine expression: ``"e:<hex>"``, the Merkle digest of its tree: SHA-256 of
  ``"<kind>\\0<leaf text or the children's digests>"``, where a number is exact text (``3``,
  ``-127/1000``; a RealDouble its ``float.hex``), a symbol its name, and the children of Add and
  Mul are sorted (they commute) while every other node keeps its argument order.  Shared
  subexpressions are hashed once, so the cost is linear in the expression graph, not its tree;
- a SymEngine matrix: ``{"matrix": [rows, cols, [entries row by row]]}``.

The digest is SHA-256 of ``"symgen-controller-content <version>\\n"`` followed by that JSON
(``sort_keys``, no spaces, ASCII); no `hash()` anywhere, so it is the same in every process.
Any other type raises TypeError: a new Robot field of a new kind must be given a form here.

`generator_sha256()` is the other half of a cache key for generated code: the digest of symgen's own
source and templates.

May import: description; nothing else of symgen.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.resources
import json
from pathlib import Path
from typing import Any

import symengine as se

from ..description import Robot

CONTENT_VERSION = 1  # bump when the serialisation changes (every digest changes with it)
# Robot fields the generated code does not depend on
EXCLUDED_FIELDS = ("path", "simulation", "sources", "source_text", "warnings")
# Fields of the parts the generator does not read either: the joint's speed and acceleration bounds are
# `symgen excite`'s only (left out, a file that gains them keeps its controller and its digest).
EXCLUDED_PART_FIELDS = {"Joint": ("velocity_limit", "acceleration_limit")}
COMMUTATIVE = ("Add", "Mul")


def controller_sha256(robot: Robot) -> str:
    """The hex SHA-256 of the controller-relevant content of ``robot`` (see the module docstring)."""
    text = controller_content(robot)
    return hashlib.sha256(f"symgen-controller-content {CONTENT_VERSION}\n{text}".encode("ascii")).hexdigest()


def controller_content(robot: Robot) -> str:
    """The canonical serialisation the digest is taken over (JSON text, for inspection and tests)."""
    data = _Serializer().value(robot, top=True)
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


class _Serializer:
    def __init__(self) -> None:
        self.digests: dict[se.Basic, str] = {}  # in-process memo of node digests (keyed by the node)

    def value(self, value: Any, top: bool = False) -> Any:
        if value is None:
            return None
        if isinstance(value, bool):
            return f"b:{'true' if value else 'false'}"
        if isinstance(value, int):
            return f"i:{value}"
        if isinstance(value, float):
            return f"f:{value!r}"
        if isinstance(value, str):
            return f"s:{value}"
        if isinstance(value, se.DenseMatrix):
            return {"matrix": [value.rows, value.cols, [self.value(e) for e in value]]}
        if isinstance(value, se.Basic):
            return f"e:{self.expression(value)}"
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            skipped = EXCLUDED_FIELDS if top else EXCLUDED_PART_FIELDS.get(type(value).__name__, ())
            fields = {f.name: self.value(getattr(value, f.name)) for f in dataclasses.fields(value)
                      if f.name not in skipped}
            return {"__class__": type(value).__name__, **fields}
        if isinstance(value, (tuple, list)):
            return [self.value(v) for v in value]
        if isinstance(value, dict):
            return [[self.value(k), self.value(v)] for k, v in value.items()]
        raise TypeError(f"controller digest: no canonical form for {type(value).__name__}")

    def expression(self, root: se.Basic) -> str:
        """The Merkle digest of ``root``, children first (iterative: no recursion limit)."""
        stack: list[tuple[se.Basic, bool]] = [(root, False)]
        while stack:
            node, expanded = stack.pop()
            if node in self.digests:
                continue
            args = node.args if not isinstance(node, se.Number) else ()
            if args and not expanded:
                stack.append((node, True))
                stack.extend((arg, False) for arg in args if arg not in self.digests)
                continue
            kind = _kind(node)
            if args:
                children = [self.digests[arg] for arg in args]
                if kind in COMMUTATIVE:
                    children.sort()
                text = f"{kind}\0{','.join(children)}"
            else:
                text = f"{kind}\0{_leaf(node)}"
            self.digests[node] = hashlib.sha256(text.encode("utf-8")).hexdigest()
        return self.digests[root]


def _kind(node: se.Basic) -> str:
    """The node's kind: "Number" for every number (SymEngine's Half, Integer ... are one kind), a named
    function with its name, else SymEngine's class name (Add, Mul, Pow, sin, Symbol, Pi, ...)."""
    if isinstance(node, se.Number):
        return "Number"
    if isinstance(node, se.FunctionSymbol):
        return f"FunctionSymbol:{node.get_name()}"
    return type(node).__name__


def _leaf(node: se.Basic) -> str:
    """The exact text of a leaf: numbers exactly, a symbol by name, a constant by its name."""
    if isinstance(node, se.RealDouble):
        return float(node).hex()
    if isinstance(node, se.Symbol):
        return node.name
    return str(node)  # Integer, Rational (p/q), pi, E, infinities: exact in SymEngine's text


@functools.cache
def generator_sha256() -> str:
    """SHA-256 of the generator itself: every .py file of the symgen package and every file of its
    templates package (`symgen.templates`), by relative path and bytes, in sorted order.  The version
    string stays 0.1.0 between commits while the generated code changes, so a per-user cache of
    *generated* code (`simulation.controllers.cache_entry`) must be keyed by this as well, or code
    written by an older generator is reused (measured: a `symgen simulate` ran an older Coulomb
    column).  Computed once per process (a few milliseconds)."""
    digest = hashlib.sha256(b"symgen-generator 1\n")
    package = importlib.resources.files("symgen")
    templates = importlib.resources.files("symgen.templates")
    for label, root, pattern in (("symgen", package, "*.py"), ("templates", templates, "*")):
        base = Path(str(root))
        for path in sorted(p for p in base.rglob(pattern) if p.is_file() and "__pycache__" not in p.parts):
            relative = path.relative_to(base).as_posix()
            if label == "symgen" and relative.startswith("templates/"):
                continue  # hashed as the templates package (an installed wheel nests it here)
            digest.update(f"{label}/{relative}\0".encode() + path.read_bytes() + b"\0")
    return digest.hexdigest()
