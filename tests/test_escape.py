"""Every user string that reaches a generated file is escaped: C and Python comments and strings,
file names that would run code, names that must still compile strictly (gcc, clang).

Oracles: the compiler itself and Python's own tokenizer (`ast`) for the escaped strings.
"""

from __future__ import annotations

import ast
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from ccode import PLANAR3, STRICT, compile_shared, have

PEP263 = re.compile(r"^[ \t\f]*#.*?coding[:=][ \t]*([-_.a-zA-Z0-9]+)")  # the tokenizer's, from PEP 263
MAX_SAMPLES = 100_000  # symgen.cli.check.MAX_SAMPLES, checked in test_check_samples_out_of_range
NASTY = ['x\nopen("PWNED","w")\n#', 'x coding=unicode_escape\nopen("PWNED","w")\n# coding: latin-1',
         "a*/b/*c", 'q"""r', "back\\slash\\", "tri??/graph", "tab\there\r",
         "\x1b[31mred", "line\u2028sep", "nul\x00byte", "ünïcødé φ", os.fsdecode(b"bytes\xff\xfe")]


# -- every string that reaches a generated file is escaped ---------------------------------
@pytest.mark.parametrize("text", NASTY)
def test_escaping_helpers_keep_text_inert(text: str, tmp_path: Path):
    """Class: text that ends a comment, opens a string or adds a line in generated code."""
    from symgen.codegen.backends.escape import c_comment, c_string, display_text, py_comment, py_string

    shown = display_text(text)
    assert shown.isprintable() and "\n" not in shown and "\r" not in shown
    shown.encode("utf-8")  # valid UTF-8: no lone surrogates left
    assert "*/" not in c_comment(text) and "/*" not in c_comment(text) and "??" not in c_comment(text)
    assert "\n" not in py_comment(text)
    assert not PEP263.match("# " + py_comment(text))  # never an encoding declaration
    assert ast.literal_eval(f'"{py_string(text)}"') == shown  # the string's value is the display text
    assert ast.literal_eval(f'"""{py_string(text)}"""') == shown
    if have("gcc"):
        source = tmp_path / "t.c"
        source.write_text(f'/* {c_comment(text)} */\nconst char *text = "{c_string(text)}";\n', encoding="utf-8")
        result = subprocess.run(["gcc", *STRICT, "-c", str(source), "-o", os.devnull], capture_output=True, text=True,
                                check=False)
        assert result.returncode == 0, result.stderr


@pytest.fixture(scope="module")
def nasty_output(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """planar3 generated from a file named x coding=unicode_escape⏎open("PWNED","w")⏎#.yaml (PEP 263:
    the escaped ⏎ is a line break to the unicode_escape codec) in a folder whose name holds
    `*/`, `/*`, `??`, three double quotes, a backslash and bytes that are not UTF-8."""
    root = tmp_path_factory.mktemp("nasty")
    folder = root / os.fsdecode(b'a??\xe9 """ \\') / "b*"
    folder.mkdir(parents=True)
    robot = folder / os.fsdecode(b'*x coding=unicode_escape\nopen("PWNED","w")\n#\xff.yaml')
    robot.write_bytes(PLANAR3.read_bytes())
    env = {**os.environ, "PYTHONIOENCODING": "utf-8:strict"}  # a UTF-8 terminal: printing must not crash
    result = subprocess.run([sys.executable, "-m", "symgen.cli", "generate", os.fsencode(robot), "-o", "out"],
                            cwd=root, capture_output=True, env=env, check=False, timeout=600)
    assert result.returncode == 0, result.stderr.decode(errors="replace")
    return root, root / "out"


def test_file_name_never_runs_code(nasty_output: tuple[Path, Path]):
    """Class: a file name executed as code at generate time and on every import."""
    root, out = nasty_output
    assert not (root / "PWNED").exists()
    subprocess.run([sys.executable, "-c", "import runpy; runpy.run_path('out/planar3.py')"], cwd=root, check=True)
    assert not (root / "PWNED").exists()
    text = (out / "planar3.py").read_text(encoding="utf-8")
    lines = text.splitlines()
    assert lines[0] == "# -*- coding: utf-8 -*-"  # issue 26, item 1: no user text on the lines PEP 263 reads
    assert 'coding\\=unicode_escape\\nopen("PWNED","w")\\n#' in lines[2]  # shown, escaped, on the comment line
    assert json.loads((out / "planar3.json").read_text(encoding="utf-8"))["source"].endswith("#\\xff.yaml")


def test_every_generated_python_file_declares_utf8():
    """Class (issue 26, item 1): user text on the two lines PEP 263 reads; every generated module
    opens with the explicit declaration, and no later comment line is one."""
    import tokenize

    files = sorted((Path(__file__).parent.parent / "generated").glob("*/*.py"))
    assert files
    for path in files:
        with path.open("rb") as stream:
            assert tokenize.detect_encoding(stream.readline)[0] == "utf-8", path
        lines = path.read_text(encoding="utf-8").splitlines()
        assert lines[0] == "# -*- coding: utf-8 -*-", path
        assert not any(PEP263.match(line) for line in lines[1:]), path


@pytest.mark.parametrize("compiler", ["gcc", pytest.param("clang", marks=pytest.mark.toolchain)])
def test_nasty_names_compile_strictly(nasty_output: tuple[Path, Path], compiler: str, tmp_path: Path):
    """Class: a folder name with `*/` (or `??/`) ends the C comment of the preamble."""
    if not have(compiler):
        pytest.skip(f"{compiler} is not installed")
    _, out = nasty_output
    assert " * Source: a?\\?" in (out / "planar3.h").read_text(encoding="utf-8")
    compile_shared(out / "planar3.c", tmp_path / "lib.so", compiler=compiler)
