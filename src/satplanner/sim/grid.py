"""The in-process grid simulator: an :class:`~satplanner.sim.executor.Executor` on a hidden hex map.

The robot occupies one cell; a move to a free neighbour arrives exactly there, a move into an
obstacle or off the map is refused by the world (``COLLIDED``, the robot stays), and the LiDAR
(:class:`~satplanner.sim.sensors.Lidar`) scans from the robot's cell. This is the benchmark's
executor: no rolls, no slip, no time. A scan is computed once per cell the robot stands in.

``seen`` optionally gives the LiDAR a different map from the one the robot moves in, to model
obstacles the sensor misses (glass, a door closed since the scan): the agent then meets a
blocked cell its belief holds free.
"""

from __future__ import annotations

from typing import Any

from satplanner.sim.executor import Executor, MoveReport, MoveStatus, NavigationProblem, refusal
from satplanner.sim.sensors import DEFAULT_LIDAR_RANGE, Lidar, Scan
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap


class GridExecutor(Executor):
    """Moves the robot cell by cell on ``hexmap`` (odd-r offset cells), sensing with a LiDAR of ``lidar_range``."""

    def __init__(self, hexmap: HexMap, lidar_range: int = DEFAULT_LIDAR_RANGE, seen: HexMap | None = None) -> None:
        if seen is not None and (seen.width, seen.height) != (hexmap.width, hexmap.height):
            raise ValueError("the LiDAR's map must have the world's size")
        self.hexmap = hexmap
        self.seen = seen if seen is not None else hexmap
        self.lidar = Lidar(lidar_range)
        self.lidar_range = lidar_range
        self._position: Offset | None = None
        self._scan: Scan | None = None
        self.moves = 0
        self.collisions = 0
        self.refused = 0

    def start(self, start: Offset) -> None:
        self.hexmap.check_cell(start, "start")
        self._position = (int(start[0]), int(start[1]))
        self._scan = None
        self.moves = self.collisions = self.refused = 0

    @property
    def position(self) -> Offset:
        if self._position is None:
            raise RuntimeError("GridExecutor.start() must come before use")
        return self._position

    def observe(self) -> Scan:
        if self._scan is None:
            self._scan = self.lidar.scan(self.seen, self.position)
        return self._scan

    def move(self, target: Offset) -> MoveReport:
        position = self.position
        refused = refusal(position, target)
        if refused is not None:
            self.refused += 1
            return refused
        self.moves += 1
        if not self.hexmap.is_free(target):
            self.collisions += 1
            return MoveReport(target, MoveStatus.COLLIDED, position, "the cell is blocked")
        self._position = (int(target[0]), int(target[1]))
        self._scan = None
        return MoveReport(self._position, MoveStatus.REACHED, self._position)

    def finish(self) -> dict[str, Any]:
        return {"moves": self.moves, "collisions": self.collisions, "refused": self.refused}


def on_grid(
    hexmap: HexMap, start: Offset, goal: Offset, lidar_range: int = DEFAULT_LIDAR_RANGE
) -> tuple[GridExecutor, NavigationProblem]:
    """A grid executor started at ``start`` on the hidden ``hexmap``, and the problem an agent is told."""
    executor = GridExecutor(hexmap, lidar_range)
    executor.start(start)
    return executor, NavigationProblem(start, goal, (hexmap.width, hexmap.height))
