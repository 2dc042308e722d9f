"""Verification before anything is written: compile the C, load it, and compare.

At random states, every generated function (C through ctypes, and the Python module)
is compared with the symbolic model evaluated by SymEngine (an evaluation path that
does not go through CasADi), M, Vm, G at the nominal φ also with the directly derived
model, and `step` with the NumPy transcription `controller.reference_outcome` (statuses first).
Errors are relative to the largest magnitude the reference takes over the samples (for Vm and h at
least a rounding-sized share of M's: `SCALED_BY_INERTIA`).

May import: controller, derivation, errors, numeric, the modules of its own package.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

import numpy as np

from ..controller import KinematicsFunctions, reference_outcome
from ..derivation import Derivation
from ..errors import GenerationError
from ..numeric import MIN_WELL_CONDITIONED_FRACTION, WELL_CONDITIONED, random_configurations, skeel_condition
from .backends.c import function_layout, state_layout
from .cmodule import CModule, load_module
from .compile import BuildError, compile_split
from .kernel import Kernel

TOLERANCE = {"double": 1e-10, "float": 1e-4}
SAMPLES = 50
# Vm and h can vanish identically while the arm's inertia does not (coaxial first joints; a link
# length of 10 nm leaves them ~1e-9 of M): their evaluations then differ by rounding alone, about
# eps x the inertia terms they sum, and relative to their own size that is any number (1.2 for the
# coaxial two-link arm).  Their errors are therefore relative to at least the size at which
# ROUNDING_TERMS ulps of M's largest entry reach the tolerance; a wrong term, of the size of the terms
# themselves, still fails.
SCALED_BY_INERTIA = ("Vm", "bias")
ROUNDING_TERMS = 100
EPSILON = {"double": float(np.finfo(np.float64).eps), "float": float(np.finfo(np.float32).eps)}


class VerificationError(GenerationError):
    """The generated code disagrees with the symbolic model, or does not compile cleanly."""


@dataclass
class Verification:
    errors: dict[str, dict[str, float]] = field(default_factory=dict)  # function -> {"c": e, "python": e}
    stack_bytes: dict[str, int] = field(default_factory=dict)
    compiler: str = ""
    reduced: dict[str, str] = field(default_factory=dict)  # C function -> its -O, where below -O2

    def worst(self) -> float:
        return max((e for row in self.errors.values() for e in row.values()), default=0.0)


class _KernelCalls:
    """verify's view of the C: a `CModule` called per `Kernel`, outputs shaped (rows, cols)."""

    def __init__(self, module: CModule) -> None:
        self.module = module
        self.init, self.step = module.init, module.step

    def call(self, kernel: Kernel, *arrays: np.ndarray) -> list[np.ndarray]:
        outputs = self.module.call(kernel.name, *arrays)
        return [np.asarray(o, dtype=float).reshape(a.rows, a.cols) for o, a in zip(outputs, kernel.outputs,
                                                                                   strict=True)]


def c_metadata(kernels: list[Kernel], params, real: str) -> dict:
    """The part of <name>.json a `CModule` needs, before the json itself exists."""
    robot = params.robot
    return {"robot": robot.name, "n": robot.n, "m": len(robot.task), "p": params.p, "options": {"real": real},
            "layout": function_layout(kernels), "state": state_layout(robot.name, real, robot.n, params.p)}


def relative_error(values: list[np.ndarray], reference: list[np.ndarray], floor: float = 0.0) -> float:
    """max |v − r| over the samples, over max |r| or ``floor`` if larger (absolute where both are zero)."""
    if not all(np.isfinite(v).all() for v in values):
        return float("inf")
    scale = max(floor, *(float(np.abs(r).max()) for r in reference))
    diff = max(float(np.abs(v - r).max()) for v, r in zip(values, reference, strict=True))
    return diff / scale if scale > 0 else diff


def random_inputs(kernel: Kernel, joint_types: list[str], nominal: np.ndarray, rng: np.random.Generator) -> list:
    arrays = []
    for a in kernel.inputs:
        if a.name == "q":
            arrays.append(random_configurations(joint_types, 1, rng)[0])
        elif a.name == "phi":
            arrays.append(nominal * rng.uniform(0.5, 1.5, a.size) + rng.normal(0, 0.1, a.size))
        else:
            arrays.append(rng.uniform(-2, 2, a.size))
    return arrays


