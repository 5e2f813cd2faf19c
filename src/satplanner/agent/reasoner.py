"""Reasoning (paper, Fig. 3): the interface every reasoner implements, and the registry.

Each turn the agent gives the reasoner a :class:`TurnInput` — the observation window, the
memory, the start and the goal, the map's size, and the Self-Check's reasons when an
earlier proposal of this turn was rejected — and the reasoner returns a :class:`Decision`:
the move or moves, the next window, a short rationale and any obstacle claims, or a
declaration that the goal is unreachable. Cells are odd-r offset.

Reasoners are registered by name and imported lazily (like planners): the embedded
``rule`` reasoner lives in :mod:`satplanner.agent.rule`; an LLM-backed reasoner is one file
plus one line in :data:`REASONERS` (or an entry point in the group ``satplanner.reasoners``).
Like planners, a reasoner has typed ``Options`` (a frozen dataclass) checked on
construction, and is written as a spec: ``llm(model=o1,llm_cache=o1.sqlite)``. ``is_llm``
says what a reasoner is, and every result names the reasoner that made the decisions.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

from satplanner.agent.memory import MemoryView, StateSummary
from satplanner.agent.window import ObservationWindow, WindowRequest
from satplanner.errors import SatplannerError
from satplanner.failure import FailureKind
from satplanner.records import fast_init
from satplanner.registry import LazyRegistry
from satplanner.spec import Configurable
from satplanner.world.hexgrid import Offset

REASONERS: dict[str, str] = {
    "rule": "satplanner.agent.rule:RuleReasoner",
    "llm": "satplanner.llm.reasoners:LLMReasoner",
    "hybrid": "satplanner.llm.reasoners:HybridReasoner",
    "replay": "satplanner.llm.reasoners:ReplayReasoner",
}
"""Registered reasoners: ``name -> "module:Class"``; one line per reasoner."""


class ReasonerUnavailable(SatplannerError):
    """Raised by a reasoner that cannot answer at all (an endpoint that stays down).

    Self-Check does not retry it: the trial ends as a failure of ``kind`` (e.g. ``llm-unavailable``)
    with ``reason`` (default: the kind's name); ``detail`` only goes into the message.
    """

    def __init__(self, kind: FailureKind, detail: str = "", reason: str | None = None) -> None:
        self.kind = kind
        self.reason = reason or kind.value
        super().__init__(f"{self.reason}: {detail}" if detail else self.reason)


class ReasonerError(Exception):
    """A reasoner's answer that cannot become a :class:`Decision` (e.g. an LLM reply that does not parse).

    Self-Check records it as a rejected attempt with ``check`` and ``reason`` (fed back to the
    reasoner on the retry) and keeps ``extra`` (the prompt, the raw answer) in the trace.
    """

    def __init__(self, reason: str, check: str = "parse", extra: dict[str, Any] | None = None) -> None:
        self.reason = reason
        self.check = check
        self.extra = extra or {}
        super().__init__(reason)


@fast_init
@dataclass(frozen=True)
class ObstacleClaim:
    """An assertion a decision makes about one cell: blocked (True) or free (False)."""

    cell: Offset
    blocked: bool

    def to_dict(self) -> dict[str, Any]:
        return {"cell": list(self.cell), "blocked": self.blocked}


@fast_init
@dataclass(frozen=True)
class TurnInput:
    """Everything a reasoner may use in one turn (and nothing more)."""

    turn: int
    """0-based turn index (a turn is one decision; exploring turns move nothing)."""
    steps: int
    """Moves executed so far."""
    position: Offset
    start: Offset
    goal: Offset
    map_size: tuple[int, int]
    """``(width, height)``: the map's bounds are known, its contents are not."""
    window: ObservationWindow
    memory: MemoryView | None
    """None when the Memory module is switched off (ablation ``--no-memory``)."""
    max_steps: int
    """Moves allowed in the whole trial."""
    feedback: tuple[str, ...] = ()
    """Self-Check's reasons for the proposals already rejected in this turn (retry > 0), once each."""
    attempt: int = 1
    """1-based number of this proposal in the turn (Self-Check's retries count up)."""
    rejected_moves: tuple[Offset, ...] = ()
    """The first moves of this turn's rejected proposals, once each: a retry must not propose them again."""
    max_window: int = 6
    """Largest window size the agent will build."""
    lookahead: int = 0
    """How many cells of its planned path the reasoner may ask to be shown each turn (0: none)."""
    window_fixed: bool = False
    """True when the agent ignores window requests (the no-AOW ablation): the window stays a size-1 disc."""


@fast_init
@dataclass(frozen=True)
class Decision:
    """A reasoner's answer for one turn."""

    moves: tuple[Offset, ...]
    """Cells to move to, in order; each a neighbour of the previous (the first of the robot). May be empty."""
    window: WindowRequest
    """The window for the next turn."""
    rationale: str
    claims: tuple[ObstacleClaim, ...] = ()
    """Obstacle positions the decision relies on; Self-Check compares them with the window."""
    unreachable: str | None = None
    """When set, the reasoner declares the goal unreachable for this reason (no moves)."""
    side: str | None = None
    """The side chosen at a frontier decision (``positive``/``negative``), if any."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Reasoner-specific, JSON-safe trace fields (an LLM's prompt, answer, latency, tokens)."""
    delegated: bool = False
    """True when an LLM reasoner let its embedded ``rule`` decide (``hybrid``'s fast turns): not the model's."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "moves": [list(c) for c in self.moves],
            "window": {
                "size": self.window.size,
                "mode": self.window.mode,
                "contact": None if self.window.contact is None else list(self.window.contact),
                "side": self.window.side,
                "reason": self.window.reason,
            },
            "rationale": self.rationale,
            "claims": [c.to_dict() for c in self.claims],
            "unreachable": self.unreachable,
            "side": self.side,
            **({"delegated": True} if self.delegated else {}),
            **({"extra": self.extra} if self.extra else {}),
        }


@dataclass(frozen=True)
class SummaryRequest:
    """What a reasoner needs to write the state summary: the memory and the deterministic draft."""

    turn: int
    position: Offset
    goal: Offset
    memory: MemoryView
    draft: StateSummary


class Reasoner(ABC, Configurable):
    """Base class of every reasoner. One instance serves many trials of one planner.

    ``Reasoner(**options)`` checks the options against the class's ``Options`` dataclass
    (:class:`~satplanner.spec.Configurable`; none by default).
    """

    name: ClassVar[str]
    kind: ClassVar[str] = "reasoner"
    is_llm: ClassVar[bool] = False
    """True only for reasoners whose decisions come from a language model."""
    reads_local_memories: ClassVar[bool] = True
    """True for reasoners shown the local memories retrieved near the robot (a model's prompt lists them); a
    reasoner that plans on the obstacles Memory holds and never reads them (``rule``) is spared the retrieval."""
    unkeyed_options: ClassVar[frozenset[str]] = frozenset()
    """Options that change no decision (prices for a cost figure): not part of a stored result's configuration."""

    @property
    def fallback_reasoner(self) -> str | None:
        """The reasoner that decides after Self-Check rejected every retry (None: the trial fails instead)."""
        return "rule"

    def look(self) -> tuple[int, bool]:
        """The look budget this reasoner uses (:attr:`TurnInput.lookahead`, :attr:`WindowRequest.plan`) and whether
        the look goes on past cells the LiDAR has not seen; ``(0, False)`` for a reasoner with no plan to look along.
        """
        return 0, False

    def check_ready(self) -> None:
        """Raise :class:`InputError` when this reasoner cannot answer here at all (cheap, no request)."""

    def begin_trial(self, start: Offset, goal: Offset, map_size: tuple[int, int]) -> None:
        """Called before the first turn of a trial (reset per-trial state here)."""

    @abstractmethod
    def decide(self, turn: TurnInput) -> Decision:
        """The decision for this turn."""

    def summarize(self, request: SummaryRequest) -> StateSummary:
        """Write the seven-field state summary; the default keeps the deterministic draft."""
        return request.draft

    def end_trial(self) -> dict[str, Any]:
        """Called after the last turn; returns JSON-safe per-trial statistics (calls, tokens, ...)."""
        return {}

    def close(self) -> None:
        """Release resources (servers, clients) when the planner is done."""


REASONER_REGISTRY: LazyRegistry[Reasoner] = LazyRegistry("reasoner", REASONERS, group="satplanner.reasoners")


def reasoner_names() -> list[str]:
    """Registered reasoner names: built-ins in registry order, then plugins."""
    return REASONER_REGISTRY.names()


def reasoner_class(name: str) -> type[Reasoner]:
    """The class registered under ``name``; unknown names raise :class:`InputError`."""
    return REASONER_REGISTRY.get(name)


def make_reasoner(name: str, **options: Any) -> Reasoner:
    """Instantiate the reasoner registered under ``name`` with ``options``."""
    return REASONER_REGISTRY.make(name, **options)
