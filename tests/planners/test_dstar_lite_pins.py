"""D* Lite's figures after repairs, pinned through the planner's interface, for the compiled search and the reference.

The regression tests (``test_dstar_lite.py``) check every plan against an oracle, which says nothing about how
much the search expanded to find it: Table I's search space. These pin the expansions, the queue insertions, the
repairs and the exact path (the E-first tie order) on maps where the robot replans many times, as the plain-Python
search (``reference=true``) made them before the search was compiled; both must keep making them. They also drive
the planner through executors that push back: a LiDAR that misses an obstacle the robot then bumps into, and a goal
that sends the robot back to the start until its default budget runs out.
"""

from __future__ import annotations

import gc
import hashlib
from typing import Any

import numpy as np
import pytest

from satplanner.failure import FailureKind
from satplanner.planners import Problem, make_planner
from satplanner.planners.base import PlanResult
from satplanner.planners.dstar_lite import DStarLite, navigate
from satplanner.planners.dstar_lite_reference import ReferenceDStarLite
from satplanner.sim.executor import Executor, MoveReport, MoveStatus, NavigationProblem
from satplanner.sim.grid import GridExecutor, on_grid
from satplanner.sim.sensors import UNKNOWN, Scan
from satplanner.world.dataset import GeneratorConfig, generate_map, sample_pairs
from satplanner.world.graphsearch import best_first
from satplanner.world.hardmaps import HARD_MAPS
from satplanner.world.hexgrid import Offset, distance
from satplanner.world.hexmap import HexMap
from satplanner.world.pathcheck import path_problem

SEARCHES = [pytest.param({}, id="compiled"), pytest.param({"reference": True}, id="reference")]

PINNED = {
    # map: (moves, search space, queue insertions, repairs, observed cells, sha256 of the path's repr, first 16)
    "far_gap_wall": (59, 796, 1899, 23, 480, "50467b6faa3e530f"),
    "u_trap": (51, 475, 979, 13, 348, "363385130c35edea"),
    "spiral": (155, 990, 1878, 126, 373, "17107ca3575c21eb"),
}


def figures(result: PlanResult) -> tuple[Any, ...]:
    details = result.details
    path_digest = hashlib.sha256(repr(result.path).encode()).hexdigest()[:16]
    return (
        result.path_length,
        result.search_space,
        result.nodes_generated,
        details["repairs"],
        details["observed_cells"],
        path_digest,
    )


@pytest.mark.parametrize("options", SEARCHES)
@pytest.mark.parametrize("name", sorted(PINNED))
def test_the_search_space_after_repairs_is_pinned(name: str, options: dict[str, Any]) -> None:
    mp = HARD_MAPS[name]()
    result = make_planner("dstar-lite", **options).plan(Problem(mp.hexmap, mp.start, mp.goal))
    assert result.success and figures(result) == PINNED[name]


SMALL = GeneratorConfig(width=20, height=20, walls=3, l_shapes=2, u_shapes=2, clusters=2, min_distance=6)


@pytest.mark.parametrize("options", SEARCHES)
def test_the_decisions_on_thirty_random_maps_are_pinned(options: dict[str, Any]) -> None:
    """One digest over each trial's outcome, path, expansions, insertions, repairs and failure reason."""
    planner, digest = make_planner("dstar-lite", **options), hashlib.sha256()
    for seed in range(30):
        rng = np.random.default_rng((78, seed))
        hexmap = generate_map(rng, SMALL)
        ((start, goal, _),) = sample_pairs(rng, hexmap, 1, SMALL)
        r = planner.plan(Problem(hexmap, start, goal))
        digest.update(
            repr(
                (r.success, r.path, r.search_space, r.nodes_generated, r.details["repairs"], r.failure_reason)
            ).encode()
        )
    assert digest.hexdigest() == "dc520b91d623241587cd4ba1aed3e23d540f34b34515f50968d7eccbf7bcf175"


