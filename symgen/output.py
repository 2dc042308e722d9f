"""The write protocol of `symgen generate`: replace only what symgen wrote, one file at a time.

The output folder is used in place (never renamed, deleted or recreated), so its mode, owner,
a mount point or bind mount, and a symbolic link to it all stay as they are. It must be
absent (created), empty, or hold symgen output, recognised by its metadata file
``<robot>.json`` (JSON with ``"generator": "symgen …"`` and ``"robot": "<robot>"``). Only that
file and those it lists (its ``"files"``; in older outputs without it, ``<robot>.h .c .py`` as
its options' languages say) are symgen's; every other file is the user's, never touched.
Anything else is refused (`OutputFolderError`, exit 2) before anything is written.

Commit protocol, inside the folder, under an exclusive ``flock`` on the folder itself:
  1. roll forward an earlier run's journal, then remove dead runs' staging files;
  2. stage every new file as ``.symgen-<token>-<name>`` (written, fsynced);
  3. stage the journal (the renames and removals planned) and fsync the folder;
  4. rename the journal to ``.symgen-journal``: the commit point;
  5. unlink old files the new output lacks, then ``os.replace`` each staged file onto its
     name, the metadata last;
  6. unlink the journal.
An interruption before 4 leaves the old output (plus staging litter that step 1 of the next
run removes); after 4 the next run (or `settle`, or a reader through `settled`) completes the
renames. SIGINT during 4–6 is deferred until 6 is done. `_fault` is called between steps so
tests can interrupt every step deterministically.

A journal is as untrusted as any file in a folder (a checkout can carry one), so rolling one
forward does no more than a run for its robot could: it is applied only when it is this user's,
in a folder that holds symgen output (or only what the journal itself renamed), and then only
the renames of staging files that exist, onto absent names or files the robot's metadata lists,
and only the removals of files that metadata lists with the journal's SHA-256 (`_journal_problem`,
`_removable`); otherwise `JournalRefusedError`, nothing applied.  Staging litter is removed only in
a folder that holds symgen output.

A utility (codegen and simulation both write through it).

May import: errors, interrupt, jsontext; nothing else of symgen.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import re
import secrets
import signal
import stat
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from . import interrupt, jsontext
from .errors import HostEnvironmentError, printable

JOURNAL = ".symgen-journal"
STAGING = re.compile(r"\.symgen-([0-9a-f]{16})-(.+)")
LEGACY_SUFFIXES = (".h", ".c", ".py", ".json")  # the files of an output whose metadata has no "files"
LANGUAGE_SUFFIXES = {"c": (".h", ".c"), "python": (".py",)}
MAX_METADATA_BYTES = 64 << 20  # a larger *.json is not symgen's; do not read it
IGNORED_WHEN_EMPTY = {"lost+found"}  # the root of a freshly made file system counts as empty


class OutputFolderError(HostEnvironmentError):
    """The output folder holds what symgen did not write; nothing was touched.
    `symgen generate` reports it as bad input (exit 2); other callers see an environment error."""


class OutputInterrupted(KeyboardInterrupt):
    """SIGINT during the write; the message says which output the folder now holds."""


@dataclass
class WriteResult:
    written: list[str]
    removed: list[str] = field(default_factory=list)
    kept: list[str] = field(default_factory=list)  # listed by the old metadata, edited since: left alone


def _fault(step: str) -> None:
    """Called after every step of the protocol; tests replace it to interrupt there."""


# -- the folder --------------------------------------------------------------------------------
def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _plain_name(name: object) -> bool:
    return isinstance(name, str) and name not in ("", ".", "..") and "/" not in name and "\0" not in name


def _metadata(folder: Path, name: str) -> dict | None:
    """``folder/name`` as symgen metadata, or None when it is not symgen's."""
    path = folder / name
    try:
        info = path.lstat()
        if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_METADATA_BYTES:
            return None
        data = json.loads(path.read_bytes())
    except (OSError, ValueError):
        return None
    if (isinstance(data, dict) and isinstance(data.get("generator"), str) and data["generator"].startswith("symgen")
            and data.get("robot") == name[:-len(".json")]):
        return data
    return None


