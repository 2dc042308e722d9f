"""The output write protocol (symgen/output/): symgen replaces only what it wrote.

Interruptions are injected between the protocol's steps (its `_fault` hook), not timed:
SIGINT (raised, or a real signal sent to this process), a simulated kill (an exception
that skips every cleanup, as SIGKILL does) and a real kill (`os._exit` in a subprocess).
After each, the folder must hold the old or the new complete output (after recovery by the
next run), and the user's files, the folder's mode and its identity must be unchanged.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from ccode import REPO_ROOT

from symgen.cli import main
from symgen.output import JOURNAL, OutputFolderError, OutputInterrupted, commit, replace_output, settle

PLANAR3 = str(REPO_ROOT / "robots" / "planar3.yaml")
ROBOT = "arm"


# -- helpers -----------------------------------------------------------------------------------
def fake_output(tag: str, suffixes: tuple[str, ...] = (".h", ".c", ".py"), robot: str = ROBOT) -> dict[str, str]:
    """An output as `generate` returns it: files, and metadata listing them with their SHA-256."""
    files = {f"{robot}{s}": f"/* {tag} {s} */\n" * 50 for s in suffixes}
    meta = {"generator": "symgen test", "robot": robot, "tag": tag,
            "files": {n: hashlib.sha256(t.encode()).hexdigest() for n, t in files.items()}}
    return {**files, f"{robot}.json": json.dumps(meta) + "\n"}


OLD = fake_output("old")
NEW = fake_output("new", (".h", ".c"))  # one file fewer: the protocol's removal step runs too
USER = {"notes.txt": "the rig's calibration\n", "arm.yaml": "robot: file\n"}


def snapshot(folder: Path) -> dict[str, str]:
    """Every entry, hidden ones included (staging litter, journal)."""
    return {name: (folder / name).read_text() for name in sorted(os.listdir(folder))}


def identity(folder: Path) -> tuple[int, int, int]:
    info = folder.stat()
    return info.st_ino, info.st_dev, info.st_mode


def prepared(tmp_path: Path) -> Path:
    folder = tmp_path / "out"
    folder.mkdir(parents=True)
    folder.chmod(0o751)
    assert replace_output(folder, OLD, ROBOT).written == sorted(OLD)
    for name, text in USER.items():
        (folder / name).write_text(text)
    return folder


def steps(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The protocol's steps, as one old -> new replacement calls `_fault`."""
    seen: list[str] = []
    folder = prepared(tmp_path / "record")
    monkeypatch.setattr(commit, "_fault", seen.append)
    replace_output(folder, NEW, ROBOT)
    monkeypatch.undo()
    return seen


class Killed(BaseException):
    """Stands for SIGKILL: derives from BaseException so that no cleanup handler runs."""


def sigint_to_main_thread() -> None:
    """A real SIGINT, sent to the main thread (where Python runs signal handlers), as Ctrl-C."""
    signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)


