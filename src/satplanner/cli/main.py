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

from satplanner import __version__
from satplanner.bench.specs import PlannerSpec, parse_spec_list
from satplanner.cli.bench import register as register_bench
from satplanner.cli.catalog import planners
from satplanner.cli.experiment import experiment_app
from satplanner.cli.figures import figures
from satplanner.cli.maps import export_plan, map_app, path_app
from satplanner.cli.navigate import navigate
from satplanner.cli.robot import app as robot_app
from satplanner.cli.robot import execution_summary
from satplanner.cli.view import view
from satplanner.errors import InputError, SatplannerError
from satplanner.planners import Problem, make_planner
from satplanner.spec import Spec, format_spec, parse_assignments, parse_spec
from satplanner.world.hexgrid import Offset, parse_cell
from satplanner.world.hexmap import HexMap
from satplanner.world.mapio import read_map

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False)
err_console = Console(stderr=True, emoji=False, soft_wrap=True)
"""Errors on stderr; user text in them is escaped (no markup) and ``:name:`` is never an emoji."""


def cell_arg(text: str, role: str) -> Offset:
    """Parse an ``X,Y`` odd-r offset cell from the command line."""
    try:
        return parse_cell(text)
    except ValueError as exc:
        raise InputError(f"bad --{role}: {exc}") from None


_LEGACY = "Replaced by the planner spec (see --planner); refused with the spec to write."


NO_PATH_EXIT = 1
"""``plan``'s exit code when the planner finds no path (bad input is 2)."""


def _legacy(flag: str) -> typer.models.OptionInfo:
    """A hidden option kept only to refuse an old spelling with the spec that replaces it."""
    return typer.Option(flag, hidden=True, help=_LEGACY)


@app.command()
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
    option: Annotated[list[str] | None, _legacy("--option")] = None,
    option_short: Annotated[list[str] | None, _legacy("-o")] = None,
    reasoner: Annotated[str | None, _legacy("--reasoner")] = None,
    no_memory: Annotated[bool, _legacy("--no-memory")] = False,
    no_aow: Annotated[bool, _legacy("--no-aow")] = False,
    no_self_check: Annotated[bool, _legacy("--no-self-check")] = False,
    model: Annotated[str | None, _legacy("--model")] = None,
    base_url: Annotated[str | None, _legacy("--base-url")] = None,
    llm_cache: Annotated[str | None, _legacy("--llm-cache")] = None,
    local_model: Annotated[str | None, _legacy("--local-model")] = None,
    llm_retries: Annotated[str | None, _legacy("--llm-retries")] = None,
    llm_timeout: Annotated[str | None, _legacy("--llm-timeout")] = None,
    llm_option: Annotated[list[str] | None, _legacy("--llm-option")] = None,
    export: Annotated[
        Path | None, typer.Option(help="Also write the path in metres: .csv, .geojson, .path or a ROS 2 bag dir.")
    ] = None,
) -> None:
    """Plan one path on MAP from --start to --goal with --planner.

    Exit code 0 when a path was found, 1 when the planner found none, 2 on bad input.
    """
    from satplanner.agent.progress import stderr_lines

    refuse_legacy_flags(
        planner,
        options=[*(option or []), *(option_short or [])],
        reasoner=reasoner,
        switches={"--no-memory": no_memory, "--no-aow": no_aow, "--no-self-check": no_self_check},
        llm={
            "--model": model,
            "--base-url": base_url,
            "--llm-cache": llm_cache,
            "--local-model": local_model,
            "--llm-retries": llm_retries,
            "--llm-timeout": llm_timeout,
        },
        llm_options=llm_option or [],
    )
    if execute not in ("none", "sim"):
        raise InputError(f"unknown --execute {execute!r} (choose none or sim)")
    chosen = make_planner(planner)
    if trace is not None:
        if not hasattr(chosen, "trace_to"):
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
        getattr(chosen, "close", lambda: None)()  # stops a local_model server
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


_LLM_OPTION = {
    "--model": "model",
    "--base-url": "base_url",
    "--llm-cache": "llm_cache",
    "--local-model": "local_model",
    "--llm-retries": "max_retries",
    "--llm-timeout": "timeout",
}


def refuse_legacy_flags(
    planner: str,
    options: list[str],
    reasoner: str | None,
    switches: dict[str, bool],
    llm: dict[str, str | None],
    llm_options: list[str],
) -> None:
    """Refuse ``plan``'s former option flags, naming them and showing the ``--planner`` spec that replaces them."""
    used = [flag for flag, on in switches.items() if on] + [flag for flag, value in llm.items() if value is not None]
    used += ["-o"] * bool(options) + ["--reasoner"] * (reasoner is not None) + ["--llm-option"] * bool(llm_options)
    if not used:
        return
    written = parse_spec(planner)
    agent = dict(written.options)
    agent.update(parse_assignments(options))
    agent.update({key: "false" for flag, key in SWITCHES.items() if switches.get(flag)})
    nested = {_LLM_OPTION[flag]: value for flag, value in llm.items() if value is not None}
    nested.update(parse_assignments(llm_options))
    if reasoner is not None or nested:
        inner = agent.get("reasoner")
        base = inner if isinstance(inner, Spec) else Spec(str(inner or reasoner or "llm"))
        agent["reasoner"] = Spec(reasoner or base.name, (*base.options, *nested.items()))
    spec = format_spec(Spec(written.name, tuple(agent.items())))
    flags = list(dict.fromkeys(used))
    gone = f"{flags[0]} is gone" if len(flags) == 1 else f"{', '.join(flags)} are gone"
    raise InputError(f"{gone}: write the whole planner as one spec, --planner '{spec}'")


SWITCHES = {"--no-memory": "memory", "--no-aow": "aow", "--no-self-check": "self_check"}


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
    force: Annotated[
        bool, typer.Option("--force", help="With --for-map: overwrite an existing MAP.scen (and map copy) in OUT.")
    ] = False,
) -> None:
    """Write the paper's evaluation set: MAPS random maps x PAIRS start-goal pairs (.map + .scen).

    With --for-map MAP: PAIRS start-goal pairs on MAP instead (drawn like the dataset's; -g min_distance=N applies),
    written to OUT/<MAP name>.scen; an existing one is refused unless --force.
    """
    from satplanner.world.dataset import dataset_hash, generator_config, write_dataset, write_pairs_for_map

    cfg = generator_config(generator or [])
    if for_map is not None:
        scen = write_pairs_for_map(for_map, out, pairs, seed, cfg, force)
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
    planner: Annotated[str, typer.Option(help="Planner specs whose paths to draw, comma-separated.")] = "",
    shade: Annotated[str | None, typer.Option(help="Planner spec whose explored cells are shaded.")] = None,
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
app.command()(navigate)
app.add_typer(map_app, name="map")
app.add_typer(path_app, name="path")
app.command()(view)
app.command()(planners)


def _version(show: bool) -> None:
    if show:
        typer.echo(f"satplanner {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """satplanner: semantic path planning on hexagonal grids (SATPlanner, its baselines and benchmark)."""


def main() -> None:
    """Console-script entry point with the project's error boundary (exit 2 on bad input)."""
    try:
        app(prog_name="satplanner")
    except SatplannerError as exc:
        err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
        sys.exit(2)
