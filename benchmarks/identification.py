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
    prior_path.write_text(with_simulation(plant_logs.wrong_prior((ROOT / "robots" / f"{arm}.yaml").read_text()),
                                          moving_reference(true)))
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
    row["loop"] = closed_loop(ROOT / "robots" / f"{arm}.yaml", prior_path, folder / f"{arm}_physical.yaml", folder)
    return row


def phi0_of(path: Path) -> np.ndarray:
    from symgen.derivation import Derivation
    from symgen.description import load_robot

    return Derivation(load_robot(path)).controller.phi0


# The moving reference of the closed loop: task row i is x_i(q0) + A (1 - cos(2π t / T_i)) (at rest at t = 0,
# e(0) = 0, then periodic), the subtasks held at their value at q0; A in m, 2-10 cm, scara's z (a prismatic
# row) 0.4 A; the sign is the direction that keeps J̄ well conditioned along the path (the other one runs
# planar3, planar4 and scara into a singularity of J̄ within 1-5 s, with the exact model too).
AMPLITUDE = {"planar3": -0.02, "planar3_drive": -0.02, "planar4": -0.05, "scara": -0.05, "panda": 0.05}
PERIODS = (3.0, 4.0, 5.0)  # s, of task rows 1, 2, 3
WINDOW = 12.0  # s: four periods of the first row; the model error, not a start, sets the error


def moving_reference(true) -> dict:  # noqa: ANN001
    """The `simulation:` section of the closed-loop runs (the true file's q0, the reference above)."""
    from symgen.plant import Plant
    from symgen.simulation.spec import simulation_spec, task_values

    q0 = simulation_spec(true).q0
    held = task_values(true, Plant(true), q0[None, :])[0]
    amplitude = AMPLITUDE[true.name]
    rows = []
    for i, value in enumerate(held[:true.m]):
        size = amplitude if true.name != "scara" or i < 2 else 0.4 * amplitude
        rows.append(f"{float(value)!r} + {size!r}*(1 - cos(2*pi*t/{PERIODS[i]!r}))")
    return {"q0": [float(v) for v in q0], "duration": WINDOW, "settle_time": WINDOW / 2, "task": rows,
            "subtasks": [float(v) for v in held[true.m:]]}


def with_simulation(text: str, section: dict) -> str:
    import yaml

    data = yaml.safe_load(text)
    data["simulation"] = section
    return yaml.safe_dump(data, sort_keys=False)


def closed_loop(true_path: Path, prior_path: Path, identified: Path, folder: Path) -> dict:
    """`symgen simulate FILE --plant-file TRUE` along the moving reference (`moving_reference`): the prior
    file's controller (its φ̂(0) and Γ), the identified file's (its φ̂(0), per-parameter Γ and bounds), the
    identified file's started from the prior's φ̂(0) (by base-parameter name; the FV_i, FC_i the prior
    lacks at 0) without the projection onto its bounds, and the exact model (the true file's controller
    from its true φ) as the floor."""
    from symgen.derivation import Derivation
    from symgen.description import load_robot
    from symgen.simulation.loop import simulate

    true, prior, ident = load_robot(true_path), load_robot(prior_path), load_robot(identified)
    prior_phi = dict(zip(Derivation(prior).parameterization.names, Derivation(prior).controller.phi0, strict=True))
    ident_names = Derivation(ident).parameterization.names
    exact = folder / f"{true.name}_exact.yaml"
    exact.write_text(with_simulation(true_path.read_text(), moving_reference(true)))
    # the last run changes φ̂(0) alone: without the projection onto the identified bounds (which would put
    # the prior's φ̂(0) into the identified box at the first step), the identified Γ kept
    runs = {"exact": (load_robot(exact), Derivation(true).parameterization.nominal, None),
            "prior": (prior, None, None), "identified": (ident, None, None),
            "identified_from_prior_phi0": (ident, np.array([prior_phi.get(name, 0.0) for name in ident_names]),
                                           {"project_parameters": 0})}
    out = {}
    for label, (robot, phi0, gains) in runs.items():
        start = time.perf_counter()
        result = simulate(robot, phi0=phi0, plant_robot=true, gains=gains)
        error = task_error(result)
        phi_error = [float(np.linalg.norm(result.phi[k] - result.phi_true) / np.linalg.norm(result.phi_true))
                     for k in (0, -1)]
        out[label] = {"rms_task_error_mm": 1e3 * float(np.sqrt(np.mean(error**2))),
                      "max_task_error_mm": 1e3 * float(error.max()),
                      "rms_last_period_mm": 1e3 * float(np.sqrt(np.mean(error[result.t[::5] >= WINDOW - PERIODS[0]]
                                                                      ** 2))),
                      "relative_phi_error_start_end": phi_error, "plant_fit_residual": result.plant_phi_residual,
                      "window_s": WINDOW, "seconds": time.perf_counter() - start,
                      "diverged": result.diverged_at is not None,
                      "peak_torque": np.abs(result.tau).max(axis=0).tolist()}
        print(f"  {label}: {json.dumps(out[label])}", file=sys.stderr, flush=True)
    return out


def task_error(result) -> np.ndarray:  # noqa: ANN001
    """|x_d − x| of the task rows (not the subtasks), x from the plant's tool frame, every 5th sample."""
    from symgen.simulation.spec import task_values

    m = result.robot.m
    xbar = task_values(result.robot, result.plant, result.q[::5])
    return np.linalg.norm(result.xbar_d[::5, :m] - xbar[:, :m], axis=1)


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
    loop = ["| arm | RMS task error [mm]: exact model | prior file | identified file | identified, prior's φ̂(0) | "
            "max task error [mm]: exact | prior | identified | identified, prior's φ̂(0) | relative φ̂ error at 0 and "
            f"{WINDOW:g} s: prior | identified |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for row in results["arms"]:
        runs = row["loop"]
        if "exact" not in runs:
            continue
        order = ("exact", "prior", "identified", "identified_from_prior_phi0")

        def drift(label: str, runs: dict = runs) -> str:
            start, end = runs[label]["relative_phi_error_start_end"]
            return f"{100 * start:.3g} → {100 * end:.3g} %"
        loop.append(f"| {row['arm']} | " + " | ".join(f"{runs[k]['rms_task_error_mm']:.3g}" for k in order) + " | "
                    + " | ".join(f"{runs[k]['max_task_error_mm']:.3g}" for k in order)
                    + f" | {drift('prior')} | {drift('identified')} |")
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
