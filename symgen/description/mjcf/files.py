"""The files of one MJCF model, read before MuJoCo sees any: the XML, its <include>s and its assets.

Part of the description stage's MJCF import (:mod:`symgen.description.mjcf`).  MuJoCo's compiler
opens the files a model names itself (includes, meshes, textures, height fields, skins), anywhere on
the file system, and would block on a FIFO or read /dev/zero without end.  So symgen reads them
first, with the same rules as every file it reads (:func:`symgen.description.files.read_regular`:
regular files only, bounded), and hands MuJoCo one XML text and a dictionary of assets (its virtual
file system) under names symgen chose:

* the XML (each file parsed by `defusedxml`: no DTDs, entities or external references) has every
  `<include file>` replaced by the children of the included file's root, as MuJoCo does (paths
  relative to the main file's folder, as MuJoCo resolves them; an include within an include too);
* every file an element names (`<mesh file>`, `<hfield file>`, `<skin file>`) is resolved as MuJoCo
  would (the compiler's `meshdir`, `assetdir`), read, and renamed to `asset<k><suffix>`; the
  compiler's folders are removed.  Texture images change nothing of the dynamics and are not read:
  a `<texture file>` becomes a flat 1 x 1 texture;
* a mesh file outside the main file's folder (after symbolic links) and outside every folder the
  user allowed (`--asset-dir DIR`) is not read.  When the dynamics do not need it (every body whose
  geoms use the mesh has an explicit `<inertial>`, and `<compiler inertiafromgeom>` is not "true";
  or it is "false"), its `file` is replaced by a 1 cm tetrahedron (`vertex`): MuJoCo compiles, the
  bodies keep their `<inertial>` data, and the import lists the meshes it did not read
  (gymnasium-robotics' Fetch: `meshdir="../stls/fetch"`).  When a body takes its inertia from
  it, the model is refused, one line naming the mesh, its file and where it resolves;
* an include outside the main file's folder, any other file outside the allowed folders, a special
  file, one beyond the size limits, an include cycle, an element naming a file symgen does not know
  (`<model file>`), or `<replicate>`s that would make more than 1e4 copies, is refused with one
  line naming the file and the element.

MuJoCo then finds every name in the dictionary and opens nothing itself.

May import: defusedxml, the standard library and :mod:`symgen.description.files` (the bounded read).
"""

from __future__ import annotations

import hashlib
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..files import FileRefusedError, read_regular

MAX_XML_BYTES = 16 << 20  # one XML file
MAX_ASSET_BYTES = 64 << 20  # one mesh, texture, ...
MAX_TOTAL_BYTES = 256 << 20  # everything one model reads
MAX_FILES = 1000  # includes and assets together
MAX_INCLUDE_DEPTH = 16
MAX_COPIES = 1000  # copies <replicate> may make, nested counts multiplied, summed (an arm has tens)
MAX_REPLICATE_WORK = 100_000  # <replicate> expansions x elements of the expanded model (~2 s in MuJoCo)
# geoms on the world body (in <frame>s and <replicate>s too): MuJoCo's compile time grows with their square
# beside any other body's geom (measured with MuJoCo 4.2: 10000 in 0.26 s, 20000 in 1.0 s, 40000 in 3.9 s;
# 800000, 13.6 MB of XML, ran past 10 minutes); the same geoms inside a body compile in linear time
MAX_WORLD_GEOMS = 10_000
MAX_TEXELS = 16 << 20  # builtin textures' width x height, summed (48 MB of RGB)
MAX_HFIELD_SAMPLES = 16 << 20  # file-less height fields' nrow x ncol, summed (64 MB of floats)
MAX_BUILTIN_VERTICES = 10_000  # one builtin mesh (<mesh builtin params>): a cone of 3000 edges took 1.6 s
MAX_GENERATED_POINTS = 10_000  # one <flexcomp> or <composite> (count multiplied; 300 x 300 took 600 MB)
FILE_ATTRIBUTES = {  # element -> (its file attributes, the compiler folder it is relative to)
    "mesh": (("file",), "meshdir"),
    "skin": (("file",), "meshdir"),
    "hfield": (("file",), "assetdir"),
}
TEXTURE_FILES = ("file", "fileright", "fileleft", "fileup", "filedown", "filefront", "fileback")
FOLDERS = ("meshdir", "texturedir", "assetdir")
SUFFIX_RE = re.compile(r"\.[A-Za-z0-9]{1,8}\Z")
# the stand-in of a mesh not read: a tetrahedron of 1 cm edges (MuJoCo needs a volume; no body's
# inertia comes from it, see _needs_mesh)
STAND_IN_VERTICES = "0 0 0  0.01 0 0  0 0.01 0  0 0 0.01"


