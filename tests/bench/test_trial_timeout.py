"""Which trials get a wall-time limit, and how a planner that is never built is stopped in this process.

The end-to-end behaviour (a plugin's hung trials killed at the limit, A* beside them finishing) is the fault
suite's: tests/faults/test_fault_plugins.py.
"""

from __future__ import annotations

import contextlib
import time

import pytest

from satplanner.bench.benchmark import DEFAULT_TRIAL_TIMEOUT_S, Benchmark, build_limit, trial_limit
from satplanner.bench.specs import BuildTimeout, PlannerSpec, SpecKey, build_within, from_plugin
from satplanner.errors import InputError
from satplanner.failure import FailureKind
from satplanner.planners.base import Planner, PlanResult, Problem
from satplanner.planners.registry import PLANNERS
from satplanner.spec import Spec


class NeverBuilt(Planner):
    """A constructor that never returns, deaf to ``except Exception``."""

    name = "test-never-built"
    family = "search-based"

    def __init__(self, **options: object) -> None:
        super().__init__(**options)
        while True:
            with contextlib.suppress(Exception):
                time.sleep(3600)

    def _plan(self, problem: Problem) -> PlanResult:
        raise AssertionError("never built")


def key(spec: PlannerSpec, network_bound: bool = False) -> SpecKey:
    return SpecKey(spec, "search-based", {}, network_bound=network_bound)


def test_by_default_only_a_cpu_bound_plugin_has_a_limit_and_a_given_limit_applies_to_all() -> None:
    plugin, builtin = PlannerSpec("greedy-from-a-plugin"), PlannerSpec("astar")
    assert from_plugin(plugin) and not from_plugin(builtin)
    assert from_plugin(PlannerSpec("satplanner", (("reasoner", Spec("cautious-plugin")),)))
    assert not from_plugin(PlannerSpec("satplanner", (("reasoner", Spec("llm", (("model", "o1"),))),)))
    assert trial_limit(key(plugin), None) == DEFAULT_TRIAL_TIMEOUT_S == 600
    assert trial_limit(key(builtin), None) is None  # in-process, at full speed
    assert trial_limit(key(plugin, network_bound=True), None) is None  # an LLM's trial can take many minutes
    assert build_limit(plugin, None) == DEFAULT_TRIAL_TIMEOUT_S and build_limit(builtin, None) is None
    for k in (key(plugin), key(builtin), key(builtin, network_bound=True)):
        assert trial_limit(k, 7.5) == 7.5 and trial_limit(k, 0) is None


def test_a_timeout_is_transient_so_it_is_never_stored() -> None:
    assert FailureKind("timeout").transient and FailureKind.LLM_UNAVAILABLE.transient
    assert not FailureKind.BUDGET.transient


def test_a_constructor_that_never_returns_is_stopped_at_the_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(PLANNERS, NeverBuilt.name, f"{__name__}:NeverBuilt")
    t0 = time.monotonic()
    with pytest.raises(BuildTimeout, match=r"per-trial limit of 0\.3 s"):
        build_within(PlannerSpec(NeverBuilt.name), 0.3)
    assert time.monotonic() - t0 < 5
    assert build_within(PlannerSpec("astar"), 0.3).name == "astar"  # the alarm is off again


@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_a_negative_limit_is_refused(small_dataset: object, bad: float) -> None:
    with pytest.raises(InputError, match="--trial-timeout"):
        Benchmark(["astar"], [str(small_dataset)], trial_timeout=bad)
