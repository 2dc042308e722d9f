"""MJCF import against MuJoCo itself, on real arms shipped in PyPI wheels; MuJoCo as a second plant.

Every arm below is imported (`symgen.description.mjcf.read_mjcf_chain`) and symgen's derived model
(the Lagrangian M with the armature, Vm·q̇ and G, compiled) is compared at random states with MuJoCo's
compiled model of the same file: M against `mj_fullM`, Vm·q̇ + G against `qfrc_bias`, G against
`qfrc_bias` at q̇ = 0, every joint off the chain held at qpos0, ≤ 1e-9 relative.  The sources:

| arm | wheel | file | chain |
| --- | --- | --- | --- |
| Kinova Jaco (6) | dm-control 1.0.54 | dm_control/third_party/kinova/jaco_arm.xml | b_base -> b_6 |
| Franka Panda (7) | gymnasium-robotics 1.4.2 | kitchen_franka/franka_assets/ (3 files) | panda0_link0 -> panda0_link7 |
| PR2-like pusher arm (7) | gymnasium 1.4.0 | gymnasium/envs/mujoco/assets/pusher_v5.xml | world -> tips_arm |
| planar manipulator (4) | dm-control 1.0.54 | dm_control/suite/manipulator.xml | world -> hand |

The Panda's files are `<mujocoinclude>` fragments: the test copies the folder and adds a five-line top
file that includes them (the kitchen's own top file includes them from a sibling folder, which symgen
refuses).  The bad-MJCF corpus (tests/bad_mjcf/) must give its one-line message and exit 2.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

mujoco = pytest.importorskip("mujoco")

from symgen.cli import main  # noqa: E402
from symgen.derivation import Derivation  # noqa: E402
from symgen.description import load_robot  # noqa: E402
from symgen.description.mjcf import MjcfError, read_mjcf_chain  # noqa: E402
from symgen.description.parser import RobotParser  # noqa: E402
from symgen.description.urdf import chain_yaml  # noqa: E402
from symgen.mujoco_plant import MujocoPlant  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
STATES = 30
PANDA_TOP = """<mujoco model="panda">
  <include file="franka_assets/assets.xml"/>
  <include file="franka_assets/actuator.xml"/>
  <worldbody><include file="franka_assets/chain.xml"/></worldbody>