@pytest.mark.parametrize("options", SEARCHES)
def test_equally_short_ways_are_broken_east_first(options: dict[str, Any]) -> None:
    """Due south on an open map, every next-move tie goes to the first direction in E, NE, NW, W, SW, SE order."""
    m = HexMap(np.zeros((15, 15), dtype=bool))
    result = make_planner("dstar-lite", **options).plan(Problem(m, (7, 1), (7, 13)))
    assert result.path == [
        (7, 1), (7, 2), (6, 3), (6, 4), (5, 5), (5, 6), (4, 7), (5, 8), (5, 9), (6, 10), (6, 11), (7, 12), (7, 13),
    ]  # fmt: skip


def glass_corridor() -> tuple[HexMap, HexMap, Offset, Offset, Offset]:
    """A corridor with a glass cell on its straight line: (the world, what the LiDAR sees, start, goal, the glass)."""
    seen = np.ones((7, 12), dtype=bool)
    seen[2:5, :] = False
    world = seen.copy()
    world[3, 5] = True
    return HexMap(world), HexMap(seen), (0, 3), (11, 3), (5, 3)


@pytest.mark.parametrize("options", SEARCHES)
def test_an_obstacle_the_lidar_missed_is_learnt_when_the_robot_bumps_into_it(options: dict[str, Any]) -> None:
    world, seen, start, goal, glass = glass_corridor()
    executor = GridExecutor(world, 6, seen=seen)
    result = make_planner("dstar-lite", **options).drive(executor, NavigationProblem(start, goal, (12, 7)))
    assert result.success and path_problem(world, result.path, start, goal) is None and glass not in result.path
    assert executor.collisions == 1 and (result.details["repairs"], result.search_space) == (11, 27)
    assert result.path == [(0, 3), (1, 3), (2, 3), (3, 3), (4, 3), *[(x, 2) for x in range(5, 12)], (11, 3)]
    assert result.path_length == distance(start, goal) + 1  # from the bump, one step aside round the glass


class GoalPushesBack(Executor):
    """A grid robot that, asked onto the goal, lands back on the start instead (an off-target arrival)."""

    def __init__(self, hexmap: HexMap, goal: Offset) -> None:
        self.grid, self.goal, self.lidar_range = GridExecutor(hexmap, 6), goal, 6

    def start(self, start: Offset) -> None:
        self.home = start
        self.grid.start(start)

    @property
    def position(self) -> Offset:
        return self.grid.position

    def observe(self) -> Scan:
        return self.grid.observe()

    def move(self, target: Offset) -> MoveReport:
        if target != self.goal:
            return self.grid.move(target)
        self.grid.start(self.home)
        return MoveReport(target, MoveStatus.OFF_TARGET, self.home, "pushed back")


def test_the_default_budget_is_four_moves_per_map_cell() -> None:
    hexmap = HexMap(np.zeros((5, 6), dtype=bool))
    start, goal = (0, 2), (4, 2)
    result = make_planner("dstar-lite").drive(GoalPushesBack(hexmap, goal), NavigationProblem(start, goal, (6, 5)))
    assert not result.success and result.failure_reason == "budget: 120 moves without reaching the goal"
    assert result.details["moves"] == 4 * 6 * 5


@pytest.mark.parametrize("first", range(6))
def test_both_searches_break_ties_alike_from_every_first_direction(first: int) -> None:
    m = HexMap(np.zeros((15, 15), dtype=bool))
    problem = Problem(m, (7, 1), (7, 13))
    paths = [
        make_planner("dstar-lite", first_direction=first, **options).plan(problem).path
        for options in ({}, {"reference": True})
    ]
    assert paths[0] == paths[1]


def test_both_searches_plan_the_same_path_on_a_known_map() -> None:
    """The path each search reads off its goal distances once the whole map is known: one of the shortest."""
    mp = HARD_MAPS["far_gap_wall"]()
    w, h = mp.hexmap.width, mp.hexmap.height
    ys, xs = np.nonzero(mp.hexmap.blocked)
    blocked = [int(y) * w + int(x) for x, y in zip(xs, ys, strict=True)]
    plans = []
    for search_type in (DStarLite, ReferenceDStarLite):
        search = search_type(w, h, mp.start, mp.goal, 0)
        search.block(blocked)
        search.compute_shortest_path()
        plans.append(search.planned_path())
    assert plans[0] is not None and plans[0] == plans[1]
    assert len(plans[0]) == len(best_first(mp.hexmap, mp.start, mp.goal, None).path)


