"""The package's shape: common parts know no algorithm."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).parents[1] / "sb3_options"


def _imported_modules(path: Path) -> set[str]:
    modules = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            modules.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module is not None:
            modules.add(node.module)
    return modules


def test_common_imports_no_algorithm():
    files = sorted((PACKAGE / "common").glob("*.py"))
    assert len(files) >= 5
    offenders = {
        path.name: sorted(m for m in _imported_modules(path) if m.startswith("sb3_options.option_critic")) for path in files
    }
    assert {name: found for name, found in offenders.items() if found} == {}
