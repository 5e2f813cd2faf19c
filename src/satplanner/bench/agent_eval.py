"""SATPlanner against A* on the full map, with a free-space navigation reference (``experiment agent``).

The planner rows — ``astar`` (the paper's A*, Euclidean heuristic), ``astar-hex`` and
SATPlanner with the embedded ``rule`` reasoner and its Table II ablations — are ordinary
benchmark specs, run and stored resumably by :class:`~satplanner.bench.Benchmark`. Each row
gives success, mean path and search space, the weighted search space, its ratios against
both A*s, how many solved trials are more than 10% longer than optimal, the loop-erased
driven path (every return to a cell already on the path cut out) and SATPlanner's decision
times.

The *reference* is not SATPlanner and not a registered planner: free-space navigation with
the full LiDAR belief (re-plan the shortest path on everything seen, unseen cells assumed
free, one move per scan). It bounds how short an unknown-map path gets by looking more, and
what that costs in cells observed; it is recomputed each run (≈ 1 s per 100 trials).
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from satplanner.agent.knowledge import optimistic_astar
from satplanner.bench.metrics import TrialRecord, summarize
from satplanner.bench.specs import DEFAULT_REASONER, PlannerSpec
from satplanner.failure import FailureKind
from satplanner.sim.sensors import BLOCKED, BeliefMap, Lidar
from satplanner.world.hexgrid import Offset
from satplanner.world.scenario import Trial

BASELINES = (PlannerSpec.of("astar"), PlannerSpec.of("astar-hex"))
"""The denominators: A* with the paper's Euclidean heuristic and with the exact hex one, on the full map."""

ABLATIONS: tuple[dict[str, bool], ...] = ({"memory": False}, {"aow": False}, {"self_check": False})


def agent_specs(max_steps: int, ablations: bool) -> list[PlannerSpec]:
    """The baselines, SATPlanner (``rule``, ``max_steps`` moves) and optionally its three ablations."""
    sat = PlannerSpec.of("satplanner", reasoner=DEFAULT_REASONER, max_steps=max_steps)
    return [*BASELINES, sat, *([sat.with_options(**a) for a in ABLATIONS] if ablations else [])]


@dataclass(frozen=True)
class AgentRow:
    """One row of the experiment: a spec's metrics and its ratios against both A*s."""

    label: str
    source: str
    """``stored`` (a benchmark spec in the results database) or ``reference`` (recomputed)."""
    trials: int
    success_rate: float
    path_length: float | None
    search_space: float | None
    weighted_search_space: float | None
    path_over_astar: float | None
    space_over_astar: float | None
    space_over_astar_hex: float | None
    over_10_percent: int
    """Solved trials whose path is more than 10% longer than optimal."""
    loop_erased_over_astar: float | None
    decision_median_ms: float | None
    """Median over trials of each trial's median decision time (SATPlanner rows)."""
    failure_kinds: dict[str, int]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def agent_rows(
    stored: Sequence[tuple[str, list[dict[str, Any]]]], reference: list[TrialRecord] | None, trials: list[Trial]
) -> list[AgentRow]:
    """The rows from each spec's stored outcomes (``(label, outcomes)``, baselines first) and the reference."""
    optimal = {t.trial_id: t.optimal_length for t in trials}
    records = [_record(label, o) for label, outcomes in stored for o in outcomes]
    metrics = summarize(records + (reference or []))
    by_label = {m.planner: m for m in metrics}
    astar, astar_hex = (by_label[s.label] for s in BASELINES)
    outcomes = dict(stored)
    rows = []
    for m in metrics:
        own = outcomes.get(m.planner, [])
        solved = [o for o in own if o["success"]]
        times = [o["details"]["decision_time_median_s"] for o in own if "decision_time_median_s" in o["details"]]
        erased = [loop_erased([tuple(c) for c in o["path"]]) for o in solved]
        rows.append(
            AgentRow(
                label=m.planner,
                source="stored" if m.planner in outcomes else "reference",
                trials=m.trials,
                success_rate=m.success_rate,
                path_length=_mean(m.path_length),
                search_space=_mean(m.search_space),
                weighted_search_space=m.weighted_search_space,
                path_over_astar=_ratio(_mean(m.path_length), _mean(astar.path_length)),
                space_over_astar=_ratio(_mean(m.search_space), _mean(astar.search_space)),
                space_over_astar_hex=_ratio(_mean(m.search_space), _mean(astar_hex.search_space)),
                over_10_percent=_over_10_percent(m.planner, records + (reference or []), optimal),
                loop_erased_over_astar=_ratio(statistics.fmean(erased), _mean(astar.path_length)) if erased else None,
                decision_median_ms=1e3 * statistics.median(times) if times else None,
                failure_kinds=m.failure_kinds,
            )
        )
    return rows


def _record(label: str, o: dict[str, Any]) -> TrialRecord:
    return TrialRecord(label, o["trial_id"], bool(o["success"]), o["path_length"], o["search_space"],
                       o["wall_time_s"], o["failure_kind"])  # fmt: skip


def _mean(ci: Any) -> float | None:
    return None if ci is None else float(ci.mean)


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or not b else a / b


def _over_10_percent(label: str, records: list[TrialRecord], optimal: dict[str, int]) -> int:
    return sum(
        1
        for r in records
        if r.planner == label and r.success and r.path_length is not None and r.path_length > 1.1 * optimal[r.trial_id]
    )


def loop_erased(path: Sequence[Offset]) -> int:
    """Moves left in ``path`` once every loop (a return to a cell already on it) is cut out."""
    out: list[Offset] = []
    at: dict[Offset, int] = {}
    for cell in path:
        if cell in at:
            for dropped in out[at[cell] + 1 :]:
                del at[dropped]
            del out[at[cell] + 1 :]
        else:
            at[cell] = len(out)
            out.append(cell)
    return len(out) - 1


def free_space_reference(trials: list[Trial], lidar_range: int) -> list[TrialRecord]:
    """Free-space navigation on the full LiDAR belief (not SATPlanner); its search space = cells seen."""
    lidar = Lidar(lidar_range)
    label = f"reference: free-space navigation, full LiDAR r={lidar_range}"
    records = []
    for trial in trials:
        m = trial.hexmap
        belief = BeliefMap(m.width, m.height)
        pos, moves = trial.start, 0
        while pos != trial.goal:
            belief.update(lidar.scan(m, pos))
            ys, xs = np.nonzero(belief.state == BLOCKED)
            plan = optimistic_astar(
                pos, trial.goal, set(zip(xs.tolist(), ys.tolist(), strict=True)), (m.width, m.height)
            )
            if plan is None:  # cut off on what was seen: the goal is unreachable
                break
            pos, moves = plan[1], moves + 1
        ok = pos == trial.goal
        seen = int(np.count_nonzero(belief.state))
        kind = None if ok else FailureKind.UNREACHABLE
        records.append(TrialRecord(label, trial.trial_id, ok, moves if ok else None, seen if ok else None, 0.0, kind))
    return records
