"""The CLI with a deliberately slow planner registered, for the kill-and-resume test.

Run as a script: ``python slowbench.py bench ...``. The registration is at module level so
that pool workers (which re-import the main module) know the planner too.
"""

from __future__ import annotations

import sys
import time

from satplanner.planners import registry
from satplanner.planners.astar import AStar
from satplanner.planners.base import PlanResult, Problem


class SlowAStar(AStar):
    """A* that first sleeps 30 ms, so a run lasts long enough to be killed half-way."""

    name = "slow-astar"

    def _plan(self, problem: Problem) -> PlanResult:
        time.sleep(0.03)
        return super()._plan(problem)


registry.PLANNERS["slow-astar"] = "slowbench:SlowAStar"

if __name__ == "__main__":
    from satplanner.cli.main import main

    sys.argv[0] = "satplanner"
    main()
