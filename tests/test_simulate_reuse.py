"""`symgen simulate` reuses generated code by the controller digest, and runs only code it checked.

Editing only `simulation:` (or comments, or the formatting) keeps <name>.json's ``controller_sha256``
and the controller is reused; any controller-relevant edit regenerates.  Nothing is looked up
relative to the current folder; every file (the .py included) is checked against the metadata
before it is compiled or imported; folders of another user, or writable by group or others, are
refused.  Evidence of (re)generation is timing-free: a counter on `symgen.codegen.generate`, the
cache entries, and the progress line of the command.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest
from test_controller_digest import ARM, COMMENTS, CONTROLLER_EDITS, REFORMAT, SIMULATION_ONLY, edited, write

import symgen
import symgen.codegen
from symgen.cli import main
from symgen.codegen.cache import GeneratedFolderError
from symgen.codegen.digest import controller_sha256, generator_sha256
from symgen.simulation import cache_entry, simulate

pytest.importorskip("pinocchio")


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err


# -- real runs: reuse by the digest ----------------------------------------------------------------
@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict]:
    """A private cache for this module, and a counter of `generate` calls (the real generate runs)."""
    root = tmp_path_factory.mktemp("reuse")
    calls: list[str] = []
    real = symgen.codegen.generate

    def counting(robot: symgen.Robot, *args: object, **kwargs: object) -> object:
        calls.append(robot.path)
        return real(robot, *args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(root / "xdg"))
        patch.setattr(symgen.codegen, "generate", counting)
        yield {"root": root, "calls": calls}


def entries(runs: dict) -> list[str]:
    folder = runs["root"] / "xdg" / "symgen" / "generated"
    return sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []


def run_cli(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    status = main(args)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_simulation_edits_reuse_the_controller_and_controller_edits_regenerate(
        runs: dict, capsys: pytest.CaptureFixture[str]):
    root, calls = runs["root"], runs["calls"]
    before = len(calls)
    base = write(root / "base", ARM)
    status, out, err = run_cli(["simulate", str(base), "--no-plots", "--out", str(root / "sim-base")], capsys)
    assert status == 0, err
    assert "generating it into" in out and len(calls) == before + 1
    entry = cache_entry(symgen.load_robot(base))
    assert entries(runs) == [entry.name]
    assert entry.name == f"reuse3-{controller_sha256(symgen.load_robot(base))[:16]}-{generator_sha256()[:12]}"
    meta = json.loads((entry / "reuse3.json").read_text())
    assert meta["controller_sha256"] == controller_sha256(symgen.load_robot(base))
    assert (entry.stat().st_mode & 0o777) == 0o700

    # only simulation: (task, duration, pass, q0), comments and formatting edited: no regeneration
    same = write(root / "same", edited(a=SIMULATION_ONLY, b=COMMENTS, c=REFORMAT))
    for controller in ("c", "python"):
        status, out, err = run_cli(["simulate", str(same), "--no-plots", "--controller", controller,
                                    "--out", str(root / f"sim-same-{controller}")], capsys)
        assert status == 0, err
        assert "generating" not in out
        summary = json.loads((root / f"sim-same-{controller}" / "summary.json").read_text())
        assert summary["generated_from"] == str(entry) and summary["duration"] == pytest.approx(0.08)
    assert len(calls) == before + 1 and entries(runs) == [entry.name]
    result = simulate(symgen.load_robot(same), duration=0.01)  # the API decides the same way
    assert result.source == entry and len(calls) == before + 1

    # a gain changed (through the API) and a link mass (through the CLI): a new controller each
    gain = symgen.load_robot(write(root / "gain", edited(a=CONTROLLER_EDITS["gain Kr"])))
    result = simulate(gain, duration=0.01)
    assert len(calls) == before + 2 and result.source == cache_entry(gain) != entry
    mass = write(root / "mass", edited(a=CONTROLLER_EDITS["link mass"], b=SIMULATION_ONLY))
    status, out, err = run_cli(["simulate", str(mass), "--no-plots", "--out", str(root / "sim-mass")], capsys)
    assert status == 0, err
    assert "generating it into" in out and len(calls) == before + 3
    assert len(entries(runs)) == 3
    # and each is reused from then on
    assert simulate(gain, duration=0.01).source == cache_entry(gain) and len(calls) == before + 3


def test_another_generator_does_not_reuse_the_cache_entry(runs: dict, tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch):
    """The version string stays the same between commits while the generated code changes: a cache
    entry written by other generator code (another `generator_sha256`) is not reused, the controller
    is generated again into an entry of its own, and the first entry is left as it was."""
    calls = runs["calls"]
    robot = symgen.load_robot(write(tmp_path / "base", ARM))
    first = simulate(robot, duration=0.01).source  # generated now or by the test above
    stamp = {p.name: p.stat().st_mtime_ns for p in first.iterdir()}
    before = len(calls)
    import symgen.simulation.controllers as controllers

    monkeypatch.setattr(controllers, "generator_sha256", lambda: "f" * 64)
    second = simulate(robot, duration=0.01).source
    assert second != first and second.name.endswith("-" + "f" * 12) and len(calls) == before + 1
    assert {p.name: p.stat().st_mtime_ns for p in first.iterdir()} == stamp


def test_named_folder_is_reused_by_digest_else_the_cache(runs: dict, tmp_path: Path):
    """`simulate(folder=DIR)`: DIR when its controller_sha256 is this controller's, whatever the bytes
    of the robot file (source_sha256 differs); else the cache (DIR is never written)."""
    calls = runs["calls"]
    base = symgen.load_robot(write(tmp_path / "base", ARM))
    simulate(base, duration=0.01)  # the cache holds this controller (generated by the test above, or now)
    folder = tmp_path / "mine"
    shutil.copytree(cache_entry(base), folder)
    before = len(calls)
    commented = symgen.load_robot(write(tmp_path / "commented", edited(a=COMMENTS, b=SIMULATION_ONLY)))
    assert simulate(commented, duration=0.01, folder=folder).source == folder and len(calls) == before
    meta = json.loads((folder / "reuse3.json").read_text())
    meta["controller_sha256"] = "0" * 64
    (folder / "reuse3.json").write_text(json.dumps(meta))
    assert simulate(commented, duration=0.01, folder=folder).source == cache_entry(base)
    assert len(calls) == before


# -- issue 26 item 2: nothing relative to the current folder, every file checked ---------------------
MARKER = "PLANTED-CODE-RAN"


def plant(folder: Path, name: str = "reuse3") -> None:
    """Add code to the .py that leaves a marker file when imported (json and its hashes unchanged)."""
    path = folder / f"{name}.py"
    lines = path.read_text().splitlines(keepends=True)
    lines.insert(4, f"open({MARKER!r}, 'w').write('ran')\n")
    path.write_text("".join(lines))


@pytest.fixture
def output(runs: dict, tmp_path: Path) -> tuple[Path, Path]:
    """The robot file and a copy of its generated folder (from the module's cache), modes 0755/0644."""
    robot = write(tmp_path, ARM)
    source = cache_entry(symgen.load_robot(robot))
    if not source.exists():
        simulate(symgen.load_robot(robot), duration=0.01)
    folder = tmp_path / "out"
    shutil.copytree(source, folder)
    folder.chmod(0o755)
    for file in folder.iterdir():
        file.chmod(0o644)
    return robot, folder


def test_planted_generated_folder_in_the_cwd_is_never_imported(output: tuple[Path, Path], tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch,
                                                               capsys: pytest.CaptureFixture[str]):
    robot, folder = output
    work = tmp_path / "cwd"
    planted = work / "generated" / "reuse3"
    planted.parent.mkdir(parents=True)
    shutil.copytree(folder, planted)
    plant(planted)
    shutil.copy(robot, work / "arm.yaml")  # the same bytes: source_sha256 in the planted json matches
    meta = json.loads((planted / "reuse3.json").read_text())
    assert meta["source_sha256"] == hashlib.sha256((work / "arm.yaml").read_bytes()).hexdigest()
    monkeypatch.chdir(work)
    status, out, err = run_cli(["simulate", "arm.yaml", "--controller", "python", "--no-plots", "--out", "sim"],
                               capsys)
    assert status == 0, err
    assert not (work / MARKER).exists()
    assert json.loads((work / "sim" / "summary.json").read_text())["generated_from"] != str(planted)
    # named explicitly, the edited .py is refused before it is imported, through the CLI and the API
    status, out, err = run_cli(["simulate", "arm.yaml", "--controller", "python", "--generated", "generated/reuse3",
                                "--no-plots", "--out", "sim2"], capsys)
    assert status == 2 and one_line(err) and "reuse3.py: does not match reuse3.json (SHA-256 differs)" in err
    for kwargs in ({"folder": "generated/reuse3"}, {"generated": "generated/reuse3"}):
        with pytest.raises(GeneratedFolderError, match="SHA-256 differs"):
            simulate(symgen.load_robot("arm.yaml"), duration=0.01, controller="python", **kwargs)
    assert not (work / MARKER).exists() and not (work / "sim2").exists()


def test_edited_c_is_refused_before_it_is_compiled(output: tuple[Path, Path], capsys: pytest.CaptureFixture[str]):
    robot, folder = output
    with (folder / "reuse3.c").open("a") as stream:
        stream.write("\n/* edited */\n")
    status, _, err = run_cli(["simulate", str(robot), "--generated", str(folder), "--no-plots", "--out",
                              str(folder.parent / "sim")], capsys)
    assert status == 2 and one_line(err) and "reuse3.c: does not match reuse3.json (SHA-256 differs)" in err


@pytest.mark.parametrize(("target", "mode", "message"), [
    ("folder", 0o775, "the folder is writable by group or others (mode 775)"),
    ("folder", 0o757, "the folder is writable by group or others (mode 757)"),
    ("reuse3.py", 0o664, "the file is writable by group or others (mode 664)"),
    ("reuse3.json", 0o646, "the file is writable by group or others (mode 646)"),
])
def test_group_or_other_writable_folder_is_refused(output: tuple[Path, Path], target: str, mode: int, message: str,
                                                   capsys: pytest.CaptureFixture[str]):
    robot, folder = output
    plant(folder)  # were it imported, the marker would appear
    (folder if target == "folder" else folder / target).chmod(mode)
    for controller in ("c", "python"):
        status, out, err = run_cli(["simulate", str(robot), "--generated", str(folder), "--controller", controller,
                                    "--no-plots", "--out", str(folder.parent / "sim")], capsys)
        assert status == 2 and one_line(err) and err.startswith("error: --generated: ") and message in err, err
    with pytest.raises(GeneratedFolderError, match="writable by group or others"):
        simulate(symgen.load_robot(robot), duration=0.01, folder=folder, controller="python")
    assert not Path(MARKER).exists() and not (folder.parent / "sim").exists()


@pytest.mark.skipif(os.getuid() != 0, reason="giving a folder to another user needs root")
def test_folder_of_another_user_is_refused(output: tuple[Path, Path], capsys: pytest.CaptureFixture[str]):
    robot, folder = output
    for target in (folder / "reuse3.h", folder):
        os.chown(target, 65534, -1)
        status, _, err = run_cli(["simulate", str(robot), "--generated", str(folder), "--no-plots", "--out",
                                  str(folder.parent / "sim")], capsys)
        assert status == 2 and one_line(err) and "is owned by uid 65534, not by you (uid 0)" in err


def test_symbolic_link_and_malformed_metadata_are_refused(output: tuple[Path, Path], tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]):
    robot, folder = output
    elsewhere = tmp_path / "elsewhere.py"
    shutil.move(folder / "reuse3.py", elsewhere)
    (folder / "reuse3.py").symlink_to(elsewhere)
    args = ["simulate", str(robot), "--generated", str(folder), "--controller", "python", "--no-plots", "--out",
            str(tmp_path / "sim")]
    status, _, err = run_cli(args, capsys)
    assert status == 2 and one_line(err) and "reuse3.py: the file is a symbolic link; refusing it" in err
    (folder / "reuse3.py").unlink()
    shutil.move(elsewhere, folder / "reuse3.py")
    meta = json.loads((folder / "reuse3.json").read_text())
    meta["files"]["../reuse3.py"] = meta["files"].pop("reuse3.py")
    (folder / "reuse3.json").write_text(json.dumps(meta))
    status, _, err = run_cli(args, capsys)
    assert status == 2 and one_line(err) and "not a plain file name" in err


