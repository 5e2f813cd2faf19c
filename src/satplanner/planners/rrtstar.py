"""RRT* (Karaman & Frazzoli 2011) through OMPL, on the continuous plane of the hex map.

OMPL's ``geometric::RRTstar`` with the path-length objective and OMPL's defaults except
where an option says otherwise; the plane, validity, budget and path conversion are in
:mod:`satplanner.planners.ompl_common`. RRT* is anytime: it keeps improving its tree until
the iteration budget is spent, so the returned path is its best after ``iterations``.

Search space = number of vertices in OMPL's planner data (the tree).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ompl import geometric as og

from satplanner.planners.ompl_common import ITERATIONS, HexPlane, OmplOptions, OmplPlanner, planner_data_vertices
from satplanner.world.hexgrid import Offset


@dataclass(frozen=True)
class RRTstarOptions(OmplOptions):
    """RRT* options: the budget (see :class:`OmplOptions`), the steering range and the goal bias.

    ``range`` is the longest edge in plane units (cell spacing = 1); 0 keeps OMPL's
    automatic choice (a fifth of the map's diagonal). ``goal_bias`` is the probability of
    sampling the goal (OMPL's default 0.05). The default budget is 1,000 iterations (≈0.05 s
    per trial on the default dataset).
    """

    iterations: int = field(default=1000, metadata=ITERATIONS)

    range: float = field(default=0.0, metadata={"min": 0})
    """Longest edge in plane units (cell spacing = 1); 0 = OMPL's choice (a fifth of the map's diagonal)."""
    goal_bias: float = field(default=0.05, metadata={"min": 0, "max": 1})
    """Probability of sampling the goal."""


class RRTstar(OmplPlanner):
    """OMPL's RRT* on the hex plane."""

    name = "rrtstar"
    Options = RRTstarOptions

    def _make_planner(self, si: Any) -> Any:
        planner = og.RRTstar(si)
        if self.options.range > 0:
            planner.setRange(self.options.range)
        planner.setGoalBias(self.options.goal_bias)
        return planner

    def _search_space(self, ss: Any, si: Any, plane: HexPlane) -> tuple[int, list[Offset]]:
        return planner_data_vertices(ss, si, plane)
