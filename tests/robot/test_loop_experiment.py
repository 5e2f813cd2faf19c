"""The closed-loop experiment on the kinematic robot: the navigation arrives; the open-loop replay rolls its cells."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from satplanner.cli.main import app
from satplanner.errors import InputError
from satplanner.planners import make_planner
from satplanner.robot.faultlink import Faults
from satplanner.robot.loop_experiment import navigate_over_faulty_link, plot_loop, run_loop_experiment, serpentine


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


def test_over_a_lossy_link_every_command_runs_exactly_once() -> None:
    rows = navigate_over_faulty_link(1, Faults(loss=0.2, duplicate=0.2, reorder=0.2), make_planner("dstar-lite"),
                                     bytes.fromhex("6c6f6f702d6c696e6b2d746573742d31"))  # type: ignore[arg-type]  # fmt: skip
    (row,) = rows
    assert row["success"] and row["executed_twice"] == 0
    assert row["commands_sent"] == row["commands_executed"] == 2 * row["rolls_reported"]
    assert row["faults"].get("up:lost", 0) + row["faults"].get("down:lost", 0) > 0  # the link really lost datagrams


def test_robot_loop_refuses_an_unknown_backend_and_a_map_reading_planner() -> None:
    """The CLI's main() prints these as one line and exits 2 (tests/cli checks that path for every InputError)."""
    runner = CliRunner()
    bad = runner.invoke(app, ["experiment", "robot-loop", "--backend", "lego"])
    assert isinstance(bad.exception, InputError) and "unknown --backend 'lego'" in str(bad.exception)
    known = runner.invoke(app, ["experiment", "robot-loop", "--planner", "astar"])
    assert isinstance(known.exception, InputError) and "sensing planner" in str(known.exception)
    model = runner.invoke(app, ["experiment", "robot-loop", "--prediction", "psychic"])
    assert isinstance(model.exception, InputError) and "unknown --prediction 'psychic'" in str(model.exception)


@pytest.mark.slow
def test_with_a_model_the_robot_does_not_match_the_open_loop_drifts_and_the_closed_loop_does_not() -> None:
    """MuJoCo rolled by a Controller predicting ideal rigid rolling (no slip): about 12 s of physics."""
    world, start, goal = serpentine(8, 1)
    result, closed, open_run = run_loop_experiment(world, start, goal, make_planner("satplanner"), "mujoco", "rigid")  # type: ignore[arg-type]
    assert result.success and closed.off_target == []
    assert len(open_run.off_target) >= len(open_run.cells) // 2  # open loop: most moves end in another cell
    assert open_run.max_deviation > closed.max_deviation + 0.3
