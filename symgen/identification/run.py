"""`symgen identify`: the steps in order, from the logs to the identified file's text and the report.

Part of the identification stage.  Every log is read and checked before anything is derived or
generated (a bad log is one `BadLogError` line and nothing is written); then the prior's regressor,
the filtered samples stacked, the identifiability test, OLS, WLS and (``physical``) the LMI estimate,
the validation logs, and the identified file's text.

May import: description, errors, the modules of its own package.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from ..description import Robot
from ..errors import printable
from . import estimation, filtering, physical, report, robot_file
from .log import Log, LogError, read_log
from .model import IdentificationModel, identification_model, link_slices


class BadLogError(ValueError):
    """A log, or the logs together, that cannot be identified from (exit 2)."""


@dataclass
class Stacked:
    W: np.ndarray
    b: np.ndarray
    samples: list[filtering.Filtered]


@dataclass
class Identification:
    model: IdentificationModel
    method: str
    ols: estimation.Estimate
    wls: estimation.Estimate
    phi: np.ndarray  # the written estimate (the method's)
    bounds: tuple[np.ndarray, np.ndarray]
    physical: physical.PhysicalEstimate | None
    residual: dict[str, np.ndarray]  # method -> relative RMS residual per joint on the fitted logs
    validation: dict[str, dict[str, np.ndarray]]  # log -> method -> relative RMS error per joint
    robot_text: str
    report: dict
    plots_data: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    valid: bool = True


def read_logs(paths: list[str], n: int) -> list[Log]:
    try:
        return [read_log(path, n) for path in paths]
    except LogError as exc:
        raise BadLogError(str(exc)) from None


def stack(model: IdentificationModel, logs: list[Log]) -> Stacked:
    """The filtered samples of every log, through Y: W (K·n × p) and b (K·n)."""
    blocks, torques, samples = [], [], []
    for log in logs:
        filtered = filtering.condition_log(log)
        if filtered.kept * model.n < 2 * model.p or filtered.kept < 20:
            raise BadLogError(f"{printable(log.path)}: too few samples: {filtered.kept} left after the filter's "
                              f"edges (cut-off {filtered.cutoff:.3g} Hz; a log of at least {4 / filtered.cutoff:.3g} s "
                              f"is needed for the {model.p} base parameters)")
        Y = filtered.parallel(model.regressor(filtered.q, filtered.qd, filtered.qdd))
        blocks.append(Y.reshape(-1, model.p))
        torques.append(filtered.tau[filtered.keep].reshape(-1))
        samples.append(filtered)
    return Stacked(np.vstack(blocks), np.concatenate(torques), samples)


def predicted_errors(Y: np.ndarray, tau: np.ndarray, estimates: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {method: report.rms_error_per_joint(tau, Y @ phi) for method, phi in estimates.items()}


def filtered_regressor(model: IdentificationModel, samples: filtering.Filtered) -> tuple[np.ndarray, np.ndarray]:
    """The kept samples' filtered regressor (K, n, p) and torque (K, n)."""
    Y = samples.parallel(model.regressor(samples.q, samples.qd, samples.qdd))
    return Y, samples.tau[samples.keep]


def identify(robot: Robot, logs: list[str], validate: list[str], method: str, stages: Any) -> Identification:
    """symgen identify's steps in order: the logs read and checked, the prior's regressor, the filtered
    samples stacked, identifiability, OLS and WLS, (``physical``) the LMI estimate, the validation logs,
    the identified file's text and the report; a log that cannot be identified from is a BadLogError."""
    fitted, checks = read_logs(logs, robot.n), read_logs(validate, robot.n)  # bad input before any work
    seconds = {}
    with _timed(seconds, "regressor"), stages("regressor (generated C, cached)"):
        model = identification_model(robot)
    with _timed(seconds, "filter_and_stack"), stages(f"filter and stack {sum(len(log.t) for log in fitted)} samples"):
        stacked = stack(model, fitted)
    _check_identifiable(stacked, model, logs)
    with _timed(seconds, "least_squares"), stages("least squares (OLS, WLS)"):
        ols = estimation.ordinary(stacked.W, stacked.b, model.n)
        wls = estimation.weighted(stacked.W, stacked.b, model.n)
    consistent = _physical_estimate(model, stacked, ols, wls, logs, stages, seconds) if method == "physical" else None
    estimates = {"ols": ols.phi, "wls": wls.phi, **({"physical": consistent.phi} if consistent is not None else {})}
    phi, bounds = _written_estimate(estimates, method, ols, wls, logs)
    residual = _residuals(stacked, model, estimates)
    validation, validation_plots = _validation(model, checks, estimates, phi)
    plots = [_fitted_plot(stacked, model, logs[0], phi), *validation_plots]
    text = _identified_text(robot, model, phi, bounds, consistent, logs, method)
    result = Identification(model, method, ols, wls, phi, bounds, consistent, residual, validation, text, {}, plots,
                            _links_valid(model, consistent))
    result.report = _report(result, stacked, seconds)
    return result


