"""`symgen.load`: the committed C at C speed from Python, against independent oracles.

* every function against the generated NumPy module (same shapes, ≤ 1e-12 relative), and
  M, Vm·q̇, G, τ against Pinocchio;
* `init` and a run of `step`s against the NumPy module's;
* the state layout recorded in <name>.json against the header's struct text and against the
  hand-written layout of tests/ccode.py;
* refusals, each one clear line: a missing folder, no json, an old json, a C edited after
  generation, no compiler, and an unsafe cache (mode 0777, a symbolic link, another owner);
* the cache is reused: a second load compiles nothing.
"""

from __future__ import annotations

import ctypes
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from ccode import GENERATED, metadata, nominal_phi, python_module, state_type
from oracles import inverse_dynamics, mass_matrix, pinocchio_model, random_state

import symgen
from symgen.codegen.cache import CacheError, GeneratedFolderError, cache_folder
from symgen.codegen.cmodule import plain_state_structure
from symgen.codegen.compile import CompilerNotFoundError

ARMS = ["planar3", "panda"]
FUNCTIONS = ("m", "vm", "g", "tau", "y", "ybar", "xbar", "jbar", "jbar_dot", "kinematics")


@pytest.fixture(scope="module")
def loaded(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Each arm loaded once, with a private cache (the user's ~/.cache is not touched)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg")))
        yield {name: symgen.load(GENERATED / name) for name in ARMS}


@pytest.fixture
def private_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    return tmp_path / "xdg" / "symgen"


def relative(actual: np.ndarray, reference: np.ndarray) -> float:
    scale = max(float(np.abs(reference).max()), 1e-300)
    return float(np.abs(np.asarray(actual) - reference).max()) / scale


def arguments(meta: dict, rng: np.random.Generator) -> dict[str, tuple]:
    n, phi = meta["n"], nominal_phi(meta) * rng.uniform(0.5, 1.5, meta["p"])
    q, qd, qdd, extra = rng.uniform(-3, 3, n), rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    return {"m": (q, phi), "vm": (q, qd, phi), "g": (q, phi), "tau": (q, qd, qdd, phi), "y": (q, qd, qdd),
            "ybar": (q, qd, extra, qdd), "xbar": (q,), "jbar": (q,), "jbar_dot": (q, qd), "kinematics": (q, qd)}


@pytest.mark.parametrize("name", ARMS)
def test_every_function_matches_the_numpy_module(name: str, loaded: dict, rng: np.random.Generator):
    c, py = loaded[name], python_module(name)
    for _ in range(10):
        for function, args in arguments(metadata(name), rng).items():
            got, expected = getattr(c, function)(*args), getattr(py, function)(*args)
            got, expected = (got, expected) if isinstance(expected, tuple) else ((got,), (expected,))
            assert len(got) == len(expected), function
            for a, b in zip(got, expected, strict=True):
                assert isinstance(a, np.ndarray) and a.shape == b.shape, (function, a.shape, b.shape)
                assert relative(a, b) <= 1e-12, function
    assert set(FUNCTIONS) <= set(dir(c)) and (c.N, c.P) == (py.N, py.P) and c.PARAMETERS == py.PARAMETERS


@pytest.mark.parametrize("name", ARMS)
def test_dynamics_match_pinocchio(name: str, loaded: dict, rng: np.random.Generator):
    robot = symgen.load_robot(GENERATED.parent / "robots" / f"{name}.yaml")
    model, data = pinocchio_model(robot)
    c, phi = loaded[name], nominal_phi(metadata(name))
    for _ in range(10):
        q, qd, qdd = random_state(rng, robot)
        gravity = pin.computeGeneralizedGravity(model, data, q)
        assert relative(c.m(q, phi), mass_matrix(model, data, q)) < 1e-10
        assert relative(c.vm(q, qd, phi) @ qd, pin.rnea(model, data, q, qd, np.zeros(robot.n)) - gravity) < 1e-10
        assert np.abs(c.g(q, phi) - gravity).max() <= 1e-10 * max(1.0, np.abs(gravity).max())
        assert relative(c.tau(q, qd, qdd, phi), inverse_dynamics(model, data, robot, q, qd, qdd)) < 1e-10


@pytest.mark.parametrize("name", ARMS)
def test_init_and_steps_match_the_numpy_module(name: str, loaded: dict, rng: np.random.Generator):
    c, py = loaded[name], python_module(name)
    sc, sp = c.init(), py.init()
    for field, _ in sc._fields_:
        c_value, py_value = (np.asarray(getattr(s, field), dtype=float) for s in (sc, sp))
        assert np.array_equal(c_value, py_value), field
    n = c.N
    q, qd = rng.uniform(-0.5, 0.5, n), np.zeros(n)
    x0 = py.xbar(q)
    for k in range(20):  # a short closed loop on a double integrator, both states evolving
        xd = x0 + 0.01 * np.sin(0.1 * k + np.arange(n))
        args = (q, qd, xd, 0.1 * np.cos(0.1 * k + np.arange(n)), np.zeros(n))
        (status_c, tau_c), (status_py, tau_py) = c.step(sc, *args), py.step(sp, *args)
        assert status_c == status_py == c.OK
        assert tau_c.shape == tau_py.shape == (n,) and relative(tau_c, tau_py) <= 1e-12, k
        assert relative(sc.phi, sp.phi) <= 1e-12 and sc.saturated == sp.saturated
        qd = qd + 1e-3 * np.clip(tau_c, -10, 10)
        q = q + 1e-3 * qd


def test_state_fields_read_as_arrays(loaded: dict):
    c = loaded["planar3"]
    s = c.init()
    phi = s.phi
    assert isinstance(phi, np.ndarray) and phi.shape == (c.P,) and isinstance(s.dt, float)
    with pytest.raises(ValueError, match="read-only"):
        phi[0] = 1.0  # a copy: it cannot silently fail to change the state
    s.phi = np.arange(c.P)
    assert np.array_equal(s.phi, np.arange(c.P)) and np.array_equal(phi, c.init().phi)
    with pytest.raises(ValueError, match="phi: expected 7 entries, got 3"):
        s.phi = [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="q: expected 3 entries, got 2"):
        c.m([0.0, 1.0], np.zeros(c.P))
    with pytest.raises(ctypes.ArgumentError):
        c.step(python_module("planar3").init(), *[np.zeros(3)] * 5)  # not the C state: refused, not read


STRUCT = re.compile(r"typedef struct \{\n(.*?)\n\} (\w+);", re.S)
FIELD = re.compile(r"^\s*(\w+(?: \w+)?) (\w+)(?:\[(\d+)\])?;", re.M)


@pytest.mark.parametrize("name", ["planar3", "panda", "scara"])
def test_state_layout_matches_the_header_and_the_hand_written_one(name: str):
    meta = metadata(name)
    body, struct = STRUCT.search((GENERATED / name / f"{name}.h").read_text()).groups()
    real = {f"{name}_real": meta["options"]["real"]}
    header = [{"name": f, "type": real.get(t, t), "length": int(length) if length else None}
              for t, f, length in FIELD.findall(body)]
    assert meta["state"] == {"struct": struct, "fields": header}
    hand = state_type(ctypes.c_double, meta["n"], meta["p"])
    built = plain_state_structure(meta["state"])
    assert [f for f, _ in built._fields_] == [f for f, _ in hand._fields_]
    assert ctypes.sizeof(built) == ctypes.sizeof(hand)
    assert [getattr(built, f).offset for f, _ in built._fields_] == [getattr(hand, f).offset for f, _ in hand._fields_]


def test_metadata_lists_the_files_with_their_hashes():
    import hashlib

    for folder in sorted(p for p in GENERATED.iterdir() if p.is_dir()):
        meta = json.loads((folder / f"{folder.name}.json").read_text())
        listed = {p.name for p in folder.iterdir() if p.suffix in (".c", ".h", ".py")}
        assert set(meta["files"]) == listed, folder
        for file, digest in meta["files"].items():
            assert hashlib.sha256((folder / file).read_bytes()).hexdigest() == digest, file


# -- refusals -------------------------------------------------------------------------------------
def copy_of(name: str, tmp_path: Path) -> Path:
    folder = tmp_path / name
    shutil.copytree(GENERATED / name, folder, ignore=shutil.ignore_patterns("__pycache__"))
    return folder


def test_tampered_c_is_refused(tmp_path: Path, private_cache: Path):
    folder = copy_of("planar3", tmp_path)
    source = folder / "planar3.c"
    source.write_text(source.read_text().replace("return PLANAR3_OK;", "return PLANAR3_SINGULAR;"))
    message = r"planar3\.c: does not match planar3\.json \(SHA-256 differs\)"
    with pytest.raises(GeneratedFolderError, match=message) as e:
        symgen.load(folder)
    assert "\n" not in str(e.value) and not private_cache.exists()  # refused before anything is built
    (folder / "planar3.c").write_bytes((GENERATED / "planar3" / "planar3.c").read_bytes())
    header = folder / "planar3.h"
    header.write_text(header.read_text().replace("#define PLANAR3_OK 0", "#define PLANAR3_OK 1"))
    with pytest.raises(GeneratedFolderError, match=r"planar3\.h: does not match"):
        symgen.load(folder)


def test_missing_and_foreign_folders_are_refused(tmp_path: Path, private_cache: Path):
    with pytest.raises(GeneratedFolderError, match="no such folder of generated code"):
        symgen.load(tmp_path / "absent")
    (tmp_path / "empty").mkdir()
    with pytest.raises(GeneratedFolderError, match=r"no <name>\.json; not a symgen output folder"):
        symgen.load(tmp_path / "empty")
    folder = copy_of("planar3", tmp_path)
    meta_path = folder / "planar3.json"
    meta = json.loads(meta_path.read_text())
    meta_path.write_text(json.dumps({k: v for k, v in meta.items() if k not in ("files", "state")}))
    with pytest.raises(GeneratedFolderError, match=r"no state, files \(.*older symgen"):
        symgen.load(folder)
    meta_path.write_text("{not json")
    with pytest.raises(GeneratedFolderError, match="not readable JSON"):
        symgen.load(folder)
    meta_path.write_text(json.dumps({**meta, "files": {"planar3.py": meta["files"]["planar3.py"]}}))
    with pytest.raises(GeneratedFolderError, match=r"lists no planar3\.c"):
        symgen.load(folder)


def test_no_compiler_is_a_clear_error(private_cache: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", "")
    with pytest.raises(CompilerNotFoundError, match="no C compiler found"):
        symgen.load(GENERATED / "planar3")


# -- the cache ------------------------------------------------------------------------------------
def entries(cache: Path) -> list[Path]:
    return sorted(p for p in cache.iterdir() if p.suffix == ".so")


def test_cache_is_reused_and_private(private_cache: Path):
    first = symgen.load(GENERATED / "planar3")
    assert first.compiled and oct(private_cache.stat().st_mode & 0o777) == "0o700"
    (entry,) = entries(private_cache)
    assert entry == first.library and entry.stat().st_mode & 0o077 == 0 and cache_folder() == private_cache
    built = entry.stat()
    second = symgen.load(GENERATED / "planar3")
    reused = entry.stat()  # the same file (a rebuild renames a new one into place), marked used (cache_prune.py)
    assert not second.compiled and reused.st_ino == built.st_ino and entries(private_cache) == [entry]
    assert reused.st_mtime_ns >= built.st_mtime_ns
    assert [p.name for p in private_cache.iterdir() if p.suffix == ".tmp"] == []
    q = np.linspace(-1, 1, 3)
    assert np.array_equal(second.jbar(q), first.jbar(q))


def test_unsafe_cache_is_refused(private_cache: Path, tmp_path: Path):
    symgen.load(GENERATED / "planar3")
    (entry,) = entries(private_cache)
    private_cache.chmod(0o777)
    with pytest.raises(CacheError, match=r"cache folder is writable by group or others \(mode 777\)"):
        symgen.load(GENERATED / "planar3")
    private_cache.chmod(0o700)
    entry.chmod(0o766)
    with pytest.raises(CacheError, match=r"cache entry is writable by group or others"):
        symgen.load(GENERATED / "planar3")
    planted = tmp_path / "planted.so"
    shutil.move(entry, planted)
    entry.symlink_to(planted)
    with pytest.raises(CacheError, match="cache entry is a symbolic link"):
        symgen.load(GENERATED / "planar3")
    entry.unlink()
    moved = tmp_path / "elsewhere"
    private_cache.rename(moved)
    private_cache.symlink_to(moved, target_is_directory=True)
    with pytest.raises(CacheError, match="cache folder is a symbolic link"):
        symgen.load(GENERATED / "planar3")


@pytest.mark.skipif(not hasattr(os, "getuid") or os.getuid() != 0, reason="changing a file's owner needs root")
def test_cache_entry_of_another_user_is_refused(private_cache: Path):
    symgen.load(GENERATED / "planar3")
    (entry,) = entries(private_cache)
    os.chown(entry, 65534, 65534)
    with pytest.raises(CacheError, match="cache entry is owned by uid 65534, not by you"):
        symgen.load(GENERATED / "planar3")
    os.chown(private_cache, 65534, 65534)
    with pytest.raises(CacheError, match="cache folder is owned by uid 65534"):
        symgen.load(GENERATED / "planar3")


def test_templates_are_package_data():
    """One lookup for the templates: the package data, in this (editable) install as in a wheel."""
    import importlib.resources

    root = importlib.resources.files("symgen.templates")
    assert {"c/header.h.jinja", "c/source.c.jinja", "python/module.py.jinja", "common/macros.jinja"} <= {
        f"{d.name}/{f.name}" for d in root.iterdir() if d.is_dir() for f in d.iterdir()}


def test_calls_from_several_threads_do_not_mix(loaded: dict, rng: np.random.Generator):
    """Each thread has its own argument buffers: concurrent calls return their own results."""
    from concurrent.futures import ThreadPoolExecutor

    c, py = loaded["panda"], python_module("panda")
    configurations = [rng.uniform(-2, 2, c.N) for _ in range(8)]
    expected = [py.kinematics(q, q) for q in configurations]

    def worker(k: int) -> bool:
        q = configurations[k]
        return all(all(np.allclose(a, b, rtol=1e-12, atol=0) for a, b in zip(c.kinematics(q, q), expected[k],
                                                                            strict=True)) for _ in range(300))

    with ThreadPoolExecutor(8) as pool:
        assert all(pool.map(worker, range(8)))


def test_float_output_loads_in_single_precision(tmp_path: Path, loaded: dict, rng: np.random.Generator):
    from symgen.codegen import GenerateOptions, generate, write_output

    robot = symgen.load_robot(GENERATED.parent / "robots" / "planar3.yaml")
    write_output(generate(robot, GenerateOptions(real="float", languages=("c",))), tmp_path / "planar3_float")
    single, double = symgen.load(tmp_path / "planar3_float"), loaded["planar3"]
    assert single.init().phi.dtype == np.float32
    for _ in range(20):
        for function, args in arguments(metadata("planar3"), rng).items():
            got, expected = getattr(single, function)(*args), getattr(double, function)(*args)
            for a, b in zip(*((got, expected) if isinstance(got, tuple) else ((got,), (expected,))), strict=True):
                assert a.dtype == np.float32 and a.shape == b.shape and relative(a, b) < 1e-4, function
