"""`symgen check`: automatic property checks of a robot description and its model.

Reads the run's `Derivation` (kinematics, dynamics, parameterization, controller);
reports results as data (:class:`Finding`), so the CLI prints them and tests read them.

May import: description, kinematics, dynamics, parameters, derivation, gains, numeric, symbolic, expr, progress.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
import symengine as se
import sympy

from .derivation import Derivation
from .description import Robot, joint_symbols
from .description.parser import inertia_matrix
from .dynamics.lagrange import christoffel_coriolis
from .dynamics.model import Model
from .dynamics.printed_model import coriolis_matrix
from .expr import expanded_terms
from .gains import LABEL, MAX_POSES, WARN_FACTOR, margins
from .gains import cos_pitch as tool_cos_pitch
from .kinematics import EULER_NEAR_SINGULAR, time_derivative, uses_euler_angles
from .numeric import (
    MIN_WELL_CONDITIONED_FRACTION,
    SINGULAR,
    WELL_CONDITIONED,
    lambdify,
    random_configurations,
    skeel_condition,
)
from .parameters import standard_nominal_exact
from .progress import Stages
from .symbolic import trig_normal_form

SYMBOLIC_MAX_N = 4  # exact proofs where they are cheap
# ... and only while the expansion they need is bounded: the terms of the expanded entries (an upper bound,
# `expr.expanded_terms`), summed over the matrix.  planar4's Property-2 test has 5.4e6 (0.8 s); a 4-joint
# arm with general float joint frames has 1.9e10 and ran past 400 s and 4.7 GB.
SYMBOLIC_MAX_TERMS = 10**7
SINGULAR_M = 1e-12  # λ_min/λ_max of M(q) below this: singular (round-off of a zero eigenvalue is ~1e-16)
PROPERTY2_TOLERANCE = 1e-9  # relative residual of a numeric Property-2 check


@dataclass
class Finding:
    check: str
    status: str  # "pass", "fail", "warn" or "info"
    message: str
    data: dict = field(default_factory=dict)


def check_robot(robot: Robot, samples: int = 1000, seed: int = 0,
                derivation: Derivation | None = None, stages: Stages | None = None) -> list[Finding]:
    """Every check that applies to ``robot``; deterministic for a given seed.  ``stages`` prints each
    stage as it runs (`symgen check` on a terminal); the default prints nothing."""
    rng = np.random.default_rng(seed)
    derivation = derivation or Derivation(robot)
    stage = stages or Stages(enabled=False)
    findings = [_dimensions(robot)]
    # the symbolic Lagrangian only where it is read: the exact proof (small arms), a hand-written model
    symbolic = derivation.has_links and (robot.n <= SYMBOLIC_MAX_N or robot.model is not None)
    with stage("kinematics"):
        derivation.task  # noqa: B018 - forced here, so that its time is this stage's
    model = None
    if symbolic:
        with stage("symbolic model"):
            model = derivation.model
    with stage("J̄ rank"):
        findings.append(jbar_rank(robot, derivation, samples, rng))
    if uses_euler_angles(robot):
        with stage("Euler angles"):
            findings.append(euler_singularity(robot, derivation, samples, rng))
    if derivation.has_links:
        with stage("mass matrix"):
            findings.append(mass_matrix_definite(derivation, rng))
        with stage("property 2"):
            findings.append(derived_property2(derivation, model, rng))
    if robot.model is not None:
        with stage("hand-written model"):
            findings += hand_model_checks(robot, model, rng)
    if derivation.has_links and robot.controller:
        with stage("parameters"):
            findings.append(controller_section(derivation))
    if derivation.has_links:
        with stage("gain margins"):
            findings.append(sampled_data(derivation, samples, seed))
    return findings


def sampled_data(derivation: Derivation, samples: int, seed: int) -> Finding:
    """The sampled-data conditions of the step (`symgen.gains`, docs/gains.md): the loop linearised
    about each held pose of the J̄-rank sample (at most MAX_POSES of it), one controller period with a
    zero-order hold as a linear map; per gain (α, K_r, Γ) the largest factor that keeps its spectral
    radius below 1 everywhere.  Fails below 1 (the given gain is unstable somewhere), warns below
    WARN_FACTOR; the one line names the gain with the smallest factor."""
    try:
        report = margins(derivation, samples=min(samples, MAX_POSES), seed=seed)
    except ValueError as exc:
        return Finding("sampled_data", "info", f"not evaluated: {exc}")
    data = {"dt": report.dt, "configurations": report.configurations, "poses": report.poses,
            "margins": {gain: margin.as_data() for gain, margin in report.margins.items()}}
    if report.status == "pass":
        parts = ", ".join(f"{LABEL[g]} up to {_factor(m.factor)}" for g, m in report.margins.items() if m.applies)
        text = (f"sampled at dt = {report.dt:g} s, linearised about {report.configurations} held poses: "
                f"each gain alone holds {parts} its value (gain margins ≥ {20 * np.log10(WARN_FACTOR):.0f} dB)")
        return Finding("sampled_data", "pass", text, data)
    worst = report.worst()
    return Finding("sampled_data", report.status, worst.line(report.dt) + (
        "; `symgen tune` proposes gains" if worst.status == "fail" else ""), data)


def _factor(value: float) -> str:
    return "any factor" if not np.isfinite(value) else f"{value:.3g}×"


def mass_matrix_definite(derivation: Derivation, rng: np.random.Generator, samples: int = 100) -> Finding:
    """Property 1: M(q) (with armature) positive definite.  Every link's inertia is positive
    semidefinite by the loader, but point masses and rods (published URDFs have them) leave M
    positive definite only through the other links or the armature: a joint that moves no mass
    (a point mass on its own axis, nothing beyond) makes M singular everywhere, which no controller
    inverts.  Fails when the smallest eigenvalue is below SINGULAR_M of the largest anywhere."""
    robot = derivation.robot
    phi = np.array([float(v) for v in standard_nominal_exact(robot)])
    joints = robot.joints
    worst, where = np.inf, None
    for qv in random_configurations([j.type for j in joints], samples, rng, [j.limits for j in joints]):
        mass = derivation.lagrangian_dynamics("M", qv, np.zeros(robot.n), phi)
        values, vectors = np.linalg.eigh(mass)
        ratio = values[0] / max(values[-1], 1e-300)
        if ratio < worst:
            worst, where = ratio, vectors[:, 0]
    degenerate = [f"links[{i}]" for i, link in enumerate(robot.links)
                  if np.linalg.eigvalsh(inertia_matrix(link.inertia))[0] <= 0]
    note = f"; degenerate link inertias (point mass or rod): {', '.join(degenerate)}" if degenerate else ""
    data = {"min_relative_eigenvalue": float(worst), "samples": samples, "degenerate_links": degenerate}
    if worst <= SINGULAR_M:
        joint = int(np.argmax(np.abs(where)))
        return Finding("mass_matrix", "fail", f"M(q) is singular (smallest eigenvalue {worst:.2g} of the largest "
                       f"over {samples} configurations; mostly q{joint + 1}): a joint moves no mass or inertia; give "
                       f"the links beyond it an inertia or the joint an armature{note}", data)
    return Finding("mass_matrix", "pass", f"M(q) positive definite: smallest eigenvalue ≥ {worst:.2g} of the largest "
                   f"({samples} configurations, with armature){note}", data)


def derived_property2(derivation: Derivation, model: Model | None, rng: np.random.Generator,
                      samples: int = 100) -> Finding:
    """Property 2 (Eq. 3) for the derived model: numerically, Ṁ of the Lagrangian (the energy
    formulation, `symgen.dynamics.energy`) against Vm + Vmᵀ with the Vm the generated code computes
    (`printed_model.coriolis_matrix`, nominal parameters), at ``samples`` random states; for
    n ≤ SYMBOLIC_MAX_N also as an exact identity on the symbolic Lagrangian (``model``).  Neither needs
    the expanded symbolic form for large n, so this scales to hyper-redundant arms."""
    robot, q, qd = derivation.robot, derivation.q, derivation.qd
    phi_std = standard_nominal_exact(robot)
    phi_numbers = np.array([float(v) for v in phi_std])
    coriolis = derivation.compiled(list(q) + list(qd),
                                   coriolis_matrix(robot, derivation.geometry, list(qd), phi_std))
    data: dict = {}
    nonzero: list[str] = []
    if model is not None and robot.n <= SYMBOLIC_MAX_N:
        skew_test = time_derivative(model.M, q, qd) - 2 * model.Vm
        nonzero = _symbolic_test(skew_test + skew_test.T, q, data, "nonzero_entries")
    worst = 0.0
    joints = robot.joints
    for qv in random_configurations([j.type for j in joints], samples, rng, [j.limits for j in joints]):
        qdv = rng.uniform(-2, 2, robot.n)
        mass_rate = derivation.lagrangian_dynamics("Mdot", qv, qdv, phi_numbers)
        vm = coriolis(qv, qdv)
        scale = max(np.abs(mass_rate).max(), 1e-12)
        worst = max(worst, float(np.abs(mass_rate - vm - vm.T).max() / scale))
    data["numeric_max_relative_residual"] = worst
    data["numeric_samples"] = samples
    ok = worst <= PROPERTY2_TOLERANCE and not nonzero
    text = (f"Ṁ − 2Vm skew-symmetric: numeric max residual {worst:.2g} (relative, {samples} states; Ṁ of the "
            "Lagrangian, Vm as generated)")
    if "symbolic" in data:
        text += f"; symbolic: {data['symbolic']}"
    if nonzero:
        text += "; nonzero entries of (Ṁ − 2Vm) + (Ṁ − 2Vm)ᵀ: " + "; ".join(nonzero)
    return Finding("property2", "pass" if ok else "fail", text, data)


def euler_singularity(robot: Robot, derivation: Derivation, samples: int, rng: np.random.Generator,
                      threshold: float = EULER_NEAR_SINGULAR) -> Finding:
    """Roll-pitch-yaw (R = Rz(yaw)·Ry(pitch)·Rx(roll)) is singular at pitch = ±π/2, where roll and yaw
    turn about the same axis: cos(pitch) = √(1 − r31²) near 0 there, and J̄ of the angles blows up.
    The sampled_data margins leave out the poses of this band (`gains.usable_poses`)."""
    configurations = random_configurations([j.type for j in robot.joints], samples, rng,
                                           [j.limits for j in robot.joints])
    cos_pitch = tool_cos_pitch(derivation, configurations)
    near = float((cos_pitch < threshold).mean())
    data = {"smallest_cos_pitch": float(cos_pitch.min()), "fraction_near_singular": near, "threshold": threshold}
    text = (f"roll-pitch-yaw task (R = Rz(yaw) Ry(pitch) Rx(roll)) is singular at pitch = ±π/2: "
            f"|cos(pitch)| < {threshold:g} at {near:.1%} of {samples} random configurations "
            f"(smallest {cos_pitch.min():.3g})")
    q0 = robot.simulation_q0
    status = "warn" if near > 0 else "info"
    if q0 is not None:
        at_q0 = float(tool_cos_pitch(derivation, np.array(q0, dtype=float))[0])
        data["cos_pitch_at_q0"] = at_q0
        text += f"; at simulation.q0 |cos(pitch)| = {at_q0:.3g}"
        if at_q0 < threshold:
            status = "warn"
    return Finding("euler_singularity", status, text, data)


def controller_section(derivation: Derivation) -> Finding:
    """The `controller:` section read against the base parameters, as `generate` reads it: a
    wrong length or an unknown parameter name is bad input (exit 2) here too."""
    params, settings = derivation.parameterization, derivation.controller
    text = (f"controller: dt = {settings.dt:g} s, {len(params.estimated)} of {params.p} base parameters "
            f"estimated, torque limit {'on' if settings.limit_torque else 'off'}, "
            f"projection {'on' if settings.project else 'off'}")
    return Finding("controller", "info", text, {"dt": settings.dt, "p": params.p,
                                                "estimated": [params.names[i] for i in params.estimated]})


def _dimensions(robot: Robot) -> Finding:
    names = ", ".join(robot.subtask_names) or "none"
    return Finding("dimensions", "info", f"n = {robot.n}, m = {robot.m}, subtasks ({robot.n - robot.m}): {names}",
                   {"n": robot.n, "m": robot.m, "subtasks": list(robot.subtask_names)})


def jbar_rank(robot: Robot, derivation: Derivation, samples: int, rng: np.random.Generator) -> Finding:
    """Rank and conditioning of J̄ at the initial state and over random configurations (Remark 3).

    The condition number is Skeel's (`numeric.skeel_condition`): independent of the units of the
    task coordinates, and the same measure `generate` uses to choose the states it verifies the
    step at, so an arm that passes here can be generated."""
    jbar = derivation.function("Jbar")
    zeros = np.zeros(robot.n)
    configurations = random_configurations([j.type for j in robot.joints], samples, rng,
                                           [j.limits for j in robot.joints])
    with np.errstate(all="ignore"):  # a NaN or Inf here is reported, not warned about
        values = [jbar(q, zeros) for q in configurations]
        nonfinite = sum(not np.isfinite(value).all() for value in values)
        if nonfinite:
            message = (f"J̄ is not finite (NaN or ±Inf) at {nonfinite} of {samples} random configurations: a task "
                       "or subtask leaves its real domain (sqrt, log, acos of out-of-range values) or overflows")
            return Finding("jbar_rank", "fail", message, {"samples": samples, "nonfinite": nonfinite})
        conditions = np.array([skeel_condition(value) for value in values])
        smallest = [np.linalg.svd(value, compute_uv=False)[-1] for value in values]
    data = {
        "samples": samples,
        "fraction_singular": float(np.mean(conditions > SINGULAR)),
        "fraction_ill_conditioned": float(np.mean(conditions > WELL_CONDITIONED)),
        "median_condition": float(np.median(conditions)),
        "smallest_singular_value": float(min(smallest)),
        "median_smallest_singular_value": float(np.median(smallest)),
    }
    q0 = robot.simulation_q0
    if q0 is not None:
        with np.errstate(all="ignore"):
            value0 = jbar(np.array(q0, dtype=float), zeros)
        if not np.isfinite(value0).all():
            return Finding("jbar_rank", "fail", "J̄ is not finite (NaN or ±Inf) at simulation.q0", {"samples": samples})
        data["initial_smallest_singular_value"] = float(np.linalg.svd(value0, compute_uv=False)[-1])
        data["initial_condition"] = skeel_condition(value0)
        data["initial_singular"] = bool(data["initial_condition"] > SINGULAR)
    return _jbar_verdict(data)


def _jbar_verdict(data: dict) -> Finding:
    """`jbar_rank`'s finding from its measurements: fail where `generate` or `simulate` could not use J̄,
    warn where it loses rank in part of the range."""
    text = (f"J̄ over {data['samples']} random configurations: median condition {data['median_condition']:.3g} "
            f"(Skeel's, independent of the task's units), {100 * data['fraction_singular']:.1f} % singular, "
            f"{100 * data['fraction_ill_conditioned']:.1f} % with condition > {WELL_CONDITIONED:g}")
    if "initial_condition" in data:
        text += f"; at the initial state condition {data['initial_condition']:.3g}"
    if data["fraction_singular"] == 1.0:
        return Finding("jbar_rank", "fail", "J̄ is singular everywhere (a subtask duplicates the task?); " + text, data)
    if 1.0 - data["fraction_ill_conditioned"] < MIN_WELL_CONDITIONED_FRACTION:
        return Finding("jbar_rank", "fail", f"J̄ is ill-conditioned almost everywhere (well conditioned at fewer "
                       f"than {100 * MIN_WELL_CONDITIONED_FRACTION:g} % of configurations: `generate` cannot "
                       "verify the step); " + text, data)
    if data.get("initial_singular"):  # `simulate` refuses this start too
        return Finding("jbar_rank", "fail", "J̄ is singular at simulation.q0: the controller cannot take a regular "
                       "first step there (it would only hold, status SINGULAR); " + text, data)
    if data["fraction_singular"] > 0 or data["fraction_ill_conditioned"] > 0:
        return Finding("jbar_rank", "warn", "J̄ loses rank in part of the range (Remark 3); " + text, data)
    return Finding("jbar_rank", "pass", text, data)


def property2(mass: se.DenseMatrix, coriolis: se.DenseMatrix, q: list, qd: list,
              rng: np.random.Generator, name: str, samples: int = 100) -> Finding:
    """Property 2 (Eq. 3): Ṁ − 2Vm skew, i.e. its symmetric part vanishes."""
    skew_test = time_derivative(mass, q, qd) - 2 * coriolis
    symmetric = skew_test + skew_test.T
    data: dict = {}
    nonzero: list[str] = []
    if len(q) <= SYMBOLIC_MAX_N:
        nonzero = _symbolic_test(symmetric, q, data, "nonzero_entries")
    mdot = lambdify(list(q) + list(qd), time_derivative(mass, q, qd))
    sym_num = lambdify(list(q) + list(qd), symmetric)
    worst = 0.0
    for _ in range(samples):
        qv, qdv = rng.uniform(-np.pi, np.pi, len(q)), rng.uniform(-2, 2, len(q))
        scale = max(np.abs(mdot(qv, qdv)).max(), 1e-12)
        worst = max(worst, float(np.abs(sym_num(qv, qdv)).max() / scale))
    data["numeric_max_relative_residual"] = worst
    data["numeric_samples"] = samples
    ok = worst <= PROPERTY2_TOLERANCE and not nonzero
    text = f"Ṁ − 2Vm skew-symmetric: numeric max residual {worst:.2g} (relative, {samples} states)"
    if "symbolic" in data:
        text += f"; symbolic: {data['symbolic']}"
    if nonzero:
        text += "; nonzero entries of (Ṁ − 2Vm) + (Ṁ − 2Vm)ᵀ: " + "; ".join(nonzero)
    return Finding(name, "pass" if ok else "fail", text, data)


def _symbolic_test(matrix: se.DenseMatrix, q: list, data: dict, key: str, upper_only: bool = True) -> list[str]:
    """The exact test that ``matrix`` vanishes, recorded in ``data`` (`symbolic`, ``key``): the entries
    found non-zero, or none when the test holds or was not attempted because its expansion would be too
    large (`data["symbolic"]` then says so, and the numeric test alone decides)."""
    terms = sum(expanded_terms(matrix[r, c], SYMBOLIC_MAX_TERMS) for r in range(matrix.rows)
                for c in range(r if upper_only else 0, matrix.cols))
    if terms > SYMBOLIC_MAX_TERMS:
        data["symbolic"] = (f"not attempted (expands to more than {SYMBOLIC_MAX_TERMS:.0e} terms; the numeric "
                            "test decides)")
        return []
    nonzero = nonzero_entries(matrix, q, upper_only)
    data["symbolic"] = "holds exactly" if not nonzero else "fails"
    data[key] = nonzero
    return nonzero


def nonzero_entries(matrix: se.DenseMatrix, q: list, upper_only: bool = True) -> list[str]:
    """Entries that are not identically zero, as 'ij: expression' (1-based indices)."""
    qs = [sympy.Symbol(s.name) for s in q]
    found = []
    for r in range(matrix.rows):
        for c in range(r if upper_only else 0, matrix.cols):
            value = trig_normal_form(matrix[r, c], qs)
            if value != 0:
                found.append(f"{r + 1}{c + 1}: {sympy.factor_terms(value)}")
    return found


def hand_model_checks(robot: Robot, derived: Model | None, rng: np.random.Generator) -> list[Finding]:
    """Property 2 and the Christoffel test on a hand-written model; compare it with the derived one."""
    hand = robot.model
    q, qd = joint_symbols(robot.n)
    values = {se.Symbol(k): v for k, v in hand.parameters.items()}
    mass = se.DenseMatrix([list(row) for row in hand.M]).subs(values)
    coriolis = se.DenseMatrix([list(row) for row in hand.Vm]).subs(values)
    findings = [property2(mass, coriolis, q, qd, rng, "hand_property2"),
                christoffel(mass, coriolis, q, qd, rng)]
    if derived is not None:
        findings.append(compare_mass(mass, derived, rng))
    return findings


def christoffel(mass: se.DenseMatrix, coriolis: se.DenseMatrix, q: list, qd: list,
                rng: np.random.Generator, samples: int = 100) -> Finding:
    """Is the hand-written Vm the Christoffel form of the hand-written M?"""
    reference = christoffel_coriolis(mass, q, qd)
    difference = coriolis - reference
    data: dict = {}
    if len(q) <= SYMBOLIC_MAX_N:
        _symbolic_test(difference, q, data, "differing_entries", upper_only=False)
    diff_num = lambdify(list(q) + list(qd), difference)
    ref_num = lambdify(list(q) + list(qd), reference)
    worst = 0.0
    for _ in range(samples):
        qv, qdv = rng.uniform(-np.pi, np.pi, len(q)), rng.uniform(-2, 2, len(q))
        worst = max(worst, float(np.abs(diff_num(qv, qdv)).max() / max(np.abs(ref_num(qv, qdv)).max(), 1e-12)))
    data["numeric_max_relative_difference"] = worst
    ok = worst <= PROPERTY2_TOLERANCE and not data.get("differing_entries")
    text = f"Vm vs the Christoffel form of M: max relative difference {worst:.3g}"
    if "symbolic" in data:
        text += f"; symbolic: {data['symbolic']}"
    if data.get("differing_entries"):
        text += "; entries Vm − Vm_christoffel ≠ 0: " + "; ".join(data["differing_entries"])
    return Finding("hand_christoffel", "pass" if ok else "fail", text, data)


def compare_mass(mass: se.DenseMatrix, derived: Model, rng: np.random.Generator, samples: int = 200) -> Finding:
    """Largest difference between the hand-written M and the one derived from `links`."""
    hand_num = lambdify(derived.q, mass)
    derived_num = lambdify(derived.q, derived.M)
    worst_abs = worst_rel = 0.0
    for _ in range(samples):
        qv = rng.uniform(-np.pi, np.pi, derived.n)
        reference = derived_num(qv)
        diff = float(np.abs(hand_num(qv) - reference).max())
        worst_abs = max(worst_abs, diff)
        worst_rel = max(worst_rel, diff / max(np.abs(reference).max(), 1e-300))
    data = {"max_abs_difference": worst_abs, "max_relative_difference": worst_rel, "samples": samples}
    text = (f"hand-written M vs M derived from links: max difference {worst_abs:.3g} "
            f"({100 * worst_rel:.2f} % of max |M|) over {samples} configurations")
    return Finding("hand_vs_derived_M", "info", text, data)


def findings_as_data(robot: Robot, findings: list[Finding]) -> dict:
    return {"robot": robot.name, "file": robot.path, "passed": all(f.status != "fail" for f in findings),
            "checks": [asdict(f) for f in findings]}