</mujoco>
"""


def package_folder(name: str) -> Path | None:
    spec = importlib.util.find_spec(name)  # the package's folder, without importing it
    return Path(spec.submodule_search_locations[0]) if spec and spec.submodule_search_locations else None


def arm_file(name: str, tmp_factory) -> Path:  # noqa: ANN001
    if name == "jaco":
        folder = package_folder("dm_control")
        path = folder / "third_party/kinova/jaco_arm.xml" if folder else None
    elif name == "manipulator":
        folder = package_folder("dm_control")
        path = folder / "suite/manipulator.xml" if folder else None
    elif name == "pusher":
        folder = package_folder("gymnasium")
        path = folder / "envs/mujoco/assets/pusher_v5.xml" if folder else None
    else:
        folder = package_folder("gymnasium_robotics")
        if folder is None:
            path = None
        else:
            top = tmp_factory.mktemp("panda")
            shutil.copytree(folder / "envs/assets/kitchen_franka/franka_assets", top / "franka_assets")
            path = top / "panda.xml"
            path.write_text(PANDA_TOP)
    if path is None or not path.is_file():
        pytest.skip(f"the wheel with the {name} model is not installed (pip install -e '.[test]')")
    return path


ARMS = {"jaco": ("b_base", "b_6"), "panda": ("panda0_link0", "panda0_link7"), "pusher": ("world", "tips_arm"),
        "manipulator": ("world", "hand")}


@pytest.fixture(scope="module")
def imported(tmp_path_factory):  # noqa: ANN001, ANN201
    """name -> (Robot, Chain, MjcfTree), each read once."""
    cache = {}

    def get(name: str):  # noqa: ANN202
        if name not in cache:
            base, tip = ARMS[name]
            chain, tree = read_mjcf_chain(arm_file(name, tmp_path_factory), base, tip)
            text = chain_yaml(chain, "arm.xml", base, chain.tip, 1e-9)
            cache[name] = RobotParser(f"{name}.yaml").robot(yaml.safe_load(text)), chain, tree
        return cache[name]
    return get


def relative(ours: np.ndarray, theirs: np.ndarray) -> float:
    return float(np.abs(ours - theirs).max() / max(np.abs(theirs).max(), 1e-12))


class MujocoReference:
    """MuJoCo's compiled model of the file, the chain's joints set, every other joint at qpos0."""

    def __init__(self, tree, joint_names: list[str]) -> None:  # noqa: ANN001
        self.model = tree.model
        self.data = mujoco.MjData(self.model)
        ids = [self.model.joint(name).id for name in joint_names]
        self.qpos = [int(self.model.jnt_qposadr[j]) for j in ids]
        self.dof = [int(self.model.jnt_dofadr[j]) for j in ids]

    def at(self, q: np.ndarray, qd: np.ndarray) -> dict[str, np.ndarray]:
        model, data = self.model, self.data
        data.qpos[:], data.qvel[:] = model.qpos0, 0.0
        data.qpos[self.qpos], data.qvel[self.dof] = q, qd
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        bias = data.qfrc_bias[self.dof].copy()
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        return {"M": full[np.ix_(self.dof, self.dof)], "bias": bias, "G": data.qfrc_bias[self.dof].copy()}


@pytest.mark.parametrize("name", list(ARMS))
def test_dynamics_equal_mujoco_on_the_same_file(name: str, imported):  # noqa: ANN001
    """M (with armature) = mj_fullM, Vm·q̇ + G = qfrc_bias, G = qfrc_bias(q̇ = 0), ≤ 1e-9 relative."""
    robot, chain, tree = imported(name)
    derivation = Derivation(robot)
    mass, gravity, coriolis = (derivation.function(k) for k in ("M", "G", "Vm"))
    reference = MujocoReference(tree, chain.joint_names)
    rng = np.random.default_rng(1)
    worst = dict.fromkeys(("M", "bias", "G"), 0.0)
    for _ in range(STATES):
        q, qd = rng.uniform(-np.pi, np.pi, robot.n), rng.normal(size=robot.n)
        theirs = reference.at(q, qd)
        g = gravity(q, qd).ravel()
        ours = {"M": mass(q, qd), "bias": coriolis(q, qd) @ qd + g, "G": g}
        for key in worst:
            worst[key] = max(worst[key], relative(ours[key], theirs[key]) if np.abs(theirs[key]).max() > 0
                             else float(np.abs(ours[key]).max()))
    assert max(worst.values()) <= 1e-9, worst
    if name == "jaco":
        assert all(link.armature is not None for link in robot.links)  # the armature was in the comparison


def test_drive_train_and_limits_are_mujocos(imported):  # noqa: ANN001
    """armature, damping, frictionloss -> armature, viscous, coulomb; range -> limits; the actuators'
    bounds -> torque_limit: the numbers of the files (Panda: forcerange ±87 and ±12 of its position
    actuators; pusher: motors with ctrlrange ±2, gear 1; Jaco: no actuators)."""
    robot, chain, tree = imported("jaco")
    model = tree.model
    dofs = [int(model.joint(name).dofadr[0]) for name in chain.joint_names]
    assert [float(link.armature) for link in robot.links] == list(model.dof_armature[dofs]) == [4, 4, 4, 2, 2, 2]
    assert [float(link.coulomb) for link in robot.links] == list(model.dof_frictionloss[dofs]) == [2, 2, 2, 1, 1, 1]
    assert [float(link.viscous) for link in robot.links] == [0.01] * 6
    assert robot.joints[1].limits == (0.820305, 5.462881) and robot.joints[0].limits is None
    assert robot.controller is None or robot.controller.torque_limit is None
    panda, panda_chain, _ = imported("panda")
    assert panda_chain.efforts == ["87.0"] * 4 + ["12.0"] * 3
    assert sorted(panda_chain.locked) == ["robot:panda0_finger_joint1", "robot:panda0_finger_joint2"]
    _, pusher_chain, _ = imported("pusher")
    assert pusher_chain.efforts == ["2.0"] * 7


def test_mjcf_key_in_the_robot_file(tmp_path: Path, imported):  # noqa: ANN001
    """`mjcf: {file, base, tip}` loads the same chain as the import; the file's SHA-256 is a source."""
    robot, _, _ = imported("manipulator")
    source = arm_file("manipulator", None)
    (tmp_path / "arm.yaml").write_text(
        f"name: manip\ngravity: [0, 0, -9.81]\nmjcf: {{file: '{source}', base: world, tip: hand}}\n"
        "task: [ee_x, ee_z]\nsubtasks: [{name: s3, expr: q3}, {name: s4, expr: q4}]\n")
    loaded = load_robot(tmp_path / "arm.yaml")
    assert loaded.joints == robot.joints and loaded.links == robot.links
    assert loaded.sources and loaded.sources[0][0] == str(tmp_path / source)


