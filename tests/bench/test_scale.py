"""The scale experiment: seeded maps, pairs of the lengths it claims, fitted exponents, stored and resumed results."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from satplanner.bench import scale
from satplanner.bench.specs import PlannerSpec
from satplanner.bench.store import ResultsDB
from satplanner.world.graphsearch import bfs_distances

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("kind", scale.KINDS)
def test_maps_are_seeded_and_pairs_have_the_asked_length(kind: str) -> None:
    a, b = scale.make_map(kind, 64, seed=0), scale.make_map(kind, 64, seed=0)
    assert a == b and abs(a.width - 64) <= 1
    start, goal, optimal = scale.pair_at(a, 15)
    assert int(bfs_distances(a, start)[goal[1], goal[0]]) == optimal
    assert abs(optimal - 15) <= 2


def test_unknown_kind_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown map kind"):
        scale.make_map("caves", 64, 0)


def test_slope_recovers_the_exponent() -> None:
    xs = [10.0, 100.0, 1000.0]
    assert scale.slope(xs, [3 * x**1.5 for x in xs]) == pytest.approx(1.5)
    assert scale.slope([5.0, 5.0], [1.0, 2.0]) is None


def test_run_stores_every_trial_and_a_rerun_measures_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    specs = [PlannerSpec.of("astar-hex"), PlannerSpec.of("dstar-lite", max_steps=scale.BUDGET)]
    with ResultsDB(tmp_path / "r.sqlite") as db:
        rows = scale.run(specs, (64,), (20,), db)
    ids = scale.trial_ids((64,), (20,))
    assert ids == [t.trial_id for t in scale.trials((64,), (20,))]
    unknown_map = [i for i in ids if i.startswith(scale.UNKNOWN_MAP_KINDS)]  # D* Lite skips the maze
    assert len(unknown_map) < len(ids) and len(rows) == len(ids) + len(unknown_map)
    assert all(r.success for r in rows)
    hexrows = [r for r in rows if r.planner == "astar-hex"]
    assert all(r.scipy_bfs_s is not None and r.networkx_s is not None for r in hexrows)
    assert all(r.peak_mb is not None and r.peak_mb > 0 for r in rows if r.planner == "dstar-lite")

    def fail(*_: object) -> None:
        raise AssertionError("a stored trial was measured again")

    monkeypatch.setattr(scale, "_measure", fail)
    with ResultsDB(tmp_path / "r.sqlite") as db:
        assert scale.run(specs, (64,), (20,), db) == rows
    summary = scale.summary(rows)
    assert summary["ratios"]["maze"]["scipy_bfs_over_astar_hex"] > 0


@pytest.mark.slow
def test_quick_command_prints_and_writes_the_figure(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "satplanner", "experiment", "scale", "--quick", "--quiet", "--json"]
    cmd += ["--db", str(tmp_path / "r.sqlite"), "--out", str(tmp_path / "fig")]
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert set(summary["exponents"]) == {"astar", "astar-hex", "dijkstra", "dstar-lite", "satplanner"}
    assert (tmp_path / "fig" / "scale.png").stat().st_size > 0
