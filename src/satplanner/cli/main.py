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
from rich.markup import escape

from satplanner.cli.bench import register as register_bench
from satplanner.cli.experiment import experiment_app
from satplanner.cli.figures import figures
from satplanner.cli.maps import export_plan, map_app, path_app
from satplanner.cli.robot import app as robot_app
from satplanner.cli.robot import execution_summary
from satplanner.cli.view import view
from satplanner.errors import InputError, SatplannerError
from satplanner.planners import Problem, make_planner, planner_class
from satplanner.world.hexgrid import Offset, parse_cell
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import read_map

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False)
err_console = Console(stderr=True)


def cell_arg(text: str, role: str) -> Offset:
    """Parse an ``X,Y`` odd-r offset cell from the command line."""
    try:
        return parse_cell(text)
    except ValueError as exc:
        raise InputError(f"bad --{role}: {exc}") from None


def planner_from_cli(name: str, options: list[str], **typed: object) -> object:
    """Build a registered planner from its name, ``key=value`` option strings and already typed options."""
    cls = planner_class(name)
    return make_planner(name, **cls.parse_options(options), **typed)


NO_PATH_EXIT = 1
"""``plan``'s exit code when the planner finds no path (bad input is 2)."""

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
    execute: Annotated[str, typer.Option(help="After planning, roll the path: none or sim (simulated robot)")] = "none",
    reasoner: Annotated[str | None, typer.Option(help="satplanner: reasoner name (default rule).")] = None,
    trace: Annotated[Path | None, typer.Option(help="satplanner: write the JSONL trace here.")] = None,
    no_memory: Annotated[bool, typer.Option("--no-memory", help="satplanner: ablate Memory.")] = False,
    no_aow: Annotated[bool, typer.Option("--no-aow", help="satplanner: window fixed at 1.")] = False,
    no_self_check: Annotated[bool, typer.Option("--no-self-check", help="satplanner: ablate Self-Check.")] = False,
    model: Annotated[str | None, typer.Option(help="LLM reasoners: model name.")] = None,
    base_url: Annotated[str | None, typer.Option(help="LLM reasoners: base URL (default $OPENAI_BASE_URL).")] = None,
    llm_cache: Annotated[Path | None, typer.Option(help="LLM reasoners: SQLite response cache.")] = None,
    local_model: Annotated[Path | None, typer.Option(help="LLM reasoners: serve this GGUF locally.")] = None,
    llm_retries: Annotated[int | None, typer.Option(help="LLM reasoners: SDK retries (429, 5xx, timeouts).")] = None,
    llm_timeout: Annotated[float | None, typer.Option(help="LLM reasoners: seconds per attempt.")] = None,
    llm_option: Annotated[list[str] | None, typer.Option(help="LLM reasoners: option KEY=VALUE (repeatable).")] = None,
    export: Annotated[
        Path | None, typer.Option(help="Also write the path in metres: .csv, .geojson, .path or a ROS 2 bag dir.")
    ] = None,
) -> None:
    """Plan one path on MAP from --start to --goal with --planner.

    Exit code 0 when a path was found, 1 when the planner found none, 2 on bad input.
    """
    from satplanner.agent.progress import stderr_lines
    from satplanner.llm.options import llm_cli_options
    from satplanner.planners.satplanner import agent_cli_options

    if execute not in ("none", "sim"):
        raise InputError(f"unknown --execute {execute!r} (choose none or sim)")
    hexmap = read_map(map_file, reinterpret_octile=octile)
    try:
        problem = Problem(hexmap, cell_arg(start, "start"), cell_arg(goal, "goal"))
    except InputError as exc:
        raise InputError(exc.cause, map_file) from None
    extra = agent_cli_options(planner, reasoner, trace, no_memory, no_aow, no_self_check)
    llm = llm_cli_options(
        planner, reasoner, model, base_url, llm_cache, local_model, llm_retries, llm_timeout, llm_option or []
    )
    chosen = planner_from_cli(planner, [*extra, *(option or [])], **llm)
    if trace is not None:
        chosen.trace_to(trace)  # type: ignore[attr-defined]
    try:
        with stderr_lines():  # an LLM reasoner's turns, one line each on stderr
            result = chosen.plan(problem)  # type: ignore[attr-defined]
    finally:
        getattr(chosen, "close", lambda: None)()  # stops a --local-model server
    execution = None
    if execute == "sim" and result.success:
        from satplanner.robot.simulation import simulate

        execution = simulate(result.path).metrics
    if as_json:
        typer.echo(json.dumps({**result.to_dict(), **({"execution": execution} if execute == "sim" else {})}))
    else:
        status = "[green]success[/]" if result.success else f"[red]no path[/] ({result.failure_reason})"
        Console().print(
            f"{result.planner}: {status}  length={result.path_length}  search_space={result.search_space}  "
            f"time={result.wall_time_s * 1000:.2f} ms (one-off load {result.load_time_s * 1000:.0f} ms)",
            soft_wrap=True,
        )
        if execution is not None:
            typer.echo(execution_summary(execution))
    if not result.success:
        raise typer.Exit(NO_PATH_EXIT)
    if export is not None:
        export_plan(result.path, map_file, export)


