"""The local runner: small work stays in this process, larger work brings in worker processes; results are the same."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest

from satplanner.bench import Benchmark, runner
from satplanner.world.scenario import load_trials


def _run(small_dataset: Path, tmp_path: Path, workers: int, name: str) -> tuple[list[dict], runner._LocalRun]:
    seen: list[runner._LocalRun] = []
    original = runner._LocalRun.__init__

    def spy(self: runner._LocalRun, *args: object) -> None:
        original(self, *args)  # type: ignore[arg-type]
        seen.append(self)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(runner._LocalRun, "__init__", spy)
        bench = Benchmark(["astar"], [small_dataset], tmp_path / f"{name}.sqlite", workers=workers)
        bench.run()
    rows = [{k: v for k, v in r.items() if k != "wall_time_s"} for r in bench.rows()]
    return rows, seen[0]


def test_small_work_stays_in_process_and_large_work_starts_workers(small_dataset: Path, tmp_path: Path) -> None:
    alone, local = _run(small_dataset, tmp_path, 2, "small")
    assert local.pool is None  # 20 A* trials: far less than a worker's start-up
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(runner, "POOL_WORTH_S", 0.0)  # any work left is worth a worker
        mp.setattr(runner, "MIN_TIMED_S", 0.0)
        pooled, local = _run(small_dataset, tmp_path, 2, "pooled")
    assert local.pool is not None
    assert pooled == alone  # the same trials, the same outcomes, wherever they ran


def test_a_used_map_still_pickles_for_a_worker(small_dataset: Path) -> None:
    trial = load_trials(next(small_dataset.glob("*.scen")))[0]
    from satplanner.planners import Problem, make_planner

    make_planner("astar").plan(Problem(trial.hexmap, trial.start, trial.goal))  # fills the map's caches
    copy = pickle.loads(pickle.dumps(trial.hexmap))
    assert (copy.blocked == trial.hexmap.blocked).all() and copy.name == trial.hexmap.name
