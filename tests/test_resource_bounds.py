"""Inputs that made symgen run for minutes or exhaust memory, each bounded as a class.

* Physical magnitudes (one range for `check` and `generate`): every physical quantity of a robot file
  is |x| <= 1e6 in SI units, as every URDF number is.
* The size of an expression: the bound on its expanded terms is an upper bound (SymEngine's own
  expansion is the oracle), and a larger expression is refused with its key named.
* Constants defined from each other: each is evaluated once, so the stored value stays small.
* The exact proofs of `check`: attempted only below a bound on their expansion, else the numeric
  test decides and the finding says so.
* The number of joints: at most 20, refused while the file is read (robot files, `urdf:` and import).
* URDF trees: the placeholder task found without enumerating every set of free joints is the one the
  exhaustive search finds on the real arms; Skeel's condition from the k x k block equals the full one.
* Error lines that list alternatives stay short.
"""

from __future__ import annotations

import math
import sys
from itertools import combinations
from pathlib import Path

import numpy as np
import pytest
import symengine as se
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import example_robot_data_folder

from symgen.api import robot_from_text
from symgen.checks import SYMBOLIC_MAX_TERMS, check_robot
from symgen.cli import main
from symgen.description.parser import MAX_CONSTANT_NODES
from symgen.description.urdf import read_chain
from symgen.description.urdf.placeholder import choose_task, conditions, limits, position_jacobian
from symgen.errors import RobotFileError, listing
from symgen.expr import MAX_EXPANDED_TERMS, ExpressionError, expanded_terms, parse, tree_size
from symgen.numeric import WELL_CONDITIONED, random_configurations, skeel_condition

REPO = Path(__file__).resolve().parents[1]
PLANAR3 = (REPO / "robots" / "planar3.yaml").read_text()


# -- physical magnitudes (item 13) ---------------------------------------------------------------------
DRIVE3 = (REPO / "robots" / "planar3_drive.yaml").read_text()
QUANTITIES = [  # (text to replace, its replacement with 1e7, the key path named)
    ("  - mass: 1.0\n", "  - mass: 1.0e7\n", "links[0].mass"),
    ('com: ["-l1/2", 0, 0]', 'com: ["-l1/2", 1.0e7, 0]', "links[0].com[1]"),
    ("zz: 0.0092,", "zz: 1.0e7,", "links[1].inertia.zz"),
    ("{type: revolute, a: l2, alpha: 0, d: 0,", "{type: revolute, a: l2, alpha: 0, d: 1.0e7,", "joints[1].d"),
    ("l3: 0.127", "l3: 12700000.0", "joints[2].a"),
]


@pytest.mark.parametrize("old, new, key", QUANTITIES, ids=[q[2] for q in QUANTITIES])
def test_every_physical_quantity_is_bounded(old: str, new: str, key: str):
    assert old in PLANAR3
    with pytest.raises(RobotFileError) as info:
        robot_from_text(PLANAR3.replace(old, new, 1), "robot.yaml")
    assert info.value.key == key and "outside the range of a physical quantity" in info.value.message


def test_drive_train_quantities_are_bounded():
    tested = 0
    for name in ("armature", "viscous", "gear_ratio", "rotor_inertia", "coulomb", "motor_torque_limit"):
        lines = [line for line in DRIVE3.splitlines() if line.strip().startswith(f"{name}:")]
        if not lines:
            continue
        line = lines[0]
        edited = DRIVE3.replace(line, line.split(":")[0] + ": 1.0e300", 1)
        with pytest.raises(RobotFileError, match="outside the range of a physical quantity"):
            robot_from_text(edited, "robot.yaml")
        tested += 1
    assert tested >= 2


