"""The benchmark over executors: the grid simulator (default, keys unchanged) and simulated robots."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from benchutil import bench_json, invoke, without_times

from satplanner.bench import Benchmark, PlannerSpec
from satplanner.bench.specs import resolve
from satplanner.errors import InputError
from satplanner.world.hexmap import HexMap
from satplanner.world.scenario import Trial

SRC = Path(__file__).resolve().parents[2] / "src"


def test_grid_keys_are_the_config_hash_they_always_were_and_a_robot_key_differs() -> None:
    spec = PlannerSpec.of("dstar-lite")
    canonical = json.dumps(spec.build().config(), sort_keys=True, default=str)
    assert resolve(spec).config_hash == hashlib.sha256(canonical.encode()).hexdigest()[:16]
    assert resolve(spec, "grid") == resolve(spec) and resolve(spec).label == "dstar-lite"
    robot = resolve(spec, "kinematic")
    assert robot.config_hash != resolve(spec).config_hash and robot.config["executor"] == "kinematic"
    assert robot.label == "dstar-lite@kinematic"


def test_kinematic_bench_adds_execution_columns_and_leaves_grid_results_unchanged(
    small_dataset: Path, tmp_path: Path
) -> None:
    base = ("--scen", str(small_dataset), "--planner", "satplanner,dstar-lite", "--db", str(tmp_path / "r.sqlite"),
            "--limit", "3", "--workers", "1")  # fmt: skip
    grid = bench_json(*base)
    assert all("execution" not in r and "executor" not in r for r in grid)
    robot = bench_json(*base, "--executor", "kinematic")
    assert [r["planner"] for r in robot] == ["dstar-lite@kinematic", "satplanner@kinematic"]
    for g, r in zip(grid, robot, strict=True):
        ex = r["execution"]
        assert r["executor"] == "kinematic" and r["trials"] == g["trials"] == 3 and ex["trials"] == 3
        assert r["config_hash"] != g["config_hash"]
        assert ex["moves"] > 0 and ex["rolls"] >= ex["moves"] and ex["rolls_per_move"] == ex["rolls"] / ex["moves"]
        assert 0 < ex["mean_deviation"] <= ex["max_deviation"] and isinstance(ex["off_target"], int)
        assert r["success_rate"] == g["success_rate"] == 1.0
    again = bench_json(*base)  # the robot run in the same database changed nothing of the grid's
    assert without_times(again) == without_times(grid)
    out = invoke("bench", *base, "--executor", "kinematic", "--quiet", "--markdown", str(tmp_path / "t.md"))
    assert "Rolls/move" in out and "Off-target" in out
    assert "| Deviation max (L) |" in (tmp_path / "t.md").read_text()


def test_a_known_map_planner_on_a_robot_is_refused_in_one_line(small_dataset: Path, tmp_path: Path) -> None:
    for executor, words in (("kinematic", "knows the map in advance"), ("wheels", "unknown --executor 'wheels'")):
        out = subprocess.run(
            [sys.executable, "-m", "satplanner", "bench", "--scen", str(small_dataset), "--planner",
             "astar,dstar-lite", "--executor", executor, "--db", str(tmp_path / "r.sqlite"), "-q"],
            capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(SRC)}, timeout=120,
        )  # fmt: skip
        assert out.returncode == 2 and words in out.stderr and not out.stdout
        assert out.stderr.strip().count("\n") == 0 and "Traceback" not in out.stderr
    with pytest.raises(InputError, match="knows the map"):
        Benchmark(["rrtstar"], [small_dataset], tmp_path / "r.sqlite", executor="mujoco")
    assert not (tmp_path / "r.sqlite").exists()  # refused before anything was written


@pytest.mark.slow
def test_mujoco_bench_drives_the_physics_robot(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    world = HexMap(np.zeros((4, 5), dtype=bool), name="open")
    trials = [Trial(world, (0, 1), (3, 1), 3, "open.scen", 0)]
    bench = Benchmark(["dstar-lite"], [], tmp_path / "r.sqlite", trials=trials, executor="mujoco", workers=1)
    assert bench.run().stored == 1
    (row,) = bench.table().to_json()
    assert row["planner"] == "dstar-lite@mujoco" and row["success_rate"] == 1.0
    ex = row["execution"]
    assert ex["moves"] >= 3 and ex["rolls"] >= ex["moves"] and ex["max_deviation"] > 0
