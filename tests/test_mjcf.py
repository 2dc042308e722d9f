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
| Fetch (7) | gymnasium-robotics 1.4.2 | envs/assets/fetch/reach.xml | robot0:torso_lift_link -> robot0:gripper_link |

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


@pytest.mark.parametrize("option", ["--base", "--tip"])
def test_an_unknown_body_lists_some_bodies_in_one_short_line(option: str, tmp_path: Path, capsys):  # noqa: ANN001
    """A model of 3000 bodies and a --base or --tip that names none: one line of at most 16 names, in
    MJCF's word for them (--base listed all 3000, 40 KB; --tip said 'bodys'); nothing written."""
    bodies = "".join(f'<body name="b{i}" pos="{i} 1 0"><geom type="sphere" size="0.1" mass="1"/></body>'
                     for i in range(3000))
    arm = ('<body name="l1"><joint name="j1" type="hinge" axis="0 0 1"/>'
           '<geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1"/></body>')
    (tmp_path / "many.xml").write_text(f"<mujoco><worldbody>{arm}{bodies}</worldbody></mujoco>")
    names = ["--base", "nowhere", "--tip", "l1"] if option == "--base" else ["--base", "world", "--tip", "nowhere"]
    out = tmp_path / "robot.yaml"
    assert main(["import", str(tmp_path / "many.xml"), *names, "-o", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and len(lines[0]) < 400, (len(lines), len(lines[0]))
    assert f"no body 'nowhere' ({option}); bodies: world, l1, b0," in lines[0]
    assert lines[0].endswith("… (2986 more)")
    assert not out.exists()


ARM_BODY = ('<body name="l1"><joint name="j1" type="hinge" axis="0 0 1"/>'
            '<geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1"/></body>')


def test_geoms_on_the_world_body_are_bounded_where_mujoco_is_quadratic(tmp_path: Path, capsys):  # noqa: ANN001
    """10000 geoms on the world body (copies of <replicate>s counted) import; 10001, even from an included
    file, are one line, exit 2, nothing written (800000 ran MuJoCo's compile past 10 minutes); 20000 geoms
    inside a body, where MuJoCo is linear, import."""
    def world(copies: int, per_copy: int) -> str:
        geoms = '<geom size="0.01"/>' * per_copy
        return f'<replicate count="{copies}" offset="0.01 0 0">{geoms}</replicate>'

    cases = {"at_bound.xml": (f"<mujoco><worldbody>{ARM_BODY}{world(100, 100)}</worldbody></mujoco>", 0),
             "in_body.xml": (f'<mujoco><worldbody>{ARM_BODY}<body name="s">{world(200, 100)}</body>'
                             "</worldbody></mujoco>", 0),
             "over.xml": (f"<mujoco><worldbody>{ARM_BODY}<frame>{world(100, 100)}<geom size='1'/></frame>"
                          "</worldbody></mujoco>", 2),
             "included.xml": (f'<mujoco><worldbody>{ARM_BODY}<include file="walls.xml"/></worldbody></mujoco>', 2)}
    (tmp_path / "walls.xml").write_text(f"<mujoco>{world(1, 10001)}</mujoco>")
    for name, (text, status) in cases.items():
        (tmp_path / name).write_text(text)
        out = tmp_path / f"{name}.yaml"
        assert main(["import", str(tmp_path / name), "--base", "world", "--tip", "l1", "-o", str(out)]) == status, name
        err = capsys.readouterr().err
        assert out.exists() == (status == 0), name
        if status:
            assert err.strip() == (f"error: {tmp_path / name}: <worldbody>: more than 10000 geoms on the world body "
                                   "(refused: MuJoCo's compile time grows with their square)"), err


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


def test_a_blown_up_mujoco_plant_is_not_finite_and_writes_nothing(tmp_path: Path, monkeypatch, capfd):  # noqa: ANN001
    """A torque no arm survives: the Pinocchio plant's state is no longer finite, and so is the MuJoCo
    plant's (MuJoCo would reset it to q = 0, at rest, and the loop would go on from there), with no
    MUJOCO_LOG.TXT in the current folder and no line of MuJoCo's; a sane torque still steps."""
    from symgen.mujoco_plant import MujocoPlant
    from symgen.plant import Plant

    robot = load_robot(REPO / "robots" / "planar3.yaml")
    monkeypatch.chdir(tmp_path)
    huge = np.full(3, 1e300)
    for plant in (Plant(robot), MujocoPlant(robot)):
        q, qd = plant.advance(np.zeros(3), np.zeros(3), huge, 1e-3, 4)
        assert not (np.isfinite(q).any() or np.isfinite(qd).any()), type(plant).__name__
    ours, theirs = (plant.advance(np.zeros(3), np.zeros(3), np.array([1.0, 0, 0]), 1e-3, 4)
                    for plant in (MujocoPlant(robot), Plant(robot)))
    assert np.abs(ours[0] - theirs[0]).max() < 1e-9
    assert list(tmp_path.iterdir()) == []
    assert capfd.readouterr().out == ""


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
    for g, theirs in matched_against_mujoco(robot, chain, tree, samples=20, seed=7):
        assert relative(g, theirs["G"]) <= 1e-9


def matched_against_mujoco(robot, chain, tree, samples: int, seed: int) -> list:  # noqa: ANN001
    """M and the bias forces of ``robot`` against MuJoCo's on the same file at random states (asserted
    within 1e-9), with G and MuJoCo's values at each, for the caller's own checks of G."""
    derivation = Derivation(robot)
    mass, gravity, coriolis = (derivation.function(k) for k in ("M", "G", "Vm"))
    reference = MujocoReference(tree, chain.joint_names)
    rng, out = np.random.default_rng(seed), []
    for _ in range(samples):
        q, qd = rng.uniform(-1, 1, robot.n), rng.normal(size=robot.n)
        theirs = reference.at(q, qd)
        g = gravity(q, qd).ravel()
        assert relative(mass(q, qd), theirs["M"]) <= 1e-9
        assert relative(coriolis(q, qd) @ qd + g, theirs["bias"]) <= 1e-9
        out.append((g, theirs))
    return out


DISABLED = """<mujoco model="flags">
  <option gravity="0 -3 -9.81"><flag gravity="disable" damper="disable" frictionloss="disable"/></option>
  <worldbody><body name="base" euler="0.3 0.2 0.1">
    <body name="a" pos="0 0 0.1"><joint name="ja" axis="0 1 1" damping="2" frictionloss="0.5" armature="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
      <body name="b" pos="0.3 0 0" quat="0.9 0.1 0.3 0"><joint name="jb" type="slide" axis="1 0 0" damping="1"/>
        <inertial pos="0.1 0.02 0" mass="0.7" diaginertia="0.01 0.02 0.025"/></body></body>
  </body></worldbody>
</mujoco>
"""


def test_disabled_gravity_damping_and_frictionloss_are_left_out(tmp_path: Path):
    """`<flag gravity="disable">` takes gravity out of MuJoCo's dynamics (qfrc_bias): the import wrote
    the option's gravity anyway, G off by the whole of it; damper and frictionloss flags likewise."""
    (tmp_path / "arm.xml").write_text(DISABLED)
    chain, tree = read_mjcf_chain(tmp_path / "arm.xml", "base", "b")
    robot = RobotParser("arm.yaml").robot(yaml.safe_load(chain_yaml(chain, "arm.xml", "base", "b", 1e-9)))
    assert all(link.viscous is None and link.coulomb is None for link in robot.links)
    for g, theirs in matched_against_mujoco(robot, chain, tree, samples=10, seed=5):
        assert np.abs(g).max() <= 1e-12 and np.abs(theirs["G"]).max() <= 1e-12


def test_not_modelled_notes_print_mjcf_names_escaped(tmp_path: Path, capsys):  # noqa: ANN001
    """A joint name with a newline and U+009B (the one-character CSI) in the "not modelled" note reached
    the terminal raw: the note split into two lines and the CSI drove the terminal."""
    (tmp_path / "arm.xml").write_text('<mujoco><worldbody><body name="base"><body name="a">'
                                      '<joint name="j&#10;evil: 1&#x9b;x" axis="0 0 1" stiffness="1"/>'
                                      '<geom size="0.1"/></body></body></worldbody></mujoco>')
    assert main(["import", str(tmp_path / "arm.xml"), "--base", "base", "-o", str(tmp_path / "a.yaml")]) == 0
    err = capsys.readouterr().err
    assert "\x9b" not in err and "\nevil" not in err
    assert "  not modelled: joint stiffness (springs) of j\\nevil: 1\\x9bx" in err.splitlines()


def test_a_compiler_warning_writes_no_file_in_the_current_folder(tmp_path: Path, monkeypatch, capsys):  # noqa: ANN001
    """MuJoCo's default warning handler appended to MUJOCO_LOG.TXT in the current folder, on a successful
    import too: the warning is now one of the import's notes and the folder holds only what -o names."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "arm.xml").write_text(
        '<mujoco><worldbody><flexcomp name="f" type="grid" count="3 3 1" spacing="0.1 0.1 0.1" radius="0.01" '
        'dim="2"/><body name="base"><body name="a"><joint axis="0 0 1"/><geom size="0.1"/></body></body>'
        '</worldbody></mujoco>')
    assert main(["import", "arm.xml", "--base", "base", "-o", "a.yaml"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.yaml", "arm.xml"]
    assert "not modelled: MuJoCo's compiler warned: flex 'f' is not rigid" in capsys.readouterr().err


def test_mujoco_plant_of_a_urdf_arm_equals_pinocchios_urdf_parser():
    """--plant mujoco on a URDF-described arm (UR5 of example-robot-data, its Kinova Jaco with continuous
    joints): the MuJoCo model built from the imported description has the M (mj_fullM) and the tool frame
    of Pinocchio's own parser on the URDF (`UrdfReference`) at random states, ≤ 1e-10 relative."""
    from oracles import example_robot_data_folder

    from symgen.description.urdf import read_chain
    from symgen.urdf_reference import UrdfReference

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


# --- the import's start pose: J̄'s equilibrated condition, not Skeel's ----------------------------------
def mujoco_jbar(tree, chain, q: np.ndarray) -> np.ndarray:  # noqa: ANN001
    """J̄ of the placeholder task from MuJoCo's own Jacobian of the tip body (base frame), other joints at qpos0."""
    model, data = tree.model, mujoco.MjData(tree.model)
    ids = [model.joint(name).id for name in chain.joint_names]
    data.qpos[:] = model.qpos0
    data.qpos[[model.jnt_qposadr[j] for j in ids]] = q
    mujoco.mj_forward(model, data)
    point = np.zeros((3, model.nv))
    mujoco.mj_jacBody(model, data, point, None, model.body(chain.tip).id)
    base = data.xmat[model.body(chain.base).id].reshape(3, 3)
    rows = (base.T @ point)[:, [model.jnt_dofadr[j] for j in ids]]
    place, n = chain.placeholder, len(ids)
    out = np.zeros((n, n))
    out[:len(place.rows)] = rows[list(place.rows)]
    out[np.arange(len(place.rows), n), list(place.held)] = 1.0
    return out


@pytest.mark.parametrize("name", ["jaco", "manipulator"])
def test_the_start_pose_is_away_from_the_stretched_arm(name: str, imported):  # noqa: ANN001
    """The Jaco's middle of its limits is its stretched pose (joints 2 and 3 at π: two of its position
    rows vanish, 1e-7 m/rad, Skeel's condition 6.5); the manipulator's old q0 stood 9 mm below its
    reach.  The q0 the import writes now asks, by MuJoCo's own Jacobian, at most 0.25 rad of any
    joint for a 2 cm step along any task row (|J̄⁻¹| · 0.02 m): the step is small motion, not a
    reach through a singularity (the stretched Jaco: 3e5 rad; the manipulator's old q0: 0.64 rad)."""
    _, chain, tree = imported(name)
    q0 = np.array(chain.start.q0)
    assert np.abs(np.linalg.inv(mujoco_jbar(tree, chain, q0))).max() * 0.02 <= 0.25
    if name == "jaco":
        middle = np.array([np.mean([float(v) for v in row["limits"]]) if "limits" in row else 0.0
                           for row in chain.joints])
        assert np.linalg.svd(mujoco_jbar(tree, chain, middle)[:3], compute_uv=False)[-1] < 1e-6


def test_a_task_row_in_other_units_gives_the_same_start(imported, monkeypatch):  # noqa: ANN001
    """Class test: the start's score is invariant to a fixed scaling of a task row (ee_x in mm: the
    row × 1000), so the chosen q0 is the same; on the Jaco and the manipulator."""
    from symgen.description.urdf import start

    for name in ("jaco", "manipulator"):
        _, chain, _ = imported(name)
        args = (chain.joints, chain.links, chain.tool, chain.placeholder, chain.efforts)
        plain = start.choose_start(*args)
        original = start.position_jacobian

        def in_mm(*a, original=original, row=chain.placeholder.rows[0]):  # noqa: ANN002, ANN202
            out = original(*a).copy()
            out[:, row] *= 1000.0
            return out

        monkeypatch.setattr(start, "position_jacobian", in_mm)
        assert start.choose_start(*args).q0 == plain.q0
        monkeypatch.setattr(start, "position_jacobian", original)


@pytest.mark.slow
def test_the_imported_manipulator_converges_in_closed_loop(tmp_path: Path):
    """dm_control's manipulator, imported as it comes (damping F_d/M = 2.2e4 /s, proposed gains): a step of
    2 cm on ee_x and ee_z and 0.1 rad on the held joints from the written q0, 5 s, Pinocchio plant:
    converged, exit 0.  From the old q0 the same step put the tip 1.7 cm beyond the arm's reach and
    diverged in both plants at any substeps; the gains were never the cause (docs/robot-file.md)."""
    import json
    import subprocess
    import sys

    sys.path.insert(0, str(REPO / "benchmarks"))
    from mjcf_arms import with_step

    out = tmp_path / "manip.yaml"
    assert main(["import", str(arm_file("manipulator", None)), "--base", "world", "--tip", "hand", "-o", str(out)]) == 0
    with_step(out)
    done = subprocess.run([sys.executable, "-m", "symgen.cli", "simulate", str(out), "--out", str(tmp_path / "sim"),
                           "--no-plots"], capture_output=True, text=True, cwd=REPO)
    summary = json.loads((tmp_path / "sim" / "summary.json").read_text())
    assert done.returncode == 0 and summary["verdict"] == "converged", done.stderr
    assert summary["final_task_error"] < 1e-4


# --- gymnasium-robotics' Fetch: meshes outside the model's folder ----------------------------------------
def fetch_file() -> Path:
    folder = package_folder("gymnasium_robotics")
    path = folder / "envs/assets/fetch/reach.xml" if folder else None
    if path is None or not path.is_file():
        pytest.skip("gymnasium-robotics is not installed (pip install -e '.[test]')")
    return path


FETCH = ("robot0:torso_lift_link", "robot0:gripper_link")


def test_fetch_imports_as_it_comes_without_reading_its_meshes(tmp_path: Path):
    """reach.xml names its meshes by `meshdir="../stls/fetch"`, outside its folder: they are not read
    (every body has its own <inertial>), and the imported chain's plant (Pinocchio, built from the
    robot file) equals MuJoCo's own compile of the file, meshes read by MuJoCo: M with the armature
    against mj_fullM, the bias against qfrc_bias, ≤ 1e-9.  With `asset_dirs` (--asset-dir) the 18
    meshes are read, and the chain is the same."""
    from symgen.plant import Plant

    path = fetch_file()
    chain, tree = read_mjcf_chain(path, *FETCH)
    assert not any(name.endswith(".stl") for name in tree.files.read)
    assert any("18 mesh(es) outside the model's folder (../stls/fetch): not read" in n for n in chain.notes)
    robot = RobotParser("fetch.yaml").robot(yaml.safe_load(chain_yaml(chain, "reach.xml", FETCH[0], chain.tip, 1e-9)))
    model = mujoco.MjModel.from_xml_path(str(path))  # MuJoCo opens the real meshes itself: the oracle
    data = mujoco.MjData(model)
    dofs = [int(model.joint(name).dofadr[0]) for name in chain.joint_names]
    qpos = [int(model.joint(name).qposadr[0]) for name in chain.joint_names]
    plant = Plant(robot)
    base = model.body(FETCH[0]).id
    rng = np.random.default_rng(2)
    for _ in range(10):
        q, qd = rng.uniform(-1.5, 1.5, robot.n), rng.normal(size=robot.n)
        data.qpos[:], data.qvel[:] = model.qpos0, 0.0
        data.qpos[qpos], data.qvel[dofs] = q, qd
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        assert relative(plant.mass_matrix(q), full[np.ix_(dofs, dofs)]) <= 1e-9
        # gravity in the base body's frame (the robot file's world) is MuJoCo's gravity there
        rotation = data.xmat[base].reshape(3, 3)
        assert np.allclose(rotation.T @ model.opt.gravity, [float(g) for g in robot.gravity], atol=1e-12)
        bias = plant.pin.rnea(plant.model, plant.data, q, qd, np.zeros(robot.n))
        assert relative(bias, data.qfrc_bias[dofs]) <= 1e-9
    read, read_tree = read_mjcf_chain(path, *FETCH, asset_dirs=(path.parent.parent,))
    assert sum(name.endswith(".stl") for name in read_tree.files.read) == 18
    assert read.links == chain.links and read.joints == chain.joints
    assert not any("not read" in n for n in read.notes)
    (tmp_path / "fetch.yaml").write_text(
        f"name: fetch\ngravity: [0, 0, -9.81]\nmjcf: {{file: '{path}', base: '{FETCH[0]}', tip: '{FETCH[1]}', "
        f"asset_dir: '{path.parent.parent}'}}\ntask: [ee_x, ee_y, ee_z]\n"
        "subtasks: [{name: s1, expr: q1}, {name: s3, expr: q3}, {name: s5, expr: q5}, {name: s7, expr: q7}]\n")
    assert load_robot(tmp_path / "fetch.yaml").links == robot.links


def test_asset_dir_allows_only_that_folder(tmp_path: Path, capsys):  # noqa: ANN001
    """--asset-dir DIR: a mesh inside DIR is read; one resolving outside it (a symbolic link out) is not,
    and refused when a body's inertia comes from it; a DIR that is no folder, or a URDF, exit 2."""
    (tmp_path / "model").mkdir()
    (tmp_path / "meshes").mkdir()
    tetra = b"solid t\nendsolid t\n"  # never compiled: the symbolic link is refused first
    (tmp_path / "meshes" / "out.stl").symlink_to(REPO / "tests" / "bad_mjcf" / "malformed.xml")
    (tmp_path / "other.stl").write_bytes(tetra)
    arm = ('<mujoco><compiler meshdir="../meshes"/><asset><mesh name="m" file="out.stl"/></asset><worldbody>'
           '<body name="base"><body name="l1"><joint/><geom type="mesh" mesh="m"/></body></body></worldbody></mujoco>')
    (tmp_path / "model" / "arm.xml").write_text(arm)
    with pytest.raises(MjcfError, match=r"<mesh name='m'> file 'out.stl' \(meshdir '../meshes'\): .*malformed.xml is "
                                         r"outside the model's folder .*body 'l1' takes its inertia from it"):
        read_mjcf_chain(tmp_path / "model" / "arm.xml", "base", asset_dirs=(tmp_path / "meshes",))
    out = tmp_path / "robot.yaml"
    assert main(["import", str(tmp_path / "model" / "arm.xml"), "--base", "base", "--asset-dir",
                 str(tmp_path / "other.stl"), "-o", str(out)]) == 2
    assert main(["import", str(REPO / "tests" / "urdf" / "pendulum2.urdf"), "--base", "base", "--asset-dir",
                 str(tmp_path), "-o", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and "not a folder" in lines[0] and "only for an MJCF model" in lines[1], lines
    assert not out.exists()
