"""The conformance suite: every registered planner, on the same problems, obeys the same contract.

A planner joins the suite by being registered (:func:`satplanner.planners.registry.planner_names`).
On 100 small random maps of the dataset's kind (scattered obstacles, walls, L and U shapes,
clusters) and on the hand-made hard maps (:mod:`satplanner.world.hardmaps`):

* a returned path is contiguous, collision-free and goes from start to goal, and the
  reported length is its move count (checked on ``to_dict()``, the CLI's JSON);
* a failure says why, and search-based planners (complete on a known or free-space-assumed
  graph) never fail on a reachable goal;
* the same problem and seed give the same result (fresh planner instance);
* an unreachable goal ends with ``success = False`` and a reason, within the planner's budget;
* bad input (a start or goal off the map or blocked, an unknown option, an option value of
  the wrong type) raises :class:`~satplanner.errors.InputError`.

Each planner's results are computed once per worker and shared by the checks.
"""

from __future__ import annotations

import json
from dataclasses import fields
from functools import cache
from typing import get_type_hints

import numpy as np
import pytest

from satplanner.errors import InputError
from satplanner.planners import FailureKind, PlanResult, Problem, make_planner, planner_class, planner_names
from satplanner.world.dataset import GeneratorConfig, generate_map, sample_pairs
from satplanner.world.hardmaps import HARD_MAPS, REACHABLE_HARD_MAPS, far_gap_wall
from satplanner.world.pathcheck import path_problem

RANDOM_PROBLEMS = 100
DETERMINISM_PROBLEMS = 20
"""Random problems solved a second time (plus every hard map) for the determinism check."""
SOLVED_AT_LEAST = {"search-based": 1.0, "proposed": 1.0, "sample-based": 0.9, "other": 0.4}
"""Least share of the reachable problems each family must solve. Measured on this suite: A*, Dijkstra,
D* Lite, SATPlanner 106/106; RRT* 104, BIT* 103; RL 82, DWA 76, APF 60 — so a planner that solves
one problem in a hundred fails here."""
SMALL = GeneratorConfig(width=20, height=20, walls=3, l_shapes=2, u_shapes=1, clusters=2, min_distance=5)
PLANNERS = planner_names()


@cache
def random_problems() -> tuple[tuple[str, Problem], ...]:
    out = []
    for i in range(RANDOM_PROBLEMS):
        rng = np.random.default_rng((2026, i))
        m = generate_map(rng, SMALL, f"conformance-{i}")
        ((s, t, _),) = sample_pairs(rng, m, 1, SMALL)
        out.append((f"random-{i}", Problem(m, s, t, seed=i)))
    return tuple(out)


@cache
def hard_problems() -> tuple[tuple[str, Problem], ...]:
    return tuple((name, Problem(*HARD_MAPS[name](), seed=7)) for name in REACHABLE_HARD_MAPS)


