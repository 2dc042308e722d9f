"""Ctrl-C stops every command with one line and status 130, wherever it is.

The long phases are made deterministic instead of timed: a stage is patched to block in a
call that Python cannot interrupt from inside (a sleep in the worker thread, standing for a
long SymEngine call), or the compiler is a script that never returns (standing for gcc on a
large file).  SIGINT is sent once the progress line of that stage has appeared.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from ccode import REPO_ROOT

from symgen.cli import main

PLANAR3 = str(REPO_ROOT / "robots" / "planar3.yaml")
GRACE_SECONDS = 10.0  # generous: the point is "not after the blocking call returns" (60 s)

BLOCKING_STAGE = """
import sys, time
import symgen.derivation as d
def blocked(self):
    time.sleep(60)  # a call that holds its thread, as a long SymEngine call does
d.Derivation.{attribute} = property(blocked)
from symgen.cli import main
sys.exit(main(sys.argv[1:], exit_on_interrupt=True))
"""


def _start(script: str, args: list[str], env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", script, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, **(env or {})},
                            preexec_fn=_default_signals)


def _default_signals() -> None:
    """As in a terminal (a test runner may have started this one with SIGINT or SIGHUP ignored)."""
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


def _interrupt_when(process: subprocess.Popen, marker: str, signum: int = signal.SIGINT) -> tuple[int, str, float]:
    """Wait for ``marker`` on stderr, send ``signum``, return (status, whole stderr, seconds to stop)."""
    seen = ""
    deadline = time.monotonic() + 120
    while marker not in seen:
        char = process.stderr.read(1)
        assert char and time.monotonic() < deadline, f"never saw {marker!r}: {seen!r}"
        seen += char
    time.sleep(0.3)  # well inside the blocking call
    start = time.monotonic()
    process.send_signal(signum)
    process.wait(timeout=GRACE_SECONDS + 60)
    stopped = time.monotonic() - start
    # read the rest through the same text stream: communicate() reads the file descriptor and would drop
    # what read(1) has already buffered (the newline after the marker, say)
    rest = process.stderr.read()
    process.stdout.read()
    return process.returncode, seen + rest, stopped


@pytest.mark.parametrize(("command", "attribute", "marker"), [
    (["generate", PLANAR3, "--progress", "--lang", "python"], "parameterization", "parameterize ..."),
    (["check", PLANAR3], "model", ""),
])
def test_sigint_inside_a_blocking_stage(tmp_path: Path, command: list[str], attribute: str, marker: str):
    args = command + (["-o", str(tmp_path / "out")] if command[0] == "generate" else [])
    process = _start(BLOCKING_STAGE.format(attribute=attribute), args)
    if not marker:  # check prints its results at the end: interrupt once it runs
        time.sleep(3)
        process.send_signal(signal.SIGINT)
        start = time.monotonic()
        _, err = process.communicate(timeout=GRACE_SECONDS + 60)
        status, stopped = process.returncode, time.monotonic() - start
    else:
        status, err, stopped = _interrupt_when(process, marker)
    assert status == 130, err
    assert stopped < GRACE_SECONDS, f"took {stopped:.1f} s"
    assert err.strip().splitlines()[-1] == "error: interrupted", err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_sigint_while_the_compiler_runs_stops_it(tmp_path: Path):
    """A compiler that hangs (CC is a script that sleeps) is stopped with the command."""
    marker = tmp_path / "compiler-still-running"
    fake = tmp_path / "fake-cc"
    fake.write_text(textwrap.dedent(f"""\
        #!/bin/sh
        sleep 60
        touch {marker}
        """))
    fake.chmod(0o755)
    script = "import sys\nfrom symgen.cli import main\nsys.exit(main(sys.argv[1:], exit_on_interrupt=True))\n"
    process = _start(script, ["generate", PLANAR3, "--progress", "-o", str(tmp_path / "out")], {"CC": str(fake)})
    status, err, stopped = _interrupt_when(process, "compile ...")
    assert status == 130 and stopped < GRACE_SECONDS, err
    assert err.strip().splitlines()[-1] == "error: interrupted"
    assert "compile ... stopped" in err
    leftovers = subprocess.run(["pgrep", "-f", str(fake)], capture_output=True, text=True).stdout.split()
    assert not leftovers, f"the compiler was left running: {leftovers}"
    assert not (tmp_path / "out").exists()


def _hanging_compiler(tmp_path: Path) -> tuple[Path, Path]:
    marker = tmp_path / "compiler-still-running"
    fake = tmp_path / "fake-cc"
    fake.write_text(f"#!/bin/sh\nsleep 60\ntouch {marker}\n")
    fake.chmod(0o755)
    return fake, marker


@pytest.mark.parametrize("signum", [signal.SIGTERM, pytest.param(signal.SIGHUP, marks=pytest.mark.slow)],
                         ids=lambda s: signal.Signals(s).name)
def test_sigterm_and_sighup_clean_up_as_sigint_does(signum: int, tmp_path: Path):
    """Was: SIGTERM or SIGHUP during generate killed it at once, leaving its symgen-verify-* folder in
    TMPDIR (and the compiler running).  Now: the compiler stopped, the folder removed, one line, and
    status 128 + the signal's number."""
    fake, _ = _hanging_compiler(tmp_path)
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    script = "import sys\nfrom symgen.cli import main\nsys.exit(main(sys.argv[1:], exit_on_interrupt=True))\n"
    process = _start(script, ["generate", PLANAR3, "--progress", "-o", str(tmp_path / "out")],
                     {"CC": str(fake), "TMPDIR": str(scratch)})
    status, err, stopped = _interrupt_when(process, "compile ...", signum)
    assert status == 128 + signum and stopped < GRACE_SECONDS, err
    assert err.strip().splitlines()[-1] == f"error: interrupted by {signal.Signals(signum).name}", err
    assert "Traceback" not in err
    assert os.listdir(scratch) == [], "a temporary folder was left behind"
    leftovers = subprocess.run(["pgrep", "-f", str(fake)], capture_output=True, text=True).stdout.split()
    assert not leftovers, f"the compiler was left running: {leftovers}"


