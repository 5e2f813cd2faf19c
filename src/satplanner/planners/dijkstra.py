"""Dijkstra's algorithm on the known hex map (unit move costs, stops when the goal is expanded).

Search space = number of expanded nodes (the closed set), as in the paper.
"""

from __future__ import annotations

from satplanner.planners.astar import GraphSearchPlanner, search_result
from satplanner.planners.base import PlanResult, Problem
from satplanner.world.graphsearch import best_first


class Dijkstra(GraphSearchPlanner):
    """Uniform-cost search from the start until the goal is expanded."""

    name = "dijkstra"
    family = "search-based"

    def _plan(self, problem: Problem) -> PlanResult:
        return search_result(self.name, problem, best_first(problem.hexmap, problem.start, problem.goal, None))