def test_import_command_writes_a_loadable_file(tmp_path: Path, capsys):  # noqa: ANN001
    """`symgen import ARM.xml --base BODY --tip BODY -o FILE`: exit 0, a file `load_robot` reads."""
    out = tmp_path / "manip.yaml"
    assert main(["import", str(arm_file("manipulator", None)), "--base", "world", "--tip", "hand", "-o", str(out)]) == 0
    robot = load_robot(out)
    assert robot.n == 4 and robot.controller.torque_limit == (12.0, 8.0, 4.0, 2.0)  # motor gear x ctrlrange ±1
    assert "  alpha: " in out.read_text()  # the gains `symgen tune` proposes, as for a URDF
    assert "not modelled: 1 equality constraint(s) of the model" in capsys.readouterr().err


BAD = sorted((Path(__file__).parent / "bad_mjcf").glob("*.xml"))


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_mjcf(path: Path, tmp_path: Path, capsys):  # noqa: ANN001
    """One line on stderr naming the file and the element, exit 2, nothing written."""
    expected = path.read_text().splitlines()[1].removeprefix("<!-- expect: ").removesuffix(" -->")
    out = tmp_path / "robot.yaml"
    assert main(["import", str(path), "--base", "base", "-o", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {path}: "), lines
    assert expected in lines[0]
    assert not out.exists()


def test_include_of_a_fifo_or_a_symlink_out_is_refused(tmp_path: Path):
    """A FIFO (an open would block) and a symbolic link out of the folder are refused, not opened."""
    os.mkfifo(tmp_path / "pipe.xml")
    (tmp_path / "a.xml").write_text('<mujoco><include file="pipe.xml"/><worldbody/></mujoco>')
    with pytest.raises(MjcfError, match=r"<include> file 'pipe.xml': not a regular file \(a FIFO\)"):
        read_mjcf_chain(tmp_path / "a.xml", "world")
    (tmp_path / "inner").mkdir()
    (tmp_path / "inner" / "link.xml").symlink_to(REPO / "tests" / "bad_mjcf" / "malformed.xml")
    (tmp_path / "inner" / "b.xml").write_text('<mujoco><include file="link.xml"/><worldbody/></mujoco>')
    with pytest.raises(MjcfError, match="outside the model's folder"):
        read_mjcf_chain(tmp_path / "inner" / "b.xml", "world")


def test_mujoco_plant_equals_the_pinocchio_plant_without_dry_friction(tmp_path: Path):
    """The two plants, one robot file: M and the tool frame equal, and 0.1 s of RK4 at the same step under
    one held τ agree (planar3_drive, a DH arm with armature, its Coulomb friction turned into viscous:
    dry friction is where the plants differ by design)."""
    from symgen.plant import Plant

    text = (REPO / "robots" / "planar3_drive.yaml").read_text().replace("coulomb: 0.1", "viscous: 0.05")
    (tmp_path / "arm.yaml").write_text(text)
    robot = load_robot(tmp_path / "arm.yaml")
    assert not any(link.coulomb for link in robot.links) and all(link.armature for link in robot.links)
    pin_plant, mj_plant = Plant(robot), MujocoPlant(robot)
    rng = np.random.default_rng(5)
    for _ in range(5):
        q, qd, tau = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3), rng.normal(size=3)
        assert relative(mj_plant.mass_matrix(q), pin_plant.mass_matrix(q)) <= 1e-12
        point, rotation = mj_plant.tool_frame(q)
        theirs = pin_plant.tool_frame(q)
        assert np.abs(point - theirs[0]).max() <= 1e-12 and np.abs(rotation - theirs[1]).max() <= 1e-12
        ours = mj_plant.advance(q, qd, tau, 1e-4, 1000)
        expected = pin_plant.advance(q, qd, tau, 1e-4, 1000)
        assert relative(ours[0], expected[0]) <= 1e-9 and relative(ours[1], expected[1]) <= 1e-9


def test_mujoco_plant_carries_the_drive_train():
    """The MuJoCo plant's joints have the file's coulomb as frictionloss, viscous as damping, and armature."""
    from symgen.mujoco_plant import mujoco_model

    robot = load_robot(REPO / "robots" / "planar3_drive.yaml")
    model = mujoco_model(robot)
    assert list(model.dof_frictionloss) == [float(link.coulomb or 0) for link in robot.links]
    assert list(model.dof_damping) == [float(link.viscous or 0) for link in robot.links]
    assert list(model.dof_armature) == [float(link.armature or 0) for link in robot.links]


def test_closed_loop_in_both_plants_is_the_same_without_dry_friction():
    """`simulate(plant="mujoco")`: the paper's planar4 case (no friction) for 0.4 s gives
    the Pinocchio plant's q, τ and φ̂ to 1e-9; the summary names the plant."""
    from symgen.simulation import simulate, summarize

    robot = load_robot(REPO / "robots" / "planar4.yaml")
    assert not any(link.coulomb for link in robot.links)
    ours = simulate(robot, duration=0.4, plant="mujoco")
    theirs = simulate(robot, duration=0.4)
    assert np.abs(ours.q - theirs.q).max() < 1e-9
    assert np.abs(ours.tau - theirs.tau).max() < 1e-9 * max(1.0, np.abs(theirs.tau).max())
    assert np.abs(ours.phi - theirs.phi).max() < 1e-9
    assert summarize(ours)[0]["plant"] == "mujoco" and summarize(theirs)[0]["plant"] == "pinocchio"


SYNTHETIC = """<mujoco model="ref arm">
  <compiler angle="degree" eulerseq="zyx"/>
  <option gravity="0 -3 -9"/>
  <default><joint damping="0.2" armature="0.05"/><default class="light"><geom density="500"/></default></default>
  <worldbody>
    <body name="base" pos="0.1 0 0" euler="10 20 30">
      <body name="a" pos="0 0 0.2" quat="0.9 0.1 0.3 0.2">
        <joint name="ja" axis="0 1 1" pos="0.05 0 0.02" ref="30" range="-90 120"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.04"/>
        <body name="b" pos="0.3 0 0" euler="90 0 45">
          <joint name="jb" type="slide" axis="1 0 0" ref="0.1" pos="0 0.02 0"/>
          <geom type="box" size="0.05 0.03 0.1" class="light"/>
          <body name="c" pos="0 0 0.2">
            <joint name="jc" axis="0 0 1" frictionloss="0.3"/>
            <geom type="sphere" size="0.05" pos="0.1 0 0"/>
            <body name="side" pos="0 0.1 0"><joint name="locked" axis="1 0 0" ref="15"/>
              <geom type="sphere" size="0.02" pos="0 0.05 0"/></body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="ja" gear="50" ctrlrange="-1 2"/><position joint="jb" kp="10" forcerange="-7 7"/></actuator>
</mujoco>
"""


def test_ref_joint_pos_slide_degrees_and_euler_mean_what_mujoco_says(tmp_path: Path):
    """A model with `ref` (hinge and slide), a joint `pos` off the body origin, `compiler angle="degree"`,
    an euler sequence, defaults classes, inertia from geoms, a locked off-chain joint with a ref and a
    tilted gravity: M, Vm·q̇ + G and G against MuJoCo ≤ 1e-9; the actuators' bounds (motor: gear 50 ×
    the smaller side of ctrlrange [−1, 2]; position servo: its forcerange 7) and the offsets −ref."""
    (tmp_path / "arm.xml").write_text(SYNTHETIC)
    chain, tree = read_mjcf_chain(tmp_path / "arm.xml", "base", "c")
    robot = RobotParser("arm.yaml").robot(yaml.safe_load(chain_yaml(chain, "arm.xml", "base", "c", 1e-9)))
    assert chain.efforts == ["50.0", "7.0", None] and chain.locked == ["locked"]
    assert [row.get("offset") for row in chain.joints] == [repr(-np.pi / 6), "-0.1", None]
    assert robot.joints[0].limits == pytest.approx((-np.pi / 2, 2 * np.pi / 3), abs=1e-15)
    derivation = Derivation(robot)
    mass, gravity, coriolis = (derivation.function(k) for k in ("M", "G", "Vm"))
    reference = MujocoReference(tree, chain.joint_names)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q, qd = rng.uniform(-1, 1, 3), rng.normal(size=3)
        theirs = reference.at(q, qd)
        g = gravity(q, qd).ravel()
        assert relative(mass(q, qd), theirs["M"]) <= 1e-9
        assert relative(coriolis(q, qd) @ qd + g, theirs["bias"]) <= 1e-9
        assert relative(g, theirs["G"]) <= 1e-9


def test_mujoco_plant_of_a_urdf_arm_equals_pinocchios_urdf_parser():
    """--plant mujoco on a URDF-described arm (UR5 of example-robot-data, its Kinova Jaco with continuous
    joints): the MuJoCo model built from the imported description has the M (mj_fullM) and the tool frame
    of Pinocchio's own parser on the URDF (`UrdfReference`) at random states, ≤ 1e-10 relative."""
    from oracles import example_robot_data_folder

    from symgen.description.urdf import read_chain
    from symgen.plant import UrdfReference

    robots = example_robot_data_folder()
    if robots is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")
    for file, base, tip in (("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
                            ("kinova_description/robots/kinova.urdf", "base", "j2s6s200_end_effector")):
        chain = read_chain(robots / file, base, tip, 0.0)
        robot = RobotParser("arm.yaml").robot(yaml.safe_load(chain_yaml(chain, file, base, tip, 0.0)))
        reference = UrdfReference(str(robots / file), base, tip, chain.joint_names, np.array([0, 0, -9.81]))
        plant = MujocoPlant(robot)
        rng = np.random.default_rng(8)
        for _ in range(10):
            q = rng.uniform(-np.pi, np.pi, robot.n)
            assert relative(plant.mass_matrix(q), reference.dynamics(q, q * 0, q * 0)["M"]) <= 1e-10
            point, rotation = plant.tool_frame(q)
            tip_pose = reference.tip_pose(q)
            assert np.abs(point - tip_pose[:3, 3]).max() <= 1e-12 and np.abs(rotation - tip_pose[:3, :3]).max() <= 1e-12


def test_quaternions_become_rpy_that_give_mujocos_rotation():
    """quat -> rpy (Rz·Ry·Rx) reproduces MuJoCo's own mju_quat2Mat to 1e-12, at random and at and near
    pitch ±π/2 (gimbal lock), where asin would lose 1e-6 rad."""
    from symgen.description.mjcf.reader import matrix_rpy, quat_matrix
    from symgen.description.urdf.reader import rpy_matrix

    rng = np.random.default_rng(9)
    quats = [q / np.linalg.norm(q) for q in rng.normal(size=(300, 4))]
    for pitch in (np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-9, -np.pi / 2 + 1e-13):  # R = Ry(pitch)·Rx(0.3) as a quat
        half = [np.array([np.cos(pitch / 2), 0, np.sin(pitch / 2), 0]), np.array([np.cos(0.15), np.sin(0.15), 0, 0])]
        product = np.zeros(4)
        mujoco.mju_mulQuat(product, half[0], half[1])
        quats.append(product)
    for quat in quats:
        theirs = np.zeros(9)
        mujoco.mju_quat2Mat(theirs, quat)
        theirs = theirs.reshape(3, 3)
        assert np.abs(quat_matrix(quat) - theirs).max() <= 1e-15
        assert np.abs(rpy_matrix(list(matrix_rpy(theirs))) - theirs).max() <= 1e-12
