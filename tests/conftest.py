"""Shared fixtures: the arms under test (shipped robot files and random arms), a fixed RNG.

Every test that takes the ``arm`` fixture runs once per arm: each ``robots/*.yaml`` with
a ``links`` section (whatever exists when the tests run) and random arms of both DH
conventions with n = 2..7.  An arm's derived model, compiled functions and Pinocchio
model are built once per session and shared by all tests.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import symengine as se
import yaml
from oracles import EE_NAMES, TaskOracle, pinocchio_model, random_arm

import symgen

REPO_ROOT = Path(__file__).resolve().parents[1]
ROBOTS_DIR = REPO_ROOT / "robots"
SEED = 20240611
RANDOM_SIZES = range(2, 8)
CONVENTIONS = ("standard", "modified")
ZERO_GRAVITY = {("modified", 4), ("standard", 5)}  # a few arms without gravity: G must vanish


def _has_links(path: Path) -> bool:
    """Robot files with inertial data; unreadable ones are kept so that their test fails loudly."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError):
        return True
    return not isinstance(data, dict) or "links" in data


def shipped_robot_paths() -> list[Path]:
    return [p for p in sorted(ROBOTS_DIR.glob("*.yaml")) if _has_links(p)]


ARM_IDS = [f"shipped-{p.stem}" for p in shipped_robot_paths()] + [
    f"random-{conv}-{n}" for conv in CONVENTIONS for n in RANDOM_SIZES
]


@dataclass
class Arm:
    """One robot under test with its symgen model and its oracles, built lazily."""

    name: str
    robot: symgen.Robot
    _model: symgen.Model | None = None
    _functions: dict = field(default_factory=dict)
    _pin: tuple | None = None
    _task: TaskOracle | None = None
    _point: dict = field(default_factory=dict)

    def __repr__(self) -> str:  # keep failure reports short (the symbolic model is huge)
        return f"Arm({self.name}, n={self.n}, {self.robot.convention})"

    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def model(self) -> symgen.Model:
        if self._model is None:
            self._model = symgen.derive(self.robot)
        return self._model

    def fn(self, quantity: str):  # noqa: ANN201 - numeric callable f(q, qd)
        if quantity not in self._functions:
            self._functions[quantity] = self.model.function(quantity)
        return self._functions[quantity]

    def point_fn(self, quantity: str):  # noqa: ANN201 - numeric callable f(q, qd)
        """``quantity`` of the same arm with the task replaced by the end-effector point (m = 3)."""
        if "model" not in self._point:
            point = tuple(se.Symbol(s) for s in EE_NAMES)
            robot = dataclasses.replace(self.robot, task=point, subtask_names=(), subtasks=(), angle_components=())
            self._point["model"] = symgen.derive(robot)
        if quantity not in self._point:
            self._point[quantity] = self._point["model"].function(quantity)
        return self._point[quantity]

    @property
    def pin(self) -> tuple:
        if self._pin is None:
            self._pin = pinocchio_model(self.robot)
        return self._pin

    @property
    def task(self) -> TaskOracle:
        if self._task is None:
            self._task = TaskOracle(self.robot)
        return self._task


@pytest.fixture(scope="session")
def _arm_cache(tmp_path_factory: pytest.TempPathFactory) -> dict:
    return {"dir": tmp_path_factory.mktemp("arms")}


@pytest.fixture(scope="session", params=ARM_IDS)
def arm(request: pytest.FixtureRequest, _arm_cache: dict) -> Arm:
    name = request.param
    if name not in _arm_cache:
        kind, rest = name.split("-", 1)
        if kind == "shipped":
            robot = symgen.load_robot(ROBOTS_DIR / f"{rest}.yaml")
        else:
            conv, n = rest.rsplit("-", 1)
            # one generator per arm: the arm does not depend on which tests run
            rng = np.random.default_rng([SEED, CONVENTIONS.index(conv), int(n)])
            robot = random_arm(rng, int(n), conv, _arm_cache["dir"], zero_gravity=(conv, int(n)) in ZERO_GRAVITY)
        _arm_cache[name] = Arm(name, robot)
    return _arm_cache[name]


