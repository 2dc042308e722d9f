"""The controller digest (`controller_sha256` of <name>.json): what it ignores, what changes it, determinism.

It is computed from the parsed Robot without the `simulation:` section (symgen/codegen/digest.py):
comments, formatting and `simulation:` edits keep it, every controller-relevant edit changes it, and
it is the same in every process and under every hash seed.  `ARM` and the edit sets are shared with
tests/test_simulate_reuse.py, which checks the same two directions through real runs.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import symgen
from symgen.codegen.digest import controller_content, controller_sha256

REPO_ROOT = Path(__file__).resolve().parents[1]

# A small planar arm (planar3's geometry and masses, tuned gains), self-contained so that edits of
# the shipped files do not move these tests; a 1 mm step that converges within the 0.1 s run.
ARM = """\
# The reuse tests' arm: three links in a horizontal plane, task the tool point, one subtask.
name: reuse3
convention: standard
gravity: [0, 0, 0]
constants:
  l1: 0.127
  l2: 0.127
  l3: 0.127
joints:
  - {type: revolute, a: l1, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: l2, alpha: 0, d: 0, theta: 0}
  - {type: revolute, a: l3, alpha: 0, d: 0, theta: 0}
links:
  - mass: 1.0
    com: ["-l1/2", 0, 0]
    inertia: {xx: 0.0003368, yy: 0.003368, zz: 0.003368, xy: 0, xz: 0, yz: 0}
    viscous: 0.01
  - mass: 0.9424
    com: ["-l2/2", 0, 0]
    inertia: {xx: 0.00092, yy: 0.0092, zz: 0.0092, xy: 0, xz: 0, yz: 0}
    viscous: 0.01
  - mass: 0.186
    com: ["-l3/2", 0, 0]
    inertia: {xx: 0.000095, yy: 0.00095, zz: 0.00095, xy: 0, xz: 0, yz: 0}
    viscous: 0.01
task: [ee_x, ee_y]
subtasks:
  - name: tracer
    expr: "l1/2 + l2*cos(q2) + l3*cos(q2 + q3)"
controller:
  dt: 0.001
  alpha: [108, 99, 90]
  Kr: [1.08, 0.99, 0.9]
  Gamma: 1.0e-4
simulation:
  q0: [0, "pi/2", "pi/3"]
  task: [0.018, 0.19]
  subtasks: [-0.0465]
  duration: 0.1