def test_check_and_generate_refuse_the_same_magnitude(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """The finding: 1e308 passed `check`, then `generate` overflowed. Both read it through one measure."""
    path = REPO / "tests" / "bad_robots" / "huge_inertia.yaml"
    for command in (["check", str(path)], ["generate", str(path), "-o", str(tmp_path / "out")]):
        assert main(command) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "links[1].inertia.zz: 1e+308 is outside the range" in err[0]
    assert not (tmp_path / "out").exists()


# -- expression size (item 24) -------------------------------------------------------------------------
SYMBOLS = {name: se.Symbol(name) for name in ("q1", "q2", "qd1")}
atoms = st.sampled_from(["q1", "q2", "qd1", "sin(q1)", "cos(q2)", "2", "0.5"])
sums = st.lists(atoms, min_size=1, max_size=4).map(lambda terms: "(" + " + ".join(terms) + ")")
factors = st.builds(lambda base, power: f"{base}**{power}" if power > 1 else base, sums, st.integers(1, 4))
products = st.lists(factors, min_size=1, max_size=3).map(" * ".join)
polynomials = st.lists(products, min_size=1, max_size=3).map(" + ".join)


@settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(polynomials)
def test_expanded_terms_bounds_symengines_expansion(text: str):
    value = parse(text, SYMBOLS)
    expanded = se.expand(value)
    actual = len(expanded.args) if isinstance(expanded, se.Add) else 1
    assert expanded_terms(value) >= actual


@pytest.mark.parametrize("terms, power", [(7, 4), (7, 5), (7, 6), (7, 7), (2, 64), (3, 64), (8, 64)])
def test_a_power_of_a_sum_is_refused_exactly_above_the_bound(terms: int, power: int):
    base = " + ".join(["sin(q1)", "cos(q1)", "sin(q2)", "cos(q2)", "q1", "q2", "qd1", "q1*q2"][:terms])
    size = math.comb(terms + power - 1, power)  # monomials of degree `power` in `terms` symbols
    if size > MAX_EXPANDED_TERMS:
        with pytest.raises(ExpressionError, match="expression too large"):
            parse(f"({base})**{power}", SYMBOLS)
    else:
        assert expanded_terms(parse(f"({base})**{power}", SYMBOLS)) == size


# -- constants (item 25) -------------------------------------------------------------------------------
def chained_constants(count: int) -> str:
    lines = ["  c0: 0.1"] + [f'  c{i}: "sin(c{i - 1}) + cos(c{i - 1})"' for i in range(1, count)]
    text = PLANAR3.replace("constants:\n", "constants:\n" + "\n".join(lines) + "\n", 1)
    return text.replace("  - mass: 1.0\n", f'  - mass: "1.0 + c{count - 1}/1000"\n', 1)


def test_a_chain_of_constants_is_evaluated_once():
    """26 constants, each using the one before twice (took > 150 s): the values match Python's floats,
    and no stored value is larger than the bound (it doubled with every constant)."""
    robot = robot_from_text(chained_constants(26), "robot.yaml")
    value = 0.1
    for i in range(26):
        assert float(robot.constants[f"c{i}"]) == pytest.approx(value, rel=1e-13, abs=0)
        assert tree_size(robot.constants[f"c{i}"], 10**6) <= 2 * MAX_CONSTANT_NODES + 3
        value = math.sin(value) + math.cos(value)
    assert float(robot.links[0].mass) == pytest.approx(1.0 + float(robot.constants["c25"]) / 1000, rel=1e-15)


def test_small_constants_stay_exact():
    robot = robot_from_text(PLANAR3.replace("l1: 0.127", 'l1: "sqrt(2)/2 + pi/4"', 1), "robot.yaml")
    assert robot.constants["l1"] == se.sqrt(2) / 2 + se.pi / 4


def test_a_long_list_of_placements_stays_small():
    """300 tool placements (a URDF's fixed joints after the last moving one): the composed frame against
    NumPy's product of the same rotations, and no entry larger than the bound."""
    from symgen.description.robot import MAX_PLACEMENT_NODES
    from symgen.description.urdf.reader import rpy_matrix

    rng = np.random.default_rng(2)
    angles = np.round(rng.uniform(-1, 1, (300, 3)), 3)
    tool = "\n".join(f"  - {{xyz: [0.01, 0, 0], rpy: [{r}, {p}, {y}]}}" for r, p, y in angles)
    robot = robot_from_text(PLANAR3.replace("task: [ee_x, ee_y]", f"tool:\n{tool}\ntask: [ee_x, ee_y]", 1),
                            "robot.yaml")
    expected = np.eye(3)
    for r, p, y in angles:
        expected = expected @ rpy_matrix([r, p, y])
    rotation = np.array([[float(robot.tool_rotation[i, j]) for j in range(3)] for i in range(3)])
    assert np.allclose(rotation, expected, rtol=0, atol=1e-12)
    assert all(tree_size(entry, 10**6) <= 20 * MAX_PLACEMENT_NODES for entry in robot.tool_rotation)


# -- the exact proofs (item 23) ------------------------------------------------------------------------
def general_frames_arm(n: int) -> str:
    lines = [f"name: frames{n}", "gravity: [0, 0, -9.81]", "joints:"]
    for i in range(n):
        lines.append(f"  - {{type: revolute, origin: {{xyz: [0.1{i}3, 0.0{i}7, 0.2{i}1], "
                     f"rpy: [0.3{i}1, -0.2{i}7, 0.1{i}9]}}, axis: [0, 0, 1]}}")
    lines.append("links:")
    lines += [f"  - {{mass: 1.{i}, com: [0.05, 0.01, 0.02], inertia: {{xx: 0.01, yy: 0.012, zz: 0.011, xy: 0.001, "
              "xz: 0, yz: 0}}" for i in range(n)]
    lines += ["task: [ee_x, ee_y, ee_z]", "subtasks:", "  - {name: last, expr: q4}"]
    return "\n".join(lines) + "\n"


def test_a_proof_too_large_to_expand_falls_back_to_the_numeric_test():
    """A 4-joint arm with general float frames (ran past 400 s and 4.7 GB): the Property-2 finding is
    decided numerically and says that the exact proof was not attempted."""
    robot = robot_from_text(general_frames_arm(4), "frames4.yaml")
    finding = next(f for f in check_robot(robot, samples=20) if f.check == "property2")
    assert finding.status == "pass"
    assert finding.data["symbolic"].startswith("not attempted")
    assert f"{SYMBOLIC_MAX_TERMS:.0e}" in finding.message
    assert finding.data["numeric_max_relative_residual"] < 1e-9


def test_planar4_keeps_its_exact_proof():
    robot = robot_from_text((REPO / "robots" / "planar4.yaml").read_text(), "planar4.yaml")
    finding = next(f for f in check_robot(robot, samples=20) if f.check == "property2")
    assert finding.data["symbolic"] == "holds exactly"


# -- the number of joints and check's progress (item 22) -----------------------------------------------
def planar_chain(n: int) -> str:
    lines = [f"name: chain{n}", "convention: standard", "gravity: [0, 0, 0]", "joints:"]
    lines += ["  - {type: revolute, a: 0.1, alpha: 0, d: 0, theta: 0}"] * n
    lines += ["links:"] + ["  - {mass: 1.0, com: [-0.05, 0, 0], inertia: {xx: 0.001, yy: 0.008, zz: 0.008, "
                           "xy: 0, xz: 0, yz: 0}}"] * n
    lines += ["task: [ee_x, ee_y]", "subtasks:"] + [f"  - {{name: s{i}, expr: q{i}}}" for i in range(3, n + 1)]
    return "\n".join(lines) + "\n"


def test_twenty_joints_load_and_more_are_refused_while_read(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    assert robot_from_text(planar_chain(20), "chain20.yaml").n == 20
    path = tmp_path / "chain40.yaml"
    path.write_text(planar_chain(40))
    for command in (["check", str(path)], ["generate", str(path), "-o", str(tmp_path / "out")]):
        assert main(command) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"error: {path}: joints: 40 joints: symgen supports at most 20 (the tested range; time and "
                       "memory grow fast beyond it, docs/performance.md)"]


def serial_urdf(n: int, fixed: int = 0) -> str:
    """n revolute joints in a chain, then ``fixed`` links hung from the tip through fixed joints."""
    inertial = ('<inertial><origin xyz="0.05 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
                'ixy="0" ixz="0" iyz="0"/></inertial>')
    parts, parent = ['<robot name="serial">', '<link name="base"/>'], "base"
    for i in range(n + fixed):
        kind = "revolute" if i < n else "fixed"
        axis = ("0 0 1", "0 1 0", "1 0 0")[i % 3]
        parts += [f'<link name="l{i}">{inertial}</link>',
                  f'<joint name="j{i}" type="{kind}"><parent link="{parent}"/><child link="l{i}"/>'
                  f'<origin xyz="0.1 0 0.01" rpy="0 0.1 0"/><axis xyz="{axis}"/>'
                  '<limit lower="-2" upper="2" effort="100" velocity="1"/></joint>']
        parent = f"l{i}"
    return "\n".join([*parts, "</robot>"])


def test_a_long_urdf_chain_is_refused_before_the_placeholder(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """800 moving joints (needed more than 4.2 GB): `import` and the `urdf:` key refuse it in one line."""
    path = tmp_path / "long.urdf"
    path.write_text(serial_urdf(800))
    assert main(["import", str(path), "--base", "base"]) == 2
    assert "chain 'base' -> 'l799' has 800 joints: symgen supports at most 20" in capsys.readouterr().err
    robot = tmp_path / "robot.yaml"
    robot.write_text("name: long\nurdf: {file: long.urdf, base: base, tip: l799}\ntask: [ee_x, ee_y, ee_z]\n")
    assert main(["check", str(robot)]) == 2
    assert "urdf: " in capsys.readouterr().err


def test_a_tree_of_many_links_is_read(tmp_path: Path):
    """3 joints and 1000 fixed links below the tip (the tree walks were quadratic: 16 000 links took 144 s):
    the chain, and every fixed link after the last joint in the tool frame, in order."""
    path = tmp_path / "tree.urdf"
    path.write_text(serial_urdf(3, fixed=1000))
    chain = read_chain(path, "base", None)
    assert chain.tip == "l1002" and len(chain.joints) == 3 and len(chain.tool) == 1000


def test_check_prints_its_stages(capsys: pytest.CaptureFixture[str]):
    assert main(["check", str(REPO / "robots" / "planar3.yaml"), "--samples", "20", "--progress"]) == 0
    err = capsys.readouterr().err
    for stage in ("kinematics", "symbolic model", "J̄ rank", "property 2", "gain margins"):
        assert f"  {stage} ... " in err
    assert main(["check", str(REPO / "robots" / "planar3.yaml"), "--samples", "20", "--quiet"]) == 0
    assert capsys.readouterr().err == ""


# -- the placeholder task (item 21) --------------------------------------------------------------------
ROBOTS = example_robot_data_folder()
REAL_ARMS = {"panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand"),
             "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
             "kinova": ("kinova_description/robots/kinova.urdf", "base", "j2s6s200_end_effector"),
             "talos_left_arm": ("talos_data/robots/talos_reduced.urdf", "torso_2_link", "arm_left_7_link")}


def exhaustive_choice(rows: list[dict], tool: list[dict], samples: int = 200) -> tuple[tuple, tuple, float]:
    """Every set of task rows and held joints, each J̄ built in full and scored by numeric.skeel_condition
    (the search the importer made before, written out here as the oracle)."""
    n = len(rows)
    sample = random_configurations([r["type"] for r in rows], samples, np.random.default_rng(0), limits(rows))
    jacobian = position_jacobian(rows, tool, sample)
    best = None
    for k in range(min(3, n), 0, -1):
        found = []
        for task_rows in combinations(range(3), k):
            for held in combinations(range(n), n - k):
                jbar = np.zeros((samples, n, n))
                jbar[:, :k] = jacobian[:, list(task_rows)]
                for r, j in enumerate(held):
                    jbar[:, k + r, j] = 1.0
                values = np.array([skeel_condition(m) for m in jbar])
                found.append((float(np.percentile(values, 95.0, method="higher")), float(np.median(values)),
                              task_rows, held))
        choice = min(found, key=lambda c: (c[0], c[1]))
        best = choice if best is None or choice[0] < best[0] else best
        if choice[0] <= WELL_CONDITIONED:
            return choice[2], choice[3], choice[0]
    return best[2], best[3], best[0]


@pytest.mark.skipif(ROBOTS is None, reason="example-robot-data is not installed")
@pytest.mark.parametrize("name", sorted(REAL_ARMS))
def test_placeholder_is_the_exhaustive_search_s_choice(name: str):
    file, base, tip = REAL_ARMS[name]
    chain = read_chain(ROBOTS / file, base, tip)
    rows, held, score = exhaustive_choice(chain.joints, chain.tool)
    assert (chain.placeholder.rows, chain.placeholder.held) == (rows, held)
    assert chain.placeholder.score == pytest.approx(score, rel=1e-12)


def test_placeholder_of_the_roll_arm_is_the_exhaustive_search_s_choice():
    chain = read_chain(REPO / "tests" / "urdf" / "roll_arm.urdf", "base", None)
    assert (chain.placeholder.rows, chain.placeholder.held) == exhaustive_choice(chain.joints, chain.tool)[:2]


def test_block_skeel_condition_is_the_full_one():
    """`placeholder.conditions` (from the k x k block) against numeric.skeel_condition of the n x n J̄,
    on random Jacobians, with exactly singular blocks among them."""
    rng = np.random.default_rng(7)
    for n, k in ((3, 3), (5, 3), (7, 2), (12, 3), (20, 1)):
        jacobian = rng.normal(size=(30, 3, n))
        jacobian[3, :, :] = 0.0  # every block singular at this configuration
        jacobian[5, :, 0] = jacobian[5, :, 1]  # two equal columns
        for held in (tuple(range(k, n)), tuple(range(n - k)), tuple(sorted(rng.choice(n, n - k, replace=False)))):
            task_rows = tuple(range(k))
            jbar = np.zeros((30, n, n))
            jbar[:, :k] = jacobian[:, :k]
            for r, j in enumerate(held):
                jbar[:, k + r, j] = 1.0
            full = np.array([skeel_condition(m) for m in jbar])
            block = conditions(jacobian, task_rows, held)
            finite = np.isfinite(full) & (full < 1e12)
            assert np.allclose(block[finite], full[finite], rtol=1e-9, atol=0)
            assert np.all(np.isinf(block[np.isinf(full)])) or np.all(block[np.isinf(full)] > 1e12)


def test_placeholder_of_a_twenty_joint_chain(tmp_path: Path):
    """The largest chain accepted: a choice is made and scored by the same measure check uses."""
    path = tmp_path / "serial20.urdf"
    path.write_text(serial_urdf(20))
    chain = read_chain(path, "base", None)
    place = chain.placeholder
    assert len(place.rows) + len(place.held) == 20
    assert place.score == pytest.approx(float(np.percentile(
        conditions(position_jacobian(chain.joints, chain.tool, random_configurations(
            ["revolute"] * 20, 200, np.random.default_rng(0), limits(chain.joints))), place.rows, place.held),
        95.0, method="higher")), rel=1e-12)
    assert choose_task(chain.joints, chain.tool) == place


# -- error lines (item 29) -----------------------------------------------------------------------------
def test_listed_alternatives_are_capped():
    """3000 constants and an unknown name: one short line (listing every allowed name gave 309 KB)."""
    assert listing(["a", "b"]) == "a, b"
    assert listing([f"n{i}" for i in range(10_000)], 3) == "n0, n1, n2, … (9997 more)"
    assert listing([f"n{i}" for i in range(10_000)]).endswith("n15, … (9984 more)")
    extra = "".join(f"  c{i}: {i}\n" for i in range(3_000))
    text = PLANAR3.replace("constants:\n", "constants:\n" + extra, 1)
    text = text.replace('expr: "l1/2 + l2*cos(q2) + l3*cos(q2 + q3)"', 'expr: "nowhere"')
    with pytest.raises(RobotFileError) as info:
        robot_from_text(text, "robot.yaml")
    assert str(info.value).startswith("robot.yaml: subtasks[0].expr: unknown name 'nowhere' (allowed: c0, c1,")
    assert str(info.value).endswith("more))") and len(str(info.value)) < 250


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
