"""Exports and the scatter read every stored trial unless runs are chosen, and say which in one line."""

from __future__ import annotations

import csv
import dataclasses
import json
from collections import Counter
from pathlib import Path

import pandas as pd
import pytest
from benchutil import invoke
from typer.testing import CliRunner

from satplanner.bench import Benchmark
from satplanner.bench.selection import every_trial, of_runs, one_table
from satplanner.bench.specs import PlannerSpec, resolve
from satplanner.bench.store import ResultsDB
from satplanner.bench.trial import TrialOutcome
from satplanner.cli.main import app
from satplanner.errors import InputError


@pytest.fixture(scope="module")
def two_runs(small_dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """A database of two benches on the 20-trial dataset: run 1 A*, run 2 Dijkstra and APF; its dataset hash."""
    db = tmp_path_factory.mktemp("two-runs") / "r.sqlite"
    for planners in ("astar", "dijkstra,apf"):
        invoke("bench", "--scen", str(small_dataset), "--planner", planners, "--db", str(db), "--workers", "1", "-q")
    dataset = json.loads(invoke("table", str(db), "--json"))[0]["dataset_hash"]
    return db, dataset


def exported(db: Path, out: Path, *options: str) -> tuple[Counter[str], str]:
    """``table DB --csv OUT OPTIONS``: the exported trials per planner, and what the command said on stderr."""
    result = CliRunner().invoke(app, ["table", str(db), "--csv", str(out), *options])
    assert result.exit_code == 0, result.output
    with out.open() as f:
        return Counter(row["planner"] for row in csv.DictReader(f)), result.stderr


def test_table_exports_every_stored_trial_by_default_and_says_so(two_runs, tmp_path: Path) -> None:
    db, dataset = two_runs
    planners, said = exported(db, tmp_path / "all.csv")
    assert planners == {"astar": 20, "dijkstra": 20, "apf": 20}
    assert said == (
        f"table of run 2 (Table I, 2 planner specs on dataset {dataset[:12]}); "
        f"60 trials exported: every stored trial (3 planner specs on dataset {dataset[:12]})\n"
    )


def test_table_exports_the_runs_it_is_given(two_runs, tmp_path: Path) -> None:
    db, _ = two_runs
    planners, said = exported(db, tmp_path / "one.csv", "--run", "1")
    assert planners == {"astar": 20}
    assert said.startswith("table of run 1 (") and "20 trials exported: run 1 (Table I, 1 planner spec" in said
    planners, said = exported(db, tmp_path / "latest.csv", "--latest")
    assert planners == {"dijkstra": 20, "apf": 20} and "40 trials exported: run 2 (" in said
    planners, said = exported(db, tmp_path / "both.csv", "--run", "1", "--run", "2", "--json")
    assert planners == {"astar": 20, "dijkstra": 20, "apf": 20} and "exported: runs 1, 2 (" in said
    both = json.loads(invoke("table", str(db), "--run", "1", "--run", "2", "--json"))
    assert [r["planner"] for r in both] == ["astar", "dijkstra", "apf"]  # one table over the runs' specs


def test_parquet_exports_every_stored_trial(two_runs, tmp_path: Path) -> None:
    pq = pytest.importorskip("pyarrow.parquet")
    db, _ = two_runs
    invoke("table", str(db), "--parquet", str(tmp_path / "all.parquet"))
    assert Counter(pq.read_table(tmp_path / "all.parquet").column("planner").to_pylist()) == {
        "astar": 20, "dijkstra": 20, "apf": 20,
    }  # fmt: skip


def test_choosing_runs_two_ways_at_once_is_refused(two_runs) -> None:
    db, _ = two_runs
    for options in (["--run", "1", "--latest"], ["--run", "1", "--table2"]):
        result = CliRunner().invoke(app, ["table", str(db), *options])
        assert "--run names the runs itself" in str(result.exception), result.output


def test_the_scatter_draws_every_stored_trial_unless_runs_are_chosen(two_runs, small_dataset, tmp_path) -> None:
    db, dataset = two_runs
    base = ["figures", "--scen", str(small_dataset), "--db", str(db), "--planner", "astar", "--out", str(tmp_path)]
    every = CliRunner().invoke(app, base)
    assert every.exit_code == 0, every.output
    assert f"scatter drawn from every stored trial (3 planner specs on dataset {dataset[:12]}) of {db}" in every.stderr
    latest = CliRunner().invoke(app, [*base, "--latest"])
    assert latest.exit_code == 0 and "scatter drawn from run 2 (Table I, 2 planner specs" in latest.stderr


def test_the_python_api_rows_go_into_pandas(two_runs, small_dataset: Path) -> None:
    """What the docs promise: ``pandas.DataFrame(bench.rows())`` with ``satplanner[parquet]`` installed."""

    db, _ = two_runs
    frame = pd.DataFrame(Benchmark(["dijkstra", "apf"], [small_dataset], db, workers=1).rows())
    assert frame.groupby("planner")["success"].count().to_dict() == {"apf": 20, "dijkstra": 20}


def test_every_stored_trial_includes_those_no_run_recorded(tmp_path: Path) -> None:
    """An experiment stores trials without a run (its configurations registered), a test may register nothing."""
    registered, bare = resolve(PlannerSpec.parse("rrtstar:iterations=100")), resolve(PlannerSpec("astar"))
    with ResultsDB(tmp_path / "r.sqlite") as db:
        db.register([registered], "scale-data", 1, "experiment scale")
        db.add(registered, "scale-data", [TrialOutcome("t#0", True, 3, 30, 0.001)])
        db.add(bare, "other-data", [TrialOutcome("t#0", True, 3, 30, 0.001)])
        chosen = every_trial(db)
    assert [(k.label, k.family, k.config_hash, d) for k, d in chosen.pairs] == [
        ("rrtstar:iterations=100", "sample-based", registered.config_hash, "scale-data"),
        ("astar", "", bare.config_hash, "other-data"),
    ]
    assert chosen.what == "every stored trial (2 planner specs on 2 datasets)"


def test_runs_are_read_as_one_key_per_spec_and_a_table_is_of_one_dataset(tmp_path: Path) -> None:
    astar, dijkstra = resolve(PlannerSpec("astar")), resolve(PlannerSpec("dijkstra"))
    llm_like = dataclasses.replace(dijkstra, network_bound=True)  # as an LLM spec's run records it
    with ResultsDB(tmp_path / "r.sqlite") as db:
        first = db.start_run("table1", "data-1", [astar], "bench 1")
        second = db.start_run("table1", "data-1", [astar, llm_like], "bench 2")
        elsewhere = db.start_run("table1", "data-2", [astar], "bench 3")
        db.add(llm_like, "data-1", [TrialOutcome("t#0", True, 3, 30, 0.001)])
        both = of_runs([db.run(first), db.run(second)])
        assert [(k.label, d) for k, d in both.pairs] == [("astar", "data-1"), ("dijkstra", "data-1")]
        assert one_table([db.run(first), db.run(second)]).keys == [astar, llm_like]
        with pytest.raises(InputError, match="runs 1, 3 are on different datasets"):
            one_table([db.run(first), db.run(elsewhere)])
        assert [k.network_bound for k, _ in every_trial(db).pairs] == [True]  # read as its run recorded it
