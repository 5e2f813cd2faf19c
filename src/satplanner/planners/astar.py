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
from satplanner.world.hexmap import CellList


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
    """Turn a graph-search outcome into a :class:`PlanResult` (path and explored cells stay flat indices until read)."""
    explored = CellList(out.closed, problem.hexmap.width)
    if out.path is not None:
        return PlanResult(name, True, out.path, out.expanded, out.generated, explored=explored)
    return PlanResult(
        name, False, [], out.expanded, out.generated, explored=explored, failure_kind=FailureKind.UNREACHABLE,
        failure_reason="unreachable: the search exhausted the start's component",
    )  # fmt: skip
