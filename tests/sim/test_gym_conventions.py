"""HexNav-v0 keeps the conventions RL tools rely on: ``info["is_success"]`` as Stable-Baselines3 reads it, and a
``human`` render mode that shows frames in a window or a notebook, and where there is no screen says so and runs on."""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
from base64 import b64decode
from pathlib import Path

import gymnasium as gym
import nbformat
import numpy as np
import pytest
from matplotlib.image import imread
from nbclient import NotebookClient

from satplanner import ENV_ID
from satplanner.world.hexmap import HexMap

ROOT = Path(__file__).resolve().parents[2]
OPEN = {"hexmap": HexMap(np.zeros((5, 5), dtype=bool), "open"), "start": (1, 1), "goal": (2, 2)}
"""An open 5x5 map with the goal one move away: random moves reach it within the episode's 30 steps."""


def test_stable_baselines3_counts_successes_in_training_and_evaluation(tmp_path: Path) -> None:
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.monitor import Monitor

    torch.set_num_threads(1)
    evaluation = EvalCallback(Monitor(gym.make(ENV_ID, max_episode_steps=30, **OPEN)), n_eval_episodes=4,
                              eval_freq=128, log_path=str(tmp_path), verbose=0)  # fmt: skip
    model = PPO("MultiInputPolicy", gym.make(ENV_ID, max_episode_steps=30, **OPEN), n_steps=128, batch_size=64,
                n_epochs=1, seed=0, verbose=0)  # fmt: skip
    model.learn(total_timesteps=256, callback=evaluation)
    assert model.ep_success_buffer is not None and True in model.ep_success_buffer  # rollout/success_rate
    successes = np.load(tmp_path / "evaluations.npz")["successes"]  # what EvalCallback logs as eval/success_rate
    assert successes.shape == (2, 4)  # two evaluations of four episodes, each episode's info["is_success"]


def test_is_success_is_true_only_on_the_goal() -> None:
    env = gym.make(ENV_ID, **OPEN)
    _, info = env.reset(seed=0)
    assert info["is_success"] is False
    env.action_space.seed(0)
    infos, done = [], False
    while not done:
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        infos.append(info)
        done = terminated or truncated
    assert [i["is_success"] for i in infos] == [False] * (len(infos) - 1) + [terminated]
    assert terminated  # the goal is reached well within 400 random moves on an open 5x5 map


def test_human_without_a_screen_shows_nothing_and_says_so_once() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MPLBACKEND")}
    code = f"""
import gymnasium as gym, satplanner
from gymnasium.utils.env_checker import check_env
env = gym.make({ENV_ID!r}, render_mode="human")
env.reset(seed=0)
for action in range(6):
    env.step(action)
assert env.render() is None
check_env(gym.make({ENV_ID!r}).unwrapped)  # makes the env in every declared render mode, human too
print("ran")
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["ran"]
    assert out.stderr.count("render_mode='human' shows nothing here: there is no screen") == 1
    assert "Use render_mode='rgb_array'" in out.stderr


HUMAN = f"""
import gymnasium as gym
import satplanner

env = gym.make({ENV_ID!r}, render_mode="human")
env.unwrapped.metadata["render_fps"] = 100
env.reset(seed=3)
for action in (0, 1, 2, 3, 4):
    env.step(action)
assert env.render() is None
"""


def _rgb_frame_after_the_same_moves() -> np.ndarray:
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=3)
    for action in (0, 1, 2, 3, 4):
        env.step(action)
    return env.render()


def test_human_in_a_notebook_replaces_one_image_in_the_cell(tmp_path: Path) -> None:
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(HUMAN)])
    NotebookClient(
        notebook, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    images = [o for o in notebook.cells[0].outputs if "image/png" in o.get("data", {})]
    assert len(images) == 1  # one image, updated in place at every reset, step and render
    shown = imread(io.BytesIO(b64decode(images[0]["data"]["image/png"])), format="png")
    assert np.array_equal(np.round(shown[..., :3] * 255).astype(np.uint8), _rgb_frame_after_the_same_moves())


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="needs xvfb-run (a virtual display)")
def test_human_with_a_display_opens_one_window() -> None:
    code = HUMAN + "import matplotlib.pyplot as plt; print(env.unwrapped._view.where, len(plt.get_fignums()))"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    env.pop("MPLBACKEND", None)
    out = subprocess.run(["xvfb-run", "-a", sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["window", "1"]
