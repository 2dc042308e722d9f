"""A full TMPDIR (issue 26, item 17): `generate` and `symgen.load` end with one line and exit 3.

The real case mounts a tiny tmpfs as TMPDIR in a private mount namespace (`unshare -m`, root
only); the injected cases, which run everywhere, make `tempfile.mkdtemp` fail with ENOSPC, or
use a compiler that fails as gcc does when it cannot write its temporary files.
"""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from ccode import GENERATED, REPO_ROOT

import symgen
from symgen.cli import main
from symgen.errors import HostEnvironmentError

PLANAR3 = str(REPO_ROOT / "robots" / "planar3.yaml")
IN_A_TINY_TMPDIR = """
mount -t tmpfs -o size="$1" tmpfs "$2" || exit 99
shift 2
TMPDIR="$MOUNT" "$@"
status=$?
echo "left in TMPDIR: [$(ls -A "$MOUNT")]"
exit $status
"""


def _can_mount() -> bool:
    if os.geteuid() != 0 or not shutil.which("unshare"):
        return False
    probe = subprocess.run(["unshare", "-m", "sh", "-c", "mount -t tmpfs -o size=16k tmpfs /mnt"],
                           capture_output=True, check=False)
    return probe.returncode == 0


def _in_tiny_tmpdir(tmp_path: Path, size: str, *command: str) -> subprocess.CompletedProcess:
    mount = tmp_path / "tmpdir"
    mount.mkdir()
    env = {**os.environ, "MOUNT": str(mount), "XDG_CACHE_HOME": str(tmp_path / "xdg")}
    return subprocess.run(["unshare", "-m", "sh", "-c", IN_A_TINY_TMPDIR, "sh", size, str(mount), *command],
                          capture_output=True, text=True, env=env, check=False, cwd=REPO_ROOT)


def _one_line(stderr: str, *words: str) -> None:
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert all(w in stderr for w in words), stderr


@pytest.mark.skipif(not _can_mount(), reason="mounting a tmpfs needs root and unshare -m")
@pytest.mark.parametrize("size", ["64k", pytest.param("160k", marks=pytest.mark.slow)])
def test_generate_in_a_full_tmpdir_is_exit_3(size: str, tmp_path: Path):
    """Was: an OSError traceback, exit 1.  64 KiB: the generated C does not fit; 160 KiB: it does, the
    files written after it do not."""
    out = tmp_path / "out"
    result = _in_tiny_tmpdir(tmp_path, size, sys.executable, "-m", "symgen.cli", "generate", PLANAR3, "-o", str(out))
    assert result.returncode == 3, result.stderr
    _one_line(result.stderr, "No space left on device", "TMPDIR")
    assert result.stdout.strip().splitlines()[-1] == "left in TMPDIR: []"
    assert not out.exists()


@pytest.mark.skipif(not _can_mount(), reason="mounting a tmpfs needs root and unshare -m")
def test_load_in_a_full_tmpdir_is_one_line(tmp_path: Path):
    folder = tmp_path / "planar3"
    shutil.copytree(GENERATED / "planar3", folder)
    code = ("import sys, symgen\nfrom symgen.errors import HostEnvironmentError\ntry:\n    symgen.load(sys.argv[1])\n"
            "except HostEnvironmentError as exc:\n    print(exc, file=sys.stderr)\n    sys.exit(3)\n")
    result = _in_tiny_tmpdir(tmp_path, "32k", sys.executable, "-c", code, str(folder))
    assert result.returncode == 3, result.stderr
    _one_line(result.stderr, "No space left on device", "TMPDIR")
    assert result.stdout.strip().splitlines()[-1] == "left in TMPDIR: []"


def _no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_load_when_no_temporary_folder_can_be_made(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Injected: every command makes its temporary folders through `interrupt.scratch_folder`."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setattr(tempfile, "mkdtemp", _no_space)
    with pytest.raises(HostEnvironmentError, match="No space left on device.*TMPDIR") as caught:
        symgen.load(GENERATED / "planar3")
    assert "\n" not in str(caught.value)


def test_compiler_out_of_space_is_exit_3(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                         monkeypatch: pytest.MonkeyPatch):
    """Injected: gcc failing because TMPDIR is full is the machine's failure (exit 3), not the C's (exit 1)."""
    fake = tmp_path / "fake-cc"
    fake.write_text("#!/bin/sh\necho 'cc1: fatal error: cannot create temporary file: No space left on device' >&2\n"
                    "exit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("CC", str(fake))
    assert main(["generate", PLANAR3, "--lang", "c", "-o", str(tmp_path / "out")]) == 3
    err = capsys.readouterr().err
    _one_line(err, "fake-cc: cc1: fatal error: cannot create temporary file: No space left on device")
    assert not (tmp_path / "out").exists()
