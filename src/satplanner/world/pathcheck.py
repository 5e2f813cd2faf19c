"""Independent check of a returned path: every planner's output goes through it before it counts."""

from __future__ import annotations

from satplanner.world.hexgrid import Offset, direction_between
from satplanner.world.hexmap import HexMap


def path_problem(hexmap: HexMap, path: list[Offset], start: Offset, goal: Offset) -> str | None:
    """Why ``path`` is not a valid solution, or None when it is.

    Valid means: starts at ``start``, ends at ``goal``, every cell is on the map and free,
    and every step is a move to one of the six neighbours (odd-r offset cells).
    """
    if not path:
        return "empty path"
    if tuple(path[0]) != tuple(start):
        return f"path starts at {tuple(path[0])}, not at the start {tuple(start)}"
    if tuple(path[-1]) != tuple(goal):
        return f"path ends at {tuple(path[-1])}, not at the goal {tuple(goal)}"
    for i, cell in enumerate(path):
        c = (int(cell[0]), int(cell[1]))
        if not hexmap.in_bounds(c):
            return f"step {i}: {c} is off the map"
        if not hexmap.is_free(c):
            return f"step {i}: {c} is blocked"
        if i and direction_between((int(path[i - 1][0]), int(path[i - 1][1])), c) is None:
            return f"step {i}: {tuple(path[i - 1])} -> {c} is not a neighbour move"
    return None
