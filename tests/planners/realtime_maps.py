"""Hand-made maps for the local-planner tests (odd-r offset cells)."""

from __future__ import annotations

import math

import numpy as np

from satplanner.planners import Problem
from satplanner.world.hexgrid import center, ring
from satplanner.world.hexmap import HexMap


def open_problem(goal: tuple[int, int] = (17, 10)) -> Problem:
    """A 22 x 20 obstacle-free map, start (3, 10)."""
    return Problem(HexMap(np.zeros((20, 22), dtype=bool), "open"), (3, 10), goal)


def u_trap_problem() -> Problem:
    """A cup of two rings (radius 3 and 4) around the start, open to the west; the goal lies east, behind it.

    The straight line to the goal runs into the bottom of the cup: a local minimum for any planner
    that only follows the goal and pushes away from what it senses.
    """
    grid = np.zeros((25, 30), dtype=bool)
    start = (10, 12)
    sx, sy = center(start)
    for radius in (3, 4):
        for x, y in ring(start, radius):
            cx, cy = center((x, y))
            if abs(math.degrees(math.atan2(cy - sy, cx - sx))) <= 120:
                grid[y, x] = True
    return Problem(HexMap(grid, "u-trap"), start, (22, 12))


def walled_goal_problem() -> Problem:
    """The goal is enclosed by a ring of obstacles: unreachable."""
    grid = np.zeros((20, 22), dtype=bool)
    for x, y in ring((15, 10), 1):
        grid[y, x] = True
    return Problem(HexMap(grid, "walled"), (3, 10), (15, 10))
