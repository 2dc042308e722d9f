"""Issue 26's untrusted-input classes, each tested as a class (the corpora hold one file per case).

* Number spellings in a robot file (item 7): a hypothesis property over every YAML spelling of a
  number (signs, leading zeros, underscores, sexagesimal colons, 0x/0o/0b prefixes, points,
  exponents): the strict loader either refuses it naming the key, or reads the value YAML 1.2's
  core schema reads, and never one that YAML 1.1 reads differently.
* Strings of a URDF that reach the imported file (item 5): a hypothesis property over every name a
  URDF carries (robot, links, joints, and the file's own name) with line breaks (YAML 1.1 counts NEL,
  LS and PS too), `#`, quotes and colons: the written file loads with the strict loader to the same
  data as the same URDF with plain names.
* What a path may name (item 20): a device, a FIFO, a folder, for the robot file, the `urdf:` key's
  file and `symgen import`'s URDF: one line, exit 2, within seconds.
* Options of `import` (item 12): a non-finite or too large snap tolerance.
* Number spellings in a quoted expression: the same property through `symgen.expr`.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symgen.api import robot_from_text
from symgen.description.urdf import chain_yaml, read_chain
from symgen.description.yaml_reader import read_yaml_text
from symgen.errors import RobotFileError
from symgen.expr import ExpressionError, parse

REPO = Path(__file__).resolve().parents[1]
BAD_ROBOT = REPO / "tests" / "bad_robots" / "boolean_number.yaml"

# YAML 1.2 core schema (yaml.org/spec/1.2.2, 10.3.2), written out independently of the loader
CORE_INT = [(re.compile(r"[-+]?[0-9]+\Z"), lambda s: int(s, 10)),
            (re.compile(r"0o[0-7]+\Z"), lambda s: int(s[2:], 8)),
            (re.compile(r"0x[0-9a-fA-F]+\Z"), lambda s: int(s[2:], 16))]
CORE_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?\Z")


def core_value(text: str) -> int | float | None:
    for pattern, convert in CORE_INT:
        if pattern.match(text):
            return convert(text)
    if CORE_FLOAT.match(text):
        return float(text)
    return None


def yaml11_value(text: str) -> object:
    return yaml.safe_load(f"links:\n  - {{mass: {text}}}\n")["links"][0]["mass"]


digits = st.text("0123456789_", min_size=1, max_size=4)
spellings = st.one_of(
    st.builds(lambda sign, prefix, body: sign + prefix + body, st.sampled_from(["", "-", "+"]),
              st.sampled_from(["", "0", "00", "0x", "0o", "0b", "0X"]), st.text("0123456789abcdefABCDEF_", max_size=4)),
    st.builds(lambda sign, whole, colon, point, frac, exp: sign + whole + colon + point + frac + exp,
              st.sampled_from(["", "-", "+"]), digits, st.sampled_from(["", ":30", ":5:07", ":"]),
              st.sampled_from(["", "."]), st.text("0123456789_", max_size=3),
              st.sampled_from(["", "e3", "E-2", "e+05", "e"])),
)


@settings(max_examples=1500, deadline=None, derandomize=True, database=None)
@given(spellings)
def test_yaml_number_spellings_are_refused_or_read_as_yaml_1_2(text: str):
    """Never a silent YAML 1.1 reading: refused with the key named, a YAML 1.2 core value, or text."""
    try:
        ours = read_yaml_text(f"links:\n  - {{mass: {text}}}\n", "robot.yaml")["links"][0]["mass"]
    except RobotFileError as exc:
        if "malformed YAML" in str(exc):  # so it is for YAML 1.1 too
            with pytest.raises(yaml.YAMLError):
                yaml11_value(text)
            return
        assert str(exc).startswith("robot.yaml: links[0].mass: number form ") and "\n" not in str(exc)
        return
    old, core = yaml11_value(text), core_value(text)
    if isinstance(ours, bool) or not isinstance(ours, int | float):  # left as text: the expression parser's
        assert core is None and not isinstance(old, int | float), (text, old, core)
        return
    assert core is not None and ours == core, (text, ours, core)
    assert not isinstance(old, int | float) or isinstance(old, bool) or old == ours, (text, ours, old)


@settings(max_examples=600, deadline=None, derandomize=True, database=None)
@given(spellings)
def test_quoted_number_spellings_are_refused_or_read_as_yaml_1_2(text: str):
    """The same spellings quoted, i.e. read by `symgen.expr` (Python reads 0x1F as 31, 1_0 as 10): refused,
    or the value YAML 1.2's core schema gives the unquoted text, never another one."""
    try:
        value = parse(text, {})
    except ExpressionError as exc:
        assert "\n" not in str(exc)
        return
    core = core_value(text)
    assert core is not None and float(value) == core, (text, value, core)


