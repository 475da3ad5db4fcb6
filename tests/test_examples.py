"""Every script of examples/ runs as it is, on a tiny budget, and writes what it says it writes."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))
BUDGET_VARIABLE = "SB3_OPTIONS_EXAMPLE_TIMESTEPS"

# Files each example must leave in its output directory
EXPECTED_OUTPUTS = {
    "quickstart.py": ["option_critic_cartpole.zip"],
    "four_rooms_maps.py": ["four_rooms_termination_maps.png", "four_rooms_trajectory.png"],
    "fixed_vs_flexible.py": ["episodes_original.csv", "episodes_fixed.csv", "episodes_flexible.csv"],
}


def run_example(script: Path, output: Path) -> subprocess.CompletedProcess:
    env = {
        **os.environ,
        BUDGET_VARIABLE: "256",
        "SB3_OPTIONS_EXAMPLE_OUTPUT": str(output),
        # Small networks: one thread each is faster than several threads fighting over shared cores
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
        "MPLBACKEND": "Agg",
    }
    return subprocess.run(
        [sys.executable, str(script)], cwd=output, env=env, capture_output=True, text=True, timeout=180, check=False
    )


def test_there_are_examples():
    assert {script.name for script in SCRIPTS} >= set(EXPECTED_OUTPUTS)


@pytest.mark.parametrize("script", SCRIPTS, ids=[script.name for script in SCRIPTS])
def test_example_runs(script, tmp_path):
    source = script.read_text()
    if ".learn(" in source:
        # The default budget stays in the file (the real one); the tests only shorten it
        assert BUDGET_VARIABLE in source, f"{script.name} trains but does not read {BUDGET_VARIABLE}"
    if "matplotlib" in source or "sb3_options.plots" in source:
        pytest.importorskip("matplotlib")
    result = run_example(script, tmp_path)
    assert result.returncode == 0, f"{script.name} failed:\n{result.stdout}\n{result.stderr}"
    assert result.stdout.strip(), f"{script.name} printed nothing"
    for name in EXPECTED_OUTPUTS.get(script.name, []):
        assert (tmp_path / name).is_file(), f"{script.name} did not write {name}: {sorted(os.listdir(tmp_path))}"
