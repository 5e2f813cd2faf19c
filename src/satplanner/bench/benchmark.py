"""The benchmark as one object, after OMPL's ``Benchmark``: problems, planners, a results store, ``run()``, results.

    from satplanner.bench import Benchmark

    bench = Benchmark(["astar", "dstar-lite"], scen=["data"], db="results.sqlite", workers=2)
    report = bench.run()                      # only what the database does not hold yet
    rows = bench.rows()                       # one dict per trial: spec, keys, metrics, failure kind
    table = bench.table()                     # Table I of the run, as ``satplanner bench`` prints it

The command line (``bench``, ``table``, ``experiment``, ``figures``) is a thin layer over this
class, so a Python user and the CLI run the same thing. Resume semantics: for every spec the
trials already stored under its key (planner, config hash, prompt version, dataset hash) are
skipped and only the rest are dispatched, so a run over a finished database dispatches
nothing and starts no worker. Each run writes ``<db stem>-logs/run-<id>.log`` beside the database.

Opening the database checks the whole file (``PRAGMA integrity_check``, :mod:`satplanner.bench.store`), so a
command opens it once and passes the open store to :meth:`Benchmark.run`, :meth:`~Benchmark.table` and
:meth:`~Benchmark.rows` (``store=``); called without one, each opens the database for itself.

``executor`` says what the robot is: ``grid`` (default) or a simulated tensegrity, ``kinematic``
or ``mujoco``, which only the planners that sense can drive (see :mod:`satplanner.bench.trial`);
``limit`` keeps the first N trials in dataset order (a fixed subset, for the slow executors).

``trial_timeout`` bounds one trial's wall time (:func:`trial_limit`): by default a planner from a plugin gets
:data:`DEFAULT_TRIAL_TIMEOUT_S` and the built-in planners none; a trial past its limit has its worker process
stopped and is reported as a ``timeout`` error, not stored, so a rerun retries it (:mod:`satplanner.bench.runner`).
"""

from __future__ import annotations

import glob
import logging
import os
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console

from satplanner.bench.display import BenchProgress
from satplanner.bench.runner import Runner, WorkUnit
from satplanner.bench.specs import BuildTimeout, PlannerSpec, SpecKey, build_within, from_plugin, resolve
from satplanner.bench.store import ResultsDB, RunInfo, results_path
from satplanner.bench.tables import BenchTable, compute_table, trial_rows
from satplanner.bench.trial import TrialOutcome, check_executor
from satplanner.errors import InputError
from satplanner.planners.base import Planner
from satplanner.world.dataset import dataset_hash, ensure_default_dataset
from satplanner.world.scenario import Trial, load_trials


def scenario_files(paths: Sequence[str | Path]) -> list[Path]:
    """The ``.scen`` files named, or the default dataset's when none are.

    A folder contributes every ``*.scen`` inside; a name with ``*``, ``?`` or ``[`` that is not
    an existing file is expanded as a glob (a quoted ``'data/*.scen'``), so what a shell glob
    gives and the glob itself name the same files.
    """
    if not paths:
        return ensure_default_dataset()
    files: list[Path] = []
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            found = sorted(p.glob("*.scen"))
            if not found:
                raise InputError("no .scen files in this folder", p)
        elif not p.exists() and glob.has_magic(str(raw)):
            found = sorted(Path(m) for m in glob.glob(str(raw)))
            if not found:
                raise InputError("no scenario file matches this pattern", p)
        else:
            found = [p]
        files += found
    names = [f.name for f in files]
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise InputError(f"two scenario files share the name {clash[0]!r}: trial ids would collide")
    return files


@dataclass
class RunReport:
    """What a run did: trials dispatched and stored, trials that raised (not stored), warnings."""

    run_id: int
    dispatched: int = 0
    stored: int = 0
    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    seconds: float = 0.0


ProgressHook = Callable[[SpecKey, list[TrialOutcome]], None]


