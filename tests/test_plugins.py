"""Plugins: a package that declares a planner and a reasoner as entry points, installed with pip, is listed by
``satplanner planners`` and benchmarked with two worker processes (which find it the same way).

The package is installed with ``pip install --target`` into a temporary site directory put on ``PYTHONPATH``
of the commands (and so of their workers), not into the shared environment, so no other process sees it.
"""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from satplanner.world.dataset import write_dataset

SRC = Path(__file__).resolve().parents[1] / "src"

PYPROJECT = """
[build-system]
requires = ["setuptools"]
build-backend = "setuptools.build_meta"

[project]
name = "satplanner-toy-plugin"
version = "0.3.0"

[tool.setuptools]
py-modules = ["toy_plugin"]

[project.entry-points."satplanner.planners"]
toy-bfs = "toy_plugin:ToyBFS"
astar = "toy_plugin:ToyBFS"

[project.entry-points."satplanner.reasoners"]
toy-rule = "toy_plugin:ToyRule"
"""

MODULE = '''
"""A toy planner and reasoner, as a third party would write them."""

import multiprocessing
import os
from dataclasses import dataclass

from satplanner.agent.rule import RuleReasoner
from satplanner.planners.base import Planner, PlanResult, Problem
from satplanner.world.graphsearch import bfs_distances
from satplanner.world.hexgrid import neighbors


@dataclass(frozen=True)
class ToyOptions:
    detour: int = 0
    """Moves added to the reported search space (to see the option arrive)."""


class ToyBFS(Planner):
    """Breadth-first distances from the goal, then steepest descent."""

    name = "toy-bfs"
    family = "search-based"
    Options = ToyOptions

    def _plan(self, problem: Problem) -> PlanResult:
        dist = bfs_distances(problem.hexmap, problem.goal)  # (rows, columns), -1 = unreachable
        path = [problem.start]
        while path[-1] != problem.goal:
            steps = [c for c in neighbors(path[-1]) if problem.hexmap.in_bounds(c) and dist[c[1], c[0]] >= 0]
            path.append(min(steps, key=lambda c: dist[c[1], c[0]]))
        explored = int((dist >= 0).sum())
        where = {"pid": os.getpid(), "worker": multiprocessing.parent_process() is not None}
        return PlanResult(self.name, True, path, explored + self.options.detour, details=where)


class ToyRule(RuleReasoner):
    """The rule reasoner under a plugin's name."""

    name = "toy-rule"
'''


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The toy plugin package, built and installed by pip into a fresh site directory."""
    root = tmp_path_factory.mktemp("plugin")
    package, target = root / "pkg", root / "site"
    package.mkdir()
    (package / "pyproject.toml").write_text(PYPROJECT, encoding="utf-8")
    (package / "toy_plugin.py").write_text(textwrap.dedent(MODULE), encoding="utf-8")
    pip = [sys.executable, "-m", "pip", "install", "--no-build-isolation", "--no-deps", "--no-index", "--quiet"]
    subprocess.run([*pip, "--target", str(target), str(package)], check=True, capture_output=True, timeout=300)
    return target


def satplanner(site: Path, *args: str, pool_now: bool = False) -> subprocess.CompletedProcess[str]:
    """The CLI with the plugin site on the path; ``pool_now`` starts bench's worker processes at once
    (small runs otherwise stay in the main process, and this checks that the workers load plugins)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(SRC), str(site)])}
    if pool_now:
        env["SATPLANNER_POOL_AFTER_S"] = "0"
    cmd = [sys.executable, "-m", "satplanner", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)


def test_plugins_are_listed_with_their_options_and_a_clash_is_a_warning(site: Path) -> None:
    out = satplanner(site, "planners", "--json")
    assert out.returncode == 0, out.stderr
    listing = json.loads(out.stdout)
    entries = {(e["kind"], e["name"]): e for e in listing["entries"]}
    toy = entries[("planner", "toy-bfs")]
    assert toy["source"] == "plugin satplanner-toy-plugin 0.3.0" and toy["family"] == "search-based"
    assert toy["options"] == [
        {"name": "detour", "type": "int", "default": "0", "help": "Moves added to the reported search space (to "
         "see the option arrive).", "range": ""},
    ]  # fmt: skip
    assert entries[("reasoner", "toy-rule")]["source"] == "plugin satplanner-toy-plugin 0.3.0"
    assert entries[("planner", "astar")]["source"] == "built-in"  # a plugin never replaces a built-in
    assert any("plugin 'astar'" in p and "ignored" in p for p in listing["problems"])


def test_a_plugin_planner_and_reasoner_run_in_two_worker_processes(site: Path, tmp_path: Path) -> None:
    write_dataset(tmp_path / "data", maps=3, pairs=4, seed=5)
    db = tmp_path / "r.sqlite"
    specs = "toy-bfs:detour=1000,satplanner:reasoner=toy-rule,astar"
    out = satplanner(site, "bench", "--scen", str(tmp_path / "data"), "--planner", specs, "--workers", "2",
                     "--db", str(db), "--json", "-q", pool_now=True)  # fmt: skip
    assert out.returncode == 0, out.stderr
    rows = {r["planner"]: r for r in json.loads(out.stdout)}
    assert set(rows) == {"toy-bfs:detour=1000", "satplanner:reasoner=toy-rule", "astar"}
    assert rows["toy-bfs:detour=1000"]["success_rate"] == 1.0
    with sqlite3.connect(db) as conn:
        toy = conn.execute("SELECT search_space, details FROM trials WHERE planner='toy-bfs'").fetchall()
        agent = conn.execute("SELECT success FROM trials WHERE planner='satplanner'").fetchall()
    assert len(toy) == 12 and all(space > 1000 for space, _ in toy)  # the option reached the plugin
    ran = [json.loads(details) for _, details in toy]
    assert all(d["worker"] for d in ran) and 1 <= len({d["pid"] for d in ran}) <= 2  # in the pool's processes
    assert len(agent) == 12 and all(ok for (ok,) in agent)  # the plugin reasoner drove SATPlanner
    stored = satplanner(site, "table", str(db), "--json")  # the run's specs, read back from the database
    assert stored.returncode == 0, stored.stderr
    assert [r["planner"] for r in json.loads(stored.stdout)] == [r["planner"] for r in json.loads(out.stdout)]
