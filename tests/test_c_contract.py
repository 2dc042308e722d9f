"""The generated C's calling contract, issue 26 (third review), items 9, 28 and 29.

* 9: `<name>_step` with tau aliasing an input gives the τ and φ̂ of separate arrays (it computes
  into a local; the header and docs/c-api.md say so), called on the real compiled C;
* 28: a robot name whose C symbols can be another name's (arm_step: arm_step_kinematics) is
  refused, one line, exit 2, naming `name`; the set of refused endings is derived again here
  from the generated files;
* 29: bit i of `saturated` only for i < 32 in every shift of the generated C and Python (1UL << 33
  is undefined where unsigned long has 32 bits); simulate's closing line is one line.
"""

from __future__ import annotations

import ctypes
import re
from pathlib import Path

import numpy as np
import pytest
from ccode import GENERATED, PLANAR3, one_line, robot_variant

import symgen
from symgen.cli import main
from symgen.codegen.backends.c.config import symbol_clash

STEP_INPUTS = ("q", "qd", "xbar_d", "xbar_d_dot", "xbar_d_ddot")


@pytest.fixture(scope="module")
def loaded(tmp_path_factory: pytest.TempPathFactory) -> dict:
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg")))
        yield {name: symgen.load(GENERATED / name) for name in ("planar3", "panda")}


def raw_step(module, state, arrays: list[np.ndarray], tau: np.ndarray) -> int:
    pointers = [ctypes.c_void_p(a.ctypes.data) for a in (*arrays, tau)]
    return module._step(state, *pointers)


@pytest.mark.parametrize("arm", ["planar3", "panda"])
@pytest.mark.parametrize("alias", range(5), ids=lambda k: STEP_INPUTS[k])
def test_step_with_tau_aliasing_an_input(arm: str, alias: int, loaded: dict):
    """Class: a C output written before an input it aliases is read (tau = q gave another tau)."""
    module = loaded[arm]
    rng = np.random.default_rng(alias)
    n = module.N
    for _ in range(20):
        arrays = [rng.uniform(-1, 1, n) for _ in STEP_INPUTS]
        separate_state, aliased_state = module.init(), module.init()
        tau = np.zeros(n)
        status = raw_step(module, separate_state, arrays, tau)
        aliased = [a.copy() for a in arrays]
        aliased_status = raw_step(module, aliased_state, aliased, aliased[alias])  # tau is that input
        assert aliased_status == status
        assert np.array_equal(aliased[alias], tau)
        assert np.array_equal(aliased_state.phi, separate_state.phi)


def test_the_contract_is_documented():
    header = (GENERATED / "planar3" / "planar3.h").read_text()
    assert "tau may be the same array as any input" in header
    assert "an output array must not overlap an input array" in header
    docs = (Path(__file__).parent.parent / "docs" / "c-api.md").read_text()
    assert "may be the same array as any of its inputs" in docs and "must not overlap an input array" in docs


# -- item 28 --------------------------------------------------------------------------------------
def test_refused_endings_cover_every_symbol_of_the_generated_files():
    """Class: a symbol <name>_<a>_<b> of one robot that a robot named <name>_<a> also defines
    (its <name>_<a>_<b>, when <b> is a suffix too; macros are upper case, so case is ignored)."""
    for folder in sorted(p for p in GENERATED.iterdir() if (p / f"{p.name}.h").is_file()):
        name = folder.name
        text = (folder / f"{name}.h").read_text() + (folder / f"{name}.c").read_text()
        rests = {m.group(1).lower() for m in re.finditer(rf"\b(?:{name}|{name.upper()})_(\w+)", text)}
        clashes = {rest[: -len(other) - 1] for rest in rests for other in rests if rest.endswith("_" + other)}
        assert clashes and all(symbol_clash(f"arm_{start}") for start in clashes), (name, clashes)


@pytest.mark.parametrize("name", ["arm_step", "arm_joint", "planar_task", "arm_phi", "x_init", "arm_jbar"])
def test_clashing_names_are_refused(name: str, tmp_path: Path, capsys: pytest.CaptureFixture):
    path = robot_variant(tmp_path, f"{name}.yaml", {"name: planar3": f"name: {name}"})
    assert main(["generate", str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert one_line(err) and ": name: " in err and f"ends in _{name.rsplit('_', 1)[1]}" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["arm", "arm2", "stepper", "arm_steps", "planar3", "my_arm"])
def test_other_names_are_accepted(name: str):
    assert symbol_clash(name) is None


# -- item 29 --------------------------------------------------------------------------------------
def test_every_shift_of_the_saturation_mask_is_guarded():
    """Class: a shift by a joint index (undefined from 32 on where unsigned long has 32 bits)."""
    for path in sorted(GENERATED.glob("*/*.[ch]")) + sorted(GENERATED.glob("*/*.py")):
        for line in path.read_text().splitlines():
            if "<<" in line:
                assert "i < 32 ?" in line or "if i < 32 else" in line, (path, line)


def test_saturation_bits_still_set(loaded: dict):
    module = loaded["planar3"]
    s = module.init()
    s.limit_torque, s.tau_max = 1, [1e-6] * 3
    status, tau = module.step(s, [0.1, 0.2, 0.3], [0] * 3, [1.0, 0.5, 0.2], [0] * 3, [0] * 3)
    assert status == module.OK and s.saturated == 0b111 and np.abs(tau).max() <= 1e-6


def test_simulate_closing_line_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture):
    out = tmp_path / "run\nINJECTED"
    code = main(["simulate", str(PLANAR3), "--duration", "0.05", "--controller", "python", "--no-plots",
                 "--out", str(out)])
    assert code in (0, 1)
    lines = capsys.readouterr().out.splitlines()
    assert not any(line.startswith("INJECTED") for line in lines)
    assert any(line.startswith("  wrote ") and "run\\nINJECTED/" in line for line in lines)
