"""URDF import against Pinocchio's own URDF parser, on the real arms of example-robot-data.

Every serial arm chain of example-robot-data is imported with `--snap-tolerance 0` (literal
angles) and its symgen model (the Lagrangian M, G, Vm·q̇ and τ) is compared at 50 random states
with `pin.buildModelFromUrdf` on the same file, reduced to the chain (every other joint locked at
0, the base link's frame as the world); the base-parameter count with the rank of Pinocchio's
joint-torque regressor; the tool frame with Pinocchio's placement of the tip link.  With
snapping on, the model error each snap costs is measured and bounded.  The bad-URDF corpus
(tests/bad_urdf/) must give its one-line message and exit 2, with nothing written.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import symengine as se
import yaml
from oracles import example_robot_data_folder

pin = pytest.importorskip("pinocchio")

from symgen.derivation import Derivation  # noqa: E402
from symgen.description import load_robot  # noqa: E402
from symgen.description.parser import RobotParser  # noqa: E402
from symgen.description.urdf import chain_yaml, read_chain  # noqa: E402
from symgen.description.urdf.reader import degrees_suspect  # noqa: E402
from symgen.description.urdf.snap import _value as snap_value  # noqa: E402
from symgen.description.urdf.snap import snap_angle  # noqa: E402
from symgen.kinematics import end_effector, tool_rotation  # noqa: E402
from symgen.numeric import lambdify  # noqa: E402
from symgen.parameters import parameterize  # noqa: E402
from symgen.urdf_reference import UrdfReference, model_error  # noqa: E402

ROBOTS = example_robot_data_folder()
if ROBOTS is None:
    pytest.skip("example-robot-data is not installed (pip install -e '.[test]')", allow_module_level=True)
REPO = Path(__file__).resolve().parents[1]
GRAVITY = np.array([0.0, 0.0, -9.81])
STATES = 50
# name: (file, base, tip); the larger arms are `slow`, a representative few run by default
ARMS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand"),
    "ur3": ("ur_description/urdf/ur3_robot.urdf", "base_link", "tool0"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "base_link", "tool0"),
    "kinova": ("kinova_description/robots/kinova.urdf", "base", "j2s6s200_end_effector"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_base", "link_eef"),
    "z1": ("z1_description/urdf/z1.urdf", "link00", "link06"),
    "so100": ("so_arm_description/urdf/so100.urdf", "base", "gripper"),
    "so101": ("so_arm_description/urdf/so101.urdf", "base_link", "gripper_frame_link"),
    "talos_left_arm": ("talos_data/robots/talos_reduced.urdf", "torso_2_link", "arm_left_7_link"),
    "baxter_left_arm": ("baxter_description/urdf/baxter.urdf", "torso", "left_wrist"),
    "tiago_arm": ("tiago_description/robots/tiago_no_hand.urdf", "torso_lift_link", "arm_7_link"),
}
# published URDFs that needed hand edits before: iCub's point masses and round-off inertias, G1's small angle
PUBLISHED = {
    "icub_left_arm_torso": ("icub_description/robots/icub.urdf", "root_link", "l_hand"),
    "g1_left_arm": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", "torso_link", "left_wrist_yaw_link"),
}
DEFAULT = ("ur5", "so101", "kinova", "talos_left_arm")
PARAMS_DEFAULT = ("ur5", "so101")


def arm_params(names: tuple[str, ...] = DEFAULT) -> list:
    return [pytest.param(name, id=name) if name in names else pytest.param(name, id=name, marks=pytest.mark.slow)
            for name in ARMS]


def imported(name: str, tolerance: float | None = 0.0):  # noqa: ANN201 - (Robot, Chain, UrdfReference)
    file, base, tip = {**ARMS, **PUBLISHED}[name]
    chain = read_chain(ROBOTS / file, base, tip, tolerance)
    robot = RobotParser(f"{name}.yaml").robot(yaml.safe_load(chain_yaml(chain, file, base, tip, tolerance)))
    return robot, chain, UrdfReference(str(ROBOTS / file), base, tip, chain.joint_names, GRAVITY)


def relative(ours: np.ndarray, theirs: np.ndarray) -> float:
    return float(np.abs(ours - theirs).max() / max(np.abs(theirs).max(), 1e-12))


@pytest.mark.parametrize("name", arm_params())
def test_dynamics_equal_pinocchio_from_the_same_urdf(name: str):
    """M, G, Vm·q̇, τ = M q̈ + Vm q̇ + G (no friction: Pinocchio's rnea has none) ≤ 1e-10 relative."""
    robot, chain, reference = imported(name)
    derivation = Derivation(robot)
    mass, gravity, coriolis = (derivation.function(k) for k in ("M", "G", "Vm"))
    rng = np.random.default_rng(1)
    worst = dict.fromkeys(("M", "G", "Vm_qd", "tau"), 0.0)
    for _ in range(STATES):
        q = rng.uniform(-np.pi, np.pi, robot.n)  # beyond the limits too: the model is the same
        qd, qdd = rng.normal(size=robot.n), rng.normal(size=robot.n)
        theirs = reference.dynamics(q, qd, qdd)
        m, g, vq = mass(q, qd), gravity(q, qd).ravel(), coriolis(q, qd) @ qd
        ours = {"M": m, "G": g, "Vm_qd": vq, "tau": m @ qdd + vq + g}
        for key in worst:
            worst[key] = max(worst[key], relative(ours[key], theirs[key]))
    assert max(worst.values()) <= 1e-10, worst
    assert any(chain.continuous) == (name == "kinova")  # the (cos, sin) joints of Pinocchio were mapped


@pytest.mark.parametrize("name", arm_params())
def test_tool_frame_equals_pinocchio_tip_placement(name: str):
    """The tool point and rotation (what ee_x .. ee_r33 read) = Pinocchio's placement of the tip link."""
    robot, _, reference = imported(name)
    derivation = Derivation(robot)
    frame = se.DenseMatrix(list(end_effector(robot, derivation.frames)) + list(tool_rotation(robot, derivation.frames)))
    pose = lambdify(list(derivation.q), frame)
    rng = np.random.default_rng(2)
    for _ in range(STATES):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        values, tip = pose(q).ravel(), reference.tip_pose(q)
        assert np.abs(values[:3] - tip[:3, 3]).max() < 1e-12
        assert np.abs(values[3:].reshape(3, 3) - tip[:3, :3]).max() < 1e-12


@pytest.mark.parametrize("name", arm_params(PARAMS_DEFAULT))
def test_base_parameter_count_is_pinocchio_regressor_rank(name: str):
    """p = rank of Pinocchio's joint-torque regressor stacked over random states (+ one friction
    column per joint with URDF damping and one per joint with URDF friction, which Pinocchio's
    regressor does not have)."""
    robot, _, reference = imported(name)
    params = parameterize(robot)
    rng = np.random.default_rng(3)
    model, data, index = reference.model, reference.data, reference.v_index()
    rows = []
    for _ in range(8 * robot.n):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        v, a = np.zeros(model.nv), np.zeros(model.nv)
        v[index], a[index] = rng.normal(size=robot.n), rng.normal(size=robot.n)
        rows.append(pin.computeJointTorqueRegressor(model, data, reference.pin_q(q), v, a)[index])
    stacked = np.vstack(rows)
    singular = np.linalg.svd(stacked, compute_uv=False)
    rank = int((singular > 1e-9 * singular[0]).sum())
    friction = sum((link.viscous is not None) + (link.coulomb is not None) for link in robot.links)
    assert params.p == rank + friction


@pytest.mark.parametrize("name", ["panda", "ur5", "z1", "talos_left_arm"])
def test_snapping_error_is_reported_and_small(name: str):
    """Default snapping (literals printed as kπ/12): every snap listed; the snapped model stays within
    what the rounding of the URDF's numbers allows (1e-4 relative) of Pinocchio on the unsnapped file."""
    robot, chain, reference = imported(name, tolerance=None)
    errors = model_error(robot, reference)
    for snap in chain.snaps:
        assert abs(float(snap.literal) - snap_value(snap.exact)) <= 1e-4
    assert max(errors.values()) < 1e-4, errors
    literal, _, _ = imported(name, tolerance=0.0)
    assert max(model_error(literal, reference).values()) < 1e-12


@pytest.mark.parametrize("tolerance", [0.0, None], ids=["unsnapped", "snapped"])
def test_icub_imports_unmodified(tolerance: float | None):
    """iCub's left arm with torso (10 joints) as published: point-mass links (l_wrist_1: mass 0.1, zero
    inertia) and an off-chain head whose only inertia entry is ixz = 2.4e-35 (principal moments
    ±2.4e-35) are accepted and reported, the loader accepts what the import writes, and the plant of
    the written file equals Pinocchio's own parse of the unmodified file (M, G, tip pose)."""
    robot, chain, reference = imported("icub_left_arm_torso", tolerance=tolerance)
    assert robot.n == 10
    accepted = "\n".join(chain.accepted)
    assert "link 'l_wrist_1' inertial: point mass (zero inertia)" in accepted
    assert "link 'head' inertial: point mass (principal moments -2.41e-35, 0, 2.41e-35 taken as 0)" in accepted
    errors = model_error(robot, reference)
    assert max(errors.values()) < (1e-12 if tolerance == 0 else 1e-4), errors


def test_degenerate_inertias_derive_as_pinocchio(tmp_path: Path):
    """tests/urdf/point_masses.urdf (a point-mass link, a rod, a round-off-only merged link): the derived
    M, G, Vm·q̇ equal Pinocchio's on the same file; `check` finds M positive definite and names the
    degenerate links; the import's stderr lists what it accepted."""
    from symgen.checks import check_robot

    path = REPO / "tests" / "urdf" / "point_masses.urdf"
    chain = read_chain(path, "base", "tip", 0.0)
    robot = RobotParser("pm.yaml").robot(yaml.safe_load(chain_yaml(chain, str(path), "base", "tip", 0.0)))
    reference = UrdfReference(str(path), "base", "tip", chain.joint_names, GRAVITY)
    derivation = Derivation(robot)
    mass, gravity, coriolis = (derivation.function(k) for k in ("M", "G", "Vm"))
    rng = np.random.default_rng(5)
    for _ in range(20):
        q, qd = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3)
        theirs = reference.dynamics(q, qd, np.zeros(3))
        assert relative(mass(q, qd), theirs["M"]) < 1e-12
        assert relative(gravity(q, qd).ravel(), theirs["G"]) < 1e-12
        assert relative(coriolis(q, qd) @ qd, theirs["Vm_qd"]) < 1e-12
    assert [link.inertia for link in robot.links][1] == (0,) * 6  # l2, the point mass, exactly
    finding = next(f for f in check_robot(robot, samples=50, derivation=derivation) if f.check == "mass_matrix")
    assert finding.status == "pass" and "links[1], links[2]" in finding.message
    out = tmp_path / "pm.yaml"
    done = subprocess.run([sys.executable, "-m", "symgen.cli", "import", str(path), "--base", "base", "--tip", "tip",
                           "-o", str(out)], capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 0, done.stderr
    assert "accepted (as Pinocchio loads it): link 'l2' inertial: point mass (zero inertia)" in done.stderr
    assert "link 'sensor' inertial: point mass (principal moments -2.4e-35" in out.read_text()


def test_g1_small_angle_is_kept():
    """G1's shoulder mount rpy 5.4949E-05 rad is a vendor's number, not a rounded 0: the default keeps
    it (the model then equals Pinocchio's to round-off); an explicit --snap-tolerance 1e-4 snaps it."""
    robot, chain, reference = imported("g1_left_arm", tolerance=None)
    assert not any(float(snap.literal) == 5.4949e-05 for snap in chain.snaps)
    assert max(model_error(robot, reference).values()) < 1e-12
    _, old, _ = imported("g1_left_arm", tolerance=1e-4)
    assert any(float(snap.literal) == 5.4949e-05 for snap in old.snaps)


def test_urdf_in_degrees_warns_and_strict_refuses(tmp_path: Path):
    """A URDF written in degrees (rpy 90, limits ±150): `import` warns naming each joint and key and
    still writes; --strict is one error line naming the file and joint, exit 2, nothing written."""
    path = tmp_path / "deg.urdf"
    text = (REPO / "tests" / "urdf" / "point_masses.urdf").read_text()
    path.write_text(text.replace('rpy="1.5708 0 0"', 'rpy="90 0 0"').replace('lower="-2.5" upper="2.5"',
                                                                              'lower="-150" upper="150"', 1))
    out = tmp_path / "deg.yaml"
    command = [sys.executable, "-m", "symgen.cli", "import", str(path), "--base", "base", "--tip", "tip",
               "-o", str(out)]
    strict = subprocess.run([*command, "--strict"], capture_output=True, text=True, cwd=REPO)
    assert strict.returncode == 2 and not out.exists()
    assert strict.stderr.strip() == (f"error: {path}: joint 'j1' limit lower: -150 is wider than ±2π: degrees? angles "
                                     "are radians (write pi/2 for 90°) (--strict)")
    done = subprocess.run(command, capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 0 and out.exists()
    warnings = [line for line in done.stderr.splitlines() if line.startswith("warning:")]
    assert [line.split(": ")[2] for line in warnings] == \
        ["joint 'j1' limit lower", "joint 'j1' limit upper", "joint 'j2' origin rpy[0]"]


def test_snap_rule_keeps_vendors_numbers():
    """The default: kπ/12 rounded (or truncated) to the literal's own last digit, at least 3 significant
    digits, or within 1e-9 of kπ/12; never a genuine small angle."""
    assert [snap_angle(t) for t in ("1.5708", "3.14159", "-0.7854", "1.309", "1.5707", "1.57", "2.0944")] == \
        ["pi/2", "pi", "-pi/4", "5*pi/12", "pi/2", "pi/2", "2*pi/3"]
    assert [snap_angle(t) for t in ("1.57079632679", "6.12323e-17", "-1.11022e-16", "1.5708e0")] == \
        ["pi/2", "0", "0", "pi/2"]
    # G1's 5.4949E-05 rad, 0.5 rad (π/6 to one digit only), 1.5709 (neither rounded nor truncated π/2)
    assert [snap_angle(t) for t in ("5.4949E-05", "0.5", "1", "3", "1.5709", "0.0001", "0", "0.27931")] == [None] * 8
    assert snap_angle("5.4949E-05", 1e-4) == "0"  # an explicit tolerance still snaps it


def test_snap_rule_with_a_tolerance():
    assert snap_angle("1.5708", 1e-4) == "pi/2"
    assert snap_angle("1.57079632679", 1e-4) == "pi/2"
    assert snap_angle("-3.14159", 1e-4) == "-pi"
    assert snap_angle("0.5236", 1e-4) == "pi/6"
    assert snap_angle("1.5708", 0) is None  # --snap-tolerance 0: literal
    assert snap_angle("1.5", 1e-4) is None
    assert snap_angle("0", 1e-4) is None  # exact already


def test_snapped_rpy_is_exact():
    """rpy = pi/2 gives entries exactly 0 and ±1 in the joint transform."""
    robot, _, _ = imported("panda", tolerance=None)
    rotation = Derivation(robot).local[1][0].subs({se.Symbol("q2"): 0})
    assert all(entry in (0, 1, -1) for entry in rotation)


def test_urdf_key_in_the_robot_file(tmp_path: Path):
    """`urdf: {file, base, tip}` reads the chain from the URDF; its SHA-256 goes into the metadata."""
    file, base, tip = ARMS["so101"]
    robot_file = tmp_path / "so101.yaml"
    robot_file.write_text(f"name: so101\ngravity: [0, 0, -9.81]\nurdf: {{file: {ROBOTS / file}, base: {base}, "
                          f"tip: {tip}}}\ntask: [ee_x, ee_y, ee_z]\nsubtasks: [{{name: roll, expr: q5}}, "
                          "{name: wrist, expr: q4}]\n")
    robot = load_robot(robot_file)
    literal, _, _ = imported("so101", tolerance=None)  # the key's default is the command's
    assert robot.joints == literal.joints and robot.links == literal.links
    assert robot.sources[0][1] == read_chain(ROBOTS / file, base, tip).sha256
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "symgen.cli", "generate", str(robot_file), "-o", str(out), "-q",
                           "--lang", "python"], capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 0, done.stderr
    meta = yaml.safe_load((out / "so101.json").read_text())
    assert meta["sources"][0]["sha256"] == robot.sources[0][1]


def test_import_command_writes_a_loadable_file(tmp_path: Path):
    file, base, tip = ARMS["ur5"]
    out = tmp_path / "ur5.yaml"
    done = subprocess.run([sys.executable, "-m", "symgen.cli", "import", str(ROBOTS / file), "--base", base,
                           "--tip", tip, "-o", str(out)], capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 0, done.stderr
    text = out.read_text()
    assert "PLACEHOLDERS" in text and "snapped" in text
    assert "model error vs the unsnapped URDF" in done.stderr
    robot = load_robot(out)
    assert robot.n == 6 and robot.convention == "frames"
    assert all(j.limits is not None for j in robot.joints)
    assert [link.viscous for link in robot.links] == [0] * 6  # UR5's URDF: damping="0.0" on every joint


def test_ambiguous_tip_lists_candidates(tmp_path: Path):
    file, base, _ = ARMS["kinova"]
    done = subprocess.run([sys.executable, "-m", "symgen.cli", "import", str(ROBOTS / file), "--base", base],
                          capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 2
    assert "candidate tips: j2s6s200_end_effector, j2s6s200_link_finger_tip_1" in done.stderr


BAD = sorted((Path(__file__).parent / "bad_urdf").glob("*.urdf"))


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_urdf(path: Path, tmp_path: Path):
    """One line on stderr naming the file and the element, exit 2, nothing written."""
    expected = path.read_text().splitlines()[1].removeprefix("<!-- expect: ").removesuffix(" -->")
    out = tmp_path / "robot.yaml"
    done = subprocess.run([sys.executable, "-m", "symgen.cli", "import", str(path), "--base", "base", "-o", str(out)],
                          capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: ")
    assert expected in lines[0]
    assert not out.exists()


@pytest.mark.parametrize("name", ["z1", "talos_left_arm"])
def test_urdf_friction_and_effort_become_the_drive_train(name: str):
    """<dynamics damping friction> -> viscous and Coulomb friction, <limit effort> -> the joint-side
    torque limits: τ = rnea + damping·q̇ + friction·sgn(q̇) with Pinocchio's own reading of the file
    (model.damping, model.friction, model.effortLimit), and the step saturates at the effort."""
    robot, chain, reference = imported(name)
    model, index = reference.model, reference.v_index()
    assert np.allclose([float(link.coulomb or 0) for link in robot.links], model.friction[index], rtol=0, atol=0)
    assert np.allclose([float(link.viscous or 0) for link in robot.links], model.damping[index], rtol=0, atol=0)
    assert any(link.coulomb for link in robot.links), "the file has friction: the test needs it"
    assert robot.controller is not None
    assert np.allclose(robot.controller.torque_limit, model.effortLimit[index], rtol=0, atol=0)
    derivation = Derivation(robot)
    params = derivation.parameterization
    phi_std = np.array([float(v) for v in params.standard_nominal])
    rng = np.random.default_rng(4)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, robot.n), rng.normal(size=robot.n), rng.normal(size=robot.n)
        ours = derivation.lagrangian_standard(q, qd, qd, qdd) @ phi_std
        theirs = (reference.dynamics(q, qd, qdd)["tau"] + model.damping[index] * qd
                  + model.friction[index] * np.sign(qd))
        assert relative(ours, theirs) <= 1e-10


def test_two_pi_rounded_as_printed_is_not_taken_for_degrees(tmp_path: Path):
    """UR5's published URDF gives its limits as ±6.28318530718, 2π rounded up in the last digit (by 4e-13):
    no degrees warning on import, nor on the robot file it writes; 6.3 and 170 still warn."""
    urdf = ROBOTS / "ur_description/urdf/ur5_robot.urdf"
    assert 'lower="-6.28318530718"' in urdf.read_text()  # the oracle: the vendor's own file
    out = tmp_path / "ur5.yaml"
    done = subprocess.run([sys.executable, "-m", "symgen.cli", "import", str(urdf), "--base", "base_link",
                           "--tip", "tool0", "-o", str(out)], capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 0, done.stderr
    assert "degrees?" not in done.stderr
    assert "-6.28318530718" in out.read_text()
    check = subprocess.run([sys.executable, "-m", "symgen.cli", "check", str(out), "--samples", "20", "-q"],
                           capture_output=True, text=True, cwd=REPO)
    assert "degrees?" not in check.stderr
    assert [degrees_suspect(v, "limit") is None for v in (6.2832, -6.28318531, 6.3, 170.0)] == \
        [True, True, False, False]


@pytest.mark.parametrize("digits", ["\uff11.2", "\u0661.2"])
def test_a_number_in_other_digits_is_refused_as_urdfdom_does(tmp_path: Path, digits: str):
    """A mass written in full-width or Arabic-Indic digits: urdfdom (Pinocchio's parser) does not read it
    (it drops the link's inertial), and the import refused nothing and read 1.2; now one line, exit 2."""
    path = tmp_path / "digits.urdf"
    path.write_text((REPO / "tests" / "urdf" / "point_masses.urdf").read_text()
                    .replace('<mass value="1.2"/>', f'<mass value="{digits}"/>', 1), encoding="utf-8")
    def total_mass(urdf: Path) -> float:
        return sum(inertia.mass for inertia in pin.buildModelFromUrdf(str(urdf)).inertias)
    assert total_mass(path) == pytest.approx(total_mass(REPO / "tests" / "urdf" / "point_masses.urdf") - 1.2)
    out = tmp_path / "digits.yaml"
    done = subprocess.run([sys.executable, "-m", "symgen.cli", "import", str(path), "--base", "base", "--tip", "tip",
                           "-o", str(out)], capture_output=True, text=True, cwd=REPO)
    assert done.returncode == 2 and not out.exists()
    assert done.stderr.strip() == f"error: {path}: link 'l1' inertial mass: expected 1 numbers, got '{digits}'"
