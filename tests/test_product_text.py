"""What a user reads speaks of the product, not of how it was made, and stays readable: short pages, short cells."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
PAGES = sorted(path for path in (ROOT / "docs").rglob("*.md") if "_build" not in path.parts)
PRODUCT_TEXT = [ROOT / "README.md", ROOT / "benchmarks" / "RESULTS.md", *PAGES, *sorted((ROOT / "hyperparams").glob("*.yml"))]

#: Phrases about the making of the package (work sessions, the hosts it ran on, the tracker's targets, dates of work);
#: the words a product needs ("machines", "host", "nodes" of a cluster, an Optuna "session") stay allowed
MAKING_OF = [
    r"\bsessions? \d+",
    r"\bsessions\b",
    r"\b(?:slow|slower|fast|faster|quiet|loaded) host\b",
    r"\bth(?:is|ese) (?:machines?|hosts?)\b",
    r"\bthe issue's targets?\b",
    r"\bnew this round\b",
    r"\b20\d\d-\d\d-\d\d\b",
]
MAX_CELL = 300


def relative(path: Path) -> str:
    return str(path.relative_to(ROOT))


@pytest.mark.parametrize("path", PRODUCT_TEXT, ids=relative)
def test_no_making_of_phrases(path):
    found = [
        f"{relative(path)}:{number}: {match.group(0)!r}"
        for number, line in enumerate(path.read_text().splitlines(), 1)
        for pattern in MAKING_OF
        for match in re.finditer(pattern, line, flags=re.IGNORECASE)
    ]
    assert not found, "phrases about the making of the package:\n" + "\n".join(found)


def test_the_phrases_are_caught_and_the_product_words_are_not():
    def caught(text: str) -> bool:
        return any(re.search(pattern, text, flags=re.IGNORECASE) for pattern in MAKING_OF)

    for text in ("in session 30", "two sessions", "on a slow host", "a faster host", "on this machine", "new this round"):
        assert caught(text), text
    assert caught("the issue's targets") and caught("the library of 2026-12-13")
    for text in ("several machines", "the host of the PostgreSQL server", "SLURM nodes", "an Optuna study's session"):
        assert not caught(text), text


@pytest.mark.parametrize("path", [ROOT / "README.md", ROOT / "benchmarks" / "RESULTS.md", *PAGES], ids=relative)
def test_table_cells_are_short(path):
    long_cells = [
        f"{relative(path)}:{number}: a cell of {len(cell.strip())} characters: {cell.strip()[:80]}..."
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if line.startswith("|")
        for cell in line.strip().strip("|").split(" | ")
        if len(cell.strip()) > MAX_CELL
    ]
    assert not long_cells, "\n".join(long_cells)


def prose(text: str) -> str:
    """A page without its code blocks, tables and include directives: what a reader reads as text."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
    return "\n".join(line for line in text.splitlines() if not line.startswith("|"))


def test_pages_are_short():
    readme = (ROOT / "README.md").read_text()
    assert len(readme) < 10_000, f"README.md has {len(readme)} characters"
    benchmark = prose((ROOT / "docs" / "benchmark.md").read_text())
    assert len(benchmark) < 30_000, f"docs/benchmark.md has {len(benchmark)} characters of prose"


@pytest.mark.parametrize("path", sorted((ROOT / "hyperparams").glob("*.yml")), ids=lambda path: path.name)
def test_yaml_comment_blocks_are_short(path):
    # an entry's comment says what is tuned and where its numbers are, in a few lines: the measurements are in the docs
    block, longest = 0, 0
    for line in path.read_text().splitlines():
        block = block + 1 if line.lstrip().startswith("#") else 0
        longest = max(longest, block)
    assert longest <= 8, f"{path.name}: a comment block of {longest} lines"