def test_merge_key_is_refused_at_any_depth():
    for text in ("<<: {name: x}\n", "a: {b: {<<: {c: 1}, d: 2}}\n", "a:\n  - <<: {c: 1}\n"):
        with pytest.raises(RobotFileError, match=r"<<: merge keys \(<<\) are not allowed"):
            read_yaml_text(text, "robot.yaml")


# -- the strings of a URDF ----------------------------------------------------------------------
LINK = {"mass": "1", "com": "0.1 0 0"}
XML_CHARS = st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00\ufffe\uffff",
                          min_codepoint=1).filter(lambda c: c in "\t\n\r" or ord(c) >= 0x20)
HOSTILE = st.lists(st.one_of(st.sampled_from(["\n", "\r", "\x85", "\u2028", "\u2029", "#", "'", '"', ": ", "- ",
                                              "controller: {alpha: 1}", "{", "}", "\\", "\t", "&", "<"]),
                             XML_CHARS), min_size=1, max_size=8).map("".join)


def urdf_text(robot: str, links: list[str], joints: list[str]) -> bytes:
    root = ET.Element("robot", name=robot)
    for name in links:
        link = ET.SubElement(root, "link", name=name)
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz="0.1 0 0")
        ET.SubElement(inertial, "mass", value="1")
        ET.SubElement(inertial, "inertia", ixx="0.01", iyy="0.02", izz="0.02", ixy="0", ixz="0", iyz="0")
    for k, name in enumerate(joints):
        joint = ET.SubElement(root, "joint", name=name, type="revolute")
        ET.SubElement(joint, "parent", link=links[k])
        ET.SubElement(joint, "child", link=links[k + 1])
        ET.SubElement(joint, "origin", xyz="0 0 0.3" if k else "0 0 0", rpy="0 1.5708 0")
        ET.SubElement(joint, "axis", xyz="0 1 0")
        ET.SubElement(joint, "limit", lower="-2", upper="2", effort="50", velocity="1")
    return ET.tostring(root)


def imported_data(folder: Path, file: str, robot: str, links: list[str], joints: list[str]) -> dict:
    path = folder / file
    path.write_bytes(urdf_text(robot, links, joints))
    chain = read_chain(path, links[0], links[-1], 1e-3)
    text = chain_yaml(chain, str(path), links[0], links[-1], 1e-3, {"alpha": "1"}, f"note {joints[0]}")
    robot_from_text(text, "imported.yaml")  # the strict loader and parser accept what import writes
    return read_yaml_text(text, "imported.yaml")


@settings(max_examples=25, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(HOSTILE, min_size=7, max_size=7, unique=True))
def test_urdf_strings_cannot_add_keys_to_the_imported_file(tmp_path: Path, names: list[str]):
    file = names[0].replace("/", "_").replace("\x00", "_")[:100] + ".urdf"
    hostile = imported_data(tmp_path, file, names[1] * 20, names[2:5], names[5:7])
    plain = imported_data(tmp_path, "plain.urdf", "arm", ["base", "l1", "l2"], ["j1", "j2"])
    assert re.fullmatch(r"[a-z][a-z0-9_]{0,63}", hostile.pop("name"))
    plain.pop("name")
    assert hostile == plain


