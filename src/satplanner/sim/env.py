"""The unknown-environment POMDP of the paper (Section IV-A) as a Gymnasium environment.

``satplanner/HexNav-v0``: the true map is hidden from the agent. Each step the robot
tries one of the six neighbour moves (action ``d`` = direction ``hexgrid.DIRECTION_NAMES[d]``);
a move into an obstacle or off the map is refused and counted as a collision. After every
step the LiDAR scans from the robot's cell and the scan is the observation:

* ``scan``: int8 per cell of the LiDAR disc around the robot (``sensors.ray_table(range).deltas``
  order): 0 unseen, 1 seen free, 2 seen blocked or off the map edge;
* ``goal``: the goal's Euclidean offset from the robot (cell-centre units), float32;
* ``position``: the robot's odd-r offset cell.

The episode terminates at the goal or when the agent calls :meth:`HexNavEnv.declare_unreachable`,
and is truncated at the step budget (``gymnasium.make`` wraps it in a ``TimeLimit`` of
:data:`satplanner.MAX_EPISODE_STEPS` moves; pass ``max_episode_steps=`` to change it).

``info["is_success"]`` is True once the robot stands on the goal (what Stable-Baselines3's ``Monitor``,
``EvalCallback`` and success-rate logs read), False on every other step.

``render_mode="rgb_array"`` returns the belief map as an RGB image (numpy, no plotting library):
seen free cells white, seen obstacles black, unseen cells grey (hidden obstacles a darker grey),
the cells driven so far blue, the robot red and the goal green. ``render_mode="human"`` shows that
image after every reset and step, at ``metadata["render_fps"]``, in a window or in a notebook's cell,
and shows nothing (one logged warning says so) where there is no screen (:mod:`satplanner.sim.human_view`).

Registration: ``import satplanner`` registers ``satplanner/HexNav-v0`` with Gymnasium (lazily, when
Gymnasium is imported; see :mod:`satplanner`); ``gymnasium.make("satplanner:satplanner/HexNav-v0")``
works without that import. Vectorised: ``gymnasium.make_vec("satplanner/HexNav-v0", num_envs=8,
vectorization_mode="sync")`` (or ``"async"``, one process per copy); every copy draws its own maps.

No planning happens here: the environment only moves, refuses and senses. ``info["scan"]``
carries the scan as absolute cells for agents that keep a belief map.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from satplanner.sim.human_view import HumanView
from satplanner.sim.sensors import BLOCKED, DEFAULT_LIDAR_RANGE, FREE, BeliefMap, Lidar, Scan, scan_from_codes
from satplanner.world.dataset import GeneratorConfig, generate_problems
from satplanner.world.hexgrid import Offset, center, distance, neighbor
from satplanner.world.hexmap import HexMap
from satplanner.world.raster import HexRaster

MAX_EXTENT = 100_000
"""Bound of the observation boxes: maps up to this many cells across."""
_UNSEEN_FREE, _UNSEEN_BLOCKED = (205, 205, 205), (150, 150, 150)
_SEEN_FREE, _SEEN_BLOCKED = (255, 255, 255), (30, 30, 30)
_TRAIL, _ROBOT, _GOAL = (140, 180, 235), (215, 40, 40), (40, 160, 70)


@dataclass(frozen=True)
class RewardConfig:
    """The implicit reward of the paper made explicit (used only by learning agents)."""

    step: float = -0.01
    collision: float = -0.2
    progress: float = 0.1
    """Per move of hex distance gained toward the goal (negative when moving away)."""
    goal: float = 1.0


class HexNavEnv(gym.Env[dict[str, np.ndarray], np.int64]):
    """Hex-grid navigation in an unknown map (see the module docstring)."""

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 4}  # noqa: RUF012 - gymnasium's way

    def __init__(
        self,
        hexmap: HexMap | None = None,
        start: Offset | None = None,
        goal: Offset | None = None,
        lidar_range: int = DEFAULT_LIDAR_RANGE,
        max_steps: int | None = None,
        generator: GeneratorConfig | None = None,
        reward: RewardConfig | None = None,
        render_mode: str | None = None,
        render_scale: int = 12,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"unknown render_mode {render_mode!r} (choose 'human', 'rgb_array' or None)")
        self.render_mode = render_mode
        self._view = HumanView() if render_mode == "human" else None
        self.render_scale = render_scale
        self._raster: HexRaster | None = None
        self.belief: BeliefMap | None = None
        self.trail: list[Offset] = []
        self.lidar = Lidar(lidar_range)
        self._fixed = (hexmap, start, goal)
        self.generator = generator or GeneratorConfig(width=24, height=24, walls=3, l_shapes=2, u_shapes=1, clusters=2)
        self.reward_cfg = reward or RewardConfig()
        self.max_steps = max_steps
        n = len(self.lidar.table.deltas)
        self.observation_space = spaces.Dict(
            {
                "scan": spaces.Box(0, 2, shape=(n,), dtype=np.int8),
                "goal": spaces.Box(-MAX_EXTENT, MAX_EXTENT, shape=(2,), dtype=np.float32),
                "position": spaces.Box(0, MAX_EXTENT, shape=(2,), dtype=np.int64),
            }
        )
        self.action_space = spaces.Discrete(6)
        self.hexmap: HexMap | None = None
        self.position: Offset = (0, 0)
        self.goal: Offset = (0, 0)
        self.steps = 0
        self.collisions = 0
        self.last_scan: Scan | None = None
        self.last_codes: np.ndarray | None = None

    # --- Gymnasium API ---------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode on the fixed problem, ``options`` (hexmap/start/goal), or a random map."""
        super().reset(seed=seed)
        opts = options or {}
        hexmap = opts.get("hexmap", self._fixed[0])
        start = opts.get("start", self._fixed[1])
        goal = opts.get("goal", self._fixed[2])
        if hexmap is None:
            hexmap, problems = generate_problems(self.np_random, self.generator, 1)
            start, goal, _ = problems[0]
        if start is None or goal is None:
            raise ValueError("a fixed map needs a start and a goal")
        hexmap.check_cell(start, "start")
        hexmap.check_cell(goal, "goal")
        self.hexmap, self.position, self.goal = hexmap, tuple(start), tuple(goal)  # type: ignore[assignment]
        self.steps = self.collisions = 0
        self.last_codes = None
        self.trail = [self.position]
        if self.render_mode is not None:
            self.belief = BeliefMap(hexmap.width, hexmap.height)
            if self._raster is None or (self._raster.width, self._raster.height) != (hexmap.width, hexmap.height):
                self._raster = HexRaster(hexmap.width, hexmap.height, self.render_scale)
        observed = self._observe(), self._info(collision=False)
        self._show()
        return observed

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Try the move ``action`` (0..5); refused moves into obstacles count as collisions."""
        assert self.hexmap is not None, "call reset() first"
        if not self.action_space.contains(action):
            raise ValueError(f"invalid action {action!r}: expected an integer 0..5")
        before = distance(self.position, self.goal)
        target = neighbor(self.position, int(action))
        collision = not self.hexmap.is_free(target)
        if collision:
            self.collisions += 1
        else:
            self.position = target
            self.trail.append(target)
        self.steps += 1
        cfg = self.reward_cfg
        reward = (
            cfg.step
            + (cfg.collision if collision else 0.0)
            + cfg.progress * (before - distance(self.position, self.goal))
        )
        terminated = self.position == self.goal
        if terminated:
            reward += cfg.goal
        truncated = not terminated and self.max_steps is not None and self.steps >= self.max_steps
        observed = self._observe(), float(reward), terminated, bool(truncated), self._info(collision)
        self._show()
        return observed

    def declare_unreachable(self, reason: str) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """The agent ends the episode by declaring the goal unreachable (terminated, no reward)."""
        info = self._info(collision=False)
        info["declared_unreachable"] = reason
        return self._observe(scan=False), 0.0, True, False, info

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """With ``render_mode="rgb_array"``: the belief, the trail, the robot and the goal as an RGB image.
        With ``"human"``: that image is shown on the screen (module docstring) and nothing is returned."""
        if self.render_mode is None:
            return None
        if self._view is None:
            return self._frame()
        self._view.show(self._frame, self.metadata["render_fps"])
        return None

    def close(self) -> None:
        """Close the ``human`` window, if one is open."""
        if self._view is not None:
            self._view.close()
        super().close()

    # --- helpers ---------------------------------------------------------------------------

    def _show(self) -> None:
        """In ``human`` mode every reset and step shows its frame (Gymnasium's convention)."""
        if self._view is not None:
            self.render()

    def _frame(self) -> np.ndarray:
        """The belief, the trail, the robot and the goal as an RGB image."""
        assert self.hexmap is not None and self.belief is not None and self._raster is not None, "call reset() first"
        colors = np.empty((self.hexmap.height, self.hexmap.width, 3), dtype=np.uint8)
        colors[...] = _UNSEEN_FREE
        colors[self.hexmap.blocked] = _UNSEEN_BLOCKED
        colors[self.belief.state == FREE] = _SEEN_FREE
        colors[self.belief.state == BLOCKED] = _SEEN_BLOCKED
        for x, y in self.trail:
            colors[y, x] = _TRAIL
        colors[self.goal[1], self.goal[0]] = _GOAL
        colors[self.position[1], self.position[0]] = _ROBOT
        return self._raster.draw(colors)

    def _observe(self, scan: bool = True) -> dict[str, np.ndarray]:
        assert self.hexmap is not None
        if scan or self.last_codes is None:
            xs, ys, self.last_codes = self.lidar.cast(self.hexmap, self.position)
            self.last_scan = scan_from_codes(self.position, xs, ys, self.last_codes)
            if self.belief is not None:
                self.belief.update(self.last_scan)
        return observation(self.last_codes, self.position, self.goal)

    def _info(self, collision: bool) -> dict[str, Any]:
        return {
            "position": self.position,
            "goal": self.goal,
            "scan": self.last_scan,
            "collision": collision,
            "steps": self.steps,
            "collisions": self.collisions,
            "is_success": self.position == self.goal,
        }


def observation(codes: np.ndarray, position: Offset, goal: Offset) -> dict[str, np.ndarray]:
    """The environment's observation from a scan's per-slot ``codes`` (see the module docstring).

    Agents trained on this environment (the RL navigator) build the same observation from a scan
    that came through an executor (:meth:`satplanner.sim.sensors.Lidar.codes`).
    """
    px, py = center(position)
    gx, gy = center(goal)
    return {
        "scan": codes.copy(),
        "goal": np.array([gx - px, gy - py], dtype=np.float32),
        "position": np.array(position, dtype=np.int64),
    }