DEFAULT_TRIAL_TIMEOUT_S = float(os.environ.get("SATPLANNER_TRIAL_TIMEOUT_S", "600"))
"""The default wall-time limit of one trial of a CPU-bound planner from a plugin: far above any legitimate trial
(the slowest built-in trials, MuJoCo's, take tens of seconds here), yet a plugin that never returns holds the
benchmark up for ten minutes a trial, not for ever. ``$SATPLANNER_TRIAL_TIMEOUT_S`` overrides it."""


def trial_limit(key: SpecKey, trial_timeout: float | None) -> float | None:
    """The wall-time seconds one trial of ``key`` may take (None: no limit), given ``Benchmark(trial_timeout=...)``.

    ``None`` (the default): :data:`DEFAULT_TRIAL_TIMEOUT_S` for a CPU-bound planner from a plugin, no limit for
    the built-in planners (bounded by their own iteration, move and turn budgets, and run in this process at
    full speed, which a limit would not allow: see :mod:`satplanner.bench.runner`) and none for network-bound
    configurations (an LLM's trial can take many minutes, paced by the model). ``0``: no limit for any trial.
    A positive number: that limit for every trial, built-in and network-bound ones included.
    """
    if trial_timeout is None and key.network_bound:
        return None
    return build_limit(key.spec, trial_timeout)


def build_limit(spec: PlannerSpec, trial_timeout: float | None) -> float | None:
    """The wall-time seconds building ``spec``'s planner may take: its trials' limit (:func:`trial_limit`), which
    is not known to be network-bound before it is built (a plugin's constructor gets the default either way)."""
    if trial_timeout is None:
        return DEFAULT_TRIAL_TIMEOUT_S if from_plugin(spec) else None
    return trial_timeout or None