def outputs_in(folder: Path, present: Iterable[str] | None = None) -> dict[str, dict]:
    """The symgen metadata files of ``folder`` (``present``: its entries, when already listed), by
    name.  A dotfile (a staging file, the journal) is never one; nor is any other JSON."""
    names = os.listdir(folder) if present is None else present
    return {n: data for n in sorted(names) if n.endswith(".json") and not n.startswith(".")
            and (data := _metadata(folder, n))}


def _owned(name: str, data: dict, present: set[str]) -> dict[str, str | None]:
    """The files of one earlier output: name -> the SHA-256 its metadata records (None: not recorded)."""
    robot = name[:-len(".json")]
    listed = data.get("files")
    if isinstance(listed, dict):
        owned = {k: (v.lower() if isinstance(v, str) else None) for k, v in listed.items() if _plain_name(k)}
    else:  # before "files": the languages of its options say which of the four it wrote
        languages = (data.get("options") or {}).get("languages") if isinstance(data.get("options"), dict) else None
        suffixes = LEGACY_SUFFIXES if not isinstance(languages, list) else tuple(
            s for lang in languages if isinstance(lang, str) for s in LANGUAGE_SUFFIXES.get(lang, ()))
        owned = {robot + suffix: None for suffix in suffixes if robot + suffix in present}
    owned[name] = None
    return owned


@dataclass
class _Plan:
    folder: Path
    robot: str
    renames: list[str]  # new file names
    remove: dict[str, str | None]  # old symgen files the new output lacks -> recorded SHA-256
    kept: list[str]


def _describe(folder: Path) -> str:
    return "the current folder" if str(folder) in ("", ".") else str(folder)


def _kind(path: Path) -> str:
    mode = path.lstat().st_mode
    return "a symbolic link" if stat.S_ISLNK(mode) else "a folder" if stat.S_ISDIR(mode) else "not a regular file"


def _plan(folder: Path, robot: str, names: Iterable[str], journal_pending: bool = False) -> _Plan:
    """What replacing ``robot``'s output in ``folder`` by ``names`` does; `OutputFolderError` if it
    would touch anything symgen did not write."""
    where = _describe(folder)
    present = set(os.listdir(folder))
    ours = {n for n in present if n == JOURNAL or STAGING.fullmatch(n)}
    outputs = outputs_in(folder, present)
    owned_by: dict[str, str] = {}
    for meta_name, data in outputs.items():
        for owned in _owned(meta_name, data, present):
            owned_by.setdefault(owned, meta_name)
    others = present - ours - IGNORED_WHEN_EMPTY
    if not outputs and others and not journal_pending:
        why = "it is a git checkout (it holds .git)" if ".git" in present else (
            f"it holds {len(others)} file{'s' if len(others) > 1 else ''} and no symgen output "
            f"(no <robot>.json written by symgen)")
        raise OutputFolderError(printable(f"{where}: refusing to write the output there: {why}; "
                                      f"choose an empty or new folder"))
    mine = f"{robot}.json"
    previous = _owned(mine, outputs[mine], present) if mine in outputs else {}
    new = sorted(names)
    for name in new:
        if name not in present or journal_pending:
            continue
        if name not in previous:
            owner = f"{owned_by[name]} lists it" if name in owned_by else (
                f"{mine} does not list it" if mine in outputs else f"there is no {mine}")
            raise OutputFolderError(printable(f"{folder / name}: exists and is not symgen's output of {robot} "
                                          f"({owner}); move it away or choose another folder"))
        if not stat.S_ISREG((folder / name).lstat().st_mode):
            raise OutputFolderError(printable(f"{folder / name}: is {_kind(folder / name)}, not a file symgen "
                                          f"wrote; move it away or choose another folder"))
    remove, kept = {}, []
    for name, digest in sorted(previous.items()):
        path = folder / name
        if name in new or name not in present or not stat.S_ISREG(path.lstat().st_mode):
            continue
        if digest is not None and _sha256(path) != digest:
            kept.append(name)  # edited since symgen wrote it
        else:
            remove[name] = digest
    return _Plan(folder, robot, new, remove, kept)


