"""DWA specifics: determinism and option validation (shared real-time behaviour: test_local_planners.py)."""

from __future__ import annotations

import pytest

from satplanner.errors import InputError
from satplanner.planners import make_planner
from satplanner.planners.base import Problem
from satplanner.world.problemsets import generated_trials


def test_deterministic() -> None:
    problem = generated_trials(4000, 1, 1)[0]
    p = Problem(problem.hexmap, problem.start, problem.goal)
    a, b = make_planner("dwa").plan(p), make_planner("dwa").plan(p)
    assert (a.path, a.failure_reason, a.details) == (b.path, b.failure_reason, b.details)


def test_bad_options_are_input_errors() -> None:
    with pytest.raises(InputError, match="max_speed"):
        make_planner("dwa", max_speed=0.0)
    with pytest.raises(InputError, match="patience"):
        make_planner("dwa", patience=0)
