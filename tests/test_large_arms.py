"""Large arms (issue 15): the split verification build and the sharing-preserving substitution.

The split build is checked against the one-unit build of the same committed C (the same text
compiled two ways must give the same numbers), and through `symgen generate` with the size
threshold lowered so that a small arm takes the large-arm path end to end.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import symengine as se
from ccode import GENERATED, REPO_ROOT, compile_shared, metadata

from symgen.cli import main
from symgen.codegen import verify
from symgen.codegen.casadi_graph import substitute, to_casadi
from symgen.codegen.cmodule import CModule
from symgen.codegen.compile import BuildError, compile_split, split_functions

PLANAR3 = REPO_ROOT / "robots" / "planar3.yaml"


def kernel_names(meta: dict) -> list[str]:
    return [f"{meta['robot']}_{name}" for name in meta["layout"]]


def test_split_functions_takes_each_definition_out_whole():
    text = (GENERATED / "planar3" / "planar3.c").read_text()
    names = kernel_names(metadata("planar3"))
    rest, units = split_functions(text, names)
    assert list(units) == names
    for name, unit in units.items():
        assert unit.startswith(f"void {name}(") and unit.endswith("\n}\n")
        assert f"void {name}(" not in rest
    assert len(rest) + sum(len(u) for u in units.values()) == len(text)
    assert "planar3_step(" in rest and "#error" in rest  # the hand-written part and the guards stay
    with pytest.raises(BuildError, match="no definition of planar3_nothing"):
        split_functions(text, ["planar3_nothing"])


def copy_planar3(folder: Path) -> Path:
    folder.mkdir()
    for suffix in (".c", ".h"):
        shutil.copy(GENERATED / "planar3" / f"planar3{suffix}", folder)
    return folder / "planar3.c"


def test_split_build_computes_what_the_one_unit_build_computes(tmp_path: Path):
    meta = metadata("planar3")
    whole = compile_shared(copy_planar3(tmp_path / "whole"), tmp_path / "whole" / "lib.so")
    levels = {name: "-O2" for name in kernel_names(meta)} | {"planar3_M": "-O0", "planar3_Vm": "-O0"}
    split = compile_split(copy_planar3(tmp_path / "split"), tmp_path / "split" / "lib.so", "double", levels,
                          stack_usage=True)
    assert split.reduced == {"planar3_M": "-O0", "planar3_Vm": "-O0"}
    assert "planar3_M" not in split.stack_bytes
    assert "planar3_G" in split.stack_bytes and "planar3_step" in split.stack_bytes
    a, b = CModule(whole, meta), CModule(split.library, meta)
    rng = np.random.default_rng(3)
    for name, spec in meta["layout"].items():
        arrays = [rng.uniform(-2, 2, int(np.prod(shape))) for shape in spec["inputs"].values()]
        for x, y in zip(a.call(name, *arrays), b.call(name, *arrays), strict=True):
            np.testing.assert_array_equal(x, y)  # same text, IEEE arithmetic, no contraction: same bits
    q, qd = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    sa, sb = a.init(), b.init()
    xd = a.xbar(q) + 0.01
    assert a.step(sa, q, qd, xd, qd, qd)[0] == b.step(sb, q, qd, xd, qd, qd)[0]
    np.testing.assert_array_equal(sa.phi, sb.phi)


def test_packed_units_give_the_stack_frames_of_one_unit_per_function(tmp_path: Path,
                                                                     monkeypatch: pytest.MonkeyPatch):
    """Small functions share translation units (fewer gcc processes): gcc's -fstack-usage frames are
    those of the build with every function in its own unit, and the -O levels are kept apart."""
    from symgen.codegen import compile as build

    units = build.pack_units({"a": 30_000, "b": 15_000, "c": 15_000, "d": 12_000, "e": 5},
                             {"a": "-O2", "b": "-O2", "c": "-O2", "d": "-O0", "e": "-O2"})
    assert units == [["a"], ["b", "c", "e"], ["d"]]
    levels = {name: "-O2" for name in kernel_names(metadata("planar3"))}
    packed = compile_split(copy_planar3(tmp_path / "packed"), tmp_path / "packed" / "lib.so", "double", levels,
                           stack_usage=True)
    assert len(list((tmp_path / "packed").glob("*.o"))) < len(levels)  # planar3's kernels are all small
    monkeypatch.setattr(build, "SMALL_UNIT_BYTES", 0)
    alone = compile_split(copy_planar3(tmp_path / "alone"), tmp_path / "alone" / "lib.so", "double", levels,
                          stack_usage=True)
    assert len(list((tmp_path / "alone").glob("*.o"))) == len(levels) + 1
    assert packed.stack_bytes == alone.stack_bytes and "planar3_Ybar" in packed.stack_bytes


def test_a_warning_in_a_split_unit_fails_the_build(tmp_path: Path):
    source = copy_planar3(tmp_path / "bad")
    text = source.read_text()
    start = text.index("void planar3_Vm(")
    brace = text.index("{\n", start) + 2
    source.write_text(text[:brace] + "    int unused_here;\n" + text[brace:])
    levels = {name: "-O0" for name in kernel_names(metadata("planar3"))}
    with pytest.raises(BuildError, match="unused_here"):
        compile_split(source, tmp_path / "bad" / "lib.so", "double", levels)


def test_generate_above_the_size_threshold_verifies_and_records_it(tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch):
    """Every function above the (lowered) threshold: verified at -O0, the metadata says so, and the
    written C is the C of the normal path (the verification's build does not change the output)."""
    normal = tmp_path / "normal"
    assert main(["generate", str(PLANAR3), "-o", str(normal), "--lang", "c", "-q",
                 "--report", str(tmp_path / "normal.json")]) == 0
    monkeypatch.setattr(verify, "LARGE_FUNCTION_COST", 0)
    large = tmp_path / "large"
    assert main(["generate", str(PLANAR3), "-o", str(large), "--lang", "c", "-q",
                 "--report", str(tmp_path / "large.json")]) == 0
    assert (large / "planar3.c").read_bytes() == (normal / "planar3.c").read_bytes()
    assert (large / "planar3.json").read_bytes() == (normal / "planar3.json").read_bytes()
    report = json.loads((tmp_path / "large.json").read_text())
    layout = json.loads((large / "planar3.json").read_text())["layout"]
    assert report["verification"]["reduced_optimisation"] == {name: "-O0" for name in sorted(layout)}
    assert "step_worst_case" not in report["stack_bytes_gcc_O2"] and "M" not in report["stack_bytes_gcc_O2"]
    assert "step" in report["stack_bytes_gcc_O2"]
    assert max(max(row.values()) for row in report["verification"]["max_relative_error"].values()) <= 1e-10
    assert "reduced_optimisation" not in json.loads((tmp_path / "normal.json").read_text())["verification"]


def test_substitute_equals_subs_and_keeps_untouched_nodes():
    q1, q2, s1, c1 = se.symbols("q1 q2 s1 c1")
    shared = se.sin(q1) * se.cos(q2) + se.cos(q1) ** 2
    expressions = [shared * q2 + se.sin(q1), se.sqrt(shared) - 3 * se.cos(q1), se.cos(q2) * q2]
    mapping = {se.sin(q1): s1, se.cos(q1): c1}
    result = substitute(expressions, mapping)
    assert result == [e.subs(mapping) for e in expressions]
    assert result[2] is expressions[2]  # no replaced descendant: the node itself, not a copy
    assert substitute([se.sin(q1)], mapping) == [s1]


def test_to_casadi_equals_symengine_and_shares_each_node():
    """The level-by-level conversion (`casadi_graph._Graph`: each level's sums and products in one vector
    call) against SymEngine's own evaluation, on sums and products of many terms, every power form,
    negation and the functions, with subexpressions shared between entries and across levels; a shared
    subexpression is one SX node (CasADi's instruction count with its own CSE off)."""
    import casadi as ca

    x, y, z = se.symbols("x y z")
    shared = se.sin(x) * se.cos(y) + z**2
    entries = [shared * shared + x * y * z * shared, -shared + se.sqrt(2 + x**2) + 1 / (1 + y**2),
               sum((k + 1) * x**k for k in range(7)) + (3 + z) ** x + se.exp(y) / (2 + z) ** 2,
               se.atan2(y, 1 + x**2) * se.Abs(z) + se.sign(x) * shared ** 3, se.Integer(5), y]
    symbols = ca.SX.sym("v", 3)
    values = to_casadi(entries, {x: symbols[0], y: symbols[1], z: symbols[2]}, symengine_cse=False)
    function = ca.Function("f", [symbols], [ca.vertcat(*values)], {"cse": False})
    for point in np.random.default_rng(3).uniform(-1.5, 1.5, (5, 3)):
        got = np.array(function(point)).ravel()
        expected = [float(e.subs({x: point[0], y: point[1], z: point[2]}).evalf()) for e in entries]
        assert np.allclose(got, expected, rtol=1e-13, atol=0)
    once = ca.Function("g", [symbols], [to_casadi([shared], {x: symbols[0], y: symbols[1], z: symbols[2]},
                                                  symengine_cse=False)[0]], {"cse": False})
    twice = ca.Function("h", [symbols], [ca.vertcat(*to_casadi([shared, 2 * shared], {
        x: symbols[0], y: symbols[1], z: symbols[2]}, symengine_cse=False))], {"cse": False})
    # the second entry adds one product (and its constant), not a copy of shared's operations
    assert twice.n_instructions() - once.n_instructions() <= 4
