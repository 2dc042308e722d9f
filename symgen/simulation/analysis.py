"""What a run shows: task and subtask errors, torques, the estimates, and the Lyapunov function of Eq. (25).

Part of the simulation stage (the last of the flow); imports NumPy, the description and the siblings
:mod:`.loop` (for the result type) and :mod:`.spec` (x̄ from the plant, the rows' kinds and labels).
Along the run the Lyapunov function of the paper, Eq. (25),
V = ½eᵀe + ½rᵀM r + ½φ̃ᵀΓ⁻¹φ̃ with φ̃ = φ − φ̂ (Eq. 22), is evaluated with the true M (Pinocchio)
and the true base parameters φ (the nominal values of the generated metadata); by Eq. (29) it is
non-increasing for the continuous-time loop.  x̄ is recomputed from the plant's end-effector
point, independently of the generated kinematics.

The verdict (:func:`judge`): "converged" when every criterion of `simulation.pass` holds, else the
first that fails in the order of ``VERDICTS`` (diverged, unstable, saturated, joint_limits,
not_converged, step_error); docs/simulation.md, "The verdict", has the criteria and their defaults.

May import: controller, description, the modules of its own package.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..controller import wrap_angle
from ..description import Robot
from ..description.sections import PassCriteria
from .loop import SimulationResult
from .spec import UNITS, row_kinds, row_labels, task_values

# The verdict of a run: "converged" when every criterion of `simulation.pass` holds, else the first
# failure in this order (docs/simulation.md, "The verdict"); the exit status of `symgen simulate`
# is 0 only for "converged".
VERDICTS = ("diverged", "unstable", "saturated", "joint_limits", "not_converged", "step_error")
CONVERGED = "converged"
STATUS_NAMES = ("OK", "SINGULAR", "NONFINITE_INPUT", "NONFINITE_RESULT", "BAD_CONFIG")
JOINT_LIMIT_SLACK = 1e-9  # rad (m): round-off allowed at a joint limit
# V of Eq. (25) below this is round-off, not growth: ½eᵀe of a 1 µm (1 µrad) error in every row of x̄, per
# row; a run that holds x̄(q0) exactly starts at V(0) ~ 1e-30, where a relative rule alone reads noise as growth
V_ROUND_OFF_PER_ROW = 0.5 * 1e-6 ** 2
SCALE = {"position": (1e3, "mm"), "angle": (1e3, "mrad"), "dimensionless": (1e3, "1e-3")}  # how rows are shown


def wrapped(robot: Robot, error: np.ndarray) -> np.ndarray:
    """e with its Euler-angle components wrapped to (−π, π], as the controller wraps them."""
    if not robot.angle_components:
        return error
    error = np.array(error, dtype=float)
    rows = list(robot.angle_components)
    error[..., rows] = wrap_angle(error[..., rows])
    return error


@dataclass(frozen=True)
class Lyapunov:
    """Along a run: e (Eq. 14), r = q̇_r − q̇ with q̇_r of Eq. (16), and V of Eq. (25)."""

    e: np.ndarray
    r: np.ndarray
    V: np.ndarray
    singular: np.ndarray  # per sample: J̄ exactly singular there, so r and V are not defined (NaN)


def lyapunov(result: SimulationResult) -> Lyapunov:
    """e, r and V = ½eᵀe + ½rᵀM r + ½φ̃ᵀΓ⁻¹φ̃ at every sample, with the true M and φ (not the controller's)."""
    ctrl, plant = result.module, result.plant
    n = result.robot.n
    adapted = (result.Gamma > 0) if result.adapt else np.zeros_like(result.Gamma, dtype=bool)
    gamma_inv = np.where(adapted, 1.0 / np.where(adapted, result.Gamma, 1.0), 0.0)
    samples = len(result.t)
    e, r, V = np.empty((samples, n)), np.empty((samples, n)), np.empty(samples)
    singular = np.zeros(samples, dtype=bool)
    phi_true = result.phi_true
    for k in range(samples):
        x, jbar, _ = ctrl.kinematics(result.q[k], result.qd[k])
        e[k] = wrapped(result.robot, result.xbar_d[k] - x)
        try:
            r[k] = np.linalg.solve(jbar, result.xbar_d_dot[k] + result.alpha * e[k]) - result.qd[k]
        except np.linalg.LinAlgError:  # J̄ exactly singular at this sample: r (Eq. 16), hence V, undefined
            r[k], singular[k] = np.nan, True
        tilde = phi_true - result.phi[k]  # Eq. (22)
        M = plant.mass_matrix(result.q[k])
        V[k] = 0.5 * e[k] @ e[k] + 0.5 * r[k] @ M @ r[k] + 0.5 * tilde @ (gamma_inv * tilde)
    return Lyapunov(e=e, r=r, V=V, singular=singular)


def _stats(values: np.ndarray, mask: np.ndarray) -> dict[str, list[float]]:
    window = values[mask]
    return {"max_abs_after_settle": np.abs(window).max(axis=0).tolist(),
            "rms_after_settle": np.sqrt((window ** 2).mean(axis=0)).tolist(),
            "final": values[-1].tolist()}


def summarize(result: SimulationResult) -> tuple[dict, dict[str, np.ndarray]]:
    """summary.json content (with the verdict, see :func:`judge`) and the derived time series (x̄, e, r, V)."""
    # an overflow (V of a 1e308 reference, say) is judged by `judge` as a non-finite V, not printed as
    # NumPy's RuntimeWarning lines on stderr, where the one line of the verdict goes
    with np.errstate(all="ignore"):
        return _summarize(result)


def _summarize(result: SimulationResult) -> tuple[dict, dict[str, np.ndarray]]:
    """`summarize`'s work: the run's series from the plant, the verdict, then summary.json's entries in order."""
    robot, m = result.robot, result.robot.m
    xbar = task_values(robot, result.plant, result.q)  # independent of the generated kinematics
    ly = lyapunov(result)
    error = wrapped(robot, result.xbar_d - xbar)
    settle = min(result.spec.settle_time, result.t[-1])
    mask = result.t >= settle
    kinds, labels = row_kinds(robot), row_labels(robot)
    verdict = judge(result, error, ly.V, kinds, ly.singular)
    summary = {
        "robot": robot.name, "source": robot.path, "controller": result.controller,
        "generated_from": str(result.source),
        "verdict": verdict.verdict, "verdict_detail": verdict.detail,
        "final_task_error": float(np.linalg.norm(error[-1, :m])),
        **_run_settings(result, settle),
        "task_error": {**_error_rows(labels[:m], kinds[:m], error[:, :m], mask),
                       "max_norm_after_settle": float(np.linalg.norm(error[mask, :m], axis=1).max())},
        "subtask_error": _error_rows(labels[m:], kinds[m:], error[:, m:], mask),
        "torque": _torque_summary(result),
        **_estimates(result),
        "lyapunov": _lyapunov_summary(result.t, ly.V, mask),
        "kinematics_agreement": float(np.abs(wrapped(robot, xbar - (result.xbar_d - ly.e))).max()),
        "status_counts": {str(s): int((result.status == s).sum()) for s in np.unique(result.status)},
        "wall_time": result.wall_time, "real_time_factor": float(result.t[-1] / result.wall_time),
        "diverged_at": verdict.diverged_at, "diverged_reason": verdict.diverged_reason,
        "criteria": verdict.criteria, "failed": verdict.failed, "pass": _settings(result.spec.criteria),
    }
    return summary, {"xbar": xbar, "error": error, "e": ly.e, "r": ly.r, "V": ly.V}


def _run_settings(result: SimulationResult, settle: float) -> dict:
    """How the run was made: its length and periods, the plant and its integrator, the reference, q(0)."""
    robot = result.robot
    return {
        "duration": float(result.t[-1]), "dt": result.dt, "plant_step": result.dt / result.spec.substeps,
        "plant": result.plant.name,
        "plant_file": None if result.plant_robot is None else result.plant_robot.path,
        "phi_true_from": ("the robot file's nominal values" if result.plant_phi is None else
                          "the plant file's dynamics, least squares through Y (relative residual "
                          f"{result.plant_phi_residual:.2g})"),
        "integrator": ("time-stepping with set-valued dry friction, RK4 for the rest (fixed step)"
                       if result.plant.name == "pinocchio" and result.plant.coulomb.any() else "RK4 (fixed step)")
                      + ", zero-order hold on tau",
        "steps": len(result.tau),
        "settle_time": float(settle),
        "reference": "simulation.task" if robot.simulation is not None and robot.simulation.task is not None
                     else "x̄(q0) held (no simulation.task)",
        "q0": result.q[0].tolist(),
    }


def _error_rows(labels: list[str], kinds: list[str], error: np.ndarray, mask: np.ndarray) -> dict:
    """The task's or the subtasks' rows of x̄_d − x̄: each row's expression, kind and unit, and the statistics."""
    return {"names": labels, "kinds": kinds, "units": [UNITS[k] for k in kinds], **_stats(error, mask)}


def _torque_summary(result: SimulationResult) -> dict:
    """The peak |τ| per joint, the limits in force (None: unlimited) and the time each joint was clipped."""
    return {"peak_abs": np.abs(result.tau).max(axis=0).tolist(),
            "limit": [None if not np.isfinite(v) else float(v) for v in result.torque_limit],
            "time_saturated": [float(((result.saturated >> i) & 1).sum() * result.dt) for i in range(result.robot.n)],
            "time_any_saturated": float((result.saturated != 0).sum() * result.dt)}


def _estimates(result: SimulationResult) -> dict:
    """φ̂ at the end and at the start, the true φ, and the names of the adapted parameters (Γ_i > 0, adapt on)."""
    names = result.names
    return {"phi_hat_final": dict(zip(names, result.phi[-1].tolist(), strict=True)),
            "phi_hat_initial": dict(zip(names, result.phi[0].tolist(), strict=True)),
            "phi_true": dict(zip(names, result.phi_true.tolist(), strict=True)),
            "adapted": [name for name, g in zip(names, result.Gamma, strict=True) if g > 0 and result.adapt]}


def _lyapunov_summary(t: np.ndarray, V: np.ndarray, mask: np.ndarray) -> dict:
    """V of Eq. (25) along the run: at the start, the end, the settle time, and its largest increase
    between samples (Eq. 29 says there is none for the continuous-time loop)."""
    dV = np.diff(V)
    worst = int(np.argmax(dV)) if len(dV) else 0
    return {
        "V0": float(V[0]), "V_final": float(V[-1]), "V_max": float(V.max()),
        "V_at_settle": float(V[mask][0]), "V_max_after_settle": float(V[mask].max()),
        "max_increase": float(max(dV.max(), 0.0)) if len(dV) else 0.0,
        "max_increase_relative_to_V0": float(max(dV.max(), 0.0) / V[0]) if len(dV) and V[0] else 0.0,
        "max_increase_at": float(t[worst + 1]) if len(dV) and dV.max() > 0 else None,
        "increasing_samples": int((dV > 0).sum()),
    }


@dataclass(frozen=True)
class Verdict:
    """What `judge` found: the verdict, one phrase saying which criterion failed and when, and every criterion."""

    verdict: str  # CONVERGED or the first failure of VERDICTS
    detail: str
    at: float | None  # when the deciding criterion first failed (None: converged)
    failed: list[str]  # every failing criterion, in the order of VERDICTS
    criteria: dict[str, dict]  # name: {"passed", "value", "limit", "at", "detail"}
    diverged_at: float | None
    diverged_reason: str | None


def _settings(criteria: PassCriteria) -> dict:
    return {name: getattr(criteria, name) if not isinstance(getattr(criteria, name), tuple)
            else list(getattr(criteria, name)) for name in criteria.__dataclass_fields__}


def _first(flags: np.ndarray) -> int | None:
    hits = np.flatnonzero(flags)
    return int(hits[0]) if len(hits) else None


def judge(result: SimulationResult, error: np.ndarray, V: np.ndarray, kinds: list[str],
          singular: np.ndarray | None = None) -> Verdict:
    """The criteria of `simulation.pass` on a run, in the order of VERDICTS (error: x̄_d − x̄ from the plant,
    wrapped; V: Eq. 25 with the true M and φ; kinds: the row kinds of x̄; singular: the samples where J̄ is
    exactly singular, `Lyapunov.singular`)."""
    run = _Run(result, error, V, kinds, np.zeros(len(V), dtype=bool) if singular is None else singular)
    diverged = _divergence(run)
    checks = {"diverged": _diverged(run, diverged), "unstable": _unstable(run), "saturated": _saturated(run),
              "joint_limits": _joint_limits(run), "not_converged": _not_converged(run),
              "step_error": _step_error(run)}
    failed = [name for name in VERDICTS if not checks[name]["passed"]]
    first = failed[0] if failed else None
    return Verdict(verdict=first or CONVERGED, detail=checks[first]["detail"] if first else "every criterion holds",
                   at=checks[first]["at"] if first else None, failed=failed, criteria=checks,
                   diverged_at=diverged[0] if diverged else None, diverged_reason=diverged[1] if diverged else None)


@dataclass(frozen=True)
class _Run:
    """What `judge` reads of a run: the result, x̄_d − x̄ (wrapped), V (Eq. 25) and the rows' kinds."""

    result: SimulationResult
    error: np.ndarray
    V: np.ndarray
    kinds: list[str]
    singular: np.ndarray

    @property
    def criteria(self) -> PassCriteria:
        return self.result.spec.criteria

    @property
    def V0(self) -> float:
        return float(self.V[0])

    @property
    def floor(self) -> float:  # V's round-off: below it, no increase counts
        return V_ROUND_OFF_PER_ROW * self.result.robot.n


def _check(passed: bool, value: object, limit: object, at: float | None, detail: str) -> dict:
    """One criterion's entry of summary.json's `criteria`."""
    return {"passed": bool(passed), "value": value, "limit": limit, "at": at, "detail": detail}


def _divergence(run: _Run) -> tuple[float, str] | None:
    """The earliest cause of `diverged`, (time, why): the loop stopped (non-finite state, joint speed), V or
    the task error not finite, V beyond V_bound·V(0), a position row of the task error beyond max_task_error."""
    c, t, V, error, result = run.criteria, run.result.t, run.V, run.error, run.result
    causes: list[tuple[float, str]] = []
    if result.diverged_at is not None:
        causes.append((result.diverged_at, result.diverged_reason or "the loop stopped"))
    # V of Eq. (25) and the error must stay numbers: an inf or NaN compares false against every bound
    # below, so without this a run with V = inf at every sample passed every criterion
    k = _first(~(np.isfinite(V) & np.isfinite(error).all(axis=1)))
    if k is not None and run.singular[k] and np.isfinite(error[k]).all():
        causes.append((float(t[k]), f"J̄ is singular at t = {t[k]:.4g} s: q̇_r (Eq. 16), hence V (Eq. 25), "
                                    "is not defined there"))
    elif k is not None:
        which = "V (Eq. 25)" if not np.isfinite(V[k]) else "the task error"
        causes.append((float(t[k]), f"{which} is not finite at t = {t[k]:.4g} s ({V[k]:.3g}); a reference far "
                                    "beyond the arm, or an overflow in the step"))
    if c.V_bound is not None and run.V0 > 0:
        k = _first(V > c.V_bound * max(run.V0, run.floor))
        if k is not None:
            causes.append((float(t[k]), f"V = {V[k]:.3g} exceeds simulation.pass.V_bound = {c.V_bound:g} "
                                        f"times V(0) = {run.V0:.3g}"))
    position = [i for i in range(result.robot.m) if run.kinds[i] == "position"]
    if c.max_task_error is not None and position:
        big = np.abs(error[:, position]) > c.max_task_error
        k = _first(big.any(axis=1))
        if k is not None:
            i = position[int(np.argmax(big[k]))]
            causes.append((float(t[k]), f"|e_{i + 1}| = {abs(error[k, i]):.3g} m exceeds "
                                        f"simulation.pass.max_task_error = {c.max_task_error:g} m"))
    return min(causes) if causes else None


def _diverged(run: _Run, diverged: tuple[float, str] | None) -> dict:
    """1. diverged: no cause of `_divergence`."""
    c, V0 = run.criteria, run.V0
    return _check(diverged is None,
                  {"max_abs_qd": float(np.abs(run.result.qd).max()),
                   "V_max_over_V0": float(run.V.max() / V0) if V0 > 0 else None},
                  {"max_joint_speed": c.max_joint_speed, "V_bound": c.V_bound, "max_task_error": c.max_task_error},
                  diverged[0] if diverged else None, diverged[1] if diverged else "finite, within the bounds")


def _unstable(run: _Run) -> dict:
    """2. unstable: Eq. (29) says V does not increase; V may exceed V(0), and V(t_s) after the settle
    time t_s, by the fraction V_growth only (plus 1e-9 V(0) and V_ROUND_OFF_PER_ROW·n of round-off)."""
    c, t, V, V0 = run.criteria, run.result.t, run.V, run.V0
    if c.V_growth is None:
        return _check(True, None, None, None, "not checked (simulation.pass.V_growth: null)")
    settle = min(run.result.spec.settle_time, float(t[-1]))
    found = None
    for start in (0, int(np.searchsorted(t, settle - 1e-12))):
        ref = float(V[start])
        allowed = ref * (1 + c.V_growth) + 1e-9 * V0 + run.floor
        k = _first(V[start:] > allowed)
        if k is not None and found is None:
            k += start
            top = start + int(np.argmax(V[start:]))
            found = (float(t[k]), f"V (Eq. 25) rose from {ref:.4g} at t = {t[start]:g} s past (1 + "
                                  f"simulation.pass.V_growth = {c.V_growth:g}) times that at t = {t[k]:.4g} s, "
                                  f"up to {V[top]:.4g} at t = {t[top]:.4g} s")
    after = V[t >= settle]
    growth = float((after.max() - after[0]) / after[0]) if after[0] > 0 else 0.0
    return _check(found is None, {"V_max_over_V0": float(V.max() / V0) if V0 > 0 else None,
                                  "growth_after_settle": growth}, c.V_growth,
                  found[0] if found else None, found[1] if found else "V within the tolerance")


def _saturated(run: _Run) -> dict:
    """3. saturated: the fraction of controller periods in which any joint was clipped."""
    c, t, result = run.criteria, run.result.t, run.result
    steps = max(len(result.saturated), 1)
    clipped = result.saturated != 0
    fraction = float(clipped.sum() / steps)
    if c.saturated_fraction is None:
        return _check(True, fraction, None, None, "not checked (simulation.pass.saturated_fraction: null)")
    k = _first(clipped)
    bad = fraction > c.saturated_fraction
    return _check(not bad, fraction, c.saturated_fraction, float(t[k]) if bad and k is not None else None,
                  f"τ clipped in {clipped.sum()} of {len(result.saturated)} controller periods "
                  f"({100 * fraction:.3g} %, {clipped.sum() * result.dt:g} s of {t[-1]:g} s; first at t = "
                  f"{t[k]:g} s), more than simulation.pass.saturated_fraction = {c.saturated_fraction:g}"
                  if bad else f"clipped {100 * fraction:.3g} % of the time")


def _joint_limits(run: _Run) -> dict:
    """4. joint_limits: every joint with `limits` stays within them at every sample."""
    c, t, result = run.criteria, run.result.t, run.result
    limited = [(i, j.limits) for i, j in enumerate(result.robot.joints) if j.limits is not None]
    if not c.joint_limits or not limited:
        return _check(True, None, None, None, "not checked (simulation.pass.joint_limits: false)"
                      if not c.joint_limits else "no joint has limits")
    cols = [i for i, _ in limited]
    lo = np.array([lim[0] for _, lim in limited])
    hi = np.array([lim[1] for _, lim in limited])
    q = result.q[:, cols]
    beyond = np.maximum(lo - q, q - hi)
    outside = beyond > JOINT_LIMIT_SLACK
    k = _first(outside.any(axis=1))
    worst = float(beyond.max())
    if k is None:
        return _check(True, worst, 0.0, None, "every joint within its limits")
    a = int(np.argmax(outside[k]))
    i, kw = cols[a], int(np.argmax(beyond.max(axis=1)))
    return _check(False, worst, 0.0, float(t[k]),
                  f"q{i + 1} = {result.q[k, i]:.4g} at t = {t[k]:.4g} s is outside its limits "
                  f"[{lo[a]:g}, {hi[a]:g}] (at most {worst:.3g} beyond, at t = {t[kw]:.4g} s)")


def _not_converged(run: _Run) -> dict:
    """5. not_converged: |e_i| at the last sample within the tolerance of the row (per kind or per row)."""
    c, t, kinds, m = run.criteria, run.result.t, run.kinds, run.result.robot.m
    final = run.error[-1, :m]
    if c.final_task_error is None:
        return _check(True, float(np.linalg.norm(final)), None, None,
                      "not checked (simulation.pass.final_task_error: null)")
    tolerance = [c.final_task_error[i] if isinstance(c.final_task_error, tuple)
                 else c.final_task_error["angle" if kinds[i] != "position" else "position"] for i in range(m)]
    over = [i for i in range(m) if tolerance[i] is not None and not abs(final[i]) <= tolerance[i]]
    labels = row_labels(run.result.robot)
    detail = "every task row within its tolerance at the end"
    if over:
        i = over[0]
        unit = UNITS[kinds[i]]
        detail = (f"final task error |e({labels[i]})| = {abs(final[i]):.3g} {unit} at t = {t[-1]:g} s (the end) "
                  f"exceeds simulation.pass.final_task_error {tolerance[i]:g} {unit}"
                  + (f" ({len(over)} of {m} rows over)" if len(over) > 1 else ""))
    return _check(not over, [abs(float(v)) for v in final], tolerance, float(t[-1]) if over else None, detail)


def _step_error(run: _Run) -> dict:
    """6. step_error: every call of the generated step returned OK."""
    t, statuses = run.result.t, run.result.status
    k = _first(statuses != 0)
    if not run.criteria.steps_ok:
        return _check(True, None, None, None, "not checked (simulation.pass.steps_ok: false)")
    if k is None:
        return _check(True, 0, 0, None, "every step returned OK")
    code = int(statuses[k])
    name = STATUS_NAMES[code] if 0 <= code < len(STATUS_NAMES) else str(code)
    return _check(False, int((statuses != 0).sum()), 0, float(t[k]),
                  f"the step returned {name} at t = {t[k]:.4g} s ({int((statuses != 0).sum())} of {len(statuses)} "
                  f"steps not OK; simulation.pass.steps_ok)")


def _rows(values: list[float], kinds: list[str]) -> list[str]:
    return [f"{SCALE[k][0] * v:.4g}" for v, k in zip(values, kinds, strict=True)]


def print_summary(summary: dict, stream: Any = None) -> None:
    """The summary on ``stream`` (stdout): errors per row in its own unit (mm, mrad), torques, V, the verdict."""
    stream = stream or sys.stdout
    te, se_, tq, ly = summary["task_error"], summary["subtask_error"], summary["torque"], summary["lyapunov"]
    for title, part in (("task", te), ("subtask", se_)):
        if not part["names"]:
            continue
        rows = [f"{name} [{SCALE[kind][1]}] {mx} / {rms} / {fin}" for name, kind, mx, rms, fin in zip(
            part["names"], part["kinds"], _rows(part["max_abs_after_settle"], part["kinds"]),
            _rows(part["rms_after_settle"], part["kinds"]), _rows(part["final"], part["kinds"]), strict=True)]
        print(f"  {title} error after {summary['settle_time']:g} s (max / rms / final): {';  '.join(rows)}",
              file=stream)
    print(f"  peak |tau| [N m]: {', '.join(f'{v:.4g}' for v in tq['peak_abs'])};  saturated "
          f"{tq['time_any_saturated']:g} s", file=stream)
    print(f"  Lyapunov V: {ly['V0']:.4g} -> {ly['V_final']:.4g}, largest increase between samples "
          f"{ly['max_increase']:.3g} ({ly['max_increase_relative_to_V0']:.2g} of V(0))", file=stream)
    print(f"  wall time {summary['wall_time']:.1f} s ({summary['real_time_factor']:.2f}x real time)", file=stream)
    also = [f for f in summary["failed"][1:]]
    print(f"  verdict: {summary['verdict']} ({summary['verdict_detail']}"
          + (f"; also failed: {', '.join(also)}" if also else "") + ")", file=stream)
