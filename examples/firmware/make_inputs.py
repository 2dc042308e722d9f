"""Write the input header of the firmware demo: a fixed sequence of controller steps.

    python make_inputs.py ARM VARIANT OUT.h [--steps K]

The measured joint path q(t) = q0 + a·sin(ωt + φ_i) and a desired joint path that differs
from it define, through the arm's generated NumPy module (generated/<arm>/<arm>.py),
x̄_d = x̄(q_d), ẋ̄_d = J̄ q̇_d, ẍ̄_d = J̄ q̈_d + J̄̇ q̇_d.  Every number is written as a C
hexadecimal literal of the target's real type (float: rounded to binary32 here), so the
target and the host build read bit-identical inputs.  One step near the end feeds a NaN
(status NONFINITE_INPUT on every platform).  Same arguments, same bytes.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
# joint configurations away from singularities for arms whose robot file gives no simulation.q0
DEFAULT_Q0 = {"panda": [0.1, -0.6, 0.2, -2.2, 0.15, 1.7, 0.6]}
GAMMA_SCALE = 100.0  # adaptation gain of the demo: Γ of the robot file × this, so that φ̂ visibly moves


def load_module(arm: str):  # noqa: ANN201 - the generated module
    path = ROOT / "generated" / arm / f"{arm}.py"
    spec = importlib.util.spec_from_file_location(f"_fw_{arm}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def start_configuration(arm: str, n: int) -> np.ndarray:
    if arm in DEFAULT_Q0:
        return np.array(DEFAULT_Q0[arm], dtype=float)
    import symgen  # only for the robot file's q0 (exact expressions such as pi/2)

    robot = symgen.load_robot(ROOT / "robots" / f"{arm}.yaml")
    if robot.simulation_q0 is not None:
        return np.array([float(v) for v in robot.simulation_q0])
    return 0.4 + 0.3 * np.arange(n, dtype=float)


def trajectory(arm: str, steps: int) -> dict[str, np.ndarray]:
    mod = load_module(arm)
    n = mod.N
    dt = float(mod.init().dt)
    q0 = start_configuration(arm, n)
    if np.linalg.cond(mod.jbar(q0)) > 1e6:
        raise SystemExit(f"{arm}: Jbar(q0) is nearly singular; choose another start configuration")
    phase = np.arange(n) * 0.7
    omega, amp = 2 * math.pi * 2.0, 0.05  # 2 Hz, 0.05 rad
    out = {key: np.zeros((steps, n)) for key in ("q", "qd", "xd", "xd_dot", "xd_ddot")}
    for k in range(steps):
        t = k * dt
        out["q"][k] = q0 + amp * np.sin(omega * t + phase)
        out["qd"][k] = amp * omega * np.cos(omega * t + phase)
        # desired joint path: offset and slower, so that e, r and the adaptation are non-zero
        qdes = q0 + 0.02 + 0.5 * amp * np.sin(0.5 * omega * t + phase)
        qdes_d = 0.5 * amp * 0.5 * omega * np.cos(0.5 * omega * t + phase)
        qdes_dd = -0.5 * amp * (0.5 * omega) ** 2 * np.sin(0.5 * omega * t + phase)
        jac = mod.jbar(qdes)
        out["xd"][k] = mod.xbar(qdes)
        out["xd_dot"][k] = jac @ qdes_d
        out["xd_ddot"][k] = jac @ qdes_dd + mod.jbar_dot(qdes, qdes_d) @ qdes_d
    out["q"][steps - 2, 0] = math.nan  # one faulty sample: status NONFINITE_INPUT, τ = 0, φ̂ kept
    return out


def literal(value: float, variant: str) -> str:
    if math.isnan(value):
        return "NAN"
    if variant == "float":
        return float(np.float32(value)).hex() + "f"
    return float(value).hex()


def header(arm: str, variant: str, steps: int) -> str:
    data = trajectory(arm, steps)
    meta = json.loads((ROOT / "generated" / arm / f"{arm}.json").read_text())
    up = arm.upper()
    lines = [
        f"/* inputs.h: written by examples/firmware/make_inputs.py {arm} {variant} --steps {steps}. DO NOT EDIT. */",
        "#ifndef FW_INPUTS_H", "#define FW_INPUTS_H", "", "#include <math.h>", f'#include "{arm}.h"', "",
        f'#define FW_ARM "{arm}"', f'#define FW_VARIANT "{variant}"', f"#define FW_N {up}_N", f"#define FW_P {up}_P",
        f"#define FW_STEPS {steps}",
        f"#define FW_PROBE_STEP {steps // 2}  /* the step whose instructions are counted */",
        f"#define FW_GAMMA_SCALE {literal(GAMMA_SCALE, variant)}",
        f"typedef {arm}_real fw_real;", f"typedef {arm}_state fw_state;",
        f"#define fw_init {arm}_init", f"#define fw_step {arm}_step", "",
        f"/* {meta['n']} joints, {meta['p']} base parameters; trajectory: see make_inputs.py */",
    ]
    for key, values in data.items():
        lines.append(f"static const fw_real fw_{key}[FW_STEPS][FW_N] = {{")
        for row in values:
            lines.append("    {" + ", ".join(literal(v, variant) for v in row) + "},")
        lines.append("};")
    lines += ["", "#endif /* FW_INPUTS_H */", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("arm")
    parser.add_argument("variant", choices=("float", "double"))
    parser.add_argument("output", type=Path)
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args()
    if args.steps < 3:
        parser.error("--steps must be at least 3")
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(header(args.arm, args.variant, args.steps))


if __name__ == "__main__":
    main()
