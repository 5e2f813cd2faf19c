"""Scale-out from measured terms: what a benchmark on N workers costs (``satplanner experiment scaleout``).

On a sample of the benchmark's trials, in this process, it measures the terms of Amdahl's law instead of
racing worker counts (a wall-clock race needs idle cores, which a shared machine does not have):

* the work: CPU seconds of every unit in one thread, warm (each spec's first unit pays the planner's
  build and warm-up: that excess is the *start-up* a fresh worker pays once per spec);
* the serial part: the caller's CPU seconds for what only it does, planning the units and storing every
  outcome in the results database;
* the per-task overhead of each backend: the round trip of a real task (a unit's spec and trials sent,
  received, answered) that does no work, on a local worker process and on a Dask worker on loopback.

Projected, for N workers: ``T(N) = serial + start-up + (work + tasks · overhead) / N`` against the
one-thread ``T(1) = serial + start-up + work`` (a worker's start-up runs alongside the others'); the
speed-up ``T(1) / T(N)`` is bounded by ``T(1) / (serial + start-up)``, and the N at which each worker's
share (efficiency ``speed-up / N``) falls under one half is where more stop paying.
"""

from __future__ import annotations

import math
import os
import statistics
import tempfile
import time
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from satplanner.bench.benchmark import pending_units
from satplanner.bench.runner import WorkUnit, _init_worker, pool_context, run_batch
from satplanner.bench.specs import PlannerSpec, resolve
from satplanner.bench.store import ResultsDB
from satplanner.bench.unitsize import TASK_S
from satplanner.world.scenario import Trial

WORKERS: tuple[int, ...] = (1, 2, 4, 8, 16, 32, 64, 128)
"""Worker counts projected."""
ROUND_TRIPS = 20
"""Empty tasks timed per backend (the median is reported; the minimum is the unloaded floor)."""


@dataclass
class Terms:
    """The measured terms of one sample (seconds; module docstring)."""

    trials: int
    units: int
    work_s: float
    serial_s: float
    startup_s: float
    tasks: int
    """Tasks the unit sizer makes of the work: a unit of a spec slower than ``TASK_S`` alone, faster ones batched."""
    overhead_s: dict[str, float] = field(default_factory=dict)
    """Backend (``local``, ``dask``) → median seconds of an empty task's round trip."""
    overhead_min_s: dict[str, float] = field(default_factory=dict)

    @property
    def serial_fraction(self) -> float:
        """The share of the one-thread run that no worker can take over (each worker's start-up runs alongside
        the others', so it counts once)."""
        return (self.serial_s + self.startup_s) / (self.serial_s + self.startup_s + self.work_s)

    def scaled(self, trials: int) -> Terms:
        """The terms of a run of ``trials`` trials of the same mix: work, serial part and tasks grow with it,
        the start-up and a task's overhead do not."""
        k = trials / self.trials
        units, tasks = max(1, round(self.units * k)), max(1, round(self.tasks * k))
        return Terms(trials, units, self.work_s * k, self.serial_s * k, self.startup_s, tasks,
                     self.overhead_s, self.overhead_min_s)  # fmt: skip


def _received(units: list[WorkUnit]) -> int:
    """A task that does no work: what its round trip costs is the transport (pickling, the pipe or network)."""
    return len(units)


def measure(specs: list[PlannerSpec], trials: list[Trial], dask: bool = True) -> Terms:
    """Measure the terms on ``trials`` (every spec on each), and each backend's overhead."""
    keys = [resolve(s) for s in specs]
    t0 = time.process_time()
    units = pending_units(keys, trials, [set() for _ in keys])
    plan_s = time.process_time() - t0
    results = run_batch(units)
    by_spec: dict[PlannerSpec, list[tuple[int, float]]] = {}
    for unit, (_, seconds) in zip(units, results, strict=True):
        by_spec.setdefault(unit.spec, []).append((len(unit.trials), seconds))
    work_s, startup_s, tasks = 0.0, 0.0, 0
    for runs in by_spec.values():
        rate = statistics.median(s / max(1, n) for n, s in runs[1:]) if len(runs) > 1 else runs[0][1] / runs[0][0]
        excess = max(0.0, runs[0][1] - rate * runs[0][0])
        startup_s += excess
        spec_s = sum(s for _, s in runs) - excess
        work_s += spec_s
        tasks += len(runs) if spec_s / len(runs) >= TASK_S else max(1, math.ceil(spec_s / TASK_S))
    serial_s = plan_s + _storing_s(keys, units, results)
    terms = Terms(len(trials), len(units), work_s, serial_s, startup_s, tasks)
    sample = [units[len(units) // 2]]
    backends = {"local": _local_pool, **({"dask": _dask_worker} if dask else {})}
    for name, backend in backends.items():
        with backend() as executor:
            if executor is None:
                continue
            times = _round_trips(executor, sample)
            terms.overhead_s[name], terms.overhead_min_s[name] = statistics.median(times), min(times)
    return terms


def _storing_s(keys: list[Any], units: list[WorkUnit], results: list[tuple[list[Any], float]]) -> float:
    """CPU seconds the caller spends storing every outcome (a fresh database, as a first run)."""
    with tempfile.TemporaryDirectory() as d, ResultsDB(Path(d) / "r.sqlite") as db:
        db.register(keys, "scaleout", sum(len(u.trials) for u in units), "experiment scaleout")
        t0 = time.process_time()
        for unit, (outcomes, _) in zip(units, results, strict=True):
            db.add(keys[unit.key_index], "scaleout", outcomes)
        return time.process_time() - t0


def _round_trips(executor: Executor | Any, units: list[WorkUnit]) -> list[float]:
    executor.submit(_received, units).result()  # the worker's start-up is not a task's cost
    times = []
    for _ in range(ROUND_TRIPS):
        t0 = time.perf_counter()
        executor.submit(_received, units).result()
        times.append(time.perf_counter() - t0)
    return times


@contextmanager
def _local_pool() -> Iterator[Executor]:
    pool = ProcessPoolExecutor(1, mp_context=pool_context(), initializer=_init_worker, initargs=(os.getpid(),))
    try:
        yield pool
    finally:
        pool.shutdown()


@contextmanager
def _dask_worker() -> Iterator[Any]:
    """A one-worker Dask cluster on loopback (a scheduler and a worker process), or None without Dask."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        yield None
        return
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)  # type: ignore[no-untyped-call]
    try:
        yield client
    finally:
        client.close()  # type: ignore[no-untyped-call]
        cluster.close()  # type: ignore[no-untyped-call]


def projection(
    terms: Terms, backend: str, workers: tuple[int, ...] = WORKERS, unit_tasks: bool = False
) -> list[dict[str, float]]:
    """Projected seconds, speed-up and efficiency on each worker count (module docstring); ``unit_tasks``:
    with one map unit per task, as tasks were before they were sized from the measured cost."""
    fixed = terms.serial_s + terms.startup_s
    one = fixed + terms.work_s
    dispatch = (terms.units if unit_tasks else terms.tasks) * terms.overhead_s[backend]
    rows = []
    for n in workers:
        t = one if n == 1 else fixed + (terms.work_s + dispatch) / n
        rows.append({"workers": n, "seconds": t, "speedup": one / t, "efficiency": one / t / n})
    return rows


def stops_paying(rows: list[dict[str, float]]) -> int | None:
    """The first worker count whose efficiency is under one half (None: none of those projected)."""
    return next((int(r["workers"]) for r in rows if r["efficiency"] < 0.5), None)
