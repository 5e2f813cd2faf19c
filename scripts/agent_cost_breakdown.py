"""Where SATPlanner's (``rule``) time per move goes, stage by stage, on the default dataset.

Runs the first N trials (default 300) in-process twice: once plain, for the CPU time per move and
per turn, and once with each stage of the agent's turn wrapped in a CPU timer (the LiDAR scan and
the belief's update, the observation window, Memory's view and bookkeeping, the reasoner, Self-Check's
verification, the executor's move), printing each stage's share and microseconds per move. The
wrapped run is slower than the plain one by the timers' own cost; the shares are what matters.

    PYTHONPATH=src python scripts/agent_cost_breakdown.py [--trials 300] [--spec satplanner]
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from satplanner.agent import memory, rule, selfcheck, window
from satplanner.planners.base import Problem
from satplanner.planners.registry import make_planner
from satplanner.sim import grid, sensors
from satplanner.world.dataset import ensure_default_dataset
from satplanner.world.scenario import load_trials

STAGES: dict[str, tuple[Any, str]] = {
    "LiDAR scan (executor.observe)": (grid.GridExecutor, "observe"),
    "belief update": (sensors.BeliefMap, "update"),
    "executor move": (grid.GridExecutor, "move"),
    "observation window (build)": (window.AdaptiveObservationWindow, "build"),
    "window request (apply)": (window.AdaptiveObservationWindow, "apply"),
    "Memory view (retrieval)": (memory.Memory, "view"),
    "Memory write (record_turn)": (memory.Memory, "record_turn"),
    "Memory summary (draft)": (memory.Memory, "draft_summary"),
    "rule reasoner (decide)": (rule.RuleReasoner, "decide"),
    "Self-Check verify": (selfcheck, "verify"),
}


def _timed(totals: dict[str, float], name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            totals[name] += time.process_time() - t0

    return wrapper


def _run(spec: str, problems: list[Problem]) -> tuple[float, int, int]:
    planner = make_planner(spec)
    planner.plan(problems[0])  # compiled kernels loaded
    moves = turns = 0
    t0 = time.process_time()
    for problem in problems:
        result = planner.plan(problem)
        moves += len(result.details.get("executed_path") or result.path) - 1
        turns += result.details["turns"]
    return time.process_time() - t0, moves, turns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=300)
    parser.add_argument("--spec", default="satplanner")
    args = parser.parse_args()
    trials = [t for scen in ensure_default_dataset() for t in load_trials(scen)][: args.trials]
    problems = [Problem(t.hexmap, t.start, t.goal) for t in trials]
    cpu, moves, turns = _run(args.spec, problems)
    print(f"{args.spec}, {len(problems)} trials: {moves} moves, {turns} turns, CPU {cpu:.2f} s")
    print(f"  {cpu / moves * 1e3:.4f} ms per move, {cpu / turns * 1e6:.1f} us per turn (plain run)")
    totals: dict[str, float] = defaultdict(float)
    for name, (owner, attr) in STAGES.items():
        setattr(owner, attr, _timed(totals, name, getattr(owner, attr)))
    wrapped, _, _ = _run(args.spec, problems)
    print(f"timed run: CPU {wrapped:.2f} s; per stage (the rule reasoner's time includes none of the others):")
    for name, seconds in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {name:32s} {seconds / wrapped:6.1%} {seconds / moves * 1e6:7.1f} us per move")
    rest = wrapped - sum(totals.values())
    print(f"  {'agent loop and the rest':32s} {rest / wrapped:6.1%} {rest / moves * 1e6:7.1f} us per move")


if __name__ == "__main__":
    main()
