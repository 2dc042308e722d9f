"""Each input file is read once (issue 26, item 8): what a command parses is what it hashes and writes.

An edit saved while a command runs (here: at once after the parse, by a hook on the parser) must
not reach its output: `generate`'s ``source_sha256`` (and a URDF's ``sources`` hash) are those of
the bytes parsed, and `tune -o` writes the gains into the text it computed them from.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest
from ccode import REPO_ROOT

from symgen.cli import main
from symgen.description import parser

PLANAR3 = REPO_ROOT / "robots" / "planar3.yaml"
PENDULUM = Path(__file__).parent / "urdf" / "pendulum2.urdf"
EDIT = "\n# saved by an editor while symgen ran\n"


def _edit_after_parse(monkeypatch: pytest.MonkeyPatch, *files: Path) -> None:
    """Every file in ``files`` is edited right after the robot file is parsed (its URDF included)."""
    parse = parser.RobotParser.robot

    def parse_then_edit(self, data):  # noqa: ANN001, ANN202 - the parser's own signature
        robot = parse(self, data)
        for file in files:
            file.write_bytes(file.read_bytes().replace(b"</robot>", b"<!-- edited --></robot>")
                             if file.suffix == ".urdf" else file.read_bytes() + EDIT.encode())
        return robot

    monkeypatch.setattr(parser.RobotParser, "robot", parse_then_edit)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def test_generate_hashes_the_bytes_it_parsed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Was: `source_sha256` of the file as it was after the derivation (read a second time), with
    code from the file as it was before: `simulate` then reused a controller for the wrong file."""
    robot = tmp_path / "planar3.yaml"
    shutil.copy(PLANAR3, robot)
    parsed = robot.read_bytes()
    _edit_after_parse(monkeypatch, robot)
    assert main(["generate", str(robot), "-o", str(tmp_path / "out"), "--lang", "python", "-q"]) == 0
    meta = json.loads((tmp_path / "out" / "planar3.json").read_text())
    assert robot.read_bytes() != parsed and meta["source_sha256"] == _sha256(parsed)


def test_urdf_key_hashes_the_bytes_it_parsed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Class: a file the robot file names (`urdf: {file}`): its recorded hash is that of the bytes read."""
    urdf = tmp_path / "pendulum2.urdf"
    shutil.copy(PENDULUM, urdf)
    robot = tmp_path / "arm.yaml"
    robot.write_text("name: arm\nurdf: {file: pendulum2.urdf, base: base, tip: tip}\ntask: [ee_x]\n"
                     "subtasks: [{name: elbow, expr: q2}]\n")
    parsed_robot, parsed_urdf = robot.read_bytes(), urdf.read_bytes()
    _edit_after_parse(monkeypatch, robot, urdf)
    assert main(["generate", str(robot), "-o", str(tmp_path / "out"), "--lang", "python", "-q"]) == 0
    meta = json.loads((tmp_path / "out" / "arm.json").read_text())
    assert urdf.read_bytes() != parsed_urdf
    assert meta["source_sha256"] == _sha256(parsed_robot)
    assert [s["sha256"] for s in meta["sources"]] == [_sha256(parsed_urdf)]


def test_tune_writes_the_gains_into_the_text_it_parsed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Class: `tune -o` read the robot file again to insert the gains, so the new file mixed an edit
    saved meanwhile with gains computed for the old text."""
    robot = tmp_path / "planar3.yaml"
    shutil.copy(PLANAR3, robot)
    _edit_after_parse(monkeypatch, robot)
    assert main(["tune", str(robot), "-o", str(tmp_path / "tuned.yaml")]) == 0
    assert EDIT.strip() in robot.read_text() and EDIT.strip() not in (tmp_path / "tuned.yaml").read_text()


def test_simulate_runs_the_code_it_checked(tmp_path: Path):
    """Class, for generated code: `simulate` decides on one read of the folder (reuse: its digest) and
    ran what a later read found.  The code opened must be what was checked, else one line."""
    from symgen.codegen.cache import GeneratedFolderError
    from symgen.output import replace_output
    from symgen.simulation.controllers import open_controller
    from symgen.simulation.reuse import checked_folder

    folder = tmp_path / "planar3"
    files = {n: (REPO_ROOT / "generated" / "planar3" / n).read_bytes() for n in
             ("planar3.c", "planar3.h", "planar3.py", "planar3.json")}
    replace_output(folder, files, "planar3")
    checked = checked_folder(folder, "planar3")
    files["planar3.py"] += b"# another output\n"
    meta = json.loads(files["planar3.json"])
    meta["files"]["planar3.py"] = _sha256(files["planar3.py"])
    replace_output(folder, {**files, "planar3.json": json.dumps(meta).encode()}, "planar3")
    with pytest.raises(GeneratedFolderError, match="changed while symgen read it"):
        open_controller("python", folder, "planar3", expected=checked)
    assert open_controller("python", folder, "planar3")[1] == meta