@pytest.fixture(autouse=True)
def terminal_sigint():
    """SIGINT handled as in a terminal.  A shell starts background jobs with SIGINT ignored, and
    symgen rightly keeps an ignored SIGINT ignored: run that way, these tests would see no interrupt."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def fault_at(step: str, action):
    def fault(name: str) -> None:
        if name == step:
            action()
    return fault


STEP_NAMES = ["lock", "recover", "stage arm.c", "stage arm.h", "stage arm.json", "journal staged", "commit",
              "remove arm.py", "rename arm.c", "rename arm.h", "rename arm.json", "journal removed"]
COMMIT = STEP_NAMES.index("commit")


def test_step_list_is_what_the_protocol_calls(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """The parametrisations below cover every step the protocol has."""
    assert steps(tmp_path, monkeypatch) == STEP_NAMES


# -- interruption points -----------------------------------------------------------------------
@pytest.mark.parametrize("step", STEP_NAMES)
def test_sigint_at_every_step(step: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """A real SIGINT at each step: before the commit point the old output stays and nothing is
    left behind; from it on SIGINT waits for the commit, and the message says the new one is in."""
    folder = prepared(tmp_path)
    before = identity(folder)
    monkeypatch.setattr(commit, "_fault", fault_at(step, sigint_to_main_thread))
    with pytest.raises(OutputInterrupted) as caught:
        replace_output(folder, NEW, ROBOT)
    expected = OLD if STEP_NAMES.index(step) < COMMIT else NEW
    assert snapshot(folder) == {**expected, **USER}
    assert ("new output is complete" if expected is NEW else "old output is unchanged") in str(caught.value)
    assert identity(folder) == before
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.parametrize("step", STEP_NAMES[:COMMIT])
def test_keyboard_interrupt_before_commit_leaves_old_output(step: str, tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch):
    folder = prepared(tmp_path)

    def interrupt() -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(commit, "_fault", fault_at(step, interrupt))
    with pytest.raises(OutputInterrupted, match="old output is unchanged"):
        replace_output(folder, NEW, ROBOT)
    assert snapshot(folder) == {**OLD, **USER}


@pytest.mark.parametrize("step", STEP_NAMES)
def test_kill_at_every_step_then_recovery(step: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Killed at each step (no cleanup at all): a reader's `settle` finds the old output
    (before the commit point) or the new one (after), and the next run works and leaves no litter."""
    folder = prepared(tmp_path)
    before = identity(folder)

    def kill() -> None:
        raise Killed

    monkeypatch.setattr(commit, "_fault", fault_at(step, kill))
    with pytest.raises(Killed):
        replace_output(folder, NEW, ROBOT)
    monkeypatch.undo()
    litter = {n for n in os.listdir(folder) if n.startswith(".symgen-")}
    assert bool(litter) == (STEP_NAMES.index("stage arm.c") <= STEP_NAMES.index(step) < len(STEP_NAMES) - 1)
    settle(folder)
    assert snapshot(folder) == {**(OLD if STEP_NAMES.index(step) < COMMIT else NEW), **USER}
    newer = fake_output("newer")
    replace_output(folder, newer, ROBOT)
    assert snapshot(folder) == {**newer, **USER}
    assert identity(folder) == before


KILL_DRIVER = """
import os, sys
from symgen.output import commit
step = sys.argv[2]
commit._fault = lambda name: os._exit(137) if name == step else None
files = {n: open(os.path.join(sys.argv[3], n)).read() for n in os.listdir(sys.argv[3])}
commit.replace_output(sys.argv[1], files, "arm")
"""


@pytest.mark.parametrize("step", ["stage arm.h", "commit", "rename arm.h", "remove arm.py"])
def test_real_kill_then_next_run(step: str, tmp_path: Path):
    """`os._exit` in a child process (no Python cleanup, lock released by the kernel)."""
    folder = prepared(tmp_path)
    source = tmp_path / "new"
    source.mkdir()
    for name, text in NEW.items():
        (source / name).write_text(text)
    result = subprocess.run([sys.executable, "-c", KILL_DRIVER, str(folder), step, str(source)], cwd=REPO_ROOT,
                            capture_output=True, text=True, check=False)
    assert result.returncode == 137, result.stderr
    assert (folder / JOURNAL).exists() == (STEP_NAMES.index(step) >= COMMIT)
    settle(folder)
    assert snapshot(folder) == {**(OLD if STEP_NAMES.index(step) < COMMIT else NEW), **USER}


