"""The MJCF arms of tests/test_mjcf.py end to end: import, check, generate, then a step in both plants.

Run by hand (minutes; never timed in tests): ``python benchmarks/mjcf_arms.py [WORKDIR]``.  For each arm
it runs ``symgen import`` / ``check`` / ``generate`` under ``/usr/bin/time -v`` (wall time, peak
memory), then gives the imported file's ``simulation:`` a step (the tool point 2 cm away from x̄(q0),
the held joints 0.1 rad; 5 s, settled after 3 s) and runs ``symgen simulate`` with ``--plant pinocchio``
and ``--plant mujoco`` (and, for the Jaco, the same arm without its frictionloss), from the ``q0`` the
import wrote (no hand edit: the start is scored by J̄'s equilibrated condition).  Prints a
Markdown table (docs/robot-file.md "From MJCF", docs/simulation.md "The MuJoCo plant").

May import: symgen's public API and the test suite's arm list (tests/test_mjcf.py's files).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
SYMGEN = [sys.executable, "-m", "symgen.cli"]
STEP = {"ee_x": 0.02, "ee_y": -0.02, "ee_z": 0.02}


class _Factory:
    def __init__(self, folder: Path) -> None:
        self.folder = folder

    def mktemp(self, name: str) -> Path:
        return Path(tempfile.mkdtemp(prefix=name, dir=self.folder))


def timed(command: list[str], log: Path) -> tuple[int, float, int]:
    """(exit status, wall seconds, peak kB) of ``command`` under /usr/bin/time -v."""
    done = subprocess.run(["/usr/bin/time", "-v", *command], capture_output=True, text=True, cwd=log.parent)
    log.write_text(done.stdout + done.stderr)
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", done.stderr).group(1).split(":")
    seconds = sum(float(part) * 60 ** k for k, part in enumerate(reversed(wall)))
    peak = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", done.stderr).group(1))
    return done.returncode, seconds, peak


def with_step(path: Path, q0: str | None = None) -> None:
    """The imported file with a step as its simulation: section (module docstring)."""
    from symgen.description import load_robot
    from symgen.plant import Plant

    text = path.read_text()
    if q0 is not None:
        text = re.sub(r"^  q0: .*$", f"  q0: {q0}", text, flags=re.M)
    path.write_text(text)
    robot = load_robot(path)
    start = np.array([float(v) for v in robot.simulation.q0])
    point, _ = Plant(robot).tool_frame(start)
    rows = [repr(float(point["xyz".index(str(t)[-1])] + STEP[str(t)])) for t in robot.task]
    held = [repr(float(start[int(str(s)[1:]) - 1] + 0.1)) for s in robot.subtasks]
    text += f"  duration: 5\n  settle_time: 3\n  task: [{', '.join(rows)}]\n"
    path.write_text(text + (f"  subtasks: [{', '.join(held)}]\n" if held else ""))


def stages(name: str, robot: Path, work: Path) -> list[str]:
    """check, generate, and the step in both plants: the table's cells."""
    cells = []
    for verb, extra in (("check", []), ("generate", ["-o", str(work / f"gen_{name}")])):
        if verb == "generate":
            shutil.rmtree(work / f"gen_{name}", ignore_errors=True)
        status, seconds, peak = timed([*SYMGEN, verb, str(robot), *extra], work / f"{name}.{verb}.log")
        cells.append(f"{seconds:.0f}, {peak / 1024:.0f}" + ("" if status == 0 else f" (exit {status})"))
    for plant in ("pinocchio", "mujoco"):
        status, seconds, _ = timed([*SYMGEN, "simulate", str(robot), "--plant", plant, "--generated",
                                    str(work / f"gen_{name}"), "--out", str(work / f"sim_{name}_{plant}"),
                                    "--no-plots"], work / f"{name}.{plant}.log")
        cells.append(f"exit {status} ({seconds:.0f} s)")
    return cells


def main() -> None:
    from test_mjcf import ARMS, arm_file

    from symgen.description import load_robot

    work = Path(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="mjcf_arms"))
    work.mkdir(parents=True, exist_ok=True)
    print("| arm | n | import (s, MB) | check (s, MB) | generate (s, MB) | pinocchio plant | mujoco plant |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name, (base, tip) in ARMS.items():
        robot = work / f"{name}.yaml"
        source = arm_file(name, _Factory(work))
        status, seconds, peak = timed([*SYMGEN, "import", str(source), "--base", base, "--tip", tip, "-o",
                                       str(robot), "--force"], work / f"{name}.import.log")
        if status != 0:
            print(f"| {name} | | import exit {status} | | | | |", flush=True)
            continue
        with_step(robot)
        cells = [name, str(load_robot(robot).n), f"{seconds:.0f}, {peak / 1024:.0f}", *stages(name, robot, work)]
        print("| " + " | ".join(cells) + " |", flush=True)
        if name == "jaco":  # the same arm without its frictionloss (controller and plants)
            dry = work / "jaco_nofriction.yaml"
            text = re.sub(r", coulomb: [0-9.e+-]+", "", robot.read_text())
            dry.write_text(text.replace("name: jaco_arm", "name: jaco_arm_nofriction", 1))
            cells = ["jaco, no frictionloss", cells[1], "", *stages("jaco_nofriction", dry, work)]
            print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
