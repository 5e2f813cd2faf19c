"""``satplanner figures``: the paper's Fig. 4-like comparison panel and the search-space scatter."""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from satplanner.errors import InputError

if TYPE_CHECKING:
    from satplanner.bench.specs import PlannerSpec
    from satplanner.bench.store import RunInfo


def figures(
    scen: Annotated[list[Path] | None, typer.Option(help="Scenario files or folders (default: 1,000 trials).")] = None,
    trial: Annotated[str | None, typer.Option(help="Trial id for the panel, e.g. 'hex-0-007.map.scen#3'.")] = None,
    planner: Annotated[
        list[str] | None, typer.Option(help="Planner specs (default: the run's, else all offline).")
    ] = None,
    db: Annotated[Path | None, typer.Option(help="Results database for the scatter (default: bench's).")] = None,
    run: Annotated[
        int | None, typer.Option(help="Run id to draw the scatter from (default: the latest Table I run).")
    ] = None,
    out: Annotated[Path, typer.Option(help="Output folder.")] = Path("satplanner-figures"),
) -> None:
    """Draw fig4-panel (every planner on one map), fig5-steps (SATPlanner's turns, when it is among the
    planners) and search-space-scatter (from a stored run)."""
    from satplanner.bench.benchmark import scenario_files
    from satplanner.bench.store import ResultsDB, results_path
    from satplanner.bench.trial import trial_seed
    from satplanner.planners.base import Problem
    from satplanner.world.scenario import load_trials

    typer.echo(f"figures: writing to {out}", err=True)
    db_path = results_path(db)
    with ExitStack() as opened:  # the database opened once (a reader), when there is one or --run names a run
        store = None
        if db_path.exists() or run is not None:
            store = opened.enter_context(ResultsDB(db_path, create=False))
        stored = None if store is None else store.run(run, None if run is not None else "table1")
        trials = [t for f in scenario_files(scen or []) for t in load_trials(f)]
        from satplanner.bench.figures import comparison_panel, pick_trial, search_space_scatter, step_sequence

        found = pick_trial(trials) if trial is None else next((t for t in trials if t.trial_id == trial), None)
        if found is None:
            raise InputError(f"no trial {trial!r} in the scenario files")
        chosen = found
        specs = _specs(planner, stored if run is not None else None)
        problem = Problem(chosen.hexmap, chosen.start, chosen.goal, seed=trial_seed(chosen.trial_id))
        results = [(s.label, s.build().plan(problem)) for s in specs]
        written = comparison_panel(chosen, results, out / "fig4-panel")
        agent = next((s for s in specs if s.name == "satplanner"), None)
        if agent is not None:
            written += step_sequence(chosen, out / "fig5-steps", agent)
        if store is None or stored is None:
            typer.echo(f"no results database at {db_path}: run satplanner bench first for the scatter", err=True)
        else:
            written += search_space_scatter(store, stored, out / "search-space-scatter")
            what = f"run {stored.run_id} ({stored.kind}, {len(stored.keys)} planner specs"
            typer.echo(f"scatter drawn from {what}, dataset {stored.dataset_hash[:12]}) of {db_path}", err=True)
    typer.echo("wrote " + ", ".join(str(p) for p in written))


def _specs(planner: list[str] | None, run: RunInfo | None) -> list[PlannerSpec]:
    """The panel's planners in Table I order: ``--planner``, else the chosen run's, else every offline one."""
    from satplanner.bench.specs import PlannerSpec, default_planners, parse_spec_list
    from satplanner.bench.tables import table1_position
    from satplanner.planners.registry import planner_class

    if planner:
        specs = parse_spec_list(planner)
    elif run is not None:
        specs = [k.spec for k in run.keys]
    else:
        specs = [PlannerSpec.of_planner(p) for p in default_planners()[0]]
    return sorted(specs, key=lambda s: table1_position(s.name, planner_class(s.name).family))
