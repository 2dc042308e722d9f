"""The simulation's generated code lives in the private per-user cache (owner-only folders)."""

from __future__ import annotations

from pathlib import Path

import pytest

MAX_SAMPLES = 100_000  # symgen.cli.check.MAX_SAMPLES, checked in test_check_samples_out_of_range


# -- the simulation's generated code lives in the private per-user cache -----------------
def test_simulation_cache_is_private(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Class: loading code from a predictable, world-writable place another user controls."""
    from symgen.codegen.cache import CacheError, private_cache_folder

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    generated = private_cache_folder("generated")
    assert generated == tmp_path / "xdg" / "symgen" / "generated"
    assert generated.stat().st_mode & 0o777 == 0o700
    generated.chmod(0o777)
    with pytest.raises(CacheError, match="writable by group or others"):
        private_cache_folder("generated")
    generated.rmdir()
    (tmp_path / "elsewhere").mkdir()
    generated.symlink_to(tmp_path / "elsewhere", target_is_directory=True)
    with pytest.raises(CacheError, match="not a private folder"):
        private_cache_folder("generated")
