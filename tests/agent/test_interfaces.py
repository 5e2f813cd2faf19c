"""The agent's plain-data interfaces: windows, memory and the reasoner registry."""

from __future__ import annotations

import numpy as np
import pytest

from satplanner.agent.knowledge import WALL_REACH, optimistic_astar, wall_continuations, weighted_optimistic_astar
from satplanner.agent.memory import Memory, TurnRecord
from satplanner.agent.reasoner import Decision, make_reasoner
from satplanner.agent.window import (
    BOUND,
    BOUNDARY,
    DISC,
    FRONTIER,
    NEGATIVE,
    POSITIVE,
    AdaptiveObservationWindow,
    WindowRequest,
    disc_window,
    frontier_window,
    with_lookahead,
)
from satplanner.errors import InputError
from satplanner.sim.sensors import BLOCKED, FREE, UNKNOWN, BeliefMap, Lidar
from satplanner.world.hexmap import HexMap


def wall_world(width: int = 21, height: int = 15, row: int = 7, x0: int = 5, x1: int = 15) -> HexMap:
    """An open map crossed by a straight wall on ``row`` from column ``x0`` to ``x1`` inclusive."""
    grid = np.zeros((height, width), dtype=bool)
    grid[row, x0 : x1 + 1] = True
    return HexMap(grid)


def scanned(hexmap: HexMap, positions: list[tuple[int, int]], rng: int = 6) -> BeliefMap:
    belief = BeliefMap(hexmap.width, hexmap.height)
    for p in positions:
        belief.update(Lidar(rng).scan(hexmap, p))
    return belief


def test_disc_window_size_one_is_the_cell_and_its_six_neighbours() -> None:
    belief = scanned(wall_world(), [(10, 10)])
    window = disc_window(belief, (10, 10), 1)
    assert len(window) == 7 and window.cells[0] == (10, 10)
    assert len(disc_window(belief, (10, 10), 2)) == 19
    corner = disc_window(belief, (0, 0), 1)
    assert len(corner) == 3  # off-map cells are not shown


def test_window_content_is_the_belief() -> None:
    hexmap = wall_world()
    belief = scanned(hexmap, [(10, 8)])
    window = disc_window(belief, (10, 8), 1)
    assert window.state((10, 7)) == BLOCKED and window.state((11, 8)) == FREE
    assert window.state((0, 0)) is None


def test_frontier_window_follows_the_wall_both_ways_and_finds_its_ends() -> None:
    hexmap = wall_world(x0=7, x1=13)
    approach = [(10, 14), (10, 12), (10, 10), (10, 9), (10, 8)]
    belief = scanned(hexmap, approach)
    sizes = []
    for size in range(2, 7):
        window = frontier_window(belief, (10, 8), size, (10, 7))
        assert window.mode == FRONTIER and window.frontier is not None
        sizes.append(len(window))
        if window.frontier.done:
            break
    assert sizes == sorted(sizes)
    frontier = window.frontier
    assert frontier is not None and frontier.done
    pos, neg = frontier.trace(POSITIVE), frontier.trace(NEGATIVE)
    assert pos is not None and neg is not None
    # Each trace follows the wall past its end; the wall's far side, which the LiDAR has not seen, stops it there.
    assert pos.status == BOUND and neg.status == BOUND and "not seen" in pos.note
    assert pos.cells[-1][0] < 7 and neg.cells[-1][0] > 13  # west of the west end (x = 7), east of the east one
    assert set(frontier.obstacle) <= {(x, 7) for x in range(7, 14)}
    # Only cells the sensors know are traced; the window never shows a cell twice.
    assert len(set(window.cells)) == len(window.cells)


def test_frontier_trace_ends_where_the_contour_turns_round_the_wall_not_where_the_goal_line_clears() -> None:
    # The whole map is known: the trace follows the wall to its tip and wraps round it (a 180° turn).
    hexmap = wall_world(x0=7, x1=13)
    belief = scanned(hexmap, [(10, 8), (10, 4), (4, 7), (16, 7), (10, 12)])
    window = frontier_window(belief, (10, 8), 6, (10, 7))
    assert window.frontier is not None
    pos, neg = window.frontier.trace(POSITIVE), window.frontier.trace(NEGATIVE)
    assert pos is not None and neg is not None
    assert pos.status == BOUNDARY and pos.boundary is not None and pos.boundary[1] < 7  # round the west tip
    assert neg.status == BOUNDARY and neg.boundary is not None and neg.boundary[1] < 7  # round the east tip
    assert len(pos.cells) >= 4 and len(neg.cells) >= 4  # not one cell from the robot


