"""Search generator settings whose *known-map* figures match the paper's Table I all at once:
A*'s mean path length (25.97) and search space (101.33) and Dijkstra's search space (251.04).

    PYTHONPATH=src python benchmarks/match_paper_dataset.py [--maps 60] [--top 8]

The default dataset is calibrated on the path length alone (39x39 maps). The paper's
Dijkstra/A* ratio (2.5) implies much smaller maps with far-apart pairs; this script finds
such settings, so an agent can be measured on both (``satplanner experiment agent --scen DIR``).
Nothing here looks at any unknown-map planner: the criterion is independent of SATPlanner.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from satplanner.world.dataset import GeneratorConfig, generate_map, sample_pairs
from satplanner.world.graphsearch import best_first

PAPER = np.array([25.97, 101.33, 251.04])  # Table I: A* length, A* search space, Dijkstra search space


def figures(cfg: GeneratorConfig, maps: int, pairs: int = 10, seed: int = 12345) -> np.ndarray | None:
    """Mean (optimal length, A* expansions, Dijkstra expansions), or None if the maps cannot hold the pairs."""
    rows = []
    for m in range(maps):
        rng = np.random.default_rng((seed, m))
        hexmap = generate_map(rng, cfg)
        try:
            problems = sample_pairs(rng, hexmap, pairs, cfg)
        except ValueError:
            return None
        for s, t, length in problems:
            rows.append(
                (length, best_first(hexmap, s, t, "euclidean").expanded, best_first(hexmap, s, t, None).expanded)
            )
    return np.mean(rows, axis=0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--maps", type=int, default=60)
    ap.add_argument("--top", type=int, default=8)
    args = ap.parse_args()
    results = []
    for size, min_distance, walls, scatter, clusters in itertools.product(
        (18, 20, 22, 24), (13, 16, 17, 19), (2, 3, 4, 6), (0.10, 0.16), (1, 2)
    ):
        cfg = GeneratorConfig(
            width=size, height=size, min_distance=min_distance, walls=walls, l_shapes=max(1, walls // 2),
            u_shapes=max(1, walls // 3), scatter_density=scatter, clusters=clusters,
        )  # fmt: skip
        got = figures(cfg, args.maps)
        if got is not None:
            results.append((float(np.abs(np.log(got / PAPER)).sum()), cfg, got))
    results.sort(key=lambda r: r[0])
    print(f"paper (Table I): A* length {PAPER[0]}, A* search space {PAPER[1]}, Dijkstra search space {PAPER[2]}")
    for err, cfg, (length, astar, dijkstra) in results[: args.top]:
        print(
            f"log-error {err:.3f}: {cfg.width}x{cfg.height}, min_distance {cfg.min_distance}, walls {cfg.walls}, "
            f"scatter {cfg.scatter_density}, clusters {cfg.clusters} -> length {length:.2f}, "
            f"A* {astar:.1f}, Dijkstra {dijkstra:.1f}"
        )


if __name__ == "__main__":
    main()
