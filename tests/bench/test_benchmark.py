"""The Benchmark object from Python; the CLI's per-trial export, scenario globs and the up-front LLM check."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from benchutil import bench_json, invoke
from typer.testing import CliRunner

from satplanner.bench import Benchmark, PlannerSpec
from satplanner.bench.tables import TRIAL_COLUMNS
from satplanner.cli.main import app

SRC = Path(__file__).resolve().parents[2] / "src"


def test_python_benchmark_equals_the_cli_and_returns_trial_rows(small_dataset: Path, tmp_path: Path) -> None:
    bench = Benchmark(["astar", PlannerSpec.of("apf")], [small_dataset], tmp_path / "r.sqlite", workers=1)
    report = bench.run()
    assert report.dispatched == report.stored == 40 and not report.errors
    rows = bench.rows()
    assert len(rows) == 40 and set(rows[0]) == set(TRIAL_COLUMNS)
    failed = [r for r in rows if not r["success"]]
    assert failed and all(r["planner"] == "apf" and r["failure_kind"] in ("stuck", "budget") for r in failed)
    assert all(r["failure_kind"] is None for r in rows if r["success"])
    cli = bench_json("--scen", str(small_dataset), "--planner", "astar,apf", "--db", str(tmp_path / "r.sqlite"))
    assert cli == bench.table().to_json()
    assert Benchmark(["astar"], [small_dataset], tmp_path / "r.sqlite").run().dispatched == 0  # resumed: all stored


def test_table_exports_every_trial_as_csv_and_parquet(small_dataset: Path, tmp_path: Path) -> None:
    db, out_csv, out_pq = tmp_path / "r.sqlite", tmp_path / "t.csv", tmp_path / "t.parquet"
    bench_json("--scen", str(small_dataset), "--planner", "astar,apf", "--db", str(db), "--workers", "1")
    invoke("table", str(db), "--csv", str(out_csv), "--summary-csv", str(tmp_path / "s.csv"))
    with out_csv.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 40 and list(rows[0]) == list(TRIAL_COLUMNS)
    assert {r["failure_kind"] for r in rows if r["success"] == "False"} <= {"stuck", "budget"}
    assert len((tmp_path / "s.csv").read_text().splitlines()) == 3  # header + one line per planner
    pq = pytest.importorskip("pyarrow.parquet")
    invoke("table", str(db), "--parquet", str(out_pq))
    table = pq.read_table(out_pq)
    assert table.num_rows == 40 and table.column_names == list(TRIAL_COLUMNS)
    assert table.column("success").to_pylist().count(True) == sum(r["success"] == "True" for r in rows)


def test_scen_takes_what_a_shell_glob_gives_and_a_quoted_glob(small_dataset: Path, tmp_path: Path) -> None:
    files = sorted(str(p) for p in small_dataset.glob("*.scen"))
    base = ("--planner", "astar", "--db", str(tmp_path / "r.sqlite"))
    expanded = bench_json("--scen", *files, *base)  # the shell put every file after one --scen
    quoted = bench_json("--scen", str(small_dataset / "*.scen"), *base)
    assert expanded[0]["trials"] == quoted[0]["trials"] == 20
    assert expanded == quoted


def satplanner(*args: str) -> subprocess.CompletedProcess[str]:
    """The CLI in a subprocess (its error boundary turns bad input into exit 2)."""
    environ = {**os.environ, "PYTHONPATH": str(SRC)}
    return subprocess.run([sys.executable, "-m", "satplanner", *args], capture_output=True, text=True, env=environ)


def test_a_glob_that_matches_nothing_is_one_line_exit_2(tmp_path: Path) -> None:
    out = satplanner("bench", "--scen", str(tmp_path / "*.scen"), "--planner", "astar")
    assert out.returncode == 2 and "no scenario file matches this pattern" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_an_llm_planner_without_api_key_stops_before_any_trial(
    small_dataset: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)
    db = tmp_path / "r.sqlite"
    spec = "satplanner:reasoner=llm(model=o1)"
    out = satplanner("bench", "--scen", str(small_dataset), "--planner", f"astar,{spec}", "--db", str(db))
    assert out.returncode == 2, out.stderr
    assert "OPENAI_API_KEY is not set" in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert not db.exists()  # nothing ran, nothing was stored


def test_bench_and_figures_say_where_they_write(small_dataset: Path, tmp_path: Path) -> None:
    db, out = tmp_path / "r.sqlite", tmp_path / "figs"
    ran = CliRunner().invoke(app, ["bench", "--scen", str(small_dataset), "--planner", "astar", "--db", str(db), "-q"])
    assert f"results: {db}" in ran.stderr
    invoke("bench", "--scen", str(small_dataset), "--planner", "dijkstra", "--db", str(db), "-q")
    dataset = json.loads(invoke("table", str(db), "--json"))[0]["dataset_hash"]
    drawn = CliRunner().invoke(
        app, ["figures", "--scen", str(small_dataset), "--db", str(db), "--run", "1", "--out", str(out)]
    )
    assert drawn.exit_code == 0, drawn.output
    assert (
        f"figures: writing to {out}" in drawn.stderr
        and f"scatter drawn from run 1 (Table I, 1 planner spec on dataset {dataset[:12]}) of {db}" in drawn.stderr
    )
    assert (out / "search-space-scatter.png").exists()