class MjcfError(ValueError):
    """An MJCF problem, one line, naming the file and the element."""


@dataclass
class ModelFiles:
    """What MuJoCo compiles: the XML text (includes expanded), the assets by the names it uses."""

    path: Path
    xml: str
    assets: dict[str, bytes] = field(default_factory=dict)
    sha256: str = ""  # of every file read, in order
    read: list[str] = field(default_factory=list)  # the files read, relative to the folder
    name: str = "robot"  # <mujoco model>
    unread: list[str] = field(default_factory=list)  # mesh files outside the allowed folders, stood in for


class _Files:
    def __init__(self, path: Path, asset_dirs: tuple[Path, ...] = ()) -> None:
        self.path = path
        self.folder = path.resolve().parent
        self.asset_dirs = tuple(Path(d).resolve() for d in asset_dirs)  # where assets may also be read from
        self.total = 0
        self.digest = hashlib.sha256()
        self.read: list[str] = []
        self.unread: list[str] = []

    def where(self, source: Path) -> str:
        return str(self.path) if source == self.path else f"{self.path} (included {source.name})"

    def inside(self, name: str, base: Path, source: Path, element: str) -> Path:
        """``name`` relative to ``base``, refused unless it stays inside the model's folder."""
        if not name or "\x00" in name:
            raise MjcfError(f"{self.where(source)}: <{element}>: empty file name")
        candidate = (base / name).resolve()
        if not candidate.is_relative_to(self.folder):
            raise MjcfError(f"{self.where(source)}: <{element}> file '{name}': outside the model's folder "
                            f"{self.folder} (refused)")
        return candidate

    def bytes_of(self, file: Path, limit: int, source: Path, element: str) -> bytes:
        if len(self.read) >= MAX_FILES:
            raise MjcfError(f"{self.where(source)}: <{element}>: more than {MAX_FILES} files (refused)")
        try:
            raw = read_regular(file, min(limit, MAX_TOTAL_BYTES - self.total))
        except FileRefusedError as exc:
            raise MjcfError(f"{self.where(source)}: <{element}> file '{self.shown(file)}': {exc}") \
                from None
        self.total += len(raw)
        self.digest.update(hashlib.sha256(raw).digest())
        self.read.append(self.shown(file))
        return raw

    def shown(self, file: Path) -> str:
        """A file as messages name it: relative to the model's folder, else its full path."""
        return str(file.relative_to(self.folder)) if file.is_relative_to(self.folder) else str(file)

    def asset(self, name: str, base: Path, element: str) -> tuple[Path, bool]:
        """``name`` relative to ``base`` (after symbolic links), and whether it may be read: inside the
        model's folder or a folder the user allowed (--asset-dir)."""
        if not name or "\x00" in name:
            raise MjcfError(f"{self.path}: <{element}>: empty file name")
        candidate = (base / name).resolve()
        return candidate, any(candidate.is_relative_to(f) for f in (self.folder, *self.asset_dirs))

    def parse(self, raw: bytes, source: Path):  # noqa: ANN201 - an Element
        from defusedxml import DefusedXmlException
        from defusedxml import ElementTree as SafeXml

        try:
            return SafeXml.fromstring(raw, forbid_dtd=True, forbid_entities=True, forbid_external=True)
        except DefusedXmlException as exc:
            raise MjcfError(f"{self.where(source)}: refused: {type(exc).__name__} (no DTDs or entities in MJCF)") \
                from None
        except SafeXml.ParseError as exc:
            raise MjcfError(f"{self.where(source)}: malformed XML: {exc}") from None

    def expand(self, element, source: Path, stack: tuple[Path, ...]) -> None:  # noqa: ANN001
        """Replace every <include> below ``element`` by the children of the included file's root."""
        for child in list(element):
            if not isinstance(child.tag, str):
                continue
            if child.tag != "include":
                self.expand(child, source, stack)
                continue
            file = self.inside(child.get("file", ""), self.folder, source, "include")
            if file in stack:
                raise MjcfError(f"{self.where(source)}: <include> file '{child.get('file')}': includes itself "
                                "(cycle)")
            if len(stack) >= MAX_INCLUDE_DEPTH:
                raise MjcfError(f"{self.where(source)}: <include>: nested deeper than {MAX_INCLUDE_DEPTH}")
            root = self.parse(self.bytes_of(file, MAX_XML_BYTES, source, "include"), file)
            self.expand(root, file, (*stack, file))
            position = list(element).index(child)
            element.remove(child)
            for offset, item in enumerate(list(root)):
                element.insert(position + offset, item)

    def assets(self, root) -> dict[str, bytes]:  # noqa: ANN001
        """Read every file an element names; rename it in the XML to its key in the returned dict."""
        folders = {name: "" for name in FOLDERS}
        strip = False
        for compiler in root.iter("compiler"):
            for name in FOLDERS:
                if compiler.get(name) is not None:
                    folders[name] = compiler.attrib.pop(name)
            if compiler.get("strippath") is not None:
                strip = compiler.get("strippath") == "true"
        out: dict[str, bytes] = {}
        outside: list = []  # (mesh element, file name, compiler folder, resolved path) not allowed
        for element in root.iter():
            if not isinstance(element.tag, str):
                continue
            named = [a for a in element.attrib if a.startswith("file")]
            if not named:
                continue
            if element.tag == "texture" and all(a in TEXTURE_FILES for a in named):
                for attribute in named:
                    del element.attrib[attribute]
                element.attrib.update(builtin="flat", width="1", height="1")
                continue
            if element.tag not in FILE_ATTRIBUTES or any(a not in FILE_ATTRIBUTES[element.tag][0] for a in named):
                raise MjcfError(f"{self.path}: <{element.tag}> {named[0]}='{element.get(named[0])}': files named by "
                                f"<{element.tag}> are not supported (refused)")
            folder = folders[FILE_ATTRIBUTES[element.tag][1]] or folders["assetdir"]
            for attribute in named:
                name = element.get(attribute, "")
                if strip:
                    name = Path(name).name
                file, allowed = self.asset(name, self.folder / folder, element.tag)
                if not allowed and element.tag == "mesh":
                    outside.append((element, name, folder, file))
                    continue
                if not allowed:
                    raise MjcfError(f"{self.path}: <{element.tag}> file '{name}': {file} is outside the model's "
                                    f"folder {self.folder} (refused; --asset-dir DIR allows a folder)")
                key = f"asset{len(out)}" + (SUFFIX_RE.search(name).group(0).lower() if SUFFIX_RE.search(name) else "")
                out[key] = self.bytes_of(file, MAX_ASSET_BYTES, self.path, element.tag)
                element.set(attribute, key)
        if outside:
            self.stand_in(root, outside)
        return out

    def stand_in(self, root, outside: list) -> None:  # noqa: ANN001
        """The meshes outside the allowed folders: refused when a body's inertia comes from one, else
        each replaced by a small tetrahedron (module docstring)."""
        names = {mesh.get("name") or Path(name).stem: (mesh, name, folder, file)
                 for mesh, name, folder, file in outside}
        needed = _needs_mesh(root, set(names))
        if needed:
            body, mesh_name, why = needed
            mesh, name, folder, file = names[mesh_name]
            via = f" (meshdir '{folder}')" if folder else ""
            raise MjcfError(f"{self.path}: <mesh name='{mesh_name}'> file '{name}'{via}: {file} is outside the "
                            f"model's folder {self.folder}, and body '{body}' takes its inertia from it ({why}): "
                            "--asset-dir DIR lets symgen read meshes from DIR (refused)")
        for mesh, _, _, _ in outside:
            for attribute in [a for a in mesh.attrib if a.startswith("file") or a == "content_type"]:
                del mesh.attrib[attribute]
            mesh.set("vertex", STAND_IN_VERTICES)
        folders = sorted({os.path.relpath(file.parent, self.folder) for _, _, _, file in outside})
        self.unread.append(f"the geometry of {len(outside)} mesh(es) outside the model's folder "
                           f"({', '.join(folders)}): not read, since every body using them has its own <inertial> "
                           "(--asset-dir DIR reads them)")