def test_lookahead_shows_the_plan_up_to_its_first_blocked_cell() -> None:
    belief = scanned(wall_world(), [(10, 10)])
    plan = ((10, 9), (10, 8), (10, 7), (10, 6), (10, 5))  # straight north, into the wall on row 7
    window = with_lookahead(disc_window(belief, (10, 10), 1), belief, plan)
    assert window.plan == plan and window.lookahead == plan[:3]  # stops at the wall: the plan is void beyond
    assert window.state((10, 7)) == BLOCKED and window.state((10, 6)) is None  # nothing past it is shown
    assert len(window) == 7 + 2  # the six neighbours and the robot, (10, 9) already among them


def test_lookahead_stops_at_the_first_cell_the_sensors_have_not_seen() -> None:
    belief = scanned(wall_world(row=0, x0=0, x1=0), [(10, 10)], rng=2)
    plan = tuple((10, y) for y in range(9, 4, -1))
    window = with_lookahead(disc_window(belief, (10, 10), 1), belief, plan)
    assert window.lookahead == plan[:3] and window.state(plan[2]) == UNKNOWN  # range 2: (10, 7) never seen


def test_lookahead_past_unseen_cells_shows_them_unseen_and_stops_only_at_a_blocked_one() -> None:
    belief = scanned(wall_world(row=6, x0=0, x1=20), [(10, 10)], rng=2)  # (10, 7) and beyond never seen
    belief.mark_blocked((10, 6))  # a wall cell seen beyond the unseen ones (as from another standpoint)
    plan = tuple((10, y) for y in range(9, 2, -1))
    window = with_lookahead(disc_window(belief, (10, 10), 1), belief, plan, past_unseen=True)
    assert window.lookahead == plan[:4]  # through the unseen (10, 7) on to the wall the LiDAR saw at (10, 6)
    assert window.state((10, 7)) == UNKNOWN and window.state((10, 6)) == BLOCKED and window.state((10, 5)) is None


def test_a_look_that_voided_a_plan_stays_shown_while_the_robot_stands_and_is_dropped_when_it_moves() -> None:
    belief = scanned(wall_world(), [(10, 10)])
    aow = AdaptiveObservationWindow(max_size=4)
    north = ((10, 9), (10, 8), (10, 7), (10, 6))  # into the wall at (10, 7)
    aow.apply(0, WindowRequest(1, DISC, reason="look", plan=north))
    assert aow.build(belief, (10, 10)).lookahead[-1] == (10, 7)
    aow.apply(1, WindowRequest(1, DISC, reason="look", plan=((11, 10), (12, 10))))  # the next plan, same cell
    again = aow.build(belief, (10, 10))
    assert again.state((10, 7)) == BLOCKED  # the find is still shown: a reasoner without Memory cannot loop back
    aow.apply(2, WindowRequest(1, DISC, reason="moved"))
    assert aow.build(belief, (11, 10)).state((10, 7)) is None  # from a new cell, windows are as before


def test_frontier_request_on_a_free_cell_falls_back_to_the_small_disc() -> None:
    belief = scanned(wall_world(), [(10, 10)])
    window = frontier_window(belief, (10, 10), 3, (11, 10))
    assert window.mode == DISC and len(window) == 7


def test_aow_records_changes_with_reasons_and_clamps() -> None:
    aow = AdaptiveObservationWindow(max_size=4)
    aow.apply(3, WindowRequest(9, FRONTIER, (1, 1), reason="wall ahead"))
    assert aow.request.size == 4
    aow.apply(4, WindowRequest(4, FRONTIER, (1, 1), reason="still exploring"))
    aow.apply(5, WindowRequest(1, DISC, reason="past the wall"))
    assert [(c.turn, c.new_size, c.reason) for c in aow.changes] == [(3, 4, "wall ahead"), (5, 1, "past the wall")]


SUMMARY_KEYS = ("current_position", "destination", "global_obstacles", "path_history", "verified_patterns",
                "hypotheses", "key_decision_points")  # fmt: skip


