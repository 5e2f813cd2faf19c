"""Cost of a HexNav-v0 step, without and with rendering, measured from outside as a user calls it.

Each row steps ``gymnasium.make("satplanner/HexNav-v0", ...)`` (so Gymnasium's wrappers are included) with
random actions, resetting when an episode ends, and prints the wall and CPU milliseconds per step: without
rendering, with ``render_mode="rgb_array"`` and no ``render()`` call (the belief kept for frames), with a
``render()`` after every step, ``render()`` alone, and, where a screen is available, ``render_mode="human"``
(its frames paced at 1000 fps, so the pause is at most a millisecond of each step).

    PYTHONPATH=src python benchmarks/env_step_cost.py --steps 2000
    PYTHONPATH=src xvfb-run -a python benchmarks/env_step_cost.py --steps 300   # with the human row
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import gymnasium as gym

import satplanner  # registers the environment
from satplanner.sim.human_view import screen


def _per_step(env: gym.Env, steps: int, after: Callable[[], object] | None) -> tuple[float, float]:
    """Wall and CPU ms per step over ``steps`` random steps (``after`` called after each one)."""
    env.reset(seed=0)
    env.action_space.seed(0)
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        *_, terminated, truncated, _ = env.step(env.action_space.sample())
        if after is not None:
            after()
        if terminated or truncated:
            env.reset()
    return (time.perf_counter() - wall) / steps * 1e3, (time.process_time() - cpu) / steps * 1e3


def _render_alone(env: gym.Env, frames: int) -> tuple[float, float]:
    env.reset(seed=0)
    for _ in range(20):
        env.step(env.action_space.sample())
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(frames):
        env.render()
    return (time.perf_counter() - wall) / frames * 1e3, (time.process_time() - cpu) / frames * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    print(f"HexNav-v0 (24x24 maps, render_scale 12), {args.steps} steps a row, load average {os.getloadavg()[0]:.1f}")
    print(f"{'what':<44} {'wall ms':>8} {'CPU ms':>7}")
    plain = gym.make(satplanner.ENV_ID)
    drawn = gym.make(satplanner.ENV_ID, render_mode="rgb_array")
    rows = [
        ("step, no render_mode", _per_step(plain, args.steps, None)),
        ("step, render_mode='rgb_array', no render()", _per_step(drawn, args.steps, None)),
        ("step + render(), 'rgb_array'", _per_step(drawn, args.steps, drawn.render)),
        ("render() alone, 'rgb_array'", _render_alone(drawn, args.steps)),
    ]
    if screen():
        human = gym.make(satplanner.ENV_ID, render_mode="human")
        human.unwrapped.metadata["render_fps"] = 1000
        rows.append((f"step, render_mode='human' ({screen()})", _per_step(human, args.steps, None)))
        human.close()
    for what, (wall, cpu) in rows:
        print(f"{what:<44} {wall:8.3f} {cpu:7.3f}")


if __name__ == "__main__":
    main()
