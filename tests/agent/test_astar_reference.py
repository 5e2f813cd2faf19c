"""The agent's compiled optimistic A* and walls-continue prior against their plain Python references.

:func:`~satplanner.agent.knowledge.weighted_optimistic_astar` is the search's reference (a ``heapq`` of key
tuples, written to be read); :func:`~satplanner.agent.knowledge.optimistic_astar` is its compiled form (an
indexed heap over flat indices, work arrays kept between calls), with prices and without. Equal-length paths
are not enough: the rule reasoner's decisions follow the exact path, so the tie order must be the reference's.
:func:`~satplanner.agent.knowledge.wall_continuations` is the prior's reference, and
:func:`~satplanner.agent.knowledge.wall_continuation_cells` its compiled form: the same cells.
"""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from satplanner.agent import knowledge
from satplanner.agent.knowledge import (
    Prices,
    flat_cells,
    optimistic_astar,
    wall_continuation_cells,
    wall_continuations,
    weighted_optimistic_astar,
)
from satplanner.agent.obstacles import ObstacleLog
from satplanner.world.hexgrid import Offset, distance


def _problem(rng: random.Random) -> tuple[Offset, Offset, frozenset[Offset], tuple[int, int]]:
    """A random map size, obstacle set (some cells off the map, as windows at the edge show them) and pair."""
    w, h = rng.randint(1, 32), rng.randint(1, 32)
    density = rng.choice((0.0, 0.0, 0.05, 0.15, 0.3, 0.45))
    blocked = {(x, y) for x in range(w) for y in range(h) if rng.random() < density}
    blocked |= {(rng.randint(-2, w + 1), rng.choice((-1, h))) for _ in range(rng.randint(0, 3))}
    free = [(x, y) for x in range(w) for y in range(h) if (x, y) not in blocked]
    cells = free if free and rng.random() < 0.9 else [(x, y) for x in range(w) for y in range(h)]
    return rng.choice(cells), rng.choice(cells), frozenset(blocked), (w, h)


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_search_returns_the_reference_path(seed: int) -> None:
    rng = random.Random(seed)
    for _ in range(500):
        start, goal, blocked, size = _problem(rng)
        assert optimistic_astar(start, goal, blocked, size) == weighted_optimistic_astar(
            start, goal, blocked, {}, size
        ), (start, goal, sorted(blocked), size)


def test_the_compiled_search_follows_a_growing_and_a_changing_obstacle_set() -> None:
    """One map size, many calls: the kept obstacle grid is updated by the changes (log snapshots and plain sets)."""
    rng = random.Random(7)
    size = (24, 20)
    cells = [(x, y) for x in range(size[0]) for y in range(size[1])]
    for trial in range(20):
        log = ObstacleLog()
        for _ in range(40):
            log.add(rng.sample(cells, rng.randint(0, 6)))
            known = log.snapshot()
            if rng.random() < 0.3:
                known = known.with_cells(rng.sample(cells, 2))
            blocked = known if trial % 2 else frozenset(rng.sample(cells, rng.randint(0, 120)))
            start, goal = rng.choice(cells), rng.choice(cells)
            assert optimistic_astar(start, goal, blocked, size) == weighted_optimistic_astar(
                start, goal, blocked, {}, size
            ), (start, goal, sorted(blocked))


def test_the_compiled_search_grows_its_open_list_and_still_returns_the_reference_path() -> None:
    """From an open list of 8 entries: the searches that outgrow it run again, larger, and find the same path."""
    size = (200, 200)
    wall = frozenset((x, 100) for x in range(199))
    optimistic_astar((0, 0), (1, 1), wall, size)  # the workspace for this map size
    knowledge._local.workspace.heap = knowledge._open_list(8)
    for start, goal in [((0, 0), (0, 199)), ((150, 20), (3, 180)), ((199, 199), (0, 0))]:
        assert optimistic_astar(start, goal, wall, size) == weighted_optimistic_astar(start, goal, wall, {}, size)
    assert len(knowledge._local.workspace.heap[0]) > 8


def _prices(rng: random.Random, size: tuple[int, int]) -> dict[Offset, float]:
    """Random prices on random cells: the options' round values and arbitrary floats (g then has every bit)."""
    w, h = size
    share = rng.choice((0.0, 0.1, 0.3, 0.6, 1.0))
    values = rng.choice(((1.5,), (2.0,), (1.5, 2.0), (1.01, 3.0), (1.1, 1.37, 2.9)))
    return {(x, y): rng.choice(values) for x in range(w) for y in range(h) if rng.random() < share}


