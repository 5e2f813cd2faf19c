"""Behaviour checks shared by the local planners' tests (DWA, APF, RL)."""

from __future__ import annotations

from satplanner.hexgrid import direction_between, distance
from satplanner.pathcheck import path_problem
from satplanner.planners import PlanResult, Problem


def assert_honest(problem: Problem, result: PlanResult) -> None:
    """Whatever the outcome, the reported cells are free, on the map and contiguous; a success is a valid path."""
    hexmap = problem.hexmap
    assert result.path[0] == problem.start
    for a, b in zip(result.path, result.path[1:], strict=False):
        assert direction_between(a, b) is not None, f"{a} -> {b} is not a neighbour move"
    assert all(hexmap.is_free(c) for c in result.path), "the path enters a blocked cell"
    if result.success:
        assert result.failure_reason is None
        assert path_problem(hexmap, result.path, problem.start, problem.goal) is None
        assert result.path_length == len(result.path) - 1 >= distance(problem.start, problem.goal)
    else:
        assert result.failure_reason in ("collision", "stuck", "budget")
        assert result.path_length is None
