"""RRT* and BIT* through OMPL: the hex plane, reproducibility, budgets, silence and option checks.

Path validity on many maps is the conformance suite's job (tests/test_conformance.py);
here: what is specific to the OMPL plumbing.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from itertools import pairwise
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from satplanner.errors import InputError
from satplanner.planners import Problem, make_planner
from satplanner.planners.ompl_common import GOAL_TOLERANCE, HexPlane, segment_cells
from satplanner.world.hardmaps import far_gap_wall, u_trap
from satplanner.world.hexgrid import center, direction_between, distance, line
from satplanner.world.hexmap import HexMap
from satplanner.world.pathcheck import path_problem

OMPL_PLANNERS = ("rrtstar", "bitstar")
ROOT = Path(__file__).resolve().parents[2]
cells = st.tuples(st.integers(-30, 30), st.integers(-30, 30))


@given(cells, cells)
def test_segment_cells_is_a_hex_line_the_same_both_ways(a: tuple[int, int], b: tuple[int, int]) -> None:
    seg = segment_cells(a, b)
    assert seg[0] == a and seg[-1] == b and len(seg) == distance(a, b) + 1
    assert all(direction_between(p, q) is not None for p, q in pairwise(seg))
    assert segment_cells(b, a) == seg[::-1]
    # It is hexgrid.line drawn from the canonical origin of the start row's parity, translated.
    lo, hi = sorted([a, b])
    origin = (0, lo[1] & 1)
    template = line(origin, (hi[0] - lo[0], origin[1] + hi[1] - lo[1]))
    assert segment_cells(lo, hi) == [(x + lo[0], y - origin[1] + lo[1]) for x, y in template]


@given(st.lists(st.tuples(st.floats(0, 19.4), st.floats(0, 16.4)), min_size=2, max_size=8))
def test_cell_path_is_contiguous_loop_free_and_follows_the_waypoints(points: list[tuple[float, float]]) -> None:
    plane = HexPlane(HexMap([[False] * 20] * 20))
    path = plane.cell_path(points)
    assert path[0] == plane.cell_of(points[0]) and path[-1] == plane.cell_of(points[-1])
    assert len(set(path)) == len(path)
    assert all(direction_between(a, b) is not None for a, b in pairwise(path))


def test_a_motion_is_valid_only_when_its_whole_hex_line_is_free() -> None:
    m = HexMap([[False] * 9] * 5).with_blocked([(4, 2)])
    plane = HexPlane(m)
    assert not plane.motion_valid(center((1, 2)), center((7, 2)))  # straight through the obstacle
    assert plane.motion_valid(center((1, 1)), center((7, 1)))
    assert not plane.is_valid(center((4, 2)))
    assert not plane.is_valid((-0.6, 0.0))  # outside every cell of the map
    assert GOAL_TOLERANCE < 0.5  # the goal region stays inside the goal cell


@pytest.mark.parametrize("name", OMPL_PLANNERS)
def test_solves_a_u_trap_with_a_valid_path(name: str) -> None:
    mp = u_trap()
    # A generous wall-clock net: on a loaded machine the default 1 s cap could fire first.
    result = make_planner(name, max_time_s=60.0).plan(Problem(mp.hexmap, mp.start, mp.goal, seed=3))
    assert result.success, result.failure_reason
    assert path_problem(mp.hexmap, result.path, mp.start, mp.goal) is None
    assert result.search_space and result.search_space > 2
    assert result.details["stopped_by"] in ("iterations", "planner")


@pytest.mark.parametrize("name", OMPL_PLANNERS)
def test_same_seed_same_result_within_a_process_whatever_ran_before(name: str) -> None:
    mp, other = far_gap_wall(), u_trap()
    planner = make_planner(name, iterations=600)
    first = planner.plan(Problem(mp.hexmap, mp.start, mp.goal, seed=5))
    planner.plan(Problem(other.hexmap, other.start, other.goal, seed=9))
    again = planner.plan(Problem(mp.hexmap, mp.start, mp.goal, seed=5))
    assert (first.path, first.search_space, first.details) == (again.path, again.search_space, again.details)
    reseeded = planner.plan(Problem(mp.hexmap, mp.start, mp.goal, seed=6))
    assert (reseeded.search_space, reseeded.details) != (first.search_space, first.details)


CHILD = """
import json, sys
from satplanner.world.hardmaps import far_gap_wall
from satplanner.planners import Problem, make_planner
mp = far_gap_wall()
r = make_planner(sys.argv[1], iterations=600).plan(Problem(mp.hexmap, mp.start, mp.goal, seed=5))
print(json.dumps([r.path, r.search_space, r.details]))
"""


@pytest.mark.parametrize("name", OMPL_PLANNERS)
def test_same_seed_same_result_across_processes(name: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run([sys.executable, "-c", CHILD, name], capture_output=True, text=True, env=env, check=True)
    path, space, details = json.loads(out.stdout)
    mp = far_gap_wall()
    here = make_planner(name, iterations=600).plan(Problem(mp.hexmap, mp.start, mp.goal, seed=5))
    assert ([list(c) for c in here.path], here.search_space, here.details) == (path, space, details)


@pytest.mark.parametrize("name", OMPL_PLANNERS)
def test_ompl_stays_silent_by_default_even_when_reseeding(name: str, capfd: pytest.CaptureFixture[str]) -> None:
    mp = u_trap()
    planner = make_planner(name, iterations=200)
    for seed in (1, 2):
        planner.plan(Problem(mp.hexmap, mp.start, mp.goal, seed=seed))
    out, err = capfd.readouterr()
    assert out == "" and err == ""


@pytest.mark.parametrize("name", OMPL_PLANNERS)
def test_budgets_stop_the_planner_and_say_which(name: str) -> None:
    mp = far_gap_wall()
    problem = Problem(mp.hexmap, mp.start, mp.goal, seed=1)
    capped = make_planner(name, iterations=10**9, max_time_s=0.02).plan(problem)
    assert capped.details["stopped_by"] == "wall_clock" and capped.wall_time_s < 1.0
    tiny = make_planner(name, iterations=5).plan(problem)
    assert not tiny.success and tiny.failure_reason.startswith("budget")
    assert tiny.details["iterations"] <= 5
    first = make_planner(name, iterations=20000, first_solution=True).plan(problem)
    assert first.success and first.details["stopped_by"] == "first_solution"
    assert first.details["iterations"] < 20000


@pytest.mark.parametrize(
    ("name", "options"),
    [
        ("rrtstar", {"iterations": 0}),
        ("rrtstar", {"max_time_s": 0}),
        ("rrtstar", {"log_level": "loud"}),
        ("rrtstar", {"goal_bias": 1.5}),
        ("rrtstar", {"range": -1.0}),
        ("bitstar", {"samples_per_batch": 0}),
        ("bitstar", {"no_such_option": 1}),
    ],
)
def test_bad_options_raise_input_error(name: str, options: dict[str, object]) -> None:
    with pytest.raises(InputError):
        make_planner(name, **options)