# A function's -O2 compile time grows as (CasADi instructions) x (work registers), register allocation
# being most of it (gcc 12, -ftime-report): ~0.6 us per unit here, so 1e7 is ~6 s.  Above it, the
# verification build compiles the function at -O0 in its own translation unit (`compile.compile_split`);
# every shipped arm is below 2e6, so its build (and the stack bytes its metadata records) is unchanged.
LARGE_FUNCTION_COST = 10_000_000
REDUCED_OPTIMISATION = "-O0"


def compile_levels(kernels: list[Kernel], prefix: str) -> dict[str, str]:
    """The -O flag of each kernel's C function in the verification build (by C name)."""
    def cost(kernel: Kernel) -> int:
        return kernel.function.n_instructions() * kernel.function.sz_w()
    return {f"{prefix}_{k.name}": REDUCED_OPTIMISATION if cost(k) > LARGE_FUNCTION_COST else "-O2" for k in kernels}


@dataclass
class BuiltCode:
    """The generated code under test: the C compiled and loaded, the Python module imported."""

    c: _KernelCalls | None
    python: ModuleType | None
    stack_bytes: dict[str, int] = field(default_factory=dict)
    compiler: str = ""
    reduced: dict[str, str] = field(default_factory=dict)  # C function -> its -O, where below -O2


def build_generated(kernels: list[Kernel], params, c_source: Path | None, real: str, workdir: Path) -> BuiltCode:
    """Compile the C with the firmware warning flags (and -fstack-usage) and load it; the Python module
    is `import_generated`'s (imported by the caller while gcc runs)."""
    built = BuiltCode(None, None)
    if c_source is not None:
        levels = compile_levels(kernels, params.robot.name)
        library_path = workdir / f"lib{c_source.stem}.so"
        try:
            # one translation unit per kernel, compiled in parallel (panda: 3.0-3.3 s -> 1.9-2.0 s of gcc,
            # the same -fstack-usage figures as the one-unit build)
            library = compile_split(c_source, library_path, real, levels, stack_usage=True)
        except BuildError as exc:
            raise VerificationError(str(exc)) from None
        built.stack_bytes, built.compiler, built.reduced = library.stack_bytes, library.compiler, library.reduced
        built.c = _KernelCalls(CModule(library.library, c_metadata(kernels, params, real)))
    return built


def import_generated(python_path: Path, robot_name: str) -> ModuleType:
    """The generated NumPy module imported from ``python_path`` (Python compiles it: panda's 0.2 s)."""
    return load_module(python_path, f"_symgen_verify_{robot_name}")


@dataclass
class References:
    """The reference side of `verify`, computed before the code under test exists (while the C compiles):
    per check, the sampled inputs and what the symbolic model, the Lagrangian or the NumPy step gives there."""

    kernels: dict[str, tuple[list, list[np.ndarray]]] = field(default_factory=dict)  # name -> (samples, values)
    derived: dict[str, tuple[list, list[np.ndarray]]] = field(default_factory=dict)  # "M_vs_derived" -> ...
    step: list[tuple] = field(default_factory=list)  # per state: (q, q̇, x̄_d, ẋ̄_d, ẍ̄_d), (status, τ, Δφ̂)


def references(derivation: Derivation, kernels: list[Kernel], seed: int = 0) -> References:
    """Every sample `verify` compares at and the reference values there (none of them reads the generated
    code: SymEngine's graph, the compiled Lagrangian, `controller.reference_outcome`)."""
    robot, params = derivation.robot, derivation.parameterization
    rng = np.random.default_rng(seed)
    joint_types = [j.type for j in robot.joints]
    symbolic = {k.name: _symbolic(derivation, k) for k in kernels}
    nominal = params.nominal  # a property that converts the exact values: once
    refs = References()
    for kernel in kernels:
        samples = [random_inputs(kernel, joint_types, nominal, rng) for _ in range(SAMPLES)]
        refs.kernels[kernel.name] = (samples, list(symbolic[kernel.name].batch(
            np.array([np.concatenate(s) for s in samples]))))
    refs.derived.update(_direct_model_references(derivation, rng, joint_types))
    refs.derived.update(_regressor_references(derivation, kernels, rng, joint_types))
    # the step's states from a generator of their own: how many samples the kernels above draw (one more
    # kernel, another output) does not move them
    refs.step = _step_references(derivation, symbolic, np.random.default_rng([seed, 1]), joint_types)
    return refs