def _needs_mesh(root, meshes: set[str]) -> tuple[str, str, str] | None:  # noqa: ANN001
    """(body, mesh, why) of a body whose inertia MuJoCo's compiler takes from one of ``meshes`` (a geom of it
    uses the mesh, and the body has no <inertial> or <compiler inertiafromgeom="true">), or None.  A
    mesh that <default> geoms name counts as needed by every body that has no <inertial>."""
    mode = "auto"
    for compiler in root.iter("compiler"):
        mode = compiler.get("inertiafromgeom", mode)
    if mode == "false":
        return None
    defaults = {g.get("mesh") for d in root.iter("default") for g in d.findall("geom")} & meshes
    for body in root.iter("body"):
        if mode != "true" and body.find("inertial") is not None:
            continue
        used = [g.get("mesh") for g in _own_geoms(body) if g.get("mesh") in meshes]
        if used or (defaults and any(g.get("mesh") is None for g in _own_geoms(body))):
            why = '<compiler inertiafromgeom="true">' if mode == "true" else "no <inertial>"
            return body.get("name") or "(unnamed)", used[0] if used else sorted(defaults)[0], why
    return None


def _own_geoms(body):  # noqa: ANN001, ANN202 - Elements
    """The geoms of ``body`` itself (in <frame>s too), not those of the bodies below it."""
    for child in body:
        if not isinstance(child.tag, str) or child.tag == "body":
            continue
        if child.tag == "geom":
            yield child
        else:
            yield from _own_geoms(child)


