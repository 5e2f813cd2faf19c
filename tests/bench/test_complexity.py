"""The complexity experiment's environments have the sizes they claim, and the power fit recovers exponents."""

from __future__ import annotations

import math

import numpy as np
import pytest

from satplanner.bench.complexity import (
    PowerFit,
    environments,
    fit_power,
    fits,
    measure,
    sparse_environment,
    verdict,
    wall_environment,
)
from satplanner.bench.specs import PlannerSpec
from satplanner.world.hexgrid import distance


@pytest.mark.parametrize("heading", ["axis", "30deg"])
@pytest.mark.parametrize("length", [10, 41, 100])
def test_sparse_environment_distance(heading: str, length: int) -> None:
    env = sparse_environment(length, heading, density=0.0, seed=0)
    free_distance = distance(env.problem.start, env.problem.goal)
    assert env.optimal_length == free_distance
    assert abs(free_distance - length) <= 1


def test_wall_blocks_the_straight_line() -> None:
    env = wall_environment(4)
    assert (env.h, env.w) == (12, 4)
    assert int(env.problem.hexmap.blocked.sum()) == 48
    assert env.optimal_length > distance(env.problem.start, env.problem.goal)  # a detour is needed


def test_fit_power_recovers_the_exponent() -> None:
    xs = [float(x) for x in np.geomspace(10, 400, 12)]
    noise = np.random.default_rng(0).normal(0, 0.02, len(xs))
    p, low, high, c, r2 = fit_power(xs, [3.0 * x**1.5 * math.exp(e) for x, e in zip(xs, noise, strict=True)])
    assert low < 1.5 < high and high - low < 0.1 and p == pytest.approx(1.5, abs=0.03)
    assert c == pytest.approx(3.0, rel=0.1) and r2 > 0.99


def test_astar_hex_is_linear_in_open_space() -> None:
    """With the exact heuristic and no obstacle, A* expands only the cells on one optimal path."""
    envs = [e for e in environments((10, 20, 40, 80), (2, 4), seeds=1, density=0.0) if e.scenario == "sparse-axis"]
    ms = measure([PlannerSpec.of("astar-hex")], envs)
    (fit,) = fits(ms)
    assert fit.exponent == pytest.approx(1.0, abs=0.05)


def test_verdict_compares_the_ci_with_the_claim() -> None:
    linear = PowerFit("sparse-axis", "satplanner", "L", 1.02, 0.98, 1.06, 1.0, 0.99, 10)
    quadratic = PowerFit("sparse-axis", "satplanner", "L", 1.9, 1.8, 2.0, 1.0, 0.99, 10)
    assert (verdict(linear), verdict(quadratic)) == ("agrees", "differs")
    assert verdict(PowerFit("sparse-30deg", "astar-hex", "L", 1.3, 1.2, 1.4, 1.0, 0.9, 9)) == "agrees"
    assert verdict(PowerFit("wall", "dijkstra", "h*w", 1.0, 0.9, 1.1, 1.0, 0.9, 9)) == ""  # the paper says nothing
