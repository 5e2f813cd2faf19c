"""The RL agent's environment: HexNavEnv seen through the context encoder, with the local-planner give-up rules.

Training and inference run through this one class, so the agent is evaluated under exactly the
observation, budget and stuck rule it was trained with. Without a fixed problem, each episode draws
a problem from a :class:`ProblemPool` of generated maps (seeds disjoint from the benchmark's seed 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from satplanner.dataset import DEFAULT_CONFIG, GeneratorConfig, generate_map, sample_pairs
from satplanner.env import DEFAULT_LIDAR_RANGE, HexNavEnv, RewardConfig
from satplanner.hexgrid import Offset, distance
from satplanner.hexmap import HexMap
from satplanner.learning.features import ContextEncoder
from satplanner.planners.progress import ProgressWatchdog

BENCHMARK_SEED = 0
"""Seed of the benchmark dataset (``dataset.ensure_default_dataset``): never train or tune on it."""


@dataclass(frozen=True)
class PoolProblem:
    """One generated problem (odd-r offset start and goal) and its optimal length in moves."""

    hexmap: HexMap
    start: Offset
    goal: Offset
    optimal_length: int


def problem_pool(seed: int, maps: int, pairs: int, cfg: GeneratorConfig = DEFAULT_CONFIG) -> list[PoolProblem]:
    """``maps`` x ``pairs`` problems drawn exactly as the dataset draws them, but from ``seed``.

    Refuses the benchmark's seed, so no training or tuning run can touch the benchmark maps.
    """
    if seed == BENCHMARK_SEED:
        raise ValueError(f"seed {BENCHMARK_SEED} is the benchmark dataset's: use a disjoint seed (e.g. >= 1000)")
    out = []
    for m in range(maps):
        rng = np.random.default_rng((seed, m))
        hexmap = generate_map(rng, cfg, f"hex-{seed}-{m:03d}.map")
        out += [PoolProblem(hexmap, s, t, n) for s, t, n in sample_pairs(rng, hexmap, pairs, cfg)]
    return out


class ContextNavEnv(gym.Env[np.ndarray, np.int64]):
    """Feature-vector observations; truncated when stuck (``patience``) or at ``max_steps``.

    ``info["truncation"]`` says which rule ended a truncated episode: "stuck" or "budget";
    ``info["is_success"]`` is True on reaching the goal (stable-baselines3 counts it).
    ``info["scan"]``, ``info["position"]`` and ``info["collision"]`` come from :class:`HexNavEnv`.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - gymnasium's convention

    def __init__(
        self,
        pool: list[PoolProblem] | None = None,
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
        self.watchdog = ProgressWatchdog(patience)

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
        self.watchdog = ProgressWatchdog(self.patience)
        self.watchdog.update(distance(self.nav.position, self.nav.goal))
        return self.encoder.reset(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One move of the underlying HexNavEnv, then the stuck and budget rules."""
        obs, reward, terminated, _, info = self.nav.step(action)
        features = self.encoder.encode(obs, int(action), info["collision"])
        stuck = self.watchdog.update(distance(self.nav.position, self.nav.goal))
        info["is_success"] = terminated
        truncated = False
        if not terminated and (stuck or self.nav.steps >= self.max_steps):
            truncated = True
            info["truncation"] = "stuck" if stuck else "budget"
        return features, reward, terminated, truncated, info
