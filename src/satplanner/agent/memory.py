"""Memory (paper, Section IV-B): context management and the local memory database.

Both halves are plain data, so a reasoner can use them directly (``rule``) or the Prompt
Manager can render them into text (the LLM reasoners). Odd-r offset cells throughout.

* **Context** (model side): the recent turns are kept as :class:`TurnRecord`; every
  ``summary_interval`` turns a :class:`StateSummary` with the paper's seven fields (current
  position, destination, global obstacle list, path history, verified obstacle patterns,
  hypotheses about unexplored areas, key decision points) is produced and *replaces* the
  older turns. The reasoner writes the summary (:meth:`Reasoner.summarize
  <satplanner.agent.reasoner.Reasoner.summarize>`); :meth:`Memory.draft_summary` is the
  deterministic draft built from the data, which ``rule`` returns as it is.
* **Local memory database** (data side): indexed by grid coordinates; for each visited
  cell it stores what was seen around it. Every turn the entries whose relevance to the
  current position (``1 / (1 + hex distance)``) reaches a threshold are retrieved.

Honesty: Memory stores only what observation windows showed (never the raw LiDAR scan), so
a reasoner that uses memory sees no cell that is not already counted in the search space.
"""

from __future__ import annotations

from collections.abc import Iterable, Set
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from satplanner.agent.obstacles import KnownObstacles, ObstacleLog
from satplanner.agent.window import ObservationWindow
from satplanner.records import fast_init
from satplanner.sim.sensors import BLOCKED, FREE
from satplanner.world.hexgrid import Offset, axial_distance, distance, iter_disc_axial

DEFAULT_SUMMARY_INTERVAL = 10
"""Turns between two state summaries."""
DEFAULT_RELEVANCE_THRESHOLD = 0.25
"""Retrieval threshold on ``1 / (1 + hex distance)``: 0.25 retrieves cells up to 3 moves away."""
DEFAULT_MAX_RETRIEVED = 8


def _cells(cells: Iterable[Offset]) -> list[list[int]]:
    return [[int(x), int(y)] for x, y in cells]


@fast_init
@dataclass(frozen=True)
class TurnRecord:
    """One turn in the context: what was shown, what was decided, what happened."""

    turn: int
    position: Offset
    """Where the robot was when the turn began."""
    window: ObservationWindow
    moves: tuple[Offset, ...]
    """Moves executed this turn (target cells)."""
    rationale: str
    rejections: tuple[str, ...] = ()
    """Self-Check reasons for the decisions rejected this turn."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "turn": self.turn,
            "position": list(self.position),
            "window": self.window.to_dict(),
            "moves": _cells(self.moves),
            "rationale": self.rationale,
            "rejections": list(self.rejections),
        }


@dataclass(frozen=True)
class ObstaclePattern:
    """A verified obstacle pattern: a continuous obstacle whose extent was explored."""

    cells: tuple[Offset, ...]
    boundaries: tuple[Offset, ...]
    """Leave points found at the obstacle's ends (empty when no end was found)."""
    description: str

    def to_dict(self) -> dict[str, Any]:
        return {"cells": _cells(self.cells), "boundaries": _cells(self.boundaries), "description": self.description}


@dataclass(frozen=True)
class Hypothesis:
    """A hypothesis about an unexplored area (e.g. an obstacle continuing out of sight)."""

    cells: tuple[Offset, ...]
    text: str

    def to_dict(self) -> dict[str, Any]:
        return {"cells": _cells(self.cells), "text": self.text}


@dataclass(frozen=True)
class DecisionPoint:
    """A key decision: a side choice, a backtrack, a window change, a declaration."""

    turn: int
    position: Offset
    kind: str
    text: str

    def to_dict(self) -> dict[str, Any]:
        return {"turn": self.turn, "position": list(self.position), "kind": self.kind, "text": self.text}