def test_cli_interrupt_messages_and_status(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]):
    """Exit 130 and one line naming which output the folder holds."""
    out = tmp_path / "out"
    assert main(["generate", PLANAR3, "-o", str(out), "--lang", "python"]) == 0
    old = snapshot(out)

    def interrupt() -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(commit, "_fault", fault_at("stage planar3.py", interrupt))
    capsys.readouterr()
    assert main(["generate", PLANAR3, "-o", str(out), "--lang", "c,python"]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "interrupted" in err and "old output is unchanged" in err
    assert snapshot(out) == old
    monkeypatch.setattr(commit, "_fault", fault_at("rename planar3.h", sigint_to_main_thread))
    assert main(["generate", PLANAR3, "-o", str(out), "--lang", "c,python"]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "new output is complete" in err
    assert sorted(os.listdir(out)) == ["planar3.c", "planar3.h", "planar3.json", "planar3.py"]


# -- what the folder may hold ------------------------------------------------------------------
def run_cli(*args: str, cwd: Path = REPO_ROOT) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    return subprocess.run([sys.executable, "-m", "symgen.cli", "generate", *args, "--lang", "python"], cwd=cwd,
                          env=env, capture_output=True, text=True, check=False)


def assert_refused(result: subprocess.CompletedProcess, *words: str) -> None:
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr, result.stderr
    assert all(w in result.stderr for w in words), result.stderr
    assert result.stdout == ""


def tree(folder: Path) -> dict[str, tuple[int, bytes]]:
    """Every file below ``folder`` with its mode, and ``folder``'s own mode."""
    found = {".": (folder.stat().st_mode, b"")}
    for path in folder.rglob("*"):
        found[str(path.relative_to(folder))] = (path.lstat().st_mode, path.read_bytes() if path.is_file() else b"")
    return found


def test_unrelated_folder_refused_untouched(tmp_path: Path):
    """Was: deleted with exit 0, back with mode 0700."""
    folder = tmp_path / "mine"
    (folder / "sub").mkdir(parents=True)
    (folder / "thesis.tex").write_text("years of work")
    (folder / "sub" / "data.csv").write_text("1,2\n")
    folder.chmod(0o755)
    before = tree(folder)
    assert_refused(run_cli(PLANAR3, "-o", str(folder)), str(folder), "no symgen output")
    assert tree(folder) == before
    assert sorted(os.listdir(tmp_path)) == ["mine"]


def test_folder_holding_the_robot_file_refused(tmp_path: Path):
    """Was: `-o` the robot file's folder deleted the robot file."""
    robot = tmp_path / "planar3.yaml"
    shutil.copy(PLANAR3, robot)
    before = tree(tmp_path)
    assert_refused(run_cli(str(robot), "-o", str(tmp_path)), "refusing")
    assert tree(tmp_path) == before


def test_git_checkout_refused(tmp_path: Path):
    """Was: `-o "$PWD"` in a checkout deleted it, .git included."""
    repo = tmp_path / "repo"
    repo.mkdir()
    if shutil.which("git"):
        subprocess.run(["git", "init", "-q", str(repo)], check=True)
    else:
        (repo / ".git").mkdir()
    (repo / "main.c").write_text("int main(void) { return 0; }\n")
    before = tree(repo)
    assert_refused(run_cli(PLANAR3, "-o", str(repo), cwd=repo), "git checkout")
    assert_refused(run_cli(PLANAR3, "-o", ".", cwd=repo), "the current folder", "git checkout")
    assert tree(repo) == before


def test_existing_file_at_the_path_refused(tmp_path: Path):
    """Was: moved aside silently."""
    path = tmp_path / "out"
    path.write_text("a file, not a folder")
    assert_refused(run_cli(PLANAR3, "-o", str(path)), "not a folder")
    assert path.read_text() == "a file, not a folder" and sorted(os.listdir(tmp_path)) == ["out"]


def test_dot_from_inside_an_empty_folder(tmp_path: Path):
    """Was: a traceback and an empty `..xxxx` folder."""
    here = tmp_path / "here"
    here.mkdir()
    result = run_cli(PLANAR3, "-o", ".", cwd=here)
    assert result.returncode == 0, result.stderr
    assert sorted(os.listdir(here)) == ["planar3.json", "planar3.py"]
    assert sorted(os.listdir(tmp_path)) == ["here"]
    assert run_cli(PLANAR3, "-o", ".", cwd=here).returncode == 0  # and again, over its own output


def test_symlink_to_folder_written_through(tmp_path: Path):
    """Was: the link replaced by a folder."""
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    for _ in range(2):
        result = run_cli(PLANAR3, "-o", str(link))
        assert result.returncode == 0, result.stderr
        assert link.is_symlink() and os.readlink(link) == str(real)
        assert sorted(os.listdir(real)) == ["planar3.json", "planar3.py"]


def test_dangling_symlink_refused(tmp_path: Path):
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "nowhere")
    assert_refused(run_cli(PLANAR3, "-o", str(link)), "symbolic link")
    assert link.is_symlink() and not (tmp_path / "nowhere").exists()


def test_foreign_file_with_an_output_name_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """A python-only output plus the user's own planar3.c: a C run must not overwrite it."""
    out = tmp_path / "out"
    assert main(["generate", PLANAR3, "-o", str(out), "--lang", "python"]) == 0
    (out / "planar3.c").write_text("/* hand-written */\n")
    before = snapshot(out)
    capsys.readouterr()
    assert main(["generate", PLANAR3, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "planar3.c" in err and "not symgen's" in err
    assert snapshot(out) == before


def test_files_key_decides_what_is_symgens(tmp_path: Path):
    """With "files": a name it does not list is the user's (refused, not overwritten); a listed
    file the new output lacks is removed, unless it was edited since (then kept and reported)."""
    folder = prepared(tmp_path)
    meta = json.loads((folder / "arm.json").read_text())
    del meta["files"]["arm.h"]
    (folder / "arm.json").write_text(json.dumps(meta))
    before = snapshot(folder)
    with pytest.raises(OutputFolderError, match=r"arm\.h.*does not list it"):
        replace_output(folder, NEW, ROBOT)
    assert snapshot(folder) == before
    folder = prepared(tmp_path / "edited")
    (folder / "arm.py").write_text("# my edits\n")
    result = replace_output(folder, NEW, ROBOT)
    assert result.kept == ["arm.py"] and result.removed == []
    assert (folder / "arm.py").read_text() == "# my edits\n"
    folder = prepared(tmp_path / "plain")
    assert replace_output(folder, NEW, ROBOT).removed == ["arm.py"]


def test_foreign_json_is_not_metadata(tmp_path: Path):
    """A <robot>.json without symgen's "generator" (or for another robot) does not make a folder symgen's."""
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "arm.json").write_text(json.dumps({"generator": "other tool", "robot": "arm"}))
    (folder / "x.json").write_text(json.dumps({"generator": "symgen 0.1.0", "robot": "arm"}))
    before = snapshot(folder)
    with pytest.raises(OutputFolderError, match="no symgen output"):
        replace_output(folder, NEW, ROBOT)
    assert snapshot(folder) == before


def test_mount_point_never_renamed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """A mount point cannot be renamed or removed (EBUSY); the protocol never tries (was: always failed)."""
    folder = prepared(tmp_path)
    before = identity(folder)
    calls = []

    def guard(real):
        def wrapped(*args, **kwargs):
            paths = [a for a in args if isinstance(a, (str, os.PathLike))]
            if any(os.path.exists(p) and os.path.samefile(p, folder) for p in paths):
                calls.append((real.__name__, args))
                raise OSError(errno.EBUSY, os.strerror(errno.EBUSY), str(folder))
            return real(*args, **kwargs)
        return wrapped

    for module, name in ((os, "rename"), (os, "replace"), (os, "rmdir"), (os, "removedirs"), (shutil, "rmtree"),
                         (shutil, "move")):
        monkeypatch.setattr(module, name, guard(getattr(module, name)))
    assert replace_output(folder, NEW, ROBOT).written == sorted(NEW)
    assert calls == []
    assert snapshot(folder) == {**NEW, **USER} and identity(folder) == before


def test_old_pid_litter_does_not_break_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Was: a leftover `.<dir>.old-<pid>` made every later run with that PID fail (exit 3)."""
    out = tmp_path / "out"
    for litter in (f".out.old-{os.getpid()}", ".out.k3j2h1"):
        (tmp_path / litter).mkdir()
        (tmp_path / litter / "planar3.py").write_text("stale")
    for _ in range(2):
        assert main(["generate", PLANAR3, "-o", str(out), "--lang", "python"]) == 0, capsys.readouterr().err
    assert sorted(os.listdir(out)) == ["planar3.json", "planar3.py"]
    assert (tmp_path / f".out.old-{os.getpid()}" / "planar3.py").read_text() == "stale"  # not symgen's to judge


def test_stale_staging_removed_only_by_pattern_under_the_lock(tmp_path: Path):
    folder = prepared(tmp_path)
    (folder / ".symgen-0123456789abcdef-arm.c").write_text("from a dead run")
    (folder / ".symgen-not-a-token-arm.c").write_text("the user's")
    replace_output(folder, NEW, ROBOT)
    assert ".symgen-0123456789abcdef-arm.c" not in os.listdir(folder)
    assert (folder / ".symgen-not-a-token-arm.c").read_text() == "the user's"


def test_concurrent_run_waits_for_the_lock(tmp_path: Path):
    """A second run into the same folder waits while another holds it (no mixed output)."""
    folder = prepared(tmp_path)
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    fcntl.flock(fd, fcntl.LOCK_EX)
    worker = threading.Thread(target=replace_output, args=(folder, NEW, ROBOT))
    worker.start()
    worker.join(0.3)
    assert worker.is_alive() and snapshot(folder) == {**OLD, **USER}
    os.close(fd)
    worker.join(10)
    assert not worker.is_alive() and snapshot(folder) == {**NEW, **USER}


def test_absent_folder_created_with_umask_mode(tmp_path: Path):
    old = os.umask(0o027)
    try:
        replace_output(tmp_path / "a" / "b", NEW, ROBOT)
    finally:
        os.umask(old)
    assert (tmp_path / "a" / "b").stat().st_mode & 0o777 == 0o750
    assert snapshot(tmp_path / "a" / "b") == NEW


# -- a journal found on disk (issue 26, item 3) --------------------------------------------------
TOKEN = "0123456789abcdef"


def plant_journal(folder: Path, rename: dict[str, str], remove: dict[str, str | None], robot: str = ROBOT) -> None:
    """A `.symgen-journal` as a checkout could carry it, with a staging file for each rename."""
    for name, text in rename.items():
        (folder / f".symgen-{TOKEN}-{name}").write_text(text)
    journal = {"token": TOKEN, "robot": robot, "rename": sorted(rename), "remove": remove}
    (folder / JOURNAL).write_text(json.dumps(journal))


def test_planted_journal_in_a_checkout_is_not_rolled_forward(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """Was: `generate -o` a checkout holding a planted journal deleted main.c (a null digest) and
    overwrote README (a rename) before refusing the folder."""
    repo = tmp_path / "repo"
    (repo / ".git").mkdir(parents=True)
    (repo / "main.c").write_text("int main(void) { return 0; }\n")
    (repo / "README").write_text("the project\n")
    plant_journal(repo, {"README": "overwritten"}, {"main.c": None})
    before = tree(repo)
    assert main(["generate", PLANAR3, "-o", str(repo), "--lang", "python"]) == 2
    captured = capsys.readouterr()
    assert_refused(subprocess.CompletedProcess([], 2, captured.out, captured.err), "git checkout", JOURNAL,
                   "not applied")
    with pytest.raises(OutputFolderError, match="not applied"):
        settle(repo)
    with pytest.raises(OutputFolderError, match="not applied"):
        replace_output(repo, NEW, ROBOT)
    assert tree(repo) == before


def _listed_digest(folder: Path, name: str) -> str:
    return json.loads((folder / f"{ROBOT}.json").read_text())["files"][name]


@pytest.mark.parametrize("case", ["foreign folder, rename", "foreign folder, removals only",
                                  "rename onto a user file", "rename onto another robot's file",
                                  "journal of another robot onto this one's files", "not a journal"])
def test_a_journal_that_does_not_fit_is_not_applied(case: str, tmp_path: Path):
    """Class: a journal applied where a run for its robot would have been refused, or onto files
    that robot's metadata does not list.  Nothing is applied; every file stays as it was."""
    folder = tmp_path / "out"
    folder.mkdir()
    if case.startswith("foreign"):
        for name, text in USER.items():
            (folder / name).write_text(text)
    else:
        folder = prepared(tmp_path / "p")
        replace_output(folder, fake_output("other", robot="tool"), "tool")
    plant = {
        "foreign folder, rename": ({"notes.txt": "overwritten"}, {}),
        "foreign folder, removals only": ({}, {"notes.txt": None, "arm.yaml": None}),
        "rename onto a user file": ({"notes.txt": "overwritten", "arm.c": "x"}, {}),
        "rename onto another robot's file": ({"tool.c": "overwritten"}, {}),
        "journal of another robot onto this one's files": ({"arm.c": "overwritten"}, {}),
        "not a journal": ({}, {}),
    }[case]
    plant_journal(folder, *plant, robot="tool" if case.startswith("journal of another") else ROBOT)
    if case == "not a journal":
        (folder / JOURNAL).write_text('{"token": "x", "rename": ["arm.c"], "remove": {}}')
    before = tree(folder)
    with pytest.raises(OutputFolderError, match="not applied"):
        settle(folder)
    with pytest.raises(OutputFolderError, match="not applied"):
        replace_output(folder, NEW, ROBOT)
    assert tree(folder) == before


def test_journal_removals_need_the_metadata_and_its_digest(tmp_path: Path):
    """Class: a journal's removal applied by name alone.  Only a file the robot's metadata lists
    with the journal's SHA-256, and still has, is removed; a staging symlink is never renamed."""
    folder = prepared(tmp_path)
    outside = tmp_path / "secret"
    outside.write_text("not symgen's\n")
    os.symlink(outside, folder / f".symgen-{TOKEN}-arm.h")
    edited = folder / "arm.c"
    edited.write_text("edited by the user\n")
    plant_journal(folder, {}, {
        "notes.txt": None,  # a user's file: not listed
        "arm.yaml": hashlib.sha256(USER["arm.yaml"].encode()).hexdigest(),  # its true digest, still not listed
        "arm.c": _listed_digest(folder, "arm.c"),  # listed, but edited since
        "arm.py": _listed_digest(folder, "arm.py"),  # listed, unchanged: the one removal that is symgen's
    })
    journal = json.loads((folder / JOURNAL).read_text())
    (folder / JOURNAL).write_text(json.dumps({**journal, "rename": ["arm.h"]}))
    assert settle(folder) is True
    after = snapshot(folder)
    assert "arm.py" not in after and after["arm.c"] == "edited by the user\n" and after["arm.h"] == OLD["arm.h"]
    assert {n: after[n] for n in USER} == USER and outside.read_text() == "not symgen's\n"
    assert not (folder / "arm.h").is_symlink() and JOURNAL not in after


@pytest.mark.skipif(os.geteuid() != 0, reason="giving a file to another user needs root")
def test_journal_of_another_user_is_not_applied(tmp_path: Path):
    folder = prepared(tmp_path)
    plant_journal(folder, {"arm.c": "from another user"}, {})
    os.chown(folder / JOURNAL, 65534, 65534)
    before = tree(folder)
    with pytest.raises(OutputFolderError, match="another user's"):
        settle(folder)
    assert tree(folder) == before


def test_staging_litter_of_a_foreign_folder_is_left(tmp_path: Path):
    """Class: symgen deleting by pattern in a folder it then refuses."""
    repo = tmp_path / "repo"
    (repo / ".git").mkdir(parents=True)
    (repo / f".symgen-{TOKEN}-keep").write_text("a user's file\n")
    with pytest.raises(OutputFolderError, match="git checkout"):
        replace_output(repo, NEW, ROBOT)
    assert (repo / f".symgen-{TOKEN}-keep").read_text() == "a user's file\n"


def test_litter_of_a_killed_first_run_is_removed_by_the_next(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """A first run killed while staging leaves a folder with staging files only: the next run (which
    accepts the folder) removes them, though there is no symgen metadata yet."""
    folder = tmp_path / "out"

    def kill(name: str) -> None:
        if name == "stage arm.h":
            raise Killed

    monkeypatch.setattr(commit, "_fault", kill)
    with pytest.raises(Killed):
        replace_output(folder, NEW, ROBOT)
    monkeypatch.undo()
    assert [n for n in os.listdir(folder) if n.startswith(".symgen-")]
    replace_output(folder, NEW, ROBOT)
    assert snapshot(folder) == NEW
