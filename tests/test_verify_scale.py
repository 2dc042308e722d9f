"""Verification of a Coriolis matrix that vanishes (or nearly) while the arm's inertia does not.

Found by fuzzing mutated robot files through `symgen generate`: a planar two-link arm whose first
link length is 0 (coaxial joints: Vm ≡ 0) or 10 nm (Vm ≈ 1e-9 of M) was refused with exit 1,
"generated code differs from the symbolic model" (relative errors 1.2 and 3e-9), because two float
evaluations of a vanishing Vm differ by rounding noise and that noise was measured against Vm's own
size.  Vm and h are now measured against at least a rounding-sized share of M's largest entry
(`verify.SCALED_BY_INERTIA`); Pinocchio is the oracle that the accepted code is right, and a wrong
term of the reference must still be refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from ccode import nominal_phi
from oracles import mass_matrix, pinocchio_model

import symgen
from symgen.codegen import GenerateOptions, generate, write_output
from symgen.codegen import verify as verification
from symgen.codegen.verify import VerificationError

TWO_LINK = {
    "name": "two", "convention": "standard", "gravity": [0, -9.81, 0],
    "joints": [{"type": "revolute", "a": 0.3, "alpha": 0, "d": 0, "theta": 0},
               {"type": "revolute", "a": 0.2, "alpha": 0, "d": 0, "theta": 0}],
    "links": [{"mass": 1.0, "com": [-0.15, 0, 0],
               "inertia": {"xx": 0.001, "yy": 0.008, "zz": 0.008, "xy": 0, "xz": 0, "yz": 0}, "viscous": 0.1},
              {"mass": 0.5, "com": [-0.1, 0, 0],
               "inertia": {"xx": 0.001, "yy": 0.002, "zz": 0.002, "xy": 0, "xz": 0, "yz": 0}}],
    "task": ["ee_x"], "subtasks": [{"name": "elbow", "expr": "0.15 + 0.2*cos(q2)"}],
}


def two_link(folder: Path, first_length: float | str) -> symgen.Robot:
    doc = {**TWO_LINK, "joints": [{**TWO_LINK["joints"][0], "a": first_length}, TWO_LINK["joints"][1]]}
    path = folder / "two.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return symgen.load_robot(path)


@pytest.mark.parametrize("first_length", [0, "1e-8"])
def test_a_vanishing_coriolis_matrix_is_generated_and_right(first_length: float | str, tmp_path: Path):
    robot = two_link(tmp_path, first_length)
    code = generate(robot, GenerateOptions(real="double", languages=("c",)))  # raised VerificationError before
    write_output(code, tmp_path / "out")
    arm = symgen.load(tmp_path / "out")
    model, data = pinocchio_model(robot)
    phi = nominal_phi(code.metadata)
    rng = np.random.default_rng(3)
    inertia, worst = 0.0, 0.0
    for _ in range(20):
        q, qd = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
        inertia = max(inertia, float(np.abs(mass_matrix(model, data, q)).max()))
        worst = max(worst, float(np.abs(arm.vm(q, qd, phi) - pin.computeCoriolisMatrix(model, data, q, qd)).max()))
    assert worst <= 1e-14 * inertia, (worst, inertia)  # rounding of M's size, whatever Vm's own size


def test_a_wrong_term_in_a_vanishing_coriolis_matrix_is_still_refused(tmp_path: Path,
                                                                      monkeypatch: pytest.MonkeyPatch):
    """The reference's Vm off by 1e-12 in one entry (M's largest entry over the samples is about 0.36, so
    the term is far below the arm's dynamics and 100 times what the floor lets through, 1e-10 × 2.2e-4 ×
    0.36 ≈ 8e-15) must fail verification."""
    robot = two_link(tmp_path, 0)
    symbolic = verification._symbolic

    def shifted(derivation, kernel):  # noqa: ANN001, ANN202
        evaluate = symbolic(derivation, kernel)
        if kernel.name != "Vm":
            return evaluate

        def batch(stacked: np.ndarray) -> np.ndarray:
            values = evaluate.batch(stacked).copy()
            values[:, 1] += 1e-12
            return values

        wrapped = lambda *arrays: batch(np.concatenate([np.ravel(a) for a in arrays])[None, :])[0]  # noqa: E731
        wrapped.batch = batch
        return wrapped

    monkeypatch.setattr(verification, "_symbolic", shifted)
    with pytest.raises(VerificationError, match=r"'Vm'"):
        generate(robot, GenerateOptions(real="double", languages=("c",)))