def _check_copies(root, path: Path) -> None:  # noqa: ANN001
    """<replicate>s bounded before MuJoCo expands them, and the world body's geoms with their copies.
    MuJoCo's expansion is slow beyond linear (measured with MuJoCo 4.2: one <replicate count> of 1000
    compiles in 0.5 s, 3000 in 6 s, 6000 in 40 s; 1000 <replicate>s of one copy each beside 1000 bodies in
    12 s), so both are bounded: the copies made (counts of nested <replicate>s multiplied, summed over every
    <replicate>) at `MAX_COPIES`, and the expansions times the elements of the expanded model at
    `MAX_REPLICATE_WORK`. The world body's geoms: `MAX_WORLD_GEOMS`."""
    totals = {"copies": 0, "expansions": 0, "elements": 0, "world_geoms": 0}

    def walk(element, factor: int, on_world: bool) -> None:  # noqa: ANN001
        for child in element:
            if not isinstance(child.tag, str):
                continue
            totals["elements"] += factor
            if on_world and child.tag == "geom":
                totals["world_geoms"] += factor
                if totals["world_geoms"] > MAX_WORLD_GEOMS:
                    raise MjcfError(f"{path}: <worldbody>: more than {MAX_WORLD_GEOMS} geoms on the world body "
                                    "(refused: MuJoCo's compile time grows with their square)")
            if child.tag != "replicate":
                walk(child, factor, (on_world or child.tag == "worldbody") and child.tag != "body")
                continue
            text = child.get("count", "1").strip()
            if not re.fullmatch(r"[0-9]{1,9}", text):  # str.isdigit() is true of '²', which int() refuses
                raise MjcfError(f"{path}: <replicate> count='{text}': expected a whole number of copies")
            totals["copies"] += factor * int(text)
            totals["expansions"] += factor
            if totals["copies"] > MAX_COPIES:
                raise MjcfError(f"{path}: <replicate> count='{text}': more than {MAX_COPIES} copies (refused)")
            walk(child, factor * int(text), on_world)

    walk(root, 1, False)
    if totals["expansions"] * totals["elements"] > MAX_REPLICATE_WORK:
        raise MjcfError(f"{path}: <replicate>: {totals['expansions']} expansions of a model of {totals['elements']} "
                        f"elements: more than {MAX_REPLICATE_WORK:g} element copies for MuJoCo to make (refused)")


def _check_generated_sizes(root, path: Path) -> None:  # noqa: ANN001
    """What MuJoCo allocates from a few attributes, bounded: a builtin <texture>'s width x height (RGB
    bytes; 60000 x 60000 is 10 GB from one line), a builtin <mesh>'s resolution, a <flexcomp>'s or
    <composite>'s count and a file-less <hfield>'s nrow x ncol (floats)."""
    texels = samples = 0
    for element in root.iter():
        if element.tag == "texture":
            width, height = _whole(element, "width", path), _whole(element, "height", path)
            # a cube or skybox (MuJoCo's default type) has six faces of up to width x width
            texels += width * height if element.get("type") == "2d" else 6 * width * max(width, height)
            if texels > MAX_TEXELS:
                raise MjcfError(f"{path}: <texture> width='{width}' height='{height}': more than {MAX_TEXELS:g} "
                                "texels in the model's textures (refused)")
        elif element.tag == "mesh" and element.get("builtin") is not None:
            vertices = _builtin_vertices(element)
            if vertices > MAX_BUILTIN_VERTICES:
                raise MjcfError(f"{path}: <mesh builtin='{element.get('builtin')}'> params='{element.get('params')}': "
                                f"about {vertices:.3g} vertices, more than {MAX_BUILTIN_VERTICES:g} (refused)")
        elif element.tag in ("flexcomp", "composite"):
            counts = [_number(v) for v in (element.get("count") or "").split()]
            if math.prod(counts) > MAX_GENERATED_POINTS:
                raise MjcfError(f"{path}: <{element.tag}> count='{element.get('count')}': more than "
                                f"{MAX_GENERATED_POINTS:g} points (refused)")
        elif element.tag == "hfield" and element.get("file") is None:
            samples += _whole(element, "nrow", path) * _whole(element, "ncol", path)
            if samples > MAX_HFIELD_SAMPLES:
                raise MjcfError(f"{path}: <hfield> nrow='{element.get('nrow')}' ncol='{element.get('ncol')}': more "
                                f"than {MAX_HFIELD_SAMPLES:g} height samples in the model's height fields (refused)")


