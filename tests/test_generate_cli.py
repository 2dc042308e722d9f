"""`symgen generate` from the command line: exit codes, messages, and the atomic write."""

from __future__ import annotations

from pathlib import Path

import pytest
from ccode import REPO_ROOT

from symgen.cli import main
from symgen.codegen import verify

PLANAR3 = str(REPO_ROOT / "robots" / "planar3.yaml")


def snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_generate_writes_the_four_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    out = tmp_path / "out"
    assert main(["generate", PLANAR3, "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["planar3.c", "planar3.h", "planar3.json", "planar3.py"]
    text = capsys.readouterr().out
    assert "step_tau" in text and "wrote" in text
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "staging folders left behind"


def test_lang_selects_targets(tmp_path: Path):
    out = tmp_path / "c_only"
    assert main(["generate", PLANAR3, "-o", str(out), "--lang", "c"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["planar3.c", "planar3.h", "planar3.json"]


def test_bad_lang_is_a_usage_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    assert main(["generate", PLANAR3, "-o", str(tmp_path / "x"), "--lang", "c,rust"]) == 2
    assert "--lang" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_bad_robot_file_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    bad = tmp_path / "bad.yaml"
    bad.write_text(Path(PLANAR3).read_text().replace("mass: 1.0", "mass: -1.0"))
    assert main(["generate", str(bad), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bad.yaml" in err and "links[0].mass" in err
    assert not (tmp_path / "out").exists()


def test_verification_failure_keeps_previous_output(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]):
    """A forced verification failure (tolerance below any error) exits 1 and leaves DIR as it was."""
    out = tmp_path / "out"
    assert main(["generate", PLANAR3, "-o", str(out)]) == 0
    (out / "note.txt").write_text("the rig's last good build")
    before = snapshot(out)
    monkeypatch.setitem(verify.TOLERANCE, "double", -1.0)
    assert main(["generate", PLANAR3, "-o", str(out)]) == 1
    assert "differs from the symbolic model" in capsys.readouterr().err
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_kernel_that_prints_other_values_fails_verification(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                              capsys: pytest.CaptureFixture[str]):
    """The references are the symbolic expressions, not the CasADi graph the C is printed from: a graph
    of M off by one part in 10⁶ (the expressions left as they are) is caught, and nothing is written."""
    import casadi

    from symgen.codegen import collect

    built = collect.casadi_function

    def skewed(kernel):  # noqa: ANN001, ANN202 - a Kernel, its CasADi function
        function = built(kernel)
        if kernel.name != "M":
            return function
        q, phi = (casadi.SX.sym(a.name, a.size) for a in kernel.inputs)
        return casadi.Function("M", [q, phi], [function(q, phi) * (1 + 1e-6)], ["q", "phi"], ["out_M"])

    monkeypatch.setattr(collect, "casadi_function", skewed)
    assert main(["generate", PLANAR3, "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "differs from the symbolic model" in err and "'M'" in err
    assert not (tmp_path / "out").exists()


def test_graph_evaluator_against_symengine_evaluation():
    """`numeric.evaluate_many` (verification's reference, the parameterization's Ȳ_std) against SymEngine's
    own evaluation (`subs` then `evalf`) on every node type a robot file or a derivation makes."""
    import numpy as np
    import symengine as se

    from symgen.numeric import evaluate_many

    x, y, z = se.symbols("x y z")
    shared = se.sin(x) * se.cos(y) + z**2
    entries = [shared * shared, se.tan(x) + se.atan(y) + se.atan2(y, x) - se.pi, se.asin(x / 4) * se.acos(y / 4),
               se.exp(z) - se.log(1 + z**2) + se.sqrt(2 + x),
               se.Abs(y) * se.sign(x) + x**-3 + (2 + y) ** se.Rational(3, 2),
               (3 + z) ** x / 7 + se.E * shared + se.Rational(1, 3), se.Integer(5), y]
    matrix = se.DenseMatrix(2, 4, entries)
    evaluate = evaluate_many([x, y, z], [matrix])
    points = np.random.default_rng(1).uniform(-1.9, 1.9, (6, 3))
    y_at_zero = points.copy()
    y_at_zero[:, 1] = 0.0  # an argument exactly 0 in every state: the products it enters are skipped
    for stacked in (points, y_at_zero):
        batch = evaluate.batch(stacked)
        for point, row in zip(stacked, batch, strict=True):
            values = {x: point[0], y: point[1], z: point[2]}
            expected = np.array([float(e.subs(values).evalf()) for e in entries])
            assert np.allclose(row, expected, rtol=1e-13, atol=0)
            assert np.array_equal(evaluate(point[:1], point[1:])[0].ravel(), row)
    # broadcast arguments (x at 6 points, y at 3 values down a new axis, z = 0): the grid's entries
    grid = evaluate.broadcast([points[:, 0], points[:3, 1][:, None], 0.0])
    assert grid.shape == (3, 6, len(entries))
    for i, j in np.ndindex(3, 6):
        values = {x: points[j, 0], y: points[i, 1], z: 0.0}
        expected = np.array([float(e.subs(values).evalf()) for e in entries])
        assert np.allclose(grid[i, j], expected, rtol=1e-13, atol=0)
        assert np.array_equal(grid[i, j], evaluate.batch([[points[j, 0], points[i, 1], 0.0]])[0])


def test_missing_compiler_is_an_environment_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]):
    monkeypatch.setenv("PATH", str(tmp_path))  # no cc, gcc or clang here
    monkeypatch.delenv("CC", raising=False)
    assert main(["generate", PLANAR3, "-o", str(tmp_path / "out")]) == 3
    assert "no C compiler" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_unwritable_output_is_an_environment_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["generate", PLANAR3, "-o", str(blocker / "out")]) == 3
    err = capsys.readouterr().err
    assert "cannot write the output folder" in err and err.count("\n") == 1


def test_python_only_needs_no_compiler(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    assert main(["generate", PLANAR3, "-o", str(tmp_path / "py"), "--lang", "python"]) == 0


@pytest.mark.toolchain
def test_target_cortex_m4f_records_flags_and_footprint(tmp_path: Path):
    """--target cortex-m4f: float code, the target's flags and, with the cross toolchain, the
    footprint of the object (its undefined symbols are libm only, no memcpy/memset)."""
    import json
    import subprocess

    from ccode import LIBM, have

    out, report = tmp_path / "m4f", tmp_path / "m4f.report.json"
    assert main(["generate", PLANAR3, "-o", str(out), "--target", "cortex-m4f", "--lang", "c",
                 "--report", str(report)]) == 0
    meta = json.loads((out / "planar3.json").read_text())
    assert meta["options"]["real"] == "float" and "-mfpu=fpv4-sp-d16" in meta["target"]["compiler_flags"]
    assert "footprint" not in meta["target"]  # a measurement: in the report, not in the output folder
    assert "sinf(" in (out / "planar3.c").read_text()
    found = json.loads(report.read_text())["target_footprint"]
    if not have("arm-none-eabi-gcc"):
        assert not found["measured"] and "not installed" in found["reason"]
        pytest.skip("arm-none-eabi-gcc is not installed (.ci/run installs gcc-arm-none-eabi)")
    assert found["measured"] and found["bytes"][".text"] > 0 and found["bytes"][".data"] == 0
    assert found["bytes"][".bss"] == 0 and found["stack_step_worst_case"] > 0
    obj = tmp_path / "planar3.o"
    subprocess.run(["arm-none-eabi-gcc", *meta["target"]["compiler_flags"], "-c", str(out / "planar3.c"), "-o",
                    str(obj)], check=True)
    undefined = set(subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True,
                                   check=True).stdout.split()) - {"U"}
    assert undefined <= LIBM, undefined


@pytest.mark.toolchain
def test_target_cortex_m7_is_double_on_the_double_precision_fpu(tmp_path: Path):
    """--target cortex-m7: double code (the committed generated/ C but for the regenerate line), the
    FPv5-D16 flags, and an object whose double arithmetic is the FPU's (vmul.f64), not libgcc's."""
    import json
    import subprocess

    from ccode import LIBM, have
    from test_golden import version_mismatches

    out = tmp_path / "m7"
    assert main(["generate", PLANAR3, "-o", str(out), "--target", "cortex-m7", "--lang", "c"]) == 0
    meta = json.loads((out / "planar3.json").read_text())
    assert meta["options"]["real"] == "double" and "-mfpu=fpv5-d16" in meta["target"]["compiler_flags"]
    def code(path: Path) -> list[str]:  # the C without its "Regenerate with: symgen generate ..." line
        return [line for line in path.read_text().splitlines() if "Regenerate with:" not in line]

    assert any("Regenerate with:" in line and "--target cortex-m7" in line
               for line in (out / "planar3.c").read_text().splitlines())
    if not version_mismatches():  # the golden files' generator: the same code as the plain double build
        assert code(out / "planar3.c") == code(REPO_ROOT / "generated" / "planar3" / "planar3.c")
    if not have("arm-none-eabi-gcc"):
        pytest.skip("arm-none-eabi-gcc is not installed (.ci/run installs gcc-arm-none-eabi)")
    obj = tmp_path / "planar3.o"
    subprocess.run(["arm-none-eabi-gcc", *meta["target"]["compiler_flags"], "-c", str(out / "planar3.c"), "-o",
                    str(obj)], check=True)
    disassembly = subprocess.run(["arm-none-eabi-objdump", "-dr", str(obj)], capture_output=True, text=True,
                                 check=True).stdout
    assert "vmul.f64" in disassembly and "vdiv.f64" in disassembly and "__aeabi_d" not in disassembly
    undefined = set(subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True,
                                   check=True).stdout.split()) - {"U"}
    assert undefined <= LIBM, undefined


def test_cortex_m7_takes_float_when_asked():
    """The M7 computes both reals in hardware: --real float is accepted, named in the regenerate
    command and in the default folder; the M4F's single-precision FPU keeps float only."""
    from symgen.codegen.generate import GenerateOptions

    m7_float = GenerateOptions(real="float", target="cortex-m7")
    assert m7_float.real == "float" and m7_float.command_line() == " --target cortex-m7 --real float"
    assert GenerateOptions(real="double", target="cortex-m7").command_line() == " --target cortex-m7"
    assert GenerateOptions(real="double", target="cortex-m4f").real == "float"


def test_target_and_conflicting_real_is_a_usage_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    assert main(["generate", PLANAR3, "-o", str(tmp_path / "x"), "--target", "cortex-m4f", "--real", "double"]) == 2
    assert "uses float" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    assert main(["generate", PLANAR3, "-o", str(tmp_path / "y"), "--target", "cortex-m7", "--real", "float",
                 "--lang", "nothing"]) == 2  # --real float is accepted for the M7: the usage error is --lang's
    assert "--lang" in capsys.readouterr().err


def test_progress_names_every_stage_with_its_time(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """--progress: each stage on stderr as it starts, with its seconds when it ends; --quiet: nothing."""
    import re

    assert main(["generate", PLANAR3, "-o", str(tmp_path / "a"), "--lang", "python", "--progress"]) == 0
    err = capsys.readouterr().err
    for stage in ("derive", "parameterize", "collect", "render", "verify", "write"):
        assert re.search(rf"^  {stage} \.\.\. \d+\.\d\d s$", err, re.MULTILINE), (stage, err)
    assert main(["generate", PLANAR3, "-o", str(tmp_path / "b"), "--lang", "python", "--quiet"]) == 0
    err = capsys.readouterr().err  # no progress; a warning (unstable gains) is not progress and stays
    assert not any(line.startswith("  ") or " ... " in line for line in err.splitlines()), err


def test_report_holds_the_measurements_outside_the_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """--report: the measured errors, the compiler and the stack bytes go to FILE; the metadata in the
    output folder holds none of them (they differ between machines)."""
    import json

    out, report = tmp_path / "out", tmp_path / "planar3.report.json"
    assert main(["generate", PLANAR3, "-o", str(out), "--lang", "c", "--report", str(report)]) == 0
    measured = json.loads(report.read_text())
    meta = json.loads((out / "planar3.json").read_text())
    assert measured["files"] == meta["files"] and measured["source_sha256"] == meta["source_sha256"]
    assert 0 <= measured["verification"]["max_relative_error"]["step_tau"]["c"] <= meta["verification"]["tolerance"]
    assert measured["stack_bytes_gcc_O2"]["step_worst_case"] > 0 and "gcc" in measured["verification"]["compiler"]
    assert set(meta["verification"]) == {"samples_per_function", "tolerance"} and "stack_bytes_gcc_O2" not in meta
    assert main(["generate", PLANAR3, "-o", str(out), "--lang", "c", "--report", str(report)]) == 0  # its own: replaced


@pytest.mark.parametrize("case", ["inside", "user file"])
def test_report_refuses_the_output_folder_and_a_user_file(tmp_path: Path, case: str,
                                                          capsys: pytest.CaptureFixture[str]):
    out = tmp_path / "out"
    report = out / "planar3.report.json" if case == "inside" else tmp_path / "notes.json"
    if case == "user file":
        report.write_text('{"mine": 1}')
    assert main(["generate", PLANAR3, "-o", str(out), "--lang", "c", "--report", str(report)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--report" in err
    assert not out.exists()
    if case == "user file":
        assert report.read_text() == '{"mine": 1}'


def test_version(capsys: pytest.CaptureFixture[str]):
    import symgen

    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0 and capsys.readouterr().out.strip() == f"symgen {symgen.__version__}"
