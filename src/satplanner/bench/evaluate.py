"""Evaluate one planner on a generated problem set the way the benchmark runs a trial (tuning and held-out checks)."""

from __future__ import annotations

from satplanner.bench.metrics import PlannerMetrics, TrialRecord, summarize
from satplanner.bench.trial import TrialOutcome, run_trial
from satplanner.planners.base import Planner
from satplanner.world.scenario import Trial


def evaluate(planner: Planner, trials: list[Trial], label: str = "") -> tuple[PlannerMetrics, list[TrialOutcome]]:
    """Run ``planner`` on every trial the way the benchmark does; its metrics row and the outcomes."""
    outcomes = [run_trial(planner, t) for t in trials]
    errors = [o.error for o in outcomes if o.error]
    if errors:
        raise RuntimeError(f"{planner.name} raised on {len(errors)} trial(s); first: {errors[0]}")
    records = [
        TrialRecord(
            label or planner.name, o.trial_id, o.success, o.path_length, o.search_space, o.wall_time_s, o.failure_kind
        )
        for o in outcomes
    ]
    return summarize(records)[0], outcomes
