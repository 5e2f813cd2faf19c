"""The executor conformance suite: every Executor, through the same contract (:func:`satplanner.sim.check_executor`).

Like the planners' conformance suite: an executor joins by being listed in ``EXECUTORS``. The
contract itself is checked to fail on executors that break it, so that passing means something.
"""

from __future__ import annotations

from collections.abc import Callable

import pytest

from satplanner.robot.actuators import KinematicActuators
from satplanner.robot.calibration import gait_model
from satplanner.robot.executors import robot_executor
from satplanner.robot.onboard import Onboard
from satplanner.robot.remote import RemoteExecutor
from satplanner.robot.server import RobotServer
from satplanner.sim import check_executor
from satplanner.sim.executor import Executor, MoveReport, MoveStatus
from satplanner.sim.grid import GridExecutor
from satplanner.sim.sensors import Scan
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
