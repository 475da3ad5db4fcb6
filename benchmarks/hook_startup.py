"""
Start-up cost of the RL Zoo import hook (the sb3_options_zoo.pth line): `python -c pass` with the hook active and
with it switched off (SB3_OPTIONS_ZOO_HOOK=0 makes the hook module return at once), alternated, and the hook's own
import time from `python -X importtime`. Writes benchmarks/results/hook_startup.json.

    python benchmarks/hook_startup.py --runs 40
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

RESULT = Path(__file__).parent / "results" / "hook_startup.json"


def wall_ms(env: dict[str, str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], env=env, check=True)
    return (time.perf_counter() - start) * 1000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=40)
    args = parser.parse_args()
    on = dict(os.environ)
    off = {**os.environ, "SB3_OPTIONS_ZOO_HOOK": "0"}
    with_hook, without_hook = [], []
    for _ in range(args.runs):
        with_hook.append(wall_ms(on))
        without_hook.append(wall_ms(off))
    trace = subprocess.run([sys.executable, "-X", "importtime", "-c", "pass"], env=on, capture_output=True, text=True).stderr
    hook_us = sum(int(m.group(1)) for m in re.finditer(r"import time:\s+(\d+) \|\s+\d+ \|\s+zoo_plugin", trace))
    heavy = [
        name for name in ("torch", "numpy", "gymnasium", "sb3_options", "rl_zoo3") if re.search(rf"\| {name}$", trace, re.M)
    ]
    result = {
        "python": sys.executable,
        "runs": args.runs,
        "median_ms_with_hook": round(statistics.median(with_hook), 2),
        "median_ms_hook_off": round(statistics.median(without_hook), 2),
        "hook_import_self_us": hook_us,
        "heavy_modules_imported_at_startup": heavy,
    }
    RESULT.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
