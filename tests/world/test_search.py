"""A*, A*-hex and Dijkstra against an independent oracle (networkx) and the paper's definitions."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from satplanner.planners import Problem, make_planner
from satplanner.world.dataset import DEFAULT_CONFIG, generate_map, sample_pairs
from satplanner.world.hexgrid import neighbors
from satplanner.world.hexmap import HexMap
from satplanner.world.pathcheck import path_problem


def hex_graph(m: HexMap) -> nx.Graph:
    """The free cells of ``m`` as a networkx graph, built from hexgrid.neighbors (not the neighbour table)."""
    g = nx.Graph()
    for y in range(m.height):
        for x in range(m.width):
            if m.is_free((x, y)):
                g.add_node((x, y))
                g.add_edges_from(((x, y), n) for n in neighbors((x, y)) if m.is_free(n))
    return g


def random_problems(count: int, seed: int) -> list[tuple[HexMap, tuple[int, int], tuple[int, int]]]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        w, h = int(rng.integers(5, 30)), int(rng.integers(5, 30))
        m = HexMap(rng.random((h, w)) < rng.uniform(0.0, 0.45))
        free = np.argwhere(~m.blocked)
        if len(free) < 2:
            continue
        (sy, sx), (gy, gx) = free[rng.choice(len(free), 2, replace=False)]
        out.append((m, (int(sx), int(sy)), (int(gx), int(gy))))
    return out


def test_path_lengths_equal_networkx_on_300_random_problems() -> None:
    planners = [make_planner(n) for n in ("astar", "astar-hex", "dijkstra")]
    reachable = 0
    for m, s, t in random_problems(300, seed=7):
        g = hex_graph(m)
        try:
            expected: int | None = nx.shortest_path_length(g, s, t)
        except nx.NetworkXNoPath:
            expected = None
        reachable += expected is not None
        for p in planners:
            r = p.plan(Problem(m, s, t))
            assert r.path_length == expected, (p.name, s, t)
            if r.success:
                assert path_problem(m, r.path, s, t) is None
            else:
                assert r.failure_reason and r.failure_reason.startswith("unreachable")
    assert 100 < reachable < 300  # both outcomes are exercised


def test_heuristics_order_the_search_space_on_the_dataset_maps() -> None:
    totals = {"astar": 0, "astar-hex": 0, "dijkstra": 0}
    for i in range(10):
        rng = np.random.default_rng((99, i))
        m = generate_map(rng, DEFAULT_CONFIG)
        for s, t, length in sample_pairs(rng, m, 5, DEFAULT_CONFIG):
            for name in totals:
                r = make_planner(name).plan(Problem(m, s, t))
                assert r.path_length == length
                totals[name] += r.search_space or 0
    assert totals["astar-hex"] < totals["astar"] < totals["dijkstra"]


def test_search_is_deterministic_and_counts_the_closed_set() -> None:
    m = HexMap(np.zeros((10, 10), dtype=bool))
    a = make_planner("astar-hex").plan(Problem(m, (0, 0), (9, 0)))
    b = make_planner("astar-hex").plan(Problem(m, (0, 0), (9, 0)))
    assert a.path == b.path and a.search_space == b.search_space
    assert a.search_space == len(a.explored) == len(set(a.explored))
    # With the exact heuristic in open space only the path's cells are expanded.
    assert a.search_space == a.path_length + 1


def test_unreachable_goal_is_a_clean_failure() -> None:
    grid = np.zeros((9, 9), dtype=bool)
    grid[:, 4] = True
    r = make_planner("dijkstra").plan(Problem(HexMap(grid), (0, 0), (8, 8)))
    assert not r.success and r.path == [] and r.path_length is None
    assert r.search_space == 36  # the whole start component, no more


def test_unknown_planner_and_bad_options() -> None:
    from satplanner.errors import InputError

    with pytest.raises(InputError, match="unknown planner 'nope'"):
        make_planner("nope")
    with pytest.raises(InputError, match="no option"):
        make_planner("astar", bogus=1)


@pytest.mark.parametrize("heuristic", ["euclidean", "hex", None])
def test_interpreted_and_compiled_kernels_agree_and_buffers_are_reused(
    heuristic: str | None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The small-map Python path and the numba path expand the same cells in the same order; a map's
    work arrays are reused across queries (no stale state leaks from one query into the next)."""
    from satplanner.world import graphsearch

    problems = random_problems(12, seed=7)
    monkeypatch.setattr(graphsearch, "INTERPRETED_BUDGET_S", 10.0**9)
    monkeypatch.setattr(graphsearch, "_compiled", {})  # as in a process that has not loaded the kernels
    interpreted = [graphsearch.best_first(m, s, t, heuristic) for m, s, t in problems]
    assert graphsearch._interpreted_s > 0 and not graphsearch._compiled  # the uncompiled path was taken
    monkeypatch.undo()
    graphsearch.load_kernels(force=True)
    compiled = [graphsearch.best_first(m, s, t, heuristic) for m, s, t in problems]
    for a, b in zip(interpreted, compiled, strict=True):
        assert a.path == b.path and a.generated == b.generated
        assert a.closed.tolist() == b.closed.tolist()
    m, s, t = problems[0]
    again = graphsearch.best_first(m, s, t, heuristic)
    assert again.path == compiled[0].path and again.closed.tolist() == compiled[0].closed.tolist()


@pytest.mark.parametrize("planner", ["astar-hex", "dijkstra"])
def test_kept_results_outlive_later_queries_and_full_result_arenas(
    planner: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A compiled search's path and explored cells are read from an arena its later queries write further on: kept
    results stay what they were through many queries and arena changes (a tiny arena, so most queries fill it, and
    some do not fit at all), they are read-only, and a pickled result carries its own cells only."""
    import pickle

    from satplanner.world import graphsearch

    graphsearch.load_kernels(force=True)
    monkeypatch.setattr(graphsearch, "ARENA_CELLS", 40)
    solver = make_planner(planner)
    problems = [Problem(m, s, t) for m, s, t in random_problems(30, seed=11)]
    kept = [(solver.plan(p), list(solver.plan(p).path), list(solver.plan(p).explored)) for p in problems * 3]
    for result, path, explored in kept:
        assert list(result.path) == path and list(result.explored) == explored
    result = kept[-1][0]
    again = pickle.loads(pickle.dumps(result))
    assert again.path == result.path and again.explored == result.explored
    assert len(pickle.dumps(result.explored)) < 200 + 8 * len(result.explored)
    closed = graphsearch.best_first(problems[0].hexmap, problems[0].start, problems[0].goal, "hex").closed
    with pytest.raises(ValueError, match="read-only"):
        closed[0] = 0
