"""Planners from plugins (entry points) that raise, return garbage, leave the map or never return; the RL policy
and the simulated robots under them: each gets a defined outcome, and the benchmark goes on.

A planner that raises or returns something that is not a result with integer cells is one trial's
error (named on stderr, not stored, exit 1 so a rerun retries it); a path off the map is an
``invalid-path`` failure; a trial that outlasts ``--trial-timeout`` is a ``timeout`` error (its worker
process killed), a constructor that never returns leaves its planner out of the run, a plan() that exits
its worker process is that trial's error; a policy file that is not a policy (a FIFO, a device, text, the
wrong arrays) is an error naming it, without hanging. The built-in planner beside them completes its trials.
"""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from fault_robot import ROOT
from fault_table import record

from satplanner.world.dataset import write_dataset

PYPROJECT = """
[build-system]
requires = ["setuptools"]
build-backend = "setuptools.build_meta"

[project]
name = "satplanner-faulty-plugins"
version = "0.1.0"

[tool.setuptools]
py-modules = ["faulty_plugins"]

[project.entry-points."satplanner.planners"]
fault-raise = "faulty_plugins:Raises"
fault-none = "faulty_plugins:ReturnsNone"
fault-garbage = "faulty_plugins:ReturnsGarbage"
fault-offgrid = "faulty_plugins:LeavesTheMap"
fault-online = "faulty_plugins:FailsMidDrive"
fault-sleep = "faulty_plugins:SleepsForever"
fault-slowinit = "faulty_plugins:NeverBuilt"
fault-exit = "faulty_plugins:ExitsTheProcess"
"""

MODULE = '''
"""Planners as a careless third party could write them."""

import os
import time

from satplanner.planners.base import OnlinePlanner, Planner, PlanResult, Problem
from satplanner.planners.dstar_lite import DStarLiteOptions
from satplanner.world.hexgrid import neighbor


class Raises(Planner):
    name = "fault-raise"
    family = "search-based"

    def _plan(self, problem: Problem) -> PlanResult:
        raise RuntimeError("a bug in the plugin")


class ReturnsNone(Planner):
    name = "fault-none"
    family = "search-based"

    def _plan(self, problem: Problem) -> PlanResult:
        return None


class ReturnsGarbage(Planner):
    name = "fault-garbage"
    family = "search-based"

    def _plan(self, problem: Problem) -> PlanResult:
        return PlanResult(self.name, True, [("a", "b"), (1.5, None)], "lots", details={"x": object()})


class LeavesTheMap(Planner):
    name = "fault-offgrid"
    family = "search-based"

    def _plan(self, problem: Problem) -> PlanResult:
        return PlanResult(self.name, True, [problem.start, (10**9, -5), problem.goal], 3)


class FailsMidDrive(OnlinePlanner):
    """Senses, moves twice on the robot (one move a non-neighbour), then raises."""

    name = "fault-online"
    family = "search-based"
    Options = DStarLiteOptions

    def _drive(self, executor, problem):
        executor.observe()
        executor.move((problem.start[0] + 5, problem.start[1]))  # not a neighbour: refused, never rolled
        executor.move(neighbor(problem.start, 0))
        raise RuntimeError("a bug after two moves")


class SleepsForever(Planner):
    name = "fault-sleep"
    family = "search-based"

    def _plan(self, problem: Problem) -> PlanResult:
        while True:
            try:
                time.sleep(3600)
            except Exception:  # deaf to anything but a kill
                pass


class NeverBuilt(Planner):
    name = "fault-slowinit"
    family = "search-based"

    def __init__(self, **options):
        super().__init__(**options)
        while True:
            try:
                time.sleep(3600)
            except Exception:
                pass

    def _plan(self, problem: Problem) -> PlanResult:
        raise AssertionError("never built, never run")


class ExitsTheProcess(Planner):
    name = "fault-exit"
    family = "search-based"

    def _plan(self, problem: Problem) -> PlanResult:
        os._exit(3)
'''


