"""Where trials run: in-process, on a local process pool, on a Dask cluster, or in threads for LLMs.

The unit of work is a :class:`WorkUnit`: one planner spec and the trials of one map (so a
worker builds the planner and receives the map once per unit). CPU-bound units start at
once in a thread of this process; ``workers - 1`` worker processes (one thread each) join
only when the work left would outlast their start-up (:class:`_LocalRun`), so small runs
never pay for a pool. With a scheduler address they go to an existing Dask cluster instead.
A task sent to a worker process or a Dask worker is a batch of units sized from the measured
cost per trial (:mod:`satplanner.bench.unitsize`), so a task's dispatch is a small part of it.
Units of network-bound (LLM) configurations hold one trial each and run in a thread pool of
``llm_concurrency`` threads, since they wait on the network rather than the CPU. A unit with a
per-trial wall-time ``limit`` (a plugin's, by default: :func:`satplanner.bench.benchmark.trial_limit`)
runs instead in a supervised worker process of this machine (:class:`_Supervised`), because a thread
cannot be stopped: a trial that outlasts the limit has its process killed and replaced, and ends as
a ``timeout`` error while the unit's other trials go on. Whatever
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
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

from satplanner.bench.specs import PlannerSpec
from satplanner.bench.trial import TrialOutcome, run_trial
from satplanner.bench.unitsize import UnitSizer
from satplanner.errors import InputError, SatplannerError
from satplanner.failure import FailureKind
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
    limit: float | None = None
    """Wall-time seconds one trial may take (building the planner and its warm-up likewise), or None for no limit;
    a limited unit runs in a supervised worker process (:class:`_Supervised`)."""


Closer = Callable[[bool], None]
"""Shuts a backend down; the argument says whether the run is being aborted."""


class WorkerCrash(SatplannerError):
    """A worker process died; what finished before is stored, and rerunning the same command resumes."""


_PLANNERS: dict[PlannerSpec, Planner] = {}
"""This process's planners, built once per spec and kept for later units and runs (their one-off costs paid once)."""
_BUILDING = threading.Lock()
_BUILD_LOCKS: dict[PlannerSpec, threading.Lock] = {}


def planner_for(spec: PlannerSpec) -> tuple[Planner, bool]:
    """This process's planner for ``spec`` and whether it was built by this call.

    Threads share it: an LLM configuration's trials start together in several threads, and without the
    spec's lock each would build a planner of its own, the last one kept and the others dropped with their
    HTTP connections and model servers still open.
    """
    with _BUILDING:
        lock = _BUILD_LOCKS.setdefault(spec, threading.Lock())
    with lock:
        planner = _PLANNERS.get(spec)
        if planner is not None:
            return planner, False
        planner = _PLANNERS[spec] = spec.build()
        return planner, True


def run_unit(
    spec: PlannerSpec, trials: tuple[Trial, ...], warm_up: bool = True, executor: str = "grid"
) -> list[TrialOutcome]:
    """Run ``spec`` on ``trials`` through ``executor`` (in whatever process this is); one planner per process.

    A newly built planner first solves the unit's first trial once, untimed and discarded
    (``warm_up``), so one-off costs (numba compilation, model loading) are not charged to
    whichever trial happens to come first; network-bound units skip it. The warm-up always runs
    on the grid simulator: the planner's one-off costs are the same, a simulated robot's are not.
    """
    planner, built = planner_for(spec)
    if built and warm_up and trials:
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
            for network_bound, slots in ((False, self.workers), (True, self.llm_concurrency)):
                limited = [u for u in units if u.limit and u.network_bound is network_bound]
                if limited:
                    closers.append(_Supervised(limited, slots, done).close)
            cpu = [u for u in units if not u.network_bound and not u.limit]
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
        net = [u for u in units if u.network_bound and not u.limit]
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


WORKER_START_S = 120.0
"""How long a supervised worker process may take to start (a forkserver worker needs 1-4 s on a loaded 2-core
machine); not charged to any trial's limit, and a worker that does not start in time is a :class:`WorkerCrash`."""


