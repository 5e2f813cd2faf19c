"""The Memory module (paper, Section IV-B): when a summary is due, what a summary drafts, what a view shows and
its JSON form, the local memory database's bounds, and which turns look local memories up."""

from __future__ import annotations

import json

import pytest

from satplanner.agent import memory as memory_module
from satplanner.agent.memory import (
    ContextMemory,
    DecisionPoint,
    Hypothesis,
    LocalMemoryDB,
    Memory,
    MemoryView,
    ObstaclePattern,
    StateSummary,
    TurnRecord,
)
from satplanner.agent.obstacles import KnownObstacles
from satplanner.agent.window import ObservationWindow
from satplanner.sim.sensors import BLOCKED, FREE

Cell = tuple[int, int]


def window(center: Cell, blocked: list[Cell], free: tuple[Cell, ...] = ()) -> ObservationWindow:
    """A disc window: the robot's cell and ``free`` shown free, ``blocked`` shown blocked."""
    cells = (center, *free, *blocked)
    return ObservationWindow(center, 1, "disc", cells, (FREE,) * (1 + len(free)) + (BLOCKED,) * len(blocked))


def record(turn: int, center: Cell, blocked: list[Cell]) -> TurnRecord:
    return TurnRecord(turn, center, window(center, blocked), (), f"turn {turn}")


@pytest.mark.parametrize(("interval", "due_after"), [(0, None), (1, 1), (3, 3)])
def test_a_summary_is_due_every_interval_turns_and_never_with_interval_0(interval: int, due_after: int | None) -> None:
    context = ContextMemory(interval)
    due = []
    for turn in range(5):
        context.add(record(turn, (turn, 0), []))
        due.append(context.due())
    assert due == [due_after is not None and turn + 1 >= due_after for turn in range(5)]


def test_the_relevance_threshold_is_refused_outside_0_to_1_word_for_word() -> None:
    assert LocalMemoryDB(threshold=1.0).threshold == 1.0
    for bad in (0.0, -0.1, 1.0001, 2.0):
        with pytest.raises(ValueError, match=r"^relevance threshold must be in \(0, 1\]$"):
            LocalMemoryDB(threshold=bad)


def test_memory_retrieves_at_most_max_retrieved_entries() -> None:
    for most in (1, 3):
        memory = Memory((9, 9), max_retrieved=most)
        for turn, cell in enumerate([(4, 4), (5, 4), (4, 5), (3, 4), (4, 3)]):
            memory.record_turn(record(turn, cell, []))
        assert len(memory.view((4, 4)).retrieved) == most


def test_an_entry_keeps_the_turns_it_was_seen_in_and_counts_its_visits() -> None:
    memory = Memory((9, 9))
    for turn, cell in ((3, (1, 1)), (4, (2, 1)), (7, (1, 1)), (7, (1, 1))):  # turn 7 stored twice: one visit
        memory.record_turn(record(turn, cell, []))
    entry = memory.db.entry((1, 1))
    assert entry is not None and (entry.first_turn, entry.last_turn, entry.visits) == (3, 7, 2)


def test_the_draft_summary_holds_the_seven_fields() -> None:
    memory = Memory((9, 9))
    memory.record_position((1, 1))
    memory.record_turn(record(0, (1, 1), [(2, 1)]))
    memory.record_position((1, 2))
    memory.record_turn(record(1, (1, 2), [(0, 2), (2, 1)]))
    pattern = ObstaclePattern(((2, 1), (2, 2)), ((3, 3),), "a wall")
    memory.add_pattern(pattern)
    memory.add_pattern(ObstaclePattern(((2, 2), (2, 1)), (), "the same wall, explored again"))  # newer wins
    memory.add_hypothesis(Hypothesis(((5, 5),), "it may go on"))
    memory.add_decision_point(DecisionPoint(1, (1, 2), "side", "went east"))
    draft = memory.draft_summary(6, (1, 2))
    assert draft == StateSummary(
        turn=6,
        current_position=(1, 2),
        destination=(9, 9),
        global_obstacles=((0, 2), (2, 1)),
        path_history=((1, 1), (1, 2)),
        verified_patterns=(ObstaclePattern(((2, 2), (2, 1)), (), "the same wall, explored again"),),
        hypotheses=(Hypothesis(((5, 5),), "it may go on"),),
        key_decision_points=(DecisionPoint(1, (1, 2), "side", "went east"),),
        author="memory",
    )
    assert draft.pattern_cells() == {(2, 1), (2, 2)}


