"""The continuous-robot plumbing: point-to-cell conversion, resampling, contiguous cell tracking."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from realtime_maps import open_problem

from satplanner.planners.base import Problem
from satplanner.planners.continuous import SUBSTEP, PlaneRobot, substeps
from satplanner.sim.grid import GridExecutor
from satplanner.sim.watchdog import ProgressWatchdog
from satplanner.world.hexgrid import center, direction_between, point_to_cell, points_to_cells

coord = st.floats(-50, 50, allow_nan=False)


def plane_robot(problem: Problem, lidar_range: int) -> PlaneRobot:
    """A point robot at the problem's start, moving through the grid simulator of its map."""
    executor = GridExecutor(problem.hexmap, lidar_range)
    executor.start(problem.start)
    return PlaneRobot(executor, problem.navigation())


@given(st.lists(st.tuples(coord, coord), min_size=1, max_size=20))
def test_points_to_cells_matches_point_to_cell(points: list[tuple[float, float]]) -> None:
    assert points_to_cells(np.array(points)).tolist() == [list(point_to_cell(x, y)) for x, y in points]


@given(st.lists(st.tuples(coord, coord), min_size=2, max_size=6))
def test_substeps_are_short_and_end_on_the_points(points: list[tuple[float, float]]) -> None:
    pts = np.array(points)
    fine = substeps(pts)
    steps = np.hypot(*np.diff(np.vstack([pts[:1], fine]), axis=0).T)
    assert steps.max() <= SUBSTEP + 1e-9
    assert np.allclose(fine[-1], pts[-1])


def test_a_jump_across_cells_is_filled_with_neighbour_moves() -> None:
    """Teleporting the robot several cells in one piece still yields a contiguous path of free cells."""
    robot = plane_robot(open_problem(), lidar_range=3)
    robot.position = center((3, 10))
    assert robot._enter((7, 12))
    assert all(direction_between(a, b) is not None for a, b in zip(robot.cells, robot.cells[1:], strict=False))
    assert robot.cells[-1] == (7, 12)


def test_watchdog_counts_steps_without_progress() -> None:
    dog = ProgressWatchdog(patience=3, min_gain=0.1)
    assert not dog.update(10.0)
    assert not dog.update(9.95)  # less than min_gain: no progress
    assert not dog.update(9.5)  # progress resets the count
    assert [dog.update(9.5) for _ in range(3)] == [False, False, True]


def test_following_into_a_wall_stops_before_it_with_free_contiguous_cells() -> None:
    problem = open_problem()
    wall = problem.hexmap.with_blocked([(9, y) for y in range(20)])
    robot = plane_robot(type(problem)(wall, problem.start, problem.goal), lidar_range=3)
    assert not robot.follow(np.array([center((14, 6))]))
    assert robot.collision_cell is not None and not wall.is_free(robot.collision_cell)
    assert all(wall.is_free(c) for c in robot.cells)
    assert all(direction_between(a, b) is not None for a, b in zip(robot.cells, robot.cells[1:], strict=False))
    assert robot.cell == robot.cells[-1] == point_to_cell(*robot.position)
