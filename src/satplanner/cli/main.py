"""The ``satplanner`` command: typer app, shared option parsing and the error boundary.

Every :class:`~satplanner.errors.SatplannerError` is printed as ``error: <cause>`` on
stderr with exit code 2, never as a traceback.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from satplanner.errors import InputError, SatplannerError
from satplanner.hexgrid import Offset, parse_cell
from satplanner.mapio import read_map
from satplanner.planners import Problem, make_planner, planner_class

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False)
err_console = Console(stderr=True)


def cell_arg(text: str, role: str) -> Offset:
    """Parse an ``X,Y`` odd-r offset cell from the command line."""
    try:
        return parse_cell(text)
    except ValueError as exc:
        raise InputError(f"bad --{role}: {exc}") from None


def planner_from_cli(name: str, options: list[str]) -> object:
    """Build a registered planner from its name and ``key=value`` option strings."""
    cls = planner_class(name)
    return make_planner(name, **cls.parse_options(options))


OptionList = Annotated[list[str] | None, typer.Option("--option", "-o", help="Planner option KEY=VALUE (repeatable).")]


@app.command()
def plan(
    map_file: Annotated[Path, typer.Argument(metavar="MAP", help="A .map file (type hex-odd-r).")],
    start: Annotated[str, typer.Option(help="Start cell X,Y (odd-r offset).")],
    goal: Annotated[str, typer.Option(help="Goal cell X,Y (odd-r offset).")],
    planner: Annotated[str, typer.Option(help="Registered planner name.")] = "astar",
    option: OptionList = None,
    octile: Annotated[bool, typer.Option(help="Read a MovingAI 'type octile' map as hex-odd-r.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")] = False,
) -> None:
    """Plan one path on MAP from --start to --goal with --planner."""
    hexmap = read_map(map_file, reinterpret_octile=octile)
    try:
        problem = Problem(hexmap, cell_arg(start, "start"), cell_arg(goal, "goal"))
    except InputError as exc:
        raise InputError(exc.cause, map_file) from None
    result = planner_from_cli(planner, option or []).plan(problem)  # type: ignore[attr-defined]
    if as_json:
        typer.echo(json.dumps(result.to_dict()))
        return
    status = "[green]success[/]" if result.success else f"[red]no path[/] ({result.failure_reason})"
    Console().print(
        f"{result.planner}: {status}  length={result.path_length}  search_space={result.search_space}  "
        f"time={result.wall_time_s * 1000:.2f} ms"
    )


@app.callback()
def _root() -> None:
    """satplanner: semantic path planning on hexagonal grids (SATPlanner, its baselines and benchmark)."""


def main() -> None:
    """Console-script entry point with the project's error boundary (exit 2 on bad input)."""
    try:
        app(prog_name="satplanner")
    except SatplannerError as exc:
        err_console.print(f"[bold red]error:[/] {exc}", highlight=False)
        sys.exit(2)
