"""The documentation's limits: a short README, docs/ within its word budget, no commit hashes
outside CHANGELOG.md, and the performance and reproduction pages opening with their summary table."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted((ROOT / "docs").glob("*.md"))
# 7 to 40 hex digits as a whole word, at least one a digit and one a letter a-f: a commit hash
HASH = re.compile(r"\b(?=[0-9a-f]*[0-9])(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b")
TABLE_ROW = re.compile(r"^\|.*\|\s*$")
TABLE_RULE = re.compile(r"^\|(\s*:?-+:?\s*\|)+\s*$")


def words(path: Path) -> int:
    """Words as `wc -w` counts them: runs of non-whitespace."""
    return len(path.read_text().split())


def test_readme_is_under_900_words():
    assert words(ROOT / "README.md") < 900


def test_docs_are_under_20000_words_in_all():
    assert DOCS, "no docs/*.md found"
    total = sum(words(p) for p in DOCS)
    assert total < 20000, {p.name: words(p) for p in DOCS}


def test_the_hash_pattern_tells_hashes_from_numbers():
    assert HASH.search("git checkout 1ebbc6a")
    assert HASH.search("at 63330cdfc473332d854f938551fa24656259197f")
    for text in ("eps0_c 0.0046543", "energy 0.5621300660", "1e+03", "deadbeef-less", "facade", "0.0001242"):
        assert not HASH.search(text), text


@pytest.mark.parametrize("path", [ROOT / "README.md", *DOCS], ids=lambda p: p.name)
def test_no_commit_hash_outside_the_changelog(path):
    hits = [(n, m.group(0)) for n, line in enumerate(path.read_text().splitlines(), 1)
            for m in HASH.finditer(line)]
    assert not hits, f"{path.name}: commit hashes at (line, word) {hits}; history goes to CHANGELOG.md"


def has_table(lines: list[str]) -> bool:
    """A markdown table: a header row followed by its rule row."""
    return any(TABLE_ROW.match(a) and TABLE_RULE.match(b) for a, b in zip(lines, lines[1:]))


def test_the_table_detector_needs_a_header_and_a_rule():
    assert has_table(["| a | b |", "|---|---|", "| 1 | 2 |"])
    assert not has_table(["| a | b |", "| 1 | 2 |"])
    assert not has_table(["text", "|---|---|"])


@pytest.mark.parametrize("name", ["performance.md", "reproduction.md"])
def test_summary_table_within_the_first_40_lines(name):
    lines = (ROOT / "docs" / name).read_text().splitlines()[:40]
    assert has_table(lines), f"docs/{name} does not open with a summary table"