@contextmanager
def _timed(seconds: dict[str, float], key: str) -> Iterator[None]:
    """``seconds[key]``: the wall time of the block (not recorded when it raises)."""
    begin = time.perf_counter()
    yield
    seconds[key] = time.perf_counter() - begin


def _named(logs: list[str]) -> str:
    """The logs as a BadLogError names them."""
    return ", ".join(printable(p) for p in logs)


def _check_identifiable(stacked: Stacked, model: IdentificationModel, logs: list[str]) -> None:
    """The base parameters identifiable from the stacked samples of ``logs``, else a BadLogError."""
    try:
        estimation.check_identifiable(stacked.W, model.names)
    except estimation.IdentifiabilityError as exc:
        raise BadLogError(f"{_named(logs)}: {exc}") from None


def _physical_estimate(model: IdentificationModel, stacked: Stacked, ols: estimation.Estimate,
                       wls: estimation.Estimate, logs: list[str], stages: Any,
                       seconds: dict[str, float]) -> physical.PhysicalEstimate:
    """The LMI estimate, weighted as WLS; a least-squares estimate that is not finite is refused first."""
    with _timed(seconds, "physical"):
        if not all(np.isfinite(v).all() for v in (ols.phi, wls.phi, wls.joint_sigma)):  # cvxpy's input
            raise BadLogError(f"{_named(logs)}: the least-squares estimate is not finite "
                              "(torques and positions in SI units?)")
        with stages("physically consistent estimate (LMIs, cvxpy)"):
            return physical.solve(model, stacked.W, stacked.b, estimation.row_weights(wls, len(stacked.b)))


def _written_estimate(estimates: dict[str, np.ndarray], method: str, ols: estimation.Estimate,
                      wls: estimation.Estimate, logs: list[str]) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """The method's estimate and its confidence bounds (σ of WLS, or of OLS for ``ols``), all finite."""
    phi = estimates[method]
    sigma = wls.sigma if method != "ols" else ols.sigma
    bounds = estimation.confidence_bounds(phi, sigma)
    if not all(np.isfinite(v).all() for v in (*estimates.values(), ols.sigma, wls.sigma, *bounds)):
        raise BadLogError(f"{_named(logs)}: the estimate is not finite (torques and positions in SI units?)")
    return phi, bounds


def _validation(model: IdentificationModel, checks: list[Log], estimates: dict[str, np.ndarray],
                phi: np.ndarray) -> tuple[dict[str, dict[str, np.ndarray]], list[tuple]]:
    """Per validation log, each estimate's relative RMS error per joint, and its torque plot's data."""
    validation, plots = {}, []
    for log in checks:
        samples = filtering.condition_log(log)
        Y, tau = filtered_regressor(model, samples)
        validation[log.path] = predicted_errors(Y, tau, estimates)
        plots.append((log.path, samples.t[samples.keep], tau, Y @ phi))
    return validation, plots


def _fitted_plot(stacked: Stacked, model: IdentificationModel, path: str, phi: np.ndarray) -> tuple:
    """The torque plot's data of the first fitted log (``path``): its kept samples, measured and predicted."""
    first = stacked.samples[0]
    count = first.kept
    return (path, first.t[first.keep], stacked.b[:count * model.n].reshape(count, model.n),
            (stacked.W[:count * model.n] @ phi).reshape(count, model.n))


