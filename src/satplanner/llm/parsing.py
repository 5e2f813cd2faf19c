"""Robust parsing of a model's answer into a typed decision, or a labelled reason why not.

Models wrap JSON in code fences, talk around it, leave trailing commas, spell directions
out ("north-east") or write cells as ``"3,4"``. :func:`parse_decision` accepts all of that
and returns an :class:`Answer`; anything it cannot read becomes a :class:`ParseFailure`
whose ``reason`` is short and specific ("no JSON object in the answer", "move 1: unknown
direction 'N'"), because the agent feeds it back to the model as a Self-Check failure. The
parser never invents a move the model did not state, and never checks legality: that is
Self-Check's job.

The answer format (also sent as the JSON schema of a structured output, :data:`DECISION_SCHEMA`)::

    {"moves": [[5, 3]],
     "window": {"size": 1, "mode": "disc", "contact": [], "side": "both"},
     "side": "none", "obstacles": [[6, 3]], "unreachable": false, "rationale": "the way east is open"}

``moves`` are odd-r offset cells, each a neighbour of the previous one (the first of the
robot's cell); a direction name (``"E"``) is accepted in place of a cell.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from typing import Any

from satplanner.world.hexgrid import DIRECTION_NAMES, Offset

MAX_MOVES = 4
"""At most this many moves per answer (small models fill every array to its maximum)."""
MAX_WINDOW = 6
WINDOW_MODES = ("disc", "frontier")
WINDOW_SIDES = ("both", "positive", "negative")
SIDES = ("none", "positive", "negative")

_CELL: dict[str, Any] = {"type": "array", "items": {"type": "integer"}, "minItems": 2, "maxItems": 2}
DECISION_SCHEMA: dict[str, Any] = {
    "title": "decision",
    "type": "object",
    "properties": {
        "moves": {"type": "array", "items": _CELL, "maxItems": MAX_MOVES},
        "window": {
            "type": "object",
            "properties": {
                "size": {"type": "integer", "minimum": 1, "maximum": MAX_WINDOW},
                "mode": {"type": "string", "enum": list(WINDOW_MODES)},
                "contact": {"type": "array", "items": {"type": "integer"}, "maxItems": 2},
                "side": {"type": "string", "enum": list(WINDOW_SIDES)},
            },
            "required": ["size", "mode", "contact", "side"],
            "additionalProperties": False,
        },
        "side": {"type": "string", "enum": list(SIDES)},
        "obstacles": {"type": "array", "items": _CELL, "maxItems": 8},
        "unreachable": {"type": "boolean"},
        "rationale": {"type": "string", "maxLength": 300},
    },
    "required": ["moves", "window", "side", "obstacles", "unreachable", "rationale"],
    "additionalProperties": False,
}
"""JSON schema of a decision (strict structured output: every field required, nothing else)."""

SUMMARY_FIELDS: tuple[str, ...] = ("verified_patterns", "hypotheses", "key_decision_points")
"""The summary fields the model writes: its own words. The paper's other four (position, destination,
global obstacle list, path history) are facts Memory keeps itself, so the model is not asked to copy them
(a copy of 64 cells did not fit a 400-token cap, and was discarded anyway)."""

SUMMARY_SCHEMA: dict[str, Any] = {
    "title": "summary",
    "type": "object",
    "properties": {
        "verified_patterns": {"type": "string", "maxLength": 200},
        "hypotheses": {"type": "string", "maxLength": 200},
        "key_decision_points": {"type": "array", "items": _CELL, "maxItems": 4},
    },
    "required": list(SUMMARY_FIELDS),
    "additionalProperties": False,
}
"""JSON schema of the model-written state summary."""

_DIRECTION_ALIASES: dict[str, int] = {
    **{name.lower(): i for i, name in enumerate(DIRECTION_NAMES)},
    "east": 0,
    "northeast": 1,
    "northwest": 2,
    "west": 3,
    "southwest": 4,
    "southeast": 5,
}

Move = Offset | int
"""A proposed move: a target cell (odd-r offset), or a direction index 0..5 relative to the previous cell."""


@dataclass(frozen=True)
class WindowAsk:
    """The window the model asks for next."""

    size: int
    mode: str
    contact: Offset | None
    side: str


@dataclass(frozen=True)
class Answer:
    """A parsed decision (cells are odd-r offset)."""

    moves: tuple[Move, ...]
    window: WindowAsk | None
    """None when the answer did not say (the reasoner keeps the current window)."""
    side: str | None
    obstacles: tuple[Offset, ...]
    unreachable: str | None
    """The reason (the rationale) when the model declares the goal unreachable, else None."""
    rationale: str


@dataclass(frozen=True)
class ParseFailure:
    """Why an answer could not be read (fed back to the model as a Self-Check failure)."""

    reason: str


@dataclass(frozen=True)
class Summary:
    """A parsed model-written state summary (:data:`SUMMARY_FIELDS`, raw JSON values)."""

    fields: dict[str, Any]


# --- finding the JSON object ---------------------------------------------------------------------

MAX_ANSWER_CHARS = 200_000
"""Longest answer read (and stored): a decision is a few hundred characters, an inline reasoning
block a few tens of thousands; past this the answer is refused (``parse`` failure), unread."""
MAX_CANDIDATES = 64
"""Most candidate objects decoded per answer, so that a pathological answer costs linear time."""

_FENCE = re.compile(r"```(?:json|JSON)?\s*(.*?)```", re.DOTALL)
_TRAILING_COMMA = re.compile(r",\s*([}\]])")
_SPECIAL = re.compile(r'[{}"\\]')


def cap_answer(text: str) -> str:
    """``text`` cut to one character past :data:`MAX_ANSWER_CHARS` (what is stored of a huge answer).

    The cut text is still refused as too long, so a cached or replayed answer parses as the
    original did.
    """
    return text if len(text) <= MAX_ANSWER_CHARS else text[: MAX_ANSWER_CHARS + 1]


def strip_think(text: str) -> str:
    """``text`` without its ``<think>…</think>`` blocks (R1 distills), in one pass.

    An unclosed ``<think>`` is left as it is. (A lazy regex would rescan the rest of the text
    at every unclosed opening: quadratic.)
    """
    out, i = [], 0
    while (start := text.find("<think>", i)) >= 0:
        end = text.find("</think>", start)
        if end < 0:
            break
        out.append(text[i:start])
        i = end + len("</think>")
    out.append(text[i:])
    return "".join(out)


def extract_object(text: str, keys: tuple[str, ...] = ()) -> dict[str, Any] | ParseFailure:
    """The first JSON object in ``text`` (inside a code fence, or surrounded by prose) with one of ``keys``.

    Requiring a known key keeps a nested object of a broken answer (the ``window`` of a
    decision cut off at the token limit) from passing for the answer. Tolerates trailing
    commas and an inline ``<think>…</think>`` block (R1 distills). Linear in the length of
    the answer, which is capped at :data:`MAX_ANSWER_CHARS`.
    """
    if len(text) > MAX_ANSWER_CHARS:
        return ParseFailure(f"the answer is too long (over {MAX_ANSWER_CHARS} characters)")
    text = strip_think(text).strip()
    if not text:
        return ParseFailure("empty answer")
    if "{" not in text:
        return ParseFailure("no JSON object in the answer")
    candidates = [m.group(1) for m in _FENCE.finditer(text)] + [text]
    tried = 0
    for candidate in candidates:
        for start, end in _object_spans(candidate):
            tried += 1
            if tried > MAX_CANDIDATES:
                return ParseFailure("the answer's JSON is malformed")
            found = _decode(candidate[start:end])
            if found is not None and (not keys or any(k in found for k in keys)):
                return found
    return ParseFailure("the answer's JSON is malformed")


def _object_spans(text: str) -> list[tuple[int, int]]:
    """``(start, end)`` of every balanced ``{…}`` in ``text``, outermost first, in one scan.

    Braces inside JSON strings do not count. An opening brace that is never closed yields a
    span to the end of the text (the decoder then says whether it is an object after all).
    """
    spans: list[tuple[int, int]] = []
    stack: list[int] = []
    in_string, escaped_at = False, -1
    for match in _SPECIAL.finditer(text):  # only the characters that matter, so plain text is skipped fast
        i, ch = match.start(), match.group()
        if in_string:
            if i == escaped_at:
                continue
            if ch == "\\":
                escaped_at = i + 1
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = bool(stack)
        elif ch == "{":
            stack.append(i)
        elif ch == "}" and stack:
            spans.append((stack.pop(), i + 1))
    spans.extend((start, len(text)) for start in stack)
    return sorted(spans)


def _decode(text: str) -> dict[str, Any] | None:
    """Decode a JSON object at the start of ``text`` (retrying once without trailing commas)."""
    decoder = json.JSONDecoder()
    for attempt in (text, _TRAILING_COMMA.sub(r"\1", text)):
        try:
            value, _ = decoder.raw_decode(attempt)
        except (json.JSONDecodeError, RecursionError):
            continue
        if isinstance(value, dict):
            return value
    return None


# --- typed fields ------------------------------------------------------------------------------


def parse_cell(value: Any) -> Offset | None:
    """An odd-r offset cell from ``[x, y]``, ``{"x": x, "y": y}``, ``"x,y"`` or ``"(x, y)"``; None if unreadable."""
    if isinstance(value, dict) and "x" in value and "y" in value:
        value = [value["x"], value["y"]]
    if isinstance(value, str):
        value = re.findall(r"-?\d+", value)
    if isinstance(value, list | tuple) and len(value) == 2:
        try:
            x, y = (int(v) for v in value)
        except (TypeError, ValueError):
            return None
        if all(not isinstance(v, bool) for v in value):
            return x, y
    return None


def parse_direction(value: Any) -> int | None:
    """Direction index from a name (``"NE"``, ``"north-east"``, ``"northeast"``) or an index 0..5."""
    if isinstance(value, int) and not isinstance(value, bool):
        return value if 0 <= value < 6 else None
    if isinstance(value, str):
        return _DIRECTION_ALIASES.get(re.sub(r"[\s_\-]", "", value.strip().lower()))
    return None


def parse_decision(text: str) -> Answer | ParseFailure:
    """Parse a model's decision (see the module docstring for the format)."""
    obj = extract_object(text, ("moves", "move", "window"))
    if isinstance(obj, ParseFailure):
        return obj
    moves = _parse_moves(obj)
    if isinstance(moves, ParseFailure):
        return moves
    window = _parse_window(obj.get("window"))
    if isinstance(window, ParseFailure):
        return window
    side = obj.get("side")
    if side in (None, "", "none"):
        side = None
    elif side not in SIDES:
        return ParseFailure(f"side must be one of {', '.join(SIDES)}, got {side!r}")
    raw_obstacles = obj.get("obstacles") or []
    obstacles = [parse_cell(c) for c in raw_obstacles] if isinstance(raw_obstacles, list) else [None]
    if any(c is None for c in obstacles):
        return ParseFailure("'obstacles' must be a list of [x, y] cells")
    rationale = obj.get("rationale")
    unreachable = obj.get("unreachable")
    declared = unreachable is True or (isinstance(unreachable, str) and unreachable.strip().lower() in ("true", "yes"))
    return Answer(
        moves=moves,
        window=window,
        side=side,
        obstacles=tuple(c for c in obstacles if c is not None),
        unreachable=(str(rationale or "declared by the model")[:300]) if declared else None,
        rationale=str(rationale)[:500] if rationale is not None else "",
    )


