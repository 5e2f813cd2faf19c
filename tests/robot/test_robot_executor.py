"""The robot executor's own outcomes beyond the shared contract (tests/sim/test_executor_conformance.py)."""

from __future__ import annotations

import numpy as np
import pytest

from satplanner.robot.executors import RobotExecutor, robot_executor
from satplanner.sim.executor import MoveStatus
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap


def test_a_robot_measured_inside_an_obstacle_stops_there_saying_so(monkeypatch: pytest.MonkeyPatch) -> None:
    """The simulated ground has no walls; a robot that rolled into a blocked cell would have hit it."""
    grid = np.zeros((6, 6), dtype=bool)
    grid[3, 2] = True
    robot = robot_executor(HexMap(grid, "one-rock"), "kinematic")
    robot.start((1, 1))
    wall: Offset = (2, 3)
    monkeypatch.setattr(RobotExecutor, "measured_cell", lambda self: wall)  # the rolls carried it into the rock
    report = robot.move((2, 1))
    assert report.status is MoveStatus.STOPPED and report.position == wall
    assert "measured in (2, 3), a cell its world holds blocked" in report.reason
    assert robot.move((1, 3)).status is MoveStatus.STOPPED  # and it moves no further
    robot.finish()
