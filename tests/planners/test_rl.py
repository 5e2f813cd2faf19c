"""The RL navigator: shipped-policy behaviour, numpy inference against torch, a tiny training run."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from local_planner_checks import assert_honest
from realtime_maps import open_problem, walled_goal_problem

from satplanner.bench.evaluate import evaluate
from satplanner.learning.features import ContextEncoder
from satplanner.learning.policy import NumpyPolicy
from satplanner.planners import make_planner
from satplanner.planners.base import Problem
from satplanner.planners.rl import load_policy
from satplanner.world.problemsets import HELDOUT_SEED, generated_trials

TINY = {"maps": 2, "pairs": 5, "total_timesteps": 256, "n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1}


def test_shipped_policy_reaches_an_open_goal_and_counts_what_it_saw() -> None:
    problem = open_problem((13, 10))
    result = make_planner("rl").plan(problem)
    assert result.success, result.failure_reason
    assert_honest(problem, result)
    assert result.search_space == len(result.explored) == len(set(result.explored)) > 0


def test_unreachable_goal_ends_stuck_or_on_budget() -> None:
    result = make_planner("rl", max_steps=150).plan(walled_goal_problem())
    assert result.failure_reason in ("stuck", "budget")
    assert_honest(walled_goal_problem(), result)


def test_generated_maps_give_honest_paths_and_the_run_is_deterministic() -> None:
    planner = make_planner("rl")
    for trial in generated_trials(4000, 3, 4):
        problem = Problem(trial.hexmap, trial.start, trial.goal)
        first = planner.plan(problem)
        assert_honest(problem, first)
        again = planner.plan(problem)
        assert (first.path, first.failure_reason, first.search_space) == (
            again.path,
            again.failure_reason,
            again.search_space,
        )


def test_features_see_the_trace_of_recent_moves() -> None:
    enc = ContextEncoder(lidar_range=2, history=4)
    scan = np.ones(19, dtype=np.int8)
    obs = {"scan": scan, "goal": np.array([3.0, 0.0], dtype=np.float32), "position": np.array([5, 4])}
    x0 = enc.reset(obs)
    assert x0[2 * 19 : 3 * 19].sum() == 0 and np.allclose(x0[3 * 19 : 3 * 19 + 3], [1, 0, 3 / 40])
    x1 = enc.encode({**obs, "position": np.array([6, 4])}, 0, False)
    trace = x1[2 * 19 : 3 * 19]
    assert trace.max() == 1.0 and np.count_nonzero(trace) == 1  # the previous cell, one step west
    assert x1[3 * 19 + 3] == 1.0 and x1[-1] == 0.0


def test_numpy_inference_matches_torch(tmp_path: Path) -> None:
    torch = pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from satplanner.learning.train import TrainConfig, export_policy, make_env_factory

    cfg = dataclasses.replace(TrainConfig(), **TINY)
    model = PPO("MlpPolicy", make_env_factory(cfg)(), policy_kwargs={"net_arch": [32, 32]}, seed=1, device="cpu")
    export_policy(model, cfg).save(tmp_path / "p.npz")
    policy = NumpyPolicy.load(tmp_path / "p.npz")
    x = np.random.default_rng(0).uniform(-1, 1, (64, policy.layers[0][0].shape[0])).astype(np.float32)
    with torch.no_grad():
        t = torch.as_tensor(x)
        logits = model.policy.action_net(model.policy.mlp_extractor.forward_actor(t)).numpy()
        actions, _ = model.predict(x, deterministic=True)
    assert np.abs(policy.logits(x) - logits).max() < 1e-6
    assert [policy.act(row) for row in x] == actions.tolist()


def test_a_tiny_training_run_writes_a_usable_policy(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    from satplanner.learning.train import TrainConfig, train

    out = tmp_path / "tiny.npz"
    train(dataclasses.replace(TrainConfig(), **TINY), out, log=lambda _: None)
    assert NumpyPolicy.load(out).meta["config"]["total_timesteps"] == 256
    result = make_planner("rl", policy=str(out), max_steps=30).plan(open_problem())
    assert_honest(open_problem(), result)


@pytest.mark.slow
def test_shipped_policy_on_held_out_maps_solves_83_percent_and_fails_only_stuck() -> None:
    """The held-out row of docs/results/baselines.md: 500 trials of a seed neither trained nor benchmarked on."""
    policy = load_policy("")
    assert HELDOUT_SEED not in (policy.meta["config"]["map_seed"], 0)  # held out from training and the benchmark
    row, _ = evaluate(make_planner("rl"), generated_trials(HELDOUT_SEED, 50, 10))
    assert row.trials == 500 and row.successes == 415  # 0.830, 95% CI 0.795-0.860
    assert row.failure_kinds == {"stuck": 85}
    assert row.path_length is not None and round(row.path_length.mean, 2) == 29.72
