"""Validate once, at the edge: a benchmark builds each planner spec once, a command opens its results database once."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest
from benchutil import invoke

from satplanner.bench import Benchmark
from satplanner.bench.benchmark import Benchmark as BenchmarkClass
from satplanner.planners import make_planner
from satplanner.planners.base import Planner
from satplanner.spec import Configurable


@pytest.fixture
def builds(monkeypatch: pytest.MonkeyPatch) -> Counter[str]:
    """Planners built (their options checked) from here on, by planner name."""
    counted: Counter[str] = Counter()
    init = Configurable.__init__

    def counting(self: Configurable, **options: object) -> None:
        if isinstance(self, Planner):
            counted[self.name] += 1
        init(self, **options)

    monkeypatch.setattr(Configurable, "__init__", counting)
    return counted


def test_a_benchmark_builds_each_spec_once(
    small_dataset: Path, tmp_path: Path, builds: Counter[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test")  # the LLM spec's up-front check passes, on the same planner
    specs = ["astar", "dstar-lite", "rrtstar:iterations=50", "satplanner:memory=false,reasoner=llm(model=o1)"]
    bench = Benchmark(specs, [small_dataset], tmp_path / "r.sqlite")
    assert builds == {"astar": 1, "dstar-lite": 1, "rrtstar": 1, "satplanner": 1}
    assert [k.network_bound for k in bench.keys] == [False, False, False, True]
    builds.clear()
    Benchmark(["dstar-lite", "satplanner"], [small_dataset], tmp_path / "r.sqlite", executor="kinematic")
    assert builds == {"dstar-lite": 1, "satplanner": 1}


def test_a_built_planner_is_taken_as_it_is(small_dataset: Path, tmp_path: Path, builds: Counter[str]) -> None:
    planner = make_planner("rrtstar:iterations=50")
    builds.clear()
    bench = Benchmark([planner, "rrtstar:iterations=50"], [small_dataset], tmp_path / "r.sqlite")
    assert not builds and [k.label for k in bench.keys] == ["rrtstar:iterations=50"]  # one spec, not built again


def test_bench_builds_the_default_planners_once_before_running(
    small_dataset: Path, tmp_path: Path, builds: Counter[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    before_run: Counter[str] = Counter()
    run = BenchmarkClass.run

    def counted_run(self: BenchmarkClass, *args: object, **kwargs: object) -> object:
        before_run.update(builds)
        return run(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(BenchmarkClass, "run", counted_run)
    db = str(tmp_path / "r.sqlite")
    invoke("bench", "--scen", str(small_dataset), "--db", db, "--executor", "kinematic", "--limit", "1", "-q")
    assert before_run and set(before_run.values()) == {1}, before_run  # every registered planner, built once


@pytest.fixture
def opens(monkeypatch: pytest.MonkeyPatch) -> Counter[str]:
    """Results databases opened and whole-file checks (``PRAGMA integrity_check``) run from here on."""
    from satplanner.bench.store import ResultsDB

    counted: Counter[str] = Counter()
    init, check = ResultsDB.__init__, ResultsDB._check

    def counting_init(self: ResultsDB, *args: object, **kwargs: object) -> None:
        counted["opens"] += 1
        init(self, *args, **kwargs)  # type: ignore[arg-type]

    def counting_check(self: ResultsDB) -> None:
        counted["integrity checks"] += 1
        check(self)

    monkeypatch.setattr(ResultsDB, "__init__", counting_init)
    monkeypatch.setattr(ResultsDB, "_check", counting_check)
    return counted


def test_bench_opens_the_results_database_once(small_dataset: Path, tmp_path: Path, opens: Counter[str]) -> None:
    db, rows = tmp_path / "r.sqlite", tmp_path / "trials.csv"
    invoke(
        "bench", "--scen", str(small_dataset), "--planner", "astar,dijkstra", "--db", str(db), "--csv", str(rows), "-q"
    )
    assert opens == {"opens": 1, "integrity checks": 1}  # run, table and the trial export share the one store
    assert len(rows.read_text().splitlines()) == 1 + 40
    opens.clear()
    invoke("figures", "--scen", str(small_dataset), "--db", str(db), "--planner", "astar", "--out", str(tmp_path / "f"))
    assert opens == {"opens": 1, "integrity checks": 1}  # the run to draw and its scatter
