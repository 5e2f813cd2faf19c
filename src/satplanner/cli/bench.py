"""``satplanner bench`` and ``satplanner table``: run the comparison, store it, print Table I / II.

A thin layer over :mod:`satplanner.bench`: parse options, load the dataset, resolve the
planner specs, run what is not stored yet, then print the table computed from the database.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from satplanner.bench.ablation import ablation_specs
from satplanner.bench.display import BenchProgress
from satplanner.bench.run import RunReport, close_run_log, open_run_log, run_benchmark
from satplanner.bench.runner import Runner
from satplanner.bench.specs import DEFAULT_REASONER, PlannerSpec, SpecKey, default_specs, parse_spec_list, resolve
from satplanner.bench.store import ResultsDB
from satplanner.bench.tables import BenchTable, compute_table, csv_table, markdown_table, rich_table
from satplanner.errors import InputError
from satplanner.world.dataset import dataset_hash, ensure_default_dataset
from satplanner.world.scenario import Trial, load_trials


def default_db() -> Path:
    """``$SATPLANNER_DATA/results.sqlite`` (default ``./satplanner-data/results.sqlite``), beside the dataset."""
    return Path(os.environ.get("SATPLANNER_DATA", "satplanner-data")) / "results.sqlite"


def scenario_files(paths: list[Path]) -> list[Path]:
    """The ``.scen`` files named (directories contribute every ``*.scen`` inside), or the default dataset's."""
    if not paths:
        return ensure_default_dataset()
    files: list[Path] = []
    for p in paths:
        found = sorted(p.glob("*.scen")) if p.is_dir() else [p]
        if p.is_dir() and not found:
            raise InputError("no .scen files in this folder", p)
        files += found
    names = [f.name for f in files]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise InputError(f"two scenario files share the name {clash[0]!r}: trial ids would collide")
    return files


def _out_console() -> Console:
    """stdout console; wide when not a terminal so the table is not squeezed."""
    return Console(width=None if sys.stdout.isatty() else 250, highlight=False)


def emit(table: BenchTable, as_json: bool, markdown: Path | None, csv: Path | None) -> None:
    """Print the table (or its JSON) on stdout and write the requested files."""
    if markdown:
        markdown.write_text(markdown_table(table), encoding="utf-8")
    if csv:
        csv.write_text(csv_table(table), encoding="utf-8")
    if as_json:
        typer.echo(json.dumps(table.to_json(), indent=1))
    else:
        _out_console().print(rich_table(table))


JsonFlag = Annotated[bool, typer.Option("--json", help="Print the table as a JSON list on stdout.")]
MarkdownOut = Annotated[Path | None, typer.Option("--markdown", help="Also write the table as Markdown to FILE.")]
CsvOut = Annotated[Path | None, typer.Option("--csv", help="Also write the table as CSV to FILE.")]


