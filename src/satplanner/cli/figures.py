"""``satplanner figures``: the paper's Fig. 4-like comparison panel and the search-space scatter."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from satplanner.bench.specs import default_specs, parse_spec_list
from satplanner.bench.store import ResultsDB
from satplanner.bench.tables import table1_position
from satplanner.bench.trial import trial_seed
from satplanner.cli.bench import default_db, scenario_files
from satplanner.errors import InputError
from satplanner.planners.base import Problem
from satplanner.planners.registry import planner_class
from satplanner.world.scenario import load_trials


def figures(
    scen: Annotated[list[Path] | None, typer.Option(help="Scenario files or folders (default: 1,000 trials).")] = None,
    trial: Annotated[str | None, typer.Option(help="Trial id for the panel, e.g. 'hex-0-007.map.scen#3'.")] = None,
    planner: Annotated[list[str] | None, typer.Option(help="Planner specs (default: all offline).")] = None,
    db: Annotated[Path | None, typer.Option(help="Results database for the scatter (default: bench's).")] = None,
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("satplanner-figures"),
) -> None:
    """Draw fig4-panel (every planner on one map), fig5-steps (SATPlanner's turns, when it is among the
    planners) and search-space-scatter (from the stored run)."""
    trials = [t for f in scenario_files(scen or []) for t in load_trials(f)]
    from satplanner.bench.figures import comparison_panel, pick_trial, search_space_scatter, step_sequence  # matplotlib

    found = pick_trial(trials) if trial is None else next((t for t in trials if t.trial_id == trial), None)
    if found is None:
        raise InputError(f"no trial {trial!r} in the scenario files")
    chosen = found
    specs = parse_spec_list(planner) if planner else default_specs()[0]
    specs.sort(key=lambda s: table1_position(s.name, planner_class(s.name).family))
    problem = Problem(chosen.hexmap, chosen.start, chosen.goal, seed=trial_seed(chosen.trial_id))
    results = [(s.label, s.build().plan(problem)) for s in specs]
    written = comparison_panel(chosen, results, out / "fig4-panel")
    agent = next((s for s in specs if s.name == "satplanner"), None)
    if agent is not None:
        written += step_sequence(chosen, out / "fig5-steps", agent)
    db_path = db or default_db()
    if db_path.exists():
        with ResultsDB(db_path, create=False) as store:
            written += search_space_scatter(store, store.run(kind="table1"), out / "search-space-scatter")
    else:
        typer.echo(f"no results database at {db_path}: run satplanner bench first for the scatter", err=True)
    typer.echo("wrote " + ", ".join(str(p) for p in written))
