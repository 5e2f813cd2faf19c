"""Print the default dataset's statistics: mean optimal path length (target: the paper's 25.97),
obstacle density, and generation time.

    PYTHONPATH=src python benchmarks/calibrate_dataset.py [--maps 100 --pairs 10 --seed 0]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from satplanner.world.dataset import write_dataset
from satplanner.world.scenario import load_trials


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--maps", type=int, default=100)
    ap.add_argument("--pairs", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        scens = write_dataset(Path(tmp), args.maps, args.pairs, args.seed)
        elapsed = time.perf_counter() - t0
        trials = [t for s in scens for t in load_trials(s)]
    lengths = np.array([t.optimal_length for t in trials])
    density = np.mean([t.hexmap.blocked.mean() for t in trials[:: args.pairs]])
    print(f"trials: {len(trials)}  mean optimal length: {lengths.mean():.2f} moves (paper's A*: 25.97)")
    print(f"optimal length min/median/max: {lengths.min()}/{int(np.median(lengths))}/{lengths.max()}")
    print(f"mean obstacle density: {density:.3f}")
    print(f"generation time: {elapsed:.2f} s")


if __name__ == "__main__":
    main()
