"""The sampled-data conditions of the step (symgen.gains, docs/gains.md): the linear map against one
period of the generated step and the Pinocchio plant, the bound against closed-loop runs, check's
finding, generate's warning, and `symgen tune` (its file, its refusals, its gains in closed loop)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from ccode import REPO_ROOT
from closed_loop import closed_loop

import symgen
from symgen.checks import check_robot
from symgen.derivation import Derivation
from symgen.gains import (
    LinearMap,
    RegressorEvaluator,
    best_conditioned,
    cos_pitch,
    margins,
    pose_models,
    propose,
    sample_configurations,
    tuned_text,
    usable_poses,
)
from symgen.simulation.loop import set_field

ROBOTS = REPO_ROOT / "robots"


def robot_and_derivation(name: str):
    robot = symgen.load_robot(ROBOTS / f"{name}.yaml")
    return robot, Derivation(robot)


@pytest.mark.parametrize("name", ["panda", "planar4"])
def test_linear_map_is_one_period_of_the_step_and_the_plant(name):
    """T z against finite differences of one step of the generated C and the Pinocchio plant, at a
    held pose with φ̂ = φ (an equilibrium), perturbed in δq, v and (panda: gravity) φ̂."""
    from symgen.plant import Plant
    from symgen.simulation.analysis import task_values
    from symgen.simulation.controllers import load_controller

    robot, derivation = robot_and_derivation(name)
    ev = RegressorEvaluator(derivation)
    q_star = usable_poses(derivation, sample_configurations(robot, 20, 3))[0]
    models = pose_models(derivation, q_star[None], {"nominal": ev.nominal}, ev)
    settings = derivation.controller
    gains = {"alpha": settings.alpha * 3, "Kr": settings.Kr * 2, "Gamma": settings.Gamma + 0.5}
    matrix = LinearMap.build(models, settings.dt).matrices(gains["alpha"], gains["Kr"], gains["Gamma"])[0]
    n = robot.n
    rng = np.random.default_rng(1)
    eps = 1e-6
    dq, v = eps * rng.standard_normal(n), eps * rng.standard_normal(n)
    y_g = models.YG[0]
    h = (y_g * gains["Gamma"]) @ y_g.T
    dphi = eps * gains["Gamma"] * (y_g.T @ rng.standard_normal(n))  # w = Y_G δφ̂ in the range of H
    w = y_g @ dphi
    predicted = matrix @ np.concatenate([dq, v, w])

    module = load_controller("c", REPO_ROOT / "generated" / name, name)
    plant = Plant(robot)
    state = module.init()
    for key, value in gains.items():
        set_field(state, key, value)
    set_field(state, "phi", ev.nominal + dphi)
    xd = task_values(robot, plant, q_star[None])[0]
    zeros = np.zeros(n)
    status, tau = module.step(state, q_star + dq, v, xd, zeros, zeros)
    assert status == module.OK
    q1, v1 = plant.advance(q_star + dq, v, np.asarray(tau), settings.dt / 20, 20)
    w1 = y_g @ (np.array(state.phi) - ev.nominal)
    measured = np.concatenate([q1 - q_star, v1, w1])
    scale = np.abs(predicted).max()
    assert np.abs(measured - predicted).max() <= 1e-4 * scale, (measured, predicted)
    if np.abs(h).max() > 0:
        assert np.abs(w1 - w).max() > 1e-3 * np.abs(w).max()  # the adaptation moved w: the test reads it


def _held_pose_runs(name: str, gain: str, steps: int):
    """Closed loop at the pose that limits ``gain``, with the gain at 0.9× and 1.1× its bound."""
    robot, derivation = robot_and_derivation(name)
    ev = RegressorEvaluator(derivation)
    configurations = usable_poses(derivation, sample_configurations(robot, 200, 0))
    report = margins(derivation, configurations=configurations, estimates={"nominal": ev.nominal})
    margin = report.margins[gain]
    assert 0 < margin.factor < math.inf
    q_star = np.array(margin.worst_q)
    base = {"alpha": derivation.controller.alpha, "Kr": derivation.controller.Kr, "Gamma": derivation.controller.Gamma}
    out = {}
    rng = np.random.default_rng(0)
    kick = 1e-5 * rng.standard_normal(robot.n)
    for label, factor in (("inside", 0.9), ("outside", 1.1)):
        gains = dict(base)
        gains[gain] = base[gain] * margin.factor * factor
        run = closed_loop(robot, steps, q_star + kick, gains, phi=ev.nominal, hold=q_star)
        out[label] = run.deviation(q_star) if run.finite else None
    return out


@pytest.mark.parametrize("name, gain, steps", [("planar3", "Kr", 400), ("planar4", "Kr", 400),
                                                ("scara", "Kr", 400)])
def test_the_bound_holds_inside_and_fails_outside(name, gain, steps):
    _judge(_held_pose_runs(name, gain, steps))


def _judge(runs: dict) -> None:
    """Inside: bounded (within 10× the kick); outside: grown 10⁴× or blown up."""
    inside, outside = runs["inside"], runs["outside"]
    assert inside is not None and inside.max() < 10 * inside[0]
    assert outside is None or outside[-1] > 1e4 * outside[0]


@pytest.mark.slow
def test_the_bound_on_panda():
    _judge(_held_pose_runs("panda", "Kr", 600))


def test_check_fails_the_paper_gains_on_planar3_paper_with_one_line():
    """planar3_paper.yaml, the paper's case, keeps the printed Sec. 6 gains: check names K_r."""
    robot, derivation = robot_and_derivation("planar3_paper")
    finding = next(f for f in check_robot(robot, samples=200, derivation=derivation) if f.check == "sampled_data")
    assert finding.status == "fail"
    assert "\n" not in finding.message and finding.message.startswith("K_r = [54, 49.5, 45] is unstable")
    assert "q = [" in finding.message and finding.data["margins"]["Kr"]["status"] == "fail"


