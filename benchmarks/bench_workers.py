"""Benchmark overhead and worker scaling: ``bench --planner SPEC`` on fresh trials against the same trials in-thread.

    python benchmarks/bench_workers.py [--planner astar] [--rounds 3]

For each round, interleaved: (a) the trials run in this thread one after another through
``run_trial`` (the planner built and warmed once, as a worker does); (b) ``Benchmark.run`` on a
fresh results database with 1 and with 2 workers (dispatch, storing every trial, the run log);
(c) the whole command ``satplanner bench --planner SPEC --workers N`` on a fresh database, in a
subprocess (interpreter start-up and loading the dataset included). Prints the best of the
rounds and the ratios. The default 1,000-trial dataset is generated first if absent.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from satplanner.bench import Benchmark, PlannerSpec, scenario_files
from satplanner.bench.trial import run_trial
from satplanner.world.scenario import load_trials


def in_thread(spec: PlannerSpec, trials: list) -> float:
    planner = spec.build()
    run_trial(planner, trials[0])  # warm-up, as run_unit does
    t0 = time.perf_counter()
    for t in trials:
        run_trial(planner, t)
    return time.perf_counter() - t0


def library(spec: PlannerSpec, files: list[Path], trials: list, workers: int) -> float:
    with tempfile.TemporaryDirectory() as d:
        bench = Benchmark([spec], files, Path(d) / "r.sqlite", trials=trials, workers=workers)
        t0 = time.perf_counter()
        report = bench.run()
        assert report.stored == len(trials) and not report.errors
        return time.perf_counter() - t0


def command(spec: str, workers: int) -> float:
    with tempfile.TemporaryDirectory() as d:
        args = [sys.executable, "-m", "satplanner", "bench", "--planner", spec, "--workers", str(workers),
                "--db", str(Path(d) / "r.sqlite"), "-q", "--json"]  # fmt: skip
        t0 = time.perf_counter()
        subprocess.run(args, check=True, capture_output=True)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--planner", default="astar")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    spec = PlannerSpec.parse(args.planner)
    files = scenario_files([])
    trials = [t for f in files for t in load_trials(f)]
    best: dict[str, float] = {}
    for _ in range(args.rounds):
        times = {
            "in-thread": in_thread(spec, trials),
            "Benchmark.run, 1 worker": library(spec, files, trials, 1),
            "Benchmark.run, 2 workers": library(spec, files, trials, 2),
            "satplanner bench, 1 worker": command(args.planner, 1),
            "satplanner bench, 2 workers": command(args.planner, 2),
        }
        for k, v in times.items():
            best[k] = min(best.get(k, v), v)
    base = best["in-thread"]
    print(f"{args.planner} on {len(trials)} fresh trials, best of {args.rounds} interleaved rounds:")
    for k, v in best.items():
        print(f"  {k:<28} {v:7.3f} s   {v / base:6.2f} x in-thread")
    lib = best["Benchmark.run, 2 workers"] / best["Benchmark.run, 1 worker"]
    cli = best["satplanner bench, 2 workers"] / best["satplanner bench, 1 worker"]
    print(f"  2 workers / 1 worker: Benchmark.run {lib:.2f}, command {cli:.2f}")


if __name__ == "__main__":
    main()
