"""The agent's compiled optimistic A* against its plain Python reference: the same path on every problem.

:func:`~satplanner.agent.knowledge.weighted_optimistic_astar` with no prices is the reference (a ``heapq``
of key tuples, written to be read); :func:`~satplanner.agent.knowledge.optimistic_astar` is its compiled
form (an indexed heap over flat indices, work arrays kept between calls). Equal-length paths are not
enough: the rule reasoner's decisions follow the exact path, so the tie order must be the reference's.
"""

from __future__ import annotations

import random

import pytest

from satplanner.agent import knowledge
from satplanner.agent.knowledge import optimistic_astar, weighted_optimistic_astar
from satplanner.agent.obstacles import ObstacleLog
from satplanner.world.hexgrid import Offset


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
