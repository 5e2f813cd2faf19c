"""The rule reasoner's plan horizon: a re-plan searches a bounded way ahead, and only where that is safe."""

from __future__ import annotations

import numpy as np

from satplanner.agent.knowledge import optimistic_astar
from satplanner.agent.rule import PLAN_HORIZON
from satplanner.planners import Problem, make_planner
from satplanner.world.hexgrid import distance, neighbors
from satplanner.world.hexmap import HexMap


def test_a_far_goal_gets_the_start_of_a_shortest_path_a_near_one_the_whole_path() -> None:
    size, start, far = (400, 400), (5, 5), (390, 380)
    wall = frozenset((x, 8) for x in range(0, 12))
    path = optimistic_astar(start, far, wall, size, PLAN_HORIZON)
    assert path is not None and len(path) == PLAN_HORIZON + 1 and path[-1] != far
    assert distance(start, path[-1]) + distance(path[-1], far) == len(optimistic_astar(start, far, wall, size)) - 1
    near = (60, 70)
    assert optimistic_astar(start, near, wall, size, PLAN_HORIZON) == optimistic_astar(start, near, wall, size)


def test_a_goal_cut_off_is_found_cut_off_once_it_is_within_the_horizon() -> None:
    goal = (200, 200)
    ring = frozenset(neighbors(goal))
    assert optimistic_astar((150, 150), goal, ring, (300, 300), PLAN_HORIZON) is None
    far = optimistic_astar((3, 3), goal, ring, (300, 300), PLAN_HORIZON)  # nothing known is in the way yet
    assert far is not None and len(far) == PLAN_HORIZON + 1
    blocked = np.zeros((300, 300), dtype=bool)
    for x, y in ring:
        blocked[y, x] = True
    result = make_planner("satplanner").plan(Problem(HexMap(blocked), (3, 3), goal))
    assert not result.success and result.failure_kind.value == "unreachable"


def test_on_an_open_map_the_robot_walks_a_shortest_path_on_plans_that_stop_at_the_horizon() -> None:
    hexmap = HexMap(np.zeros((300, 300), dtype=bool))
    start, goal = (2, 2), (290, 295)
    result = make_planner("satplanner").plan(Problem(hexmap, start, goal))
    assert result.success and result.path_length == distance(start, goal) > 2 * PLAN_HORIZON
