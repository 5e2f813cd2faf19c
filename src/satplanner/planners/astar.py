"""A* on the known hex map.

* ``astar`` — the paper's A*: f = g + h with h the Euclidean distance between cell
  centres (Eq. 2). Admissible (a move is exactly one unit long) but loose on hexagons.
* ``astar-hex`` — A* with the exact obstacle-free hex distance, the heuristic a
  practitioner would use: admissible, consistent and much tighter.

Search space = number of expanded nodes (the closed set), as in the paper.
"""

from __future__ import annotations

from satplanner.failure import FailureKind
from satplanner.planners.base import Planner, PlanResult, Problem
from satplanner.world.graphsearch import SearchOutcome, best_first, load_kernels


class GraphSearchPlanner(Planner):
    """A planner on the compiled best-first search: loading the compiled kernels is its one-off set-up."""

    def load(self) -> None:
        load_kernels()


class AStar(GraphSearchPlanner):
    """A* with the Euclidean heuristic of the paper's Eq. 2."""

    name = "astar"
    family = "search-based"
    heuristic = "euclidean"

    def _plan(self, problem: Problem) -> PlanResult:
        out = best_first(problem.hexmap, problem.start, problem.goal, self.heuristic)
        return search_result(self.name, problem, out)


class AStarHex(AStar):
    """A* with the exact hex-distance heuristic."""

    name = "astar-hex"
    heuristic = "hex"


def search_result(name: str, problem: Problem, out: SearchOutcome) -> PlanResult:
    """Turn a graph-search outcome into a :class:`PlanResult`."""
    hexmap = problem.hexmap
    return PlanResult(
        planner=name,
        success=out.path is not None,
        path=out.path or [],
        search_space=out.expanded,
        nodes_generated=out.generated,
        failure_reason=None if out.path is not None else "unreachable: the search exhausted the start's component",
        failure_kind=None if out.path is not None else FailureKind.UNREACHABLE,
        explored=hexmap.cells(out.closed),
    )