def verify(derivation: Derivation, kernels: list[Kernel], code: BuiltCode, real: str,
           refs: References | None = None) -> Verification:
    """Compare C and Python with the references (`references`, computed here unless given); raise
    VerificationError beyond the tolerance."""
    refs = refs or references(derivation, kernels)
    result = Verification(stack_bytes=code.stack_bytes, compiler=code.compiler, reduced=code.reduced)
    c, py = code.c, code.python
    by_name = {k.name: k for k in kernels}
    floor = _inertia_floor(refs, real)
    for kernel in kernels:
        samples, reference = refs.kernels[kernel.name]
        result.errors[kernel.name] = _errors(kernel, samples, reference, c, py, floor.get(kernel.name, 0.0))
    for check, (samples, reference) in refs.derived.items():
        kernel = by_name[check.removesuffix("_vs_derived")]
        result.errors[check] = _errors(kernel, samples, reference, c, py, floor.get(kernel.name, 0.0))
    result.errors.update(_step_errors(derivation, refs.step, c, py))
    worst = result.worst()
    if worst > TOLERANCE[real]:
        bad = {f: e for f, e in result.errors.items() if max(e.values(), default=0) > TOLERANCE[real]}
        raise VerificationError(f"generated code differs from the symbolic model beyond {TOLERANCE[real]:g}: {bad}")
    return result


def _inertia_floor(refs: References, real: str) -> dict[str, float]:
    """The least scale of each of `SCALED_BY_INERTIA`'s errors: where ROUNDING_TERMS ulps of M's largest
    entry over its samples reach the tolerance (none without an M kernel)."""
    samples = refs.kernels.get("M", ([], []))[1]
    inertia = max((float(np.abs(r).max()) for r in samples), default=0.0)
    return dict.fromkeys(SCALED_BY_INERTIA, ROUNDING_TERMS * EPSILON[real] / TOLERANCE[real] * inertia)


def _errors(kernel: Kernel, samples: list, reference: list[np.ndarray], c: _KernelCalls | None,
            py: ModuleType | None, floor: float = 0.0) -> dict[str, float]:
    """Relative error of the C and the Python function of ``kernel`` (all outputs stacked; the
    scale at least ``floor``: `SCALED_BY_INERTIA`)."""
    row = {}
    if c is not None:
        row["c"] = relative_error([np.concatenate([o.ravel() for o in c.call(kernel, *s)]) for s in samples],
                                  reference, floor)
    if py is not None:
        row["python"] = relative_error([_flat(getattr(py, kernel.python_name)(*s)) for s in samples], reference,
                                       floor)
    return row


def _flat(result: np.ndarray | tuple) -> np.ndarray:
    """One vector from a Python function's result (a tuple for several outputs)."""
    parts = result if isinstance(result, tuple) else (result,)
    return np.concatenate([np.ravel(p) for p in parts])


def _symbolic(derivation: Derivation, kernel: Kernel) -> Callable[..., np.ndarray]:
    """The kernel's SymEngine expressions evaluated numerically, outputs stacked: f(*arrays) on one
    state, f.batch on N stacked ones.  Independent of CasADi and of the C: `numeric.GraphEvaluator`
    walks the SymEngine graph itself (no CSE, no compile: LLVM-compiling every kernel took most of
    a 10-joint arm's generate)."""
    args = [s for group in kernel.symbols for s in group]
    evaluate = derivation.evaluator(args, kernel.expressions)

    def stacked(*arrays: np.ndarray) -> np.ndarray:
        return evaluate.batch(np.concatenate([np.ravel(a) for a in arrays])[None, :])[0]

    stacked.batch = evaluate.batch  # type: ignore[attr-defined]
    return stacked


