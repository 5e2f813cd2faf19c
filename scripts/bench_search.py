"""A* and Dijkstra against networkx on the same hex graph: time ratio and identical path lengths.

    PYTHONPATH=src python scripts/bench_search.py [--size 256 --problems 20 --density 0.25]

Peers on a networkx graph built from the same free cells (construction not timed):
``astar_path`` with the Euclidean heuristic (our ``astar``), ``dijkstra_path`` (the same
algorithm as our ``dijkstra``) and ``shortest_path`` (networkx's fastest unweighted answer,
a bidirectional BFS, which is a different algorithm: listed for completeness).
Our side is timed after one warm-up call (numba compiles or loads its cache once per process;
that one-off cost is printed separately).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import networkx as nx
import numpy as np

from satplanner.planners import Problem, make_planner
from satplanner.world.hexgrid import euclidean, neighbors
from satplanner.world.hexmap import HexMap

Pair = tuple[tuple[int, int], tuple[int, int]]


def build_graph(m: HexMap) -> nx.Graph:
    g = nx.Graph()
    for y, x in np.argwhere(~m.blocked):
        c = (int(x), int(y))
        g.add_node(c)
        g.add_edges_from((c, n) for n in neighbors(c) if m.is_free(n))
    return g


def mean_time(fn: Callable[[Pair], int], pairs: list[Pair]) -> tuple[float, list[int]]:
    lengths, t0 = [], time.perf_counter()
    for pair in pairs:
        lengths.append(fn(pair))
    return (time.perf_counter() - t0) / len(pairs), lengths


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--problems", type=int, default=20)
    ap.add_argument("--density", type=float, default=0.25)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    m = HexMap(rng.random((args.size, args.size)) < args.density)
    g = build_graph(m)
    nodes = sorted(max(nx.connected_components(g), key=len))
    pairs: list[Pair] = [
        tuple(nodes[i] for i in rng.choice(len(nodes), 2, replace=False)) for _ in range(args.problems)
    ]
    t0 = time.perf_counter()
    for name in ("astar", "dijkstra"):
        make_planner(name).plan(Problem(m, *pairs[0]))
    warmup = time.perf_counter() - t0

    def ours(name: str) -> Callable[[Pair], int]:
        planner = make_planner(name)
        return lambda p: planner.plan(Problem(m, *p)).path_length or -1

    peers = [
        ("astar", "astar_path", lambda p: len(nx.astar_path(g, *p, heuristic=euclidean)) - 1),
        ("dijkstra", "dijkstra_path", lambda p: len(nx.dijkstra_path(g, *p)) - 1),
        ("dijkstra", "shortest_path (bidirectional BFS)", lambda p: len(nx.shortest_path(g, *p)) - 1),
    ]
    print(f"map {args.size}x{args.size}, obstacle density {args.density}, {len(pairs)} problems")
    print(f"one-off numba import and compile/cache load: {warmup * 1000:.0f} ms")
    for name, peer, fn in peers:
        t_ours, l_ours = mean_time(ours(name), pairs)
        t_nx, l_nx = mean_time(fn, pairs)
        same = "identical lengths" if l_ours == l_nx else "LENGTHS DIFFER"
        print(
            f"{name:>9}: {t_ours * 1e3:7.2f} ms   networkx.{peer}: {t_nx * 1e3:7.2f} ms   {t_nx / t_ours:5.1f}x  {same}"
        )


if __name__ == "__main__":
    main()