@cache
def unreachable_problems() -> tuple[tuple[str, Problem], ...]:
    sealed = far_gap_wall()
    wall = sealed.hexmap.with_blocked([(x, sealed.hexmap.height // 2) for x in range(sealed.hexmap.width)])
    return (
        ("unreachable", Problem(*HARD_MAPS["unreachable"](), seed=3)),
        ("sealed-wall", Problem(wall, sealed.start, sealed.goal, seed=3)),
    )


@cache
def solved(name: str) -> dict[str, PlanResult]:
    """One planner's results on every problem of the suite, by problem id."""
    planner = make_planner(name)
    problems = random_problems() + hard_problems() + unreachable_problems()
    return {pid: planner.plan(problem) for pid, problem in problems}


def problem_of(pid: str) -> Problem:
    return dict(random_problems() + hard_problems() + unreachable_problems())[pid]


@pytest.mark.parametrize("name", PLANNERS)
def test_returned_paths_are_valid_and_their_length_is_the_move_count(name: str) -> None:
    for pid, result in solved(name).items():
        p = problem_of(pid)
        record = json.loads(json.dumps(result.to_dict()))
        assert record["planner"] == name and record["success"] == result.success, pid
        if result.success:
            assert path_problem(p.hexmap, result.path, p.start, p.goal) is None, (pid, result.path)
            assert record["path_length"] == len(record["path"]) - 1, pid
        else:
            assert record["path_length"] is None and result.failure_reason, pid
            # a built-in planner always says which kind of failure, never "unknown"
            assert record["failure_kind"] in {k.value for k in FailureKind} - {"unknown"}, (pid, result.failure_reason)
        assert result.search_space is None or result.search_space >= 0, pid


@pytest.mark.parametrize("name", PLANNERS)
def test_solves_problems_and_search_based_planners_solve_every_reachable_one(name: str) -> None:
    reachable = [pid for pid, _ in random_problems() + hard_problems()]
    failed = [pid for pid in reachable if not solved(name)[pid].success]
    floor = SOLVED_AT_LEAST.get(planner_class(name).family, SOLVED_AT_LEAST["other"])
    solved_share = 1 - len(failed) / len(reachable)
    assert solved_share >= floor, f"solves {solved_share:.0%} of the reachable problems, below {floor:.0%}"
    if planner_class(name).family == "search-based":
        assert not failed, {pid: solved(name)[pid].failure_reason for pid in failed}


@pytest.mark.parametrize("name", PLANNERS)
def test_same_problem_and_seed_give_the_same_result(name: str) -> None:
    """Two planners built alike give the same results. An OMPL planner's budget is its iterations, and its wall-clock
    safety net (``max_time_s``, 1 s) does not fire on these maps on a quiet machine; on a loaded one it can stop one
    run and not the other, so both runs here get a 10-minute net (and neither may have stopped on the clock)."""
    timed = "max_time_s" in {f.name for f in fields(planner_class(name).Options)}
    first = make_planner(name, max_time_s=600.0) if timed else None
    fresh = make_planner(name, max_time_s=600.0) if timed else make_planner(name)
    for pid, problem in random_problems()[:DETERMINISM_PROBLEMS] + hard_problems():
        a, b = solved(name)[pid] if first is None else first.plan(problem), fresh.plan(problem)
        assert not timed or a.details["stopped_by"] == b.details["stopped_by"] != "wall_clock", pid
        assert (a.success, a.path, a.search_space, a.nodes_generated, a.failure_reason) == (
            b.success,
            b.path,
            b.search_space,
            b.nodes_generated,
            b.failure_reason,
        ), pid


@pytest.mark.parametrize("name", PLANNERS)
def test_unreachable_goals_end_in_failure_with_a_reason(name: str) -> None:
    for pid, _ in unreachable_problems():
        result = solved(name)[pid]
        assert not result.success and result.path == [] and result.failure_reason, pid
        assert result.failure_kind is not None and result.failure_kind is not FailureKind.UNKNOWN, pid


@pytest.mark.parametrize("name", PLANNERS)
def test_bad_input_raises_input_error(name: str) -> None:
    m = HARD_MAPS["u_trap"]().hexmap
    blocked = tuple(int(v) for v in np.argwhere(m.blocked)[0][::-1])
    for start, goal in [((-1, 0), (1, 1)), ((1, 1), (m.width, 0)), (blocked, (1, 1)), ((1, 1), blocked)]:
        with pytest.raises(InputError):
            make_planner(name).plan(Problem(m, start, goal))
    with pytest.raises(InputError):
        make_planner(name, no_such_option=1)
    with pytest.raises(InputError, match="no option 'no_such_option'"):
        make_planner(f"{name}:no-such-option=1")
    cls = planner_class(name)
    for option, kind in get_type_hints(cls.Options).items():
        if kind in (int, float, bool):
            with pytest.raises(InputError, match=f"option {option!r} expects {kind.__name__}"):
                make_planner(f"{name}:{option}=not-a-{kind.__name__}")


@pytest.mark.parametrize("name", PLANNERS)
def test_every_option_is_listed_with_a_type_a_default_and_help(name: str) -> None:
    docs = planner_class(name).option_docs()
    assert [d.name for d in docs] == list(get_type_hints(planner_class(name).Options))
    assert all(d.type and d.default and d.help for d in docs), [d for d in docs if not d.help]


@pytest.mark.parametrize("name", PLANNERS)
def test_every_planner_answers_what_the_cli_and_the_benchmark_ask_directly(name: str, tmp_path) -> None:
    """Trace, network, prompt version and close are the interface's, with defaults (no ``getattr`` probing)."""
    planner = make_planner(name)
    assert planner.needs_network() is False and planner.prompt_version() is None  # offline at the defaults
    assert planner.writes_trace == (name == "satplanner")
    planner.trace_to(tmp_path / "t.jsonl" if planner.writes_trace else None)
    planner.close()  # nothing to release before a run, and safe to call