def test_memory_summary_has_the_seven_fields_and_replaces_older_turns() -> None:
    hexmap = wall_world()
    memory = Memory(destination=(10, 2), summary_interval=3)
    pos = (10, 10)
    for turn in range(3):
        belief = scanned(hexmap, [pos])
        window = disc_window(belief, pos, 1)
        memory.record_position(pos)
        memory.record_turn(TurnRecord(turn, pos, window, ((10, 9),), "toward the goal"))
        pos = (10, 9)
    assert memory.context.due()
    draft = memory.draft_summary(2, pos)
    memory.context.replace_with(draft)
    assert memory.view(pos).recent == ()
    d = draft.to_dict()
    fields = {k: d[k] for k in SUMMARY_KEYS}
    assert fields == {
        "current_position": [10, 9],
        "destination": [10, 2],
        "global_obstacles": [],  # the wall (row 7) was never inside a size-1 window
        "path_history": [[10, 10], [10, 9], [10, 9]],
        "verified_patterns": [],
        "hypotheses": [],
        "key_decision_points": [],
    }
    assert memory.view(pos).known_blocked() == set(draft.global_obstacles)
    memory.record_turn(TurnRecord(3, (10, 8), disc_window(scanned(hexmap, [(10, 8)]), (10, 8), 1), (), "wall"))
    later = memory.draft_summary(3, (10, 8)).to_dict()
    assert later["global_obstacles"] == sorted([list(c) for c in disc_window(scanned(hexmap, [(10, 8)]), (10, 8), 1)
                                               .cells_in(BLOCKED)])  # fmt: skip
    assert later["global_obstacles"] and all(c[1] == 7 for c in later["global_obstacles"])


def test_local_memory_retrieval_is_thresholded_by_distance() -> None:
    hexmap = wall_world()
    memory = Memory(destination=(10, 2), threshold=0.5)  # distance <= 1
    for turn, pos in enumerate([(3, 3), (10, 10), (11, 10)]):
        memory.record_turn(TurnRecord(turn, pos, disc_window(scanned(hexmap, [pos]), pos, 1), (), ""))
    cells = [r.entry.cell for r in memory.view((10, 10)).retrieved]
    assert cells == [(10, 10), (11, 10)]


def test_unknown_reasoner_is_an_input_error() -> None:
    with pytest.raises(InputError, match="unknown reasoner"):
        make_reasoner("no-such-reasoner")
    assert Decision((), WindowRequest(1), "wait").to_dict()["moves"] == []


def test_weighted_optimistic_path_matches_the_unit_search_and_avoids_costly_cells_when_it_pays() -> None:
    blocked = {(5, y) for y in range(2, 12)}
    unit = optimistic_astar((2, 7), (9, 7), blocked, (15, 15))
    same = weighted_optimistic_astar((2, 7), (9, 7), blocked, {}, (15, 15))
    assert unit is not None and same is not None and len(same) == len(unit)
    shadow = {c for c in unit if c not in {(2, 7), (9, 7)}}  # every cell of the unit-cost way is shown unseen
    around = weighted_optimistic_astar((2, 7), (9, 7), blocked, dict.fromkeys(shadow, 1.5), (15, 15))
    assert around is not None and around[0] == (2, 7) and around[-1] == (9, 7)
    assert not shadow.intersection(around) and all(c not in blocked for c in around)
    cheap = weighted_optimistic_astar((2, 7), (9, 7), blocked, dict.fromkeys(shadow, 1.01), (15, 15))
    assert cheap is not None and len(cheap) == len(unit)  # a small price only breaks ties: never a longer way
    assert weighted_optimistic_astar((0, 0), (9, 7), blocked | {(1, 0), (0, 1)}, {}, (15, 15)) is None


def test_wall_continuations_extend_a_shown_wall_and_its_shadow_up_to_a_shown_free_cell() -> None:
    wall = {(10, 4), (11, 4)}  # two cells of a row: the row goes on both ways
    ahead = wall_continuations(wall, frozenset(), (30, 30))
    assert {(12 + k, 4) for k in range(WALL_REACH)} <= ahead and {(9 - k, 4) for k in range(WALL_REACH)} <= ahead
    assert (12 + WALL_REACH, 4) not in ahead and not wall & ahead
    stopped = wall_continuations(wall, frozenset({(14, 4)}), (30, 30))
    assert (13, 4) in stopped and (14, 4) not in stopped and (15, 4) not in stopped
    tip = wall_continuations({(5, 4)}, frozenset({(5, 3)}), (30, 30))  # seen from above: it goes on downwards
    assert (5, 5) in tip and (5, 4 + WALL_REACH) in tip and (5, 3) not in tip
    assert wall_continuations({(5, 4)}, frozenset(), (30, 30)) == set()  # a lone cell predicts nothing
    assert all(0 <= x < 8 and 0 <= y < 8 for x, y in wall_continuations({(6, 4), (7, 4)}, frozenset(), (8, 8)))
    assert wall_continuations(wall, frozenset(), (30, 30), reach=2) == {(12, 4), (13, 4), (9, 4), (8, 4)}
