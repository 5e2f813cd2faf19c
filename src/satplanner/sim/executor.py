"""The Executor port (paper, Fig. 3): what stands between an agent and the robot.

The agent is told only the :class:`NavigationProblem` (start, goal, the map's size) and is
never handed the map. Everything it learns about the world comes through an
:class:`Executor`:

* :meth:`Executor.observe` — the LiDAR :class:`~satplanner.sim.sensors.Scan` from wherever the
  robot really is;
* :meth:`Executor.move` — one move to a neighbouring cell, answered by a typed
  :class:`MoveReport`: the status (:class:`MoveStatus`), and where the robot really is after it.

One rule for every implementation (checked by :func:`satplanner.sim.conformance.check_executor`):
a target that is not a neighbour of the robot's cell is ``REFUSED`` without moving (never an
exception: a planner bug must not look like a broken robot); a neighbour that is blocked or off
the map is ``COLLIDED`` and the robot stays; a move the robot carried out but that ended in
another cell (slip) is ``OFF_TARGET`` with the measured cell; an executor that can no longer move
(link lost, safe-stopped, aborted) answers ``STOPPED``. Implementations: the in-process grid
simulator (:class:`satplanner.sim.grid.GridExecutor`), the kinematic and the MuJoCo robot
(:mod:`satplanner.robot.executors`) and the remote robot over the LAN (:mod:`satplanner.robot.remote`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from satplanner.records import fast_init
from satplanner.sim.sensors import Scan
from satplanner.world.hexgrid import Offset, direction_between

NOT_A_NEIGHBOUR = "not a neighbour of the robot's cell"
"""The reason of every ``REFUSED`` move (the same text on every executor)."""


@dataclass(frozen=True)
class NavigationProblem:
    """What an agent is told before it starts: odd-r offset start and goal, the map's size — not its contents."""

    start: Offset
    goal: Offset
    map_size: tuple[int, int]
    """``(width, height)`` in cells."""

    def __post_init__(self) -> None:
        w, h = self.map_size
        for name, (x, y) in (("start", self.start), ("goal", self.goal)):
            if not (0 <= x < w and 0 <= y < h):
                raise ValueError(f"{name} {(x, y)} is outside the {w}x{h} map")


class MoveStatus(Enum):
    """How one move ended (see the module docstring)."""

    REACHED = "reached"
    OFF_TARGET = "off-target"
    COLLIDED = "collided"
    REFUSED = "refused"
    STOPPED = "stopped"


@fast_init
@dataclass(frozen=True)
class MoveReport:
    """Outcome of one move (odd-r offset cells)."""

    target: Offset
    """The neighbouring cell the move was asked to reach."""
    status: MoveStatus
    position: Offset
    """Where the robot is after the move, as the executor measured it (``target`` when ``REACHED``)."""
    reason: str = ""
    """Why a move did not reach its target (empty when it did)."""
    rolls: int = 0
    """Two-step rolls the robot made for this move (0 for the grid simulator and for a move not carried out)."""
    info: dict[str, Any] = field(default_factory=dict)
    """Executor-specific figures (deviation, arrival error, ...), JSON-safe."""

    @property
    def ok(self) -> bool:
        """True when the robot arrived in the target cell."""
        return self.status is MoveStatus.REACHED

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (traces, ``navigate --json``)."""
        out: dict[str, Any] = {
            "target": list(self.target),
            "status": self.status.value,
            "position": list(self.position),
            "ok": self.ok,
        }
        if self.reason:
            out["reason"] = self.reason
        if self.rolls:
            out["rolls"] = self.rolls
        return out


def record_arrival(path: list[Offset], report: MoveReport) -> bool:
    """Append the cell ``report`` measured to ``path`` unless the robot is still in ``path[-1]``; True if it moved.

    A roll that left the robot in the cell it started from (it tipped back, or its centre stayed
    nearest the old cell) is an off-target arrival, counted by the executor, but not a step: the
    path lists the cells the robot passed, so a stay would read as a move from a cell to itself.
    """
    if report.position == path[-1]:
        return False
    path.append(report.position)
    return True


def refusal(position: Offset, target: Offset) -> MoveReport | None:
    """The ``REFUSED`` report for a target that is not a neighbour of ``position``; None for a neighbour.

    Every executor calls this first, so the rule is written once.
    """
    if direction_between(position, target) is None:
        return MoveReport(target, MoveStatus.REFUSED, position, NOT_A_NEIGHBOUR)
    return None


class Executor(ABC):
    """Senses from and moves the robot, one neighbouring cell at a time (see the module docstring)."""

    lidar_range: int
    """Range of the LiDAR behind :meth:`observe`, in cells (known once started: a remote robot says it)."""

    @abstractmethod
    def start(self, start: Offset) -> None:
        """Place (or confirm) the robot at ``start`` before the first move."""

    @property
    @abstractmethod
    def position(self) -> Offset:
        """The cell the robot occupies now (measured, where the executor can measure)."""

    @abstractmethod
    def observe(self) -> Scan:
        """The LiDAR scan from the robot's current cell."""

    @abstractmethod
    def move(self, target: Offset) -> MoveReport:
        """Move the robot from its current cell to the neighbouring cell ``target``."""

    def finish(self) -> dict[str, Any]:
        """End of the run: release resources and return execution statistics (JSON-safe)."""
        return {}
