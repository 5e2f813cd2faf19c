"""``satplanner experiment llm``: the LLM leaderboard (:mod:`satplanner.bench.leaderboard`) on the CLI."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from satplanner.cli.bench import exit_on_errors, run_benchmark
from satplanner.cli.outputs import in_existing_folder
from satplanner.errors import InputError

if TYPE_CHECKING:
    from satplanner.bench.benchmark import Benchmark
    from satplanner.bench.leaderboard import BoardRow
    from satplanner.bench.specs import PlannerSpec
    from satplanner.bench.store import ResultsDB
    from satplanner.world.scenario import Trial

DEFAULT_BOUNDS = (("llm", "free"), ("hybrid", "free"), ("llm", "choice"), ("hybrid", "choice"))
"""Reasoner × mode of the bound rows when no model row is given."""


def llm_leaderboard(
    planner: Annotated[
        list[str] | None,
        typer.Option(help="Model rows: satplanner specs with an llm, hybrid or replay reasoner (repeatable)."),
    ] = None,
    limit: Annotated[int, typer.Option(min=0, help="Trials of the default dataset (its first N; 0: none).")] = 20,
    structured: Annotated[
        int, typer.Option(min=0, help="Trials of the held-out structured maps (mazes, rooms, combs...; 0: none).")
    ] = 20,
    bounds: Annotated[bool, typer.Option(help="Also the oracle and random bounds, over HTTP.")] = True,
    db: Annotated[Path | None, typer.Option(help="Results database (SQLite); default beside the dataset.")] = None,
    llm_concurrency: Annotated[
        int, typer.Option(min=1, help="Concurrent trials of a model row (one local server answers one at a time).")
    ] = 1,
    markdown: Annotated[
        Path | None,
        typer.Option(callback=in_existing_folder, help="Also write the leaderboard as Markdown to FILE."),
    ] = None,
    csv: Annotated[
        Path | None, typer.Option(callback=in_existing_folder, help="Also write every row as CSV to FILE.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the rows as JSON ({dataset: [rows]}).")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """The LLM leaderboard: one row per model × reasoner × mode × fallback, beside rule, D* Lite, A* and the bounds.

    Model rows are stored like any benchmark (resumable; a response cache replays them with replay(...));
    the oracle and random bounds are rerun each time (scripted, a few seconds).
    """
    from rich.console import Console

    from satplanner.bench.benchmark import Benchmark
    from satplanner.bench.leaderboard import BASELINES, to_json
    from satplanner.bench.leaderboard import markdown as board_markdown
    from satplanner.bench.specs import PlannerSpec
    from satplanner.bench.store import ResultsDB, results_path

    err = Console(stderr=True, highlight=False, emoji=False, soft_wrap=True)
    models = [PlannerSpec.parse(p) for p in planner or []]
    for spec in models:
        if spec.name != "satplanner" or _reasoner(spec)[0] not in ("llm", "hybrid", "replay"):
            raise InputError(
                f"--planner {spec.label}: a model row is satplanner with an llm, hybrid or replay reasoner"
            )
    db_path = results_path(db)
    boards = {}
    with ResultsDB(db_path) as store:
        for name, (files, trials) in _datasets(limit, structured, db_path.parent).items():
            specs = [*BASELINES, *models]
            bench = Benchmark(specs, files, db_path, trials=trials, kind="llm", llm_concurrency=llm_concurrency)
            exit_on_errors(run_benchmark(bench, quiet, err, store), err)
            boards[f"{name} ({len(trials)} trial{'s' * (len(trials) > 1)})"] = _rows(bench, models, bounds, store)
    text = "\n".join(board_markdown(rows, title) for title, rows in boards.items())
    if markdown is not None:
        markdown.write_text(text, encoding="utf-8")
        err.print(f"wrote {markdown}")
    if csv is not None:
        _write_csv(csv, boards)
        err.print(f"wrote {csv}")
    typer.echo(to_json(boards) if as_json else text)


def _reasoner(spec: PlannerSpec) -> tuple[str, str]:
    """The reasoner a model row stands for (a replay: the one it recorded) and its mode."""
    from satplanner.spec import Spec

    value = dict(spec.options).get("reasoner")
    if not isinstance(value, Spec):
        return str(value or "rule"), "free"
    options = dict(value.options)
    name = str(options.get("of", "llm")) if value.name == "replay" else value.name
    return name, str(options.get("mode", "free"))


def _datasets(limit: int, structured: int, home: Path) -> dict[str, tuple[list[Path], list[Trial]]]:
    """The trial sets: the default dataset's first ``limit`` trials; ``structured`` trials spread over every kind."""
    from satplanner.world.dataset import ensure_default_dataset
    from satplanner.world.problemsets import STRUCTURED_SEED
    from satplanner.world.scenario import load_trials
    from satplanner.world.structured import KINDS, write_structured

    out: dict[str, tuple[list[Path], list[Trial]]] = {}
    if limit:
        files = list(ensure_default_dataset())
        out["default"] = (files, [t for f in files for t in load_trials(f)][:limit])
    if structured:
        pairs = math.ceil(structured / len(KINDS))
        files = write_structured(home / f"structured-llm-{pairs}", STRUCTURED_SEED, 1, pairs)
        per_file = [load_trials(f) for f in files]
        spread = [t for group in zip(*per_file, strict=False) for t in group][:structured]
        out["structured"] = (files, spread)
    if not out:
        raise InputError("nothing to run: --limit and --structured are both 0")
    return out


def _rows(bench: Benchmark, models: list[PlannerSpec], bounds: bool, store: ResultsDB) -> list[BoardRow]:
    """The leaderboard rows of one dataset: classical, bounds, then the models, from the stored trials."""
    from satplanner.bench.leaderboard import Outcome, board_row, bound_outcomes, shortest_lengths

    trials = {t.trial_id: t for t in bench.trials}
    stored = {  # this run's trials only: the database may hold more of the same files (an earlier, longer --limit)
        k.label: [Outcome.from_stored(o) for o in store.outcomes(k, bench.dataset_hash) if o["trial_id"] in trials]
        for k in bench.keys
    }
    shortest = shortest_lengths(stored["astar"])
    labels = [k.label for k in bench.keys]
    rows = [board_row(label, stored[label], trials, shortest, "classical") for label in labels[:4]]
    if bounds:
        combos = list(dict.fromkeys(_reasoner(s) for s in models)) or list(DEFAULT_BOUNDS)
        for reasoner, mode in combos:
            for bound in ("oracle", "random"):
                outcomes = bound_outcomes(bound, reasoner, mode, list(trials.values()))
                who = {"model": bound, "reasoner": reasoner, "mode": mode, "fallback": "none"}
                rows.append(board_row(f"{bound}:{reasoner}(mode={mode})", outcomes, trials, shortest, "bound", who))
    rows += [board_row(label, stored[label], trials, shortest, "model") for label in labels[4:]]
    return rows


def _write_csv(path: Path, boards: dict[str, list[BoardRow]]) -> None:
    import csv
    import dataclasses

    from satplanner.bench.leaderboard import BoardRow

    names = [f.name for f in dataclasses.fields(BoardRow)]
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["dataset", *names])
        for dataset, rows in boards.items():
            for row in rows:
                values = row.to_dict()
                writer.writerow([dataset, *(values[n] for n in names)])