def _open_folder(folder: Path, create: bool) -> int | None:
    """A descriptor of the output folder (created when absent and ``create``); None when absent."""
    where = _describe(folder)
    try:
        info = os.lstat(folder)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise HostEnvironmentError(printable(f"{where}: cannot write the output folder ({exc.strerror})")) from None
    if info is not None and stat.S_ISLNK(info.st_mode) and not os.path.exists(folder):
        raise OutputFolderError(printable(f"{where}: is a symbolic link to a missing folder; create its target first"))
    if info is not None and not os.path.isdir(folder):
        raise OutputFolderError(printable(f"{where}: exists and is not a folder; symgen writes a folder of files "
                                      f"(choose another -o)"))
    if info is None:
        if not create:
            return None
        try:
            folder.mkdir(parents=True)  # mode from the umask, as any new folder
        except FileExistsError:
            return _open_folder(folder, create)  # made meanwhile by someone else: check it like any other
        except OSError as exc:
            raise HostEnvironmentError(printable(f"{where}: cannot write the output folder ({exc.strerror})")) \
                from None
    try:
        return os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as exc:
        raise HostEnvironmentError(printable(f"{where}: cannot write the output folder ({exc.strerror})")) from None


def _lock(fd: int) -> bool:
    """Exclusive lock on the folder itself (no lock file to leave behind); False where the
    file system has no flock (some network file systems): then runs are not serialised."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
    except OSError as exc:
        if exc.errno in (errno.EBADF, errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL):
            return False
        raise
    return True


def _fsync_folder(fd: int) -> None:
    with contextlib.suppress(OSError):  # some file systems refuse fsync on a folder; the renames still hold
        os.fsync(fd)


# -- recovery ----------------------------------------------------------------------------------
class JournalRefusedError(OutputFolderError):
    """A ``.symgen-journal`` that applying could touch what symgen did not write; nothing was applied."""


def _read_journal(folder: Path) -> dict | None:
    path = folder / JOURNAL
    try:
        info = path.lstat()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise HostEnvironmentError(printable(f"{path}: cannot read the commit journal ({exc.strerror})")) from None
    try:
        data = json.loads(path.read_bytes()) if stat.S_ISREG(info.st_mode) else None
        token, renames, remove = data["token"], data["rename"], data["remove"]
        valid = (isinstance(token, str) and re.fullmatch(r"[0-9a-f]{16}", token) and isinstance(renames, list)
                 and all(_plain_name(n) for n in renames) and isinstance(remove, dict)
                 and all(_plain_name(n) for n in remove) and _plain_name(data.get("robot")))
    except (OSError, ValueError, KeyError, TypeError):
        valid = False
    if not valid:
        raise JournalRefusedError(printable(f"{path}: not a commit journal symgen writes; not applied: inspect the "
                                       f"folder and remove it"))
    return data


def _staged(folder: Path, token: str, name: str) -> bool:
    """Whether the staging file of ``name`` exists: a regular file of this user's (a run of another
    user, or a symbolic link, is never renamed onto an output name)."""
    try:
        info = (folder / f".symgen-{token}-{name}").lstat()
    except FileNotFoundError:
        return False
    return stat.S_ISREG(info.st_mode) and info.st_uid == os.getuid()


def _journal_problem(folder: Path, journal: dict) -> str | None:
    """Why applying ``journal`` could touch what symgen did not write (None: it cannot).  It must be
    this user's, in a folder that passes the test a run for the journal's robot passes (symgen
    output, or nothing but what the journal itself renamed), and each rename whose staging file
    exists must land on an absent name or on a file the robot's metadata lists."""
    robot, token = journal["robot"], journal["token"]
    if (folder / JOURNAL).lstat().st_uid != os.getuid():
        return "it is another user's"
    present = set(os.listdir(folder))
    outputs = outputs_in(folder, present)
    owned = {name for meta_name, data in outputs.items() for name in _owned(meta_name, data, present)}
    pending = {name for name in journal["rename"] if _staged(folder, token, name)}
    renamed = set(journal["rename"]) - pending  # renamed before the interruption
    others = present - {n for n in present if n == JOURNAL or STAGING.fullmatch(n)} - IGNORED_WHEN_EMPTY \
        - owned - renamed
    if not outputs and others:
        return ("the folder is a git checkout (it holds .git)" if ".git" in present else
                f"the folder holds {len(others)} file{'s' if len(others) > 1 else ''} and no symgen output")
    mine = f"{robot}.json"
    listed = set(_owned(mine, outputs[mine], present)) if mine in outputs else set()
    for name in sorted(pending & present):
        if name not in listed or not stat.S_ISREG((folder / name).lstat().st_mode):
            return f"it would replace {name}, which {mine} does not list"
    return None