EAST_THEN_NORTH_EAST = [
    (2, 7), (3, 7), (4, 7), (5, 7), (6, 7), (7, 7), (8, 7), (9, 7), (10, 7), (11, 6), (11, 5), (12, 4), (12, 3),
]  # fmt: skip
"""From (2, 7) to (12, 3) on the open 15 x 15 map, ties broken E first: east as long as it stays shortest, then NE
(NE first, ``first_direction=1``, takes another way)."""


def test_the_east_first_way_north_east_is_pinned() -> None:
    m = HexMap(np.zeros((15, 15), dtype=bool))
    paths = [make_planner("dstar-lite", first_direction=d).plan(Problem(m, (2, 7), (12, 3))).path for d in (0, 1)]
    assert paths[0] == EAST_THEN_NORTH_EAST != paths[1]


@pytest.mark.parametrize("search_type", [DStarLite, ReferenceDStarLite])
def test_a_search_built_without_a_first_direction_breaks_ties_east_first(search_type: type) -> None:
    search = search_type(15, 15, (2, 7), (12, 3))
    search.compute_shortest_path()
    assert [(u % 15, u // 15) for u in search.planned_path()] == EAST_THEN_NORTH_EAST


def test_navigate_without_a_first_direction_breaks_ties_east_first() -> None:
    nav = navigate(*on_grid(HexMap(np.zeros((15, 15), dtype=bool)), (2, 7), (12, 3), 6), max_steps=100)
    assert nav.reached and nav.path == EAST_THEN_NORTH_EAST


@pytest.mark.parametrize("name", sorted(PINNED))
def test_both_searches_report_the_same_explored_cells_in_the_same_order(name: str) -> None:
    mp = HARD_MAPS[name]()
    results = [
        make_planner("dstar-lite", **options).plan(Problem(mp.hexmap, mp.start, mp.goal))
        for options in ({}, {"reference": True})
    ]
    explored = [list(r.explored) for r in results]
    assert explored[0] == explored[1]
    # Each expanded cell once, in first-expansion order: fewer than the expansions, which count re-expansions.
    assert 0 < len(explored[0]) == len(set(explored[0])) < results[0].search_space


@pytest.mark.parametrize("search_type", [DStarLite, ReferenceDStarLite])
def test_a_goal_known_to_be_blocked_cannot_be_reached(search_type: type) -> None:
    w = h = 9
    search = search_type(w, h, (1, 1), (7, 7))
    search.block([7 * w + 7])
    search.compute_shortest_path()
    assert search.next_cell() is None and search.planned_path() is None
    assert all(search.rhs[u] == np.inf for u in range(w * h) if u != search.goal)


def test_a_new_search_reads_infinite_distances_where_it_has_not_searched() -> None:
    """Even when it reuses the arrays of an earlier search on a map of the same size (the thread's workspace)."""
    w = h = 11
    first = DStarLite(w, h, (0, 0), (10, 10))
    first.compute_shortest_path()
    assert first.rhs[first.start] == distance((0, 0), (10, 10))
    del first
    gc.collect()
    second = DStarLite(w, h, (10, 0), (0, 10))
    goal = second.goal
    assert all(second.g[u] == np.inf for u in range(w * h))
    assert all(second.rhs[u] == np.inf for u in range(w * h) if u != goal) and second.rhs[goal] == 0


def test_half_the_cells_a_search_expanded_blocked_at_once_are_repaired_as_the_reference_repairs_them() -> None:
    """Every other cell the first search expanded, blocked in one call: more cells open at once than the queue held
    so far (97, against room for 64), and both searches then agree on every goal distance and a shortest path."""
    w = h = 28
    start, goal = (24, 6), (3, 4)
    searches = []
    for search_type in (DStarLite, ReferenceDStarLite):
        search = search_type(w, h, start, goal)
        search.compute_shortest_path()
        cells = [int(u) for u in search.expanded if u not in (search.start, search.goal) and (u % w + u // w) % 2 == 0]
        search.block(cells)
        search.compute_shortest_path()
        known = HexMap(np.zeros((h, w), dtype=bool)).with_blocked([(u % w, u // w) for u in cells])
        planned = [(u % w, u // w) for u in search.planned_path()]
        assert path_problem(known, planned, start, goal) is None
        assert len(planned) == len(best_first(known, start, goal, None).path)
        searches.append(search)
    compiled, reference = searches
    for distances in ("g", "rhs"):
        ours, theirs = getattr(compiled, distances), getattr(reference, distances)
        assert [ours[u] for u in range(w * h)] == [theirs[u] for u in range(w * h)]
    assert (compiled.expansions, compiled.pushes) == (reference.expansions, reference.pushes)


class BlindGrid(GridExecutor):
    """A grid robot whose LiDAR sees nothing: it learns each obstacle by bumping into it."""

    def observe(self) -> Scan:
        return Scan(self.position, free=(), blocked=())


def test_a_blind_robot_counts_each_obstacle_it_bumps_into_as_observed_once() -> None:
    """On a map taller than wide, with a wall across it below the width (a bump there reads a row past it)."""
    w, h = 5, 12
    world = HexMap(np.zeros((h, w), dtype=bool)).with_blocked([(x, 7) for x in range(1, w)])
    executor = BlindGrid(world, 6)
    executor.start((4, 0))
    nav = navigate(executor, NavigationProblem((4, 0), (4, 11), (w, h)), max_steps=200)
    assert nav.reached and path_problem(world, nav.path, (4, 0), (4, 11)) is None
    assert executor.collisions >= 2
    assert nav.observed == int((nav.belief.state != UNKNOWN).sum()) == executor.collisions


class StopsAfter(GridExecutor):
    """A grid robot that, after ``moves`` moves, answers every move with ``status`` (a lost link, a refusal)."""

    def __init__(self, hexmap: HexMap, moves: int, status: MoveStatus) -> None:
        super().__init__(hexmap, 6)
        self.allowed, self.status = moves, status

    def move(self, target: Offset) -> MoveReport:
        if self.moves >= self.allowed:
            return MoveReport(target, self.status, self.position, "the link is lost")
        return super().move(target)


@pytest.mark.parametrize("status", [MoveStatus.STOPPED, MoveStatus.REFUSED])
@pytest.mark.parametrize("options", SEARCHES)
def test_a_robot_that_stops_answering_ends_the_run_as_stopped(options: dict[str, Any], status: MoveStatus) -> None:
    mp = HARD_MAPS["far_gap_wall"]()
    executor = StopsAfter(mp.hexmap, 3, status)
    problem = NavigationProblem(mp.start, mp.goal, (mp.hexmap.width, mp.hexmap.height))
    result = make_planner("dstar-lite", **options).drive(executor, problem)
    assert not result.success and result.failure_kind is FailureKind.STOPPED and result.path == []
    assert result.failure_reason == "stopped: the link is lost" and result.details["moves"] == 3


class ListedScans(GridExecutor):
    """A grid robot whose scans come as lists of cells (as an executor outside this package may give them)."""

    def observe(self) -> Scan:
        scan = super().observe()
        return Scan(scan.origin, free=tuple(scan.free), blocked=tuple(scan.blocked))


@pytest.mark.parametrize("name", sorted(PINNED))
def test_scans_given_as_cell_lists_make_the_same_decisions(name: str) -> None:
    mp = HARD_MAPS[name]()
    problem = NavigationProblem(mp.start, mp.goal, (mp.hexmap.width, mp.hexmap.height))
    result = make_planner("dstar-lite").drive(ListedScans(mp.hexmap, 6), problem)
    assert result.success and figures(result) == PINNED[name]


@pytest.mark.parametrize("goal", [(5, 4), (4, 5), (6, 6)])
def test_both_searches_count_the_same_insertions_when_the_first_scan_sees_an_obstacle_by_the_goal(
    goal: Offset,
) -> None:
    hexmap = HexMap(np.zeros((9, 9), dtype=bool)).with_blocked([(5, 5)])
    results = [
        make_planner("dstar-lite", **options).plan(Problem(hexmap, (2, 3), goal))
        for options in ({}, {"reference": True})
    ]
    assert all(r.success for r in results)
    assert [(r.path, r.search_space, r.nodes_generated) for r in results[1:]] == [
        (results[0].path, results[0].search_space, results[0].nodes_generated)
    ]
