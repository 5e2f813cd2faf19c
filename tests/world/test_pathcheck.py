"""The independent path check every planner's output goes through: each way a path can be wrong."""

from __future__ import annotations

import numpy as np
import pytest

from satplanner.world.hexmap import HexMap
from satplanner.world.pathcheck import path_problem

GRID = np.zeros((3, 4), dtype=bool)
GRID[1, 1] = True  # (1, 1) is blocked
MAP = HexMap(GRID, "check")
START, GOAL = (0, 0), (3, 0)


def test_a_valid_path_passes() -> None:
    assert path_problem(MAP, [(0, 0), (1, 0), (2, 0), (3, 0)], START, GOAL) is None


@pytest.mark.parametrize(
    ("path", "start", "goal", "cause"),
    [
        ([], START, GOAL, "empty path"),
        ([(1, 0), (2, 0), (3, 0)], START, GOAL, "not at the start (0, 0)"),
        ([(0, 0), (1, 0), (2, 0)], START, GOAL, "not at the goal (3, 0)"),
        ([(0, 0), (0, 1), (1, 1), (2, 1), (3, 0)], START, GOAL, "step 2: (1, 1) is blocked"),
        ([(0, 0), (1, 1)], START, (1, 1), "step 1: (1, 1) is blocked"),
        ([(0, 0), (-1, 0), (0, 0), (1, 0), (2, 0), (3, 0)], START, GOAL, "step 1: (-1, 0) is off the map"),
        ([(0, 0), (2, 0), (3, 0)], START, GOAL, "step 1: (0, 0) -> (2, 0) is not a neighbour move"),
        ([(0, 0), (0, 0), (1, 0), (2, 0), (3, 0)], START, GOAL, "not a neighbour move"),
    ],
    ids=["empty", "start", "goal", "through-obstacle", "ends-in-obstacle", "off-map", "jump", "stay"],
)
def test_every_way_a_path_is_wrong_is_named(path, start, goal, cause: str) -> None:
    problem = path_problem(MAP, path, start, goal)
    assert problem is not None and cause in problem, problem


def test_a_blocked_start_is_caught_too() -> None:
    assert path_problem(MAP, [(1, 1), (2, 1)], (1, 1), (2, 1)) == "step 0: (1, 1) is blocked"
