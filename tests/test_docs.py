"""The docs: tables of figures printed from the committed benchmark results, links that resolve,
counts that match the repository, and a README that stays a front door.

May import: the benchmark scripts' table printers (benchmarks/tables.py); no symgen stage.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

from benchmarks import tables  # noqa: E402

DOCUMENTS = tables.documents(REPO_ROOT)
MARKED = [(path, match["name"]) for path in DOCUMENTS
          for match in tables.MARKER.finditer(path.read_text(encoding="utf-8"))]


def test_some_tables_are_marked():
    assert {name for _, name in MARKED} >= {"pinocchio_compare", "firmware_footprint", "scaling_shipped",
                                            "urdf_generate"}


@pytest.mark.parametrize(("path", "name"), MARKED, ids=[f"{p.name}:{n}" for p, n in MARKED])
def test_marked_table_is_what_the_benchmark_prints(path: Path, name: str):
    """A hand edit, or a table left behind by a new results file, fails here;
    `python benchmarks/tables.py` rewrites it from benchmarks/results/*.json."""
    text = path.read_text(encoding="utf-8")
    _, changed = tables.render(text, tables.all_tables(REPO_ROOT / "benchmarks" / "results"))
    where = path.relative_to(REPO_ROOT)
    assert name not in changed, f"{where}: table {name!r} is stale: run python benchmarks/tables.py"


def test_render_replaces_only_between_markers():
    text = "a\n<!-- table: t -->\nold\n<!-- end table -->\nb\n<!-- table: t -->\n<!-- end table -->\nc\n"
    new, changed = tables.render(text, {"t": "| x |"})
    block = "<!-- table: t -->\n| x |\n<!-- end table -->"
    assert new == f"a\n{block}\nb\n{block}\nc\n"
    assert changed == ["t", "t"]
    with pytest.raises(KeyError, match="unknown"):
        tables.render("<!-- table: unknown -->\n<!-- end table -->", {})


def test_readme_is_a_front_door():
    lines = (REPO_ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines; the reference belongs in docs/"


@pytest.mark.parametrize("path", DOCUMENTS, ids=lambda p: p.name)
def test_relative_links_resolve(path: Path):
    text = path.read_text(encoding="utf-8")
    missing = []
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if "://" in target:
            continue
        if not (path.parent / target).exists():
            missing.append(target)
    assert not missing, f"{path.relative_to(REPO_ROOT)} links to missing files {missing}"


def test_corpus_counts_in_docs_match_the_repository():
    """Counts of the bad-input corpora are written in prose; they must be the number of files."""
    robots = len(list((REPO_ROOT / "tests" / "bad_robots").iterdir()))
    urdfs = len(list((REPO_ROOT / "tests" / "bad_urdf").iterdir()))
    mjcfs = len(list((REPO_ROOT / "tests" / "bad_mjcf").iterdir()))
    found = 0
    for path in DOCUMENTS:
        text = path.read_text(encoding="utf-8")
        for count in re.findall(r"(\d+) broken robot files", text):
            assert int(count) == robots, f"{path.name}: {count} broken robot files, tests/bad_robots has {robots}"
            found += 1
        for count in re.findall(r"(\d+) broken URDFs", text):
            assert int(count) == urdfs, f"{path.name}: {count} broken URDFs, tests/bad_urdf has {urdfs}"
            found += 1
        for count in re.findall(r"(\d+) broken MJCF (?:files|models)", text):
            assert int(count) == mjcfs, f"{path.name}: {count} broken MJCF files, tests/bad_mjcf has {mjcfs}"
            found += 1
        for count in re.findall(r"`tests/bad_robots/`, `tests/test_bad_input.py` \| (\d+) files", text):
            assert int(count) == robots, f"{path.name}: {count} files, tests/bad_robots has {robots}"
            found += 1
    assert found >= 3


def test_no_issue_numbers_outside_the_changelog():
    """The docs describe the current state; history (by issue, round or session) is in docs/CHANGELOG.md."""
    offenders = []
    for path in DOCUMENTS:
        if path.name == "CHANGELOG.md":
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if re.search(r"\bissue \d+|\b(second|first|third|fourth) (round|session)\b", line, re.I):
                offenders.append(f"{path.name}:{number}")
    assert not offenders, f"history in the reference docs: {offenders}"
