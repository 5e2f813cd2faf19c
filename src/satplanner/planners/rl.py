"""The learning-based baseline: a context-aware deep-RL mapless navigator (paper, reference [26]).

A PPO policy (stable-baselines3, trained by ``scripts/train_rl.py`` on generated maps disjoint from
the benchmark) picks one of the six neighbour moves from its LiDAR scan, the goal's relative
position and its recent motion (:mod:`satplanner.learning.features`). Inference is numpy only
(:class:`~satplanner.learning.policy.NumpyPolicy`) and deterministic (argmax).

The agent drives an executor with the observation and the give-up rules of
:class:`~satplanner.learning.navenv.ContextNavEnv`, the environment it was trained in: a move into
an obstacle is refused and just counts (the episode goes on; the policy sees the refusal), so
failures are "stuck" (no step closer to the goal for ``patience`` moves) or "budget" (``max_steps``
moves). The path is every cell the robot occupied, in order, revisits included
(reported on success only; ``details["moves"]`` counts the moves made either way).
Search space = distinct cells the LiDAR observed (seen free or blocked), as for SATPlanner.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

from satplanner.failure import FailureKind
from satplanner.learning.features import ContextEncoder
from satplanner.learning.navenv import GiveUpRules
from satplanner.learning.policy import NumpyPolicy
from satplanner.planners.base import OnlinePlanner, PlanResult
from satplanner.sim.env import observation
from satplanner.sim.executor import Executor, MoveStatus, NavigationProblem, record_arrival
from satplanner.sim.sensors import Lidar
from satplanner.spec import Checked
from satplanner.world.hexgrid import Offset, distance, neighbor


@dataclass(frozen=True)
class RLOptions(Checked):
    """Options of the RL navigator."""

    policy: str = ""
    """Path of a policy ``.npz``; empty = the shipped ``satplanner/learning/data/rl_policy.npz``."""
    max_steps: int = field(default=400, metadata={"min": 1})
    """Move budget (refused moves count) before failing with "budget"."""
    patience: int = field(default=50, metadata={"min": 1})
    """Moves without getting closer to the goal (hex distance) before failing with "stuck"."""


@lru_cache(maxsize=4)
def load_policy(path: str) -> NumpyPolicy:
    """The policy at ``path`` (empty: the shipped one), loaded once per process."""
    return NumpyPolicy.load(path or None)


class RL(OnlinePlanner):
    """Deterministic rollout of the trained PPO policy on the unknown map."""

    name = "rl"
    family = "learning-based"
    Options = RLOptions

    @property
    def lidar_range(self) -> int:
        """The range the policy was trained with."""
        return int(load_policy(self.options.policy).meta["lidar_range"])

    def _drive(self, executor: Executor, problem: NavigationProblem) -> PlanResult:
        opts: RLOptions = self.options
        policy = load_policy(opts.policy)
        lidar = Lidar(self.lidar_range)
        encoder = ContextEncoder(self.lidar_range, int(policy.meta["history"]))
        goal, position = problem.goal, problem.start
        scan = executor.observe()
        features = encoder.reset(observation(lidar.codes(scan)[2], position, goal))
        rules = GiveUpRules(opts.max_steps, opts.patience, distance(position, goal))
        path: list[Offset] = [position]
        observed: set[Offset] = set()
        kind: FailureKind | None = None
        reason: str | None = None
        collisions = steps = 0
        while True:
            observed.update(scan.free, scan.blocked)
            action = int(policy.act(features))
            report = executor.move(neighbor(position, action))
            if report.status is MoveStatus.STOPPED:
                kind, reason = FailureKind.STOPPED, f"stopped: {report.reason}"
                break
            steps += 1
            collided = report.status is MoveStatus.COLLIDED
            if collided:
                collisions += 1
            else:
                position = report.position
                record_arrival(path, report)
            scan = executor.observe()
            features = encoder.encode(observation(lidar.codes(scan)[2], position, goal), action, collided)
            truncation = rules.after_move(distance(position, goal), steps, position == goal)
            if position == goal or truncation is not None:
                kind = None if truncation is None else FailureKind(truncation)
                reason = None if kind is None else kind.value
                observed.update(scan.free, scan.blocked)
                break
        cells = sorted(observed)
        return PlanResult(
            planner=self.name,
            success=kind is None,
            path=path if kind is None else [],
            search_space=len(cells),
            failure_reason=reason,
            failure_kind=kind,
            details={"moves": len(path) - 1, "moves_tried": steps, "collisions": collisions},
            explored=cells,
        )
