"""DWA, APF and the RL navigator on the default benchmark dataset (1,000 trials), beside Table I.

    python scripts/bench_realtime.py
    python scripts/bench_realtime.py --planner dwa --limit 200

Each trial runs through the benchmark's own :func:`satplanner.bench.trial.run_trial` (independent
path check), and the metrics are those of :mod:`satplanner.bench.metrics`. Prints, per planner: success
rate with its 95% interval, failure reasons counted, mean path length (and the mean optimal length
of the same solved trials, since a planner that solves only easy trials has short paths), search
space (RL only),
mean wall time per trial and the total wall time, with the paper's Table I values alongside.
"""

from __future__ import annotations

import argparse
import time

from satplanner.bench.evaluate import evaluate
from satplanner.bench.paper import TABLE_I
from satplanner.planners import make_planner
from satplanner.world.dataset import ensure_default_dataset
from satplanner.world.scenario import load_trials

PLANNERS = ("dwa", "apf", "rl")


def fmt(value: float | None, spec: str) -> str:
    """A number or "/" (the paper's "not applicable")."""
    return "/" if value is None else format(value, spec)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--planner", nargs="*", default=list(PLANNERS), choices=list(PLANNERS))
    parser.add_argument("--limit", type=int, default=None, help="only the first N trials")
    args = parser.parse_args()
    trials = [t for scen in ensure_default_dataset() for t in load_trials(scen)][: args.limit]
    print(f"default dataset: {len(trials)} trials")
    total = time.perf_counter()
    for name in args.planner:
        t0 = time.perf_counter()
        row, outcomes = evaluate(make_planner(name), trials)
        d, paper = row.to_dict(), TABLE_I[name]
        solved = [t.optimal_length for t, o in zip(trials, outcomes, strict=True) if o.success]
        optimal = sum(solved) / len(solved) if solved else None
        low, high = d["success_rate_ci95"]
        print(
            f"{name:4s} success {d['success_rate']:.3f} (95% CI {low:.3f}-{high:.3f}; paper {paper.success_rate:.3f})  "
            f"length {fmt(d['path_length'], '.2f')} (paper {paper.path_length:.2f}; "
            f"optimal on the same trials {fmt(optimal, '.2f')})  "
            f"search space {fmt(d['search_space'], '.1f')} (paper {fmt(paper.search_space, '.2f')})  "
            f"wall {d['wall_time_s'] * 1000:.1f} ms/trial  total {time.perf_counter() - t0:.1f} s  "
            f"failures {d['failure_reasons']}",
            flush=True,
        )
    print(f"all: {time.perf_counter() - total:.1f} s")


if __name__ == "__main__":
    main()
