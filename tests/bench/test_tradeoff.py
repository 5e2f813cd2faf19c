"""The trade-off experiment: paired ratios, what counts as cells used, the paper's points, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from benchutil import invoke

from figure_checks import assert_real_figure
from satplanner.bench.paper import TABLE_I, TABLE_II
from satplanner.bench.specs import PlannerSpec, resolve
from satplanner.bench.tradeoff import (
    TradeoffPoint,
    cells_used,
    dominance,
    footprint,
    paper_points,
    point_detail,
    tradeoff_point,
)
from satplanner.spec import Spec


def outcome(trial: str, success: bool, path: int | None, space: int | None, **details: int) -> dict:
    return {"trial_id": trial, "success": success, "path_length": path, "search_space": space, "details": details}


REFERENCE = [outcome("a", True, 10, 100), outcome("b", True, 20, 300)]


def test_ratios_are_paired_over_the_solved_trials() -> None:
    """A failed trial drops out of both sums, so the point is not flattered by the easy trials alone."""
    own = [outcome("a", True, 12, 50), outcome("b", False, None, 80)]
    p = tradeoff_point(resolve(PlannerSpec.of("satplanner")), own, REFERENCE)
    assert p is not None
    assert (p.trials, p.solved) == (2, 1)
    assert p.path_ratio == pytest.approx(12 / 10)
    assert p.cells_ratio == pytest.approx(50 / 100)
    assert not p.in_target  # one trial unsolved


def test_observed_cells_count_for_unknown_map_planners() -> None:
    assert cells_used(outcome("a", True, 12, 999, observed_cells=40)) == 40
    assert cells_used(outcome("a", True, 12, 70)) == 70
    key = resolve(PlannerSpec.of("dstar-lite", lidar_range=2))
    p = tradeoff_point(
        key, [outcome("a", True, 10, 999, observed_cells=30), outcome("b", True, 20, 5, observed_cells=70)], REFERENCE
    )
    assert p is not None and p.cells_ratio == pytest.approx(100 / 400) and p.path_ratio == 1.0
    assert p.in_target and p.detail == "lidar_range=2"


def test_planner_without_search_space_is_not_placed() -> None:
    assert tradeoff_point(resolve(PlannerSpec.of("dwa")), [outcome("a", True, 10, None)], REFERENCE) is None


def test_detail_names_the_default_lidar_range() -> None:
    assert point_detail(resolve(PlannerSpec.of("dstar-lite"))).startswith("default (lidar_range=")
    assert point_detail(resolve(PlannerSpec.of("satplanner", aow=False))).startswith("aow=false")


def test_paper_points_are_normalised_by_the_papers_astar() -> None:
    table1, table2 = paper_points()
    assert table1.source == table2.source == "paper"
    assert table1.path_ratio == pytest.approx(TABLE_I["satplanner"].path_length / TABLE_I["astar"].path_length)
    assert table2.cells_ratio == pytest.approx(TABLE_II["full"].search_space / TABLE_I["astar"].search_space)
    assert not table1.in_target  # 63.59 / 101.33 = 0.628 > 0.60


def test_cli_writes_figure_and_json(small_dataset: Path, tmp_path: Path) -> None:
    out = tmp_path / "fig"
    text = invoke(
        "experiment", "tradeoff", "--scen", str(small_dataset), "--db", str(tmp_path / "r.sqlite"),
        "--planner", "satplanner,dstar-lite:lidar_range=1", "--workers", "1", "--out", str(out), "--json", "-q",
    )  # fmt: skip
    payload = json.loads(text)
    points = [TradeoffPoint(**{k: v for k, v in p.items() if k != "in_target"}) for p in payload["points"]]
    assert 0 < payload["window1_floor"] < 1  # the optimal path's footprint is smaller than A*'s expansions here
    assert [p.label for p in points] == [
        "satplanner", "dstar-lite:lidar_range=1", "paper, Table I", "paper, Table II"
    ]  # fmt: skip
    for p in points[:2]:
        assert p.source == "ours" and p.solved == p.trials == 20
        assert p.path_ratio >= 1.0  # nothing beats the optimum on the same trials
        assert p.trail_share is not None and 0 < p.trail_share <= 1  # every turn shows the robot's neighbours
    assert_real_figure(out / "tradeoff.png")
    assert json.loads((out / "tradeoff.json").read_text()) == json.loads(text)


def test_footprint_of_a_straight_path_and_at_the_edge() -> None:
    """A straight path of L moves in open space has a footprint of 7 + 3L; off-map cells do not count."""
    straight = [[x, 5] for x in range(3, 9)]  # 5 moves east
    assert footprint(straight, 20, 20) == 7 + 3 * 5
    assert footprint([[0, 0]], 20, 20) == 3  # the corner: itself, east, and one below (odd-r, even row)


def knob_point(label: str, path: float, cells: float, lidar: int = 6, on_knob: bool = True) -> TradeoffPoint:
    return TradeoffPoint(label, "satplanner", 10, 10, cells, path, 0, 0, lidar_range=lidar, on_knob=on_knob)


def dstar_point(r: int, path: float, cells: float) -> TradeoffPoint:
    return TradeoffPoint(f"dstar-lite:lidar_range={r}", "dstar-lite", 10, 10, cells, path, 0, 0, lidar_range=r)


def test_dominance_takes_the_shortest_knob_setting_within_half_the_cells_and_the_range() -> None:
    points = [
        dstar_point(6, 1.25, 2.0), dstar_point(20, 1.20, 4.0),
        knob_point("a", 1.24, 0.9), knob_point("b", 1.22, 1.1),  # b is shorter but uses more than half of 2.0
        knob_point("c", 1.19, 0.6, lidar=20),  # range 20: only against D* Lite at range 20
        knob_point("d", 1.10, 0.5, on_knob=False),  # an ablation, not a knob setting
    ]  # fmt: skip
    rows = {d.lidar_range: d for d in dominance(points, 6)}
    assert set(rows) == {6, 20}
    assert rows[6].best == "a" and rows[6].met
    assert rows[20].best == "c" and rows[20].met and rows[20].path == 1.19
    assert not dominance([dstar_point(6, 1.25, 2.0), knob_point("e", 1.30, 0.9)], 6)[0].met


def test_knob_points_are_recognised_from_their_options() -> None:
    ref = [outcome("a", True, 10, 100)]
    own = [outcome("a", True, 12, 50)]
    knob = tradeoff_point(
        resolve(PlannerSpec.of("satplanner", reasoner=Spec("rule", (("lookahead", 3),)), lidar_range=10)), own, ref
    )
    ablation = tradeoff_point(resolve(PlannerSpec.of("satplanner", aow=False)), own, ref)
    assert knob is not None and knob.on_knob and knob.lidar_range == 10
    assert ablation is not None and not ablation.on_knob and ablation.lidar_range == 6