@dataclass(frozen=True)
class StateSummary:
    """The paper's seven-field state summary, written every ``summary_interval`` turns."""

    turn: int
    """The turn after which the summary was written."""
    current_position: Offset
    destination: Offset
    global_obstacles: tuple[Offset, ...]
    path_history: tuple[Offset, ...]
    verified_patterns: tuple[ObstaclePattern, ...]
    hypotheses: tuple[Hypothesis, ...]
    key_decision_points: tuple[DecisionPoint, ...]
    author: str = "memory"
    """Who wrote it: ``memory`` for the deterministic draft, or the reasoner's name."""

    def pattern_cells(self) -> frozenset[Offset]:
        """Every cell of the verified patterns."""
        return frozenset(c for p in self.verified_patterns for c in p.cells)

    def to_dict(self) -> dict[str, Any]:
        return {
            "turn": self.turn,
            "author": self.author,
            "current_position": list(self.current_position),
            "destination": list(self.destination),
            "global_obstacles": _cells(self.global_obstacles),
            "path_history": _cells(self.path_history),
            "verified_patterns": [p.to_dict() for p in self.verified_patterns],
            "hypotheses": [h.to_dict() for h in self.hypotheses],
            "key_decision_points": [d.to_dict() for d in self.key_decision_points],
        }


@fast_init
@dataclass(frozen=True)
class LocalMemoryEntry:
    """What was seen around one visited cell (accumulated over its visits)."""

    cell: Offset
    first_turn: int
    last_turn: int
    visits: int
    free: frozenset[Offset]
    blocked: frozenset[Offset]

    def to_dict(self) -> dict[str, Any]:
        return {
            "cell": list(self.cell),
            "first_turn": self.first_turn,
            "last_turn": self.last_turn,
            "visits": self.visits,
            "free": _cells(sorted(self.free)),
            "blocked": _cells(sorted(self.blocked)),
        }


@fast_init
@dataclass(frozen=True)
class RetrievedMemory:
    """A local memory entry retrieved for the current turn, with its relevance in (0, 1]."""

    entry: LocalMemoryEntry
    relevance: float

    def to_dict(self) -> dict[str, Any]:
        return {"relevance": round(self.relevance, 4), **self.entry.to_dict()}


@fast_init
@dataclass(frozen=True)
class MemoryView:
    """The memory shown to the reasoner in one turn (plain data, read-only)."""

    summary: StateSummary | None
    recent: tuple[TurnRecord, ...]
    """Turns since the last summary, oldest first."""
    retrieved: tuple[RetrievedMemory, ...]
    """Local memories relevant to the current position, most relevant first (none for a reasoner that does not
    read them: :attr:`~satplanner.agent.reasoner.Reasoner.reads_local_memories`)."""
    known: KnownObstacles | None = field(default=None, compare=False, repr=False)
    """:meth:`known_blocked`, when the :class:`Memory` that made the view keeps it (it does, incrementally)."""

    def known_blocked(self) -> Set[Offset]:
        """Every obstacle this view holds: the summary's global list, the recent windows' and the retrieved
        memories' blocked cells (an immutable set)."""
        if self.known is not None:
            return self.known
        out = set(self.summary.global_obstacles) if self.summary else set()
        for rec in self.recent:
            out.update(rec.window.cells_in(BLOCKED))
        for r in self.retrieved:
            out |= r.entry.blocked
        return frozenset(out)

    def to_dict(self) -> dict[str, Any]:
        return {
            "summary": None if self.summary is None else self.summary.to_dict(),
            "recent": [r.to_dict() for r in self.recent],
            "retrieved": [r.to_dict() for r in self.retrieved],
        }


