"""The obstacle sets of the agent's hot path: an append-only log, its O(1) snapshots, and their differences.

Memory keeps the obstacles it holds in an :class:`ObstacleLog`, and every turn hands the reasoner a
:class:`KnownObstacles` snapshot of it (a length, not a copy). Code that keeps something computed from
an older obstacle set brings it up to date with :func:`added_obstacles` (the cells since, a slice of the
log): the ``rule`` reasoner's check that its last plan is still valid, and the optimistic A*'s obstacle
grid (:mod:`satplanner.agent.knowledge`). :func:`membership` lets a loop that asks about many cells test
them inline. Any other ``Set`` of cells is accepted everywhere and compared in full.

What it pays: when every turn's obstacles are a plain copied set instead (the same decisions), a move of the
default ``satplanner`` over the 200 trials of ``benchmarks/agent_cost_breakdown.py --trials 200`` executes 16%
more instructions (0.674 M against 0.583 M, counted by callgrind) and takes about 15% more CPU time.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable, Iterator, Set
from itertools import islice

from satplanner.world.hexgrid import Offset


class ObstacleLog:
    """The obstacle cells Memory holds, each once, in the order they were first recorded; it only grows.

    Because it only grows, a :class:`KnownObstacles` snapshot of it is a length, taken in O(1), and
    what one snapshot holds beyond an older one is a slice: the agent's per-turn obstacle set and
    everything computed from it (the plan's validity, the planner's obstacle grid) cost the cells
    that are new, not a copy of every obstacle seen in the trial. The ``rule`` reasoner keeps the cells shown
    free in one too (``sort=False``), for the walls-continue prior.
    """

    def __init__(self, cells: Iterable[Offset] = (), sort: bool = True) -> None:
        self.cells: list[Offset] = []
        self.order: dict[Offset, int] = {}
        """Position of each cell in :attr:`cells`."""
        self.sorted: list[Offset] = []
        """The same cells in sorted order (the state summary's global obstacle list); empty unless ``sort``."""
        self.sort = sort
        self.add(cells)

    def add(self, cells: Iterable[Offset]) -> None:
        """Append the cells not held yet."""
        order = self.order
        for cell in cells:
            if cell not in order:
                order[cell] = len(self.cells)
                self.cells.append(cell)
                if self.sort:
                    bisect.insort(self.sorted, cell)

    def snapshot(self) -> KnownObstacles:
        """The cells held now, as an immutable set (later additions are not in it)."""
        return KnownObstacles(self, len(self.cells))


class KnownObstacles(Set[Offset]):
    """An immutable set of obstacle cells: the first ``n`` cells of an :class:`ObstacleLog`, plus ``extra`` ones.

    Used as a ``frozenset`` (membership, iteration, size, comparisons); :func:`added_obstacles` tells
    what a later set holds beyond an earlier one of the same log by the log's slice between them.
    """

    __slots__ = ("extra", "log", "n")

    def __init__(self, log: ObstacleLog, n: int, extra: frozenset[Offset] = frozenset()) -> None:
        self.log, self.n, self.extra = log, n, extra

    def __contains__(self, cell: object) -> bool:
        return self.log.order.get(cell, self.n) < self.n or cell in self.extra  # type: ignore[call-overload]

    def __len__(self) -> int:
        return self.n + len(self.extra)

    def __iter__(self) -> Iterator[Offset]:
        yield from islice(self.log.cells, self.n)
        yield from self.extra

    def __hash__(self) -> int:
        return self._hash()

    def with_cells(self, cells: Iterable[Offset]) -> KnownObstacles:
        """This set plus ``cells`` (itself when it holds them all already)."""
        order, n, extra = membership(self)
        new = frozenset(c for c in cells if order.get(c, n) >= n and c not in extra)
        return KnownObstacles(self.log, self.n, self.extra | new) if new else self


def membership(cells: Set[Offset]) -> tuple[dict[Offset, int], int, Set[Offset]]:
    """``(order, n, extra)`` such that ``c in cells`` exactly when ``order.get(c, n) < n or c in extra``.

    For loops that ask about many cells: a :class:`KnownObstacles`' ``__contains__`` is a Python call per
    cell, this test is inline (any other set comes back as ``({}, 0, cells)``).
    """
    if isinstance(cells, KnownObstacles):
        return cells.log.order, cells.n, cells.extra
    return {}, 0, cells


def added_obstacles(older: Set[Offset], newer: Set[Offset]) -> list[Offset] | None:
    """The cells of ``newer`` not in ``older`` when ``newer`` contains ``older``; None when it does not.

    Two snapshots of one log cost the cells between them; other sets are compared in full.
    """
    if isinstance(older, KnownObstacles) and isinstance(newer, KnownObstacles) and older.log is newer.log:
        if older.n > newer.n or any(c not in newer for c in older.extra):
            return None
        order, n, extra = membership(older)
        logged = [c for c in older.log.cells[n : newer.n] if c not in extra]
        return logged + [c for c in newer.extra if order.get(c, n) >= n and c not in extra]
    if not older <= newer:
        return None
    return [c for c in newer if c not in older]
