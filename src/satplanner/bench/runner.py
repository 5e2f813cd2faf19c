"""Where trials run: in-process, on a local process pool, on a Dask cluster, or in threads for LLMs.

The unit of work is a :class:`WorkUnit`: one planner spec and the trials of one map (so a
worker builds the planner and receives the map once per unit). CPU-bound units start at
once in a thread of this process; ``workers - 1`` worker processes (one thread each) join
only when the work left would outlast their start-up (:class:`_LocalRun`), so small runs
never pay for a pool. With a scheduler address they go to an existing Dask cluster instead.
A task sent to a worker process or a Dask worker is a batch of units sized from the measured
cost per trial (:mod:`satplanner.bench.unitsize`), so a task's dispatch is a small part of it.
Units of network-bound (LLM) configurations hold one trial each and run in a thread pool of
``llm_concurrency`` threads, since they wait on the network rather than the CPU. Whatever
the backend, finished units come back to the caller's thread one by one (:meth:`Runner.run`
yields them), which is the only writer of the results database.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import queue
import re
import signal
import statistics
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

from satplanner.bench.specs import PlannerSpec
from satplanner.bench.trial import TrialOutcome, run_trial
from satplanner.bench.unitsize import UnitSizer
from satplanner.errors import InputError, SatplannerError
from satplanner.planners.base import Planner
from satplanner.world.scenario import Trial


@dataclass(frozen=True)
class WorkUnit:
    """One planner spec on a few trials (of one map); ``key_index`` says which spec of the run."""

    key_index: int
    spec: PlannerSpec
    trials: tuple[Trial, ...]
    network_bound: bool = False
    executor: str = "grid"
    """What the robot is (:data:`satplanner.bench.trial.EXECUTORS`): the grid simulator, or a simulated robot."""


Closer = Callable[[bool], None]
"""Shuts a backend down; the argument says whether the run is being aborted."""


class WorkerCrash(SatplannerError):
    """A worker process died; what finished before is stored, and rerunning the same command resumes."""


_PLANNERS: dict[PlannerSpec, Planner] = {}


def run_unit(
    spec: PlannerSpec, trials: tuple[Trial, ...], warm_up: bool = True, executor: str = "grid"
) -> list[TrialOutcome]:
    """Run ``spec`` on ``trials`` through ``executor`` (in whatever process this is); one planner per process.

    A newly built planner first solves the unit's first trial once, untimed and discarded
    (``warm_up``), so one-off costs (numba compilation, model loading) are not charged to
    whichever trial happens to come first; network-bound units skip it. The warm-up always runs
    on the grid simulator: the planner's one-off costs are the same, a simulated robot's are not.
    """
    planner = _PLANNERS.get(spec)
    if planner is None:
        planner = _PLANNERS[spec] = spec.build()
        if warm_up and trials:
            run_trial(planner, trials[0])
    return [run_trial(planner, t, executor) for t in trials]


def run_batch(units: list[WorkUnit]) -> list[tuple[list[TrialOutcome], float]]:
    """Run a task's units one after another (see :mod:`satplanner.bench.unitsize`): each unit's outcomes
    and the CPU seconds it took here, which size the next tasks."""
    out = []
    for u in units:
        t0 = time.thread_time()
        outcomes = run_unit(u.spec, u.trials, executor=u.executor)
        out.append((outcomes, time.thread_time() - t0))
    return out


def _init_worker(parent: int) -> None:
    """Pool worker set-up: one BLAS/torch thread per process (more threads only slow 2 cores down).

    Workers ignore SIGINT: Ctrl-C in a terminal reaches the whole process group, and a worker
    interrupted inside a compiled callback (numba's cache write) prints a stray traceback. The
    parent handles Ctrl-C and terminates the workers itself (:func:`_shutdown`). A worker also
    exits when the bench process ``parent`` dies without a word (``kill -9``, the OOM killer):
    see :func:`_exit_with_parent`.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(parent,), name="parent-watch", daemon=True).start()
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[var] = "1"
    logging.getLogger("distributed").setLevel(logging.ERROR)


PARENT_POLL_S = 0.5


def _exit_with_parent(parent: int) -> None:
    """Exit this worker as soon as process ``parent`` is gone.

    A forkserver worker's own parent is the fork server, not the bench, so the kernel's
    parent-death signal (``PR_SET_PDEATHSIG``) cannot be used; the bench's pid is polled. A dead
    parent's pid is reaped by init and not reused within a poll interval in practice. Once the
    workers are gone the fork server and the resource tracker see their pipes close and exit too.
    """
    while True:
        time.sleep(PARENT_POLL_S)
        try:
            os.kill(parent, 0)
        except ProcessLookupError:
            os._exit(0)
        except PermissionError:  # the pid now belongs to another user's process: ours is gone
            os._exit(0)


