"""Identification end to end: excite, log the true plant, identify, validate, close the loop.

For each arm: a prior with wrong inertias (tests/plant_logs.py ``wrong_prior``: masses and inertias off
by 15-50 %, no friction, rotor inertias halved); `symgen excite` on it (default period 10 s, 5 harmonics)
against random trajectories of the same class; a 20 s log of the true plant (Pinocchio with its friction
and armature, 1 % torque noise, 2^14-count encoders, no velocities) along the excitation; `symgen
identify` by each method; the validation error against the true torque (Pinocchio's inverse dynamics)
on an unseen random trajectory; the closed loop (`symgen simulate` on the true plant) started from the
prior's φ̂(0) and from the identified one.  Then a 10⁵-sample log (100 s at 1 kHz) of the 7-DOF arm,
identified with the wall time of each step.

    python benchmarks/identification.py            # measure, write benchmarks/results/identification.json
    python benchmarks/identification.py --table    # print the docs' tables from the results
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
RESULTS = ROOT / "benchmarks" / "results" / "identification.json"
ARMS = ("planar3", "planar3_drive", "planar4", "scara", "panda")
METHODS = ("ols", "wls", "physical")


def identify_arm(arm: str, folder: Path, long_log: bool = False) -> dict:
    import plant_logs

    from symgen.cli import main
    from symgen.description import load_robot
    from symgen.identification.excitation import Designer, design
    from symgen.identification.model import identification_model

    true = load_robot(ROOT / "robots" / f"{arm}.yaml")
    prior_path = folder / f"{arm}_prior.yaml"
    prior_path.write_text(plant_logs.wrong_prior((ROOT / "robots" / f"{arm}.yaml").read_text()))
    prior = load_robot(prior_path)
    start = time.perf_counter()
    model = identification_model(prior)
    regressor_seconds = time.perf_counter() - start
    start = time.perf_counter()
    excitation = design(model, prior)
    excite_seconds = time.perf_counter() - start
    t = np.arange(20001) * 0.001
    log = folder / f"{arm}_log.csv"
    log.write_text(plant_logs.csv_text(plant_logs.record(true, t, *excitation.trajectory.evaluate(t), seed=1)))
    designer = Designer(model, prior, 10.0, 5)
    unseen = designer.trajectory(designer.random(np.random.default_rng(777)))
    tv = np.arange(0, 10, 0.002)
    q, qd, qdd = unseen.evaluate(tv)
    measured = plant_logs.true_torque(true, q, qd, qdd)
    row = {"arm": arm, "n": true.n, "p": model.p, "condition_excite": excitation.condition,
           "condition_random_median": excitation.random_condition,
           "condition_random_best": min(excitation.random_conditions), "excite_seconds": excite_seconds,
           "regressor_seconds": regressor_seconds, "methods": {},
           "trajectory": excitation.trajectory.as_data(), "unseen": unseen.as_data()}
    for method in METHODS:
        out = folder / f"{arm}_{method}.yaml"
        start = time.perf_counter()
        status = main(["identify", str(prior_path), str(log), "-o", str(out), "--method", method, "--force",
                       "--no-plots", "-q"])
        seconds = time.perf_counter() - start
        report = json.loads(out.with_name(out.stem + ".report.json").read_text())
        phi = phi0_of(out)
        predicted = model.torque(phi, q, qd, qdd)
        error = np.sqrt(np.mean((predicted - measured) ** 2, axis=0) / np.mean(measured**2, axis=0))
        row["methods"][method] = {"status": status, "seconds": seconds, "steps": report["seconds"],
                                  "validation_percent": (100 * error).tolist(),
                                  "valid_links": (report["physical"] or {}).get("valid_links")}
    prior_error = np.sqrt(np.mean((model.torque(model.prior_base, q, qd, qdd) - measured) ** 2, axis=0)
                          / np.mean(measured**2, axis=0))
    row["prior_validation_percent"] = (100 * prior_error).tolist()
    row["loop"] = closed_loop(true, prior, model, folder / f"{arm}_physical.yaml")
    return row


def phi0_of(path: Path) -> np.ndarray:
    from symgen.derivation import Derivation
    from symgen.description import load_robot

    return Derivation(load_robot(path)).controller.phi0


def closed_loop(true, prior, model, identified: Path) -> dict:  # noqa: ANN001
    """`symgen simulate` of the true arm's controller on its plant, φ̂(0) the prior's or the identified,
    mapped by base-parameter name (the true file's parameters that the prior lacks start at 0)."""
    from symgen.derivation import Derivation
    from symgen.simulation.loop import simulate

    true_names = Derivation(true).parameterization.names
    prior_phi = dict(zip(model.names, model.prior_base, strict=True))
    prior_phi.update(dict(zip(Derivation(prior).parameterization.names, Derivation(prior).controller.phi0,
                              strict=True)))
    identified_phi = dict(zip(model.names, phi0_of(identified), strict=True))
    out = {}
    settle = true.simulation.settle_time if true.simulation and true.simulation.settle_time else None
    window = float(settle or true.simulation.duration)
    for label, estimate in (("prior", prior_phi), ("identified", identified_phi)):
        phi0 = np.array([estimate.get(name, 0.0) for name in true_names])
        start = time.perf_counter()
        result = simulate(true, phi0=phi0, duration=window)  # the transient: up to the settling time
        error, excess = task_error(result)
        out[label] = {"max_task_error_mm": 1e3 * float(error.max()),
                      "rms_task_error_mm": 1e3 * float(np.sqrt(np.mean(error**2))),
                      "max_excess_mm": 1e3 * float(excess.max()), "phi0": phi0.tolist(),
                      "window_s": window, "seconds": time.perf_counter() - start,
                      "diverged": result.diverged_at is not None}
    return out


def task_error(result) -> tuple[np.ndarray, np.ndarray]:  # noqa: ANN001
    """|x_d − x| of the task rows (not the subtasks) per sample, and how far the task error strays from
    the decay e(0)·exp(−α t) that an exact model gives (ė = −α e, Eq. 16 with r = 0): the part of the
    transient that the estimate's error causes."""
    m = result.robot.m
    xbar = np.array([result.module.xbar(q) for q in result.q[::5]])
    error = result.xbar_d[::5, :m] - xbar[:, :m]
    alpha = np.broadcast_to(np.asarray(result.alpha, dtype=float), (result.robot.n,))[:m]
    ideal = error[0] * np.exp(-np.outer(result.t[::5], alpha))
    return np.linalg.norm(error, axis=1), np.linalg.norm(error - ideal, axis=1)


def long_run(arm: str, folder: Path, trajectory_data: dict) -> dict:
    """10⁵ samples (100 s at 1 kHz) of the arm's excitation (its coefficients from the arm's row),
    identified by each method; wall times."""
    import plant_logs

    from symgen.cli import main
    from symgen.description import load_robot
    from symgen.identification.excitation import FourierTrajectory

    true = load_robot(ROOT / "robots" / f"{arm}.yaml")
    prior_path = folder / f"{arm}_prior.yaml"
    prior_path.write_text(plant_logs.wrong_prior((ROOT / "robots" / f"{arm}.yaml").read_text()))
    data = trajectory_data
    trajectory = FourierTrajectory(data["period"], np.array(data["center"]), np.array(data["a"]),
                                   np.array(data["b"]))
    t = np.arange(100_000) * 0.001
    log = folder / f"{arm}_long.csv"
    start = time.perf_counter()
    log.write_text(plant_logs.csv_text(plant_logs.record(true, t, *trajectory.evaluate(t), seed=3)))
    record_seconds = time.perf_counter() - start
    out = {"arm": arm, "samples": len(t), "record_seconds": record_seconds, "methods": {}}
    for method in METHODS:
        target = folder / f"{arm}_long_{method}.yaml"
        start = time.perf_counter()
        main(["identify", str(prior_path), str(log), "-o", str(target), "--method", method, "--force", "--no-plots",
              "-q"])
        report = json.loads(target.with_name(target.stem + ".report.json").read_text())
        out["methods"][method] = {"seconds": time.perf_counter() - start, "steps": report["seconds"],
                                  "rows": report["rows"]}
    return out


def markdown_tables(results: dict) -> dict[str, str]:
    lines = ["| arm | n | p | cond, excite | cond, random (median, best of 10) | excite [s] | "
             "validation error per joint [%]: prior | ols | wls | physical | valid links |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for row in results["arms"]:
        def cells(values: list[float]) -> str:
            return ", ".join(f"{v:.2f}" for v in values)
        m = row["methods"]
        lines.append(f"| {row['arm']} | {row['n']} | {row['p']} | {row['condition_excite']:.3g} | "
                     f"{row['condition_random_median']:.3g}, {row['condition_random_best']:.3g} | "
                     f"{row['excite_seconds']:.0f} | {cells(row['prior_validation_percent'])} | "
                     f"{cells(m['ols']['validation_percent'])} | {cells(m['wls']['validation_percent'])} | "
                     f"{cells(m['physical']['validation_percent'])} | "
                     f"{'yes' if m['physical']['valid_links'] else 'no'} |")
    loop = ["| arm | window [s] | RMS task error, prior φ̂(0) [mm] | identified φ̂(0) [mm] | "
            "largest excess over e(0)·exp(−αt), prior [mm] | identified [mm] |",
            "| --- | --- | --- | --- | --- | --- |"]
    for row in results["arms"]:
        p, i = row["loop"]["prior"], row["loop"]["identified"]
        loop.append(f"| {row['arm']} | {p['window_s']:g} | {p['rms_task_error_mm']:.3g} | "
                    f"{i['rms_task_error_mm']:.3g} | {p['max_excess_mm']:.3g} | {i['max_excess_mm']:.3g} |")
    times = ["| arm | samples | method | total [s] | regressor (C, cached) | filter and stack | least squares | "
             "physical (cvxpy) |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for run in results.get("long", []):
        for method, m in run["methods"].items():
            s = m["steps"]
            times.append(f"| {run['arm']} | {run['samples']} | {method} | {m['seconds']:.1f} | "
                         f"{s.get('regressor', 0):.1f} | {s.get('filter_and_stack', 0):.1f} | "
                         f"{s.get('least_squares', 0):.2f} | {s.get('physical', 0):.2f} |")
    return {"identification_summary": "\n".join(lines), "identification_loop": "\n".join(loop),
            "identification_speed": "\n".join(times)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", action="store_true", help="print the tables from the committed results")
    parser.add_argument("--arms", default=",".join(ARMS))
    parser.add_argument("--long-only", action="store_true",
                        help="redo only the 10^5-sample run, from the committed results' panda trajectory")
    args = parser.parse_args()
    if args.table:
        from tables import print_tables

        return print_tables(markdown_tables, RESULTS)
    results = {"machine": platform.platform(), "python": platform.python_version(), "arms": [], "long": []}
    if args.long_only:
        results = json.loads(RESULTS.read_text())
    with tempfile.TemporaryDirectory() as folder:
        for arm in [] if args.long_only else args.arms.split(","):
            print(f"{arm} ...", file=sys.stderr, flush=True)
            results["arms"].append(identify_arm(arm, Path(folder)))
            print(json.dumps(results["arms"][-1]), file=sys.stderr, flush=True)
        panda = [row for row in results["arms"] if row["arm"] == "panda"]
        if panda:
            results["long"] = [long_run("panda", Path(folder), panda[0]["trajectory"])]
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    for table in markdown_tables(results).values():
        print(table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
