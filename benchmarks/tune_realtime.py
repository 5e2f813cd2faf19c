"""Parameter sweep of the real-time planners (DWA, APF) on generated maps disjoint from the benchmark.

    python benchmarks/tune_realtime.py            # both planners
    python benchmarks/tune_realtime.py --planner apf --maps 10

Tuning maps: generator seed ``problemsets.TUNE_SEED`` (3000) — never the benchmark's seed 0. Each
planner is swept in stages (:data:`STAGES`): a grid over its objective (DWA's weights, APF's gains
and radii), then a grid over its remaining shape parameters around the best so far. Configurations
are ranked by success rate, then by mean path length; the give-up rules (``patience``, ``max_steps``)
are not tuned. The printed best configuration is what the planners'
Options defaults were set to (docs/results/baselines.md records the run).
"""

from __future__ import annotations

import argparse
import itertools
import time
from typing import Any

from satplanner.bench.evaluate import evaluate
from satplanner.planners import make_planner
from satplanner.world.problemsets import TUNE_SEED, generated_trials
from satplanner.world.scenario import Trial

STAGES: dict[str, list[dict[str, list[Any]]]] = {
    "dwa": [
        {"heading_weight": [0.2, 0.4, 0.6], "clearance_weight": [0.3, 1.0, 2.0], "velocity_weight": [0.2, 0.5, 1.0]},
        {"predict_time": [1.0, 1.6, 2.4], "max_yaw_rate": [1.0, 1.5, 3.0]},
        {"heading_weight": [0.1, 0.2], "clearance_weight": [2.0, 4.0], "velocity_weight": [1.0, 2.0]},
    ],
    "apf": [
        {
            "repulsive_gain": [0.01, 0.03, 0.1, 0.3],
            "influence_radius": [1.0, 2.0, 3.0],
            "attractive_radius": [0.5, 1.0, 3.0],
        },
        {"step_size": [0.05, 0.1, 0.2]},
    ],
}
"""The grids, starting from the Options defaults; each stage starts from the best of the previous one.
DWA's stage 3 extends stage 1's weights past the edges where stage 1 found its best."""


def grid(axes: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """Every combination of the axes' values."""
    return [dict(zip(axes, values, strict=True)) for values in itertools.product(*axes.values())]


def score(planner: str, options: dict[str, Any], trials: list[Trial]) -> tuple[float, float, dict[str, Any]]:
    """Success rate, mean path length (inf if none) and a printable summary of one configuration."""
    row, _ = evaluate(make_planner(planner, **options), trials)
    length = row.path_length.mean if row.path_length else float("inf")
    wall = row.wall_time_s.mean if row.wall_time_s else 0.0
    return row.success_rate, length, {"reasons": row.failure_kinds, "wall_s": wall}


def tune(planner: str, trials: list[Trial]) -> dict[str, Any]:
    """Run the planner's stages; returns the best options found."""
    best: dict[str, Any] = {}
    for k, axes in enumerate(STAGES[planner], 1):
        results = []
        for cand in grid(axes):
            options = {**best, **cand}
            rate, length, info = score(planner, options, trials)
            results.append((rate, -length, options))
            print(
                f"{planner} stage {k}  {options}  success {rate:.3f}  length {length:.2f}  "
                f"failures {info['reasons']}  {info['wall_s'] * 1000:.0f} ms/trial",
                flush=True,
            )
        rate, neg_length, best = max(results, key=lambda r: (r[0], r[1]))
        print(f"{planner} stage {k} best: {best}  success {rate:.3f}  length {-neg_length:.2f}", flush=True)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--planner", nargs="*", default=list(STAGES), choices=list(STAGES))
    parser.add_argument("--maps", type=int, default=40)
    parser.add_argument("--pairs", type=int, default=5)
    parser.add_argument("--seed", type=int, default=TUNE_SEED)
    args = parser.parse_args()
    trials = generated_trials(args.seed, args.maps, args.pairs)
    print(f"tuning on {len(trials)} trials from generator seed {args.seed}", flush=True)
    for planner in args.planner:
        t0 = time.perf_counter()
        best = tune(planner, trials)
        print(f"{planner}: best {best} ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
