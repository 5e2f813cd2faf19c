"""``satplanner bench`` and ``satplanner table``: run the comparison, store it, print Table I / II.

A thin layer over :class:`satplanner.bench.Benchmark`: parse options, build the benchmark, run
what is not stored yet, print the table computed from the database, write the requested files.
A command opens the results database once (opening checks the whole file) and passes the store along.
The benchmark modules are imported inside the commands: their ``--help`` pays only for typer.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from satplanner.bench.specs import DEFAULT_REASONER
from satplanner.cli.outputs import in_existing_folder
from satplanner.errors import InputError, check_choice

if TYPE_CHECKING:
    from rich.console import Console

    from satplanner.bench.benchmark import Benchmark, RunReport
    from satplanner.bench.specs import PlannerSpec
    from satplanner.bench.store import ResultsDB
    from satplanner.bench.tables import BenchTable
    from satplanner.planners.base import Planner


def _out_console() -> Console:
    """stdout console; wide when not a terminal so the table is not squeezed."""
    from rich.console import Console

    return Console(width=None if sys.stdout.isatty() else 250, highlight=False, emoji=False)


def emit(table: BenchTable, as_json: bool, markdown: Path | None, summary_csv: Path | None) -> None:
    """Print the table (or its JSON) on stdout and write the requested summary files."""
    from satplanner.bench.tables import csv_table, llm_rich_table, markdown_table, rich_table

    if markdown:
        markdown.write_text(markdown_table(table), encoding="utf-8")
    if summary_csv:
        summary_csv.write_text(csv_table(table), encoding="utf-8")
    if as_json:
        typer.echo(json.dumps(table.to_json(), indent=1))
    else:
        console = _out_console()
        console.print(rich_table(table))
        usage = llm_rich_table(table)
        if usage is not None:
            console.print(usage)


def export_trials(rows_of: list[dict[str, object]], csv: Path | None, parquet: Path | None) -> None:
    """Write the per-trial rows to ``csv`` and/or ``parquet``."""
    from satplanner.bench.tables import write_trial_rows

    if csv:
        write_trial_rows(rows_of, csv)
    if parquet:
        if parquet.suffix != ".parquet":
            raise InputError("a --parquet file name must end in .parquet", parquet)
        write_trial_rows(rows_of, parquet)


JsonFlag = Annotated[bool, typer.Option("--json", help="Print the table as a JSON list on stdout.")]
MarkdownOut = Annotated[
    Path | None,
    typer.Option("--markdown", callback=in_existing_folder, help="Also write the table as Markdown to FILE."),
]
SummaryCsvOut = Annotated[
    Path | None,
    typer.Option(
        "--summary-csv", callback=in_existing_folder, help="Also write the table (one line per planner) as CSV to FILE."
    ),
]
CsvOut = Annotated[
    Path | None,
    typer.Option(
        "--csv",
        callback=in_existing_folder,
        help="Write every trial (spec, keys, metrics, failure kind) as CSV to FILE.",
    ),
]
ParquetOut = Annotated[
    Path | None,
    typer.Option(
        "--parquet",
        callback=in_existing_folder,
        help="Write every trial as Parquet to FILE (needs pyarrow: pip install 'satplanner\\[parquet]').",
    ),
]
ScenOpt = Annotated[
    list[Path] | None,
    typer.Option(help="Scenario files, folders or a quoted glob (repeatable); default: the 1,000-trial set."),
]

MapsRootOpt = Annotated[
    Path | None,
    typer.Option(
        metavar="DIR", help="Let a .scen name maps anywhere under DIR (default: only in the .scen's own folder)."
    ),
]
"""``--maps-root`` of every command that reads ``.scen`` files (the folder ``load_trials`` takes as ``maps_root``)."""


ScenArgs = Annotated[
    list[Path] | None,
    typer.Argument(metavar="[SCEN]...", help="More scenario files (what a shell glob after --scen expands to)."),
]


def bench(
    scenarios: ScenArgs = None,
    scen: ScenOpt = None,
    planner: Annotated[
        list[str] | None,
        typer.Option(
            help="Planner specs NAME[:KEY=VALUE,...], comma-separated or repeated; "
            "default: every registered offline planner (SATPlanner with the rule reasoner)."
        ),
    ] = None,
    table2: Annotated[bool, typer.Option("--table2", help="Table II: SATPlanner and its three ablations.")] = False,
    reasoner: Annotated[
        str,
        typer.Option(help="Reasoner spec for --table2 with its options: rule, llm(model=o1,...), replay(llm_cache=F)."),
    ] = DEFAULT_REASONER,
    db: Annotated[Path | None, typer.Option(help="Results database (SQLite); default beside the dataset.")] = None,
    workers: Annotated[int | None, typer.Option(min=1, help="Local worker processes (default: all cores).")] = None,
    dask_scheduler: Annotated[
        str | None, typer.Option(help="Run on an existing Dask cluster, e.g. tcp://HOST:8786.")
    ] = None,
    llm_concurrency: Annotated[int, typer.Option(min=1, help="Concurrent trials of LLM-bound configurations.")] = 4,
    octile: Annotated[bool, typer.Option(help="Read MovingAI 'type octile' maps as hex-odd-r.")] = False,
    maps_root: MapsRootOpt = None,
    executor: Annotated[
        str,
        typer.Option(
            help="The robot: grid (the grid simulator, every planner), kinematic or mujoco (a simulated "
            "tensegrity that only planners which sense can drive; adds execution columns)."
        ),
    ] = "grid",
    limit: Annotated[
        int | None, typer.Option(help="Only the first N trials in dataset order (a fixed subset).")
    ] = None,
    trial_timeout: Annotated[
        float | None,
        typer.Option(
            metavar="SECONDS",
            min=0,
            help="Stop a trial after SECONDS of wall time (its worker process is killed; the trial is reported, "
            "not stored) and go on; 0 = no limit. Default: 600 for planners from plugins, none for the built-in "
            "ones and for LLM-bound configurations. A value given applies to every trial.",
        ),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    as_json: JsonFlag = False,
    markdown: MarkdownOut = None,
    summary_csv: SummaryCsvOut = None,
    csv: CsvOut = None,
    parquet: ParquetOut = None,
) -> None:
    """Run every planner on every trial (resuming what the database holds) and print Table I or II.

    With --executor kinematic|mujoco and no --planner, the planners that sense are run.
    """
    from rich.console import Console
    from rich.markup import escape

    from satplanner.bench.ablation import ablation_specs
    from satplanner.bench.benchmark import Benchmark, build_limit
    from satplanner.bench.selection import of_runs
    from satplanner.bench.specs import default_planners, parse_spec_list
    from satplanner.bench.store import ResultsDB
    from satplanner.bench.trial import EXECUTORS

    check_choice(executor, EXECUTORS, "--executor")  # before the planners are built or the dataset generated
    err = Console(stderr=True, highlight=False, emoji=False, soft_wrap=True)
    specs: list[PlannerSpec | Planner]
    if table2:
        if planner:
            raise InputError("--table2 runs SATPlanner's ablations; do not combine it with --planner")
        specs = list(ablation_specs(reasoner))
    elif planner:
        specs = list(parse_spec_list(planner))
    else:  # built once, to see which load; the benchmark takes them as they are
        planners, notes = default_planners(lambda spec: build_limit(spec, trial_timeout))
        for note in notes:
            err.print(f"[yellow]warning:[/] {escape(note)}")
        if executor != "grid":  # a known-map planner cannot drive a robot: the default set is the sensing one
            planners = [p for p in planners if not p.knows_map]
        specs = list(planners)
    bench_ = Benchmark(
        specs, [*(scen or []), *(scenarios or [])], db, kind="table2" if table2 else "table1", workers=workers,
        dask_scheduler=dask_scheduler, llm_concurrency=llm_concurrency, octile=octile, executor=executor,
        limit=limit, maps_root=maps_root, trial_timeout=trial_timeout,
    )  # fmt: skip
    with ResultsDB(bench_.db_path) as store:  # once, after every spec and scenario file was checked
        report = run_benchmark(bench_, quiet, err, store)
        emit(bench_.table(store), as_json, markdown, summary_csv)
        if csv or parquet:
            rows = bench_.rows(store)
            export_trials(rows, csv, parquet)
            err.print(f"{len(rows):,} trials exported: {of_runs([store.run(bench_.run_id)]).what}")
    exit_on_errors(report, err)


def run_benchmark(bench_: Benchmark, quiet: bool, err: Console, store: ResultsDB | None = None) -> RunReport:
    """Run ``bench_`` for the CLI: say where results go, Ctrl-C exits 130 keeping what finished, warnings.

    ``store``: the command's open results database, which the command goes on using (else the run opens its own).
    """
    from rich.markup import escape

    err.print(f"results: {escape(str(bench_.db_path))} ({len(bench_.trials)} trials, {len(bench_.keys)} planner specs)")
    try:
        report = bench_.run(" ".join(sys.argv), progress=not quiet, console=err, store=store)
    except KeyboardInterrupt:
        err.print("[yellow]interrupted:[/] finished trials are stored; rerun the same command to resume")
        raise typer.Exit(130) from None
    for w in report.warnings:
        err.print(f"[yellow]warning:[/] {escape(w)}")
    return report


def exit_on_errors(report: RunReport, err: Console) -> None:
    """Exit 1 naming the first trials that raised or timed out (they were not stored, so a rerun retries them)."""
    from rich.markup import escape

    if report.errors:
        for e in report.errors[:10]:
            err.print(f"[red]error:[/] {escape(str(e))}")
        err.print(
            f"{len(report.errors)} trials raised or timed out (or planners were not built in time) and were not "
            "stored; rerun the same command to retry them"
        )
        raise typer.Exit(1)


def table(
    db: Annotated[Path, typer.Argument(metavar="DB", help="A results database written by satplanner bench.")],
    run: Annotated[
        list[int] | None,
        typer.Option(
            help="Run id, repeatable: the table and the exports of these runs (default: the table of the "
            "latest run, the exports of every stored trial)."
        ),
    ] = None,
    latest: Annotated[bool, typer.Option("--latest", help="Export only the latest run's trials.")] = False,
    table2: Annotated[bool, typer.Option("--table2", help="The latest Table II run (its table and trials).")] = False,
    as_json: JsonFlag = False,
    markdown: MarkdownOut = None,
    summary_csv: SummaryCsvOut = None,
    csv: CsvOut = None,
    parquet: ParquetOut = None,
    price_in: Annotated[
        float, typer.Option(min=0, help="LLM rows: your price in USD per million prompt tokens (for the cost).")
    ] = 0.0,
    price_out: Annotated[
        float, typer.Option(min=0, help="LLM rows: your price in USD per million completion tokens.")
    ] = 0.0,
) -> None:
    """Rebuild a run's Table I or II from the database, without running anything; export stored trials.

    Says on stderr, in one line, which run the table is of and which trials were exported.
    """
    from satplanner.bench.selection import chosen_runs, of_runs, one_table, select
    from satplanner.bench.store import ResultsDB
    from satplanner.bench.tables import compute_table, trial_rows

    with ResultsDB(db, create=False) as store:
        runs = chosen_runs(store, run, latest or table2, "table2" if table2 else None)
        tabled = runs or [store.run()]
        result = compute_table(store, one_table(tabled), price_in, price_out)
        rows, said = [], [f"table of {of_runs(tabled).what}"]
        if csv or parquet:
            exported = select(store, runs)
            rows = trial_rows(store, exported.pairs)
            said.append(f"{len(rows):,} trials exported: {exported.what}")
    typer.echo("; ".join(said), err=True)
    emit(result, as_json, markdown, summary_csv)
    export_trials(rows, csv, parquet)
