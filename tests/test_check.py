"""`symgen check` on hand-written models: a Christoffel Vm passes, a non-skew one is flagged."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from symgen import load_robot
from symgen.checks import check_robot
from symgen.cli import main

# Two-link planar arm, textbook form (Spong, Hutchinson, Vidyasagar, Robot Modeling and
# Control, Sec. 7.4): M = [[a + 2b c2, d + b c2], [d + b c2, d]]; its Christoffel Vm is
# [[-b s2 qd2, -b s2 (qd1 + qd2)], [b s2 qd1, 0]].  The "wrong" Vm gives the same
# Coriolis vector Vm q̇ but Ṁ − 2Vm is not skew-symmetric.
TEMPLATE = """
name: two_link
convention: standard
constants: {{l1: 0.5, l2: 0.4}}
joints:
  - {{type: revolute, a: l1}}
  - {{type: revolute, a: l2}}
task: [ee_x]
subtasks:
  - {{name: elbow, expr: q2}}
model:
  parameters: {{a: 0.8, b: 0.12, d: 0.2}}
  M: [["a + 2*b*cos(q2)", "d + b*cos(q2)"], ["d + b*cos(q2)", "d"]]
  Vm: {vm}
  G: [0, 0]
"""
CHRISTOFFEL = '[["-b*sin(q2)*qd2", "-b*sin(q2)*(qd1 + qd2)"], ["b*sin(q2)*qd1", 0]]'
NOT_SKEW = '[["-2*b*sin(q2)*qd2", "-b*sin(q2)*qd2"], ["b*sin(q2)*qd1", 0]]'


def write(tmp_path: Path, vm: str) -> Path:
    path = tmp_path / "two_link.yaml"
    path.write_text(TEMPLATE.format(vm=vm))
    return path


def by_name(findings):
    return {f.check: f for f in findings}


def test_christoffel_hand_model_passes(tmp_path: Path):
    findings = by_name(check_robot(load_robot(write(tmp_path, CHRISTOFFEL)), samples=200))
    assert findings["hand_property2"].status == "pass"
    assert findings["hand_property2"].data["symbolic"] == "holds exactly"
    assert findings["hand_christoffel"].status == "pass"


def test_non_skew_hand_model_is_flagged(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    findings = by_name(check_robot(load_robot(write(tmp_path, NOT_SKEW)), samples=200))
    p2 = findings["hand_property2"]
    assert p2.status == "fail"
    # (Ṁ − 2Vm) + (Ṁ − 2Vm)ᵀ: entry 11 is 4 b s2 qd2 − 2 b s2 qd2 ... names entries 11 and 12
    assert [entry.split(":")[0] for entry in p2.data["nonzero_entries"]] == ["11", "12"]
    assert p2.data["numeric_max_relative_residual"] > 0.1
    assert findings["hand_christoffel"].status == "fail"
    assert main(["check", str(write(tmp_path, NOT_SKEW)), "--json", "--samples", "50"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["passed"] is False


def test_singular_everywhere_is_a_failure(tmp_path: Path):
    path = tmp_path / "dup.yaml"
    text = TEMPLATE.format(vm=CHRISTOFFEL).replace("expr: q2", "expr: ee_x")
    path.write_text(text)
    findings = by_name(check_robot(load_robot(path), samples=100))
    assert findings["jbar_rank"].status == "fail"
    assert findings["jbar_rank"].data["fraction_singular"] == 1.0


POINT_MASS_ON_AXIS = """name: pm
gravity: [0, 0, -9.81]
joints:
  - {type: revolute, origin: {xyz: [0, 0, 0], rpy: [0, 0, 0]}, axis: [0, 0, 1]}
  - {type: revolute, origin: {xyz: [0.3, 0, 0], rpy: [0, 0, 0]}, axis: [0, 0, 1]}
links:
  - {mass: 1, com: [0.15, 0, 0], inertia: {xx: 0.01, yy: 0.01, zz: 0.01, xy: 0, xz: 0, yz: 0}}
  - {mass: 1, com: [0, 0, 0], inertia: {xx: 0, yy: 0, zz: 0, xy: 0, xz: 0, yz: 0}ARMATURE}
task: [ee_x]
subtasks: [{name: s, expr: q2}]
"""


@pytest.mark.parametrize("armature", ["", ", armature: 0.002"])
def test_point_mass_on_its_joint_axis_leaves_m_singular(tmp_path: Path, armature: str):
    """A point mass (accepted: Pinocchio loads it) on joint 2's own axis: M(q)'s second row is
    [M12, 0] with M12 = 0 too, so M is singular everywhere and `mass_matrix` fails naming q2; an
    armature on joint 2 makes M positive definite again (smallest eigenvalue known: M22 = 0.002)."""
    path = tmp_path / "pm.yaml"
    path.write_text(POINT_MASS_ON_AXIS.replace("ARMATURE", armature))
    finding = by_name(check_robot(load_robot(path), samples=20))["mass_matrix"]
    if armature:
        assert finding.status == "pass" and "links[1]" in finding.message
    else:
        assert finding.status == "fail" and "mostly q2" in finding.message


DEGREES = """name: deg
convention: standard
gravity: [0, 0, -9.81]
joints:
  - {type: revolute, a: 0.3, alpha: -90, d: 0, theta: 0, limits: [-170, 170]}
  - {type: revolute, a: 0.2, alpha: 0, d: 0, theta: 0}
links:
  - {mass: 1.0, com: [-0.15, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, xy: 0, xz: 0, yz: 0}}
  - {mass: 0.5, com: [-0.1, 0, 0], inertia: {xx: 0.001, yy: 0.002, zz: 0.002, xy: 0, xz: 0, yz: 0}}
task: [ee_x]
subtasks: [{name: elbow, expr: q2}]
"""


def test_dh_file_in_degrees_warns_and_strict_refuses(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """`alpha: -90` and limits ±170 (degrees): a warning per value naming the key (check still runs,
    exit 0); with --strict one error line naming the file and the first key, exit 2.  alpha = pi/2
    and limits ±2.9 give no warning."""
    path = tmp_path / "deg.yaml"
    path.write_text(DEGREES)
    assert main(["check", str(path), "--samples", "20"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert [line.split(": ")[2] for line in err if line.startswith("warning:")] == \
        ["joints[0].limits[0]", "joints[0].limits[1]", "joints[0].alpha"]
    assert all("write pi/2" in line for line in err if line.startswith("warning:"))
    assert main(["check", str(path), "--strict"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: joints[0].limits[0]: -170 is wider than ±2π")
    radians = tmp_path / "rad.yaml"
    radians.write_text(DEGREES.replace("alpha: -90", "alpha: -pi/2").replace("[-170, 170]", "[-2.9, 2.9]"))
    assert main(["check", str(radians), "--samples", "20", "--strict"]) == 0
    assert "warning" not in capsys.readouterr().err