def test_check_warns_on_a_thin_margin_and_the_cli_exits_1_on_a_failure(tmp_path):
    robot, derivation = robot_and_derivation("planar3_drive")
    finding = next(f for f in check_robot(robot, samples=200, derivation=derivation) if f.check == "sampled_data")
    assert finding.status == "warn" and "K_r" in finding.message
    result = subprocess.run([sys.executable, "-m", "symgen.cli", "check", str(ROBOTS / "planar3_paper.yaml"),
                             "--samples", "100"], capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 1
    lines = [line for line in result.stdout.splitlines() if "sampled_data" in line]
    assert len(lines) == 1 and "FAIL" in lines[0] and "K_r" in lines[0]


def test_generate_warns_exactly_where_the_full_margins_fail():
    """`failing_margins` (generate's warning: one spectral radius per pose, bisections only on a failure)
    against the full `margins` report: the same report where the gains fail (planar3_paper's printed
    gains), None where they only warn (planar3_drive) or pass (planar4)."""
    from symgen.gains.margins import failing_margins

    for name, status in (("planar3_paper", "fail"), ("planar3_drive", "warn"), ("planar4", "pass")):
        _, derivation = robot_and_derivation(name)
        full, shortcut = margins(derivation), failing_margins(derivation)
        assert full.status == status
        if status == "fail":
            assert shortcut is not None and shortcut.worst().line(shortcut.dt) == full.worst().line(full.dt)
        else:
            assert shortcut is None


def test_generate_cli_prints_the_warning_computed_while_compiling(tmp_path, capsys: pytest.CaptureFixture[str]):
    """`symgen generate` runs the margin test while gcc compiles and prints its one warning line after the
    files are written: the full `margins` report's worst line for planar3_paper, nothing for planar4."""
    from symgen.cli import main

    for name, warns in (("planar3_paper", True), ("planar4", False)):
        capsys.readouterr()
        assert main(["generate", str(ROBOTS / f"{name}.yaml"), "-o", str(tmp_path / name), "--lang", "c"]) == 0
        assert (tmp_path / name / f"{name}.c").is_file()
        lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning:")]
        if warns:
            full = margins(robot_and_derivation(name)[1])
            assert lines == [f"warning: {full.worst().line(full.dt)} (symgen check fails; symgen tune proposes "
                             "gains)"]
        else:
            assert lines == []


def test_tuned_text_changes_only_the_gain_lines():
    text = ("# head comment\nname: x\ncontroller:\n  dt: 0.001   # rate\n  alpha:\n    - 1\n    - 2\n"
            "  Kr: [3, 4]  # old\n  # keep me\nsimulation:\n  q0: [0, 0]\n")
    out = tuned_text(text, {"alpha": "1.5", "Kr": "[2.0, 3.0]", "Gamma": "0.01"})
    assert out == ("# head comment\nname: x\ncontroller:\n  Gamma: 0.01\n  dt: 0.001   # rate\n  alpha: 1.5\n"
                   "  Kr: [2.0, 3.0]\n  # keep me\nsimulation:\n  q0: [0, 0]\n")
    assert tuned_text("name: x\n", {"alpha": "1.0"}) == "name: x\ncontroller:\n  alpha: 1.0\n"
    with pytest.raises(ValueError):
        tuned_text("name: x\n", {"alpha": "1; rm"})


def test_tune_cli_writes_a_new_file_and_refuses_the_input_and_an_existing_output(tmp_path):
    source = tmp_path / "planar3_paper.yaml"
    source.write_text((ROBOTS / "planar3_paper.yaml").read_text())
    out = tmp_path / "tuned.yaml"
    cli = [sys.executable, "-m", "symgen.cli", "tune", str(source)]
    assert subprocess.run([*cli, "-o", str(source)], capture_output=True, cwd=tmp_path).returncode == 2
    done = subprocess.run([*cli, "-o", str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert source.read_text() == (ROBOTS / "planar3_paper.yaml").read_text()
    before, after = source.read_text().splitlines(), out.read_text().splitlines()
    changed = [b for b, a in zip(before, after, strict=True) if a != b]
    assert len(changed) == 3 and all(line.split(":")[0].strip() in ("alpha", "Kr", "Gamma") for line in changed)
    again = subprocess.run([*cli, "-o", str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert again.returncode == 2 and again.stderr.count("\n") == 1
    assert subprocess.run([*cli, "-o", str(out), "--force"], capture_output=True, cwd=tmp_path).returncode == 0
    missing = subprocess.run([*cli, "-o", str(tmp_path / "no" / "x.yaml")], capture_output=True, text=True)
    assert missing.returncode == 3 and missing.stderr.count("\n") == 1
    tuned = symgen.load_robot(out)
    finding = next(f for f in check_robot(tuned, samples=200) if f.check == "sampled_data")
    assert finding.status == "pass"


@pytest.mark.parametrize("name", ["planar3", "planar3_paper", "planar3_drive", "planar4",
                                  pytest.param("panda", marks=pytest.mark.slow),
                                  pytest.param("panda_pose", marks=pytest.mark.slow),
                                  pytest.param("puma560", marks=pytest.mark.slow),
                                  pytest.param("scara", marks=pytest.mark.slow)])
def test_tuned_gains_converge_from_a_2_cm_step(name):
    """Every shipped arm: the proposed gains pass the margins with 12 dB and, judged on the Pinocchio
    plant, bring a 2 cm step of the first task row to < 1 mm in 3 s."""
    from symgen.simulation.spec import simulation_spec

    robot, derivation = robot_and_derivation(name)
    proposal = propose(derivation)
    assert proposal.report.status == "pass"
    assert all(m.factor >= 4 * 0.99 for m in proposal.report.margins.values())
    offset = np.zeros(robot.n)
    offset[0] = 0.02
    if robot.simulation is not None and robot.simulation.q0 is not None:
        q0 = simulation_spec(robot).q0
    else:  # no start in the file: the best-conditioned pose of check's sample (not merely the first usable)
        q0 = best_conditioned(derivation, usable_poses(derivation, sample_configurations(robot, 200, 0)))
    run = closed_loop(robot, 3000, q0, proposal.state_fields(), offset=offset)
    assert run.finite
    assert np.linalg.norm(run.error[-1, :robot.m]) < 1e-3


def test_the_quick_start_arm_carries_the_tuned_gains():
    """robots/planar3.yaml carries what `symgen tune` proposes for it (its comment says so)."""
    robot, derivation = robot_and_derivation("planar3")
    proposal = propose(derivation)
    section = robot.controller
    assert np.allclose(section.alpha, proposal.alpha, rtol=1e-12, atol=0)
    assert np.allclose(section.Kr, proposal.Kr, rtol=1e-12, atol=0)
    assert np.allclose(derivation.controller.Gamma, proposal.gamma_vector, rtol=1e-12, atol=0)


def test_the_margins_leave_out_the_euler_singularity_band():
    """A roll-pitch-yaw task: poses with |cos(pitch)| < 0.05 (check's euler_singularity band, where the
    J̄ᵀe stiffness of Eq. (20) grows like 1/cos²(pitch) and no gain holds) are not held poses; the
    rest of the well-conditioned sample is kept."""
    from symgen.numeric import WELL_CONDITIONED, skeel_condition

    robot, derivation = robot_and_derivation("panda_pose")
    configurations = sample_configurations(robot, 300, 0)  # the sample `propose` reads
    kept = usable_poses(derivation, configurations)
    cosines = cos_pitch(derivation, configurations)
    jbar = derivation.function("Jbar")
    conditioned = np.array([skeel_condition(jbar(q, np.zeros(robot.n))) <= WELL_CONDITIONED for q in configurations])
    assert (conditioned & (cosines < 0.05)).any()  # the sample does reach the band
    assert len(kept) == int((conditioned & (cosines >= 0.05)).sum())
    assert (cos_pitch(derivation, kept) >= 0.05).all()


def test_regressor_evaluator_is_the_lagrangian_regressor_in_the_base_columns():
    """The batched Ȳ the margins linearise (the parameterization's compiled Newton–Euler Ȳ_std, kept
    columns) = the energy formulation's Ȳ_std (Lagrangian, independent of Newton–Euler) in the same
    columns, at random states of planar3_drive (armature, viscous and Coulomb columns included)."""
    derivation = Derivation(symgen.load_robot(REPO_ROOT / "robots" / "planar3_drive.yaml"))
    evaluator, kept = RegressorEvaluator(derivation), derivation.parameterization.kept_columns
    rng = np.random.default_rng(11)
    q, qd, qr_d, qr_dd = (rng.normal(size=(6, 3)) for _ in range(4))
    ours = evaluator(q, qd, qr_d, qr_dd)
    for k in range(6):
        theirs = derivation.lagrangian_standard(q[k], qd[k], qr_d[k], qr_dd[k])[:, kept]
        assert np.abs(ours[k] - theirs).max() <= 1e-12 * np.abs(theirs).max()


def test_a_printed_spectral_radius_is_on_its_side_of_one():
    """A loop holds only at ρ < 1: a ρ that four digits round to 1 printed as "1" on a passing line, and
    as "1 > 1" on a failing one (an eigenvalue 1 − ε rounded up); the text now says which side of 1."""
    from symgen.gains.margins import radius_text

    for radius in (24.92, 1.0 + 2**-52, 1.0, 1.0 - 2**-53, 0.9999996, 0.99995, 0.9731, 0.0, math.inf):
        text = radius_text(radius)
        if radius > 1:
            assert text.endswith(" > 1") and float(text[:-4]) >= 1, text
        elif radius == 1:
            assert text == "1 ≥ 1"
        elif text.startswith("1 − "):
            assert 0 < float(text[4:]) and f"{radius:.4g}" == "1", text  # only where four digits say 1
        else:
            assert float(text) == float(f"{radius:.4g}") < 1, text
