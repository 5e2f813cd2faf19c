"""Where SATPlanner's (``rule``) time per move goes, stage by stage, on the default dataset.

Runs the first N trials (default 300) in-process twice: once plain, for the CPU time per move and
per turn, and once with each stage of the agent's turn wrapped in a CPU timer (the LiDAR scan and
the belief's update, the observation window, Memory's view and bookkeeping, the reasoner, Self-Check's
verification, the executor's move), printing each stage's share and microseconds per move. The
wrapped run is slower than the plain one by the timers' own cost; the shares are what matters.
It then counts the ``rule`` reasoner's re-plans (its optimistic A* from the robot to the goal, run
when a newly shown obstacle lies on the plan): per move, their mean path length and cost, which is
what grows with a trial's length. ``--scale ID`` runs one trial of ``satplanner experiment scale``
instead (for example ``random-1024:moves-1500``, its longest).

    PYTHONPATH=src python benchmarks/agent_cost_breakdown.py [--trials 300] [--spec satplanner] [--scale ID]
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from satplanner.agent import memory, rule, selfcheck, window
from satplanner.bench import scale
from satplanner.planners.base import Problem
from satplanner.planners.registry import make_planner
from satplanner.sim import grid, sensors
from satplanner.world.dataset import ensure_default_dataset
from satplanner.world.hexgrid import Offset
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


def _run(spec: str, problems: list[Problem], totals: dict[str, float] | None = None) -> tuple[float, int, int]:
    """CPU seconds, moves and turns of planning ``problems`` after one warm-up plan (not counted, nor in ``totals``)."""
    planner = make_planner(spec)
    planner.plan(problems[0])  # compiled kernels loaded
    if totals is not None:
        totals.clear()
    moves = turns = 0
    t0 = time.process_time()
    for problem in problems:
        result = planner.plan(problem)
        moves += len(result.details.get("executed_path") or result.path) - 1
        turns += result.details["turns"]
    return time.process_time() - t0, moves, turns


def _dataset_problems(n: int) -> list[Problem]:
    trials = [t for scen in ensure_default_dataset() for t in load_trials(scen)][:n]
    return [Problem(t.hexmap, t.start, t.goal) for t in trials]


def _scale_problem(trial_id: str) -> list[Problem]:
    """The scale experiment's trial ``trial_id`` (``<kind>-<n>:<pair>``, the ``#index`` may be left out)."""
    n = int(trial_id.split(":")[0].rsplit("-", 1)[1])
    for t in scale.trials((n,), scale.MOVES_SERIES):
        if t.trial_id == trial_id or t.trial_id.split("#")[0] == trial_id:
            return [Problem(t.hexmap, t.start, t.goal)]
    raise SystemExit(f"no scale trial {trial_id!r}; ids look like random-1024:moves-1500 or rooms-512:long")


def _replans(spec: str, problems: list[Problem]) -> None:
    """Print the reasoner's re-plans: how many per move, their mean path length and CPU cost."""
    calls: list[tuple[float, int]] = []
    search = rule.optimistic_astar

    def counted(*args: Any) -> list[Offset] | None:
        t0 = time.process_time()
        path = search(*args)
        calls.append((time.process_time() - t0, len(path or ())))
        return path

    planner = make_planner(spec)
    planner.plan(problems[0])  # compiled kernels loaded
    rule.optimistic_astar = counted
    try:
        moves = sum(len((r := planner.plan(p)).details.get("executed_path") or r.path) - 1 for p in problems)
    finally:
        rule.optimistic_astar = search
    if not calls:
        return
    cpu, cells = sum(c for c, _ in calls), sum(n for _, n in calls)
    print(
        f"re-plans: {len(calls)} ({len(calls) / moves:.2f} per move), mean path {cells / len(calls):.0f} cells, "
        f"{cpu / len(calls) * 1e6:.0f} us each ({cpu / max(cells, 1) * 1e9:.0f} ns per path cell), "
        f"{cpu / moves * 1e6:.1f} us per move"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=300)
    parser.add_argument("--spec", default="satplanner")
    parser.add_argument("--scale", metavar="ID", help="one trial of the scale experiment, e.g. random-1024:moves-1500")
    args = parser.parse_args()
    problems = _scale_problem(args.scale) if args.scale else _dataset_problems(args.trials)
    spec = f"{args.spec}:max_steps={scale.BUDGET}" if args.scale and ":" not in args.spec else args.spec
    _replans(spec, problems)
    cpu, moves, turns = _run(spec, problems)
    print(f"{spec}, {len(problems)} trials: {moves} moves, {turns} turns, CPU {cpu:.2f} s")
    print(f"  {cpu / moves * 1e3:.4f} ms per move, {cpu / turns * 1e6:.1f} us per turn (plain run)")
    totals: dict[str, float] = defaultdict(float)
    for name, (owner, attr) in STAGES.items():
        setattr(owner, attr, _timed(totals, name, getattr(owner, attr)))
    wrapped, _, _ = _run(spec, problems, totals)
    print(f"timed run: CPU {wrapped:.2f} s; per stage (the rule reasoner's time includes none of the others):")
    for name, seconds in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {name:32s} {seconds / wrapped:6.1%} {seconds / moves * 1e6:7.1f} us per move")
    rest = wrapped - sum(totals.values())
    print(f"  {'agent loop and the rest':32s} {rest / wrapped:6.1%} {rest / moves * 1e6:7.1f} us per move")


if __name__ == "__main__":
    main()