def test_long_robot_name_imports():
    """A `<robot name>` of any length gives a valid name (at most 64 characters)."""
    root = Path(os.environ.get("TMPDIR", "/tmp"))
    data = imported_data(root, f"long-{os.getpid()}.urdf", "Very_Long " * 30, ["base", "l1", "l2"], ["j1", "j2"])
    assert len(data["name"]) <= 64 and data["name"].startswith("very_long_")


def test_octal_looking_urdf_number_is_decimal(tmp_path: Path):
    """URDF `xyz="010 0 0"` is 10 m, as Pinocchio reads it, in the imported file too (was 8)."""
    path = tmp_path / "arm.urdf"
    path.write_bytes(urdf_text("arm", ["base", "l1", "l2"], ["j1", "j2"]).replace(b'xyz="0 0 0.3"', b'xyz="010 0 0"'))
    text = chain_yaml(read_chain(path, "base", "l2", 0), str(path), "base", "l2", 0)
    robot = robot_from_text(text, "arm.yaml")
    assert robot.joints[1].origin[0].xyz[0] == 10


# -- what a path may name -----------------------------------------------------------------------
def run(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "symgen.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=60)


def special_files(tmp_path: Path) -> list[str]:
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    return ["/dev/zero", str(fifo), str(tmp_path)]


def test_devices_fifos_and_folders_are_refused(tmp_path: Path):
    kinds = {"/dev/zero": "a character device", "fifo": "a FIFO", "folder": "a folder"}
    for path in special_files(tmp_path):
        kind = kinds.get(path) or kinds["fifo" if path.endswith("fifo.yaml") else "folder"]
        for args in (["check", path], ["import", path, "--base", "base"]):
            done = run(*args)
            assert done.returncode == 2, (args, done.stderr)
            assert done.stderr.strip() == f"error: {path}: not a regular file ({kind})", done.stderr
        robot = tmp_path / "robot.yaml"
        robot.write_text(BAD_ROBOT.read_text().replace("gravity: [0, 0, true]\n", "")
                         .split("joints:")[0].replace("convention: standard\n", "")
                         + f"urdf: {{file: {path}, base: base, tip: l1}}\ntask: [ee_x]\n")
        done = run("check", str(robot))
        assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
        assert f"urdf: {path}: not a regular file ({kind})" in done.stderr


@pytest.mark.parametrize("tolerance", ["nan", "inf", "-inf", "-1e-3", "0.5"])
def test_snap_tolerance_must_be_finite_and_below_half_the_grid(tolerance: str, tmp_path: Path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_bytes(urdf_text("arm", ["base", "l1", "l2"], ["j1", "j2"]))
    done = run("import", str(urdf), "--base", "base", f"--snap-tolerance={tolerance}", "-o", str(tmp_path / "a.yaml"))
    assert done.returncode == 2 and done.stderr.startswith("error: --snap-tolerance: expected a finite angle")
    assert len(done.stderr.strip().splitlines()) == 1 and not (tmp_path / "a.yaml").exists()
    with pytest.raises(ValueError, match="snap tolerance"):
        read_chain(urdf, "base", "l2", float(tolerance))
    assert math.isfinite(0.1)


def test_import_prints_urdf_names_escaped(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """A link named with a line break and a terminal escape (`&#10;`, `&#27;` is not XML, so U+009B, the
    one-character CSI): the summary line and the snap lines name it escaped, each on one line."""
    from symgen.cli import main

    tip = "tip\n\u009b31mred"
    path = tmp_path / "arm.urdf"
    path.write_bytes(urdf_text("arm", ["base", "l1", tip], ["j1\n\u009b2J", "j2"]))
    out = tmp_path / "arm.yaml"
    assert main(["import", str(path), "--base", "base", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    for line in (captured.out + captured.err).splitlines():
        assert "\u009b" not in line
    summary = [line for line in captured.out.splitlines() if line.startswith("symgen import")]
    assert len(summary) == 1 and "tip\\n\\x9b31mred" in summary[0]
    assert any("j1\\n\\x9b2J" in line for line in captured.err.splitlines())  # the snap of its rpy 1.5708
