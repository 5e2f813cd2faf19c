"""The bench's progress display: one bar per planner spec with ETA and its running success rate.

Drawn on stderr, so ``--json`` output on stdout stays clean; ``quiet`` draws nothing.
The running success rate counts every stored trial of the spec (earlier runs included).
When stderr is not a terminal (redirected to a file, a CI log), bars cannot redraw, so plain
lines are printed instead: one when the run starts, one every :data:`PLAIN_INTERVAL_S`
seconds and one at the end, each with the trials done, elapsed time, ETA and every spec's
count and success rate. LLM trials also print one line per turn (:mod:`satplanner.agent.progress`).
"""

from __future__ import annotations

import time
from contextlib import ExitStack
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

PLAIN_INTERVAL_S = 30.0
"""Seconds between plain progress lines when stderr is not a terminal."""


def _clock(seconds: float) -> str:
    m, s = divmod(int(seconds), 60)
    h, m = divmod(m, 60)
    return f"{h}h{m:02d}m{s:02d}s" if h else f"{m}m{s:02d}s"


class BenchProgress:
    """Progress bars for a run; use as a context manager, feed it :meth:`start` then :meth:`unit`."""

    def __init__(
        self,
        keys: list[SpecKey],
        stored: list[tuple[int, int]],
        quiet: bool,
        console: Console,
        interval_s: float = PLAIN_INTERVAL_S,
    ) -> None:
        """``stored[i]`` is (stored trials, stored successes) of ``keys[i]`` before the run."""
        self.keys = keys
        self.counts = [list(s) for s in stored]
        self.quiet = quiet
        self.console = console
        self.plain = not quiet and not console.is_terminal
        self.interval_s = interval_s
        self.t0 = self.last = time.monotonic()
        self.pending: list[int] = []
        self.done = [0] * len(keys)
        self._stack = ExitStack()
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
            disable=quiet or self.plain,
            transient=False,
        )
        self.tasks: list[TaskID] = []
        self.overall: TaskID | None = None

    def __enter__(self) -> BenchProgress:
        self.progress.__enter__()
        if self.plain and any(k.network_bound for k in self.keys):
            from satplanner.agent.progress import stderr_lines  # the agent's turn lines only for LLM rows

            self._stack.enter_context(stderr_lines())
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self._stack.close()
        if self.plain and self.pending and kind is None:
            self._line("done")
        self.progress.__exit__(kind, exc, tb)

    def start(self, pending: list[int]) -> None:
        """Create the bars once the number of pending trials per spec is known."""
        self.pending = list(pending)
        if self.plain:
            todo = ", ".join(f"{k.label} {n}" for k, n in zip(self.keys, pending, strict=True) if n)
            self.console.print(f"bench: {sum(pending)} trials to run ({todo or 'all stored already'})", markup=False)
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
        self.done[i] += len(outcomes)
        if self.plain and time.monotonic() - self.last >= self.interval_s:
            self._line("progress")

    def _line(self, what: str) -> None:
        """One plain progress line: trials done of all, elapsed, ETA, then each spec's count and success."""
        now = time.monotonic()
        self.last = now
        done, total, elapsed = sum(self.done), sum(self.pending), now - self.t0
        eta = f", ETA {_clock(elapsed / done * (total - done))}" if 0 < done < total else ""
        specs = " | ".join(
            f"{k.label} {d}/{n} {self._rate(i).removeprefix('success ').strip()}"
            for i, (k, d, n) in enumerate(zip(self.keys, self.done, self.pending, strict=True))
            if n
        )
        line = f"bench {what}: {done}/{total} trials ({100.0 * done / max(total, 1):.0f}%) in {_clock(elapsed)}{eta}"
        self.console.print(f"{line} | {specs}", markup=False, highlight=False, soft_wrap=True)

    def _rate(self, i: int) -> str:
        n, ok = self.counts[i]
        return f"success {100.0 * ok / n:5.1f}%" if n else "success   -  "
