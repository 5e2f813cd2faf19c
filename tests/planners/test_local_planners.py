"""DWA and APF, the real-time planners, on the unknown map: the behaviour both must show.

They reach goals in open space, get stuck in a U-trap facing the goal, end on their step
budget, and every path they report is honest on generated maps. Planner-specific checks
are in ``test_dwa.py`` and ``test_apf.py``.
"""

from __future__ import annotations

import pytest
from local_planner_checks import assert_honest
from realtime_maps import open_problem, u_trap_problem, walled_goal_problem

from satplanner.planners import make_planner
from satplanner.planners.base import Problem
from satplanner.world.hardmaps import u_trap
from satplanner.world.hexgrid import distance
from satplanner.world.problemsets import generated_trials

LOCAL_PLANNERS = ("dwa", "apf")


@pytest.mark.parametrize("name", LOCAL_PLANNERS)
@pytest.mark.parametrize("goal", [(17, 10), (15, 3), (4, 18)])
def test_reaches_the_goal_in_open_space(name: str, goal: tuple[int, int]) -> None:
    problem = open_problem(goal)
    result = make_planner(name).plan(problem)
    assert result.success, result.failure_reason
    assert_honest(problem, result)
    assert result.path_length is not None and result.path_length <= distance(problem.start, goal) + 3
    assert result.search_space is None


@pytest.mark.parametrize("name", LOCAL_PLANNERS)
@pytest.mark.parametrize("problem", [u_trap_problem(), Problem(*u_trap())], ids=["cup", "hardmaps-u-trap"])
def test_stuck_in_a_u_trap_facing_the_goal(name: str, problem: Problem) -> None:
    result = make_planner(name).plan(problem)
    assert result.failure_reason == "stuck"
    assert_honest(problem, result)


@pytest.mark.parametrize("name", LOCAL_PLANNERS)
def test_unreachable_goal_and_budget(name: str) -> None:
    assert make_planner(name).plan(walled_goal_problem()).failure_reason in ("stuck", "budget")
    assert make_planner(name, max_steps=5).plan(open_problem()).failure_reason == "budget"


@pytest.mark.parametrize("name", LOCAL_PLANNERS)
def test_generated_maps_give_honest_paths_and_genuine_reasons(name: str) -> None:
    planner = make_planner(name)
    for trial in generated_trials(4000, 4, 4):
        problem = Problem(trial.hexmap, trial.start, trial.goal)
        assert_honest(problem, planner.plan(problem))
