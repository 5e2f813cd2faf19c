"""The RL agent's environment: HexNavEnv seen through the context encoder, with the local-planner give-up rules.

Training runs through this class and inference through an executor with the same observation
(:func:`satplanner.sim.env.observation`) and the same give-up rules (:class:`GiveUpRules`), so the
agent is evaluated under exactly the observation, budget and stuck rule it was trained with.
Without a fixed problem, each episode draws a trial from a pool of generated trials
(:func:`satplanner.world.problemsets.generated_trials`, seeds disjoint from the benchmark's).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from satplanner.learning.features import ContextEncoder
from satplanner.sim.env import DEFAULT_LIDAR_RANGE, HexNavEnv, RewardConfig
from satplanner.sim.watchdog import ProgressWatchdog
from satplanner.world.hexgrid import distance
from satplanner.world.scenario import Trial


class GiveUpRules:
    """The episode's end short of the goal: "stuck" (no approach for ``patience`` moves) or "budget" (``max_steps``)."""

    def __init__(self, max_steps: int, patience: int, distance: int) -> None:
        """Rules for an episode starting at hex ``distance`` from the goal."""
        self.max_steps = max_steps
        self.watchdog = ProgressWatchdog(patience)
        self.watchdog.update(distance)

    def after_move(self, distance: int, steps: int, arrived: bool) -> str | None:
        """After move number ``steps`` at hex ``distance`` from the goal: why the episode is truncated, or None."""
        stuck = self.watchdog.update(distance)
        if arrived or not (stuck or steps >= self.max_steps):
            return None
        return "stuck" if stuck else "budget"


class ContextNavEnv(gym.Env[np.ndarray, np.int64]):
    """Feature-vector observations; truncated when stuck (``patience``) or at ``max_steps``.

    ``info["truncation"]`` says which rule ended a truncated episode: "stuck" or "budget";
    ``info["is_success"]`` (True on reaching the goal, which stable-baselines3 counts), ``info["scan"]``,
    ``info["position"]`` and ``info["collision"]`` come from :class:`HexNavEnv`.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - gymnasium's convention

    def __init__(
        self,
        pool: list[Trial] | None = None,
        lidar_range: int = DEFAULT_LIDAR_RANGE,
        history: int = 16,
        max_steps: int = 300,
        patience: int = 50,
        reward: RewardConfig | None = None,
    ) -> None:
        self.pool = pool or []
        self.nav = HexNavEnv(lidar_range=lidar_range, reward=reward)
        self.encoder = ContextEncoder(lidar_range, history)
        self.max_steps = max_steps
        self.patience = patience
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(self.encoder.size,), dtype=np.float32)
        self.action_space = spaces.Discrete(6)
        self.rules = GiveUpRules(max_steps, patience, 0)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start on ``options`` (hexmap/start/goal) or on a random problem of the pool."""
        super().reset(seed=seed)
        if options is None:
            if not self.pool:
                raise ValueError("ContextNavEnv without a pool needs options with hexmap, start and goal")
            p = self.pool[int(self.np_random.integers(len(self.pool)))]
            options = {"hexmap": p.hexmap, "start": p.start, "goal": p.goal}
        obs, info = self.nav.reset(options=options)
        self.rules = GiveUpRules(self.max_steps, self.patience, distance(self.nav.position, self.nav.goal))
        return self.encoder.reset(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One move of the underlying HexNavEnv, then the stuck and budget rules."""
        obs, reward, terminated, _, info = self.nav.step(action)
        features = self.encoder.encode(obs, int(action), info["collision"])
        truncation = self.rules.after_move(distance(self.nav.position, self.nav.goal), self.nav.steps, terminated)
        if truncation is not None:
            info["truncation"] = truncation
        return features, reward, terminated, truncation is not None, info
