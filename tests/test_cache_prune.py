"""The per-user cache stays bounded: the least recently used entries go first; the user's own files,
symbolic links, recent entries and the entry just made stay (symgen/codegen/cache_prune.py)."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from ccode import GENERATED, REPO_ROOT, metadata, nominal_phi

from symgen.codegen.cache_prune import RECENT_SECONDS, max_bytes, prune
from symgen.errors import HostEnvironmentError

MIB = 1 << 20
DAY = 86400.0


def aged(path: Path, days: float) -> Path:
    """``path`` last modified ``days`` ago (a symbolic link itself, not its target)."""
    when = time.time() - days * DAY
    os.utime(path, (when, when), follow_symlinks=False)
    return path


def library(root: Path, index: int, days: float, size: int = MIB) -> Path:
    """A library entry of ``size`` bytes with its record, as `cache.cached_library` names them."""
    entry = root / f"arm-{index:032x}.so"
    entry.write_bytes(b"\0" * (size - 2))
    (root / (entry.name + ".sha256")).write_text("x\n")  # 2 bytes: the pair is exactly `size`
    return aged(entry, days)


def generated(root: Path, name: str, days: float, size: int = MIB) -> Path:
    """A generated controller folder of ``size`` bytes, as `simulation.controllers.cache_entry` names it."""
    folder = root / "generated" / name
    (folder / "sub").mkdir(parents=True)
    (folder / "arm.c").write_bytes(b"\0" * (size // 2))
    (folder / "sub" / "arm.py").write_bytes(b"\0" * (size - size // 2))
    return aged(folder, days)


def test_least_recently_used_entries_go_first(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", "3")
    entries = [library(tmp_path, i, days=10 - i) for i in range(6)]  # entries[0] the least recently used
    assert prune(str(tmp_path)) == [e.name for e in entries[:3]]
    for entry in entries[:3]:
        assert not entry.exists() and not Path(f"{entry}.sha256").exists()
    for entry in entries[3:]:
        assert entry.exists() and Path(f"{entry}.sha256").exists()
    assert prune(str(tmp_path)) == []  # at the bound: nothing more


def old_file(path: Path, days: float = 30) -> Path:
    """A file of 1 MiB at ``path``, last modified ``days`` ago."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"\0" * MIB)
    return aged(path, days)