def default_workers() -> int:
    """All cores."""
    return os.cpu_count() or 1


SCHEDULER_ADDRESS = re.compile(r"(?:[a-z][a-z0-9+]*://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})")
"""A Dask scheduler's address as a Client takes it: ``[PROTOCOL://]HOST:PORT`` (an IPv6 host in brackets)."""


def check_scheduler_address(address: str) -> str:
    """``address`` when it is a scheduler address (:data:`SCHEDULER_ADDRESS`, port 1-65535); else an InputError."""
    match = SCHEDULER_ADDRESS.fullmatch(address)
    if match is None or not 0 < int(match.group(1)) < 65536:
        raise InputError(
            f"bad --dask-scheduler {address[:80]!r}: expected [PROTOCOL://]HOST:PORT, e.g. tcp://10.0.0.5:8786"
        )
    return address


class Runner:
    """Dispatches work units to the configured backends and yields them back as they finish."""

    def __init__(self, workers: int | None = None, dask_scheduler: str | None = None, llm_concurrency: int = 4):
        self.workers = max(1, workers or default_workers())
        self.dask_scheduler = None if dask_scheduler is None else check_scheduler_address(dask_scheduler)
        self.llm_concurrency = max(1, llm_concurrency)

    def run(self, units: list[WorkUnit]) -> Iterator[tuple[WorkUnit, list[TrialOutcome]]]:
        """Run every unit; yield ``(unit, outcomes)`` in completion order, in the caller's thread."""
        done: queue.Queue[tuple[WorkUnit, Any]] = queue.Queue()
        closers: list[Closer] = []
        finished = False
        local: _LocalRun | _DaskRun | None = None
        try:
            for unit, future in self._submit(units, closers):
                future.add_done_callback(lambda f, u=unit: done.put((u, f)))
            cpu = [u for u in units if not u.network_bound]
            if cpu:
                local = (
                    _DaskRun(cpu, self._client(), done) if self.dask_scheduler else _LocalRun(cpu, self.workers, done)
                )
                closers.append(local.close)
            for _ in units:
                unit, future = _next(done)
                if local is not None:
                    local.refill()
                yield unit, _result(future)
            finished = True
        finally:
            for close in reversed(closers):
                close(not finished)

    def _submit(self, units: list[WorkUnit], closers: list[Closer]) -> Iterator[tuple[WorkUnit, Any]]:
        """Submit the network-bound units to their thread pool, registering how to shut it down."""
        net = [u for u in units if u.network_bound]
        if net:
            threads = ThreadPoolExecutor(self.llm_concurrency, thread_name_prefix="satplanner-llm")
            closers.append(lambda abort: threads.shutdown(wait=not abort, cancel_futures=True))
            yield from ((u, threads.submit(run_unit, u.spec, u.trials, False, u.executor)) for u in net)

    def _cpu_backend(self, units: list[WorkUnit], done: queue.Queue[tuple[WorkUnit, Any]]) -> _LocalRun | _DaskRun:
        """The Dask cluster when a scheduler is given, else this machine."""
        if self.dask_scheduler:
            return _DaskRun(units, self._client(), done)
        return _LocalRun(units, self.workers, done)

    def _client(self) -> Any:
        """A client of the Dask scheduler at ``dask_scheduler``."""
        try:
            from distributed import Client
        except ImportError:
            raise SatplannerError("--dask-scheduler needs dask[distributed]: install satplanner[cluster]") from None
        try:
            return Client(self.dask_scheduler, timeout=10, set_as_default=False)  # type: ignore[no-untyped-call]
        except OSError as exc:
            raise SatplannerError(f"cannot reach the Dask scheduler {self.dask_scheduler}: {exc}") from None


POOL_WORTH_S = float(os.environ.get("SATPLANNER_POOL_AFTER_S", "3.0"))
"""Seconds of CPU-bound work left above which more worker processes are started: a forkserver
worker needs about 1-4 s on a loaded 2-core machine before its first result (interpreter,
imports, compiled search code), so less work than this finishes sooner in the thread already running.
The work is measured in CPU time of that thread: on a loaded machine its wall time per trial grows
several-fold, and 1,000 A* trials (under a CPU second) looked like 6 s of work and started a pool
that only competed with the thread for the cores.
``$SATPLANNER_POOL_AFTER_S`` overrides it; 0 runs every unit on worker processes from the start."""


