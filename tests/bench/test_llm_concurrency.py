"""Network-bound (LLM) configurations run in threads, ``--llm-concurrency`` at a time, each trial stored
with the planner's prompt version in its key."""

from __future__ import annotations

import sqlite3
import threading
import time
from pathlib import Path

import pytest
from benchutil import bench_json

from satplanner.planners import registry
from satplanner.planners.astar import AStar
from satplanner.planners.base import PlanResult, Problem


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