def test_tampered_cache_entry_is_refused_not_imported(runs: dict, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]):
    """The cache is private, but a file in it that no longer matches its metadata is still not run."""
    text = edited(a=CONTROLLER_EDITS["viscous friction"])
    robot = symgen.load_robot(write(tmp_path, text))
    simulate(robot, duration=0.01)
    entry = cache_entry(robot)
    plant(entry)
    monkeypatch.chdir(tmp_path)
    status, _, err = run_cli(["simulate", "arm.yaml", "--controller", "python", "--no-plots", "--out", "sim"], capsys)
    assert status == 2 and one_line(err) and "SHA-256 differs" in err and f"delete {entry}/ to regenerate" in err
    assert not (tmp_path / MARKER).exists()


def test_generated_dir_runs_as_it_is_with_a_note_only_for_another_controller(
        output: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    robot, folder = output
    runs = {"comments": edited(a=COMMENTS, b=SIMULATION_ONLY), "gain": edited(a=CONTROLLER_EDITS["gain Kr"])}
    notes = {}
    for label, text in runs.items():
        path = write(tmp_path / label, text)
        status, out, err = run_cli(["simulate", str(path), "--generated", str(folder), "--no-plots", "--out",
                                    str(tmp_path / f"sim-{label}")], capsys)
        assert status == 0, err
        assert "generating" not in out
        notes[label] = "(controller_sha256 differs); simulating the code in it as it is" in out
    assert notes == {"comments": False, "gain": True}


MALFORMED = {
    "not JSON": b"{\"robot\": ",
    "not UTF-8": b"\xff\xfe{}",
    "a list": b"[1, 2]",
    "n and m of the wrong type": b'{"robot": "reuse3", "generator": "symgen x", "n": "three", "m": null, "p": {}}',
    "files not a map": None,  # the real metadata, "files": []
    "p not a number": None,  # the real metadata, "p": "seven" (the files still match)
    "state not a mapping": None,  # the real metadata, "state": 5
}


def _malformed(folder: Path, case: str) -> None:
    meta = json.loads((folder / "reuse3.json").read_text())
    edits = {"files not a map": {"files": []}, "p not a number": {"p": "seven"}, "state not a mapping": {"state": 5}}
    data = MALFORMED[case] if MALFORMED[case] is not None else json.dumps({**meta, **edits[case]}).encode()
    (folder / "reuse3.json").write_bytes(data)


def test_malformed_metadata_in_the_cwd_is_never_read(output: tuple[Path, Path], tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]):
    """Was (before ./generated was no longer searched): a malformed ./generated/<name>/<name>.json
    crashed `simulate` with a traceback.  Now it is never opened."""
    robot, folder = output
    work = tmp_path / "cwd"
    planted = work / "generated" / "reuse3"
    shutil.copytree(folder, planted)
    _malformed(planted, "not JSON")
    shutil.copy(robot, work / "arm.yaml")
    monkeypatch.chdir(work)
    status, _, err = run_cli(["simulate", "arm.yaml", "--controller", "python", "--no-plots", "--out", "sim",
                              "--duration", "0.05"], capsys)
    assert status in (0, 1) and "Traceback" not in err, err  # a verdict on the cached controller, not a crash
    assert json.loads((work / "sim" / "summary.json").read_text())["generated_from"] != str(planted)


@pytest.mark.parametrize("case", list(MALFORMED))
def test_malformed_metadata_of_a_named_folder_is_one_line(case: str, output: tuple[Path, Path], tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]):
    """Class: a <name>.json the user names (`--generated`, or the API's ``folder``) that is malformed in
    any way: one line, exit 2 (the API: GeneratedFolderError), never a traceback."""
    robot, folder = output
    _malformed(folder, case)
    for controller in ("python", "c"):
        status, _, err = run_cli(["simulate", str(robot), "--generated", str(folder), "--controller", controller,
                                  "--no-plots", "--out", str(tmp_path / "sim"), "--duration", "0.05"], capsys)
        assert status == 2 and one_line(err) and err.startswith("error: --generated: "), err
    with pytest.raises(GeneratedFolderError):
        simulate(symgen.load_robot(robot), duration=0.05, folder=folder, controller="python")