"""

# Edits that keep the controller: only `simulation:` (task, duration, pass criteria, q0), comments,
# and a comment-free reformat (block lists, other spellings of the same numbers, key order of a
# dataclass-like mapping, spacing).
SIMULATION_ONLY = {
    "  task: [0.018, 0.19]\n": "  task: [\"0.018 + 0.001*sin(t)\", 0.19]\n",
    "  duration: 0.1\n": "  duration: 0.08\n  pass: {final_task_error: {position: 0.01, angle: 0.01}}\n",
    '  q0: [0, "pi/2", "pi/3"]\n': '  q0: [0, "pi/2", "pi/3 + 0.01"]\n',
}
COMMENTS = {"task: [ee_x, ee_y]\n": "# the tool point\ntask: [ee_x, ee_y]   # X, Y\n\n",
            "  Gamma: 1.0e-4\n": "  Gamma: 1.0e-4  # adaptation gain\n"}
REFORMAT = {
    "  alpha: [108, 99, 90]\n": "  alpha:\n    - 108.0\n    - 99\n    - 9.0e+1\n",
    "  Kr: [1.08, 0.99, 0.9]\n": "  Kr: [ 1.080 , 0.990, 0.90 ]\n",
    "    com: [\"-l1/2\", 0, 0]\n": "    com: [\"-l1 / 2\", 0.0, 0]\n",
    "  - mass: 0.186\n    com: [\"-l3/2\", 0, 0]\n": "  - com: [\"-l3/2\", 0, 0]\n    mass: 0.1860\n",
    "  l2: 0.127\n": "  l2: 127e-3\n",
}
# Controller-relevant edits: each must give another digest.
CONTROLLER_EDITS = {
    "gain Kr": {"  Kr: [1.08, 0.99, 0.9]\n": "  Kr: [1.08, 0.99, 0.91]\n"},
    "gain alpha": {"  alpha: [108, 99, 90]\n": "  alpha: [108, 99, 91]\n"},
    "Gamma": {"  Gamma: 1.0e-4\n": "  Gamma: 2.0e-4\n"},
    "dt": {"  dt: 0.001\n": "  dt: 0.002\n"},
    "link mass": {"  - mass: 0.9424\n": "  - mass: 0.9425\n"},
    "link inertia": {"xx: 0.00092,": "xx: 0.00093,"},
    "viscous friction": {"    viscous: 0.01\ntask": "    viscous: 0.02\ntask"},
    "DH row": {"  - {type: revolute, a: l3, alpha: 0, d: 0, theta: 0}\n":
               "  - {type: revolute, a: l3, alpha: 0, d: 0.01, theta: 0}\n"},
    "joint limits": {"  - {type: revolute, a: l1, alpha: 0, d: 0, theta: 0}\n":
                     "  - {type: revolute, a: l1, alpha: 0, d: 0, theta: 0, limits: [-3, 3]}\n"},
    "constant": {"  l1: 0.127\n": "  l1: 0.128\n"},
    "subtask": {'    expr: "l1/2 + l2*cos(q2) + l3*cos(q2 + q3)"\n': '    expr: "l2*cos(q2) + l3*cos(q2 + q3)"\n'},
    "subtask name": {"  - name: tracer\n": "  - name: tracer2\n"},
    "gravity": {"gravity: [0, 0, 0]\n": "gravity: [0, 0, -9.81]\n"},
    "torque limit": {"  Gamma: 1.0e-4\n": "  Gamma: 1.0e-4\n  torque_limit: [5, 5, 5]\n"},
    "robot name": {"name: reuse3\n": "name: reuse3b\n"},
}


def edited(**groups: dict[str, str]) -> str:
    text = ARM
    for group in groups.values():
        for old, new in group.items():
            assert old in text, old
            text = text.replace(old, new)
    return text


def write(folder: Path, text: str, name: str = "arm.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path


# -- the digest itself --------------------------------------------------------------------------
def test_digest_ignores_comments_formatting_and_the_simulation_section(tmp_path: Path):
    base = symgen.load_robot(write(tmp_path / "base", ARM))
    digest = controller_sha256(base)
    for label, text in {"simulation": edited(a=SIMULATION_ONLY), "comments": edited(a=COMMENTS),
                        "reformat": edited(a=REFORMAT), "all": edited(a=SIMULATION_ONLY, b=COMMENTS, c=REFORMAT)
                        }.items():
        other = symgen.load_robot(write(tmp_path / label, text))
        assert other.simulation != base.simulation or label in ("comments", "reformat")
        assert controller_sha256(other) == digest, label
    assert len(digest) == 64 and all(c in "0123456789abcdef" for c in digest)


def test_digest_changes_with_every_controller_relevant_edit(tmp_path: Path):
    digests = {"base": controller_sha256(symgen.load_robot(write(tmp_path / "base", ARM)))}
    for label, edit in CONTROLLER_EDITS.items():
        digests[label] = controller_sha256(symgen.load_robot(write(tmp_path / label.replace(" ", "_"),
                                                                   edited(a=edit))))
    assert len(set(digests.values())) == len(digests), digests


def test_digest_is_the_same_in_every_process_and_hash_seed(tmp_path: Path):
    path = write(tmp_path, ARM)
    here = controller_sha256(symgen.load_robot(path))
    script = "import sys, symgen; from symgen.codegen.digest import controller_sha256; " \
             "print(controller_sha256(symgen.load_robot(sys.argv[1])))"
    for seed in ("0", "1", "4242"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out = subprocess.run([sys.executable, "-c", script, str(path)], env=env, capture_output=True, text=True,
                             check=True, timeout=120)
        assert out.stdout.strip() == here, seed


def test_digest_content_is_exact_text_and_refuses_unknown_kinds(tmp_path: Path):
    robot = symgen.load_robot(write(tmp_path, ARM))
    content = json.loads(controller_content(robot))
    assert content["__class__"] == "Robot" and "simulation" not in content and "path" not in content
    assert content["controller"]["Kr"] == ["f:1.08", "f:0.99", "f:0.9"]  # floats as their exact repr
    assert [key for key, _ in content["constants"]] == ["s:l1", "s:l2", "s:l3"]  # the file's order
    with pytest.raises(TypeError, match="no canonical form for object"):
        controller_sha256(dataclasses.replace(robot, constants={"l1": object()}))


def test_shipped_metadata_records_the_digest_of_its_robot_file():
    """generated/<name>/<name>.json (golden files) carries controller_sha256 of the file it names."""
    checked = 0
    for meta_path in sorted(REPO_ROOT.glob("generated/*/*.json")):
        meta = json.loads(meta_path.read_text())
        source = REPO_ROOT / meta["source"]
        assert source.is_file(), meta_path
        assert meta["controller_sha256"] == controller_sha256(symgen.load_robot(source)), meta_path
        checked += 1
    assert checked >= 8
