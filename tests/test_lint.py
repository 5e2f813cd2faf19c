"""ruff is part of the test suite (PythonRobotics' practice): the code base stays lint-clean."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_check_is_clean() -> None:
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    out = subprocess.run(
        [ruff, "check", "src", "tests", "scripts", "benchmarks"], cwd=ROOT, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stdout + out.stderr


CORE = [
    "world/hexgrid.py", "world/hexmap.py", "world/mapio.py", "world/scenario.py", "world/graphsearch.py",
    "bench/metrics.py", "world/pathcheck.py", "sim/sensors.py", "world/dataset.py", "errors.py", "sim/executor.py",
    "planners/base.py", "planners/astar.py", "planners/dijkstra.py", "planners/registry.py", "registry.py",
    "failure.py", "spec.py", "records.py",
]  # fmt: skip


def test_mypy_strict_on_the_core() -> None:
    """The modules every other part stands on are type-checked strictly."""
    files = [str(ROOT / "src" / "satplanner" / f) for f in CORE]
    cmd = [sys.executable, "-m", "mypy", "--strict", "--ignore-missing-imports", "--no-incremental", *files]
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