def _refuse_unfit(folder: Path, journal: dict) -> None:
    problem = _journal_problem(folder, journal)
    if problem:
        raise JournalRefusedError(printable(f"{folder / JOURNAL}: a commit journal that does not fit the folder "
                                       f"({problem}); not applied: remove it if no symgen run was cut short "
                                       f"here"))


def _removable(folder: Path, name: str, digest: object, metadata: dict | None) -> bool:
    """A journal's removal is applied only to a file that ``metadata`` (the robot's, before the
    renames) lists with the journal's SHA-256, and that still has it: never by name alone."""
    path = folder / name
    listed = metadata.get("files") if metadata else None
    if not (isinstance(digest, str) and isinstance(listed, dict) and listed.get(name) == digest):
        return False
    try:
        return stat.S_ISREG(path.lstat().st_mode) and _sha256(path) == digest
    except FileNotFoundError:
        return False


def _roll_forward(folder: Path, fd: int, journal: dict) -> None:
    """Finish a committed run in its order (the removals, then each staged file onto its name,
    the metadata last), under the rules of `_journal_problem` and `_removable`; unlink the journal."""
    _refuse_unfit(folder, journal)
    robot, token = journal["robot"], journal["token"]
    metadata = _metadata(folder, f"{robot}.json")
    for name, digest in journal["remove"].items():
        if name not in journal["rename"] and _removable(folder, name, digest, metadata):
            with contextlib.suppress(FileNotFoundError):
                (folder / name).unlink()
    for name in _commit_order(journal["rename"], robot):
        if _staged(folder, token, name):
            os.replace(folder / f".symgen-{token}-{name}", folder / name)
    _fsync_folder(fd)
    (folder / JOURNAL).unlink()
    _fsync_folder(fd)


def _commit_order(names: Iterable[str], robot: str) -> list[str]:
    """The renames with the metadata last: until it is renamed, the old metadata still lists the
    old files (what a roll forward checks its removals against)."""
    return sorted(names, key=lambda name: (name == f"{robot}.json", name))


def _remove_litter(folder: Path, accepted: bool = False) -> None:
    """Staging files of runs that are gone: with the folder locked no live run can own one (a PID
    would not say so: containers reuse PIDs).  Only in a folder that holds symgen output, or that
    a run has just ``accepted`` (`_plan` passed: absent, empty but for symgen's names, or symgen's)."""
    present = os.listdir(folder)
    if not accepted and not outputs_in(folder, present):
        return
    for name in present:
        if STAGING.fullmatch(name) and stat.S_ISREG((folder / name).lstat().st_mode):
            with contextlib.suppress(FileNotFoundError):
                (folder / name).unlink()