def _as_prices(costs: dict[Offset, float], size: tuple[int, int]) -> Prices | None:
    cells = sorted(costs, key=lambda c: c[1] * size[0] + c[0])
    return Prices.of([(flat_cells([c], size), costs[c]) for c in cells]) if cells else None


@settings(max_examples=500)
@given(st.integers(0, 2**32))
def test_the_compiled_priced_search_returns_the_reference_path(seed: int) -> None:
    """With prices (``unseen_cost``, ``wall_cost``) the compiled search's tie order is still the reference's."""
    rng = random.Random(seed)  # a seed drawn, not every number (Hypothesis's randoms cost 0.2 s an example)
    start, goal, blocked, size = _problem(rng)
    costs = _prices(rng, size)
    expected = weighted_optimistic_astar(start, goal, blocked, costs, size)
    assert optimistic_astar(start, goal, blocked, size, 0, _as_prices(costs, size)) == expected


def test_the_compiled_priced_search_follows_changing_prices() -> None:
    """One map size, many calls: the kept price array is updated by the cells whose price changed."""
    rng = random.Random(3)
    size = (22, 19)
    cells = [(x, y) for x in range(size[0]) for y in range(size[1])]
    blocked = frozenset(rng.sample(cells, 60))
    costs: dict[Offset, float] = {}
    for _ in range(300):
        for cell in rng.sample(cells, rng.randint(0, 30)):
            costs[cell] = rng.choice((1.5, 2.0, 3.0))
        for cell in rng.sample(sorted(costs), min(len(costs), rng.randint(0, 30))):
            del costs[cell]
        start, goal = rng.choice(cells), rng.choice(cells)
        expected = weighted_optimistic_astar(start, goal, blocked, costs, size)
        assert optimistic_astar(start, goal, blocked, size, 0, _as_prices(costs, size)) == expected


def test_a_priced_search_with_a_horizon_stops_that_many_moves_out_and_a_near_goal_gets_the_full_plan() -> None:
    """The horizon counts moves, not cost: a plan past priced cells still ends 40 moves out."""
    size = (300, 300)
    costs = {(x, y): 1.5 for x in range(5, 9) for y in range(5, 30)}
    prices = _as_prices(costs, size)
    path = optimistic_astar((3, 3), (290, 280), frozenset(), size, 40, prices)
    assert path is not None and len(path) - 1 == 40 and path[0] == (3, 3) and distance((3, 3), path[-1]) == 40
    near = optimistic_astar((3, 3), (20, 25), frozenset(), size, 40, prices)
    assert near == weighted_optimistic_astar((3, 3), (20, 25), frozenset(), costs, size)


def _shown(rng: random.Random) -> tuple[frozenset[Offset], frozenset[Offset], tuple[int, int]]:
    """A random map size, cells shown blocked and shown free (both sometimes off the map, apart)."""
    w, h = rng.randint(1, 24), rng.randint(1, 24)
    cells = [(x, y) for x in range(-2, w + 2) for y in range(-2, h + 2)]
    inside = [(x, y) for x in range(w) for y in range(h)]
    pool = cells if rng.random() < 0.3 else inside
    blocked = frozenset(c for c in pool if rng.random() < rng.choice((0.05, 0.2, 0.4)))
    free = frozenset(c for c in pool if c not in blocked and rng.random() < rng.choice((0.0, 0.1, 0.5)))
    return blocked, free, (w, h)


@settings(max_examples=500)
@given(st.integers(0, 2**32), st.integers(1, 8))
def test_the_compiled_wall_prior_predicts_the_reference_cells(seed: int, reach: int) -> None:
    blocked, free, size = _shown(random.Random(seed))
    expected = sorted(y * size[0] + x for x, y in wall_continuations(blocked, free, size, reach))
    assert wall_continuation_cells(blocked, free, size, reach).tolist() == expected


def test_the_compiled_wall_prior_follows_growing_and_changing_shown_cells() -> None:
    """One map size, many calls: the kept blocked and free grids are updated by the changes."""
    rng = random.Random(11)
    size = (20, 18)
    cells = [(x, y) for x in range(size[0]) for y in range(size[1])]
    for trial in range(10):
        log, free = ObstacleLog(), frozenset[Offset]()
        for _ in range(30):
            log.add(rng.sample(cells, rng.randint(0, 5)))
            free = free | {c for c in rng.sample(cells, 6) if c not in log.order}
            blocked = log.snapshot() if trial % 2 else frozenset(rng.sample(cells, rng.randint(0, 60)))
            shown_free = free if trial % 3 else frozenset(c for c in rng.sample(cells, 30) if c not in blocked)
            expected = sorted(y * size[0] + x for x, y in wall_continuations(blocked, shown_free, size, 4))
            assert wall_continuation_cells(blocked, shown_free, size, 4).tolist() == expected