def _parse_moves(obj: dict[str, Any]) -> tuple[Move, ...] | ParseFailure:
    """The ``moves`` list: cells, direction names, or ``{"move": "E", "to": [x, y]}`` items."""
    raw = obj.get("moves")
    if raw is None and ("move" in obj or "to" in obj):  # a single move written at the top level
        raw = [{"move": obj.get("move"), "to": obj.get("to")}]
    if raw is None:
        return ParseFailure("the answer has no 'moves' list")
    if not isinstance(raw, list) or (len(raw) == 2 and all(isinstance(v, int) for v in raw)):
        raw = [raw]  # a single move not wrapped in a list
    if len(raw) > MAX_MOVES:
        return ParseFailure(f"too many moves ({len(raw)} > {MAX_MOVES})")
    moves: list[Move] = []
    for i, item in enumerate(raw, start=1):
        if isinstance(item, dict) and ("to" in item or "move" in item):
            item = item.get("to") if item.get("to") is not None else item.get("move")
        direction = parse_direction(item) if isinstance(item, str) and not re.search(r"\d", item) else None
        cell = parse_cell(item) if direction is None else None
        if direction is None and cell is None:
            return ParseFailure(
                f"move {i}: {item!r} is neither an [x, y] cell nor a direction ({', '.join(DIRECTION_NAMES)})"
            )
        moves.append(cell if cell is not None else direction)  # type: ignore[arg-type]
    return tuple(moves)


