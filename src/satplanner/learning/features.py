"""The context-aware observation of the RL navigator (in the spirit of the paper's reference [26]).

A mapless agent that sees only its current scan cannot tell a dead end it has just left from a
new one, and a deterministic policy then oscillates. The *context* is a short history of the
agent's own motion, laid out in the same egocentric LiDAR disc as the scan, so a small MLP can
read it:

* ``blocked`` — 1 where the current scan saw an obstacle (or the map edge), per disc cell;
* ``unseen`` — 1 where the current scan saw nothing (occluded or out of range), per disc cell;
* ``trace`` — recency of the agent's last ``history`` positions, per disc cell (1 for the
  previous cell, decreasing linearly to ``1/history`` for the oldest; 0 if not visited);
* ``goal`` — unit vector to the goal and its Euclidean distance clipped at ``GOAL_CLIP`` / ``GOAL_CLIP``;
* ``last move`` — one-hot of the previous action and a flag for "that move was refused".

Disc cells are in :attr:`satplanner.sim.sensors.RayTable.deltas` order (the environment's scan order),
in axial deltas from the robot, so the features are translation-invariant and world-aligned.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import numpy.typing as npt

from satplanner.sim.sensors import BLOCKED, UNKNOWN, ray_table
from satplanner.world.hexgrid import offset_to_axial

GOAL_CLIP = 40.0
"""Distances to the goal beyond this many cell widths read as 1."""


class ContextEncoder:
    """Turns HexNavEnv observations into the policy's feature vector, keeping the motion history."""

    def __init__(self, lidar_range: int, history: int) -> None:
        if history < 1:
            raise ValueError("history must be at least 1")
        self.lidar_range = lidar_range
        self.history = history
        deltas = ray_table(lidar_range).deltas
        self.n_cells = len(deltas)
        side = 2 * lidar_range + 1
        # slot[dq + R, dr + R] = disc index of the axial delta (dq, dr), or -1 outside the disc.
        self._slot = np.full((side, side), -1, dtype=np.int64)
        self._slot[deltas[:, 0] + lidar_range, deltas[:, 1] + lidar_range] = np.arange(self.n_cells)
        self._trail: deque[tuple[int, int]] = deque(maxlen=history)
        self._position: tuple[int, int] | None = None

    @property
    def size(self) -> int:
        """Length of the feature vector."""
        return 3 * self.n_cells + 3 + 7

    def reset(self, obs: dict[str, np.ndarray]) -> npt.NDArray[np.float32]:
        """Forget the history and encode the first observation of an episode."""
        self._trail.clear()
        self._position = None
        return self.encode(obs, None, False)

    def encode(self, obs: dict[str, np.ndarray], action: int | None, refused: bool) -> npt.NDArray[np.float32]:
        """Features of ``obs`` reached by ``action`` (None at the start); ``refused`` if the move collided."""
        position = offset_to_axial((int(obs["position"][0]), int(obs["position"][1])))
        if self._position is not None and position != self._position:
            self._trail.append(self._position)
        self._position = position
        n = self.n_cells
        out = np.zeros(self.size, dtype=np.float32)
        scan = obs["scan"]
        out[:n] = scan == BLOCKED
        out[n : 2 * n] = scan == UNKNOWN
        self._write_trace(out[2 * n : 3 * n], position)
        goal = obs["goal"].astype(np.float64)
        dist = float(np.hypot(goal[0], goal[1]))
        if dist > 0:
            out[3 * n : 3 * n + 2] = goal / dist
        out[3 * n + 2] = min(dist, GOAL_CLIP) / GOAL_CLIP
        if action is not None:
            out[3 * n + 3 + int(action)] = 1.0
            out[3 * n + 9] = float(refused)
        return out

    def _write_trace(self, trace: npt.NDArray[np.float32], position: tuple[int, int]) -> None:
        """Recency of the remembered positions (axial), per disc cell around ``position``."""
        r = self.lidar_range
        for age, (q, rr) in enumerate(reversed(self._trail)):
            dq, dr = q - position[0] + r, rr - position[1] + r
            if 0 <= dq <= 2 * r and 0 <= dr <= 2 * r:
                slot = self._slot[dq, dr]
                if slot >= 0:
                    trace[slot] = max(trace[slot], 1.0 - age / self.history)