class LocalMemoryDB:
    """The external local memory database, indexed by grid coordinates (odd-r offset)."""

    def __init__(
        self, threshold: float = DEFAULT_RELEVANCE_THRESHOLD, max_entries: int = DEFAULT_MAX_RETRIEVED
    ) -> None:
        if not 0.0 < threshold <= 1.0:
            raise ValueError("relevance threshold must be in (0, 1]")
        self.threshold = threshold
        self.max_entries = max_entries
        self._views: dict[Offset, list[tuple[int, tuple[Offset, ...], tuple[int, ...]]]] = {}
        """Per visited cell, what each window centred there showed: ``(turn, cells, states)``, in turn order."""
        self._merged: dict[Offset, tuple[int, LocalMemoryEntry]] = {}
        """Per cell, the entry last assembled and how many of its views it holds."""

    def store(self, turn: int, window: ObservationWindow) -> None:
        """Record what ``window`` showed around its centre (the visited cell).

        The window's cells are kept as shown and merged into the cell's entry when it is read
        (:meth:`entry`): a trial whose reasoner never reads local memories never pays for merging them.
        """
        self._views.setdefault(window.center, []).append((turn, window.cells, window.states))

    def entry(self, cell: Offset) -> LocalMemoryEntry | None:
        """Everything the windows centred on ``cell`` showed, accumulated over its visits (None: never visited)."""
        views = self._views.get(cell)
        if views is None:
            return None
        done, entry = self._merged.get(cell, (0, None))
        for turn, cells, states in views[done:]:
            free = frozenset(c for c, state in zip(cells, states, strict=True) if state == FREE)
            blocked = frozenset(c for c, state in zip(cells, states, strict=True) if state == BLOCKED)
            if entry is None:
                entry = LocalMemoryEntry(cell, turn, turn, 1, free, blocked)
            else:
                visits = entry.visits + (entry.last_turn != turn)
                entry = LocalMemoryEntry(
                    cell, entry.first_turn, turn, visits, entry.free | free, entry.blocked | blocked
                )
        assert entry is not None  # a cell is listed with its first view
        self._merged[cell] = (len(views), entry)
        return entry

    @property
    def entries(self) -> dict[Offset, LocalMemoryEntry]:
        """Every entry, by visited cell."""
        return {cell: entry for cell in self._views if (entry := self.entry(cell)) is not None}

    @staticmethod
    def relevance(entry: LocalMemoryEntry, position: Offset) -> float:
        """Relevance of ``entry`` at ``position``: ``1 / (1 + hex distance)``."""
        return 1.0 / (1.0 + distance(entry.cell, position))

    def retrieve(self, position: Offset) -> tuple[RetrievedMemory, ...]:
        """Entries at least :attr:`threshold` relevant to ``position``, best first (ties: cell order)."""
        # Look up the cells near ``position`` (the index is the coordinate) in the order retrieval ranks them,
        # instead of scanning and sorting every entry: a turn costs the same however many cells were visited.
        views, x0, y0 = self._views, position[0], position[1]
        hits: list[RetrievedMemory] = []
        for dx, dy, rel in _ranked_steps(self.threshold, y0 & 1):
            cell = (x0 + dx, y0 + dy)
            if cell in views and (entry := self.entry(cell)) is not None:
                hits.append(RetrievedMemory(entry, rel))
                if len(hits) == self.max_entries:
                    break
        return tuple(hits)


