"""``satplanner figures``: the paper's Fig. 4-like comparison panel and the search-space scatter."""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from satplanner.cli.bench import MapsRootOpt
from satplanner.errors import InputError

if TYPE_CHECKING:
    from satplanner.bench.specs import PlannerSpec
    from satplanner.bench.store import RunInfo


def figures(
    scen: Annotated[list[Path] | None, typer.Option(help="Scenario files or folders (default: 1,000 trials).")] = None,
    maps_root: MapsRootOpt = None,
    trial: Annotated[str | None, typer.Option(help="Trial id for the panel, e.g. 'hex-0-007.map.scen#3'.")] = None,
    planner: Annotated[
        list[str] | None, typer.Option(help="Planner specs (default: the chosen runs', else all offline).")
    ] = None,
    db: Annotated[Path | None, typer.Option(help="Results database for the scatter (default: bench's).")] = None,
    run: Annotated[
        list[int] | None,
        typer.Option(help="Run id, repeatable: draw the scatter from these runs (default: every stored trial)."),
    ] = None,
    latest: Annotated[bool, typer.Option("--latest", help="Draw the scatter from the latest run only.")] = False,
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("satplanner-figures"),
) -> None:
    """Draw fig4-panel (every planner on one map), fig5-steps (SATPlanner's turns, when it is among the
    planners) and search-space-scatter (from every stored trial, or the chosen runs')."""
    from satplanner.bench.benchmark import scenario_files
    from satplanner.bench.selection import chosen_runs, select
    from satplanner.bench.store import ResultsDB, results_path
    from satplanner.bench.trial import trial_seed
    from satplanner.planners.base import Problem
    from satplanner.world.scenario import load_trials

    typer.echo(f"figures: writing to {out}", err=True)
    db_path = results_path(db)
    with ExitStack() as opened:  # the database opened once (a reader), when there is one or runs are named
        store = runs = None
        if db_path.exists() or run or latest:
            store = opened.enter_context(ResultsDB(db_path, create=False))
            runs = chosen_runs(store, run, latest)
        trials = [t for f in scenario_files(scen or []) for t in load_trials(f, maps_root=maps_root)]
        from satplanner.bench.figures import comparison_panel, pick_trial, search_space_scatter, step_sequence

        found = pick_trial(trials) if trial is None else next((t for t in trials if t.trial_id == trial), None)
        if found is None:
            raise InputError(f"no trial {trial!r} in the scenario files")
        chosen = found
        specs = _specs(planner, runs)
        problem = Problem(chosen.hexmap, chosen.start, chosen.goal, seed=trial_seed(chosen.trial_id))
        results = [(s.label, s.build().plan(problem)) for s in specs]
        written = comparison_panel(chosen, results, out / "fig4-panel")
        agent = next((s for s in specs if s.name == "satplanner"), None)
        if agent is not None:
            written += step_sequence(chosen, out / "fig5-steps", agent)
        if store is None or runs is None:
            typer.echo(f"no results database at {db_path}: run satplanner bench first for the scatter", err=True)
        else:
            drawn = select(store, runs)
            written += search_space_scatter(store, drawn.pairs, out / "search-space-scatter")
            typer.echo(f"scatter drawn from {drawn.what} of {db_path}", err=True)
    typer.echo("wrote " + ", ".join(str(p) for p in written))


def _specs(planner: list[str] | None, runs: list[RunInfo] | None) -> list[PlannerSpec]:
    """The panel's planners in Table I order: ``--planner``, else the chosen runs', else every offline one."""
    from satplanner.bench.specs import PlannerSpec, default_planners, parse_spec_list
    from satplanner.bench.tables import table1_position
    from satplanner.planners.registry import planner_class

    if planner:
        specs = parse_spec_list(planner)
    elif runs:
        specs = list(dict.fromkeys(k.spec for r in runs for k in r.keys))
    else:
        specs = [PlannerSpec.of_planner(p) for p in default_planners()[0]]
    return sorted(specs, key=lambda s: table1_position(s.name, planner_class(s.name).family))
