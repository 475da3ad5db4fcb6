"""The documentation builds strictly (a warning fails), and what it shows is what the code and the results say."""

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(path for path in DOCS.rglob("*.md") if "_build" not in path.parts)
DOC_PACKAGES = ("sphinx", "myst_parser", "furo")
FAST_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg"}


def require_doc_packages() -> None:
    missing = [name for name in DOC_PACKAGES if importlib.util.find_spec(name) is None]
    if missing:
        message = f"documentation packages not installed: {missing} (pip install -e '.[docs]')"
        if os.environ.get("CI"):
            pytest.fail(message)  # CI installs .[dev], which includes them: a skip there would hide a broken install
        pytest.skip(message)


def test_docs_build_without_warnings(tmp_path):
    require_doc_packages()
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
    command += ["-d", str(tmp_path / "doctrees"), str(DOCS), str(tmp_path / "html")]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, f"sphinx-build failed:\n{result.stdout}\n{result.stderr}"
    for page in ("index", "install", "quickstart", "modules/option_critic", "guide/four_rooms", "benchmark", "api"):
        assert (tmp_path / "html" / f"{page}.html").is_file()


def tracked_files(prefix: str) -> set[str] | None:
    """Files under ``prefix`` known to git (committed or staged); None outside a git checkout."""
    if shutil.which("git") is None:
        return None
    result = subprocess.run(["git", "ls-files", prefix], cwd=ROOT, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        return None
    return set(result.stdout.split())


def numbers_in(node) -> list[float]:
    """Every number in a JSON document."""
    if isinstance(node, dict):
        return [number for value in node.values() for number in numbers_in(value)]
    if isinstance(node, list):
        return [number for value in node for number in numbers_in(value)]
    if isinstance(node, (int, float)) and not isinstance(node, bool):
        return [float(node)]
    return []


def test_result_tables_quote_their_files():
    """A table row that names a result file shows only numbers that are in that file (rounded as displayed)."""
    tracked = tracked_files("benchmarks/results")
    rows_checked = 0
    for page in PAGES:
        for line in page.read_text().splitlines():
            match = re.search(r"`(benchmarks/results/[^`]+\.json)`", line)
            if not line.startswith("|") or match is None:
                continue
            path = match.group(1)
            assert (ROOT / path).is_file(), f"{page.name} cites {path}, which does not exist"
            if tracked is not None:
                assert path in tracked, f"{page.name} cites {path}, which is not committed"
            values = numbers_in(json.loads((ROOT / path).read_text()))
            row = line.replace(match.group(0), "")
            for number in re.findall(r"-?\d[\d,]*(?:\.\d+)?", row):
                decimals = len(number.split(".")[1]) if "." in number else 0
                shown = float(number.replace(",", ""))
                assert any(abs(round(value, decimals) - shown) < 1e-9 for value in values), (
                    f"{page.name}: {number} is not in {path}: {line}"
                )
            rows_checked += 1
    assert rows_checked > 0


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """benchmarks/report.py reading only the committed (or staged) results: runs still in progress are not tables."""
    spec = importlib.util.spec_from_file_location("benchmark_report", ROOT / "benchmarks" / "report.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    tracked = tracked_files("benchmarks/results")
    if tracked is not None:
        results = tmp_path_factory.mktemp("results")
        for name in tracked:
            target = results / Path(name).relative_to("benchmarks/results")
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(ROOT / name, target)
        module.RESULTS = results
    return module


def test_benchmark_tables_are_generated_from_the_committed_results(report, tmp_path):
    """docs/benchmark.md includes benchmarks/RESULTS.md: it must be what benchmarks/report.py makes of the results."""
    assert "```{include} ../benchmarks/RESULTS.md" in (DOCS / "benchmark.md").read_text()
    report.OUT = tmp_path / "RESULTS.md"
    pages = []
    for page in report.BLOCK_PAGES:  # report.py rewrites the results table of these pages: let it rewrite copies
        copy = tmp_path / page.name
        shutil.copy(page, copy)
        pages.append(copy)
    original_pages, report.BLOCK_PAGES = report.BLOCK_PAGES, pages
    try:
        report.main(["--no-figures"])
    finally:
        report.BLOCK_PAGES = original_pages
    assert report.OUT.read_text() == (ROOT / "benchmarks" / "RESULTS.md").read_text(), (
        "benchmarks/RESULTS.md is stale: run `python benchmarks/report.py` and commit it with the results"
    )
    for copy, page in zip(pages, original_pages, strict=True):
        assert copy.read_text() == page.read_text(), f"the results table of {page.name} is stale: run benchmarks/report.py"


@pytest.mark.parametrize("page", ["README.md", "docs/modules/option_critic.md"])
def test_results_table_is_the_generated_one(report, page):
    """README.md and the algorithm page show the table report.py makes of the committed results, unedited."""
    assert ROOT / page in report.BLOCK_PAGES
    block = report.block_of((ROOT / page).read_text())
    assert block is not None, f"{page} lacks the {report.BLOCK_START} ... {report.BLOCK_END} markers"
    assert block == report.results_block(), f"the results table of {page} is stale: run `python benchmarks/report.py`"


def test_kappa_trace_is_the_output_of_its_example():
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "kappa_rules.py")],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
        env={**os.environ, **FAST_ENV},
    )
    table = result.stdout.strip()
    assert table.count("\n") >= 10
    assert table in (DOCS / "guide" / "deliberation_cost.md").read_text()


def test_install_page_lists_every_extra():
    tomllib = pytest.importorskip("tomllib")
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    listed = set(re.findall(r"^\| `([\w-]+)` \|", (DOCS / "install.md").read_text(), flags=re.M))
    assert listed == set(extras)


def test_python_snippets_of_the_pages_run(tmp_path):
    """The inline python blocks (literalinclude'd examples are run by test_examples.py), on a tiny budget."""
    snippets = []
    for page in PAGES:
        for code in re.findall(r"^```python\n(.*?)^```", page.read_text(), flags=re.S | re.M):
            # Shorten training budgets only: learn(100_000, ...) -> learn(256, ...), a zoo run's "-n", "20000" -> 1024 steps
            code = re.sub(r"\.learn\((?:total_timesteps=)?[\d_]+", ".learn(256", code)
            snippets.append((page.relative_to(DOCS), re.sub(r'"-n", "\d+"', '"-n", "1024"', code)))
    assert snippets
    for page, code in snippets:
        script = tmp_path / "snippet.py"
        script.write_text(code)
        result = subprocess.run(
            [sys.executable, str(script)],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=180,
            check=False,
            env={**os.environ, **FAST_ENV},
        )
        assert result.returncode == 0, f"a python block of {page} failed:\n{code}\n{result.stderr}"