def _parse_window(raw: Any) -> WindowAsk | ParseFailure | None:
    """The ``window`` request: an object, or a bare size (disc mode)."""
    if raw is None:
        return None
    if isinstance(raw, int) and not isinstance(raw, bool):
        raw = {"size": raw}
    if not isinstance(raw, dict):
        return ParseFailure("'window' must be an object {size, mode, contact, side}")
    size = raw.get("size", 1)
    if isinstance(size, bool) or not isinstance(size, int) or not 1 <= size <= MAX_WINDOW:
        return ParseFailure(f"window size must be an integer 1..{MAX_WINDOW}, got {size!r}")
    mode = raw.get("mode") or "disc"
    if mode not in WINDOW_MODES:
        return ParseFailure(f"window mode must be 'disc' or 'frontier', got {mode!r}")
    contact = parse_cell(raw.get("contact")) if raw.get("contact") else None
    if mode == "frontier" and contact is None:
        return ParseFailure("a frontier window needs 'contact': the [x, y] blocked neighbour to follow")
    side = raw.get("side") or "both"
    if side not in WINDOW_SIDES:
        return ParseFailure(f"window side must be one of {', '.join(WINDOW_SIDES)}, got {side!r}")
    return WindowAsk(size, mode, contact if mode == "frontier" else None, side)


def parse_summary(text: str) -> Summary | ParseFailure:
    """Parse a model-written state summary; every one of :data:`SUMMARY_FIELDS` must be present."""
    obj = extract_object(text, SUMMARY_FIELDS)
    if isinstance(obj, ParseFailure):
        return obj
    missing = [f for f in SUMMARY_FIELDS if f not in obj]
    if missing:
        return ParseFailure(f"the summary lacks {', '.join(missing)}")
    return Summary({f: obj[f] for f in SUMMARY_FIELDS})