def satplanner(site: Path, *args: str, **env_vars: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, **env_vars, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(site)])}
    return subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=env,
                          timeout=600)  # fmt: skip


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The faulty plugins, built and installed by pip into a fresh site directory (seen by these commands only)."""
    root = tmp_path_factory.mktemp("faulty")
    package, target = root / "pkg", root / "site"
    package.mkdir()
    (package / "pyproject.toml").write_text(PYPROJECT, encoding="utf-8")
    (package / "faulty_plugins.py").write_text(textwrap.dedent(MODULE), encoding="utf-8")
    pip = [sys.executable, "-m", "pip", "install", "--no-build-isolation", "--no-deps", "--no-index", "--quiet"]
    subprocess.run([*pip, "--target", str(target), str(package)], check=True, capture_output=True, timeout=300)
    return target


def test_faulty_plugins_get_a_defined_outcome_and_the_benchmark_goes_on(site: Path, tmp_path: Path) -> None:
    write_dataset(tmp_path / "data", maps=1, pairs=3, seed=5)
    db = tmp_path / "r.sqlite"
    specs = "fault-raise,fault-none,fault-garbage,fault-offgrid,astar"
    out = satplanner(site, "bench", "--scen", str(tmp_path / "data"), "--planner", specs, "--db", str(db), "-q",
                     "--json")  # fmt: skip
    assert out.returncode == 1 and "Traceback" not in out.stderr, out.stderr  # 1: trials raised, rerun retries
    rows = {r["planner"]: r for r in json.loads(out.stdout)}
    assert rows["astar"]["successes"] == 3  # the benchmark went on
    assert rows["fault-offgrid"]["failure_kinds"] == {"invalid-path": 3}
    for planner, cause in (("fault-raise", "a bug in the plugin"), ("fault-none", "NoneType"),
                           ("fault-garbage", "malformed result from fault-garbage")):  # fmt: skip
        assert f"error: {planner} on " in out.stderr and cause in out.stderr
    with sqlite3.connect(db) as conn:
        stored = dict(conn.execute("SELECT planner, COUNT(*) FROM trials GROUP BY planner").fetchall())
    assert stored == {"astar": 3, "fault-offgrid": 3}  # errors are not stored, so a rerun retries them
    record("plugin-faults", 12, "raising, None, garbage: each trial an error named on stderr, not stored; a path "
           "off the map: invalid-path; A* beside them 3 of 3")  # fmt: skip


def test_plugins_that_never_return_are_stopped_at_the_trial_timeout(site: Path, tmp_path: Path) -> None:
    write_dataset(tmp_path / "data", maps=1, pairs=3, seed=5)
    db = tmp_path / "r.sqlite"
    t0 = time.monotonic()
    out = satplanner(site, "bench", "--scen", str(tmp_path / "data"), "--planner",
                     "fault-sleep,fault-slowinit,fault-exit,astar", "--trial-timeout", "1.5", "--db", str(db), "-q",
                     "--json")  # fmt: skip
    elapsed = time.monotonic() - t0
    assert out.returncode == 1 and "Traceback" not in out.stderr, out.stderr  # 1: not stored, a rerun retries them
    assert elapsed < 120, elapsed  # 3 hung trials of 1.5 s and a hung constructor, not forever
    assert out.stderr.count("error: fault-sleep on ") == 3, out.stderr
    assert out.stderr.count("timeout: the trial took over the per-trial limit of 1.5 s (--trial-timeout)") == 3
    assert "error: fault-slowinit: building the planner took over the per-trial limit of 1.5 s" in out.stderr
    assert "left out of this run" in out.stderr
    assert out.stderr.count("the trial ended its worker process (exit code 3)") == 3, out.stderr
    rows = {r["planner"]: r for r in json.loads(out.stdout)}
    assert rows["astar"]["successes"] == 3 and set(rows) == {"astar"}  # the benchmark went on
    with sqlite3.connect(db) as conn:
        stored = dict(conn.execute("SELECT planner, COUNT(*) FROM trials GROUP BY planner").fetchall())
    assert stored == {"astar": 3}  # a timeout is not stored: the limit and the load are not the planner's
    record("plugin-hangs", 7, "plan() that never returns: each trial stopped at --trial-timeout (worker killed), "
           "a timeout error named on stderr, not stored; a constructor that never returns: that planner left out "
           "of the run, named; plan() exiting its process: that trial an error; the command returned in under "
           "2 min; A* beside them 3 of 3")  # fmt: skip


def test_by_default_a_plugin_has_a_trial_limit_and_astar_beside_it_runs(site: Path, tmp_path: Path) -> None:
    write_dataset(tmp_path / "data", maps=1, pairs=2, seed=5)
    out = satplanner(site, "bench", "--scen", str(tmp_path / "data"), "--planner", "fault-sleep,astar",
                     "--db", str(tmp_path / "r.sqlite"), "-q", "--json", SATPLANNER_TRIAL_TIMEOUT_S="1")  # fmt: skip
    assert out.returncode == 1 and "Traceback" not in out.stderr, out.stderr
    assert out.stderr.count("timeout: the trial took over the per-trial limit of 1 s") == 2, out.stderr
    assert {r["planner"]: r for r in json.loads(out.stdout)}["astar"]["successes"] == 2


@pytest.mark.slow
@pytest.mark.parametrize("executor", ["kinematic", "mujoco"])
def test_a_plugin_failing_mid_drive_on_a_simulated_robot(site: Path, tmp_path: Path, executor: str) -> None:
    write_dataset(tmp_path / "data", maps=1, pairs=1, seed=5)
    out = satplanner(site, "bench", "--scen", str(tmp_path / "data"), "--planner", "fault-online,dstar-lite",
                     "--executor", executor, "--db", str(tmp_path / "r.sqlite"), "-q", "--json")  # fmt: skip
    assert out.returncode == 1 and "Traceback" not in out.stderr, out.stderr
    assert "error: fault-online" in out.stderr and "a bug after two moves" in out.stderr
    ran = [r for r in json.loads(out.stdout) if r["planner"].startswith("dstar-lite")]
    assert len(ran) == 1 and ran[0]["trials"] == 1  # the benchmark went on, on the same robot backend
    record(f"plugin-on-{executor}", 1, f"a plugin raising after two moves on the {executor} robot: that trial an "
           "error, not stored; D* Lite's trial ran")  # fmt: skip


def test_rl_policies_that_are_not_policies_are_named_and_nothing_hangs(tmp_path: Path) -> None:
    write_dataset(tmp_path / "data", maps=1, pairs=1, seed=5)
    (tmp_path / "text.npz").write_text("not a policy")
    os.mkfifo(tmp_path / "fifo.npz")
    import numpy as np

    np.savez(tmp_path / "arrays.npz", w=np.zeros(3))
    cases = {"text.npz": "not a policy file", "fifo.npz": "not a regular file", "arrays.npz": "action_w",
             "/dev/zero": "not a regular file", "missing.npz": "not a regular file"}  # fmt: skip
    for policy, cause in cases.items():
        spec = f"rl:policy={tmp_path / policy if not policy.startswith('/') else policy},astar"
        out = satplanner(tmp_path, "bench", "--scen", str(tmp_path / "data"), "--planner", spec, "--db",
                         str(tmp_path / f"{len(policy)}.sqlite"), "-q", "--json")  # fmt: skip
        assert out.returncode == 1 and cause in out.stderr and "Traceback" not in out.stderr, out.stderr
        assert {r["planner"]: r for r in json.loads(out.stdout)}["astar"]["successes"] == 1
    record("rl-policy-files", len(cases), "text, a FIFO, /dev/zero, a missing file, the wrong arrays: the trial's "
           "error names the policy and why (nothing hangs); A* beside it ran")  # fmt: skip
