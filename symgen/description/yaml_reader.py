"""Robot file bytes -> plain YAML data (dicts, lists, scalars), refusing what YAML allows but a robot file must not.

Part of the description stage.  Refused here, each as one :class:`~symgen.errors.RobotFileError`: anything
but a regular file (a device or a FIFO: :mod:`.files`), files over :data:`MAX_FILE_BYTES`, non-UTF-8 text,
malformed YAML, nesting deep enough to exhaust the recursion limit, anchors and aliases (no billion-laughs
expansion), merge keys (`<<:`), and a key given twice in one mapping at any depth (PyYAML keeps the last one
silently, so a second `tool:` would win without a word).

Numbers are resolved as YAML 1.2's core schema does for decimals, not as PyYAML's YAML 1.1: a plain scalar
that either version reads as a number must be a plain decimal (`10`, `-0.5`, `1e3`, `.inf`), else the key
path is named.  YAML 1.1 reads `010` as 8, `1:30` as 90, `0x1F` as 31 and `1_0.0` as 10, where a reader of the
file (or YAML 1.2, or Pinocchio for the same URDF text) sees 10, a time, a hex code and a typo.

May import: errors, the modules of its own package.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from ..errors import RobotFileError
from .files import FileRefusedError, read_regular

MAX_FILE_BYTES = 1 << 20
INT_TAG, FLOAT_TAG, REFUSED_TAG = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float", "tag:symgen:number-form"
# the decimal forms both YAML versions read alike (an integer without a leading zero; a float with digits)
DECIMAL_INT = re.compile(r"[-+]?(0|[1-9][0-9]*)\Z")
DECIMAL_FLOAT = re.compile(r"[-+]?([0-9]+\.[0-9]*|\.[0-9]+|[0-9]+(?=[eE]))([eE][-+]?[0-9]+)?\Z"
                           r"|[-+]?\.(inf|Inf|INF)\Z|\.(nan|NaN|NAN)\Z")
# what YAML 1.1 (PyYAML) or YAML 1.2 (core schema) would read as a number: octal, hex, binary, sexagesimal,
# underscores, leading zeros; refused unless it is one of the decimals above
NUMBER_LIKE = re.compile(r"[-+]?(0[bBoOxX][0-9a-fA-F_]*|[0-9_][0-9_]*(:[0-5]?[0-9])*(\.[0-9_]*)?([eE][-+]?[0-9]+)?"
                         r"|\.[0-9_]+([eE][-+]?[0-9]+)?)\Z")


def _resolvers() -> dict:
    """SafeLoader's implicit resolvers with its int and float ones replaced by the rule above."""
    table = {first: [(tag, regexp) for tag, regexp in entries if tag not in (INT_TAG, FLOAT_TAG)]
             for first, entries in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    for first in "-+0123456789.":
        table.setdefault(first, [])
        table[first] = [(FLOAT_TAG, DECIMAL_FLOAT), (INT_TAG, DECIMAL_INT), (REFUSED_TAG, NUMBER_LIKE),
                        *table[first]]
    return table


class NodeError(Exception):
    """A problem at ``node`` (a yaml.Node); the reader turns it into the node's key path."""

    def __init__(self, node: yaml.Node, message: str) -> None:
        super().__init__(message)
        self.node, self.message = node, message


class DuplicateKeyError(Exception):
    """A key seen twice in ``mapping`` (a yaml.MappingNode), at the two 1-based lines."""

    def __init__(self, mapping: yaml.MappingNode, key: str, first: int, second: int) -> None:
        super().__init__(key)
        self.mapping, self.key, self.first, self.second = mapping, key, first, second


class _StrictLoader(yaml.SafeLoader):
    """Safe loader without aliases, merge keys and duplicate keys; decimal numbers only."""

    yaml_implicit_resolvers = _resolvers()

    def compose_node(self, parent, index):  # noqa: ANN001, ANN201 - PyYAML signature
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.YAMLError(f"YAML aliases are not allowed (line {event.start_mark.line + 1})")
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):  # noqa: ANN001, ANN201 - PyYAML signature
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, int] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":  # would merge keys past the duplicate test
                    raise NodeError(key_node, "merge keys (<<) are not allowed: write the keys out")
                key, line = self.construct_object(key_node, deep=True), key_node.start_mark.line + 1
                try:
                    if key in seen:
                        raise DuplicateKeyError(node, str(key), seen[key], line)
                    seen[key] = line
                except TypeError:  # an unhashable key: the constructor below reports it
                    continue
        return super().construct_mapping(node, deep)


def _refused_number(loader: yaml.SafeLoader, node: yaml.Node) -> None:
    raise NodeError(node, f"number form {node.value!r} is not allowed (YAML 1.1 and 1.2 read it differently, or "
                          "it is no decimal): write a plain decimal such as 10 or 0.5, or quote an expression")


_StrictLoader.add_constructor(REFUSED_TAG, _refused_number)


def read_yaml(path: str) -> Any:
    """The YAML document of the file at ``path``, or a RobotFileError naming the file (and key path)."""
    return read_yaml_text(read_text(path), path)


def read_text(path: str) -> str:
    """The text of the file at ``path``, read once (a caller that needs the text and what it parses
    to, or its hash, keeps this text: reading the file again could see a later edit)."""
    try:
        raw_bytes = read_regular(path, MAX_FILE_BYTES)
    except FileRefusedError as exc:
        raise RobotFileError(path, "", str(exc)) from None
    try:
        return raw_bytes.decode("utf-8")
    except UnicodeDecodeError:
        raise RobotFileError(path, "", "file is not UTF-8 text") from None


def read_yaml_text(text: str, path: str) -> Any:
    """The YAML document of ``text`` by the same rules (``path`` names it in errors): what `symgen import`
    writes is read back this way before it is written."""
    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise RobotFileError(path, "", f"file larger than {MAX_FILE_BYTES} bytes")
    loader = _StrictLoader(text)
    try:
        root = loader.get_single_node()
        return loader.construct_document(root) if root is not None else None
    except DuplicateKeyError as exc:
        where = _join(_node_path(root, exc.mapping), exc.key)
        raise RobotFileError(path, where, f"duplicate key (lines {exc.first} and {exc.second})") from None
    except NodeError as exc:
        raise RobotFileError(path, _node_path(root, exc.node), exc.message) from None
    except yaml.YAMLError as exc:
        reason = str(exc).replace("\n", " ")
        raise RobotFileError(path, "", f"malformed YAML: {reason}") from None
    except RecursionError:
        raise RobotFileError(path, "", "malformed YAML: nested too deeply") from None
    finally:
        loader.dispose()


def _node_path(root: yaml.Node, target: yaml.Node) -> str:
    """The key path (`links[1].inertia`) of ``target`` inside ``root``; an iterative search, since
    the nesting may be deep."""
    stack: list[tuple[yaml.Node, str]] = [(root, "")]
    while stack:
        node, where = stack.pop()
        if node is target:
            return where
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                if key is target:
                    return _join(where, str(key.value))
                stack.append((value, _join(where, str(key.value))))
        elif isinstance(node, yaml.SequenceNode):
            stack += [(value, f"{where}[{i}]") for i, value in enumerate(node.value)]
    return ""


def _join(key: str, name: str) -> str:
    return f"{key}.{name}" if key else name
