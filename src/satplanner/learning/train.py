"""PPO training of the context-aware navigator (stable-baselines3) and export to a numpy policy file.

Needs the ``rl`` extra (torch, stable-baselines3). Torch runs on one thread: on this kind of
2-core machine PPO was about 10x faster with one thread than with two. Training problems come from
:func:`~satplanner.world.problemsets.generated_trials` with a seed disjoint from the benchmark's.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from satplanner.learning.navenv import ContextNavEnv
from satplanner.learning.policy import NumpyPolicy
from satplanner.sim.env import DEFAULT_LIDAR_RANGE
from satplanner.world.problemsets import TRAIN_SEED, generated_trials


@dataclass(frozen=True)
class TrainConfig:
    """Everything that determines the trained policy (stored in the policy file's ``meta``)."""

    map_seed: int = TRAIN_SEED
    """Generator seed of the training maps (the benchmark is seed 0; held-out evaluation uses 2000)."""
    maps: int = 300
    pairs: int = 20
    lidar_range: int = DEFAULT_LIDAR_RANGE
    history: int = 16
    max_steps: int = 300
    patience: int = 50
    total_timesteps: int = 1_500_000
    n_envs: int = 8
    n_steps: int = 256
    batch_size: int = 512
    n_epochs: int = 4
    learning_rate: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.01
    net_arch: tuple[int, ...] = (128, 128)
    seed: int = 0
    """Seed of PPO (network initialisation, action sampling) and of the environments' problem draws."""


def make_env_factory(cfg: TrainConfig) -> Callable[[], ContextNavEnv]:
    """A constructor of training environments sharing one problem pool."""
    pool = generated_trials(cfg.map_seed, cfg.maps, cfg.pairs)
    return lambda: ContextNavEnv(pool, cfg.lidar_range, cfg.history, cfg.max_steps, cfg.patience)


def train(cfg: TrainConfig, out: str | Path, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Train PPO with ``cfg``, write the numpy policy to ``out``; returns timing and final statistics."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    venv = make_vec_env(make_env_factory(cfg), n_envs=cfg.n_envs, seed=cfg.seed)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        learning_rate=cfg.learning_rate,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        clip_range=cfg.clip_range,
        ent_coef=cfg.ent_coef,
        policy_kwargs={"net_arch": {"pi": list(cfg.net_arch), "vf": list(cfg.net_arch)}},
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )
    model.learn(cfg.total_timesteps, callback=_progress_callback(log, t0))
    seconds = time.perf_counter() - t0
    policy = export_policy(model, cfg)
    policy.meta["train_seconds"] = round(seconds, 1)
    policy.save(out)
    log(f"trained {cfg.total_timesteps} steps in {seconds:.0f} s; policy written to {out}")
    return {"train_seconds": seconds, "timesteps": cfg.total_timesteps}


def export_policy(model: Any, cfg: TrainConfig) -> NumpyPolicy:
    """The actor of an SB3 ``MlpPolicy`` (``mlp_extractor.policy_net`` + ``action_net``) as a numpy policy."""
    import torch

    linear = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    layers = [(m.weight.detach().numpy().T.copy(), m.bias.detach().numpy().copy()) for m in linear]
    head = model.policy.action_net
    layers.append((head.weight.detach().numpy().T.copy(), head.bias.detach().numpy().copy()))
    meta = {"activation": "tanh", "config": dataclasses.asdict(cfg), "lidar_range": cfg.lidar_range}
    meta["history"] = cfg.history
    return NumpyPolicy(layers, meta)


def _progress_callback(log: Callable[[str], None], t0: float) -> Any:
    """An SB3 callback logging recent success rate and episode length about every 50k steps."""
    from stable_baselines3.common.callbacks import BaseCallback

    class ProgressLog(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % 50_000 < self.training_env.num_envs:
                ok = np.mean(self.model.ep_success_buffer) if self.model.ep_success_buffer else float("nan")
                eps = list(self.model.ep_info_buffer)
                length = np.mean([e["l"] for e in eps]) if eps else float("nan")
                log(
                    f"{self.num_timesteps:>9} steps  {time.perf_counter() - t0:6.0f} s  "
                    f"recent success {ok:.2f}  mean episode length {length:.1f}"
                )
            return True

    return ProgressLog()