MIN_TIMED_S = 0.2
"""In-thread CPU seconds measured before the rate is trusted (one short unit is too noisy on a loaded machine)."""


ABORT_JOIN_S = 60.0
"""How long an aborted run waits for the in-process thread's current unit (units are sized in fractions of a second)."""


class _LocalRun:
    """CPU-bound units on this machine: at once in a thread of this process, plus ``workers - 1``
    processes once the work left would outlast their start-up (both take units from one queue).

    So a small run (``bench --planner astar``: a fraction of a millisecond per trial) never pays
    for a process pool, and more workers are never slower than fewer: the thread starts right away
    in every case, and the pool joins only when the measured rate says it pays. The estimate uses
    each unit's time, leaving out the first unit of every spec (it builds and warms the planner).
    """

    def __init__(self, units: list[WorkUnit], workers: int, done: queue.Queue[tuple[WorkUnit, Any]]) -> None:
        self.sizer = UnitSizer(units, workers)
        self.left = sum(len(u.trials) for u in units)
        self.workers = workers
        self.done = done
        self.lock = threading.Lock()
        self.feeding = threading.Lock()
        self.stop = threading.Event()
        self.pool: ProcessPoolExecutor | None = None
        self.in_pool = 0
        self.seconds = 0.0
        self.rates: list[float] = []
        """Seconds per trial of each timed unit."""
        self.thread = threading.Thread(target=self._work, name="satplanner-bench", daemon=True)
        if workers > 1 and POOL_WORTH_S <= 0:
            self._start_pool()  # every unit on worker processes, none in this one
        else:
            self.thread.start()

    def _take(self, batch: bool = False) -> list[WorkUnit]:
        """The next unit (the thread's), or the next sized batch (a pool task's); empty when none is left."""
        with self.lock:
            if self.stop.is_set() or not self.sizer.todo:
                return []
            units = self.sizer.take() if batch else [self.sizer.todo.popleft()]
            self.left -= sum(len(u.trials) for u in units)
            return units

    def _work(self) -> None:
        """The in-process thread: run units until none are left, deciding after each whether a pool pays."""
        while units := self._take():
            unit = units[0]
            warm = unit.spec in _PLANNERS
            future: Future[list[TrialOutcome]] = Future()
            t0 = time.thread_time()
            try:
                future.set_result(run_unit(unit.spec, unit.trials, executor=unit.executor))
            except BaseException as exc:  # reported to the caller's thread like a pool's exception
                future.set_exception(exc)
            if warm:
                elapsed = time.thread_time() - t0
                self.seconds += elapsed
                self.rates.append(elapsed / max(1, len(unit.trials)))
                self.sizer.observe(unit.spec, len(unit.trials), elapsed)
            self.done.put((unit, future))
            if (
                self.pool is None
                and self.workers > 1
                and self.seconds >= MIN_TIMED_S
                and self._seconds_left() > POOL_WORTH_S
            ):
                self._start_pool()

    def _seconds_left(self) -> float:
        """In-thread seconds the units not yet taken would need, at the median rate of the timed units
        (a median, so one unit that paid a one-off cost, such as loading compiled code, does not count)."""
        return statistics.median(self.rates) * self.left

    def _start_pool(self) -> None:
        ctx = pool_context()
        with self.lock:
            if self.stop.is_set():
                return
            self.pool = ProcessPoolExecutor(
                self.workers - 1, mp_context=ctx, initializer=_init_worker, initargs=(os.getpid(),)
            )
        self.refill()

    def refill(self) -> None:
        """Keep two units per pool process in flight (called from the caller's thread after each result)."""
        pool = self.pool
        if pool is None:
            return
        with self.feeding:
            while self.in_pool < 2 * (self.workers - 1) and (units := self._take(batch=True)):
                with self.lock:
                    self.in_pool += 1
                future = pool.submit(run_batch, units)
                future.add_done_callback(lambda f, b=units: self._returned(b, f))

    def _returned(self, units: list[WorkUnit], future: Future[Any]) -> None:
        with self.lock:
            self.in_pool -= 1
            _deliver(units, future, self.sizer, self.done)

    def close(self, abort: bool) -> None:
        """Stop taking units and stop the pool's processes at once: on abort nobody stores what they
        would finish, and after a complete run they are idle (waiting would only wait for late starters)."""
        self.stop.set()
        if self.pool is not None:
            _shutdown(self.pool, True)
        if self.thread.is_alive():
            # On abort too: the thread ends after its current unit (it checks ``stop`` between units), and a
            # daemon thread still inside OMPL's C++ when the interpreter exits aborts the process
            # ("PyGILState_Release", exit 134) instead of letting the error be reported.
            self.thread.join(ABORT_JOIN_S if abort else None)


