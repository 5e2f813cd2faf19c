"""DWA on the unknown map: reaches open goals, gets stuck in a U-trap, reports honest paths."""

from __future__ import annotations

import pytest

from local_planner_checks import assert_honest
from realtime_maps import open_problem, u_trap_problem, walled_goal_problem
from satplanner.errors import InputError
from satplanner.hardmaps import u_trap
from satplanner.hexgrid import distance
from satplanner.planners import make_planner
from satplanner.planners.base import Problem
from satplanner.problemsets import generated_trials


@pytest.mark.parametrize("goal", [(17, 10), (15, 3), (4, 18)])
def test_reaches_the_goal_in_open_space(goal: tuple[int, int]) -> None:
    problem = open_problem(goal)
    result = make_planner("dwa").plan(problem)
    assert result.success, result.failure_reason
    assert_honest(problem, result)
    assert result.path_length <= distance(problem.start, goal) + 3
    assert result.search_space is None


@pytest.mark.parametrize("problem", [u_trap_problem(), Problem(*u_trap())], ids=["cup", "hardmaps-u-trap"])
def test_stuck_in_a_u_trap_facing_the_goal(problem: Problem) -> None:
    result = make_planner("dwa").plan(problem)
    assert result.failure_reason == "stuck"
    assert_honest(problem, result)


def test_unreachable_goal_and_budget() -> None:
    problem = walled_goal_problem()
    assert make_planner("dwa").plan(problem).failure_reason in ("stuck", "budget")
    assert make_planner("dwa", max_steps=5).plan(open_problem()).failure_reason == "budget"


def test_generated_maps_give_honest_paths_and_genuine_reasons() -> None:
    planner = make_planner("dwa")
    for trial in generated_trials(4000, 4, 4):
        problem = Problem(trial.hexmap, trial.start, trial.goal)
        assert_honest(problem, planner.plan(problem))


def test_deterministic() -> None:
    problem = generated_trials(4000, 1, 1)[0]
    p = Problem(problem.hexmap, problem.start, problem.goal)
    a, b = make_planner("dwa").plan(p), make_planner("dwa").plan(p)
    assert (a.path, a.failure_reason, a.details) == (b.path, b.failure_reason, b.details)


def test_bad_options_are_input_errors() -> None:
    with pytest.raises(InputError, match="max_speed"):
        make_planner("dwa", max_speed=0.0)
    with pytest.raises(InputError, match="patience"):
        make_planner("dwa", patience=0)
