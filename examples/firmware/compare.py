"""Compare the QEMU output of the firmware demo with the host build of the same program.

    python compare.py build/planar3-float build/panda-double ...

Each folder holds target.out (written by `make run`) and host/fw (run here).  Every τ of every
step and the final φ̂ are read from the exact hexadecimal bit patterns; the error of a vector is
max|target − host| / max|host| (vector-relative, so a component near zero does not blow up).
Tolerances: float 1e-4, double 1e-12; the status of every step must match exactly.
Exit status 0 when every configuration passes.
"""

from __future__ import annotations

import struct
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

TOLERANCE = {"float": 1e-4, "double": 1e-12}


@dataclass
class Output:
    variant: str
    status: list[int]
    tau: list[list[float]]
    phi: list[float]
    stack: int | None


def decode(word: str) -> float:
    if len(word) == 8:
        return struct.unpack(">f", bytes.fromhex(word))[0]
    if len(word) == 16:
        return struct.unpack(">d", bytes.fromhex(word))[0]
    raise ValueError(f"bad bit pattern {word!r}")


def parse(text: str) -> Output:
    """Read the demo's output; raises ValueError if it is incomplete."""
    lines = text.splitlines()
    head = next((line for line in lines if line.startswith("symgen firmware demo:")), None)
    if head is None or "done" not in lines:
        raise ValueError("output incomplete (no header or no 'done' line):\n" + text[-2000:])
    variant = head.split("(")[1].split(")")[0]
    status, tau, phi, stack = [], [], [], None
    for line in lines:
        words = line.split()
        if not words:
            continue
        if words[0] == "tau":
            assert int(words[1]) == len(tau), line
            status.append(int(words[3]))
            tau.append([decode(w) for w in words[words.index("hex") + 1:]])
        elif words[0] == "phi":
            assert int(words[1]) == len(phi), line
            phi.append(decode(words[words.index("hex") + 1]))
        elif words[0] == "stack":
            stack = int(words[1])
    return Output(variant, status, tau, phi, stack)


def relative(actual: list[float], reference: list[float]) -> float:
    scale = max(abs(v) for v in reference)
    diff = max(abs(a - r) for a, r in zip(actual, reference, strict=True))
    return diff / scale if scale > 0 else diff


@dataclass
class Comparison:
    variant: str
    steps: int
    tau_error: float
    phi_error: float
    identical: int  # values with equal bits
    values: int
    stack: int | None
    problems: list[str]

    @property
    def ok(self) -> bool:
        return not self.problems


def compare(target: Output, host: Output) -> Comparison:
    problems = []
    if target.variant != host.variant:
        problems.append(f"variant {target.variant} != {host.variant}")
    if target.status != host.status:
        problems.append(f"status per step differs: target {target.status}, host {host.status}")
    if len(target.tau) != len(host.tau) or len(target.phi) != len(host.phi):
        problems.append("different numbers of values")
        return Comparison(target.variant, len(target.tau), float("inf"), float("inf"), 0, 0, target.stack, problems)
    tau_error = max(relative(a, r) for a, r in zip(target.tau, host.tau, strict=True))
    phi_error = relative(target.phi, host.phi)
    pairs = [(a, r) for ta, tr in zip(target.tau, host.tau, strict=True) for a, r in zip(ta, tr, strict=True)]
    pairs += list(zip(target.phi, host.phi, strict=True))
    identical = sum(a == r for a, r in pairs)
    tol = TOLERANCE.get(target.variant, 0.0)
    if not tau_error <= tol:
        problems.append(f"tau differs from the host by {tau_error:.2e} (tolerance {tol:.0e})")
    if not phi_error <= tol:
        problems.append(f"phi-hat differs from the host by {phi_error:.2e} (tolerance {tol:.0e})")
    return Comparison(target.variant, len(target.tau), tau_error, phi_error, identical, len(pairs), target.stack,
                      problems)


def compare_folder(folder: Path) -> Comparison:
    target = parse((folder / "target.out").read_text())
    host_run = subprocess.run([str(folder / "host" / "fw")], capture_output=True, text=True, check=False)
    if host_run.returncode != 0:
        raise RuntimeError(f"{folder}/host/fw exited with {host_run.returncode}: {host_run.stderr}")
    return compare(target, parse(host_run.stdout))


def main(folders: list[str]) -> int:
    print(f"{'configuration':18s} {'steps':>5s} {'max τ error':>12s} {'φ̂ error':>10s} {'bit-equal':>10s} "
          f"{'stack':>7s}  result")
    failed = False
    for name in folders:
        result = compare_folder(Path(name))
        failed |= not result.ok
        stack = f"{result.stack} B" if result.stack is not None else "-"
        print(f"{Path(name).name:18s} {result.steps:5d} {result.tau_error:12.1e} {result.phi_error:10.1e} "
              f"{result.identical:4d}/{result.values:<5d} {stack:>7s}  "
              + ("equal to the host within " + f"{TOLERANCE[result.variant]:.0e}" if result.ok
                 else "FAIL: " + "; ".join(result.problems)))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