def _supervised_worker(conn: Connection, parent: int) -> None:
    """A supervised worker process: report being up, then run the units sent until the pipe closes.

    A unit arrives as ``(spec, trials, warm_up, executor)``; the worker answers one message per step, so the
    parent can time each step: ``("built", None)`` once a new planner is built, ``("warm", None)`` after its
    warm-up, ``("outcome", TrialOutcome)`` per trial, or ``("raised", text)`` when building the planner raised.
    """
    _init_worker(parent)
    conn.send(("up", None))
    while True:
        try:
            spec, trials, warm_up, executor = conn.recv()
        except EOFError:
            return
        planner = _PLANNERS.get(spec)
        if planner is None:
            try:
                planner = _PLANNERS[spec] = spec.build()
            except Exception as exc:  # the parent built it once already: say what differs here
                conn.send(("raised", f"{type(exc).__name__}: {exc}"))
                continue
            conn.send(("built", None))
            if warm_up and trials:
                run_trial(planner, trials[0])
                conn.send(("warm", None))
        for trial in trials:
            conn.send(("outcome", run_trial(planner, trial, executor)))


class _Stopped(Exception):
    """The run was closed while a supervised slot waited on its worker."""


class _Overran(Exception):
    """A supervised step outlasted its unit's limit."""


class _Died(Exception):
    """A supervised worker process is gone; the text says how."""


