"""An LLM outage is not a result: the trial is reported as an error, not stored, and retried next run."""

from __future__ import annotations

import numpy as np

from satplanner.bench.trial import run_trial
from satplanner.failure import FailureKind
from satplanner.planners.base import Planner, PlanResult, Problem
from satplanner.world.hexmap import HexMap
from satplanner.world.scenario import Trial


class DownPlanner(Planner):
    """A planner whose reasoner's endpoint stayed down."""

    name = "down"
    family = "proposed"

    def _plan(self, problem: Problem) -> PlanResult:
        reason = "llm-unavailable: connection refused"
        return PlanResult(self.name, False, [], None, failure_reason=reason, failure_kind=FailureKind.LLM_UNAVAILABLE)


class StuckPlanner(DownPlanner):
    name = "stuck"

    def _plan(self, problem: Problem) -> PlanResult:
        return PlanResult(
            self.name, False, [], None, failure_reason="stuck: no progress", failure_kind=FailureKind.STUCK
        )


def test_outage_is_an_error_and_a_genuine_failure_is_an_outcome() -> None:
    trial = Trial(HexMap(np.zeros((3, 3), dtype=bool)), (0, 0), (2, 2), 3, "t.scen", 0)
    down = run_trial(DownPlanner(), trial)
    assert down.error is not None and "llm-unavailable" in down.error
    stuck = run_trial(StuckPlanner(), trial)
    assert stuck.error is None and stuck.failure_reason == "stuck: no progress"
    assert stuck.failure_kind is FailureKind.STUCK


def test_a_failure_without_a_kind_counts_as_unknown() -> None:
    class Silent(DownPlanner):
        name = "silent"

        def _plan(self, problem: Problem) -> PlanResult:
            return PlanResult(self.name, False, [], None, failure_reason="gave up")

    trial = Trial(HexMap(np.zeros((3, 3), dtype=bool)), (0, 0), (2, 2), 3, "t.scen", 0)
    out = run_trial(Silent(), trial)
    assert out.error is None and out.failure_kind is FailureKind.UNKNOWN and out.failure_reason == "gave up"
