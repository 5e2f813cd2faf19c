"""APF on the unknown map: reaches open goals, gets stuck in a U-trap, collisions are genuine."""

from __future__ import annotations

import numpy as np
import pytest

from local_planner_checks import assert_honest
from realtime_maps import open_problem, u_trap_problem, walled_goal_problem
from satplanner.errors import InputError
from satplanner.hardmaps import u_trap
from satplanner.hexgrid import distance
from satplanner.hexmap import HexMap
from satplanner.planners import make_planner
from satplanner.planners.base import Problem
from satplanner.problemsets import generated_trials


@pytest.mark.parametrize("goal", [(17, 10), (15, 3), (4, 18)])
def test_reaches_the_goal_in_open_space(goal: tuple[int, int]) -> None:
    problem = open_problem(goal)
    result = make_planner("apf").plan(problem)
    assert result.success, result.failure_reason
    assert_honest(problem, result)
    assert result.path_length <= distance(problem.start, goal) + 3
    assert result.search_space is None


@pytest.mark.parametrize("problem", [u_trap_problem(), Problem(*u_trap())], ids=["cup", "hardmaps-u-trap"])
def test_stuck_in_a_u_trap_facing_the_goal(problem: Problem) -> None:
    result = make_planner("apf").plan(problem)
    assert result.failure_reason == "stuck"
    assert_honest(problem, result)


def test_without_repulsion_it_drives_into_the_wall() -> None:
    """The collision check uses the true map: a wall across the way is a genuine collision, not a path."""
    grid = np.zeros((20, 22), dtype=bool)
    grid[5:16, 10] = True
    problem = Problem(HexMap(grid, "wall"), (3, 10), (17, 10))
    result = make_planner("apf", repulsive_gain=0.0).plan(problem)
    assert result.failure_reason == "collision"
    assert tuple(result.details["collision_cell"]) == (10, 10)
    assert_honest(problem, result)
    # With repulsion it stops in front of the wall instead: a straight wall across the way is a local minimum.
    assert make_planner("apf").plan(problem).failure_reason == "stuck"


def test_unreachable_goal_and_budget() -> None:
    assert make_planner("apf").plan(walled_goal_problem()).failure_reason in ("stuck", "budget")
    assert make_planner("apf", max_steps=5).plan(open_problem()).failure_reason == "budget"


def test_generated_maps_give_honest_paths_and_genuine_reasons() -> None:
    planner = make_planner("apf")
    for trial in generated_trials(4000, 4, 4):
        problem = Problem(trial.hexmap, trial.start, trial.goal)
        assert_honest(problem, planner.plan(problem))


def test_bad_options_are_input_errors() -> None:
    with pytest.raises(InputError, match="step_size"):
        make_planner("apf", step_size=-1.0)
