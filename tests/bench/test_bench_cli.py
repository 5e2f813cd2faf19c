"""End-to-end: ``satplanner bench`` output fields, ``satplanner table`` equals bench, reruns count once."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
from benchutil import bench_json, invoke

from figure_checks import assert_real_figure
from satplanner.world.dataset import write_dataset

REQUIRED = ("planner", "trials", "success_rate", "path_length", "search_space", "weighted_search_space")


def test_bench_json_has_the_issue_fields(small_dataset: Path, tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    rows = bench_json("--scen", str(small_dataset), "--planner", "astar,dijkstra", "--db", str(db), "--workers", "1")
    assert [r["planner"] for r in rows] == ["astar", "dijkstra"]
    for r in rows:
        assert all(k in r for k in REQUIRED)
        assert r["trials"] == 20
        assert 0.0 <= r["success_rate"] <= 1.0
        assert r["weighted_search_space"] == r["search_space"] * r["path_length"]
    assert rows[0]["path_length"] == rows[1]["path_length"]  # both optimal
    assert rows[0]["search_space"] < rows[1]["search_space"]  # A* expands fewer nodes than Dijkstra
    assert rows[0]["paper"]["method"] == "A*"


def test_table_from_db_equals_bench_output(small_dataset: Path, tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    args = ("--scen", str(small_dataset), "--planner", "astar-hex,astar", "--db", str(db), "--workers", "1")
    ran = bench_json(*args)
    assert [r["planner"] for r in ran] == ["astar", "astar-hex"]  # the paper's row first
    rebuilt = invoke("table", str(db), "--json")
    assert ran == json.loads(rebuilt)
    md_bench, md_table = tmp_path / "b.md", tmp_path / "t.md"
    invoke("bench", *args, "--quiet", "--markdown", str(md_bench))
    invoke("table", str(db), "--markdown", str(md_table))
    assert md_bench.read_text() == md_table.read_text()
    assert "paper: Search space" in md_table.read_text()


def test_rerun_stores_nothing_twice(small_dataset: Path, tmp_path: Path) -> None:
    db = tmp_path / "r.sqlite"
    args = ("--scen", str(small_dataset), "--planner", "astar", "--db", str(db), "--workers", "1")
    first = bench_json(*args)
    second = bench_json(*args)
    assert first == second
    with sqlite3.connect(db) as conn:
        assert conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0] == 20


def test_a_limited_run_is_titled_with_the_whole_datasets_size(small_dataset: Path, tmp_path: Path) -> None:
    db, md = tmp_path / "r.sqlite", tmp_path / "t.md"
    args = ("--scen", str(small_dataset), "--planner", "astar", "--db", str(db), "--workers", "1", "--quiet")
    invoke("bench", *args, "--limit", "2")
    invoke("bench", *args, "--limit", "5", "--markdown", str(md))
    assert " on 5 of 20 trials " in md.read_text()


def test_figures_from_a_stored_run(small_dataset: Path, tmp_path: Path) -> None:
    db, out = tmp_path / "r.sqlite", tmp_path / "figs"
    bench_json("--scen", str(small_dataset), "--planner", "astar,dijkstra", "--db", str(db), "--workers", "1")
    invoke("figures", "--scen", str(small_dataset), "--planner", "astar,dijkstra", "--db", str(db), "--out", str(out))
    for name in ("fig4-panel", "search-space-scatter"):
        assert_real_figure(out / f"{name}.png")
    assert_real_figure(out / "search-space-scatter.svg", ("astar", "dijkstra"))


def test_bench_table2_runs_the_ablations_and_table_rebuilds_them(tmp_path: Path) -> None:
    write_dataset(tmp_path / "data", maps=1, pairs=4, seed=1)
    db = tmp_path / "t2.sqlite"
    rows = bench_json("--table2", "--scen", str(tmp_path / "data"), "--db", str(db), "--workers", "1")
    assert [(r["planner"], (r["paper"] or {}).get("method")) for r in rows] == [
        ("satplanner", "SATPlanner"),
        ("satplanner:memory=false", "no memory"),
        ("satplanner:aow=false", "no AOW"),
        ("satplanner:self_check=false", "no self-check"),
    ]
    assert all(r["trials"] == 4 for r in rows) and rows[0]["success_rate"] == 1.0
    assert json.loads(invoke("table", str(db), "--table2", "--json")) == rows


@pytest.mark.slow
def test_experiment_complexity_fits_and_draws_the_exponents(tmp_path: Path) -> None:
    out = tmp_path / "cx"
    fits = json.loads(invoke("experiment", "complexity", "--planner", "astar", "--seeds", "1", "--max-length", "20",
                             "--out", str(out), "--json", "--quiet"))  # fmt: skip
    (wall,) = [f for f in fits if f["scenario"] == "wall"]
    assert wall["planner"] == "astar" and wall["against"] == "h*w" and wall["n"] >= 4
    assert 0.6 < wall["exponent"] < 1.3 and wall["low"] <= wall["exponent"] <= wall["high"]
    assert wall["verdict"] == "agrees" and "p = 1" in wall["paper_claim"]
    stored = json.loads((out / "complexity.json").read_text())
    assert stored["fits"] == fits and {m["planner"] for m in stored["measurements"]} == {"astar"}
    assert_real_figure(out / "complexity.png")
    assert_real_figure(out / "complexity.svg", ("astar",))
