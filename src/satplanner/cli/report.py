"""``satplanner report``: a results database as one interactive HTML page that works offline."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from satplanner.cli.bench import MapsRootOpt


def report(
    db: Annotated[Path, typer.Argument(metavar="DB", help="A results database written by satplanner bench.")],
    out: Annotated[Path, typer.Option(help="The page to write (.html, self-contained: no server, no network).")],
    run: Annotated[
        list[int] | None, typer.Option(help="Run ids to show (repeatable; default: the latest run of each kind).")
    ] = None,
    traces: Annotated[
        Path | None,
        typer.Option(help="A folder of SATPlanner traces (plan --trace): their views are linked from their trials."),
    ] = None,
    scen: Annotated[
        list[Path] | None,
        typer.Option(help="Scenario files or folders of the trials (repeatable): the maps the LLM leaderboard needs."),
    ] = None,
    maps_root: MapsRootOpt = None,
) -> None:
    """Write DB as an HTML page: Tables I and II beside the paper's, the trade-off and trial plots, filters."""
    from satplanner.bench.report import write_report

    shown = write_report(db, out, run, traces, scen, maps_root)
    typer.echo(f"report: the plots and the trial list show {shown}", err=True)
    typer.echo(f"wrote {out}")
