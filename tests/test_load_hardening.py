"""`symgen.load`, issue 26 (third review), items 10, 14, 15, 16: the loader's boundary.

* 10: the functions refuse what the NumPy module refuses (booleans, complex, text, None, dates),
  and an integer state field refuses a value its C type cannot hold (2**40 wrapped to 0);
* 14: two loads of one folder, and threads that each load, keep working side by side;
* 15: an edited <name>.json (name, real, sizes, state, layout) is refused in one line before
  anything is compiled or called;
* 16: a truncated or edited cache entry is rebuilt, never dlopen'ed;
* 26: a valid folder loads during a concurrent generate, after a kill at any step of its commit,
  and beside the user's other JSON files; what cannot be loaded says what happened.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import shutil
import threading
from pathlib import Path

import numpy as np
import pytest
from ccode import GENERATED, python_module

import symgen
from symgen.codegen.cache import GeneratedFolderError
from symgen.output import JOURNAL, commit, replace_output
from symgen.output import journal as output_journal

NOT_REAL = [True, 1 + 2j, "1.0", None, np.datetime64("2026-01-01"), object()]


@pytest.fixture
def private_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    return tmp_path / "xdg" / "symgen"


@pytest.fixture(scope="module")
def planar3(tmp_path_factory: pytest.TempPathFactory):
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg")))
        yield symgen.load(GENERATED / "planar3")


# -- item 10 --------------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", NOT_REAL, ids=lambda v: type(v).__name__)
def test_functions_refuse_what_the_numpy_module_refuses(planar3, bad):
    """Class: the C path accepting input the NumPy path refuses (None read as NaN, True as 1)."""
    module = python_module("planar3")
    q = [bad] * 3
    for call in (planar3.jbar, module.jbar):
        with pytest.raises(TypeError, match="q: expected real numbers"):
            call(q)
    with pytest.raises(TypeError, match="q: expected real numbers"):
        planar3.step(planar3.init(), q, [0] * 3, [0] * 3, [0] * 3, [0] * 3)
    s = planar3.init()
    with pytest.raises(TypeError, match="state.alpha: expected real numbers"):
        s.alpha = [bad] * 3


def test_model_functions_refuse_nonfinite_and_step_reports_it(planar3):
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="q: expected finite numbers"):
            planar3.jbar([0.1, bad, 0.3])
        status, tau = planar3.step(planar3.init(), [0.1, bad, 0.3], [0] * 3, [0] * 3, [0] * 3, [0] * 3)
        assert status == planar3.NONFINITE_INPUT and not tau.any()


@pytest.mark.parametrize(("field", "value"), [("adapt", 2**40), ("adapt", -(2**31) - 1), ("limit_torque", 2**32),
                                              ("saturated", -1), ("init_marker", 2**64)])
def test_integer_fields_are_range_checked(planar3, field, value):
    """Class: a value that wraps in the C field (2**40 -> 0 switched adaptation off, silently)."""
    s = planar3.init()
    before = getattr(s, field)
    with pytest.raises(ValueError, match=f"state.{field}: {value} does not fit the C field"):
        setattr(s, field, value)
    assert getattr(s, field) == before
    with pytest.raises(TypeError, match=f"state.{field}: expected an integer"):
        setattr(s, field, 0.5)
    s.adapt = False  # a flag may be a bool, as in the NumPy module
    assert s.adapt == 0 and planar3.check(s) == planar3.OK
    s.adapt = 2  # in range: the C's own rule then says BAD_CONFIG
    assert planar3.check(s) == planar3.BAD_CONFIG


# -- item 14 --------------------------------------------------------------------------------------
def test_two_loads_of_one_folder_both_work(private_cache: Path):
    first, second = symgen.load(GENERATED / "planar3"), symgen.load(GENERATED / "planar3")
    assert first.lib is second.lib  # one library, each load with its own function objects
    for module in (first, second, first):
        s = module.init()
        status, tau = module.step(s, [0.1, 0.2, 0.3], [0] * 3, [1.0, 0.5, 0.2], [0] * 3, [0] * 3)
        assert status == module.OK and np.isfinite(tau).all()


def test_threads_that_each_load_all_work(private_cache: Path):
    """Class: state shared between loads (ctypes prototypes, the loaded-library table)."""
    results: list = []

    def run() -> None:
        try:
            module = symgen.load(GENERATED / "planar3")
            for _ in range(50):
                status, _ = module.step(module.init(), [0.1, 0.2, 0.3], [0] * 3, [1.0, 0.5, 0.2], [0] * 3, [0] * 3)
                assert status == module.OK
            results.append(True)
        except Exception as exc:  # noqa: BLE001 (reported by the assertion below)
            results.append(exc)

    threads = [threading.Thread(target=run) for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert results == [True] * 8


# -- item 15 --------------------------------------------------------------------------------------
def _edits(meta: dict) -> dict[str, dict]:
    def edited(change) -> dict:
        copied = copy.deepcopy(meta)
        change(copied)
        return copied

    return {
        "longer state field": edited(lambda m: m["state"]["fields"][0].update(length=7000)),
        "field type": edited(lambda m: m["state"]["fields"][9].update(type="double")),
        "dropped field": edited(lambda m: m["state"]["fields"].pop(4)),
        "real float": edited(lambda m: m["options"].update(real="float")),
        "larger output": edited(lambda m: m["layout"]["M"]["outputs"].update(M=[30, 30])),
        "reshaped output": edited(lambda m: m["layout"]["Y"]["outputs"].update(Y=[7, 3])),
        "input as output": edited(lambda m: m["layout"]["G"].update(inputs={"q": [3]}, outputs={"phi": [7], "G": [3]})),
        "unknown function": edited(lambda m: m["layout"].update(system={"inputs": {}, "outputs": {"x": [1]}})),
        "n": edited(lambda m: m.update(n=30)),
        "p": edited(lambda m: m.update(p=70)),
    }


@pytest.mark.parametrize("edit", list(_edits(json.loads((GENERATED / "planar3" / "planar3.json").read_text()))))
def test_edited_layout_is_refused_before_loading(edit: str, tmp_path: Path, private_cache: Path):
    """Class: ctypes views built from an editable file (segfault, garbage, writes past an array)."""
    folder = tmp_path / "planar3"
    shutil.copytree(GENERATED / "planar3", folder)
    meta = json.loads((folder / "planar3.json").read_text())
    (folder / "planar3.json").write_text(json.dumps(_edits(meta)[edit]))
    with pytest.raises(GeneratedFolderError, match=r"planar3\.json: .*edited after generation\?") as e:
        symgen.load(folder)
    assert "\n" not in str(e.value) and not private_cache.exists()  # nothing built, nothing loaded


@pytest.mark.parametrize("name", ["../x", "x/y", "Planar3", "", "a" * 300, 3])
def test_metadata_name_is_a_c_identifier(name, tmp_path: Path, private_cache: Path):
    """Class: a name from the json that becomes a path (../x.c written outside the build folder)."""
    folder = tmp_path / "out" / "planar3"
    shutil.copytree(GENERATED / "planar3", folder)
    meta = json.loads((folder / "planar3.json").read_text())
    (folder / "planar3.json").write_text(json.dumps({**meta, "robot": name}))
    with pytest.raises(GeneratedFolderError, match="robot: expected a C identifier"):
        symgen.load(folder)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["planar3"] and not private_cache.exists()


# -- item 16 --------------------------------------------------------------------------------------
@pytest.mark.parametrize("damage", ["truncated", "flipped", "no record"])
def test_damaged_cache_entry_is_rebuilt_not_loaded(damage: str, private_cache: Path):
    """Class: dlopen of a file that is not what was built (a truncated .so gave SIGBUS)."""
    first = symgen.load(GENERATED / "planar3")
    entry = first.library
    data = entry.read_bytes()
    record = entry.with_name(entry.name + ".sha256")
    assert record.read_text().split() == [str(len(data)), __import__("hashlib").sha256(data).hexdigest()]
    # damaged as a new file renamed over the entry: this process has the library mapped, and rewriting
    # the mapped file in place would make this process (not the one under test) die of SIGBUS
    damaged = entry.with_name(entry.name + ".damaged")
    if damage == "truncated":
        damaged.write_bytes(data[: len(data) // 3])
        os.replace(damaged, entry)
    elif damage == "flipped":
        damaged.write_bytes(data[:-100] + bytes([data[-100] ^ 1]) + data[-99:])
        os.replace(damaged, entry)
    else:
        record.unlink()
    # a fresh process: this one has the library loaded already
    code = ("import symgen, sys; m = symgen.load(sys.argv[1]); "
            "print(m.compiled, m.step(m.init(), [0.1, 0.2, 0.3], [0]*3, [1, .5, .2], [0]*3, [0]*3)[0])")
    import subprocess
    import sys
    result = subprocess.run([sys.executable, "-c", code, str(GENERATED / "planar3")], capture_output=True, text=True,
                            env={**os.environ, "XDG_CACHE_HOME": str(private_cache.parent)}, check=False, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["True", "0"]
    assert entry.read_bytes() == data or len(entry.read_bytes()) > len(data) // 3


# -- item 30 (the class of 1 and 29: a user string printed raw) -----------------------------------
def test_load_errors_are_one_printable_line(tmp_path: Path, private_cache: Path):
    folder = tmp_path / "gen\n\x1b[31mred"
    with pytest.raises(GeneratedFolderError) as e:
        symgen.load(folder)
    assert str(e.value).isprintable() and "gen\\n\\x1b[31mred" in str(e.value)
    folder.mkdir()
    shutil.copytree(GENERATED / "planar3", folder / "planar3")
    (folder / "planar3" / "planar3.c").write_text("int x;\n")
    with pytest.raises(GeneratedFolderError, match="does not match") as e:
        symgen.load(folder / "planar3")
    assert str(e.value).isprintable()


# -- item 26 --------------------------------------------------------------------------------------
def _variant(tag: str) -> dict[str, bytes]:
    """planar3's output with a comment added to the C (so another library), its metadata updated."""
    files = {n: (GENERATED / "planar3" / n).read_bytes() for n in ("planar3.c", "planar3.h", "planar3.py")}
    files["planar3.c"] += f"/* variant {tag} */\n".encode()
    meta = json.loads((GENERATED / "planar3" / "planar3.json").read_text())
    meta["files"] = {n: hashlib.sha256(data).hexdigest() for n, data in sorted(files.items())}
    return {**files, "planar3.json": (json.dumps(meta, indent=2) + "\n").encode()}


