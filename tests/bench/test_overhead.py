"""``experiment overhead`` and ``experiment scaleout``'s measurements run and give sane figures (small settings)."""

from __future__ import annotations

from pathlib import Path

import pytest

from satplanner.bench import overhead
from satplanner.bench.scaleout import measure
from satplanner.bench.specs import PlannerSpec
from satplanner.world.scenario import load_trials


def test_plan_costs_more_than_its_bare_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(overhead, "QUERIES", (("maze", 64, 0),))
    (row,) = overhead.search_wrapper(rounds=1)
    assert row["moves"] > 0 and row["plan_us"] > row["kernel_us"] > 0 and row["kernel_dispatch_us"] > 0


def test_the_floor_of_a_kernel_call_and_of_a_result_is_measured() -> None:
    floor = overhead.call_floor(rounds=1, calls=50)
    assert set(floor) == {"entry_us", "dispatch_us", "result_us"} and min(floor.values()) > 0


@pytest.mark.slow
def test_the_mujoco_step_is_timed_on_identical_rolls() -> None:
    pytest.importorskip("mujoco")
    figures = overhead.mujoco_step(rolls=1)
    assert figures is not None and figures["steps"] > 100 and figures["mj_step_us"] > 0


def test_scaleout_measures_work_serial_part_and_a_local_round_trip(small_dataset: Path) -> None:
    trials = [t for f in sorted(small_dataset.glob("*.scen")) for t in load_trials(f)][:10]
    terms = measure([PlannerSpec.of("astar")], trials, dask=False)
    assert terms.trials == 10 and terms.work_s > 0 and terms.serial_s > 0
    assert set(terms.overhead_s) == {"local"} and terms.overhead_min_s["local"] <= terms.overhead_s["local"]
