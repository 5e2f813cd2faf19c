"""A fresh process's first search reports numba's import and the kernels' loading as ``load_time_s``, not as search."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import write_map

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("planner", ["astar-hex", "satplanner"])
def test_the_first_search_of_a_fresh_process_reports_its_one_off_load_apart(planner: str, tmp_path: Path) -> None:
    path = tmp_path / "open.map"
    write_map(HexMap(np.zeros((60, 60), dtype=bool)), path)  # above the cells searched uncompiled: numba loads
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    args = ["plan", str(path), "--start", "1,1", "--goal", "50,55", "--planner", planner, "--json"]
    out = subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    # Importing numba alone takes ~0.3 s; the search itself a few milliseconds (was reported as seconds).
    assert result["load_time_s"] > 0.1
    assert result["wall_time_s"] < 0.25 * result["load_time_s"]
    assert result.get("decision_time_max_s", 0.0) < 0.25 * result["load_time_s"]
