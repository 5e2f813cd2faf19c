"""The Prompt Manager (paper, Section IV-B, Eq. 1): o = o_system + o_memory + o_sensor.

It compiles the three outputs of Fig. 3 into the structured natural-language prompt:

* **o_system** — the task, the start and the goal, the odd-r coordinate convention, the
  six actions by name (E, NE, NW, W, SW, SE, generated from :mod:`satplanner.world.hexgrid` so
  the table cannot drift), the window mechanism and the answer format;
* **o_memory** — the seven-field state summary, every obstacle cell shown so far (the
  set ``rule`` plans on, :func:`satplanner.agent.knowledge.known_obstacles`, written as runs
  per row so it stays compact), the obstacle patterns verified since the summary, the recent
  turns it has not yet absorbed (whose decisions ``rule`` made are labelled so, reasons once
  each), and the local memories retrieved for the current cell (:mod:`satplanner.agent.memory`);
* **o_sensor** — the observation window: the six neighbours with their names, states and
  distances to the goal, every cell of the window grouped by state, the frontier traces of
  a frontier window, and a small ASCII drawing of the hexagons.

The window section of o_system comes from the agent's configuration: the size bound, and
with the window fixed (no AOW) a plain statement that it is fixed, so a model that does
what it is told never asks for a window it will not get.

**Token budget.** A prompt may be given a :class:`PromptBudget` (tokens, and a counter: the
local model's tokenizer where there is one, else an estimate). Over budget, the least useful
parts go first — the drawing (the cell lists say the same), the local memories, older
recent turns, far obstacle runs — and the prompt records how many parts it dropped
(``Prompt.trimmed``); it is never refused for its size.

The templates are files in ``satplanner/llm/prompts/`` (``string.Template`` syntax, ``$name``).
:data:`PROMPT_VERSION` is the version string in ``prompts/VERSION`` plus a hash of every
template, of this module (which fills them) and of the answers' JSON schemas, so any
edit of a prompt changes the version recorded with every result. The
prompt holds nothing that varies between identical runs (no clock, no latency), so the
same trial produces the same requests — which is what makes the response cache replay a
trial exactly.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Set
from dataclasses import dataclass, replace
from functools import cache
from importlib import resources
from pathlib import Path
from string import Template

from satplanner.agent.knowledge import known_obstacles
from satplanner.agent.memory import MemoryView, StateSummary, TurnRecord
from satplanner.agent.reasoner import SummaryRequest, TurnInput
from satplanner.agent.window import ObservationWindow
from satplanner.llm.choice import Candidate
from satplanner.llm.parsing import DECISION_SCHEMA, SUMMARY_SCHEMA
from satplanner.sim.sensors import BLOCKED, FREE, UNKNOWN
from satplanner.world.hexgrid import DIRECTION_NAMES, OFFSET_STEPS, Offset, distance, neighbors

TEMPLATES = (
    "system",
    "window_aow",
    "window_fixed",
    "memory",
    "sensor",
    "feedback",
    "decide",
    "summary",
    "choice_system",
    "choice",
)
STATE_WORDS = {FREE: "free", BLOCKED: "blocked", UNKNOWN: "unknown"}
_GLYPH = {FREE: ".", BLOCKED: "#", UNKNOWN: "?"}
MAX_LISTED = 60
"""Longest list of cells rendered in the memory (nearest first, the rest counted)."""
MAX_RECENT = 10
"""Recent turns rendered (the newest)."""
RULE_LABEL = "[rule"
"""How a rationale by ``rule`` (hybrid's fast turn, the fallback) begins in Memory: never shown as the model's."""
CHARS_PER_TOKEN_ESTIMATE = 2.2
"""Characters per token assumed without a tokenizer: SmolLM2's counts 0.38-0.41 tokens per character on these
prompts (coordinates cost more than English), so 1 / 2.2 = 0.45 errs on the long side."""


def _prompt_dir() -> resources.abc.Traversable:
    return resources.files("satplanner.llm").joinpath("prompts")


@cache
def template(name: str) -> Template:
    """The template ``prompts/<name>.txt``."""
    return Template(_prompt_dir().joinpath(f"{name}.txt").read_text(encoding="utf-8"))


def _prompt_version() -> str:
    """``<VERSION>-<hash>``: the declared version plus 10 hex digits of SHA-256 over what shapes a request.

    That is the templates, this module's source (it fills them: a change in how a window or
    the memory is written changes the prompt as much as a template edit does) and the JSON
    schemas of the answers (sent as structured output).
    """
    digest = hashlib.sha256()
    for name in TEMPLATES:
        digest.update(name.encode())
        digest.update(_prompt_dir().joinpath(f"{name}.txt").read_bytes())
    digest.update(Path(__file__).read_bytes())
    digest.update(json.dumps([DECISION_SCHEMA, SUMMARY_SCHEMA], sort_keys=True).encode())
    declared = _prompt_dir().joinpath("VERSION").read_text(encoding="utf-8").strip()
    return f"{declared}-{digest.hexdigest()[:10]}"


PROMPT_VERSION = _prompt_version()
"""Recorded with every LLM result: a prompt change is visible in a diff and in the numbers."""


def estimate_tokens(text: str) -> int:
    """Tokens of ``text`` without a tokenizer (see :data:`CHARS_PER_TOKEN_ESTIMATE`)."""
    return int(len(text) / CHARS_PER_TOKEN_ESTIMATE) + 1


@dataclass(frozen=True)
class PromptBudget:
    """Most tokens a prompt may take, and how to count them (a tokenizer, or :func:`estimate_tokens`)."""

    tokens: int
    count: Callable[[str], int] = estimate_tokens


@dataclass(frozen=True)
class Prompt:
    """One compiled prompt: the system part, the user part (memory + sensor + feedback + instruction)."""

    system: str
    memory: str
    sensor: str
    tail: str
    """Self-Check feedback (when retrying) and the closing instruction."""
    trimmed: int = 0
    """Parts dropped to fit the token budget (0: the whole prompt)."""

    @property
    def user(self) -> str:
        return "\n\n".join(part for part in (self.memory, self.sensor, self.tail) if part)

    @property
    def text(self) -> str:
        """The whole observation o = o_system + o_memory + o_sensor (+ feedback), as the model reads it."""
        return self.system + "\n\n" + self.user

    def messages(self) -> list[dict[str, str]]:
        """Chat messages: the system prompt, then one user message."""
        return [{"role": "system", "content": self.system}, {"role": "user", "content": self.user}]


@dataclass(frozen=True)
class _Detail:
    """How much of the optional text a prompt carries; each trim step lowers one part."""

    drawing: bool = True
    retrieved: bool = True
    recent: int = MAX_RECENT
    obstacle_radius: int | None = None
    """Only obstacle runs within this hex distance of the robot (None: all)."""


SHORT = _Detail(drawing=False, retrieved=False, recent=3, obstacle_radius=12)
"""The ``prompt=short`` observation: no drawing, no local memories, the last three turns, obstacles within 12 moves
(the first four trim steps taken at once: a local model's latency grows with its prompt)."""

ANSWER_EXAMPLES = {
    "cells": '{"moves": [[x, y]], "window": {"size": 1, "mode": "disc", "contact": [], "side": "both"}, '
    '"side": "none", "obstacles": [], "unreachable": false, "rationale": "one short sentence"}',
    "directions": '{"moves": ["NE"], "window": {"size": 1, "mode": "disc", "contact": [], "side": "both"}, '
    '"side": "none", "obstacles": [], "unreachable": false, "rationale": "one short sentence"}',
}
MOVES_HELP = {
    "cells": '- "moves": the cells to move to, in order (usually one; none while you only explore with a larger '
    "window).",
    "directions": '- "moves": the moves by name (E, NE, NW, W, SW, SE), in order (usually one; none while you only '
    "explore with a larger window).",
}
"""How the answer format writes a move (reasoner option ``moves_as``)."""

_TRIM_STEPS: tuple[dict[str, object], ...] = (
    {"drawing": False},
    {"retrieved": False},
    {"recent": 3},
    {"obstacle_radius": 12},
    {"recent": 0},
    {"obstacle_radius": 6},
)
"""Least useful first: the drawing repeats the cell lists; local memories and old turns are summarised anyway."""


def decision_prompt(
    turn: TurnInput, budget: PromptBudget | None = None, short: bool = False, moves_as: str = "cells"
) -> Prompt:
    """The prompt of one decision turn (``short``: :data:`SHORT`), trimmed to ``budget`` when one is given."""
    tail = feedback_text(turn) + template("decide").substitute()
    system = system_text(turn.start, turn.goal, turn.map_size, turn.max_window, turn.window_fixed, moves_as)
    obstacles = known_obstacles(turn)

    def build(detail: _Detail, trimmed: int) -> Prompt:
        memory = memory_text(turn.memory, turn.position, obstacles, detail)
        return Prompt(system, memory, sensor_text(turn, detail.drawing), tail.strip(), trimmed)

    return _fit(build, budget, SHORT if short else _Detail())


def feedback_text(turn: TurnInput) -> str:
    """Self-Check's feedback on a retry: the attempt's number, the reasons once each, the moves already rejected
    ('' on a first attempt). The number makes every retry's request differ from the ones before it."""
    if turn.attempt <= 1 and not turn.feedback:
        return ""
    reasons = "\n".join(f"- {r}" for r in dict.fromkeys(turn.feedback)) or "- (no reason given)"
    rejected = ""
    if turn.rejected_moves:
        rejected = "Moves already rejected this turn (do not propose them again): " + ", ".join(
            cell(c) for c in turn.rejected_moves
        )
    return template("feedback").substitute(attempt=turn.attempt, reasons=reasons, rejected=rejected) + "\n"


def summary_prompt(request: SummaryRequest, start: Offset, map_size: tuple[int, int], max_window: int = 6) -> Prompt:
    """The prompt that asks the model for its part of the state summary (the facts stay Memory's)."""
    tail = template("summary").substitute(turn=request.turn, position=cell(request.position), goal=cell(request.goal))
    obstacles = request.memory.known_blocked()
    return Prompt(
        system_text(start, request.goal, map_size, max_window, max_window <= 1),
        memory_text(request.memory, request.position, obstacles, _Detail()),
        "",
        tail.strip(),
    )


def _fit(build: Callable[[_Detail, int], Prompt], budget: PromptBudget | None, detail: _Detail) -> Prompt:
    """The fullest prompt from ``detail`` within ``budget``: trim step by step (never fail; the last step is sent
    as it is)."""
    prompt = build(detail, 0)
    if budget is None:
        return prompt
    for step, change in enumerate(_TRIM_STEPS, start=1):
        if budget.count(prompt.text) <= budget.tokens:
            return prompt
        detail = replace(detail, **change)  # type: ignore[arg-type]
        prompt = build(detail, step)
    return prompt


@cache
def summary_template_text() -> str:
    """The summary request's wording, lower-cased (a model that echoes it has written nothing of its own)."""
    return template("summary").template.lower()


# --- o_system ---------------------------------------------------------------------------------------


def system_text(
    start: Offset,
    goal: Offset,
    map_size: tuple[int, int],
    max_window: int = 6,
    window_fixed: bool = False,
    moves_as: str = "cells",
) -> str:
    """o_system: task, start and goal, coordinates and bounds, actions, the windows the agent allows, answer format."""

    def actions(parity: int) -> str:
        steps = zip(DIRECTION_NAMES, OFFSET_STEPS[parity], strict=True)
        return "  ".join(f"{name} (x{_signed(dx)}, y{_signed(dy)})" for name, (dx, dy) in steps)

    return (
        template("system")
        .substitute(
            start=cell(start),
            goal=cell(goal),
            width=map_size[0],
            height=map_size[1],
            xmax=map_size[0] - 1,
            ymax=map_size[1] - 1,
            actions_even=actions(0),
            actions_odd=actions(1),
            window=window_text(max_window, window_fixed),
            answer_example=ANSWER_EXAMPLES[moves_as],
            moves_help=MOVES_HELP[moves_as],
        )
        .strip()
    )


def window_text(max_window: int, window_fixed: bool) -> str:
    """The window section of o_system: what the agent will build (fixed without AOW, else sizes 1..bound)."""
    if window_fixed or max_window <= 1:
        return template("window_fixed").substitute().strip()
    return template("window_aow").substitute(max_window=max_window).strip()


def _signed(d: int) -> str:
    return "" if d == 0 else f"{d:+d}"


# --- o_memory ---------------------------------------------------------------------------------------


def memory_text(
    view: MemoryView | None, position: Offset, obstacles: Set[Offset] | None = None, detail: _Detail | None = None
) -> str:
    """o_memory: the summary, every known obstacle, new patterns, recent turns, local memories ('' without memory)."""
    if view is None:
        return ""
    detail = detail or _Detail()
    return (
        template("memory")
        .substitute(
            summary=summary_text(view.summary, position),
            obstacles=obstacle_text(obstacles if obstacles is not None else view.known_blocked(), position, detail),
            patterns=patterns_text(view),
            recent=recent_text(view.recent[-detail.recent :] if detail.recent else (), len(view.recent)),
            retrieved=retrieved_text(view, position)
            if detail.retrieved
            else "Local memories: left out (prompt budget).",
        )
        .strip()
    )


def obstacle_text(obstacles: Set[Offset], position: Offset, detail: _Detail) -> str:
    """Every obstacle cell shown so far, as runs per row (``y=3: x 2-5, 8``): the set ``rule`` plans on."""
    if not obstacles:
        return "Known obstacles: none seen yet."
    radius = detail.obstacle_radius
    shown = obstacles if radius is None else {c for c in obstacles if distance(c, position) <= radius}
    rows: dict[int, list[int]] = {}
    for x, y in sorted(shown, key=lambda c: (c[1], c[0])):
        rows.setdefault(y, []).append(x)
    lines = [f"Known obstacles ({len(obstacles)} cells shown blocked so far, by row):"]
    lines += [f"  y={y}: x {runs(xs)}" for y, xs in rows.items()]
    if radius is not None and len(shown) < len(obstacles):
        lines.append(f"  ({len(obstacles) - len(shown)} cells farther than {radius} moves left out: prompt budget)")
    return "\n".join(lines)


def runs(xs: list[int]) -> str:
    """Sorted integers as runs: ``[2, 3, 4, 5, 8]`` -> ``2-5, 8``."""
    out: list[str] = []
    start = prev = xs[0]
    for x in [*xs[1:], None]:
        if x is not None and x == prev + 1:
            prev = x
            continue
        out.append(str(start) if start == prev else f"{start}-{prev}")
        if x is not None:
            start = prev = x
    return ", ".join(out)


def patterns_text(view: MemoryView) -> str:
    """Obstacle patterns verified by the frontier explorations since the summary (the summary holds the older ones)."""
    seen = []
    for rec in view.recent:
        f = rec.window.frontier
        if f is not None and f.done:
            ends = ", ".join(
                f"{t.direction} {t.status}" + ("" if t.boundary is None else f" at {cell(t.boundary)}")
                for t in f.traces
            )
            seen.append(f"obstacle at {cell(f.contact)} explored on turn {rec.turn}: {ends}")
    if not seen:
        return ""
    return "Patterns verified since the summary: " + "; ".join(dict.fromkeys(seen))


def summary_text(summary: StateSummary | None, position: Offset) -> str:
    """The seven fields of the state summary, one per line."""
    if summary is None:
        return "State summary: none yet."
    points = summary.key_decision_points[-8:]
    lines = [
        f"State summary (written after turn {summary.turn} by {summary.author}):",
        f"  1. current position: {cell(summary.current_position)}",
        f"  2. destination: {cell(summary.destination)}",
        f"  3. global obstacle list: {len(summary.global_obstacles)} cells (all in 'Known obstacles' below)",
        f"  4. path history: {path_list(summary.path_history)}",
        "  5. verified obstacle patterns: "
        + ("; ".join(_pattern(p.description, p.boundaries) for p in summary.verified_patterns) or "none"),
        "  6. hypotheses about unexplored areas: " + ("; ".join(h.text for h in summary.hypotheses) or "none"),
        "  7. key decision points: "
        + ("; ".join(f"turn {d.turn} at {cell(d.position)}: {d.kind} {d.text[:100]}" for d in points) or "none"),
    ]
    return "\n".join(lines)


def _pattern(description: str, boundaries: tuple[Offset, ...]) -> str:
    ends = f" (ends at {', '.join(cell(b) for b in boundaries)})" if boundaries else ""
    return description + ends


def recent_text(recent: tuple[TurnRecord, ...], total: int | None = None) -> str:
    """The turns since the summary, newest last; ``rule``'s decisions labelled as ``rule``'s, reasons once each."""
    total = len(recent) if total is None else total
    if not total:
        return "Recent turns: none since the summary."
    shown = recent[-MAX_RECENT:]
    if not shown:
        return f"Recent turns: {total} since the summary, left out (prompt budget)."
    lines = ["Recent turns:" + (f" (the last {len(shown)} of {total})" if len(shown) < total else "")]
    for rec in shown:
        moved = ", ".join(cell(m) for m in rec.moves) if rec.moves else "no move"
        line = f"  turn {rec.turn} at {cell(rec.position)}, window {rec.window.mode} {rec.window.size}: {moved}"
        if rec.rationale:
            who = "" if rec.rationale.startswith(RULE_LABEL) else "your rationale: "
            line += f" ({who}{rec.rationale[:120]})"
        if rec.rejections:
            line += f"; rejected: {'; '.join(r[:100] for r in dict.fromkeys(rec.rejections))}"
        lines.append(line)
    return "\n".join(lines)


def retrieved_text(view: MemoryView, position: Offset) -> str:
    """The local memories relevant to the current cell, most relevant first."""
    if not view.retrieved:
        return "Local memories near you: none."
    lines = [f"Local memories near {cell(position)} (what was seen around cells visited before):"]
    for r in view.retrieved:
        e = r.entry
        blocked = "blocked " + cell_list(sorted(e.blocked), near=e.cell) if e.blocked else "no obstacle seen"
        lines.append(f"  {cell(e.cell)} relevance {r.relevance:.2f}, visited {e.visits}x: {blocked}")
    return "\n".join(lines)


# --- o_sensor ---------------------------------------------------------------------------------------


def sensor_text(turn: TurnInput, drawing: bool = True) -> str:
    """o_sensor: the observation window as a list of cells and (unless trimmed) as a drawing."""
    window = turn.window
    counts = {s: len(window.cells_in(s)) for s in (FREE, BLOCKED, UNKNOWN)}
    return (
        template("sensor")
        .substitute(
            turn=turn.turn,
            steps=turn.steps,
            budget=turn.max_steps,
            position=cell(turn.position),
            goal=cell(turn.goal),
            goal_distance=distance(turn.position, turn.goal),
            neighbours=neighbour_lines(window, turn.goal, turn.map_size),
            mode=window.mode,
            size=window.size,
            count=len(window),
            free=counts[FREE],
            blocked=counts[BLOCKED],
            unknown=counts[UNKNOWN],
            cells=window_cells(window),
            frontier=frontier_text(window),
            drawing=draw(window, turn.goal) if drawing else "  (left out: prompt budget)",
        )
        .strip()
    )


def neighbour_lines(window: ObservationWindow, goal: Offset, map_size: tuple[int, int]) -> str:
    """``  E -> (5, 3) free, 6 to the goal`` for each of the six moves."""
    w, h = map_size
    lines = []
    for name, n in zip(DIRECTION_NAMES, neighbors(window.center), strict=True):
        if not (0 <= n[0] < w and 0 <= n[1] < h):
            lines.append(f"  {name} -> {cell(n)} off the map")
            continue
        state = window.state(n)
        word = STATE_WORDS.get(state if state is not None else UNKNOWN, "unknown")
        lines.append(f"  {name} -> {cell(n)} {word}, {distance(n, goal)} to the goal")
    return "\n".join(lines)


def window_cells(window: ObservationWindow) -> str:
    """The window's cells grouped by state (one line per state)."""
    lines = []
    for state in (FREE, BLOCKED, UNKNOWN):
        cells = window.cells_in(state)
        if cells:
            lines.append(f"  {STATE_WORDS[state]}: {' '.join(cell(c) for c in cells)}")
    return "\n".join(lines)


def frontier_text(window: ObservationWindow) -> str:
    """The frontier traces of a frontier window ('' for a disc)."""
    f = window.frontier
    if f is None:
        return ""
    lines = [f"\nFrontier of the obstacle at {cell(f.contact)} ({len(f.obstacle)} obstacle cells seen):"]
    for t in f.traces:
        end = f" at {cell(t.boundary)}" if t.boundary is not None else ""
        path = " ".join(cell(c) for c in t.cells) or "no free cell yet"
        lines.append(f"  {t.direction}: {t.status}{end} ({t.note}); free cells along it: {path}")
    return "\n".join(lines)


def draw(window: ObservationWindow, goal: Offset) -> str:
    """A small ASCII hex drawing of the window: one character per cell, odd rows shifted by half a cell."""
    xs = [c[0] for c in window.cells]
    ys = [c[1] for c in window.cells]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    lines = [f"  x = {x0}..{x1}"]
    for y in range(y0, y1 + 1):
        row = []
        for x in range(x0, x1 + 1):
            c = (x, y)
            state = window.state(c)
            if c == window.center:
                row.append("@")
            elif c == goal:
                row.append("G")
            else:
                row.append(" " if state is None else _GLYPH[state])
        lines.append(f"  y={y:<3}" + (" " if y & 1 else "") + " ".join(row).rstrip())
    return "\n".join(lines)


# --- cells --------------------------------------------------------------------------------------------


def cell(c: Offset) -> str:
    """``(x, y)``: the one way cells are written in prompts (the fake test server reads this form)."""
    return f"({int(c[0])}, {int(c[1])})"


def cell_list(cells: tuple[Offset, ...] | list[Offset], near: Offset) -> str:
    """Cells nearest to ``near`` first, at most :data:`MAX_LISTED`, with a count of the others."""
    if not cells:
        return "none"
    ordered = sorted(cells, key=lambda c: (distance(c, near), c[1], c[0]))
    shown = " ".join(cell(c) for c in ordered[:MAX_LISTED])
    rest = len(ordered) - MAX_LISTED
    return shown + (f" (+{rest} farther away)" if rest > 0 else "")


def path_list(path: tuple[Offset, ...]) -> str:
    """The path, newest :data:`MAX_LISTED` cells, with a count of the older ones."""
    if not path:
        return "none"
    shown = " ".join(cell(c) for c in path[-MAX_LISTED:])
    older = len(path) - MAX_LISTED
    return (f"({older} earlier cells) " if older > 0 else "") + shown + f" [{len(path) - 1} moves]"


# --- the choice mode --------------------------------------------------------------------------------


def choice_prompt(turn: TurnInput, candidates: list[Candidate], totals: bool) -> Prompt:
    """The ``mode=choice`` prompt: where the robot and the goal are, the obstacles near, the labelled routes."""
    shortest = min(c.moves for c in candidates)
    routes = []
    for c in candidates:
        line = f"{c.label}: first move {c.direction} to {cell(c.first)}; {c.moves} moves to the goal"
        line += f", {c.unseen} of its cells not seen yet" if c.unseen else ", every cell of it seen free"
        longer = c.moves - shortest
        if totals:
            line += f"; {longer} move{'s' * (longer > 1)} longer than the shortest" if longer else "; the shortest"
        routes.append(line)
    near = sorted(c for c in known_obstacles(turn) if distance(c, turn.position) <= 3)
    obstacles = (
        "Obstacles within 3 moves: " + " ".join(cell(c) for c in sorted(near, key=lambda c: (c[1], c[0])))
        if near
        else "No obstacle seen within 3 moves."
    )
    feedback = ""
    if turn.attempt > 1:
        feedback = f"(Attempt {turn.attempt}: the routes of the answers rejected before are no longer offered.)"
    user = template("choice").substitute(
        position=cell(turn.position),
        goal=cell(turn.goal),
        goal_distance=distance(turn.position, turn.goal),
        obstacles=obstacles,
        routes="\n".join(routes),
        feedback=feedback,
    )
    return Prompt(template("choice_system").substitute().strip(), "", "", "\n".join(filter(None, user.splitlines())))
