"""``satplanner experiment search-speed``: the unknown-map planners' speed targets beside the previous code
(:mod:`satplanner.bench.search_speed`)."""

from __future__ import annotations

import json
from dataclasses import asdict
from typing import Annotated

import typer


def search_speed(
    trials: Annotated[
        int, typer.Option(min=1, help="Default-set trials D* Lite's two searches solve per round.")
    ] = 200,
    rounds: Annotated[int, typer.Option(min=1, help="Interleaved rounds (medians are reported).")] = 3,
    as_json: Annotated[bool, typer.Option("--json", help="Print the figures as JSON.")] = False,
) -> None:
    """Compiled D* Lite against the plain-Python one, SATPlanner's cost per move at 1,500 moves against 100 (with
    and without its plan horizon), and its first trial's memory on 1024², in CPU time; exit 1 if a target is missed."""
    from rich.console import Console
    from rich.table import Table

    from satplanner.bench.search_speed import measure

    err = Console(stderr=True, highlight=False)
    figures = measure(trials, rounds, progress=err.print)
    if as_json:
        typer.echo(json.dumps([{**asdict(f), "met": f.met} for f in figures], indent=1))
    else:
        table = Table(title="Speed targets (CPU time, this process; previous = the code before, same run)")
        for col in ("target", "now", "previous", "bound", "met"):
            table.add_column(col, justify="left" if col == "target" else "right")
        for f in figures:
            previous = "-" if f.previous is None else f"{f.previous:.2f}"
            bound = ("≤ " if f.at_most else "≥ ") + f"{f.bound:g}"
            table.add_row(f.name, f"{f.value:.2f} {f.unit}", previous, bound, "yes" if f.met else "NO")
        Console(highlight=False, width=160).print(table)
    if not all(f.met for f in figures):
        raise typer.Exit(1)
