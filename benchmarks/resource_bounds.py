"""Wall time and peak memory of the inputs that ran for minutes or exhausted memory (docs/hardening.md,
"Third review: resource bounds"), each in a fresh `symgen` process.

    python benchmarks/resource_bounds.py [--cases constants,power,...] [--timeout 120] [--json out.json]

Cases: a chain of 26 constants each using the one before twice (`check`), a hand-written model entry
`(six trig terms + qd1)**64` (`check`), a 4-joint arm with general float joint frames (`check`'s exact
proof), a 40-joint arm (`check`, `generate`), URDFs of 16 000 links and of 800 joints (`import`), and
the baseline: `check` of a missing file (start-up alone).  Measurements, never assertions; a case
stopped by the timeout is reported as such.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from test_resource_bounds import chained_constants, general_frames_arm, planar_chain, serial_urdf  # noqa: E402

PAPER = (ROOT / "robots" / "planar3_paper.yaml").read_text()
POWER = PAPER.replace('"-p2*sin(q3)*qd3",', '"(sin(q1)+cos(q2)+sin(q3)+cos(q1)+sin(q2)+cos(q3) + qd1)**64",', 1)


def cases(folder: Path) -> dict[str, list[str]]:
    files = {"constants.yaml": chained_constants(26), "power.yaml": POWER, "frames4.yaml": general_frames_arm(4),
             "chain40.yaml": planar_chain(40), "links.urdf": serial_urdf(3, fixed=16_000),
             "joints.urdf": serial_urdf(800)}
    for name, text in files.items():
        (folder / name).write_text(text)
    return {"start-up": ["check", str(folder / "missing.yaml")],
            "constants": ["check", str(folder / "constants.yaml"), "--samples", "50"],
            "power": ["check", str(folder / "power.yaml"), "--samples", "50"],
            "frames4": ["check", str(folder / "frames4.yaml"), "--samples", "50"],
            "check40": ["check", str(folder / "chain40.yaml")],
            "generate40": ["generate", str(folder / "chain40.yaml"), "-o", str(folder / "out40")],
            "links16000": ["import", str(folder / "links.urdf"), "--base", "base", "-o", str(folder / "links.yaml")],
            "joints800": ["import", str(folder / "joints.urdf"), "--base", "base", "-o", str(folder / "j.yaml")]}


# a parent per case, so that RUSAGE_CHILDREN's peak is that case's own
WRAPPER = """import json, resource, subprocess, sys, time
start = time.perf_counter()
try:
    done = subprocess.run(sys.argv[2:], capture_output=True, text=True, timeout=float(sys.argv[1]))
    status, last = done.returncode, (done.stderr.strip().splitlines() or [''])[-1][:160]
except subprocess.TimeoutExpired:
    status, last = None, 'stopped after ' + sys.argv[1] + ' s'
print(json.dumps({'status': status, 'seconds': round(time.perf_counter() - start, 2), 'last_line': last,
                  'peak_rss_mb': round(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)}))
"""


def run(args: list[str], timeout: float) -> dict:
    done = subprocess.run([sys.executable, "-c", WRAPPER, str(timeout), sys.executable, "-m", "symgen.cli", *args],
                          capture_output=True, text=True)
    return json.loads(done.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", help="comma-separated subset")
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--json")
    args = parser.parse_args()
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        table = cases(Path(tmp))
        chosen = args.cases.split(",") if args.cases else list(table)
        for name in chosen:
            results[name] = run(table[name], args.timeout)
            row = results[name]
            print(f"{name:<12} exit {row['status']}  {row['seconds']:7.2f} s  {row['peak_rss_mb']:5d} MB  "
                  f"{row['last_line']}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
