"""Memory's incremental structures: the obstacle log and its snapshots, ranked local-memory retrieval.

They replace per-turn copies and scans; each test checks them against the plain computation they replace.
"""

from __future__ import annotations

import random

from satplanner.agent.memory import LocalMemoryDB, Memory, StateSummary, TurnRecord
from satplanner.agent.obstacles import KnownObstacles, ObstacleLog, added_obstacles
from satplanner.agent.window import ObservationWindow
from satplanner.sim.sensors import BLOCKED, FREE


def test_a_snapshot_keeps_its_cells_while_the_log_grows() -> None:
    log = ObstacleLog([(1, 1), (2, 2)])
    old = log.snapshot()
    log.add([(3, 3), (1, 1)])
    new = log.snapshot()
    assert old == frozenset({(1, 1), (2, 2)}) and (3, 3) not in old
    assert new == frozenset({(1, 1), (2, 2), (3, 3)}) and len(new) == 3
    assert log.sorted == [(1, 1), (2, 2), (3, 3)]
    assert added_obstacles(old, new) == [(3, 3)]
    assert added_obstacles(new, old) is None  # old lacks (3, 3)


def test_extra_cells_join_a_snapshot_without_touching_the_log() -> None:
    log = ObstacleLog([(0, 0)])
    base = log.snapshot()
    more = base.with_cells([(0, 0), (5, 5)])
    assert base.with_cells([(0, 0)]) is base
    assert more == {(0, 0), (5, 5)} and (5, 5) not in log.order
    log.add([(5, 5), (6, 6)])
    later = log.snapshot()
    assert added_obstacles(more, later) == [(6, 6)]  # (5, 5) was in ``more`` already
    assert added_obstacles(later, more) is None


def test_sets_of_different_logs_and_plain_sets_are_compared_in_full() -> None:
    a = ObstacleLog([(1, 1)]).snapshot()
    b = ObstacleLog([(1, 1), (2, 2)]).snapshot()
    assert added_obstacles(a, b) == [(2, 2)]
    assert added_obstacles(frozenset({(1, 1)}), frozenset({(1, 1), (4, 4)})) == [(4, 4)]
    assert added_obstacles(b, frozenset({(1, 1)})) is None
    assert isinstance(a, KnownObstacles)


def test_ranked_retrieval_equals_sorting_every_entry() -> None:
    rng = random.Random(3)
    db = LocalMemoryDB(threshold=0.25, max_entries=8)
    for turn in range(300):
        cell = (rng.randrange(12), rng.randrange(12))
        db.store(turn, ObservationWindow(cell, 1, "disc", (cell,), (FREE,)))
    for position in [(x, y) for x in range(-1, 13) for y in range(-1, 13)]:
        scored = [(db.relevance(e, position), e.cell) for e in db.entries.values()]
        expected = sorted((s for s in scored if s[0] >= db.threshold), key=lambda s: (-s[0], s[1]))[:8]
        assert [(r.relevance, r.entry.cell) for r in db.retrieve(position)] == expected


def _window(center: tuple[int, int], blocked: list[tuple[int, int]]) -> ObservationWindow:
    return ObservationWindow(center, 1, "disc", (center, *blocked), (FREE,) + (BLOCKED,) * len(blocked))


def test_a_summary_that_drops_obstacles_is_followed_as_written() -> None:
    """A model's summary replaces the obstacle list; local memories still hold what windows showed."""
    memory = Memory(destination=(9, 9), summary_interval=2)
    memory.record_turn(TurnRecord(0, (1, 1), _window((1, 1), [(2, 1), (0, 1)]), (), ""))
    memory.record_turn(TurnRecord(1, (5, 5), _window((5, 5), [(6, 5)]), (), ""))
    draft = memory.draft_summary(1, (5, 5))
    assert draft.global_obstacles == ((0, 1), (2, 1), (6, 5))
    written = StateSummary(1, (5, 5), (9, 9), ((6, 5),), (), (), (), (), author="model")
    memory.context.replace_with(written)
    memory.record_turn(TurnRecord(2, (5, 6), _window((5, 6), [(4, 6)]), (), ""))
    assert memory.view((5, 6)).known_blocked() == {(6, 5), (4, 6)}  # (1, 1)'s memory is too far to be retrieved
    assert memory.view((1, 1)).known_blocked() == {(6, 5), (4, 6), (2, 1), (0, 1)}
    assert memory.draft_summary(2, (5, 6)).global_obstacles == ((4, 6), (6, 5))


def test_a_recalled_plan_is_the_search_s_answer_and_not_shared() -> None:
    from satplanner.agent.knowledge import optimistic_astar
    from satplanner.agent.rule import _PlanCache

    cache = _PlanCache()
    blocked = frozenset({(3, 3), (3, 4), (4, 2)})
    first = cache.recall((1, 1), (7, 6), blocked, (10, 10))
    assert first == optimistic_astar((1, 1), (7, 6), blocked, (10, 10))
    assert first is not None
    first.clear()
    again = cache.recall((1, 1), (7, 6), blocked, (10, 10))
    assert again == optimistic_astar((1, 1), (7, 6), blocked, (10, 10)) and again
    assert cache.recall((1, 1), (7, 6), frozenset({(7, 6)}), (10, 10)) is None  # the goal is blocked


def test_entries_merged_when_read_equal_entries_merged_at_every_store() -> None:
    """An entry read between visits, or only at the end, holds what every window centred there showed."""
    rng = random.Random(5)
    db = LocalMemoryDB()
    eager: dict[tuple[int, int], tuple[int, int, int, set[tuple[int, int]], set[tuple[int, int]]]] = {}
    for turn in range(400):
        cell = (rng.randrange(6), rng.randrange(6))
        near = [(cell[0] + rng.randrange(-2, 3), cell[1] + rng.randrange(-2, 3)) for _ in range(5)]
        cells = tuple(dict.fromkeys([cell, *near]))
        states = tuple(rng.choice((FREE, BLOCKED, 0)) for _ in cells)
        db.store(turn // 2, ObservationWindow(cell, 1, "disc", cells, states))
        first, last, visits, free, blocked = eager.get(cell, (turn // 2, turn // 2, 0, set(), set()))
        visits += visits == 0 or last != turn // 2
        free |= {c for c, s in zip(cells, states, strict=True) if s == FREE}
        blocked |= {c for c, s in zip(cells, states, strict=True) if s == BLOCKED}
        eager[cell] = (first, turn // 2, visits, free, blocked)
        if rng.random() < 0.3:  # read some entries between visits
            entry = db.entry(cell)
            assert entry is not None and (entry.free, entry.blocked) == (free, blocked)
    for cell, (first, last, visits, free, blocked) in eager.items():
        entry = db.entries[cell]
        assert (entry.first_turn, entry.last_turn, entry.visits, entry.free, entry.blocked) == (
            first,
            last,
            visits,
            free,
            blocked,
        )
    assert db.entry((99, 99)) is None
