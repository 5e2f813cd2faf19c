"""Issue 3's figures for SATPlanner with the embedded ``rule`` reasoner, against A* on the full map.

Runs, on the default 1,000-trial dataset (or the ``.scen`` files given): ``astar`` (the
paper's A*, Euclidean heuristic), ``astar-hex``, SATPlanner (rule) and its Table II
ablations, then prints success, mean path length, mean search space, weighted search
space, the ratios against both A*s, SATPlanner's median decision time and wall time, and
two readings of "path" besides the one driven: the *route found* (the shortest path
through the cells the reasoner was shown free) and the loop-erased driven path.

Also prints a *reference* that is not SATPlanner: free-space navigation (re-plan the
shortest path on everything the LiDAR has seen, unseen cells assumed free, one move per
scan) with the full LiDAR belief — what perfect use of every scan would give, and what it
would cost in cells observed. It bounds how short an unknown-map path can be made by
looking more.

    PYTHONPATH=src python scripts/eval_agent.py [--scen DIR_OR_FILES...] [--no-ablations] [--no-reference]
        [--reference-range R] [--step-budget N]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from satplanner.agent.knowledge import optimistic_astar
from satplanner.bench.metrics import PlannerMetrics, TrialRecord, summarize
from satplanner.planners import Problem, make_planner
from satplanner.planners.satplanner import SATPlanner
from satplanner.sim.sensors import BLOCKED, BeliefMap, Lidar
from satplanner.world.dataset import ensure_default_dataset
from satplanner.world.graphsearch import best_first
from satplanner.world.hexgrid import Offset
from satplanner.world.hexmap import HexMap
from satplanner.world.scenario import Trial, load_trials

SPECS: list[tuple[str, dict[str, object]]] = [
    ("satplanner (rule)", {}),
    ("no-memory", {"memory": False}),
    ("no-aow", {"aow": False}),
    ("no-self-check", {"self_check": False}),
]


def load(paths: list[str]) -> list[Trial]:
    files: list[Path] = []
    for p in map(Path, paths):
        files += sorted(p.glob("*.scen")) if p.is_dir() else [p]
    return [t for f in (files or ensure_default_dataset()) for t in load_trials(f)]


def run_planner(label: str, name: str, trials: list[Trial], **options: object) -> tuple[list[TrialRecord], dict]:
    planner = make_planner(name, **options)
    records, times = [], []
    routes: list[tuple[int, int, int]] = []
    t0 = time.perf_counter()
    for trial in trials:
        r = planner.plan(Problem(trial.hexmap, trial.start, trial.goal))
        records.append(
            TrialRecord(
                label, trial.trial_id, r.success, r.path_length, r.search_space, r.wall_time_s, r.failure_reason
            )
        )
        if isinstance(planner, SATPlanner) and planner.last_outcome is not None:
            times += planner.last_outcome.decision_times
            if r.success:
                routes.append((route_found(trial, r.explored), loop_erased(r.path), r.path_length))
    extra = {"total_s": time.perf_counter() - t0}
    if times:
        extra |= {
            "median_decision_ms": 1e3 * statistics.median(times),
            "p99_decision_ms": 1e3 * float(np.percentile(times, 99)),
            "turns": len(times),
        }
    if routes:
        found, erased, driven = (sum(col) for col in zip(*routes, strict=True))
        extra |= {"route_over_driven": found / driven, "erased_over_driven": erased / driven}
    return records, extra


def route_found(trial: Trial, shown: Sequence[Offset]) -> int:
    """Length of the shortest path through the cells the reasoner was shown free (the route it found)."""
    known_free = np.ones_like(trial.hexmap.blocked)
    for x, y in shown:
        known_free[y, x] = trial.hexmap.blocked[y, x]
    out = best_first(HexMap(known_free), trial.start, trial.goal, "hex")
    assert out.path is not None, "the executed path runs through shown free cells"
    return len(out.path) - 1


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


def free_space_reference(trials: list[Trial], lidar_range: int) -> tuple[list[TrialRecord], dict]:
    """Free-space navigation on the full LiDAR belief (a reference, not SATPlanner); search space = cells seen."""
    lidar = Lidar(lidar_range)
    records = []
    t0 = time.perf_counter()
    for trial in trials:
        m = trial.hexmap
        belief = BeliefMap(m.width, m.height)
        pos, path = trial.start, [trial.start]
        while pos != trial.goal:
            belief.update(lidar.scan(m, pos))
            ys, xs = np.nonzero(belief.state == BLOCKED)
            plan = optimistic_astar(
                pos, trial.goal, set(zip(xs.tolist(), ys.tolist(), strict=True)), (m.width, m.height)
            )
            assert plan is not None, "dataset pairs are connected"
            pos = plan[1]
            path.append(pos)
        seen = int(np.count_nonzero(belief.state))
        records.append(
            TrialRecord(f"free-space, full LiDAR r={lidar_range}", trial.trial_id, True, len(path) - 1, seen, 0.0)
        )
    return records, {"total_s": time.perf_counter() - t0}


def line(row: PlannerMetrics, base: dict[str, PlannerMetrics], extra: dict) -> str:
    pl = row.path_length.mean if row.path_length else float("nan")
    ss = row.search_space.mean if row.search_space else float("nan")
    ratios = "  ".join(
        f"{b}: path x{pl / base[b].path_length.mean:.3f} space x{ss / base[b].search_space.mean:.3f}"  # type: ignore[union-attr]
        for b in ("astar", "astar-hex")
    )
    timing = f"  total {extra['total_s']:.1f} s"
    if "median_decision_ms" in extra:
        timing += (
            f", decision median {extra['median_decision_ms']:.3f} ms"
            f" (p99 {extra['p99_decision_ms']:.3f} ms, {extra['turns']} turns)"
        )
    if "route_over_driven" in extra:
        timing += (
            f"\n{'':<30} route found (shortest through cells shown free): path x"
            f"{extra['route_over_driven'] * pl / base['astar'].path_length.mean:.3f}; loop-erased path:"  # type: ignore[union-attr]
            f" x{extra['erased_over_driven'] * pl / base['astar'].path_length.mean:.3f} (against astar)"  # type: ignore[union-attr]
        )
    wss = row.weighted_search_space or float("nan")
    return (
        f"{row.planner:<30} success {100 * row.success_rate:6.2f}%  path {pl:7.3f}  space {ss:7.2f}  "
        f"weighted {wss:8.1f}  [{ratios}]{timing}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scen", nargs="*", default=[], help=".scen files or folders (default: the 1,000-trial dataset)")
    ap.add_argument("--no-ablations", action="store_true")
    ap.add_argument("--no-reference", action="store_true")
    ap.add_argument("--reference-range", type=int, default=6, help="LiDAR range of the free-space reference")
    ap.add_argument("--step-budget", type=int, default=1000, help="SATPlanner's move budget per trial (default 1000)")
    args = ap.parse_args()
    trials = load(args.scen)
    print(f"{len(trials)} trials; SATPlanner move budget {args.step_budget} per trial")
    runs: list[tuple[list[TrialRecord], dict]] = [run_planner(n, n, trials) for n in ("astar", "astar-hex")]
    for label, opts in SPECS if not args.no_ablations else SPECS[:1]:
        runs.append(run_planner(label, "satplanner", trials, step_budget=args.step_budget, **opts))
    if not args.no_reference:
        runs.append(free_space_reference(trials, args.reference_range))
    rows = summarize([r for records, _ in runs for r in records])
    base = {row.planner: row for row in rows}
    optimal = {t.trial_id: t.optimal_length for t in trials}
    for row, (records, extra) in zip(rows, runs, strict=True):
        print(line(row, base, extra))
        ok = [r for r in records if r.success and r.path_length is not None]
        long = sum(r.path_length > 1.1 * optimal[r.trial_id] for r in ok)  # type: ignore[operator]
        print(f"{'':<30} {long} of {len(ok)} solved trials more than 10% longer than optimal")
        if row.failure_kinds:
            print(f"{'':<30} failures: {row.failure_kinds}")


if __name__ == "__main__":
    main()