class _Worker:
    """One supervised worker process and the pipe to it; ``built`` holds the specs whose planner it has."""

    def __init__(self, ctx: multiprocessing.context.BaseContext) -> None:
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(  # type: ignore[attr-defined]
            target=_supervised_worker, args=(child, os.getpid()), name="satplanner-supervised", daemon=True
        )
        self.process.start()
        child.close()
        self.built: set[PlannerSpec] = set()

    def send(self, job: tuple[Any, ...]) -> None:
        """Send a unit; a dead worker is :class:`_Died`."""
        try:
            self.conn.send(job)
        except OSError:
            raise _Died(self._how()) from None

    def receive(self, seconds: float, stop: threading.Event) -> tuple[str, Any] | None:
        """The next message, or None when ``seconds`` pass first; a dead worker is :class:`_Died`."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            if stop.is_set():
                raise _Stopped
            if self.conn.poll(min(left, 0.25)):
                try:
                    message: tuple[str, Any] = self.conn.recv()
                except (EOFError, OSError):
                    raise _Died(self._how()) from None
                return message
        return None

    def _how(self) -> str:
        """How the process ended: its exit code or signal."""
        self.process.join(5)
        code = self.process.exitcode
        return f"killed by signal {-code}" if code is not None and code < 0 else f"exit code {code}"

    def kill(self) -> None:
        """Kill the process (SIGKILL: a hung planner may ignore anything milder) and reap it."""
        self.process.kill()
        self.process.join(10)
        self.conn.close()


class _Supervised:
    """Units under a per-trial wall-time limit: each slot (a thread here) drives one worker process, which runs one
    unit at a time and answers step by step (:func:`_supervised_worker`), every step within the unit's limit.

    A thread cannot be stopped in Python, so the limit needs a process: when a trial, or building the planner, or
    its warm-up (on the unit's first trial) outlasts the limit, the worker is killed, the trial ends as a
    ``timeout`` (:func:`_ended`) and the unit's remaining trials go on in a fresh worker; the trials that
    finished before are kept. A planner that could not be built in time is not built again in this run: the
    remaining trials of its spec time out at once. A worker otherwise keeps its planners for the next units.
    """

    def __init__(self, units: list[WorkUnit], slots: int, done: queue.Queue[tuple[WorkUnit, Any]]) -> None:
        self.todo = deque(units)
        self.done = done
        self.ctx = pool_context()
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.live: set[_Worker] = set()
        self.unbuilt: dict[PlannerSpec, str] = {}
        """Why a spec's planner was not built: its later trials time out without another try."""
        self.threads = [
            threading.Thread(target=self._slot, name=f"satplanner-supervised-{i}", daemon=True)
            for i in range(min(slots, len(units)))
        ]
        for thread in self.threads:
            thread.start()

    def _take(self) -> WorkUnit | None:
        with self.lock:
            return self.todo.popleft() if self.todo and not self.stop.is_set() else None

    def _slot(self) -> None:
        """Run units until none are left, handing each one's outcomes (or its exception) to the caller."""
        worker: _Worker | None = None
        try:
            while (unit := self._take()) is not None:
                future: Future[list[TrialOutcome]] = Future()
                try:
                    outcomes, worker = self._run(unit, worker)
                    future.set_result(outcomes)
                except _Stopped:
                    return
                except BaseException as exc:  # reported to the caller's thread like a pool's exception
                    future.set_exception(exc)
                    self._drop(worker)
                    worker = None
                self.done.put((unit, future))
        finally:
            self._drop(worker)

    def _start(self) -> _Worker:
        """A new worker process, once it says it is up (its start-up is charged to no trial)."""
        worker = _Worker(self.ctx)
        with self.lock:
            self.live.add(worker)
        try:
            if worker.receive(WORKER_START_S, self.stop) is not None:
                return worker
            how = f"did not start within {WORKER_START_S:g} s"
        except _Died as exc:
            how = f"died at start ({exc})"
        self._drop(worker)
        raise WorkerCrash(f"a supervised worker process {how}; finished trials are stored, rerun to resume")

    def _drop(self, worker: _Worker | None) -> None:
        """Kill ``worker`` (if any) and forget it."""
        if worker is not None:
            with self.lock:
                self.live.discard(worker)
            worker.kill()

    def _run(self, unit: WorkUnit, worker: _Worker | None) -> tuple[list[TrialOutcome], _Worker | None]:
        """``unit``'s outcomes, in trial order, and the worker to use next (None when it was killed).

        A worker that dies (a plugin calling ``os._exit``, a crash in compiled code) ends the trial it was on as an
        error, like a planner that raised, and the unit goes on in a fresh worker too.
        """
        assert unit.limit is not None
        outcomes: list[TrialOutcome] = []
        left = list(unit.trials)
        while left:
            if unit.spec in self.unbuilt:
                outcomes += [_ended(t, 0.0, self.unbuilt[unit.spec]) for t in left]
                break
            if worker is None:
                worker = self._start()
            step = "the trial" if unit.spec in worker.built else "building its planner"
            started = time.monotonic()
            try:
                worker.send((unit.spec, tuple(left), not unit.network_bound, unit.executor))
                while left:
                    message = worker.receive(unit.limit, self.stop)
                    if message is None:
                        raise _Overran
                    kind, payload = message
                    if kind == "raised":
                        raise SatplannerError(f"building {unit.spec.label} in a worker process raised {payload}")
                    if kind == "built":
                        worker.built.add(unit.spec)
                    elif kind == "outcome":
                        outcomes.append(payload)
                        left.pop(0)
                    # after "built" the warm-up runs the first trial; after "warm" or an outcome, the next trial
                    step, started = "the trial", time.monotonic()
            except (_Overran, _Died) as exc:  # stop the worker, go on without it
                self._drop(worker)
                worker = None
                why = (
                    f"timeout: {step} took over the per-trial limit of {unit.limit:g} s (--trial-timeout); "
                    "its worker process was stopped"
                    if isinstance(exc, _Overran)
                    else f"{step} ended its worker process ({exc})"
                )
                if step == "building its planner":  # not built again in this run
                    self.unbuilt[unit.spec] = why.replace(step, f"{step} (tried once in this run)", 1)
                outcomes.append(_ended(left.pop(0), time.monotonic() - started, why))
        return outcomes, worker

    def close(self, abort: bool) -> None:
        """Stop taking units and kill the worker processes (after a complete run they are idle)."""
        self.stop.set()
        with self.lock:
            live = list(self.live)
            self.live.clear()
        for worker in live:
            worker.kill()
        for thread in self.threads:
            thread.join(ABORT_JOIN_S if abort else None)


def _ended(trial: Trial, seconds: float, why: str) -> TrialOutcome:
    """A trial whose worker was stopped (``why`` starts ``timeout:``: a ``timeout``) or died: an error, so it is not
    stored and the next run retries it (a timeout's reason: :attr:`FailureKind.transient`)."""
    timeout = why.startswith("timeout: ")
    return TrialOutcome(
        trial.trial_id, False, None, None, seconds, failure_reason=why.removeprefix("timeout: ") if timeout else None,
        failure_kind=FailureKind.TIMEOUT if timeout else None, error=why,
    )  # fmt: skip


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
