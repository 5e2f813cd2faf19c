"""HexNav-v0 as an RL user meets it: registered by ``import satplanner``, a step budget, rgb_array frames,
vector environments, both environment checkers without a warning, and PPO through ``gymnasium.make`` alone."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

import satplanner
from satplanner import ENV_ID, MAX_EPISODE_STEPS
from satplanner.sim.env import HexNavEnv
from satplanner.world.hexgrid import center


def _python(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_import_satplanner_registers_the_env_without_importing_gymnasium() -> None:
    assert _python("import sys, satplanner; print('gymnasium' in sys.modules)") == "False"
    after = "import satplanner, gymnasium as gym; print(gym.make('satplanner/HexNav-v0').spec.max_episode_steps)"
    before = "import gymnasium as gym, satplanner; print(gym.make('satplanner/HexNav-v0').spec.id)"
    prefixed = "import gymnasium as gym; print(gym.make('satplanner:satplanner/HexNav-v0').spec.id)"
    assert _python(after) == str(MAX_EPISODE_STEPS)
    assert _python(before) == ENV_ID
    assert _python(prefixed) == ENV_ID


def test_a_random_episode_ends_at_the_default_budget() -> None:
    env = gym.make(ENV_ID)
    env.reset(seed=1)
    env.action_space.seed(1)
    steps, done = 0, False
    while not done and steps < 10 * MAX_EPISODE_STEPS:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        steps, done = steps + 1, terminated or truncated
    assert done and steps <= MAX_EPISODE_STEPS
    assert gym.make(ENV_ID, max_episode_steps=7).spec.max_episode_steps == 7


def test_rgb_array_draws_the_robot_the_goal_and_what_was_seen() -> None:
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=2)
    env.step(0)
    frame = env.render()
    inner = env.unwrapped
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    scale = inner.render_scale

    def pixel(cell: tuple[int, int]) -> tuple[int, ...]:
        cx, cy = center(cell)
        return tuple(int(v) for v in frame[int((cy + 1 / np.sqrt(3)) * scale), int((cx + 0.5) * scale)])

    assert pixel(inner.position) == (215, 40, 40)
    assert pixel(inner.goal) == (40, 160, 70)
    seen_blocked = np.argwhere(inner.belief.state == 2)
    for y, x in seen_blocked[:5]:
        assert pixel((int(x), int(y))) == (30, 30, 30)
    with pytest.raises(ValueError, match="render_mode"):
        HexNavEnv(render_mode="ansi")


def test_vector_envs_step_independent_copies() -> None:
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync")
    obs, _ = envs.reset(seed=[0, 1])
    assert obs["position"].shape == (2, 2) and not np.array_equal(obs["goal"][0], obs["goal"][1])
    obs, rewards, *_ = envs.step(np.array([0, 3]))
    assert rewards.shape == (2,)
    envs.close()


def test_stable_baselines3_checker_has_no_warning() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(ENV_ID))
        check_env(gym.make(ENV_ID, render_mode="rgb_array"))


def test_ppo_trains_through_gymnasium_make_alone() -> None:
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    assert satplanner.ENV_ID == ENV_ID  # the only satplanner code used is the registration
    model = PPO("MultiInputPolicy", gym.make(ENV_ID), n_steps=512, batch_size=128, n_epochs=2, seed=0, verbose=0)
    model.learn(total_timesteps=3072)
    assert model.num_timesteps >= 3072
    lengths = [info["l"] for info in model.ep_info_buffer]
    assert lengths and max(lengths) <= MAX_EPISODE_STEPS  # episodes ended: at the goal or at the budget
    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=5)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(int(action))