@pytest.fixture(scope="module")
def variants(tmp_path_factory: pytest.TempPathFactory):
    """Two outputs of planar3 (different C), each already in the cache: (a, b, library of a, of b)."""
    a, b = _variant("a"), _variant("b")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg")))
        libraries = []
        for files in (a, b):
            folder = tmp_path_factory.mktemp("variant") / "planar3"
            replace_output(folder, files, "planar3")
            libraries.append(symgen.load(folder).library)
        yield a, b, *libraries


def test_load_during_concurrent_generates(variants, tmp_path: Path):
    """Was: 9 % of loads refused ("edited after generation", a staging file as a second .json) while
    generate committed into the folder.  Loads now wait for a commit and see one whole output."""
    a, b, library_a, library_b = variants
    folder = tmp_path / "planar3"
    replace_output(folder, a, "planar3")
    done, commits = threading.Event(), []

    def keep_generating() -> None:
        while not done.is_set():
            for files in (b, a):
                replace_output(folder, files, "planar3")
                commits.append(1)

    writer = threading.Thread(target=keep_generating)
    writer.start()
    try:
        seen = [symgen.load(folder).library for _ in range(25)]
    finally:
        done.set()
        writer.join()
    assert set(seen) <= {library_a, library_b} and len(commits) >= 5


