"""The ``choice`` decision mode (reasoner option ``mode=choice``; beyond the paper, free-form stays the default).

At a decision that moves, the model is not asked to write the move: it is shown a few candidate routes to
the goal, computed on what is known, and answers one label. Each candidate starts with a different first
move (a neighbour shown free) and goes on by the shortest path on the obstacles shown, unseen cells assumed
free (the free-space assumption every unknown-map planner here makes); so two candidates are, in a wall's
shadow, the ways round either end of it, and otherwise the step straight on against a step aside. For each
the prompt gives its first move, its length, how many of its cells the LiDAR has not seen (where the
assumption may fail) and, with ``totals=true``, how many moves longer than the shortest it is, so that a
model compares them without arithmetic.

The semantic question is asked in about 200 tokens instead of the free prompt's several thousand (a local
model's latency grows with its prompt). The window (exploring an obstacle's frontier) stays ``rule``'s, and
with ``hybrid`` the fast steps too. The candidates' order is shuffled per request, deterministically (from
the trial, the turn and the attempt, so a replay sends the same request), so that a model that prefers a
position is measured (:class:`ChoiceRecord` keeps the position chosen and where ``rule``'s move stood).
"""

from __future__ import annotations

import hashlib
import json
import random
from collections.abc import Set
from dataclasses import dataclass
from typing import Any

from satplanner.agent.knowledge import optimistic_astar
from satplanner.agent.reasoner import TurnInput
from satplanner.llm.grammar import legal_moves
from satplanner.llm.parsing import ParseFailure, extract_object

LABELS = "ABCDEF"


@dataclass(frozen=True)
class Candidate:
    """One candidate route: its label, first move, the whole route and how much of it is unseen."""

    label: str
    direction: str
    path: tuple[tuple[int, int], ...]
    """From the robot's cell to the goal."""
    unseen: int
    """Cells of the route (the robot's excluded) that no window has shown."""

    @property
    def first(self) -> tuple[int, int]:
        return self.path[1]

    @property
    def moves(self) -> int:
        return len(self.path) - 1


@dataclass(frozen=True)
class ChoiceRecord:
    """What one choice request offered and what came back (for position bias and agreement with ``rule``)."""

    offered: int
    chosen: int | None
    """0-based position of the chosen label (None: no readable choice)."""
    rule_at: int | None
    """Position of the candidate whose first move is ``rule``'s (None: ``rule``'s move was not offered)."""
    shortest_at: tuple[int, ...]
    """Positions of the shortest candidates."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "offered": self.offered,
            "chosen": self.chosen,
            "rule_at": self.rule_at,
            "shortest_at": self.shortest_at,
        }


def candidate_routes(
    turn: TurnInput, blocked: Set[tuple[int, int]], seen: Set[tuple[int, int]], limit: int, keep: tuple[int, int]
) -> list[tuple[str, tuple[tuple[int, int], ...], int]]:
    """Up to ``limit`` routes ``(direction, path, unseen)``, shortest first, one per legal first move.

    ``keep`` (``rule``'s move) is always among them when it is legal and leads to the goal.
    """
    routes = []
    for name, cell in legal_moves(turn):
        rest = optimistic_astar(cell, turn.goal, blocked, turn.map_size)
        if rest is None:
            continue
        path = (turn.position, *rest)
        routes.append((name, path, sum(c not in seen for c in path[1:])))
    routes.sort(key=lambda r: (len(r[1]), r[2]))
    chosen = routes[:limit]
    if keep not in {r[1][1] for r in chosen}:
        kept = [r for r in routes if r[1][1] == keep]
        if kept:
            chosen = [*chosen[: limit - 1], kept[0]]
    return chosen


def labelled(routes: list[tuple[str, tuple[tuple[int, int], ...], int]], key: str) -> list[Candidate]:
    """The routes in an order shuffled by ``key`` (deterministic), labelled A, B, ... in that order."""
    order = list(routes)
    random.Random(hashlib.sha256(key.encode()).digest()).shuffle(order)
    return [Candidate(LABELS[i], name, path, unseen) for i, (name, path, unseen) in enumerate(order)]


def choice_schema(labels: list[str]) -> dict[str, Any]:
    """The answer: one label among those offered (strict: nothing else)."""
    return {
        "title": "choice",
        "type": "object",
        "properties": {"choice": {"type": "string", "enum": labels}},
        "required": ["choice"],
        "additionalProperties": False,
    }


def parse_choice(text: str, labels: list[str]) -> str | ParseFailure:
    """The label the answer chose, or why it cannot be read (a bare ``"B"`` is accepted too)."""
    bare = text.strip().strip('"').strip()
    if bare in labels:
        return bare
    obj = extract_object(text, ("choice",))
    if isinstance(obj, ParseFailure):
        return obj
    value = str(obj.get("choice", "")).strip().upper()
    if value not in labels:
        return ParseFailure(f"'choice' must be one of {', '.join(labels)}, got {json.dumps(obj.get('choice'))}")
    return value


def record(candidates: list[Candidate], chosen: str | None, rule_move: tuple[int, int] | None) -> ChoiceRecord:
    """The :class:`ChoiceRecord` of one request."""
    shortest = min(c.moves for c in candidates)
    labels = [c.label for c in candidates]
    return ChoiceRecord(
        offered=len(candidates),
        chosen=labels.index(chosen) if chosen in labels else None,
        rule_at=next((i for i, c in enumerate(candidates) if c.first == rule_move), None),
        shortest_at=tuple(i for i, c in enumerate(candidates) if c.moves == shortest),
    )