@lru_cache(maxsize=16)
def _ranked_steps(threshold: float, parity: int) -> tuple[tuple[int, int, float], ...]:
    """Odd-r offset steps from a cell of row parity ``parity`` to every cell at least ``threshold`` relevant,
    with that relevance, in retrieval order: most relevant first, then by cell (the same order as the
    cells themselves, since all are shifted by one position)."""
    steps = [(q + (parity + r - ((parity + r) & 1)) // 2, r, rel) for q, r, rel in _relevant_deltas(threshold)]
    return tuple(sorted(steps, key=lambda s: (-s[2], s[0], s[1])))


@lru_cache(maxsize=8)
def _relevant_deltas(threshold: float) -> tuple[tuple[int, int, float], ...]:
    """Axial ``(dq, dr)`` of every cell whose relevance ``1 / (1 + d)`` reaches ``threshold``, with that relevance.

    The radius is found with the same float expression :meth:`LocalMemoryDB.relevance` evaluates,
    so the cells listed are exactly those it would accept.
    """
    radius = max(int(1.0 / threshold - 1.0 + 1e-9), 0)
    while 1.0 / (1.0 + (radius + 1)) >= threshold:
        radius += 1
    while radius > 0 and 1.0 / (1.0 + radius) < threshold:
        radius -= 1
    return tuple(
        (dq, dr, 1.0 / (1.0 + axial_distance((0, 0), (dq, dr))))
        for dq, dr in iter_disc_axial(radius)
        if 1.0 / (1.0 + axial_distance((0, 0), (dq, dr))) >= threshold
    )


@dataclass
class ContextMemory:
    """Context management: recent turns, replaced by a state summary every ``interval`` turns."""

    interval: int = DEFAULT_SUMMARY_INTERVAL
    recent: list[TurnRecord] = field(default_factory=list)
    summary: StateSummary | None = None
    summaries: int = 0
    """How many summaries were written in this trial."""

    def add(self, record: TurnRecord) -> None:
        self.recent.append(record)

    def due(self) -> bool:
        """True when enough turns have passed since the last summary."""
        return self.interval > 0 and len(self.recent) >= self.interval

    def replace_with(self, summary: StateSummary) -> None:
        """Install ``summary``: it replaces every older turn."""
        self.summary = summary
        self.recent.clear()
        self.summaries += 1


class Memory:
    """The agent's Memory module: context plus local memory database, and the summary's ingredients."""

    def __init__(
        self,
        destination: Offset,
        summary_interval: int = DEFAULT_SUMMARY_INTERVAL,
        threshold: float = DEFAULT_RELEVANCE_THRESHOLD,
        max_retrieved: int = DEFAULT_MAX_RETRIEVED,
    ) -> None:
        self.destination = destination
        self.context = ContextMemory(summary_interval)
        self.db = LocalMemoryDB(threshold, max_retrieved)
        self.path: list[Offset] = []
        self.patterns: dict[frozenset[Offset], ObstaclePattern] = {}
        self.hypotheses: dict[tuple[Offset, ...], Hypothesis] = {}
        self.decision_points: list[DecisionPoint] = []
        self.log = ObstacleLog()
        """The summary's global obstacles plus the recent windows' blocked cells (see :meth:`_follow_summary`)."""
        self._complete = True
        """True while the log holds every window's blocked cells (each summary was Memory's own draft)."""
        self._summary: StateSummary | None = None
        """The context's summary the log was last brought up to date with."""
        self._draft: tuple[StateSummary, int] | None = None
        """The last draft summary and the log's length when it was drafted."""

    # --- writing -------------------------------------------------------------------------

    def record_position(self, cell: Offset) -> None:
        """Append a cell to the path history."""
        self.path.append(cell)

    def record_turn(self, record: TurnRecord) -> None:
        """Add a finished turn to the context and its window to the local memory database."""
        self._follow_summary()
        self.context.add(record)
        self.db.store(record.turn, record.window)
        self.log.add(record.window.cells_in(BLOCKED))

    def add_pattern(self, pattern: ObstaclePattern) -> None:
        """A verified obstacle pattern (same cells: the newer description wins)."""
        self.patterns[frozenset(pattern.cells)] = pattern

    def add_hypothesis(self, hypothesis: Hypothesis) -> None:
        self.hypotheses[hypothesis.cells] = hypothesis

    def add_decision_point(self, point: DecisionPoint) -> None:
        self.decision_points.append(point)

    # --- reading -------------------------------------------------------------------------

    def view(self, position: Offset, retrieve: bool = True) -> MemoryView:
        """What the reasoner is shown this turn; ``retrieve=False`` leaves the local memories out of it.

        (The view's obstacles are the same either way: once a summary dropped some, the memories are
        looked up for them regardless.)
        """
        self._follow_summary()
        retrieved = self.db.retrieve(position) if retrieve or not self._complete else ()
        known = self.log.snapshot()
        if not self._complete:  # a summary dropped obstacles that local memories still hold
            known = known.with_cells(c for r in retrieved for c in r.entry.blocked)
        return MemoryView(self.context.summary, tuple(self.context.recent), retrieved if retrieve else (), known)

    def _follow_summary(self) -> None:
        """Bring the log up to date with the context's summary when it changed since the last call.

        The log holds the summary's global obstacles plus the recent windows' blocked cells. Memory's own
        draft holds the log as it was drafted, so installing it unchanged changes nothing; any other
        summary (a model's) replaces the log, and from then on local memories may hold obstacles it does not.
        A summary is installed with no recent turn (:meth:`ContextMemory.replace_with` drops them), so the new
        log starts as the summary's list.
        """
        summary = self.context.summary
        if summary is None or summary is self._summary:
            return
        self._summary = summary
        draft = self._draft
        if draft is not None and draft[0] is summary and draft[1] == len(self.log.cells):
            return
        self.log = ObstacleLog(summary.global_obstacles)
        self._complete = False

    def draft_summary(self, turn: int, position: Offset) -> StateSummary:
        """The deterministic seven-field summary of everything the context holds."""
        self._follow_summary()
        draft = StateSummary(
            turn=turn,
            current_position=position,
            destination=self.destination,
            global_obstacles=tuple(self.log.sorted),
            path_history=tuple(self.path),
            verified_patterns=tuple(self.patterns.values()),
            hypotheses=tuple(self.hypotheses.values()),
            key_decision_points=tuple(self.decision_points),
        )
        self._draft = (draft, len(self.log.cells))
        return draft
