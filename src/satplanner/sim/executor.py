"""The Controller hand-off (paper, Fig. 3): how a planned move reaches the robot.

An agent (or ``satplanner plan --execute``) emits moves to one neighbouring hex cell at a
time through an :class:`Executor`. The simulated executor of the agent moves the robot in
the Gymnasium environment; the tensegrity Controller implements the same interface and
turns each move into rolls and cable commands.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

from satplanner.world.hexgrid import Offset


@dataclass
class MoveReport:
    """Outcome of one executed move (odd-r offset cells)."""

    target: Offset
    """The neighbouring cell the move was asked to reach."""
    position: Offset
    """Where the robot is after the move (``target`` on success)."""
    ok: bool
    """False when the move was refused (collision) or failed in execution."""
    info: dict[str, Any] = field(default_factory=dict)


class Executor(ABC):
    """Carries out moves to neighbouring hex cells, one at a time."""

    @abstractmethod
    def start(self, start: Offset) -> None:
        """Place (or confirm) the robot at ``start`` before the first move."""

    @abstractmethod
    def execute(self, target: Offset) -> MoveReport:
        """Move the robot from its current cell to the neighbouring cell ``target``."""

    def finish(self) -> dict[str, Any]:
        """End of the run: release resources and return execution statistics."""
        return {}