def bench(
    scen: Annotated[
        list[Path] | None, typer.Option(help="Scenario file or folder (repeatable); default: the 1,000-trial set.")
    ] = None,
    planner: Annotated[
        list[str] | None,
        typer.Option(
            help="Planner specs NAME[:KEY=VALUE,...], comma-separated or repeated; "
            "default: every registered offline planner (SATPlanner with the rule reasoner)."
        ),
    ] = None,
    table2: Annotated[bool, typer.Option("--table2", help="Table II: SATPlanner and its three ablations.")] = False,
    reasoner: Annotated[str, typer.Option(help="Reasoner for --table2.")] = DEFAULT_REASONER,
    db: Annotated[Path | None, typer.Option(help="Results database (SQLite); default beside the dataset.")] = None,
    workers: Annotated[int | None, typer.Option(min=1, help="Local worker processes (default: all cores).")] = None,
    dask_scheduler: Annotated[
        str | None, typer.Option(help="Run on an existing Dask cluster, e.g. tcp://HOST:8786.")
    ] = None,
    llm_concurrency: Annotated[int, typer.Option(min=1, help="Concurrent trials of LLM-bound configurations.")] = 4,
    octile: Annotated[bool, typer.Option(help="Read MovingAI 'type octile' maps as hex-odd-r.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    as_json: JsonFlag = False,
    markdown: MarkdownOut = None,
    csv: CsvOut = None,
) -> None:
    """Run every planner on every trial (resuming what the database holds) and print Table I or II."""
    err = Console(stderr=True, highlight=False)
    files = scenario_files(scen or [])
    trials: list[Trial] = [t for f in files for t in load_trials(f, reinterpret_octile=octile)]
    if table2:
        if planner:
            raise InputError("--table2 runs SATPlanner's ablations; do not combine it with --planner")
        specs: list[PlannerSpec] = ablation_specs(reasoner)
    elif planner:
        specs = parse_spec_list(planner)
    else:
        specs, notes = default_specs()
        for note in notes:
            err.print(f"[yellow]warning:[/] {note}")
    runner = Runner(workers, dask_scheduler, llm_concurrency)
    kind = "table2" if table2 else "table1"
    report, table = run_specs([resolve(s) for s in specs], files, trials, kind, db or default_db(), runner, quiet, err)
    emit(table, as_json, markdown, csv)
    exit_on_errors(report, err)


def run_specs(
    keys: list[SpecKey],
    files: list[Path],
    trials: list[Trial],
    kind: str,
    path: Path,
    runner: Runner,
    quiet: bool,
    err: Console,
) -> tuple[RunReport, BenchTable]:
    """Run what the database at ``path`` does not hold yet for ``keys`` on ``trials``; the run's table.

    Shared by ``bench`` and the experiments that are built from benchmark runs. Ctrl-C
    keeps every finished trial and exits 130; warnings are printed on ``err``.
    """
    dhash = dataset_hash(files)
    with ResultsDB(path) as store:
        source = ", ".join(str(f) for f in files[:3]) + (" ..." if len(files) > 3 else "")
        store.register(keys, dhash, len(trials), source)
        run_id = store.start_run(kind, dhash, keys, " ".join(sys.argv))
        log = open_run_log(path, run_id)
        log.info("run %d: %d trials from %d scenario files, dataset %s", run_id, len(trials), len(files), dhash)
        try:
            with BenchProgress(keys, [store.tally(k, dhash) for k in keys], quiet, err) as bar:
                report = run_benchmark(store, run_id, keys, trials, dhash, runner, log, bar.unit, bar.start)
        except KeyboardInterrupt:
            log.warning("interrupted; finished trials are stored")
            err.print("[yellow]interrupted:[/] finished trials are stored; rerun the same command to resume")
            raise typer.Exit(130) from None
        finally:
            close_run_log(log)
        for w in report.warnings:
            err.print(f"[yellow]warning:[/] {w}")
        return report, compute_table(store, store.run(run_id))


def exit_on_errors(report: RunReport, err: Console) -> None:
    """Exit 1 naming the first trials that raised (they were not stored, so a rerun retries them)."""
    if report.errors:
        for e in report.errors[:10]:
            err.print(f"[red]error:[/] {e}")
        err.print(f"{len(report.errors)} trials raised and were not stored; rerun the same command to retry them")
        raise typer.Exit(1)


def table(
    db: Annotated[Path, typer.Argument(metavar="DB", help="A results database written by satplanner bench.")],
    run: Annotated[int | None, typer.Option(help="Run id (default: the latest run).")] = None,
    table2: Annotated[bool, typer.Option("--table2", help="The latest Table II run.")] = False,
    as_json: JsonFlag = False,
    markdown: MarkdownOut = None,
    csv: CsvOut = None,
) -> None:
    """Rebuild a run's Table I or II from the database, without running anything."""
    with ResultsDB(db, create=False) as store:
        info = store.run(run, "table2" if table2 else None)
        result = compute_table(store, info)
    emit(result, as_json, markdown, csv)


def register(app: typer.Typer) -> None:
    """Mount the benchmark commands on the main app."""
    app.command()(bench)
    app.command()(table)
