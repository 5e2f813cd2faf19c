"""Every sensing planner through the Executor port: the same results on the grid as ``plan``, and the
outcomes a real robot adds — a cell the LiDAR missed, a roll that slipped, a robot that stopped."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from satplanner.planners import Problem, make_planner
from satplanner.planners.base import OnlinePlanner
from satplanner.sim.executor import MoveReport, MoveStatus
from satplanner.sim.grid import GridExecutor
from satplanner.world.hexgrid import Offset, direction_between
from satplanner.world.hexmap import HexMap
from satplanner.world.pathcheck import path_problem

ONLINE = ["satplanner", "dstar-lite", "dwa", "apf", "rl"]


def corridor() -> Problem:
    """A 16 x 9 map with a wall at x = 8 open at both ends; start west, goal east."""
    grid = np.zeros((9, 16), dtype=bool)
    grid[1:8, 8] = True
    return Problem(HexMap(grid, "corridor"), (2, 4), (13, 4))


@pytest.mark.parametrize("name", ONLINE)
def test_driving_a_grid_executor_gives_the_result_of_plan(name: str) -> None:
    problem = corridor()
    planner = make_planner(name)
    assert isinstance(planner, OnlinePlanner)
    planned = planner.plan(problem)
    driven = planner.drive(GridExecutor(problem.hexmap, planner.lidar_range), problem.navigation())
    assert (driven.success, driven.path, driven.search_space) == (planned.success, planned.path, planned.search_space)


@pytest.mark.parametrize("name", ["satplanner", "dstar-lite"])
def test_a_cell_the_belief_holds_free_but_the_world_blocks_is_a_new_obstacle(name: str) -> None:
    problem = corridor()
    plain = make_planner(name).plan(problem)
    surprise = plain.path[3]  # on the robot's way; the LiDAR does not see it
    world = problem.hexmap.with_blocked([surprise])
    executor = GridExecutor(world, seen=problem.hexmap)
    result = make_planner(name).drive(executor, problem.navigation())
    assert result.success, result.failure_reason
    assert surprise not in result.path
    assert executor.collisions >= 1  # it did bump into it, and went on


class Slips(GridExecutor):
    """Every third move ends in the free neighbour of the target nearest the start (a roll that slipped)."""

    def move(self, target: Offset) -> MoveReport:
        before = self.position
        report = super().move(target)
        if report.ok and self.moves % 3 == 0:
            slip = next(c for c in self.hexmap.free_neighbors(target) if c != before)
            self._position, self._scan = slip, None
            return MoveReport(target, MoveStatus.OFF_TARGET, slip, f"arrived in {slip}")
        return report


@pytest.mark.parametrize("name", ["satplanner", "dstar-lite", "rl"])
def test_after_a_slip_the_agent_continues_from_where_the_robot_is(name: str) -> None:
    problem = corridor()
    executor = Slips(problem.hexmap)
    result = make_planner(name).drive(executor, problem.navigation())
    assert result.success, result.failure_reason
    assert result.path[0] == problem.start and result.path[-1] == problem.goal
    assert all(problem.hexmap.is_free(c) for c in result.path)
    jumps = [(a, b) for a, b in itertools.pairwise(result.path) if direction_between(a, b) is None]
    assert jumps  # the path is where the robot really was, slips included


class StopsAfter(GridExecutor):
    def move(self, target: Offset) -> MoveReport:
        if self.moves >= 4:
            return MoveReport(target, MoveStatus.STOPPED, self.position, "link lost")
        return super().move(target)


@pytest.mark.parametrize("name", ["satplanner", "dstar-lite", "rl"])
def test_a_robot_that_stops_ends_the_run_saying_why(name: str) -> None:
    problem = corridor()
    result = make_planner(name).drive(StopsAfter(problem.hexmap), problem.navigation())
    assert not result.success and result.failure_reason == "stopped: link lost"


def test_the_planner_and_the_executor_must_share_the_lidar_range() -> None:
    problem = corridor()
    with pytest.raises(Exception, match="LiDAR range"):
        make_planner("dstar-lite").drive(GridExecutor(problem.hexmap, 3), problem.navigation())


class Stays(GridExecutor):
    """Every third move leaves the robot in the cell it started from (a roll that tipped back)."""

    def move(self, target: Offset) -> MoveReport:
        before = self.position
        report = super().move(target)
        if report.ok and self.moves % 3 == 0:
            self._position, self._scan = before, None
            return MoveReport(target, MoveStatus.OFF_TARGET, before, f"arrived in {before}")
        return report


@pytest.mark.parametrize("name", ONLINE)
def test_a_roll_that_leaves_the_robot_where_it_was_is_not_a_step(name: str) -> None:
    problem = corridor()
    executor = Stays(problem.hexmap)
    result = make_planner(name).drive(executor, problem.navigation())
    assert all(a != b for a, b in itertools.pairwise(result.path))  # the stays were rolls, not steps
    if name in ("satplanner", "dstar-lite", "dwa"):  # apf's and rl's fixed local policies meet the stays in lock-step
        assert result.success, result.failure_reason
        assert path_problem(problem.hexmap, result.path, problem.start, problem.goal) is None
        assert len(result.path) - 1 < executor.moves
