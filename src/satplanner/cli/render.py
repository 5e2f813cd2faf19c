"""``satplanner render``: a map drawn as hexagons with planners' paths, or a SATPlanner trace as panels.

matplotlib and the planners are imported inside the command: ``satplanner render --help`` pays only for typer.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from satplanner.cli.bench import MapsRootOpt
from satplanner.cli.outputs import in_existing_folder
from satplanner.cli.plan import cell_arg
from satplanner.errors import InputError

if TYPE_CHECKING:
    from satplanner.planners import Problem
    from satplanner.world.hexmap import HexMap


def render(
    out: Annotated[
        Path, typer.Option(callback=in_existing_folder, help="Output picture (.png or .svg; .gif with --trace).")
    ],
    map_file: Annotated[Path | None, typer.Argument(metavar="[MAP]", help="A .map file (type hex-odd-r).")] = None,
    trace: Annotated[
        Path | None, typer.Option(help="Draw this SATPlanner trace (JSONL) as Fig. 5-like panels.")
    ] = None,
    scen: Annotated[Path | None, typer.Option(help="Take start and goal from this .scen file.")] = None,
    index: Annotated[int, typer.Option(help="Problem index within --scen.")] = 0,
    maps_root: MapsRootOpt = None,
    start: Annotated[str | None, typer.Option(help="Start cell X,Y (odd-r offset).")] = None,
    goal: Annotated[str | None, typer.Option(help="Goal cell X,Y (odd-r offset).")] = None,
    planner: Annotated[str, typer.Option(help="Planner specs whose paths to draw, comma-separated.")] = "",
    shade: Annotated[str | None, typer.Option(help="Planner spec whose explored cells are shaded.")] = None,
    octile: Annotated[bool, typer.Option(help="Read a MovingAI 'type octile' map as hex-odd-r.")] = False,
    turn: Annotated[int | None, typer.Option(help="With --trace: this turn beside its prompt and answer.")] = None,
) -> None:
    """Draw MAP as hexagons with start, goal, planners' paths and one planner's explored cells (or a --trace)."""
    from satplanner.bench.specs import PlannerSpec, parse_spec_list
    from satplanner.world.mapio import read_map
    from satplanner.world.render import render_problem

    if trace is not None and turn is not None:
        from satplanner.llm.turn_view import render_llm_turn

        typer.echo(f"wrote {render_llm_turn(trace, turn, out)}")
        return
    if trace is not None:
        from satplanner.agent.trace_render import render_trace

        typer.echo(f"wrote {render_trace(trace, out)}")
        return
    if map_file is None:
        raise InputError("give a MAP to draw, or --trace FILE")
    if out.suffix.lower() not in (".png", ".svg"):
        raise InputError(f"--out must end in .png or .svg, got {out.name!r}")
    hexmap = read_map(map_file, reinterpret_octile=octile)
    problem = _render_problem(hexmap, map_file, scen, index, start, goal, maps_root)
    specs = parse_spec_list(planner)
    shaded = PlannerSpec.parse(shade) if shade else None
    if shaded is not None and shaded not in specs:
        specs.append(shaded)
    if problem is None:
        if specs:
            raise InputError("--planner needs a problem: give --scen or --start and --goal")
        render_problem(hexmap, None, None, [], out)
    else:
        results = [s.build().plan(problem) for s in specs]
        render_problem(hexmap, problem.start, problem.goal, results, out, shade=shaded and shaded.name)
    typer.echo(f"wrote {out}")


def _render_problem(
    hexmap: HexMap,
    map_file: Path,
    scen: Path | None,
    index: int,
    start: str | None,
    goal: str | None,
    maps_root: Path | None = None,
) -> Problem | None:
    """The problem to draw: from --scen/--index (its maps under ``maps_root``), from --start/--goal, or none."""
    from satplanner.planners import Problem
    from satplanner.world.scenario import load_trials

    if scen is not None:
        trials = [t for t in load_trials(scen, maps_root=maps_root) if t.hexmap == hexmap]
        if not 0 <= index < len(trials):
            raise InputError(f"{scen} has no problem {index} on {map_file} ({len(trials)} problems on that map)")
        return Problem(hexmap, trials[index].start, trials[index].goal)
    if (start is None) != (goal is None):
        raise InputError("give both --start and --goal, or neither")
    if start is None or goal is None:
        return None
    try:
        return Problem(hexmap, cell_arg(start, "start"), cell_arg(goal, "goal"))
    except InputError as exc:
        raise InputError(exc.cause, map_file) from None
