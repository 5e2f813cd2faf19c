"""The Adaptive Observation Window (paper, Section IV-C): how each frontier trace ends, what a trace holds, the
window's requests, changes and statistics, and a plan's look-ahead at the map's edge.

The frontier's contour following is checked three ways: hand-made obstacles with the end each must find,
properties over every frontier window of a sample of random beliefs, and a digest of those windows' JSON form
(what the reasoner and the trace are shown), so that a change to any trace's cells, status, end or words fails.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from satplanner.agent.window import (
    BOTH,
    BOUND,
    BOUNDARY,
    DISC,
    EXPLORING,
    FRONTIER,
    NEGATIVE,
    POSITIVE,
    AdaptiveObservationWindow,
    ObservationWindow,
    WindowChange,
    WindowRequest,
    disc_window,
    frontier_window,
    with_lookahead,
)
from satplanner.sim.sensors import BLOCKED, FREE, UNKNOWN, BeliefMap
from satplanner.world.hexgrid import Offset, direction_between, distance, neighbor

W, H = 14, 12


def belief_of(blocked: set[Offset], unknown: set[Offset] = frozenset(), width: int = W, height: int = H) -> BeliefMap:
    """A belief that knows every cell: ``blocked`` blocked, ``unknown`` unseen, the rest free."""
    belief = BeliefMap(width, height)
    belief.state[:] = FREE
    for x, y in blocked:
        belief.state[y, x] = BLOCKED
    for x, y in unknown:
        belief.state[y, x] = UNKNOWN
    return belief


def random_belief(seed: int) -> BeliefMap:
    rng = np.random.default_rng(seed)
    belief = BeliefMap(W, H)
    p_block, p_unknown = rng.uniform(0.15, 0.55), rng.uniform(0.0, 0.2)
    r = rng.random((H, W))
    belief.state[:] = np.where(r < p_block, BLOCKED, np.where(r < p_block + p_unknown, UNKNOWN, FREE))
    return belief


def frontier_windows() -> list[tuple[BeliefMap, Offset, int, Offset, str, ObservationWindow]]:
    """Every frontier window of 8 random beliefs: each free robot cell, each blocked or off-map neighbour, sizes
    1, 3 and 6, each side (15,831 windows)."""
    out = []
    for seed in range(8):
        belief = random_belief(seed)
        for y in range(H):
            for x in range(W):
                if belief.state[y, x] != FREE:
                    continue
                for d in range(6):
                    contact = neighbor((x, y), d)
                    if 0 <= contact[0] < W and 0 <= contact[1] < H and belief.state[contact[1], contact[0]] != BLOCKED:
                        continue
                    for size in (1, 3, 6):
                        for side in (BOTH, POSITIVE, NEGATIVE):
                            window = frontier_window(belief, (x, y), size, contact, side)
                            out.append((belief, (x, y), size, contact, side, window))
    return out


def test_the_frontier_windows_of_random_beliefs() -> None:
    """Properties of every trace, every way a trace ends, and the windows' pinned JSON form (one test: the sample
    is built inside it, so that a mutation tool sees which code the test runs)."""
    sample = frontier_windows()
    check_traces(sample)
    check_ends(sample)
    digest = hashlib.sha256()
    for *_, window in sample:
        digest.update(json.dumps(window.to_dict()).encode())
    assert len(sample) == 15831 and digest.hexdigest()[:16] == "bb82811d53a5da19"


def check_ends(sample: list[tuple[BeliefMap, Offset, int, Offset, str, ObservationWindow]]) -> None:
    """The sample ends traces in every way a trace ends."""
    notes = {(t.status, t.note) for *_, w in sample if w.frontier for t in w.frontier.traces}
    unseen = {(s, n) for s, n in notes if n.startswith("cell (") and n.endswith(") not seen by the sensors")}
    wrapped = {(s, n) for s, n in notes if n.startswith("round the obstacle's end; cell (")}
    assert notes - unseen - wrapped == {
        (EXPLORING, "window edge"),
        (BOUNDARY, "round the obstacle's end"),
        (BOUND, "closed contour"),
        (BOUND, "no free neighbour: enclosed"),
    }
    assert {s for s, _ in unseen} == {BOUND} and {s for s, _ in wrapped} == {BOUNDARY}


def check_traces(sample: list[tuple[BeliefMap, Offset, int, Offset, str, ObservationWindow]]) -> None:
    """Every trace walks free cells along its obstacle inside the window; the window shows what the sensors know."""
    for belief, center, size, contact, side, window in sample:
        assert window.mode == FRONTIER and window.size == size and window.center == center
        frontier = window.frontier
        assert frontier is not None and frontier.contact == contact and frontier.obstacle[0] == contact
        assert [t.direction for t in frontier.traces] == ([POSITIVE, NEGATIVE] if side == BOTH else [side])
        for t in frontier.traces:
            assert frontier.trace(t.direction) is t
            previous = center
            for cell in t.cells:
                assert belief.get(cell) == FREE and 0 < distance(center, cell) <= size
                assert window.state(cell) == FREE
                # the next cell along, or the walk went through the robot's own cell (not listed)
                assert direction_between(previous, cell) is not None or distance(center, cell) == 1
                previous = cell
            assert (t.boundary is not None) is (t.status == BOUNDARY)
            assert t.boundary is None or t.boundary == t.cells[-1]
        assert all(belief.get(c) == BLOCKED for c in frontier.obstacle)
        assert frontier.done is all(t.status != EXPLORING for t in frontier.traces)
        shown = dict(zip(window.cells, window.states, strict=True))
        assert all(shown[c] == belief.get(c) for c in window.cells)  # exactly what the sensors know
    assert sample[0][-1].frontier.trace("sideways") is None


def test_a_short_wall_is_traced_round_both_ends_and_a_long_one_to_the_window_s_edge() -> None:
    short = belief_of({(6, 5), (7, 5), (8, 5)})
    window = frontier_window(short, (7, 6), 4, (7, 5))
    ends = {t.direction: (t.status, t.boundary, t.note) for t in window.frontier.traces}
    assert ends == {
        POSITIVE: (BOUNDARY, (7, 4), "round the obstacle's end"),  # west, round (6, 5), then east above the wall
        NEGATIVE: (BOUNDARY, (8, 4), "round the obstacle's end"),
    }
    assert [t.cells for t in window.frontier.traces] == [
        ((6, 6), (5, 5), (6, 4), (7, 4)),
        ((8, 6), (9, 6), (9, 5), (9, 4), (8, 4)),
    ]
    long = belief_of({(x, 5) for x in range(W)})
    traces = frontier_window(long, (7, 6), 2, (7, 5)).frontier.traces
    assert [(t.status, t.note, len(t.cells)) for t in traces] == [(EXPLORING, "window edge", 2)] * 2
    assert [t.cells for t in traces] == [((6, 6), (5, 6)), ((8, 6), (9, 6))]


def test_an_unseen_cell_stops_a_trace_and_an_enclosed_robot_has_nowhere_to_go() -> None:
    blocked = {(x, 5) for x in range(W)}
    window = frontier_window(belief_of(blocked, {(9, 6)}), (7, 6), 4, (7, 5), NEGATIVE)
    (trace,) = window.frontier.traces
    assert (trace.status, trace.cells, trace.note) == (BOUND, ((8, 6),), "cell (9, 6) not seen by the sensors")
    assert window.state((9, 6)) == UNKNOWN  # the cell that stopped it is shown
    ring = {neighbor((7, 6), d) for d in range(6)}
    (trace,) = frontier_window(belief_of(ring), (7, 6), 3, (8, 6), NEGATIVE).frontier.traces
    assert (trace.status, trace.cells, trace.note) == (BOUND, (), "no free neighbour: enclosed")


def test_the_map_s_edge_is_an_obstacle_a_frontier_can_follow() -> None:
    for center, contact in (((W - 1, 5), (W, 5)), ((4, H - 1), (4, H)), ((0, 4), (-1, 4)), ((4, 0), (4, -1))):
        window = frontier_window(belief_of(set()), center, 2, contact)
        assert window.mode == FRONTIER and window.frontier.contact == contact
        assert all(t.cells and t.status == EXPLORING for t in window.frontier.traces), center
        assert contact not in window.cells  # off the map: followed, never shown


def test_a_frontier_request_not_at_a_blocked_neighbour_is_the_small_disc() -> None:
    belief = belief_of({(9, 9)})
    for contact in ((8, 6), (9, 9)):  # free; blocked but not a neighbour
        window = frontier_window(belief, (7, 6), 3, contact)
        assert (window.mode, window.size, window.frontier) == (DISC, 1, None) and len(window) == 7


def test_a_frontier_s_json_form() -> None:
    window = frontier_window(belief_of({(6, 5), (7, 5), (8, 5)}), (7, 6), 4, (7, 5), NEGATIVE)
    assert window.to_dict()["frontier"] == {
        "contact": [7, 5],
        "obstacle": [[7, 5], [8, 5]],
        "traces": [
            {"direction": "negative", "cells": [[8, 6], [9, 6], [9, 5], [9, 4], [8, 4]], "status": "boundary",
             "boundary": [8, 4], "note": "round the obstacle's end"},
        ],
    }  # fmt: skip


def test_the_aow_starts_with_the_open_space_disc_and_refuses_a_largest_size_below_1() -> None:
    aow = AdaptiveObservationWindow(3)
    assert aow.request == WindowRequest(1, DISC, reason="start: open-space window") and not aow.look_past_unseen
    assert aow.stats() == {"turns": 0, "mean_size": 0.0, "max_size": 0, "frontier_turns": 0, "changes": 0,
                           "cells_shown": 0}  # fmt: skip
    for bad in (0, -2):
        with pytest.raises(ValueError, match=r"^the largest window size must be at least 1$"):
            AdaptiveObservationWindow(bad)


def test_a_request_is_clamped_keeping_all_else_and_each_change_is_recorded() -> None:
    aow = AdaptiveObservationWindow(4)
    plan = ((8, 6), (9, 6))
    clamped = aow.apply(2, WindowRequest(9, FRONTIER, (7, 5), NEGATIVE, "wall ahead", plan))
    assert clamped == WindowRequest(4, FRONTIER, (7, 5), NEGATIVE, "wall ahead", plan)
    assert aow.apply(3, WindowRequest(0, DISC, reason="open")) == WindowRequest(1, DISC, reason="open")
    assert aow.apply(4, WindowRequest(2, "sideways", reason="?")).mode == DISC  # an unknown mode: the disc
    assert aow.apply(5, WindowRequest(3, FRONTIER, None, reason="no contact")) == WindowRequest(
        3, DISC, None, reason="no contact"
    )
    assert aow.apply(6, WindowRequest(3, DISC, reason="same")).reason == "same"  # same size and mode: no change
    assert aow.changes == [
        WindowChange(2, 1, 4, DISC, FRONTIER, "wall ahead"),
        WindowChange(3, 4, 1, FRONTIER, DISC, "open"),
        WindowChange(4, 1, 2, DISC, DISC, "?"),
        WindowChange(5, 2, 3, DISC, DISC, "no contact"),
    ]
    assert aow.changes[0].to_dict() == {"turn": 2, "from": ["disc", 1], "to": ["frontier", 4], "reason": "wall ahead"}


def test_the_aow_builds_the_requested_side_and_keeps_the_books() -> None:
    belief = belief_of({(6, 5), (7, 5), (8, 5)})
    aow = AdaptiveObservationWindow(4)
    first = aow.build(belief, (7, 6))
    aow.apply(0, WindowRequest(4, FRONTIER, (7, 5), POSITIVE, "wall"))
    second = aow.build(belief, (7, 6))
    assert [t.direction for t in second.frontier.traces] == [POSITIVE]
    aow.apply(1, WindowRequest(2, DISC, None, reason="wide"))
    third = aow.build(belief, (7, 6))
    assert (first.mode, second.mode, third.mode) == (DISC, FRONTIER, DISC) and aow.modes == [DISC, FRONTIER, DISC]
    assert aow.sizes == [1, 4, 2] and aow.shown == set(first.cells) | set(second.cells) | set(third.cells)
    assert aow.stats() == {"turns": 3, "mean_size": pytest.approx(7 / 3), "max_size": 4, "frontier_turns": 1,
                           "changes": 2, "cells_shown": len(aow.shown)}  # fmt: skip
    aow.apply(2, WindowRequest(2, DISC, (7, 5), reason="a contact but a disc"))
    assert aow.build(belief, (7, 6)).mode == DISC


def test_a_look_ahead_stops_at_the_map_s_edge_and_keeps_the_window_s_mode() -> None:
    belief = belief_of(set(), width=6, height=5)
    for plan, shown in (
        (((4, 2), (5, 2), (6, 2), (7, 2)), ((4, 2), (5, 2))),
        (((3, 3), (3, 4), (3, 5)), ((3, 3), (3, 4))),
    ):
        start = (3, 2)
        window = with_lookahead(disc_window(belief, start, 1), belief, plan)
        assert window.lookahead == shown and window.plan == plan and window.mode == DISC
    frontier = frontier_window(belief_of({(x, 5) for x in range(W)}), (7, 6), 2, (7, 5))
    looked = with_lookahead(frontier, belief_of({(x, 5) for x in range(W)}), ((7, 7), (7, 8)))
    assert (looked.mode, looked.frontier, looked.lookahead) == (FRONTIER, frontier.frontier, ((7, 7), (7, 8)))
    assert looked.state((7, 8)) == FREE and looked.state((7, 9)) is None


def test_an_observation_window_needs_one_state_per_cell() -> None:
    with pytest.raises(ValueError, match=r"^an observation window needs one state per cell$"):
        ObservationWindow((0, 0), 1, DISC, ((0, 0), (1, 0)), (FREE,))


def test_a_window_lists_its_cells_by_state_and_indexes_them_once() -> None:
    """Agents ask a window for its blocked cells and a cell's state many times a turn: each is built on first ask."""
    window = disc_window(belief_of({(8, 6)}, {(6, 6)}), (7, 6), 1)
    assert window.cells_in(BLOCKED) == ((8, 6),) and window.cells_in(UNKNOWN) == ((6, 6),)
    assert window.cells_in(FREE) is window.cells_in(FREE) and window.cells_in(BLOCKED) is window.cells_in(BLOCKED)
    assert window._index() is window._index() and window.state((8, 6)) == BLOCKED and window.state((0, 0)) is None
