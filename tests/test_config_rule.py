"""The controller configuration is validated identically by the generated C, the generated NumPy
module and `controller.configuration_problem`, on a corpus of random configurations; verification
compares statuses first; the NumPy module validates its inputs at its boundary.
"""

from __future__ import annotations

import ctypes
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from ccode import GENERATED, PAPER, GeneratedLibrary, compile_shared, metadata, robot_variant

import symgen

MAX_SAMPLES = 100_000  # symgen.cli.check.MAX_SAMPLES, checked in test_check_samples_out_of_range
BAD_CONFIG, NONFINITE_INPUT = 4, 2


# -- the configuration is validated identically in C, NumPy and the reference ------------
@pytest.fixture(scope="module")
def planar3_c(tmp_path_factory: pytest.TempPathFactory) -> GeneratedLibrary:
    folder = tmp_path_factory.mktemp("cfg")
    return GeneratedLibrary(compile_shared(GENERATED / "planar3" / "planar3.c", folder / "lib.so"),
                            metadata("planar3"))


@pytest.fixture(scope="module")
def planar3_py():
    """The committed generated NumPy module, imported from its file."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("_hardening2_planar3", GENERATED / "planar3" / "planar3.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


FIELDS = ("dt", "alpha", "Kr", "Gamma", "tau_max", "phi_min", "phi_max", "pivot_tolerance", "limit_torque",
          "project_parameters", "adapt")


def random_configuration(rng: np.random.Generator, n: int, p: int) -> dict:
    """A valid configuration with, most of the time, one or two fields set wrongly."""
    special = [np.nan, np.inf, -np.inf, -1.0, 0.0, -0.0, 1e-300, 1e300, -5e-324, -1e-300, 1.7976931348623157e308]
    cfg = {"dt": 1e-3, "alpha": rng.uniform(0, 10, n), "Kr": rng.uniform(0, 10, n), "Gamma": rng.uniform(0, 1, p),
           "tau_max": rng.uniform(0, 5, n), "phi_min": -rng.uniform(0, 5, p), "phi_max": rng.uniform(0, 5, p),
           "pivot_tolerance": 1e-10, "limit_torque": int(rng.integers(2)), "project_parameters": int(rng.integers(2)),
           "adapt": int(rng.integers(2))}
    for _ in range(int(rng.integers(0, 3))):
        name = FIELDS[int(rng.integers(len(FIELDS)))]
        if name in ("limit_torque", "project_parameters", "adapt"):
            cfg[name] = int(rng.choice([0, 1, 2, -1]))
        elif name in ("dt", "pivot_tolerance"):
            cfg[name] = float(rng.choice([*special, 0.5, 1.0, 2.0]))
        else:
            values = np.array(cfg[name], dtype=float)
            values[int(rng.integers(values.size))] = rng.choice(special)
            cfg[name] = values
    return cfg


def test_configuration_rule_identical_in_c_python_and_reference(planar3_c, planar3_py, rng: np.random.Generator):
    """Class: C, the NumPy module and the reference disagreeing on a state (a negative
    τ_max flipped τ in C and was clamped to −|τ_max| in Python)."""
    from symgen.controller import configuration_problem

    n, p = planar3_c.n, planar3_c.p
    q = np.array([0.3, 0.9, 0.7])
    xbar = planar3_py.xbar(q)
    seen = {True: 0, False: 0}
    for _ in range(3000):
        cfg = random_configuration(rng, n, p)
        bad = configuration_problem(**cfg) is not None
        seen[bad] += 1
        c_state, py_state = planar3_c.init(), planar3_py.init()
        for name, value in cfg.items():
            if np.ndim(value):
                getattr(c_state, name)[:] = list(value)
            else:
                setattr(c_state, name, value)
            setattr(py_state, name, value)
        c_check = planar3_c.lib.planar3_check(ctypes.byref(c_state))
        assert c_check == planar3_py.check(py_state) == (BAD_CONFIG if bad else 0), cfg
        status_c, tau_c = planar3_c.step(c_state, q, np.zeros(n), xbar + 0.01, np.zeros(n), np.zeros(n))
        status_py, tau_py = planar3_py.step(py_state, q, np.zeros(n), xbar + 0.01, np.zeros(n), np.zeros(n))
        assert status_c == status_py and (status_c == 4) == bad, cfg
        if bad:
            assert not tau_c.any() and not tau_py.any()
        else:
            assert np.allclose(tau_c, tau_py, rtol=1e-9, atol=1e-12)
    assert seen[True] > 500 and seen[False] > 500


def test_negative_tau_max_and_uninitialised_state_are_bad_config(planar3_c, planar3_py):
    """Class: a wrong setup accepted with status 0 (positive feedback, a state never
    passed through init)."""
    from symgen.controller import INIT_MARKER

    q, zeros = np.array([0.3, 0.9, 0.7]), np.zeros(3)
    xbar = planar3_py.xbar(q)
    for lib in (planar3_c, planar3_py):
        state = lib.init()
        state.limit_torque = 1
        if lib is planar3_c:
            state.tau_max[:] = [-1.0] * 3
        else:
            state.tau_max = [-1.0] * 3
        status, tau = lib.step(state, q, zeros, xbar + 0.1, zeros, zeros)
        assert status == 4 and not tau.any()
    blank = planar3_c.State()  # zeroed by ctypes, as `static` or `= {0}` in C
    phi = list(blank.phi)
    status, tau = planar3_c.step(blank, q, zeros, xbar, zeros, zeros)
    assert status == 4 and not tau.any() and list(blank.phi) == phi
    assert planar3_c.init().init_marker == INIT_MARKER == planar3_py.init().init_marker


# -- verification compares statuses first -------------------------------------------------
def test_overflowing_gains_verify(tmp_path: Path):
    """Class: verification failing ("differs … inf", NumPy warnings) where both the code
    and the reference correctly report NONFINITE_RESULT."""
    from symgen.codegen import GenerateOptions, generate

    robot = symgen.load_robot(robot_variant(tmp_path, "planar3.yaml", {"alpha: [108, 99, 90]": "alpha: 1e300"}, PAPER))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = generate(robot, GenerateOptions())
    assert code.verification.errors["step_tau"] == {"c": 0.0, "python": 0.0}


# -- the NumPy module validates at its boundary -------------------------------------------
def test_python_module_state_fields(planar3_py):
    """Class: lists and scalars in state fields crash; too-long arrays are truncated."""
    py = planar3_py
    q, zeros = np.array([0.3, 0.9, 0.7]), np.zeros(3)
    xbar = py.xbar(q)
    state = py.init()
    state.Kr = np.full(3, 2.0)
    reference = py.step(state, q, zeros, xbar + 0.01, zeros, zeros)
    state = py.init()
    state.phi, state.Kr, state.alpha = list(state.phi), 2.0, tuple(state.alpha)
    status, tau = py.step(state, q, zeros, xbar + 0.01, zeros, zeros)
    assert status == reference[0] == 0 and np.array_equal(tau, reference[1])
    state = py.init()
    state.tau_max, state.limit_torque = 0.5, True
    status, tau = py.step(state, q, zeros, xbar + 0.01, zeros, zeros)
    assert status == 0 and np.abs(tau).max() <= 0.5
    for name, value in (("Kr", np.ones(4)), ("Gamma", np.ones(8)), ("phi", np.ones(8)), ("phi", 1.0)):
        state = py.init()
        setattr(state, name, value)
        with pytest.raises(ValueError, match=f"state.{name}: expected"):
            py.step(state, q, zeros, xbar, zeros, zeros)
    state = py.init()
    state.Kr = [1j, 1, 1]
    with pytest.raises(TypeError, match="state.Kr: expected real numbers"):
        py.check(state)


@pytest.mark.parametrize("bad, error", [(math.inf, ValueError), (math.nan, ValueError), (None, TypeError),
                                        (1 + 2j, TypeError), ("1", TypeError)])
def test_python_model_functions_refuse_non_real_input(planar3_py, bad, error):
    """Class: Inf → "math domain error", NaN/None → silent NaN, complex → silently real."""
    with pytest.raises(error, match="q: expected"):
        planar3_py.m([0.1, bad, 0.2], planar3_py.init().phi)
    with pytest.raises(ValueError, match="q: expected 3 entries, got 4"):
        planar3_py.g([0.1, 0.2, 0.3, 0.4], planar3_py.init().phi)


def test_python_step_nan_is_nonfinite_input(planar3_py):
    zeros = np.zeros(3)
    status, tau = planar3_py.step(planar3_py.init(), [0.1, math.nan, 0.2], zeros, zeros, zeros, zeros)
    assert status == NONFINITE_INPUT and not tau.any()