def test_sigterm_inside_a_blocking_stage_of_check():
    """Class: every command, not only generate (check blocked in a 60 s call)."""
    script = BLOCKING_STAGE.format(attribute="model").replace(
        "    time.sleep(60)", "    print('blocked', file=sys.stderr, flush=True)\n    time.sleep(60)")
    status, err, stopped = _interrupt_when(_start(script, ["check", PLANAR3]), "blocked", signal.SIGTERM)
    assert status == 143 and stopped < GRACE_SECONDS, err
    assert err.strip().splitlines()[-1] == "error: interrupted by SIGTERM" and "Traceback" not in err


def test_sigint_during_start_up_is_one_line(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch):
    """Ctrl-C while the heavy modules are imported (inside `main`): no traceback."""
    import symgen.cli

    def interrupted() -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(symgen.cli, "build_parser", interrupted)
    assert main(["check", PLANAR3]) == 130
    assert capsys.readouterr().err == "error: interrupted\n"


def test_importing_the_cli_is_light():
    """`import symgen.cli` (what the console script does before `main`) loads none of the heavy
    libraries, so that a Ctrl-C in the first second reaches `main`'s handler."""
    heavy = "('sympy', 'symengine', 'casadi', 'numpy')"
    code = f"import sys, symgen.cli; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.slow
def test_an_ignored_sighup_stays_ignored():
    """`nohup symgen …` (SIGHUP ignored) keeps running when the terminal closes."""
    def ignore_sighup() -> None:
        _default_signals()
        signal.signal(signal.SIGHUP, signal.SIG_IGN)

    process = subprocess.Popen([sys.executable, "-m", "symgen.cli", "check", PLANAR3], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, preexec_fn=ignore_sighup)
    time.sleep(1.0)
    process.send_signal(signal.SIGHUP)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 0 and err == "" and out.strip().endswith("all checks passed"), err