class Benchmark:
    """Planner specs on a set of trials, stored resumably in a results database.

    ``planners``: specs (``PlannerSpec`` or text ``NAME[:KEY=VALUE,...]``) or built planners (each runs as the spec
    of its options, :meth:`PlannerSpec.of_planner`). Each spec is built once here (a given planner is not built
    again): that planner is checked against ``executor``, gives the spec's key (:func:`resolve`) and, for an LLM,
    checks it can run (:meth:`~satplanner.planners.base.Planner.check_ready`). ``scen``: ``.scen``
    files, folders or globs (default: the 1,000-trial dataset, generated once); or pass
    ``trials`` directly (then ``scen`` names the files they came from, for the dataset hash).
    ``db``: the SQLite results database (default :func:`~satplanner.bench.store.default_db`). ``kind`` labels the run
    (``table1``, ``table2``, or an experiment's name). ``workers`` local processes (default: all
    cores), or ``dask_scheduler``; LLM-bound specs run in ``llm_concurrency`` threads.
    ``executor``: the robot (module docstring); ``limit``: only the first N trials. ``maps_root``: the folder
    the scenarios' maps must lie in (default: each ``.scen``'s own, :func:`~satplanner.world.scenario.load_trials`).
    ``trial_timeout``: a trial's wall-time limit in seconds, 0 for none (default: :func:`trial_limit`).
    """

    def __init__(
        self,
        planners: Sequence[PlannerSpec | str | Planner],
        scen: Sequence[str | Path] = (),
        db: str | Path | None = None,
        *,
        trials: list[Trial] | None = None,
        kind: str = "table1",
        workers: int | None = None,
        dask_scheduler: str | None = None,
        llm_concurrency: int = 4,
        octile: bool = False,
        executor: str = "grid",
        limit: int | None = None,
        maps_root: str | Path | None = None,
        trial_timeout: float | None = None,
    ) -> None:
        if trial_timeout is not None and not trial_timeout >= 0:  # NaN too
            raise InputError(f"--trial-timeout must be 0 (no limit) or a number of seconds, got {trial_timeout}")
        self.trial_timeout = trial_timeout
        given: dict[PlannerSpec, Planner | None] = {}
        for p in planners:
            if isinstance(p, Planner):
                given.setdefault(PlannerSpec.of_planner(p), p)
            else:
                given.setdefault(p if isinstance(p, PlannerSpec) else PlannerSpec.parse(p), None)
        if not given:
            raise InputError("a benchmark needs at least one planner")
        self.files = scenario_files(scen)
        if trials is None:
            trials = [t for f in self.files for t in load_trials(f, octile, maps_root)]
        self.trials = trials
        self.dataset_size = len(trials)  # the whole dataset: --limit runs a subset, the tables say "N of" it
        if limit is not None:
            if limit < 1:
                raise InputError(f"--limit must be at least 1, got {limit}")
            self.trials = self.trials[:limit]
        self.executor = executor
        self.db_path = results_path(db)
        self.kind = kind
        self.runner = Runner(workers, dask_scheduler, llm_concurrency)
        self.left_out: list[str] = []
        """Specs whose planner was not built within its limit (:func:`build_limit`): reported as errors of the run."""
        for s, ready in list(given.items()):
            if ready is None:  # the one build of each spec
                try:
                    given[s] = build_within(s, build_limit(s, trial_timeout))
                except BuildTimeout as exc:
                    self.left_out.append(f"{s.label}: {exc}; left out of this run")
                    del given[s]
        if not given:
            raise InputError(f"no planner was built: {'; '.join(self.left_out)}")
        self.specs = list(given)
        built = [p for p in given.values() if p is not None]
        for planner in built:  # one clear refusal before anything runs
            check_executor(planner, executor)
        self.keys = [resolve(s, executor, p) for s, p in zip(self.specs, built, strict=True)]
        for key, planner in zip(self.keys, built, strict=True):  # before any trial runs: one error, not one per trial
            if key.network_bound:
                planner.check_ready()
        self.dataset_hash = dataset_hash(self.files)
        self.run_id: int | None = None

    def run(
        self,
        command: str = "",
        progress: bool = False,
        console: Console | None = None,
        store: ResultsDB | None = None,
    ) -> RunReport:
        """Run every trial the database does not hold yet; the run is recorded (its id in ``run_id``).

        ``progress`` draws one bar per spec on ``console`` (stderr by default). Ctrl-C keeps
        every finished trial (rerunning resumes) and re-raises ``KeyboardInterrupt``. ``store``: the
        database already open (module docstring).
        """
        console = console or Console(stderr=True, highlight=False, emoji=False, soft_wrap=True)
        with self._opened(store) as store:
            source = ", ".join(str(f) for f in self.files[:3]) + (" ..." if len(self.files) > 3 else "")
            store.register(self.keys, self.dataset_hash, self.dataset_size, source)
            self.run_id = run_id = store.start_run(self.kind, self.dataset_hash, self.keys, command)
            with _run_log(self.db_path, run_id) as log:
                log.info("run %d: %d trials from %d scenario files, dataset %s", run_id, len(self.trials),
                         len(self.files), self.dataset_hash)  # fmt: skip
                tallies = [store.tally(k, self.dataset_hash) for k in self.keys]
                try:
                    with BenchProgress(self.keys, tallies, not progress, console) as bar:
                        return self._dispatch(store, run_id, log, bar.unit, bar.start)
                except KeyboardInterrupt:
                    log.warning("interrupted; finished trials are stored")
                    raise

    def _dispatch(
        self,
        db: ResultsDB,
        run_id: int,
        log: logging.Logger,
        on_unit: ProgressHook,
        on_start: Callable[[list[int]], None],
    ) -> RunReport:
        """Dispatch the pending units, storing each one's results as it arrives."""
        t0 = time.perf_counter()
        report = RunReport(run_id, errors=list(self.left_out))
        done = [db.done_trials(k, self.dataset_hash) for k in self.keys]
        limits = [trial_limit(k, self.trial_timeout) for k in self.keys]
        units = pending_units(self.keys, self.trials, done, limits)
        pending = [0] * len(self.keys)
        for u in units:
            pending[u.key_index] += len(u.trials)
        for key, n, d in zip(self.keys, pending, done, strict=True):
            log.info("%s [%s, prompt %s]: %d stored, %d to run", key.label, key.config_hash, key.prompt_version,
                     len(d), n)  # fmt: skip
        on_start(pending)
        for unit, outcomes in self.runner.run(units) if units else ():
            key = self.keys[unit.key_index]
            report.dispatched += len(outcomes)
            report.stored += db.add(key, self.dataset_hash, outcomes)
            for o in outcomes:
                if o.warning:
                    report.warnings.append(o.warning)
                    log.warning("%s", o.warning)
                if o.error:
                    report.errors.append(f"{key.label} on {o.trial_id}: {o.error.splitlines()[0]}")
                    log.error("%s on %s raised (not stored, rerun retries it): %s", key.label, o.trial_id, o.error)
            on_unit(key, outcomes)
        if not report.errors:
            db.finish_run(run_id)
        report.seconds = time.perf_counter() - t0
        log.info("dispatched %d trials, stored %d, %d errors, in %.1f s", report.dispatched, report.stored,
                 len(report.errors), report.seconds)  # fmt: skip
        return report

    def _info(self, store: ResultsDB) -> RunInfo:
        """The recorded run: the last :meth:`run`, else these specs on this dataset as a virtual run."""
        if self.run_id is not None:
            return store.run(self.run_id)
        return RunInfo(0, self.kind, self.dataset_hash, self.keys, "", False)

    def table(self, store: ResultsDB | None = None) -> BenchTable:
        """Table I or II (by ``kind``) of the stored trials of these specs on this dataset."""
        with self._opened(store) as store:
            return compute_table(store, self._info(store))

    def rows(self, store: ResultsDB | None = None) -> list[dict[str, Any]]:
        """One dict per stored trial (``pandas.DataFrame(bench.rows())`` works): spec, keys, metrics, kind."""
        with self._opened(store) as store:
            return trial_rows(store, self._info(store).pairs)

    @contextmanager
    def _opened(self, store: ResultsDB | None) -> Iterator[ResultsDB]:
        """``store`` (the caller's, left open), else the database opened for this call and closed after it."""
        if store is not None:
            yield store
            return
        with ResultsDB(self.db_path) as opened:
            yield opened