class _DaskRun:
    """CPU-bound units on a Dask cluster: sized batches (:mod:`satplanner.bench.unitsize`), two per worker
    thread in flight, the next ones sized by what the returned ones measured."""

    def __init__(self, units: list[WorkUnit], client: Any, done: queue.Queue[tuple[WorkUnit, Any]]) -> None:
        self.client, self.done = client, done
        self.slots = 2 * max(1, sum(client.nthreads().values()))
        self.sizer = UnitSizer(units, self.slots // 2)
        self.lock = threading.Lock()
        self.in_flight = 0
        self.refill()

    def refill(self) -> None:
        """Submit batches until every slot holds one (called after each result, and at the start)."""
        with self.lock:
            while self.in_flight < self.slots and (units := self.sizer.take()):
                self.in_flight += 1
                future = self.client.submit(run_batch, units, pure=False)
                future.add_done_callback(lambda f, b=units: self._returned(b, f))

    def _returned(self, units: list[WorkUnit], future: Any) -> None:
        with self.lock:
            self.in_flight -= 1
            _deliver(units, future, self.sizer, self.done)

    def close(self, abort: bool) -> None:
        """Close the client (the cluster keeps running: it is not ours)."""
        self.client.close()


def _deliver(units: list[WorkUnit], batch: Any, sizer: UnitSizer, done: queue.Queue[tuple[WorkUnit, Any]]) -> None:
    """Hand a finished batch's units to the caller one by one (a failed batch fails each of its units),
    recording the measured seconds of each unit that ran on a warm planner."""
    try:
        results = batch.result()
    except BaseException as exc:
        results = [exc] * len(units)
    for unit, result in zip(units, results, strict=True):
        future: Future[list[TrialOutcome]] = Future()
        if isinstance(result, BaseException):
            future.set_exception(result)
        else:
            outcomes, seconds = result
            sizer.observe(unit.spec, len(unit.trials), seconds)
            future.set_result(outcomes)
        done.put((unit, future))


def pool_context() -> multiprocessing.context.BaseContext:
    """How worker processes start: ``forkserver``, or ``fork`` when ``__main__`` names a file that is not there.

    A forkserver (or spawn) worker first re-imports the parent's ``__main__`` from its file. Code read from
    standard input (``python - <<EOF``, ``python < script.py``) has ``__file__ == "<stdin>"``, which no worker
    can open: each would die at start and the pool break. Forked workers copy the parent instead and read no
    file; they never need the parent's ``__main__`` (a unit is a spec and trials, rebuilt from the registries).
    A notebook's kernel and ``python -c`` have no ``__file__`` at all, so they keep the forkserver.
    """
    main_file = getattr(sys.modules["__main__"], "__file__", None)
    method = "forkserver" if main_file is None or os.path.isfile(main_file) else "fork"
    return multiprocessing.get_context(method)


def _shutdown(pool: Executor, abort: bool) -> None:
    """Stop a pool; on abort (Ctrl-C, an error) stop its worker processes at once instead of letting
    them finish units whose results nobody will store."""
    pool.shutdown(wait=not abort, cancel_futures=True)
    if abort:
        for process in (getattr(pool, "_processes", None) or {}).values():
            process.terminate()


def _next(done: queue.Queue[tuple[WorkUnit, Any]]) -> tuple[WorkUnit, Any]:
    """Wait for the next finished unit, waking up regularly so Ctrl-C is handled at once."""
    while True:
        try:
            return done.get(timeout=0.25)
        except queue.Empty:
            continue


def _result(future: Future[list[TrialOutcome]] | Any) -> list[TrialOutcome]:
    """A unit's outcomes; a dead worker process becomes :class:`WorkerCrash`."""
    try:
        outcomes: list[TrialOutcome] = future.result()
    except BrokenProcessPool as exc:
        raise WorkerCrash(f"a worker process died ({exc}); finished trials are stored, rerun to resume") from None
    return outcomes
