"""The docs' tables of figures, printed from the committed results in benchmarks/results/.

    python benchmarks/tables.py           # rewrite every marked table in README.md and docs/*.md
    python benchmarks/tables.py --check   # exit 1 and name every marked table that differs

A table of measured figures is never typed by hand. It sits between two marker comments,

    <!-- table: pinocchio_summary -->
    | arm | M | ... |
    <!-- end table -->

and its text is what the benchmark script that measured the figures prints from its results file
(each script's ``markdown_tables``; ``--table`` prints them without measuring). After a benchmark
run has written new results, run this script to bring the docs up to date.
``tests/test_docs.py`` fails when a marked table differs from what the committed results give.
"""

from __future__ import annotations

import argparse
import importlib
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
# benchmark script (module in benchmarks/) -> the results file its tables are printed from, or several
# (the script's markdown_tables then gets {file stem: its results}, `load_results`)
SOURCES = {
    "pinocchio_compare": "pinocchio_compare.json",
    "firmware_footprint": "firmware.json",
    "generate_scaling": "scaling.json",
    "urdf_generate": "urdf_generate.json",
    "peers": "peers.json",
    "identification": "identification.json",
    "figaroh_compare": ("figaroh.json", "identification.json"),  # FIGAROH's runs beside symgen's own
    "published_arms": "published_arms.json",
    "step_series": "step_series.json",
}
MARKER = re.compile(r"<!-- table: (?P<name>[a-z0-9_]+) -->(?P<body>.*?)<!-- end table -->", re.S)


def load_results(*files: str | Path) -> dict:
    """One results JSON, or for several {file stem: its results} (a table drawn from two runs)."""
    loaded = {Path(f).stem: json.loads(Path(f).read_text(encoding="utf-8")) for f in files}
    return next(iter(loaded.values())) if len(files) == 1 else loaded


def print_tables(markdown_tables: Callable[[dict], dict[str, str]], *results: str | Path) -> int:
    """A script's `--table`: its markdown tables from its results JSON (`load_results`), between the docs' markers."""
    for name, table in markdown_tables(load_results(*results)).items():
        print(f"<!-- table: {name} -->\n{table}\n<!-- end table -->\n")
    return 0


def documents(root: Path = ROOT) -> list[Path]:
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def script(module: str) -> Callable[[dict], dict[str, str]]:
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    return importlib.import_module(f"benchmarks.{module}").markdown_tables


def all_tables(results: Path = RESULTS) -> dict[str, str]:
    """Every table name -> its markdown, from the results files."""
    tables: dict[str, str] = {}
    for module, files in SOURCES.items():
        tables |= script(module)(load_results(*(results / f for f in ((files,) if isinstance(files, str) else files))))
    return tables


def render(text: str, tables: dict[str, str]) -> tuple[str, list[str]]:
    """``text`` with every marked table replaced by the generated one, and the names that changed.
    An unknown table name is a KeyError naming it."""
    changed: list[str] = []

    def replace(match: re.Match[str]) -> str:
        name = match["name"]
        if name not in tables:
            raise KeyError(f"no benchmark prints a table named {name!r} (known: {', '.join(sorted(tables))})")
        if match["body"].strip("\n") != tables[name]:
            changed.append(name)
        return f"<!-- table: {name} -->\n{tables[name]}\n<!-- end table -->"

    return MARKER.sub(replace, text), changed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a marked table is stale")
    args = parser.parse_args()
    tables = all_tables()
    stale = []
    for path in documents():
        text = path.read_text(encoding="utf-8")
        new, changed = render(text, tables)
        stale += [f"{path.relative_to(ROOT)}: {name}" for name in changed]
        if changed and not args.check:
            path.write_text(new, encoding="utf-8")
    for line in stale:
        print(("stale: " if args.check else "rewrote: ") + line)
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
