"""Tasks for worker processes and Dask workers are batches of units sized from the measured cost per trial."""

from __future__ import annotations

import numpy as np

from satplanner.bench import unitsize
from satplanner.bench.runner import WorkUnit
from satplanner.bench.specs import PlannerSpec
from satplanner.bench.unitsize import UnitSizer
from satplanner.world.hexmap import HexMap
from satplanner.world.scenario import Trial

TRIAL = Trial(HexMap(np.zeros((4, 4), dtype=bool)), (0, 0), (3, 3), 3, "t", 0)


def units(n: int, spec: PlannerSpec) -> list[WorkUnit]:
    return [WorkUnit(0, spec, (TRIAL,) * 10) for _ in range(n)]


def test_an_unmeasured_spec_goes_one_unit_at_a_time_then_batches_fill_the_task() -> None:
    astar = PlannerSpec.of("astar")
    sizer = UnitSizer(units(1000, astar), workers=2)
    assert len(sizer.take()) == 1
    sizer.observe(astar, 10, 10 * 0.001)  # 1 ms per trial: 10 ms per unit
    assert len(sizer.take()) == round(unitsize.TASK_S / 0.01)


def test_a_batch_leaves_enough_work_for_every_worker() -> None:
    astar = PlannerSpec.of("astar")
    sizer = UnitSizer(units(40, astar), workers=4)
    sizer.observe(astar, 10, 10 * 0.001)
    assert len(sizer.take()) == 40 // (2 * 4)  # 0.4 s left: an eighth of it, below the task's quarter second


def test_specs_are_measured_apart() -> None:
    astar, rrt = PlannerSpec.of("astar"), PlannerSpec.of("rrtstar")
    sizer = UnitSizer(units(100, astar) + units(100, rrt), workers=1)
    sizer.observe(rrt, 10, 10.0)
    sizer.observe(astar, 10, 0.01)
    batch = sizer.take()
    assert {u.spec for u in batch} == {astar} and len(batch) == round(unitsize.TASK_S / 0.01)
