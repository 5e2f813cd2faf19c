"""The executor conformance suite: every Executor, through the same contract (:func:`satplanner.sim.check_executor`).

Like the planners' conformance suite: an executor joins by being listed in ``EXECUTORS``. The
contract itself is checked to fail on executors that break it, so that passing means something.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from satplanner.errors import InputError
from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.executors import robot_executor
from satplanner.robot.onboard import Onboard
from satplanner.robot.remote import RemoteExecutor
from satplanner.robot.server import RobotServer
from satplanner.sim import check_executor
from satplanner.sim.executor import (
    NOT_A_NEIGHBOUR,
    Executor,
    MoveReport,
    MoveStatus,
    NavigationProblem,
    record_arrival,
)
from satplanner.sim.grid import GridExecutor, on_grid
from satplanner.sim.sensors import DEFAULT_LIDAR_RANGE, Scan
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap

Factory = Callable[[HexMap, Offset], Executor]
KEY = bytes.fromhex("636f6e666f726d616e63652d6b657931")
SERVERS: list[RobotServer] = []
"""Robots serving the remote executors of this module (stopped after each test)."""


def remote(world: HexMap, start: Offset) -> RemoteExecutor:
    """A kinematic robot serving ``world`` on loopback (``robot serve --world`` in-process), driven over the link."""
    model = gait_model()
    robot = KinematicActuators(model, model.rest(model.robot.equilateral_faces[0]))
    server = RobotServer(robot, KEY)
    Onboard(world, start, robot, model).attach(server)
    SERVERS.append(server.start())
    return RemoteExecutor(server.address, KEY)


EXECUTORS: dict[str, Factory] = {
    "grid": lambda world, start: GridExecutor(world),
    "kinematic": lambda world, start: robot_executor(world, "kinematic"),
    "mujoco": lambda world, start: robot_executor(world, "mujoco"),
    "remote": remote,
}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n == "mujoco" else n for n in EXECUTORS])
def test_every_executor_meets_the_contract(name: str) -> None:
    try:
        stats = check_executor(EXECUTORS[name])
    finally:
        while SERVERS:
            SERVERS.pop().stop()
    assert stats  # each executor reports what it did (check_executor checked it is JSON-safe)


class RaisesOnFarMoves(GridExecutor):
    """The old disagreement: raising on a non-neighbour move instead of refusing it."""

    def move(self, target: Offset) -> MoveReport:
        report = super().move(target)
        if report.status is MoveStatus.REFUSED:
            raise ValueError("not a neighbour")
        return report


class ScansFromTheTarget(GridExecutor):
    """Reports the scan of where the robot was told to go, not where it is."""

    def observe(self) -> Scan:
        scan = super().observe()
        return Scan((self.position[0] + 1, self.position[1]), scan.free, scan.blocked)


class WalksThroughWalls(GridExecutor):
    def move(self, target: Offset) -> MoveReport:
        if not self.hexmap.is_free(target) and self.hexmap.in_bounds(target):
            self._position, self._scan = target, None
            return MoveReport(target, MoveStatus.REACHED, target)
        return super().move(target)


@pytest.mark.parametrize(
    ("broken", "rule"),
    [(RaisesOnFarMoves, "not a neighbour"), (ScansFromTheTarget, "scan comes from"), (WalksThroughWalls, "blocked")],
)
def test_the_contract_catches_broken_executors(broken: type[GridExecutor], rule: str) -> None:
    with pytest.raises((AssertionError, ValueError), match=rule):
        check_executor(lambda world, start: broken(world))


# --- the grid simulator and the move reports, exactly ------------------------------------------


def test_the_grid_simulator_reports_each_move_and_counts_it() -> None:
    world = HexMap(np.zeros((4, 5), dtype=bool)).with_blocked([(1, 1)])
    seen = HexMap(np.zeros((4, 5), dtype=bool))
    grid = GridExecutor(world, 2, seen=seen)
    assert (grid.lidar_range, grid.lidar.range, grid.hexmap, grid.seen) == (2, 2, world, seen)
    with pytest.raises(RuntimeError, match=r"GridExecutor.start\(\) must come before use"):
        _ = grid.position
    grid.start((np.int64(2), np.int64(0)))
    assert grid.position == (2, 0) and type(grid.position[0]) is int
    assert grid.observe() is grid.observe() and not grid.observe().blocked  # it sees ``seen``: no obstacle
    reached = grid.move((1, 0))
    assert (reached.target, reached.status, reached.position, reached.reason) == (
        (1, 0),
        MoveStatus.REACHED,
        (1, 0),
        "",
    )
    assert grid.observe().origin == (1, 0)
    collided = grid.move((1, 1))
    assert (collided.target, collided.status, collided.position, collided.reason) == (
        (1, 1), MoveStatus.COLLIDED, (1, 0), "the cell is blocked"
    )  # fmt: skip
    off_map = grid.move((1, -1))
    assert (off_map.status, off_map.position) == (MoveStatus.COLLIDED, (1, 0))
    refused = grid.move((4, 3))
    assert (refused.status, refused.position, refused.reason) == (MoveStatus.REFUSED, (1, 0), NOT_A_NEIGHBOUR)
    assert grid.move((1, 0)).status is MoveStatus.REFUSED  # staying is not a move either
    assert grid.finish() == {"moves": 3, "collisions": 2, "refused": 2}
    grid.start((0, 0))
    assert grid.finish() == {"moves": 0, "collisions": 0, "refused": 0} and grid.position == (0, 0)
    with pytest.raises(InputError, match=r"start \(1, 1\) is blocked"):
        grid.start((1, 1))
    with pytest.raises(ValueError, match=r"^the LiDAR's map must have the world's size$"):
        GridExecutor(world, 2, seen=HexMap(np.zeros((5, 4), dtype=bool)))


def test_a_grid_robot_not_started_has_made_no_move_and_cannot_scan() -> None:
    grid = GridExecutor(HexMap(np.zeros((4, 5), dtype=bool)))
    assert grid.finish() == {"moves": 0, "collisions": 0, "refused": 0}
    with pytest.raises(RuntimeError, match=r"start\(\) must come before use"):
        grid.observe()


def test_on_grid_starts_a_grid_robot_and_tells_the_agent_only_the_map_s_size() -> None:
    world = HexMap(np.zeros((4, 6), dtype=bool))
    executor, problem = on_grid(world, (1, 2), (5, 3), 3)
    assert executor.position == (1, 2) and executor.lidar_range == 3 and executor.hexmap is world
    assert problem == NavigationProblem((1, 2), (5, 3), (6, 4))
    executor, _ = on_grid(world, (0, 0), (1, 0))
    assert executor.lidar_range == DEFAULT_LIDAR_RANGE


@pytest.mark.parametrize(
    ("start", "goal", "said"),
    [((6, 0), (0, 0), r"start \(6, 0\) is outside the 6x4 map"), ((0, 0), (0, 4), r"goal \(0, 4\) is outside"),
     ((-1, 0), (0, 0), "start"), ((0, 0), (0, -1), "goal")],
)  # fmt: skip
def test_a_problem_with_a_cell_off_the_map_is_refused_naming_it(start: Offset, goal: Offset, said: str) -> None:
    with pytest.raises(ValueError, match=said):
        NavigationProblem(start, goal, (6, 4))
    assert NavigationProblem((5, 3), (0, 0), (6, 4)).map_size == (6, 4)


def test_a_move_report_s_json_form() -> None:
    assert MoveReport((1, 2), MoveStatus.REACHED, (1, 2)).to_dict() == {
        "target": [1, 2], "status": "reached", "position": [1, 2], "ok": True,
    }  # fmt: skip
    report = MoveReport((1, 2), MoveStatus.OFF_TARGET, (0, 2), "slipped", rolls=3, info={"error": 0.2})
    assert report.to_dict() == {
        "target": [1, 2], "status": "off-target", "position": [0, 2], "ok": False, "reason": "slipped", "rolls": 3,
    }  # fmt: skip


def test_an_arrival_is_recorded_once_and_a_stay_not_at_all() -> None:
    path: list[Offset] = [(0, 0)]
    assert record_arrival(path, MoveReport((1, 0), MoveStatus.REACHED, (1, 0))) is True
    assert record_arrival(path, MoveReport((2, 0), MoveStatus.OFF_TARGET, (1, 0), "tipped back")) is False
    assert path == [(0, 0), (1, 0)]
