"""D* Lite regression tests: every plan is optimal on what is known, no oscillation, no endless loop.

Public D* Lite implementations are known to oscillate between two cells and to loop
forever on some maps; these tests pin down the behaviour that rules both out.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from satplanner.errors import InputError
from satplanner.failure import FailureKind
from satplanner.planners import Problem, dstar_lite, make_planner
from satplanner.planners.dstar_lite import DStarLite, navigate
from satplanner.planners.dstar_lite_reference import ReferenceDStarLite
from satplanner.sim.grid import on_grid
from satplanner.sim.sensors import BeliefMap
from satplanner.world.dataset import DEFAULT_CONFIG, GeneratorConfig, generate_map, sample_pairs
from satplanner.world.graphsearch import best_first
from satplanner.world.hardmaps import HARD_MAPS, far_gap_wall, unreachable
from satplanner.world.hexgrid import Offset, distance
from satplanner.world.hexmap import HexMap
from satplanner.world.pathcheck import path_problem

SMALL = GeneratorConfig(width=20, height=20, walls=3, l_shapes=2, u_shapes=2, clusters=2, min_distance=6)


KM_SENSITIVE = [("small", 105), ("default", 40)]
"""Random cases (``(77, seed)``) on which D* Lite without its key modifier ``km`` plans a wrong path
(``("default", 5)`` is another, already in the range below)."""


def problems() -> list[tuple[str, HexMap, Offset, Offset]]:
    """The hand-made hard maps, 40 small and 10 dataset-sized random maps, and the km-sensitive cases."""
    out = [(name, *f()) for name, f in HARD_MAPS.items()]
    cases = [("small", seed) for seed in range(40)] + [("default", seed) for seed in range(10)] + KM_SENSITIVE
    for kind, seed in cases:
        cfg = SMALL if kind == "small" else DEFAULT_CONFIG
        rng = np.random.default_rng((77, seed))
        m = generate_map(rng, cfg)
        ((s, t, _),) = sample_pairs(rng, m, 1, cfg)
        out.append((f"{kind}-{seed}", m, s, t))
    return out


PROBLEMS = problems()


@pytest.mark.parametrize(("name", "hexmap", "start", "goal"), PROBLEMS, ids=[p[0] for p in PROBLEMS])
def test_every_plan_is_a_shortest_path_on_the_known_map_and_moves_never_oscillate(
    name: str, hexmap: HexMap, start: Offset, goal: Offset
) -> None:
    w = hexmap.width
    repaired_at: list[Offset] = []

    def check(search: DStarLite, belief: BeliefMap) -> None:
        here = (search.start % w, search.start // w)
        repaired_at.append(here)
        known = belief.optimistic_map()
        oracle = best_first(known, here, goal, None).path
        planned = search.planned_path()
        if oracle is None:
            assert planned is None
            return
        assert planned is not None
        cells = [(u % w, u // w) for u in planned]
        assert path_problem(known, cells, here, goal) is None
        assert len(cells) == len(oracle)

    nav = navigate(*on_grid(hexmap, start, goal, 6), max_steps=4 * hexmap.width * hexmap.height, on_replan=check)
    assert nav.reached == (best_first(hexmap, start, goal, None).path is not None)
    if nav.reached:
        assert path_problem(hexmap, nav.path, start, goal) is None
    # Turning back (A -> B -> A) only ever happens right after something new was seen at B,
    # so A-B-A-B cycles cannot occur, and the walk stays bounded.
    p = nav.path
    for i in range(len(p) - 2):
        if p[i] == p[i + 2]:
            assert p[i + 1] in repaired_at, f"turned back at {p[i + 1]} without new information"
    assert not any(p[i] == p[i + 2] and p[i + 1] == p[i + 3] for i in range(len(p) - 3))
    assert len(p) - 1 <= hexmap.width * hexmap.height


def test_the_first_search_on_a_fully_known_map_matches_dijkstra() -> None:
    mp = far_gap_wall()
    w = mp.hexmap.width
    search = DStarLite(w, mp.hexmap.height, mp.start, mp.goal)
    ys, xs = np.nonzero(mp.hexmap.blocked)
    search.block([int(y) * w + int(x) for x, y in zip(xs, ys, strict=True)])
    search.compute_shortest_path()
    oracle = best_first(mp.hexmap, mp.start, mp.goal, None)
    assert search.rhs[search.start] == len(oracle.path) - 1
    assert search.expansions <= mp.hexmap.width * mp.hexmap.height


def test_an_open_map_is_crossed_optimally_expanding_only_cells_on_shortest_paths() -> None:
    m = HexMap(np.zeros((15, 15), dtype=bool))
    start, goal = (1, 1), (12, 13)
    result = make_planner("dstar-lite").plan(Problem(m, start, goal))
    best = distance(start, goal)
    assert result.success and result.path_length == best and result.details["repairs"] == 0
    cells = [(x, y) for x in range(15) for y in range(15)]
    on_some_shortest_path = {c for c in cells if distance(start, c) + distance(c, goal) == best}
    assert set(result.explored) <= on_some_shortest_path
    assert result.search_space == len(result.explored)


def test_the_first_direction_changes_only_which_of_the_equally_short_ways_it_takes() -> None:
    m = HexMap(np.zeros((15, 15), dtype=bool))
    start, goal = (2, 7), (12, 7)  # due east: one shortest way, whatever the tie order
    east = make_planner("dstar-lite").plan(Problem(m, start, goal))
    west_first = make_planner("dstar-lite", first_direction=3).plan(Problem(m, start, goal))
    assert east.path == west_first.path
    start, goal = (7, 1), (7, 13)  # due south: many equally short zig-zags
    paths = [make_planner("dstar-lite", first_direction=d).plan(Problem(m, start, goal)) for d in range(6)]
    assert all(p.success and p.path_length == distance(start, goal) for p in paths)
    assert len({tuple(p.path) for p in paths}) > 1


def test_unreachable_goals_fail_with_a_reason_and_do_not_loop() -> None:
    mp = unreachable()
    result = make_planner("dstar-lite").plan(Problem(mp.hexmap, mp.start, mp.goal))
    assert not result.success and result.failure_reason.startswith("unreachable")
    assert result.failure_kind is FailureKind.UNREACHABLE and result.planner == "dstar-lite"
    assert result.path == [] and 0 < result.details["moves"] < mp.hexmap.width * mp.hexmap.height
    # A wall with its gap closed: the robot must discover the whole wall before giving up.
    closed = far_gap_wall()
    sealed = closed.hexmap.with_blocked([(x, closed.hexmap.height // 2) for x in range(closed.hexmap.width)])
    result = make_planner("dstar-lite").plan(Problem(sealed, closed.start, closed.goal))
    assert not result.success and result.failure_reason.startswith("unreachable")


def test_the_step_budget_ends_a_run_as_a_budget_failure() -> None:
    mp = far_gap_wall()
    result = make_planner("dstar-lite", max_steps=10).plan(Problem(mp.hexmap, mp.start, mp.goal))
    assert not result.success and result.failure_reason.startswith("budget") and result.details["moves"] == 10
    assert result.failure_kind is FailureKind.BUDGET and result.path == []


def test_reports_what_it_observed_and_its_setting() -> None:
    mp = far_gap_wall()
    result = make_planner("dstar-lite", lidar_range=3).plan(Problem(mp.hexmap, mp.start, mp.goal))
    assert result.details["setting"] == "unknown map" and result.details["lidar_range"] == 3
    wider = make_planner("dstar-lite").plan(Problem(mp.hexmap, mp.start, mp.goal))
    assert 0 < result.details["observed_cells"] < wider.details["observed_cells"]
    assert len(result.explored) <= result.search_space


@pytest.mark.parametrize("options", [{"lidar_range": 0}, {"max_steps": -1}, {"range": 6}, {"first_direction": 6}])
def test_bad_options_raise_input_error(options: dict[str, int]) -> None:
    with pytest.raises(InputError):
        make_planner("dstar-lite", **options)


@pytest.mark.parametrize("reference", [False, True])
def test_the_reference_option_drives_the_robot_with_the_plain_python_search(
    reference: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The two searches make the same decisions, so only which one ran tells the option apart (it is for measuring)."""
    built: list[ReferenceDStarLite] = []

    class Recorded(ReferenceDStarLite):
        def __init__(self, *args: Any) -> None:
            super().__init__(*args)
            built.append(self)

    monkeypatch.setattr(dstar_lite, "ReferenceDStarLite", Recorded)
    mp = far_gap_wall()
    result = make_planner("dstar-lite", reference=reference).plan(Problem(mp.hexmap, mp.start, mp.goal))
    assert result.success and len(built) == int(reference)
