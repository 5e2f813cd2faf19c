"""A* on the known hex map.

* ``astar`` — the paper's A*: f = g + h with h the Euclidean distance between cell
  centres (Eq. 2). Admissible (a move is exactly one unit long) but loose on hexagons.
* ``astar-hex`` — A* with the exact obstacle-free hex distance, the heuristic a
  practitioner would use: admissible, consistent and much tighter.

Search space = number of expanded nodes (the closed set), as in the paper.
"""

from __future__ import annotations

from typing import ClassVar

from satplanner.failure import FailureKind
from satplanner.planners.base import Planner, PlanResult, Problem
from satplanner.world.graphsearch import load_kernels, search_flat
from satplanner.world.hexmap import CellList


class GraphSearchPlanner(Planner):
    """A planner on the compiled best-first search: loading the compiled kernels is its one-off set-up."""

    heuristic: ClassVar[str | None]
    """A*'s heuristic (:data:`~satplanner.world.graphsearch.HEURISTICS`), or None for Dijkstra."""

    def load(self) -> None:
        load_kernels()

    def _plan(self, problem: Problem) -> PlanResult:
        """The search's outcome as a :class:`PlanResult`, its path and explored cells left as flat indices where the
        search put them until read (:func:`~satplanner.world.graphsearch.search_flat`).

        Written out in one function, the fields given by position: a helper's call and keywords cost 0.3 µs of a
        15-move query's 5 µs ``plan()``.
        """
        cells, off, expanded, generated, moves = search_flat(
            problem.hexmap, problem.start, problem.goal, self.heuristic
        )
        w = problem.hexmap.width
        closed_end = off + expanded
        explored = CellList(cells, w, off, closed_end)
        if moves >= 0:
            path = CellList(cells, w, closed_end, closed_end + moves + 1)
            return PlanResult(self.name, True, path, expanded, generated, 0.0, 0.0, None, {}, explored)
        return PlanResult(
            self.name, False, [], expanded, generated, explored=explored, failure_kind=FailureKind.UNREACHABLE,
            failure_reason="unreachable: the search exhausted the start's component",
        )  # fmt: skip


class AStar(GraphSearchPlanner):
    """A* with the Euclidean heuristic of the paper's Eq. 2."""

    name = "astar"
    family = "search-based"
    heuristic = "euclidean"


class AStarHex(AStar):
    """A* with the exact hex-distance heuristic."""

    name = "astar-hex"
    heuristic = "hex"