def _recover(folder: Path, fd: int, locked: bool) -> bool:
    """Complete an interrupted commit (True if there was one), then remove dead runs' staging files."""
    journal = _read_journal(folder)
    if journal is not None:
        _roll_forward(folder, fd, journal)
    if locked:  # else another run may be staging right now
        _remove_litter(folder)
    return journal is not None


def settle(directory: str | Path) -> bool:
    """Complete an interrupted commit in ``directory`` (for readers that find ``.symgen-journal``);
    True if there was one.  `JournalRefusedError` when the journal does not fit the folder."""
    folder = Path(directory)
    fd = _open_folder(folder, create=False)
    if fd is None:
        return False
    try:
        return _recover(folder, fd, _lock(fd))
    finally:
        os.close(fd)


@contextlib.contextmanager
def settled(directory: str | Path) -> Iterator[bool]:
    """``directory`` locked against commits for the block (a reader sees one whole output, never a
    commit half done), with an interrupted commit completed first; yields whether there was one.
    Raises `JournalRefusedError`, or `HostEnvironmentError` when the commit cannot be completed (an OS
    error, e.g. a read-only folder).  A missing folder yields False (the reader reports it)."""
    folder = Path(directory)
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        yield False
        return
    try:
        locked = _lock(fd)
        try:
            with interrupt.critical(None), _sigint_deferred() as pending:
                recovered = _recover(folder, fd, locked)
        except OSError as exc:
            raise HostEnvironmentError(printable(
                f"{folder}: a symgen generate into it was cut short while committing, and completing its "
                f"commit failed ({exc.strerror}); run symgen generate -o {folder} again")) from None
        if pending:
            raise KeyboardInterrupt
        yield recovered
    finally:
        os.close(fd)  # releases the lock


# -- writing -----------------------------------------------------------------------------------
def _stage(folder: Path, token: str, name: str, data: bytes, staged: list[Path]) -> None:
    path = folder / f".symgen-{token}-{name}"
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o666)
    staged.append(path)
    try:
        with contextlib.suppress(FileNotFoundError):
            old = (folder / name).lstat()
            if stat.S_ISREG(old.st_mode):
                os.fchmod(fd, stat.S_IMODE(old.st_mode))  # a replaced file keeps its mode
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[list[int]]:
    """SIGINT is recorded, not raised, inside the block (the commit takes microseconds). After
    it, ``pending`` is non-empty when the caller should act as on KeyboardInterrupt; a custom
    SIGINT handler is called instead, an ignored SIGINT stays ignored."""
    pending: list[int] = []
    try:
        previous = signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    except ValueError:  # not the main thread: SIGINT is never raised here anyway
        yield pending
        return
    try:
        yield pending
    finally:
        signal.signal(signal.SIGINT, previous)
        if pending and previous is not signal.default_int_handler and previous != signal.SIG_DFL:
            pending.clear()
            if callable(previous):
                previous(signal.SIGINT, None)


def _commit(plan: _Plan, fd: int, token: str, journal_tmp: Path) -> None:
    folder = plan.folder
    os.replace(journal_tmp, folder / JOURNAL)
    _fsync_folder(fd)
    _fault("commit")
    for name in plan.remove:  # first, while the old metadata lists them (see `_roll_forward`)
        with contextlib.suppress(FileNotFoundError):
            (folder / name).unlink()
        _fault(f"remove {name}")
    for name in _commit_order(plan.renames, plan.robot):
        os.replace(folder / f".symgen-{token}-{name}", folder / name)
        _fault(f"rename {name}")
    _fsync_folder(fd)
    (folder / JOURNAL).unlink()
    _fsync_folder(fd)
    _fault("journal removed")


def _cannot(where: str, exc: OSError, state: str) -> HostEnvironmentError:
    return HostEnvironmentError(printable(f"{where}: cannot write the output folder ({exc.strerror}); {state}"))


