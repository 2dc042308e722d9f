"""The plant's dry friction (symgen/plant.py): Coulomb friction as a set-valued force, stick-slip.

Oracles that do not come from the plant: a joint under a constant torque below / above F_c (it sticks /
slides at (τ − F_c)/I, I from the link data by hand), a joint sliding to rest (stopping time and
distance), a pendulum whose turning points obey the energy balance m g l_c (cos θ₂ − cos θ₁) =
F_c (θ₁ + θ₂) (the small-amplitude limit is the 2F_c/k per half cycle of a linear oscillator), the
kinetic plus potential energy of a 3-joint arm never increasing, and the box problem against an
exhaustive search over every stick/slip pattern.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from symgen.description.parser import RobotParser  # noqa: E402
from symgen.plant import Plant, friction_velocity  # noqa: E402

MASS, LENGTH, COM, IZZ = 2.0, 0.5, 0.25, 0.01
INERTIA = IZZ + MASS * COM**2  # about the joint axis (parallel axes): 0.135 kg·m²


def arm(n: int = 1, coulomb: float | list[float] = 1.0, viscous: float = 0.0,
        gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Plant:
    return Plant(arm_robot(n, coulomb, viscous, gravity))


def arm_robot(n: int = 1, coulomb: float | list[float] = 1.0, viscous: float = 0.0,
              gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)):  # noqa: ANN201 - symgen.Robot
    """n equal links in the x-y plane (joint axes z); gravity in that plane makes a pendulum."""
    coulombs = coulomb if isinstance(coulomb, list) else [coulomb] * n
    links = [{"mass": MASS, "com": [-(LENGTH - COM), 0, 0],
              "inertia": {"xx": 0.001, "yy": IZZ, "zz": IZZ, "xy": 0, "xz": 0, "yz": 0},
              **({"coulomb": c} if c else {}), **({"viscous": viscous} if viscous else {})} for c in coulombs]
    data = {"name": "dry", "convention": "standard", "gravity": list(gravity),
            "joints": [{"type": "revolute", "a": LENGTH, "alpha": 0, "d": 0, "theta": 0}] * n,
            "links": links, "task": ["ee_x"],
            **({"subtasks": [{"name": f"s{i}", "expr": f"q{i}"} for i in range(2, n + 1)]} if n > 1 else {})}
    return RobotParser("dry.yaml").robot(data)


def test_a_joint_sticks_below_coulomb_and_slides_above():
    plant = arm()
    assert plant.mass_matrix(np.zeros(1))[0, 0] == pytest.approx(INERTIA, rel=1e-14)
    for tau in (0.3, 0.999999):  # below F_c = 1: held exactly, for 0.5 s
        q, qd = plant.advance(np.zeros(1), np.zeros(1), np.array([tau]), 1e-3, 500)
        assert q[0] == 0.0 and qd[0] == 0.0
    for tau in (1.5, -3.0):  # above: q̈ = (τ − F_c sgn τ)/I, from rest
        accel = (tau - np.sign(tau)) / INERTIA
        q, qd = plant.advance(np.zeros(1), np.zeros(1), np.array([tau]), 1e-3, 500)
        assert qd[0] == pytest.approx(accel * 0.5, rel=1e-12)
        assert q[0] == pytest.approx(accel * 0.5**2 / 2, rel=1e-12)


def test_a_sliding_joint_stops_where_its_kinetic_energy_is_spent_and_stays():
    """v0 = 2 rad/s, τ = 0.4 N·m < F_c against the motion: decelerates at (F_c + τ)/I, stops at
    t* = v0 I/(F_c + τ) after v0² I/(2(F_c + τ)), and then sticks (|τ| < F_c)."""
    plant, v0, tau, h = arm(), 2.0, -0.4, 1e-4
    decel = (1.0 - tau) / INERTIA  # F_c + |τ|, both against q̇ > 0
    stop = v0 / decel
    q, qd = plant.advance(np.zeros(1), np.array([v0]), np.array([tau]), h, int(round(stop / h / 2)))
    assert qd[0] == pytest.approx(v0 / 2, abs=decel * h)  # half way: still sliding
    q, qd = plant.advance(np.zeros(1), np.array([v0]), np.array([tau]), h, int(stop / h) + 500)
    assert qd[0] == 0.0
    assert q[0] == pytest.approx(v0**2 / (2 * decel), rel=2 * h / stop)


def _turning_points(q: np.ndarray) -> list[float]:
    dq = np.diff(q)
    return [float(q[i]) for i in range(1, len(dq)) if dq[i - 1] * dq[i] < 0 or (dq[i - 1] != 0 and dq[i] == 0)]


def _next_turn(k: float, fc: float, amplitude: float) -> float:
    """The next turning point (signed, the swing starting at +amplitude at rest), by bisection on the
    energy balance: through 0 to −θ when k (1 − cos A) > F_c A, else short of 0 on the same side."""
    crosses = k * (1 - np.cos(amplitude)) > fc * amplitude
    low, high = 0.0, amplitude
    for _ in range(100):
        mid = (low + high) / 2
        travelled = amplitude + mid if crosses else amplitude - mid
        low, high = (mid, high) if (k * (np.cos(mid) - np.cos(amplitude)) > fc * travelled) == crosses else (low, mid)
    return -mid if crosses else mid


def test_a_pendulum_loses_amplitude_by_the_energy_balance_and_stops_inside_the_stick_band():
    """Gravity g along +x in the arm's plane: U = −m g l_c cos θ.  Between turning points (at rest)
    m g l_c (cos θ_next − cos θ) = F_c·(distance travelled); for small amplitudes that is the linear
    oscillator's 2F_c/k per half cycle (4F_c/k per cycle, k = m g l_c).  It stops at the first
    turning point with m g l_c |sin θ| ≤ F_c and stays there."""
    g, fc, h = 9.81, 0.5, 5e-4
    plant = arm(coulomb=fc, gravity=(g, 0.0, 0.0))
    k = MASS * g * COM
    q, qd, path = np.array([0.6]), np.zeros(1), [0.6]
    for _ in range(int(2.5 / h)):  # it stops after three half cycles, at 1.6 s
        q, qd = plant.advance(q, qd, np.zeros(1), h, 1)
        path.append(q[0])
    turns, expected, position = _turning_points(np.array(path)), [], 0.6
    while k * abs(np.sin(position)) > fc:
        turn = np.sign(position) * _next_turn(k, fc, abs(position))
        if abs(turn) > 0.2:  # a full half cycle of a small swing: ≈ the linear oscillator's 2F_c/k
            assert abs(abs(position) - abs(turn) - 2 * fc / k) < 0.05 * 2 * fc / k
        expected.append(turn)
        position = turn
    assert len(expected) >= 3
    assert np.allclose(turns, expected, rtol=0, atol=1e-5), (turns, expected)  # observed 4.9e-7
    assert qd[0] == 0.0 and q[0] == path[-2] and k * abs(np.sin(q[0])) <= fc


def test_energy_never_increases_with_dry_and_viscous_friction():
    """A 3-joint pendulum (joint 2 without Coulomb friction) released from rest, τ = 0: T + U is
    non-increasing at every step (to round-off), and the arm comes to rest."""
    g = 9.81
    plant = arm(3, coulomb=[0.3, 0.0, 0.05], viscous=0.02, gravity=(g, 0.0, 0.0))
    pin, model, data = plant.pin, plant.model, plant.data
    q, qd = np.array([1.2, -0.8, 0.5]), np.zeros(3)

    def energy(q: np.ndarray, qd: np.ndarray) -> float:
        return float(0.5 * qd @ plant.mass_matrix(q) @ qd + pin.computePotentialEnergy(model, data, q))

    energies = [energy(q, qd)]
    for _ in range(3000):
        q, qd = plant.advance(q, qd, np.zeros(3), 1e-3, 1)
        energies.append(energy(q, qd))
    steps = np.diff(energies)
    assert steps.max() <= 1e-9 * (max(energies) - min(energies))
    assert energies[0] - energies[-1] > 1.0  # it dissipated


def _exhaustive(matrix: np.ndarray, rhs: np.ndarray, coulomb: np.ndarray) -> np.ndarray:
    """The box problem by brute force: every pattern (stuck, +, −) of the dry joints, the one whose
    solution satisfies its own conditions."""
    n, found = len(rhs), []
    dry = np.flatnonzero(coulomb > 0)
    for pattern in itertools.product((0, 1, -1), repeat=len(dry)):
        stuck = np.zeros(n, dtype=bool)
        sign = np.zeros(n)
        for j, p in zip(dry, pattern, strict=True):
            stuck[j], sign[j] = p == 0, p
        slide = ~stuck
        v = np.zeros(n)
        v[slide] = np.linalg.solve(matrix[np.ix_(slide, slide)], (rhs - coulomb * sign)[slide])
        s = sign.copy()
        s[stuck] = (rhs - matrix @ v)[stuck] / coulomb[stuck]
        if np.all(v[dry] * sign[dry] >= 0) and np.all(np.abs(s[stuck]) <= 1 + 1e-12):
            found.append(v)
    assert found, "no pattern satisfies the conditions"
    return found[0]


def test_the_box_problem_against_an_exhaustive_search():
    rng = np.random.default_rng(7)
    for trial in range(60):
        n = int(rng.integers(1, 6))
        root = rng.normal(size=(n, n))
        matrix = root @ root.T + 10.0 ** rng.uniform(-6, 0) * np.eye(n)  # light joints too
        rhs = rng.normal(size=n)
        coulomb = np.where(rng.random(n) < 0.8, 10.0 ** rng.uniform(-2, 0.5, n), 0.0)
        expected = _exhaustive(matrix, rhs, coulomb)
        guesses = [None, (rng.random(n) < 0.5, np.sign(rng.normal(size=n)) * (coulomb > 0))]
        for guess in guesses:
            v, s, stuck = friction_velocity(matrix, rhs, coulomb, guess)
            assert np.allclose(v, expected, rtol=1e-8, atol=1e-10 * np.abs(expected).max(initial=1.0)), trial
            assert np.allclose(matrix @ v, rhs - coulomb * s, rtol=1e-8, atol=1e-9 * np.abs(rhs).max())
            assert np.all(np.abs(s[coulomb > 0]) <= 1 + 1e-12) and np.all(v[stuck] == 0)


def test_dry_friction_against_mujocos_frictionloss():
    """MuJoCo's frictionloss (an independent dry-friction model, a soft constraint): a joint above F_c
    slides the same to 1e-9; the 3-joint pendulum with dry and viscous friction follows the same path
    within 0.03 rad over 3 s (observed 0.020 rad: MuJoCo's constraint is regularised, a joint held at
    half of F_c creeps 1.9 mrad in 0.5 s there, none here)."""
    pytest.importorskip("mujoco")
    from symgen.mujoco_plant import MujocoPlant

    single = arm_robot(1, coulomb=1.0)
    ours, theirs = Plant(single), MujocoPlant(single)
    for plant in (ours, theirs):
        q, qd = plant.advance(np.zeros(1), np.zeros(1), np.array([1.5]), 1e-3, 500)
        assert q[0] == pytest.approx(0.5 / INERTIA * 0.5**2 / 2, rel=1e-9)
    robot = arm_robot(3, coulomb=[0.3, 0.0, 0.05], viscous=0.02, gravity=(9.81, 0.0, 0.0))
    ours, theirs = Plant(robot), MujocoPlant(robot)
    state = [(np.array([1.2, -0.8, 0.5]), np.zeros(3))] * 2
    worst = 0.0
    for _ in range(3000):
        state = [plant.advance(q, qd, np.zeros(3), 1e-3, 1)
                 for plant, (q, qd) in zip((ours, theirs), state, strict=True)]
        worst = max(worst, float(np.abs(state[0][0] - state[1][0]).max()))
    assert worst < 0.03
