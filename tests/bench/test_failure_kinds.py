"""Failure kinds are typed end to end: planner, stored column, JSON and table; older databases are upgraded."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from benchutil import bench_json

from satplanner.bench.specs import PlannerSpec, resolve
from satplanner.bench.store import ResultsDB
from satplanner.bench.trial import TrialOutcome
from satplanner.failure import FailureKind

LEGACY_TRIALS = """
CREATE TABLE trials (
    planner TEXT NOT NULL, config_hash TEXT NOT NULL, prompt_version TEXT NOT NULL, dataset_hash TEXT NOT NULL,
    trial_id TEXT NOT NULL, success INTEGER NOT NULL, path_length INTEGER, search_space INTEGER,
    wall_time_s REAL NOT NULL, failure_reason TEXT, warning TEXT, path TEXT NOT NULL, details TEXT NOT NULL,
    finished_at REAL NOT NULL, PRIMARY KEY (planner, config_hash, prompt_version, dataset_hash, trial_id)
);
"""


def test_a_database_from_before_failure_kinds_is_upgraded_in_place(tmp_path: Path) -> None:
    path = tmp_path / "old.sqlite"
    key = resolve(PlannerSpec("apf"))
    reasons = {"t#0": None, "t#1": "stuck", "t#2": "budget: 10 moves", "t#3": "invalid path: gap", "t#4": "odd"}
    with sqlite3.connect(path) as conn:
        conn.executescript(LEGACY_TRIALS)
        conn.executemany(
            "INSERT INTO trials VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
            [
                ("apf", key.config_hash, "-", "d", tid, int(r is None), 3 if r is None else None, None, 0.1, r, None,
                 "[]", "{}", 0.0)
                for tid, r in reasons.items()
            ],
        )  # fmt: skip
    with ResultsDB(path) as db:
        kinds = {r.trial_id: r.failure_kind for r in db.records(key, "d")}
    assert kinds == {
        "t#0": None,
        "t#1": FailureKind.STUCK,
        "t#2": FailureKind.BUDGET,
        "t#3": FailureKind.INVALID_PATH,
        "t#4": FailureKind.UNKNOWN,
    }


def test_the_kind_is_stored_in_its_own_column(tmp_path: Path) -> None:
    key = resolve(PlannerSpec("apf"))
    with ResultsDB(tmp_path / "r.sqlite") as db:
        db.add(key, "d", [TrialOutcome("t#0", False, None, None, 0.1, "gave up here", FailureKind.STUCK)])
        row = db.conn.execute("SELECT failure_kind, failure_reason FROM trials").fetchone()
    assert row == ("stuck", "gave up here")


def test_bench_json_counts_failures_by_kind(small_dataset: Path, tmp_path: Path) -> None:
    rows = bench_json("--scen", str(small_dataset), "--db", str(tmp_path / "r.sqlite"), "--planner", "apf")
    kinds = rows[0]["failure_kinds"]
    assert sum(kinds.values()) == rows[0]["trials"] - rows[0]["successes"] > 0
    assert set(kinds) <= {k.value for k in FailureKind} - {"unknown"}