def _identified_text(robot: Robot, model: IdentificationModel, phi: np.ndarray, bounds: tuple[np.ndarray, np.ndarray],
                     consistent: physical.PhysicalEstimate | None, logs: list[str], method: str) -> str:
    """The identified robot file: the prior's with the estimate, under a header naming the logs."""
    data = robot_file.identified_data(robot, model, phi, bounds, consistent.phi_std if consistent else None)
    return robot_file.identified_text(data, robot_file.header_lines(Path(robot.path), logs, method))


def _links_valid(model: IdentificationModel, consistent: physical.PhysicalEstimate | None) -> bool:
    """Every link's ten parameters of the LMI estimate a physical inertia (True without one)."""
    return consistent is None or all(physical.link_is_valid(consistent.phi_std[s:s + 10])
                                     for s, _ in link_slices(model))


def _residuals(stacked: Stacked, model: IdentificationModel, estimates: dict[str, np.ndarray]) -> dict:
    measured = stacked.b.reshape(-1, model.n)
    return {method: report.rms_error_per_joint(measured, (stacked.W @ phi).reshape(-1, model.n))
            for method, phi in estimates.items()}


def _report(result: Identification, stacked: Stacked, seconds: dict) -> dict:
    model = result.model
    rows = []
    for k, name in enumerate(model.names):
        rows.append({"name": name, "prior": float(model.prior_base[k]), "ols": float(result.ols.phi[k]),
                     "wls": float(result.wls.phi[k]), "sigma": float(result.wls.sigma[k]),
                     "relative_sigma_percent": float(result.wls.relative_sigma[k]),
                     "physical": float(result.physical.phi[k]) if result.physical else None,
                     "bounds": [float(result.bounds[0][k]), float(result.bounds[1][k])]})
    filters = [{"cutoff_hz": s.cutoff, "band_hz": s.band, "decimation": s.decimation, "samples": s.kept}
               for s in stacked.samples]
    return {"generator": "symgen identify", "robot": model.robot.name, "method": result.method,
            "rows": int(stacked.W.shape[0]), "condition_number": result.ols.condition, "filters": filters,
            "parameters": rows,
            "residual_relative_rms": {m: v.tolist() for m, v in result.residual.items()},
            "validation_relative_rms": {path: {m: v.tolist() for m, v in errors.items()}
                                        for path, errors in result.validation.items()},
            "physical": None if result.physical is None else {
                "solver": result.physical.solver, "status": result.physical.status, "valid_links": result.valid},
            "seconds": dict(seconds)}


def write_plots(result: Identification, output: Path) -> list[Path]:
    written = []
    for k, (source, t, measured, predicted) in enumerate(result.plots_data):
        path = output.with_name(f"{output.stem}.torque{k + 1}.png")
        title = f"{'fitted' if k == 0 else 'validation'}: {Path(source).name} ({result.method})"
        if report.save_figure(path, report.torque_plot(t, measured, predicted, title)):
            written.append(path)
    return written


def print_summary(result: Identification, args: Any, out: TextIO) -> None:
    model = result.model
    print(f"symgen identify {printable(model.robot.path)}  ({model.robot.name}: n = {model.n}, p = {model.p}, "
          f"{result.report['rows']} regressor rows, cond(W) = {result.ols.condition:.4g}, method {result.method})",
          file=out)
    print(f"  {'name':<8} {'prior':>12} {'ols':>12} {'wls':>12} {'σ (wls)':>10} {'rel σ %':>8}"
          + (f" {'physical':>12}" if result.physical else ""), file=out)
    for row in result.report["parameters"]:
        line = (f"  {row['name']:<8} {row['prior']:>12.5g} {row['ols']:>12.5g} {row['wls']:>12.5g} "
                f"{row['sigma']:>10.2g} {row['relative_sigma_percent']:>8.2g}")
        if result.physical:
            line += f" {row['physical']:>12.5g}"
        print(line, file=out)
    for method, errors in result.residual.items():
        print(f"  residual ({method}), RMS per joint relative to the torque's: "
              + ", ".join(f"{100 * e:.2f} %" for e in errors), file=out)
    for path, by_method in result.validation.items():
        for method, errors in by_method.items():
            print(f"  validation {printable(path)} ({method}): " + ", ".join(f"{100 * e:.2f} %" for e in errors),
                  file=out)
    if result.physical:
        print(f"  physical: {result.physical.solver} {result.physical.status}; every link's inertia "
              + ("valid" if result.valid else "NOT valid"), file=out)
