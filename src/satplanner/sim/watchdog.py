"""The progress watchdog shared by the local (unknown-map) planners: DWA, APF and the RL agent.

A local planner has no global view, so it can circle in a local minimum or oscillate between
two places forever. The watchdog declares it *stuck* when its best distance to the goal has not
improved by at least ``min_gain`` for ``patience`` consecutive steps; any real approach resets it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class ProgressWatchdog:
    """Counts steps since the last improvement of the best distance to the goal."""

    patience: int
    """Steps without improvement after which the planner is stuck."""
    min_gain: float = 0.0
    """An improvement smaller than this does not count (a creeping robot is still stuck)."""
    best: float = field(default=math.inf, init=False)
    idle: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if self.patience < 1:
            raise ValueError("patience must be at least 1 step")

    def update(self, distance: float) -> bool:
        """Record the distance to the goal after one step; True when the planner is stuck."""
        if distance < self.best - self.min_gain:
            self.best = distance
            self.idle = 0
        else:
            self.idle += 1
        return self.idle >= self.patience