def _number(text: str) -> float:
    """A number of an attribute's list, for the bounds only: what is not one is MuJoCo's to refuse (0)."""
    try:
        value = float(text)
    except ValueError:
        return 0.0
    return value if math.isfinite(value) else 0.0


def _builtin_vertices(mesh) -> float:  # noqa: ANN001
    """The vertices MuJoCo makes for a builtin mesh, from its resolution params (its compile time grows
    with them: a cone of 3000 edges took 1.6 s, of 1e5 more than 100 s; a supersphere of resolution 300,
    9e4 vertices, 2.5 s); sphere and hemisphere are bounded by MuJoCo (subdivision <= 4)."""
    params = [abs(_number(v)) for v in (mesh.get("params") or "").split()] + [1.0, 1.0]
    kind = mesh.get("builtin", "").strip()
    if kind in ("supersphere", "supertorus"):
        return params[0] ** 2
    if kind in ("plate", "wedge"):
        return params[0] * params[1]
    return 2 * params[0]  # a cone: a ring of `nedge` vertices at each end


def _whole(element, attribute: str, path: Path) -> int:  # noqa: ANN001
    """A size attribute as MuJoCo reads it (absent: 0); anything but a whole number is MuJoCo's to refuse."""
    text = (element.get(attribute) or "0").strip()
    return int(text) if re.fullmatch(r"[0-9]{1,9}", text) else 0


def read_model_files(path: Path, asset_dirs: tuple[Path, ...] = ()) -> ModelFiles:
    """The model at ``path`` as MuJoCo will compile it (module docstring); ``asset_dirs``: folders
    outside the model's from which its meshes, skins and height fields may also be read."""
    from xml.etree import ElementTree

    for folder in asset_dirs:
        if not Path(folder).is_dir():
            raise MjcfError(f"{path}: --asset-dir {folder}: not a folder")
    files = _Files(path, asset_dirs)
    try:
        raw = read_regular(path, MAX_XML_BYTES)
    except FileRefusedError as exc:
        raise MjcfError(f"{path}: {exc}") from None
    files.digest.update(hashlib.sha256(raw).digest())
    root = files.parse(raw, path)
    if root.tag != "mujoco":
        raise MjcfError(f"{path}: <{root.tag}>: expected a <mujoco> root element")
    has_files = any(isinstance(e.tag, str) and (e.tag == "include" or any(a.startswith("file") for a in e.attrib)
                                                 or any(a in FOLDERS for a in e.attrib)) for e in root.iter())
    _check_copies(root, path)
    _check_generated_sizes(root, path)
    if not has_files:  # MuJoCo reads the text as written: its messages' line numbers are the file's
        text = raw.decode("utf-8", errors="replace")
        return ModelFiles(path, text, {}, files.digest.hexdigest(), [], root.get("model") or "robot")
    files.expand(root, path, (path.resolve(),))
    _check_copies(root, path)  # the included files' too
    _check_generated_sizes(root, path)
    assets = files.assets(root)
    text = ElementTree.tostring(root, encoding="unicode")
    return ModelFiles(path, text, assets, files.digest.hexdigest(), files.read, root.get("model") or "robot",
                      files.unread)


def is_mjcf(path: str | Path) -> bool:
    """Whether ``path`` is an MJCF file (a <mujoco> root); False for anything unreadable (the URDF
    reader then reports it)."""
    try:
        raw = read_regular(Path(path), MAX_XML_BYTES)
    except (FileRefusedError, OSError):
        return False
    head = raw[:4096].lstrip()
    # a comment's body cannot hold "-->", so each comment matches one way (".*?" backtracked
    # exponentially over TALOS's leading comments: the import hung)
    return bool(re.match(rb"(<\?xml[^>]*\?>\s*)?(<!--(?:[^-]|-(?!->))*-->\s*)*<mujoco(include)?[\s>/]", head))