def test_the_users_files_and_links_are_never_touched(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", "0")
    outside = tmp_path / "outside"
    target = old_file(outside / "precious.so")
    cache = tmp_path / "cache"
    kept = [old_file(cache / "notes.txt"), old_file(cache / f"ARM-{0:032x}.so"),  # not an entry's name
            old_file(cache / f"arm-{1:032x}.so.bak"), old_file(cache / "generated" / "arm-0123456789abcdef.txt"),
            old_file(cache / "mine" / "data.bin")]
    link = cache / f"arm-{2:032x}.so"  # an entry's name, but a symbolic link: not symgen's
    link.symlink_to(target)
    folder_link = cache / "generated" / "arm-0123456789abcdef"
    folder_link.symlink_to(outside, target_is_directory=True)
    for path in (link, folder_link):
        aged(path, 30)
    wrong_split = generated(cache, "arm-00112233445566778899aabbccdd", days=30)  # 28 hex digits in one run
    assert prune(str(cache)) == []
    for path in [*kept, link, folder_link, wrong_split, target]:
        assert os.path.lexists(path), path
    assert target.stat().st_size == MIB


def test_recent_entries_and_the_new_one_stay_over_the_bound(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", "0")
    new = library(tmp_path, 1, days=400)  # the entry just built (an old clock is no reason to drop it)
    recent = library(tmp_path, 2, days=0.5 * RECENT_SECONDS / DAY)  # in use by another process, perhaps
    old = library(tmp_path, 3, days=2)
    assert prune(str(tmp_path), keep=new.name) == [old.name]
    assert new.exists() and recent.exists() and not old.exists()


def test_generated_folders_and_libraries_share_one_bound(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", "2")
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "precious").write_bytes(b"keep")
    cache = tmp_path / "cache"
    cache.mkdir()
    oldest = generated(cache, "arm-0123456789abcdef-0123456789ab", days=9)
    (oldest / "sub" / "link").symlink_to(outside, target_is_directory=True)  # removed as a link, not followed
    middle = library(cache, 1, days=8)
    older_format = generated(cache, "arm-fedcba9876543210", days=7)  # before the generator's digest was in the name
    newest = library(cache, 2, days=1)
    assert prune(str(cache)) == ["generated/arm-0123456789abcdef-0123456789ab", middle.name]
    assert not oldest.exists() and not middle.exists() and older_format.exists() and newest.exists()
    assert (outside / "precious").read_bytes() == b"keep"


def test_stale_partial_writes_are_removed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", "512")
    stale = tmp_path / f".arm-{1:032x}.so.4242-0badcafe.tmp"  # `cache._write_atomically`'s name, a killed build
    fresh = tmp_path / f".arm-{2:032x}.so.4343-0badcafe.tmp"  # a build under way
    for path in (stale, fresh):
        path.write_bytes(b"\0")
    aged(stale, 2)
    assert prune(str(tmp_path)) == []
    assert not stale.exists() and fresh.exists()


def test_a_delete_cut_short_leaves_no_half_entry(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Ctrl-C inside the removal of a generated folder: the entry's name is gone already (renamed
    first), so no half controller is found under it; the next prune removes what was left."""
    import shutil

    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", "0")
    entry = generated(tmp_path, "arm-0123456789abcdef-0123456789ab", days=30)
    real_rmtree = shutil.rmtree

    def interrupted(path, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ARG001
        os.unlink(os.path.join(path, "arm.c"))  # some files gone, then the interrupt
        raise KeyboardInterrupt

    monkeypatch.setattr(shutil, "rmtree", interrupted)
    with pytest.raises(KeyboardInterrupt):
        prune(str(tmp_path))
    assert not entry.exists()
    (trash,) = [p for p in (tmp_path / "generated").iterdir()]
    assert trash.name.startswith(".pruned-arm-0123456789abcdef-0123456789ab.") and (trash / "sub" / "arm.py").exists()
    monkeypatch.setattr(shutil, "rmtree", real_rmtree)
    assert prune(str(tmp_path)) == [] and list((tmp_path / "generated").iterdir()) == []


@pytest.mark.parametrize("text", ["abc", "-1", "1e3", "2.5", " 7 x", "\u0661\u0662", "1" * 10])
def test_a_malformed_bound_is_refused_in_one_line(text: str, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", text)
    with pytest.raises(HostEnvironmentError, match=r"^SYMGEN_CACHE_MAX_MB: expected a whole number of MiB") as info:
        max_bytes()
    assert "\n" not in str(info.value)


def test_the_bound(monkeypatch: pytest.MonkeyPatch):
    monkeypatch.delenv("SYMGEN_CACHE_MAX_MB", raising=False)
    assert max_bytes() == 512 * MIB
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", " 0 ")
    assert max_bytes() == 0
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", "64")
    assert max_bytes() == 64 * MIB


@dataclass
class OldCache:
    root: Path
    entries: tuple[Path, Path]


@pytest.fixture
def old_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> OldCache:
    """A private cache (``$XDG_CACHE_HOME/symgen``) bounded at 0 MiB, holding a library and a generated
    controller last used 30 days ago."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", "0")
    cache = tmp_path / "xdg" / "symgen"
    cache.mkdir(parents=True, mode=0o700)
    (tmp_path / "xdg").chmod(0o700)
    return OldCache(cache, (library(cache, 7, days=30), generated(cache, "arm-0123456789abcdef-0123456789ab", days=30)))


def test_load_prunes_after_a_build_and_marks_a_hit_used(old_cache: OldCache):
    """Through `symgen.load`: building planar3's library removes the old entries; a second load is a
    hit that marks the entry used, and the loaded code still computes."""
    import symgen

    cache, (old, old_folder) = old_cache.root, old_cache.entries
    symgen.load(GENERATED / "planar3")
    assert not old.exists() and not Path(f"{old}.sha256").exists() and not old_folder.exists()
    built = list(cache.glob("planar3-*.so"))
    assert len(built) == 1 and Path(f"{built[0]}.sha256").exists()
    aged(built[0], 30)
    again = symgen.load(GENERATED / "planar3")
    assert list(cache.glob("planar3-*.so")) == built  # a hit, not a rebuild
    assert time.time() - built[0].stat().st_mtime < RECENT_SECONDS
    M = np.asarray(again.m([0.1, 0.2, 0.3], nominal_phi(metadata("planar3"))))
    assert M.shape == (3, 3) and np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)


def test_a_malformed_bound_stops_load_before_it_builds(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    import symgen

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setenv("SYMGEN_CACHE_MAX_MB", "lots")
    with pytest.raises(HostEnvironmentError, match="SYMGEN_CACHE_MAX_MB"):
        symgen.load(GENERATED / "planar3")
    assert not list((tmp_path / "xdg").rglob("*.so"))


def test_a_simulations_new_controller_prunes_and_a_reuse_marks_it_used(old_cache: OldCache):
    """Through `simulation.controllers`: generating planar3's controller into the cache removes the old
    entries; the next simulation of the same controller reuses it and marks it used."""
    import symgen
    from symgen.simulation.controllers import cache_entry, checked_generated_folder

    old, old_folder = old_cache.entries
    robot = symgen.load_robot(REPO_ROOT / "robots" / "planar3.yaml")
    first = checked_generated_folder(robot).path
    assert first == cache_entry(robot) and (first / "planar3.c").is_file()
    assert not old.exists() and not old_folder.exists()
    aged(first, 30)
    assert checked_generated_folder(robot).path == first
    assert time.time() - first.stat().st_mtime < RECENT_SECONDS
