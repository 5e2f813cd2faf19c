"""Network-bound (LLM) configurations run in threads, ``--llm-concurrency`` at a time, each trial stored
with the planner's prompt version in its key."""

from __future__ import annotations

import sqlite3
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import ClassVar

import pytest
from benchutil import bench_json

from satplanner.agent.reasoner import Reasoner, make_reasoner
from satplanner.planners import registry
from satplanner.planners import satplanner as satplanner_module
from satplanner.planners.astar import AStar
from satplanner.planners.base import PlanResult, Problem
from satplanner.planners.registry import make_planner


class FakeRemotePlanner(AStar):
    """A* that waits 50 ms 'on the network' per trial and records how many trials overlap."""

    name = "fake-remote"
    active = 0
    peak = 0
    lock = threading.Lock()

    def needs_network(self) -> bool:
        return True

    def prompt_version(self) -> str:
        return "prompts-v-test"

    def _plan(self, problem: Problem) -> PlanResult:
        cls = type(self)
        with cls.lock:
            cls.active += 1
            cls.peak = max(cls.peak, cls.active)
        time.sleep(0.05)
        with cls.lock:
            cls.active -= 1
        return super()._plan(problem)


def test_llm_bound_trials_run_concurrently(
    monkeypatch: pytest.MonkeyPatch, small_dataset: Path, tmp_path: Path
) -> None:
    monkeypatch.setitem(registry.PLANNERS, "fake-remote", f"{__name__}:FakeRemotePlanner")
    db = tmp_path / "r.sqlite"
    (row,) = bench_json("--scen", str(small_dataset), "--planner", "fake-remote", "--db", str(db),
                        "--llm-concurrency", "5")  # fmt: skip
    assert row["trials"] == 20 and row["success_rate"] == 1.0
    assert row["prompt_version"] == "prompts-v-test"  # part of the stored key
    assert FakeRemotePlanner.peak == 5  # bounded by --llm-concurrency, and actually concurrent
    with sqlite3.connect(db) as conn:
        assert conn.execute("SELECT COUNT(DISTINCT finished_at) FROM trials").fetchone()[0] > 4  # stored one by one


class SlowBuiltRemotePlanner(FakeRemotePlanner):
    """:class:`FakeRemotePlanner` that takes 0.2 s to build and records which instances planned."""

    name = "slow-built-remote"
    planners: ClassVar[set[int]] = set()

    def __init__(self, **options: object) -> None:
        time.sleep(0.2)  # a client's set-up: the window in which concurrent first trials would each build one
        super().__init__(**options)

    def _plan(self, problem: Problem) -> PlanResult:
        type(self).planners.add(id(self))
        return super()._plan(problem)


def test_concurrent_first_trials_share_one_planner(
    monkeypatch: pytest.MonkeyPatch, small_dataset: Path, tmp_path: Path
) -> None:
    """The threads that start an LLM configuration's trials together build its planner once: a planner built per
    thread and dropped would leave its HTTP connections (or its model server) open."""
    monkeypatch.setitem(registry.PLANNERS, "slow-built-remote", f"{__name__}:SlowBuiltRemotePlanner")
    (row,) = bench_json("--scen", str(small_dataset), "--planner", "slow-built-remote", "--db",
                        str(tmp_path / "r.sqlite"), "--llm-concurrency", "5")  # fmt: skip
    assert row["trials"] == 20 and row["success_rate"] == 1.0
    assert len(SlowBuiltRemotePlanner.planners) == 1


def test_threads_share_the_satplanner_agent(monkeypatch: pytest.MonkeyPatch) -> None:
    """Trials started together in threads on one SATPlanner get one agent (so one reasoner and one client)."""
    made: list[str] = []

    def slow_make_reasoner(name: str, **options: object) -> Reasoner:
        made.append(name)
        time.sleep(0.1)
        return make_reasoner(name, **options)

    monkeypatch.setattr(satplanner_module, "make_reasoner", slow_make_reasoner)
    planner = make_planner("satplanner")
    with ThreadPoolExecutor(4) as pool:
        agents = list(pool.map(lambda _: planner.agent(), range(4)))
    assert all(a is agents[0] for a in agents) and made == ["rule"]
