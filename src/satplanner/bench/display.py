"""The bench's progress display: one bar per planner spec with ETA and its running success rate.

Drawn on stderr, so ``--json`` output on stdout stays clean; ``quiet`` draws nothing.
The running success rate counts every stored trial of the spec (earlier runs included).
When stderr is not a terminal (redirected to a file, a CI log), bars cannot redraw, so plain
lines are printed instead: one when the run starts, one every :data:`PLAIN_INTERVAL_S`
seconds and one at the end, each with the trials done, elapsed time, ETA and every spec's
count and success rate. LLM trials also print one line per turn (:mod:`satplanner.agent.progress`).

A bar's line fits the terminal's width, refitted at every redraw (a resized terminal too): a narrow
terminal drops the least useful fields first (:func:`fit_fields`), and only then shortens a long label
in its middle, so the planner's name and its last option both stay readable (``satplanner:memo…self_check=false``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from contextlib import ExitStack
from types import TracebackType

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Column, Table
from rich.text import Text

from satplanner.bench.specs import SpecKey
from satplanner.bench.trial import TrialOutcome

PLAIN_INTERVAL_S = 30.0
"""Seconds between plain progress lines when stderr is not a terminal."""


LABEL_MIN, LABEL_MAX = 16, 40
"""A bar's label keeps its first :data:`LABEL_MIN` characters however narrow the terminal, and shows at most
:data:`LABEL_MAX`."""

FIELDS = ("count", "eta", "label", "rate", "bar", "elapsed")
"""What a bar line shows beside its label's first characters, most useful first: the count and the time left;
``label``, the rest of a long label; then the success rate, the bar itself (the count says as much) and the
elapsed time, which go first when space runs out."""

WIDTHS = {"eta": 12, "rate": 14, "bar": 16, "elapsed": 8}
"""Columns each field takes (times sized for up to 99 hours: ``ETA 99:59:59``); the count's is measured."""

SHOWN_IN = ("bar", "count", "rate", "elapsed", "eta")
"""The order in which the kept fields appear on the line, after the label."""


def fit_fields(width: int, label: int, count: int) -> tuple[int, list[str]]:
    """The label's width and the fields of a bar line that fit ``width`` columns, for a label of ``label``
    characters and a count ``count`` wide: the longest prefix of :data:`FIELDS` that fits, a space between fields."""
    sizes = {**WIDTHS, "count": count}
    shown = min(label, LABEL_MIN, width)
    fields: list[str] = []
    for name in FIELDS:
        if name == "label":
            shown = min(label, width - _used(0, fields, sizes))
        elif _used(shown, [*fields, name], sizes) <= width:
            fields.append(name)
        else:
            break
    return min(label, width - _used(0, fields, sizes)), fields  # room left over goes to the label too


def _used(label: int, fields: list[str], sizes: dict[str, int]) -> int:
    """Columns a line takes: the label, then each field after a space."""
    return label + sum(1 + sizes[name] for name in fields)


def shorten(text: str, width: int) -> str:
    """``text`` in at most ``width`` characters, cut in the middle with ``…``; both ends stay readable."""
    if len(text) <= width:
        return text
    if width <= 1:
        return text[:width]
    head = width // 2
    return text[:head] + "…" + text[len(text) - (width - 1 - head) :]


class _Label(ProgressColumn):
    """A task's description shortened to a fixed width (:func:`shorten`), so every bar starts in one column."""

    def __init__(self, width: int) -> None:
        super().__init__(table_column=Column(width=width, no_wrap=True))
        self.width = width

    def render(self, task: Task) -> Text:
        return Text(shorten(task.description, self.width))


class _Eta(TimeRemainingColumn):
    """``ETA 0:06:01``: the time left, named."""

    def render(self, task: Task) -> Text:
        return Text.assemble("ETA ", super().render(task))


def bar_columns(label: int, kept: list[str]) -> list[ProgressColumn]:
    """The columns of a bar line: the label ``label`` characters wide, then the ``kept`` fields in display order."""
    make: dict[str, Callable[[], ProgressColumn]] = {
        "bar": lambda: BarColumn(bar_width=WIDTHS["bar"]),
        "count": MofNCompleteColumn,
        "rate": lambda: TextColumn("{task.fields[rate]}"),
        "elapsed": TimeElapsedColumn,
        "eta": _Eta,
    }
    return [_Label(label), *(make[name]() for name in SHOWN_IN if name in kept)]


class _FittedProgress(Progress):
    """Progress bars whose columns are chosen at every redraw for the console's width then (:func:`fit_fields`)."""

    def __init__(self, label: int, console: Console, disable: bool) -> None:
        self.label, self.screen = label, console  # set first: the base class draws once while it is set up
        super().__init__(*bar_columns(label, []), console=console, disable=disable, transient=False)

    def make_tasks_table(self, tasks: Iterable[Task]) -> Table:
        tasks = list(tasks)
        count = max((2 * len(str(int(t.total or 0))) + 1 for t in tasks), default=3)
        self.columns = tuple(bar_columns(*fit_fields(self.screen.width, self.label, count)))
        return super().make_tasks_table(tasks)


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
        label = min(max([len(k.label) for k in keys] + [len("all planners")]), LABEL_MAX)
        self.progress = _FittedProgress(label, console, disable=quiet or self.plain)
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
            self.tasks.append(self.progress.add_task(key.label, total=n, rate=self._rate(i)))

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
