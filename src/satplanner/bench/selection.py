"""Which stored trials a command reads: every one, or those of chosen runs, with one line saying which.

Exports (``table --csv`` / ``--parquet``) and the search-space scatter of ``figures`` read every
stored trial unless runs are named (``--run N``, repeatable, or ``--latest``): a database that
holds eleven planners from several benches exports all eleven. A :class:`Selection` carries the
line the command prints on stderr, so no command reads a subset without saying so.
"""

from __future__ import annotations

from dataclasses import dataclass

from satplanner.bench.specs import SpecKey
from satplanner.bench.store import ResultsDB, RunInfo
from satplanner.errors import InputError

TABLE_KINDS = {"table1": "Table I", "table2": "Table II"}
"""How a run's kind is said; an experiment's kind is said as it is."""


@dataclass(frozen=True)
class Selection:
    """Stored trials to read, as (spec key, dataset) pairs, and what they are in words."""

    pairs: list[tuple[SpecKey, str]]
    what: str
    """E.g. ``every stored trial (11 planner specs on 1 dataset)`` or ``run 3 (Table I, 2 planner specs, ...)``."""


def every_trial(db: ResultsDB) -> Selection:
    """Every trial the database holds, whichever run (or experiment) stored it."""
    pairs = db.stored_pairs()
    return Selection(pairs, f"every stored trial ({_specs_on_datasets(pairs)})")


def of_runs(runs: list[RunInfo]) -> Selection:
    """The trials of ``runs``' specs on their datasets (a spec in two runs on one dataset is read once)."""
    pairs = list(dict.fromkeys(pair for run in runs for pair in run.pairs))
    ids = ", ".join(str(r.run_id) for r in runs)
    kinds = ", ".join(dict.fromkeys(TABLE_KINDS.get(r.kind, r.kind) for r in runs))
    return Selection(pairs, f"run{'s' if len(runs) > 1 else ''} {ids} ({kinds}, {_specs_on_datasets(pairs)})")


def chosen_runs(db: ResultsDB, run_ids: list[int] | None, latest: bool, kind: str | None = None) -> list[RunInfo]:
    """The runs ``--run`` names, else the latest one (of ``kind`` when given) with ``--latest``; [] for neither."""
    if run_ids and latest:
        raise InputError("--run names the runs itself: do not combine it with --latest or --table2")
    if run_ids:
        return [db.run(run_id) for run_id in dict.fromkeys(run_ids)]
    return [db.run(None, kind)] if latest else []


def select(db: ResultsDB, runs: list[RunInfo]) -> Selection:
    """The trials of ``runs``, or every stored trial when none is chosen."""
    return of_runs(runs) if runs else every_trial(db)


def _specs_on_datasets(pairs: list[tuple[SpecKey, str]]) -> str:
    """``2 planner specs on 1 dataset``, or ``dataset 1a2b3c4d5e6f`` for one."""
    specs = len({key for key, _ in pairs})
    datasets = list(dict.fromkeys(dataset for _, dataset in pairs))
    where = f"dataset {datasets[0][:12]}" if len(datasets) == 1 else f"{len(datasets)} datasets"
    return f"{specs} planner spec{'s' if specs != 1 else ''} on {where}"


def one_table(runs: list[RunInfo]) -> RunInfo:
    """The runs a table is of, as one run: their specs together, on the one dataset they share."""
    datasets = {r.dataset_hash for r in runs}
    if len(datasets) > 1:
        ids = ", ".join(str(r.run_id) for r in runs)
        raise InputError(f"runs {ids} are on different datasets: a table is of one (--csv exports them all)")
    keys = list(dict.fromkeys(k for r in runs for k in r.keys))
    last = runs[-1]
    return RunInfo(last.run_id, last.kind, last.dataset_hash, keys, last.command, all(r.finished for r in runs))
