"""The bench's progress display: one bar per planner spec with ETA and its running success rate.

Drawn on stderr, so ``--json`` output on stdout stays clean; ``quiet`` draws nothing.
The running success rate counts every stored trial of the spec (earlier runs included).
"""

from __future__ import annotations

from types import TracebackType

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from satplanner.bench.specs import SpecKey
from satplanner.bench.trial import TrialOutcome


class BenchProgress:
    """Progress bars for a run; use as a context manager, feed it :meth:`start` then :meth:`unit`."""

    def __init__(self, keys: list[SpecKey], stored: list[tuple[int, int]], quiet: bool, console: Console) -> None:
        """``stored[i]`` is (stored trials, stored successes) of ``keys[i]`` before the run."""
        self.keys = keys
        self.counts = [list(s) for s in stored]
        self.quiet = quiet
        width = max([len(k.label) for k in keys] + [len("all planners")])
        self.width = min(width, 40)
        self.progress = Progress(
            TextColumn(f"{{task.description:<{self.width}}}"),
            BarColumn(bar_width=16),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=console,
            disable=quiet,
            transient=False,
        )
        self.tasks: list[TaskID] = []
        self.overall: TaskID | None = None

    def __enter__(self) -> BenchProgress:
        self.progress.__enter__()
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.progress.__exit__(kind, exc, tb)

    def start(self, pending: list[int]) -> None:
        """Create the bars once the number of pending trials per spec is known."""
        if sum(pending) and len(self.keys) > 1:
            self.overall = self.progress.add_task("all planners", total=sum(pending), rate="")
        for i, (key, n) in enumerate(zip(self.keys, pending, strict=True)):
            self.tasks.append(self.progress.add_task(key.label[: self.width], total=n, rate=self._rate(i)))

    def unit(self, key: SpecKey, outcomes: list[TrialOutcome]) -> None:
        """Advance ``key``'s bar by a finished unit."""
        i = self.keys.index(key)
        stored = [o for o in outcomes if o.error is None]
        self.counts[i][0] += len(stored)
        self.counts[i][1] += sum(o.success for o in stored)
        self.progress.update(self.tasks[i], advance=len(outcomes), rate=self._rate(i))
        if self.overall is not None:
            self.progress.update(self.overall, advance=len(outcomes))

    def _rate(self, i: int) -> str:
        n, ok = self.counts[i]
        return f"success {100.0 * ok / n:5.1f}%" if n else "success   -  "
