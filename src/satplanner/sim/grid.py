"""The Controller hand-off in simulation: an :class:`~satplanner.sim.executor.Executor` that steps HexNav-v0.

The agent emits one move to a neighbouring cell at a time; this controller turns it into
the environment's action (the direction index), steps the Gymnasium environment and hands
back the new LiDAR scan with the report. The tensegrity Controller implements the same
interface on the robot. A target that is not a neighbour cannot be rolled to: it is
refused without stepping (the path would break).
"""

from __future__ import annotations

from typing import Any

from satplanner.sim.env import HexNavEnv
from satplanner.sim.executor import Executor, MoveReport
from satplanner.sim.sensors import Scan
from satplanner.world.hexgrid import Offset, direction_between
from satplanner.world.hexmap import HexMap


class GridExecutor(Executor):
    """Moves the robot in a :class:`~satplanner.sim.env.HexNavEnv` on a hidden map (odd-r offset cells)."""

    def __init__(self, hexmap: HexMap, goal: Offset, lidar_range: int, seed: int = 0) -> None:
        self.env = HexNavEnv(hexmap, goal=goal, lidar_range=lidar_range)
        self.goal = goal
        self.seed = seed
        self.moves = 0
        self.refused = 0

    def start(self, start: Offset) -> None:
        self.env.reset(seed=self.seed, options={"start": start})
        self.moves = self.refused = 0

    @property
    def position(self) -> Offset:
        return self.env.position

    def scan(self) -> Scan:
        """The LiDAR scan from the robot's current cell."""
        assert self.env.last_scan is not None, "call start() first"
        return self.env.last_scan

    def execute(self, target: Offset) -> MoveReport:
        d = direction_between(self.env.position, target)
        if d is None:
            self.refused += 1
            return MoveReport(target, self.env.position, False, {"error": "not a neighbour of the robot's cell"})
        _, _, _, _, info = self.env.step(d)
        self.moves += 1
        if info["collision"]:
            self.refused += 1
        return MoveReport(target, self.env.position, not info["collision"], {"scan": info["scan"]})

    def declare_unreachable(self, reason: str) -> None:
        """End the episode in the environment with the agent's declaration."""
        self.env.declare_unreachable(reason)

    def finish(self) -> dict[str, Any]:
        return {"moves": self.moves, "refused": self.refused, "collisions": self.env.collisions}
