"""Dijkstra's algorithm on the known hex map (unit move costs, stops when the goal is expanded).

Search space = number of expanded nodes (the closed set), as in the paper.
"""

from __future__ import annotations

from satplanner.planners.astar import GraphSearchPlanner


class Dijkstra(GraphSearchPlanner):
    """Uniform-cost search from the start until the goal is expanded."""

    name = "dijkstra"
    family = "search-based"
    heuristic = None