def pending_units(
    keys: list[SpecKey], trials: list[Trial], done: list[set[str]], limits: Sequence[float | None] = ()
) -> list[WorkUnit]:
    """Work units for the trials not yet stored, map-major so every spec advances together.

    CPU-bound specs get one unit per map (the trials of one map, in file order); network-bound
    specs one unit per trial, so each LLM trial is stored the moment it finishes. ``limits[i]`` is the
    per-trial wall-time limit of ``keys[i]``'s units (:func:`trial_limit`; none when not given).
    """
    limits = list(limits) or [None] * len(keys)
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
                units += [WorkUnit(i, key.spec, (t,), True, key.executor, limits[i]) for t in todo]
            else:
                units.append(WorkUnit(i, key.spec, todo, executor=key.executor, limit=limits[i]))
    return units


@contextmanager
def _run_log(db_path: Path, run_id: int) -> Iterator[logging.Logger]:
    """A logger writing to ``<db stem>-logs/run-<id>.log`` next to the database, closed afterwards."""
    folder = db_path.parent / f"{db_path.stem}-logs"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(folder / f"run-{run_id:04d}.log", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write the run log beside the database: {exc.strerror}", folder) from None
    logger = logging.getLogger(f"satplanner.bench.run.{db_path.resolve()}.{run_id}")
    logger.setLevel(logging.INFO)
    logger.propagate = False
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    logger.addHandler(handler)
    try:
        yield logger
    finally:
        handler.close()
        logger.removeHandler(handler)
