"""How much work one task sent to a worker process or a Dask worker carries, sized from measured cost per trial.

A :class:`~satplanner.bench.runner.WorkUnit` is one spec on the trials of one map: for A* on the default
dataset that is 10 trials and about 1.5 ms of work, less than what handing a task to a Dask worker costs
(serialising it, the scheduler's round trip: several milliseconds). So tasks are *batches* of units, as
many as make up :data:`TASK_S` seconds of work at each spec's measured CPU seconds per trial (the median
over the units run so far, wherever they ran), and never so many that the work left could not be shared
among the workers (a batch is at most a ``1 / (2 * workers)`` share of it). A spec not measured yet goes
one unit at a time until it is.
"""

from __future__ import annotations

import os
import statistics
from collections import Counter, deque
from collections.abc import Iterable
from typing import Any, Generic, Protocol, TypeVar

from satplanner.bench.specs import PlannerSpec

TASK_S = float(os.environ.get("SATPLANNER_TASK_S", "0.25"))
"""CPU seconds of work per task (``$SATPLANNER_TASK_S`` overrides it): with a task's dispatch measured at
1-10 ms (``satplanner experiment scaleout``), a quarter second keeps it to a few percent."""


class Unit(Protocol):
    """What sizing reads of a :class:`~satplanner.bench.runner.WorkUnit` (its module imports this one)."""

    @property
    def spec(self) -> PlannerSpec: ...

    @property
    def trials(self) -> tuple[Any, ...]: ...


WorkUnit = TypeVar("WorkUnit", bound=Unit)


class UnitSizer(Generic[WorkUnit]):
    """Measured seconds per trial, per spec, and the batches of units they size (module docstring)."""

    def __init__(self, units: Iterable[WorkUnit], workers: int) -> None:
        self.todo = deque(units)
        self.workers = max(1, workers)
        self._rates: dict[PlannerSpec, list[float]] = {}
        self._left: Counter[PlannerSpec] = Counter()
        """Trials not yet handed out, per spec (so the work left is a sum over specs, not over units)."""
        for u in self.todo:
            self._left[u.spec] += len(u.trials)

    def observe(self, spec: PlannerSpec, trials: int, seconds: float) -> None:
        """Record that a unit of ``trials`` trials of ``spec`` took ``seconds`` of CPU."""
        self._rates.setdefault(spec, []).append(seconds / max(1, trials))

    def rate(self, spec: PlannerSpec) -> float | None:
        """Median CPU seconds per trial of ``spec`` so far (None: not measured yet)."""
        rates = self._rates.get(spec)
        return statistics.median(rates) if rates else None

    def take(self) -> list[WorkUnit]:
        """Pop the next batch (at least one unit while any is left; empty when none is)."""
        if not self.todo:
            return []
        left = sum((self.rate(spec) or 0.0) * n for spec, n in self._left.items())
        budget = min(TASK_S, left / (2 * self.workers))
        batch = [self._pop()]
        seconds = self._seconds(batch[0])
        while self.todo and seconds is not None and seconds < budget:
            more = self._seconds(self.todo[0])
            if more is None or seconds + more > budget * (1 + 1e-9):  # 25 units of 0.01 s fill 0.25 s
                break
            batch.append(self._pop())
            seconds += more
        return batch

    def _pop(self) -> WorkUnit:
        unit = self.todo.popleft()
        self._left[unit.spec] -= len(unit.trials)
        return unit

    def _seconds(self, unit: WorkUnit) -> float | None:
        rate = self.rate(unit.spec)
        return None if rate is None else rate * len(unit.trials)