def test_load_waits_for_a_commit_in_progress(variants, tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Deterministic: a commit held between two renames (new .c, old .h) while a load starts.  Was:
    "planar3.h: does not match ... edited after generation".  Now the load waits, then loads the new."""
    a, b, _, library_b = variants
    folder = tmp_path / "planar3"
    replace_output(folder, a, "planar3")
    paused, resume, loaded = threading.Event(), threading.Event(), []

    def hold(name: str) -> None:
        if name == "rename planar3.c":
            paused.set()
            assert resume.wait(30)

    monkeypatch.setattr(commit, "_fault", hold)
    writer = threading.Thread(target=replace_output, args=(folder, b, "planar3"))
    writer.start()
    assert paused.wait(30)

    def load() -> None:
        try:
            loaded.append(symgen.load(folder).library)
        except GeneratedFolderError as exc:
            loaded.append(exc)

    reader = threading.Thread(target=load)
    reader.start()
    reader.join(0.5)
    waited = reader.is_alive()
    resume.set()
    writer.join(30)
    reader.join(30)
    assert loaded == [library_b] and waited, loaded


class Killed(BaseException):
    """A kill: no cleanup handler runs."""


STEPS = ["stage planar3.c", "stage planar3.h", "stage planar3.json", "stage planar3.py", "journal staged", "commit",
         "rename planar3.c", "rename planar3.h", "rename planar3.py", "rename planar3.json"]


@pytest.mark.parametrize("step", STEPS)
def test_load_after_a_kill_at_every_commit_step(step: str, variants, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch):
    """Was: staging litter gave "several .json files", and a kill after the commit point gave "edited
    after generation".  Now the old output loads before the commit point, the new one after it."""
    a, b, library_a, library_b = variants
    folder = tmp_path / "planar3"
    replace_output(folder, a, "planar3")

    def kill(name: str) -> None:
        if name == step:
            raise Killed

    monkeypatch.setattr(commit, "_fault", kill)
    with pytest.raises(Killed):
        replace_output(folder, b, "planar3")
    monkeypatch.undo()
    expected = library_a if STEPS.index(step) < STEPS.index("commit") else library_b
    assert symgen.load(folder).library == expected
    assert JOURNAL not in os.listdir(folder)


def test_other_json_files_and_dotfiles_are_not_metadata(variants, tmp_path: Path):
    """Was: "several .json files" for a folder with the user's own JSON, or a staging file, beside
    the output (a folder not named after the robot)."""
    a, _, library_a, _ = variants
    folder = tmp_path / "controller"
    replace_output(folder, a, "planar3")
    (folder / "calibration.json").write_text('{"offsets": [0, 0, 0]}\n')
    (folder / ".vscode.json").write_text("{}\n")
    (folder / ".symgen-0123456789abcdef-planar3.json").write_bytes(a["planar3.json"])
    assert symgen.load(folder).library == library_a
    shutil.copy(folder / "planar3.json", folder / "planar3_copy.json")  # not the metadata of planar3_copy
    assert symgen.load(folder).library == library_a
    (folder / "planar3.json").unlink()
    with pytest.raises(GeneratedFolderError, match="no <name>.json written by symgen .calibration.json, "
                                                   "planar3_copy.json are not symgen metadata"):
        symgen.load(folder)


def test_load_says_what_happened(variants, tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """A commit that cannot be completed, a journal that does not fit, two outputs in one folder:
    one line each saying so, not "edited after generation"."""
    a, b, _, _ = variants
    folder = tmp_path / "out"
    replace_output(folder, a, "planar3")
    replace_output(folder, {n.replace("planar3", "planar3b"): t.replace(b'"planar3"', b'"planar3b"')
                            for n, t in a.items()}, "planar3b")
    with pytest.raises(GeneratedFolderError, match="output of 2 robots .planar3, planar3b."):
        symgen.load(folder)
    folder = tmp_path / "planar3"
    replace_output(folder, a, "planar3")

    def kill(name: str) -> None:
        if name == "commit":
            raise Killed

    monkeypatch.setattr(commit, "_fault", kill)
    with pytest.raises(Killed):
        replace_output(folder, b, "planar3")
    monkeypatch.undo()

    def read_only(*args, **kwargs):
        raise OSError(30, "Read-only file system")

    with monkeypatch.context() as patch:
        patch.setattr(output_journal.os, "replace", read_only)
        with pytest.raises(GeneratedFolderError, match="cut short while committing.*Read-only file system"):
            symgen.load(folder)
    (folder / "notes.txt").write_text("the user's\n")
    journal = json.loads((folder / JOURNAL).read_text())
    (folder / JOURNAL).write_text(json.dumps({**journal, "rename": [*journal["rename"], "notes.txt"]}))
    (folder / f".symgen-{journal['token']}-notes.txt").write_text("overwritten\n")
    with pytest.raises(GeneratedFolderError, match="does not fit the folder.*notes.txt.*not applied"):
        symgen.load(folder)
    assert (folder / "notes.txt").read_text() == "the user's\n"
