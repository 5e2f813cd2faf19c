"""D* Lite's figures after repairs, pinned through the planner's interface, for the compiled search and the reference.

The regression tests (``test_dstar_lite.py``) check every plan against an oracle, which says nothing about how
much the search expanded to find it: Table I's search space. These pin the expansions, the queue insertions, the
repairs and the exact path (the E-first tie order) on maps where the robot replans many times, as the plain-Python
search (``reference=true``) made them before the search was compiled; both must keep making them. They also drive
the planner through executors that push back: a LiDAR that misses an obstacle the robot then bumps into, and a goal
that sends the robot back to the start until its default budget runs out.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
import pytest

from satplanner.planners import Problem, make_planner
from satplanner.planners.base import PlanResult
from satplanner.planners.dstar_lite import DStarLite
from satplanner.planners.dstar_lite_reference import ReferenceDStarLite
from satplanner.sim.executor import Executor, MoveReport, MoveStatus, NavigationProblem
from satplanner.sim.grid import GridExecutor
from satplanner.sim.sensors import Scan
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
