"""``satplanner planners``: every registered planner and reasoner (built-in and plugins) with its options."""

from __future__ import annotations

import json
import sys
from typing import TYPE_CHECKING, Annotated, Any

import typer

from satplanner.errors import SatplannerError

if TYPE_CHECKING:
    from satplanner.registry import LazyRegistry


def catalog(registry: LazyRegistry[Any]) -> list[dict[str, Any]]:
    """One entry per registered name: where it comes from, its one-line description and its options.

    A class that cannot be loaded (a missing optional dependency, a broken plugin) is listed with the reason.
    """
    out = []
    for name in registry.names():
        entry: dict[str, Any] = {"name": name, "kind": registry.kind, "source": registry.source(name)}
        try:
            cls = registry.get(name)
        except (SatplannerError, ImportError) as exc:
            out.append({**entry, "error": str(exc), "options": []})
            continue
        doc = (cls.__doc__ or "").strip().splitlines()
        entry["help"] = doc[0] if doc else ""
        if getattr(cls, "family", None):
            entry["family"] = cls.family
        entry["options"] = [vars(d) for d in cls.option_docs()]
        out.append(entry)
    return out


def planners(
    as_json: Annotated[bool, typer.Option("--json", help="Print the catalogue as JSON.")] = False,
) -> None:
    """List every planner and reasoner (built-in and plugins) with its options, types, defaults, ranges and help."""
    from rich.console import Console
    from rich.table import Table

    from satplanner.agent.reasoner import REASONER_REGISTRY
    from satplanner.planners.registry import PLANNER_REGISTRY

    entries = catalog(PLANNER_REGISTRY) + catalog(REASONER_REGISTRY)
    problems = PLANNER_REGISTRY.problems + REASONER_REGISTRY.problems
    if as_json:
        typer.echo(json.dumps({"entries": entries, "problems": problems}, indent=1))
        return
    console = Console(highlight=False, width=None if sys.stdout.isatty() else 160)
    for entry in entries:
        family = f", {entry['family']}" if "family" in entry else ""
        title = f"{entry['kind']} [bold]{entry['name']}[/] ({entry['source']}{family})"
        if "error" in entry:
            console.print(f"{title}: [red]cannot be loaded[/]: {entry['error']}")
            continue
        console.print(f"{title}: {entry['help']}")
        if entry["options"]:
            table = Table(show_header=True, box=None, padding=(0, 2))
            for column in ("option", "type", "default", "range", "help"):
                table.add_column(column)
            for o in entry["options"]:
                table.add_row(o["name"], o["type"], o["default"], o["range"], o["help"])
            console.print(table)
        else:
            console.print("  no options")
        console.print()
    console.print(
        "Write a planner as NAME[:KEY=VALUE,...] and a reasoner's options in parentheses, e.g. "
        "--planner 'satplanner:memory=false,reasoner=llm(model=o1)'."
    )
    for problem in problems:
        console.print(f"[yellow]warning:[/] {problem}")