def _direct_model_references(derivation: Derivation, rng, joint_types) -> dict[str, tuple[list, list]]:
    """M, Vm, G through the base parameters at φ = nominal against the Lagrangian model with the
    standard parameters (no base-parameter grouping on the reference side)."""
    params, n = derivation.parameterization, derivation.robot.n
    nominal, phi_std = params.nominal, np.array([float(v) for v in params.standard_nominal])
    found = {}
    for name in ("M", "Vm", "G"):
        samples, states = [], []
        for _ in range(SAMPLES):
            q = random_configurations(joint_types, 1, rng)[0]
            qd = rng.uniform(-2, 2, n)
            samples.append([q, qd, nominal] if name == "Vm" else [q, nominal])
            states.append((q, qd))
        q_all, qd_all = (np.array(column) for column in zip(*states, strict=True))
        values = derivation.lagrangian_dynamics(name, q_all, qd_all, phi_std)  # all states in one call
        found[f"{name}_vs_derived"] = (samples, list(values.reshape(SAMPLES, -1)))
    return found


def _regressor_references(derivation: Derivation, kernels, rng, joint_types) -> dict[str, tuple[list, list]]:
    """Y, Ȳ, τ and h (printed from the Newton–Euler graph) against the Lagrangian Y, Ȳ, Y·φ and
    Y(q, q̇, 0)·φ, all read off the one compiled Lagrangian Ȳ_std (Y = Ȳ at q̇_r = q̇, q̈_r = q̈)."""
    params = derivation.parameterization
    by_name = {k.name: k for k in kernels}
    kept, nominal = params.kept_columns, params.nominal

    def reference(name: str, samples: list[list[np.ndarray]]) -> list[np.ndarray]:
        """The Lagrangian values at all ``samples`` of one check, from one batched Ȳ_std."""
        arrays = [np.array(column) for column in zip(*samples, strict=True)]  # per input, states × size
        if name == "Ybar":
            return list(derivation.lagrangian_standard(*arrays)[:, :, kept].reshape(len(samples), -1))
        q, qd = arrays[:2]
        if name == "bias":  # h = Y(q, q̇, 0) φ = Vm q̇ + G + friction
            y, phi = derivation.lagrangian_standard(q, qd, qd, np.zeros_like(q))[:, :, kept], arrays[2]
        else:
            y = derivation.lagrangian_standard(q, qd, qd, arrays[2])[:, :, kept]
            if name == "Y":
                return list(y.reshape(len(samples), -1))
            phi = arrays[3]
        return list((y @ phi[:, :, None])[:, :, 0])

    found = {}
    for name in ("Y", "Ybar", "tau", "bias"):
        samples = [random_inputs(by_name[name], joint_types, nominal, rng) for _ in range(SAMPLES)]
        found[f"{name}_vs_derived"] = (samples, reference(name, samples))
    return found


def _step_references(derivation: Derivation, symbolic, rng, joint_types) -> list[tuple]:
    """One step's inputs and `reference_outcome` (status, τ, Δφ̂) at well-conditioned random states.

    x̄, J̄, J̄̇ are the symbolic kernels', evaluated over all states at once; Ȳ at the step's own q̇_r,
    q̈_r is the Lagrangian's (`Derivation.lagrangian_standard`, the kept columns), known only inside
    the step."""
    params, settings = derivation.parameterization, derivation.controller
    n, kept = params.robot.n, params.kept_columns
    limits = [j.limits for j in params.robot.joints]
    jbar_q = derivation.function("Jbar")  # J̄(q, q̇), compiled for `generate`'s early test
    states = well_conditioned_states(lambda q: jbar_q(q, np.zeros(n)), joint_types, rng, params.robot.path, limits)
    angles = params.robot.angle_components
    draws = []  # per state, in the order they have always been drawn: q̇, x̄_d, its two rates, the turns
    for _ in states:
        draws.append((*(rng.uniform(-1, 1, n) for _ in range(4)),
                      rng.integers(-1, 2, len(angles)) if angles else None))
    q_all, qd_all = np.array(states), np.array([d[0] for d in draws])
    xbars = symbolic["xbar"].batch(q_all)
    jbars = symbolic["Jbar"].batch(q_all).reshape(-1, n, n)
    jbar_dots = symbolic["Jbar_dot"].batch(np.concatenate([q_all, qd_all], axis=1)).reshape(-1, n, n)
    found = []
    for k, (q, (qd, xd, xd_dot, xd_ddot, turns)) in enumerate(zip(states, draws, strict=True)):
        # this state's x̄, J̄, J̄̇, evaluated above (the step asks for them at this q, q̇ only)
        f = KinematicsFunctions(
            xbar=lambda _q, k=k: xbars[k], Jbar=lambda _q, k=k: jbars[k],
            Jbar_dot=lambda _q, _qd, k=k: jbar_dots[k],
            Ybar=lambda *arrays: derivation.lagrangian_standard(*arrays)[:, kept], angles=angles)
        xd = xbars[k] + 0.05 * xd
        if angles:  # desired angles a turn away: the wrap of e (Eq. 14) must bring them back
            xd[list(angles)] += 2 * np.pi * turns
        status, tau, phi = reference_outcome(f, settings, settings.phi0, q, qd, xd, xd_dot, xd_ddot)
        found.append(((q, qd, xd, xd_dot, xd_ddot), (status, tau, phi - settings.phi0)))
    return found


