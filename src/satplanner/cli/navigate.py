"""``satplanner navigate``: an agent against a robot on the LAN that carries its world and its LiDAR.

The robot (``satplanner robot serve --world MAP --start X,Y``) says where it is and what its
LiDAR sees; the planner decides one move at a time and the Controller rolls it over the
authenticated link (:class:`~satplanner.robot.remote.RemoteExecutor`). The navigation starts
wherever the robot is, so a rerun after a stop continues from the cell the robot stopped in.

Exit codes: 0 at the goal, 1 when the robot stopped or the planner gave up (the message says
where the robot is), 2 on bad input (bad address, goal, planner spec, or a refused key).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from satplanner.cli.robot import KeyFileOption, KeyOption, RobotOption, address_arg, read_key
from satplanner.errors import InputError


def navigate(
    robot: RobotOption,
    goal: Annotated[str, typer.Option(help="Goal cell X,Y (odd-r offset) on the robot's world.")],
    planner: Annotated[str, typer.Option(help="Sensing planner spec NAME[:KEY=VALUE,...].")] = "satplanner",
    trace: Annotated[Path | None, typer.Option(help="satplanner: write the JSONL trace here.")] = None,
    key: KeyOption = None,
    key_file: KeyFileOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON object: plan --json fields + execution.")] = False,
) -> None:
    """Navigate the robot at --robot to --goal, sensing and deciding one move at a time (exit 1 if it stopped)."""
    from satplanner.bench.specs import PlannerSpec
    from satplanner.planners.base import OnlinePlanner
    from satplanner.robot.protocol import LinkError
    from satplanner.robot.remote import RemoteExecutor
    from satplanner.sim.executor import NavigationProblem
    from satplanner.world.hexgrid import parse_cell

    try:
        target = parse_cell(goal)
    except ValueError as exc:
        raise InputError(f"bad --goal: {exc}") from None
    chosen = PlannerSpec.parse(planner).build()
    if not isinstance(chosen, OnlinePlanner):
        raise InputError(f"--planner {chosen.name!r} reads the whole map; navigate needs a sensing planner")
    if trace is not None:
        if not chosen.writes_trace:
            raise InputError(f"--trace only applies to satplanner, not {chosen.name!r}")
        chosen.trace_to(trace)
    executor = RemoteExecutor(address_arg(robot, "--robot"), read_key(key, key_file))
    try:
        start = executor.connect()
    except LinkError as exc:
        raise InputError(str(exc)) from None
    w, h = executor.map_size
    if not (0 <= target[0] < w and 0 <= target[1] < h):
        executor.finish()
        raise InputError(f"--goal {target} is off the robot's {w}x{h} world")
    try:
        result = chosen.drive(executor, NavigationProblem(start, target, executor.map_size))
    finally:
        execution = executor.finish()
        chosen.close()
    report: dict[str, Any] = {**result.to_dict(), "start": list(start), "execution": execution}
    if as_json:
        typer.echo(json.dumps(report))
    else:
        link = execution["link"]
        state = "reached the goal" if result.success else f"did not reach the goal ({result.failure_reason})"
        typer.echo(
            f"{result.planner}: {state} from {tuple(start)} in {execution['moves']} moves, {execution['rolls']} rolls; "
            f"off-target arrivals {len(execution['off_target'])}, max deviation {_num(execution['max_deviation'])} L; "
            f"link: {link['cable_commands']} cable commands, {link['retransmissions']} retransmissions, "
            f"{link['reconnects']} reconnects"
        )
    if not result.success:
        where, move = execution["position"], execution["interrupted_move"]
        maybe = "" if move is None else f" (its move to {tuple(move)} may have completed)"
        typer.echo(
            f"the robot was last in cell {tuple(where)}{maybe}; rerun navigate to continue from where it is", err=True
        )
        raise typer.Exit(1)


def _num(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f}"
