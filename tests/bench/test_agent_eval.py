"""``satplanner experiment agent``: stored, resumable rows against both A*s, and the free-space reference."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

from benchutil import invoke

from satplanner.bench.agent_eval import loop_erased


def test_loop_erasure_cuts_every_return_to_a_cell() -> None:
    assert loop_erased([(0, 0), (1, 0), (2, 0)]) == 2
    assert loop_erased([(0, 0), (1, 0), (1, 1), (1, 0), (2, 0)]) == 2  # the detour to (1, 1) and back
    assert loop_erased([(0, 0), (1, 0), (0, 0), (0, 1)]) == 1


def test_experiment_agent_is_stored_resumable_and_relative_to_astar(small_dataset: Path, tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    args = ("experiment", "agent", "--scen", str(small_dataset), "--db", str(db), "--no-ablations", "-q", "--json")
    rows = {r["label"]: r for r in json.loads(invoke(*args))}
    astar, sat = rows["astar"], rows["satplanner:max_steps=1000"]
    ref = next(r for label, r in rows.items() if label.startswith("reference: free-space"))
    assert astar["path_over_astar"] == 1.0 and rows["astar-hex"]["path_over_astar"] == 1.0
    assert rows["astar-hex"]["space_over_astar"] < 1.0  # the exact heuristic expands fewer cells
    assert sat["success_rate"] == ref["success_rate"] == 1.0
    assert sat["path_over_astar"] >= 1.0 and ref["path_over_astar"] >= 1.0  # unknown map: never shorter than optimal
    assert 1.0 <= sat["loop_erased_over_astar"] <= sat["path_over_astar"]
    assert sat["decision_median_ms"] > 0 and sat["source"] == "stored" and ref["source"] == "reference"
    with sqlite3.connect(db) as conn:
        stored = conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
    assert stored == 3 * 20  # astar, astar-hex, satplanner; the reference is not stored
    again = {r["label"]: r for r in json.loads(invoke(*args))}
    assert again == rows  # resumed: nothing reran, the same rows