def _step_errors(derivation: Derivation, step: list[tuple], c, py) -> dict[str, dict[str, float]]:
    """τ and φ̂ after one step of the C and the Python against the references (`_step_references`).

    Statuses are compared first: a differing status is an infinite error; where both sides agree
    on a nonzero status the documented outcome (τ = 0, φ̂ unchanged) is what is compared, so an
    overflow that both report (gains such as α = 1e300) is agreement, not a difference."""
    phi0 = derivation.controller.phi0
    values: dict[str, list] = {"c": [], "python": []}
    for inputs, (status, _tau, _dphi) in step:
        if c is not None:
            state = c.init()
            status_c, tau_c = c.step(state, *inputs)
            values["c"].append(_outcome(status, status_c, tau_c, np.array(state.phi[:]) - phi0))
        if py is not None:
            state = py.init()
            status_py, tau_py = py.step(state, *inputs)
            values["python"].append(_outcome(status, status_py, tau_py, np.asarray(state.phi) - phi0))
    errors = {}
    for part, name in ((1, "step_tau"), (2, "step_phi_update")):
        ref = [r[part] for _inputs, r in step]
        errors[name] = {lang: _nan_safe(relative_error([v[part - 1] for v in got], ref))
                        for lang, got in values.items() if got}
    return errors


def well_conditioned_states(jbar: Callable[[np.ndarray], np.ndarray], joint_types: list[str],
                            rng: np.random.Generator, label: str,
                            limits: list[tuple[float, float] | None] | None = None) -> list[np.ndarray]:
    """SAMPLES random configurations with cond(J̄) ≤ WELL_CONDITIONED (Skeel, see `numeric`), from
    at most SAMPLES / MIN_WELL_CONDITIONED_FRACTION candidates: a bounded search, and the same
    acceptance as `symgen check` (which fails an arm for which this cannot succeed)."""
    candidates = int(np.ceil(SAMPLES / MIN_WELL_CONDITIONED_FRACTION))
    search = np.random.default_rng(rng.integers(2**63))
    chosen = []
    for q in random_configurations(joint_types, candidates, search, limits):
        if skeel_condition(jbar(q)) <= WELL_CONDITIONED:
            chosen.append(q)
            if len(chosen) == SAMPLES:
                return chosen
    raise VerificationError(
        f"{label}: J̄ is well conditioned (cond ≤ {WELL_CONDITIONED:g}, Skeel's, independent of the task's "
        f"units) at only {len(chosen)} of {candidates} random configurations: the step cannot be verified "
        "(`symgen check` fails this arm too: a subtask may repeat the task, or the task be degenerate)")


def _outcome(expected: int, status: int, tau: np.ndarray, dphi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The generated step's (τ, Δφ̂); NaN (an infinite error) when its status is not the reference's."""
    if status != expected:
        return np.full_like(tau, np.nan), np.full_like(dphi, np.nan)
    return tau, dphi


def _nan_safe(error: float) -> float:
    return float("inf") if not np.isfinite(error) else error