@app.command()
def dataset(
    out: Annotated[Path, typer.Option(help="Output directory for the .map and .scen files.")],
    maps: Annotated[int, typer.Option(min=1, help="Number of random maps.")] = 100,
    pairs: Annotated[int, typer.Option(min=1, help="Start-goal pairs per map.")] = 10,
    seed: Annotated[int, typer.Option(help="Random seed (same seed and arguments: byte-identical files).")] = 0,
    generator: Annotated[
        list[str] | None,
        typer.Option("--generator", "-g", help="Generator setting KEY=VALUE (repeatable), e.g. width=22 walls=3."),
    ] = None,
    for_map: Annotated[
        Path | None,
        typer.Option("--for-map", metavar="MAP", help="Instead: PAIRS seeded start-goal pairs on this .map file."),
    ] = None,
) -> None:
    """Write the paper's evaluation set: MAPS random maps x PAIRS start-goal pairs (.map + .scen).

    With --for-map MAP: PAIRS start-goal pairs on MAP instead (drawn like the dataset's; -g min_distance=N applies).
    """
    from satplanner.world.dataset import dataset_hash, generator_config, write_dataset, write_pairs_for_map

    cfg = generator_config(generator or [])
    if for_map is not None:
        scen = write_pairs_for_map(for_map, out, pairs, seed, cfg)
        n = len(scen.read_text(encoding="utf-8").splitlines()) - 1
        typer.echo(f"wrote {n} trials on {for_map.name} to {scen} (dataset sha256 {dataset_hash([scen])[:16]})")
        return
    scens = write_dataset(out, maps, pairs, seed, cfg)
    typer.echo(f"wrote {maps} maps and {maps * pairs} trials to {out} (dataset sha256 {dataset_hash(scens)[:16]})")


@app.command()
def render(
    out: Annotated[Path, typer.Option(help="Output picture (.png or .svg; .gif with --trace).")],
    map_file: Annotated[Path | None, typer.Argument(metavar="[MAP]", help="A .map file (type hex-odd-r).")] = None,
    trace: Annotated[
        Path | None, typer.Option(help="Draw this SATPlanner trace (JSONL) as Fig. 5-like panels.")
    ] = None,
    scen: Annotated[Path | None, typer.Option(help="Take start and goal from this .scen file.")] = None,
    index: Annotated[int, typer.Option(help="Problem index within --scen.")] = 0,
    start: Annotated[str | None, typer.Option(help="Start cell X,Y (odd-r offset).")] = None,
    goal: Annotated[str | None, typer.Option(help="Goal cell X,Y (odd-r offset).")] = None,
    planner: Annotated[str, typer.Option(help="Comma-separated planners whose paths to draw.")] = "",
    shade: Annotated[str | None, typer.Option(help="Planner whose explored cells are shaded.")] = None,
    octile: Annotated[bool, typer.Option(help="Read a MovingAI 'type octile' map as hex-odd-r.")] = False,
    turn: Annotated[int | None, typer.Option(help="With --trace: this turn beside its prompt and answer.")] = None,
) -> None:
    """Draw MAP as hexagons with start, goal, planners' paths and one planner's explored cells (or a --trace)."""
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
    problem = _render_problem(hexmap, map_file, scen, index, start, goal)
    names = [n for n in planner.split(",") if n.strip()]
    if shade and shade not in names:
        names.append(shade)
    if problem is None:
        if names:
            raise InputError("--planner needs a problem: give --scen or --start and --goal")
        render_problem(hexmap, None, None, [], out)
    else:
        results = [make_planner(n.strip()).plan(problem) for n in names]
        render_problem(hexmap, problem.start, problem.goal, results, out, shade=shade)
    typer.echo(f"wrote {out}")


def _render_problem(
    hexmap: HexMap, map_file: Path, scen: Path | None, index: int, start: str | None, goal: str | None
) -> Problem | None:
    """The problem to draw: from --scen/--index, from --start/--goal, or none (map only)."""
    from satplanner.world.scenario import load_trials

    if scen is not None:
        trials = [t for t in load_trials(scen) if t.hexmap == hexmap]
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


register_bench(app)
app.add_typer(experiment_app, name="experiment")
app.command()(figures)
app.add_typer(robot_app, name="robot")
app.add_typer(map_app, name="map")
app.add_typer(path_app, name="path")
app.command()(view)


@app.callback()
def _root() -> None:
    """satplanner: semantic path planning on hexagonal grids (SATPlanner, its baselines and benchmark)."""


def main() -> None:
    """Console-script entry point with the project's error boundary (exit 2 on bad input)."""
    try:
        app(prog_name="satplanner")
    except SatplannerError as exc:
        err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
        sys.exit(2)
