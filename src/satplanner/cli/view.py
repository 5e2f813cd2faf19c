"""``satplanner view``: a trace as one interactive HTML page that works offline."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from satplanner.cli.outputs import in_existing_folder


def view(
    trace: Annotated[Path, typer.Argument(metavar="TRACE", help="A SATPlanner trace (plan --trace T.jsonl).")],
    out: Annotated[
        Path,
        typer.Option(
            callback=in_existing_folder, help="The page to write (.html, self-contained: no server, no network)."
        ),
    ],
) -> None:
    """Write TRACE as an HTML page: a slider through the turns, the window, path, Self-Check and LLM calls."""
    from satplanner.agent.trace_html import write_trace_html

    typer.echo(f"wrote {write_trace_html(trace, out)}")
