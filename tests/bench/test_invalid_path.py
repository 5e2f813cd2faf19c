"""A planner that returns a broken path is counted as failing, with a warning, never as a success."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pytest
from typer.testing import CliRunner

from satplanner.bench.specs import PlannerSpec, parse_spec_list
from satplanner.cli.main import app
from satplanner.planners import registry
from satplanner.planners.astar import AStar
from satplanner.planners.base import PlanResult, Problem


@dataclass(frozen=True)
class BrokenOptions:
    """``skip``: which path index to drop (breaking contiguity); ``every``: break every n-th call."""

    skip: int = 1
    every: int = 2


class BrokenPlanner(AStar):
    """A* that drops one cell from every ``every``-th path: the path claims success but is not contiguous."""

    name = "broken-test"
    Options = BrokenOptions

    def __init__(self, **options: object) -> None:
        super().__init__(**options)
        self.calls = 0

    def _plan(self, problem: Problem) -> PlanResult:
        result = super()._plan(problem)
        self.calls += 1
        if self.calls % self.options.every == 0 and len(result.path) > 2:
            path = list(result.path)  # a graph search's path is a read-only CellList
            del path[self.options.skip]
            result.path = path
        return result


@pytest.fixture
def broken_registered(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(registry.PLANNERS, "broken-test", f"{__name__}:BrokenPlanner")


def test_invalid_path_is_a_failure_with_a_warning(broken_registered: None, small_dataset: Path, tmp_path: Path) -> None:
    args = ["bench", "--scen", str(small_dataset), "--db", str(tmp_path / "r.sqlite"), "--workers", "1", "--quiet"]
    result = CliRunner().invoke(app, [*args, "--planner", "broken-test,astar", "--json"])
    assert result.exit_code == 0, result.output
    rows = {r["planner"]: r for r in json.loads(result.stdout)}
    broken, astar = rows["broken-test"], rows["astar"]
    assert astar["success_rate"] == 1.0
    assert broken["success_rate"] == 0.5  # every second path is broken
    assert broken["failure_kinds"] == {"invalid-path": 10}
    assert result.stderr.count("warning:") == 10
    assert "returned an invalid path" in result.stderr


def test_spec_list_options_continue_the_previous_spec(broken_registered: None) -> None:
    specs = parse_spec_list(["astar,broken-test:skip=2,every=3", "dijkstra"])
    broken = PlannerSpec("broken-test", (("skip", 2), ("every", 3)))
    assert specs == [PlannerSpec("astar"), broken, PlannerSpec("dijkstra")]
    assert specs[1].label == "broken-test:skip=2,every=3"
    assert PlannerSpec.parse("broken-test:every=2").label == "broken-test"  # default values are not part of the label
