"""A benchmark run: which trials remain, dispatching them, storing each result, progress and the log.

Resume semantics: for every spec the trials already stored under its key (planner, config
hash, prompt version, dataset hash) are skipped; only the rest are dispatched. A run over
a finished database therefore dispatches nothing, starts no worker and returns at once.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from satplanner.bench.runner import Runner, WorkUnit
from satplanner.bench.specs import SpecKey
from satplanner.bench.store import ResultsDB
from satplanner.bench.trial import TrialOutcome
from satplanner.world.scenario import Trial

ProgressHook = Callable[[SpecKey, list[TrialOutcome]], None]


@dataclass
class RunReport:
    """What a run did: trials dispatched and stored, trials that raised (not stored), warnings."""

    run_id: int
    dispatched: int = 0
    stored: int = 0
    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    seconds: float = 0.0


def pending_units(keys: list[SpecKey], trials: list[Trial], done: list[set[str]]) -> list[WorkUnit]:
    """Work units for the trials not yet stored, map-major so every spec advances together.

    CPU-bound specs get one unit per map (the trials of one map, in file order); network-bound
    specs one unit per trial, so each LLM trial is stored the moment it finishes.
    """
    by_map: dict[tuple[str, str], list[Trial]] = {}
    for t in trials:
        by_map.setdefault((t.scen_file, t.hexmap.name), []).append(t)
    units = []
    for group in by_map.values():
        for i, key in enumerate(keys):
            todo = tuple(t for t in group if t.trial_id not in done[i])
            if not todo:
                continue
            if key.network_bound:
                units += [WorkUnit(i, key.spec, (t,), True) for t in todo]
            else:
                units.append(WorkUnit(i, key.spec, todo))
    return units


def run_benchmark(
    db: ResultsDB,
    run_id: int,
    keys: list[SpecKey],
    trials: list[Trial],
    dataset_hash: str,
    runner: Runner,
    log: logging.Logger,
    on_unit: ProgressHook | None = None,
    on_start: Callable[[list[int]], None] | None = None,
) -> RunReport:
    """Run every not-yet-stored trial of every spec, storing each unit's results as it arrives.

    ``on_start`` receives the number of pending trials per spec before anything runs;
    ``on_unit`` is called after each unit is stored (for the progress bar).
    """
    t0 = time.perf_counter()
    report = RunReport(run_id)
    done = [db.done_trials(k, dataset_hash) for k in keys]
    units = pending_units(keys, trials, done)
    pending = [0] * len(keys)
    for u in units:
        pending[u.key_index] += len(u.trials)
    for key, n, d in zip(keys, pending, done, strict=True):
        log.info("%s [%s, prompt %s]: %d stored, %d to run", key.label, key.config_hash, key.prompt_version, len(d), n)
    if on_start:
        on_start(pending)
    if units:
        for unit, outcomes in runner.run(units):
            key = keys[unit.key_index]
            report.dispatched += len(outcomes)
            report.stored += db.add(key, dataset_hash, outcomes)
            for o in outcomes:
                if o.warning:
                    report.warnings.append(o.warning)
                    log.warning("%s", o.warning)
                if o.error:
                    first = o.error.splitlines()[0]
                    report.errors.append(f"{key.label} on {o.trial_id}: {first}")
                    log.error("%s on %s raised (not stored, rerun retries it): %s", key.label, o.trial_id, o.error)
            if on_unit:
                on_unit(key, outcomes)
    if not report.errors:
        db.finish_run(run_id)
    report.seconds = time.perf_counter() - t0
    log.info(
        "dispatched %d trials, stored %d, %d errors, in %.1f s",
        report.dispatched,
        report.stored,
        len(report.errors),
        report.seconds,
    )
    return report


def open_run_log(db_path: Path, run_id: int) -> logging.Logger:
    """A logger writing to ``<db stem>-logs/run-<id>.log`` next to the database."""
    folder = db_path.parent / f"{db_path.stem}-logs"
    folder.mkdir(parents=True, exist_ok=True)
    logger = logging.getLogger(f"satplanner.bench.run.{db_path.resolve()}.{run_id}")
    logger.setLevel(logging.INFO)
    logger.propagate = False
    handler = logging.FileHandler(folder / f"run-{run_id:04d}.log", encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    logger.addHandler(handler)
    return logger


def close_run_log(log: logging.Logger) -> None:
    """Flush and detach the run log's file handler."""
    for handler in list(log.handlers):
        handler.close()
        log.removeHandler(handler)
