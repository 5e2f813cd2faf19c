"""The learning-based baseline: a context-aware deep-RL mapless navigator (paper, reference [26]).

A PPO policy (stable-baselines3, trained by ``scripts/train_rl.py`` on generated maps disjoint from
the benchmark) picks one of the six neighbour moves from its LiDAR scan, the goal's relative
position and its recent motion (:mod:`satplanner.learning.features`). Inference is numpy only
(:class:`~satplanner.learning.policy.NumpyPolicy`) and deterministic (argmax).

The agent runs in :class:`~satplanner.learning.navenv.ContextNavEnv`, the environment it was trained
in: a move into an obstacle is refused and just counts (the episode goes on; the policy sees the
refusal), so failures are "stuck" (no step closer to the goal for ``patience`` moves) or "budget"
(``max_steps`` moves). The path is every cell the robot occupied, in order, revisits included
(reported on success only; ``details["moves"]`` counts the moves made either way).
Search space = distinct cells the LiDAR observed (seen free or blocked), as for SATPlanner.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from satplanner.errors import InputError
from satplanner.failure import FailureKind
from satplanner.learning.navenv import ContextNavEnv
from satplanner.learning.policy import NumpyPolicy
from satplanner.planners.base import Planner, PlanResult, Problem
from satplanner.world.hexgrid import Offset


@dataclass(frozen=True)
class RLOptions:
    """Options of the RL navigator."""

    policy: str = ""
    """Path of a policy ``.npz``; empty = the shipped ``satplanner/learning/data/rl_policy.npz``."""
    max_steps: int = 400
    """Move budget (refused moves count) before failing with "budget"."""
    patience: int = 50
    """Moves without getting closer to the goal (hex distance) before failing with "stuck"."""

    def __post_init__(self) -> None:
        if self.max_steps < 1 or self.patience < 1:
            raise InputError("options 'max_steps' and 'patience' must be at least 1")


@lru_cache(maxsize=4)
def load_policy(path: str) -> NumpyPolicy:
    """The policy at ``path`` (empty: the shipped one), loaded once per process."""
    return NumpyPolicy.load(path or None)


class RL(Planner):
    """Deterministic rollout of the trained PPO policy on the unknown map."""

    name = "rl"
    family = "learning-based"
    knows_map = False
    Options = RLOptions

    def _plan(self, problem: Problem) -> PlanResult:
        opts: RLOptions = self.options
        policy = load_policy(opts.policy)
        env = ContextNavEnv(
            lidar_range=int(policy.meta["lidar_range"]),
            history=int(policy.meta["history"]),
            max_steps=opts.max_steps,
            patience=opts.patience,
        )
        features, info = env.reset(
            seed=problem.seed, options={"hexmap": problem.hexmap, "start": problem.start, "goal": problem.goal}
        )
        path: list[Offset] = [problem.start]
        observed: set[Offset] = set()
        kind: FailureKind | None = None
        collisions = 0
        while True:
            observed.update(info["scan"].free, info["scan"].blocked)
            action = policy.act(features)
            features, _, terminated, truncated, info = env.step(action)
            if info["collision"]:
                collisions += 1
            else:
                path.append(info["position"])
            if terminated or truncated:
                observed.update(info["scan"].free, info["scan"].blocked)
                kind = None if terminated else FailureKind(info["truncation"])
                break
        cells = sorted(observed)
        return PlanResult(
            planner=self.name,
            success=kind is None,
            path=path if kind is None else [],
            search_space=len(cells),
            failure_reason=None if kind is None else kind.value,
            failure_kind=kind,
            details={"moves": len(path) - 1, "moves_tried": info["steps"], "collisions": collisions},
            explored=cells,
        )
