"""FIGAROH (PyPI `figaroh`) on the same logs as `symgen identify`: base parameters, validation error, run time.

FIGAROH is not a dependency of symgen; this script runs in an environment where it installs
(`python -m venv v && v/bin/pip install figaroh symengine pyyaml defusedxml`, then
`v/bin/python benchmarks/figaroh_compare.py`), with symgen importable from the repository (only its
description and plant are used: the robot file and the Pinocchio model of the prior).

For each arm of `benchmarks/results/identification.json` the log is made again exactly as there
(tests/plant_logs.py, the same excitation coefficients and noise seed), then FIGAROH's own pipeline:
its zero-phase Butterworth (5th order, `low_pass_filter_data`) at the cut-off symgen chose (2 Hz for
symgen excite's default trajectory), its differentiation (`calculate_first_second_order_differentiation`),
Pinocchio's joint-torque regressor with viscous and Coulomb friction and, for a drive train, the
actuator inertia (`build_regressor_basic`), the columns without effect removed, and its double QR
(base parameters and their OLS estimate, `double_QR`).  The validation error is the same as
symgen's: the predicted torque against Pinocchio's inverse dynamics of the true arm on the unseen
trajectory, RMS per joint relative to the torque's RMS.

    v/bin/python benchmarks/figaroh_compare.py          # measure, write benchmarks/results/figaroh.json
    python benchmarks/figaroh_compare.py --table        # print the docs' table from the results
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
CUTOFF_HZ = 2.0


def evaluate(data: dict, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Fourier trajectory of symgen excite's JSON (the form it states) at the times t."""
    a, b, center = np.array(data["a"]), np.array(data["b"]), np.array(data["center"])
    w = data["omega"] * np.arange(1, a.shape[1] + 1)
    phase = np.outer(t, w)
    s, c = np.sin(phase), np.cos(phase)
    return (center + s @ a.T + c @ b.T, (c * w) @ a.T - (s * w) @ b.T,
            -(s * w**2) @ a.T - (c * w**2) @ b.T)


def compare(row: dict, folder: Path) -> dict:
    import plant_logs
    from figaroh.identification.identification_tools import (
        calculate_first_second_order_differentiation,
        low_pass_filter_data,
    )
    from figaroh.tools.qrdecomposition import double_QR, get_baseIndex
    from figaroh.tools.regressor import build_regressor_basic, eliminate_non_dynaffect

    from symgen.description import load_robot
    from symgen.plant import pinocchio_model

    arm = row["arm"]
    true = load_robot(ROOT / "robots" / f"{arm}.yaml")
    prior_path = folder / f"{arm}_prior.yaml"
    prior_path.write_text(plant_logs.wrong_prior((ROOT / "robots" / f"{arm}.yaml").read_text()))
    prior = load_robot(prior_path)
    t = np.arange(20001) * 0.001
    log = plant_logs.record(true, t, *evaluate(row["trajectory"], t), seed=1)

    class Robot:  # what FIGAROH's regressor builder reads: the Pinocchio model and data
        model = pinocchio_model(prior)
        data = model.createData()

    n = true.n
    drive = any(link.armature is not None for link in prior.links)
    # FIGAROH's low_pass_filter_data takes Wn = ts * f / 2 (Nyquist units): f = 4 * the cut-off in Hz
    config = {"ts": 0.001, "cut_off_frequency_butterworth": 4 * CUTOFF_HZ, "has_friction": True,
              "has_actuator_inertia": drive, "has_joint_offset": False, "is_joint_torques": True,
              "is_external_wrench": False, "act_idxv": list(range(n))}
    start = time.perf_counter()
    q = low_pass_filter_data(log["q"], config, nbutter=5)
    tau = low_pass_filter_data(log["tau"], config, nbutter=5)
    q, dq, ddq = calculate_first_second_order_differentiation(Robot.model, q, config)
    tau = tau[: len(q)]
    W = build_regressor_basic(Robot, q, dq, ddq, config)
    names = {f"p{k}": 0.0 for k in range(W.shape[1])}
    W_e, kept = eliminate_non_dynaffect(W, names, tol_e=1e-6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        W_b, base, _, phi_b = double_QR(tau.T.reshape(-1), W_e, kept)[:4]
        index = get_baseIndex(W_e, kept)
    seconds = time.perf_counter() - start
    tv = np.arange(0, 10, 0.002)
    qv, qdv, qddv = evaluate(row["unseen"], tv)
    measured = plant_logs.true_torque(true, qv, qdv, qddv)
    kept_columns = [list(names).index(k) for k in kept]
    predicted = (build_regressor_basic(Robot, qv, qdv, qddv, config)[:, kept_columns][:, list(index)]
                 @ phi_b).reshape(n, -1).T
    error = np.sqrt(np.mean((predicted - measured) ** 2, axis=0) / np.mean(measured**2, axis=0))
    return {"arm": arm, "p_figaroh": len(base), "p_symgen": row["p"], "seconds": seconds,
            "samples": len(t), "validation_percent": (100 * error).tolist()}


def markdown_tables(results: dict) -> dict[str, str]:
    """FIGAROH's rows (results["figaroh"], figaroh.json) beside symgen's `--method wls` on the same logs,
    read from symgen's own results (results["identification"]), so a new identification run shows here."""
    symgen = {row["arm"]: row["methods"]["wls"] for row in results["identification"]["arms"]}
    lines = ["| arm | base parameters: FIGAROH, symgen | FIGAROH validation error per joint [%] | "
             "symgen wls [%] | FIGAROH [s] | symgen identify --method wls [s] |",
             "| --- | --- | --- | --- | --- | --- |"]

    def cells(values: list[float]) -> str:
        return ", ".join(f"{v:.2f}" for v in values)
    for row in results["figaroh"]["arms"]:
        wls = symgen[row["arm"]]
        lines.append(f"| {row['arm']} | {row['p_figaroh']}, {row['p_symgen']} | {cells(row['validation_percent'])} | "
                     f"{cells(wls['validation_percent'])} | {row['seconds']:.1f} | {wls['seconds']:.1f} |")
    return {"figaroh_compare": "\n".join(lines)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", action="store_true", help="print the table from the committed results")
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT / "benchmarks"))
    if args.table:
        from tables import print_tables

        return print_tables(markdown_tables, RESULTS / "figaroh.json", RESULTS / "identification.json")
    sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
    import figaroh  # noqa: F401 - fails here, saying so, where FIGAROH does not install

    source = json.loads((RESULTS / "identification.json").read_text())
    with tempfile.TemporaryDirectory() as folder:
        rows = [compare(row, Path(folder)) for row in source["arms"]]
    from importlib.metadata import version

    results = {"figaroh": version("figaroh"), "arms": rows}
    (RESULTS / "figaroh.json").write_text(json.dumps(results, indent=2) + "\n")
    print(markdown_tables({"figaroh": results, "identification": source})["figaroh_compare"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
