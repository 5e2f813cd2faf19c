"""APF specifics: collisions are genuine, option validation (shared real-time behaviour: test_local_planners.py)."""

from __future__ import annotations

import numpy as np
import pytest
from local_planner_checks import assert_honest

from satplanner.errors import InputError
from satplanner.planners import make_planner
from satplanner.planners.base import Problem
from satplanner.world.hexmap import HexMap


def test_without_repulsion_it_drives_into_the_wall() -> None:
    """The collision check uses the true map: a wall across the way is a genuine collision, not a path."""
    grid = np.zeros((20, 22), dtype=bool)
    grid[5:16, 10] = True
    problem = Problem(HexMap(grid, "wall"), (3, 10), (17, 10))
    result = make_planner("apf", repulsive_gain=0.0).plan(problem)
    assert result.failure_reason == "collision"
    assert tuple(result.details["collision_cell"]) == (10, 10)
    assert_honest(problem, result)
    # With repulsion it stops in front of the wall instead: a straight wall across the way is a local minimum.
    assert make_planner("apf").plan(problem).failure_reason == "stuck"


def test_bad_options_are_input_errors() -> None:
    with pytest.raises(InputError, match="step_size"):
        make_planner("apf", step_size=-1.0)
