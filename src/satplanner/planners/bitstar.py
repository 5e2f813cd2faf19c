"""BIT* (Gammell, Srinivasa & Barfoot 2015) through OMPL, on the continuous plane of the hex map.

OMPL's ``geometric::BITstar`` with the path-length objective and OMPL's defaults except
the batch size when set; the plane, validity, budget and path conversion are in
:mod:`satplanner.planners.ompl_common`.

Search space = the samples BIT* kept valid plus its start and goal, i.e. what OMPL's
planner data holds (samples and tree vertices) before any pruning. It is counted here
through the state-validity checker, because OMPL's ``BITstar::getPlannerData`` keeps every
sample alive until the process ends (a static set in ``ImplicitGraph``; measured
+0.3 MB per call, so a 1,000-trial benchmark would grow by ~300 MB). ``details`` gives
both figures where they can be compared (``benchmarks/bench_baselines.py --check-bitstar``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ompl import geometric as og

from satplanner.planners.ompl_common import ITERATIONS, HexPlane, OmplOptions, OmplPlanner
from satplanner.world.hexgrid import Offset


@dataclass(frozen=True)
class BITstarOptions(OmplOptions):
    """BIT* options: the budget (see :class:`OmplOptions`) and the samples per batch (OMPL's default 100).

    The default budget, 4,000 iterations, costs about the same wall time per trial as
    RRT*'s 1,000 on the default dataset (≈0.05 s; ``benchmarks/bench_baselines.py``): a BIT*
    iteration is one step of its edge queue, much cheaper than an RRT* sample.
    """

    iterations: int = field(default=4000, metadata=ITERATIONS)
    samples_per_batch: int = field(default=100, metadata={"min": 1})
    """Samples added per batch (OMPL's default 100)."""


class BITstar(OmplPlanner):
    """OMPL's BIT* on the hex plane."""

    name = "bitstar"
    Options = BITstarOptions

    def _make_planner(self, si: Any) -> Any:
        planner = og.BITstar(si)
        planner.setSamplesPerBatch(self.options.samples_per_batch)
        return planner

    def _search_space(self, ss: Any, si: Any, plane: HexPlane) -> tuple[int, list[Offset]]:
        return len(plane.valid_states), list(dict.fromkeys(plane.valid_states))
