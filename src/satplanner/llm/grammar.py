"""Answers legal by construction: the JSON schema of one turn's decision (reasoner option ``grammar``).

With ``grammar=turn`` each decision request carries a schema built for that turn, which an endpoint with
strict structured outputs (llama.cpp and vLLM compile it into a grammar; OpenAI enforces it) cannot leave:

* ``moves``: at most one move, and only to a neighbour of the robot's cell that the window shows free and
  that no earlier answer of this turn proposed (``TurnInput.rejected_moves``); with the window fixed (no
  AOW) and a free neighbour left, exactly one. One move per answer is what the paper's agent does (a
  decision is the next step); ``rule`` makes one move a turn too.
* ``window``: a size between 1 and the agent's bound, the modes the agent builds here, a contact among the
  blocked cells of the window (or none).
* ``obstacles``: only cells the window shows blocked (a claim of anything else is refused anyway).

``grammar=static`` sends one schema for every turn (:data:`~satplanner.llm.parsing.DECISION_SCHEMA`);
``grammar=off`` none (plain instructions). Self-Check still checks every answer in every mode: the
grammar is a help to the model, never a substitute for the check. Small models answered with illegal
moves 100% of the time without it (their own cell, or a blocked neighbour they had been shown).

Moves are written as cells (``[x, y]``) or, with ``moves_as=directions``, as direction names (``"NE"``).
"""

from __future__ import annotations

import copy
from typing import Any

from satplanner.agent.reasoner import TurnInput
from satplanner.llm.parsing import DECISION_SCHEMA, MAX_WINDOW, SIDES, WINDOW_SIDES
from satplanner.sim.sensors import BLOCKED, FREE
from satplanner.world.hexgrid import DIRECTION_NAMES, Offset, distance, neighbors

MAX_CLAIMABLE = 24
"""Most blocked cells offered as claims and contacts (nearest first): a schema, like a prompt, costs tokens."""


def legal_moves(turn: TurnInput) -> list[tuple[str, Offset]]:
    """``(direction name, cell)`` of each neighbour shown free and not rejected yet this turn, in direction order."""
    w, h = turn.map_size
    rejected = set(turn.rejected_moves)
    return [
        (name, n)
        for name, n in zip(DIRECTION_NAMES, neighbors(turn.position), strict=True)
        if 0 <= n[0] < w and 0 <= n[1] < h and turn.window.state(n) == FREE and n not in rejected
    ]


def static_schema(moves_as: str = "cells") -> dict[str, Any]:
    """One schema for every turn; with ``moves_as=directions`` a move is a direction name."""
    if moves_as == "cells":
        return DECISION_SCHEMA
    schema = copy.deepcopy(DECISION_SCHEMA)
    schema["properties"]["moves"]["items"] = {"type": "string", "enum": list(DIRECTION_NAMES)}
    return schema


def turn_schema(turn: TurnInput, moves_as: str = "cells") -> dict[str, Any]:
    """The schema of this turn's decision (see the module docstring)."""
    legal = legal_moves(turn)
    move_values: list[Any] = [name if moves_as == "directions" else list(cell) for name, cell in legal]
    fixed = turn.window_fixed or turn.max_window <= 1
    moves: dict[str, Any] = {"type": "array", "maxItems": 1 if legal else 0}
    if legal:
        moves["items"] = {"enum": move_values}
        if fixed:
            moves["minItems"] = 1
    blocked = sorted(turn.window.cells_in(BLOCKED), key=lambda c: (distance(c, turn.position), c[1], c[0]))
    claimable = [list(c) for c in blocked[:MAX_CLAIMABLE]]
    largest = 1 if fixed else max(1, min(turn.max_window, MAX_WINDOW))
    window = {
        "type": "object",
        "properties": {
            "size": {"type": "integer", "minimum": 1, "maximum": largest},
            "mode": {"type": "string", "enum": ["disc"] if fixed or not claimable else ["disc", "frontier"]},
            "contact": {"enum": [[], *claimable]},
            "side": {"type": "string", "enum": list(WINDOW_SIDES)},
        },
        "required": ["size", "mode", "contact", "side"],
        "additionalProperties": False,
    }
    obstacles: dict[str, Any] = {"type": "array", "maxItems": min(8, len(claimable))}
    if claimable:
        obstacles["items"] = {"enum": claimable}
    return {
        "title": "decision",
        "type": "object",
        "properties": {
            "moves": moves,
            "window": window,
            "side": {"type": "string", "enum": list(SIDES)},
            "obstacles": obstacles,
            "unreachable": {"type": "boolean"},
            "rationale": {"type": "string", "maxLength": 300},
        },
        "required": ["moves", "window", "side", "obstacles", "unreachable", "rationale"],
        "additionalProperties": False,
    }


def decision_schema(turn: TurnInput, grammar: str, moves_as: str = "cells") -> dict[str, Any] | None:
    """The schema sent with this turn's decision request under ``grammar`` (None: ``off``)."""
    if grammar == "off":
        return None
    if grammar == "static":
        return static_schema(moves_as)
    return turn_schema(turn, moves_as)