@pytest.fixture
def rng() -> np.random.Generator:
    """A fresh generator with a fixed seed for every test."""
    return np.random.default_rng(SEED)


# -- error bookkeeping: `pytest -v` prints the worst error per arm and quantity -------------
# relative to the reference norm, or absolute where the reference is below atol (e.g. G = 0)
ERRORS: dict[tuple[str, str], float] = defaultdict(float)
KINEMATICS = ("or.frame", "or.ee", "R_i", "o_i", "ee", "xbar", "Jbar", "Jbardot", "J pin", "Jdqd pin")
DYNAMICS = ("or.mass", "or.com", "or.I", "or.pcom", "M", "Vm qd", "skew", "Mdot pin", "G", "F", "tau")


@pytest.fixture
def check(arm: Arm):  # noqa: ANN201 - returns the checker
    """check(quantity, actual, reference, rtol, atol): assert ‖a − r‖ ≤ rtol‖r‖ + atol, log the error."""

    def _check(quantity: str, actual: np.ndarray, reference: np.ndarray, rtol: float, atol: float,
               context: str = "") -> None:
        actual, reference = np.asarray(actual, dtype=float), np.asarray(reference, dtype=float)
        assert actual.shape == reference.shape, f"{quantity}: shape {actual.shape} != {reference.shape}"
        err = float(np.linalg.norm(actual - reference))
        ref = float(np.linalg.norm(reference))
        key = (arm.name, quantity)
        ERRORS[key] = max(ERRORS[key], err / ref if ref > atol else err)
        assert err <= rtol * ref + atol, (
            f"{arm.name}: {quantity} differs from the oracle by {err:.3e} (reference norm {ref:.3e}) {context}\n"
            f"actual:\n{actual}\nreference:\n{reference}"
        )

    return _check


def pytest_configure(config: pytest.Config) -> None:
    """One private per-user cache (``$XDG_CACHE_HOME/symgen``) for the whole run, its workers and the
    commands they start, removed at the end: what a test compiles or reuses never depends on this
    machine's ~/.cache/symgen (stale entries, its permissions), and a run leaves nothing there."""
    if hasattr(config, "workerinput"):  # a pytest-xdist worker: the controller set it before starting it
        return
    folder = tempfile.mkdtemp(prefix="symgen-tests-cache-")
    config.stash[_CACHE_KEY] = (folder, os.environ.get("XDG_CACHE_HOME"))
    os.environ["XDG_CACHE_HOME"] = folder


def pytest_unconfigure(config: pytest.Config) -> None:
    if _CACHE_KEY not in config.stash:
        return
    folder, before = config.stash[_CACHE_KEY]
    if before is None:
        os.environ.pop("XDG_CACHE_HOME", None)
    else:
        os.environ["XDG_CACHE_HOME"] = before
    shutil.rmtree(folder, ignore_errors=True)


_CACHE_KEY = pytest.StashKey[tuple]()


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:  # noqa: ANN001
    if config.getoption("verbose") <= 0 or not ERRORS:
        return
    arms = sorted({a for a, _ in ERRORS}, key=lambda a: (a.startswith("random"), a))
    others = tuple(sorted({q for _, q in ERRORS} - set(KINEMATICS) - set(DYNAMICS)))
    for title, quantities in (("kinematics", KINEMATICS), ("dynamics", DYNAMICS), ("other", others)):
        quantities = [q for q in quantities if any((a, q) in ERRORS for a in arms)]
        if not quantities:
            continue
        terminalreporter.section(f"max error per arm, {title} (relative; absolute where the reference is ~0)")
        terminalreporter.write_line(f"{'arm':22s}" + "".join(f"{q:>9s}" for q in quantities))
        for a in arms:
            cells = "".join(f"{ERRORS[(a, q)]:9.0e}" if (a, q) in ERRORS else f"{'-':>9s}" for q in quantities)
            terminalreporter.write_line(f"{a:22s}{cells}")


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--update", action="store_true",
                     help="test_golden.py: rewrite generated/ from robots/ instead of comparing")
