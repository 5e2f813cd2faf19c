"""The closed-loop experiment on the kinematic robot: the navigation arrives; the open-loop replay rolls its cells."""

from __future__ import annotations

from pathlib import Path

from satplanner.planners import make_planner
from satplanner.robot.loop_experiment import plot_loop, run_loop_experiment, serpentine


def test_serpentine_is_one_long_way_round() -> None:
    world, start, goal = serpentine(8, 3)
    assert world.is_free(start) and world.is_free(goal) and (world.width, world.height) == (8, 12)


def test_closed_loop_navigation_and_open_loop_replay(tmp_path: Path) -> None:
    world, start, goal = serpentine(8, 1)
    planner = make_planner("dstar-lite")
    result, closed, open_run = run_loop_experiment(world, start, goal, planner, "kinematic")  # type: ignore[arg-type]
    assert result.success and closed.cells == result.path and open_run.cells == closed.cells
    assert closed.off_target == [] and closed.metrics["rolls"] == 2 * (len(closed.cells) - 1)
    assert 0 < closed.max_deviation < 0.5  # strut lengths: the centre stays inside the cells' corridor
    assert closed.metrics["executor_cpu_ms_per_move"] > 0
    plot_loop(world, closed, open_run, open_run.metrics["mapping"], tmp_path / "loop.png")
    assert (tmp_path / "loop.png").stat().st_size > 10_000
