"""Behaviour checks shared by the local planners' tests (DWA, APF, RL)."""

from __future__ import annotations

from satplanner.planners import PlanResult, Problem
from satplanner.world.hexgrid import distance
from satplanner.world.pathcheck import path_problem


def assert_honest(problem: Problem, result: PlanResult) -> None:
    """A success is a valid path (contiguous, free, start to goal) of the reported length; a failure says why."""
    if result.success:
        assert result.failure_reason is None
        assert path_problem(problem.hexmap, result.path, problem.start, problem.goal) is None
        assert result.path_length == len(result.path) - 1 == result.details["moves"]
        assert result.path_length >= distance(problem.start, problem.goal)
    else:
        assert result.failure_reason in ("collision", "stuck", "budget")
        assert result.path == [] and result.path_length is None