def test_a_view_and_its_summary_in_json() -> None:
    """The view's JSON form, for a reasoner of one's own that hands the memory to a model as data."""
    memory = Memory((9, 9), summary_interval=1)
    memory.record_position((1, 1))
    memory.record_turn(TurnRecord(0, (1, 1), window((1, 1), [(2, 1)]), ((1, 2),), "go south", ("blocked move",)))
    memory.add_pattern(ObstaclePattern(((2, 1),), ((3, 1),), "a post"))
    memory.add_hypothesis(Hypothesis(((2, 0),), "more posts north"))
    memory.add_decision_point(DecisionPoint(0, (1, 1), "window", "look wider"))
    memory.context.replace_with(memory.draft_summary(0, (1, 1)))
    memory.record_turn(TurnRecord(1, (1, 2), window((1, 2), [(0, 2)], ((1, 3),)), (), "wait"))
    view = memory.view((1, 2))
    summary = {
        "turn": 0, "author": "memory", "current_position": [1, 1], "destination": [9, 9],
        "global_obstacles": [[2, 1]], "path_history": [[1, 1]],
        "verified_patterns": [{"cells": [[2, 1]], "boundaries": [[3, 1]], "description": "a post"}],
        "hypotheses": [{"cells": [[2, 0]], "text": "more posts north"}],
        "key_decision_points": [{"turn": 0, "position": [1, 1], "kind": "window", "text": "look wider"}],
    }  # fmt: skip
    recent = {
        "turn": 1, "position": [1, 2], "window": view.recent[0].window.to_dict(), "moves": [], "rationale": "wait",
        "rejections": [],
    }  # fmt: skip
    entries = [
        {"relevance": 1.0, "cell": [1, 2], "first_turn": 1, "last_turn": 1, "visits": 1, "free": [[1, 2], [1, 3]],
         "blocked": [[0, 2]]},
        {"relevance": 0.5, "cell": [1, 1], "first_turn": 0, "last_turn": 0, "visits": 1, "free": [[1, 1]],
         "blocked": [[2, 1]]},
    ]  # fmt: skip
    assert view.to_dict() == {"summary": summary, "recent": [recent], "retrieved": entries}
    assert json.loads(json.dumps(view.to_dict())) == view.to_dict()
    first = TurnRecord(0, (1, 1), window((1, 1), [(2, 1)]), ((1, 2),), "go south", ("blocked move",))
    assert first.to_dict() == {
        "turn": 0, "position": [1, 1], "window": first.window.to_dict(), "moves": [[1, 2]], "rationale": "go south",
        "rejections": ["blocked move"],
    }  # fmt: skip
    assert MemoryView(None, (), ()).to_dict() == {"summary": None, "recent": [], "retrieved": []}
    assert view.retrieved[1].to_dict()["relevance"] == 0.5 and memory.view((5, 5)).retrieved == ()


def test_a_view_built_without_memory_s_set_computes_its_obstacles() -> None:
    """A view made by hand (a test, a reasoner of one's own) lists the summary's, the recent and retrieved cells."""
    memory = Memory((9, 9))
    memory.record_turn(record(0, (1, 1), [(2, 1)]))
    memory.record_turn(record(1, (4, 4), [(5, 4)]))
    summary = StateSummary(1, (4, 4), (9, 9), ((7, 7),), (), (), (), (), author="model")
    by_hand = MemoryView(summary, (record(2, (4, 5), [(3, 5)]),), memory.db.retrieve((1, 2)))
    assert by_hand.known is None
    assert by_hand.known_blocked() == frozenset({(7, 7), (3, 5), (2, 1)})
    assert isinstance(by_hand.known_blocked(), frozenset)
    assert MemoryView(None, (), ()).known_blocked() == frozenset()


def test_memory_s_views_carry_its_incremental_obstacle_set() -> None:
    memory = Memory((9, 9))
    memory.record_turn(record(0, (1, 1), [(2, 1)]))
    for retrieve in (True, False):
        view = memory.view((1, 1), retrieve)
        assert isinstance(view.known, KnownObstacles) and view.known_blocked() is view.known
        assert (view.retrieved == ()) is (not retrieve)
    memory.context.replace_with(StateSummary(0, (1, 1), (9, 9), (), (), (), (), (), author="model"))
    view = memory.view((1, 1), retrieve=False)
    assert isinstance(view.known, KnownObstacles) and view.known == {(2, 1)} and view.retrieved == ()


def test_local_memories_are_looked_up_only_for_a_reader_or_after_a_summary_that_dropped_obstacles(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``rule`` does not read local memories: while every summary is Memory's own draft, its turns never look them
    up; once a summary drops obstacles the memories still hold, every turn does, to put those back."""
    memory = Memory((9, 9), summary_interval=2)
    lookups: list[tuple[int, int]] = []
    retrieve = memory.db.retrieve
    monkeypatch.setattr(memory.db, "retrieve", lambda position: lookups.append(position) or retrieve(position))
    turn = 0
    for cell in [(1, 1), (2, 1), (3, 1), (4, 1), (5, 1)]:
        memory.record_turn(record(turn, cell, [(cell[0], 2)]))
        memory.view(cell, retrieve=False)
        if memory.context.due():
            memory.view(cell, retrieve=False)
            memory.context.replace_with(memory.draft_summary(turn, cell))
        turn += 1
    assert lookups == [] and memory.view((5, 1), retrieve=False).known == {(x, 2) for x in range(1, 6)}
    assert memory.view((5, 1)).retrieved and lookups == [(5, 1)]  # a reader looks them up
    memory.context.replace_with(StateSummary(turn, (5, 1), (9, 9), ((5, 2),), (), (), (), (), author="model"))
    view = memory.view((5, 1), retrieve=False)
    assert lookups == [(5, 1), (5, 1)] and view.retrieved == ()
    assert view.known == {(5, 2), (4, 2), (3, 2), (2, 2)}  # (1, 2)'s memory is 4 cells away: not retrieved


def test_a_retrieved_memory_s_relevance_is_written_to_four_places() -> None:
    memory = Memory((9, 9))
    memory.record_turn(record(0, (1, 1), []))
    (far,) = memory.view((3, 1)).retrieved  # two cells away: relevance 1/3
    assert far.relevance == pytest.approx(1 / 3) and far.to_dict()["relevance"] == 0.3333


def test_reading_an_entry_merges_only_the_windows_stored_since_it_was_last_read(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A cell the robot comes back to costs one merge per new window, not one per window it ever had."""
    made: list[int] = []
    entry_class = memory_module.LocalMemoryEntry

    def counted(*args: object) -> memory_module.LocalMemoryEntry:
        made.append(1)
        return entry_class(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(memory_module, "LocalMemoryEntry", counted)
    db = LocalMemoryDB()
    for turn in range(50):
        db.store(turn, window((1, 1), [(2, 1)] if turn % 2 else []))
        entry = db.entry((1, 1))
        assert entry is not None and entry.visits == turn + 1
    assert len(made) == 50