def _write_locked(folder: Path, fd: int, locked: bool, files: Mapping[str, str | bytes], robot: str) -> WriteResult:
    where = _describe(folder)
    token = secrets.token_hex(8)
    staged: list[Path] = []
    try:
        _fault("lock")
        # an earlier run's commit is completed, not cut again (`interrupt.critical`: when the command
        # runs in the CLI's worker thread, Ctrl-C in the main thread waits for the section)
        with interrupt.critical(f"{where}: the old output is unchanged"), _sigint_deferred() as pending:
            _recover(folder, fd, locked)
        if pending:
            raise KeyboardInterrupt
        _fault("recover")
        plan = _plan(folder, robot, files)
        if locked:
            _remove_litter(folder, accepted=True)
        for name in plan.renames:
            text = files[name]
            _stage(folder, token, name, text.encode("utf-8") if isinstance(text, str) else text, staged)
            _fault(f"stage {name}")
        journal = {"token": token, "robot": robot, "rename": plan.renames, "remove": plan.remove}
        _stage(folder, token, JOURNAL, (jsontext.dumps(journal, indent=1) + "\n").encode(), staged)
        _fsync_folder(fd)
        _fault("journal staged")
    except (Exception, KeyboardInterrupt) as exc:  # not a (simulated) kill: nothing can clean up then
        for path in staged:
            with contextlib.suppress(OSError):
                path.unlink()
        if isinstance(exc, KeyboardInterrupt):
            raise OutputInterrupted(f"{where}: the old output is unchanged") from None
        if isinstance(exc, OSError):
            raise _cannot(where, exc, "the old output is unchanged") from None
        raise
    with interrupt.critical(f"{where}: the new output is complete"), _sigint_deferred() as pending:
        try:
            _commit(plan, fd, token, staged[-1])
        except OSError as exc:
            raise _cannot(where, exc, f"the commit was cut short: the next symgen generate into it completes "
                                      f"it ({JOURNAL})") from None
    if pending:
        raise OutputInterrupted(f"{where}: the new output is complete")
    return WriteResult(plan.renames, list(plan.remove), plan.kept)


def replace_output(directory: str | Path, files: Mapping[str, str | bytes], robot: str) -> WriteResult:
    """Replace ``robot``'s earlier symgen output in ``directory`` by ``files`` (name -> content),
    leaving every file symgen did not write as it is. Raises `OutputFolderError` (nothing touched),
    `HostEnvironmentError` (an OS error), `OutputInterrupted` (SIGINT; the message says whether
    the folder holds the old or the new output)."""
    folder = Path(directory)
    bad = [name for name in files if not _plain_name(name) or name == JOURNAL or STAGING.fullmatch(name)]
    if bad:
        raise ValueError(f"not a plain output file name: {bad[0]!r}")
    fd = _open_folder(folder, create=True)
    assert fd is not None
    try:
        try:
            locked = _lock(fd)  # waits for a concurrent run into the same folder
        except KeyboardInterrupt:
            raise OutputInterrupted(f"{_describe(folder)}: the old output is unchanged") from None
        return _write_locked(folder, fd, locked, files, robot)
    finally:
        os.close(fd)


def check_output(directory: str | Path, robot: str, languages: Iterable[str]) -> None:
    """Refuse early (`OutputFolderError`) an output folder that `replace_output` would refuse; writes
    nothing (the folder is checked again, locked, when the files are written)."""
    folder = Path(directory)
    fd = _open_folder(folder, create=False)
    if fd is None:
        return
    os.close(fd)
    names = [f"{robot}.json"] + [robot + s for lang in languages for s in LANGUAGE_SUFFIXES.get(lang, ())]
    try:
        journal = _read_journal(folder)
        if journal is not None:
            _refuse_unfit(folder, journal)
        _plan(folder, robot, names, journal_pending=journal is not None)
    except OSError as exc:
        raise HostEnvironmentError(printable(f"{_describe(folder)}: cannot read the output folder "
                                             f"({exc.strerror})")) from None
