"""``satplanner plan``: one path on one map with one planner.

The planners, maps and rich are imported inside the command: ``satplanner plan --help`` pays only for typer.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from satplanner.errors import InputError

if TYPE_CHECKING:
    from satplanner.world.hexgrid import Offset


def cell_arg(text: str, role: str) -> Offset:
    """Parse an ``X,Y`` odd-r offset cell from the command line."""
    from satplanner.world.hexgrid import parse_cell

    try:
        return parse_cell(text)
    except ValueError as exc:
        raise InputError(f"bad --{role}: {exc}") from None


NO_PATH_EXIT = 1
"""``plan``'s exit code when the planner finds no path (bad input is 2)."""


def plan(
    map_file: Annotated[Path, typer.Argument(metavar="MAP", help="A .map file (type hex-odd-r).")],
    start: Annotated[str, typer.Option(help="Start cell X,Y (odd-r offset).")],
    goal: Annotated[str, typer.Option(help="Goal cell X,Y (odd-r offset).")],
    planner: Annotated[
        str,
        typer.Option(
            help="Planner spec NAME[:KEY=VALUE,...], e.g. rrtstar:iterations=100 or "
            "'satplanner:memory=false,reasoner=llm(model=o1)' (satplanner planners lists every option)."
        ),
    ] = "astar",
    octile: Annotated[bool, typer.Option(help="Read a MovingAI 'type octile' map as hex-odd-r.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")] = False,
    execute: Annotated[str, typer.Option(help="After planning, roll the path: none or sim (simulated robot)")] = "none",
    trace: Annotated[Path | None, typer.Option(help="satplanner: write the JSONL trace here.")] = None,
    export: Annotated[
        Path | None, typer.Option(help="Also write the path in metres: .csv, .geojson, .path or a ROS 2 bag dir.")
    ] = None,
) -> None:
    """Plan one path on MAP from --start to --goal with --planner.

    Exit code 0 when a path was found, 1 when the planner found none, 2 on bad input.
    """
    from rich.console import Console
    from rich.markup import escape

    from satplanner.agent.progress import stderr_lines
    from satplanner.cli.maps import export_plan
    from satplanner.cli.robot import execution_summary
    from satplanner.planners import Problem, make_planner
    from satplanner.world.mapio import read_map

    if execute not in ("none", "sim"):
        raise InputError(f"unknown --execute {execute!r} (choose none or sim)")
    chosen = make_planner(planner)
    if trace is not None:
        if not chosen.writes_trace:
            raise InputError(f"--trace applies to the satplanner planner, not {chosen.name!r}")
        chosen.trace_to(trace)
    hexmap = read_map(map_file, reinterpret_octile=octile)
    try:
        problem = Problem(hexmap, cell_arg(start, "start"), cell_arg(goal, "goal"))
    except InputError as exc:
        raise InputError(exc.cause, map_file) from None
    try:
        with stderr_lines():  # an LLM reasoner's turns, one line each on stderr
            result = chosen.plan(problem)
    finally:
        chosen.close()  # stops a local_model server
    execution = None
    if execute == "sim" and result.success:
        from satplanner.robot.simulation import simulate

        execution = simulate(result.path).metrics
    if as_json:
        typer.echo(json.dumps({**result.to_dict(), **({"execution": execution} if execute == "sim" else {})}))
    else:
        status = "[green]success[/]" if result.success else f"[red]no path[/] ({escape(str(result.failure_reason))})"
        Console(emoji=False).print(
            f"{escape(result.planner)}: {status}  length={result.path_length}  search_space={result.search_space}  "
            f"time={result.wall_time_s * 1000:.2f} ms (one-off load {result.load_time_s * 1000:.0f} ms)",
            soft_wrap=True,
        )
        if execution is not None:
            typer.echo(execution_summary(execution))
    if not result.success:
        raise typer.Exit(NO_PATH_EXIT)
    if export is not None:
        export_plan(result.path, map_file, export)
